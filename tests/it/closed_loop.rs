//! The closed loop (issue 13): replanning phase 2 from the flown states
//! against the filter's newest prediction.

use crate::support::edited;
use std::path::Path;
use uaav_auv_bench::harness::closed_loop::{close_loop, run_closed_loop, Replanner, Solved};
use uaav_auv_bench::harness::{refine_two_phase, run_two_phase, Overrides, RunRecord, RunSettings};
use uaav_auv_bench::model::State;
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::Phase2;

fn settings(s: &Scenario, seed: u64, swarm: Option<usize>) -> RunSettings {
    RunSettings::new(
        s,
        &Overrides {
            seed: Some(seed),
            swarm_size: swarm,
            iterations: swarm,
            // A small swarm follows the whole swarm's best: the bundled
            // rings need about 70 iterations to spread theirs (README).
            neighbourhood: swarm.map(|_| 0),
            phase2_neighbourhood: swarm.map(|_| 0),
            ..Default::default()
        },
    )
}

/// The first seed from 0 whose small-swarm `pso` run reaches phase 2.
fn pso_run_with_phase2(s: &Scenario, swarm: usize) -> (RunSettings, RunRecord) {
    (0..20)
        .map(|seed| {
            let settings = settings(s, seed, Some(swarm));
            let record = run_two_phase(s, &settings).unwrap();
            (settings, record)
        })
        .find(|(_, r)| r.phases.len() == 2)
        .expect("some seed reaches phase 2")
}

fn values(s: &State<f64>) -> [f64; 6] {
    s.components()
}

fn state_gap(a: &State<f64>, b: &State<f64>) -> f64 {
    let (a, b) = (values(a), values(b));
    (0..6).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// With (almost) no measurement noise the prediction is the truth, so
/// the closed loop has nothing to correct: its executed strike on the true
/// target is the open-loop plan's, at the bound.
#[test]
fn without_noise_the_closed_loop_strikes_as_the_open_loop_plan() {
    let s = edited(
        "moving-kalman",
        &[("measurement_sigma_m = 1.0", "measurement_sigma_m = 1e-6")],
    );
    let settings = settings(&s, 0, None);
    let open = refine_two_phase(&s, &settings, &run_two_phase(&s, &settings).unwrap()).unwrap();
    let closed = run_closed_loop(&s, &settings, &open).unwrap();
    let (j_open, j_closed) = (open.outcome.j2.unwrap(), closed.outcome.j2.unwrap());
    assert!(
        open.outcome.hit && closed.outcome.hit,
        "{j_open} {j_closed}"
    );
    assert!(
        (j_closed - j_open).abs() < 1e-3,
        "open {j_open}, closed {j_closed}"
    );
    let log = closed.closed_loop.as_ref().unwrap();
    assert!(log.replans().len() > 10, "{} replans", log.replans().len());
    let worst = log
        .replans
        .iter()
        .map(|r| r.prediction_error_m)
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "prediction error {worst} m without noise");
}

