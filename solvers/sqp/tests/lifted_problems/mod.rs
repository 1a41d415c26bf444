//! Test problems for the second-order solver, each written once, generic
//! over `num_dual::DualNum`, with exact Jacobians and Lagrangian Hessians
//! by automatic differentiation, and a central-difference check of both.

use nalgebra::{DMatrix, DVector};
use nlp::{
    Evaluation, HessianBlock, Lifted, Multipliers, Problem, RowValues, SparseModel, Triplets,
};
use num_dual::{hessian, Dual2DVec64, DualNum};

/// Values, gradients and Hessians of every row of `rows` at `z`.
fn second_order<F>(z: &[f64], rows: F) -> Vec<(f64, DVector<f64>, DMatrix<f64>)>
where
    F: Fn(&[Dual2DVec64]) -> Vec<Dual2DVec64>,
{
    hessian(
        |v: DVector<Dual2DVec64>| rows(v.as_slice()),
        &DVector::from_column_slice(z),
    )
}

/// `max_k ‖g_k‖` of stacked terms.
pub fn objective_of(terms: &[f64], dims: &[usize]) -> f64 {
    let mut start = 0;
    let mut best = f64::NEG_INFINITY;
    for &t in dims {
        let norm = terms[start..start + t]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        best = best.max(norm);
        start += t;
    }
    best
}

/// `(max(0, max_i c_i), J)` at `x`, computed from the problem's values.
pub fn violation_and_objective<P: Lifted + ?Sized>(p: &P, x: &[f64]) -> (f64, f64) {
    let mut rows = RowValues::default();
    p.values(x, &mut rows);
    let v = rows.inequalities.iter().fold(0.0_f64, |m, c| m.max(*c));
    (v, objective_of(&rows.terms, p.term_dims()))
}

fn evaluation_of<P: Lifted + ?Sized>(p: &P, x: &[f64]) -> Evaluation {
    let mut rows = RowValues::default();
    p.values(x, &mut rows);
    Evaluation {
        objective: objective_of(&rows.terms, p.term_dims()),
        violation: rows.inequalities.iter().map(|c| c.max(0.0)).sum(),
    }
}

/// A lifted problem whose model can be taken at any lifted point `z`
/// (`x` then `y`), on the lifting or not: what the derivative check needs.
pub trait AtColumns: Lifted {
    /// Number of lifted columns.
    fn columns(&self) -> usize;
    /// The lifted point of `x`: `x` followed by its auxiliary variables.
    fn lift(&self, x: &[f64]) -> Vec<f64>;
    /// The model at `z` (the `aux` field is `z`'s tail).
    fn model_at(&self, z: &[f64], multipliers: Option<&Multipliers>, out: &mut SparseModel);
}

/// A problem without auxiliary variables: terms and inequality rows.
pub trait Functions: Sync {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>);
}

/// A [`Functions`] on a box, as a [`Lifted`] problem with one dense
/// Hessian block.
pub struct Dense<F> {
    pub f: F,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub dims: Vec<usize>,
}

impl<F: Functions> Problem for Dense<F> {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lo,
            upper: &self.hi,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        evaluation_of(self, x)
    }
}

impl<F: Functions> Lifted for Dense<F> {
    fn term_dims(&self) -> &[usize] {
        &self.dims
    }
    fn model(&self, x: &[f64], multipliers: Option<&Multipliers>, out: &mut SparseModel) {
        self.model_at(x, multipliers, out);
    }
    fn values(&self, x: &[f64], out: &mut RowValues) {
        let (terms, inequalities) = self.f.rows(x);
        out.terms = terms;
        out.inequalities = inequalities;
    }
}

