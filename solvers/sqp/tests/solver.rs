mod problems;

use nlp::{Error, Evaluation, History, Linearization, Problem, Smooth, Status};
use problems::{
    jacobian_error, violation_and_objective, Cells, Cubic, Hs71, Minimax, MinimaxConstraint, Rng,
    Wavy,
};
use sqp::{solve, IterationRecord, Settings};

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn report(name: &str, outcome: &sqp::Outcome, error: f64) {
    eprintln!(
        "{name}: status {}, {} iterations, {} problem calls, J = {:.10}, violation {:.2e}, error {error:.2e}",
        outcome.solution.status,
        outcome.solution.iterations,
        outcome.solution.evaluations,
        outcome.objective,
        outcome.max_violation,
    );
}

/// Prints every iteration's record when `SQP_TRACE` is set.
struct Trace;

impl nlp::Observer<IterationRecord> for Trace {
    fn observe(&mut self, _iteration: usize, record: &IterationRecord) {
        if std::env::var_os("SQP_TRACE").is_some() {
            eprintln!("  {record:?}");
        }
    }
}

#[test]
fn test_jacobians_match_central_differences() {
    let mut rng = Rng(7);
    for _ in 0..20 {
        let mut point = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
            (0..n).map(|_| lo + (hi - lo) * rng.uniform()).collect()
        };
        let x = point(1.0, 5.0, 4);
        assert!(jacobian_error(&Hs71::new(), &x) < 1e-6, "HS71 at {x:?}");
        let x = point(-3.0, 3.0, 2);
        for c in [MinimaxConstraint::Linear, MinimaxConstraint::OutsideDisc] {
            assert!(
                jacobian_error(&Minimax::new(c), &x) < 1e-6,
                "minimax {c:?} at {x:?}"
            );
        }
        let x = point(-2.0, 2.0, 2);
        assert!(jacobian_error(&Wavy::new(), &x) < 1e-6, "wavy at {x:?}");
        let x = point(-10.0, 10.0, 1);
        assert!(jacobian_error(&Cubic::new(), &x) < 1e-6, "cubic at {x:?}");
        assert!(jacobian_error(&Cells::new(), &x) < 1e-6, "cells at {x:?}");
    }
}

/// HS71 with one Jacobian entry off by `1e-3`.
struct WrongJacobian(Hs71);

impl Problem for WrongJacobian {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.0.bounds()
    }
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.0.evaluate(x)
    }
}

impl Smooth for WrongJacobian {
    fn term_dims(&self) -> &[usize] {
        self.0.term_dims()
    }
    fn n_constraints(&self) -> usize {
        self.0.n_constraints()
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        self.0.linearize(x, out);
        out.constraints_jacobian[5] += 1e-3;
    }
}

#[test]
fn the_jacobian_check_catches_a_wrong_entry() {
    assert!(jacobian_error(&WrongJacobian(Hs71::new()), &[2.0, 3.0, 4.0, 1.5]) > 1e-4);
}

#[test]
fn hs71_reaches_the_optimum_from_the_standard_start() {
    let p = Hs71::new();
    let outcome = solve(&p, &Hs71::START, &Settings::default(), &mut Trace).unwrap();
    let error = (outcome.objective - Hs71::OPTIMUM).abs();
    report("hs71", &outcome, error);
    assert_eq!(outcome.solution.status, Status::Converged);
    assert!(error < 1e-5, "objective {}", outcome.objective);
    assert!(outcome.max_violation <= 1e-6);
    assert!(
        distance(&outcome.solution.x, &Hs71::SOLUTION) < 1e-3,
        "x = {:?}",
        outcome.solution.x
    );
    // The standard start violates Σx² = 40.
    assert!(outcome.start_max_violation > 1.0);
}

#[test]
fn minimax_of_two_distances_reaches_the_midpoint() {
    let p = Minimax::new(MinimaxConstraint::Linear);
    let outcome = solve(&p, &[-3.0, 5.0], &Settings::default(), &mut Trace).unwrap();
    let error = (outcome.objective - 2.0).abs();
    report("minimax midpoint", &outcome, error);
    assert_eq!(outcome.solution.status, Status::Converged);
    assert!(error < 1e-6, "J = {}", outcome.objective);
    // J grows only quadratically away from the midpoint along x2, so the
    // point is known to about the square root of the value's accuracy.
    let x_error = distance(&outcome.solution.x, &[2.0, 0.0]);
    eprintln!("minimax midpoint: distance to (2, 0) {x_error:.2e}");
    assert!(x_error < 1e-4, "x = {:?}", outcome.solution.x);
}

#[test]
fn minimax_outside_a_disc_reaches_the_constrained_optimum() {
    let p = Minimax::new(MinimaxConstraint::OutsideDisc);
    let outcome = solve(&p, &[0.5, 3.0], &Settings::default(), &mut Trace).unwrap();
    let error =
        distance(&outcome.solution.x, &[2.0, 1.0]).max((outcome.objective - 5f64.sqrt()).abs());
    report("minimax outside disc", &outcome, error);
    assert_eq!(outcome.solution.status, Status::Converged);
    assert!(
        error < 1e-6,
        "x = {:?}, J = {}",
        outcome.solution.x,
        outcome.objective
    );
}

