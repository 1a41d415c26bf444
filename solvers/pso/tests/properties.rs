//! Invariants over random boxes (some with fixed variables) and seeds.

mod common;

use common::*;
use nlp::{Evaluation, History, Problem};
use proptest::prelude::*;
use pso::{fitness, solve, ConstraintHandling, IterationRecord, Settings};

fn boxes() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    prop::collection::vec(
        (-100.0..100.0f64, prop_oneof![Just(0.0), 0.0..50.0f64]),
        1..6,
    )
    .prop_map(|sides| sides.into_iter().map(|(l, w)| (l, l + w)).unzip())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_swarm_stays_in_its_box_and_its_best_never_worsens(
        (lower, upper) in boxes(),
        seed in any::<u64>(),
        swarm_size in 1usize..12,
        iterations in 1usize..15,
        flat in any::<bool>(),
        velocity_clamp in 0.01..2.0f64,
    ) {
        let problem = Boxed {
            lower: lower.clone(),
            upper: upper.clone(),
            f: |x: &[f64]| Evaluation {
                objective: x.iter().map(|v| v.sin() * v).sum(),
                violation: (x.iter().sum::<f64>() - 10.0).max(0.0),
            },
        };
        let handling = if flat { ConstraintHandling::Flat } else { ConstraintHandling::Graded };
        let s = Settings {
            swarm_size, iterations, seed, velocity_clamp,
            constraint_handling: handling,
            ..Settings::default()
        };
        let mut history = History::<IterationRecord>::default();
        let out = solve(&problem, &s, &mut history).unwrap();
        let inside = |x: &[f64]| x.iter().zip(&lower).zip(&upper).all(|((v, l), u)| l <= v && v <= u);
        prop_assert!(inside(&out.solution.x));
        prop_assert!(out.final_positions.iter().all(|x| inside(x)));
        prop_assert_eq!(problem.evaluate(&out.solution.x), out.solution.evaluation);
        prop_assert_eq!(out.best_fitness, fitness(&out.solution.evaluation, &s));
        prop_assert_eq!(history.0.len(), iterations);
        for pair in history.0.windows(2) {
            prop_assert!(pair[1].best_fitness <= pair[0].best_fitness);
        }
        for e in &out.final_evaluations {
            prop_assert!(out.best_fitness <= fitness(e, &s));
        }
    }
}
