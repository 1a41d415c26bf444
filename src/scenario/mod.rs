//! Scenario files (SPEC §7): every setting of one mission, read from TOML
//! with unknown fields refused, then validated so that a bad file is
//! refused with the file, the field and the reason.

mod consistency;
mod solver_table;
mod validation;

use crate::model::{ConstraintSet, Limits, Seabed, Sphere, State};
use crate::target::{KalmanSettings, Track};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A scenario file was unreadable or invalid.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A field is missing, unknown, of the wrong type or out of range.
    #[error("{file}: field `{field}`: {reason}")]
    Invalid {
        file: PathBuf,
        field: String,
        reason: String,
    },
}

/// One mission: vehicles, target, obstacles, transcription and solver
/// settings. Field units are in their names.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used in output file names.
    pub name: String,
    /// One line for the reports.
    pub description: String,
    pub mission: Mission,
    pub uaav: Uaav,
    pub auv: Auv,
    pub target: Target,
    pub strike: Strike,
    pub seabed: Seabed,
    /// Debris spheres (may be empty).
    #[serde(default)]
    pub debris: Vec<Sphere>,
    pub phase1: Phase1Settings,
    #[serde(default)]
    pub phase2: FinalTimeBounds,
    #[serde(default)]
    pub whole: FinalTimeBounds,
    pub collocation: CollocationSettings,
    pub pso: PsoSettings,
    pub sqp: SqpSettings,
    pub report: ReportSettings,
    /// The closed loop (issue 13); absent, its defaults serve `--closed-loop`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<ClosedLoopSettings>,
}

/// The closed loop (SPEC §7, "Closed loop"): during the mission the target
/// is observed once per Δt with `target.kalman`'s noise, and the rest of
/// the mission is re-solved every `period_s` from the vehicles' states.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ClosedLoopSettings {
    /// Replanning period (s): a whole number of sampling intervals Δt, so
    /// that every replanning moment is a sampling moment. Default 1 s.
    #[serde(default = "one_second")]
    pub period_s: f64,
    /// Iteration limit of one replan's SQP (`pso+sqp`). Default 3:
    /// measured on moving-kalman over 30 seeds, 3 hit on 30 of 30 with a
    /// median of 3 iterations, 1 (a real-time iteration) on 28 of 30 with
    /// a quarter of the time (README, "Closed loop").
    #[serde(default = "three")]
    pub sqp_max_iterations: usize,
    /// First trust radius of a replan's SQP (scaled variables, as
    /// `sqp::Settings::trust_radius_initial`): a warm start sits near its
    /// optimum, so a smaller first step than a PSO start's. Default 0.1.
    #[serde(default = "tenth")]
    pub sqp_trust_radius_initial: f64,
    /// Clarabel's tolerances in a replan's subproblems (as
    /// `sqp::Settings::subproblem_tolerance`). Default 1e-9, the refinement's.
    #[serde(default = "clarabel_tolerance")]
    pub sqp_subproblem_tolerance: f64,
    /// Observation model during the mission: `kalman` (one fix per Δt,
    /// the noise of the window before t0, the same stream) or `none` (the
    /// filter keeps its estimate from the plan time; a control experiment).
    #[serde(default)]
    pub observation: Observation,
}

impl Default for ClosedLoopSettings {
    fn default() -> Self {
        ClosedLoopSettings {
            period_s: one_second(),
            sqp_max_iterations: three(),
            sqp_trust_radius_initial: tenth(),
            sqp_subproblem_tolerance: clarabel_tolerance(),
            observation: Observation::default(),
        }
    }
}

/// What the closed loop observes of the target during the mission.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Observation {
    /// One position fix per Δt from the run's noise stream (`target.kalman`).
    #[default]
    Kalman,
    /// No observation after the first plan.
    None,
}

fn one_second() -> f64 {
    1.0
}

fn tenth() -> f64 {
    0.1
}

