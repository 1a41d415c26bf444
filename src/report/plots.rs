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

// ---------------------------------------------------------------- figures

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

// ------------------------------------------------------- shared styling

/// A white canvas of `size` px with `title` on top; `draw` fills the rest.
fn render(size: (u32, u32), title: &str, draw: impl FnOnce(&Area<'_>) -> Res) -> Res<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        let body = root.titled(title, (FONT, TITLE_PX))?;
        draw(&body)?;
        root.present()?;
    }
    Ok(svg)
}

fn run_title(record: &RunRecord, what: &str) -> String {
    let method = record.method.name();
    let (scenario, solver, seed) = (&record.scenario, &record.solver, record.seed);
    format!("{what}: {scenario} · {method} · {solver} · seed {seed}")
}

/// `area` under its caption.
fn panel<'b>(area: &Area<'b>, caption: &str) -> Res<Area<'b>> {
    Ok(area.titled(caption, (FONT, CAPTION_PX))?)
}

/// Pixel size of the plotting area a chart of [`builder`] gets on `area`
/// under a [`panel`] caption (whose height `titled` computes so).
fn plot_px(area: &Area<'_>) -> Res<(f64, f64)> {
    let (_, text_h) = area.estimate_text_size("xOy", &(FONT, CAPTION_PX).into())?;
    let caption = text_h + 2 * (text_h / 2).min(5);
    let (w, h) = area.dim_in_pixel();
    let w = w.saturating_sub(2 * MARGIN + Y_AREA).max(1);
    let h = h.saturating_sub(2 * MARGIN + X_AREA + caption).max(1);
    Ok((w as f64, h as f64))
}

fn builder<'a, 'b>(area: &'a Area<'b>) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut b = ChartBuilder::on(area);
    b.margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA);
    b
}

/// Axis descriptions (with units) and the most x ticks wanted.
struct Axes<'s> {
    x: &'s str,
    y: &'s str,
    x_ticks: usize,
}

impl<'s> Axes<'s> {
    fn new(x: &'s str, y: &'s str) -> Axes<'s> {
        Axes { x, y, x_ticks: 10 }
    }
}

fn lin_chart<'a, 'b>(
    area: &'a Area<'b>,
    x: Range<f64>,
    y: Range<f64>,
    axes: &Axes,
) -> Res<Chart<'a, 'b, RangedCoordf64>> {
    let mut chart = builder(area).build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc(axes.x)
        .y_desc(axes.y)
        .x_labels(axes.x_ticks)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style((FONT, LABEL_PX))
        .light_line_style(GRID_COLOR)
        .draw()?;
    Ok(chart)
}

fn log_chart<'a, 'b>(
    area: &'a Area<'b>,
    x: Range<f64>,
    y: Range<f64>,
    axes: &Axes,
) -> Res<Chart<'a, 'b, LogCoord<f64>>> {
    let mut chart = builder(area).build_cartesian_2d(x, y.log_scale())?;
    chart
        .configure_mesh()
        .x_desc(axes.x)
        .y_desc(axes.y)
        .x_labels(axes.x_ticks)
        .x_label_formatter(&tick)
        .y_label_formatter(&log_tick)
        .label_style((FONT, LABEL_PX))
        .light_line_style(GRID_COLOR)
        .draw()?;
    Ok(chart)
}

/// A linear-axis label: at most six decimals, trailing zeros dropped.
fn tick(v: &f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0" } else { s }.to_string()
}

/// A log-axis label: plain from 1 to 10⁵, else `1e-7` style.
fn log_tick(v: &f64) -> String {
    if (1.0..1e5).contains(v) {
        format!("{v:.0}")
    } else {
        format!("{v:.0e}")
    }
}

fn boundary_style() -> ShapeStyle {
    BOUNDARY_COLOR.stroke_width(1)
}

fn swatch(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 12, y)], style)
}

/// One legend entry drawing `segments` with `style` (nothing, not even
/// the entry, when there is nothing to draw).
fn polylines<Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, '_, Y>,
    segments: Vec<Vec<Pt>>,
    style: ShapeStyle,
    label: &str,
) -> Res {
    let segments: Vec<_> = segments.into_iter().filter(|s| s.len() > 1).collect();
    if segments.is_empty() {
        return Ok(());
    }
    let lines = segments.into_iter().map(|s| PathElement::new(s, style));
    chart.draw_series(lines)?.label(label).legend(swatch(style));
    Ok(())
}

