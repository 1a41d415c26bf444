//! Exact first derivatives of a transcription by forward-mode dual
//! numbers (num-dual), for the gradient-based refinement.
//!
//! The model is generic over [`Real`](crate::model::Real), so the very simulation that scores a
//! particle also differentiates itself: the decision vector is seeded in
//! chunks of [`CHUNK`] directions, every constraint value streamed to a
//! [`RowSink`] carries its gradient with respect to those directions, and
//! the chunks are stitched into the dense Jacobians of
//! [`nlp::Linearization`]. Finite differences appear only in tests.

use crate::model::{Family, Sink};
use nalgebra::{Const, U1};
use num_dual::DualSVec64;

/// Directions differentiated per pass of the simulation.
pub const CHUNK: usize = 8;

/// The scalar of a derivative pass.
pub type Dual = DualSVec64<CHUNK>;

crate::model::real::impl_real_for_dual!(Dual);

/// The gradient part of a dual number (zeros when it has none).
fn gradient(d: &Dual) -> [f64; CHUNK] {
    let v = d.eps.unwrap_generic(Const::<CHUNK>, U1);
    std::array::from_fn(|i| v[i])
}

/// Collects every constraint value with its gradient, in emission order.
#[derive(Debug, Default)]
pub struct RowSink {
    rows: Vec<Dual>,
}

impl Sink<Dual> for RowSink {
    fn constraint(&mut self, _family: Family, value: Dual) {
        self.rows.push(value);
    }
}

/// Fills `out` for a transcription of `n` variables at `x`: `simulate`
/// streams the constraint rows into the sink and returns the stacked
/// objective terms.
///
/// A trajectory emits about a thousand rows, most far from active, and a
/// convex subproblem's cost grows with their number; so only the
/// `out.constraints.len()` largest values (the most nearly active, ties
/// to the earlier row) fill the slots, in emission order, and unused slots
/// are padding (`-1`, zero gradient). The largest violation is therefore
/// always among them. The choice depends on values only, so every chunk of
/// a pass picks the same rows.
///
/// Every row that depends on `x` is tightened by `backoff` (`c + backoff ≤ 0`), so that a point
/// the refinement accepts within its feasibility tolerance (≤ backoff)
/// satisfies the true constraints strictly, as the verdict requires.
pub fn linearize_with<F>(x: &[f64], backoff: f64, out: &mut nlp::Linearization, mut simulate: F)
where
    F: FnMut(&[Dual], &mut RowSink) -> Vec<Dual>,
{
    let n = x.len();
    let slots = out.constraints.len();
    out.constraints_jacobian.fill(0.0);
    out.constraints.fill(-1.0);
    let mut seeded: Vec<Dual> = x.iter().map(|&v| Dual::from_re(v)).collect();
    for first in (0..n).step_by(CHUNK) {
        let last = (first + CHUNK).min(n);
        for (j, value) in seeded.iter_mut().enumerate() {
            *value = Dual::from_re(x[j]);
            if (first..last).contains(&j) {
                *value = value.derivative(j - first);
            }
        }
        let mut sink = RowSink::default();
        let terms = simulate(&seeded, &mut sink);
        assert_eq!(
            terms.len(),
            out.terms.len(),
            "objective terms of the wrong length"
        );
        let rows = most_active(&sink.rows, slots);
        scatter(
            &rows,
            &mut out.constraints,
            &mut out.constraints_jacobian,
            n,
            first..last,
        );
        scatter(
            &terms,
            &mut out.terms,
            &mut out.terms_jacobian,
            n,
            first..last,
        );
    }
    back_off(out, n, backoff);
}

/// Tightens every row that depends on the decision vector by `backoff`;
/// a constant row (an initial state at its limit, say) cannot move and is
/// left as it is.
fn back_off(out: &mut nlp::Linearization, n: usize, backoff: f64) {
    for (value, gradient) in out
        .constraints
        .iter_mut()
        .zip(out.constraints_jacobian.chunks(n))
    {
        if gradient.iter().any(|&g| g != 0.0) {
            *value += backoff;
        }
    }
}

/// The `slots` rows of largest value, in their original order.
fn most_active(rows: &[Dual], slots: usize) -> Vec<Dual> {
    if rows.len() <= slots {
        return rows.to_vec();
    }
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| rows[b].re.total_cmp(&rows[a].re).then(a.cmp(&b)));
    let mut keep = order[..slots].to_vec();
    keep.sort_unstable();
    keep.into_iter().map(|i| rows[i]).collect()
}

/// Writes values and one chunk of gradient columns, row-major.
fn scatter(
    rows: &[Dual],
    values: &mut [f64],
    jacobian: &mut [f64],
    n: usize,
    columns: std::ops::Range<usize>,
) {
    for (i, row) in rows.iter().enumerate() {
        values[i] = row.re;
        let g = gradient(row);
        for (k, j) in columns.clone().enumerate() {
            jacobian[i * n + j] = g[k];
        }
    }
}