fn clarabel_tolerance() -> f64 {
    1e-9
}

/// Mission-wide settings.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    /// Sampling interval Δt (s); SPEC: 1.
    pub dt_s: f64,
    /// Margin for the strict `z > 0` of Eqs. 7 and 9 (m); SPEC: e.g. 1e-3.
    pub strict_margin_m: f64,
    /// A strike hits when J2 ≤ target radius + this (m); SPEC: 0.5.
    pub hit_tolerance_m: f64,
}

/// Initial state shared by both vehicles' tables.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Position (m), z positive downward.
    pub position_m: [f64; 3],
    /// Speed V (m/s).
    pub speed_mps: f64,
    /// Pitch θ (rad).
    pub theta_rad: f64,
    /// Yaw φ (rad).
    pub phi_rad: f64,
}

impl Start {
    /// As a model state.
    pub fn state(&self) -> State<f64> {
        State {
            position: self.position_m,
            speed: self.speed_mps,
            theta: self.theta_rad,
            phi: self.phi_rad,
        }
    }
}

/// The aerial-aquatic vehicle.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Uaav {
    pub start: Start,
    /// Limits in air (Eqs. 2, 5).
    pub air: Limits,
    /// Limits in water (Eqs. 3, 5).
    pub water: Limits,
    /// V_Ucri (m/s, Eq. 6).
    pub v_cri_mps: f64,
    /// z_Ucri (m, Eq. 6).
    pub z_cri_m: f64,
}

/// The underwater vehicle.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Auv {
    pub start: Start,
    /// Limits (Eqs. 4, 10).
    pub limits: Limits,
}

/// What the planner knows of the target's motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Knowledge {
    /// The true motion (static and moving-known).
    Exact,
    /// A constant-velocity Kalman filter's prediction from noisy
    /// measurements (moving-kalman).
    Kalman,
}

/// The target: a sphere whose centre moves at constant velocity.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Centre at mission time 0 (m).
    pub position_m: [f64; 3],
    /// True velocity (m/s).
    pub velocity_mps: [f64; 3],
    /// Radius (m); SPEC: 5.
    pub radius_m: f64,
    pub knowledge: Knowledge,
    /// Required when `knowledge = "kalman"`.
    pub kalman: Option<KalmanConfig>,
}

/// Measurements and filter of the moving-kalman scenario (SPEC §7).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct KalmanConfig {
    /// Noise σ per axis of each position measurement (m); SPEC: 1.
    pub measurement_sigma_m: f64,
    /// Measurements start this long before t0 = 0 (s); SPEC: 10.
    pub window_s: f64,
    /// White-acceleration process noise of the filter (m/s²).
    pub process_accel_sigma_mps2: f64,
    /// Prior σ of the velocity (m/s).
    pub initial_velocity_sigma_mps: f64,
    /// Seed of the measurement noise; absent (the default), each run's
    /// noise is derived from its seed (`harness::noise_seed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_seed: Option<u64>,
}

/// Strike geometry (Eqs. 7, 13, 14).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Strike {
    /// d_com (m); SPEC: 50.
    pub d_com_m: f64,
    /// d_safe (m); SPEC: 10. The triangle bound is d_safe / 2.
    pub d_safe_m: f64,
    /// θ_min (degrees); SPEC: 30.
    pub theta_min_deg: f64,
    /// φ_min (degrees); SPEC: 30.
    pub phi_min_deg: f64,
}

/// Phase 1 (SPEC §4–5).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Phase1Settings {
    /// Phase 1 fails when Eq. 7 does not hold by this time (s).
    pub max_time_s: f64,
    /// Lower end of the height collocation (m). (choice) The AUV's depth;
    /// the paper's Eq. 18 uses 0.
    pub z_end_m: f64,
}

