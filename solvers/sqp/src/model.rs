//! Values of the true problem and of its first-order model, read from a
//! [`Linearization`].

use nlp::{Error, Linearization, Smooth};
use std::cmp::Ordering;

/// Shape of a problem's linearisation, checked once and reused.
#[derive(Clone, Debug)]
pub(crate) struct Shape {
    /// Decision variables.
    pub n: usize,
    /// Constraint rows.
    pub m: usize,
    /// Length of every objective term.
    pub term_dims: Vec<usize>,
}

impl Shape {
    /// Reads the shape and rejects problems a subproblem cannot represent.
    pub fn of<P: Smooth + ?Sized>(problem: &P) -> Result<Self, Error> {
        let n = problem.dim();
        if n == 0 {
            return Err(Error::InvalidProblem("the problem has no variables".into()));
        }
        if problem.lower().len() != n || problem.upper().len() != n {
            return Err(Error::InvalidProblem(format!(
                "bounds have {} and {} entries for dimension {n}",
                problem.lower().len(),
                problem.upper().len()
            )));
        }
        let crossed = problem
            .lower()
            .iter()
            .zip(problem.upper())
            .any(|(l, u)| l > u || l.is_nan() || u.is_nan());
        if crossed {
            return Err(Error::InvalidProblem(
                "a lower bound exceeds its upper bound".into(),
            ));
        }
        let term_dims = problem.term_dims().to_vec();
        if term_dims.is_empty() || term_dims.contains(&0) {
            return Err(Error::InvalidProblem(
                "the objective needs at least one non-empty term".into(),
            ));
        }
        Ok(Shape {
            n,
            m: problem.n_constraints(),
            term_dims,
        })
    }

    /// Total length of the stacked terms.
    pub fn term_rows(&self) -> usize {
        self.term_dims.iter().sum()
    }

    /// Rejects a linearisation whose vectors do not match the shape.
    pub fn check(&self, lin: &Linearization) -> Result<(), Error> {
        let t = self.term_rows();
        let sizes = [
            ("terms", lin.terms.len(), t),
            ("terms_jacobian", lin.terms_jacobian.len(), t * self.n),
            ("constraints", lin.constraints.len(), self.m),
            (
                "constraints_jacobian",
                lin.constraints_jacobian.len(),
                self.m * self.n,
            ),
        ];
        for (name, got, want) in sizes {
            if got != want {
                return Err(Error::InvalidProblem(format!(
                    "linearisation field `{name}` has {got} entries, expected {want}"
                )));
            }
        }
        Ok(())
    }
}

/// Range of the stacked rows of each term.
pub(crate) fn term_ranges(dims: &[usize]) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
    dims.iter().scan(0, |start, &len| {
        let range = *start..*start + len;
        *start += len;
        Some(range)
    })
}

/// Objective and constraint summary of one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Values {
    /// `J(x) = max_k ‖g_k(x)‖`.
    pub objective: f64,
    /// `max(0, max_i c_i(x))`, constraint units.
    pub max_violation: f64,
    /// `Σ_i max(c_i(x), 0)`, the ℓ1 violation the merit penalises.
    pub violation_sum: f64,
}

impl Values {
    /// Reads the values of a linearisation.
    pub fn of(lin: &Linearization, dims: &[usize]) -> Self {
        let objective = term_ranges(dims)
            .map(|r| norm(&lin.terms[r]))
            .fold(f64::NEG_INFINITY, f64::max);
        let mut max_violation = 0.0_f64;
        let mut violation_sum = 0.0;
        for &c in &lin.constraints {
            max_violation = max_violation.max(c);
            violation_sum += c.max(0.0);
        }
        if lin.constraints.iter().any(|c| c.is_nan()) {
            max_violation = f64::NAN;
            violation_sum = f64::NAN;
        }
        Values {
            objective,
            max_violation,
            violation_sum,
        }
    }

    /// Every value is a finite number.
    pub fn is_finite(&self) -> bool {
        self.objective.is_finite()
            && self.max_violation.is_finite()
            && self.violation_sum.is_finite()
    }

    /// Exact-penalty merit `J + μ Σ max(c_i, 0)`.
    pub fn merit(&self, penalty: f64) -> f64 {
        self.objective + penalty * self.violation_sum
    }

    /// Lexicographic quality: violation beyond `tolerance` first, then the
    /// objective. Non-finite values rank last.
    pub fn compare(&self, other: &Values, tolerance: f64) -> Ordering {
        match (self.is_finite(), other.is_finite()) {
            (false, false) => return Ordering::Equal,
            (false, true) => return Ordering::Greater,
            (true, false) => return Ordering::Less,
            (true, true) => {}
        }
        let excess = |v: &Values| (v.max_violation - tolerance).max(0.0);
        excess(self)
            .total_cmp(&excess(other))
            .then(self.objective.total_cmp(&other.objective))
    }
}

pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

