//! Four `f64` values side by side, one per particle, so that the swarm's
//! fitness can simulate four particles at once in structure-of-arrays
//! form and the compiler can vectorise across them (issue 12).
//!
//! [`Lanes`] implements [`Real`] lane by lane with exactly `f64`'s
//! arithmetic and its [`Real`] methods' choices (`abs`, `max`, `min`,
//! `sin_cos_small`), so the model's branch-free code (the RK4 step, the
//! constraint equations) runs on it unchanged and every lane's value is
//! the `f64` value to the bit. The model's *branches*, which read
//! [`Real::re`], must not see lanes: a caller decides them per lane
//! ([`Lanes::select`]); `re` is defined only for equal lanes.

use super::dynamics::Attitude;
use super::real::{Real, SMALL_ANGLE_RAD};
use super::vehicle::State;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Particles simulated at once.
pub const LANES: usize = 4;

/// One `f64` per particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes(pub [f64; LANES]);

/// One flag per particle.
pub type Mask = [bool; LANES];

impl Lanes {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(value: f64) -> Self {
        Lanes([value; LANES])
    }

    /// Lane `i` is `f(i)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let mut lanes = [0.0; LANES];
        for (i, v) in lanes.iter_mut().enumerate() {
            *v = f(i);
        }
        Lanes(lanes)
    }

    /// `f` of every lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Lanes::from_fn(|i| f(self.0[i]))
    }

    /// `f` of every pair of lanes.
    #[inline(always)]
    pub fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Lanes::from_fn(|i| f(self.0[i], other.0[i]))
    }

    /// `this` where `mask` is set, `other` elsewhere.
    #[inline(always)]
    pub fn select(mask: Mask, this: Self, other: Self) -> Self {
        Lanes::from_fn(|i| if mask[i] { this.0[i] } else { other.0[i] })
    }

    /// `f` of every lane, as flags.
    #[inline(always)]
    pub fn test(self, f: impl Fn(f64) -> bool) -> Mask {
        let mut mask = [false; LANES];
        for (m, &v) in mask.iter_mut().zip(&self.0) {
            *m = f(v);
        }
        mask
    }
}

macro_rules! lane_ops {
    ($($trait:ident $method:ident $op:tt),*) => {$(
        impl $trait for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $method(self, other: Lanes) -> Lanes {
                self.zip(other, |a, b| a $op b)
            }
        }
        impl $trait<f64> for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $method(self, other: f64) -> Lanes {
                self.map(|a| a $op other)
            }
        }
    )*};
}
lane_ops!(Add add +, Sub sub -, Mul mul *, Div div /);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        self.map(|a| -a)
    }
}

impl Real for Lanes {
    #[inline(always)]
    fn cst(value: f64) -> Self {
        Lanes::splat(value)
    }
    /// The common value of the lanes (checked in debug builds): a branch
    /// of the model taken on lanes that differ would be a bug.
    fn re(self) -> f64 {
        debug_assert!(
            self.0.iter().all(|v| v.to_bits() == self.0[0].to_bits()),
            "a branch of the model read lanes that differ: {self:?}"
        );
        self.0[0]
    }
    fn sin_cos(self) -> (Self, Self) {
        let pairs = self.0.map(f64::sin_cos);
        (
            Lanes::from_fn(|i| pairs[i].0),
            Lanes::from_fn(|i| pairs[i].1),
        )
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    /// `f64`'s polynomial in every lane, and the library in the lanes
    /// beyond [`SMALL_ANGLE_RAD`].
    #[inline(always)]
    fn sin_cos_small(self) -> (Self, Self) {
        let (mut sin, mut cos) = super::real::small_angle_sin_cos(self);
        if self.0.iter().any(|x| x.abs() > SMALL_ANGLE_RAD) {
            for i in (0..LANES).filter(|&i| self.0[i].abs() > SMALL_ANGLE_RAD) {
                (sin.0[i], cos.0[i]) = self.0[i].sin_cos();
            }
        }
        (sin, cos)
    }
    #[inline(always)]
    fn sin_cos_small_pair(a: Self, b: Self) -> ((Self, Self), (Self, Self)) {
        (a.sin_cos_small(), b.sin_cos_small())
    }
    #[inline(always)]
    fn if_nonpositive(self, then: Self, otherwise: Self) -> Self {
        Lanes::select(self.test(|v| v <= 0.0), then, otherwise)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(|a| if a < 0.0 { -a } else { a })
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, |a, b| if b > a { b } else { a })
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        self.zip(other, |a, b| if b < a { b } else { a })
    }
}