/// Bounds of a free final time (s). An absent bound is derived from the
/// physics when the transcription is built
/// ([`crate::transcription::final_time_box`]): the lower from the earliest
/// time both vehicles can reach the strike region, the upper a documented
/// multiple of it.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FinalTimeBounds {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tf_min_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tf_max_s: Option<f64>,
}

/// Collocation (Eq. 17).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CollocationSettings {
    /// Points per control channel D; SPEC: 20.
    pub points: usize,
}

/// The swarm (SPEC §6): every field of the solver crate's own
/// [`pso::Settings`] (its default where absent), beside the harness's
/// choices of preset and per-stage dynamics, in one `[pso]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct PsoSettings {
    /// The swarm's own settings: budget, seed, dynamics, constraint and
    /// bound handling.
    pub solver: pso::Settings,
    /// The harness's choices.
    pub stages: PsoStages,
}

/// The harness's keys of `[pso]`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PsoStages {
    /// `paper`: the paper's swarm whatever the solver fields say (inertia
    /// 0.9 → 0.4, c1 = c2 = 2, clamp 1, `absorb`); absent: the fields.
    #[serde(default)]
    pub preset: Option<PsoPreset>,
    /// Phase 2's own clamp, bound handling and coefficients, where they
    /// differ from the solver fields (which then serve phase 1): measured,
    /// phase 1 finds feasibility best with a wide clamp and the paper's
    /// coefficients, phase 2 its strike best with a narrow clamp and
    /// smaller coefficients (README). Ignored under the paper preset.
    #[serde(default)]
    pub phase2: PsoStageSettings,
    /// The whole method's own clamp, bound handling and coefficients,
    /// likewise (the solver fields where absent).
    #[serde(default)]
    pub whole: PsoStageSettings,
}

impl PsoStages {
    const KEYS: [&'static str; 3] = ["preset", "phase2", "whole"];
}

/// A named swarm configuration replacing the scenario's dynamics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PsoPreset {
    /// The paper's swarm ([`pso::Settings::paper`]).
    Paper,
}

/// A stage's own swarm dynamics; an absent field keeps `[pso]`'s.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PsoStageSettings {
    /// Velocity clamp as a fraction of each variable's range.
    #[serde(default)]
    pub velocity_clamp: Option<f64>,
    /// `absorb`, `reflect` or `redraw`.
    #[serde(default)]
    pub bound_handling: Option<pso::BoundHandling>,
    /// The cognitive and social coefficients (Eq. 20): measured, phase 2's
    /// swarm ends at a J2 median of 5.0–8.0 m at 1 where the paper's 2
    /// leaves 34–53 m (90 seeds, README).
    #[serde(default)]
    pub c1: Option<f64>,
    #[serde(default)]
    pub c2: Option<f64>,
    /// Ring radius of the social term (`pso::Settings::neighbourhood`).
    #[serde(default)]
    pub neighbourhood: Option<usize>,
}

/// The refinement (SPEC §6): every field of the solver crate's own
/// [`sqp::Settings`] (its default where absent), beside the harness's
/// choices, in one `[sqp]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// The SQP's own settings: iterations, tolerances, trust region,
    /// penalty, Clarabel's budget.
    pub solver: sqp::Settings,
    /// The harness's choices.
    pub refinement: Refinement,
}

