//! Chebyshev collocation points (Eq. 17) and linear interpolation of the
//! control values between them (Eq. 19).
//!
//! The points are kept on the unit interval; each transcription maps its
//! own coordinate onto it affinely: height for phase 1 (Eq. 18), time for
//! phase 2 and the whole method. Outside the interval the nearest end
//! value holds.

use crate::model::Real;

/// `D` Chebyshev points `z_m = cos((n − m)π / n)`, `m = 0..n`, `n = D − 1`,
/// mapped from [−1, 1] onto [0, 1] (ascending, both ends included).
#[derive(Clone, Debug, PartialEq)]
pub struct Collocation {
    nodes: Vec<f64>,
}

impl Collocation {
    /// `points ≥ 2` collocation points (Eq. 17).
    pub fn new(points: usize) -> Self {
        assert!(points >= 2, "collocation needs at least two points");
        let n = (points - 1) as f64;
        let nodes = (0..points)
            .map(|m| {
                let z = (std::f64::consts::PI * (n - m as f64) / n).cos();
                0.5 * (z + 1.0)
            })
            .collect();
        Collocation { nodes }
    }

    /// The collocation with these unit nodes (ascending, from 0 to 1).
    pub fn from_nodes(nodes: &[f64]) -> Self {
        Collocation {
            nodes: nodes.to_vec(),
        }
    }

    /// Number of points `D`.
    pub fn points(&self) -> usize {
        self.nodes.len()
    }

    /// The points on [0, 1], ascending.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// The points mapped affinely onto `[start, end]` (Eq. 18 for heights).
    pub fn mapped(&self, start: f64, end: f64) -> Vec<f64> {
        self.nodes
            .iter()
            .map(|u| start + (end - start) * u)
            .collect()
    }

    /// Where `u` (unit coordinate) falls: the segment `i` and the weight
    /// `w ∈ [0, 1]` of its right end. Clamped outside [0, 1].
    pub fn locate<T: Real>(&self, u: T) -> Segment<T> {
        self.placed(u, self.nodes_at_or_below(u.re()))
    }

    /// The segment of `u` from the count `below` of nodes at or below its
    /// plain value; outside (0, 1) the end value holds (weight 0 at or
    /// below 0 and for NaN, 1 at or above 1).
    #[inline(always)]
    fn placed<T: Real>(&self, u: T, below: usize) -> Segment<T> {
        let (ur, last) = (u.re(), self.nodes.len() - 1);
        if ur <= 0.0 || ur.is_nan() {
            Segment {
                index: 0,
                weight: T::cst(0.0),
            }
        } else if ur >= 1.0 {
            Segment {
                index: last - 1,
                weight: T::cst(1.0),
            }
        } else {
            let index = below.min(last) - 1;
            Segment {
                index,
                weight: self.weight(index, u),
            }
        }
    }

    /// The weight of the right end of segment `index` at `u` (Eq. 19).
    #[inline(always)]
    fn weight<T: Real>(&self, index: usize, u: T) -> T {
        let width = self.nodes[index + 1] - self.nodes[index];
        (u - self.nodes[index]) / width
    }
}

impl Collocation {
    /// How many nodes lie at or below `u`: the partition point of the
    /// ascending nodes. A branch-free count for the usual few dozen nodes
    /// (the compiler vectorises it; a binary search stalls on its chain of
    /// dependent loads), a binary search for long collocations.
    #[inline]
    fn nodes_at_or_below(&self, u: f64) -> usize {
        if self.nodes.len() <= 64 {
            self.nodes.iter().map(|&node| usize::from(node <= u)).sum()
        } else {
            self.nodes.partition_point(|&node| node <= u)
        }
    }

    /// [`Collocation::locate`] of a plain `u`, the count of nodes at or
    /// below it walked from `below`, the previous call's count (start it
    /// at 0): a lane's collocation coordinate moves by little from one
    /// sampling moment to the next (time, or the UAAV's depth), so the walk
    /// is a step or two instead of a count over every node.
    #[inline(always)]
    pub(crate) fn locate_from(&self, below: &mut usize, u: f64) -> Segment<f64> {
        let count = self.count_from(below, u);
        self.placed(u, count)
    }

    /// The count of nodes at or below `u` ([`Collocation::locate_from`]).
    #[inline(always)]
    fn count_from(&self, below: &mut usize, u: f64) -> usize {
        while *below < self.nodes.len() && self.nodes[*below] <= u {
            *below += 1;
        }
        while *below > 0 && (self.nodes[*below - 1] > u || u.is_nan()) {
            *below -= 1;
        }
        *below
    }