impl<F: Functions> AtColumns for Dense<F> {
    fn columns(&self) -> usize {
        self.lo.len()
    }
    fn lift(&self, x: &[f64]) -> Vec<f64> {
        x.to_vec()
    }
    fn model_at(&self, z: &[f64], multipliers: Option<&Multipliers>, out: &mut SparseModel) {
        let n = z.len();
        let n_terms: usize = self.dims.iter().sum();
        let rows = second_order(z, |v| {
            let (t, c) = self.f.rows(v);
            assert_eq!(t.len(), n_terms);
            t.into_iter().chain(c).collect()
        });
        *out = SparseModel::default();
        let mut weights = None;
        if let Some(m) = multipliers {
            if m.terms.len() == n_terms
                && m.equalities.is_empty()
                && m.inequalities.len() == rows.len() - n_terms
            {
                weights = Some(
                    m.terms
                        .iter()
                        .chain(&m.inequalities)
                        .copied()
                        .collect::<Vec<_>>(),
                );
            }
        }
        for (i, (value, gradient, _)) in rows.iter().enumerate() {
            let (values, jacobian, row) = if i < n_terms {
                (&mut out.terms, &mut out.terms_jacobian, i)
            } else {
                (
                    &mut out.inequalities,
                    &mut out.inequalities_jacobian,
                    i - n_terms,
                )
            };
            values.push(*value);
            for (j, &g) in gradient.iter().enumerate() {
                if g != 0.0 {
                    jacobian.push(row, j, g);
                }
            }
        }
        if let Some(w) = weights {
            let mut h = DMatrix::<f64>::zeros(n, n);
            for (wi, (_, _, hi)) in w.iter().zip(&rows) {
                h += hi * *wi;
            }
            out.hessian.push(HessianBlock {
                variables: (0..n).collect(),
                values: (0..n * n).map(|p| h[(p / n, p % n)]).collect(),
            });
        }
    }
}

/// Hock–Schittkowski 71, shifted by nothing (positive on the box):
/// `x1 x4 (x1+x2+x3) + x3`, `x1x2x3x4 ≥ 25`, `Σx² = 40`, `1 ≤ x ≤ 5`.
pub struct Hs71;

impl Hs71 {
    pub const OPTIMUM: f64 = 17.014_017_3;
    pub const SOLUTION: [f64; 4] = [1.0, 4.742_999_4, 3.821_150_3, 1.379_408_2];
    pub const START: [f64; 4] = [1.0, 5.0, 5.0, 1.0];
    pub fn problem() -> Dense<Hs71> {
        Dense {
            f: Hs71,
            lo: vec![1.0; 4],
            hi: vec![5.0; 4],
            dims: vec![1],
        }
    }
}

impl Functions for Hs71 {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let [a, b, c, d] = [x[0].clone(), x[1].clone(), x[2].clone(), x[3].clone()];
        let f = a.clone() * d.clone() * (a.clone() + b.clone() + c.clone()) + c.clone();
        let squares = x.iter().map(|v| v.clone() * v.clone()).sum::<T>();
        let product = a * b * c * d;
        (
            vec![f],
            vec![-product + 25.0, squares.clone() - 40.0, -squares + 40.0],
        )
    }
}

/// HS35: `9 − 8x1 − 6x2 − 4x3 + 2x1² + 2x2² + x3² + 2x1x2 + 2x1x3` (≥ 0
/// everywhere; shifted by 1), `x1 + x2 + 2x3 ≤ 3`, `0 ≤ x ≤ 3`.
/// `f* = 1/9` at `(4/3, 7/9, 4/9)`.
pub struct Hs35;

impl Hs35 {
    pub const SHIFT: f64 = 1.0;
    pub const SOLUTION: [f64; 3] = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0];
    pub const START: [f64; 3] = [0.5, 0.5, 0.5];
    pub fn problem() -> Dense<Hs35> {
        Dense {
            f: Hs35,
            lo: vec![0.0; 3],
            hi: vec![3.0; 3],
            dims: vec![1],
        }
    }
}

impl Functions for Hs35 {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let [a, b, c] = [x[0].clone(), x[1].clone(), x[2].clone()];
        let f = -a.clone() * 8.0 - b.clone() * 6.0 - c.clone() * 4.0
            + a.clone() * a.clone() * 2.0
            + b.clone() * b.clone() * 2.0
            + c.clone() * c.clone()
            + a.clone() * b.clone() * 2.0
            + a.clone() * c.clone() * 2.0
            + (9.0 + Self::SHIFT);
        (vec![f], vec![a + b + c * 2.0 - 3.0])
    }
}