/// The harness's keys of `[sqp]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refinement {
    /// Constraint rows each first-order subproblem sees: the most nearly
    /// active ones (choice; all rows of a 70 s phase 2 are about a
    /// thousand).
    pub constraint_rows: usize,
    /// Refinement starts at most: the PSO's best, then the runners-up of
    /// its final swarm while the result is infeasible or off the bound.
    pub starts: usize,
    /// Continue the mission from the refined (earlier, continuous) contact
    /// time: phase 2 is solved again from there before its refinement.
    /// Off, the refined tf1 is reported beside a mission that keeps the
    /// PSO's phase 1.
    pub chain_phase1: bool,
    /// When phase 1 stays infeasible after its refinement, the PSO solves
    /// phase 1 again on a fresh random stream and that is refined, up to
    /// this many times (count; default 3): measured, the refinement
    /// rarely repairs a phase 1 that ends with a negative UAAV speed, and a
    /// fresh swarm is feasible nine times in ten.
    #[serde(default = "three")]
    pub phase1_restarts: usize,
    /// Which SQP refines phases 1 and 2, and the whole method with a free
    /// contact time. Default `second-order`.
    #[serde(default)]
    pub method: RefinementMethod,
    /// How the whole method's refinement treats the contact time t_c:
    /// `free` (default), a continuous decision variable
    /// ([`crate::transcription::WholeFreeContact`]), refined by `method`;
    /// or `first-sample`, the PSO's rule (the first sampling moment at
    /// which Eq. 7 holds), refined by the first-order SQP.
    #[serde(default)]
    pub whole_contact: WholeContact,
    /// With a free contact time, the whole method's refinement starts from
    /// the PSO's best re-timed so that the AUV has each of these factors
    /// times its shortest travel time to the target after the PSO's contact
    /// ([`crate::transcription::WholeFreeContact::retimed`]), in turn until
    /// one reaches the bound, then from the PSO's best as it is. Empty: no
    /// re-timed start. Default `[1.3, 1.15, 1.0, 1.6, 2.0]`: measured over
    /// 30 seeds of six scenarios against the former `[1.0, 1.3, 1.6, 2.0]`,
    /// two more runs at the bound, 5 % fewer SQP iterations, the median
    /// refinement shorter on five (README, "The whole method's first
    /// start").
    #[serde(default = "retime_factors")]
    pub whole_retime_factors: Vec<f64>,
    /// The second-order refinement of a phase whose objective has a known
    /// lower bound (phase 2 and the whole method: the triangle bound
    /// d_safe / 2) ends as soon as it is feasible within this distance of
    /// it (m; `sqp::Settings::objective_target`). 0: no such stop.
    /// Default 1e-4 (measured on 30 seeds: phase 2's refinement 122 ->
    /// 88 ms median on static, 116 -> 88 ms on moving-known; README).
    #[serde(default = "stop_at_bound")]
    pub stop_at_bound_m: f64,
    /// The first trust radius of phase 2's refinement (scaled units, as
    /// `sqp.trust_radius_initial`, which phase 1 and the whole method
    /// keep). Default 0.03 (measured on 30 seeds of five scenarios against
    /// 0.1: phase 2's median 4–19 % faster, every seed still at the bound;
    /// the whole method lost 7 of 40 successes at 0.03, hence its own key;
    /// README).
    #[serde(default = "phase2_radius")]
    pub phase2_trust_radius_initial: f64,
    /// The `sqp::Settings::subproblem_tolerance_far` of the stages that
    /// minimise J2, phase 2 and the whole method: their subproblems solved
    /// as loosely as this while far from a solution (0: every subproblem
    /// at `sqp.subproblem_tolerance`). Default 1e-6 (measured on 30 seeds:
    /// phase 2's median 18–29 % faster on six of seven scenarios, static's
    /// within the noise; the whole method's 13–35 % on four; as many runs
    /// at the bound; README, "Inexact subproblems").
    #[serde(default = "tolerance_far")]
    pub j2_subproblem_tolerance_far: f64,
    /// Phase 1's `sqp::Settings::subproblem_tolerance_far` (0: every
    /// subproblem exact). Default 1e-6 (measured on 30 seeds of four
    /// scenarios: 12–44 % fewer interior-point iterations, the mean tf1
    /// over the four 0.015 s later than exact; README, "Inexact
    /// subproblems in phase 1").
    #[serde(default = "tolerance_far")]
    pub phase1_subproblem_tolerance_far: f64,
    /// Phase 1's second-order refinement tries a rejected step's halvings
    /// before its second-order correction (`sqp::Settings::halvings_first`
    /// for that stage; phase 2 and the whole method keep the scenario's
    /// `sqp.halvings_first`). Default `true` (measured on 30 seeds of four
    /// scenarios: phase 1's median 28–42 % faster, every seed still at the
    /// bound; the whole method was slower with it, so it has its own key;
    /// README).
    #[serde(default = "yes")]
    pub phase1_halvings_first: bool,
    /// Phase 1's second-order refinement corrects steps accepted with a
    /// merit ratio below this too (`sqp::Settings::correction_below_ratio`
    /// for that stage; phase 2 and the whole method keep the scenario's
    /// `sqp.correction_below_ratio`). Default 0.75 (measured on 30 seeds
    /// of four scenarios; README, "Correcting accepted steps").
    #[serde(default = "phase1_correction_below")]
    pub phase1_correction_below_ratio: f64,
    /// Phase 1's `sqp::Settings::correction_ratio_floor`: a full step
    /// rejected with a merit ratio below this is not corrected (phase 2
    /// and the whole method keep the scenario's
    /// `sqp.correction_ratio_floor`). Default -1e4 (measured on 30 seeds of
    /// the six study scenarios; README, "Corrections only where they can
    /// pass"); `-inf` corrects every rejected step, as before.
    #[serde(default = "phase1_correction_floor")]
    pub phase1_correction_ratio_floor: f64,
    /// Phase 1's `sqp::Settings::correction_rounds`. Default 4 (README,
    /// "Correcting accepted steps").
    #[serde(default = "four")]
    pub phase1_correction_rounds: usize,
    /// Phase 1's `sqp::Settings::stall_iterations`: with its accepted
    /// steps corrected, phase 1 needs a shorter window than the other
    /// stages. Default 4 with the bisections below (5 before them; README,
    /// "Correcting accepted steps", "Bisections towards the kink").
    #[serde(default = "four")]
    pub phase1_stall_iterations: usize,
    /// Phase 1's `sqp::Settings::backtracking_bisections`: a passing
    /// halving lengthened towards the kink that stopped the full step.
    /// Default 3 (measured on 30 seeds of four scenarios with a stall
    /// window of 4: the mean tf1 0.01–0.07 s earlier, the median time the
    /// same or lower; on `extra/south`, with the inexact subproblems, 0.37 s
    /// later; README, "Bisections towards the kink"). `0`: the halvings
    /// alone.
    #[serde(default = "three")]
    pub phase1_backtracking_bisections: usize,
    /// Phase 1's second-order refinement refills the last iteration's
    /// Clarabel solver where the subproblem's sparsity allows
    /// (`sqp::Settings::subproblem_reuse` for that stage; phase 2 and the
    /// whole method keep the scenario's `sqp.subproblem_reuse`). Default
    /// `true` (measured on 30 seeds of four scenarios, two rounds each:
    /// half the Clarabel set-ups, phase 1's median 0–12 % lower on three
    /// and within the noise on moving-known, every seed at the bound, the
    /// mean tf1 earlier on all four; README, "The last iteration's Clarabel
    /// solver, refilled").
    #[serde(default = "yes")]
    pub phase1_subproblem_reuse: bool,
    /// Where phase 1's refinement may move tf1: `free` (default), across
    /// sampling intervals in one run; `start-cell`, inside the sampling
    /// interval of each start's tf1, the final-time box of the IPOPT
    /// reference's restricted form (`tools/ipopt`), so that the two are
    /// timed on the same problem in tf1; or `descend`, that interval first
    /// and then one lower at a time while the result ends on its lower
    /// edge, then once free (measured on 30 seeds of four scenarios:
    /// `free` the faster of the two that leave the start's interval,
    /// `descend` 0.31–0.94 s earlier contacts on average at 1.4–2.3 times
    /// its time; `start-cell` 0.42–1.08 times IPOPT's median on IPOPT's
    /// box; README, "Phase 1 on IPOPT's problem, and below it").
    #[serde(default)]
    pub phase1_tf1: Phase1Tf1,
    /// The second-order refinement also enforces Eqs. 9, 11, 12 and 13 at
    /// the inner moments of the between-samples sub-grid
    /// (`report.subgrid_steps` sub-steps of every interval), so that the
    /// refined plan is safe between samples too. Default `false`: the
    /// benchmark compares the PSO and the refinement on the same
    /// transcription. The first-order solver and the whole method ignore it.
    #[serde(default)]
    pub subgrid_safety: bool,
    /// The second-order refinement's model holds Eq. 11 at samples in air
    /// too, for every debris sphere wholly under water (satisfied there by
    /// geometry, so the verdict is the same): the rows then stay the same
    /// as a sample crosses the surface, and a rejected step's second-order
    /// correction can be formed. Default `true` (measured on 30 seeds of
    /// four scenarios: phase 1's median iterations 35–41 → 28–32; the
    /// whole method 18 of 20 at the bound against 15; README). `false`:
    /// under water only.
    #[serde(default = "yes")]
    pub debris_rows_in_air: bool,
}

