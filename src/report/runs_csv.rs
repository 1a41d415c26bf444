//! `reports/runs.csv`: one flat row per run of the benchmark matrix, the
//! raw record every statistic and table of `reports/README.md` is made from.

use crate::harness::{Method, RunRecord, Solver};
use crate::model::{Family, FAMILY_COUNT};
use crate::scenario::Phase1Tf1;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One run: scenario × method × solver × seed, its verdict and its costs.
/// Times are wall-clock seconds; lengths metres; `NaN`-free: an absent
/// value is an empty field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    pub scenario: String,
    pub method: Method,
    pub solver: Solver,
    pub seed: u64,
    /// `ok`, or `failed: <reason>` for a run that errored or panicked.
    pub status: String,
    /// The last solver's own status (`max_iterations` for the PSO).
    pub solver_status: String,
    /// Whether the solvers' own figures claim a feasible result.
    pub claimed_feasible: bool,
    /// The harness's verdict from the re-simulated trajectory.
    pub feasible: bool,
    pub hit: bool,
    pub tf1: Option<f64>,
    /// Phase 1 refined to a continuous contact time (two-phase pso+sqp).
    pub tf1_refined: Option<f64>,
    pub strike_time: Option<f64>,
    pub j2: Option<f64>,
    pub j2_planned: Option<f64>,
    pub gap: Option<f64>,
    pub max_violation: f64,
    pub control_uaav: Option<f64>,
    pub control_auv: Option<f64>,
    pub speed_uaav: Option<f64>,
    pub surface_speed: Option<f64>,
    pub contact: Option<f64>,
    pub submerged: Option<f64>,
    pub speed_auv: Option<f64>,
    pub debris: Option<f64>,
    pub seabed: Option<f64>,
    pub separation: Option<f64>,
    pub strike_angle: Option<f64>,
    /// Terminal states: UAAV then AUV, x, y, z (m), θ, φ (rad), V (m/s).
    pub uaav_terminal: Option<String>,
    pub auv_terminal: Option<String>,
    /// Wall time per phase (s): phase 1, phase 2 (or the whole mission).
    pub time_phase1_s: Option<f64>,
    pub time_phase2_s: Option<f64>,
    pub time_pso_s: f64,
    pub time_sqp_s: f64,
    pub time_sqp_setup_s: f64,
    /// The refinement of each phase: SQP iterations and wall time (s),
    /// summed over its starts (phase 2 holds the whole method's).
    pub sqp_iterations_phase1: Option<usize>,
    pub sqp_iterations_phase2: Option<usize>,
    pub time_sqp_phase1_s: Option<f64>,
    pub time_sqp_phase2_s: Option<f64>,
    /// Where the refinements' time went (s): linearisation (models with
    /// derivatives) and Clarabel (set-up and solve).
    pub time_sqp_model_s: f64,
    pub time_sqp_clarabel_s: f64,
    pub time_total_s: f64,
    pub evaluations: usize,
    pub iterations: usize,
    pub swarm_size: usize,
    pub pso_iterations: usize,
    pub points: usize,
    pub constraint_handling: String,
    /// Where phase 1's refinement moved tf1 (`sqp.phase1_tf1`); `free` in
    /// files written before the column.
    #[serde(default)]
    pub phase1_tf1: Phase1Tf1,
    /// A fingerprint of the scenario and the flags the row was made with,
    /// its seed apart (`bench::matrix`); empty in files written before the
    /// column.
    #[serde(default)]
    pub settings_id: String,
    /// Closed-loop runs (issue 13): replans made and kept (the previous
    /// plan flew on), each replan's wall time (s) and SQP or PSO
    /// iterations, space-separated in time order, and the prediction error
    /// of the strike point at tf1 and at the last replan (m).
    #[serde(default)]
    pub replans: Option<usize>,
    #[serde(default)]
    pub replans_kept: Option<usize>,
    #[serde(default)]
    pub replan_times_s: Option<String>,
    #[serde(default)]
    pub replan_iterations: Option<String>,
    #[serde(default)]
    pub prediction_error_first_m: Option<f64>,
    #[serde(default)]
    pub prediction_error_last_m: Option<f64>,
    /// Worst values of Eqs. 9, 11, 12, 13 on the between-samples sub-grid
    /// (SPEC §3; information beside the verdict, positive = violated).
    #[serde(default)]
    pub between_submerged: Option<f64>,
    #[serde(default)]
    pub between_debris: Option<f64>,
    #[serde(default)]
    pub between_seabed: Option<f64>,
    #[serde(default)]
    pub between_separation: Option<f64>,
    pub commit: String,
    pub cpu: String,
    pub cores: usize,
}

