//! One panel per state quantity against mission time.

use super::*;

/// One quantity of both vehicles against time over `t`.
pub(super) fn quantity_panel(
    area: &Area<'_>,
    record: &RunRecord,
    q: &Quantity,
    t: &Range<f64>,
) -> Res {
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