impl Refinement {
    const KEYS: [&'static str; 21] = [
        "constraint_rows",
        "starts",
        "chain_phase1",
        "phase1_restarts",
        "method",
        "whole_contact",
        "whole_retime_factors",
        "stop_at_bound_m",
        "phase2_trust_radius_initial",
        "j2_subproblem_tolerance_far",
        "phase1_subproblem_tolerance_far",
        "phase1_halvings_first",
        "phase1_correction_below_ratio",
        "phase1_correction_ratio_floor",
        "phase1_correction_rounds",
        "phase1_stall_iterations",
        "phase1_backtracking_bisections",
        "phase1_subproblem_reuse",
        "phase1_tf1",
        "subgrid_safety",
        "debris_rows_in_air",
    ];
}

impl<'de> Deserialize<'de> for PsoSettings {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (stages, solver) = solver_table::split(d, &PsoStages::KEYS)?;
        Ok(PsoSettings { solver, stages })
    }
}

impl<'de> Deserialize<'de> for SqpSettings {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (refinement, solver) = solver_table::split(d, &Refinement::KEYS)?;
        Ok(SqpSettings { solver, refinement })
    }
}

/// The SQP variants of the refinement (SPEC §6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RefinementMethod {
    /// Lifted states, all rows sparse, exact block Hessian
    /// ([`sqp::solve_lifted`]).
    #[default]
    SecondOrder,
    /// Single shooting, the most nearly active rows, a diagonal
    /// quasi-Newton curvature ([`sqp::solve`]).
    FirstOrder,
}

