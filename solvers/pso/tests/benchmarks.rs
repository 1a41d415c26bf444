//! Convergence on problems with known optima, at the default settings.

mod common;

use common::*;
use nlp::{NoObserver, Problem};
use pso::{solve, solve_from, Settings};

fn seeded(seed: u64) -> Settings {
    Settings {
        seed,
        ..Settings::default()
    }
}

fn max_error(x: &[f64], target: &[f64]) -> f64 {
    x.iter()
        .zip(target)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

// Measured over seeds 0..10: objective at most 1.1e-3, largest component
// error 0.026.
#[test]
fn shifted_sphere_8d_reaches_its_centre() {
    let centre: Vec<f64> = (0..8).map(|i| 0.5 * i as f64 - 1.7).collect();
    let problem = shifted_sphere(centre.clone());
    for seed in 0..10 {
        let out = solve(&problem, &seeded(seed), &mut NoObserver).unwrap();
        assert!(out.best_fitness < 5e-3, "seed {seed}: {}", out.best_fitness);
        let err = max_error(&out.solution.x, &centre);
        assert!(err < 0.1, "seed {seed}: x = {:?}", out.solution.x);
    }
}

// A ring of radius 2 spreads the best more slowly: measured over seeds
// 0..10, objective at most 0.030 (the whole swarm's: 1.1e-3), largest
// component error 0.11.
#[test]
fn a_ring_swarm_reaches_the_centre_of_the_shifted_sphere() {
    let centre: Vec<f64> = (0..8).map(|i| 0.5 * i as f64 - 1.7).collect();
    let problem = shifted_sphere(centre.clone());
    for seed in 0..10 {
        let settings = Settings {
            neighbourhood: 2,
            ..seeded(seed)
        };
        let out = solve(&problem, &settings, &mut NoObserver).unwrap();
        assert!(out.best_fitness < 0.05, "seed {seed}: {}", out.best_fitness);
        let err = max_error(&out.solution.x, &centre);
        assert!(err < 0.15, "seed {seed}: x = {:?}", out.solution.x);
    }
}

// Measured over seeds 0..10: objective at most 7e-6, component error 5.3e-3.
#[test]
fn bounded_rosenbrock_reaches_one_one() {
    for seed in 0..10 {
        let out = solve(&rosenbrock(), &seeded(seed), &mut NoObserver).unwrap();
        assert!(out.best_fitness < 1e-4, "seed {seed}: {}", out.best_fitness);
        let err = max_error(&out.solution.x, &[1.0, 1.0]);
        assert!(err < 0.02, "seed {seed}: x = {:?}", out.solution.x);
    }
}

#[test]
fn an_optimum_on_the_bounds_is_reached_exactly() {
    let problem = Boxed {
        lower: vec![-1.0, 0.5, -3.0, 0.0],
        upper: vec![2.0, 4.0, 3.0, 1.0],
        f: |x: &[f64]| {
            let sq = (x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2) + x[2].powi(2);
            unconstrained(sq - x[3])
        },
    };
    let expected = [2.0, 0.5, 0.0, 1.0];
    for seed in 0..5 {
        let out = solve(&problem, &seeded(seed), &mut NoObserver).unwrap();
        let x = &out.solution.x;
        assert_eq!((x[0], x[1], x[3]), (2.0, 0.5, 1.0), "seed {seed}: {x:?}");
        assert!(max_error(x, &expected) < 1e-3, "seed {seed}: {x:?}");
    }
}

#[test]
fn a_fixed_variable_keeps_its_value() {
    let problem = Boxed {
        lower: vec![-1.0, 0.25, -1.0],
        upper: vec![1.0, 0.25, 1.0],
        f: |x: &[f64]| unconstrained(x.iter().map(|v| (v - 0.5).powi(2)).sum()),
    };
    let out = solve(&problem, &seeded(4), &mut NoObserver).unwrap();
    assert_eq!(out.solution.x[1], 0.25);
    assert!(out.final_positions.iter().all(|x| x[1] == 0.25));
    assert!(max_error(&out.solution.x, &[0.5, 0.25, 0.5]) < 1e-3);
    assert!(out.best_fitness.is_finite());
}

#[test]
fn an_initial_particle_at_the_optimum_is_kept() {
    let centre = vec![0.3, -1.2, 2.5, 4.0, -0.7];
    let problem = shifted_sphere(centre.clone());
    let settings = Settings {
        iterations: 5,
        swarm_size: 10,
        ..Settings::default()
    };
    let out = solve_from(&problem, &settings, Some(&centre), &mut NoObserver).unwrap();
    assert_eq!(out.solution.x, centre);
    assert_eq!(out.best_fitness, 0.0);
    let cold = solve(&problem, &settings, &mut NoObserver).unwrap();
    assert!(cold.best_fitness > 0.0);
}

#[test]
fn the_initial_particle_is_clamped_and_leaves_the_others_alone() {
    let problem = shifted_sphere(vec![0.0; 3]);
    let settings = Settings {
        iterations: 1,
        swarm_size: 6,
        ..Settings::default()
    };
    let initial = [9.0, -0.5, f64::NEG_INFINITY];
    let warm = solve_from(&problem, &settings, Some(&initial), &mut NoObserver).unwrap();
    let cold = solve(&problem, &settings, &mut NoObserver).unwrap();
    assert_eq!(warm.final_positions[0], vec![5.0, -0.5, -5.0]);
    assert_eq!(warm.final_positions[1..], cold.final_positions[1..]);
    assert_eq!(
        warm.final_evaluations[0],
        problem.evaluate(&[5.0, -0.5, -5.0])
    );
}
