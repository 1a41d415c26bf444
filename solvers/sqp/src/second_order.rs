//! The second-order, sparse SQP on a lifted problem ([`nlp::Lifted`]).
//!
//! Every iterate sits on the lifting (`e = 0`: the auxiliary variables are
//! the problem's own simulation of `x`), so it is a point of the problem
//! and is judged by value. At the iterate the problem gives its sparse
//! model and the block Hessian of the Lagrangian at the multipliers of the
//! last subproblem; each block is convexified and the subproblem of
//! [`crate::lifted_qp`] is solved on every row near its bound (the others
//! checked against the step). Restricted to
//! `e = 0`, that subproblem is the exact-Hessian SQP step of the
//! condensed problem, found without forming the condensed Hessian; the
//! block structure is what keeps it cheap.
//!
//! Globalisation is the trust region of the first-order solver: the ratio
//! of the actual to the predicted reduction of the ℓ∞ exact penalty
//! `φ = J + μ max(0, max_i c_i)`, the model including the quadratic term.
//! A rejected step gets a second-order correction (the step's subproblem
//! with its values shifted, re-solved on the step's Clarabel solver:
//! [`Settings::correction_keeps_solver`]; a full step accepted with a
//! ratio below [`Settings::correction_below_ratio`] gets one too; one
//! rejected below [`Settings::correction_ratio_floor`] does not), then,
//! if still rejected, is tried at fractions of its length judged by value
//! ([`Settings::backtracking_steps`]): a model exact up to a kink inside
//! the step passes there, where no correction helps. The best point seen
//! (violation beyond the feasibility tolerance first, then objective) is
//! returned, so the solve never ends worse than it started.

use crate::frame::variable_scales;
use crate::lifted_qp::{
    convexify, quadratic_form, solve_qp, solve_qp_kept, Hint, KeptSolver, QpData, QpSolution,
};
use crate::model::{norm, term_ranges, Values};
use crate::settings::INEXACT_FORCING;
use crate::{IterationRecord, Outcome, Settings, Timing};
use nlp::Status;
use nlp::{Error, HessianBlock, Lifted, Multipliers, Observer, RowValues, Solution, SparseModel};
use std::borrow::Cow;
use std::cmp::Ordering;
use std::time::Instant;

/// How far past an edge of the smooth region a step that ends on it is
/// pushed, relative to `max(1, |x_j|)`.
const CROSSING: f64 = 1e-8;

/// A step-limit multiplier above this, relative to the objective scale,
/// means the limit holds the step back.
const DUAL_ACTIVE: f64 = 1e-6;

/// A step within this fraction of the trust radius of its limit is on it
/// (interior-point solutions stop just short of their bounds).
const EDGE: f64 = 1e-6;

/// Kink crossings in a row that may leave the best point unimproved.
const MAX_CROSSINGS: usize = 8;

/// Where the decision variables may go in one subproblem.
struct Limits {
    /// Bounds intersected with the smooth region of the current point.
    region_lower: Vec<f64>,
    region_upper: Vec<f64>,
    /// Scaled step limits: the region cut by the trust radius.
    step_lower: Vec<f64>,
    step_upper: Vec<f64>,
}

/// Refines `x0` by the second-order SQP; see the module docs.
///
/// Returns `Err` only for misuse: invalid settings, an `x0` of the wrong
/// length, non-finite or outside the bounds, or a model that is not finite
/// at `x0`.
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
/// /// No auxiliary variables and linear rows: a lifting with no defects
/// /// and a zero Hessian.
/// impl nlp::Lifted for Projection {
///     fn term_dims(&self) -> &[usize] {
///         &[2]
///     }
///     fn model(&self, x: &[f64], _: Option<&nlp::Multipliers>, out: &mut nlp::SparseModel) {
///         *out = nlp::SparseModel::default();
///         out.terms = vec![x[0] - 2.0, x[1] - 1.0];
///         out.terms_jacobian.push(0, 0, 1.0);
///         out.terms_jacobian.push(1, 1, 1.0);
///         out.inequalities = vec![x[0] + x[1] - 1.0];
///         out.inequalities_jacobian.push(0, 0, 1.0);
///         out.inequalities_jacobian.push(0, 1, 1.0);
///     }
///     fn values(&self, x: &[f64], out: &mut nlp::RowValues) {
///         out.terms = vec![x[0] - 2.0, x[1] - 1.0];
///         out.inequalities = vec![x[0] + x[1] - 1.0];
///     }
/// }
///
/// let settings = sqp::Settings::default();
/// let start = [-1.0, -1.0];
/// let outcome = sqp::solve_lifted(&Projection, &start, &settings, &mut nlp::NoObserver).unwrap();
/// let x = &outcome.solution.x;
/// assert!((x[0] - 1.0).abs() < 1e-4 && x[1].abs() < 1e-4, "{x:?}");
/// ```
pub fn solve_lifted<P, O>(
    problem: &P,
    x0: &[f64],
    settings: &Settings,
    observer: &mut O,
) -> Result<Outcome, Error>
where
    P: Lifted + ?Sized,
    O: Observer<IterationRecord>,
{
    settings.validate()?;
    crate::solver::check_start_box(problem, x0)?;
    let clock = Instant::now();
    let mut run = Run::new(problem, x0, settings)?;
    let setup_time_s = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let status = run.iterate(observer)?;
    let solve_time_s = clock.elapsed().as_secs_f64();
    Ok(run.finish(status, setup_time_s, solve_time_s))
}

