//! Tuning of the refinement solver.

use nlp::{Error, Status};

/// The forcing factor of [`Settings::subproblem_tolerance_far`]: a
/// subproblem is solved a hundred times more finely than the relative
/// progress its predecessor predicted.
pub(crate) const INEXACT_FORCING: f64 = 0.01;

/// Settings of [`crate::solve`].
///
/// Step lengths are measured in *scaled* variables: variable `j` is divided
/// by its scale (the width of its bound box, or `max(1, |x0_j|)` when the box
/// is unbounded or degenerate), so a trust radius of `0.1` lets every variable
/// move by a tenth of its range.
///
/// With the `serde` feature the settings read from any serde format, every
/// field optional (its default) and unknown fields refused; check them
/// with [`Settings::validate`].
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Settings {
    /// Iterations (convex subproblems solved) before giving up. Default `50`.
    pub max_iterations: usize,
    /// Trust radius of the first subproblem (∞-norm, scaled variables).
    /// Default `0.1`.
    pub trust_radius_initial: f64,
    /// The solve stalls when the trust radius falls below this (scaled
    /// variables). Default `1e-8`.
    pub trust_radius_min: f64,
    /// Largest trust radius (scaled variables). Default `1.0`, the whole box.
    pub trust_radius_max: f64,
    /// Largest constraint value `max_i c_i(x)` counted as feasible, in
    /// constraint units. Default `1e-6`.
    pub feasibility_tolerance: f64,
    /// Stationarity test: converged when the predicted merit reduction is at
    /// most `optimality_tolerance · (1 + |J(x)|)` (objective units, so the
    /// test is relative for large objectives). Default `1e-9`.
    pub optimality_tolerance: f64,
    /// Sanity check of a stationarity claim made with quasi-Newton
    /// curvature `D`: `‖D z‖∞` is the Lagrangian gradient the curvature,
    /// not the constraints, holds back. If it exceeds
    /// `stationarity_tolerance · (1 + |J(x)|)` (objective units per scaled
    /// unit) the curvature is presumed wrong and reset instead. A loose
    /// check: accuracy comes from `optimality_tolerance`. Default `1e-4`.
    pub stationarity_tolerance: f64,
    /// Stationarity test: converged when the step's ∞-norm in scaled
    /// variables is at most this. Default `1e-9`.
    pub step_tolerance: f64,
    /// Initial exact-penalty weight μ of the merit `J + μ Σ max(c_i, 0)`, in
    /// objective units per constraint unit. The merit is exact once μ exceeds
    /// the largest Lagrange multiplier; a smaller value grows automatically
    /// (see the crate docs). Default `1e3`.
    pub penalty: f64,
    /// Upper limit of μ. Default `1e9`.
    pub penalty_max: f64,
    /// Factor applied to μ when the subproblem keeps a constraint violated
    /// although the trust region does not bind (for the second-order
    /// solver, with multipliers summing to about μ), and when an infeasible
    /// point is stationary (dimensionless, `≥ 1`). Default `10`.
    pub penalty_growth: f64,
    /// Proximal weight: the subproblem adds `½ w J₀ ‖z‖²` with `z` the scaled
    /// step and `J₀ = J(x0)` (or `1` if that is not positive), so `w` is
    /// dimensionless. It keeps the subproblem strictly convex. Default `1e-4`.
    pub proximal_weight: f64,
    /// Add a damped diagonal quasi-Newton estimate of the Lagrangian's
    /// curvature to the subproblem (see the crate docs). Default `true`.
    pub quasi_newton: bool,
    /// When a step is rejected, try one second-order correction (a second
    /// subproblem with values shifted to the trial point) before shrinking
    /// the trust region. Default `true`.
    pub second_order_correction: bool,
    /// Second-order solver: corrections tried in a row on one rejected
    /// step, each shifted to the last corrected trial point (IPOPT's
    /// repeated correction), while each lowers the trial's violation by at
    /// least 1 %. Default `1`.
    pub correction_rounds: usize,
    /// Second-order solver: a full step *accepted* with a merit ratio below
    /// this gets the second-order correction too, repeated up to
    /// `correction_rounds` while the corrected ratio stays below it; the
    /// corrected point replaces the step when its ratio is higher. (A step
    /// shortened by [`Settings::backtracking_steps`] keeps its length.)
    /// Along a curved active row whose curvature the model lacks, each
    /// step leaves a violation of the order of its square (the Maratos
    /// effect): accepted at a ratio of about 0.5, the trust radius never
    /// grows, and the refinement crawls. `0` corrects rejected steps only.
    /// Default `0` (the harness gives phase 1 its own value; README,
    /// "Correcting accepted steps").
    pub correction_below_ratio: f64,
    /// Second-order solver: a rejected full step whose merit ratio is
    /// below this gets no second-order correction (it is halved, or the
    /// trust region shrinks, as without one). The correction removes the
    /// second-order error of the rows' linearisation; a trial whose merit
    /// rose thousands of times the predicted gain is far beyond that
    /// error, and its corrections seldom pass. Default `-∞` (every
    /// rejected step corrected; the harness gives phase 1 its own value;
    /// README, "Corrections only where they can pass").
    pub correction_ratio_floor: f64,
    /// Second-order solver: a correction subproblem, which differs from its
    /// step's only in its values (Clarabel's right-hand side), reuses that
    /// step's Clarabel solver and rows instead of a new set-up and row
    /// screen; rows its step breaks are screened in as usual. Default
    /// `true` (README, "A correction on the step's solver").
    pub correction_keeps_solver: bool,
    /// Second-order solver: an iteration's subproblem refills the last
    /// iteration's Clarabel solver (`update_P`, `update_A`, `update_q`,
    /// `update_b`) when its rows, sparsity and penalty are the same,
    /// keeping that solver's ordering, symbolic factorisation and
    /// equilibration instead of a new set-up; a screen whose rows the last
    /// subproblem kept, with few more, takes its rows. The step is the
    /// same to Clarabel's tolerance, but where a subproblem's multipliers
    /// are not unique the stale equilibration picks others, and the path
    /// changes. Default `false`; phase 1 of the benchmark takes `true`
    /// from `sqp.phase1_subproblem_reuse` (README, "The last iteration's
    /// Clarabel solver, refilled").
    pub subproblem_reuse: bool,
    /// Second-order solver: before its first step, solve the subproblem
    /// once on the start's model without curvature (no multipliers are
    /// known there) and model the start again with that subproblem's
    /// multipliers, so that the first step, like every later one, sees the
    /// Lagrangian's Hessian. Without it the first step is first-order: it
    /// runs to the trust box's corner and is often rejected. Default `false`
    /// (README, "Settings of the refinement": not faster).
    pub start_multipliers: bool,
    /// Steps with merit ratio `ρ = actual / predicted` below this are
    /// rejected (SCvx ρ0, dimensionless). Default `1e-4`.
    pub ratio_reject: f64,
    /// Accepted steps with `ρ` below this shrink the trust region (ρ1).
    /// Default `0.25`.
    pub ratio_shrink: f64,
    /// Steps with `ρ` above this that reach the trust-region boundary grow it
    /// (ρ2). Default `0.75`.
    pub ratio_grow: f64,
    /// Factor in `(0, 1)` applied to the trust radius when it shrinks.
    /// Default `0.5`.
    pub shrink_factor: f64,
    /// Factor `≥ 1` applied to the trust radius when it grows. Default `2`.
    pub grow_factor: f64,
    /// Second-order solver: accepted steps needed after a rejected step (or
    /// a failed subproblem) before the trust radius may grow again. At 0
    /// the radius grows on the first success, and a problem whose model is
    /// exact up to a kink just beyond the radius alternates: accepted at r,
    /// grown to 2r, rejected, shrunk to r. Default `0`.
    pub regrow_delay: usize,
    /// Second-order solver: a step still rejected after its second-order
    /// correction (before it, with [`Settings::halvings_first`]) is tried
    /// again shortened by `shrink_factor`, up to this
    /// many times, each judged by value against its own model prediction
    /// (no further subproblem); the first that passes the ratio test is
    /// accepted and the radius shrinks to its length. It saves a subproblem
    /// where the model is exact up to a kink just inside the radius (phase
    /// 1's collocation by height and its crossing rule). `0` rejects at
    /// once. Default `2`.
    pub backtracking_steps: usize,
    /// Second-order solver: once a shortened copy passes, the length
    /// between it and the longer copy that failed is bisected this many
    /// times, each point judged by value, and the longest that passes is
    /// taken: where the model is exact up to a kink, the step then ends
    /// near the kink instead of half-way to it. Default `0`.
    pub backtracking_bisections: usize,
    /// Second-order solver: after a rejection whose shortened copies were
    /// all rejected too, the trust radius shrinks below the shortest copy
    /// judged (`shrink_factor` times its length) instead of below the full
    /// step: the model is already known to fail at that length, and
    /// halving from the full step would solve subproblems for steps about
    /// as long as the copies. Default `false` (README, "Settings of the
    /// refinement", "Shrinking past the halvings": fewer iterations, but
    /// a longer tf1 on static and a slower whole method on moving-known).
    pub shrink_past_backtracks: bool,
    /// Second-order solver: a rejected step is first tried shortened (the
    /// `backtracking_steps` halvings, judged by value), and only when
    /// every halving fails is it corrected, which costs a subproblem.
    /// Default `false`: the correction comes first (the harness turns it on
    /// for phase 1, where it was measured faster).
    pub halvings_first: bool,
    /// Second-order solver: every inequality row of a subproblem is
    /// tightened by this (constraint units), so that a step aims this far
    /// inside each linearised row. A curved row's second-order error up to
    /// the margin then leaves the trial point feasible instead of a few
    /// 10⁻⁶ over its bound, which the exact penalty rejects. Rows keep
    /// their true bound in the merit and in every verdict. Default `0`.
    pub row_margin: f64,
    /// Consecutive failed Clarabel solves before the solve ends with
    /// [`nlp::Status::SubproblemFailed`]. Default `3`.
    pub max_subproblem_failures: usize,
    /// Clarabel's iteration limit per subproblem. Default `200`.
    pub subproblem_max_iterations: u32,
    /// Clarabel's gap and feasibility tolerances (its `tol_gap_abs`,
    /// `tol_gap_rel`, `tol_feas`; dimensionless, on data the solver
    /// normalises). Default `1e-9`.
    pub subproblem_tolerance: f64,
    /// Inexact subproblems far from a solution ([`crate::solve_lifted`]):
    /// above `subproblem_tolerance`, each iteration's subproblem is solved
    /// to `clamp(0.01 · p / (1 + |J|), subproblem_tolerance, this)`, `p`
    /// the previous iteration's predicted merit reduction, so
    /// that Clarabel's accuracy follows the progress still to be made (an
    /// inexact Newton forcing term); once a step looks stationary at a
    /// looser tolerance, it and every later subproblem are solved at
    /// `subproblem_tolerance`. At or below `subproblem_tolerance`, every
    /// subproblem is solved to that. Default `0` (off): on Hock–Schittkowski
    /// problems it saves few Clarabel iterations or none (HS71 460 against
    /// 525, HS35 46 against 40); the benchmark turns it on where it
    /// measured faster (its README, "Inexact subproblems").
    pub subproblem_tolerance_far: f64,
    /// Threads Clarabel may use (`0` lets it choose). Default `1`: solves
    /// usually run side by side.
    pub subproblem_threads: u32,
    /// [`crate::solve_lifted`] ends as [`nlp::Status::Stalled`] when the
    /// iterate's exact-penalty merit improved by less than `stall_tolerance
    /// · (1 + |J|)` over this many iterations (a crawl along kinks or curved
    /// constraints that the trust region cannot speed up). `0` turns the
    /// test off. Default `10` (measured over 30 seeds of static and
    /// moving-known: phase 1 ends 2.2× sooner, its median tf1 within 1 ms
    /// of the former 30 iterations and `1e-4`).
    pub stall_iterations: usize,
    /// Relative improvement of the stall test (dimensionless). Default `1e-3`.
    pub stall_tolerance: f64,
    /// [`crate::solve_lifted`] also ends as [`nlp::Status::Stalled`] when
    /// the iterate stayed infeasible over this many iterations and its
    /// largest violation fell by less than `infeasible_stall_fraction` of
    /// itself over them: a start the penalty cannot pull onto the
    /// constraints, which the merit test above lets crawl (its tolerance
    /// is relative to J, and μ times a slowly falling violation passes it).
    /// `0` turns the test off. Default `0`.
    pub infeasible_stall_iterations: usize,
    /// Relative fall of the violation that test asks for (in `[0, 1]`).
    /// Default `0.01`.
    pub infeasible_stall_fraction: f64,
    /// [`crate::solve_lifted`] gives Clarabel only the inequality rows near
    /// their bound, checks the others against the step and solves again
    /// with any it breaks: the same step from a smaller subproblem.
    /// Default `true` (measured on static, 30 seeds: the phase-2
    /// refinement 2.7× faster, Clarabel's interior-point iterations
    /// 23 → 14 per subproblem).
    pub screen_rows: bool,
    /// Clarabel's iterative refinement of each linear solve. Default
    /// `false` (measured on static, 30 seeds: no difference beyond the
    /// run-to-run noise in phase 2; phase 1 ~20% faster without it).
    pub subproblem_iterative_refinement: bool,
    /// Clarabel's sparse LDLᵀ factorisation. Default `faer`.
    pub subproblem_linear_solver: LinearSolver,
    /// Clarabel's Ruiz equilibration of each subproblem [`crate::solve_lifted`]
    /// builds. Default `true` (measured on static, 30 seeds: off, the
    /// phase-2 refinement 1.6× slower with one seed off the bound).
    pub subproblem_equilibration: bool,
    /// Clarabel's presolve (dropping rows with infinite bounds) of the
    /// same. Default `true` (measured: off, the same iterates).
    pub subproblem_presolve: bool,
    /// [`crate::solve_lifted`] ends, [`nlp::Status::Converged`], as soon
    /// as its best point is feasible (within `feasibility_tolerance`) with
    /// an objective at or below this: for a caller that knows a lower
    /// bound of the objective, plus the distance from it that it accepts.
    /// Default `None`.
    pub objective_target: Option<f64>,
}

