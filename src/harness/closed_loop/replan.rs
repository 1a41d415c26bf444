//! One replan of the closed loop: a solver re-solving the rest of phase 2
//! from a warm start (the previous plan shifted in time), and the rule that
//! keeps the previous plan unless the new one is at least as good.

use crate::harness::derive_seed;
use crate::scenario::Scenario;
use crate::transcription::{Phase2, Transcription};

/// What a replan's solver returned.
#[derive(Clone, Debug)]
pub struct Solved {
    pub x: Vec<f64>,
    pub status: nlp::Status,
    pub iterations: usize,
    pub evaluations: usize,
}

/// A solver of the closed loop's replans: re-solves `problem` from the
/// warm start `warm`; `index` (1, 2, …) numbers the replan, for a solver
/// that draws random numbers (a seed fixes the result).
pub trait Replanner: Sync {
    fn solve(&self, problem: &Phase2, warm: &[f64], index: usize) -> Result<Solved, nlp::Error>;
}

/// `pso+sqp`'s replan: the lifted second-order SQP from the warm start
/// alone, no new swarm (the warm start is near the optimum of the new
/// prediction, which moves by the prediction's change).
pub struct SqpReplanner {
    settings: sqp::Settings,
}

impl SqpReplanner {
    /// The scenario's SQP (`[sqp]`) with the closed loop's iteration
    /// budget, first trust radius and Clarabel tolerance.
    pub fn new(scenario: &Scenario) -> Self {
        let own = scenario.closed_loop_settings();
        SqpReplanner {
            settings: sqp::Settings {
                max_iterations: own.sqp_max_iterations,
                trust_radius_initial: own.sqp_trust_radius_initial,
                subproblem_tolerance: own.sqp_subproblem_tolerance,
                ..scenario.sqp.solver.clone()
            },
        }
    }
}

impl Replanner for SqpReplanner {
    fn solve(&self, problem: &Phase2, warm: &[f64], _index: usize) -> Result<Solved, nlp::Error> {
        let out = sqp::solve_lifted(problem, warm, &self.settings, &mut nlp::NoObserver)?;
        Ok(Solved {
            x: out.solution.x,
            status: out.solution.status,
            iterations: out.solution.iterations,
            evaluations: out.solution.evaluations,
        })
    }
}

/// `pso`'s replan: phase 2's swarm with the warm start as particle 0, on
/// a stream derived from the run's seed and the replan's index.
pub struct PsoReplanner {
    settings: pso::Settings,
    run_seed: u64,
}

/// The random streams of the PSO replans start here (stage + index).
const REPLAN_STAGE: u64 = 2000;

impl PsoReplanner {
    /// Phase 2's swarm settings of the run (`pso_for_stage(2)`).
    pub fn new(settings: &crate::harness::RunSettings) -> Self {
        PsoReplanner {
            settings: settings.pso_for_stage(2),
            run_seed: settings.seed,
        }
    }
}

impl Replanner for PsoReplanner {
    fn solve(&self, problem: &Phase2, warm: &[f64], index: usize) -> Result<Solved, nlp::Error> {
        let settings = pso::Settings {
            seed: derive_seed(self.run_seed, REPLAN_STAGE + index as u64),
            ..self.settings.clone()
        };
        let out = pso::solve_from(problem, &settings, Some(warm), &mut nlp::NoObserver)?;
        Ok(Solved {
            x: out.solution.x,
            status: out.solution.status,
            iterations: out.solution.iterations,
            evaluations: out.solution.evaluations,
        })
    }
}

/// A plan: a phase 2 from a replanning moment, its decision vector, its
/// simulation, and how many of its sampling intervals have been flown.
#[derive(Clone, Debug)]
pub(super) struct Plan {
    pub problem: Phase2,
    pub x: Vec<f64>,
    pub samples: Vec<crate::transcription::Sample>,
    pub feasible: bool,
    pub flown: usize,
}

impl Plan {
    pub fn new(problem: Phase2, x: Vec<f64>) -> Plan {
        let (_, recorder) = problem.record(&x);
        Plan {
            feasible: recorder.violations.feasible() && x.iter().all(|v| v.is_finite()),
            samples: recorder.samples,
            problem,
            x,
            flown: 0,
        }
    }

    /// Mission time of the planned strike (s).
    pub fn strike_time(&self) -> f64 {
        self.samples.last().expect("a plan has samples").t
    }

    /// J2 of the planned strike against `track` (Eq. 16).
    pub fn j2_against(&self, track: &crate::target::Track) -> f64 {
        let end = self.samples.last().expect("a plan has samples");
        let p = track.position(end.t);
        let d = |q: [f64; 3]| (0..3).map(|i| (q[i] - p[i]).powi(2)).sum::<f64>().sqrt();
        d(end.uaav.position).max(d(end.auv.position))
    }

    /// Sampling intervals of the plan not flown yet.
    pub fn intervals_left(&self) -> usize {
        self.samples.len() - 1 - self.flown
    }

    /// The sampling moment the vehicles are at.
    pub fn now(&self) -> &crate::transcription::Sample {
        &self.samples[self.flown]
    }
}

/// Never worse: a new plan replaces the previous one only if it is
/// feasible and its J2 against the new prediction is no larger than the
/// previous plan's (or the previous plan was infeasible).
pub(super) fn accept(new: &Plan, previous: &Plan, track: &crate::target::Track) -> bool {
    new.feasible && (!previous.feasible || new.j2_against(track) <= previous.j2_against(track))
}
