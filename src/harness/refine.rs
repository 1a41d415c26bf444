//! The `pso+sqp` solver (SPEC §6): the PSO's best decision vector refined
//! on the same transcription by sequential convex programming on Clarabel.

use super::two_phase::{phase1_failure, phase2_problem, solve_phase2, two_phase_outcome};
use super::{phase_run, phase_run_refined, solve_with_pso};
use super::{PhaseRun, RunRecord, RunSettings, Solver};
use crate::model::real::{norm3, sub3};
use crate::scenario::{Phase1Tf1, RefinementMethod, Scenario, WholeContact};
use crate::transcription::{Phase1, Phase1FreeTime, Transcription, Whole, WholeFreeContact};
use std::time::Instant;

/// What the refinement of one phase did.
#[derive(Clone, Debug)]
pub struct Refinement {
    /// Objective and largest constraint row at the PSO's point.
    pub start_objective: f64,
    pub start_max_violation: f64,
    /// The same at the returned point.
    pub objective: f64,
    pub max_violation: f64,
    pub status: nlp::Status,
    pub iterations: usize,
    /// Linearisations and evaluations the refinement made.
    pub evaluations: usize,
    /// Wall time of the whole refinement, and Clarabel set-up apart (s).
    pub wall_time_s: f64,
    pub setup_time_s: f64,
    /// The split of the time (linearisation, Clarabel set-up and solve),
    /// summed over the starts.
    pub timing: sqp::Timing,
    /// Objective, violation, trust radius and Clarabel figures per iteration
    /// of the start that was kept.
    pub log: Vec<sqp::IterationRecord>,
    /// Starts refined (the PSO's best, then runners-up of its final swarm);
    /// times, evaluations and iterations count them all.
    pub starts: usize,
}

/// The refinement's solver settings: the scenario's `[sqp]` solver fields.
fn solver_settings(scenario: &Scenario) -> sqp::Settings {
    scenario.sqp.solver.clone()
}

/// Which refinement a start belongs to: it sets the objective's known
/// lower bound and the first trust radius.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefinementStage {
    /// Phase 1 with a continuous tf1: no known bound.
    Phase1,
    /// Phase 2: the triangle bound, and `sqp.phase2_trust_radius_initial`.
    Phase2,
    /// The whole method with a free contact time: the triangle bound.
    Whole,
}

impl RefinementStage {
    /// The lower bound of the stage's objective (`∞`: none known).
    pub fn bound(self, scenario: &Scenario) -> f64 {
        match self {
            RefinementStage::Phase1 => f64::INFINITY,
            RefinementStage::Phase2 | RefinementStage::Whole => scenario.lower_bound_m(),
        }
    }

    /// The scenario's `[sqp]` solver settings for this stage: the stop at
    /// the bound (`sqp.stop_at_bound_m`) where a bound is known, phase 2's
    /// own first trust radius, and phase 1's halvings before corrections,
    /// corrections of accepted steps, stall window and bisections; each
    /// stage solves its subproblems inexactly far from a solution by its
    /// own key (`sqp.phase1_subproblem_tolerance_far`,
    /// `sqp.j2_subproblem_tolerance_far`).
    pub fn settings(self, scenario: &Scenario) -> sqp::Settings {
        let mut settings = solver_settings(scenario);
        let refinement = &scenario.sqp.refinement;
        let (bound, stop) = (self.bound(scenario), refinement.stop_at_bound_m);
        settings.objective_target = (bound.is_finite() && stop > 0.0).then_some(bound + stop);
        settings.subproblem_tolerance_far = match self {
            RefinementStage::Phase1 => refinement.phase1_subproblem_tolerance_far,
            RefinementStage::Phase2 | RefinementStage::Whole => {
                refinement.j2_subproblem_tolerance_far
            }
        };
        if self == RefinementStage::Phase2 {
            settings.trust_radius_initial = refinement.phase2_trust_radius_initial;
        }
        if self == RefinementStage::Phase1 {
            settings.halvings_first |= refinement.phase1_halvings_first;
            settings.correction_below_ratio = refinement.phase1_correction_below_ratio;
            settings.correction_ratio_floor = refinement.phase1_correction_ratio_floor;
            settings.correction_rounds = refinement.phase1_correction_rounds;
            settings.stall_iterations = refinement.phase1_stall_iterations;
            settings.backtracking_bisections = refinement.phase1_backtracking_bisections;
            settings.subproblem_reuse |= refinement.phase1_subproblem_reuse;
        }
        settings
    }
}

