//! Runs a method on a scenario with a solver and keeps everything the
//! reports need: per-phase results, trajectories, timings, evaluations,
//! and the verdict (feasibility per family, J2, gap to the bound, hit).

mod choice;
pub mod closed_loop;
mod knowledge;
mod record;
mod refine;
mod subgrid;
mod two_phase;
mod whole;

pub use choice::{Method, Solver};
pub use closed_loop::{run_closed_loop, ClosedLoopLog, Replan};
pub use knowledge::{noise_seed, planner_track, planner_track_for_seed, PlannerTrack};
pub use record::{MissionOutcome, PhaseRun, RunRecord, SwarmCensus};
pub use refine::{
    refine_two_phase, refine_whole, start_cell_settings, whole_starts, Refinement, RefinementStage,
};
pub use subgrid::between_samples;
pub use two_phase::run_two_phase;
pub use whole::run_whole;

use crate::scenario::Scenario;
use crate::transcription::{Recorder, Sample, Transcription, Violations};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Settings of one run: the scenario's own unless overridden.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    pub seed: Option<u64>,
    pub swarm_size: Option<usize>,
    pub iterations: Option<usize>,
    pub points: Option<usize>,
    pub constraint_handling: Option<pso::ConstraintHandling>,
    /// Replace the swarm's dynamics by the paper's (`pso::Settings::paper`).
    pub paper_pso: bool,
    pub bound_handling: Option<pso::BoundHandling>,
    pub velocity_clamp: Option<f64>,
    /// Phase 2's own bound handling and clamp (over `pso.phase2.*`; its
    /// coefficients stay the scenario's).
    pub phase2_bound_handling: Option<pso::BoundHandling>,
    pub phase2_velocity_clamp: Option<f64>,
    /// Ring radius of phase 1's social term, and phase 2's own.
    pub neighbourhood: Option<usize>,
    pub phase2_neighbourhood: Option<usize>,
}

/// The settings a run actually used.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    pub seed: u64,
    pub points: usize,
    /// The swarm of phase 1 and of the whole method.
    pub pso: pso::Settings,
    /// Phase 2's own swarm dynamics.
    pub phase2: StageSwarm,
    /// The whole method's own swarm dynamics.
    pub whole: StageSwarm,
}

/// The swarm dynamics a stage may set apart from phase 1's (`pso.phase2`,
/// `pso.whole`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageSwarm {
    pub bound_handling: pso::BoundHandling,
    pub velocity_clamp: f64,
    pub c1: f64,
    pub c2: f64,
    pub neighbourhood: usize,
}

impl StageSwarm {
    /// Phase 1's dynamics in `pso`.
    fn of(pso: &pso::Settings) -> Self {
        StageSwarm {
            bound_handling: pso.bound_handling,
            velocity_clamp: pso.velocity_clamp,
            c1: pso.c1,
            c2: pso.c2,
            neighbourhood: pso.neighbourhood,
        }
    }

    /// `settings` with this stage's dynamics.
    fn apply(self, settings: &mut pso::Settings) {
        settings.bound_handling = self.bound_handling;
        settings.velocity_clamp = self.velocity_clamp;
        settings.c1 = self.c1;
        settings.c2 = self.c2;
        settings.neighbourhood = self.neighbourhood;
    }
}