/// The columns that hold timings: they differ from run to run.
pub const TIMING_COLUMNS: [&str; 12] = [
    "replan_times_s",
    "time_phase1_s",
    "time_phase2_s",
    "time_pso_s",
    "time_sqp_s",
    "time_sqp_setup_s",
    "time_sqp_phase1_s",
    "time_sqp_phase2_s",
    "time_sqp_model_s",
    "time_sqp_clarabel_s",
    "time_total_s",
    "cpu",
];

/// Where and from what a set of runs was made.
#[derive(Clone, Debug, PartialEq)]
pub struct Provenance {
    pub commit: String,
    pub cpu: String,
    pub cores: usize,
}

impl Provenance {
    /// This machine and checkout (`unknown` where it cannot be read).
    pub fn here() -> Provenance {
        let commit = std::process::Command::new("git")
            .args(["rev-parse", "--short=12", "HEAD"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .unwrap_or_else(|| "unknown".into());
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Provenance { commit, cpu, cores }
    }
}

/// The settings a run used, for its row.
#[derive(Clone, Debug, PartialEq)]
pub struct RowSettings {
    pub swarm_size: usize,
    pub pso_iterations: usize,
    pub points: usize,
    /// `flat` or `graded` (`pso.constraint_handling`).
    pub constraint_handling: String,
    pub phase1_tf1: Phase1Tf1,
    /// Everything else the rows depend on but the seed, as a fingerprint;
    /// empty when not recorded.
    pub settings_id: String,
}

impl RowSettings {
    /// Whether rows made with `self` and with `other` may stand in one
    /// study: the same named settings and, where both recorded one, the
    /// same fingerprint.
    pub fn agrees(&self, other: &RowSettings) -> bool {
        let ids = self.settings_id.is_empty()
            || other.settings_id.is_empty()
            || self.settings_id == other.settings_id;
        let named = |s: &RowSettings| RowSettings {
            settings_id: String::new(),
            ..s.clone()
        };
        ids && named(self) == named(other)
    }
}

impl std::fmt::Display for RowSettings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "swarm_size {}, pso_iterations {}, points {}, constraint_handling {}, phase1_tf1 {}, \
             settings_id {}",
            self.swarm_size,
            self.pso_iterations,
            self.points,
            self.constraint_handling,
            self.phase1_tf1.name(),
            if self.settings_id.is_empty() {
                "unrecorded"
            } else {
                &self.settings_id
            }
        )
    }
}

fn worst(r: &RunRecord, f: Family) -> Option<f64> {
    let v = &r.outcome.violations;
    v.applied(f).then(|| v.worst(f))
}

/// The refinements of a run, by phase.
struct Refinements<'a> {
    phase1: Option<&'a crate::harness::Refinement>,
    phase2: Option<&'a crate::harness::Refinement>,
}

impl<'a> Refinements<'a> {
    fn of(r: &'a RunRecord) -> Self {
        let of = |label: &str| {
            r.phases
                .iter()
                .find(|p| p.label == label)
                .and_then(|p| p.refinement.as_ref())
        };
        Refinements {
            phase1: of("1").or(r.phase1_refinement.as_ref()),
            phase2: of("2").or(of("whole")),
        }
    }

    fn sum(&self, part: impl Fn(&sqp::Timing) -> f64) -> f64 {
        [self.phase1, self.phase2]
            .iter()
            .flatten()
            .map(|f| part(&f.timing))
            .sum()
    }
}

fn joined(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join(" ")
}

/// The numbers of a space-separated column (`replan_times_s`, …).
pub fn numbers(field: Option<&str>) -> Vec<f64> {
    field
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|v| v.parse().ok())
        .collect()
}

fn terminal(s: &crate::model::State<f64>) -> String {
    let p = s.position;
    format!(
        "{:.6} {:.6} {:.6} {:.9} {:.9} {:.6}",
        p[0], p[1], p[2], s.theta, s.phi, s.speed
    )
}

/// The worst between-samples value of `family`, where it applied.
fn between(r: &RunRecord, family: Family) -> Option<f64> {
    let b = &r.outcome.between_samples;
    b.applied(family).then(|| b.worst(family))
}

impl RunRow {
    /// The between-samples worst values of Eqs. 9, 11, 12, 13, in order.
    pub fn between_samples(&self) -> [Option<f64>; 4] {
        [
            self.between_submerged,
            self.between_debris,
            self.between_seabed,
            self.between_separation,
        ]
    }

