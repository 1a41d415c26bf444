//! The convex subproblem in Clarabel's standard form, built once per solve
//! and updated in place.
//!
//! Clarabel solves `min ½ v'Pv + q'v` subject to `b − Av ∈ K`. With the
//! step written `d_j = scale_j Δ w_j` (so the trust box is `|w_j| ≤ 1`
//! whatever Δ is), the variables are `v = [w (n), ŝ (1), σ' (m)]` and
//!
//! ```text
//! min  ŝ + (μ/J₀) Σ r_i σ'_i + ½ Σ (Δ² h_j / J₀) w_j²
//! ```
//!
//! (`h_j` the model curvature, `s = J₀ ŝ` the epigraph variable) subject to
//! these rows, in order:
//! * `m` nonnegative rows `(C_i SΔ w)/r_i − σ'_i ≤ −c_i/r_i`, the elastic
//!   linearised constraints with slack `σ_i = r_i σ'_i`;
//! * `m` rows `σ'_i ≥ 0`;
//! * `n` rows `w_j ≤ u_j/Δ` and `n` rows `−w_j ≤ −l_j/Δ`: bounds, smooth
//!   region and trust box together;
//! * one second-order cone per term, `‖g_k + G_k SΔ w‖/r_k ≤ J₀ ŝ/r_k`.
//!
//! Each row block is divided by its own scale `r` every iteration (the
//! larger of the row's value and its gradient norm), so Clarabel sees
//! entries of order one even as Δ shrinks; the cost is divided by `J₀`,
//! the start objective. The dense Jacobian blocks keep every entry, zeros
//! included, so the sparsity pattern never changes, and presolve is off, as
//! Clarabel's in-place updates require.
//!
//! Clarabel's own equilibration is off too: computed once at setup it would
//! go stale as the data change, and its cost scaling, driven by the large
//! penalty entries of `q`, would loosen the accuracy of `ŝ`. The
//! per-iteration normalisation replaces it.

use crate::model::{norm, term_ranges, Shape};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nlp::{Error, Linearization};

/// Data of one subproblem: the linearisation and the step limits.
pub(crate) struct ModelData<'a> {
    /// Linearisation at the current iterate.
    pub lin: &'a Linearization,
    /// Variable scales `S_j`.
    pub scale: &'a [f64],
    /// Trust radius Δ (scaled variables).
    pub radius: f64,
    /// Lowest scaled step `z_j = d_j / S_j` (within `[−Δ, 0]`).
    pub step_lower: &'a [f64],
    /// Highest scaled step (within `[0, Δ]`).
    pub step_upper: &'a [f64],
    /// Diagonal curvature of the model in scaled variables (objective units).
    pub curvature: &'a [f64],
    /// Penalty μ.
    pub penalty: f64,
    /// Objective scale `J₀` (positive).
    pub objective_scale: f64,
}

/// What one Clarabel solve returned.
#[derive(Clone, Debug)]
pub(crate) struct SubproblemSolution {
    /// Clarabel's status name.
    pub status: String,
    /// Clarabel's interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time, seconds.
    pub time_s: f64,
    /// The solution is (almost) optimal and finite.
    pub usable: bool,
    /// Scaled step `z = d / S`.
    pub step: Vec<f64>,
    /// Multipliers `η` of the terms, stacked like the terms, objective units.
    pub term_multipliers: Vec<f64>,
    /// Multipliers `ν ≥ 0` of the constraints, objective per constraint unit.
    pub constraint_multipliers: Vec<f64>,
}

/// Rows and columns of the standard form.
#[derive(Clone, Debug)]
struct Layout {
    shape: Shape,
}

impl Layout {
    fn n_vars(&self) -> usize {
        self.shape.n + 1 + self.shape.m
    }
    fn upper_row(&self, j: usize) -> usize {
        2 * self.shape.m + j
    }
    fn lower_row(&self, j: usize) -> usize {
        2 * self.shape.m + self.shape.n + j
    }
    fn nonnegative_rows(&self) -> usize {
        2 * (self.shape.m + self.shape.n)
    }
    /// First row (the `ŝ` row) of each term's cone.
    fn cone_starts(&self) -> Vec<usize> {
        let base = self.nonnegative_rows();
        term_ranges(&self.shape.term_dims)
            .enumerate()
            .map(|(k, r)| base + r.start + k)
            .collect()
    }
    fn n_rows(&self) -> usize {
        self.nonnegative_rows() + self.shape.term_rows() + self.shape.term_dims.len()
    }

