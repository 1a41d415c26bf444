//! The CI gate on the optimality gap (issue: criterion never fails a run,
//! so the gate is a command). Thresholds live in a committed file; the
//! gate runs a small fixed set of seeds and fails when, for the two-phase
//! method, any `pso+sqp` result is infeasible, or further than
//! `pso_sqp_median_gap_m` from the bound it planned for (the true target
//! when the motion is known, where it must also hit; the filter's
//! prediction otherwise), or a solver's median (planned) gap exceeds its
//! threshold.

use crate::harness::{Method, Solver};
use crate::report::runs_csv::RunRow;
use crate::report::stats::quantile;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The committed gate file (`gate.toml`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateConfig {
    /// Scenario files and the seeds the gate runs on each.
    pub runs: Vec<GateRuns>,
    /// Largest allowed gap of every refined two-phase strike, and so of
    /// their median (m), against the target the planner aimed at.
    pub pso_sqp_median_gap_m: f64,
    /// Largest allowed median gap of the PSO's two-phase strikes (m).
    pub pso_median_gap_m: f64,
}

/// One scenario of the gate with its seeds.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateRuns {
    pub scenario: PathBuf,
    pub seeds: Vec<u64>,
}

impl GateConfig {
    /// Reads a gate file; errors name the file and the field.
    pub fn load(path: &Path) -> Result<GateConfig, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read the file: {e}", path.display()))?;
        let de =
            toml::Deserializer::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let cfg: GateConfig = serde_path_to_error::deserialize(de)
            .map_err(|e| format!("{}: field `{}`: {}", path.display(), e.path(), e.inner()))?;
        for (name, v) in [
            ("pso_sqp_median_gap_m", cfg.pso_sqp_median_gap_m),
            ("pso_median_gap_m", cfg.pso_median_gap_m),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(format!(
                    "{}: field `{name}`: must be a non-negative number, got {v}",
                    path.display()
                ));
            }
        }
        if cfg.runs.is_empty() || cfg.runs.iter().any(|r| r.seeds.is_empty()) {
            return Err(format!(
                "{}: field `runs`: needs at least one scenario, each with seeds",
                path.display()
            ));
        }
        Ok(cfg)
    }
}

/// The gate's verdict with the figures it measured.
#[derive(Clone, Debug, PartialEq)]
pub struct GateVerdict {
    pub passed: bool,
    /// One line per check: measured against threshold.
    pub lines: Vec<String>,
}

/// Checks the two-phase rows of `rows` against `cfg`.
/// The gap against the target the planner aimed at (m): the true gap when
/// the motion is known, the gap to the filter's prediction otherwise
/// (SPEC §7: the planner sees only the prediction).
fn planned_gap(r: &RunRow) -> Option<f64> {
    let bound = r.j2? - r.gap?;
    Some(r.j2_planned? - bound)
}

/// A refined run succeeds when it is feasible and within `tolerance` of the
/// bound it planned for, and hits when the motion is known.
fn refined_success(r: &RunRow, tolerance: f64) -> bool {
    let known = r
        .j2_planned
        .zip(r.j2)
        .is_some_and(|(p, t)| (p - t).abs() <= 1e-9);
    r.feasible && planned_gap(r).is_some_and(|g| g <= tolerance) && (r.hit || !known)
}

pub fn judge(rows: &[RunRow], cfg: &GateConfig) -> GateVerdict {
    let two = |solver: Solver| -> Vec<&RunRow> {
        rows.iter()
            .filter(|r| r.method == Method::TwoPhase && r.solver == solver)
            .collect()
    };
    let mut lines = Vec::new();
    let mut passed = true;
    let refined = two(Solver::PsoSqp);
    let bad: Vec<String> = refined
        .iter()
        .filter(|r| !refined_success(r, cfg.pso_sqp_median_gap_m))
        .map(|r| {
            format!(
                "{} seed {} ({})",
                r.scenario,
                r.seed,
                if r.feasible {
                    "off the bound"
                } else {
                    "infeasible"
                }
            )
        })
        .collect();
    passed &= !refined.is_empty() && bad.is_empty();
    lines.push(format!(
        "pso+sqp two-phase: {} of {} runs feasible and within {:.1e} m of the bound they planned for{}",
        refined.len() - bad.len(),
        refined.len(),
        cfg.pso_sqp_median_gap_m,
        if bad.is_empty() {
            String::new()
        } else {
            format!("; failing: {}", bad.join(", "))
        }
    ));
    for (solver, threshold) in [
        (Solver::PsoSqp, cfg.pso_sqp_median_gap_m),
        (Solver::Pso, cfg.pso_median_gap_m),
    ] {
        let group = two(solver);
        let mut gaps: Vec<f64> = group
            .iter()
            .map(|r| {
                if r.feasible {
                    planned_gap(r).unwrap_or(f64::INFINITY)
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        gaps.sort_by(f64::total_cmp);
        let median = quantile(&gaps, 0.5).unwrap_or(f64::INFINITY);
        let ok = median <= threshold;
        passed &= ok;
        lines.push(format!(
            "{solver} two-phase median gap: {median:.6e} m against threshold {threshold:.6e} m: {}",
            if ok { "pass" } else { "FAIL" }
        ));
    }
    GateVerdict { passed, lines }
}
