//! Bookkeeping: observer records, evaluation counts, and error paths.

mod common;

use common::*;
use nlp::{Counted, Error, Evaluation, History, NoObserver, Problem, Status};
use pso::{fitness, solve, solve_from, IterationRecord, Settings};

fn small() -> Settings {
    Settings {
        swarm_size: 17,
        iterations: 23,
        seed: 5,
        ..Settings::default()
    }
}

#[test]
fn the_observer_sees_every_iteration_in_order() {
    let s = small();
    let mut history = History::<IterationRecord>::default();
    let out = solve(&rosenbrock(), &s, &mut history).unwrap();
    let records = &history.0;
    assert_eq!(records.len(), s.iterations);
    for (i, r) in records.iter().enumerate() {
        assert_eq!(r.iteration, i);
        assert_eq!(r.evaluations, s.swarm_size * (i + 1));
        assert!(r.feasible_particles <= s.swarm_size);
    }
    for pair in records.windows(2) {
        assert!(pair[1].best_fitness <= pair[0].best_fitness);
    }
    assert!(records.last().unwrap().best_fitness < records[0].best_fitness);
    let last = records.last().unwrap();
    assert_eq!(last.best_fitness, out.best_fitness);
    assert_eq!(last.best_objective, out.solution.evaluation.objective);
    assert_eq!(last.best_violation, out.solution.evaluation.violation);
    let feasible = out.final_evaluations.iter().filter(|e| e.is_feasible());
    assert_eq!(last.feasible_particles, feasible.count());
}

#[test]
fn evaluations_are_counted_exactly() {
    let s = small();
    let problem = outside_disc();
    let counted = Counted::new(&problem);
    let out = solve(&counted, &s, &mut NoObserver).unwrap();
    assert_eq!(counted.evaluations(), s.swarm_size * s.iterations);
    assert_eq!(out.solution.evaluations, s.swarm_size * s.iterations);
    assert_eq!(out.solution.iterations, s.iterations);
    assert_eq!(out.solution.status, Status::MaxIterations);
}

#[test]
fn the_outcome_is_consistent_with_the_problem() {
    let s = small();
    let problem = outside_disc();
    let out = solve(&problem, &s, &mut NoObserver).unwrap();
    assert_eq!(problem.evaluate(&out.solution.x), out.solution.evaluation);
    assert_eq!(out.best_fitness, fitness(&out.solution.evaluation, &s));
    assert_eq!(out.final_positions.len(), s.swarm_size);
    assert_eq!(out.final_evaluations.len(), s.swarm_size);
    for (x, e) in out.final_positions.iter().zip(&out.final_evaluations) {
        assert_eq!(problem.evaluate(x), *e);
        assert!(out.best_fitness <= fitness(e, &s));
    }
}

#[test]
fn a_single_particle_and_a_single_iteration_work() {
    let problem = shifted_sphere(vec![1.0, 2.0]);
    let one = Settings {
        swarm_size: 1,
        iterations: 1,
        ..Settings::default()
    };
    let out = solve(&problem, &one, &mut NoObserver).unwrap();
    assert_eq!(out.final_positions[0], out.solution.x);
    assert_eq!(out.solution.evaluations, 1);
    let lone = Settings {
        swarm_size: 1,
        iterations: 50,
        ..Settings::default()
    };
    let out = solve(&problem, &lone, &mut NoObserver).unwrap();
    assert_eq!(out.solution.evaluations, 50);
}

fn setting_error(s: &Settings) -> &'static str {
    let problem = rosenbrock();
    let counted = Counted::new(&problem);
    let result = solve(&counted, s, &mut NoObserver);
    assert_eq!(counted.evaluations(), 0);
    match result {
        Err(Error::InvalidSetting { name, .. }) => name,
        other => panic!("expected an invalid setting, got {other:?}"),
    }
}

#[test]
fn invalid_settings_are_errors() {
    let d = Settings::default;
    assert_eq!(
        setting_error(&Settings {
            swarm_size: 0,
            ..d()
        }),
        "swarm_size"
    );
    assert_eq!(
        setting_error(&Settings {
            iterations: 0,
            ..d()
        }),
        "iterations"
    );
    assert_eq!(
        setting_error(&Settings {
            c1: f64::NAN,
            ..d()
        }),
        "c1"
    );
    assert_eq!(
        setting_error(&Settings {
            inertia_end: 2.0,
            ..d()
        }),
        "inertia_end"
    );
    assert_eq!(
        setting_error(&Settings {
            velocity_clamp: -1.0,
            ..d()
        }),
        "velocity_clamp"
    );
    let huge = Settings {
        velocity_clamp: 1e308,
        ..d()
    };
    assert_eq!(setting_error(&huge), "velocity_clamp");
}

fn problem_error(lower: Vec<f64>, upper: Vec<f64>) -> String {
    let problem = Boxed {
        lower,
        upper,
        f: |_: &[f64]| unconstrained(0.0),
    };
    match solve(&problem, &Settings::default(), &mut NoObserver) {
        Err(Error::InvalidProblem(reason)) => reason,
        other => panic!("expected an invalid problem, got {other:?}"),
    }
}

/// A problem whose declared dimension disagrees with its bounds.
struct Misdeclared;

impl Problem for Misdeclared {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &[0.0, 0.0],
            upper: &[1.0, 1.0],
        }
    }
    fn dim(&self) -> usize {
        3
    }
    fn evaluate(&self, _: &[f64]) -> Evaluation {
        unconstrained(0.0)
    }
}

#[test]
fn invalid_bounds_are_errors() {
    assert!(problem_error(vec![0.0, 1.0], vec![1.0, 0.5]).contains("variable 1"));
    assert!(problem_error(vec![0.0, f64::NAN], vec![1.0, 1.0]).contains("finite"));
    assert!(problem_error(vec![0.0], vec![f64::INFINITY]).contains("finite"));
    assert!(problem_error(vec![-1e308], vec![1e308]).contains("overflows"));
    assert!(problem_error(vec![], vec![]).contains("no variables"));
    assert!(problem_error(vec![0.0, 0.0], vec![1.0]).contains("bounds"));
    let result = solve(&Misdeclared, &Settings::default(), &mut NoObserver);
    assert!(
        matches!(result, Err(Error::InvalidProblem(_))),
        "{result:?}"
    );
}

#[test]
fn an_unusable_initial_particle_is_an_error() {
    let problem = rosenbrock();
    let s = Settings::default();
    for bad in [&[0.0][..], &[0.0, 0.0, 0.0], &[f64::NAN, 0.0]] {
        let result = solve_from(&problem, &s, Some(bad), &mut NoObserver);
        assert!(
            matches!(
                result,
                Err(Error::InvalidSetting {
                    name: "initial",
                    ..
                })
            ),
            "{result:?}"
        );
    }
}