impl RunSettings {
    /// The scenario's settings with `overrides` applied.
    /// The scenario's `pso.preset = "paper"` (or `overrides.paper_pso`)
    /// replaces the swarm's dynamics by the paper's; explicit bound-handling
    /// and clamp overrides apply on top of it.
    pub fn new(scenario: &Scenario, overrides: &Overrides) -> RunSettings {
        let p = &scenario.pso.solver;
        let seed = overrides.seed.unwrap_or(p.seed);
        let mut pso = pso::Settings {
            swarm_size: overrides.swarm_size.unwrap_or(p.swarm_size),
            iterations: overrides.iterations.unwrap_or(p.iterations),
            constraint_handling: overrides
                .constraint_handling
                .unwrap_or(p.constraint_handling),
            seed,
            ..p.clone()
        };
        let stages = &scenario.pso.stages;
        let paper = stages.preset.is_some() || overrides.paper_pso;
        if paper {
            pso = pso.paper();
        }
        pso.bound_handling = overrides.bound_handling.unwrap_or(pso.bound_handling);
        pso.velocity_clamp = overrides.velocity_clamp.unwrap_or(pso.velocity_clamp);
        pso.neighbourhood = overrides.neighbourhood.unwrap_or(pso.neighbourhood);
        let stage = |own: &crate::scenario::PsoStageSettings| {
            let base = StageSwarm::of(&pso);
            if paper {
                return base;
            }
            StageSwarm {
                bound_handling: own.bound_handling.unwrap_or(base.bound_handling),
                velocity_clamp: own.velocity_clamp.unwrap_or(base.velocity_clamp),
                c1: own.c1.unwrap_or(base.c1),
                c2: own.c2.unwrap_or(base.c2),
                neighbourhood: own.neighbourhood.unwrap_or(base.neighbourhood),
            }
        };
        let mut phase2 = stage(&stages.phase2);
        phase2.bound_handling = overrides
            .phase2_bound_handling
            .unwrap_or(phase2.bound_handling);
        phase2.velocity_clamp = overrides
            .phase2_velocity_clamp
            .unwrap_or(phase2.velocity_clamp);
        phase2.neighbourhood = overrides
            .phase2_neighbourhood
            .unwrap_or(phase2.neighbourhood);
        RunSettings {
            seed,
            points: overrides.points.unwrap_or(scenario.collocation.points),
            phase2,
            whole: stage(&stages.whole),
            pso,
        }
    }

    /// The same run with the paper's swarm in every stage (SPEC §6): the
    /// `pso-paper` solver of the benchmark, reported beside `pso`.
    pub fn paper(&self) -> RunSettings {
        let pso = self.pso.clone().paper();
        let stage = StageSwarm::of(&pso);
        RunSettings {
            pso,
            phase2: stage,
            whole: stage,
            ..self.clone()
        }
    }

    /// Checks what the overrides may have put out of range (the scenario's
    /// own values were validated with the file).
    pub fn validate(&self) -> Result<(), nlp::Error> {
        if self.points < 2 {
            return Err(nlp::Error::InvalidSetting {
                name: "points",
                reason: format!("collocation needs at least 2 points, got {}", self.points),
            });
        }
        self.pso_for_stage(2).validate()?;
        self.pso_for_stage(3).validate()?;
        self.pso.validate()
    }

    /// PSO settings for one stage of a run (1: phase 1, 2: phase 2, 3: the
    /// whole method): stage `k` draws from its own random stream, derived
    /// from the run's seed; phase 2 and the whole method have their own
    /// bound handling, clamp and coefficients ([`StageSwarm`]).
    pub fn pso_for_stage(&self, stage: u64) -> pso::Settings {
        let mut settings = pso::Settings {
            seed: derive_seed(self.seed, stage),
            ..self.pso.clone()
        };
        match stage {
            2 => self.phase2.apply(&mut settings),
            3 => self.whole.apply(&mut settings),
            _ => {}
        }
        settings
    }
}

/// The refinement models' row budget from the scenario's `[sqp]`: its
/// `constraint_rows`, rows tightened by twice the SQP's feasibility
/// tolerance, and with `subgrid_safety` the sub-grid rows on
/// `report.subgrid_steps` sub-steps (the between-samples check's).
pub fn row_budget(scenario: &Scenario) -> crate::transcription::RowBudget {
    let refinement = &scenario.sqp.refinement;
    crate::transcription::RowBudget {
        max_rows: refinement.constraint_rows,
        backoff: 2.0 * scenario.sqp.solver.feasibility_tolerance,
        subgrid_steps: refinement
            .subgrid_safety
            .then_some(scenario.report.subgrid_steps),
        debris_rows_in_air: refinement.debris_rows_in_air,
    }
}

