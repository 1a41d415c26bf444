//! Measures the two-phase `pso+sqp` refinement over seeds under variants
//! of the SQP's settings (README, "Settings of the refinement"): the PSO
//! runs once per seed, then every variant refines the same PSO runs.
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release --example refine_settings -- \
//!     scenarios/static.toml 30 default no-screen iterative-refinement qdldl tol-1e-7 \
//!     stall-30+stall-tol-1e-4 no-equilibration no-presolve
//! ```
//!
//! A variant is `default` or `+`-joined changes of the scenario's `[sqp]`
//! settings (see [`apply`]). With `--whole` before the scenario, the
//! whole method's `pso+sqp` refinement instead (its PSO once per seed,
//! every variant refining the same PSO runs). With `--trace` first, each
//! seed's first-phase refinement is printed too, iteration by iteration
//! (the input of `tools/ipopt/compare_phase1.py`).
use uaav_auv_bench::harness::{refine_two_phase, run_two_phase, Overrides, RunSettings};
use uaav_auv_bench::harness::{refine_whole, run_whole};
use uaav_auv_bench::harness::{Refinement, RunRecord};
use uaav_auv_bench::model::Family;
use uaav_auv_bench::scenario::Scenario;

/// Applies the `+`-joined changes of `variant` to the scenario's `[sqp]`.
fn apply(variant: &str, sqp: &mut uaav_auv_bench::scenario::SqpSettings) {
    let settings = &mut sqp.solver;
    for change in variant.split('+') {
        match change {
            "default" => {}
            "subgrid-safety" => sqp.refinement.subgrid_safety = true,
            "debris-in-water-only" => sqp.refinement.debris_rows_in_air = false,
            "no-screen" => settings.screen_rows = false,
            "iterative-refinement" => settings.subproblem_iterative_refinement = true,
            "qdldl" => settings.subproblem_linear_solver = sqp::LinearSolver::Qdldl,
            "no-equilibration" => settings.subproblem_equilibration = false,
            "no-presolve" => settings.subproblem_presolve = false,
            "no-stop-at-bound" => sqp.refinement.stop_at_bound_m = 0.0,
            "stop-at-bound-1e-4" => sqp.refinement.stop_at_bound_m = 1e-4,
            "stop-at-bound-1e-6" => sqp.refinement.stop_at_bound_m = 1e-6,
            "tol-1e-7" => settings.subproblem_tolerance = 1e-7,
            "tol-1e-6" => settings.subproblem_tolerance = 1e-6,
            "tol-1e-8" => settings.subproblem_tolerance = 1e-8,
            "max-iterations-100" => settings.max_iterations = 100,
            "max-iterations-200" => settings.max_iterations = 200,
            "istall-30" => settings.infeasible_stall_iterations = 30,
            "istall-50" => settings.infeasible_stall_iterations = 50,
            "istall-20" => settings.infeasible_stall_iterations = 20,
            "istall-80" => settings.infeasible_stall_iterations = 80,
            "istall-20-5pc" => {
                settings.infeasible_stall_iterations = 20;
                settings.infeasible_stall_fraction = 0.05;
            }
            "stall-5" => settings.stall_iterations = 5,
            "stall-7" => settings.stall_iterations = 7,
            "no-correction" => settings.second_order_correction = false,
            "corrections-2" => settings.correction_rounds = 2,
            "corrections-4" => settings.correction_rounds = 4,
            "penalty-10" => settings.penalty = 10.0,
            "penalty-100" => settings.penalty = 100.0,
            "start-multipliers" => settings.start_multipliers = true,
            "backtrack-0" => settings.backtracking_steps = 0,
            "backtrack-1" => settings.backtracking_steps = 1,
            "backtrack-3" => settings.backtracking_steps = 3,
            // The scenario's `sqp.backtracking_bisections`: phase 2's and
            // the whole method's; phase 1 takes its own key (`phase1-*`).
            "bisect-2" => settings.backtracking_bisections = 2,
            "bisect-3" => settings.backtracking_bisections = 3,
            "bisect-4" => settings.backtracking_bisections = 4,
            "shrink-past-backtracks" => settings.shrink_past_backtracks = true,
            "halvings-first" => settings.halvings_first = true,
            "correction-new-solver" => settings.correction_keeps_solver = false,
            "reuse" => settings.subproblem_reuse = true,
            "phase1-no-reuse" => sqp.refinement.phase1_subproblem_reuse = false,
            "phase1-descend" => {
                sqp.refinement.phase1_tf1 = uaav_auv_bench::scenario::Phase1Tf1::Descend;
            }
            "phase1-start-cell" => {
                sqp.refinement.phase1_tf1 = uaav_auv_bench::scenario::Phase1Tf1::StartCell;
            }
            "phase1-corrections-first" => sqp.refinement.phase1_halvings_first = false,
            "phase1-rejected-only" => {
                let r = &mut sqp.refinement;
                (r.phase1_correction_below_ratio, r.phase1_correction_rounds) = (0.0, 1);
                r.phase1_stall_iterations = settings.stall_iterations;
            }
            "phase1-below-0.5" => sqp.refinement.phase1_correction_below_ratio = 0.5,
            "floor-1e4" => settings.correction_ratio_floor = -1e4,
            "floor-1e3" => settings.correction_ratio_floor = -1e3,
            "phase1-floor-off" => sqp.refinement.phase1_correction_ratio_floor = f64::NEG_INFINITY,
            "phase1-floor-3e3" => sqp.refinement.phase1_correction_ratio_floor = -3e3,
            "phase1-floor-3e4" => sqp.refinement.phase1_correction_ratio_floor = -3e4,
            "phase1-rounds-2" => sqp.refinement.phase1_correction_rounds = 2,
            "phase1-rounds-3" => sqp.refinement.phase1_correction_rounds = 3,
            "phase1-no-bisect" => sqp.refinement.phase1_backtracking_bisections = 0,
            "phase1-bisect-2" => sqp.refinement.phase1_backtracking_bisections = 2,
            "phase1-stall-5" => sqp.refinement.phase1_stall_iterations = 5,
            "phase1-stall-3" => sqp.refinement.phase1_stall_iterations = 3,
            "phase1-stall-4" => sqp.refinement.phase1_stall_iterations = 4,
            "phase1-stall-7" => sqp.refinement.phase1_stall_iterations = 7,
            "phase1-stall-10" => sqp.refinement.phase1_stall_iterations = 10,
            "margin-1e-6" => settings.row_margin = 1e-6,
            "margin-1e-5" => settings.row_margin = 1e-5,
            "margin-1e-4" => settings.row_margin = 1e-4,
            "margin-1e-3" => settings.row_margin = 1e-3,
            "regrow-1" => settings.regrow_delay = 1,
            "regrow-2" => settings.regrow_delay = 2,
            "radius-0.03" => settings.trust_radius_initial = 0.03,
            "radius-0.3" => settings.trust_radius_initial = 0.3,
            "radius-0.01" => settings.trust_radius_initial = 0.01,
            "j2-far-0" => sqp.refinement.j2_subproblem_tolerance_far = 0.0,
            "j2-far-1e-5" => sqp.refinement.j2_subproblem_tolerance_far = 1e-5,
            "j2-far-1e-7" => sqp.refinement.j2_subproblem_tolerance_far = 1e-7,
            "phase1-far-0" => sqp.refinement.phase1_subproblem_tolerance_far = 0.0,
            "phase1-far-1e-4" => sqp.refinement.phase1_subproblem_tolerance_far = 1e-4,
            "phase1-far-1e-5" => sqp.refinement.phase1_subproblem_tolerance_far = 1e-5,
            "phase1-far-1e-7" => sqp.refinement.phase1_subproblem_tolerance_far = 1e-7,
            "phase1-far-1e-8" => sqp.refinement.phase1_subproblem_tolerance_far = 1e-8,
            "phase2-radius-0.1" => sqp.refinement.phase2_trust_radius_initial = 0.1,
            "phase2-radius-0.01" => sqp.refinement.phase2_trust_radius_initial = 0.01,
            "stall-tol-3e-3" => settings.stall_tolerance = 3e-3,
            "stall-30" => settings.stall_iterations = 30,
            "stall-tol-1e-4" => settings.stall_tolerance = 1e-4,
            "stall-tol-3e-4" => settings.stall_tolerance = 3e-4,
            other => panic!("unknown change {other:?}"),
        }
    }
}

