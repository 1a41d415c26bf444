//! The gap-across-seeds figure's series and statistics.

use super::*;

/// One solver's sorted gaps (floored) and, at `missing_y`, crosses for
/// its missing ones; returns the points drawn.
pub(super) fn gap_series(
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
pub(super) fn median(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(sorted[n / 2]),
        _ => Some(0.5 * (sorted[n / 2 - 1] + sorted[n / 2])),
    }
}
