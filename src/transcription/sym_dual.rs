//! Second-order dual numbers over a fixed number of directions whose
//! Hessian is stored once per pair (upper triangle, packed): the scalar of
//! the lifted linearisation ([`super::lifted`]).
//!
//! num-dual's `Dual2SVec64<14>` keeps the full 14 × 14 Hessian, 211 values
//! a number; this one keeps 120, and each product forms each pair's
//! second derivative once. The formulas are num-dual's (the product,
//! quotient and chain rules), entry by entry, so a value, a gradient and an
//! upper-triangle Hessian entry are computed as num-dual computes them;
//! num-dual's lower triangle differs from its upper one in the last bits
//! (the two cross terms of a product are added in the other order), and
//! this type has no lower triangle. A number made by [`SymDual::cst`]
//! carries no derivatives and multiplies like an `f64`, as num-dual's
//! absent derivatives do. [`SymDual1`] is the same number without the
//! Hessian, for a model that needs no second derivatives.

use crate::model::Real;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number of directions.
pub const DIRECTIONS: usize = 14;
/// Packed upper-triangle entries of the Hessian.
const PAIRS: usize = DIRECTIONS * (DIRECTIONS + 1) / 2;

/// A value with its gradient and its packed symmetric Hessian of `N`
/// entries: [`PAIRS`] ([`SymDual2`]) or none ([`SymDual1`], the same
/// values and gradients, computed by the same formulas, without the
/// second derivatives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymDual<const N: usize> {
    re: f64,
    /// No derivatives (a constant): `gradient` and `hessian` are zero.
    constant: bool,
    gradient: [f64; DIRECTIONS],
    hessian: [f64; N],
}

/// Second-order: values, gradients and the packed Hessian.
pub type SymDual2 = SymDual<PAIRS>;
/// First-order: values and gradients, equal to [`SymDual2`]'s to the bit.
pub type SymDual1 = SymDual<0>;

/// The packed upper triangle with entry `k` = `entry(k, i, j)` (nothing
/// when `N` is 0).
fn pairs<const N: usize>(mut entry: impl FnMut(usize, usize, usize) -> f64) -> [f64; N] {
    let mut h = [0.0; N];
    if N == 0 {
        return h;
    }
    let mut k = 0;
    for i in 0..DIRECTIONS {
        for j in i..DIRECTIONS {
            h[k] = entry(k, i, j);
            k += 1;
        }
    }
    h
}

impl<const N: usize> SymDual<N> {
    /// A constant.
    pub fn cst(re: f64) -> Self {
        SymDual {
            re,
            constant: true,
            gradient: [0.0; DIRECTIONS],
            hessian: [0.0; N],
        }
    }

    /// The variable of direction `direction` at `re`.
    pub fn variable(re: f64, direction: usize) -> Self {
        let mut v = Self::cst(re);
        v.constant = false;
        v.gradient[direction] = 1.0;
        v
    }

    /// The first derivatives.
    pub fn gradient(&self) -> [f64; DIRECTIONS] {
        self.gradient
    }

    /// `out += weight · H`, `out` the full `DIRECTIONS × DIRECTIONS` Hessian
    /// row by row (both triangles).
    pub fn add_weighted_hessian(&self, weight: f64, out: &mut [f64]) {
        if N == 0 {
            return;
        }
        let mut k = 0;
        for i in 0..DIRECTIONS {
            for j in i..DIRECTIONS {
                let v = weight * self.hessian[k];
                out[i * DIRECTIONS + j] += v;
                if i != j {
                    out[j * DIRECTIONS + i] += v;
                }
                k += 1;
            }
        }
    }

    /// Every entry times `f` (num-dual's product with a scalar).
    fn scaled(mut self, f: f64) -> Self {
        self.re *= f;
        if !self.constant {
            self.gradient.iter_mut().for_each(|g| *g *= f);
            self.hessian.iter_mut().for_each(|h| *h *= f);
        }
        self
    }

