//! The whole method (SPEC §1): the mission planned as one process by one
//! swarm with the budget of one phase of the two-phase method (SPEC §6).

use super::two_phase::{no_strike, strike_outcome};
use super::{
    between_samples, phase_run, planner_track_for_seed, solve_with_pso, Method, RunRecord,
    RunSettings,
};
use super::{MissionOutcome, PhaseRun};
use crate::scenario::Scenario;
use crate::target::Track;
use crate::transcription::whole::WholeEnd;
use crate::transcription::{Transcription, Whole};

/// Runs the whole method with the PSO. A Kalman scenario plans with the
/// measurements up to t0 = 0 (SPEC §7).
pub fn run_whole(scenario: &Scenario, settings: &RunSettings) -> Result<RunRecord, nlp::Error> {
    settings.validate()?;
    let planned = planner_track_for_seed(scenario, settings.seed, 0.0);
    let problem =
        Whole::new(scenario, settings.points, planned.track).with_rows(super::row_budget(scenario));
    let (outcome, history, wall) = solve_with_pso(&problem, &settings.pso_for_stage(3))?;
    let (end, recorder) = problem.record(&outcome.solution.x);
    let run = phase_run("whole", &problem, &outcome, history, wall, recorder);
    let mut record = RunRecord::pso(scenario, Method::Whole, settings);
    record.outcome = whole_outcome(
        scenario,
        &end,
        &run,
        planned.track,
        "the best particle is infeasible",
    );
    record.phases.push(run);
    Ok(record)
}

const NO_CONTACT: &str = "the UAAV made no contact with the AUV by tf";

/// The verdict on a whole-method trajectory `run` that ended as `end`,
/// with the between-samples check.
pub(crate) fn whole_outcome(
    scenario: &Scenario,
    end: &WholeEnd<f64>,
    run: &PhaseRun,
    planned: Track,
    infeasible_note: &str,
) -> MissionOutcome {
    let violations = run.violations;
    let Some(tc) = end.contact_time else {
        return no_strike(&violations, NO_CONTACT);
    };
    let note = (!violations.feasible()).then_some(infeasible_note);
    let strike = &end.strike;
    let mut outcome = strike_outcome(
        scenario,
        tc,
        strike,
        strike.duration,
        violations,
        planned,
        note,
    );
    let (c, steps) = (scenario.constraints(), scenario.report.subgrid_steps);
    between_samples(
        &c,
        &run.samples,
        steps,
        Some(tc),
        &mut outcome.between_samples,
    );
    outcome
}