fn dashed<Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, '_, Y>,
    pts: Vec<Pt>,
    style: ShapeStyle,
    label: &str,
) -> Res {
    let line = DashedLineSeries::new(pts, 8, 5, style);
    chart.draw_series(line)?.label(label).legend(swatch(style));
    Ok(())
}

/// Draws the legend (about `rows` entries) in the corner of the plotting
/// area that covers the fewest of `avoid` (data coordinates).
fn legend<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'a, 'b, Y>,
    avoid: &[Pt],
    rows: usize,
) -> Res {
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let w = (xs.end - xs.start) * 9 / 20;
    let h = ((ys.end - ys.start) * 9 / 20).min(20 * rows as i32 + 20);
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            xs.end - w..xs.end,
            ys.start..ys.start + h,
        ),
        (
            SeriesLabelPosition::UpperLeft,
            xs.start..xs.start + w,
            ys.start..ys.start + h,
        ),
        (
            SeriesLabelPosition::LowerRight,
            xs.end - w..xs.end,
            ys.end - h..ys.end,
        ),
        (
            SeriesLabelPosition::LowerLeft,
            xs.start..xs.start + w,
            ys.end - h..ys.end,
        ),
    ];
    let covered = |(bx, by): &(Range<i32>, Range<i32>)| {
        let pixels = avoid.iter().map(|p| chart.backend_coord(p));
        pixels
            .filter(|(x, y)| bx.contains(x) && by.contains(y))
            .count()
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (position, bx, by) in corners {
        let n = covered(&(bx, by));
        if n < best.0 {
            best = (n, position);
        }
    }
    chart
        .configure_series_labels()
        .position(best.1)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, LABEL_PX))
        .draw()?;
    Ok(())
}

/// A key of line styles, then lines of text, in `area`.
fn note(area: &Area<'_>, key: &[(&str, ShapeStyle)], lines: &[&str]) -> Res {
    let font = (FONT, LABEL_PX + 1);
    for (i, (label, style)) in key.iter().enumerate() {
        let y = 30 + 22 * i as i32;
        area.draw(&PathElement::new(vec![(20, y), (50, y)], *style))?;
        area.draw(&Text::new(label.to_string(), (60, y - 7), font))?;
    }
    for (i, line) in lines.iter().enumerate() {
        let y = 30 + 22 * (key.len() + i) as i32;
        area.draw(&Text::new(line.to_string(), (20, y - 7), font))?;
    }
    Ok(())
}

/// Finite `[min, max]` widened by `pad` of its width on each side; a unit
/// range when empty, a small one around a constant.
fn span(values: impl IntoIterator<Item = f64>, pad: f64) -> Range<f64> {
    let Some((lo, hi)) = extent(values) else {
        return 0.0..1.0;
    };
    if hi - lo <= 1e-9 * hi.abs().max(1.0) {
        let half = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return lo - half..hi + half;
    }
    let p = pad * (hi - lo);
    lo - p..hi + p
}

/// A log-axis range over the finite values, which are drawn at `floor`
/// when below it.
fn log_span(values: impl IntoIterator<Item = f64>, floor: f64) -> Range<f64> {
    let Some((lo, hi)) = extent(values) else {
        return floor / 2.0..floor * 1e3;
    };
    let lo = lo.max(floor);
    lo / 2.0..hi.max(lo * 10.0) * 2.0
}

/// The smallest and the largest finite value.
fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let finite = values.into_iter().filter(|v| v.is_finite());
    finite.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((v.min(lo), v.max(hi))),
    })
}

/// The points with both coordinates finite.
fn finite(pts: impl IntoIterator<Item = Pt>) -> Vec<Pt> {
    pts.into_iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect()
}

// ------------------------------------------------------------ run data

#[derive(Clone, Copy)]
enum Vehicle {
    Uaav,
    Auv,
}

impl Vehicle {
    const BOTH: [Vehicle; 2] = [Vehicle::Uaav, Vehicle::Auv];
    fn name(self) -> &'static str {
        match self {
            Vehicle::Uaav => "UAAV",
            Vehicle::Auv => "AUV",
        }
    }
    fn color(self) -> RGBColor {
        match self {
            Vehicle::Uaav => UAAV_COLOR,
            Vehicle::Auv => AUV_COLOR,
        }
    }
    fn style(self) -> ShapeStyle {
        self.color().stroke_width(2)
    }
    fn state(self, s: &Sample) -> &State<f64> {
        match self {
            Vehicle::Uaav => &s.uaav,
            Vehicle::Auv => &s.auv,
        }
    }
    fn value(self, s: &Sample, f: fn(&State<f64>, &Control<f64>) -> f64) -> f64 {
        match self {
            Vehicle::Uaav => f(&s.uaav, &s.uaav_control),
            Vehicle::Auv => f(&s.auv, &s.auv_control),
        }
    }
}

