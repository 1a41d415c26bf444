//! Measures the two-phase PSO over seeds for a grid of bound handlings and
//! velocity clamps (issue 9): feasible missions, phase-2 J2 median, and
//! how many seeds end with tf2 on a bound of its box. One Markdown row per
//! scenario and setting. `--bounds`/`--clamps` set both phases unless
//! `--p1 BOUNDS:CLAMP` fixes phase 1's, when they set phase 2's only.
//! `--rings P1:P2,…` sets the ring radii of phase 1's and phase 2's social
//! term (0: the whole swarm's best).
//!
//! ```sh
//! cargo run --release --example pso_sweep -- --threads 2 --seeds 30 \
//!     --bounds absorb,reflect,redraw --clamps 1,0.5,0.3 scenarios/static.toml
//! cargo run --release --example pso_sweep -- --paper scenarios/static.toml
//! cargo run --release --example pso_sweep -- --seeds 90 --rings 0:0,4:8 scenarios/static.toml
//! ```

use std::path::PathBuf;
use uaav_auv_bench::harness::{planner_track, run_two_phase, Overrides, RunRecord, RunSettings};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::final_time_box::phase2_box;

struct Args {
    scenarios: Vec<PathBuf>,
    seeds: u64,
    bounds: Vec<Option<pso::BoundHandling>>,
    clamps: Vec<Option<f64>>,
    rings: Vec<Option<(usize, usize)>>,
    paper: bool,
    iterations: Option<usize>,
    threads: usize,
    phase1: Option<(pso::BoundHandling, f64)>,
}

fn parse() -> Args {
    let mut a = Args {
        scenarios: Vec::new(),
        seeds: 30,
        bounds: vec![None],
        clamps: vec![None],
        rings: vec![None],
        paper: false,
        iterations: None,
        threads: 2,
        phase1: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = || it.next().expect("a value after the flag");
        match arg.as_str() {
            "--seeds" => a.seeds = value().parse().unwrap(),
            "--threads" => a.threads = value().parse().unwrap(),
            "--iterations" => a.iterations = Some(value().parse().unwrap()),
            "--paper" => a.paper = true,
            "--p1" => {
                let v = value();
                let (b, c) = v.split_once(':').expect("BOUNDS:CLAMP");
                a.phase1 = Some((b.parse().unwrap(), c.parse().unwrap()));
            }
            "--bounds" => {
                a.bounds = value()
                    .split(',')
                    .map(|b| Some(b.parse().unwrap()))
                    .collect()
            }
            "--rings" => {
                a.rings = value()
                    .split(',')
                    .map(|r| {
                        let (p1, p2) = r.split_once(':').expect("P1:P2");
                        Some((p1.parse().unwrap(), p2.parse().unwrap()))
                    })
                    .collect()
            }
            "--clamps" => {
                a.clamps = value()
                    .split(',')
                    .map(|c| Some(c.parse().unwrap()))
                    .collect()
            }
            path => a.scenarios.push(path.into()),
        }
    }
    a
}

/// One run's figures: feasible, phase-2 J2, tf2 and whether it sits on
/// the box's lower or upper end.
struct Figures {
    feasible: bool,
    phase1_feasible: bool,
    j2: Option<f64>,
    tf2: Option<f64>,
    on_lower: bool,
    on_upper: bool,
}

fn figures(scenario: &Scenario, settings: &RunSettings, r: &RunRecord) -> Figures {
    let o = &r.outcome;
    let mut f = Figures {
        feasible: o.feasible,
        phase1_feasible: r.phases[0].violations.feasible() && o.tf1.is_some(),
        j2: o.j2,
        tf2: None,
        on_lower: false,
        on_upper: false,
    };
    if let (Some(tf1), Some(end), [run1, _]) = (o.tf1, o.strike_time, &r.phases[..]) {
        let start = (
            &run1.samples.last().unwrap().uaav,
            &scenario.auv.start.state(),
        );
        let track = planner_track(scenario, tf1).track;
        let (lo, hi) = phase2_box(scenario, start, tf1, &track);
        let tf2 = end - tf1;
        let _ = settings;
        f.tf2 = Some(tf2);
        f.on_lower = tf2 - lo < 1e-6;
        f.on_upper = hi - tf2 < 1e-6;
    }
    f
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

fn show(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.1}"))
}

fn main() {
    let args = parse();
    rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build_global()
        .unwrap();
    println!(
        "| scenario | preset | bounds | clamp | rings | feasible | phase 1 feasible | J2 median, all with phase 2 (m) | J2 median, feasible (m) | tf2 median (s) | tf2 on lower / upper bound |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for path in &args.scenarios {
        let scenario = Scenario::load(path).expect("a valid scenario");
        for (bounds, clamp, rings) in grid(&args) {
            let rows: Vec<Figures> = (0..args.seeds)
                .map(|seed| {
                    let (b1, c1) = args
                        .phase1
                        .map_or((bounds, clamp), |(b, c)| (Some(b), Some(c)));
                    let own = !args.paper;
                    let overrides = Overrides {
                        seed: Some(seed),
                        iterations: args.iterations,
                        paper_pso: args.paper,
                        bound_handling: b1.filter(|_| own),
                        velocity_clamp: c1.filter(|_| own),
                        phase2_bound_handling: bounds.filter(|_| own),
                        phase2_velocity_clamp: clamp.filter(|_| own),
                        neighbourhood: rings.map(|r| r.0).filter(|_| own),
                        phase2_neighbourhood: rings.map(|r| r.1).filter(|_| own),
                        ..Overrides::default()
                    };
                    let settings = RunSettings::new(&scenario, &overrides);
                    let r = run_two_phase(&scenario, &settings).expect("a run");
                    figures(&scenario, &settings, &r)
                })
                .collect();
            let count = |p: fn(&Figures) -> bool| rows.iter().filter(|f| p(f)).count();
            let j2_all = median(rows.iter().filter_map(|f| f.j2).collect());
            let j2_ok = median(
                rows.iter()
                    .filter(|f| f.feasible)
                    .filter_map(|f| f.j2)
                    .collect(),
            );
            let tf2 = median(rows.iter().filter_map(|f| f.tf2).collect());
            let (preset, b, c) = if args.paper {
                ("paper", "absorb".to_string(), "1".to_string())
            } else {
                let p1 = args
                    .phase1
                    .map_or(String::new(), |(b, c)| format!("phase 1 {b} {c}, phase 2 "));
                let b = bounds.map_or("file".into(), |b| b.to_string());
                let c = clamp.map_or("file".into(), |c| c.to_string());
                ("-", format!("{p1}{b}"), c)
            };
            let rings = rings.map_or("file".into(), |(p1, p2)| format!("{p1}:{p2}"));
            println!(
                "| {} | {preset} | {b} | {c} | {rings} | {}/{} | {}/{} | {} | {} | {} | {} / {} |",
                scenario.name,
                count(|f| f.feasible),
                rows.len(),
                count(|f| f.phase1_feasible),
                rows.len(),
                show(j2_all),
                show(j2_ok),
                show(tf2),
                count(|f| f.on_lower),
                count(|f| f.on_upper),
            );
        }
    }
}

/// One cell of the grid: bound handling, clamp and ring radii.
type Setting = (
    Option<pso::BoundHandling>,
    Option<f64>,
    Option<(usize, usize)>,
);

/// Every combination of the bound handlings, clamps and ring radii asked for.
fn grid(args: &Args) -> Vec<Setting> {
    let mut out = Vec::new();
    for &b in &args.bounds {
        for &c in &args.clamps {
            for &r in &args.rings {
                out.push((b, c, r));
            }
        }
    }
    out
}