/// Objective and violation of a point from its rows.
fn values_of(terms: &[f64], inequalities: &[f64], dims: &[usize]) -> Values {
    let objective = term_ranges(dims)
        .map(|r| norm(&terms[r]))
        .fold(f64::NEG_INFINITY, f64::max);
    let mut max_violation = 0.0_f64;
    let mut violation_sum = 0.0;
    for &c in inequalities {
        max_violation = max_violation.max(c);
        violation_sum += c.max(0.0);
    }
    if inequalities.iter().any(|c| c.is_nan()) {
        max_violation = f64::NAN;
    }
    Values {
        objective,
        max_violation,
        violation_sum,
    }
}

/// `values ← true − M d`: model constants that reproduce `true` at `d`.
fn shift(values: &mut [f64], truth: &[f64], jacobian: &nlp::Triplets, d: &[f64]) {
    values.copy_from_slice(truth);
    let mut md = vec![0.0; values.len()];
    jacobian.multiply_add(d, &mut md);
    for (v, m) in values.iter_mut().zip(md) {
        *v -= m;
    }
}

/// A repeated correction must lower the trial's violation below this
/// share of the last one's (IPOPT's `kappa_soc`).
const CORRECTION_PROGRESS: f64 = 0.99;

/// The parts of [`QpData`] that the correction reuses, owned.
struct OwnedQpData {
    dim: usize,
    scale: Vec<f64>,
    step_lower: Vec<f64>,
    step_upper: Vec<f64>,
    proximal: f64,
    penalty: f64,
}

impl OwnedQpData {
    fn borrow<'a>(&'a self, hessian: &'a [HessianBlock], dims: &'a [usize]) -> QpData<'a> {
        QpData {
            dim: self.dim,
            scale: &self.scale,
            step_lower: &self.step_lower,
            step_upper: &self.step_upper,
            hessian,
            proximal: self.proximal,
            penalty: self.penalty,
            term_dims: dims,
        }
    }
}

fn data_owned(data: &QpData<'_>) -> OwnedQpData {
    OwnedQpData {
        dim: data.dim,
        scale: data.scale.to_vec(),
        step_lower: data.step_lower.to_vec(),
        step_upper: data.step_upper.to_vec(),
        proximal: data.proximal,
        penalty: data.penalty,
    }
}

/// Whether the subproblem's elastic slack is priced at the penalty: its
/// inequality multipliers sum to `μ` (within [`PRICED`]), as they must
/// when the slack is positive (the slack's cost `μ` is the sum of the
/// multipliers of the rows it relaxes, plus its own bound's multiplier,
/// zero when it is positive). A slack above the feasibility tolerance
/// with multipliers well below `μ` is the interior-point solve's
/// inaccuracy, not a sign that `μ` is too small; growing `μ` on it
/// makes the merit reject steps for violations of 10⁻⁵ (the benchmark's
/// README, "The penalty grows only when its slack is priced").
fn penalty_priced(qp: &QpSolution, penalty: f64) -> bool {
    qp.multipliers.inequalities.iter().sum::<f64>() >= PRICED * penalty
}

/// The share of the penalty the multipliers of a priced slack reach.
const PRICED: f64 = 0.99;

/// The iterates of the last `window` iterations and the one before them
/// (`window + 1` values, oldest first); `None` for a window of 0 (a test
/// turned off) or before that many iterations.
fn last_window(progress: &[Values], window: usize) -> Option<&[Values]> {
    (window > 0 && progress.len() > window).then(|| &progress[progress.len() - 1 - window..])
}

/// ℓ∞ exact-penalty merit.
fn merit(v: &Values, penalty: f64) -> f64 {
    v.objective + penalty * v.max_violation
}

/// The current iterate with its model.
struct Point {
    x: Vec<f64>,
    model: SparseModel,
    values: Values,
    /// Convexified Hessian blocks of the model.
    hessian: Vec<HessianBlock>,
}

/// Mutable state of one solve.
struct Run<'a, P: ?Sized> {
    problem: &'a P,
    settings: &'a Settings,
    dims: Vec<usize>,
    scale_x: Vec<f64>,
    objective_scale: f64,
    current: Point,
    best: (Vec<f64>, Values),
    start: Values,
    radius: f64,
    penalty: f64,
    failures: usize,
    crossings: usize,
    models: usize,
    evaluations: usize,
    timing: Timing,
    /// Iterations done (each reported to the observer).
    iterations: usize,
    /// The last subproblem's lifted step and inequality multipliers: the
    /// row screen's hint.
    last_step: Option<Vec<f64>>,
    last_multipliers: Vec<f64>,
    /// Steps accepted since the last rejection or failure
    /// (`Settings::regrow_delay`).
    accepted_since_rejection: usize,
    /// The last subproblem's predicted merit reduction (∞ before the
    /// first): [`Settings::subproblem_tolerance_far`]'s progress.
    last_predicted: f64,
    /// Set once an inexact subproblem's step has looked stationary: every
    /// later subproblem is solved to `Settings::subproblem_tolerance`.
    exact: bool,
    /// The last iteration's Clarabel solver, refilled by the next one's
    /// subproblem when its rows and sparsity match
    /// ([`Settings::subproblem_reuse`]).
    spare: Option<KeptSolver>,
}