/// Median and 95th percentile (nearest rank).
fn quantiles(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
    (at(0.5), at(0.95))
}

/// One phase's refinements of a variant.
#[derive(Default)]
struct Phase {
    wall: Vec<f64>,
    iterations: Vec<f64>,
    objective: Vec<f64>,
    interior_point: Vec<f64>,
    corrections: Vec<f64>,
    /// New Clarabel solvers, summed.
    set_ups: usize,
    /// Clarabel's solve time and interior-point iterations, summed.
    clarabel: (f64, u32),
    model_share: Vec<f64>,
    setup_share: Vec<f64>,
    solve_share: Vec<f64>,
}

impl Phase {
    fn add(&mut self, r: &Refinement) {
        let t = &r.timing;
        self.wall.push(r.wall_time_s);
        self.iterations.push(r.iterations as f64);
        self.objective.push(r.objective);
        let qps: u32 = r.log.iter().map(|l| l.subproblem_iterations).sum();
        self.interior_point
            .push(qps as f64 / r.log.len().max(1) as f64);
        self.clarabel.0 += r.log.iter().map(|l| l.subproblem_time_s).sum::<f64>();
        self.clarabel.1 += qps;
        let corrections: usize = r.log.iter().map(|l| l.corrections).sum();
        self.corrections.push(corrections as f64);
        self.set_ups += t.subproblem_set_ups;
        self.model_share.push(t.model_s / r.wall_time_s);
        self.setup_share.push(t.subproblem_setup_s / r.wall_time_s);
        self.solve_share.push(t.subproblem_solve_s / r.wall_time_s);
    }