    /// `self / b` for a constant `b`, by the quotient rule as num-dual
    /// applies it (through the reciprocal, unlike `self / b` for an `f64`).
    fn over_constant(mut self, b: f64) -> Self {
        let inv = b.recip();
        let inv2 = inv * inv;
        self.re *= inv;
        if !self.constant {
            self.gradient.iter_mut().for_each(|g| *g = *g * b * inv2);
            self.hessian.iter_mut().for_each(|h| *h *= inv);
        }
        self
    }

    /// `f(self)` from `f0 = f(re)`, `f1 = f'(re)`, `f2 = f''(re)`.
    fn chain(&self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut out = Self::cst(f0);
        if self.constant {
            return out;
        }
        out.constant = false;
        let g = &self.gradient;
        for (o, gi) in out.gradient.iter_mut().zip(g) {
            *o = gi * f1;
        }
        out.hessian = pairs(|k, i, j| self.hessian[k] * f1 + g[i] * g[j] * f2);
        out
    }
}

impl<const N: usize> Add for SymDual<N> {
    type Output = Self;
    fn add(self, other: Self) -> Self {
        match (self.constant, other.constant) {
            (_, true) => self + other.re,
            (true, false) => other + self.re,
            (false, false) => {
                let mut out = self;
                out.re += other.re;
                out.gradient
                    .iter_mut()
                    .zip(&other.gradient)
                    .for_each(|(a, b)| *a += b);
                out.hessian
                    .iter_mut()
                    .zip(&other.hessian)
                    .for_each(|(a, b)| *a += b);
                out
            }
        }
    }
}

impl<const N: usize> Neg for SymDual<N> {
    type Output = Self;
    fn neg(mut self) -> Self {
        self.re = -self.re;
        if !self.constant {
            self.gradient.iter_mut().for_each(|g| *g = -*g);
            self.hessian.iter_mut().for_each(|h| *h = -*h);
        }
        self
    }
}

impl<const N: usize> Sub for SymDual<N> {
    type Output = Self;
    fn sub(self, other: Self) -> Self {
        match (self.constant, other.constant) {
            (_, true) => self - other.re,
            (true, false) => {
                let mut out = -other;
                out.re = self.re - other.re;
                out
            }
            (false, false) => {
                let mut out = self;
                out.re -= other.re;
                out.gradient
                    .iter_mut()
                    .zip(&other.gradient)
                    .for_each(|(a, b)| *a -= b);
                out.hessian
                    .iter_mut()
                    .zip(&other.hessian)
                    .for_each(|(a, b)| *a -= b);
                out
            }
        }
    }
}

impl<const N: usize> Mul for SymDual<N> {
    type Output = Self;
    /// The product rule in num-dual's order: `b'' a + a' b' + b' a' + a'' b`.
    fn mul(self, other: Self) -> Self {
        match (self.constant, other.constant) {
            (_, true) => self.scaled(other.re),
            (true, false) => other.scaled(self.re),
            (false, false) => {
                let (a, b) = (&self, &other);
                let mut out = Self::cst(a.re * b.re);
                out.constant = false;
                for (o, (ga, gb)) in out
                    .gradient
                    .iter_mut()
                    .zip(a.gradient.iter().zip(&b.gradient))
                {
                    *o = gb * a.re + ga * b.re;
                }
                out.hessian = pairs(|k, i, j| {
                    b.hessian[k] * a.re
                        + a.gradient[i] * b.gradient[j]
                        + b.gradient[i] * a.gradient[j]
                        + a.hessian[k] * b.re
                });
                out
            }
        }
    }
}