impl<'a, P: Lifted + ?Sized> Run<'a, P> {
    fn new(problem: &'a P, x0: &[f64], settings: &'a Settings) -> Result<Self, Error> {
        let dims = problem.term_dims().to_vec();
        if dims.is_empty() || dims.contains(&0) {
            return Err(Error::InvalidProblem(
                "the objective needs at least one non-empty term".into(),
            ));
        }
        let mut timing = Timing::default();
        let current = point_at(problem, x0, None, &dims, &mut timing);
        if !current.values.is_finite() {
            return Err(Error::InvalidProblem(
                "the model at x0 is not finite".into(),
            ));
        }
        let objective_scale = if current.values.objective > 0.0 {
            current.values.objective
        } else {
            1.0
        };
        Ok(Run {
            problem,
            settings,
            scale_x: variable_scales(problem.lower(), problem.upper(), x0),
            objective_scale,
            best: (x0.to_vec(), current.values),
            start: current.values,
            current,
            dims,
            radius: settings.trust_radius_initial,
            penalty: settings.penalty,
            failures: 0,
            crossings: 0,
            models: 1,
            evaluations: 0,
            timing,
            iterations: 0,
            last_step: None,
            last_multipliers: Vec::new(),
            accepted_since_rejection: usize::MAX,
            last_predicted: f64::INFINITY,
            exact: false,
            spare: None,
        })
    }

    fn iterate<O: Observer<IterationRecord>>(&mut self, observer: &mut O) -> Result<Status, Error> {
        let mut progress = Vec::with_capacity(self.settings.max_iterations);
        for k in 0..self.settings.max_iterations {
            if self.on_target() {
                return Ok(Status::Converged);
            }
            if k == 0 && self.settings.start_multipliers {
                self.model_start_with_multipliers()?;
            }
            let (record, status) = self.iteration(k)?;
            observer.observe(k, &record);
            self.iterations += 1;
            if let Some(status) = status {
                return Ok(status);
            }
            progress.push(self.current.values);
            if self.stalled(&progress) || self.stalled_infeasible(&progress) {
                return Ok(Status::Stalled);
            }
        }
        Ok(Status::MaxIterations)
    }

    /// The best point is feasible and at or below `objective_target`.
    fn on_target(&self) -> bool {
        let (_, best) = &self.best;
        self.settings.objective_target.is_some_and(|target| {
            best.max_violation <= self.settings.feasibility_tolerance && best.objective <= target
        })
    }

    /// The iterate's merit (at today's penalty) has not improved by the
    /// stall tolerance over the last `stall_iterations` iterations.
    fn stalled(&self, progress: &[Values]) -> bool {
        let s = self.settings;
        last_window(progress, s.stall_iterations).is_some_and(|recent| {
            let (then, now) = (recent[0], recent[recent.len() - 1]);
            let gain = merit(&then, self.penalty) - merit(&now, self.penalty);
            gain <= s.stall_tolerance * (1.0 + now.objective.abs())
        })
    }

    /// The iterate stayed infeasible over the last
    /// `infeasible_stall_iterations` iterations and its largest violation
    /// fell by less than `infeasible_stall_fraction` of itself.
    fn stalled_infeasible(&self, progress: &[Values]) -> bool {
        let s = self.settings;
        last_window(progress, s.infeasible_stall_iterations).is_some_and(|recent| {
            let infeasible = recent
                .iter()
                .all(|v| v.max_violation > s.feasibility_tolerance);
            let (then, now) = (
                recent[0].max_violation,
                recent[recent.len() - 1].max_violation,
            );
            infeasible && then - now <= s.infeasible_stall_fraction * then
        })
    }

    /// Scales of the lifted columns: the decision variables' ranges, then
    /// `max(1, |y_j|)` for the auxiliary variables.
    fn scales(&self) -> Vec<f64> {
        let mut scale = self.scale_x.clone();
        scale.extend(self.current.model.aux.iter().map(|y| y.abs().max(1.0)));
        scale
    }

    /// The row screen's hint before any step: the trust box's corner in the
    /// decision variables, none in the auxiliary ones.
    fn trust_box_step(&self) -> Vec<f64> {
        let mut step: Vec<f64> = self.scale_x.iter().map(|s| s * self.radius).collect();
        step.resize(self.current.model.columns(self.problem.dim()), 0.0);
        step
    }

    /// Step limits of the decision variables in scaled units.
    fn step_limits(&self) -> Limits {
        let n = self.problem.dim();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        self.problem
            .smooth_region(&self.current.x, &mut lo, &mut hi);
        let (l, u) = (self.problem.lower(), self.problem.upper());
        let x = &self.current.x;
        let mut step_lower = vec![0.0; n];
        let mut step_upper = vec![0.0; n];
        for j in 0..n {
            lo[j] = lo[j].max(l[j]).min(x[j]);
            hi[j] = hi[j].min(u[j]).max(x[j]);
            step_lower[j] = ((lo[j] - x[j]) / self.scale_x[j]).max(-self.radius);
            step_upper[j] = ((hi[j] - x[j]) / self.scale_x[j]).min(self.radius);
        }
        Limits {
            region_lower: lo,
            region_upper: hi,
            step_lower,
            step_upper,
        }
    }