/// Clarabel's direct linear solver (its `direct_solve_method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum LinearSolver {
    /// faer's supernodal sparse LDLᵀ.
    #[default]
    Faer,
    /// QDLDL, Clarabel's built-in simplicial LDLᵀ.
    Qdldl,
}

impl LinearSolver {
    /// Clarabel's name of the method.
    pub(crate) fn clarabel_name(self) -> &'static str {
        match self {
            LinearSolver::Faer => "faer",
            LinearSolver::Qdldl => "qdldl",
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: 50,
            trust_radius_initial: 0.1,
            trust_radius_min: 1e-8,
            trust_radius_max: 1.0,
            feasibility_tolerance: 1e-6,
            optimality_tolerance: 1e-9,
            step_tolerance: 1e-9,
            stationarity_tolerance: 1e-4,
            penalty: 1e3,
            penalty_max: 1e9,
            penalty_growth: 10.0,
            proximal_weight: 1e-4,
            quasi_newton: true,
            second_order_correction: true,
            correction_rounds: 1,
            correction_below_ratio: 0.0,
            correction_ratio_floor: f64::NEG_INFINITY,
            start_multipliers: false,
            ratio_reject: 1e-4,
            ratio_shrink: 0.25,
            ratio_grow: 0.75,
            shrink_factor: 0.5,
            grow_factor: 2.0,
            regrow_delay: 0,
            backtracking_steps: 2,
            backtracking_bisections: 0,
            shrink_past_backtracks: false,
            halvings_first: false,
            correction_keeps_solver: true,
            subproblem_reuse: false,
            row_margin: 0.0,
            max_subproblem_failures: 3,
            subproblem_max_iterations: 200,
            subproblem_tolerance: 1e-9,
            subproblem_tolerance_far: 0.0,
            subproblem_threads: 1,
            stall_iterations: 10,
            stall_tolerance: 1e-3,
            infeasible_stall_iterations: 0,
            infeasible_stall_fraction: 0.01,
            screen_rows: true,
            subproblem_iterative_refinement: false,
            subproblem_equilibration: true,
            subproblem_presolve: true,
            objective_target: None,
            subproblem_linear_solver: LinearSolver::Faer,
        }
    }
}

