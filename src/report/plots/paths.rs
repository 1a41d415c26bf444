//! The paths figure: both vehicles in the xOy and xOz planes, whole mission and near the strike.

use super::*;

#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Plane {
    Xy,
    Xz,
}

impl Plane {
    pub(super) fn name(self) -> &'static str {
        match self {
            Plane::Xy => "xOy",
            Plane::Xz => "xOz",
        }
    }
    pub(super) fn y_desc(self) -> &'static str {
        match self {
            Plane::Xy => "y (m)",
            Plane::Xz => "z (m, positive down)",
        }
    }
    pub(super) fn project(self, p: [f64; 3]) -> Pt {
        match self {
            Plane::Xy => (p[0], p[1]),
            Plane::Xz => (p[0], p[2]),
        }
    }
}

/// What the path panels draw, in world coordinates.
pub(super) struct Scene<'a> {
    pub(super) paths: [(Vehicle, Vec<[f64; 3]>); 2],
    /// Both vehicles' positions at each phase boundary.
    pub(super) boundaries: Vec<[[f64; 3]; 2]>,
    /// The target's true centre at t = 0 and at the end of the mission.
    pub(super) track: [[f64; 3]; 2],
    pub(super) strike_target: Option<[f64; 3]>,
    pub(super) target_radius: f64,
    pub(super) scenario: &'a Scenario,
}

impl<'a> Scene<'a> {
    pub(super) fn new(record: &RunRecord, scenario: &'a Scenario) -> Scene<'a> {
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
    pub(super) fn zoom(&self, plane: Plane, half: f64, px: (f64, f64)) -> Window {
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
    pub(super) fn overview(&self, plane: Plane) -> (Range<f64>, Range<f64>) {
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
pub(super) fn equal_aspect(
    x: Range<f64>,
    y: Range<f64>,
    px: (f64, f64),
) -> (Range<f64>, Range<f64>) {
    let scale = ((x.end - x.start) / px.0).max((y.end - y.start) / px.1);
    let widen = |r: Range<f64>, n: f64| {
        let (c, h) = (0.5 * (r.start + r.end), 0.5 * scale * n);
        c - h..c + h
    };
    (widen(x, px.0), widen(y, px.1))
}

/// " (vertical scale ×k)" when the vertical axis is stretched k times
/// against the horizontal one.
pub(super) fn exaggeration(win: &Window, px: (f64, f64)) -> String {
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
pub(super) fn plane_panel(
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

pub(super) type Window = (Range<f64>, Range<f64>);
pub(super) type PlaneChart<'a, 'b> = Chart<'a, 'b, RangedCoordf64>;

/// Water surface, debris, the target's track and the target at the
/// strike; returns the points drawn.
pub(super) fn surroundings<'a, 'b: 'a>(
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
pub(super) fn vehicles<'a, 'b: 'a>(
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
pub(super) fn circle(c: Pt, r: f64) -> Vec<Pt> {
    (0..=72)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 72.0;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

pub(super) fn contains(win: &Window, p: Pt) -> bool {
    win.0.contains(&p.0) && win.1.contains(&p.1)
}

/// The parts of a polyline inside `win` (plotters clamps points to the
/// plotting area rather than clipping them).
pub(super) fn clip_polyline(pts: &[Pt], win: &Window) -> Vec<Vec<Pt>> {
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
pub(super) fn clip_segment(a: Pt, b: Pt, win: &Window) -> Option<(Pt, Pt, f64, f64)> {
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