    /// The subproblem's data at the current point.
    fn qp_data<'b>(&'b self, scale: &'b [f64], limits: &'b Limits) -> QpData<'b> {
        QpData {
            dim: self.problem.dim(),
            scale,
            step_lower: &limits.step_lower,
            step_upper: &limits.step_upper,
            hessian: &self.current.hessian,
            proximal: self.settings.proximal_weight * self.objective_scale,
            penalty: self.penalty,
            term_dims: &self.dims,
        }
    }

    /// [`Settings::start_multipliers`]: models the start again with the
    /// multipliers of the subproblem solved on its curvature-free model;
    /// that subproblem's step becomes the row screen's hint. Nothing
    /// changes when the subproblem fails.
    fn model_start_with_multipliers(&mut self) -> Result<(), Error> {
        let scale = self.scales();
        let limits = self.step_limits();
        let hint_step = self.trust_box_step();
        let hint = Hint {
            step: &hint_step,
            multipliers: &[],
        };
        let qp = solve_qp(
            &self.current.model,
            &self.qp_data(&scale, &limits),
            self.settings,
            &hint,
        )?;
        self.timing.subproblem_setup_s += qp.setup_time_s;
        self.timing.subproblem_set_ups += qp.set_ups;
        self.timing.subproblem_solve_s += qp.solve_time_s;
        if qp.usable {
            self.last_step = Some(qp.z.iter().zip(&scale).map(|(z, s)| z * s).collect());
            self.last_multipliers
                .clone_from(&qp.multipliers.inequalities);
            let x = self.current.x.clone();
            self.move_to(&x, &qp.multipliers);
        }
        Ok(())
    }

    fn iteration(&mut self, k: usize) -> Result<(IterationRecord, Option<Status>), Error> {
        let radius = self.radius;
        let spare = self.spare.take().filter(|_| self.settings.subproblem_reuse);
        let scale = self.scales();
        let limits = self.step_limits();
        let (step_lower, step_upper) = (&limits.step_lower, &limits.step_upper);
        let data = self.qp_data(&scale, &limits);
        let first_step;
        let step = match &self.last_step {
            Some(step) => step.as_slice(),
            None => {
                first_step = self.trust_box_step();
                &first_step
            }
        };
        let hint = Hint {
            step,
            multipliers: &self.last_multipliers,
        };
        let settings = self.subproblem_settings();
        let (qp, kept) = solve_qp_kept(&self.current.model, &data, &settings, &hint, spare)?;
        let mut kept = Some(kept);
        let data = data_owned(&data);
        self.timing.subproblem_setup_s += qp.setup_time_s;
        self.timing.subproblem_set_ups += qp.set_ups;
        self.timing.subproblem_solve_s += qp.solve_time_s;
        if !qp.usable {
            let status = self.on_failure();
            return Ok((self.record(k, radius, false, f64::NAN, &qp), status));
        }
        self.failures = 0;
        let d: Vec<f64> = qp.z.iter().zip(&scale).map(|(z, s)| z * s).collect();
        self.last_step = Some(d.clone());
        self.last_multipliers
            .clone_from(&qp.multipliers.inequalities);
        let predicted = self.predicted_reduction(&d);
        self.last_predicted = predicted.max(0.0);
        let n = self.problem.dim();
        let binding = (0..n).any(|j| {
            (qp.z[j] >= 0.999 * radius && step_upper[j] >= radius)
                || (qp.z[j] <= -0.999 * radius && step_lower[j] <= -radius)
        });
        let step_norm = qp.z[..n].iter().fold(0.0_f64, |m, z| m.max(z.abs()));
        let tolerance =
            self.settings.optimality_tolerance * (1.0 + self.current.values.objective.abs());
        let (x, crossing) = self.trial_point(&d, &limits, &qp);
        let stationary =
            !binding && (predicted <= tolerance || step_norm <= self.settings.step_tolerance);
        if stationary {
            self.spare = kept.take();
            if settings.subproblem_tolerance > self.settings.subproblem_tolerance {
                return self.again_exactly(k, &qp);
            }
            if !crossing {
                let status = self.on_stationary();
                return Ok((self.record(k, radius, false, f64::NAN, &qp), status));
            }
            return Ok((self.cross_kink(k, radius, x, &qp), None));
        }
        let (x, ratio, rows) = self.judge(x, predicted);
        let mut trial = Trial {
            x,
            ratio,
            taken: step_norm,
            backtracks: 0,
            shortened: false,
        };
        let correction = if self.settings.halvings_first {
            self.try_halvings(&d, &limits, &mut trial);
            self.try_correction(&rows, &d, &data, predicted, &mut trial, &mut kept)?
        } else {
            let correction =
                self.try_correction(&rows, &d, &data, predicted, &mut trial, &mut kept)?;
            self.try_halvings(&d, &limits, &mut trial);
            correction
        };
        self.spare = kept.take();
        if trial.ratio < self.settings.ratio_reject && self.settings.shrink_past_backtracks {
            trial.taken = step_norm * self.settings.shrink_factor.powi(trial.backtracks as i32);
        }
        let Trial {
            x,
            ratio,
            taken,
            backtracks,
            shortened,
        } = trial;
        let accepted = ratio >= self.settings.ratio_reject;
        // A shortened step is the first success after the full step's rejection.
        self.accepted_since_rejection = match (accepted, shortened) {
            (false, _) => 0,
            (true, true) => 1,
            (true, false) => self.accepted_since_rejection.saturating_add(1),
        };
        self.radius = self.next_radius(ratio, taken, binding);
        let margin = self.settings.row_margin;
        let slack = qp.sigma > self.settings.feasibility_tolerance + margin;
        if slack && !binding && penalty_priced(&qp, self.penalty) {
            self.penalty =
                (self.penalty * self.settings.penalty_growth).min(self.settings.penalty_max);
        }
        if accepted {
            self.move_to(&x, &qp.multipliers);
        }
        let status = (self.radius < self.settings.trust_radius_min).then_some(Status::Stalled);
        let first = self.record(k, radius, accepted, ratio, &qp);
        let record = IterationRecord {
            subproblem_iterations: first.subproblem_iterations + correction.iterations,
            subproblem_time_s: first.subproblem_time_s + correction.time_s,
            correction_status: correction.status,
            corrections: correction.rounds,
            backtracks,
            ..first
        };
        Ok((record, status))
    }

    /// The settings of this iteration's subproblem: its tolerance by
    /// [`Settings::subproblem_tolerance_far`].
    fn subproblem_settings(&self) -> Cow<'a, Settings> {
        let (tight, far) = (
            self.settings.subproblem_tolerance,
            self.settings.subproblem_tolerance_far,
        );
        if far <= tight || self.exact {
            return Cow::Borrowed(self.settings);
        }
        let progress = self.last_predicted / (1.0 + self.current.values.objective.abs());
        let mut settings = self.settings.clone();
        settings.subproblem_tolerance = (INEXACT_FORCING * progress).clamp(tight, far);
        Cow::Owned(settings)
    }

    /// Iteration `k` again with its subproblem, and every later one,
    /// solved to [`Settings::subproblem_tolerance`], after the inexact `qp`
    /// gave a step that looks stationary; its record counts both solves.
    fn again_exactly(
        &mut self,
        k: usize,
        qp: &QpSolution,
    ) -> Result<(IterationRecord, Option<Status>), Error> {
        self.exact = true;
        let (mut record, status) = self.iteration(k)?;
        record.subproblem_iterations += qp.iterations;
        record.subproblem_time_s += qp.setup_time_s + qp.solve_time_s;
        Ok((record, status))
    }

    /// A rejected `trial` (or a full step accepted below
    /// [`Settings::correction_below_ratio`]) replaced by its second-order
    /// correction when that passes the ratio test with a higher ratio; what
    /// the correction cost.
    fn try_correction(
        &mut self,
        rows: &RowValues,
        d: &[f64],
        data: &OwnedQpData,
        predicted: f64,
        trial: &mut Trial,
        kept: &mut Option<KeptSolver>,
    ) -> Result<Correction, Error> {
        // The correction is the full step's: a shortened step that passed
        // keeps its length and its radius.
        let threshold = if trial.shortened {
            self.settings.ratio_reject
        } else {
            self.settings.correction_ratio()
        };
        let hopeless = trial.ratio < self.settings.correction_ratio_floor;
        if trial.ratio >= threshold || !self.settings.second_order_correction || hopeless {
            return Ok(Correction::default());
        }
        let mut correction = self.correct(rows, d, data, predicted, kept)?;
        if let Some((corrected, corrected_ratio)) = correction.point.take() {
            if corrected_ratio >= self.settings.ratio_reject && corrected_ratio > trial.ratio {
                (trial.x, trial.ratio) = (corrected, corrected_ratio);
            }
        }
        Ok(correction)
    }

    /// A rejected `trial` replaced by the first halving of `d` that passes
    /// the ratio test ([`Self::backtrack`]), the radius shrunk to it.
    fn try_halvings(&mut self, d: &[f64], limits: &Limits, trial: &mut Trial) {
        if trial.ratio >= self.settings.ratio_reject {
            return;
        }
        let (shorter, backtracks) = self.backtrack(d, limits);
        trial.backtracks = backtracks;
        if let Some((x, ratio, factor)) = shorter {
            (trial.x, trial.ratio, trial.shortened) = (x, ratio, true);
            trial.taken *= factor;
            self.radius *= factor;
        }
    }

    /// `x + d` clipped into the smooth region. A component held at an edge
    /// of the region inside the global box (its step limit there active,
    /// with a positive multiplier) is pushed just across it, by [`CROSSING`]
    /// relative: the region's edges are kinks of the problem, and the
    /// model at an edge is the one of the side it came from, which would
    /// keep the iterate there.
    /// Also says whether some component was pushed across an edge.
    fn trial_point(&self, d: &[f64], limits: &Limits, qp: &QpSolution) -> (Vec<f64>, bool) {
        let (l, u) = (self.problem.lower(), self.problem.upper());
        let threshold = DUAL_ACTIVE * self.objective_scale;
        let mut crossed = false;
        let x = (0..self.problem.dim())
            .map(|j| {
                let x = (self.current.x[j] + d[j])
                    .clamp(limits.region_lower[j], limits.region_upper[j]);
                let push = CROSSING * x.abs().max(1.0);
                let slack = EDGE * self.radius;
                let at_upper =
                    qp.z[j] >= limits.step_upper[j] - slack && limits.step_upper[j] < self.radius;
                let at_lower =
                    qp.z[j] <= limits.step_lower[j] + slack && limits.step_lower[j] > -self.radius;
                if at_upper && limits.region_upper[j] < u[j] && qp.upper_duals[j] > threshold {
                    crossed = true;
                    (limits.region_upper[j] + push).min(u[j])
                } else if at_lower && limits.region_lower[j] > l[j] && qp.lower_duals[j] > threshold
                {
                    crossed = true;
                    (limits.region_lower[j] - push).max(l[j])
                } else {
                    x
                }
            })
            .collect();
        (x, crossed)
    }

    /// The rejected lifted step `d` shortened by `shrink_factor`, up to
    /// `backtracking_steps` times, each judged by value against its own
    /// model prediction: the first that passes the ratio test, with its
    /// ratio and length factor, and the number of shortenings judged.
    fn backtrack(&mut self, d: &[f64], limits: &Limits) -> (Option<(Vec<f64>, f64, f64)>, usize) {
        let mut factor = 1.0;
        for tried in 1..=self.settings.backtracking_steps {
            let failed = factor;
            factor *= self.settings.shrink_factor;
            match self.judge_shortened(d, factor, limits) {
                None => return (None, tried - 1),
                Some((x, ratio)) if ratio >= self.settings.ratio_reject => {
                    let (best, bisected) = self.bisect((x, ratio, factor), failed, d, limits);
                    return (Some(best), tried + bisected);
                }
                Some(_) => {}
            }
        }
        (None, self.settings.backtracking_steps)
    }

    /// `d` shortened by `factor`, clipped into the smooth region and judged
    /// by value against its own model prediction; `None` when the model
    /// predicts no reduction for it.
    fn judge_shortened(
        &mut self,
        d: &[f64],
        factor: f64,
        limits: &Limits,
    ) -> Option<(Vec<f64>, f64)> {
        let short: Vec<f64> = d.iter().map(|v| factor * v).collect();
        let predicted = self.predicted_reduction(&short);
        if predicted.is_nan() || predicted <= 0.0 {
            return None;
        }
        let x = (0..self.problem.dim())
            .map(|j| {
                (self.current.x[j] + short[j]).clamp(limits.region_lower[j], limits.region_upper[j])
            })
            .collect();
        let (x, ratio, _) = self.judge(x, predicted);
        Some((x, ratio))
    }

    /// [`Settings::backtracking_bisections`]: the length between the
    /// passing copy `pass` and the failing factor `fail` bisected; the
    /// longest passing copy, and the number of copies judged.
    fn bisect(
        &mut self,
        mut pass: (Vec<f64>, f64, f64),
        mut fail: f64,
        d: &[f64],
        limits: &Limits,
    ) -> ((Vec<f64>, f64, f64), usize) {
        let mut judged = 0;
        for _ in 0..self.settings.backtracking_bisections {
            let middle = 0.5 * (pass.2 + fail);
            let trial = self.judge_shortened(d, middle, limits);
            judged += usize::from(trial.is_some());
            match trial {
                Some((x, ratio)) if ratio >= self.settings.ratio_reject => {
                    pass = (x, ratio, middle)
                }
                _ => fail = middle,
            }
        }
        (pass, judged)
    }

    /// The model is stationary on this side of a kink that holds the step
    /// back: move just across it, so that the next model is the far
    /// side's. The move is tiny, so it is taken whatever the merit says
    /// (the best point seen is kept apart), up to [`MAX_CROSSINGS`] times
    /// in a row without a better best point.
    fn cross_kink(
        &mut self,
        k: usize,
        radius: f64,
        x: Vec<f64>,
        qp: &QpSolution,
    ) -> IterationRecord {
        let trial = self.trial_values(&x);
        let improved = trial.is_finite()
            && trial.compare(&self.best.1, self.settings.feasibility_tolerance) == Ordering::Less;
        if improved {
            self.best = (x.clone(), trial);
            self.crossings = 0;
        }
        self.crossings += 1;
        let accepted = trial.is_finite() && self.crossings <= MAX_CROSSINGS;
        if accepted {
            self.move_to(&x, &qp.multipliers);
        }
        self.record(k, radius, accepted, f64::NAN, qp)
    }

    /// Makes `x` the current point, modelled with the subproblem's
    /// multipliers.
    fn move_to(&mut self, x: &[f64], multipliers: &Multipliers) {
        self.current = point_at(
            self.problem,
            x,
            Some(multipliers),
            &self.dims,
            &mut self.timing,
        );
        self.models += 1;
    }

    /// `φ(x) − m(d)`: the merit against its model after the lifted step `d`.
    fn predicted_reduction(&self, d: &[f64]) -> f64 {
        let model = &self.current.model;
        let mut terms = model.terms.clone();
        model.terms_jacobian.multiply_add(d, &mut terms);
        let mut rows = model.inequalities.clone();
        model.inequalities_jacobian.multiply_add(d, &mut rows);
        let after = values_of(&terms, &rows, &self.dims);
        let curvature = quadratic_form(&self.current.hessian, d);
        merit(&self.current.values, self.penalty) - merit(&after, self.penalty) - curvature
    }

    fn trial_values(&mut self, x: &[f64]) -> Values {
        let rows = self.trial_rows(x);
        values_of(&rows.terms, &rows.inequalities, &self.dims)
    }

    fn trial_rows(&mut self, x: &[f64]) -> RowValues {
        let clock = Instant::now();
        let mut rows = RowValues::default();
        self.problem.values(x, &mut rows);
        self.evaluations += 1;
        self.timing.values_s += clock.elapsed().as_secs_f64();
        rows
    }

    /// Evaluates the trial point `x`, keeps it if it is the best so far,
    /// and returns it with its merit ratio and its rows.
    fn judge(&mut self, x: Vec<f64>, predicted: f64) -> (Vec<f64>, f64, RowValues) {
        let rows = self.trial_rows(&x);
        let trial = values_of(&rows.terms, &rows.inequalities, &self.dims);
        let ratio = if trial.is_finite() && predicted > 0.0 {
            (merit(&self.current.values, self.penalty) - merit(&trial, self.penalty)) / predicted
        } else {
            f64::NEG_INFINITY
        };
        if trial.is_finite()
            && trial.compare(&self.best.1, self.settings.feasibility_tolerance) == Ordering::Less
        {
            self.best = (x.clone(), trial);
        }
        (x, ratio, rows)
    }

    /// Second-order correction (Fletcher), the cure for the Maratos effect
    /// of an exact-penalty merit near curved constraints: the subproblem is
    /// solved again at the current point with the terms and inequality rows
    /// shifted so that the model reproduces their true values at the
    /// rejected step `d` (`c(x + d) − C d`, likewise for the terms). The
    /// corrected point is judged against the first step's prediction; while
    /// its ratio stays below the correction threshold (rejected, or below
    /// [`Settings::correction_below_ratio`]), up to
    /// [`Settings::correction_rounds`] corrections in all are made, each
    /// shifted to the last corrected point and its
    /// step, while each lowers the violation by [`CORRECTION_PROGRESS`].
    /// Not formed (no status) when the rows of the trial point do not
    /// match the model's; no corrected point unless its subproblem was
    /// solved.
    fn correct(
        &mut self,
        trial: &RowValues,
        d: &[f64],
        data: &OwnedQpData,
        predicted: f64,
        kept: &mut Option<KeptSolver>,
    ) -> Result<Correction, Error> {
        let mut correction = Correction::default();
        if predicted <= 0.0 || !self.matches_model(trial) {
            return Ok(correction);
        }
        let (mut rows, mut step) = (trial.clone(), d.to_vec());
        let mut violation = values_of(&rows.terms, &rows.inequalities, &self.dims).max_violation;
        for round in 1..=self.settings.correction_rounds {
            let Some((corrected, judged, ratio)) =
                self.correction_round(&rows, &step, data, predicted, &mut correction, kept)?
            else {
                return Ok(correction);
            };
            let judged_violation =
                values_of(&judged.terms, &judged.inequalities, &self.dims).max_violation;
            let again = ratio < self.settings.correction_ratio()
                && round < self.settings.correction_rounds
                && self.matches_model(&judged)
                && judged_violation <= CORRECTION_PROGRESS * violation;
            if !again {
                return Ok(correction);
            }
            (rows, step, violation) = (judged, corrected, judged_violation);
        }
        Ok(correction)
    }

    /// One correction: the subproblem with the model shifted to `rows`, the
    /// true values after the lifted `step`, re-solved on the step's solver
    /// `kept` ([`Settings::correction_keeps_solver`]) or on a new one; its
    /// point is judged and kept in `correction`. Returns the corrected lifted step, the rows there and
    /// its merit ratio, or `None` when the subproblem was not solved.
    fn correction_round(
        &mut self,
        rows: &RowValues,
        step: &[f64],
        data: &OwnedQpData,
        predicted: f64,
        correction: &mut Correction,
        kept: &mut Option<KeptSolver>,
    ) -> Result<Option<(Vec<f64>, RowValues, f64)>, Error> {
        let model = &self.current.model;
        let mut shifted = model.clone();
        shift(&mut shifted.terms, &rows.terms, &model.terms_jacobian, step);
        shift(
            &mut shifted.inequalities,
            &rows.inequalities,
            &model.inequalities_jacobian,
            step,
        );
        let borrowed = data.borrow(&self.current.hessian, &self.dims);
        let qp = match kept
            .as_mut()
            .filter(|_| self.settings.correction_keeps_solver)
        {
            Some(kept) => kept.solve_shifted(&shifted, &borrowed, self.settings)?,
            None => solve_qp(
                &shifted,
                &borrowed,
                self.settings,
                &Hint {
                    step,
                    multipliers: &self.last_multipliers,
                },
            )?,
        };
        self.timing.subproblem_setup_s += qp.setup_time_s;
        self.timing.subproblem_set_ups += qp.set_ups;
        self.timing.subproblem_solve_s += qp.solve_time_s;
        correction.rounds += 1;
        correction.iterations += qp.iterations;
        correction.time_s += qp.setup_time_s + qp.solve_time_s;
        correction.status = Some(qp.status.clone());
        if !qp.usable {
            return Ok(None);
        }
        let corrected: Vec<f64> = qp.z.iter().zip(&data.scale).map(|(z, s)| z * s).collect();
        let limits = self.step_limits();
        let (x, _) = self.trial_point(&corrected, &limits, &qp);
        let (x, ratio, judged) = self.judge(x, predicted);
        correction.point = Some((x, ratio));
        Ok(Some((corrected, judged, ratio)))
    }

    /// `rows` are finite and have the current model's shape: a correction
    /// can be shifted to them.
    fn matches_model(&self, rows: &RowValues) -> bool {
        let model = &self.current.model;
        rows.terms.len() == model.terms.len()
            && rows.inequalities.len() == model.inequalities.len()
            && rows
                .terms
                .iter()
                .chain(&rows.inequalities)
                .all(|v| v.is_finite())
    }

    fn on_failure(&mut self) -> Option<Status> {
        self.failures += 1;
        self.accepted_since_rejection = 0;
        let (radius, end) = self.settings.after_failure(self.failures, self.radius);
        self.radius = radius;
        end
    }

    /// No predicted progress: converged if feasible; otherwise raise the
    /// penalty, or stall at its limit.
    fn on_stationary(&mut self) -> Option<Status> {
        let violation = self.current.values.max_violation;
        self.settings.after_stationary(violation, &mut self.penalty)
    }

    /// The settings' rule; the radius grows only once `regrow_delay`
    /// steps have been accepted since the last rejection or failure.
    fn next_radius(&self, ratio: f64, taken: f64, binding: bool) -> f64 {
        let may_grow = binding && self.accepted_since_rejection > self.settings.regrow_delay;
        self.settings
            .next_radius(self.radius, ratio, taken, may_grow)
    }

    fn record(
        &self,
        k: usize,
        radius: f64,
        accepted: bool,
        ratio: f64,
        qp: &QpSolution,
    ) -> IterationRecord {
        IterationRecord {
            iteration: k,
            objective: self.current.values.objective,
            max_violation: self.current.values.max_violation,
            trust_radius: radius,
            penalty: self.penalty,
            accepted,
            ratio,
            subproblem_status: qp.status.clone(),
            subproblem_iterations: qp.iterations,
            subproblem_time_s: qp.setup_time_s + qp.solve_time_s,
            correction_status: None,
            corrections: 0,
            backtracks: 0,
        }
    }

    fn finish(self, status: Status, setup_time_s: f64, solve_time_s: f64) -> Outcome {
        let (x, values) = self.best;
        let evaluation = self.problem.evaluate(&x);
        let mut timing = self.timing;
        timing.total_s = setup_time_s + solve_time_s;
        Outcome {
            solution: Solution {
                x,
                evaluation,
                status,
                iterations: self.iterations,
                evaluations: self.models + self.evaluations + 1,
            },
            objective: values.objective,
            max_violation: values.max_violation,
            start_objective: self.start.objective,
            start_max_violation: self.start.max_violation,
            setup_time_s,
            solve_time_s,
            timing,
        }
    }
}