fn invalid(name: &'static str, reason: &str) -> Error {
    Error::InvalidSetting {
        name,
        reason: reason.to_string(),
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            name,
            &format!("must be finite and > 0, got {value}"),
        ))
    }
}

impl Settings {
    /// The SCvx trust-region rule of both solvers: reject and shrink below
    /// the step actually taken (so the next step differs), shrink, grow
    /// when `may_grow` (the step reached the boundary, and for the
    /// second-order solver `regrow_delay` has passed), capped at the
    /// maximum.
    pub(crate) fn next_radius(&self, radius: f64, ratio: f64, taken: f64, may_grow: bool) -> f64 {
        let next = if ratio < self.ratio_reject {
            self.shrink_factor * radius.min(taken)
        } else if ratio < self.ratio_shrink {
            self.shrink_factor * radius
        } else if ratio > self.ratio_grow && may_grow {
            self.grow_factor * radius
        } else {
            radius
        };
        next.min(self.trust_radius_max)
    }

    /// Merit ratio below which a step gets a second-order correction:
    /// every rejected step, and accepted ones below
    /// [`Settings::correction_below_ratio`].
    pub(crate) fn correction_ratio(&self) -> f64 {
        self.ratio_reject.max(self.correction_below_ratio)
    }

    /// A failed Clarabel solve: the trust radius shrinks, and the solve
    /// ends after `max_subproblem_failures` failures or below the minimum
    /// radius. Returns the new radius and the end, if any.
    pub(crate) fn after_failure(&self, failures: usize, radius: f64) -> (f64, Option<Status>) {
        let radius = radius * self.shrink_factor;
        let end = if failures >= self.max_subproblem_failures {
            Some(Status::SubproblemFailed)
        } else {
            (radius < self.trust_radius_min).then_some(Status::Stalled)
        };
        (radius, end)
    }

