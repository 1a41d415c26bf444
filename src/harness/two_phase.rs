//! The two-phase method (SPEC §1): plan phase 1, then phase 2 from phase
//! 1's end, each with its own swarm of the same size and budget.

use super::{between_samples, combine, last_sample, phase_run, planner_track_for_seed};
use super::{
    solve_with_pso, Method, MissionOutcome, PhaseRun, PlannerTrack, RunRecord, RunSettings,
};
use crate::scenario::Scenario;
use crate::target::Track;
use crate::transcription::phase2::Strike;
use crate::transcription::{Phase1, Phase2, Transcription, Violations};

/// Runs the two-phase method with the PSO. Phase 2 is solved only from a
/// feasible phase 1 (choice, issue 9): an infeasible phase 1, such as one
/// ending with a negative UAAV speed, leaves phase 2 no start a strike
/// could be judged from, so the record keeps phase 1 alone, says why and
/// counts as failed (`pso+sqp` may still repair phase 1 and go on).
pub fn run_two_phase(scenario: &Scenario, settings: &RunSettings) -> Result<RunRecord, nlp::Error> {
    settings.validate()?;
    let phase1 = Phase1::new(scenario, settings.points);
    let (outcome, history, wall) = solve_with_pso(&phase1, &settings.pso_for_stage(1))?;
    let (end1, recorder1) = phase1.record(&outcome.solution.x);
    let run1 = phase_run("1", &phase1, &outcome, history, wall, recorder1);
    let mut record = RunRecord::pso(scenario, Method::TwoPhase, settings);
    record.outcome = phase1_failure(&run1, end1.contact_time);
    let Some(tf1) = end1.contact_time.filter(|_| run1.violations.feasible()) else {
        record.phases.push(run1);
        return Ok(record);
    };
    let (run2, strike, planned) = solve_phase2(scenario, settings, &run1, tf1)?;
    let note = (!run2.violations.feasible()).then_some("phase 2 found no feasible strike");
    record.outcome = two_phase_outcome(
        scenario,
        (&run1, tf1),
        (&run2, &strike),
        planned.track,
        note,
    );
    record.phases.extend([run1, run2]);
    Ok(record)
}

/// Phase 2 is not solved from this phase 1.
pub(crate) const PHASE1_INFEASIBLE: &str = "phase 1 is infeasible: phase 2 not solved from it";

/// The outcome of a mission stopped after phase 1 (no contact by
/// `phase1.max_time_s`, or an infeasible phase 1), keeping tf1 if any.
pub(crate) fn phase1_failure(run1: &PhaseRun, tf1: Option<f64>) -> MissionOutcome {
    let note = match tf1 {
        None => "phase 1 made no contact by phase1.max_time_s",
        Some(_) => PHASE1_INFEASIBLE,
    };
    MissionOutcome {
        tf1,
        ..no_strike(&run1.violations, note)
    }
}

/// Phase 2 from `run1`'s end at tf1, solved by the PSO on its own stream.
pub(crate) fn solve_phase2(
    scenario: &Scenario,
    settings: &RunSettings,
    run1: &PhaseRun,
    tf1: f64,
) -> Result<(PhaseRun, Strike<f64>, PlannerTrack), nlp::Error> {
    let (phase2, planned) = phase2_problem(scenario, settings, run1, tf1);
    let (outcome, history, wall) = solve_with_pso(&phase2, &settings.pso_for_stage(2))?;
    let (strike, recorder) = phase2.record(&outcome.solution.x);
    Ok((
        phase_run("2", &phase2, &outcome, history, wall, recorder),
        strike,
        planned,
    ))
}

/// The verdict on a two-phase mission: both phases' violations, the strike
/// against the true target, and the between-samples check of both phases.
pub(crate) fn two_phase_outcome(
    scenario: &Scenario,
    (run1, tf1): (&PhaseRun, f64),
    (run2, strike): (&PhaseRun, &Strike<f64>),
    planned: Track,
    note: Option<&str>,
) -> MissionOutcome {
    let violations = combine(&[&run1.violations, &run2.violations]);
    let mut outcome = strike_outcome(
        scenario,
        tf1,
        strike,
        tf1 + strike.duration,
        violations,
        planned,
        note,
    );
    let (c, steps) = (scenario.constraints(), scenario.report.subgrid_steps);
    between_samples(&c, &run1.samples, steps, None, &mut outcome.between_samples);
    between_samples(
        &c,
        &run2.samples,
        steps,
        Some(tf1),
        &mut outcome.between_samples,
    );
    outcome
}

/// Phase 2 from the end of phase 1's trajectory, planned against what the
/// planner knows of the target at tf1.
pub(crate) fn phase2_problem(
    scenario: &Scenario,
    settings: &RunSettings,
    run1: &PhaseRun,
    tf1: f64,
) -> (Phase2, PlannerTrack) {
    let start = (last_sample(&run1.samples).uaav, scenario.auv.start.state());
    let planned = planner_track_for_seed(scenario, settings.seed, tf1);
    let phase2 = Phase2::new(scenario, settings.points, start, tf1, planned.track)
        .with_rows(super::row_budget(scenario));
    (phase2, planned)
}

/// The outcome of a mission that never reached its strike.
pub(crate) fn no_strike(violations: &Violations, note: &str) -> MissionOutcome {
    MissionOutcome {
        tf1: None,
        strike_time: None,
        j2: None,
        j2_planned: None,
        feasible: false,
        hit: false,
        violations: *violations,
        terminal: None,
        target_true: None,
        target_planned: None,
        planned_track: None,
        between_samples: Violations::default(),
        note: Some(note.to_string()),
    }
}

/// The verdict on a mission that reached its strike at mission time
/// `strike_time`: J2 against the true target, feasibility, hit.
pub(crate) fn strike_outcome(
    scenario: &Scenario,
    tf1: f64,
    strike: &Strike<f64>,
    strike_time: f64,
    violations: Violations,
    planned: Track,
    note: Option<&str>,
) -> MissionOutcome {
    let truth = scenario.true_track();
    let j2 = strike.j2_against(&truth, strike_time);
    let feasible = violations.feasible();
    MissionOutcome {
        tf1: Some(tf1),
        strike_time: Some(strike_time),
        j2: Some(j2),
        j2_planned: Some(strike.j2()),
        feasible,
        hit: feasible && j2 <= scenario.target.radius_m + scenario.mission.hit_tolerance_m,
        violations,
        terminal: Some((strike.uaav, strike.auv)),
        target_true: Some(truth.position(strike_time)),
        target_planned: Some(strike.target),
        planned_track: Some(planned),
        between_samples: Violations::default(),
        note: note.map(str::to_string),
    }
}
