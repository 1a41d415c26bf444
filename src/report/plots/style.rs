//! Shared styling of the figures: rendering, panels, axes, legends and ranges.

use super::*;

/// A white canvas of `size` px with `title` on top; `draw` fills the rest.
pub(super) fn render(
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&Area<'_>) -> Res,
) -> Res<String> {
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

pub(super) fn run_title(record: &RunRecord, what: &str) -> String {
    let method = record.method.name();
    let (scenario, solver, seed) = (&record.scenario, &record.solver, record.seed);
    format!("{what}: {scenario} · {method} · {solver} · seed {seed}")
}

/// `area` under its caption.
pub(super) fn panel<'b>(area: &Area<'b>, caption: &str) -> Res<Area<'b>> {
    Ok(area.titled(caption, (FONT, CAPTION_PX))?)
}

/// Pixel size of the plotting area a chart of [`builder`] gets on `area`
/// under a [`panel`] caption (whose height `titled` computes so).
pub(super) fn plot_px(area: &Area<'_>) -> Res<(f64, f64)> {
    let (_, text_h) = area.estimate_text_size("xOy", &(FONT, CAPTION_PX).into())?;
    let caption = text_h + 2 * (text_h / 2).min(5);
    let (w, h) = area.dim_in_pixel();
    let w = w.saturating_sub(2 * MARGIN + Y_AREA).max(1);
    let h = h.saturating_sub(2 * MARGIN + X_AREA + caption).max(1);
    Ok((w as f64, h as f64))
}

pub(super) fn builder<'a, 'b>(area: &'a Area<'b>) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut b = ChartBuilder::on(area);
    b.margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA);
    b
}

/// Axis descriptions (with units) and the most x ticks wanted.
pub(super) struct Axes<'s> {
    pub(super) x: &'s str,
    pub(super) y: &'s str,
    pub(super) x_ticks: usize,
}

impl<'s> Axes<'s> {
    pub(super) fn new(x: &'s str, y: &'s str) -> Axes<'s> {
        Axes { x, y, x_ticks: 10 }
    }
}

pub(super) fn lin_chart<'a, 'b>(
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

pub(super) fn log_chart<'a, 'b>(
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
pub(super) fn tick(v: &f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0" } else { s }.to_string()
}

/// A log-axis label: plain from 1 to 10⁵, else `1e-7` style.
pub(super) fn log_tick(v: &f64) -> String {
    if (1.0..1e5).contains(v) {
        format!("{v:.0}")
    } else {
        format!("{v:.0e}")
    }
}

pub(super) fn boundary_style() -> ShapeStyle {
    BOUNDARY_COLOR.stroke_width(1)
}

pub(super) fn swatch(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 12, y)], style)
}

/// One legend entry drawing `segments` with `style` (nothing, not even
/// the entry, when there is nothing to draw).
pub(super) fn polylines<Y: Ranged<ValueType = f64>>(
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

pub(super) fn dashed<Y: Ranged<ValueType = f64>>(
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
pub(super) fn legend<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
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
pub(super) fn note(area: &Area<'_>, key: &[(&str, ShapeStyle)], lines: &[&str]) -> Res {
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
pub(super) fn span(values: impl IntoIterator<Item = f64>, pad: f64) -> Range<f64> {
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
pub(super) fn log_span(values: impl IntoIterator<Item = f64>, floor: f64) -> Range<f64> {
    let Some((lo, hi)) = extent(values) else {
        return floor / 2.0..floor * 1e3;
    };
    let lo = lo.max(floor);
    lo / 2.0..hi.max(lo * 10.0) * 2.0
}

/// The smallest and the largest finite value.
pub(super) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let finite = values.into_iter().filter(|v| v.is_finite());
    finite.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((v.min(lo), v.max(hi))),
    })
}

/// The points with both coordinates finite.
pub(super) fn finite(pts: impl IntoIterator<Item = Pt>) -> Vec<Pt> {
    pts.into_iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect()
}
