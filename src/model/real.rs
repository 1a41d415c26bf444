//! The scalar type the model is written in.
//!
//! The simulation and every constraint are generic over [`Real`] so that one
//! code path serves the value-only fitness of the swarm (`f64`) and, through
//! a forward-mode dual number, the exact Jacobians of the gradient-based
//! refinement. Branches (medium, crossing rule, which debris is nearest)
//! are decided on the real part.

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Arithmetic needed by the model: field operations, mixed operations with
/// `f64` constants, and the few elementary functions of Eq. 1 and the
/// constraints.
pub trait Real:
    Copy
    + Debug
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (zero derivative).
    fn cst(value: f64) -> Self;
    /// The value, without derivatives.
    fn re(self) -> f64;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// Square root.
    fn sqrt(self) -> Self;

    /// `(sin x, cos x)` of an angle that is usually small (an RK4
    /// half-step's turn, `|x| ≤ 0.1` rad in SPEC §7). The default is
    /// [`Real::sin_cos`], which keeps a dual number's derivatives those of
    /// the library functions; `f64` uses a polynomial where it is as
    /// accurate as the library.
    fn sin_cos_small(self) -> (Self, Self) {
        self.sin_cos()
    }

    /// [`Real::sin_cos_small`] of two angles at once (an RK4 step's pitch
    /// and yaw turns), so that `f64` can evaluate both in one pass.
    fn sin_cos_small_pair(a: Self, b: Self) -> ((Self, Self), (Self, Self)) {
        (a.sin_cos_small(), b.sin_cos_small())
    }

    /// `then` where `self ≤ 0`, `otherwise` elsewhere (NaN included),
    /// decided on the real part.
    fn if_nonpositive(self, then: Self, otherwise: Self) -> Self {
        if self.re() <= 0.0 {
            then
        } else {
            otherwise
        }
    }
    /// Absolute value (derivative sign taken from the real part).
    fn abs(self) -> Self {
        if self.re() < 0.0 {
            -self
        } else {
            self
        }
    }
    /// The larger of two values, by real part.
    fn max(self, other: Self) -> Self {
        if other.re() > self.re() {
            other
        } else {
            self
        }
    }
    /// The smaller of two values, by real part.
    fn min(self, other: Self) -> Self {
        if other.re() < self.re() {
            other
        } else {
            self
        }
    }
}

impl Real for f64 {
    fn cst(value: f64) -> Self {
        value
    }
    fn re(self) -> f64 {
        self
    }
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    /// [`small_angle_sin_cos`] for `|x| ≤ SMALL_ANGLE_RAD`, the library
    /// functions elsewhere.
    #[inline]
    fn sin_cos_small(self) -> (Self, Self) {
        if self.abs() > SMALL_ANGLE_RAD {
            return f64::sin_cos(self);
        }
        small_angle_sin_cos(self)
    }
    /// Both polynomials, one branch for the pair.
    #[inline(always)]
    fn sin_cos_small_pair(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
        if a.abs() > SMALL_ANGLE_RAD || b.abs() > SMALL_ANGLE_RAD {
            return (a.sin_cos_small(), b.sin_cos_small());
        }
        (small_angle_sin_cos(a), small_angle_sin_cos(b))
    }
}

/// Largest angle (rad) whose sine and cosine `f64::sin_cos_small` takes
/// from its polynomial.
pub const SMALL_ANGLE_RAD: f64 = 0.25;

/// `(−1)^k / (2k + 1)!`, k = 0..5: the sine's Taylor series divided by x,
/// in powers of x².
pub(super) const SIN_TAYLOR: [f64; 6] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
];

/// `(−1)^k / (2k)!`, k = 0..6: the cosine's Taylor series in powers of x².
pub(super) const COS_TAYLOR: [f64; 7] = [
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
];

/// `(sin x, cos x)` from their Taylor polynomials, the sine's to x¹¹ and
/// the cosine's to x¹², meant for `|x| ≤ SMALL_ANGLE_RAD`, where the first
/// omitted terms are below 1e-17 of the values and both agree with the
/// library to about an ulp. Each polynomial in x² is evaluated by
/// Estrin's scheme (pairs of terms combined by x⁴ and x⁸) rather than
/// Horner's: the two chains are three multiplications deep instead of six
/// and independent of each other, which takes a third off the RK4 step's
/// latency (the cosine was `√(1 − sin²)` before, a square root behind the
/// sine's chain). Generic so that [`Lanes`](super::Lanes) computes every
/// lane with exactly `f64`'s operations.
#[inline(always)]
pub(super) fn small_angle_sin_cos<T: Real>(x: T) -> (T, T) {
    let (s, c) = (&SIN_TAYLOR, &COS_TAYLOR);
    let y = x * x;
    let y2 = y * y;
    let y4 = y2 * y2;
    let pair = |lo: f64, hi: f64| y * hi + lo;
    let sin_over_x = pair(s[0], s[1]) + y2 * pair(s[2], s[3]) + y4 * pair(s[4], s[5]);
    let cos = pair(c[0], c[1]) + y2 * pair(c[2], c[3]) + y4 * (pair(c[4], c[5]) + y2 * c[6]);
    (x * sin_over_x, cos)
}

/// Implements [`Real`] for num-dual scalars (each has `from_re` and a
/// public real part `re`), so that every dual number the transcriptions
/// differentiate with runs the same model code.
macro_rules! impl_real_for_dual {
    ($($dual:ty),* $(,)?) => {$(
        impl $crate::model::Real for $dual {
            fn cst(value: f64) -> Self {
                <$dual>::from_re(value)
            }
            fn re(self) -> f64 {
                self.re
            }
            fn sin_cos(self) -> (Self, Self) {
                num_dual::DualNum::sin_cos(&self)
            }
            fn sqrt(self) -> Self {
                num_dual::DualNum::sqrt(&self)
            }
        }
    )*};
}
pub(crate) use impl_real_for_dual;

/// Euclidean norm of a 3-vector.
pub fn norm3<T: Real>(v: [T; 3]) -> T {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `a − b` for 3-vectors.
pub fn sub3<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomials agree with the library to within an ulp or so on
    /// the whole interval where they are used, and the library takes over
    /// beyond it.
    #[test]
    fn small_angle_sin_cos_matches_the_library() {
        let n = 100_000;
        for i in -n..=n {
            let x = SMALL_ANGLE_RAD * i as f64 / n as f64;
            let (s, c) = x.sin_cos_small();
            let (s0, c0) = f64::sin_cos(x);
            assert!((s - s0).abs() <= 2.0 * f64::EPSILON * s0.abs(), "sin {x}");
            assert!((c - c0).abs() <= 2.0 * f64::EPSILON, "cos {x}");
        }
        for x in [0.2500001, -0.3, 1.0, 100.0] {
            assert_eq!(x.sin_cos_small(), f64::sin_cos(x));
        }
        assert_eq!(0.0f64.sin_cos_small(), (0.0, 1.0));
        for (a, b) in [(0.01, -0.2), (0.3, 0.1), (-0.1, 2.0)] {
            assert_eq!(
                f64::sin_cos_small_pair(a, b),
                (a.sin_cos_small(), b.sin_cos_small())
            );
        }
    }
}