/// Every sampling moment of the mission, phase after phase.
fn samples(record: &RunRecord) -> impl Iterator<Item = &Sample> + '_ {
    record.phases.iter().flat_map(|p| p.samples.iter())
}

/// The first moment of every phase after the first.
fn boundaries(record: &RunRecord) -> Vec<&Sample> {
    record
        .phases
        .iter()
        .skip(1)
        .filter_map(|p| p.samples.first())
        .collect()
}

/// Vertical dashed lines at the phase boundaries over `y`.
fn boundary_lines<Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, '_, Y>,
    record: &RunRecord,
    y: &Range<f64>,
) -> Res {
    for s in boundaries(record) {
        let line = vec![(s.t, y.start), (s.t, y.end)];
        dashed(chart, line, boundary_style(), "phase boundary")?;
    }
    Ok(())
}

fn distance(a: &State<f64>, b: &State<f64>) -> f64 {
    (0..3)
        .map(|i| (a.position[i] - b.position[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

struct Quantity {
    title: &'static str,
    unit: &'static str,
    value: fn(&State<f64>, &Control<f64>) -> f64,
    inverted: bool,
}

const QUANTITIES: [Quantity; 7] = [
    Quantity {
        title: "depth z (down is down)",
        unit: "z (m, positive down)",
        value: |s, _| s.position[2],
        inverted: true,
    },
    Quantity {
        title: "speed V",
        unit: "V (m/s)",
        value: |s, _| s.speed,
        inverted: false,
    },
    Quantity {
        title: "pitch θ",
        unit: "θ (deg)",
        value: |s, _| s.theta.to_degrees(),
        inverted: false,
    },
    Quantity {
        title: "yaw φ",
        unit: "φ (deg)",
        value: |s, _| s.phi.to_degrees(),
        inverted: false,
    },
    Quantity {
        title: "pitch rate q",
        unit: "q (rad/s)",
        value: |_, u| u.q,
        inverted: false,
    },
    Quantity {
        title: "yaw rate r",
        unit: "r (rad/s)",
        value: |_, u| u.r,
        inverted: false,
    },
    Quantity {
        title: "acceleration a",
        unit: "a (m/s²)",
        value: |_, u| u.a,
        inverted: false,
    },
];

const STATES_NOTE: [&str; 4] = [
    "",
    "Mission time from t0 = 0 (s); boundaries dashed.",
    "z axis inverted: z is positive downward (air z < 0).",
    "Angles in degrees, rates in rad/s.",
];

// ----------------------------------------------------------------- paths

#[derive(Clone, Copy, PartialEq, Eq)]
enum Plane {
    Xy,
    Xz,
}

impl Plane {
    fn name(self) -> &'static str {
        match self {
            Plane::Xy => "xOy",
            Plane::Xz => "xOz",
        }
    }
    fn y_desc(self) -> &'static str {
        match self {
            Plane::Xy => "y (m)",
            Plane::Xz => "z (m, positive down)",
        }
    }
    fn project(self, p: [f64; 3]) -> Pt {
        match self {
            Plane::Xy => (p[0], p[1]),
            Plane::Xz => (p[0], p[2]),
        }
    }
}

/// What the path panels draw, in world coordinates.
struct Scene<'a> {
    paths: [(Vehicle, Vec<[f64; 3]>); 2],
    /// Both vehicles' positions at each phase boundary.
    boundaries: Vec<[[f64; 3]; 2]>,
    /// The target's true centre at t = 0 and at the end of the mission.
    track: [[f64; 3]; 2],
    strike_target: Option<[f64; 3]>,
    target_radius: f64,
    scenario: &'a Scenario,
}

impl<'a> Scene<'a> {
    fn new(record: &RunRecord, scenario: &'a Scenario) -> Scene<'a> {
        let path = |v: Vehicle| (v, samples(record).map(|s| v.state(s).position).collect());
        let track = scenario.true_track();
        let end = record
            .outcome
            .strike_time
            .or_else(|| samples(record).last().map(|s| s.t))
            .unwrap_or(0.0);
        let strike_target = record
            .outcome
            .target_true
            .or_else(|| record.outcome.strike_time.map(|t| track.position(t)));
        Scene {
            paths: Vehicle::BOTH.map(path),
            boundaries: boundaries(record)
                .into_iter()
                .map(|s| [s.uaav.position, s.auv.position])
                .collect(),
            track: [track.position(0.0), track.position(end)],
            strike_target,
            target_radius: scenario.target.radius_m,
            scenario,
        }
    }

    /// The window of the zoomed panels: the target at the strike (else at
    /// the end of the mission) and both vehicles' last positions, at least
    /// `half` either side of their centre, to scale on `px` pixels.
    fn zoom(&self, plane: Plane, half: f64, px: (f64, f64)) -> Window {
        let target = self.strike_target.unwrap_or(self.track[1]);
        let ends = self.paths.iter().filter_map(|(_, p)| p.last().copied());
        let pts: Vec<Pt> = ends.chain([target]).map(|p| plane.project(p)).collect();
        let (x, y) = (
            span(pts.iter().map(|p| p.0), 0.0),
            span(pts.iter().map(|p| p.1), 0.0),
        );
        let around = |r: Range<f64>| {
            let (c, h) = (0.5 * (r.start + r.end), (0.6 * (r.end - r.start)).max(half));
            c - h..c + h
        };
        equal_aspect(around(x), around(y), px)
    }

    /// The range of everything drawn in `plane`.
    fn overview(&self, plane: Plane) -> (Range<f64>, Range<f64>) {
        let mut pts: Vec<Pt> = self
            .paths
            .iter()
            .flat_map(|(_, p)| p.iter())
            .chain(&self.track)
            .map(|&p| plane.project(p))
            .collect();
        for d in &self.scenario.debris {
            let (x, y) = plane.project(d.center);
            pts.extend([
                (x - d.radius_m, y - d.radius_m),
                (x + d.radius_m, y + d.radius_m),
            ]);
        }
        if plane == Plane::Xz {
            pts.push((pts.first().map_or(0.0, |p| p.0), 0.0));
        }
        (
            span(pts.iter().map(|p| p.0), 0.05),
            span(pts.iter().map(|p| p.1), 0.08),
        )
    }
}

/// `(x, y)` widened so that one metre is as long on both axes of a plot
/// area of `px` pixels.
fn equal_aspect(x: Range<f64>, y: Range<f64>, px: (f64, f64)) -> (Range<f64>, Range<f64>) {
    let scale = ((x.end - x.start) / px.0).max((y.end - y.start) / px.1);
    let widen = |r: Range<f64>, n: f64| {
        let (c, h) = (0.5 * (r.start + r.end), 0.5 * scale * n);
        c - h..c + h
    };
    (widen(x, px.0), widen(y, px.1))
}

/// " (vertical scale ×k)" when the vertical axis is stretched k times
/// against the horizontal one.
fn exaggeration(win: &Window, px: (f64, f64)) -> String {
    let sx = (win.0.end - win.0.start) / px.0;
    let sy = (win.1.end - win.1.start) / px.1;
    let k = sx / sy;
    if (k - 1.0).abs() < 0.05 {
        String::new()
    } else {
        format!(" (vertical scale ×{k:.1})")
    }
}

/// One plane of the scene in window `win` (`y` ascending; drawn inverted
/// in xOz).
fn plane_panel(
    area: &Area<'_>,
    scene: &Scene,
    plane: Plane,
    win: &Window,
    caption: &str,
    with_legend: bool,
) -> Res {
    let cell = panel(area, caption)?;
    let (x, y) = win.clone();
    let y = match plane {
        Plane::Xy => y,
        Plane::Xz => y.end..y.start,
    };
    let mut chart = lin_chart(&cell, x, y, &Axes::new("x (m)", plane.y_desc()))?;
    let mut drawn = surroundings(&mut chart, scene, plane, win)?;
    drawn.extend(vehicles(&mut chart, scene, plane, win)?);
    if with_legend {
        legend(&mut chart, &drawn, 9)?;
    }
    Ok(())
}

type Window = (Range<f64>, Range<f64>);
type PlaneChart<'a, 'b> = Chart<'a, 'b, RangedCoordf64>;

/// Water surface, debris, the target's track and the target at the
/// strike; returns the points drawn.
fn surroundings<'a, 'b: 'a>(
    chart: &mut PlaneChart<'a, 'b>,
    scene: &Scene,
    plane: Plane,
    win: &Window,
) -> Res<Vec<Pt>> {
    let mut drawn = Vec::new();
    let mut draw = |chart: &mut PlaneChart, pts: Vec<Vec<Pt>>, style: ShapeStyle, label: &str| {
        let segments: Vec<Vec<Pt>> = pts.iter().flat_map(|p| clip_polyline(p, win)).collect();
        drawn.extend(segments.iter().flatten().copied());
        polylines(chart, segments, style, label)
    };
    if plane == Plane::Xz {
        let surface = vec![vec![(win.0.start, 0.0), (win.0.end, 0.0)]];
        draw(
            chart,
            surface,
            WATER_COLOR.stroke_width(2),
            "water surface z = 0",
        )?;
    }
    let debris = scene.scenario.debris.iter();
    let debris = debris
        .map(|d| circle(plane.project(d.center), d.radius_m))
        .collect();
    draw(
        chart,
        debris,
        DEBRIS_COLOR.stroke_width(2),
        "debris (section through centre)",
    )?;
    if scene.track[0] != scene.track[1] {
        let track = vec![scene.track.map(|p| plane.project(p)).to_vec()];
        let style = TARGET_COLOR.stroke_width(1);
        draw(chart, track, style, "target track (true)")?;
    }
    if let Some(t) = scene.strike_target.map(|p| plane.project(p)) {
        let sphere = vec![circle(t, scene.target_radius)];
        draw(
            chart,
            sphere,
            TARGET_COLOR.stroke_width(1),
            "target sphere at the strike",
        )?;
        let style = TARGET_COLOR.stroke_width(2);
        if contains(win, t) {
            let cross = chart.draw_series([Cross::new(t, 6, style)])?;
            cross
                .label("target centre at the strike")
                .legend(move |c| Cross::new(c, 6, style));
        }
    }
    Ok(drawn)
}

/// Both vehicles' paths with their start, end and phase-boundary marks;
/// returns the points drawn.
fn vehicles<'a, 'b: 'a>(
    chart: &mut PlaneChart<'a, 'b>,
    scene: &Scene,
    plane: Plane,
    win: &Window,
) -> Res<Vec<Pt>> {
    let mut drawn = Vec::new();
    let inside = |p: &Pt| contains(win, *p);
    for (v, path) in &scene.paths {
        let pts: Vec<Pt> = path.iter().map(|&p| plane.project(p)).collect();
        let segments = clip_polyline(&pts, win);
        drawn.extend(segments.iter().flatten().copied());
        polylines(chart, segments, v.style(), v.name())?;
        let fill = v.color().filled();
        let start = pts.first().copied().filter(inside);
        chart.draw_series(start.map(|p| TriangleMarker::new(p, 7, fill)))?;
        let end = pts.last().copied().filter(inside);
        chart.draw_series(end.map(|p| Circle::new(p, 4, fill)))?;
    }
    if !drawn.is_empty() {
        let black = BLACK.filled();
        let none = std::iter::empty::<Circle<Pt, i32>>();
        let entry = chart.draw_series(none)?.label("start, end of the mission");
        entry.legend(move |c| {
            EmptyElement::at(c)
                + TriangleMarker::new((-4, 0), 5, black)
                + Circle::new((8, 0), 3, black)
        });
    }
    let boundaries = scene.boundaries.iter().flatten().map(|&p| plane.project(p));
    let at: Vec<Pt> = boundaries.filter(inside).collect();
    if !at.is_empty() {
        let style = BLACK.stroke_width(2);
        let marks = chart.draw_series(at.iter().map(|&p| Circle::new(p, 6, style)))?;
        marks
            .label("phase boundary (contact)")
            .legend(move |c| Circle::new(c, 6, style));
    }
    Ok(drawn)
}