    /// The model predicts no progress: converged if the point is feasible;
    /// otherwise the penalty rises, or the solve stalls at its limit (a
    /// stationary point of the violation).
    pub(crate) fn after_stationary(&self, max_violation: f64, penalty: &mut f64) -> Option<Status> {
        if max_violation <= self.feasibility_tolerance {
            Some(Status::Converged)
        } else if *penalty < self.penalty_max {
            *penalty = (*penalty * self.penalty_growth).min(self.penalty_max);
            None
        } else {
            Some(Status::Stalled)
        }
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), Error> {
        self.validate_trust_region()?;
        positive("feasibility_tolerance", self.feasibility_tolerance)?;
        positive("optimality_tolerance", self.optimality_tolerance)?;
        positive("step_tolerance", self.step_tolerance)?;
        positive("stationarity_tolerance", self.stationarity_tolerance)?;
        self.validate_penalty()?;
        if !(self.proximal_weight.is_finite() && self.proximal_weight >= 0.0) {
            return Err(invalid("proximal_weight", "must be finite and >= 0"));
        }
        if !(self.row_margin.is_finite() && self.row_margin >= 0.0) {
            return Err(invalid("row_margin", "must be finite and >= 0"));
        }
        self.validate_ratios()?;
        if self.objective_target.is_some_and(f64::is_nan) {
            return Err(invalid("objective_target", "must not be NaN"));
        }
        self.validate_subproblem()
    }