/// The contact time of the whole method's refinement (issue 8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WholeContact {
    /// t_c a continuous decision variable, Eq. 7 required at it.
    #[default]
    Free,
    /// t_c the first sampling moment at which Eq. 7 holds (the PSO's
    /// transcription; a step function of the decision vector).
    FirstSample,
}

/// Where phase 1's refinement may move the contact time tf1 (issue 8);
/// also `--phase1-tf1` of the solving commands, and the `phase1_tf1`
/// column of `reports/runs.csv`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Phase1Tf1 {
    /// Anywhere in [Δt, phase1.max_time_s].
    #[default]
    Free,
    /// Inside the sampling interval of the start's tf1
    /// ([`crate::transcription::Phase1FreeTime::in_cell_of`]).
    StartCell,
    /// Inside the start's sampling interval, then the next lower one
    /// while the result ends on its interval's lower edge and the lower
    /// interval gives an earlier contact.
    Descend,
}

impl Phase1Tf1 {
    /// The name in scenario files, on the command line and in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Phase1Tf1::Free => "free",
            Phase1Tf1::StartCell => "start-cell",
            Phase1Tf1::Descend => "descend",
        }
    }
}

fn three() -> usize {
    3
}

fn four() -> usize {
    4
}

fn phase1_correction_below() -> f64 {
    0.75
}

