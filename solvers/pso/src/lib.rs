//! The particle swarm optimiser of Wu (Ocean Engineering, 2019), with the
//! linearly decreasing inertia weight of Shi & Eberhart (1998), generic
//! over [`nlp::Problem`].
//!
//! Each particle `i` moves by Eqs. 20–21 of the paper,
//!
//! ```text
//! v_i ← w v_i + c1 r1 ⊙ (pbest_i − x_i) + c2 r2 ⊙ (gbest − x_i)     (20)
//! x_i ← x_i + v_i                                                  (21)
//! ```
//!
//! with `r1, r2` uniform in `[0, 1)` per component (`gbest` is the whole
//! swarm's best, or with [`Settings::neighbourhood`] `k ≥ 1` the best
//! personal best of the particle's ring of `2k + 1`), every velocity component
//! clamped to `±velocity_clamp · (upper − lower)`, and a component that
//! leaves the box handled by [`BoundHandling`] (the paper's: put on the
//! nearest bound with its velocity zeroed).
//! Particles are ranked by [`fitness`], which folds the constraint
//! violation into one number ([`ConstraintHandling`]).
//!
//! # Determinism
//!
//! One ChaCha8 stream, seeded by [`Settings::seed`], supplies every random
//! number, drawn sequentially in a fixed order: at initialisation, for each
//! particle and each variable, the position then the velocity; at each
//! update, for each particle and each variable, `r1` then `r2`, then (with
//! [`BoundHandling::Redraw`] only, when the component left its box) its
//! new position. The ring's bests are elected sequentially before each
//! update. Only then is
//! the swarm evaluated in parallel (rayon), and the bests are updated
//! sequentially in index order with strict comparisons, ties keeping the
//! lower index and the earlier iteration. The same seed therefore gives
//! bit-identical results on any number of threads.

#![warn(missing_docs)]

mod settings;
mod swarm;

pub use settings::{fitness, violation_budget, BoundHandling, ConstraintHandling, Settings};

use nlp::{Error, Evaluation, Observer, Problem, Solution, Status};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use swarm::Swarm;

/// The swarm's state after one iteration, passed to the observer.
#[derive(Clone, Debug, PartialEq)]
pub struct IterationRecord {
    /// Iteration, 0-based; iteration 0 is the initial swarm.
    pub iteration: usize,
    /// Fitness of the global best so far (never increases).
    pub best_fitness: f64,
    /// Objective of the global best so far.
    pub best_objective: f64,
    /// Violation of the global best so far.
    pub best_violation: f64,
    /// Particles whose evaluation in this iteration is feasible.
    pub feasible_particles: usize,
    /// Evaluations performed so far, `swarm_size * (iteration + 1)`.
    pub evaluations: usize,
}

/// The result of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The global best with its evaluation; the status is always
    /// [`Status::MaxIterations`], a swarm having no convergence test.
    pub solution: Solution,
    /// [`fitness`] of the global best.
    pub best_fitness: f64,
    /// Every particle's position after the last iteration.
    pub final_positions: Vec<Vec<f64>>,
    /// Evaluations of `final_positions`, in the same order.
    pub final_evaluations: Vec<Evaluation>,
}

/// Minimises `problem` from a uniformly scattered swarm; see
/// [`solve_from`].
///
/// ```
/// use nlp::{Bounds, Evaluation, NoObserver, Problem};
///
/// /// `(x − 0.3)²` on `[−1, 1]`.
/// struct Parabola;
///
/// impl Problem for Parabola {
///     fn bounds(&self) -> Bounds<'_> {
///         Bounds { lower: &[-1.0], upper: &[1.0] }
///     }
///     fn evaluate(&self, x: &[f64]) -> Evaluation {
///         Evaluation { objective: (x[0] - 0.3).powi(2), violation: 0.0 }
///     }
/// }
///
/// let settings = pso::Settings { swarm_size: 20, iterations: 60, ..Default::default() };
/// let outcome = pso::solve(&Parabola, &settings, &mut NoObserver).unwrap();
/// assert!((outcome.solution.x[0] - 0.3).abs() < 1e-3);
/// assert_eq!(outcome.solution.evaluations, 20 * 60);
/// ```
pub fn solve<P, O>(problem: &P, settings: &Settings, observer: &mut O) -> Result<Outcome, Error>
where
    P: Problem + ?Sized,
    O: Observer<IterationRecord>,
{
    solve_from(problem, settings, None, observer)
}

