//! The one central-difference checker of the derivative tests: a probe
//! of a function at x ± h e_j that divides by the steps actually taken in
//! floating point, and the verdict on one entry of a derivative against
//! it, kinks recognised from the one-sided differences.

/// The difference step of a coordinate of value `v`: `relative · max(1, |v|)`.
pub fn step(v: f64, relative: f64) -> f64 {
    relative * v.abs().max(1.0)
}

/// Which side of x a probe evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Plus,
    Minus,
}

/// The steps a [`probe`] actually took, in floating point.
#[derive(Clone, Copy, Debug)]
pub struct Steps {
    /// x_j − (x_j − h).
    pub minus: f64,
    /// (x_j + h) − x_j.
    pub plus: f64,
}

impl Steps {
    /// The central difference of values `fm` at x − h e_j and `fp` at x + h e_j.
    pub fn central(&self, fm: f64, fp: f64) -> f64 {
        (fp - fm) / (self.plus + self.minus)
    }
}

/// Calls `f` at x + h e_j, then at x − h e_j (each call sees the moved
/// vector and which side it is), and returns the steps taken.
pub fn probe(x: &[f64], j: usize, h: f64, mut f: impl FnMut(Side, &[f64])) -> Steps {
    let mut xs = x.to_vec();
    xs[j] = x[j] + h;
    let plus = xs[j] - x[j];
    f(Side::Plus, &xs);
    xs[j] = x[j] - h;
    let minus = x[j] - xs[j];
    f(Side::Minus, &xs);
    Steps { minus, plus }
}

/// |a − fd| relative to max(1, |fd|): the error of an analytic derivative
/// `a` against the difference `fd`.
pub fn relative_error(a: f64, fd: f64) -> f64 {
    (a - fd).abs() / fd.abs().max(1.0)
}

/// Verdict on one entry of a Jacobian.
pub enum Entry {
    /// Within the tolerance, with its relative error.
    Pass(f64),
    /// Outside it, at a kink the data show.
    Kink(String),
    /// Outside it, with its relative error.
    Fail(f64, String),
}

/// Compares a derivative `ad` with the differences of f at x − h, x,
/// x + h (`(fm, f0, fp)`). It passes when its [`relative_error`] against
/// the central difference is at most `tolerance`; else it is a kink only
/// when the data show one: the one-sided differences differ by at least
/// the disagreement itself and by more than 1e-3 · max(1, |fd|) (far above
/// h·|f''| of a smooth function), and `ad` matches one of them to 1e-4
/// (the derivative on the side without the kink, which is what an exact
/// derivative at x is). Anything else fails.
pub fn judge(ad: f64, (fm, f0, fp): (f64, f64, f64), steps: Steps, tolerance: f64) -> Entry {
    let fd = steps.central(fm, fp);
    let scale = fd.abs().max(1.0);
    let error = relative_error(ad, fd);
    if error <= tolerance {
        return Entry::Pass(error);
    }
    let (forward, backward) = ((fp - f0) / steps.plus, (f0 - fm) / steps.minus);
    let spread = (forward - backward).abs();
    let one_sided = (ad - forward).abs().min((ad - backward).abs()) / ad.abs().max(1.0);
    let detail = format!(
        "dual {ad:.9e}, central {fd:.9e}, forward {forward:.9e}, \
         backward {backward:.9e}, value {f0:.6e}, relative error {error:.2e}"
    );
    if spread >= (ad - fd).abs() && spread > 1e-3 * scale && one_sided <= 1e-4 {
        Entry::Kink(detail)
    } else {
        Entry::Fail(error, detail)
    }
}