/// The point an iteration judges: the full step, or what rescued it.
struct Trial {
    x: Vec<f64>,
    ratio: f64,
    /// Length of the step taken (scaled ∞-norm).
    taken: f64,
    /// Halvings judged.
    backtracks: usize,
    /// Whether a halving was accepted.
    shortened: bool,
}

/// What a second-order correction gave.
#[derive(Default)]
struct Correction {
    /// Its subproblem's status, `None` when it was not formed.
    status: Option<String>,
    /// Correction subproblems solved.
    rounds: usize,
    /// Their interior-point iterations and time (s).
    iterations: u32,
    time_s: f64,
    /// The corrected point with its merit ratio, when the subproblem was solved.
    point: Option<(Vec<f64>, f64)>,
}

/// The model at `x` with its convexified Hessian. Multipliers whose lengths
/// do not match this point's rows are dropped (no Hessian this iteration).
fn point_at<P: Lifted + ?Sized>(
    problem: &P,
    x: &[f64],
    multipliers: Option<&Multipliers>,
    dims: &[usize],
    timing: &mut Timing,
) -> Point {
    let clock = Instant::now();
    let mut model = SparseModel::default();
    problem.model(x, multipliers, &mut model);
    let hessian = model.hessian.iter().map(convexify).collect();
    timing.model_s += clock.elapsed().as_secs_f64();
    let values = values_of(&model.terms, &model.inequalities, dims);
    Point {
        x: x.to_vec(),
        model,
        values,
        hessian,
    }
}