/// A closed polygon of 72 sides around `c`.
fn circle(c: Pt, r: f64) -> Vec<Pt> {
    (0..=72)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 72.0;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

fn contains(win: &Window, p: Pt) -> bool {
    win.0.contains(&p.0) && win.1.contains(&p.1)
}

/// The parts of a polyline inside `win` (plotters clamps points to the
/// plotting area rather than clipping them).
fn clip_polyline(pts: &[Pt], win: &Window) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut current: Vec<Pt> = Vec::new();
    let mut flush = |current: &mut Vec<Pt>| {
        if current.len() > 1 {
            out.push(std::mem::take(current));
        }
        current.clear();
    };
    let mut open = false;
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], win) {
            Some((a, b, t0, t1)) => {
                if !(open && t0 == 0.0) {
                    flush(&mut current);
                    current.push(a);
                }
                current.push(b);
                open = t1 == 1.0;
            }
            None => {
                flush(&mut current);
                open = false;
            }
        }
    }
    flush(&mut current);
    out
}

/// Liang–Barsky: the part of segment `a`–`b` inside `win` with its
/// parameters; an unclipped end is returned exactly.
fn clip_segment(a: Pt, b: Pt, win: &Window) -> Option<(Pt, Pt, f64, f64)> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    let edges = [
        (-dx, a.0 - win.0.start),
        (dx, win.0.end - a.0),
        (-dy, a.1 - win.1.start),
        (dy, win.1.end - a.1),
    ];
    for (p, q) in edges {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64, end: Pt| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            end
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0, b), at(t1, b), t0, t1))
}

