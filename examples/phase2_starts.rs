//! Phase 2's refinement starts, for a solver outside this project (README,
//! "IPOPT on the same starts"): the two-phase `pso+sqp` run of each seed,
//! with phase 2's start states, final-time box, the PSO's phase-2 point
//! (where `pso+sqp` starts its refinement) and the refinement's result.
//!
//! ```text
//! cargo run --release --example phase2_starts -- export scenarios/static.toml 30 starts.json
//! cargo run --release --example phase2_starts -- check scenarios/static.toml points.txt
//! ```
//!
//! `check` reads lines `seed x_1 … x_{6D+1}` (phase-2 decision vectors
//! found elsewhere from those starts) and judges each by this project's
//! own simulation: J2 against the planned target, feasibility, the worst
//! family.
use std::fmt::Write as _;
use std::time::Instant;

use uaav_auv_bench::harness::{
    planner_track_for_seed, refine_two_phase, run_two_phase, Overrides, RunRecord, RunSettings,
};
use uaav_auv_bench::model::{Family, State};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::{Phase2, Transcription};

/// One seed's phase 2 as `pso+sqp` solves it.
struct Start {
    seed: u64,
    phase2: Phase2,
    /// The PSO's phase-2 best: the refinement's first start.
    x_pso: Vec<f64>,
    refined: RunRecord,
    /// Wall time of `refine_two_phase` for the whole seed (both phases).
    refine_wall_s: f64,
}

fn start(scenario: &Scenario, seed: u64) -> Start {
    let overrides = Overrides {
        seed: Some(seed),
        ..Overrides::default()
    };
    let run = RunSettings::new(scenario, &overrides);
    let pso = run_two_phase(scenario, &run).expect("the PSO runs");
    let clock = Instant::now();
    let refined = refine_two_phase(scenario, &run, &pso).expect("the refinement runs");
    let refine_wall_s = clock.elapsed().as_secs_f64();
    let tf1 = refined.outcome.tf1.expect("a refined phase 1 with a contact");
    let uaav = refined.phases[0].samples.last().expect("samples").uaav;
    let planned = planner_track_for_seed(scenario, seed, tf1);
    let phase2 = Phase2::new(
        scenario,
        run.points,
        (uaav, scenario.auv.start.state()),
        tf1,
        planned.track,
    );
    let mut history = nlp::History::default();
    let x_pso = pso::solve(&phase2, &run.pso_for_stage(2), &mut history)
        .expect("the phase-2 PSO runs")
        .solution
        .x;
    Start {
        seed,
        phase2,
        x_pso,
        refined,
        refine_wall_s,
    }
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn state(s: &State<f64>) -> String {
    list(&[s.position[0], s.position[1], s.position[2], s.speed, s.theta, s.phi])
}

/// One seed as a JSON object.
fn json(s: &Start) -> String {
    let p2 = &s.phase2;
    let (strike, recorder) = p2.record(&s.x_pso);
    let refined = &s.refined.phases[1];
    let r = refined.refinement.as_ref().expect("phase 2 was refined");
    let bounds = nlp::Problem::bounds(p2);
    let mut o = String::from("{");
    let _ = write!(
        o,
        "\"seed\": {}, \"start_time\": {:?}, \"uaav0\": {}, \"auv0\": {}, \
         \"target_start\": {}, \"target_velocity\": {}, \"tf2_box\": {}, \
         \"lower\": {}, \"upper\": {}, \"x_pso\": {}, \"j2_pso\": {:?}, \
         \"feasible_pso\": {}, \"x_ours\": {}, \"j2_ours\": {:?}, \"feasible_ours\": {}, \
         \"ours_phase2_wall_s\": {:?}, \"ours_phase2_iterations\": {}, \
         \"ours_phase2_starts\": {}, \"ours_both_phases_wall_s\": {:?}",
        s.seed,
        p2.start_time(),
        state(&recorder.samples[0].uaav),
        state(&recorder.samples[0].auv),
        list(&p2.target().start),
        list(&p2.target().velocity),
        list(&[p2.final_time_box().0, p2.final_time_box().1]),
        list(bounds.lower),
        list(bounds.upper),
        list(&s.x_pso),
        strike.j2(),
        recorder.violations.feasible(),
        list(&refined.x),
        refined.objective,
        refined.violations.feasible(),
        r.wall_time_s,
        r.iterations,
        r.starts,
        s.refine_wall_s,
    );
    o.push('}');
    o
}

fn export(scenario: &Scenario, seeds: u64, out: &str) {
    let objects: Vec<String> = (0..seeds).map(|seed| json(&start(scenario, seed))).collect();
    let text = format!(
        "{{\"scenario\": \"{}\", \"points\": {}, \"dt\": {:?}, \"seeds\": [\n{}\n]}}\n",
        scenario.name,
        scenario.collocation.points,
        scenario.mission.dt_s,
        objects.join(",\n")
    );
    let tmp = format!("{out}.tmp");
    std::fs::write(&tmp, text).expect("writes the export");
    std::fs::rename(&tmp, out).expect("renames the export");
}

fn check(scenario: &Scenario, path: &str) {
    let text = std::fs::read_to_string(path).expect("reads the points");
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let mut fields = line.split_whitespace();
        let seed: u64 = fields.next().and_then(|s| s.parse().ok()).expect("a seed");
        let x: Vec<f64> = fields.map(|v| v.parse().expect("a number")).collect();
        let s = start(scenario, seed);
        let (strike, recorder) = s.phase2.record(&x);
        let v = recorder.violations;
        let worst = Family::ALL
            .iter()
            .max_by(|a, b| v.worst(**a).total_cmp(&v.worst(**b)))
            .expect("families");
        println!(
            "seed {seed}: J2 {:.6} m, feasible {}, max violation {:.3e} ({worst:?}), tf2 {:.4} s",
            strike.j2(),
            v.feasible(),
            v.max_violation(),
            x[x.len() - 1]
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match &args[..] {
        [mode, path, seeds, out] if mode == "export" => {
            let scenario = Scenario::load(path.as_ref()).expect("a valid scenario");
            export(&scenario, seeds.parse().expect("a seed count"), out);
        }
        [mode, path, points] if mode == "check" => {
            let scenario = Scenario::load(path.as_ref()).expect("a valid scenario");
            check(&scenario, points);
        }
        _ => panic!("usage: phase2_starts export SCENARIO SEEDS OUT | check SCENARIO POINTS"),
    }
}
