//! The executed trajectory: the held controls of the rows the vehicles
//! flew, re-simulated by RK4 from phase 2's start (SPEC §2) with every
//! constraint of phase 2 streamed as [`crate::transcription::Phase2`]
//! streams them (Eqs. 3–6, 9–14).

use crate::model::{rk4_step, ConstraintSet, State};
use crate::transcription::{Recorder, Sample};

/// Re-simulates `rows` (each row's controls held until the next row's
/// time) from `start`, the states at `rows[0].t`: the trajectory a
/// replanning loop executed, checked as one phase 2. Returns both
/// vehicles at the last row's time with every sampling moment recorded.
///
/// # Panics
/// If `rows` is empty.
pub fn resimulate(
    constraints: &ConstraintSet,
    start: (State<f64>, State<f64>),
    rows: &[Sample],
) -> (State<f64>, State<f64>, Recorder) {
    let (mut uaav, mut auv) = start;
    let mut recorder = Recorder::default();
    let c = constraints;
    let (last, intervals) = rows.split_last().expect("at least the start row");
    for (k, row) in intervals.iter().enumerate() {
        let (uu, ua) = (row.uaav_control, row.auv_control);
        record(&mut recorder, row.t, (&uaav, &uu), (&auv, &ua));
        c.uaav_sample(&mut recorder, &uaav, Some(&uu));
        c.auv_sample(&mut recorder, &auv, Some(&ua));
        c.pair_sample(&mut recorder, &uaav, &auv);
        let h = rows[k + 1].t - row.t;
        let next = rk4_step(&uaav, &uu, h);
        c.surface_interval(&mut recorder, &uaav, &next);
        uaav = next;
        auv = rk4_step(&auv, &ua, h);
    }
    let (uu, ua) = (last.uaav_control, last.auv_control);
    record(&mut recorder, last.t, (&uaav, &uu), (&auv, &ua));
    c.uaav_sample(&mut recorder, &uaav, None);
    c.auv_sample(&mut recorder, &auv, None);
    c.pair_sample(&mut recorder, &uaav, &auv);
    c.strike(&mut recorder, &uaav, &auv);
    (uaav, auv, recorder)
}

fn record(
    recorder: &mut Recorder,
    t: f64,
    uaav: (&State<f64>, &crate::model::Control<f64>),
    auv: (&State<f64>, &crate::model::Control<f64>),
) {
    crate::model::Sink::sample(recorder, t, uaav, auv);
}