    fn validate_trust_region(&self) -> Result<(), Error> {
        positive("trust_radius_min", self.trust_radius_min)?;
        positive("trust_radius_initial", self.trust_radius_initial)?;
        positive("trust_radius_max", self.trust_radius_max)?;
        if self.trust_radius_initial < self.trust_radius_min {
            return Err(invalid(
                "trust_radius_initial",
                "must be >= trust_radius_min",
            ));
        }
        if self.trust_radius_initial > self.trust_radius_max {
            return Err(invalid(
                "trust_radius_initial",
                "must be <= trust_radius_max",
            ));
        }
        Ok(())
    }

    fn validate_penalty(&self) -> Result<(), Error> {
        positive("penalty", self.penalty)?;
        positive("penalty_max", self.penalty_max)?;
        if self.penalty_max < self.penalty {
            return Err(invalid("penalty_max", "must be >= penalty"));
        }
        if !(self.penalty_growth.is_finite() && self.penalty_growth >= 1.0) {
            return Err(invalid("penalty_growth", "must be finite and >= 1"));
        }
        Ok(())
    }

    fn validate_ratios(&self) -> Result<(), Error> {
        let ordered = 0.0 <= self.ratio_reject
            && self.ratio_reject <= self.ratio_shrink
            && self.ratio_shrink <= self.ratio_grow
            && self.ratio_grow < 1.0;
        if !ordered {
            return Err(invalid(
                "ratio_reject",
                "need 0 <= ratio_reject <= ratio_shrink <= ratio_grow < 1",
            ));
        }
        if !(self.correction_below_ratio >= 0.0 && self.correction_below_ratio < 1.0) {
            return Err(invalid("correction_below_ratio", "must lie in [0, 1)"));
        }
        if self.correction_ratio_floor.is_nan() || self.correction_ratio_floor > self.ratio_reject {
            return Err(invalid(
                "correction_ratio_floor",
                "must be a number at most ratio_reject (-inf corrects every rejected step)",
            ));
        }
        if !(self.shrink_factor > 0.0 && self.shrink_factor < 1.0) {
            return Err(invalid("shrink_factor", "must lie in (0, 1)"));
        }
        if !(self.grow_factor.is_finite() && self.grow_factor >= 1.0) {
            return Err(invalid("grow_factor", "must be finite and >= 1"));
        }
        Ok(())
    }

