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
