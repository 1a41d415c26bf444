//! `reports/summary.md`: one run per scenario and method, read at a glance.

use super::paper::{paper_figure, INDEPENDENT_STATIC};
use super::{fmt_opt, fmt_violation};
use crate::harness::RunRecord;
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
    feasibility_table(&mut md, records);
    prediction_section(&mut md, records);
    let _ = writeln!(md, "\nFor comparison, {INDEPENDENT_STATIC}.");
    md
}

fn results_table(md: &mut String, records: &[RunRecord]) {
    let _ = writeln!(md, "## Results\n");
    let _ = writeln!(
        md,
        "| scenario | method | solver | handling | seed | feasible | hit | tf1 (s) | J2 (m) | gap (m) | \
         phase times (s) | evaluations | paper |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in records {
        let o = &r.outcome;
        let times: Vec<String> = r
            .phases
            .iter()
            .map(|p| format!("{}: {:.2}", p.label, p.wall_time_s))
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.scenario,
            r.method.name(),
            r.solver,
            r.constraint_handling,
            r.seed,
            yes_no(o.feasible),
            yes_no(o.hit),
            fmt_opt(o.tf1, 3),
            fmt_opt(o.j2, 4),
            fmt_opt(r.gap(), 4),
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
        let _ = write!(header, " {} {} |", r.scenario, r.method.name());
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
    let _ = writeln!(md, "| scenario | method | predicted strike point (m) | true strike point (m) | prediction error (m) | J2 planned (m) | J2 true (m) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for r in rows {
        let (p, t) = (
            r.outcome.target_planned.unwrap_or_default(),
            r.outcome.target_true.unwrap_or_default(),
        );
        let err = ((p[0] - t[0]).powi(2) + (p[1] - t[1]).powi(2) + (p[2] - t[2]).powi(2)).sqrt();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3} | {} | {} |",
            r.scenario,
            r.method.name(),
            point(p),
            point(t),
            err,
            fmt_opt(r.outcome.j2_planned, 4),
            fmt_opt(r.outcome.j2, 4)
        );
    }
}

fn point(p: [f64; 3]) -> String {
    format!("({:.2}, {:.2}, {:.2})", p[0], p[1], p[2])
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}
