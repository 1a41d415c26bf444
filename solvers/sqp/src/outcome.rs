//! What a solve reports.

/// One iteration (one convex subproblem) of the solver.
#[derive(Clone, Debug, PartialEq)]
pub struct IterationRecord {
    /// 0-based iteration index.
    pub iteration: usize,
    /// Objective `J` of the iterate after this iteration's accept/reject
    /// decision (objective units).
    pub objective: f64,
    /// `max(0, max_i c_i)` of that iterate (constraint units).
    pub max_violation: f64,
    /// Trust radius the subproblem was solved with (∞-norm, scaled
    /// variables).
    pub trust_radius: f64,
    /// Exact-penalty weight μ of the merit after this iteration, which
    /// may have grown it (objective units per constraint unit).
    pub penalty: f64,
    /// The trial step was accepted.
    pub accepted: bool,
    /// Actual over predicted merit reduction; `NaN` when no trial point was
    /// evaluated (failed subproblem, or a stationarity test ended or
    /// skipped the step).
    pub ratio: f64,
    /// Clarabel's status name (`"Solved"`, `"AlmostSolved"`, …).
    pub subproblem_status: String,
    /// Clarabel's interior-point iterations, including those of the
    /// second-order correction when one was solved.
    pub subproblem_iterations: u32,
    /// Clarabel's solve time in seconds, including the correction's.
    pub subproblem_time_s: f64,
    /// Clarabel's status for the (last) second-order correction
    /// subproblem, solved when the first trial point was rejected; `None`
    /// if none was solved.
    pub correction_status: Option<String>,
    /// Correction subproblems solved (`Settings::correction_rounds`).
    pub corrections: usize,
    /// Shortened copies of a rejected step judged by value
    /// (`Settings::backtracking_steps`); the step was accepted if one passed.
    pub backtracks: usize,
}

/// Where a solve's time went, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Linearising the problem (models with derivatives).
    pub model_s: f64,
    /// Evaluating trial points by value.
    pub values_s: f64,
    /// Clarabel set-up: building, equilibrating and factorising symbolically.
    pub subproblem_setup_s: f64,
    /// Clarabel's interior-point iterations.
    pub subproblem_solve_s: f64,
    /// New Clarabel solvers set up (second-order solver; fewer than its
    /// subproblems where a solver is re-solved or refilled,
    /// `Settings::correction_keeps_solver` and `Settings::subproblem_reuse`).
    /// Not counted by the first-order solver: 0.
    pub subproblem_set_ups: usize,
    /// The whole solve; the rest is the solver's own bookkeeping.
    pub total_s: f64,
}

/// Result of [`crate::solve`] and [`crate::solve_lifted`].
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Best point found (the start when nothing beat it), its
    /// [`nlp::Problem::evaluate`] value, the status, the iterations and the
    /// problem calls made (linearisations plus evaluations).
    pub solution: nlp::Solution,
    /// `J = max_k ‖g_k‖` of the returned point, from its linearisation.
    pub objective: f64,
    /// `max(0, max_i c_i)` of the returned point (constraint units).
    pub max_violation: f64,
    /// `J` of the start.
    pub start_objective: f64,
    /// `max(0, max_i c_i)` of the start.
    pub start_max_violation: f64,
    /// Time to linearise the start and build the Clarabel subproblem, s.
    pub setup_time_s: f64,
    /// Time spent iterating, s.
    pub solve_time_s: f64,
    /// The split of the time.
    pub timing: Timing,
}