#[test]
fn an_infeasible_start_is_repaired() {
    let p = Minimax::new(MinimaxConstraint::OutsideDisc);
    let start = [1.6, 0.3];
    let (start_violation, _) = violation_and_objective(&p, &start);
    assert!(start_violation > 0.5);
    let outcome = solve(&p, &start, &Settings::default(), &mut Trace).unwrap();
    let (violation, objective) = violation_and_objective(&p, &outcome.solution.x);
    let error = distance(&outcome.solution.x, &[2.0, 1.0]);
    report("infeasible start", &outcome, error);
    assert!(violation <= 1e-6, "violation {violation}");
    assert_eq!(outcome.max_violation, violation);
    assert_eq!(outcome.objective, objective);
    assert!(outcome.solution.evaluation.violation <= 1e-6);
    assert!(error < 1e-6, "x = {:?}", outcome.solution.x);
}

/// `a` is no worse than `b` by the solver's rule: violation beyond the
/// tolerance first, then objective.
fn no_worse(a: (f64, f64), b: (f64, f64), tolerance: f64) -> bool {
    let excess = |v: f64| (v - tolerance).max(0.0);
    let (ea, eb) = (excess(a.0), excess(b.0));
    ea < eb || (ea == eb && a.1 <= b.1)
}

#[test]
fn the_returned_point_is_never_worse_than_the_start() {
    let p = Wavy::new();
    let mut rng = Rng(2024);
    let mut improved = 0;
    let runs = 80;
    for run in 0..runs {
        let x0: Vec<f64> = (0..2).map(|_| -2.0 + 4.0 * rng.uniform()).collect();
        // Short budgets and extreme penalties make the last iterate a poor
        // answer, so only the best-point rule keeps the result no worse.
        let settings = Settings {
            max_iterations: [1, 2, 3, 5, 40][run % 5],
            penalty: [1e-4, 1.0, 1e4][run % 3],
            trust_radius_initial: [0.1, 1.0][run % 2],
            ..Settings::default()
        };
        let start = violation_and_objective(&p, &x0);
        let outcome = solve(&p, &x0, &settings, &mut Trace).unwrap();
        let x = &outcome.solution.x;
        assert!(
            x.iter().all(|v| (-2.0..=2.0).contains(v)),
            "{x:?} left the box"
        );
        let end = violation_and_objective(&p, x);
        assert!(
            no_worse(end, start, settings.feasibility_tolerance),
            "from {x0:?}: start {start:?}, end {end:?}"
        );
        assert_eq!(
            (outcome.start_max_violation, outcome.start_objective),
            start
        );
        assert_eq!((outcome.max_violation, outcome.objective), end);
        improved += usize::from(end != start);
    }
    eprintln!("never-worse: {improved}/{runs} starts improved");
    assert!(
        improved >= runs * 3 / 4,
        "only {improved} of {runs} starts improved"
    );
}

#[test]
fn the_observer_sees_every_iteration_once() {
    let p = Hs71::new();
    let mut history = History::<IterationRecord>::default();
    let outcome = solve(&p, &Hs71::START, &Settings::default(), &mut history).unwrap();
    assert!(!history.0.is_empty());
    assert_eq!(history.0.len(), outcome.solution.iterations);
    for (k, record) in history.0.iter().enumerate() {
        assert_eq!(record.iteration, k);
        assert!(record.subproblem_iterations > 0);
        assert!(record.subproblem_time_s >= 0.0);
        assert!(!record.subproblem_status.is_empty());
    }
    assert_eq!(
        outcome.solution.evaluations,
        2 + count_linearisations(&history.0)
    );
}

/// Trial points linearised: one per iteration that tested a step, plus one
/// per usable second-order correction.
fn count_linearisations(log: &[IterationRecord]) -> usize {
    let usable = |s: &str| s == "Solved" || s == "AlmostSolved";
    let tried = log.iter().filter(|r| !r.ratio.is_nan()).count();
    let corrected = log
        .iter()
        .filter(|r| r.correction_status.as_deref().is_some_and(usable))
        .count();
    tried + corrected
}

#[test]
fn a_rejected_step_shrinks_the_trust_region() {
    let p = Cubic::new();
    let settings = Settings {
        trust_radius_initial: 1.0,
        second_order_correction: false,
        ..Settings::default()
    };
    let mut log = History::<IterationRecord>::default();
    let outcome = solve(&p, &[0.5], &settings, &mut log).unwrap();
    report("cubic", &outcome, (outcome.solution.x[0] - 2.0).abs());
    assert!(!log.0[0].accepted && log.0[0].ratio < settings.ratio_reject);
    let rejected: Vec<_> = log
        .0
        .windows(2)
        .filter(|w| !w[0].accepted && !w[0].ratio.is_nan())
        .collect();
    for w in rejected {
        assert!(
            w[1].trust_radius < w[0].trust_radius,
            "{:?} then {:?}",
            w[0],
            w[1]
        );
    }
    assert_eq!(outcome.solution.status, Status::Converged);
    assert!(
        (outcome.solution.x[0] - 2.0).abs() < 1e-6,
        "x = {:?}",
        outcome.solution.x
    );
}