/// Refines `x0` on `problem` with the scenario's SQP (`sqp.method`) and the
/// settings of `stage`. The second-order SQP stops once it is feasible
/// within `sqp.stop_at_bound_m` of the stage's bound.
pub(crate) fn refine<P: nlp::Smooth + nlp::Lifted + Transcription>(
    problem: &P,
    x0: &[f64],
    scenario: &Scenario,
    stage: RefinementStage,
) -> Result<(Vec<f64>, Refinement), nlp::Error> {
    refine_with(problem, x0, scenario, &stage.settings(scenario))
}

/// [`refine`] with these solver settings.
fn refine_with<P: nlp::Smooth + nlp::Lifted + Transcription>(
    problem: &P,
    x0: &[f64],
    scenario: &Scenario,
    settings: &sqp::Settings,
) -> Result<(Vec<f64>, Refinement), nlp::Error> {
    let mut log = nlp::History::default();
    let start = Instant::now();
    let out = match scenario.sqp.refinement.method {
        RefinementMethod::SecondOrder => sqp::solve_lifted(problem, x0, settings, &mut log)?,
        RefinementMethod::FirstOrder => sqp::solve(problem, x0, settings, &mut log)?,
    };
    Ok(refinement_of(out, log, start))
}

/// Refines `x0` with the first-order SQP, for problems without a lifted form.
pub(crate) fn refine_first_order<P: nlp::Smooth + Transcription>(
    problem: &P,
    x0: &[f64],
    scenario: &Scenario,
) -> Result<(Vec<f64>, Refinement), nlp::Error> {
    let mut log = nlp::History::default();
    let start = Instant::now();
    let out = sqp::solve(problem, x0, &solver_settings(scenario), &mut log)?;
    Ok(refinement_of(out, log, start))
}

fn refinement_of(
    out: sqp::Outcome,
    log: nlp::History<sqp::IterationRecord>,
    start: Instant,
) -> (Vec<f64>, Refinement) {
    let refinement = Refinement {
        start_objective: out.start_objective,
        start_max_violation: out.start_max_violation,
        objective: out.objective,
        max_violation: out.max_violation,
        status: out.solution.status,
        iterations: out.solution.iterations,
        evaluations: out.solution.evaluations,
        wall_time_s: start.elapsed().as_secs_f64(),
        setup_time_s: out.setup_time_s,
        timing: out.timing,
        log: log.0,
        starts: 1,
    };
    (out.solution.x, refinement)
}

/// Refines each of `starts` in turn (the PSO's best, then runners-up of
/// its final swarm) until one ends feasible and within `tolerance` of
/// the bound of `stage`: a local method stalls in the local minima of a
/// nonconvex problem, and a few starts get past most of them. Keeps the
/// best result by feasibility on the re-simulated transcription, then
/// objective.
pub(crate) fn refine_starts<P: nlp::Smooth + nlp::Lifted + Transcription>(
    problem: &P,
    starts: &[Vec<f64>],
    scenario: &Scenario,
    stage: RefinementStage,
) -> Result<(Vec<f64>, Refinement), nlp::Error> {
    let refine_one = |x0: &[f64]| refine(problem, x0, scenario, stage);
    refine_starts_by(problem, starts, scenario, stage, refine_one)
}

/// [`refine_starts`], each start refined by `refine_one` (phase 1 held in
/// its start's sampling interval, or moved down from one to the next,
/// `sqp.phase1_tf1`); `problem` judges the results.
fn refine_starts_by<P: Transcription>(
    problem: &P,
    starts: &[Vec<f64>],
    scenario: &Scenario,
    stage: RefinementStage,
    refine_one: impl Fn(&[f64]) -> Result<(Vec<f64>, Refinement), nlp::Error>,
) -> Result<(Vec<f64>, Refinement), nlp::Error> {
    let bound = stage.bound(scenario);
    let mut best: Option<(bool, Vec<f64>, Refinement)> = None;
    let (mut spent, mut count) = (Cost::default(), 0);
    for x0 in starts {
        let (x, r) = refine_one(x0)?;
        (spent, count) = (spent.add(Cost::of(&r)), count + 1);
        let feasible = problem.violations(&x).feasible();
        let done = feasible && r.objective - bound <= START_TOLERANCE_M;
        let better = best
            .as_ref()
            .is_none_or(|(f, _, b)| (!feasible, r.objective) < (!*f, b.objective));
        if better {
            best = Some((feasible, x, r));
        }
        if done {
            break;
        }
    }
    let (_, x, r) = best.expect("at least one start");
    Ok((
        x,
        Refinement {
            starts: count,
            ..spent.charge(r)
        },
    ))
}

