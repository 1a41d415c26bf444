use crate::{
    Bounds, Evaluation, Lifted, Linearization, Multipliers, Problem, RowValues, Smooth, SparseModel,
};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Wraps a problem and counts its evaluations and linearisations, so that
/// counting is not each solver's job (evaluations are a benchmark figure).
#[derive(Debug)]
pub struct Counted<'a, P: ?Sized> {
    inner: &'a P,
    evaluations: AtomicUsize,
    linearizations: AtomicUsize,
}

impl<'a, P: ?Sized> Counted<'a, P> {
    /// Starts counting from zero.
    pub fn new(inner: &'a P) -> Self {
        Counted {
            inner,
            evaluations: AtomicUsize::new(0),
            linearizations: AtomicUsize::new(0),
        }
    }
    /// Calls of [`Problem::evaluate`] and [`Lifted::values`] so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations.load(Ordering::Relaxed)
    }
    /// Calls of [`Smooth::linearize`] and [`Lifted::model`] so far.
    pub fn linearizations(&self) -> usize {
        self.linearizations.load(Ordering::Relaxed)
    }
}

impl<P: Problem + ?Sized> Problem for Counted<'_, P> {
    fn bounds(&self) -> Bounds<'_> {
        self.inner.bounds()
    }
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        self.inner.evaluate(x)
    }
    fn evaluate_within(&self, x: &[f64], budget: f64) -> Evaluation {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        self.inner.evaluate_within(x, budget)
    }
    fn evaluate_many(&self, xs: &[f64], budgets: &[f64], out: &mut [Evaluation]) {
        self.evaluations.fetch_add(budgets.len(), Ordering::Relaxed);
        self.inner.evaluate_many(xs, budgets, out)
    }
}

impl<P: Smooth + ?Sized> Smooth for Counted<'_, P> {
    fn term_dims(&self) -> &[usize] {
        self.inner.term_dims()
    }
    fn n_constraints(&self) -> usize {
        self.inner.n_constraints()
    }
    fn linearize(&self, x: &[f64], out: &mut Linearization) {
        self.linearizations.fetch_add(1, Ordering::Relaxed);
        self.inner.linearize(x, out)
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        self.inner.smooth_region(x, lower, upper)
    }
}

impl<P: Lifted + ?Sized> Lifted for Counted<'_, P> {
    fn term_dims(&self) -> &[usize] {
        self.inner.term_dims()
    }
    fn model(&self, x: &[f64], multipliers: Option<&Multipliers>, out: &mut SparseModel) {
        self.linearizations.fetch_add(1, Ordering::Relaxed);
        self.inner.model(x, multipliers, out)
    }
    fn values(&self, x: &[f64], out: &mut RowValues) {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        self.inner.values(x, out)
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        self.inner.smooth_region(x, lower, upper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Sphere {
        lo: Vec<f64>,
        hi: Vec<f64>,
    }

    impl Problem for Sphere {
        fn bounds(&self) -> Bounds<'_> {
            Bounds {
                lower: &self.lo,
                upper: &self.hi,
            }
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            Evaluation {
                objective: x.iter().map(|v| v * v).sum(),
                violation: 0.0,
            }
        }
    }

    #[test]
    fn counts_every_evaluation_and_passes_values_through() {
        let p = Sphere {
            lo: vec![-1.0; 2],
            hi: vec![1.0; 2],
        };
        let c = Counted::new(&p);
        assert_eq!(c.evaluations(), 0);
        let e = c.evaluate(&[0.5, 0.5]);
        c.evaluate(&[0.0, 0.0]);
        assert_eq!(c.evaluations(), 2);
        assert!((e.objective - 0.5).abs() < 1e-15);
        assert_eq!(c.dim(), 2);
        let unset = Evaluation {
            objective: f64::NAN,
            violation: f64::NAN,
        };
        let mut out = [unset; 3];
        c.evaluate_many(&[0.5, 0.5, 0.0, 1.0, -1.0, 0.25], &[0.0; 3], &mut out);
        assert_eq!(c.evaluations(), 5);
        let objectives = out.map(|e| e.objective);
        assert_eq!(objectives, [0.5, 1.0, 1.0625]);
    }
}