/// Each plan starts where the flown trajectory is at its replanning
/// moment, and every row of the executed trajectory follows from the row
/// before by RK4 with that row's held control.
#[test]
fn the_executed_trajectory_is_continuous_and_resimulates() {
    let s = uaav_auv_bench::scenario::Scenario::load(Path::new("scenarios/moving-kalman.toml"))
        .unwrap();
    let (settings, open) = pso_run_with_phase2(&s, 30);
    let closed = run_closed_loop(&s, &settings, &open).unwrap();
    let log = closed.closed_loop.as_ref().unwrap();
    let flown = &closed.phases[1].samples;
    assert!(log.replans().len() > 10);
    assert!(
        log.replans().iter().any(|r| r.accepted),
        "no replan replaced a plan: continuity across plans untested"
    );
    for replan in &log.replans {
        let row = flown
            .iter()
            .find(|r| (r.t - replan.time_s).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no executed row at t = {}", replan.time_s));
        let gap = state_gap(&row.uaav, &replan.start.0).max(state_gap(&row.auv, &replan.start.1));
        assert!(gap <= 1e-9, "t = {}: state jump {gap}", replan.time_s);
    }
    for pair in flown.windows(2) {
        let h = pair[1].t - pair[0].t;
        let u = uaav_auv_bench::model::rk4_step(&pair[0].uaav, &pair[0].uaav_control, h);
        let a = uaav_auv_bench::model::rk4_step(&pair[0].auv, &pair[0].auv_control, h);
        let gap = state_gap(&u, &pair[1].uaav).max(state_gap(&a, &pair[1].auv));
        assert!(
            gap <= 1e-9,
            "t = {}: re-simulation differs by {gap}",
            pair[1].t
        );
    }
    let first = &closed.phases[0].samples.last().unwrap();
    assert!(
        state_gap(&first.uaav, &flown[0].uaav) <= 1e-12,
        "phase 1 to 2 jump"
    );
}

/// A replanner whose every solve fails, by an error or by a broken point
/// (every control NaN) that it claims converged.
struct Failing {
    by_error: bool,
}

impl Replanner for Failing {
    fn solve(&self, problem: &Phase2, warm: &[f64], _: usize) -> Result<Solved, nlp::Error> {
        if self.by_error {
            return Err(nlp::Error::InvalidProblem("deliberate failure".into()));
        }
        assert_eq!(nlp::Problem::dim(problem), warm.len());
        let mut x = vec![f64::NAN; warm.len()];
        x[warm.len() - 1] = warm[warm.len() - 1];
        Ok(Solved {
            x,
            status: nlp::Status::Converged,
            iterations: 1,
            evaluations: 1,
        })
    }
}

/// A replan that fails keeps the previous plan: the flown trajectory is
/// the open-loop plan's, row for row, and every replan says so.
#[test]
fn a_failing_replan_keeps_the_previous_plan() {
    let s = Scenario::load(Path::new("scenarios/moving-kalman.toml")).unwrap();
    let (settings, open) = pso_run_with_phase2(&s, 30);
    for by_error in [true, false] {
        let closed = close_loop(&s, &settings, &open, &Failing { by_error }).unwrap();
        let log = closed.closed_loop.as_ref().unwrap();
        assert!(log.replans().len() > 10);
        for r in log.replans() {
            assert!(!r.accepted, "t = {}: {}", r.time_s, r.solver_status);
            assert_eq!(r.solver_status.starts_with("error"), by_error);
        }
        let (flown, planned) = (&closed.phases[1].samples, &open.phases[1].samples);
        assert_eq!(flown.len(), planned.len());
        for (a, b) in flown.iter().zip(planned) {
            assert!((a.t - b.t).abs() < 1e-9);
            assert!(state_gap(&a.uaav, &b.uaav).max(state_gap(&a.auv, &b.auv)) <= 1e-9);
        }
        let (j_open, j_closed) = (open.outcome.j2.unwrap(), closed.outcome.j2.unwrap());
        assert!((j_open - j_closed).abs() < 1e-9, "{j_open} {j_closed}");
    }
}

/// A seed fixes the closed loop whatever the thread count: the PSO
/// replans draw from streams derived from the run seed and replan index.
#[test]
fn the_closed_loop_is_identical_at_one_and_two_threads() {
    let s = Scenario::load(Path::new("scenarios/moving-kalman.toml")).unwrap();
    let solve = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let (settings, open) = pso_run_with_phase2(&s, 20);
                run_closed_loop(&s, &settings, &open).unwrap()
            })
    };
    let (one, two) = (solve(1), solve(2));
    let numbers = |r: &RunRecord| {
        let log = r.closed_loop.as_ref().unwrap();
        let replans: Vec<_> = log
            .replans
            .iter()
            .map(|p| (p.time_s, p.prediction_error_m, p.j2_planned_m, p.accepted))
            .collect();
        let flown: Vec<_> = r.phases[1]
            .samples
            .iter()
            .map(|s| (s.t, values(&s.uaav), values(&s.auv)))
            .collect();
        (replans, flown, r.outcome.j2)
    };
    assert!(one.closed_loop.as_ref().unwrap().replans().len() > 10);
    assert_eq!(numbers(&one), numbers(&two));
}

/// A malformed `[closed_loop]` table is refused with the file, the
/// dotted field and the reason.
#[test]
fn bad_closed_loop_tables_are_refused() {
    let bundled = std::fs::read_to_string("scenarios/moving-kalman.toml").unwrap();
    let text = &bundled[..bundled.find("[closed_loop]").expect("the bundled table")];
    let cases = [
        ("period_s = -1.0", "closed_loop.period_s", "positive"),
        ("period_s = 1.5", "closed_loop.period_s", "whole number"),
        ("period_s = 1e6", "closed_loop.period_s", "longest mission"),
        (
            "sqp_max_iterations = 0",
            "closed_loop.sqp_max_iterations",
            "at least 1",
        ),
        (
            "sqp_trust_radius_initial = 0.0",
            "closed_loop.sqp_trust_radius_initial",
            "positive",
        ),
        (
            "sqp_subproblem_tolerance = 0.5",
            "closed_loop.sqp_subproblem_tolerance",
            "below 1e-2",
        ),
        (
            "observation = \"radar\"",
            "closed_loop.observation",
            "unknown variant",
        ),
        ("period = 1.0", "closed_loop", "unknown field"),
    ];
    for (line, field, reason) in cases {
        let file = Path::new("bad.toml");
        let bad = format!("{text}\n[closed_loop]\n{line}\n");
        let message = Scenario::parse(&bad, file).unwrap_err().to_string();
        assert!(
            message.starts_with(&format!("bad.toml: field `{field}")) && message.contains(reason),
            "{line}: {message}"
        );
    }
    let good = format!("{text}\n[closed_loop]\nperiod_s = 2.0\nobservation = \"none\"\n");
    let s = Scenario::parse(&good, Path::new("good.toml")).unwrap();
    assert_eq!(s.closed_loop_settings().period_s, 2.0);
}
