//! The convex subproblem of the second-order solver, in Clarabel's standard
//! form, built afresh from a [`SparseModel`] every iteration (the lifted
//! problem's rows and sparsity may change from one point to the next).
//!
//! Clarabel solves `min ½ v'Pv + q'v` subject to `b − Av ∈ K`. With every
//! lifted variable scaled, `d_j = S_j z_j`, the variables are
//! `v = [z (N), s, σ]` and
//!
//! ```text
//! min  s + μ σ + ½ z' (S H S + w J₀ I_x) z
//! s.t. e + E S z = 0                      zero cone (the defects)
//!      c + C S z ≤ σ,  σ ≥ 0              ℓ∞ elastic inequalities
//!      lo_j ≤ z_j ≤ hi_j                  decision variables: bounds,
//!                                         smooth region and trust box
//!      ‖g_k + G_k S z‖₂ ≤ s               one second-order cone per term
//! ```
//!
//! `H` is the Lagrangian's Hessian with every block convexified (negative
//! eigenvalues clipped to zero), so the subproblem is convex; `w J₀` is the
//! proximal weight on the decision variables. A single elastic slack keeps
//! every subproblem feasible with one extra variable; its merit is the ℓ∞
//! exact penalty `J + μ max(0, max_i c_i)`.

use crate::model::term_ranges;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, SymmetricEigen};
use nlp::{Error, HessianBlock, Multipliers, SparseModel, Triplets};
use std::time::Instant;

/// Everything a subproblem needs beyond the model.
pub(crate) struct QpData<'a> {
    /// Number of decision variables `n` (the first `n` columns).
    pub dim: usize,
    /// Scale of every lifted column.
    pub scale: &'a [f64],
    /// Lowest and highest scaled step of each decision variable.
    pub step_lower: &'a [f64],
    pub step_upper: &'a [f64],
    /// The convexified Hessian blocks (unscaled).
    pub hessian: &'a [HessianBlock],
    /// Proximal weight `w J₀` on the scaled decision variables.
    pub proximal: f64,
    /// Penalty μ.
    pub penalty: f64,
    /// Lengths of the objective terms.
    pub term_dims: &'a [usize],
}

/// What one Clarabel solve returned.
#[derive(Clone, Debug)]
pub(crate) struct QpSolution {
    pub status: String,
    pub usable: bool,
    pub iterations: u32,
    /// Clarabel set-up (equilibration, KKT assembly, symbolic factorisation), s.
    pub setup_time_s: f64,
    /// Clarabel's interior-point solve, s.
    pub solve_time_s: f64,
    /// Scaled step of every lifted column.
    pub z: Vec<f64>,
    /// Elastic slack σ (constraint units).
    pub sigma: f64,
    /// Multipliers of the model's rows.
    pub multipliers: Multipliers,
    /// Multipliers of the decision variables' upper and lower step limits.
    pub upper_duals: Vec<f64>,
    pub lower_duals: Vec<f64>,
}

/// Row offsets of the standard form.
struct Rows {
    equalities: usize,
    inequalities: usize,
    dim: usize,
}

impl Rows {
    fn inequality(&self, i: usize) -> usize {
        self.equalities + i
    }
    fn sigma(&self) -> usize {
        self.equalities + self.inequalities
    }
    fn upper(&self, j: usize) -> usize {
        self.sigma() + 1 + j
    }
    fn lower(&self, j: usize) -> usize {
        self.sigma() + 1 + self.dim + j
    }
    fn cones_start(&self) -> usize {
        self.sigma() + 1 + 2 * self.dim
    }
}

/// Convexifies a symmetric block: eigenvalues below zero are clipped to
/// zero, so every block, and therefore their sum, is positive semidefinite.
pub(crate) fn convexify(block: &HessianBlock) -> HessianBlock {
    let k = block.variables.len();
    let m = DMatrix::from_row_slice(k, k, &block.values);
    let sym = (&m + m.transpose()) * 0.5;
    let eigen = SymmetricEigen::new(sym);
    let clipped = eigen
        .eigenvalues
        .map(|l| if l.is_finite() { l.max(0.0) } else { 0.0 });
    let psd =
        &eigen.eigenvectors * DMatrix::from_diagonal(&clipped) * eigen.eigenvectors.transpose();
    HessianBlock {
        variables: block.variables.clone(),
        values: (0..k * k).map(|p| psd[(p / k, p % k)]).collect(),
    }
}

/// `½ d' H d` summed over blocks.
pub(crate) fn quadratic_form(blocks: &[HessianBlock], d: &[f64]) -> f64 {
    blocks
        .iter()
        .map(|b| {
            let k = b.variables.len();
            let mut sum = 0.0;
            for (a, &va) in b.variables.iter().enumerate() {
                for (c, &vc) in b.variables.iter().enumerate() {
                    sum += d[va] * b.values[a * k + c] * d[vc];
                }
            }
            0.5 * sum
        })
        .sum()
}

/// Appends `M S` (rows shifted by `offset`, signed by `sign`) to `a`.
fn push_scaled(a: &mut Triplets, m: &Triplets, scale: &[f64], offset: usize, sign: f64) {
    for ((&r, &c), &v) in m.rows.iter().zip(&m.cols).zip(&m.values) {
        a.push(offset + r, c, sign * v * scale[c]);
    }
}