impl<const N: usize> Div for SymDual<N> {
    type Output = Self;
    /// The quotient rule in num-dual's order.
    fn div(self, other: Self) -> Self {
        if other.constant {
            return self.over_constant(other.re);
        }
        let (a, b) = (&self, &other);
        let inv = b.re.recip();
        let inv2 = inv * inv;
        let mut out = Self::cst(a.re * inv);
        out.constant = false;
        for (o, (ga, gb)) in out
            .gradient
            .iter_mut()
            .zip(a.gradient.iter().zip(&b.gradient))
        {
            *o = (ga * b.re - gb * a.re) * inv2;
        }
        let curvature = 2.0 * a.re * inv2 * inv;
        out.hessian = pairs(|k, i, j| {
            a.hessian[k] * inv
                - (b.hessian[k] * a.re
                    + a.gradient[i] * b.gradient[j]
                    + b.gradient[i] * a.gradient[j])
                    * inv2
                + b.gradient[i] * b.gradient[j] * curvature
        });
        out
    }
}

impl<const N: usize> Add<f64> for SymDual<N> {
    type Output = Self;
    fn add(mut self, other: f64) -> Self {
        self.re += other;
        self
    }
}

impl<const N: usize> Sub<f64> for SymDual<N> {
    type Output = Self;
    fn sub(mut self, other: f64) -> Self {
        self.re -= other;
        self
    }
}

impl<const N: usize> Mul<f64> for SymDual<N> {
    type Output = Self;
    fn mul(self, other: f64) -> Self {
        self.scaled(other)
    }
}

impl<const N: usize> Div<f64> for SymDual<N> {
    type Output = Self;
    /// Every entry divided by `other`, as num-dual divides (not a product
    /// with the reciprocal).
    fn div(mut self, other: f64) -> Self {
        self.re /= other;
        if !self.constant {
            self.gradient.iter_mut().for_each(|g| *g /= other);
            self.hessian.iter_mut().for_each(|h| *h /= other);
        }
        self
    }
}

