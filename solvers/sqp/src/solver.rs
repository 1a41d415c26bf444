//! The trust-region loop: solve the convex model, test the step on the
//! true problem, keep the best point.

use crate::frame::{variable_scales, Frame};
use crate::model::{
    corrected_linearization, lagrangian_gradient, model_max_violation, model_merit, Shape, Values,
};
use crate::quasi_newton::DiagonalHessian;
use crate::subproblem::{ModelData, Subproblem, SubproblemSolution};
use crate::{IterationRecord, Outcome, Settings};
use nlp::{Error, Linearization, Observer, Smooth, Solution, Status};
use std::cmp::Ordering;
use std::time::Instant;

/// Largest curvature the quasi-Newton diagonal may hold, relative to `J₀`.
const MAX_CURVATURE: f64 = 1e6;

/// Refines `x0` by sequential convex programming; see the crate docs.
///
/// Returns `Err` only for misuse: invalid settings, an `x0` of the wrong
/// length, non-finite or outside the bounds, a problem whose
/// linearisation has the wrong sizes, or one that is not finite at `x0`.
///
/// ```
/// use nlp::{Bounds, Evaluation, Problem};
///
/// /// `‖x − (2, 1)‖` subject to `x₀ + x₁ ≤ 1` on `[−5, 5]²`: the optimum
/// /// is `(1, 0)`, at distance √2.
/// struct Projection;
///
/// impl Problem for Projection {
///     fn bounds(&self) -> Bounds<'_> {
///         Bounds { lower: &[-5.0, -5.0], upper: &[5.0, 5.0] }
///     }
///     fn evaluate(&self, x: &[f64]) -> Evaluation {
///         Evaluation {
///             objective: (x[0] - 2.0).hypot(x[1] - 1.0),
///             violation: (x[0] + x[1] - 1.0).max(0.0),
///         }
///     }
/// }
///
/// impl nlp::Smooth for Projection {
///     fn term_dims(&self) -> &[usize] {
///         &[2]
///     }
///     fn n_constraints(&self) -> usize {
///         1
///     }
///     fn linearize(&self, x: &[f64], out: &mut nlp::Linearization) {
///         out.terms.copy_from_slice(&[x[0] - 2.0, x[1] - 1.0]);
///         out.terms_jacobian.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
///         out.constraints[0] = x[0] + x[1] - 1.0;
///         out.constraints_jacobian.copy_from_slice(&[1.0, 1.0]);
///     }
/// }
///
/// let settings = sqp::Settings::default();
/// let outcome = sqp::solve(&Projection, &[-1.0, -1.0], &settings, &mut nlp::NoObserver).unwrap();
/// let x = &outcome.solution.x;
/// assert!((x[0] - 1.0).abs() < 1e-4 && x[1].abs() < 1e-4, "{x:?}");
/// ```
pub fn solve<P, O>(
    problem: &P,
    x0: &[f64],
    settings: &Settings,
    observer: &mut O,
) -> Result<Outcome, Error>
where
    P: Smooth + ?Sized,
    O: Observer<IterationRecord>,
{
    settings.validate()?;
    let shape = Shape::of(problem)?;
    check_start_box(problem, x0)?;
    let clock = Instant::now();
    let mut run = Run::new(problem, &shape, x0, settings)?;
    let setup_time_s = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let status = run.iterate(observer)?;
    let solve_time_s = clock.elapsed().as_secs_f64();
    Ok(run.finish(status, setup_time_s, solve_time_s))
}

/// Rejects an `x0` of the wrong length, non-finite or outside the bounds.
pub(crate) fn check_start_box<P: nlp::Problem + ?Sized>(
    problem: &P,
    x0: &[f64],
) -> Result<(), Error> {
    if x0.len() != problem.dim() {
        return Err(Error::InvalidProblem(format!(
            "x0 has {} entries, the problem {}",
            x0.len(),
            problem.dim()
        )));
    }
    if x0.iter().any(|v| !v.is_finite()) {
        return Err(Error::InvalidProblem("x0 is not finite".into()));
    }
    let inside = x0
        .iter()
        .zip(problem.lower().iter().zip(problem.upper()))
        .all(|(x, (l, u))| l <= x && x <= u);
    if !inside {
        return Err(Error::InvalidProblem("x0 lies outside the bounds".into()));
    }
    Ok(())
}

