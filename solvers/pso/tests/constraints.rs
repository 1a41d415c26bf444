//! Constraint handling: what Graded and Flat make of infeasible points.

mod common;

use common::*;
use nlp::{Evaluation, History, NoObserver};
use pso::{fitness, solve, solve_from, ConstraintHandling, IterationRecord, Settings};

fn handled(handling: ConstraintHandling, seed: u64) -> Settings {
    Settings {
        constraint_handling: handling,
        seed,
        ..Settings::default()
    }
}

// Measured over seeds 0..10: objective within 1.1e-8 of the optimum.
#[test]
fn graded_finds_a_feasible_near_optimal_point() {
    for seed in 0..10 {
        let s = handled(ConstraintHandling::Graded, seed);
        let out = solve(&outside_disc(), &s, &mut NoObserver).unwrap();
        let e = out.solution.evaluation;
        assert!(e.is_feasible(), "seed {seed}: {e:?}");
        assert!(e.objective - 1.0 < 1e-6, "seed {seed}: {e:?}");
        let x = &out.solution.x;
        assert!(x[0].min(x[1]) < 1e-6 && x[0].max(x[1]) >= 1.0, "{x:?}");
    }
}

#[test]
fn flat_finds_a_feasible_point_when_the_swarm_meets_the_feasible_region() {
    for seed in 0..5 {
        let s = handled(ConstraintHandling::Flat, seed);
        let out = solve(&outside_disc(), &s, &mut NoObserver).unwrap();
        assert!(out.solution.evaluation.is_feasible());
        assert!(out.solution.evaluation.objective - 1.0 < 1e-6);
    }
}

/// Minimise `-x0` on [0, 1]^2 subject to `x0 <= 0.5`: infeasible points have
/// the better objective.
fn tempting() -> Boxed<impl Fn(&[f64]) -> Evaluation + Sync> {
    Boxed {
        lower: vec![0.0; 2],
        upper: vec![1.0; 2],
        f: |x: &[f64]| Evaluation {
            objective: -x[0],
            violation: (x[0] - 0.5).max(0.0),
        },
    }
}

#[test]
fn feasible_particles_beat_infeasible_ones_under_both_handlings() {
    for handling in [ConstraintHandling::Flat, ConstraintHandling::Graded] {
        let s = Settings {
            iterations: 1,
            ..handled(handling, 2)
        };
        let out = solve(&tempting(), &s, &mut NoObserver).unwrap();
        let evals = &out.final_evaluations;
        assert!(evals.iter().any(|e| !e.is_feasible()));
        let best_feasible = evals
            .iter()
            .filter(|e| e.is_feasible())
            .map(|e| e.objective)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(out.solution.evaluation.objective, best_feasible);
        assert_eq!(out.best_fitness, best_feasible);

        let full = solve(&tempting(), &handled(handling, 2), &mut NoObserver).unwrap();
        assert!(full.solution.evaluation.is_feasible());
        assert!(
            (full.solution.x[0] - 0.5).abs() < 1e-6,
            "{:?}",
            full.solution.x
        );
    }
}

/// Nowhere feasible: the violation is smallest at the origin.
fn hopeless() -> Boxed<impl Fn(&[f64]) -> Evaluation + Sync> {
    Boxed {
        lower: vec![-1.0; 2],
        upper: vec![1.0; 2],
        f: |x: &[f64]| Evaluation {
            objective: x[0] - x[1],
            violation: 0.1 + x[0] * x[0] + x[1] * x[1],
        },
    }
}

#[test]
fn flat_reports_the_infeasible_score_and_keeps_the_first_particle() {
    let s = Settings {
        infeasible_score: 50.0,
        iterations: 20,
        swarm_size: 30,
        ..handled(ConstraintHandling::Flat, 1)
    };
    let initial = [0.75, -0.25];
    let mut history = History::<IterationRecord>::default();
    let out = solve_from(&hopeless(), &s, Some(&initial), &mut history).unwrap();
    assert_eq!(out.best_fitness, 50.0);
    assert_eq!(
        out.solution.x, initial,
        "ties must keep particle 0 of iteration 0"
    );
    assert_eq!(history.0.len(), 20);
    for r in &history.0 {
        assert_eq!(r.best_fitness, 50.0);
        assert_eq!(r.feasible_particles, 0);
        assert_eq!(r.best_violation, 0.1 + 0.75 * 0.75 + 0.25 * 0.25);
    }
}