    fn cones(&self) -> Vec<SupportedConeT<f64>> {
        let mut cones = vec![SupportedConeT::NonnegativeConeT(self.nonnegative_rows())];
        cones.extend(
            self.shape
                .term_dims
                .iter()
                .map(|&t| SupportedConeT::SecondOrderConeT(t + 1)),
        );
        cones
    }

    /// Sparsity pattern of `A`, column by column; the value fill in
    /// `Buffers::fill_a` walks the same order.
    fn a_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let (n, m) = (self.shape.n, self.shape.m);
        let starts = self.cone_starts();
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..n {
            rowval.extend(0..m);
            rowval.extend([self.upper_row(j), self.lower_row(j)]);
            for (start, &t) in starts.iter().zip(&self.shape.term_dims) {
                rowval.extend(start + 1..start + 1 + t);
            }
            colptr.push(rowval.len());
        }
        rowval.extend(&starts);
        colptr.push(rowval.len());
        for i in 0..m {
            rowval.extend([i, m + i]);
            colptr.push(rowval.len());
        }
        (colptr, rowval)
    }

    /// Upper-triangular `P`: the diagonal of the `w` block only.
    fn p_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let n = self.shape.n;
        let colptr = (0..=self.n_vars()).map(|c| c.min(n)).collect();
        (colptr, (0..n).collect())
    }
}

/// Clarabel's problem data in our normalisation, refilled every iteration.
struct Buffers {
    a_values: Vec<f64>,
    p_values: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    constraint_scale: Vec<f64>,
    term_scale: Vec<f64>,
}

/// Clarabel problem data and solver, reused across iterations.
pub(crate) struct Subproblem {
    layout: Layout,
    buffers: Buffers,
    solver: DefaultSolver<f64>,
}

/// Clarabel's settings from ours (quiet; our linear solver, iterative
/// refinement, tolerances, iteration limit and threads; explicit zeros
/// kept); `in_place` turns off what
/// in-place updates forbid (presolve, and equilibration computed once).
pub(crate) fn clarabel_settings(
    settings: &crate::Settings,
    in_place: bool,
) -> Result<DefaultSettings<f64>, Error> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(!in_place && settings.subproblem_presolve)
        .equilibrate_enable(!in_place && settings.subproblem_equilibration)
        .direct_solve_method(
            settings
                .subproblem_linear_solver
                .clarabel_name()
                .to_string(),
        )
        .iterative_refinement_enable(settings.subproblem_iterative_refinement)
        .input_sparse_dropzeros(false)
        .max_iter(settings.subproblem_max_iterations)
        .tol_gap_abs(settings.subproblem_tolerance)
        .tol_gap_rel(settings.subproblem_tolerance)
        .tol_feas(settings.subproblem_tolerance)
        .max_threads(settings.subproblem_threads)
        .build()
        .map_err(|e| Error::InvalidSetting {
            name: "subproblem",
            reason: e.to_string(),
        })
}

fn internal(context: &str, e: impl std::fmt::Display) -> Error {
    Error::InvalidProblem(format!("{context}: {e}"))
}

impl Subproblem {
    /// Builds the Clarabel solver for `shape`, filled with `data`.
    pub fn new(
        shape: &Shape,
        data: &ModelData<'_>,
        settings: &crate::Settings,
    ) -> Result<Self, Error> {
        let layout = Layout {
            shape: shape.clone(),
        };
        let mut buffers = Buffers {
            a_values: Vec::new(),
            p_values: Vec::new(),
            q: Vec::new(),
            b: Vec::new(),
            constraint_scale: vec![1.0; shape.m],
            term_scale: vec![1.0; shape.term_dims.len()],
        };
        buffers.fill(&layout, data);
        let nv = layout.n_vars();
        let (acol, arow) = layout.a_pattern();
        let a = CscMatrix::new(layout.n_rows(), nv, acol, arow, buffers.a_values.clone());
        let (pcol, prow) = layout.p_pattern();
        let p = CscMatrix::new(nv, nv, pcol, prow, buffers.p_values.clone());
        let solver = DefaultSolver::new(
            &p,
            &buffers.q,
            &a,
            &buffers.b,
            &layout.cones(),
            clarabel_settings(settings, true)?,
        )
        .map_err(|e| internal("building the Clarabel subproblem", e))?;
        Ok(Subproblem {
            layout,
            buffers,
            solver,
        })
    }

