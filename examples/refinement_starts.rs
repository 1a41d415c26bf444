//! The refinement's starts, for a solver outside this project (README,
//! "IPOPT on the same starts"): the two-phase `pso+sqp` run of each seed,
//! with the start the refinement of one phase gets and the refinement's
//! result and time.
//!
//! ```text
//! cargo run --release --example refinement_starts -- export 2 scenarios/static.toml 30 starts.json
//! cargo run --release --example refinement_starts -- check 2 scenarios/static.toml points.txt
//! ```
//!
//! Phase 2's start is the PSO's phase-2 point from the refined phase 1's
//! end; phase 1's is the PSO's phase-1 point extended by its first contact
//! time (`Phase1FreeTime`). `check` reads lines `seed x_1 … x_n` (decision
//! vectors found elsewhere from those starts) and judges each by this
//! project's own simulation: the objective (J2 against the planned target,
//! or tf1), feasibility, the worst family.
use std::fmt::Write as _;

use uaav_auv_bench::harness::{
    planner_track_for_seed, refine_two_phase, run_two_phase, Overrides, RunRecord, RunSettings,
};
use uaav_auv_bench::model::{Family, State};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::{Phase1FreeTime, Phase2, Transcription, Violations};

/// One seed's two-phase `pso+sqp` run and the problem of the chosen phase.
struct Start {
    seed: u64,
    problem: Problem,
    /// The refinement's first start: the PSO's point of that phase.
    x_pso: Vec<f64>,
    refined: RunRecord,
}

enum Problem {
    Phase1(Phase1FreeTime),
    Phase2(Phase2),
}

impl Problem {
    /// The objective (tf1 or J2) and the violations of `x`.
    fn judge(&self, x: &[f64]) -> (f64, Violations) {
        match self {
            Problem::Phase1(p) => (x[x.len() - 1], p.record(x).1.violations),
            Problem::Phase2(p) => {
                let (strike, recorder) = p.record(x);
                (strike.j2(), recorder.violations)
            }
        }
    }

    fn bounds(&self) -> nlp::Bounds<'_> {
        match self {
            Problem::Phase1(p) => nlp::Problem::bounds(p),
            Problem::Phase2(p) => nlp::Problem::bounds(p),
        }
    }
}

fn start(scenario: &Scenario, phase: usize, seed: u64) -> Start {
    let overrides = Overrides {
        seed: Some(seed),
        ..Overrides::default()
    };
    let run = RunSettings::new(scenario, &overrides);
    let pso = run_two_phase(scenario, &run).expect("the PSO runs");
    let refined = refine_two_phase(scenario, &run, &pso).expect("the refinement runs");
    let (problem, x_pso) = if phase == 1 {
        let free = Phase1FreeTime::new(scenario, run.points);
        let x_pso = free.start(&pso.phases[0].x);
        (Problem::Phase1(free), x_pso)
    } else {
        let phase2 = phase2_from_refined_phase1(scenario, &run, &refined);
        let mut history = nlp::History::default();
        let x_pso = pso::solve(&phase2, &run.pso_for_stage(2), &mut history)
            .expect("the phase-2 PSO runs")
            .solution
            .x;
        (Problem::Phase2(phase2), x_pso)
    };
    Start {
        seed,
        problem,
        x_pso,
        refined,
    }
}