/// A point with its linearisation.
struct Point {
    x: Vec<f64>,
    lin: Linearization,
    values: Values,
}

/// The step and its model predictions, in the subproblem's terms.
struct Step {
    solution: SubproblemSolution,
    /// Unscaled step `d = S z`.
    d: Vec<f64>,
    /// Predicted merit reduction (linear model plus quasi-Newton curvature).
    predicted: f64,
    /// Some component sits on the trust-region boundary.
    binding: bool,
    /// Largest linearised constraint value after the step (clipped at 0).
    model_violation: f64,
    /// `‖D z‖∞`: the part of the Lagrangian gradient balanced by the
    /// quasi-Newton curvature rather than by the constraints (objective
    /// units).
    curvature_residual: f64,
}

/// How a step test ended.
struct Decision {
    accepted: bool,
    ratio: f64,
    /// The second-order correction subproblem, when one was solved.
    correction: Option<SubproblemSolution>,
}

impl Decision {
    /// No trial point was evaluated.
    fn untried() -> Self {
        Decision {
            accepted: false,
            ratio: f64::NAN,
            correction: None,
        }
    }
}

/// Fixed inputs of one solve.
struct Context<'a, P: ?Sized> {
    problem: &'a P,
    shape: &'a Shape,
    settings: &'a Settings,
    scale: Vec<f64>,
    /// `J₀`: the start objective, or `1` if that is not positive.
    objective_scale: f64,
}

/// Mutable state of one solve.
struct Run<'a, P: ?Sized> {
    ctx: Context<'a, P>,
    frame: Frame,
    subproblem: Subproblem,
    hessian: DiagonalHessian,
    current: Point,
    best: (Vec<f64>, Values),
    start: Values,
    radius: f64,
    penalty: f64,
    failures: usize,
    linearizations: usize,
    /// Iterations done (each reported to the observer).
    iterations: usize,
    /// Clarabel's solve time summed over the iterations (s).
    subproblem_solve_s: f64,
}

fn model_data<'b, P: ?Sized>(
    ctx: &'b Context<'_, P>,
    frame: &'b Frame,
    lin: &'b Linearization,
    radius: f64,
    penalty: f64,
) -> ModelData<'b> {
    ModelData {
        lin,
        scale: &ctx.scale,
        radius,
        step_lower: &frame.step_lower,
        step_upper: &frame.step_upper,
        curvature: &frame.curvature,
        penalty,
        objective_scale: ctx.objective_scale,
    }
}

impl<'a, P: Smooth + ?Sized> Run<'a, P> {
    fn new(
        problem: &'a P,
        shape: &'a Shape,
        x0: &[f64],
        settings: &'a Settings,
    ) -> Result<Self, Error> {
        let mut lin = Linearization::for_problem(problem);
        problem.linearize(x0, &mut lin);
        shape.check(&lin)?;
        let values = Values::of(&lin, &shape.term_dims);
        if !values.is_finite() {
            return Err(Error::InvalidProblem(
                "the linearisation at x0 is not finite".into(),
            ));
        }
        let objective_scale = if values.objective > 0.0 {
            values.objective
        } else {
            1.0
        };
        let ctx = Context {
            problem,
            shape,
            settings,
            scale: variable_scales(problem.lower(), problem.upper(), x0),
            objective_scale,
        };
        let hessian = DiagonalHessian::new(shape.n, MAX_CURVATURE * objective_scale);
        let radius = settings.trust_radius_initial;
        let mut frame = Frame::new(shape.n);
        frame.prepare(problem, x0, &ctx.scale, radius);
        frame.set_curvature(&hessian, settings.proximal_weight * objective_scale);
        let data = model_data(&ctx, &frame, &lin, radius, settings.penalty);
        let subproblem = Subproblem::new(shape, &data, settings)?;
        Ok(Run {
            ctx,
            frame,
            subproblem,
            hessian,
            best: (x0.to_vec(), values),
            start: values,
            current: Point {
                x: x0.to_vec(),
                lin,
                values,
            },
            radius,
            penalty: settings.penalty,
            failures: 0,
            linearizations: 1,
            iterations: 0,
            subproblem_solve_s: 0.0,
        })
    }