/// Minimises `problem`, optionally seeding the swarm with a known point:
/// `initial`, clamped into the bounds, replaces particle 0's initial
/// position (the random stream is unchanged, so the other particles start
/// where they would without it). Performs exactly
/// `swarm_size * iterations` evaluations and reports every iteration to
/// `observer`.
///
/// Errors on invalid settings, on unusable bounds (wrong length, not
/// finite, `lower > upper`, no variables) and on an `initial` of the wrong
/// length or containing NaN.
///
/// ```
/// use nlp::{Bounds, Evaluation, NoObserver, Problem};
///
/// /// `|x|` on `[−1, 1]`, infeasible below −0.5.
/// struct Kinked;
///
/// impl Problem for Kinked {
///     fn bounds(&self) -> Bounds<'_> {
///         Bounds { lower: &[-1.0], upper: &[1.0] }
///     }
///     fn evaluate(&self, x: &[f64]) -> Evaluation {
///         Evaluation { objective: x[0].abs(), violation: (-0.5 - x[0]).max(0.0) }
///     }
/// }
///
/// let settings = pso::Settings { swarm_size: 10, iterations: 1, ..Default::default() };
/// // With one iteration the swarm's best is at least as good as the seed.
/// let outcome = pso::solve_from(&Kinked, &settings, Some(&[0.0]), &mut NoObserver).unwrap();
/// assert_eq!(outcome.solution.x, vec![0.0]);
/// ```
pub fn solve_from<P, O>(
    problem: &P,
    settings: &Settings,
    initial: Option<&[f64]>,
    observer: &mut O,
) -> Result<Outcome, Error>
where
    P: Problem + ?Sized,
    O: Observer<IterationRecord>,
{
    settings.validate()?;
    validate_bounds(problem)?;
    let (lower, upper) = (problem.lower(), problem.upper());
    let initial = initial
        .map(|x| clamp_initial(x, lower, upper))
        .transpose()?;
    let vmax = speed_limits(lower, upper, settings.velocity_clamp)?;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut swarm = Swarm::new(
        lower,
        upper,
        vmax,
        settings.swarm_size,
        initial.as_deref(),
        &mut rng,
    );
    swarm.bound_handling = settings.bound_handling;
    swarm.neighbourhood = settings.neighbourhood;
    swarm.evaluate(problem);
    swarm.adopt_initial_bests(settings);
    report(&swarm, 0, settings, observer);
    for t in 1..settings.iterations {
        swarm.step(settings.inertia(t), settings.c1, settings.c2, &mut rng);
        swarm.evaluate_within(problem, settings, t + 1 == settings.iterations);
        swarm.update_bests(settings);
        report(&swarm, t, settings, observer);
    }
    Ok(finish(swarm, settings))
}

fn report<O: Observer<IterationRecord>>(
    swarm: &Swarm<'_>,
    iteration: usize,
    settings: &Settings,
    observer: &mut O,
) {
    let best = swarm.best_evaluation();
    let record = IterationRecord {
        iteration,
        best_fitness: swarm.best_fitness(),
        best_objective: best.objective,
        best_violation: best.violation,
        feasible_particles: swarm.feasible_particles(),
        evaluations: settings.swarm_size * (iteration + 1),
    };
    observer.observe(iteration, &record);
}

fn finish(swarm: Swarm<'_>, settings: &Settings) -> Outcome {
    let solution = Solution {
        x: swarm.best_position().to_vec(),
        evaluation: swarm.best_evaluation(),
        status: Status::MaxIterations,
        iterations: settings.iterations,
        evaluations: settings.swarm_size * settings.iterations,
    };
    let best_fitness = swarm.best_fitness();
    let (final_positions, final_evaluations) = swarm.into_final();
    Outcome {
        solution,
        best_fitness,
        final_positions,
        final_evaluations,
    }
}

/// The box must have `dim() ≥ 1` finite sides with `lower ≤ upper` and a
/// representable width.
fn validate_bounds<P: Problem + ?Sized>(problem: &P) -> Result<(), Error> {
    let (n, lower, upper) = (problem.dim(), problem.lower(), problem.upper());
    let bad = |reason: String| Err(Error::InvalidProblem(reason));
    if n == 0 {
        return bad("the problem has no variables".into());
    }
    if lower.len() != n || upper.len() != n {
        return bad(format!(
            "dim is {n} but there are {} lower and {} upper bounds",
            lower.len(),
            upper.len()
        ));
    }
    for (j, (&l, &u)) in lower.iter().zip(upper).enumerate() {
        if !l.is_finite() || !u.is_finite() {
            return bad(format!("bounds of variable {j} are not finite: [{l}, {u}]"));
        }
        if l > u {
            return bad(format!(
                "variable {j} has lower bound {l} above upper bound {u}"
            ));
        }
        if !(u - l).is_finite() {
            return bad(format!("the range of variable {j}, [{l}, {u}], overflows"));
        }
    }
    Ok(())
}

fn clamp_initial(x: &[f64], lower: &[f64], upper: &[f64]) -> Result<Vec<f64>, Error> {
    let bad = |reason: String| {
        Err(Error::InvalidSetting {
            name: "initial",
            reason,
        })
    };
    if x.len() != lower.len() {
        return bad(format!(
            "has {} values, the problem {}",
            x.len(),
            lower.len()
        ));
    }
    if let Some(j) = x.iter().position(|v| v.is_nan()) {
        return bad(format!("component {j} is NaN"));
    }
    Ok(x.iter()
        .zip(lower.iter().zip(upper))
        .map(|(&v, (&l, &u))| v.clamp(l, u))
        .collect())
}

fn speed_limits(lower: &[f64], upper: &[f64], clamp: f64) -> Result<Vec<f64>, Error> {
    let vmax: Vec<f64> = lower
        .iter()
        .zip(upper)
        .map(|(l, u)| clamp * (u - l))
        .collect();
    if vmax.iter().all(|v| v.is_finite()) {
        Ok(vmax)
    } else {
        Err(Error::InvalidSetting {
            name: "velocity_clamp",
            reason: format!("{clamp} times the variables' ranges overflows"),
        })
    }
}
