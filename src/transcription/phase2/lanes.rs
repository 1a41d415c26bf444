//! Phase 2's fitness for [`LANES`] particles at once, in
//! structure-of-arrays form (issue 12): the swarm's
//! [`nlp::Problem::evaluate_many`].
//!
//! It is [`Phase2::simulate`] into a [`super::super::Budgeted`] sink, lane
//! by lane to the bit: the same RK4 step and constraint equations run on
//! [`Lanes`], and what the scalar simulation decides by branching (the
//! UAAV's medium, Eq. 11 under water only, Eq. 6's crossing rule, each
//! particle's number of steps and its early exit) is decided per lane.
//! A lane whose simulation has ended or is cut short hands its plain state
//! to the scalar code for the strike's rows (as after the scalar loop) and
//! takes the batch's next point, so lanes idle only at the batch's end.
//!
//! Measured (README, "Four particles at once"): 29–32 M vehicle-steps
//! per second against the scalar simulation's 17–19 M/s, and a 100 × 100
//! phase-2 swarm in 32–39 ms instead of 52 ms on one core.

use super::{Phase2, Strike};
use crate::model::{Control, Lanes, Mask, LANES};
use crate::transcription::lane_segments::LaneSegments;
use crate::transcription::lanes::{control_lanes, Batch, PairFlight, Vehicle};
use crate::transcription::lanes::{lane_entry_points, pair_rows, vehicle_rows, Clock};
use crate::transcription::Transcription;

/// What a lane holds: a point of the batch and how far its simulation
/// has got.
#[derive(Clone, Copy, Debug)]
struct Slot {
    /// Index of the point in the batch; `None` when the lane is idle.
    point: Option<usize>,
    /// The sampling moment the lane stands at, and the point's tf2.
    clock: Clock,
}

/// The lanes' states in structure-of-arrays form.
type Flight = PairFlight<Slot, LaneSegments<6>>;

lane_entry_points!(Phase2);

impl Phase2 {
    #[inline(always)]
    fn lanes_body(&self, xs: &[f64], budgets: &[f64], out: &mut [nlp::Evaluation]) {
        let mut batch = Batch::new(xs, 6 * self.collocation.points() + 1, budgets);
        let mut flight = Flight::new(&self.uaav0, &self.auv0, Slot::IDLE, LaneSegments::new());
        for i in 0..LANES {
            flight.load(self, i, batch.take(), &batch);
        }
        loop {
            let exhausted = flight.sink.exhausted();
            for i in (0..LANES).filter(|&i| exhausted[i]) {
                if let Some(p) = flight.slots[i].point {
                    out[p] = flight.finish(self, i, batch.point(p));
                    flight.load(self, i, batch.take(), &batch);
                }
            }
            let active: Mask = flight.slots.map(|s| s.point.is_some());
            if !active.contains(&true) {
                break;
            }
            self.step_lanes(&mut flight, active, &batch);
            for i in 0..LANES {
                let slot = &mut flight.slots[i];
                match slot.point {
                    Some(p) if slot.clock.k == slot.clock.whole => {
                        out[p] = flight.finish(self, i, batch.point(p));
                        flight.load(self, i, batch.take(), &batch);
                    }
                    Some(_) => slot.clock.k += 1,
                    None => {}
                }
            }
        }
    }

    /// One sampling moment of every active lane: its rows (Eqs. 3–5, 9–13,
    /// and Eq. 6 over the interval), then its RK4 step.
    #[inline(always)]
    fn step_lanes(&self, flight: &mut Flight, active: Mask, batch: &Batch) {
        let (uu, ua) = self.controls(flight, active, batch);
        let (c, f) = (&self.constraints, &mut *flight);
        let (uaav, auv) = (&f.pair.uaav, &f.pair.auv);
        vehicle_rows(c, &mut f.sink, Vehicle::Uaav, (uaav, &uu), active, active);
        vehicle_rows(c, &mut f.sink, Vehicle::Auv, (auv, &ua), active, active);
        pair_rows(c, &mut f.sink, uaav, auv, active);
        let h = Lanes::from_fn(|i| f.slots[i].clock.step(self.dt));
        f.pair.step_uaav(c, &mut f.sink, (&uu, h), active);
        f.pair.step_auv((&ua, h), active);
    }

