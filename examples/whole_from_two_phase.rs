//! Does the whole transcription admit strikes at the bound? For each seed
//! the two-phase `pso+sqp` mission is mapped onto the whole method's
//! decision vector (tf = tf1 + tf2, t_c = tf1; the UAAV's controls read
//! at the whole collocation's times, phase 1's held sample controls before
//! t_c, phase 2's collocation after; the AUV's nodes are phase 2's, as its
//! collocation spans [t_c, tf] in both) and refined on
//! `WholeFreeContact` with the harness's settings of the whole method's
//! refinement (`RefinementStage::Whole`; README, "The whole method").
//!
//! ```text
//! cargo run --release --example whole_from_two_phase -- scenarios/static.toml 10
//! ```
use nlp::Problem;
use uaav_auv_bench::harness::{refine_two_phase, row_budget, run_two_phase, Overrides};
use uaav_auv_bench::harness::{RefinementStage, RunRecord, RunSettings};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::{Collocation, Transcription, WholeFreeContact};

/// Phase 2's collocated channel `channel` at unit time `u`.
fn phase2_control(x: &[f64], points: usize, channel: usize, u: f64) -> f64 {
    let at = Collocation::new(points).locate(u.clamp(0.0, 1.0));
    at.interpolate(&x[channel * points..(channel + 1) * points])
}

/// The two-phase mission `record` as a whole-method decision vector with
/// its contact time.
fn mapped(record: &RunRecord, points: usize) -> Vec<f64> {
    let (p1, p2) = (&record.phases[0], &record.phases[1]);
    let tf1 = p1.x[p1.x.len() - 1];
    let tf2 = p2.x[6 * points];
    let tf = tf1 + tf2;
    let mut x = vec![0.0; 6 * points + 2];
    for (m, &node) in Collocation::new(points).nodes().iter().enumerate() {
        let t = node * tf;
        let uaav = match p1.samples.iter().rev().find(|s| s.t <= t && t < tf1) {
            Some(s) => [s.uaav_control.q, s.uaav_control.r, s.uaav_control.a],
            None => std::array::from_fn(|c| phase2_control(&p2.x, points, c, (t - tf1) / tf2)),
        };
        for c in 0..3 {
            x[c * points + m] = uaav[c];
            x[(3 + c) * points + m] = p2.x[(3 + c) * points + m];
        }
    }
    x[6 * points] = tf;
    x[6 * points + 1] = tf1;
    x
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scenario = Scenario::load(args[0].as_ref()).expect("a valid scenario");
    let seeds: u64 = args.get(1).map_or(10, |s| s.parse().expect("a seed count"));
    let mut at_bound = 0;
    for seed in 0..seeds {
        let overrides = Overrides {
            seed: Some(seed),
            ..Overrides::default()
        };
        let run = RunSettings::new(&scenario, &overrides);
        let pso = run_two_phase(&scenario, &run).expect("the PSO runs");
        let two_phase = refine_two_phase(&scenario, &run, &pso).expect("the refinement runs");
        if two_phase.phases.len() < 2 {
            println!("seed {seed}: no two-phase mission");
            continue;
        }
        let planned = uaav_auv_bench::harness::planner_track_for_seed(&scenario, seed, 0.0);
        let free = WholeFreeContact::new(&scenario, run.points, planned.track)
            .with_rows(row_budget(&scenario));
        let x0 = mapped(&two_phase, run.points);
        let start = free.evaluate(&x0);
        let mut log = nlp::History::default();
        let settings = RefinementStage::Whole.settings(&scenario);
        let out = sqp::solve_lifted(&free, &x0, &settings, &mut log).expect("the refinement runs");
        let x = &out.solution.x;
        let (end, recorder) = free.record(x);
        let (j2, feasible) = (end.strike.j2(), recorder.violations.feasible());
        let gap = j2 - scenario.lower_bound_m();
        at_bound += usize::from(feasible && gap <= 1e-3);
        println!(
            "seed {seed}: start J2 {:.1} m, violation {:.3}; refined J2 {j2:.6} m, feasible \
             {feasible}, {} iterations, tf {:.2} s, t_c {:.2} s",
            start.objective,
            start.violation,
            out.solution.iterations,
            x[6 * run.points],
            x[6 * run.points + 1],
        );
    }
    println!("{at_bound} of {seeds} at the bound (gap <= 1e-3 m, verified by re-simulation)");
}