/// What refinements cost, summed: wall and Clarabel set-up time,
/// evaluations, iterations and the split of the time.
#[derive(Clone, Copy, Default)]
struct Cost {
    wall_time_s: f64,
    setup_time_s: f64,
    evaluations: usize,
    iterations: usize,
    timing: sqp::Timing,
}

impl Cost {
    fn of(r: &Refinement) -> Cost {
        Cost {
            wall_time_s: r.wall_time_s,
            setup_time_s: r.setup_time_s,
            evaluations: r.evaluations,
            iterations: r.iterations,
            timing: r.timing,
        }
    }

    fn add(self, other: Cost) -> Cost {
        let (a, b) = (self.timing, other.timing);
        Cost {
            wall_time_s: self.wall_time_s + other.wall_time_s,
            setup_time_s: self.setup_time_s + other.setup_time_s,
            evaluations: self.evaluations + other.evaluations,
            iterations: self.iterations + other.iterations,
            timing: sqp::Timing {
                model_s: a.model_s + b.model_s,
                values_s: a.values_s + b.values_s,
                subproblem_setup_s: a.subproblem_setup_s + b.subproblem_setup_s,
                subproblem_solve_s: a.subproblem_solve_s + b.subproblem_solve_s,
                subproblem_set_ups: a.subproblem_set_ups + b.subproblem_set_ups,
                total_s: a.total_s + b.total_s,
            },
        }
    }

    /// `r` with this cost in place of its own.
    fn charge(self, r: Refinement) -> Refinement {
        Refinement {
            wall_time_s: self.wall_time_s,
            setup_time_s: self.setup_time_s,
            evaluations: self.evaluations,
            iterations: self.iterations,
            timing: self.timing,
            ..r
        }
    }
}

/// A refined objective this close to its bound ends the search for starts (m).
const START_TOLERANCE_M: f64 = 1e-4;

/// The PSO's best point of `run`, then its runners-up, `sqp.starts` in all.
fn swarm_starts(run: &PhaseRun, scenario: &Scenario) -> Vec<Vec<f64>> {
    std::iter::once(&run.x)
        .chain(&run.runners_up)
        .take(scenario.sqp.refinement.starts.max(1))
        .cloned()
        .collect()
}

/// The two-phase `pso+sqp` run (issue 9: no seed lost before the
/// refinement). Phase 1 is refined to a continuous contact time from the
/// PSO's point, feasible or not (elastic slacks repair what they can), and
/// from its runners-up while the result stays infeasible. A phase 1 that
/// stays infeasible, also after `sqp.phase1_restarts` fresh PSO solves of
/// phase 1 (each refined), ends the run as failed, phase 2 unsolved. Otherwise,
/// with `sqp.chain_phase1` (the default) the mission continues from the
/// refined phase 1: phase 2 is solved by the PSO from there, then refined.
/// Without it the PSO's phase 1 and phase 2 are kept, the refined tf1
/// reported beside them, unless the PSO's phase 1 was infeasible (it has
/// no phase 2 then) and the repaired one is chained.
pub fn refine_two_phase(
    scenario: &Scenario,
    settings: &RunSettings,
    pso: &RunRecord,
) -> Result<RunRecord, nlp::Error> {
    let mut record = pso.clone();
    record.solver = Solver::PsoSqp;
    let Some(pso_run1) = pso.phases.first() else {
        return Ok(record);
    };
    let (refined1, refined_tf1) = repaired_phase1(scenario, settings, pso_run1)?;
    if !refined1.violations.feasible() {
        record.outcome = phase1_failure(&refined1, Some(refined_tf1));
        record.outcome.note = Some(PHASE1_STILL_INFEASIBLE.into());
        record.phases = vec![refined1];
        return Ok(record);
    }
    let (run1, tf1, run2) = match (&pso.phases[..], pso.outcome.tf1) {
        ([pso_run1, pso_run2], Some(pso_tf1)) if !scenario.sqp.refinement.chain_phase1 => {
            record.phase1_refinement = refined1.refinement;
            (pso_run1.clone(), pso_tf1, pso_run2.clone())
        }
        _ => {
            let (run2, _, _) = solve_phase2(scenario, settings, &refined1, refined_tf1)?;
            (refined1, refined_tf1, run2)
        }
    };
    let (phase2, planned) = phase2_problem(scenario, settings, &run1, tf1);
    let starts = swarm_starts(&run2, scenario);
    let (x, refinement) = refine_starts(&phase2, &starts, scenario, RefinementStage::Phase2)?;
    let (strike, recorder) = phase2.record(&x);
    let refined = phase_run_refined(&run2, x, strike.j2(), recorder, refinement);
    let note = (!refined.violations.feasible()).then_some("the refined phase 2 is infeasible");
    record.outcome = two_phase_outcome(
        scenario,
        (&run1, tf1),
        (&refined, &strike),
        planned.track,
        note,
    );
    record.phases = vec![run1, refined];
    Ok(record)
}