/// HS6: `(1 − x1)²` subject to `10 (x2 − x1²) = 0` (two rows), on
/// `[−5, 5]²`; optimum `0` at `(1, 1)`. Two forms of the objective:
/// * smooth: the scalar term `(1 − x1)² + 1` (shifted to stay positive),
///   optimum `1`;
/// * norm: the term `1 − x1`, whose norm `|1 − x1|` is the square root of
///   the objective, optimum `0`, with a linear term and so no objective
///   curvature for the Hessian.
pub struct Hs6 {
    pub norm: bool,
}

impl Hs6 {
    pub const SOLUTION: [f64; 2] = [1.0, 1.0];
    pub const START: [f64; 2] = [-1.2, 1.0];
    pub fn problem(norm: bool) -> Dense<Hs6> {
        Dense {
            f: Hs6 { norm },
            lo: vec![-5.0; 2],
            hi: vec![5.0; 2],
            dims: vec![1],
        }
    }
}

impl Functions for Hs6 {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let e = (x[1].clone() - x[0].clone() * x[0].clone()) * 10.0;
        let r = -x[0].clone() + 1.0;
        let term = if self.norm { r } else { r.clone() * r + 1.0 };
        (vec![term], vec![e.clone(), -e])
    }
}

/// HS14: `(x1 − 2)² + (x2 − 1)²` as the norm of the 2-vector term
/// `(x1 − 2, x2 − 1)`, subject to `x1 − 2x2 + 1 = 0` (two rows) and
/// `x1²/4 + x2² − 1 ≤ 0`, on `[−5, 5]²`. `f* = 9 − 23√7/8` at
/// `((√7 − 1)/2, (√7 + 1)/4)`.
pub struct Hs14;

impl Hs14 {
    pub const START: [f64; 2] = [2.0, 2.0];
    pub fn solution() -> [f64; 2] {
        let s = 7f64.sqrt();
        [0.5 * (s - 1.0), 0.25 * (s + 1.0)]
    }
    pub fn optimum() -> f64 {
        (9.0 - 23.0 * 7f64.sqrt() / 8.0).sqrt()
    }
    pub fn problem() -> Dense<Hs14> {
        Dense {
            f: Hs14,
            lo: vec![-5.0; 2],
            hi: vec![5.0; 2],
            dims: vec![2],
        }
    }
}

impl Functions for Hs14 {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let [a, b] = [x[0].clone(), x[1].clone()];
        let e = a.clone() - b.clone() * 2.0 + 1.0;
        let ellipse = a.clone() * a.clone() * 0.25 + b.clone() * b.clone() - 1.0;
        (vec![a - 2.0, b - 1.0], vec![e.clone(), -e, ellipse])
    }
}

/// HS39: `−x1` (shifted by 11, positive on the box), subject to
/// `x2 − x1³ − x3² = 0` and `x1² − x2 − x4² = 0` (two rows each), on
/// `[−10, 10]⁴`. `f* = −1` at `(1, 1, 0, 0)`.
pub struct Hs39;

impl Hs39 {
    pub const SHIFT: f64 = 11.0;
    pub const SOLUTION: [f64; 4] = [1.0, 1.0, 0.0, 0.0];
    pub const START: [f64; 4] = [2.0, 2.0, 2.0, 2.0];
    pub fn problem() -> Dense<Hs39> {
        Dense {
            f: Hs39,
            lo: vec![-10.0; 4],
            hi: vec![10.0; 4],
            dims: vec![1],
        }
    }
}

impl Functions for Hs39 {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let [a, b, c, d] = [x[0].clone(), x[1].clone(), x[2].clone(), x[3].clone()];
        let e1 = b.clone() - a.clone().powi(3) - c.clone() * c;
        let e2 = a.clone() * a.clone() - b - d.clone() * d;
        (
            vec![-a + Self::SHIFT],
            vec![e1.clone(), -e1, e2.clone(), -e2],
        )
    }
}

/// HS43 (Rosen–Suzuki): `x1² + x2² + 2x3² + x4² − 5x1 − 5x2 − 21x3 + 7x4`
/// (shifted by 100, positive on the box) subject to three convex
/// quadratic inequalities, on `[−10, 10]⁴`. `f* = −44` at `(0, 1, 2, −1)`.
pub struct Hs43;

