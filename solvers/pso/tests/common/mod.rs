//! Test problems with known optima.
#![allow(dead_code)]

use nlp::{Evaluation, Problem};

/// A box-bounded problem given by closures.
pub struct Boxed<F> {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub f: F,
}

impl<F: Fn(&[f64]) -> Evaluation + Sync> Problem for Boxed<F> {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lower,
            upper: &self.upper,
        }
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        (self.f)(x)
    }
}

pub fn unconstrained(objective: f64) -> Evaluation {
    Evaluation {
        objective,
        violation: 0.0,
    }
}

/// Sum of (x_i - c_i)^2 in [-5, 5]^d; optimum at c, value 0.
pub fn shifted_sphere(centre: Vec<f64>) -> Boxed<impl Fn(&[f64]) -> Evaluation + Sync> {
    let d = centre.len();
    Boxed {
        lower: vec![-5.0; d],
        upper: vec![5.0; d],
        f: move |x: &[f64]| {
            unconstrained(x.iter().zip(&centre).map(|(a, c)| (a - c) * (a - c)).sum())
        },
    }
}

/// Rosenbrock in [-2, 2]^2; optimum at (1, 1), value 0.
pub fn rosenbrock() -> Boxed<impl Fn(&[f64]) -> Evaluation + Sync> {
    Boxed {
        lower: vec![-2.0; 2],
        upper: vec![2.0; 2],
        f: |x: &[f64]| {
            let (a, b) = (1.0 - x[0], x[1] - x[0] * x[0]);
            unconstrained(a * a + 100.0 * b * b)
        },
    }
}

/// Minimise x + y on [0, 2]^2 subject to x^2 + y^2 >= 1; optima (1, 0)
/// and (0, 1), value 1.
pub fn outside_disc() -> Boxed<impl Fn(&[f64]) -> Evaluation + Sync> {
    Boxed {
        lower: vec![0.0; 2],
        upper: vec![2.0; 2],
        f: |x: &[f64]| Evaluation {
            objective: x[0] + x[1],
            violation: (1.0 - x[0] * x[0] - x[1] * x[1]).max(0.0),
        },
    }
}