// ----------------------------------------------------------- convergence

fn phase_objective(label: &str) -> String {
    match label {
        "1" => "phase 1: tf1 (s)".to_string(),
        other => format!("{}: J2 (m)", phase_name(other)),
    }
}

fn phase_name(label: &str) -> String {
    match label {
        "whole" => "whole mission".to_string(),
        n => format!("phase {n}"),
    }
}

/// The PSO's best fitness per iteration, one curve per phase.
fn pso_panel(area: &Area<'_>, record: &RunRecord) -> Res {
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
fn refinements(record: &RunRecord) -> Vec<(String, &Refinement, &'static str)> {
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
fn sqp_curve(start: f64, r: &Refinement, value: fn(&sqp::IterationRecord) -> f64) -> Vec<Pt> {
    let iterations = r
        .log
        .iter()
        .enumerate()
        .map(|(i, it)| ((i + 1) as f64, value(it)));
    finite(std::iter::once((0.0, start)).chain(iterations))
}

/// An SQP refinement's objective (left) and max violation (right, log).
fn sqp_panel(area: &Area<'_>, caption: &str, r: &Refinement, unit: &str) -> Res {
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

// ------------------------------------------------------------------- gap

/// One solver's sorted gaps (floored) and, at `missing_y`, crosses for
/// its missing ones; returns the points drawn.
fn gap_series(
    chart: &mut Chart<'_, '_, LogCoord<f64>>,
    label: &str,
    gaps: &[f64],
    color: RGBColor,
    missing_y: f64,
) -> Res<Vec<Pt>> {
    let mut sorted: Vec<f64> = gaps.iter().copied().filter(|g| g.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let n = gaps.len();
    let missing = n - sorted.len();
    let median = median(&sorted).map_or("—".to_string(), |m| format!("{m:.2e} m"));
    let label = format!("{label} (n = {n}, median of the feasible {median}, {missing} missing)");
    let rank = |i: usize| (i + 1) as f64;
    let mut pts: Vec<Pt> = sorted
        .iter()
        .enumerate()
        .map(|(i, &g)| (rank(i), g.max(GAP_FLOOR_M)))
        .collect();
    let (style, fill) = (color.stroke_width(2), color.filled());
    chart.draw_series([PathElement::new(pts.clone(), style)])?;
    let dots = chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, fill)))?;
    dots.label(label).legend(move |c| Circle::new(c, 4, fill));
    let crosses: Vec<Pt> = (sorted.len()..n).map(|i| (rank(i), missing_y)).collect();
    chart.draw_series(crosses.iter().map(|&p| Cross::new(p, 6, style)))?;
    pts.extend(crosses);
    Ok(pts)
}

/// The median of sorted values.
fn median(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(sorted[n / 2]),
        _ => Some(0.5 * (sorted[n / 2 - 1] + sorted[n / 2])),
    }
}