    /// Both vehicles' controls at each lane's sampling moment (Eq. 19), on
    /// its point's own collocation over its own tf2, in the `active`
    /// lanes; zero in the others. Both vehicles read their controls at the
    /// same coordinate, so one held segment serves their six channels.
    #[inline(always)]
    fn controls(
        &self,
        f: &mut Flight,
        active: Mask,
        batch: &Batch,
    ) -> (Control<Lanes>, Control<Lanes>) {
        let (c, slots) = (&self.collocation, &f.slots);
        let point = |i: usize| slots[i].point.map_or(&[][..], |p| batch.point(p));
        let u = Lanes::from_fn(|i| slots[i].clock.k as f64 * self.dt / slots[i].clock.tf);
        let [q, r, a, qa, ra, aa] = f.segments.values(c, u, active, 0, point);
        (control_lanes([q, r, a]), control_lanes([qa, ra, aa]))
    }
}

impl Slot {
    /// An idle lane.
    const IDLE: Slot = Slot {
        point: None,
        clock: Clock::IDLE,
    };
}

impl Flight {
    /// Starts point `p` in lane `i` (or leaves the lane idle).
    fn load(&mut self, phase: &Phase2, i: usize, p: Option<usize>, batch: &Batch) {
        let slot = &mut self.slots[i];
        slot.point = p;
        let Some(p) = p else { return };
        let tf = batch.point(p)[6 * phase.collocation.points()];
        slot.clock = Clock::start(tf, phase.dt);
        self.segments.reset(i);
        self.pair.set_lane(i, &phase.uaav0, &phase.auv0);
        self.sink.reset(i, batch.budget(p));
    }

    /// The strike's rows of lane `i` (scalar code, as in
    /// [`Phase2::simulate`] after its loop) and its evaluation.
    fn finish(&self, phase: &Phase2, i: usize, x: &[f64]) -> nlp::Evaluation {
        let mut violations = self.sink.lane(i);
        let (uaav, auv) = (self.pair.uaav.lane(i), self.pair.auv.lane(i));
        let c = &phase.constraints;
        c.uaav_sample(&mut violations, &uaav, None);
        c.auv_sample(&mut violations, &auv, None);
        c.pair_sample(&mut violations, &uaav, &auv);
        c.strike(&mut violations, &uaav, &auv);
        let tf = self.slots[i].clock.tf;
        let strike = Strike {
            duration: tf,
            uaav,
            auv,
            target: phase.target_at(tf),
        };
        nlp::Evaluation {
            objective: phase.objective(x, &strike),
            violation: violations.graded_measure(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;
    use crate::transcription::lanes::assert_portable_lanes_match;
    use crate::transcription::Phase2;

    /// The portable build of the lanes (the one a processor without AVX2
    /// runs; the integration tests run the AVX2 one here) gives every
    /// point's own `evaluate_within` to the bit.
    #[test]
    fn the_portable_lanes_agree_with_the_scalar_simulation() {
        let file = format!("{}/scenarios/moving-known.toml", env!("CARGO_MANIFEST_DIR"));
        let s = Scenario::load(file.as_ref()).expect("the bundled scenario loads");
        let mut uaav = s.uaav.start.state();
        uaav.position = [-1040.0, 120.0, -3.0];
        let p = Phase2::new(&s, 12, (uaav, s.auv.start.state()), 17.0, s.true_track());
        assert_portable_lanes_match(&p, 3, |xs, budgets, out| p.lanes_body(xs, budgets, out));
    }
}
