//! Sequential convex programming (SCvx-style) refinement of a smooth
//! min–max problem, generic over [`nlp::Smooth`], with convex subproblems
//! solved by Clarabel.
//!
//! At an iterate `x` the solver linearises the problem and solves, for the
//! scaled step `z = d / S` (`S_j` the range of variable `j`):
//!
//! ```text
//! min  s + μ Σ σ_i + ½ Σ (h_j + w J₀) z_j²
//! s.t. ‖g_k(x) + G_k d‖₂ ≤ s              one second-order cone per term
//!      c(x) + C d ≤ σ,  σ ≥ 0              ℓ1 elastic constraints
//!      x + d ∈ bounds ∩ smooth_region(x),  |z_j| ≤ Δ
//! ```
//!
//! The quadratic term has two parts. `w J₀` is a small proximal weight
//! (relative to the start objective `J₀`) that keeps the subproblem strictly
//! convex. `h_j` is a damped diagonal quasi-Newton estimate of the curvature
//! of the term and constraint functions weighted by the subproblem's
//! multipliers — the curvature the cones do not already model — so that
//! solutions lying on a curved manifold (fewer active constraints than
//! variables) converge without trust-region collapse. See
//! [`Settings::quasi_newton`].
//!
//! A step is judged on the true problem, linearised at the trial point, by
//! the exact-penalty merit `φ(x) = J(x) + μ Σ max(c_i(x), 0)`: the ratio of
//! the actual to the predicted reduction (the predicted one from the
//! first-order model plus the quasi-Newton curvature, excluding the
//! proximal term) drives the SCvx trust-region update. μ grows when a
//! subproblem keeps a constraint violated although the trust region does not
//! bind, or when an infeasible point is stationary for the model.
//!
//! The returned point is the best point linearised, by a lexicographic rule
//! (violation beyond the feasibility tolerance, then objective), so a solve
//! never returns anything worse than its start.
//!
//! The Clarabel problem is built once per solve with a fixed sparsity
//! pattern (dense Jacobian blocks, zeros kept) and updated in place every
//! iteration; presolve is off so that Clarabel accepts the updates.

mod model;
mod outcome;
mod quasi_newton;
mod settings;
mod solver;
mod subproblem;

pub use outcome::{IterationRecord, Outcome};
pub use settings::Settings;
pub use solver::solve;
