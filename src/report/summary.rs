//! `reports/summary.md`: one run per scenario and method, read at a glance.

use super::paper::{paper_figure, INDEPENDENT_STATIC};
use super::{fmt_opt, fmt_violation};
use crate::harness::{Method, Refinement, RunRecord};
use crate::model::constraints::wrap_angle;
use crate::model::real::{norm3, sub3};
use crate::model::Family;
use std::fmt::Write;

/// The summary of `records` (one per scenario and method) as Markdown.
pub fn summary_markdown(records: &[RunRecord], command: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Summary\n");
    let _ = writeln!(
        md,
        "Written by `{command}`. J2 is the larger of the two vehicles' distances to the \
         true target centre at the strike (Eq. 16); the gap is J2 minus the triangle bound \
         d_safe / 2 (SPEC §4), shown for feasible results only. Every figure comes from \
         re-simulating the best decision vector. Timings are wall-clock and vary run to run.\n"
    );
    results_table(&mut md, records);
    verdict_section(&mut md, records);
    refinement_section(&mut md, records);
    feasibility_table(&mut md, records);
    between_section(&mut md, records);
    terminal_section(&mut md, records);
    census_section(&mut md, records);
    prediction_section(&mut md, records);
    super::closed_loop::summary_section(&mut md, records);
    let _ = writeln!(md, "\nFor comparison, {INDEPENDENT_STATIC}.");
    md
}

fn results_table(md: &mut String, records: &[RunRecord]) {
    let _ = writeln!(md, "## Results\n");
    let _ = writeln!(
        md,
        "| scenario | method | solver | handling | seed | feasible | hit | tf1 (s) | tf (s) | J2 (m) | gap (m) | \
         wall time (s) | phase times (s) | evaluations | paper |"
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in records {
        let o = &r.outcome;
        let times: Vec<String> = r
            .phases
            .iter()
            .map(|p| format!("{}: {:.2}", p.label, p.wall_time_s))
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {} | {} | {} |",
            r.scenario,
            r.method.name(),
            r.solver,
            r.constraint_handling,
            r.seed,
            yes_no(o.feasible),
            yes_no(o.hit),
            fmt_opt(o.tf1, 3),
            fmt_opt(o.strike_time, 3),
            fmt_opt(o.j2, 4),
            fmt_opt(r.gap(), 4),
            r.wall_time_s(),
            times.join(", "),
            r.evaluations(),
            paper_figure(&r.scenario, r.method),
        );
    }
    for r in records.iter().filter(|r| r.outcome.note.is_some()) {
        let _ = writeln!(
            md,
            "\n- {} / {}: {}.",
            r.scenario,
            r.method.name(),
            r.outcome.note.as_deref().unwrap_or("")
        );
    }
}

fn feasibility_table(md: &mut String, records: &[RunRecord]) {
    let _ = writeln!(md, "\n## Feasibility per constraint family\n");
    let _ = writeln!(
        md,
        "Worst signed violation over the mission (≤ 0 is satisfied; `n/a` where the family \
         never applied, e.g. phase 2 of a mission whose phase 1 failed).\n"
    );
    let mut header = "| family | equation | unit |".to_string();
    let mut rule = "|---|---|---|".to_string();
    for r in records {
        let _ = write!(header, " {} |", run_label(r));
        rule.push_str("---|");
    }
    let _ = writeln!(md, "{header}\n{rule}");
    for f in Family::ALL {
        let mut line = format!("| {} | {} | {} |", f.name(), f.equation(), f.unit());
        for r in records {
            let _ = write!(line, " {} |", fmt_violation(&r.outcome.violations, f));
        }
        let _ = writeln!(md, "{line}");
    }
}

fn prediction_section(md: &mut String, records: &[RunRecord]) {
    let rows: Vec<&RunRecord> = records
        .iter()
        .filter(|r| {
            r.outcome.target_planned.is_some() && r.outcome.target_planned != r.outcome.target_true
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Target prediction\n");
    let _ = writeln!(
        md,
        "Where the planner only estimates the target (Kalman filter), the strike is planned \
         against the predicted centre and scored against the true one.\n"
    );
    let _ = writeln!(md, "| run | predicted strike point (m) | true strike point (m) | prediction error (m) | J2 planned (m) | J2 true (m) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for r in rows {
        let (p, t) = (
            r.outcome.target_planned.unwrap_or_default(),
            r.outcome.target_true.unwrap_or_default(),
        );
        let err = ((p[0] - t[0]).powi(2) + (p[1] - t[1]).powi(2) + (p[2] - t[2]).powi(2)).sqrt();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3} | {} | {} |",
            run_label(r),
            point(p),
            point(t),
            err,
            fmt_opt(r.outcome.j2_planned, 4),
            fmt_opt(r.outcome.j2, 4)
        );
    }
}