#[test]
fn steps_stay_inside_the_smooth_region() {
    let p = Cells::new();
    // A trust region as wide as the box: only the smooth region limits steps.
    let settings = Settings {
        trust_radius_initial: 1.0,
        ..Settings::default()
    };
    let mut log = History::<IterationRecord>::default();
    let outcome = solve(&p, &[0.5], &settings, &mut log).unwrap();
    let visited = p.visited.lock().unwrap().clone();
    report("cells", &outcome, (outcome.solution.x[0] - 3.7).abs());
    assert_eq!(outcome.solution.status, Status::Converged);
    assert!(
        (outcome.solution.x[0] - 3.7).abs() < 1e-6,
        "x = {:?}",
        outcome.solution.x
    );
    // Every iteration here is accepted, so each trial point lies in the cell
    // of the point linearised before it.
    assert!(log.0.iter().all(|r| r.accepted || r.ratio.is_nan()));
    for pair in visited.windows(2) {
        let (lo, hi) = Cells::cell(pair[0]);
        assert!(
            lo <= pair[1] && pair[1] <= hi,
            "{} left the cell of {}",
            pair[1],
            pair[0]
        );
    }
    assert!(visited.len() >= 5, "{visited:?}");
}

#[test]
fn a_subproblem_that_never_solves_ends_the_run_at_the_start() {
    let p = Hs71::new();
    let settings = Settings {
        subproblem_max_iterations: 1,
        ..Settings::default()
    };
    let mut log = History::<IterationRecord>::default();
    let outcome = solve(&p, &Hs71::START, &settings, &mut log).unwrap();
    assert_eq!(outcome.solution.status, Status::SubproblemFailed);
    assert_eq!(log.0.len(), settings.max_subproblem_failures);
    assert!(log
        .0
        .iter()
        .all(|r| r.subproblem_status == "MaxIterations" && !r.accepted));
    assert_eq!(outcome.solution.x, Hs71::START.to_vec());
    let radii: Vec<f64> = log.0.iter().map(|r| r.trust_radius).collect();
    assert!(radii.windows(2).all(|w| w[1] < w[0]), "{radii:?}");
}

#[test]
fn a_collapsing_trust_region_stalls_at_the_start() {
    let p = Cubic::new();
    let settings = Settings {
        trust_radius_initial: 1.0,
        trust_radius_min: 0.3,
        second_order_correction: false,
        ..Settings::default()
    };
    let mut log = History::<IterationRecord>::default();
    let outcome = solve(&p, &[0.5], &settings, &mut log).unwrap();
    assert_eq!(outcome.solution.status, Status::Stalled);
    assert_eq!(log.0.len(), 1);
    assert_eq!(outcome.solution.x, vec![0.5]);
}

/// A problem whose linearisation has one constraint too few.
struct Truncated(Hs71);

impl Problem for Truncated {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.0.bounds()
    }
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.0.evaluate(x)
    }
}

impl Smooth for Truncated {
    fn term_dims(&self) -> &[usize] {
        self.0.term_dims()
    }
    fn n_constraints(&self) -> usize {
        3
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        self.0.linearize(x, out);
        out.constraints.pop();
    }
}

#[test]
fn misuse_is_an_error() {
    let p = Hs71::new();
    let good = Settings::default();
    let bad = Settings {
        trust_radius_min: -1.0,
        ..Settings::default()
    };
    assert!(matches!(
        solve(&p, &Hs71::START, &bad, &mut Trace),
        Err(Error::InvalidSetting {
            name: "trust_radius_min",
            ..
        })
    ));
    for x0 in [
        vec![1.0; 3],
        vec![1.0, f64::NAN, 2.0, 2.0],
        vec![0.0, 2.0, 2.0, 2.0],
    ] {
        assert!(
            matches!(
                solve(&p, &x0, &good, &mut Trace),
                Err(Error::InvalidProblem(_))
            ),
            "{x0:?}"
        );
    }
    assert!(matches!(
        solve(&Truncated(Hs71::new()), &Hs71::START, &good, &mut Trace),
        Err(Error::InvalidProblem(_))
    ));
}

#[test]
fn zero_iterations_return_the_start() {
    let p = Hs71::new();
    let settings = Settings {
        max_iterations: 0,
        ..Settings::default()
    };
    let mut log = History::<IterationRecord>::default();
    let outcome = solve(&p, &Hs71::START, &settings, &mut log).unwrap();
    assert_eq!(outcome.solution.status, Status::MaxIterations);
    assert_eq!(outcome.solution.x, Hs71::START.to_vec());
    assert!(log.0.is_empty());
}