impl State<Lanes> {
    /// Lane `i` as a plain state.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> State<f64> {
        State {
            position: self.position.map(|p| p.0[i]),
            speed: self.speed.0[i],
            theta: self.theta.0[i],
            phi: self.phi.0[i],
        }
    }

    /// Puts `s` into lane `i`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, s: &State<f64>) {
        for k in 0..3 {
            self.position[k].0[i] = s.position[k];
        }
        (self.speed.0[i], self.theta.0[i], self.phi.0[i]) = (s.speed, s.theta, s.phi);
    }

    /// `this` in the lanes marked in `mask`, `other` elsewhere.
    #[inline(always)]
    pub fn select(mask: Mask, this: &Self, other: &Self) -> Self {
        let pick = |a: Lanes, b: Lanes| Lanes::select(mask, a, b);
        State {
            position: [
                pick(this.position[0], other.position[0]),
                pick(this.position[1], other.position[1]),
                pick(this.position[2], other.position[2]),
            ],
            speed: pick(this.speed, other.speed),
            theta: pick(this.theta, other.theta),
            phi: pick(this.phi, other.phi),
        }
    }
}

impl Attitude<Lanes> {
    /// Puts `a` into lane `i`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, a: &Attitude<f64>) {
        (self.sin_theta.0[i], self.cos_theta.0[i]) = (a.sin_theta, a.cos_theta);
        (self.sin_phi.0[i], self.cos_phi.0[i]) = (a.sin_phi, a.cos_phi);
    }

    /// `this` in the lanes marked in `mask`, `other` elsewhere.
    #[inline(always)]
    pub fn select(mask: Mask, this: &Self, other: &Self) -> Self {
        let pick = |a: Lanes, b: Lanes| Lanes::select(mask, a, b);
        Attitude {
            sin_theta: pick(this.sin_theta, other.sin_theta),
            cos_theta: pick(this.cos_theta, other.cos_theta),
            sin_phi: pick(this.sin_phi, other.sin_phi),
            cos_phi: pick(this.cos_phi, other.cos_phi),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every method, lane by lane, is `f64`'s to the bit, including the
    /// library's sines beyond the small-angle interval, NaNs and signed
    /// zeros.
    #[test]
    fn lanes_compute_what_f64_computes() {
        let values = [
            0.0,
            -0.0,
            0.01,
            -0.2,
            0.25,
            0.2500001,
            -0.3,
            1.7,
            -12.5,
            3e5,
            f64::NAN,
            -1e-300,
        ];
        let bits = |v: f64| v.to_bits();
        for a in values.chunks(LANES).map(|c| Lanes::from_fn(|i| c[i])) {
            for b in values.chunks(LANES).map(|c| Lanes::from_fn(|i| c[i])) {
                for i in 0..LANES {
                    let (x, y) = (a.0[i], b.0[i]);
                    assert_eq!(bits((a + b).0[i]), bits(x + y));
                    assert_eq!(bits((a - b).0[i]), bits(x - y));
                    assert_eq!(bits((a * b).0[i]), bits(x * y));
                    assert_eq!(bits((a / b).0[i]), bits(x / y));
                    assert_eq!(bits((a * 0.3).0[i]), bits(x * 0.3));
                    assert_eq!(bits(a.max(b).0[i]), bits(Real::max(x, y)));
                    assert_eq!(bits(a.min(b).0[i]), bits(Real::min(x, y)));
                    let chosen = a.if_nonpositive(b, -b).0[i];
                    assert_eq!(bits(chosen), bits(x.if_nonpositive(y, -y)));
                }
            }
            let (s, c) = a.sin_cos_small();
            let ((s2, c2), _) = Lanes::sin_cos_small_pair(a, a);
            for i in 0..LANES {
                let x = a.0[i];
                let (sx, cx) = x.sin_cos_small();
                assert_eq!((bits(s.0[i]), bits(c.0[i])), (bits(sx), bits(cx)), "{x}");
                assert_eq!((bits(s2.0[i]), bits(c2.0[i])), (bits(sx), bits(cx)));
                assert_eq!(bits(Real::abs(a).0[i]), bits(Real::abs(x)));
                assert_eq!(bits(Real::sqrt(a).0[i]), bits(x.sqrt()));
                assert_eq!(bits((-a).0[i]), bits(-x));
            }
        }
    }
}