#[test]
fn graded_drives_an_infeasible_swarm_towards_least_violation() {
    let s = handled(ConstraintHandling::Graded, 1);
    let out = solve(&hopeless(), &s, &mut NoObserver).unwrap();
    let e = out.solution.evaluation;
    assert!(!e.is_feasible());
    assert!(e.violation - 0.1 < 1e-6, "{e:?}");
    assert_eq!(out.best_fitness, 1000.0 + e.violation);
    assert_eq!(out.best_fitness, fitness(&e, &s));
}

/// `x ∈ [-2, 2]^4`, minimise Σx subject to x_i² ≤ 1 − i/8; the violation
/// is the sum of the rows' excesses, and `evaluate_within` stops adding
/// rows once it exceeds the budget (a lower bound of the true violation,
/// with an objective of NaN), as a simulation that stops early does.
struct Rows {
    lower: Vec<f64>,
    upper: Vec<f64>,
    early: bool,
    cut: std::sync::atomic::AtomicUsize,
}

impl nlp::Problem for Rows {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lower,
            upper: &self.upper,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.evaluate_within(x, f64::INFINITY)
    }
    fn evaluate_within(&self, x: &[f64], budget: f64) -> Evaluation {
        let budget = if self.early { budget } else { f64::INFINITY };
        let mut violation = 0.0;
        for (i, v) in x.iter().enumerate() {
            violation += (v * v - (1.0 - i as f64 / 8.0)).max(0.0);
            if violation > budget && i + 1 < x.len() {
                self.cut.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                return Evaluation {
                    objective: f64::NAN,
                    violation,
                };
            }
        }
        Evaluation {
            objective: x.iter().sum(),
            violation,
        }
    }
}

/// Early exit changes nothing the swarm decides: the same solution, final
/// swarm and history under both handlings as with full evaluations, while
/// the problem did cut evaluations short.
#[test]
fn evaluations_cut_short_past_the_budget_leave_the_swarm_unchanged() {
    let rows = |early| Rows {
        lower: vec![-2.0; 4],
        upper: vec![2.0; 4],
        early,
        cut: Default::default(),
    };
    for handling in [ConstraintHandling::Flat, ConstraintHandling::Graded] {
        let s = handled(handling, 3);
        let (full, early) = (rows(false), rows(true));
        let (mut a, mut b) = (History::default(), History::default());
        let x = solve(&full, &s, &mut a).unwrap();
        let y = solve(&early, &s, &mut b).unwrap();
        assert_eq!(x.solution.x, y.solution.x, "{handling:?}");
        assert_eq!(x.solution.evaluation, y.solution.evaluation);
        assert_eq!(x.final_positions, y.final_positions);
        assert_eq!(x.final_evaluations, y.final_evaluations);
        let h = |r: &IterationRecord| (r.best_fitness, r.feasible_particles);
        assert!(a.0.iter().map(h).eq(b.0.iter().map(h)));
        assert_eq!(full.cut.into_inner(), 0);
        assert!(
            early.cut.into_inner() > 100,
            "{handling:?}: nothing was cut"
        );
    }
}

#[test]
fn the_violation_budget_is_what_an_infeasible_point_may_not_exceed() {
    let graded = handled(ConstraintHandling::Graded, 0);
    let flat = handled(ConstraintHandling::Flat, 0);
    assert_eq!(pso::violation_budget(f64::NAN, &graded), f64::INFINITY);
    // A feasible best of 3 beats every infeasible point (score 1000).
    let b = pso::violation_budget(3.0, &graded);
    assert!(b > 0.0 && b < 1e-5);
    // An infeasible best of 1000 + 2: only violations below 2 may improve.
    let b = pso::violation_budget(1002.0, &graded);
    assert!(b > 2.0 && b < 2.0 + 1e-5);
    let past = Evaluation {
        objective: 0.0,
        violation: b * (1.0 + f64::EPSILON),
    };
    assert!(fitness(&past, &graded) >= 1002.0);
    assert_eq!(pso::violation_budget(3.0, &flat), 0.0);
    assert_eq!(pso::violation_budget(1500.0, &flat), f64::INFINITY);
}
