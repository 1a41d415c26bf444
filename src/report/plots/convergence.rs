//! The convergence figure: the PSO's best per iteration and each SQP refinement's objective, violation and trust radius.

use super::*;

pub(super) fn phase_objective(label: &str) -> String {
    match label {
        "1" => "phase 1: tf1 (s)".to_string(),
        other => format!("{}: J2 (m)", phase_name(other)),
    }
}

pub(super) fn phase_name(label: &str) -> String {
    match label {
        "whole" => "whole mission".to_string(),
        n => format!("phase {n}"),
    }
}

/// The PSO's best fitness per iteration, one curve per phase.
pub(super) fn pso_panel(area: &Area<'_>, record: &RunRecord) -> Res {
    let series: Vec<(String, Vec<Pt>)> = record
        .phases
        .iter()
        .map(|p| {
            let pts = p
                .history
                .iter()
                .map(|h| (h.iteration as f64, h.best_fitness));
            (phase_objective(p.label), finite(pts))
        })
        .collect();
    let all = || series.iter().flat_map(|(_, p)| p.iter().copied());
    let x = span(all().map(|p| p.0), 0.0);
    let y = log_span(all().map(|p| p.1), VIOLATION_FLOOR);
    let cell = panel(area, "PSO: best fitness of the swarm per iteration")?;
    let axes = Axes::new("PSO iteration", "best fitness (log)");
    let mut chart = log_chart(&cell, x, y.clone(), &axes)?;
    let floored = |pts: &[Pt]| pts.iter().map(|&(x, v)| (x, v.max(y.start))).collect();
    for (i, (label, pts)) in series.iter().enumerate() {
        let style = PALETTE[i % 8].stroke_width(2);
        polylines(&mut chart, vec![floored(pts)], style, label)?;
    }
    let all: Vec<Pt> = floored(&all().collect::<Vec<_>>());
    legend(&mut chart, &all, series.len())
}

/// Every refinement of the run: (caption, refinement, objective unit).
pub(super) fn refinements(record: &RunRecord) -> Vec<(String, &Refinement, &'static str)> {
    let beside = record.phase1_refinement.iter().map(|r| {
        let caption = "SQP, phase 1 (refined tf1, beside the mission)".to_string();
        (caption, r, "tf1 (s)")
    });
    let phases = record.phases.iter().filter_map(|p| {
        let unit = if p.label == "1" { "tf1 (s)" } else { "J2 (m)" };
        let caption = format!("SQP, {}", phase_name(p.label));
        p.refinement.as_ref().map(|r| (caption, r, unit))
    });
    beside.chain(phases).collect()
}

/// `(iteration, value)` of a refinement, iteration 0 being its start.
pub(super) fn sqp_curve(
    start: f64,
    r: &Refinement,
    value: fn(&sqp::IterationRecord) -> f64,
) -> Vec<Pt> {
    let iterations = r
        .log
        .iter()
        .enumerate()
        .map(|(i, it)| ((i + 1) as f64, value(it)));
    finite(std::iter::once((0.0, start)).chain(iterations))
}

/// An SQP refinement's objective (left) and max violation (right, log).
pub(super) fn sqp_panel(area: &Area<'_>, caption: &str, r: &Refinement, unit: &str) -> Res {
    let (os, vs) = (PALETTE[0].stroke_width(2), PALETTE[2].stroke_width(2));
    let cell = panel(
        area,
        &format!("{caption}: objective green (left), max violation orange (right)"),
    )?;
    let obj = sqp_curve(r.start_objective, r, |it| it.objective);
    let viol = sqp_curve(r.start_max_violation, r, |it| it.max_violation);
    let viol: Vec<Pt> = viol
        .into_iter()
        .map(|(x, v)| (x, v.max(VIOLATION_FLOOR)))
        .collect();
    let x = 0.0..(r.log.len().max(1) as f64);
    let y = span(obj.iter().map(|p| p.1), 0.08);
    let v = log_span(viol.iter().map(|p| p.1), VIOLATION_FLOOR);
    let mut chart = builder(&cell)
        .right_y_label_area_size(Y_AREA)
        .build_cartesian_2d(x.clone(), y)?
        .set_secondary_coord(x, v.log_scale());
    chart
        .configure_mesh()
        .x_desc("SQP iteration (0 = PSO point)")
        .y_desc(format!("objective {unit}"))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style((FONT, LABEL_PX))
        .light_line_style(GRID_COLOR)
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc(format!("max violation (log, floor {VIOLATION_FLOOR:.0e})"))
        .label_style((FONT, LABEL_PX))
        .y_label_formatter(&log_tick)
        .draw()?;
    chart.draw_series([PathElement::new(obj, os)])?;
    chart.draw_secondary_series([PathElement::new(viol, vs)])?;
    Ok(())
}
