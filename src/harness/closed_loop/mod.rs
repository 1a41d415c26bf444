//! The closed loop (SPEC §7, "Closed loop"; issue 13): the two-phase
//! mission flown while the target is observed, the rest of phase 2
//! re-solved every `closed_loop.period_s` from the vehicles' states
//! against the Kalman filter's newest prediction, and the trajectory the
//! vehicles actually flew scored against the true target.
//!
//! The loop starts from an open-loop run (`pso` or `pso+sqp`): its
//! phase 1 is flown as planned (J1 = tf1, Eq. 15, does not depend on the
//! target, so new observations cannot change phase 1's problem), and its
//! phase-2 plan is the first plan. At each replanning moment t (a sampling
//! moment of the plan in force):
//! 1. the filter takes every observation up to t (one per Δt, the noise
//!    stream of the window before t0, derived from the run's seed);
//! 2. a [`Phase2`] is built from both vehicles' states at t, starting at
//!    mission time t, against the new prediction, its tf2 the remaining
//!    horizon; the warm start is the plan in force read from t on
//!    ([`Phase2::shifted`]);
//! 3. the replanner solves it; the new plan replaces the old one only if
//!    it is feasible and no worse against the new prediction
//!    (`replan::accept`), else the old plan flies on, recorded as kept.
//!
//! The executed rows (each plan's first `period` intervals, from the exact
//! state where the previous ones ended) are re-simulated from their own
//! held controls ([`resimulate`]): that trajectory is what is checked,
//! written and scored.

mod execute;
mod replan;

pub use execute::resimulate;
pub use replan::{PsoReplanner, Replanner, Solved, SqpReplanner};

use super::two_phase::{phase2_problem, two_phase_outcome};
use super::{last_sample, planner_track_for_seed, RunRecord, RunSettings, Solver};
use crate::model::State;
use crate::scenario::{Observation, Scenario};
use crate::target::Track;
use crate::transcription::phase2::Strike;
use crate::transcription::{Phase2, Sample};
use replan::Plan;
use std::time::Instant;

/// One replanning moment of a closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct Replan {
    /// Mission time (s).
    pub time_s: f64,
    /// Distance from the predicted to the true target centre at the strike
    /// time of the plan in force after this moment (m).
    pub prediction_error_m: f64,
    /// J2 of the plan in force against the prediction (Eq. 16, m).
    pub j2_planned_m: f64,
    /// Wall time of the solve (s).
    pub solve_time_s: f64,
    /// Solver iterations and evaluations.
    pub iterations: usize,
    pub evaluations: usize,
    /// The solver's status, or its error.
    pub solver_status: String,
    /// The new plan replaced the previous one (the open-loop plan at tf1
    /// counts as accepted).
    pub accepted: bool,
    /// Both vehicles' states at this moment, where the plan in force starts
    /// or goes on.
    pub start: (State<f64>, State<f64>),
}

/// What the closed loop did over one mission.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClosedLoopLog {
    /// Replanning period (s).
    pub period_s: f64,
    /// The open-loop plan at tf1, then every replan in time order.
    pub replans: Vec<Replan>,
}

impl ClosedLoopLog {
    /// The replans proper (without the open-loop plan at tf1).
    pub fn replans(&self) -> &[Replan] {
        self.replans.get(1..).unwrap_or(&[])
    }
}

/// The closed loop run from `open`, a two-phase run of `pso` or
/// `pso+sqp`, with that solver's replanner ([`SqpReplanner`] or
/// [`PsoReplanner`]).
pub fn run_closed_loop(
    scenario: &Scenario,
    settings: &RunSettings,
    open: &RunRecord,
) -> Result<RunRecord, nlp::Error> {
    if open.solver == Solver::PsoSqp {
        close_loop(scenario, settings, open, &SqpReplanner::new(scenario))
    } else {
        close_loop(scenario, settings, open, &PsoReplanner::new(settings))
    }
}