    /// Runs iterations until a termination test fires.
    fn iterate<O: Observer<IterationRecord>>(&mut self, observer: &mut O) -> Result<Status, Error> {
        for k in 0..self.ctx.settings.max_iterations {
            let (record, status) = self.iteration(k)?;
            observer.observe(k, &record);
            self.iterations += 1;
            self.subproblem_solve_s += record.subproblem_time_s;
            if let Some(status) = status {
                return Ok(status);
            }
        }
        Ok(Status::MaxIterations)
    }

    /// One subproblem and, unless it failed or a stationarity test fires,
    /// one trial point.
    fn iteration(&mut self, k: usize) -> Result<(IterationRecord, Option<Status>), Error> {
        let radius = self.radius;
        let solution = self.solve_subproblem()?;
        if !solution.usable {
            let status = self.on_failure();
            return Ok((
                self.record(k, radius, Decision::untried(), &solution),
                status,
            ));
        }
        self.failures = 0;
        let step = self.model_step(solution);
        let settings = self.ctx.settings;
        let tolerance = settings.optimality_tolerance * (1.0 + self.current.values.objective.abs());
        let stationary = !step.binding
            && (step.predicted <= tolerance
                || inf_norm(&step.solution.step) <= settings.step_tolerance);
        let (decision, status) = if stationary {
            (Decision::untried(), self.on_model_stationary(&step))
        } else {
            let decision = self.try_step(&step)?;
            self.adapt_penalty(&step);
            (
                decision,
                (self.radius < settings.trust_radius_min).then_some(Status::Stalled),
            )
        };
        Ok((self.record(k, radius, decision, &step.solution), status))
    }

    /// Solves the subproblem at the current point.
    fn solve_subproblem(&mut self) -> Result<SubproblemSolution, Error> {
        let ctx = &self.ctx;
        self.frame
            .prepare(ctx.problem, &self.current.x, &ctx.scale, self.radius);
        self.frame.set_curvature(
            &self.hessian,
            ctx.settings.proximal_weight * ctx.objective_scale,
        );
        let data = model_data(
            ctx,
            &self.frame,
            &self.current.lin,
            self.radius,
            self.penalty,
        );
        self.subproblem.solve(&data)
    }

    /// The step of a usable solution and its predicted merit reduction.
    fn model_step(&self, solution: SubproblemSolution) -> Step {
        let d: Vec<f64> = solution
            .step
            .iter()
            .zip(&self.ctx.scale)
            .map(|(z, s)| z * s)
            .collect();
        let curvature: f64 = solution
            .step
            .iter()
            .zip(self.hessian.diagonal())
            .map(|(z, h)| 0.5 * h * z * z)
            .sum();
        let model = model_merit(&self.current.lin, self.ctx.shape, &d, self.penalty);
        let predicted = self.current.values.merit(self.penalty) - model - curvature;
        let binding = self.frame.binding(&solution.step, self.radius);
        let model_violation = model_max_violation(&self.current.lin, self.ctx.shape, &d);
        let curvature_residual = solution
            .step
            .iter()
            .zip(self.hessian.diagonal())
            .fold(0.0_f64, |m, (z, h)| m.max((h * z).abs()));
        Step {
            solution,
            d,
            predicted,
            binding,
            model_violation,
            curvature_residual,
        }
    }

    /// A failed Clarabel solve shrinks the trust region; repeated failures
    /// end the solve.
    fn on_failure(&mut self) -> Option<Status> {
        self.failures += 1;
        let (radius, end) = self.ctx.settings.after_failure(self.failures, self.radius);
        self.radius = radius;
        end
    }

