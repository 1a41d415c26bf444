//! The CI gate on the optimality gap (issue: criterion never fails a run,
//! so the gate is a command). Thresholds live in a committed file; the
//! gate runs a small fixed set of seeds and fails when, for the two-phase
//! method, any `pso+sqp` result is infeasible or misses, or a solver's
//! median gap exceeds its threshold.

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
    /// Largest allowed median gap of the refined two-phase strikes (m).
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
pub fn judge(rows: &[RunRow], cfg: &GateConfig) -> GateVerdict {
    let two = |solver: &str| -> Vec<&RunRow> {
        rows.iter()
            .filter(|r| r.method == "two-phase" && r.solver == solver)
            .collect()
    };
    let mut lines = Vec::new();
    let mut passed = true;
    let refined = two("pso+sqp");
    let bad: Vec<String> = refined
        .iter()
        .filter(|r| !(r.feasible && r.hit))
        .map(|r| {
            format!(
                "{} seed {} ({})",
                r.scenario,
                r.seed,
                if r.feasible { "miss" } else { "infeasible" }
            )
        })
        .collect();
    passed &= !refined.is_empty() && bad.is_empty();
    lines.push(format!(
        "pso+sqp two-phase: {} of {} runs feasible and hitting{}",
        refined.len() - bad.len(),
        refined.len(),
        if bad.is_empty() {
            String::new()
        } else {
            format!("; failing: {}", bad.join(", "))
        }
    ));
    for (solver, threshold) in [
        ("pso+sqp", cfg.pso_sqp_median_gap_m),
        ("pso", cfg.pso_median_gap_m),
    ] {
        let group = two(solver);
        let mut gaps: Vec<f64> = group
            .iter()
            .map(|r| {
                if r.feasible {
                    r.gap.unwrap_or(f64::INFINITY)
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