    /// Overwrites the problem data with `data` and solves.
    pub fn solve(&mut self, data: &ModelData<'_>) -> Result<SubproblemSolution, Error> {
        let buffers = &mut self.buffers;
        buffers.fill(&self.layout, data);
        let update = |e| internal("updating the Clarabel subproblem", e);
        self.solver.update_P(&buffers.p_values).map_err(update)?;
        self.solver.update_A(&buffers.a_values).map_err(update)?;
        self.solver.update_q(&buffers.q).map_err(update)?;
        self.solver.update_b(&buffers.b).map_err(update)?;
        self.solver.solve();
        Ok(self.read_solution(data))
    }

    fn read_solution(&self, data: &ModelData<'_>) -> SubproblemSolution {
        let solution = &self.solver.solution;
        let n = self.layout.shape.n;
        let step: Vec<f64> = solution.x[..n].iter().map(|w| w * data.radius).collect();
        let finite = solution.x.iter().chain(&solution.z).all(|v| v.is_finite());
        let usable = finite
            && matches!(
                solution.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            );
        let (term_multipliers, constraint_multipliers) = self.multipliers(data.objective_scale);
        SubproblemSolution {
            status: solution.status.to_string(),
            iterations: solution.iterations,
            time_s: solution.solve_time,
            usable,
            step,
            term_multipliers,
            constraint_multipliers,
        }
    }

    /// Converts Clarabel's duals (of the normalised, cost-scaled rows) into
    /// multipliers of the original terms and constraints.
    fn multipliers(&self, objective_scale: f64) -> (Vec<f64>, Vec<f64>) {
        let z = &self.solver.solution.z;
        let shape = &self.layout.shape;
        let scales = &self.buffers;
        let constraints = (0..shape.m)
            .map(|i| objective_scale * z[i] / scales.constraint_scale[i])
            .collect();
        let mut terms = Vec::with_capacity(shape.term_rows());
        let starts = self.layout.cone_starts();
        for ((start, &t), r) in starts.iter().zip(&shape.term_dims).zip(&scales.term_scale) {
            terms.extend(
                z[start + 1..start + 1 + t]
                    .iter()
                    .map(|zv| -objective_scale * zv / r),
            );
        }
        (terms, constraints)
    }
}

impl Buffers {
    /// Writes every value in the order of the layout's patterns.
    fn fill(&mut self, layout: &Layout, data: &ModelData<'_>) {
        let shape = &layout.shape;
        self.compute_row_scales(shape, data);
        self.fill_a(shape, data);
        self.fill_p(data);
        self.fill_q(shape, data);
        self.fill_b(shape, data);
    }

    /// Row scale: the larger of the row's value and its gradient norm in
    /// `w`, so normalised rows have entries and right-hand sides of at most
    /// one.
    fn compute_row_scales(&mut self, shape: &Shape, data: &ModelData<'_>) {
        let (n, lin) = (shape.n, data.lin);
        let step_norm = |rows: &[f64]| -> f64 {
            let sq: f64 = rows
                .chunks_exact(n)
                .flat_map(|row| {
                    row.iter()
                        .zip(data.scale)
                        .map(|(a, s)| (a * s * data.radius).powi(2))
                })
                .sum();
            sq.sqrt()
        };
        for (i, r) in self.constraint_scale.iter_mut().enumerate() {
            let grad = step_norm(&lin.constraints_jacobian[i * n..(i + 1) * n]);
            *r = positive_or_one(grad.max(lin.constraints[i].abs()));
        }
        for (range, r) in term_ranges(&shape.term_dims).zip(&mut self.term_scale) {
            let grad = step_norm(&lin.terms_jacobian[range.start * n..range.end * n]);
            let floor = 1e-6 * data.objective_scale;
            *r = grad.max(norm(&lin.terms[range])).max(floor);
        }
    }