    /// The model predicts no progress. That proves stationarity only if its
    /// curvature is not what holds the step back: the residual `‖D z‖∞` is
    /// the Lagrangian gradient the step leaves unexplained. If it is large
    /// the quasi-Newton diagonal is stale (large entries freeze their
    /// variables, and a frozen variable never yields the secant pair that
    /// would correct it), so it is forgotten and the model tried again.
    fn on_model_stationary(&mut self, step: &Step) -> Option<Status> {
        let tolerance =
            self.ctx.settings.stationarity_tolerance * (1.0 + self.current.values.objective.abs());
        if step.curvature_residual > tolerance && !self.hessian.is_zero() {
            self.hessian.reset();
            None
        } else {
            self.on_stationary()
        }
    }

    /// The model cannot improve the current point: converged if it is
    /// feasible; otherwise raise the penalty, or stall at its limit (a
    /// stationary point of the violation).
    fn on_stationary(&mut self) -> Option<Status> {
        let violation = self.current.values.max_violation;
        self.ctx
            .settings
            .after_stationary(violation, &mut self.penalty)
    }

    /// Evaluates the trial point (and, if it fails, a second-order
    /// correction), accepts or rejects it and updates the trust radius and
    /// curvature.
    fn try_step(&mut self, step: &Step) -> Result<Decision, Error> {
        let settings = self.ctx.settings;
        let trial = self.linearize_trial(&step.d)?;
        self.consider_best(&trial);
        let mut ratio = self.ratio(&trial, step.predicted);
        let elastic = step.model_violation > settings.feasibility_tolerance;
        if settings.quasi_newton && trial.values.is_finite() && !elastic {
            self.update_curvature(&trial, &step.solution);
        }
        let mut chosen = trial;
        let mut correction = None;
        let worth_correcting = chosen.values.is_finite() && step.predicted > 0.0;
        if ratio < settings.ratio_reject && worth_correcting && settings.second_order_correction {
            let (solution, corrected) = self.correct(&chosen)?;
            if let Some(point) = corrected {
                self.consider_best(&point);
                let corrected_ratio = self.ratio(&point, step.predicted);
                if corrected_ratio >= settings.ratio_reject {
                    (chosen, ratio) = (point, corrected_ratio);
                }
            }
            correction = Some(solution);
        }
        let accepted = ratio >= settings.ratio_reject;
        self.radius = self.next_radius(ratio, inf_norm(&step.solution.step), step.binding);
        if accepted {
            self.current = chosen;
        }
        Ok(Decision {
            accepted,
            ratio,
            correction,
        })
    }

    /// Actual over predicted merit reduction; `−∞` for a non-finite point or
    /// a non-positive prediction.
    fn ratio(&self, point: &Point, predicted: f64) -> f64 {
        if point.values.is_finite() && predicted > 0.0 {
            (self.current.values.merit(self.penalty) - point.values.merit(self.penalty)) / predicted
        } else {
            f64::NEG_INFINITY
        }
    }

    /// Second-order correction (Fletcher): re-solves the subproblem at the
    /// current point with term and constraint values shifted so that the
    /// model reproduces the true values at the rejected trial point, which
    /// removes the curvature error that makes the exact-penalty merit reject
    /// good steps (the Maratos effect). Returns the solve and, if usable,
    /// the linearised corrected point.
    fn correct(&mut self, trial: &Point) -> Result<(SubproblemSolution, Option<Point>), Error> {
        let d: Vec<f64> = trial
            .x
            .iter()
            .zip(&self.current.x)
            .map(|(t, x)| t - x)
            .collect();
        let lin = corrected_linearization(&self.current.lin, &trial.lin, self.ctx.shape, &d);
        let data = model_data(&self.ctx, &self.frame, &lin, self.radius, self.penalty);
        let solution = self.subproblem.solve(&data)?;
        if !solution.usable {
            return Ok((solution, None));
        }
        let d: Vec<f64> = solution
            .step
            .iter()
            .zip(&self.ctx.scale)
            .map(|(z, s)| z * s)
            .collect();
        let point = self.linearize_trial(&d)?;
        Ok((solution, Some(point)))
    }