/// The closed loop from the open-loop run `open` with `replanner`, as the
/// row of `open`'s closed-loop solver. A run whose open loop never reached
/// a phase-2 plan is returned as it is (nothing to close the loop on).
pub fn close_loop(
    scenario: &Scenario,
    settings: &RunSettings,
    open: &RunRecord,
    replanner: &dyn Replanner,
) -> Result<RunRecord, nlp::Error> {
    let mut record = open.clone();
    record.solver = open.solver.closed_loop().unwrap_or(open.solver);
    let (Some(tf1), [run1, run2]) = (open.outcome.tf1, &open.phases[..]) else {
        return Ok(record);
    };
    let period_s = scenario.closed_loop_settings().period_s;
    let period = (period_s / scenario.mission.dt_s).round().max(1.0) as usize;
    let (problem, planned) = phase2_problem(scenario, settings, run1, tf1);
    let mut plan = Plan::new(problem, run2.x.clone());
    let observe = Observer::new(scenario, settings.seed, planned.track);
    let truth = scenario.true_track();
    let mut log = ClosedLoopLog {
        period_s,
        replans: vec![moment(&plan, &planned.track, &truth, Spent::open(run2))],
    };
    let mut rows: Vec<Sample> = Vec::new();
    let mut track = planned.track;
    while plan.intervals_left() > period {
        rows.extend_from_slice(&plan.samples[plan.flown..plan.flown + period]);
        plan.flown += period;
        track = observe.at(plan.now().t);
        let index = log.replans.len();
        let (next, spent) = replan(scenario, settings, &plan, &track, replanner, index);
        if let Some(next) = next {
            plan = next;
        }
        log.replans.push(moment(&plan, &track, &truth, spent));
    }
    rows.extend_from_slice(&plan.samples[plan.flown..]);
    let start = (last_sample(&run1.samples).uaav, scenario.auv.start.state());
    let (uaav, auv, recorder) = resimulate(&scenario.constraints(), start, &rows);
    let end = last_sample(&recorder.samples).t;
    let strike = Strike {
        duration: end - tf1,
        uaav,
        auv,
        target: track.position(end),
    };
    let spent: (f64, usize) = log.replans().iter().fold((0.0, 0), |(t, e), r| {
        (t + r.solve_time_s, e + r.evaluations)
    });
    let executed = super::record::PhaseRun {
        x: plan.x.clone(),
        objective: strike.j2(),
        violations: recorder.violations,
        samples: recorder.samples,
        wall_time_s: run2.wall_time_s + spent.0,
        evaluations: run2.evaluations + spent.1,
        runners_up: Vec::new(),
        ..run2.clone()
    };
    let note = (!executed.violations.feasible()).then_some("the executed trajectory is infeasible");
    record.outcome = two_phase_outcome(scenario, (run1, tf1), (&executed, &strike), track, note);
    record.phases = vec![run1.clone(), executed];
    record.closed_loop = Some(log);
    Ok(record)
}

/// What a solve cost and how it ended.
struct Spent {
    time_s: f64,
    iterations: usize,
    evaluations: usize,
    status: String,
    accepted: bool,
}

impl Spent {
    /// The open-loop phase-2 solve (PSO, then its refinement if any).
    fn open(run2: &super::PhaseRun) -> Spent {
        let status = run2
            .refinement
            .as_ref()
            .map_or(nlp::Status::MaxIterations, |r| r.status);
        Spent {
            time_s: run2.wall_time_s,
            iterations: run2.iterations + run2.refinement.as_ref().map_or(0, |r| r.iterations),
            evaluations: run2.evaluations,
            status: status.as_str().into(),
            accepted: true,
        }
    }
}

/// The log entry of a replanning moment, the plan in force after it.
fn moment(plan: &Plan, track: &Track, truth: &Track, spent: Spent) -> Replan {
    let t = plan.strike_time();
    let (p, q) = (track.position(t), truth.position(t));
    let now = plan.now();
    Replan {
        time_s: now.t,
        prediction_error_m: (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt(),
        j2_planned_m: plan.j2_against(track),
        solve_time_s: spent.time_s,
        iterations: spent.iterations,
        evaluations: spent.evaluations,
        solver_status: spent.status,
        accepted: spent.accepted,
        start: (now.uaav, now.auv),
    }
}

/// Re-solves the rest of phase 2 from where `plan` has brought the
/// vehicles, against `track`; the new plan if it is accepted.
fn replan(
    scenario: &Scenario,
    settings: &RunSettings,
    plan: &Plan,
    track: &Track,
    replanner: &dyn Replanner,
    index: usize,
) -> (Option<Plan>, Spent) {
    let now = plan.now();
    let elapsed = now.t - plan.problem.start_time();
    let warm = plan.problem.shifted(&plan.x, elapsed, settings.points);
    let mut problem = Phase2::new(
        scenario,
        settings.points,
        (now.uaav, now.auv),
        now.t,
        *track,
    )
    .with_rows(super::row_budget(scenario));
    problem.include_final_time(warm[warm.len() - 1]);
    let clock = Instant::now();
    let solved = replanner.solve(&problem, &warm, index);
    let time_s = clock.elapsed().as_secs_f64();
    let (next, spent) = match solved {
        Ok(s) => {
            let next = Plan::new(problem, s.x);
            let accepted = replan::accept(&next, plan, track);
            let spent = Spent {
                time_s,
                iterations: s.iterations,
                evaluations: s.evaluations,
                status: s.status.as_str().into(),
                accepted,
            };
            (accepted.then_some(next), spent)
        }
        Err(e) => (
            None,
            Spent {
                time_s,
                iterations: 0,
                evaluations: 0,
                status: format!("error: {e}"),
                accepted: false,
            },
        ),
    };
    (next, spent)
}

/// The planner's view of the target during the mission.
struct Observer<'a> {
    scenario: &'a Scenario,
    run_seed: u64,
    /// The prediction of the first plan, kept when nothing is observed.
    first: Track,
    observes: bool,
}

impl<'a> Observer<'a> {
    fn new(scenario: &'a Scenario, run_seed: u64, first: Track) -> Self {
        Observer {
            scenario,
            run_seed,
            first,
            observes: scenario.closed_loop_settings().observation == Observation::Kalman,
        }
    }

    /// The prediction at mission time `t`: the filter over every
    /// observation up to `t` (the truth for a known target).
    fn at(&self, t: f64) -> Track {
        if self.observes {
            planner_track_for_seed(self.scenario, self.run_seed, t).track
        } else {
            self.first
        }
    }
}