/// Why a `pso+sqp` two-phase run stopped after phase 1.
pub(crate) const PHASE1_STILL_INFEASIBLE: &str =
    "phase 1 is infeasible after refinement: phase 2 not solved from it";

/// Phase 1 refined ([`refine_phase1`]); while it stays infeasible, phase 1
/// solved again by the PSO on a fresh stream (stage 4, 5, …) and refined,
/// up to `sqp.phase1_restarts` times. The wall time and evaluations of
/// every attempt are charged to the phase returned.
fn repaired_phase1(
    scenario: &Scenario,
    settings: &RunSettings,
    pso_run1: &PhaseRun,
) -> Result<(PhaseRun, f64), nlp::Error> {
    let (mut run, mut tf1) = refine_phase1(scenario, settings, pso_run1)?;
    let phase1 = Phase1::new(scenario, settings.points);
    for k in 0..scenario.sqp.refinement.phase1_restarts as u64 {
        if run.violations.feasible() {
            break;
        }
        let stage = settings.pso_for_stage(PHASE1_RESTART_STAGE + k);
        let (outcome, history, wall) = solve_with_pso(&phase1, &stage)?;
        let recorder = phase1.record(&outcome.solution.x).1;
        let fresh = phase_run("1", &phase1, &outcome, history, wall, recorder);
        let (spent_wall, spent_evaluations) = (run.wall_time_s, run.evaluations);
        (run, tf1) = refine_phase1(scenario, settings, &fresh)?;
        run.wall_time_s += spent_wall;
        run.evaluations += spent_evaluations;
    }
    Ok((run, tf1))
}

/// The random stream of the first phase-1 restart; later ones count up.
const PHASE1_RESTART_STAGE: u64 = 4;

/// Phase 1 refined to a continuous contact time (Eq. 15 with a free tf1),
/// from the PSO's best and then its runners-up until one ends feasible,
/// each with its own tf1 ([`Phase1FreeTime::start`]).
fn refine_phase1(
    scenario: &Scenario,
    settings: &RunSettings,
    pso_run1: &PhaseRun,
) -> Result<(PhaseRun, f64), nlp::Error> {
    let free =
        Phase1FreeTime::new(scenario, settings.points).with_rows(super::row_budget(scenario));
    let starts: Vec<Vec<f64>> = swarm_starts(pso_run1, scenario)
        .iter()
        .map(|x| free.start(x))
        .collect();
    let stage = RefinementStage::Phase1;
    let refine_one = |x0: &[f64]| match scenario.sqp.refinement.phase1_tf1 {
        Phase1Tf1::Free => refine(&free, x0, scenario, stage),
        Phase1Tf1::StartCell => refine_in_interval(&free, x0, scenario, None, ON_EDGE),
        Phase1Tf1::Descend => refine_descending(&free, x0, scenario),
    };
    let (x, refinement) = refine_starts_by(&free, &starts, scenario, stage, refine_one)?;
    let tf1 = x[x.len() - 1];
    let (_, recorder) = free.record(&x);
    Ok((
        phase_run_refined(pso_run1, x, tf1, recorder, refinement),
        tf1,
    ))
}