    fn describe(&self) -> String {
        let (median, p95) = quantiles(self.wall.clone());
        let total: f64 = self.wall.iter().sum();
        format!(
            "total {:.0} ms, median {:.0} ms, p95 {:.0} ms, {:.0} iterations ({:.0} in all; {} Clarabel iterations in the kept starts), \
             {:.0} corrections, {} Clarabel set-ups in all, {:.1} Clarabel iterations per subproblem of {:.0} µs each; \
             time: model {:.0}%, Clarabel set-up {:.0}%, solve {:.0}%; median J {:.4}, mean J {:.4}",
            1e3 * total,
            1e3 * median,
            1e3 * p95,
            quantiles(self.iterations.clone()).0,
            self.iterations.iter().sum::<f64>(),
            self.clarabel.1,
            quantiles(self.corrections.clone()).0,
            self.set_ups,
            quantiles(self.interior_point.clone()).0,
            1e6 * self.clarabel.0 / f64::from(self.clarabel.1.max(1)),
            100.0 * quantiles(self.model_share.clone()).0,
            100.0 * quantiles(self.setup_share.clone()).0,
            100.0 * quantiles(self.solve_share.clone()).0,
            quantiles(self.objective.clone()).0,
            self.objective.iter().sum::<f64>() / self.objective.len().max(1) as f64,
        )
    }
}

