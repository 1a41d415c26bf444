//! Test problems with analytic Jacobians, and a central-difference check of
//! those Jacobians.

use nlp::{Evaluation, Linearization, Problem, Smooth};

/// Evaluation shared by the problems: objective from the terms, violation
/// the sum of positive constraint values.
fn evaluation_from<P: Smooth + ?Sized>(p: &P, x: &[f64]) -> Evaluation {
    let mut lin = Linearization::for_problem(p);
    p.linearize(x, &mut lin);
    Evaluation {
        objective: objective(p, &lin),
        violation: lin.constraints.iter().map(|c| c.max(0.0)).sum(),
    }
}

/// `max_k ‖g_k‖` of a linearisation.
pub fn objective<P: Smooth + ?Sized>(p: &P, lin: &Linearization) -> f64 {
    let mut start = 0;
    let mut best = f64::NEG_INFINITY;
    for &t in p.term_dims() {
        let norm = lin.terms[start..start + t]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        best = best.max(norm);
        start += t;
    }
    best
}

/// `max(0, max_i c_i)` and `J` at `x`, computed by the test itself.
pub fn violation_and_objective<P: Smooth + ?Sized>(p: &P, x: &[f64]) -> (f64, f64) {
    let mut lin = Linearization::for_problem(p);
    p.linearize(x, &mut lin);
    let v = lin.constraints.iter().fold(0.0_f64, |m, c| m.max(*c));
    (v, objective(p, &lin))
}

/// Hock–Schittkowski problem 71: minimise `x1 x4 (x1+x2+x3) + x3` subject to
/// `x1x2x3x4 ≥ 25`, `Σx² = 40` (two inequalities), `1 ≤ x ≤ 5`. The
/// objective is positive on the box, so it is one scalar term.
pub struct Hs71 {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Hs71 {
    pub const OPTIMUM: f64 = 17.014_017_3;
    pub const SOLUTION: [f64; 4] = [1.0, 4.742_999_4, 3.821_150_3, 1.379_408_2];
    pub const START: [f64; 4] = [1.0, 5.0, 5.0, 1.0];
    pub fn new() -> Self {
        Hs71 {
            lo: vec![1.0; 4],
            hi: vec![5.0; 4],
        }
    }
}

impl Problem for Hs71 {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lo,
            upper: &self.hi,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        evaluation_from(self, x)
    }
}

impl Smooth for Hs71 {
    fn term_dims(&self) -> &[usize] {
        &[1]
    }
    fn n_constraints(&self) -> usize {
        3
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        let [a, b, c, d] = [x[0], x[1], x[2], x[3]];
        let sum = a + b + c;
        out.terms[0] = a * d * sum + c;
        out.terms_jacobian
            .copy_from_slice(&[d * (2.0 * a + b + c), a * d, a * d + 1.0, a * sum]);
        let squares = a * a + b * b + c * c + d * d;
        out.constraints
            .copy_from_slice(&[25.0 - a * b * c * d, squares - 40.0, 40.0 - squares]);
        let product = [-b * c * d, -a * c * d, -a * b * d, -a * b * c];
        let grad = [2.0 * a, 2.0 * b, 2.0 * c, 2.0 * d];
        let jac = &mut out.constraints_jacobian;
        jac[..4].copy_from_slice(&product);
        jac[4..8].copy_from_slice(&grad);
        for (dst, g) in jac[8..].iter_mut().zip(grad) {
            *dst = -g;
        }
    }
}

/// A point in the plane minimising `max(‖x − a‖, ‖x − b‖)`, `a = (0, 0)`,
/// `b = (4, 0)`, on the box `[−10, 10]²`, with one constraint:
/// * [`MinimaxConstraint::Linear`]: `x1 + x2 ≤ 10`, inactive, so the answer
///   is the midpoint `(2, 0)` with value 2;
/// * [`MinimaxConstraint::OutsideDisc`]: `1 − ‖x − (2, 0)‖² ≤ 0`
///   (nonconvex), answer `(2, ±1)` with value `√5`.
pub struct Minimax {
    lo: Vec<f64>,
    hi: Vec<f64>,
    constraint: MinimaxConstraint,
}

#[derive(Clone, Copy, Debug)]
pub enum MinimaxConstraint {
    Linear,
    OutsideDisc,
}

impl Minimax {
    pub fn new(constraint: MinimaxConstraint) -> Self {
        Minimax {
            lo: vec![-10.0; 2],
            hi: vec![10.0; 2],
            constraint,
        }
    }
}

impl Problem for Minimax {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lo,
            upper: &self.hi,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        evaluation_from(self, x)
    }
}