/// Phase 1 refined in the sampling interval of `x0`'s tf1
/// (`sqp.phase1_tf1 = "start-cell"`), from the trust radius `radius` (the
/// stage's first one if `None`). J1 = tf1, so a feasible point within
/// `at_edge` Δt of the interval's lower edge is the best the interval
/// holds: the refinement stops there (the SQP's objective target) instead
/// of proving it stationary.
fn refine_in_interval(
    free: &Phase1FreeTime,
    x0: &[f64],
    scenario: &Scenario,
    radius: Option<f64>,
    at_edge: f64,
) -> Result<(Vec<f64>, Refinement), nlp::Error> {
    let cell = free.in_cell_of(x0[x0.len() - 1]);
    let mut settings = interval_settings(scenario, &cell, at_edge);
    if let Some(radius) = radius {
        settings.trust_radius_initial =
            radius.clamp(settings.trust_radius_initial, settings.trust_radius_max);
    }
    refine_with(&cell, x0, scenario, &settings)
}

/// Phase 1's settings in the interval of `cell`: they stop the
/// refinement once feasible within `at_edge` Δt of its lower edge.
fn interval_settings(scenario: &Scenario, cell: &Phase1FreeTime, at_edge: f64) -> sqp::Settings {
    let mut settings = RefinementStage::Phase1.settings(scenario);
    settings.objective_target = Some(cell.final_time_bounds().0 + at_edge * scenario.mission.dt_s);
    settings
}

/// The settings of `sqp.phase1_tf1 = "start-cell"`'s refinement on `cell`
/// (a [`Phase1FreeTime::in_cell_of`]), for benchmarks.
pub fn start_cell_settings(scenario: &Scenario, cell: &Phase1FreeTime) -> sqp::Settings {
    interval_settings(scenario, cell, ON_EDGE)
}

/// How near its interval's lower edge (in Δt) `start-cell`'s refinement
/// stops: as near as IPOPT's own result on that edge, which tells the two
/// apart by 1e-6 s.
const ON_EDGE: f64 = 1e-7;

/// Phase 1 refined in the sampling interval of `x0`'s tf1, then again one
/// interval lower from its result while that ends feasible on its
/// interval's lower edge and the lower interval gives an earlier feasible
/// contact (the IPOPT reference's `--cells descend`), then once more with
/// tf1 free, which may cross the kinks inside an interval that stopped
/// the last round (`sqp.phase1_tf1 = "descend"`). A round in an interval
/// stops once feasible on its lower edge (the SQP's objective target), and
/// the next starts from the last accepted trust radius. One record for
/// all the rounds; a round that ends infeasible or no earlier (by more
/// than the edge tolerance, so that a round cannot end on the edge it
/// started from) is not kept.
fn refine_descending(
    free: &Phase1FreeTime,
    x0: &[f64],
    scenario: &Scenario,
) -> Result<(Vec<f64>, Refinement), nlp::Error> {
    let dt = scenario.mission.dt_s;
    let stage = RefinementStage::Phase1;
    let in_interval =
        |x0: &[f64], radius| refine_in_interval(free, x0, scenario, radius, EDGE_TOLERANCE);
    // A round is kept when it ends feasible and earlier than `total` by `by`.
    let earlier = |x: &[f64], r: &Refinement, total: &Refinement, by: f64| {
        free.violations(x).feasible() && r.objective < total.objective - by
    };
    let (mut x, mut total) = in_interval(x0, None)?;
    if !free.violations(&x).feasible() {
        return Ok((x, total));
    }
    let mut edge = free.in_cell_of(x0[x0.len() - 1]).final_time_bounds().0;
    while (x[x.len() - 1] - edge).abs() <= EDGE_TOLERANCE * dt && edge >= 2.0 * dt {
        let mut from = x.clone();
        *from.last_mut().expect("tf1") = edge;
        let radius = total.log.iter().rev().find(|l| l.accepted);
        let (lower, r) = in_interval(&from, radius.map(|l| l.trust_radius))?;
        let better = earlier(&lower, &r, &total, EDGE_TOLERANCE * dt);
        total = merged(total, r, better);
        if !better {
            break;
        }
        x = lower;
        edge -= dt;
    }
    let (last, r) = refine(free, &x, scenario, stage)?;
    let better = earlier(&last, &r, &total, 1e-9);
    total = merged(total, r, better);
    Ok((if better { last } else { x }, total))
}