impl Hs43 {
    pub const SHIFT: f64 = 100.0;
    pub const SOLUTION: [f64; 4] = [0.0, 1.0, 2.0, -1.0];
    pub const START: [f64; 4] = [0.0, 0.0, 0.0, 0.0];
    pub fn problem() -> Dense<Hs43> {
        Dense {
            f: Hs43,
            lo: vec![-10.0; 4],
            hi: vec![10.0; 4],
            dims: vec![1],
        }
    }
}

impl Functions for Hs43 {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let [a, b, c, d] = [x[0].clone(), x[1].clone(), x[2].clone(), x[3].clone()];
        let sq = |v: &T| v.clone() * v.clone();
        let f = sq(&a) + sq(&b) + sq(&c) * 2.0 + sq(&d)
            - a.clone() * 5.0
            - b.clone() * 5.0
            - c.clone() * 21.0
            + d.clone() * 7.0
            + Self::SHIFT;
        // HS writes g_i(x) ≥ 0; the rows are −g_i ≤ 0.
        let g1 = -sq(&a) - sq(&b) - sq(&c) - sq(&d) - a.clone() + b.clone() - c.clone()
            + d.clone()
            + 8.0;
        let g2 = -sq(&a) - sq(&b) * 2.0 - sq(&c) - sq(&d) * 2.0 + a.clone() + d.clone() + 10.0;
        let g3 = -sq(&a) * 2.0 - sq(&b) - sq(&c) - a * 2.0 + b + d + 5.0;
        (vec![f], vec![-g1, -g2, -g3])
    }
}

/// Minimise `max(‖x − a‖, ‖x − b‖)` in space, `a = 0`, `b = (4, 0, 0)`,
/// subject to `x1 + x2 + x3 ≥ 5`, on `[−10, 10]³`. The optimum is
/// `(2, 1.5, 1.5)` with value `√8.5`, both terms active (KKT weights
/// 7/8 and 1/8 on the terms, multiplier `1.5/√8.5` on the constraint).
pub struct Minimax3;

impl Minimax3 {
    pub const SOLUTION: [f64; 3] = [2.0, 1.5, 1.5];
    pub fn optimum() -> f64 {
        8.5f64.sqrt()
    }
    pub fn problem() -> Dense<Minimax3> {
        Dense {
            f: Minimax3,
            lo: vec![-10.0; 3],
            hi: vec![10.0; 3],
            dims: vec![3, 3],
        }
    }
}

impl Functions for Minimax3 {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let terms = vec![
            x[0].clone(),
            x[1].clone(),
            x[2].clone(),
            x[0].clone() - 4.0,
            x[1].clone(),
            x[2].clone(),
        ];
        (
            terms,
            vec![-(x[0].clone() + x[1].clone() + x[2].clone()) + 5.0],
        )
    }
}

/// A pendulum `θ' = ω`, `ω' = u − sin θ` from rest at `θ = 0`, Euler
/// steps of `h = T/N`, with a control `u1` on the first half of the steps
/// and `u2` on the second (`|u| ≤ 2`). The objective is the single term
/// `(θ_N − 1, ω_N, ρ u1, ρ u2)`; the path rows are `ω_k − ω_max ≤ 0`,
/// `k = 1..N`.
///
/// Its condensed form (decision `u` only, states simulated inside the
/// rows) is the [`Functions`] impl; [`PendulumLifted`] is the lifted form
/// with the states as auxiliary variables and the Euler defects as
/// equality rows.
#[derive(Clone, Copy, Debug)]
pub struct Pendulum {
    pub steps: usize,
    pub h: f64,
    pub rho: f64,
    pub omega_max: f64,
}