    /// The row of a finished run.
    pub fn from_record(r: &RunRecord, settings: &RowSettings, provenance: &Provenance) -> RunRow {
        let o = &r.outcome;
        let sqp_time: f64 = r
            .phases
            .iter()
            .filter_map(|p| p.refinement.as_ref())
            .map(|f| f.wall_time_s)
            .sum::<f64>()
            + r.phase1_refinement.as_ref().map_or(0.0, |f| f.wall_time_s);
        let sqp_setup: f64 = r
            .phases
            .iter()
            .filter_map(|p| p.refinement.as_ref())
            .map(|f| f.setup_time_s)
            .sum();
        let last_status = r
            .phases
            .iter()
            .rev()
            .find_map(|p| p.refinement.as_ref().map(|f| f.status.to_string()))
            .unwrap_or_else(|| nlp::Status::MaxIterations.to_string());
        let claimed_feasible = r.phases.iter().all(|p| match &p.refinement {
            Some(f) => f.max_violation <= 1e-6,
            None => p.claimed_violation <= 0.0,
        }) && o.strike_time.is_some();
        let phase_time = |label: &str| {
            r.phases
                .iter()
                .find(|p| p.label == label)
                .map(|p| p.wall_time_s)
        };
        let families: [Option<f64>; FAMILY_COUNT] = Family::ALL.map(|f| worst(r, f));
        let refinements = Refinements::of(r);
        RunRow {
            scenario: r.scenario.clone(),
            method: r.method,
            solver: r.solver,
            seed: r.seed,
            status: "ok".into(),
            solver_status: last_status,
            claimed_feasible,
            feasible: o.feasible,
            hit: o.hit,
            tf1: o.tf1,
            tf1_refined: r.phase1_refinement.as_ref().map(|f| f.objective),
            strike_time: o.strike_time,
            j2: o.j2,
            j2_planned: o.j2_planned,
            gap: r.gap(),
            max_violation: o.violations.max_violation(),
            control_uaav: families[0],
            control_auv: families[1],
            speed_uaav: families[2],
            surface_speed: families[3],
            contact: families[4],
            submerged: families[5],
            speed_auv: families[6],
            debris: families[7],
            seabed: families[8],
            separation: families[9],
            strike_angle: families[10],
            uaav_terminal: o.terminal.as_ref().map(|t| terminal(&t.0)),
            auv_terminal: o.terminal.as_ref().map(|t| terminal(&t.1)),
            time_phase1_s: phase_time("1"),
            time_phase2_s: phase_time("2").or(phase_time("whole")),
            time_pso_s: r.wall_time_s() - sqp_time
                + r.phase1_refinement.as_ref().map_or(0.0, |f| f.wall_time_s),
            time_sqp_s: sqp_time,
            time_sqp_setup_s: sqp_setup,
            sqp_iterations_phase1: refinements.phase1.map(|f| f.iterations),
            sqp_iterations_phase2: refinements.phase2.map(|f| f.iterations),
            time_sqp_phase1_s: refinements.phase1.map(|f| f.wall_time_s),
            time_sqp_phase2_s: refinements.phase2.map(|f| f.wall_time_s),
            time_sqp_model_s: refinements.sum(|t| t.model_s),
            time_sqp_clarabel_s: refinements.sum(|t| t.subproblem_setup_s + t.subproblem_solve_s),
            time_total_s: r.wall_time_s()
                + r.phase1_refinement.as_ref().map_or(0.0, |f| f.wall_time_s),
            evaluations: r.evaluations(),
            iterations: r
                .phases
                .iter()
                .map(|p| {
                    p.refinement
                        .as_ref()
                        .map_or(p.iterations, |f| p.iterations + f.iterations)
                })
                .sum(),
            swarm_size: settings.swarm_size,
            pso_iterations: settings.pso_iterations,
            points: settings.points,
            constraint_handling: settings.constraint_handling.clone(),
            phase1_tf1: settings.phase1_tf1,
            settings_id: settings.settings_id.clone(),
            replans: r.closed_loop.as_ref().map(|l| l.replans().len()),
            replans_kept: r
                .closed_loop
                .as_ref()
                .map(|l| l.replans().iter().filter(|p| !p.accepted).count()),
            replan_times_s: r
                .closed_loop
                .as_ref()
                .map(|l| joined(l.replans().iter().map(|p| format!("{:.6}", p.solve_time_s)))),
            replan_iterations: r
                .closed_loop
                .as_ref()
                .map(|l| joined(l.replans().iter().map(|p| p.iterations.to_string()))),
            prediction_error_first_m: r
                .closed_loop
                .as_ref()
                .and_then(|l| l.replans.first())
                .map(|p| p.prediction_error_m),
            prediction_error_last_m: r
                .closed_loop
                .as_ref()
                .and_then(|l| l.replans.last())
                .map(|p| p.prediction_error_m),
            between_submerged: between(r, Family::Submerged),
            between_debris: between(r, Family::Debris),
            between_seabed: between(r, Family::Seabed),
            between_separation: between(r, Family::Separation),
            commit: provenance.commit.clone(),
            cpu: provenance.cpu.clone(),
            cores: provenance.cores,
        }
    }

