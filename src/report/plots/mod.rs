//! SVG figures of one run and of a seed sweep, drawn with plotters' SVG
//! backend. Every function is a pure function of its data (the same input
//! gives byte-identical SVG) and needs no system fonts: the backend writes
//! `<text>` elements and plotters only estimates their size.
//!
//! Conventions: z is positive downward, so every z axis is drawn inverted
//! (down is down); angles in degrees, rates in rad/s, SI otherwise. The
//! UAAV is red (`#D62728`), the AUV blue (`#1F77B4`).

use crate::harness::{Refinement, RunRecord};
use crate::model::{Control, State};
use crate::scenario::Scenario;
use crate::transcription::Sample;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;

/// Drawing a figure failed.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// plotters reported an error (its message).
    #[error("plotting failed: {0}")]
    Drawing(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Drawing(e.to_string())
    }
}

type Res<T = ()> = Result<T, PlotError>;
type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;
type Chart<'a, 'b, Y> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y>>;
type Pt = (f64, f64);

/// Colour of the UAAV's series.
pub const UAAV_COLOR: RGBColor = RGBColor(214, 39, 40);
/// Colour of the AUV's series.
pub const AUV_COLOR: RGBColor = RGBColor(31, 119, 180);
const TARGET_COLOR: RGBColor = RGBColor(0, 0, 0);
const DEBRIS_COLOR: RGBColor = RGBColor(140, 86, 75);
const WATER_COLOR: RGBColor = RGBColor(23, 190, 207);
const BOUNDARY_COLOR: RGBColor = RGBColor(110, 110, 110);
const GRID_COLOR: RGBColor = RGBColor(232, 232, 232);
/// Series without a vehicle (phases, solvers), in order.
const PALETTE: [RGBColor; 8] = [
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

const FONT: &str = "sans-serif";
const TITLE_PX: u32 = 22;
const CAPTION_PX: u32 = 16;
const LABEL_PX: u32 = 13;
const MARGIN: u32 = 10;
const X_AREA: u32 = 42;
const Y_AREA: u32 = 72;

/// Floor of the log axes of the SQP violation.
pub const VIOLATION_FLOOR: f64 = 1e-12;
/// Floor of the log axis of the optimality gap (m).
pub const GAP_FLOOR_M: f64 = 1e-7;

mod convergence;
mod gap;
mod paths;
mod run_data;
mod states;
mod style;
#[cfg(test)]
mod tests;

use convergence::*;
use gap::*;
use paths::*;
use run_data::*;
use states::*;
use style::*;

/// Both vehicles' paths over all phases in the xOy and xOz planes (top
/// row: the whole mission; bottom row, to scale: around the target at the
/// strike and both vehicles' final positions, at least ±1.5 d_com), with
/// the target's true track and its position at the strike, the debris
/// spheres' cross-sections through their centres, the phase boundaries
/// and, in xOz, the water surface z = 0.
pub fn paths_svg(record: &RunRecord, scenario: &Scenario) -> Res<String> {
    let scene = Scene::new(record, scenario);
    render((1400, 1100), &run_title(record, "Paths"), |area| {
        let cells = area.split_evenly((2, 2));
        let half = 1.5 * scenario.strike.d_com_m;
        for (i, plane) in [Plane::Xy, Plane::Xz].into_iter().enumerate() {
            let px = plot_px(&cells[i])?;
            let (x, y) = scene.overview(plane);
            let win = match plane {
                Plane::Xy => equal_aspect(x, y, px),
                Plane::Xz => (x, y),
            };
            let caption = format!(
                "{} plane, whole mission{}",
                plane.name(),
                exaggeration(&win, px)
            );
            plane_panel(&cells[i], &scene, plane, &win, &caption, true)?;
            let zoom = scene.zoom(plane, half, px);
            let caption = format!("{} plane near the strike (to scale)", plane.name());
            plane_panel(&cells[i + 2], &scene, plane, &zoom, &caption, false)?;
        }
        Ok(())
    })
}

/// z, V, θ, φ and the controls q, r, a against mission time for both
/// vehicles, one small panel each, phase boundaries dashed.
pub fn states_svg(record: &RunRecord) -> Res<String> {
    render(
        (1400, 720),
        &run_title(record, "States and controls"),
        |area| {
            let cells = area.split_evenly((2, 4));
            let t = span(samples(record).map(|s| s.t), 0.0);
            for (cell, q) in cells.iter().zip(&QUANTITIES) {
                quantity_panel(cell, record, q, &t)?;
            }
            let [uaav, auv] = Vehicle::BOTH.map(|v| (v.name(), v.style()));
            let boundary = ("phase boundary (contact, tf1)", boundary_style());
            note(&cells[7], &[uaav, auv, boundary], &STATES_NOTE)
        },
    )
}

/// The UAAV–AUV distance against mission time (log scale) with horizontal
/// lines at d_safe and d_com and the phase boundaries.
pub fn distance_svg(record: &RunRecord, scenario: &Scenario) -> Res<String> {
    let (d_safe, d_com) = (scenario.strike.d_safe_m, scenario.strike.d_com_m);
    render(
        (1000, 560),
        &run_title(record, "UAAV–AUV distance"),
        |area| {
            let pts = finite(samples(record).map(|s| (s.t, distance(&s.uaav, &s.auv))));
            let t = span(pts.iter().map(|p| p.0), 0.0);
            let y = log_span(pts.iter().map(|p| p.1).chain([d_safe, d_com]), 1e-3);
            let cell = panel(area, "distance |p_UAAV − p_AUV|, log scale")?;
            let axes = Axes::new("t (s)", "distance (m)");
            let mut chart = log_chart(&cell, t.clone(), y.clone(), &axes)?;
            boundary_lines(&mut chart, record, &y)?;
            for (d, name, color) in [(d_safe, "d_safe", PALETTE[2]), (d_com, "d_com", PALETTE[0])] {
                let line = vec![(t.start, d), (t.end, d)];
                dashed(
                    &mut chart,
                    line,
                    color.stroke_width(2),
                    &format!("{name} = {d} m"),
                )?;
            }
            polylines(
                &mut chart,
                vec![pts.clone()],
                PALETTE[1].stroke_width(2),
                "distance",
            )?;
            legend(&mut chart, &pts, 4)
        },
    )
}

/// Top: the PSO's best fitness per iteration for each phase (log scale).
/// Bottom: one panel per SQP refinement, its objective (left axis) and
/// max violation (right axis, log, floored at [`VIOLATION_FLOOR`]) per
/// iteration, iteration 0 being the PSO's point.
pub fn convergence_svg(record: &RunRecord) -> Res<String> {
    render((1400, 900), &run_title(record, "Convergence"), |area| {
        let (top, bottom) = area.split_vertically(400);
        pso_panel(&top, record)?;
        let refinements = refinements(record);
        if refinements.is_empty() {
            let cell = panel(&bottom, "SQP refinement")?;
            let line = format!("no SQP refinement in this run (solver {})", record.solver);
            return note(&cell, &[], &[&line]);
        }
        let cells = bottom.split_evenly((1, refinements.len()));
        for (cell, (caption, r, unit)) in cells.iter().zip(&refinements) {
            sqp_panel(cell, caption, r, unit)?;
        }
        Ok(())
    })
}

/// The optimality gap J2 − d_safe/2 (m) across seeds: per solver label,
/// its gaps sorted ascending against their rank, on a log axis. Gaps
/// ≤ [`GAP_FLOOR_M`] are drawn at the floor; a non-finite gap (NaN: no
/// feasible strike) is drawn as a cross above the largest gap.
pub fn gap_across_seeds_svg(series: &[(String, Vec<f64>)]) -> Res<String> {
    render((1000, 600), "Optimality gap across seeds", |area| {
        let gaps = || series.iter().flat_map(|(_, g)| g.iter().copied());
        let largest = gaps()
            .filter(|g| g.is_finite())
            .fold(GAP_FLOOR_M * 100.0, f64::max);
        // Headroom for the legend, the missing runs just under it.
        let (top, missing_y) = (largest * 100.0, largest * 3.0);
        let n = series.iter().map(|(_, g)| g.len()).max().unwrap_or(0);
        let caption = format!(
            "gaps ≤ {GAP_FLOOR_M:.0e} m drawn at {GAP_FLOOR_M:.0e} m; \
             × = no feasible strike (drawn above the largest gap)"
        );
        let cell = panel(area, &caption)?;
        let axes = Axes {
            x_ticks: n.clamp(1, 10),
            ..Axes::new("seed rank (sorted by gap)", "gap J2 − d_safe/2 (m, log)")
        };
        let x = 0.5..(n.max(1) as f64 + 0.5);
        let mut chart = log_chart(&cell, x, GAP_FLOOR_M / 2.0..top, &axes)?;
        let mut drawn = Vec::new();
        for (i, (label, gaps)) in series.iter().enumerate() {
            drawn.extend(gap_series(
                &mut chart,
                label,
                gaps,
                PALETTE[i % 8],
                missing_y,
            )?);
        }
        if n == 0 {
            return note(&cell, &[], &["no data"]);
        }
        legend(&mut chart, &drawn, series.len())
    })
}