impl Pendulum {
    pub fn new() -> Self {
        Pendulum {
            steps: 20,
            h: 0.1,
            rho: 0.1,
            omega_max: 0.8,
        }
    }
    pub fn condensed(self) -> Dense<Pendulum> {
        Dense {
            f: self,
            lo: vec![-2.0; 2],
            hi: vec![2.0; 2],
            dims: vec![4],
        }
    }
    pub fn lifted(self) -> PendulumLifted {
        PendulumLifted {
            p: self,
            lo: vec![-2.0; 2],
            hi: vec![2.0; 2],
            dims: vec![4],
        }
    }
    /// Control of step `k`.
    fn segment(&self, k: usize) -> usize {
        usize::from(2 * k >= self.steps)
    }
    /// One Euler step.
    fn step<T: DualNum<Primitive = f64>>(&self, s: &[T; 2], u: &T) -> [T; 2] {
        [
            s[0].clone() + s[1].clone() * self.h,
            s[1].clone() + (u.clone() - s[0].sin()) * self.h,
        ]
    }
    /// States `s_0..=s_N`.
    pub fn simulate<T: DualNum<Primitive = f64>>(&self, u: &[T]) -> Vec<[T; 2]> {
        let zero = T::from(0.0);
        let mut states = vec![[zero.clone(), zero]];
        for k in 0..self.steps {
            let next = self.step(&states[k], &u[self.segment(k)]);
            states.push(next);
        }
        states
    }
    fn terms<T: DualNum<Primitive = f64>>(&self, last: &[T; 2], u: &[T]) -> Vec<T> {
        vec![
            last[0].clone() - 1.0,
            last[1].clone(),
            u[0].clone() * self.rho,
            u[1].clone() * self.rho,
        ]
    }
}

impl Functions for Pendulum {
    fn rows<T: DualNum<Primitive = f64>>(&self, u: &[T]) -> (Vec<T>, Vec<T>) {
        let states = self.simulate(u);
        let path = states[1..]
            .iter()
            .map(|s| s[1].clone() - self.omega_max)
            .collect();
        (self.terms(&states[self.steps], u), path)
    }
}

/// The lifted pendulum: columns `u1, u2`, then `θ_k, ω_k` for `k = 1..N`;
/// equality rows `s_{k+1} − (s_k + h f(s_k, u)) = 0`, two per step; one
/// Hessian block per step over its own variables.
pub struct PendulumLifted {
    pub p: Pendulum,
    lo: Vec<f64>,
    hi: Vec<f64>,
    dims: Vec<usize>,
}

impl PendulumLifted {
    /// Column of `θ_k` (`k ≥ 1`); `ω_k` is the next one.
    fn theta(&self, k: usize) -> usize {
        2 + 2 * (k - 1)
    }
}

impl Problem for PendulumLifted {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lo,
            upper: &self.hi,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        evaluation_of(self, x)
    }
}

impl Lifted for PendulumLifted {
    fn term_dims(&self) -> &[usize] {
        &self.dims
    }
    fn model(&self, x: &[f64], multipliers: Option<&Multipliers>, out: &mut SparseModel) {
        self.model_at(&self.lift(x), multipliers, out);
    }
    fn values(&self, x: &[f64], out: &mut RowValues) {
        let (terms, inequalities) = self.p.rows(x);
        out.terms = terms;
        out.inequalities = inequalities;
    }
}

impl AtColumns for PendulumLifted {
    fn columns(&self) -> usize {
        2 + 2 * self.p.steps
    }
    fn lift(&self, x: &[f64]) -> Vec<f64> {
        let states = self.p.simulate(x);
        let mut z = x.to_vec();
        for s in &states[1..] {
            z.extend_from_slice(s);
        }
        z
    }
    fn model_at(&self, z: &[f64], multipliers: Option<&Multipliers>, out: &mut SparseModel) {
        let n = self.p.steps;
        *out = SparseModel::default();
        out.aux = z[2..].to_vec();
        let state = |k: usize| -> [f64; 2] {
            if k == 0 {
                [0.0, 0.0]
            } else {
                [z[self.theta(k)], z[self.theta(k) + 1]]
            }
        };
        let last = state(n);
        out.terms = self.p.terms(&last, &z[..2]);
        let t = &mut out.terms_jacobian;
        t.push(0, self.theta(n), 1.0);
        t.push(1, self.theta(n) + 1, 1.0);
        t.push(2, 0, self.p.rho);
        t.push(3, 1, self.p.rho);
        for k in 1..=n {
            out.inequalities
                .push(z[self.theta(k) + 1] - self.p.omega_max);
            out.inequalities_jacobian
                .push(k - 1, self.theta(k) + 1, 1.0);
        }
        let weights = multipliers.filter(|m| {
            m.terms.len() == 4 && m.equalities.len() == 2 * n && m.inequalities.len() == n
        });
        // The terms and the path rows are linear: only the defects curve.
        for k in 0..n {
            let (s, next) = (state(k), state(k + 1));
            let seg = self.p.segment(k);
            let local = [s[0], s[1], z[seg], next[0], next[1]];
            let cols: [Option<usize>; 5] = [
                (k > 0).then(|| self.theta(k)),
                (k > 0).then(|| self.theta(k) + 1),
                Some(seg),
                Some(self.theta(k + 1)),
                Some(self.theta(k + 1) + 1),
            ];
            let rows = second_order(&local, |v| {
                let stepped = self.p.step(&[v[0].clone(), v[1].clone()], &v[2]);
                vec![
                    v[3].clone() - stepped[0].clone(),
                    v[4].clone() - stepped[1].clone(),
                ]
            });
            let present: Vec<usize> = (0..5).filter(|&a| cols[a].is_some()).collect();
            let mut block = DMatrix::<f64>::zeros(5, 5);
            for (r, (value, gradient, h)) in rows.iter().enumerate() {
                out.equalities.push(*value);
                for &a in &present {
                    if gradient[a] != 0.0 {
                        out.equalities_jacobian
                            .push(2 * k + r, cols[a].unwrap(), gradient[a]);
                    }
                }
                if let Some(m) = weights {
                    block += h * m.equalities[2 * k + r];
                }
            }
            if weights.is_some() {
                out.hessian.push(HessianBlock {
                    variables: present.iter().map(|&a| cols[a].unwrap()).collect(),
                    values: present
                        .iter()
                        .flat_map(|&a| present.iter().map(move |&b| (a, b)))
                        .map(|(a, b)| block[(a, b)])
                        .collect(),
                });
            }
        }
    }
}