    /// The row of a run that errored or panicked.
    pub fn failed(
        key: (&str, Method, Solver, u64),
        reason: &str,
        settings: &RowSettings,
        provenance: &Provenance,
    ) -> RunRow {
        RunRow {
            scenario: key.0.into(),
            method: key.1,
            solver: key.2,
            seed: key.3,
            status: format!("failed: {}", reason.replace(['\n', '\r'], " ")),
            solver_status: "failed".into(),
            claimed_feasible: false,
            feasible: false,
            hit: false,
            tf1: None,
            tf1_refined: None,
            strike_time: None,
            j2: None,
            j2_planned: None,
            gap: None,
            max_violation: f64::INFINITY,
            control_uaav: None,
            control_auv: None,
            speed_uaav: None,
            surface_speed: None,
            contact: None,
            submerged: None,
            speed_auv: None,
            debris: None,
            seabed: None,
            separation: None,
            strike_angle: None,
            uaav_terminal: None,
            auv_terminal: None,
            time_phase1_s: None,
            time_phase2_s: None,
            time_pso_s: 0.0,
            time_sqp_s: 0.0,
            time_sqp_setup_s: 0.0,
            sqp_iterations_phase1: None,
            sqp_iterations_phase2: None,
            time_sqp_phase1_s: None,
            time_sqp_phase2_s: None,
            time_sqp_model_s: 0.0,
            time_sqp_clarabel_s: 0.0,
            time_total_s: 0.0,
            evaluations: 0,
            iterations: 0,
            swarm_size: settings.swarm_size,
            pso_iterations: settings.pso_iterations,
            points: settings.points,
            constraint_handling: settings.constraint_handling.clone(),
            phase1_tf1: settings.phase1_tf1,
            settings_id: settings.settings_id.clone(),
            replans: None,
            replans_kept: None,
            replan_times_s: None,
            replan_iterations: None,
            prediction_error_first_m: None,
            prediction_error_last_m: None,
            between_submerged: None,
            between_debris: None,
            between_seabed: None,
            between_separation: None,
            commit: provenance.commit.clone(),
            cpu: provenance.cpu.clone(),
            cores: provenance.cores,
        }
    }

    /// The worst value of `family` (`None` where it never applied).
    pub fn family(&self, family: Family) -> Option<f64> {
        [
            self.control_uaav,
            self.control_auv,
            self.speed_uaav,
            self.surface_speed,
            self.contact,
            self.submerged,
            self.speed_auv,
            self.debris,
            self.seabed,
            self.separation,
            self.strike_angle,
        ][family.index()]
    }

    /// The settings the row records it was made with.
    pub fn settings(&self) -> RowSettings {
        RowSettings {
            swarm_size: self.swarm_size,
            pso_iterations: self.pso_iterations,
            points: self.points,
            constraint_handling: self.constraint_handling.clone(),
            phase1_tf1: self.phase1_tf1,
            settings_id: self.settings_id.clone(),
        }
    }

    /// The order rows are written in: scenario, method, seed, solver.
    pub fn sort_key(&self) -> (String, Method, u64, Solver) {
        (self.scenario.clone(), self.method, self.seed, self.solver)
    }
}

/// Rows as CSV text (header first).
pub fn to_csv(rows: &[RunRow]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// Reads rows written by [`to_csv`]; the error names the file and the line.
pub fn read_csv(path: &Path) -> Result<Vec<RunRow>, RunsError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| RunsError::new(path, &e))?;
    reader
        .deserialize()
        .map(|row| row.map_err(|e| RunsError::new(path, &e)))
        .collect()
}

/// A runs file that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {reason}")]
pub struct RunsError {
    pub file: std::path::PathBuf,
    pub reason: String,
}

impl RunsError {
    fn new(path: &Path, e: &csv::Error) -> RunsError {
        RunsError {
            file: path.to_path_buf(),
            reason: e.to_string(),
        }
    }
}
