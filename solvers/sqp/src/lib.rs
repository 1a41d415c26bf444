//! Sequential convex programming (SCvx-style) refinement of a smooth
//! min–max problem, generic over [`nlp::Smooth`], with convex subproblems
//! solved by Clarabel.
//!
//! # Subproblem
//!
//! At an iterate `x` the solver linearises the problem and solves, for the
//! scaled step `z = d / S` (`S_j` the bound range of variable `j`):
//!
//! ```text
//! min  s + μ Σ σ_i + ½ Σ (h_j + w J₀) z_j²
//! s.t. ‖g_k(x) + G_k d‖₂ ≤ s              one second-order cone per term
//!      c(x) + C d ≤ σ,  σ ≥ 0              ℓ1 elastic constraints
//!      x + d ∈ bounds ∩ smooth_region(x),  |z_j| ≤ Δ
//! ```
//!
//! The elastic slacks keep every subproblem feasible. The quadratic term
//! has two parts. `w J₀` is a small proximal weight (relative to the start
//! objective `J₀`) that keeps the subproblem strictly convex. `h_j` is a
//! damped diagonal quasi-Newton estimate of the curvature of the term and
//! constraint functions weighted by the subproblem's multipliers — the
//! curvature the cones do not already model — without which solutions on
//! a curved manifold (fewer active constraints than variables) are reached
//! only by shrinking the trust region, step by step. A diagonal keeps the
//! sparsity pattern fixed. See [`Settings::quasi_newton`].
//!
//! The Clarabel problem is built once per solve with a fixed sparsity
//! pattern (dense Jacobian blocks, zeros kept) and updated in place every
//! iteration; presolve is off so that Clarabel accepts the updates. Every
//! row block is normalised each iteration, so Clarabel sees entries of
//! order one whatever the units and the trust radius.
//!
//! # Globalisation
//!
//! A step is judged on the true problem, linearised at the trial point, by
//! the exact-penalty merit `φ(x) = J(x) + μ Σ max(c_i(x), 0)`: the ratio
//! `ρ` of the actual to the predicted reduction (predicted by the
//! first-order model plus the quasi-Newton curvature, not the proximal
//! term) drives the SCvx trust-region update — reject and shrink below
//! `ρ0`, shrink below `ρ1`, grow above `ρ2` when the step reached the
//! boundary. A rejected step first gets one second-order correction (the
//! subproblem re-solved with values shifted to the trial point), the cure
//! for the exact-penalty merit rejecting good steps near curved
//! constraints (the Maratos effect).
//!
//! μ only grows: by [`Settings::penalty_growth`] when a subproblem keeps a
//! constraint violated although the trust region does not bind (so the
//! penalty, not the step length, chose the violation; the second-order
//! solver also asks that the subproblem's multipliers sum to about μ, as
//! they do when its slack is priced at μ and not left by Clarabel's
//! tolerance), and when an infeasible point is stationary for the model.
//! A solve starting from a small μ therefore recovers; a very large μ
//! still converges, thanks to the correction step and to quasi-Newton
//! pairs being taken only from non-elastic steps, but slowly where
//! steps leave violations of 1e-5 (each then costs a rejection).
//!
//! # Termination and result
//!
//! [`nlp::Status::Converged`]: the trust region does not bind and the
//! predicted reduction or the step is below tolerance, at a point feasible
//! to [`Settings::feasibility_tolerance`]. [`nlp::Status::Stalled`]: the
//! trust radius fell below its minimum, or the violation is stationary at
//! the largest penalty; in [`solve_lifted`] also when the merit stopped
//! improving ([`Settings::stall_iterations`]) or an infeasible iterate's
//! violation stopped falling ([`Settings::infeasible_stall_iterations`]).
//! [`nlp::Status::SubproblemFailed`]: Clarabel failed
//! [`Settings::max_subproblem_failures`] times in a row.
//! [`nlp::Status::MaxIterations`] otherwise.
//!
//! The returned point is the best point linearised, by a lexicographic rule
//! (violation beyond the feasibility tolerance first, then objective), so a
//! solve never returns anything worse than its start.

#![warn(missing_docs)]

mod csc;
mod frame;
mod lifted_qp;
mod model;
mod outcome;
mod quasi_newton;
mod second_order;
mod settings;
mod solver;
mod subproblem;

pub use outcome::{IterationRecord, Outcome, Timing};
pub use second_order::solve_lifted;
pub use settings::{LinearSolver, Settings};
pub use solver::solve;