/// Phase 2 as `pso+sqp` poses it: from the refined phase 1's end.
fn phase2_from_refined_phase1(
    scenario: &Scenario,
    run: &RunSettings,
    refined: &RunRecord,
) -> Phase2 {
    let tf1 = refined
        .outcome
        .tf1
        .expect("a refined phase 1 with a contact");
    let uaav = refined.phases[0].samples.last().expect("samples").uaav;
    let planned = planner_track_for_seed(scenario, run.seed, tf1);
    Phase2::new(
        scenario,
        run.points,
        (uaav, scenario.auv.start.state()),
        tf1,
        planned.track,
    )
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn state(s: &State<f64>) -> String {
    list(&[
        s.position[0],
        s.position[1],
        s.position[2],
        s.speed,
        s.theta,
        s.phi,
    ])
}

/// One seed as a JSON object.
fn json(s: &Start, phase: usize) -> String {
    let refined = &s.refined.phases[phase - 1];
    let r = refined.refinement.as_ref().expect("the phase was refined");
    let (objective_pso, violations_pso) = s.problem.judge(&s.x_pso);
    let (objective_ours, violations_ours) = s.problem.judge(&refined.x);
    let bounds = s.problem.bounds();
    let mut o = format!("{{\"seed\": {}, ", s.seed);
    if let Problem::Phase2(p2) = &s.problem {
        let first = p2.record(&s.x_pso).1.samples[0];
        let _ = write!(
            o,
            "\"start_time\": {:?}, \"uaav0\": {}, \"auv0\": {}, \"target_start\": {}, \
             \"target_velocity\": {}, \"tf2_box\": {}, ",
            p2.start_time(),
            state(&first.uaav),
            state(&first.auv),
            list(&p2.target().start),
            list(&p2.target().velocity),
            list(&[p2.final_time_box().0, p2.final_time_box().1]),
        );
    }
    let _ = write!(
        o,
        "\"lower\": {}, \"upper\": {}, \"x_pso\": {}, \"objective_pso\": {:?}, \
         \"feasible_pso\": {}, \"x_ours\": {}, \"objective_ours\": {:?}, \"feasible_ours\": {}, \
         \"ours_wall_s\": {:?}, \"ours_iterations\": {}, \"ours_starts\": {}}}",
        list(bounds.lower),
        list(bounds.upper),
        list(&s.x_pso),
        objective_pso,
        violations_pso.feasible(),
        list(&refined.x),
        objective_ours,
        violations_ours.feasible(),
        r.wall_time_s,
        r.iterations,
        r.starts,
    );
    o
}

fn export(scenario: &Scenario, phase: usize, seeds: u64, out: &str) {
    let objects: Vec<String> = (0..seeds)
        .map(|seed| json(&start(scenario, phase, seed), phase))
        .collect();
    let text = format!(
        "{{\"scenario\": \"{}\", \"phase\": {phase}, \"points\": {}, \"dt\": {:?}, \"seeds\": [\n{}\n]}}\n",
        scenario.name,
        scenario.collocation.points,
        scenario.mission.dt_s,
        objects.join(",\n")
    );
    let tmp = format!("{out}.tmp");
    std::fs::write(&tmp, text).expect("writes the export");
    std::fs::rename(&tmp, out).expect("renames the export");
}

fn check(scenario: &Scenario, phase: usize, path: &str) {
    let text = std::fs::read_to_string(path).expect("reads the points");
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let mut fields = line.split_whitespace();
        let seed: u64 = fields.next().and_then(|s| s.parse().ok()).expect("a seed");
        let x: Vec<f64> = fields.map(|v| v.parse().expect("a number")).collect();
        let (objective, v) = start(scenario, phase, seed).problem.judge(&x);
        let worst = Family::ALL
            .iter()
            .max_by(|a, b| v.worst(**a).total_cmp(&v.worst(**b)))
            .expect("families");
        println!(
            "seed {seed}: {} {objective:.6}, feasible {}, max violation {:.3e} ({worst:?}), \
             final time {:.4} s",
            if phase == 1 { "tf1" } else { "J2" },
            v.feasible(),
            v.max_violation(),
            x[x.len() - 1]
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let load = |path: &String| Scenario::load(path.as_ref()).expect("a valid scenario");
    let phase = |p: &String| match p.as_str() {
        "1" => 1,
        "2" => 2,
        other => panic!("phase {other:?}: 1 or 2"),
    };
    match &args[..] {
        [mode, p, path, seeds, out] if mode == "export" => {
            export(
                &load(path),
                phase(p),
                seeds.parse().expect("a seed count"),
                out,
            );
        }
        [mode, p, path, points] if mode == "check" => check(&load(path), phase(p), points),
        _ => panic!(
            "usage: refinement_starts export PHASE SCENARIO SEEDS OUT | check PHASE SCENARIO POINTS"
        ),
    }
}
