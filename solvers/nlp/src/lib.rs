//! The small trait crate at the centre of the solvers.
//!
//! A problem is a box-bounded decision vector `x` with an objective and a
//! constraint violation. One trait per capability: [`Problem`] gives values
//! only (enough for a particle swarm), [`Smooth`] adds first derivatives in
//! the shape a sequential convex solver needs. Nothing here knows about
//! vehicles.

#![warn(missing_docs)]

mod counted;
mod error;
mod lifted;
mod observer;

pub use counted::Counted;
pub use error::Error;
pub use lifted::{HessianBlock, Lifted, Multipliers, RowValues, SparseModel, Triplets};
pub use observer::{History, NoObserver, Observer};

/// The value of a decision vector: what a derivative-free solver sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Objective to minimise (meaningful when `violation == 0`).
    pub objective: f64,
    /// Normalised distance from feasibility: `0` for a feasible point,
    /// positive otherwise. Problems choose the normalisation; it must not
    /// reward points merely for being short (see SPEC §6).
    pub violation: f64,
}

impl Evaluation {
    /// A point is feasible when its violation is exactly zero.
    pub fn is_feasible(&self) -> bool {
        self.violation <= 0.0
    }
}

/// The box `lower ≤ x ≤ upper` of a problem's decision variables, one
/// value per variable on each side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds<'a> {
    /// Lower bound of every variable.
    pub lower: &'a [f64],
    /// Upper bound of every variable.
    pub upper: &'a [f64],
}

/// A box-bounded minimisation problem evaluated by value: an implementor
/// writes its bounds and its evaluation, the rest has defaults.
///
/// `evaluate` takes `&self` and must be safe to call from many threads at
/// once: solvers score a population in parallel.
pub trait Problem: Sync {
    /// The box of the decision variables.
    fn bounds(&self) -> Bounds<'_>;
    /// Number of decision variables (the length of the bounds).
    fn dim(&self) -> usize {
        self.bounds().lower.len()
    }
    /// Lower bound of every variable (`dim()` values).
    fn lower(&self) -> &[f64] {
        self.bounds().lower
    }
    /// Upper bound of every variable (`dim()` values).
    fn upper(&self) -> &[f64] {
        self.bounds().upper
    }
    /// Objective and violation of `x` (`x.len() == dim()`, inside the box).
    fn evaluate(&self, x: &[f64]) -> Evaluation;
    /// [`Problem::evaluate`] for a caller that only needs to know whether
    /// the violation stays within `budget` (≥ 0): once it is sure to exceed
    /// it, an implementation may stop early and return a violation above
    /// `budget` that is a lower bound of the true one, with a meaningless
    /// objective. Within the budget, and by default, it is `evaluate`.
    fn evaluate_within(&self, x: &[f64], budget: f64) -> Evaluation {
        let _ = budget;
        self.evaluate(x)
    }
    /// [`Problem::evaluate_within`] of several points at once, so that a
    /// problem can simulate them side by side: `xs` holds `budgets.len()`
    /// points of `dim()` values one after another, and `out[i]` must be
    /// exactly `evaluate_within` of point `i` within `budgets[i]` (a
    /// budget of `∞` asks for `evaluate`), so that a solver's results do
    /// not depend on how it groups its points. The default evaluates them
    /// one by one.
    fn evaluate_many(&self, xs: &[f64], budgets: &[f64], out: &mut [Evaluation]) {
        let points = xs.chunks_exact(self.dim()).zip(budgets);
        for ((x, &budget), e) in points.zip(out) {
            *e = self.evaluate_within(x, budget);
        }
    }
}

/// First-order model of a problem whose objective is a maximum of
/// Euclidean norms, `J(x) = max_k ‖g_k(x)‖₂`, subject to `c(x) ≤ 0`.
///
/// That form covers a single scalar objective (one term of length 1 whose
/// value is positive) and the min–max distance objectives of strike
/// problems; a convex subproblem writes it in epigraph form with one
/// second-order cone per term.
pub trait Smooth: Problem {
    /// Length of every objective term `g_k`; their sum is the length of
    /// [`Linearization::terms`].
    fn term_dims(&self) -> &[usize];
    /// Number of constraint rows; fixed for the problem's lifetime, so that
    /// a solver can keep one sparsity pattern across iterations. Rows that
    /// do not apply at some `x` report `-1` with a zero gradient.
    fn n_constraints(&self) -> usize;
    /// Values and Jacobians of the terms and constraints at `x`.
    fn linearize(&self, x: &[f64], out: &mut Linearization);
    /// Box around `x` inside which the linearisation stays valid (the
    /// problem is smooth there), intersected with the global bounds.
    /// The default is the global box.
    fn smooth_region(&self, _x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(self.lower());
        upper.copy_from_slice(self.upper());
    }
}

/// Values and first derivatives at one point, dense and row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    /// Stacked objective terms `g_1(x), …, g_K(x)`.
    pub terms: Vec<f64>,
    /// Jacobian of `terms`, `terms.len() × n`, row-major.
    pub terms_jacobian: Vec<f64>,
    /// Constraint values, `≤ 0` is satisfied.
    pub constraints: Vec<f64>,
    /// Jacobian of `constraints`, `constraints.len() × n`, row-major.
    pub constraints_jacobian: Vec<f64>,
}

impl Linearization {
    /// Zeroed storage sized for `problem`.
    pub fn for_problem<P: Smooth + ?Sized>(problem: &P) -> Self {
        let n = problem.dim();
        let t: usize = problem.term_dims().iter().sum();
        let m = problem.n_constraints();
        Linearization {
            terms: vec![0.0; t],
            terms_jacobian: vec![0.0; t * n],
            constraints: vec![0.0; m],
            constraints_jacobian: vec![0.0; m * n],
        }
    }
}

/// How a solve ended. A solve that did not converge is data, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Status {
    /// The solver's convergence test passed.
    Converged,
    /// The iteration budget ran out (the normal end of a particle swarm).
    MaxIterations,
    /// No further progress could be made (trust region collapsed).
    Stalled,
    /// A convex subproblem could not be solved.
    SubproblemFailed,
}

impl Status {
    /// Short lower-case name used in reports.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::MaxIterations => "max_iterations",
            Status::Stalled => "stalled",
            Status::SubproblemFailed => "subproblem_failed",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The best point a solver found, with how it got there.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Best decision vector.
    pub x: Vec<f64>,
    /// Its evaluation.
    pub evaluation: Evaluation,
    /// How the solve ended.
    pub status: Status,
    /// Iterations performed.
    pub iterations: usize,
    /// Problem evaluations (forward simulations) performed.
    pub evaluations: usize,
}