fn dense(t: &Triplets, rows: usize, columns: usize) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(rows, columns);
    for ((&r, &c), &v) in t.rows.iter().zip(&t.cols).zip(&t.values) {
        m[(r, c)] += v;
    }
    m
}

fn hessian_dense(blocks: &[HessianBlock], columns: usize) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(columns, columns);
    for b in blocks {
        let k = b.variables.len();
        for (a, &va) in b.variables.iter().enumerate() {
            for (c, &vc) in b.variables.iter().enumerate() {
                m[(va, vc)] += b.values[a * k + c];
            }
        }
    }
    m
}

/// All rows' values of a model, stacked: terms, equalities, inequalities.
fn stacked_values(m: &SparseModel) -> Vec<f64> {
    m.terms
        .iter()
        .chain(&m.equalities)
        .chain(&m.inequalities)
        .copied()
        .collect()
}

/// The stacked Jacobian of a model (terms, equalities, inequalities).
fn stacked_jacobian(m: &SparseModel, columns: usize) -> DMatrix<f64> {
    let (t, e, c) = (m.terms.len(), m.equalities.len(), m.inequalities.len());
    let mut j = DMatrix::zeros(t + e + c, columns);
    j.rows_mut(0, t)
        .copy_from(&dense(&m.terms_jacobian, t, columns));
    j.rows_mut(t, e)
        .copy_from(&dense(&m.equalities_jacobian, e, columns));
    j.rows_mut(t + e, c)
        .copy_from(&dense(&m.inequalities_jacobian, c, columns));
    j
}

/// Largest relative difference between the model's Jacobians and Hessian
/// (at the multipliers `m`) and central differences of its values and of
/// the Lagrangian's gradient, at the lifted point `z`.
pub fn derivative_error<P: AtColumns + ?Sized>(p: &P, z: &[f64], m: &Multipliers) -> f64 {
    let columns = p.columns();
    let mut at = SparseModel::default();
    p.model_at(z, Some(m), &mut at);
    assert_eq!(at.columns(p.dim()), columns, "aux length");
    assert!(!at.hessian.is_empty(), "the multipliers were not used");
    let weights = DVector::from_iterator(
        m.terms.len() + m.equalities.len() + m.inequalities.len(),
        m.terms
            .iter()
            .chain(&m.equalities)
            .chain(&m.inequalities)
            .copied(),
    );
    let jacobian = stacked_jacobian(&at, columns);
    let hess = hessian_dense(&at.hessian, columns);
    let mut worst = 0.0_f64;
    for j in 0..columns {
        let h = 1e-6 * (1.0 + z[j].abs());
        let probe = |delta: f64| {
            let mut zp = z.to_vec();
            zp[j] += delta;
            let mut model = SparseModel::default();
            p.model_at(&zp, None, &mut model);
            let gradient = stacked_jacobian(&model, columns).transpose() * &weights;
            (stacked_values(&model), gradient)
        };
        let ((fp, gp), (fm, gm)) = (probe(h), probe(-h));
        for i in 0..fp.len() {
            let numeric = (fp[i] - fm[i]) / (2.0 * h);
            let analytic = jacobian[(i, j)];
            worst = worst.max((numeric - analytic).abs() / (1.0 + analytic.abs()));
        }
        for i in 0..columns {
            let numeric = (gp[i] - gm[i]) / (2.0 * h);
            let analytic = hess[(i, j)];
            worst = worst.max((numeric - analytic).abs() / (1.0 + analytic.abs()));
        }
    }
    worst
}

