//! The same seed gives bit-identical results whatever the thread count.

mod common;

use common::*;
use nlp::{Evaluation, History, NoObserver};
use pso::{solve, BoundHandling, IterationRecord, Outcome, Settings};

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

fn eval_bits(e: &[Evaluation]) -> Vec<(u64, u64)> {
    e.iter()
        .map(|e| (e.objective.to_bits(), e.violation.to_bits()))
        .collect()
}

fn assert_identical(a: &Outcome, b: &Outcome) {
    assert_eq!(bits(&a.solution.x), bits(&b.solution.x));
    assert_eq!(a.best_fitness.to_bits(), b.best_fitness.to_bits());
    assert_eq!(
        eval_bits(&a.final_evaluations),
        eval_bits(&b.final_evaluations)
    );
    for (p, q) in a.final_positions.iter().zip(&b.final_positions) {
        assert_eq!(bits(p), bits(q));
    }
    assert_eq!(a, b);
}

fn settings(seed: u64) -> Settings {
    Settings {
        seed,
        swarm_size: 64,
        iterations: 60,
        ..Settings::default()
    }
}

fn run_in_pool(threads: usize, seed: u64) -> (Outcome, Vec<IterationRecord>) {
    run_with(threads, &settings(seed))
}

fn run_with(threads: usize, settings: &Settings) -> (Outcome, Vec<IterationRecord>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let problem = shifted_sphere(vec![0.1, -0.2, 0.3, -0.4, 0.5, -0.6]);
    pool.install(|| {
        let mut history = History::default();
        let out = solve(&problem, settings, &mut history).unwrap();
        (out, history.0)
    })
}

#[test]
fn the_same_seed_twice_gives_the_same_outcome() {
    let a = solve(&rosenbrock(), &settings(7), &mut NoObserver).unwrap();
    let b = solve(&rosenbrock(), &settings(7), &mut NoObserver).unwrap();
    assert_identical(&a, &b);
}

#[test]
fn thread_count_does_not_change_the_result() {
    for seed in [0, 11] {
        let (one, h1) = run_in_pool(1, seed);
        let (two, h2) = run_in_pool(2, seed);
        let (five, h5) = run_in_pool(5, seed);
        assert_identical(&one, &two);
        assert_identical(&one, &five);
        assert_eq!(h1, h2);
        assert_eq!(h1, h5);
    }
}

/// Runs `settings` on one thread and on `threads`, asserts the outcomes
/// and histories identical, and returns the one-thread outcome.
fn same_on(threads: usize, settings: &Settings) -> Outcome {
    let (one, h1) = run_with(1, settings);
    let (many, hn) = run_with(threads, settings);
    assert_identical(&one, &many);
    assert_eq!(h1, hn);
    one
}

#[test]
fn every_bound_handling_is_independent_of_the_thread_count() {
    for handling in [BoundHandling::Reflect, BoundHandling::Redraw] {
        let s = Settings {
            bound_handling: handling,
            ..settings(3)
        };
        let one = same_on(3, &s);
        let (paper, _) = run_with(1, &settings(3));
        assert_ne!(bits(&one.solution.x), bits(&paper.solution.x), "{handling}");
    }
}

#[test]
fn a_ring_neighbourhood_is_independent_of_the_thread_count() {
    let s = Settings {
        neighbourhood: 2,
        ..settings(5)
    };
    let one = same_on(2, &s);
    let (whole, _) = run_with(1, &settings(5));
    assert_ne!(bits(&one.solution.x), bits(&whole.solution.x));
    // A ring spanning the swarm is the whole swarm's best.
    let spanning = Settings {
        neighbourhood: 32,
        ..settings(5)
    };
    assert_identical(&run_with(1, &spanning).0, &whole);
}

#[test]
fn different_seeds_give_different_swarms() {
    let a = solve(&rosenbrock(), &settings(1), &mut NoObserver).unwrap();
    let b = solve(&rosenbrock(), &settings(2), &mut NoObserver).unwrap();
    assert_ne!(bits(&a.solution.x), bits(&b.solution.x));
    assert_ne!(a.final_positions, b.final_positions);
}

/// Two iterations written out from the documented draw order: for each
/// particle and variable, position then velocity; then for each particle
/// and variable, `r1` then `r2`; `initial` overrides particle 0 after its
/// draws.
fn by_hand(lower: &[f64], upper: &[f64], s: &Settings, initial: Option<&[f64]>) -> Vec<Vec<f64>> {
    use rand::{Rng, SeedableRng};
    let f = |x: &[f64]| x.iter().map(|v| (v - 0.3) * (v - 0.3)).sum::<f64>();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s.seed);
    let vmax: Vec<f64> = lower
        .iter()
        .zip(upper)
        .map(|(l, u)| s.velocity_clamp * (u - l))
        .collect();
    let mut x = vec![vec![0.0; lower.len()]; s.swarm_size];
    let mut v = x.clone();
    for i in 0..s.swarm_size {
        for j in 0..lower.len() {
            x[i][j] = lower[j] + rng.random::<f64>() * (upper[j] - lower[j]);
            v[i][j] = (2.0 * rng.random::<f64>() - 1.0) * vmax[j];
        }
    }
    if let Some(x0) = initial {
        x[0] = x0.to_vec();
    }
    let mut g = 0;
    for i in 1..s.swarm_size {
        if f(&x[i]) < f(&x[g]) {
            g = i;
        }
    }
    let (pbest, gbest) = (x.clone(), x[g].clone());
    let w = s.inertia_end;
    for i in 0..s.swarm_size {
        for j in 0..lower.len() {
            let (r1, r2) = (rng.random::<f64>(), rng.random::<f64>());
            let vel = w * v[i][j]
                + s.c1 * r1 * (pbest[i][j] - x[i][j])
                + s.c2 * r2 * (gbest[j] - x[i][j]);
            let vel = vel.clamp(-vmax[j], vmax[j]);
            x[i][j] = (x[i][j] + vel).clamp(lower[j], upper[j]);
        }
    }
    x
}

#[test]
fn the_documented_draw_order_is_followed() {
    let (lower, upper) = (vec![-1.0, 0.0, 2.0], vec![1.0, 0.5, 3.0]);
    let problem = Boxed {
        lower: lower.clone(),
        upper: upper.clone(),
        f: |x: &[f64]| unconstrained(x.iter().map(|v| (v - 0.3) * (v - 0.3)).sum()),
    };
    let s = Settings {
        swarm_size: 4,
        iterations: 2,
        velocity_clamp: 0.4,
        seed: 99,
        ..Settings::default()
    };
    let cold = solve(&problem, &s, &mut NoObserver).unwrap();
    assert_eq!(cold.final_positions, by_hand(&lower, &upper, &s, None));
    let x0 = [0.3, 0.3, 2.0];
    let warm = pso::solve_from(&problem, &s, Some(&x0), &mut NoObserver).unwrap();
    assert_eq!(warm.final_positions, by_hand(&lower, &upper, &s, Some(&x0)));
}