/// A tf1 this close to its interval's lower edge (in Δt) ends on it: the
/// refinement's last steps creep onto an edge by about 1e-6–1e-5 s.
const EDGE_TOLERANCE: f64 = 1e-4;

/// Two refinement rounds of one start as one record: costs summed, logs
/// concatenated; the result's figures `later`'s when `take_later`.
fn merged(earlier: Refinement, later: Refinement, take_later: bool) -> Refinement {
    let cost = Cost::of(&earlier).add(Cost::of(&later));
    let log = [earlier.log.as_slice(), later.log.as_slice()].concat();
    let result = if take_later { later } else { earlier };
    Refinement {
        log,
        ..cost.charge(result)
    }
}

/// The whole-method `pso+sqp` run. With `sqp.whole_contact = "free"` (the
/// default) the contact time becomes a continuous variable and the PSO's
/// best is refined from its re-timed copies, then as it is, until one
/// reaches the bound ([`whole_starts`]). With `"first-sample"` the PSO's
/// best is refined once by the first-order SQP on the PSO's own
/// transcription, its contact held on a sampling moment.
pub fn refine_whole(
    scenario: &Scenario,
    settings: &RunSettings,
    pso: &RunRecord,
) -> Result<RunRecord, nlp::Error> {
    let mut record = pso.clone();
    record.solver = Solver::PsoSqp;
    let planned = super::planner_track_for_seed(scenario, settings.seed, 0.0);
    let problem =
        Whole::new(scenario, settings.points, planned.track).with_rows(super::row_budget(scenario));
    let run = &pso.phases[0];
    let (end, refined) = match scenario.sqp.refinement.whole_contact {
        WholeContact::FirstSample => {
            let (x, refinement) = refine_first_order(&problem, &run.x, scenario)?;
            let (end, recorder) = problem.record(&x);
            let j2 = end.strike.j2();
            (end, phase_run_refined(run, x, j2, recorder, refinement))
        }
        WholeContact::Free => {
            let free = WholeFreeContact::new(scenario, settings.points, planned.track)
                .with_rows(super::row_budget(scenario));
            let starts = whole_starts(&free, &problem, &run.x, scenario);
            let (x, refinement) = refine_starts(&free, &starts, scenario, RefinementStage::Whole)?;
            let (end, recorder) = free.record_distinct(&x);
            let j2 = end.strike.j2();
            (end, phase_run_refined(run, x, j2, recorder, refinement))
        }
    };
    record.outcome = super::whole::whole_outcome(
        scenario,
        &end,
        &refined,
        planned.track,
        "the refined mission is infeasible",
    );
    record.phases = vec![refined];
    Ok(record)
}

/// The starts of the free-contact refinement from the PSO's best `x`,
/// extended by the PSO's contact moment: re-timed by each of
/// `sqp.whole_retime_factors` that lengthens the mission, then as it is.
pub fn whole_starts(
    free: &WholeFreeContact,
    problem: &Whole,
    x: &[f64],
    scenario: &Scenario,
) -> Vec<Vec<f64>> {
    let tc = start_contact_time(problem, x);
    let x0 = WholeFreeContact::extend(x, tc);
    let tf = x[x.len() - 1];
    let arrival = free.auv_arrival(scenario, tc);
    let retimed = scenario
        .sqp
        .refinement
        .whole_retime_factors
        .iter()
        .filter_map(|factor| arrival.map(|a| tc + factor * (a - tc)))
        .filter(|&t| t > tf)
        .map(|t| free.retimed(&x0, t));
    let mut starts: Vec<Vec<f64>> = retimed.collect();
    starts.push(x0);
    starts
}

/// The contact time the free-contact refinement starts from: the PSO's
/// contact moment, or without one the sampling moment at which the UAAV
/// came closest to the AUV (Eq. 7 is then the violation it works on).
fn start_contact_time(problem: &Whole, x: &[f64]) -> f64 {
    let (end, recorder) = problem.record(x);
    end.contact_time.unwrap_or_else(|| {
        let distance =
            |s: &crate::transcription::Sample| norm3(sub3(s.uaav.position, s.auv.position));
        recorder
            .samples
            .iter()
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
            .map_or(0.0, |s| s.t)
    })
}

