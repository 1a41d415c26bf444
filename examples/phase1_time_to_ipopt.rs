//! Phase 1's refinement timed to the quality IPOPT reaches on the same
//! start (README, "Where the open issues' targets stand"): for each seed of
//! an IPOPT result file of `tools/ipopt/phase1_ipopt.py`, the harness's
//! phase-1 refinement of the PSO's point, with the time at which its
//! iterate is first feasible with a tf1 at or below IPOPT's, and the time
//! of the whole refinement.
//!
//! ```text
//! cargo run --release --example phase1_time_to_ipopt -- scenarios/static.toml ipopt1_static_same.csv
//! ```
//!
//! Run it on a quiet core (`RAYON_NUM_THREADS=1 taskset -c 0 …`): its times
//! are wall times.
use std::path::Path;
use std::time::Instant;

use uaav_auv_bench::harness::{row_budget, run_two_phase, Overrides, RefinementStage, RunSettings};
use uaav_auv_bench::report::stats::quantile;
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::Phase1FreeTime;

/// Each iteration's wall time since the start, objective and violation.
struct Clocked {
    start: Instant,
    iterations: Vec<(f64, f64, f64)>,
}

impl nlp::Observer<sqp::IterationRecord> for Clocked {
    fn observe(&mut self, _iteration: usize, r: &sqp::IterationRecord) {
        let t = self.start.elapsed().as_secs_f64();
        self.iterations.push((t, r.objective, r.max_violation));
    }
}

type Error = Box<dyn std::error::Error>;

/// One seed of IPOPT's CSV: the seed, its tf1 and its solve time (s).
type IpoptRow = (u64, f64, f64);

/// IPOPT's seeds, tf1 and solve times from its CSV.
fn ipopt_results(path: &Path) -> Result<Vec<IpoptRow>, Error> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let headers = reader.headers()?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or(format!("{}: no column {name}", path.display()))
    };
    let (seed, tf1, wall) = (column("seed")?, column("tf1")?, column("solve_wall_s")?);
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record?;
        rows.push((
            record[seed].parse()?,
            record[tf1].parse()?,
            record[wall].parse()?,
        ));
    }
    Ok(rows)
}

/// The median of `values` (`stats::quantile` at one half); `None` when
/// it falls among the infinite ones (seeds that never passed) or there
/// are none.
fn median(mut values: Vec<f64>) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    quantile(&values, 0.5).filter(|m| m.is_finite())
}

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().collect();
    let [_, scenario_path, ipopt_path] = args.as_slice() else {
        return Err("usage: phase1_time_to_ipopt SCENARIO.toml IPOPT1.csv".into());
    };
    let scenario = Scenario::load(Path::new(scenario_path))?;
    let settings = RefinementStage::Phase1.settings(&scenario);
    let results = ipopt_results(Path::new(ipopt_path))?;
    let (mut reached, mut full, mut ipopt) = (Vec::new(), Vec::new(), Vec::new());
    println!("seed  ipopt_tf1  our_tf1  ipopt_ms  ours_ms  ours_to_ipopt_tf1_ms");
    for (seed, ipopt_tf1, ipopt_wall) in results {
        let overrides = Overrides {
            seed: Some(seed),
            ..Overrides::default()
        };
        let run = RunSettings::new(&scenario, &overrides);
        let pso = run_two_phase(&scenario, &run)?;
        let free = Phase1FreeTime::new(&scenario, run.points).with_rows(row_budget(&scenario));
        let x0 = free.start(&pso.phases[0].x);
        let mut clock = Clocked {
            start: Instant::now(),
            iterations: Vec::new(),
        };
        let out = sqp::solve_lifted(&free, &x0, &settings, &mut clock)?;
        let total = clock.start.elapsed().as_secs_f64();
        let feasible = settings.feasibility_tolerance;
        let passed = clock
            .iterations
            .iter()
            .find(|&&(_, j, v)| v <= feasible && j <= ipopt_tf1)
            .map(|&(t, _, _)| t);
        let shown = passed.map_or("never".to_string(), |t| format!("{:.1}", 1e3 * t));
        println!(
            "{seed:4}  {ipopt_tf1:9.4}  {:7.4}  {:8.1}  {:7.1}  {shown}",
            out.objective,
            1e3 * ipopt_wall,
            1e3 * total
        );
        reached.push(passed.unwrap_or(f64::INFINITY));
        full.push(total);
        ipopt.push(ipopt_wall);
    }
    let passed = reached.iter().filter(|t| t.is_finite()).count();
    let ms = |values| median(values).map_or("never".to_string(), |m| format!("{:.1}", 1e3 * m));
    println!(
        "passed IPOPT's tf1 on {passed} of {} seeds; medians: to IPOPT's tf1 {} ms (never counted as never), our whole refinement {} ms, IPOPT {} ms",
        reached.len(),
        ms(reached),
        ms(full),
        ms(ipopt)
    );
    Ok(())
}