/// Upper triangle of `S H S` plus the proximal diagonal.
fn hessian_triplets(data: &QpData<'_>, columns: usize) -> Triplets {
    let mut p = Triplets::default();
    for block in data.hessian {
        let k = block.variables.len();
        for (a, &va) in block.variables.iter().enumerate() {
            for (c, &vc) in block.variables.iter().enumerate() {
                let v = block.values[a * k + c] * data.scale[va] * data.scale[vc];
                if va <= vc && v != 0.0 {
                    p.push(va, vc, v);
                }
            }
        }
    }
    for j in 0..data.dim {
        p.push(j, j, data.proximal);
    }
    debug_assert!(p.cols.iter().all(|&c| c < columns));
    p
}

/// Builds and solves the subproblem at `model`.
pub(crate) fn solve_qp(
    model: &SparseModel,
    data: &QpData<'_>,
    settings: &crate::Settings,
) -> Result<QpSolution, Error> {
    let clock = Instant::now();
    let columns = model.columns(data.dim);
    let (s_col, sigma_col) = (columns, columns + 1);
    let rows = Rows {
        equalities: model.equalities.len(),
        inequalities: model.inequalities.len(),
        dim: data.dim,
    };
    let term_rows: usize = data.term_dims.iter().sum();
    let n_rows = rows.cones_start() + term_rows + data.term_dims.len();
    let mut a = Triplets::default();
    let mut b = vec![0.0; n_rows];
    push_scaled(&mut a, &model.equalities_jacobian, data.scale, 0, 1.0);
    for (i, e) in model.equalities.iter().enumerate() {
        b[i] = -e;
    }
    push_scaled(
        &mut a,
        &model.inequalities_jacobian,
        data.scale,
        rows.equalities,
        1.0,
    );
    for (i, c) in model.inequalities.iter().enumerate() {
        a.push(rows.inequality(i), sigma_col, -1.0);
        b[rows.inequality(i)] = -c;
    }
    a.push(rows.sigma(), sigma_col, -1.0);
    for j in 0..data.dim {
        a.push(rows.upper(j), j, 1.0);
        b[rows.upper(j)] = data.step_upper[j];
        a.push(rows.lower(j), j, -1.0);
        b[rows.lower(j)] = -data.step_lower[j];
    }
    let term_row = cone_rows(&mut a, &mut b, model, data, rows.cones_start(), s_col);
    let mut p = hessian_triplets(data, columns);
    p.values
        .iter_mut()
        .for_each(|v| *v /= data.penalty.max(1.0));
    let mut q = vec![0.0; columns + 2];
    let cost = 1.0 / data.penalty.max(1.0);
    q[s_col] = cost;
    q[sigma_col] = data.penalty * cost;
    let mut cones = Vec::new();
    if rows.equalities > 0 {
        cones.push(SupportedConeT::ZeroConeT(rows.equalities));
    }
    cones.push(SupportedConeT::NonnegativeConeT(
        rows.cones_start() - rows.equalities,
    ));
    cones.extend(
        data.term_dims
            .iter()
            .map(|&t| SupportedConeT::SecondOrderConeT(t + 1)),
    );
    let a = CscMatrix::new_from_triplets(n_rows, columns + 2, a.rows, a.cols, a.values);
    let p = CscMatrix::new_from_triplets(columns + 2, columns + 2, p.rows, p.cols, p.values);
    let mut solver = DefaultSolver::new(
        &p,
        &q,
        &a,
        &b,
        &cones,
        crate::subproblem::clarabel_settings(settings, false)?,
    )
    .map_err(|e| Error::InvalidProblem(format!("building the Clarabel subproblem: {e}")))?;
    let setup_time_s = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    solver.solve();
    let solve_time_s = clock.elapsed().as_secs_f64();
    let solution = &solver.solution;
    let finite = solution.x.iter().chain(&solution.z).all(|v| v.is_finite());
    let usable = finite
        && matches!(
            solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        );
    let unscale = 1.0 / q[s_col];
    let z: Vec<f64> = solution.z.iter().map(|v| v * unscale).collect();
    let multipliers = Multipliers {
        terms: term_row.iter().map(|&r| -z[r]).collect(),
        equalities: z[..rows.equalities].to_vec(),
        inequalities: (0..rows.inequalities)
            .map(|i| z[rows.inequality(i)].max(0.0))
            .collect(),
    };
    Ok(QpSolution {
        status: solution.status.to_string(),
        usable,
        iterations: solution.iterations,
        setup_time_s,
        solve_time_s,
        z: solution.x[..columns].to_vec(),
        sigma: solution.x[sigma_col].max(0.0),
        multipliers,
        upper_duals: (0..data.dim).map(|j| z[rows.upper(j)]).collect(),
        lower_duals: (0..data.dim).map(|j| z[rows.lower(j)]).collect(),
    })
}

/// Appends the second-order cone rows `(s, g_k + G_k S z)` of every term,
/// starting at row `start`; returns the row of every stacked term entry.
fn cone_rows(
    a: &mut Triplets,
    b: &mut [f64],
    model: &SparseModel,
    data: &QpData<'_>,
    start: usize,
    s_col: usize,
) -> Vec<usize> {
    let mut term_row = vec![0; model.terms.len()];
    let mut row = start;
    for range in term_ranges(data.term_dims) {
        a.push(row, s_col, -1.0);
        let len = range.len();
        for (offset, p) in range.enumerate() {
            term_row[p] = row + 1 + offset;
        }
        row += 1 + len;
    }
    let g = &model.terms_jacobian;
    for ((&r, &c), &v) in g.rows.iter().zip(&g.cols).zip(&g.values) {
        a.push(term_row[r], c, -v * data.scale[c]);
    }
    for (p, &value) in model.terms.iter().enumerate() {
        b[term_row[p]] = value;
    }
    term_row
}