#[cfg(test)]
mod tests {
    use super::RefinementStage;
    use crate::scenario::Scenario;
    use std::path::Path;

    fn static_scenario() -> Scenario {
        let file = format!("{}/scenarios/static.toml", env!("CARGO_MANIFEST_DIR"));
        Scenario::load(Path::new(&file)).expect("the bundled scenario loads")
    }

    #[test]
    fn only_phase_2_takes_its_own_first_trust_radius() {
        let mut scenario = static_scenario();
        scenario.sqp.solver.trust_radius_initial = 0.2;
        scenario.sqp.refinement.phase2_trust_radius_initial = 0.05;
        scenario.sqp.refinement.stop_at_bound_m = 1e-3;
        let bound = scenario.lower_bound_m();
        let phase1 = RefinementStage::Phase1.settings(&scenario);
        let phase2 = RefinementStage::Phase2.settings(&scenario);
        let whole = RefinementStage::Whole.settings(&scenario);
        assert_eq!(phase1.trust_radius_initial, 0.2);
        assert_eq!(whole.trust_radius_initial, 0.2);
        assert_eq!(phase2.trust_radius_initial, 0.05);
        assert_eq!(phase1.objective_target, None);
        assert_eq!(phase2.objective_target, Some(bound + 1e-3));
        assert_eq!(whole.objective_target, Some(bound + 1e-3));
        scenario.sqp.refinement.stop_at_bound_m = 0.0;
        assert_eq!(
            RefinementStage::Phase2.settings(&scenario).objective_target,
            None
        );
    }

    #[test]
    fn every_stage_solves_inexactly_far_from_a_solution_by_its_own_key() {
        let mut scenario = static_scenario();
        assert_eq!(scenario.sqp.refinement.j2_subproblem_tolerance_far, 1e-6);
        assert_eq!(
            scenario.sqp.refinement.phase1_subproblem_tolerance_far,
            1e-6
        );
        scenario.sqp.solver.subproblem_tolerance_far = 5e-7;
        scenario.sqp.refinement.phase1_subproblem_tolerance_far = 3e-7;
        scenario.sqp.refinement.j2_subproblem_tolerance_far = 2e-6;
        let far = |stage: RefinementStage| stage.settings(&scenario).subproblem_tolerance_far;
        assert_eq!(far(RefinementStage::Phase1), 3e-7);
        assert_eq!(far(RefinementStage::Phase2), 2e-6);
        assert_eq!(far(RefinementStage::Whole), 2e-6);
    }

    #[test]
    fn only_phase_1_tries_the_halvings_first_by_default() {
        let mut scenario = static_scenario();
        let stages = [
            RefinementStage::Phase1,
            RefinementStage::Phase2,
            RefinementStage::Whole,
        ];
        let first = |scenario: &Scenario| stages.map(|s| s.settings(scenario).halvings_first);
        assert_eq!(first(&scenario), [true, false, false]);
        scenario.sqp.refinement.phase1_halvings_first = false;
        assert_eq!(first(&scenario), [false, false, false]);
        scenario.sqp.solver.halvings_first = true;
        assert_eq!(first(&scenario), [true, true, true]);
    }

    #[test]
    fn only_phase_1_corrects_accepted_steps_by_default() {
        let mut scenario = static_scenario();
        scenario.sqp.solver.stall_iterations = 12;
        let [p1, p2, whole] = [
            RefinementStage::Phase1,
            RefinementStage::Phase2,
            RefinementStage::Whole,
        ]
        .map(|s| s.settings(&scenario));
        let keys = |s: &sqp::Settings| {
            (
                s.correction_below_ratio,
                s.correction_rounds,
                s.stall_iterations,
                s.backtracking_bisections,
                s.correction_ratio_floor,
            )
        };
        let off = f64::NEG_INFINITY;
        assert_eq!(keys(&p1), (0.75, 4, 4, 3, -1e4));
        assert_eq!(keys(&p2), (0.0, 1, 12, 0, off));
        assert_eq!(keys(&whole), (0.0, 1, 12, 0, off));
    }
}
