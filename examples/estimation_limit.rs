//! How close does the `pso+sqp` closed loop come to the best strike the
//! observations allow (issue 13)? For each seed of a Kalman scenario it
//! flies the closed loop, then scores, against the same true target, a
//! planner that strikes exactly at the bound around a prediction:
//!
//! - **last replan**: the prediction the loop's last replan planned
//!   against (the observations up to that moment);
//! - **all fixes**: the filter over every fix up to the strike itself, the
//!   limit of a replanning period of zero.
//!
//! Both vehicles then sit d_safe / 2 either side of the predicted centre
//! c on the loop's own strike line n, so the realised J2 is
//! max(‖(d_safe/2) n ± e‖), e = c − p_T. It also prints the filter's
//! spread of e·n at the strike (σ_n, from its covariance at the last
//! replan) and the hits such a planner can expect on average over noise
//! realisations, Σ P(|e·n| ≤ hit tolerance) (|e| ≪ d_safe).
//!
//! ```text
//! cargo run --release --example estimation_limit -- scenarios/moving-kalman.toml 30 [first seed]
//! ```
use rayon::prelude::*;
use uaav_auv_bench::bench::matrix::solve_unit;
use uaav_auv_bench::harness::{planner_track_for_seed, Method, Overrides, RunRecord};
use uaav_auv_bench::harness::{RunSettings, Solver};
use uaav_auv_bench::model::real::{norm3, sub3};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::target::filter_up_to;

/// One seed's realised strike and the exact planners' strikes.
struct Seed {
    seed: u64,
    realised_j2: f64,
    last_replan_j2: f64,
    all_fixes_j2: f64,
    sigma_n: f64,
    hit_probability: f64,
    hit: bool,
}

/// J2 of a strike at the bound around a prediction off the truth by `e`,
/// on the line `n` (unit).
fn exact_strike_j2(half: f64, n: [f64; 3], e: [f64; 3]) -> f64 {
    let side = |s: f64| norm3(std::array::from_fn(|i| s * half * n[i] + e[i]));
    side(1.0).max(side(-1.0))
}

/// erf by Abramowitz and Stegun 7.1.26 (absolute error below 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    (1.0 - poly * (-x * x).exp()).copysign(x)
}

/// The closed-loop run of `seed` and its exact planners; `None` when the
/// closed loop did not strike feasibly.
fn measure(scenario: &Scenario, seed: u64) -> Option<Seed> {
    let overrides = Overrides {
        seed: Some(seed),
        ..Overrides::default()
    };
    let settings = RunSettings::new(scenario, &overrides);
    let records = solve_unit(
        scenario,
        Method::TwoPhase,
        &settings,
        &[Solver::PsoSqpClosedLoop],
    )
    .expect("the closed loop runs");
    let record: &RunRecord = records.first()?;
    let o = &record.outcome;
    if !o.feasible {
        return None;
    }
    let (uaav, auv) = o.terminal?;
    let (truth, planned, t) = (o.target_true?, o.target_planned?, o.strike_time?);
    let line = sub3(uaav.position, auv.position);
    let n = line.map(|v| v / norm3(line));
    let half = scenario.lower_bound_m();
    let last = record.closed_loop.as_ref()?.replans.last()?.time_s;
    let kalman = scenario.kalman_settings()?;
    let every_fix = planner_track_for_seed(scenario, seed, t);
    let all = every_fix.track.position(t);
    let at_last = filter_up_to(&every_fix.measurements, last, &kalman)?;
    let sigma_n = at_last.prediction_sigma_along(t, n);
    let tolerance = scenario.mission.hit_tolerance_m + scenario.target.radius_m - half;
    Some(Seed {
        seed,
        realised_j2: o.j2?,
        last_replan_j2: exact_strike_j2(half, n, sub3(planned, truth)),
        all_fixes_j2: exact_strike_j2(half, n, sub3(all, truth)),
        sigma_n,
        hit_probability: erf(tolerance / (sigma_n * std::f64::consts::SQRT_2)),
        hit: o.hit,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scenario = Scenario::load(args[0].as_ref()).expect("a valid scenario");
    let count: u64 = args.get(1).map_or(30, |s| s.parse().expect("a seed count"));
    let first: u64 = args.get(2).map_or(0, |s| s.parse().expect("a first seed"));
    let seeds: Vec<Seed> = (first..first + count)
        .into_par_iter()
        .filter_map(|seed| measure(&scenario, seed))
        .collect();
    let limit = scenario.target.radius_m + scenario.mission.hit_tolerance_m;
    let lb = scenario.lower_bound_m();
    println!("seed | realised J2 | exact at last replan | exact on all fixes | sigma_n | P(hit)");
    for s in &seeds {
        println!(
            "{} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3}",
            s.seed, s.realised_j2, s.last_replan_j2, s.all_fixes_j2, s.sigma_n, s.hit_probability
        );
    }
    let hits = |f: &dyn Fn(&Seed) -> f64| seeds.iter().filter(|s| f(s) <= limit + 1e-12).count();
    let gap = |f: &dyn Fn(&Seed) -> f64| median(seeds.iter().map(|s| f(s) - lb).collect());
    println!(
        "{}: {} feasible closed loops of {count}; hits: realised {} (outcome {}), exact at last replan {}, exact on all fixes {}, expected {:.1}; gap medians {:.3}, {:.3}, {:.3} m; sigma_n median {:.3} m",
        scenario.name,
        seeds.len(),
        hits(&|s| s.realised_j2),
        seeds.iter().filter(|s| s.hit).count(),
        hits(&|s| s.last_replan_j2),
        hits(&|s| s.all_fixes_j2),
        seeds.iter().map(|s| s.hit_probability).sum::<f64>(),
        gap(&|s| s.realised_j2),
        gap(&|s| s.last_replan_j2),
        gap(&|s| s.all_fixes_j2),
        median(seeds.iter().map(|s| s.sigma_n).collect()),
    );
}