    fn fill_a(&mut self, shape: &Shape, data: &ModelData<'_>) {
        let (n, m) = (shape.n, shape.m);
        let lin = data.lin;
        let out = &mut self.a_values;
        out.clear();
        for j in 0..n {
            let col = data.scale[j] * data.radius;
            out.extend(
                (0..m)
                    .map(|i| lin.constraints_jacobian[i * n + j] * col / self.constraint_scale[i]),
            );
            out.extend([1.0, -1.0]);
            for (range, r) in term_ranges(&shape.term_dims).zip(&self.term_scale) {
                out.extend(range.map(|p| -lin.terms_jacobian[p * n + j] * col / r));
            }
        }
        out.extend(self.term_scale.iter().map(|r| -data.objective_scale / r));
        for _ in 0..m {
            out.extend([-1.0, -1.0]);
        }
    }

    fn fill_p(&mut self, data: &ModelData<'_>) {
        let factor = data.radius * data.radius / data.objective_scale;
        self.p_values.clear();
        self.p_values
            .extend(data.curvature.iter().map(|h| h * factor));
    }

    fn fill_q(&mut self, shape: &Shape, data: &ModelData<'_>) {
        let n = shape.n;
        self.q.clear();
        self.q.resize(n, 0.0);
        self.q.push(1.0);
        let weight = data.penalty / data.objective_scale;
        self.q
            .extend(self.constraint_scale.iter().map(|r| weight * r));
    }

    fn fill_b(&mut self, shape: &Shape, data: &ModelData<'_>) {
        let m = shape.m;
        let lin = data.lin;
        self.b.clear();
        self.b.extend(
            lin.constraints
                .iter()
                .zip(&self.constraint_scale)
                .map(|(c, r)| -c / r),
        );
        self.b.resize(2 * m, 0.0);
        self.b
            .extend(data.step_upper.iter().map(|u| u / data.radius));
        self.b
            .extend(data.step_lower.iter().map(|l| -l / data.radius));
        for (range, r) in term_ranges(&shape.term_dims).zip(&self.term_scale) {
            self.b.push(0.0);
            self.b.extend(lin.terms[range].iter().map(|g| g / r));
        }
    }
}

fn positive_or_one(r: f64) -> f64 {
    if r > 0.0 && r.is_finite() {
        r
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `min ‖x‖` over the plane from `x = (1, 0)` with `x1 ≥ 0.3`
    /// (`c = 0.3 − x1`) and a trust radius of 1: the step is `(−0.7, 0)`,
    /// the term multiplier the unit vector `(1, 0)` and the constraint
    /// multiplier 1.
    #[test]
    fn solves_a_known_subproblem_and_recovers_its_multipliers() {
        let shape = Shape {
            n: 2,
            m: 1,
            term_dims: vec![2],
        };
        let lin = Linearization {
            terms: vec![1.0, 0.0],
            terms_jacobian: vec![1.0, 0.0, 0.0, 1.0],
            constraints: vec![-0.7],
            constraints_jacobian: vec![-1.0, 0.0],
        };
        let data = ModelData {
            lin: &lin,
            scale: &[1.0, 1.0],
            radius: 1.0,
            step_lower: &[-1.0, -1.0],
            step_upper: &[1.0, 1.0],
            curvature: &[1e-6, 1e-6],
            penalty: 10.0,
            objective_scale: 1.0,
        };
        let settings = crate::Settings::default();
        let mut sub = Subproblem::new(&shape, &data, &settings).unwrap();
        assert_eq!(sub.buffers.a_values.len(), sub.layout.a_pattern().1.len());
        let solution = sub.solve(&data).unwrap();
        assert!(solution.usable, "{}", solution.status);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-5;
        assert!(
            close(solution.step[0], -0.7) && close(solution.step[1], 0.0),
            "{:?}",
            solution.step
        );
        assert!(
            close(solution.term_multipliers[0], 1.0),
            "{:?}",
            solution.term_multipliers
        );
        assert!(
            close(solution.term_multipliers[1], 0.0),
            "{:?}",
            solution.term_multipliers
        );
        assert!(
            close(solution.constraint_multipliers[0], 1.0),
            "{:?}",
            solution.constraint_multipliers
        );
    }
}