/// Multipliers shaped like the rows of `p` at `z`, uniform in `[−1, 1]`
/// (the inequalities' in `[0, 1]`).
pub fn random_multipliers<P: AtColumns + ?Sized>(p: &P, z: &[f64], rng: &mut Rng) -> Multipliers {
    let mut model = SparseModel::default();
    p.model_at(z, None, &mut model);
    let mut draw = |n: usize, lo: f64| (0..n).map(|_| lo + (1.0 - lo) * rng.uniform()).collect();
    Multipliers {
        terms: draw(model.terms.len(), -1.0),
        equalities: draw(model.equalities.len(), -1.0),
        inequalities: draw(model.inequalities.len(), 0.0),
    }
}

/// Deterministic pseudo-random numbers in `[0, 1)` (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A point uniform in the box `[lo, hi]`.
    pub fn point(&mut self, lo: &[f64], hi: &[f64]) -> Vec<f64> {
        lo.iter()
            .zip(hi)
            .map(|(l, h)| l + (h - l) * self.uniform())
            .collect()
    }
}

/// Minimise `a` subject to `a ≥ φ(b)` on `[−10, 10]²`, `φ` convex and
/// piecewise linear in `|b − 5|` with kinks at 0, 1, 2, 3 and 4 (slopes
/// 0.5 to 2.5): every model is exact up to the next kink, where the
/// slope of the constraint drops, like phase 1's collocation by height.
/// The optimum is `(0, 5)`, objective term `a + 20`.
pub struct Kinked;

impl Kinked {
    pub const OPTIMUM: f64 = 20.0;
    pub const START: [f64; 2] = [10.0, -5.0];
    pub fn problem() -> Dense<Kinked> {
        Dense {
            f: Kinked,
            lo: vec![-10.0; 2],
            hi: vec![10.0; 2],
            dims: vec![1],
        }
    }
}

impl Functions for Kinked {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let offset = x[1].clone() - 5.0;
        let distance = if offset.re() < 0.0 { -offset } else { offset };
        let phi = (0..5)
            .map(|k| {
                let beyond = distance.clone() - k as f64;
                if beyond.re() > 0.0 {
                    beyond * 0.5
                } else {
                    T::zero()
                }
            })
            .sum::<T>();
        (vec![x[0].clone() + 20.0], vec![phi - x[0].clone()])
    }
}

/// A linear objective along a curved active row: `min x + 30` on the disc
/// `x² + y² ≤ 100` from its top, `(0, 10)`. Every step along the edge's
/// tangent leaves the disc by about its length squared (the Maratos
/// effect of an exact-penalty merit), as phase 1's steps along Eq. 7 do.
/// The optimum is `(−10, 0)`, objective 20.
pub struct Arc;

impl Arc {
    pub const OPTIMUM: f64 = 20.0;
    pub const SOLUTION: [f64; 2] = [-10.0, 0.0];
    pub const START: [f64; 2] = [0.0, 10.0];
    pub fn problem() -> Dense<Arc> {
        Dense {
            f: Arc,
            lo: vec![-20.0; 2],
            hi: vec![20.0; 2],
            dims: vec![1],
        }
    }
}

impl Functions for Arc {
    fn rows<T: DualNum<Primitive = f64>>(&self, x: &[T]) -> (Vec<T>, Vec<T>) {
        let (a, b) = (x[0].clone(), x[1].clone());
        let disc = a.clone() * a.clone() + b.clone() * b - 100.0;
        (vec![a + 30.0], vec![disc])
    }
}
