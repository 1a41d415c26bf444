//! What the paper reports (SPEC §8): a reference row beside ours, never a
//! test oracle.

use crate::harness::Method;

/// The paper's figure for a scenario and method, as printed.
pub fn paper_figure(scenario: &str, method: Method) -> &'static str {
    match (scenario, method) {
        ("static", Method::TwoPhase) => "tf1 = 18 s, J2 = 5.02 m",
        ("moving-known", Method::TwoPhase) => "J2 = 5.007 m",
        ("moving-known", Method::Whole) => "531.16 (miss)",
        ("moving-kalman", Method::TwoPhase) => "J2 = 5.003 m",
        ("moving-kalman", Method::Whole) => "1000 (no feasible particle)",
        _ => "not reported",
    }
}

/// What an independent numpy implementation of the SPEC measured (SPEC §8).
pub const INDEPENDENT_STATIC: &str =
    "independent numpy implementation, static, no debris, z_end = 0, \
N = 100, 100 iterations, graded: tf1 = 21 s (median; 17-28), J2 = 135 m (median; 113-202)";
