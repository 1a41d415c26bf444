//! What one run leaves behind.

use super::{Method, Solver};
use crate::model::{Family, State, FAMILY_COUNT};
use crate::target::Track;
use crate::transcription::{Sample, Violations};

/// One solved phase (or the whole mission as one phase).
#[derive(Clone, Debug)]
pub struct PhaseRun {
    /// `"1"`, `"2"` or `"whole"`: the trajectory CSV's phase column.
    pub label: &'static str,
    /// Best decision vector.
    pub x: Vec<f64>,
    /// Its objective as the solver saw it (tf1, or J2 against the planned target).
    pub objective: f64,
    /// The PSO's own measure of the point's infeasibility (0: it claims feasible).
    pub claimed_violation: f64,
    /// Worst value per family of the re-simulated best point.
    pub violations: Violations,
    /// Every sampling moment of the re-simulated best point.
    pub samples: Vec<Sample>,
    /// Solver wall time (s).
    pub wall_time_s: f64,
    /// Forward simulations performed by the solver.
    pub evaluations: usize,
    /// Solver iterations.
    pub iterations: usize,
    /// Best fitness per iteration.
    pub history: Vec<pso::IterationRecord>,
    /// Constraint census of the solver's final population.
    pub final_swarm: SwarmCensus,
    /// The fittest other particles of the final swarm, fittest first:
    /// further starts for the refinement.
    pub runners_up: Vec<Vec<f64>>,
    /// The SQP refinement of the PSO's best point, for `pso+sqp`.
    pub refinement: Option<super::Refinement>,
}

/// How many particles of a final swarm violate each family (the paper's
/// Table 4).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SwarmCensus {
    pub particles: usize,
    pub feasible: usize,
    violating: [usize; FAMILY_COUNT],
}

impl SwarmCensus {
    /// Counts the families each of `violations` breaks.
    pub fn of(violations: &[Violations]) -> SwarmCensus {
        let mut violating = [0; FAMILY_COUNT];
        for v in violations {
            for f in v.violated() {
                violating[f.index()] += 1;
            }
        }
        SwarmCensus {
            particles: violations.len(),
            feasible: violations.iter().filter(|v| v.feasible()).count(),
            violating,
        }
    }
    /// Particles violating `family`.
    pub fn violating(&self, family: Family) -> usize {
        self.violating[family.index()]
    }
}

/// The verdict on a mission, from the re-simulated trajectories.
#[derive(Clone, Debug)]
pub struct MissionOutcome {
    /// tf1 (s), when phase 1 (or the whole method's contact) happened.
    pub tf1: Option<f64>,
    /// Mission time of the strike (s).
    pub strike_time: Option<f64>,
    /// J2 against the true target (m).
    pub j2: Option<f64>,
    /// J2 against the target the planner planned for (m).
    pub j2_planned: Option<f64>,
    /// Every constraint family satisfied over the whole mission.
    pub feasible: bool,
    /// Feasible and J2 ≤ target radius + hit tolerance.
    pub hit: bool,
    /// Worst value per family over the mission.
    pub violations: Violations,
    /// Both vehicles at the strike.
    pub terminal: Option<(State<f64>, State<f64>)>,
    /// True and planned target centre at the strike (m).
    pub target_true: Option<[f64; 3]>,
    pub target_planned: Option<[f64; 3]>,
    /// The track planned against.
    pub planned_track: Option<Track>,
    /// Worst values of Eqs. 9, 11, 12, 13 between sampling moments, on
    /// the sub-grid of SPEC §3 (information, not part of the verdict).
    pub between_samples: Violations,
    /// Why the mission ended early, if it did.
    pub note: Option<String>,
}

/// One run: scenario × method × solver × seed.
#[derive(Clone, Debug)]
pub struct RunRecord {
    pub scenario: String,
    pub method: Method,
    pub solver: Solver,
    pub seed: u64,
    pub constraint_handling: pso::ConstraintHandling,
    /// The triangle bound d_safe / 2 (m).
    pub lower_bound_m: f64,
    pub phases: Vec<PhaseRun>,
    pub outcome: MissionOutcome,
    /// Phase 1 refined to a continuous tf1 but not chained into the
    /// mission (`sqp.chain_phase1 = false`): reported beside it.
    pub phase1_refinement: Option<super::Refinement>,
    /// The closed loop's replans, for a closed-loop run.
    pub closed_loop: Option<super::ClosedLoopLog>,
}

impl RunRecord {
    /// A `pso` run of `method` on `scenario`, with no phase solved yet.
    pub(crate) fn pso(
        scenario: &crate::scenario::Scenario,
        method: Method,
        settings: &super::RunSettings,
    ) -> RunRecord {
        RunRecord {
            scenario: scenario.name.clone(),
            method,
            solver: Solver::Pso,
            seed: settings.seed,
            constraint_handling: settings.pso.constraint_handling,
            lower_bound_m: scenario.lower_bound_m(),
            phases: Vec::new(),
            outcome: super::two_phase::no_strike(&Violations::default(), "not solved"),
            phase1_refinement: None,
            closed_loop: None,
        }
    }

    /// J2 − bound for a feasible result (m).
    pub fn gap(&self) -> Option<f64> {
        match (self.outcome.feasible, self.outcome.j2) {
            (true, Some(j2)) => Some(j2 - self.lower_bound_m),
            _ => None,
        }
    }
    /// Total solver wall time (s).
    pub fn wall_time_s(&self) -> f64 {
        self.phases.iter().map(|p| p.wall_time_s).sum()
    }
    /// Total forward simulations.
    pub fn evaluations(&self) -> usize {
        self.phases.iter().map(|p| p.evaluations).sum()
    }
}