/// SplitMix64 of `seed + stage`: independent streams per stage from one seed.
pub fn derive_seed(seed: u64, stage: u64) -> u64 {
    let mut z = seed.wrapping_add(stage.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Solves one transcription with the PSO, timed; the evaluations are the
/// PSO's own count (`Solution::evaluations`).
pub(crate) fn solve_with_pso<P: nlp::Problem>(
    problem: &P,
    settings: &pso::Settings,
) -> Result<(pso::Outcome, Vec<pso::IterationRecord>, f64), nlp::Error> {
    let mut history = Tallied(nlp::History::default());
    let start = Instant::now();
    let outcome = pso::solve(problem, settings, &mut history)?;
    let wall = start.elapsed().as_secs_f64();
    Ok((outcome, history.0 .0, wall))
}

/// PSO evaluations finished in this process, over every run: what the
/// command line's progress bar shows while a long solve runs.
static EVALUATIONS: AtomicU64 = AtomicU64::new(0);

/// PSO evaluations finished so far in this process.
pub fn evaluations_so_far() -> u64 {
    EVALUATIONS.load(Ordering::Relaxed)
}

/// A history that also adds each iteration's evaluations to [`EVALUATIONS`].
struct Tallied(nlp::History<pso::IterationRecord>);

impl nlp::Observer<pso::IterationRecord> for Tallied {
    fn observe(&mut self, iteration: usize, record: &pso::IterationRecord) {
        let before = self.0 .0.last().map_or(0, |r| r.evaluations);
        let done = record.evaluations.saturating_sub(before) as u64;
        EVALUATIONS.fetch_add(done, Ordering::Relaxed);
        self.0.observe(iteration, record);
    }
}

/// A phase's result assembled from a solve and the re-simulation of its
/// best point.
pub(crate) fn phase_run<P: Transcription + Sync>(
    label: &'static str,
    problem: &P,
    outcome: &pso::Outcome,
    history: Vec<pso::IterationRecord>,
    wall_time_s: f64,
    recorder: Recorder,
) -> PhaseRun {
    PhaseRun {
        label,
        x: outcome.solution.x.clone(),
        objective: outcome.solution.evaluation.objective,
        claimed_violation: outcome.solution.evaluation.violation,
        violations: recorder.violations,
        samples: recorder.samples,
        wall_time_s,
        evaluations: outcome.solution.evaluations,
        iterations: outcome.solution.iterations,
        history,
        final_swarm: census(problem, &outcome.final_positions),
        runners_up: runners_up(outcome, RUNNERS_UP),
        refinement: None,
    }
}

/// Final-swarm particles kept per phase as further refinement starts.
const RUNNERS_UP: usize = 8;

/// The `count` fittest particles of the final swarm, fittest first, each
/// different from the global best (ties keep the lower index).
fn runners_up(outcome: &pso::Outcome, count: usize) -> Vec<Vec<f64>> {
    let score = |e: &nlp::Evaluation| (e.violation.max(0.0), e.objective);
    let mut order: Vec<usize> = (0..outcome.final_positions.len()).collect();
    order.sort_by(|&a, &b| {
        let (ea, eb) = (
            score(&outcome.final_evaluations[a]),
            score(&outcome.final_evaluations[b]),
        );
        ea.0.total_cmp(&eb.0)
            .then(ea.1.total_cmp(&eb.1))
            .then(a.cmp(&b))
    });
    order
        .into_iter()
        .map(|i| outcome.final_positions[i].clone())
        .filter(|x| *x != outcome.solution.x)
        .take(count)
        .collect()
}

/// A PSO phase with its best point replaced by the refined one.
pub(crate) fn phase_run_refined(
    pso: &PhaseRun,
    x: Vec<f64>,
    objective: f64,
    recorder: Recorder,
    refinement: Refinement,
) -> PhaseRun {
    PhaseRun {
        x,
        objective,
        violations: recorder.violations,
        samples: recorder.samples,
        wall_time_s: pso.wall_time_s + refinement.wall_time_s,
        evaluations: pso.evaluations + refinement.evaluations,
        refinement: Some(refinement),
        ..pso.clone()
    }
}

/// Constraint census of a final swarm, re-simulated in parallel.
fn census<P: Transcription + Sync>(problem: &P, positions: &[Vec<f64>]) -> SwarmCensus {
    use rayon::prelude::*;
    let violations: Vec<Violations> = positions
        .par_iter()
        .map(|x| problem.violations(x))
        .collect();
    SwarmCensus::of(&violations)
}

/// Worst value per family over several phases.
pub(crate) fn combine(phases: &[&Violations]) -> Violations {
    let mut all = Violations::default();
    for v in phases {
        for f in crate::model::Family::ALL {
            if v.applied(f) {
                all.record(f, v.worst(f));
            }
        }
    }
    all
}

/// The last sampling moment of a trajectory.
pub(crate) fn last_sample(samples: &[Sample]) -> &Sample {
    samples
        .last()
        .expect("a simulation records at least its start")
}
