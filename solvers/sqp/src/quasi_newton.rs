//! Damped diagonal quasi-Newton estimate of the Lagrangian's curvature.
//!
//! The subproblem's cones model the norms exactly, so the curvature left
//! out of the model is that of the term functions `g_k` and constraints
//! `c_i` themselves, weighted by their multipliers: the Hessian of
//! `L(x) = Σ η_k·g_k(x) + Σ ν_i c_i(x)`. Only first derivatives are
//! available, so a secant pair `(s, y)` (scaled step, change of `∇L` in
//! scaled variables with the multipliers held fixed) updates a diagonal
//! `D` by the least-change weak-secant rule of Zhu, Nazareth and Wolkowicz
//! (1999): `D ← D + ((s'y − s'Ds) / Σ s_j⁴) diag(s_j²)`, which makes
//! `s'Ds = s'y`. A diagonal keeps the subproblem's sparsity pattern fixed.
//! Damping: entries are clipped to `[0, max]`, so negative curvature (a
//! nonconvex Lagrangian) is left to the trust region rather than making
//! the subproblem nonconvex. Pairs from elastic steps (a linearised
//! constraint left violated) are not used: their multipliers sit at the
//! penalty and measure it, not the Lagrange multipliers.

/// Diagonal curvature in scaled variables, objective units.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DiagonalHessian {
    diagonal: Vec<f64>,
    max: f64,
}

impl DiagonalHessian {
    /// Zero curvature, entries capped at `max`.
    pub fn new(n: usize, max: f64) -> Self {
        DiagonalHessian {
            diagonal: vec![0.0; n],
            max,
        }
    }

    /// Current diagonal.
    pub fn diagonal(&self) -> &[f64] {
        &self.diagonal
    }

    /// Every entry is zero (no curvature learnt yet, or just reset).
    pub fn is_zero(&self) -> bool {
        self.diagonal.iter().all(|&d| d == 0.0)
    }

    /// Forgets all curvature.
    pub fn reset(&mut self) {
        self.diagonal.fill(0.0);
    }

    /// Applies one secant pair; pairs that carry no information (zero or
    /// non-finite) are skipped.
    pub fn update(&mut self, s: &[f64], y: &[f64]) {
        let s4: f64 = s.iter().map(|v| v.powi(4)).sum();
        let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
        let sds: f64 = s.iter().zip(&self.diagonal).map(|(a, d)| d * a * a).sum();
        let factor = (sy - sds) / s4;
        if !(s4 > 0.0 && factor.is_finite()) {
            return;
        }
        for (d, v) in self.diagonal.iter_mut().zip(s) {
            *d = (*d + factor * v * v).clamp(0.0, self.max);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weak_secant_condition_holds_after_an_update() {
        let mut h = DiagonalHessian::new(3, 1e6);
        let s = [0.1, -0.2, 0.05];
        // y = A s for A = diag(2, 3, 4).
        let y = [0.2, -0.6, 0.2];
        h.update(&s, &y);
        let sds: f64 = s.iter().zip(h.diagonal()).map(|(a, d)| d * a * a).sum();
        let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
        assert!((sds - sy).abs() < 1e-12);
        assert!(h.diagonal().iter().all(|&d| d > 0.0));
    }

    #[test]
    fn negative_curvature_is_clipped_and_empty_pairs_ignored() {
        let mut h = DiagonalHessian::new(2, 10.0);
        h.update(&[1.0, 0.0], &[-5.0, 0.0]);
        assert_eq!(h.diagonal(), &[0.0, 0.0]);
        h.update(&[1.0, 0.0], &[100.0, 0.0]);
        assert_eq!(h.diagonal(), &[10.0, 0.0]);
        h.update(&[0.0, 0.0], &[1.0, 1.0]);
        assert_eq!(h.diagonal(), &[10.0, 0.0]);
    }
}