/// Whether the two-phase method beats the whole method, scenario by
/// scenario, from the records of this run.
fn verdict_section(md: &mut String, records: &[RunRecord]) {
    let pairs: Vec<(&RunRecord, &RunRecord)> = records
        .iter()
        .filter(|r| r.method == Method::TwoPhase)
        .filter_map(|two| {
            let whole = records.iter().find(|w| {
                w.method == Method::Whole && w.scenario == two.scenario && w.solver == two.solver
            })?;
            Some((two, whole))
        })
        .collect();
    if pairs.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Two-phase against whole\n");
    let _ = writeln!(
        md,
        "The paper's claim: the two-phase method succeeds where the whole method fails. \
         Ranked by hit, then feasibility, then J2 (each method had the budget shown above).\n"
    );
    for (two, whole) in pairs {
        let verdict = match rank(two).partial_cmp(&rank(whole)) {
            Some(std::cmp::Ordering::Less) => "two-phase is better",
            Some(std::cmp::Ordering::Greater) => "whole is better (disagrees with the paper)",
            _ => "tie",
        };
        let _ = writeln!(
            md,
            "- {} ({}): {verdict} — two-phase {}, whole {}.",
            two.scenario,
            two.solver,
            describe(two),
            describe(whole)
        );
    }
}

/// Smaller is better: (missed, infeasible, J2).
fn rank(r: &RunRecord) -> (bool, bool, f64) {
    (
        !r.outcome.hit,
        !r.outcome.feasible,
        r.outcome.j2.unwrap_or(f64::INFINITY),
    )
}

fn describe(r: &RunRecord) -> String {
    let o = &r.outcome;
    let state = match (o.hit, o.feasible) {
        (true, _) => "hit",
        (false, true) => "feasible miss",
        (false, false) => "infeasible",
    };
    format!("{state}, J2 = {} m", fmt_opt(o.j2, 4))
}