    /// `x + d`, clipped into the smooth region, and its linearisation.
    fn linearize_trial(&mut self, d: &[f64]) -> Result<Point, Error> {
        let frame = &self.frame;
        let x: Vec<f64> = self
            .current
            .x
            .iter()
            .zip(d)
            .zip(frame.region_lower.iter().zip(&frame.region_upper))
            .map(|((x, d), (lo, hi))| (x + d).clamp(*lo, *hi))
            .collect();
        let mut lin = Linearization::for_problem(self.ctx.problem);
        self.ctx.problem.linearize(&x, &mut lin);
        self.linearizations += 1;
        self.ctx.shape.check(&lin)?;
        let values = Values::of(&lin, &self.ctx.shape.term_dims);
        Ok(Point { x, lin, values })
    }

    fn consider_best(&mut self, point: &Point) {
        let tolerance = self.ctx.settings.feasibility_tolerance;
        if point.values.compare(&self.best.1, tolerance) == Ordering::Less {
            self.best = (point.x.clone(), point.values);
        }
    }

    /// Secant update from the current point to `trial` with the
    /// subproblem's multipliers.
    fn update_curvature(&mut self, trial: &Point, solution: &SubproblemSolution) {
        let shape = self.ctx.shape;
        let (eta, nu) = (&solution.term_multipliers, &solution.constraint_multipliers);
        let mut before = vec![0.0; shape.n];
        let mut after = vec![0.0; shape.n];
        lagrangian_gradient(&self.current.lin, shape, eta, nu, &mut before);
        lagrangian_gradient(&trial.lin, shape, eta, nu, &mut after);
        let scale = &self.ctx.scale;
        let s: Vec<f64> = (0..shape.n)
            .map(|j| (trial.x[j] - self.current.x[j]) / scale[j])
            .collect();
        let y: Vec<f64> = (0..shape.n)
            .map(|j| (after[j] - before[j]) * scale[j])
            .collect();
        self.hessian.update(&s, &y);
    }

    fn next_radius(&self, ratio: f64, taken: f64, binding: bool) -> f64 {
        self.ctx
            .settings
            .next_radius(self.radius, ratio, taken, binding)
    }

    /// Raises μ when the model leaves a constraint violated although the
    /// trust region does not bind: the penalty, not the step length, chose
    /// the violation.
    fn adapt_penalty(&mut self, step: &Step) {
        let s = self.ctx.settings;
        if step.model_violation > s.feasibility_tolerance && !step.binding {
            self.penalty = (self.penalty * s.penalty_growth).min(s.penalty_max);
        }
    }

    fn record(
        &self,
        k: usize,
        radius: f64,
        decision: Decision,
        solution: &SubproblemSolution,
    ) -> IterationRecord {
        let correction = decision.correction.as_ref();
        IterationRecord {
            iteration: k,
            objective: self.current.values.objective,
            max_violation: self.current.values.max_violation,
            trust_radius: radius,
            penalty: self.penalty,
            accepted: decision.accepted,
            ratio: decision.ratio,
            subproblem_status: solution.status.clone(),
            subproblem_iterations: solution.iterations + correction.map_or(0, |c| c.iterations),
            subproblem_time_s: solution.time_s + correction.map_or(0.0, |c| c.time_s),
            correction_status: correction.map(|c| c.status.clone()),
            backtracks: 0,
            corrections: usize::from(correction.is_some()),
        }
    }

    fn finish(self, status: Status, setup_time_s: f64, solve_time_s: f64) -> Outcome {
        let (x, values) = self.best;
        let evaluation = self.ctx.problem.evaluate(&x);
        Outcome {
            solution: Solution {
                x,
                evaluation,
                status,
                iterations: self.iterations,
                evaluations: self.linearizations + 1,
            },
            objective: values.objective,
            max_violation: values.max_violation,
            start_objective: self.start.objective,
            start_max_violation: self.start.max_violation,
            setup_time_s,
            solve_time_s,
            // Only Clarabel's own solve times are known apart here; the set-up
            // time mixes the first linearisation and Clarabel's set-up.
            timing: crate::Timing {
                subproblem_solve_s: self.subproblem_solve_s,
                total_s: setup_time_s + solve_time_s,
                ..Default::default()
            },
        }
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}