fn phase1_correction_floor() -> f64 {
    -1e4
}

fn yes() -> bool {
    true
}

fn stop_at_bound() -> f64 {
    1e-4
}

fn phase2_radius() -> f64 {
    0.03
}

fn tolerance_far() -> f64 {
    1e-6
}

fn retime_factors() -> Vec<f64> {
    vec![1.3, 1.15, 1.0, 1.6, 2.0]
}

/// Report settings.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSettings {
    /// RK4 sub-steps per sampling interval of the between-samples check (SPEC §3).
    pub subgrid_steps: usize,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Scenario::parse(&text, path)
    }

    /// Parses and validates scenario text; `file` names it in errors.
    pub fn parse(text: &str, file: &Path) -> Result<Scenario, ScenarioError> {
        let invalid = |field: String, reason: String| ScenarioError::Invalid {
            file: file.to_path_buf(),
            field,
            reason,
        };
        let deserializer = toml::Deserializer::parse(text)
            .map_err(|e| invalid("(document)".into(), one_line(&e.to_string())))?;
        let scenario: Scenario = serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let (field, reason) = validation::field_of_error(
                &e.path().to_string(),
                e.inner().message(),
                &one_line(&e.inner().to_string()),
            );
            invalid(field, reason)
        })?;
        scenario
            .validate()
            .map_err(|(field, reason)| invalid(field, reason))?;
        Ok(scenario)
    }

    /// The constraint settings of the model.
    pub fn constraints(&self) -> ConstraintSet {
        ConstraintSet {
            uaav_air: self.uaav.air,
            uaav_water: self.uaav.water,
            auv: self.auv.limits,
            v_cri_mps: self.uaav.v_cri_mps,
            z_cri_m: self.uaav.z_cri_m,
            d_com_m: self.strike.d_com_m,
            d_safe_m: self.strike.d_safe_m,
            theta_min_rad: self.strike.theta_min_deg.to_radians(),
            phi_min_rad: self.strike.phi_min_deg.to_radians(),
            strict_margin_m: self.mission.strict_margin_m,
            debris: self.debris.clone(),
            seabed: self.seabed,
        }
    }

    /// The target's true motion.
    pub fn true_track(&self) -> Track {
        Track {
            start: self.target.position_m,
            velocity: self.target.velocity_mps,
        }
    }

    /// Filter settings of a Kalman scenario.
    pub fn kalman_settings(&self) -> Option<KalmanSettings> {
        self.target.kalman.as_ref().map(|k| KalmanSettings {
            measurement_sigma: k.measurement_sigma_m,
            process_accel_sigma: k.process_accel_sigma_mps2,
            initial_velocity_sigma: k.initial_velocity_sigma_mps,
        })
    }

    /// The triangle bound J2 ≥ d_safe / 2 (SPEC §4).
    pub fn lower_bound_m(&self) -> f64 {
        0.5 * self.strike.d_safe_m
    }

    /// The closed loop's settings: the scenario's table or the defaults.
    pub fn closed_loop_settings(&self) -> ClosedLoopSettings {
        self.closed_loop.clone().unwrap_or_default()
    }

    /// Range checks after parsing: `Err((field, reason))`.
    fn validate(&self) -> Result<(), (String, String)> {
        validation::validate(self)
    }
}

/// Error messages of the TOML parser span several lines; reports want one.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::Phase1Tf1;
    use clap::ValueEnum;

    #[test]
    fn phase1_tf1_has_one_spelling_for_files_the_command_line_and_the_csv() {
        for mode in Phase1Tf1::value_variants() {
            let value = mode.to_possible_value().expect("not skipped");
            assert_eq!(value.get_name(), mode.name());
            let serde = toml::Value::try_from(mode).expect("a unit variant serialises");
            assert_eq!(serde.as_str(), Some(mode.name()));
        }
    }
}