    /// Like [`Collocation::locate`], but on segment `index`, chosen
    /// beforehand from the plain value of `u`: a dual number's division can
    /// round its real part one unit away from the plain one, and a block of
    /// the lifted model must read the segment whose inputs it was given.
    pub fn segment<T: Real>(&self, index: usize, u: T) -> Segment<T> {
        let ur = u.re();
        if ur <= 0.0 || ur >= 1.0 || ur.is_nan() {
            return self.locate(u);
        }
        Segment {
            index,
            weight: self.weight(index, u),
        }
    }
}

/// A location between two collocation points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment<T> {
    /// Left point of the segment.
    pub index: usize,
    /// Weight of the right point.
    pub weight: T,
}

impl<T: Real> Segment<T> {
    /// Eq. 19: the value between the two points, from one value per point.
    #[inline]
    pub fn interpolate(&self, values: &[T]) -> T {
        let left = values[self.index];
        left + (values[self.index + 1] - left) * self.weight
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chebyshev_points_match_eq_17() {
        let c = Collocation::new(5);
        // n = 4: cos(π), cos(3π/4), cos(π/2), cos(π/4), cos(0) mapped to [0, 1].
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let expected = [0.0, 0.5 * (1.0 - h), 0.5, 0.5 * (1.0 + h), 1.0];
        for (a, b) in c.nodes().iter().zip(expected) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        assert!(c.nodes().windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn mapping_by_height_covers_start_to_end() {
        let heights = Collocation::new(20).mapped(-200.0, 20.0);
        assert!((heights[0] + 200.0).abs() < 1e-12);
        assert!((heights[19] - 20.0).abs() < 1e-12);
        // Chebyshev points cluster at the ends.
        assert!(heights[1] - heights[0] < heights[10] - heights[9]);
    }

    #[test]
    fn interpolation_is_exact_at_points_and_linear_between() {
        let c = Collocation::new(4);
        let values = [1.0, -2.0, 4.0, 0.5];
        for (m, &node) in c.nodes().iter().enumerate() {
            let v = c.locate(node).interpolate(&values);
            assert!((v - values[m]).abs() < 1e-12, "point {m}");
        }
        let mid = 0.5 * (c.nodes()[1] + c.nodes()[2]);
        assert!((c.locate(mid).interpolate(&values) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn counting_nodes_agrees_with_a_binary_search() {
        for points in [2, 5, 20, 64, 65, 200] {
            let c = Collocation::new(points);
            for i in 0..=1000 {
                let u = i as f64 / 1000.0;
                let expected = c.nodes().partition_point(|&node| node <= u);
                assert_eq!(c.nodes_at_or_below(u), expected, "D = {points}, u = {u}");
            }
            for &node in c.nodes() {
                let expected = c.nodes().partition_point(|&n| n <= node);
                assert_eq!(c.nodes_at_or_below(node), expected);
            }
        }
    }

    #[test]
    fn counting_from_the_last_count_agrees_with_counting_afresh() {
        for points in [2, 5, 20, 70] {
            let c = Collocation::new(points);
            let mut below = 0;
            let mut moments: Vec<f64> = (0..=130).map(|k| k as f64 / 113.0 - 0.05).collect();
            moments.extend(c.nodes());
            moments.sort_by(f64::total_cmp);
            let back: Vec<f64> = moments.iter().rev().copied().collect();
            let jumps = [0.5, -3.0, 0.99, 0.01, f64::NAN, 0.3, 2.0, 0.7];
            for u in moments.into_iter().chain(back).chain(jumps) {
                let count = c.count_from(&mut below, u);
                assert_eq!(count, c.nodes_at_or_below(u), "D = {points}, u = {u}");
                let mut again = count;
                assert_eq!(c.locate_from(&mut again, u), c.locate(u));
            }
        }
    }

    #[test]
    fn end_values_hold_outside_the_interval() {
        let c = Collocation::new(6);
        let values = [3.0, 1.0, 1.0, 1.0, 1.0, -7.0];
        assert_eq!(c.locate(-0.5).interpolate(&values), 3.0);
        assert_eq!(c.locate(1.0).interpolate(&values), -7.0);
        assert_eq!(c.locate(12.0).interpolate(&values), -7.0);
    }
}