/// One line for the first phase's refinement of `seed` (its time and
/// result, as `tools/ipopt/compare_phase1.py` reads them), then one per
/// SQP iteration of the start that was kept.
fn print_trace(seed: u64, r: &Refinement) {
    println!(
        "seed {seed} refinement {:.3} ms objective {:.9} status {:?} starts {}",
        1e3 * r.wall_time_s,
        r.objective,
        r.status,
        r.starts
    );
    for l in &r.log {
        println!(
            "  it {:2} J {:.6} violation {:.2e} radius {:.3e} accepted {} ratio {:.3} {} {} interior-point iterations {:.0} µs, {} corrections, {} backtracks",
            l.iteration,
            l.objective,
            l.max_violation,
            l.trust_radius,
            u8::from(l.accepted),
            l.ratio,
            l.subproblem_status,
            l.subproblem_iterations,
            1e6 * l.subproblem_time_s,
            l.corrections,
            l.backtracks
        );
    }
}

/// The families of the between-samples check (SPEC §3).
const BETWEEN: [Family; 4] = [
    Family::Submerged,
    Family::Debris,
    Family::Seabed,
    Family::Separation,
];

/// The PSO runs of seeds `0..seeds`, of the whole method or the two-phase one.
fn pso_runs(scenario: &Scenario, seeds: u64, whole: bool) -> Vec<(RunSettings, RunRecord)> {
    (0..seeds)
        .map(|seed| {
            let overrides = Overrides {
                seed: Some(seed),
                ..Overrides::default()
            };
            let run = RunSettings::new(scenario, &overrides);
            let record = if whole {
                run_whole(scenario, &run)
            } else {
                run_two_phase(scenario, &run)
            };
            (run, record.expect("the PSO runs"))
        })
        .collect()
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let trace = args.first().is_some_and(|a| a == "--trace");
    if trace {
        args.remove(0);
    }
    let whole = args.first().is_some_and(|a| a == "--whole");
    if whole {
        args.remove(0);
    }
    let [path, seeds, variants @ ..] = &args[..] else {
        panic!("usage: refine_settings [--trace] [--whole] SCENARIO SEEDS VARIANT...");
    };
    let scenario = Scenario::load(path.as_ref()).expect("a valid scenario");
    let seeds: u64 = seeds.parse().expect("a seed count");
    let runs = pso_runs(&scenario, seeds, whole);
    for variant in variants {
        let mut edited = scenario.clone();
        apply(variant, &mut edited.sqp);
        let (mut phase1, mut phase2, mut at_bound) = (Phase::default(), Phase::default(), 0);
        let mut between = [0.0_f64; 4];
        let mut misses = Vec::new();
        for (run, pso) in &runs {
            let record = if whole {
                refine_whole(&edited, run, pso)
            } else {
                refine_two_phase(&edited, run, pso)
            };
            let record = record.expect("the refinement runs");
            let o = &record.outcome;
            let gap = o.j2_planned.or(o.j2).map(|j| j - scenario.lower_bound_m());
            let hit = o.feasible && gap.is_some_and(|g| g <= 1e-3);
            at_bound += usize::from(hit);
            if !hit {
                misses.push(run.seed);
            }
            for (w, f) in between.iter_mut().zip(BETWEEN) {
                *w = w.max(o.between_samples.worst(f));
            }
            if trace {
                if let Some(r) = record.phases[0].refinement.as_ref() {
                    print_trace(run.seed, r);
                }
            }
            let refinements = record.phases.iter().map(|p| p.refinement.as_ref());
            for (phase, r) in [&mut phase1, &mut phase2].into_iter().zip(refinements) {
                r.into_iter().for_each(|r| phase.add(r));
            }
        }
        println!(
            "{} — {variant}: {at_bound}/{seeds} at the bound (misses: seeds {misses:?}); worst between samples: \
             Eq. 9 {:.3}, Eq. 11 {:.3}, Eq. 12 {:.3}, Eq. 13 {:.3} m",
            scenario.name, between[0], between[1], between[2], between[3]
        );
        if whole {
            println!("  whole: {}", phase1.describe());
        } else {
            println!("  phase 2: {}", phase2.describe());
            println!("  phase 1: {}", phase1.describe());
        }
    }
}
