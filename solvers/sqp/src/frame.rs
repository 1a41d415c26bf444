//! Where a step may go: variable scales, the trust box cut by the bounds
//! and smooth region, and the curvature of the model.

use crate::quasi_newton::DiagonalHessian;
use nlp::Smooth;

/// A step component this close to the trust radius counts as binding.
const BINDING: f64 = 0.999;

/// Scale of each variable: its bound range, or `max(1, |x0_j|)` when the
/// range is infinite or empty.
pub(crate) fn variable_scales(lower: &[f64], upper: &[f64], x0: &[f64]) -> Vec<f64> {
    lower
        .iter()
        .zip(upper)
        .zip(x0)
        .map(|((l, u), x)| {
            let range = u - l;
            if range.is_finite() && range > 0.0 {
                range
            } else {
                x.abs().max(1.0)
            }
        })
        .collect()
}

/// Step limits and model curvature of the current subproblem.
pub(crate) struct Frame {
    /// Bounds intersected with the smooth region of the current point.
    pub region_lower: Vec<f64>,
    /// Upper end of that box.
    pub region_upper: Vec<f64>,
    /// Lowest scaled step: `−Δ` cut by the region.
    pub step_lower: Vec<f64>,
    /// Highest scaled step: `Δ` cut by the region.
    pub step_upper: Vec<f64>,
    /// Quasi-Newton diagonal plus the proximal weight.
    pub curvature: Vec<f64>,
}

impl Frame {
    /// Zeroed storage for `n` variables.
    pub fn new(n: usize) -> Self {
        Frame {
            region_lower: vec![0.0; n],
            region_upper: vec![0.0; n],
            step_lower: vec![0.0; n],
            step_upper: vec![0.0; n],
            curvature: vec![0.0; n],
        }
    }

    /// Fills the limits for a subproblem at `x` with trust radius `radius`.
    pub fn prepare<P: Smooth + ?Sized>(
        &mut self,
        problem: &P,
        x: &[f64],
        scale: &[f64],
        radius: f64,
    ) {
        problem.smooth_region(x, &mut self.region_lower, &mut self.region_upper);
        let bounds = problem.lower().iter().zip(problem.upper());
        let region = self
            .region_lower
            .iter_mut()
            .zip(self.region_upper.iter_mut());
        for (j, ((lo, hi), (l, u))) in region.zip(bounds).enumerate() {
            *lo = lo.max(*l).min(x[j]);
            *hi = hi.min(*u).max(x[j]);
            self.step_lower[j] = ((*lo - x[j]) / scale[j]).max(-radius);
            self.step_upper[j] = ((*hi - x[j]) / scale[j]).min(radius);
        }
    }

    /// Model curvature: the quasi-Newton diagonal plus the proximal weight.
    pub fn set_curvature(&mut self, hessian: &DiagonalHessian, proximal: f64) {
        for (c, h) in self.curvature.iter_mut().zip(hessian.diagonal()) {
            *c = h + proximal;
        }
    }

    /// A step component sits on the trust-region boundary (not merely on a
    /// bound).
    pub fn binding(&self, z: &[f64], radius: f64) -> bool {
        z.iter()
            .zip(self.step_lower.iter().zip(&self.step_upper))
            .any(|(&v, (&lo, &hi))| {
                (v >= BINDING * radius && hi >= radius) || (v <= -BINDING * radius && lo <= -radius)
            })
    }
}