// ---------------------------------------------------------------- states

/// One quantity of both vehicles against time over `t`.
fn quantity_panel(area: &Area<'_>, record: &RunRecord, q: &Quantity, t: &Range<f64>) -> Res {
    let series = Vehicle::BOTH.map(|v| {
        let pts = samples(record).map(|s| (s.t, v.value(s, q.value)));
        (v, finite(pts))
    });
    let y = span(series.iter().flat_map(|(_, p)| p.iter().map(|p| p.1)), 0.08);
    let y = if q.inverted { y.end..y.start } else { y };
    let cell = panel(area, q.title)?;
    let mut chart = lin_chart(&cell, t.clone(), y.clone(), &Axes::new("t (s)", q.unit))?;
    boundary_lines(&mut chart, record, &y)?;
    for (v, pts) in series {
        polylines(&mut chart, vec![pts], v.style(), v.name())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::{refine_two_phase, run_two_phase, Overrides, RunSettings};
    use std::path::Path;
    use std::sync::OnceLock;

    /// A real run on the static scenario with `overrides`: its PSO record
    /// and the refined one.
    fn solve(name: &str, overrides: &Overrides) -> (Scenario, RunRecord, RunRecord) {
        let file = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let s = Scenario::load(Path::new(&file)).unwrap();
        let settings = RunSettings::new(&s, overrides);
        let pso = run_two_phase(&s, &settings).unwrap();
        let refined = refine_two_phase(&s, &settings, &pso).unwrap();
        (s, pso, refined)
    }

    /// A small run, shared by the tests. Seed 34 is one whose 20 × 10 swarm
    /// ends phase 1 feasible (phase 2 is solved only from a feasible phase
    /// 1), so that both phases and the refinement are drawn.
    fn runs() -> &'static (Scenario, RunRecord, RunRecord) {
        static RUNS: OnceLock<(Scenario, RunRecord, RunRecord)> = OnceLock::new();
        RUNS.get_or_init(|| {
            let runs = solve(
                "static",
                &Overrides {
                    seed: Some(34),
                    swarm_size: Some(20),
                    iterations: Some(10),
                    ..Overrides::default()
                },
            );
            assert_eq!(
                runs.1.phases.len(),
                2,
                "the small run's phase 1 is feasible"
            );
            runs
        })
    }

    fn hex(c: RGBColor) -> String {
        format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
    }

    /// Polylines stroked in `c`.
    fn polylines_in(svg: &str, c: RGBColor) -> usize {
        let stroke = format!("stroke=\"{}\"", hex(c));
        svg.split("<polyline")
            .skip(1)
            .filter(|e| e[..e.find("/>").unwrap_or(e.len())].contains(&stroke))
            .count()
    }

    /// Looks like a whole SVG document: one root, balanced text elements,
    /// no non-finite coordinates.
    fn well_formed(svg: &str) {
        assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<svg").count(), 1);
        assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
        assert!(svg.matches("<text").count() > 5, "axes carry labels");
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "non-finite value written"
        );
    }

    /// Same input, same bytes.
    fn deterministic(f: impl Fn() -> Res<String>) -> String {
        let (a, b) = (f().unwrap(), f().unwrap());
        assert!(a == b, "two renderings differ");
        well_formed(&a);
        a
    }

    #[test]
    fn paths_draw_both_vehicles_in_both_planes() {
        let (s, pso, refined) = runs();
        for record in [pso, refined] {
            let svg = deterministic(|| paths_svg(record, s));
            // Each vehicle's path in at least the two overview panels.
            assert!(polylines_in(&svg, UAAV_COLOR) >= 2, "UAAV path");
            assert!(polylines_in(&svg, AUV_COLOR) >= 2, "AUV path");
            // Two debris spheres in two overview panels.
            assert!(polylines_in(&svg, DEBRIS_COLOR) >= 4, "debris sections");
            assert!(polylines_in(&svg, WATER_COLOR) >= 1, "water surface");
            for text in [
                "xOy",
                "xOz",
                "z (m, positive down)",
                "target centre at the strike",
            ] {
                assert!(svg.contains(text), "missing {text}");
            }
            assert!(
                !svg.contains("target track"),
                "a static target has no track"
            );
        }
        let mut moving = s.clone();
        moving.target.velocity_mps = [2.0, -1.0, 0.0];
        let svg = deterministic(|| paths_svg(refined, &moving));
        assert!(svg.contains("target track (true)"));
    }

    #[test]
    fn states_draw_seven_quantities_for_both_vehicles() {
        let (_, _, refined) = runs();
        let svg = deterministic(|| states_svg(refined));
        // One curve per panel, and the legend's swatch.
        assert_eq!(polylines_in(&svg, UAAV_COLOR), 7 + 1);
        assert_eq!(polylines_in(&svg, AUV_COLOR), 7 + 1);
        for q in &QUANTITIES {
            assert!(svg.contains(q.unit), "missing {}", q.unit);
        }
    }

    #[test]
    fn distance_marks_d_safe_and_d_com() {
        let (s, _, refined) = runs();
        let svg = deterministic(|| distance_svg(refined, s));
        assert!(svg.contains("d_safe = 10 m") && svg.contains("d_com = 50 m"));
        // The curve and its legend swatch.
        assert_eq!(polylines_in(&svg, PALETTE[1]), 2, "one distance curve");
    }

    #[test]
    fn convergence_shows_pso_and_sqp() {
        let (_, pso, refined) = runs();
        let svg = deterministic(|| convergence_svg(pso));
        assert!(svg.contains("no SQP refinement"));
        let svg = deterministic(|| convergence_svg(refined));
        let n = refinements(refined).len();
        assert!(n >= 1, "the refined run has a refinement");
        assert_eq!(svg.matches("max violation orange").count(), n);
        assert_eq!(
            polylines_in(&svg, PALETTE[2]),
            n,
            "one violation curve each"
        );
    }

    #[test]
    fn gap_plot_handles_empty_and_non_positive_gaps() {
        let empty = deterministic(|| gap_across_seeds_svg(&[]));
        assert!(empty.contains("no data"));
        deterministic(|| gap_across_seeds_svg(&[("pso".into(), vec![])]));
        let series = vec![
            ("pso".to_string(), vec![310.0, 42.5, f64::NAN, 120.0]),
            ("pso+sqp".to_string(), vec![0.0, -1e-9, 3e-5, 1e-3]),
            ("none".to_string(), vec![f64::NAN, f64::INFINITY]),
        ];
        let svg = deterministic(|| gap_across_seeds_svg(&series));
        assert!(svg.contains("drawn at 1e-7 m"));
        assert!(svg.contains("pso+sqp (n = 4"));
        assert!(svg.contains("2 missing"));
    }

    #[test]
    fn a_run_without_samples_still_plots() {
        let (s, pso, _) = runs();
        let mut bare = pso.clone();
        for p in &mut bare.phases {
            p.samples.clear();
            p.history.clear();
        }
        for svg in [
            paths_svg(&bare, s),
            states_svg(&bare),
            distance_svg(&bare, s),
            convergence_svg(&bare),
        ] {
            well_formed(&svg.unwrap());
        }
    }

    #[test]
    fn clipping_keeps_the_inside_parts() {
        let win = (0.0..10.0, 0.0..10.0);
        let parts = clip_polyline(
            &[(-5.0, 5.0), (5.0, 5.0), (5.0, 20.0), (8.0, 5.0), (9.0, 5.0)],
            &win,
        );
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert_eq!(parts[0], vec![(0.0, 5.0), (5.0, 5.0), (5.0, 10.0)]);
        assert_eq!(parts[1].last(), Some(&(9.0, 5.0)));
        assert!(clip_polyline(&[(20.0, 20.0), (30.0, 30.0)], &win).is_empty());
        assert!(clip_polyline(&[(1.0, 1.0), (f64::NAN, 2.0)], &win).is_empty());
    }

    /// With `UAAV_PLOTS_DIR` set, solves the static scenario with its own
    /// settings and writes one of each figure there to look at.
    #[test]
    fn writes_samples_when_asked() {
        let Some(dir) = std::env::var_os("UAAV_PLOTS_DIR") else {
            return;
        };
        let (s, pso, refined) = &solve("static", &Overrides::default());
        let (moving, _, moving_refined) = &solve("moving-known", &Overrides::default());
        let dir = Path::new(&dir);
        let gaps = vec![
            ("pso".to_string(), vec![310.0, 42.5, f64::NAN, 120.0, 95.0]),
            ("pso+sqp".to_string(), vec![0.0, -1e-9, 3e-5, 1e-3, 2e-6]),
        ];
        let figures = [
            ("paths", paths_svg(refined, s)),
            ("paths-pso", paths_svg(pso, s)),
            ("paths-moving", paths_svg(moving_refined, moving)),
            ("states", states_svg(refined)),
            ("distance", distance_svg(refined, s)),
            ("convergence", convergence_svg(refined)),
            ("gap", gap_across_seeds_svg(&gaps)),
        ];
        for (name, svg) in figures {
            let path = dir.join(format!("{name}.svg"));
            super::super::write_atomic(&path, svg.unwrap().as_bytes()).unwrap();
        }
    }
}