    fn validate_subproblem(&self) -> Result<(), Error> {
        if self.max_subproblem_failures == 0 {
            return Err(invalid("max_subproblem_failures", "must be >= 1"));
        }
        if self.correction_rounds == 0 {
            return Err(invalid(
                "correction_rounds",
                "must be >= 1 (`second_order_correction = false` turns the correction off)",
            ));
        }
        if self.subproblem_max_iterations == 0 {
            return Err(invalid("subproblem_max_iterations", "must be >= 1"));
        }
        if !(self.subproblem_tolerance > 0.0 && self.subproblem_tolerance < 1.0) {
            return Err(invalid("subproblem_tolerance", "must lie in (0, 1)"));
        }
        if !(self.subproblem_tolerance_far >= 0.0 && self.subproblem_tolerance_far < 1.0) {
            return Err(invalid("subproblem_tolerance_far", "must lie in [0, 1)"));
        }
        if !(self.stall_tolerance.is_finite() && self.stall_tolerance >= 0.0) {
            return Err(invalid("stall_tolerance", "must be finite and >= 0"));
        }
        let fraction = self.infeasible_stall_fraction;
        if !(0.0..=1.0).contains(&fraction) {
            return Err(invalid(
                "infeasible_stall_fraction",
                &format!("must lie in [0, 1], got {fraction}"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(Settings::default().validate(), Ok(()));
    }

    #[test]
    fn out_of_range_fields_are_named() {
        let cases: Vec<(&str, Settings)> = vec![
            (
                "trust_radius_min",
                Settings {
                    trust_radius_min: 0.0,
                    ..Default::default()
                },
            ),
            (
                "trust_radius_initial",
                Settings {
                    trust_radius_initial: 2.0,
                    ..Default::default()
                },
            ),
            (
                "feasibility_tolerance",
                Settings {
                    feasibility_tolerance: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "penalty_max",
                Settings {
                    penalty_max: 0.5,
                    ..Default::default()
                },
            ),
            (
                "penalty_growth",
                Settings {
                    penalty_growth: 0.5,
                    ..Default::default()
                },
            ),
            (
                "proximal_weight",
                Settings {
                    proximal_weight: -1.0,
                    ..Default::default()
                },
            ),
            (
                "ratio_reject",
                Settings {
                    ratio_grow: 0.1,
                    ..Default::default()
                },
            ),
            (
                "shrink_factor",
                Settings {
                    shrink_factor: 1.0,
                    ..Default::default()
                },
            ),
            (
                "grow_factor",
                Settings {
                    grow_factor: 0.9,
                    ..Default::default()
                },
            ),
            (
                "max_subproblem_failures",
                Settings {
                    max_subproblem_failures: 0,
                    ..Default::default()
                },
            ),
            (
                "row_margin",
                Settings {
                    row_margin: -1e-6,
                    ..Default::default()
                },
            ),
            (
                "correction_rounds",
                Settings {
                    correction_rounds: 0,
                    ..Default::default()
                },
            ),
            (
                "correction_ratio_floor",
                Settings {
                    correction_ratio_floor: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "correction_ratio_floor",
                Settings {
                    correction_ratio_floor: 0.5,
                    ..Default::default()
                },
            ),
            (
                "subproblem_tolerance",
                Settings {
                    subproblem_tolerance: 0.0,
                    ..Default::default()
                },
            ),
            (
                "subproblem_tolerance_far",
                Settings {
                    subproblem_tolerance_far: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "infeasible_stall_fraction",
                Settings {
                    infeasible_stall_fraction: 1.5,
                    ..Default::default()
                },
            ),
        ];
        for (name, settings) in cases {
            match settings.validate() {
                Err(Error::InvalidSetting { name: got, .. }) => assert_eq!(got, name),
                other => panic!("{name}: expected InvalidSetting, got {other:?}"),
            }
        }
    }
}
