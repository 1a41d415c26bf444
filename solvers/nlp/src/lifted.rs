//! The sparse, second-order view of a problem in lifted form.
//!
//! A lifted problem keeps its decision vector `x` and adds auxiliary
//! variables `y` (for an optimal-control transcription: the states at the
//! sampling moments) tied to `x` by equality rows `e(x, y) = 0` (the
//! integration defects). The equalities must always be solvable for `y`
//! given `x` — the problem's lifting, a forward simulation — so a solver can
//! keep every iterate on `e = 0` and judge it on the problem by value. The
//! objective is `max_k ‖g_k(x, y)‖₂` subject to `c(x, y) ≤ 0`, as for
//! [`crate::Smooth`].
//!
//! Derivatives are sparse: each row touches a few variables. Jacobians are
//! coordinate lists; the Hessian of the Lagrangian is a sum of small dense
//! symmetric blocks, each over its own variable list, which a solver can
//! convexify block by block before assembling them.

use crate::Problem;

/// A sparse matrix in coordinate form. Entries at the same position add up.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Triplets {
    /// Row of every entry.
    pub rows: Vec<usize>,
    /// Column of every entry: `x` first (`0..dim`), then `y`.
    pub cols: Vec<usize>,
    /// Value of every entry.
    pub values: Vec<f64>,
}

impl Triplets {
    /// Appends one entry.
    pub fn push(&mut self, row: usize, col: usize, value: f64) {
        self.rows.push(row);
        self.cols.push(col);
        self.values.push(value);
    }

    /// Removes every entry, keeping the storage.
    pub fn clear(&mut self) {
        self.rows.clear();
        self.cols.clear();
        self.values.clear();
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// No entries.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// `out += M d` for a dense `d` indexed like the columns.
    pub fn multiply_add(&self, d: &[f64], out: &mut [f64]) {
        for ((&r, &c), &v) in self.rows.iter().zip(&self.cols).zip(&self.values) {
            out[r] += v * d[c];
        }
    }
}

/// One dense symmetric block of the Lagrangian's Hessian.
#[derive(Clone, Debug, PartialEq)]
pub struct HessianBlock {
    /// The block's variables (columns of the lifted vector, distinct).
    pub variables: Vec<usize>,
    /// `k × k` values, row-major, symmetric (`k = variables.len()`).
    pub values: Vec<f64>,
}

/// Multipliers of the Lagrangian
/// `L = Σ_k η_k·g_k + Σ_i λ_i e_i + Σ_i ν_i c_i`, stacked like the rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Multipliers {
    /// `η`, stacked like the objective terms.
    pub terms: Vec<f64>,
    /// `λ` of the equalities.
    pub equalities: Vec<f64>,
    /// `ν ≥ 0` of the inequalities.
    pub inequalities: Vec<f64>,
}

/// Values and derivatives of a lifted problem at one point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparseModel {
    /// The auxiliary variables `y` of the lifting at `x`.
    pub aux: Vec<f64>,
    /// Stacked objective terms.
    pub terms: Vec<f64>,
    /// Their Jacobian.
    pub terms_jacobian: Triplets,
    /// Equality rows `e(x, y)` (zero at the lifting, up to rounding).
    pub equalities: Vec<f64>,
    /// Their Jacobian.
    pub equalities_jacobian: Triplets,
    /// Inequality rows `c(x, y)`, `≤ 0` satisfied.
    pub inequalities: Vec<f64>,
    /// Their Jacobian.
    pub inequalities_jacobian: Triplets,
    /// Hessian of the Lagrangian with the given multipliers, as blocks
    /// (empty when no multipliers were given).
    pub hessian: Vec<HessianBlock>,
}

impl SparseModel {
    /// Number of lifted variables, `dim + aux.len()`.
    pub fn columns(&self, dim: usize) -> usize {
        dim + self.aux.len()
    }
}

/// Objective terms and inequality rows of a point, without derivatives:
/// what a solver's merit test needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RowValues {
    /// Stacked objective terms.
    pub terms: Vec<f64>,
    /// Inequality rows, in the order of [`SparseModel::inequalities`].
    pub inequalities: Vec<f64>,
}

/// A problem with a sparse, second-order model in lifted form.
///
/// The row counts and the sparsity may change from point to point (a
/// solver rebuilds its subproblem each iteration); inside
/// [`Lifted::smooth_region`] the functions are smooth.
pub trait Lifted: Problem {
    /// Length of every objective term `g_k`.
    fn term_dims(&self) -> &[usize];
    /// The model at `x` (inside the bounds); the Hessian blocks are those of
    /// the Lagrangian with `multipliers`, or none when it is `None` or its
    /// lengths do not match this point's rows.
    fn model(&self, x: &[f64], multipliers: Option<&Multipliers>, out: &mut SparseModel);
    /// Terms and inequality rows at `x`, equal to those of [`Lifted::model`].
    fn values(&self, x: &[f64], out: &mut RowValues);
    /// Box around `x` inside which the model stays valid, intersected with
    /// the global bounds. The default is the global box.
    fn smooth_region(&self, _x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(self.lower());
        upper.copy_from_slice(self.upper());
    }
}