fn row_dot(matrix: &[f64], row: usize, n: usize, d: &[f64]) -> f64 {
    matrix[row * n..(row + 1) * n]
        .iter()
        .zip(d)
        .map(|(a, b)| a * b)
        .sum()
}

/// Merit of the first-order model after step `d` (unscaled), without any
/// curvature term: `max_k ‖g_k + G_k d‖ + μ Σ max(c_i + C_i d, 0)`.
pub(crate) fn model_merit(lin: &Linearization, shape: &Shape, d: &[f64], penalty: f64) -> f64 {
    let n = shape.n;
    let objective = term_ranges(&shape.term_dims)
        .map(|range| {
            range
                .map(|p| {
                    let v = lin.terms[p] + row_dot(&lin.terms_jacobian, p, n, d);
                    v * v
                })
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let violation: f64 = (0..shape.m)
        .map(|i| (lin.constraints[i] + row_dot(&lin.constraints_jacobian, i, n, d)).max(0.0))
        .sum();
    objective + penalty * violation
}

/// Largest linearised constraint value after step `d`, clipped at zero.
pub(crate) fn model_max_violation(lin: &Linearization, shape: &Shape, d: &[f64]) -> f64 {
    (0..shape.m)
        .map(|i| lin.constraints[i] + row_dot(&lin.constraints_jacobian, i, shape.n, d))
        .fold(0.0, f64::max)
}

/// The linearisation at `x` with values moved to the trial point `x + d`:
/// `g(x+d) − G(x) d` and `c(x+d) − C(x) d`, Jacobians kept, so that the
/// model evaluated at `d` gives the true values there.
pub(crate) fn corrected_linearization(
    at: &Linearization,
    trial: &Linearization,
    shape: &Shape,
    d: &[f64],
) -> Linearization {
    let n = shape.n;
    let mut out = at.clone();
    for (p, v) in out.terms.iter_mut().enumerate() {
        *v = trial.terms[p] - row_dot(&at.terms_jacobian, p, n, d);
    }
    for (i, v) in out.constraints.iter_mut().enumerate() {
        *v = trial.constraints[i] - row_dot(&at.constraints_jacobian, i, n, d);
    }
    out
}

/// Gradient in `x` of the Lagrangian `Σ_k η_k·g_k(x) + Σ_i ν_i c_i(x)` with
/// fixed multipliers (`term_multipliers` stacked like the terms).
pub(crate) fn lagrangian_gradient(
    lin: &Linearization,
    shape: &Shape,
    term_multipliers: &[f64],
    constraint_multipliers: &[f64],
    out: &mut [f64],
) {
    let n = shape.n;
    out.fill(0.0);
    let rows = lin
        .terms_jacobian
        .chunks_exact(n)
        .zip(term_multipliers)
        .chain(
            lin.constraints_jacobian
                .chunks_exact(n)
                .zip(constraint_multipliers),
        );
    for (row, &weight) in rows {
        if weight != 0.0 {
            out.iter_mut().zip(row).for_each(|(o, a)| *o += weight * a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(objective: f64, max_violation: f64) -> Values {
        Values {
            objective,
            max_violation,
            violation_sum: max_violation,
        }
    }

    #[test]
    fn violation_beyond_tolerance_outranks_objective() {
        let tol = 1e-6;
        let feasible_high = values(10.0, 0.0);
        let infeasible_low = values(1.0, 1e-3);
        assert_eq!(feasible_high.compare(&infeasible_low, tol), Ordering::Less);
        let within_tolerance = values(9.0, 5e-7);
        assert_eq!(
            within_tolerance.compare(&feasible_high, tol),
            Ordering::Less
        );
        assert_eq!(
            values(f64::NAN, 0.0).compare(&infeasible_low, tol),
            Ordering::Greater
        );
    }

    #[test]
    fn model_merit_at_zero_step_is_the_merit() {
        let shape = Shape {
            n: 2,
            m: 1,
            term_dims: vec![2, 1],
        };
        let lin = Linearization {
            terms: vec![3.0, 4.0, -6.0],
            terms_jacobian: vec![1.0, 0.0, 0.0, 1.0, 2.0, 2.0],
            constraints: vec![0.5],
            constraints_jacobian: vec![1.0, -1.0],
        };
        let v = Values::of(&lin, &shape.term_dims);
        assert_eq!(v.objective, 6.0);
        assert_eq!(v.max_violation, 0.5);
        assert!((model_merit(&lin, &shape, &[0.0, 0.0], 10.0) - v.merit(10.0)).abs() < 1e-15);
        // d = (1, 0): terms (4, 4) and -4, constraint 1.5.
        let expected = 32f64.sqrt().max(4.0) + 10.0 * 1.5;
        assert!((model_merit(&lin, &shape, &[1.0, 0.0], 10.0) - expected).abs() < 1e-12);
        assert_eq!(model_max_violation(&lin, &shape, &[0.0, 1.0]), 0.0);
    }
}