impl<const N: usize> Real for SymDual<N> {
    fn cst(value: f64) -> Self {
        SymDual::cst(value)
    }
    fn re(self) -> f64 {
        self.re
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c, -s), self.chain(c, -s, -c))
    }
    fn sqrt(self) -> Self {
        let rec = self.re.recip();
        let f0 = self.re.sqrt();
        let f1 = f0 * rec * 0.5;
        let f2 = -f1 * rec * 0.5;
        self.chain(f0, f1, f2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual2SVec64;

    type Reference = Dual2SVec64<DIRECTIONS>;

    /// Position of the pair `(i, j)`, `i ≤ j`, in the packed upper triangle
    /// (row by row: row `i` holds `(i, i..DIRECTIONS)`).
    fn pair(i: usize, j: usize) -> usize {
        debug_assert!(i <= j && j < DIRECTIONS);
        i * DIRECTIONS - i * (i + 1) / 2 + j
    }

    impl SymDual2 {
        /// `∂²/∂i∂j`.
        fn second(&self, i: usize, j: usize) -> f64 {
            self.hessian[pair(i.min(j), i.max(j))]
        }
    }
    crate::model::real::impl_real_for_dual!(Reference);

    /// An expression with every operation of [`Real`], constants mixed in,
    /// over the 14 inputs; the model's own code paths (division by
    /// constants, products with them, square roots, sines).
    fn expression<T: Real>(x: &[T]) -> T {
        let c = T::cst(1.7);
        let mut acc = x[0] * x[1] + c;
        for k in 0..DIRECTIONS {
            let a = x[k];
            let b = x[(k * 5 + 3) % DIRECTIONS];
            let (s, co) = (a * 0.3 + b).sin_cos();
            let q = (a * a + b * b + 1.0).sqrt();
            let r = (s - co * c) / q + a / T::cst(2.5) - (c - b) * 0.7;
            acc = acc * (r / 3.0 + 1.2) - r * q + (-b) / (acc * acc + 2.0).sqrt();
            acc = acc.max(acc * 0.5) + 0.1;
        }
        acc
    }

    fn inputs(seed: u64) -> [f64; DIRECTIONS] {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        std::array::from_fn(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
    }

    /// The inputs of seed `seed` as variables of their directions.
    fn variables<const N: usize>(seed: u64) -> Vec<SymDual<N>> {
        let x = inputs(seed);
        (0..DIRECTIONS)
            .map(|i| SymDual::variable(x[i], i))
            .collect()
    }

    /// Values, gradients and the upper triangle equal num-dual's to the
    /// bit (the same formulas in the same order); num-dual's lower triangle
    /// agrees to rounding.
    #[test]
    fn matches_num_dual_to_the_bit() {
        for seed in 0..20 {
            let x = inputs(seed);
            let ours: Vec<SymDual2> = variables(seed);
            let theirs: Vec<Reference> = (0..DIRECTIONS)
                .map(|i| Reference::from_re(x[i]).derivative(i))
                .collect();
            let (a, b) = (expression(&ours), expression(&theirs));
            assert_eq!(a.re(), b.re);
            let g =
                b.v1.unwrap_generic(nalgebra::U1, nalgebra::Const::<DIRECTIONS>);
            let h =
                b.v2.unwrap_generic(nalgebra::Const::<DIRECTIONS>, nalgebra::Const::<DIRECTIONS>);
            for i in 0..DIRECTIONS {
                assert_eq!(a.gradient()[i], g[i], "seed {seed}, gradient {i}");
                for j in i..DIRECTIONS {
                    assert_eq!(a.second(i, j), h[(i, j)], "seed {seed}, ({i}, {j})");
                    assert_eq!(a.second(j, i), a.second(i, j));
                    let scale = h[(i, j)].abs().max(1.0);
                    assert!((h[(j, i)] - h[(i, j)]).abs() <= 1e-12 * scale);
                }
            }
            assert!(a.re().is_finite() && (0..DIRECTIONS).any(|i| a.second(i, i) != 0.0));
        }
    }

    /// The first-order type computes the second-order type's values and
    /// gradients, to the bit.
    #[test]
    fn the_first_order_type_is_the_second_without_its_hessian() {
        for seed in 0..20 {
            let first: Vec<SymDual1> = variables(seed);
            let second: Vec<SymDual2> = variables(seed);
            let (a, b) = (expression(&first), expression(&second));
            assert_eq!(a.re(), b.re());
            assert_eq!(a.gradient(), b.gradient(), "seed {seed}");
            assert!(a.gradient().iter().all(|g| g.is_finite()));
            assert!(a.gradient().iter().any(|&g| g != 0.0));
        }
        let mut full = vec![1.0; DIRECTIONS * DIRECTIONS];
        let x = SymDual1::variable(3.0, 2);
        (x * x).add_weighted_hessian(0.5, &mut full);
        assert!(full.iter().all(|&v| v == 1.0), "no second derivatives");
    }

    #[test]
    fn constants_carry_no_derivatives() {
        let c = SymDual2::cst(2.0) * SymDual2::cst(3.0) / SymDual2::cst(4.0);
        assert_eq!(c, SymDual2::cst(1.5));
        let x = SymDual2::variable(3.0, 2);
        let y = SymDual2::cst(2.0) * x / SymDual2::cst(4.0) - SymDual2::cst(1.0);
        assert_eq!(y.re(), 0.5);
        assert_eq!(y.gradient()[2], 0.5);
        assert!((0..DIRECTIONS).all(|i| (0..DIRECTIONS).all(|j| y.second(i, j) == 0.0)));
        let z = x * x;
        assert_eq!((z.gradient()[2], z.second(2, 2)), (6.0, 2.0));
        let mut full = vec![1.0; DIRECTIONS * DIRECTIONS];
        (z * SymDual2::variable(1.0, 4)).add_weighted_hessian(0.5, &mut full);
        for (p, v) in full.iter().enumerate() {
            let expected = match (p / DIRECTIONS, p % DIRECTIONS) {
                (2, 2) => 1.0 + 0.5 * 2.0,
                (2, 4) | (4, 2) => 1.0 + 0.5 * 6.0,
                _ => 1.0,
            };
            assert_eq!(*v, expected, "entry {p}");
        }
        assert_eq!(pair(DIRECTIONS - 1, DIRECTIONS - 1), PAIRS - 1);
        assert_eq!(pair(1, 1), DIRECTIONS);
    }
}
