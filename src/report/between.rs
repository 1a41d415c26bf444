//! `reports/README.md`'s "Between sampling moments" section (issue 11):
//! the refined plans' worst values of Eqs. 9, 11, 12, 13 on the
//! between-samples sub-grid, without and with `sqp.subgrid_safety`, on
//! the same seeds.

use super::readme::ReadmeInputs;
use super::runs_csv::RunRow;
use super::stats::quantile;
use crate::harness::{Method, Solver};
use std::fmt::Write;

/// Writes the section when the rows hold `pso+sqp-subgrid` runs.
pub(super) fn readme_section(md: &mut String, rows: &[RunRow], inputs: &ReadmeInputs) {
    let two_phase = |solver: Solver| {
        rows.iter()
            .filter(move |r| r.method == Method::TwoPhase && r.solver == solver && r.status == "ok")
    };
    let safe: Vec<&RunRow> = two_phase(Solver::PsoSqpSubgrid).collect();
    if safe.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Between sampling moments\n");
    let _ = writeln!(
        md,
        "Two-phase refined plans on the between-samples sub-grid (SPEC §3, `report.subgrid_steps` \
         RK4 sub-steps per interval): `pso+sqp` enforces Eqs. 9, 11, 12, 13 at the sampling \
         moments only, `pso+sqp-subgrid` (`sqp.subgrid_safety`) at the sub-grid's inner moments \
         too; both on the same seeds. Worst value over the runs (m, positive = inside the \
         constraint) and the phase-2 refinement's median wall time.\n"
    );
    let _ = writeln!(
        md,
        "| scenario | solver | runs | at bound | runs dipping between samples | Eq. 9 | Eq. 11 | \
         Eq. 12 | Eq. 13 | phase 2 refinement (median) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    let mut scenarios: Vec<&str> = safe.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.sort_unstable();
    scenarios.dedup();
    for scenario in scenarios {
        let seeds: Vec<u64> = safe
            .iter()
            .filter(|r| r.scenario == scenario)
            .map(|r| r.seed)
            .collect();
        for solver in [Solver::PsoSqp, Solver::PsoSqpSubgrid] {
            let group: Vec<&RunRow> = two_phase(solver)
                .filter(|r| r.scenario == scenario && seeds.contains(&r.seed))
                .collect();
            row(md, scenario, solver, &group, inputs);
        }
    }
}

fn row(md: &mut String, scenario: &str, solver: Solver, group: &[&RunRow], inputs: &ReadmeInputs) {
    let at_bound = group
        .iter()
        .filter(|r| r.feasible && r.gap.is_some_and(|g| g <= 1e-3))
        .count();
    let dipping = group
        .iter()
        .filter(|r| r.between_samples().iter().flatten().any(|&w| w > 0.0))
        .count();
    let worst: Vec<String> = (0..4)
        .map(|f| {
            group
                .iter()
                .filter_map(|r| r.between_samples()[f])
                .reduce(f64::max)
                .map_or("—".into(), |w| format!("{:.3}", w.max(0.0)))
        })
        .collect();
    let mut times: Vec<f64> = group.iter().filter_map(|r| r.time_sqp_phase2_s).collect();
    times.sort_by(f64::total_cmp);
    let time = match quantile(&times, 0.5) {
        Some(_) if inputs.mask_timings => "—".to_string(),
        Some(t) => format!("{:.0} ms", 1e3 * t),
        None => "—".to_string(),
    };
    let _ = writeln!(
        md,
        "| {scenario} | {solver} | {} | {at_bound} | {dipping} | {} | {time} |",
        group.len(),
        worst.join(" | ")
    );
}
