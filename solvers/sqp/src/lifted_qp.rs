//! The convex subproblem of the second-order solver, in Clarabel's standard
//! form, built from a [`SparseModel`] every iteration on the inequality
//! rows a screen keeps ([`solve_qp`]). The lifted problem's rows and
//! sparsity may change from one point to the next; when they do not, the
//! last iteration's Clarabel solver is refilled with the new values
//! instead of a new set-up, and a second-order correction, which changes
//! only the values, re-solves its iteration's solver ([`KeptSolver`]).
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

use crate::csc::csc_from_triplets;
use crate::model::term_ranges;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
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
    /// New Clarabel solvers this answer cost (0 when a kept solver was
    /// refilled or re-solved).
    pub set_ups: usize,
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
#[derive(PartialEq)]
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

/// Upper triangle of `S H S` plus the proximal diagonal. Zero entries of
/// the blocks are kept as structure, so that a subproblem whose curvature
/// happens to vanish somewhere still fits an earlier solver's pattern
/// ([`KeptSolver::refill`]).
fn hessian_triplets(data: &QpData<'_>, columns: usize) -> Triplets {
    let mut p = Triplets::default();
    for block in data.hessian {
        let k = block.variables.len();
        for (a, &va) in block.variables.iter().enumerate() {
            for (c, &vc) in block.variables.iter().enumerate() {
                let v = block.values[a * k + c] * data.scale[va] * data.scale[vc];
                if va <= vc {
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

/// What the row screen of [`solve_qp`] goes by.
pub(crate) struct Hint<'a> {
    /// The last lifted step.
    pub step: &'a [f64],
    /// The inequality multipliers of the last subproblem solved (empty when
    /// there is none).
    pub multipliers: &'a [f64],
}

/// Solves the subproblem at `model`. With `settings.screen_rows`, Clarabel
/// first sees only the inequality rows within twice the first-order change
/// of `hint.step` of their bound, and the rows that bound in the last
/// subproblem (by their multipliers, when it had this model's rows: a row
/// near its bound may lie beyond a tiny step's reach, and would otherwise
/// cost a second solve); the rows it left out are then checked against the
/// step, and any the step breaks are added and the subproblem solved again
/// (on every row after [`SCREEN_ROUNDS`] screened solves). A convex
/// subproblem solved on fewer rows whose solution satisfies the others is
/// solved on all of them, so the screen changes the cost, not the step (up
/// to Clarabel's tolerance). Left-out rows get zero multipliers. A step not
/// of the model's length keeps every row.
pub(crate) fn solve_qp(
    model: &SparseModel,
    data: &QpData<'_>,
    settings: &crate::Settings,
    hint: &Hint<'_>,
) -> Result<QpSolution, Error> {
    solve_qp_kept(model, data, settings, hint, None).map(|(qp, _)| qp)
}

/// [`solve_qp`], with the solver of its last solve kept for
/// [`KeptSolver::solve_shifted`] and for the next subproblem. A `spare`
/// solver (an earlier subproblem's of the same problem) whose rows cover
/// the screen's ([`covers`]) lends them, and is refilled rather than set
/// up again when the subproblem's sparsity is its own: a screen that
/// keeps more rows changes the cost, not the step.
pub(crate) fn solve_qp_kept(
    model: &SparseModel,
    data: &QpData<'_>,
    settings: &crate::Settings,
    hint: &Hint<'_>,
    spare: Option<KeptSolver>,
) -> Result<(QpSolution, KeptSolver), Error> {
    let m = model.inequalities.len();
    let margins = row_margins(model, settings.row_margin);
    let mut keep = if settings.screen_rows && hint.step.len() == model.columns(data.dim) {
        screened(model, hint, &margins)
    } else {
        vec![true; m]
    };
    if let Some(spare) = &spare {
        if covers(&spare.layout.keep, &keep) {
            keep.clone_from(&spare.layout.keep);
        }
    }
    solve_screened(
        model,
        data,
        settings,
        keep,
        &margins,
        Cost::default(),
        spare,
    )
}

/// `spare` keeps every row of `keep` and not many more: at most twice as
/// many plus [`SPARE_ROWS`]. A spare that kept every row it ever saw would
/// grow to several times the screen's rows (measured on phase 1: 50–70
/// rows against 5–15) and slow every interior-point iteration.
fn covers(spare: &[bool], keep: &[bool]) -> bool {
    let count = |v: &[bool]| v.iter().filter(|&&k| k).count();
    spare.len() == keep.len()
        && keep.iter().zip(spare).all(|(&k, &s)| s || !k)
        && count(spare) <= 2 * count(keep) + SPARE_ROWS
}

/// Rows a spare solver may keep beyond twice the screen's ([`covers`]).
const SPARE_ROWS: usize = 4;

/// Clarabel's set-up and solve times, iterations and set-ups, summed over
/// solves.
#[derive(Clone, Copy, Debug, Default)]
struct Cost {
    setup: f64,
    solve: f64,
    iterations: u32,
    set_ups: usize,
}

impl Cost {
    fn add(self, qp: &QpSolution) -> Cost {
        Cost {
            setup: self.setup + qp.setup_time_s,
            solve: self.solve + qp.solve_time_s,
            iterations: self.iterations + qp.iterations,
            set_ups: self.set_ups + qp.set_ups,
        }
    }
}

/// The screened solves of [`solve_qp`] from the rows in `keep`, charged
/// `spent` beforehand, the first on `spare` if it fits.
fn solve_screened(
    model: &SparseModel,
    data: &QpData<'_>,
    settings: &crate::Settings,
    mut keep: Vec<bool>,
    margins: &[f64],
    spent: Cost,
    mut spare: Option<KeptSolver>,
) -> Result<(QpSolution, KeptSolver), Error> {
    let mut cost = spent;
    let mut round = 0;
    loop {
        let (mut qp, kept) = solve_rows(model, data, settings, &keep, margins, spare.take())?;
        cost = cost.add(&qp);
        let Some(broken) = kept.rows_to_add(model, data, &qp) else {
            (qp.setup_time_s, qp.solve_time_s, qp.iterations, qp.set_ups) =
                (cost.setup, cost.solve, cost.iterations, cost.set_ups);
            return Ok((qp, kept));
        };
        round += 1;
        if !qp.usable || round >= SCREEN_ROUNDS {
            keep.iter_mut().for_each(|k| *k = true);
        } else {
            broken.into_iter().for_each(|i| keep[i] = true);
        }
    }
}

/// [`crate::Settings::row_margin`] of each inequality row: rows whose
/// linearisation is constant (no nonzero Jacobian entry, e.g. a row of
/// the fixed start state) keep their bound, which no step can move them
/// inside.
fn row_margins(model: &SparseModel, margin: f64) -> Vec<f64> {
    let mut margins = vec![0.0; model.inequalities.len()];
    if margin > 0.0 {
        let c = &model.inequalities_jacobian;
        for (&r, &v) in c.rows.iter().zip(&c.values) {
            if v != 0.0 {
                margins[r] = margin;
            }
        }
    }
    margins
}

/// Screened solves before the subproblem is solved on every row.
const SCREEN_ROUNDS: usize = 3;

/// Rows within twice the first-order change of `hint.step` of their bound,
/// and the rows that bound by `hint.multipliers` when it has the model's
/// length.
fn screened(model: &SparseModel, hint: &Hint<'_>, margins: &[f64]) -> Vec<bool> {
    let mut reach = vec![0.0; model.inequalities.len()];
    let c = &model.inequalities_jacobian;
    for ((&r, &col), &v) in c.rows.iter().zip(&c.cols).zip(&c.values) {
        reach[r] += (v * hint.step[col]).abs();
    }
    let largest = hint.multipliers.iter().fold(0.0_f64, |m, &l| m.max(l));
    let same_rows = hint.multipliers.len() == reach.len();
    let recent = |i: usize| same_rows && hint.multipliers[i] > BINDING_SHARE * largest;
    model
        .inequalities
        .iter()
        .zip(&reach)
        .zip(margins)
        .enumerate()
        .map(|(i, ((&ci, r), margin))| {
            ci + margin + 2.0 * r + SCREEN_MARGIN * (1.0 + ci.abs()) >= 0.0 || recent(i)
        })
        .collect()
}

/// A multiplier above this share of the largest marks a row that bound
/// (an interior-point solver leaves tiny positive multipliers on the
/// others).
const BINDING_SHARE: f64 = 1e-6;

/// Relative margin of the screen: rows this near their bound are kept.
const SCREEN_MARGIN: f64 = 1e-6;

/// Relative margin of the check of omitted rows (about Clarabel's
/// feasibility tolerance).
const CHECK_MARGIN: f64 = 1e-9;

/// Omitted rows the linearised step breaks beyond the elastic slack.
fn broken_rows(
    model: &SparseModel,
    keep: &[bool],
    qp: &QpSolution,
    scale: &[f64],
    margins: &[f64],
) -> Vec<usize> {
    let d: Vec<f64> = qp.z.iter().zip(scale).map(|(z, s)| z * s).collect();
    let mut rows = model.inequalities.clone();
    model.inequalities_jacobian.multiply_add(&d, &mut rows);
    rows.iter()
        .enumerate()
        .filter(|&(i, &v)| {
            !keep[i]
                && v + margins[i] > qp.sigma + CHECK_MARGIN * (1.0 + model.inequalities[i].abs())
        })
        .map(|(i, _)| i)
        .collect()
}

/// Builds and solves the subproblem at `model` on the inequality rows
/// marked in `keep` (the others get zero multipliers), each tightened by
/// its entry of `margins` ([`row_margins`]). A `spare` solver whose
/// subproblem had the same rows and sparsity is refilled with this one's
/// values ([`KeptSolver::refill`]) instead of a new set-up.
fn solve_rows(
    model: &SparseModel,
    data: &QpData<'_>,
    settings: &crate::Settings,
    keep: &[bool],
    margins: &[f64],
    spare: Option<KeptSolver>,
) -> Result<(QpSolution, KeptSolver), Error> {
    let clock = Instant::now();
    let layout = Layout::new(model, data, keep);
    let standard = StandardForm::assemble(model, data, &layout, margins);
    let clarabel = crate::subproblem::clarabel_settings(settings, false)?;
    let refilled = spare
        .filter(|spare| spare.layout == layout && spare.unscale == standard.unscale)
        .and_then(|spare| spare.refill(&standard, margins, clarabel.clone()));
    let (mut kept, set_ups) = match refilled {
        Some(kept) => (kept, 0),
        None => (KeptSolver::new(&standard, layout, margins, clarabel)?, 1),
    };
    let setup_time_s = clock.elapsed().as_secs_f64();
    let qp = QpSolution {
        set_ups,
        ..kept.solve(setup_time_s)
    };
    Ok((qp, kept))
}

/// A subproblem in Clarabel's standard form `min ½ v'Pv + q'v`,
/// `b − Av ∈ K`.
struct StandardForm {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// Clarabel's duals times this are the model's multipliers.
    unscale: f64,
}

impl StandardForm {
    fn assemble(model: &SparseModel, data: &QpData<'_>, layout: &Layout, margins: &[f64]) -> Self {
        let (columns, rows) = (layout.columns, &layout.rows);
        let (s_col, sigma_col) = (columns, columns + 1);
        let mut a = Triplets::default();
        push_scaled(&mut a, &model.equalities_jacobian, data.scale, 0, 1.0);
        let c = &model.inequalities_jacobian;
        for ((&r, &col), &v) in c.rows.iter().zip(&c.cols).zip(&c.values) {
            if layout.keep[r] {
                a.push(rows.inequality(layout.slot[r]), col, v * data.scale[col]);
            }
        }
        for k in 0..rows.inequalities {
            a.push(rows.inequality(k), sigma_col, -1.0);
        }
        a.push(rows.sigma(), sigma_col, -1.0);
        for j in 0..data.dim {
            a.push(rows.upper(j), j, 1.0);
            a.push(rows.lower(j), j, -1.0);
        }
        cone_rows(&mut a, model, data, layout, s_col);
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
        StandardForm {
            a: csc_from_triplets(layout.n_rows, columns + 2, &a),
            p: csc_from_triplets(columns + 2, columns + 2, &p),
            q,
            b: layout.right_hand_side(model, data, margins),
            cones,
            unscale: 1.0 / cost,
        }
    }
}

/// Where every part of a subproblem sits in Clarabel's standard form:
/// the kept inequality rows and the stacked terms' rows.
#[derive(PartialEq)]
struct Layout {
    rows: Rows,
    /// Lifted columns (the step's length).
    columns: usize,
    n_rows: usize,
    /// Which of the model's inequality rows are kept, and the slot of each
    /// among the kept ones (`usize::MAX`: left out).
    keep: Vec<bool>,
    slot: Vec<usize>,
    /// Row of every stacked term entry, and the first row (the bound
    /// `s`) of every term's cone.
    term_row: Vec<usize>,
    cone_heads: Vec<usize>,
}

impl Layout {
    fn new(model: &SparseModel, data: &QpData<'_>, keep: &[bool]) -> Self {
        let mut slot = vec![usize::MAX; keep.len()];
        let mut kept = 0;
        for (i, _) in keep.iter().enumerate().filter(|(_, &k)| k) {
            slot[i] = kept;
            kept += 1;
        }
        let rows = Rows {
            equalities: model.equalities.len(),
            inequalities: kept,
            dim: data.dim,
        };
        let mut term_row = vec![0; model.terms.len()];
        let mut cone_heads = Vec::with_capacity(data.term_dims.len());
        let mut row = rows.cones_start();
        for range in term_ranges(data.term_dims) {
            cone_heads.push(row);
            let len = range.len();
            for (offset, p) in range.enumerate() {
                term_row[p] = row + 1 + offset;
            }
            row += 1 + len;
        }
        Layout {
            columns: model.columns(data.dim),
            n_rows: row,
            rows,
            keep: keep.to_vec(),
            slot,
            term_row,
            cone_heads,
        }
    }

    /// Clarabel's `b`: minus the equalities and the kept inequality rows
    /// (each tightened by its margin), the step limits, the term values.
    fn right_hand_side(&self, model: &SparseModel, data: &QpData<'_>, margins: &[f64]) -> Vec<f64> {
        let rows = &self.rows;
        let mut b = vec![0.0; self.n_rows];
        for (i, e) in model.equalities.iter().enumerate() {
            b[i] = -e;
        }
        for (i, &k) in self.slot.iter().enumerate() {
            if k != usize::MAX {
                b[rows.inequality(k)] = -model.inequalities[i] - margins[i];
            }
        }
        for j in 0..data.dim {
            b[rows.upper(j)] = data.step_upper[j];
            b[rows.lower(j)] = -data.step_lower[j];
        }
        for (p, &value) in model.terms.iter().enumerate() {
            b[self.term_row[p]] = value;
        }
        b
    }
}

/// A solved subproblem's Clarabel solver with its rows, kept so that a
/// subproblem that differs only in its values, not in its derivatives (a
/// second-order correction: the same point's model shifted to a trial
/// point's values), is solved without a new set-up (equilibration, KKT
/// assembly, ordering, symbolic factorisation).
pub(crate) struct KeptSolver {
    solver: DefaultSolver<f64>,
    layout: Layout,
    /// Clarabel's duals times this are the model's multipliers.
    unscale: f64,
    margins: Vec<f64>,
}

impl KeptSolver {
    fn new(
        standard: &StandardForm,
        layout: Layout,
        margins: &[f64],
        clarabel: DefaultSettings<f64>,
    ) -> Result<Self, Error> {
        let StandardForm {
            p, q, a, b, cones, ..
        } = standard;
        let solver = DefaultSolver::new(p, q, a, b, cones, clarabel)
            .map_err(|e| Error::InvalidProblem(format!("building the Clarabel subproblem: {e}")))?;
        Ok(KeptSolver {
            solver,
            layout,
            unscale: standard.unscale,
            margins: margins.to_vec(),
        })
    }

    /// This solver with `standard`'s values and `clarabel`'s tolerances,
    /// its ordering and symbolic factorisation kept, and with them the
    /// equilibration of its set-up, which is why the caller asks for the
    /// same penalty (a new one rescales the whole cost). `None` when
    /// Clarabel refuses the update: `A` or `P` with another sparsity than
    /// its own copy's, or a presolved problem.
    fn refill(
        mut self,
        standard: &StandardForm,
        margins: &[f64],
        clarabel: DefaultSettings<f64>,
    ) -> Option<Self> {
        let solver = &mut self.solver;
        solver.update_settings(clarabel).ok()?;
        solver.update_P(&standard.p).ok()?;
        solver.update_A(&standard.a).ok()?;
        solver.update_q(&standard.q).ok()?;
        solver.update_b(&standard.b).ok()?;
        self.margins = margins.to_vec();
        Some(self)
    }

    /// The subproblem of `model`, whose derivatives must be those this
    /// solver was built from (only the values of the terms, the
    /// equalities and the inequality rows differ), first on the same rows
    /// with only Clarabel's right-hand side replaced; the rows its step
    /// breaks are then screened in as by [`solve_qp`], and this becomes the
    /// solver of the last solve.
    pub(crate) fn solve_shifted(
        &mut self,
        model: &SparseModel,
        data: &QpData<'_>,
        settings: &crate::Settings,
    ) -> Result<QpSolution, Error> {
        let clock = Instant::now();
        let b = self.layout.right_hand_side(model, data, &self.margins);
        let mut keep = self.layout.keep.clone();
        let mut spent = Cost::default();
        if self.solver.update_b(&b).is_ok() {
            let qp = self.solve(clock.elapsed().as_secs_f64());
            match self.rows_to_add(model, data, &qp) {
                None => return Ok(qp),
                Some(broken) if qp.usable => broken.into_iter().for_each(|i| keep[i] = true),
                Some(_) => keep.iter_mut().for_each(|k| *k = true),
            }
            spent = spent.add(&qp);
        }
        let margins = std::mem::take(&mut self.margins);
        let (qp, kept) = solve_screened(model, data, settings, keep, &margins, spent, None)?;
        *self = kept;
        Ok(qp)
    }

    /// `None` when `qp` is this solver's final answer (every row kept, or
    /// a usable step that breaks no row left out); otherwise the left-out
    /// rows its step breaks (all of them matter only when it is usable).
    fn rows_to_add(
        &self,
        model: &SparseModel,
        data: &QpData<'_>,
        qp: &QpSolution,
    ) -> Option<Vec<usize>> {
        let keep = &self.layout.keep;
        if keep.iter().all(|&k| k) {
            return None;
        }
        if !qp.usable {
            return Some(Vec::new());
        }
        let broken = broken_rows(model, keep, qp, data.scale, &self.margins);
        (!broken.is_empty()).then_some(broken)
    }

    /// Runs Clarabel and reads its solution back into the model's terms.
    fn solve(&mut self, setup_time_s: f64) -> QpSolution {
        let clock = Instant::now();
        self.solver.solve();
        let solve_time_s = clock.elapsed().as_secs_f64();
        let (layout, rows) = (&self.layout, &self.layout.rows);
        let solution = &self.solver.solution;
        let finite = solution.x.iter().chain(&solution.z).all(|v| v.is_finite());
        let usable = finite
            && matches!(
                solution.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            );
        let z: Vec<f64> = solution.z.iter().map(|v| v * self.unscale).collect();
        let multipliers = Multipliers {
            terms: layout.term_row.iter().map(|&r| -z[r]).collect(),
            equalities: z[..rows.equalities].to_vec(),
            inequalities: layout
                .slot
                .iter()
                .map(|&k| {
                    if k == usize::MAX {
                        0.0
                    } else {
                        z[rows.inequality(k)].max(0.0)
                    }
                })
                .collect(),
        };
        QpSolution {
            status: solution.status.to_string(),
            usable,
            iterations: solution.iterations,
            setup_time_s,
            set_ups: 0,
            solve_time_s,
            z: solution.x[..layout.columns].to_vec(),
            sigma: solution.x[layout.columns + 1].max(0.0),
            multipliers,
            upper_duals: (0..rows.dim).map(|j| z[rows.upper(j)]).collect(),
            lower_duals: (0..rows.dim).map(|j| z[rows.lower(j)]).collect(),
        }
    }
}

/// Appends the second-order cone rows `(s, g_k + G_k S z)` of every term
/// at the layout's rows.
fn cone_rows(
    a: &mut Triplets,
    model: &SparseModel,
    data: &QpData<'_>,
    layout: &Layout,
    s_col: usize,
) {
    for &head in &layout.cone_heads {
        a.push(head, s_col, -1.0);
    }
    let g = &model.terms_jacobian;
    for ((&r, &c), &v) in g.rows.iter().zip(&g.cols).zip(&g.values) {
        a.push(layout.term_row[r], c, -v * data.scale[c]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `min ‖x − (3, 2)‖` over a fan of 40 half-planes `cos θ x₀ + sin θ x₁
    /// ≤ 1 + k/10` around the origin, in a trust box of 4: the nearest rows
    /// bind, most are far off, and a tiny hint leaves out rows the step
    /// then breaks.
    fn fan() -> SparseModel {
        let mut model = SparseModel {
            terms: vec![-3.0, -2.0],
            ..SparseModel::default()
        };
        model.terms_jacobian.push(0, 0, 1.0);
        model.terms_jacobian.push(1, 1, 1.0);
        for k in 0..40 {
            let theta = 0.37 * k as f64;
            model.inequalities.push(-1.0 - 0.1 * (k % 7) as f64);
            model.inequalities_jacobian.push(k, 0, theta.cos());
            model.inequalities_jacobian.push(k, 1, theta.sin());
        }
        model
    }

    /// The fan's two variables in a trust box of 4, unit scales.
    fn data() -> QpData<'static> {
        QpData {
            dim: 2,
            scale: &[1.0, 1.0],
            step_lower: &[-4.0, -4.0],
            step_upper: &[4.0, 4.0],
            hessian: &[],
            proximal: 1e-6,
            penalty: 1e3,
            term_dims: &[2],
        }
    }

    fn solve(model: &SparseModel, screen: bool, hint: &[f64]) -> QpSolution {
        let settings = crate::Settings {
            screen_rows: screen,
            ..crate::Settings::default()
        };
        let hint = Hint {
            step: hint,
            multipliers: &[],
        };
        solve_qp(model, &data(), &settings, &hint).expect("the subproblem solves")
    }

    #[test]
    fn screening_keeps_the_step_and_the_multipliers() {
        let model = fan();
        let full = solve(&model, false, &[1e-3, 1e-3]);
        assert!(full.usable, "{}", full.status);
        for hint in [[1e-3, 1e-3], [0.5, 0.5], [4.0, 4.0]] {
            let screened = solve(&model, true, &hint);
            assert!(screened.usable, "{}", screened.status);
            for (a, b) in screened.z.iter().zip(&full.z) {
                assert!((a - b).abs() < 1e-6, "{:?} vs {:?}", screened.z, full.z);
            }
            let (m, f) = (
                &screened.multipliers.inequalities,
                &full.multipliers.inequalities,
            );
            assert_eq!(m.len(), 40);
            for (a, b) in m.iter().zip(f) {
                assert!((a - b).abs() < 1e-3 * (1.0 + b.abs()), "{m:?} vs {f:?}");
            }
        }
        // Some row binds at the optimum and the full solve is not trivial.
        assert!(full.multipliers.inequalities.iter().any(|&l| l > 1e-3));
        assert!(full.z.iter().any(|z| z.abs() > 0.1));
    }

    fn no_margins(model: &SparseModel) -> Vec<f64> {
        vec![0.0; model.inequalities.len()]
    }

    /// The default subproblem on the rows in `keep`, without margins.
    fn solve_kept(model: &SparseModel, keep: &[bool]) -> QpSolution {
        solve_rows(
            model,
            &data(),
            &crate::Settings::default(),
            keep,
            &no_margins(model),
            None,
        )
        .expect("the subproblem solves")
        .0
    }

    /// A step far too short to reach any of the fan's rows.
    fn tiny_hint(multipliers: &[f64]) -> Hint<'_> {
        Hint {
            step: &[1e-3, 1e-3],
            multipliers,
        }
    }

    #[test]
    fn the_rows_that_bound_last_time_are_screened_in() {
        let model = fan();
        let full = solve(&model, false, &[1e-3, 1e-3]);
        let bound = &full.multipliers.inequalities;
        let keep = screened(&model, &tiny_hint(bound), &no_margins(&model));
        let largest = bound.iter().fold(0.0_f64, |m, &l| m.max(l));
        let binding: Vec<bool> = bound.iter().map(|&l| l > 1e-3 * largest).collect();
        assert!(binding.iter().any(|&b| b) && !binding.iter().all(|&b| b));
        assert_eq!(keep, binding);
        // Their step breaks none of the rows left out: one solve suffices.
        let screened_qp = solve_kept(&model, &keep);
        assert!(broken_rows(
            &model,
            &keep,
            &screened_qp,
            &[1.0, 1.0],
            &no_margins(&model)
        )
        .is_empty());
        // Multipliers of another model's rows are ignored.
        assert!(
            screened(&model, &tiny_hint(&bound[1..]), &no_margins(&model))
                .iter()
                .all(|&k| !k)
        );
    }

    #[test]
    fn a_tiny_hint_leaves_out_rows_and_they_are_added_back() {
        let model = fan();
        let keep = screened(&model, &tiny_hint(&[]), &no_margins(&model));
        assert!(keep.iter().all(|&k| !k), "every row is far from its bound");
        let empty = solve_kept(&model, &keep);
        assert!(!broken_rows(&model, &keep, &empty, &[1.0, 1.0], &no_margins(&model)).is_empty());
    }

    #[test]
    fn the_row_margin_moves_the_step_inside_the_rows_it_can_move() {
        let mut model = fan();
        // A row no step moves (the fixed start's), at its bound.
        model.inequalities.push(0.0);
        let row_value = |qp: &QpSolution, i: usize| {
            let mut rows = model.inequalities.clone();
            model.inequalities_jacobian.multiply_add(&qp.z, &mut rows);
            rows[i]
        };
        let margin = 0.05;
        let settings = |row_margin| crate::Settings {
            row_margin,
            ..crate::Settings::default()
        };
        let hint = Hint {
            step: &[4.0, 4.0],
            multipliers: &[],
        };
        let plain = solve_qp(&model, &data(), &settings(0.0), &hint).expect("solves");
        let tight = solve_qp(&model, &data(), &settings(margin), &hint).expect("solves");
        let binding: Vec<usize> = (0..40)
            .filter(|&i| plain.multipliers.inequalities[i] > 1e-3)
            .collect();
        assert!(!binding.is_empty());
        for &i in &binding {
            assert!(
                row_value(&plain, i).abs() < 1e-6,
                "row {i} binds without a margin"
            );
        }
        for i in 0..40 {
            assert!(
                row_value(&tight, i) <= -margin + 1e-6,
                "row {i} within the margin"
            );
        }
        // The constant row keeps its bound: no elastic slack is needed.
        assert!(tight.sigma < 1e-6, "sigma {}", tight.sigma);
        assert_eq!(row_margins(&model, margin)[40], 0.0);
    }

    /// The fan with its values moved (its derivatives kept): the terms
    /// aim elsewhere and every row's bound moves by `row_shift`.
    fn shifted_fan(row_shift: f64) -> SparseModel {
        let mut model = fan();
        model.terms = vec![-2.5, -2.6];
        model.inequalities.iter_mut().for_each(|c| *c += row_shift);
        model
    }

    /// The same step up to Clarabel's tolerance: the distance objective is
    /// flat along the binding edge, where 1e-9 in the objective allows
    /// about 1e-4 in the step.
    fn assert_same_step(a: &QpSolution, b: &QpSolution) {
        assert!(a.usable && b.usable, "{} / {}", a.status, b.status);
        for (x, y) in a.z.iter().zip(&b.z) {
            assert!((x - y).abs() < 1e-4, "{:?} vs {:?}", a.z, b.z);
        }
    }

    /// A step of 0.5 in each variable, an eighth of the trust box: the
    /// screen leaves the far rows out.
    fn eighth_box_hint() -> Hint<'static> {
        Hint {
            step: &[0.5, 0.5],
            multipliers: &[],
        }
    }

    #[test]
    fn a_shifted_subproblem_reuses_the_solver_and_matches_a_fresh_solve() {
        let (settings, hint) = (crate::Settings::default(), eighth_box_hint());
        let (first, mut kept) =
            solve_qp_kept(&fan(), &data(), &settings, &hint, None).expect("solves");
        assert!(
            first.usable && kept.layout.keep.iter().any(|&k| !k),
            "some rows left out"
        );
        let shifted = shifted_fan(0.02);
        let reused = kept
            .solve_shifted(&shifted, &data(), &settings)
            .expect("solves");
        assert_eq!(reused.set_ups, 0, "only the right-hand side changed");
        let same_rows = solve_rows(
            &shifted,
            &data(),
            &settings,
            &kept.layout.keep,
            &no_margins(&shifted),
            None,
        )
        .expect("solves")
        .0;
        assert_eq!(
            reused.z, same_rows.z,
            "a fresh solver on the same rows, to the bit"
        );
        assert_same_step(&reused, &solve(&shifted, false, &[1e-3, 1e-3]));
        assert!(reused
            .z
            .iter()
            .zip(&first.z)
            .any(|(a, b)| (a - b).abs() > 1e-3));
    }

    /// The fan with its rows turned a little and its target moved: every
    /// value differs, the sparsity does not.
    fn turned_fan() -> SparseModel {
        let mut model = fan();
        model.terms = vec![-3.1, -1.9];
        let c = &mut model.inequalities_jacobian;
        for (value, &col) in c.values.iter_mut().zip(&c.cols) {
            *value += if col == 0 { 0.03 } else { -0.02 };
        }
        model
    }

    #[test]
    fn a_spare_solver_of_the_same_sparsity_is_refilled_and_matches_a_fresh_solve() {
        let (settings, hint) = (crate::Settings::default(), eighth_box_hint());
        let (_, spare) = solve_qp_kept(&fan(), &data(), &settings, &hint, None).expect("solves");
        let turned = turned_fan();
        let (refilled, kept) =
            solve_qp_kept(&turned, &data(), &settings, &hint, Some(spare)).expect("solves");
        assert_eq!(refilled.set_ups, 0, "the spare was refilled");
        assert_same_step(&refilled, &solve(&turned, false, &[1e-3, 1e-3]));
        // A new nonzero changes the sparsity: a new solver, the same step.
        let mut wider = turned_fan();
        wider.terms_jacobian.push(0, 1, 0.1);
        let (fresh, _) =
            solve_qp_kept(&wider, &data(), &settings, &hint, Some(kept)).expect("solves");
        assert!(fresh.set_ups > 0);
        assert_same_step(&fresh, &solve(&wider, false, &[1e-3, 1e-3]));
    }

    #[test]
    fn a_spare_lends_its_rows_only_when_it_keeps_the_screens_and_few_more() {
        let rows = |marks: &str| marks.chars().map(|c| c == '1').collect::<Vec<bool>>();
        assert!(covers(&rows("1100"), &rows("1000")));
        assert!(covers(&rows("1100"), &rows("1100")));
        assert!(
            !covers(&rows("1100"), &rows("0010")),
            "a screened row missing"
        );
        assert!(
            !covers(&rows("110"), &rows("1100")),
            "another problem's rows"
        );
        // Twice the screen's rows plus SPARE_ROWS at most.
        assert!(covers(&rows("1111110"), &rows("1000000")));
        assert!(!covers(&rows("1111111"), &rows("1000000")));
    }

    #[test]
    fn a_shifted_subproblem_takes_in_the_rows_its_step_breaks() {
        let settings = crate::Settings::default();
        let model = fan();
        let none = vec![false; model.inequalities.len()];
        let (_, mut kept) =
            solve_rows(&model, &data(), &settings, &none, &no_margins(&model), None)
                .expect("solves");
        let shifted = shifted_fan(0.5);
        let qp = kept
            .solve_shifted(&shifted, &data(), &settings)
            .expect("solves");
        assert!(qp.set_ups > 0, "rows were screened in");
        assert!(kept.layout.keep.iter().any(|&k| k));
        assert_same_step(&qp, &solve(&shifted, false, &[1e-3, 1e-3]));
    }
}
