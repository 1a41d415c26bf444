//! The closed loop's reports (issue 13): per replanning moment of one run
//! (a Markdown table for `summary.md` and an SVG of prediction error and
//! planned J2 over mission time), and the closed loop beside the open loop
//! over many seeds for `reports/README.md`.

use super::runs_csv::{numbers, RunRow};
use super::stats::quantile;
use crate::harness::{Method, Replan, RunRecord, Solver};
use plotters::prelude::*;
use std::fmt::Write;

/// Per replanning moment of every closed-loop record: time, prediction
/// error of the strike point, planned J2, solve time, iterations, status.
pub fn summary_section(md: &mut String, records: &[RunRecord]) {
    for r in records {
        let Some(log) = &r.closed_loop else { continue };
        let _ = writeln!(
            md,
            "\n## Closed loop: {} · {} · seed {}\n",
            r.scenario, r.solver, r.seed
        );
        let _ = writeln!(
            md,
            "Replanned every {} s from the flown states against the filter's newest \
             prediction; the first row is the open-loop plan at tf1. Prediction error: \
             predicted against true target centre at the planned strike time. A kept replan \
             left the previous plan in force (the new one was infeasible or worse). \
             Realised J2 against the true target: {}.\n",
            log.period_s,
            super::fmt_opt(r.outcome.j2, 6)
        );
        let _ = writeln!(
            md,
            "| t (s) | prediction error (m) | planned J2 (m) | solve time (ms) | iterations | status | plan |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|");
        for (i, p) in log.replans.iter().enumerate() {
            let plan = match (i, p.accepted) {
                (0, _) => "open loop",
                (_, true) => "replaced",
                (_, false) => "kept",
            };
            let _ = writeln!(
                md,
                "| {:.3} | {:.3} | {:.6} | {:.1} | {} | {} | {plan} |",
                p.time_s,
                p.prediction_error_m,
                p.j2_planned_m,
                p.solve_time_s * 1e3,
                p.iterations,
                p.solver_status
            );
        }
    }
}

/// Prediction error of the strike point and planned J2 − bound over
/// mission time, one point per replanning moment (a kept replan hollow).
pub fn replans_svg(record: &RunRecord) -> Result<String, super::plots::PlotError> {
    let log = record.closed_loop.as_ref().map_or(&[][..], |l| &l.replans);
    let bound = record.lower_bound_m;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let title = format!(
            "Closed loop: {} · {} · seed {}",
            record.scenario, record.solver, record.seed
        );
        let body = root.titled(&title, ("sans-serif", 22))?;
        let (top, bottom) = body.split_vertically(330);
        series(&top, log, "prediction error of the strike point (m)", |p| {
            p.prediction_error_m
        })?;
        series(&bottom, log, "planned J2 − d_safe/2 (m)", |p| {
            p.j2_planned_m - bound
        })?;
        root.present()?;
    }
    Ok(svg)
}

fn series(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    log: &[Replan],
    y_label: &str,
    value: impl Fn(&Replan) -> f64,
) -> Result<(), super::plots::PlotError> {
    let points: Vec<(f64, f64, bool)> = log
        .iter()
        .map(|p| (p.time_s, value(p), p.accepted))
        .filter(|(t, v, _)| t.is_finite() && v.is_finite())
        .collect();
    let (t0, t1) = span(points.iter().map(|p| p.0));
    let (_, v1) = span(points.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(72)
        .build_cartesian_2d(t0..t1, 0.0..(v1 * 1.1).max(1e-6))?;
    chart
        .configure_mesh()
        .x_desc("mission time (s)")
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(232, 232, 232))
        .draw()?;
    let color = RGBColor(44, 160, 44);
    chart.draw_series(LineSeries::new(
        points.iter().map(|p| (p.0, p.1)),
        color.stroke_width(2),
    ))?;
    chart.draw_series(points.iter().map(|&(t, v, kept_out)| {
        Circle::new((t, v), 4, color.stroke_width(2).filled_if(kept_out))
    }))?;
    Ok(())
}

/// Filled for a replan that replaced the plan, hollow for a kept one.
trait FilledIf {
    fn filled_if(self, filled: bool) -> ShapeStyle;
}

impl FilledIf for ShapeStyle {
    fn filled_if(self, filled: bool) -> ShapeStyle {
        ShapeStyle { filled, ..self }
    }
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (0.0, 1.0)
    }
}