/// What the SQP refinement did to each phase of the `pso+sqp` runs.
fn refinement_section(md: &mut String, records: &[RunRecord]) {
    let rows: Vec<(&RunRecord, String, f64, &Refinement)> = records
        .iter()
        .flat_map(|r| {
            let side = r
                .phase1_refinement
                .iter()
                .map(move |f| (r, "1 (beside)".to_string(), 0.0, f));
            let chained = r.phases.iter().filter_map(move |p| {
                let f = p.refinement.as_ref()?;
                Some((r, p.label.to_string(), p.wall_time_s - f.wall_time_s, f))
            });
            side.chain(chained)
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## SQP refinement\n");
    let _ = writeln!(
        md,
        "Each refined phase starts from the PSO's best point of that phase (phase 1: the PSO's \
         integer tf1 as a continuous free final time). Objective: tf1 (s) for phase 1, J2 against \
         the planned target (m) otherwise. Violation: the largest constraint row the subproblems \
         see. The solver never returns a point worse or less feasible than its start. \
         `1 (beside)`: phase 1 refined to a continuous tf1 and reported beside a mission that keeps \
         the PSO's phase 1 (`sqp.chain_phase1 = false`).\n"
    );
    let _ = writeln!(
        md,
        "| scenario | method | phase | PSO objective | refined objective | PSO violation | refined violation | \
         status | iterations | PSO time (s) | SQP time (s) | linearisation (s) | Clarabel (s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (r, label, pso_time, f) in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.6} | {:.6} | {:.2e} | {:.2e} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r.scenario,
            r.method.name(),
            label,
            f.start_objective,
            f.objective,
            f.start_max_violation,
            f.max_violation,
            f.status,
            f.iterations,
            pso_time,
            f.wall_time_s,
            f.timing.model_s,
            f.timing.subproblem_setup_s + f.timing.subproblem_solve_s
        );
    }
}

/// SPEC §3: Eqs. 9, 11, 12, 13 between sampling moments, as information.
fn between_section(md: &mut String, records: &[RunRecord]) {
    let _ = writeln!(md, "\n## Between sampling moments\n");
    let _ = writeln!(
        md,
        "Eqs. 9, 11, 12 and 13 are required at sampling moments (as in the paper); this is the \
         worst value on a finer sub-grid of the same trajectory (RK4 with the same held controls, \
         `report.subgrid_steps` sub-steps per interval). Information beside the verdict, not part of it.\n"
    );
    let _ = writeln!(
        md,
        "| run | submerged (m) | debris (m) | seabed (m) | separation (m) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|");
    for r in records {
        let b = &r.outcome.between_samples;
        let cells: Vec<String> = [
            Family::Submerged,
            Family::Debris,
            Family::Seabed,
            Family::Separation,
        ]
        .iter()
        .map(|&f| fmt_violation(b, f))
        .collect();
        let _ = writeln!(md, "| {} | {} |", run_label(r), cells.join(" | "));
    }
}

/// The paper's Tables 2–3: both vehicles at the strike.
fn terminal_section(md: &mut String, records: &[RunRecord]) {
    let _ = writeln!(md, "\n## Terminal states\n");
    let _ = writeln!(
        md,
        "Both vehicles at the strike (the paper's Tables 2-3); range is the distance to the true \
         target centre, Δθ and Δφ the wrapped differences of Eq. 14.\n"
    );
    let _ = writeln!(
        md,
        "| run | vehicle | x (m) | y (m) | z (m) | θ (deg) | φ (deg) | V (m/s) | range (m) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    let mut differences = Vec::new();
    for r in records {
        let (Some((u, a)), Some(t)) = (r.outcome.terminal, r.outcome.target_true) else {
            let _ = writeln!(md, "| {} | — | no strike |  |  |  |  |  |  |", run_label(r));
            continue;
        };
        for (name, s) in [("UAAV", &u), ("AUV", &a)] {
            let range = norm3(sub3(s.position, t));
            let _ = writeln!(
                md,
                "| {} | {name} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} |",
                run_label(r),
                s.position[0],
                s.position[1],
                s.position[2],
                s.theta.to_degrees(),
                s.phi.to_degrees(),
                s.speed,
                range
            );
        }
        let d_theta = wrap_angle(u.theta - a.theta).to_degrees();
        let d_phi = wrap_angle(u.phi - a.phi).to_degrees();
        differences.push(format!(
            "{}: Δθ = {d_theta:.2}°, Δφ = {d_phi:.2}°",
            run_label(r)
        ));
    }
    for d in differences {
        let _ = writeln!(md, "\n- {d}");
    }
}

/// The paper's Table 4: of the whole method's final swarm, how many
/// particles violate each family.
fn census_section(md: &mut String, records: &[RunRecord]) {
    let whole: Vec<&RunRecord> = records
        .iter()
        .filter(|r| r.method == Method::Whole && r.phases.iter().all(|p| p.refinement.is_none()))
        .collect();
    if whole.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Whole method: final swarm by constraint family\n");
    let _ = writeln!(
        md,
        "Particles of the final swarm violating each family (the paper's Table 4).\n"
    );
    let mut header = "| family | equation |".to_string();
    let mut rule = "|---|---|".to_string();
    for r in &whole {
        let _ = write!(header, " {} |", run_label(r));
        rule.push_str("---|");
    }
    let _ = writeln!(md, "{header}\n{rule}");
    for f in Family::ALL {
        let mut line = format!("| {} | {} |", f.name(), f.equation());
        for r in &whole {
            let _ = write!(line, " {} |", r.phases[0].final_swarm.violating(f));
        }
        let _ = writeln!(md, "{line}");
    }
    let mut line = "| feasible particles | |".to_string();
    for r in &whole {
        let c = &r.phases[0].final_swarm;
        let _ = write!(line, " {} of {} |", c.feasible, c.particles);
    }
    let _ = writeln!(md, "{line}");
}

fn point(p: [f64; 3]) -> String {
    format!("({:.2}, {:.2}, {:.2})", p[0], p[1], p[2])
}

/// "scenario / method / solver", the name of one run in secondary tables.
fn run_label(r: &RunRecord) -> String {
    format!("{} / {} / {}", r.scenario, r.method.name(), r.solver)
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}
