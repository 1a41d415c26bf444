//! Eq. 19 for [`LANES`] particles at once (issue 12): each lane's
//! collocation segment and its channels' values at both ends, held from
//! one sampling moment to the next, so that the usual moment, whose
//! coordinate stays inside the segment of the moment before, interpolates
//! every lane in one vector expression instead of locating and reading
//! each lane's segment in scalar code.
//!
//! The expression is [`Segment::interpolate`]'s with
//! [`Collocation::locate`]'s weight, `left + (right − left)·(u − uₛ)/(uₛ₊₁
//! − uₛ)`, so each value is the scalar one to the bit. A lane whose
//! coordinate has left its segment, or lies outside (0, 1) (where the end
//! values hold), or is NaN, is located and interpolated by the scalar code
//! and takes its new segment.

use super::collocation::{Collocation, Segment};
use crate::model::{Lanes, Mask, LANES};

/// The held segments of every lane, with `C` channels of `D` collocated
/// values each.
#[derive(Clone, Copy, Debug)]
pub(super) struct LaneSegments<const C: usize> {
    /// Nodes at or below each lane's last located coordinate
    /// ([`Collocation::locate_from`]).
    below: [usize; LANES],
    /// Each lane's segment: its left node, right node and width.
    lower: Lanes,
    upper: Lanes,
    width: Lanes,
    /// Each channel's values at the segment's left and right nodes.
    left: [Lanes; C],
    right: [Lanes; C],
}

impl<const C: usize> LaneSegments<C> {
    /// No lane holds a segment.
    pub(super) fn new() -> Self {
        LaneSegments {
            below: [0; LANES],
            lower: Lanes([f64::INFINITY; LANES]),
            upper: Lanes([f64::NEG_INFINITY; LANES]),
            width: Lanes([1.0; LANES]),
            left: [Lanes([0.0; LANES]); C],
            right: [Lanes([0.0; LANES]); C],
        }
    }

    /// Lane `i` takes a new point: it holds no segment.
    #[inline(always)]
    pub(super) fn reset(&mut self, i: usize) {
        self.below[i] = 0;
        (self.lower.0[i], self.upper.0[i]) = (f64::INFINITY, f64::NEG_INFINITY);
    }

    /// The `C` channels at each lane's coordinate `u` (Eq. 19) in the
    /// lanes of `lanes`, zero in the others. Channel `c` of lane `i` is
    /// the `D` values from `(first + c)·D` of `point(i)`.
    #[inline(always)]
    pub(super) fn values<'a>(
        &mut self,
        collocation: &Collocation,
        u: Lanes,
        lanes: Mask,
        first: usize,
        point: impl Fn(usize) -> &'a [f64],
    ) -> [Lanes; C] {
        let weight = (u - self.lower) / self.width;
        let mut values = [Lanes::splat(0.0); C];
        for (c, value) in values.iter_mut().enumerate() {
            *value = self.left[c] + (self.right[c] - self.left[c]) * weight;
        }
        let held = self.holds(u);
        for i in 0..LANES {
            if !lanes[i] {
                values.iter_mut().for_each(|v| v.0[i] = 0.0);
            } else if !held[i] {
                self.locate(i, collocation, u.0[i], first, point(i), &mut values);
            }
        }
        values
    }

    /// Lanes whose `u` lies in their held segment, inside (0, 1).
    #[inline(always)]
    fn holds(&self, u: Lanes) -> Mask {
        std::array::from_fn(|i| {
            let u = u.0[i];
            (u > 0.0) & (u < 1.0) & (u >= self.lower.0[i]) & (u < self.upper.0[i])
        })
    }

    /// Lane `i` located and interpolated by the scalar code at `u`; it
    /// then holds that segment.
    #[inline(never)]
    fn locate(
        &mut self,
        i: usize,
        collocation: &Collocation,
        u: f64,
        first: usize,
        x: &[f64],
        values: &mut [Lanes; C],
    ) {
        let d = collocation.points();
        let segment: Segment<f64> = collocation.locate_from(&mut self.below[i], u);
        let s = segment.index;
        let nodes = collocation.nodes();
        (self.lower.0[i], self.upper.0[i]) = (nodes[s], nodes[s + 1]);
        self.width.0[i] = nodes[s + 1] - nodes[s];
        for c in 0..C {
            let channel = &x[(first + c) * d..(first + c + 1) * d];
            values[c].0[i] = segment.interpolate(channel);
            (self.left[c].0[i], self.right[c].0[i]) = (channel[s], channel[s + 1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Over coordinates that mostly creep forward, sometimes jump back or
    /// leave [0, 1], are NaN or sit exactly on a node, every lane's values
    /// equal the scalar [`Collocation::locate`] and
    /// [`Segment::interpolate`] to the bit, and lanes left out are zero.
    #[test]
    fn held_segments_interpolate_as_the_scalar_code() {
        let collocation = Collocation::new(7);
        let mut rng = ChaCha8Rng::seed_from_u64(19);
        let points: Vec<Vec<f64>> = (0..LANES)
            .map(|_| (0..4 * 7).map(|_| rng.random_range(-3.0..3.0)).collect())
            .collect();
        let mut segments = LaneSegments::<3>::new();
        let mut u = [0.0; LANES];
        let mut located = 0;
        for moment in 0..400 {
            for (i, u) in u.iter_mut().enumerate() {
                *u = match rng.random_range(0..40) {
                    0 => rng.random_range(-0.2..1.2),
                    1 => f64::NAN,
                    2 => collocation.nodes()[rng.random_range(0..7)],
                    3 if moment % 50 == 0 => -0.0,
                    _ if u.is_nan() || *u > 1.05 => 0.0,
                    _ => *u + rng.random_range(0.0..0.02) * (i + 1) as f64,
                };
            }
            let lanes: Mask = std::array::from_fn(|i| (moment + i) % 9 != 0);
            let before = segments.below;
            let values =
                segments.values(&collocation, Lanes(u), lanes, 1, |i| points[i].as_slice());
            located += usize::from(segments.below != before);
            for i in 0..LANES {
                let segment = collocation.locate(u[i]);
                for (c, v) in values.iter().enumerate() {
                    let expected = if lanes[i] {
                        segment.interpolate(&points[i][(1 + c) * 7..(2 + c) * 7])
                    } else {
                        0.0
                    };
                    assert_eq!(
                        v.0[i].to_bits(),
                        expected.to_bits(),
                        "moment {moment}, lane {i}, channel {c}, u = {}",
                        u[i]
                    );
                }
            }
        }
        assert!(located > 50, "only {located} moments moved a segment");
    }
}