/// The closed loop beside the open loop it started from, per scenario
/// (issue 13): hit rate, planned and realised J2, and the replans' cost.
pub fn readme_section(md: &mut String, rows: &[RunRow], mask_timings: bool) {
    let closed: Vec<&RunRow> = rows
        .iter()
        .filter(|r| Solver::CLOSED_LOOP.contains(&r.solver))
        .collect();
    if closed.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Closed loop against open loop\n");
    let _ = writeln!(
        md,
        "Two-phase runs. The closed loop (`<solver>-closed-loop`) starts from the open-loop run \
         of the same seed, observes the target once per Δt during the mission and re-solves \
         phase 2 from the flown states every replanning period; the flown trajectory is scored \
         against the true target. Planned J2: against the planner's last prediction; realised: \
         against the truth (medians over feasible runs, m).\n"
    );
    let _ = writeln!(
        md,
        "| scenario | solver | runs | feasible | hits | hit rate | planned J2 | realised J2 | realised gap |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    let mut keys: Vec<(&str, Solver)> = closed
        .iter()
        .flat_map(|r| {
            [
                (r.scenario.as_str(), r.solver.open_loop()),
                (r.scenario.as_str(), r.solver),
            ]
        })
        .collect();
    keys.sort_by_key(|&(scenario, s)| (scenario, s.open_loop(), s != s.open_loop()));
    keys.dedup();
    for (scenario, solver) in &keys {
        let group: Vec<&RunRow> = rows
            .iter()
            .filter(|r| {
                r.method == Method::TwoPhase && r.scenario == *scenario && r.solver == *solver
            })
            .collect();
        if group.is_empty() {
            continue;
        }
        let median = |f: &dyn Fn(&RunRow) -> Option<f64>| {
            let mut v: Vec<f64> = group
                .iter()
                .filter(|r| r.feasible)
                .filter_map(|r| f(r))
                .collect();
            v.sort_by(f64::total_cmp);
            super::fmt_opt(quantile(&v, 0.5), 3)
        };
        let hits = group.iter().filter(|r| r.hit).count();
        let _ = writeln!(
            md,
            "| {scenario} | {solver} | {} | {} | {hits} | {:.0}% | {} | {} | {} |",
            group.len(),
            group.iter().filter(|r| r.feasible).count(),
            100.0 * hits as f64 / group.len() as f64,
            median(&|r| r.j2_planned),
            median(&|r| r.j2),
            median(&|r| r.gap),
        );
    }
    replan_cost(md, &closed, mask_timings);
}

/// Per closed-loop solver and scenario: replans, how many kept the old
/// plan, the replan time's median / p95 / max, iterations, and the
/// prediction error at tf1 and at the last replan.
fn replan_cost(md: &mut String, closed: &[&RunRow], mask_timings: bool) {
    let _ = writeln!(
        md,
        "\nReplan cost (every replan of every run pooled; wall time on the machine above) and \
         the prediction error of the strike point at tf1 and at the last replan (medians, m):\n"
    );
    let _ = writeln!(
        md,
        "| scenario | solver | replans | kept | time median (ms) | p95 (ms) | max (ms) | iterations median | error at tf1 | error at last replan |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    let mut keys: Vec<(&str, Solver)> = closed
        .iter()
        .map(|r| (r.scenario.as_str(), r.solver))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    for (scenario, solver) in keys {
        let group: Vec<&&RunRow> = closed
            .iter()
            .filter(|r| r.scenario == scenario && r.solver == solver)
            .collect();
        let sorted = |f: &dyn Fn(&RunRow) -> Vec<f64>| {
            let mut v: Vec<f64> = group.iter().flat_map(|r| f(r)).collect();
            v.sort_by(f64::total_cmp);
            v
        };
        let times = sorted(&|r| numbers(r.replan_times_s.as_deref()));
        let iterations = sorted(&|r| numbers(r.replan_iterations.as_deref()));
        let first = sorted(&|r| r.prediction_error_first_m.into_iter().collect());
        let last = sorted(&|r| r.prediction_error_last_m.into_iter().collect());
        let ms = |q: f64| match mask_timings {
            true => "—".to_string(),
            false => super::fmt_opt(quantile(&times, q).map(|t| t * 1e3), 1),
        };
        let _ = writeln!(
            md,
            "| {scenario} | {solver} | {} | {} | {} | {} | {} | {} | {} | {} |",
            times.len().max(iterations.len()),
            group.iter().filter_map(|r| r.replans_kept).sum::<usize>(),
            ms(0.5),
            ms(0.95),
            ms(1.0),
            super::fmt_opt(quantile(&iterations, 0.5), 0),
            super::fmt_opt(quantile(&first, 0.5), 2),
            super::fmt_opt(quantile(&last, 0.5), 2),
        );
    }
}
