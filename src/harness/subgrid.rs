//! The between-samples check of SPEC §3: Eqs. 9, 11, 12 and 13 are
//! required at sampling moments only, but a trajectory can dip between
//! them, so the harness re-integrates every interval on a finer sub-grid
//! (RK4 with the same held controls) and reports the worst values beside
//! the verdict, as information.

use crate::model::{rk4_step, ConstraintSet, Family, Sink, State};
use crate::transcription::{Sample, Violations};

/// Only the four families the sub-grid reports.
struct Between<'a>(&'a mut Violations);

impl Sink<f64> for Between<'_> {
    fn constraint(&mut self, family: Family, value: f64) {
        if matches!(
            family,
            Family::Submerged | Family::Debris | Family::Seabed | Family::Separation
        ) {
            self.0.record(family, value);
        }
    }
}

/// Worst values of Eqs. 9, 11, 12, 13 over `steps` sub-steps of every
/// sampling interval of `samples`; the pair constraints (9, 13) apply
/// from mission time `pair_from` on.
pub fn between_samples(
    constraints: &ConstraintSet,
    samples: &[Sample],
    steps: usize,
    pair_from: Option<f64>,
    into: &mut Violations,
) {
    let mut sink = Between(into);
    for w in samples.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let h = (b.t - a.t) / steps as f64;
        let (mut u, mut v) = (a.uaav, a.auv);
        for k in 1..steps {
            u = rk4_step(&u, &a.uaav_control, h);
            if pair_from.is_some_and(|t| a.t >= t) {
                v = rk4_step(&v, &a.auv_control, h);
            }
            check(
                constraints,
                &mut sink,
                &u,
                &v,
                a.t + k as f64 * h,
                pair_from,
            );
        }
    }
}

fn check(
    c: &ConstraintSet,
    sink: &mut Between<'_>,
    uaav: &State<f64>,
    auv: &State<f64>,
    t: f64,
    pair_from: Option<f64>,
) {
    c.uaav_sample(sink, uaav, None);
    c.auv_sample(sink, auv, None);
    if pair_from.is_some_and(|from| t >= from) {
        c.pair_sample(sink, uaav, auv);
    }
}