impl Smooth for Minimax {
    fn term_dims(&self) -> &[usize] {
        &[2, 2]
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        out.terms.copy_from_slice(&[x[0], x[1], x[0] - 4.0, x[1]]);
        out.terms_jacobian
            .copy_from_slice(&[1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
        match self.constraint {
            MinimaxConstraint::Linear => {
                out.constraints[0] = x[0] + x[1] - 10.0;
                out.constraints_jacobian.copy_from_slice(&[1.0, 1.0]);
            }
            MinimaxConstraint::OutsideDisc => {
                let (u, v) = (x[0] - 2.0, x[1]);
                out.constraints[0] = 1.0 - u * u - v * v;
                out.constraints_jacobian
                    .copy_from_slice(&[-2.0 * u, -2.0 * v]);
            }
        }
    }
}

/// A nonconvex test bed on `[−2, 2]²`: the maximum of Rosenbrock's
/// residual norm `‖(10(x2 − x1²), 1 − x1)‖` and `‖(x1 + 1, x2 − 1)‖/2`,
/// subject to the nonconvex `0.5 − x1² − x2² ≤ 0` and
/// `sin(3 x1) + cos(3 x2) − 1.2 ≤ 0`.
pub struct Wavy {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Wavy {
    pub fn new() -> Self {
        Wavy {
            lo: vec![-2.0; 2],
            hi: vec![2.0; 2],
        }
    }
}

impl Problem for Wavy {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lo,
            upper: &self.hi,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        evaluation_from(self, x)
    }
}

impl Smooth for Wavy {
    fn term_dims(&self) -> &[usize] {
        &[2, 2]
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        let (a, b) = (x[0], x[1]);
        out.terms.copy_from_slice(&[
            10.0 * (b - a * a),
            1.0 - a,
            0.5 * (a + 1.0),
            0.5 * (b - 1.0),
        ]);
        out.terms_jacobian
            .copy_from_slice(&[-20.0 * a, 10.0, -1.0, 0.0, 0.5, 0.0, 0.0, 0.5]);
        out.constraints
            .copy_from_slice(&[0.5 - a * a - b * b, (3.0 * a).sin() + (3.0 * b).cos() - 1.2]);
        out.constraints_jacobian.copy_from_slice(&[
            -2.0 * a,
            -2.0 * b,
            3.0 * (3.0 * a).cos(),
            -3.0 * (3.0 * b).sin(),
        ]);
    }
}

/// Largest relative difference between the analytic Jacobians and central
/// differences at `x`.
pub fn jacobian_error<P: Smooth + ?Sized>(p: &P, x: &[f64]) -> f64 {
    let n = p.dim();
    let mut at = Linearization::for_problem(p);
    p.linearize(x, &mut at);
    let mut worst = 0.0_f64;
    for j in 0..n {
        let h = 1e-6 * (1.0 + x[j].abs());
        let (mut plus, mut minus) = (Linearization::for_problem(p), Linearization::for_problem(p));
        let mut xp = x.to_vec();
        xp[j] += h;
        p.linearize(&xp, &mut plus);
        xp[j] -= 2.0 * h;
        p.linearize(&xp, &mut minus);
        let pairs = [
            (&plus.terms, &minus.terms, &at.terms_jacobian),
            (
                &plus.constraints,
                &minus.constraints,
                &at.constraints_jacobian,
            ),
        ];
        for (fp, fm, jac) in pairs {
            for i in 0..fp.len() {
                let numeric = (fp[i] - fm[i]) / (2.0 * h);
                let analytic = jac[i * n + j];
                worst = worst.max((numeric - analytic).abs() / (1.0 + analytic.abs()));
            }
        }
    }
    worst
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
}

/// Minimise `|x − 3.7|` (the norm of one scalar term) on `[0, 10]`,
/// declaring the linearisation valid only on the unit cell around `x`:
/// `[⌈x⌉ − 1, ⌊x⌋ + 1]`. Records every linearised point.
pub struct Cells {
    lo: Vec<f64>,
    hi: Vec<f64>,
    pub visited: std::sync::Mutex<Vec<f64>>,
}

impl Cells {
    pub fn new() -> Self {
        Cells {
            lo: vec![0.0],
            hi: vec![10.0],
            visited: Default::default(),
        }
    }
    pub fn cell(x: f64) -> (f64, f64) {
        (x.ceil() - 1.0, x.floor() + 1.0)
    }
}

impl Problem for Cells {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lo,
            upper: &self.hi,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        evaluation_from(self, x)
    }
}

impl Smooth for Cells {
    fn term_dims(&self) -> &[usize] {
        &[1]
    }
    fn n_constraints(&self) -> usize {
        0
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        self.visited.lock().unwrap().push(x[0]);
        out.terms[0] = x[0] - 3.7;
        out.terms_jacobian[0] = 1.0;
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        let (lo, hi) = Cells::cell(x[0]);
        lower[0] = lo.max(self.lo[0]);
        upper[0] = hi.min(self.hi[0]);
    }
}

/// Minimise `|x³ − 8|` on `[−10, 10]` (optimum `x = 2`): from `x = 0.5`
/// the linear model asks for a step to the far bound, where the cubic
/// is a hundred times worse, so a wide first step is always rejected.
pub struct Cubic {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Cubic {
    pub fn new() -> Self {
        Cubic {
            lo: vec![-10.0],
            hi: vec![10.0],
        }
    }
}

impl Problem for Cubic {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lo,
            upper: &self.hi,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        evaluation_from(self, x)
    }
}

impl Smooth for Cubic {
    fn term_dims(&self) -> &[usize] {
        &[1]
    }
    fn n_constraints(&self) -> usize {
        0
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        out.terms[0] = x[0].powi(3) - 8.0;
        out.terms_jacobian[0] = 3.0 * x[0] * x[0];
    }
}
