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

use super::{control_at, split_final_time, Phase2, Strike};
use crate::model::{rk4_step_from, Attitude, Control, Lanes, Mask, State, LANES};
use crate::transcription::lanes::{
    lane_entry_points, pair_rows, surface_rows, vehicle_rows, Vehicle,
};
use crate::transcription::violations::BudgetedLanes;
use crate::transcription::Transcription;

/// What a lane holds: a point of the batch and how far its simulation
/// has got.
#[derive(Clone, Copy, Debug)]
struct Slot {
    /// Index of the point in the batch; `None` when the lane is idle.
    point: Option<usize>,
    /// The sampling moment the lane stands at.
    k: usize,
    /// Collocation points at or below the last moment's unit time
    /// ([`crate::transcription::Collocation::locate_from`]).
    below: usize,
    /// The point's tf2, its whole sampling intervals and its last step.
    tf: f64,
    whole: usize,
    last_step: f64,
}

/// The lanes' states in structure-of-arrays form.
struct Flight {
    uaav: State<Lanes>,
    auv: State<Lanes>,
    uaav_attitude: Attitude<Lanes>,
    auv_attitude: Attitude<Lanes>,
    sink: BudgetedLanes,
    slots: [Slot; LANES],
}

lane_entry_points!(Phase2);

impl Phase2 {
    #[inline(always)]
    fn lanes_body(&self, xs: &[f64], budgets: &[f64], out: &mut [nlp::Evaluation]) {
        let n = 6 * self.collocation.points() + 1;
        let point = |p: usize| &xs[p * n..(p + 1) * n];
        let mut flight = Flight::new(self);
        let mut queued = 0..budgets.len();
        for i in 0..LANES {
            flight.load(self, i, queued.next(), point, budgets);
        }
        loop {
            let exhausted = flight.sink.exhausted();
            for i in (0..LANES).filter(|&i| exhausted[i]) {
                if let Some(p) = flight.slots[i].point {
                    out[p] = flight.finish(self, i, point(p));
                    flight.load(self, i, queued.next(), point, budgets);
                }
            }
            let active: Mask = flight.slots.map(|s| s.point.is_some());
            if !active.contains(&true) {
                break;
            }
            self.step_lanes(&mut flight, active, point);
            for i in 0..LANES {
                let slot = &mut flight.slots[i];
                match slot.point {
                    Some(p) if slot.k == slot.whole => {
                        out[p] = flight.finish(self, i, point(p));
                        flight.load(self, i, queued.next(), point, budgets);
                    }
                    Some(_) => slot.k += 1,
                    None => {}
                }
            }
        }
    }

    /// One sampling moment of every active lane: its rows (Eqs. 3–5, 9–13,
    /// and Eq. 6 over the interval), then its RK4 step.
    #[inline(always)]
    fn step_lanes<'a>(
        &self,
        flight: &mut Flight,
        active: Mask,
        point: impl Fn(usize) -> &'a [f64],
    ) {
        let (uu, ua) = self.controls(&mut flight.slots, self.dt, point);
        let f = &mut *flight;
        let c = &self.constraints;
        vehicle_rows(
            c,
            &mut f.sink,
            Vehicle::Uaav,
            (&f.uaav, &uu),
            active,
            active,
        );
        vehicle_rows(c, &mut f.sink, Vehicle::Auv, (&f.auv, &ua), active, active);
        pair_rows(c, &mut f.sink, &f.uaav, &f.auv, active);
        let h = Lanes::from_fn(|i| {
            let slot = &f.slots[i];
            if slot.k == slot.whole {
                slot.last_step
            } else {
                self.dt
            }
        });
        let (next, attitude) = rk4_step_from(&f.uaav, &f.uaav_attitude, &uu, h);
        surface_rows(c, &mut f.sink, &f.uaav, &next, active);
        f.uaav = State::select(active, &next, &f.uaav);
        f.uaav_attitude = Attitude::select(active, &attitude, &f.uaav_attitude);
        let (next, attitude) = rk4_step_from(&f.auv, &f.auv_attitude, &ua, h);
        f.auv = State::select(active, &next, &f.auv);
        f.auv_attitude = Attitude::select(active, &attitude, &f.auv_attitude);
    }

    /// Both vehicles' controls at each lane's sampling moment (Eq. 19), on
    /// its point's own collocation over its own tf2; zero in idle lanes.
    #[inline(always)]
    fn controls<'a>(
        &self,
        slots: &mut [Slot; LANES],
        dt: f64,
        point: impl Fn(usize) -> &'a [f64],
    ) -> (Control<Lanes>, Control<Lanes>) {
        let c = &self.collocation;
        let d = c.points();
        let mut channels = [[0.0; LANES]; 6];
        for (i, slot) in slots.iter_mut().enumerate() {
            let Some(p) = slot.point else { continue };
            let u = slot.k as f64 * dt / slot.tf;
            let segment = c.locate_from(&mut slot.below, u);
            let (uaav, auv) = (
                control_at(&segment, point(p), d, 0),
                control_at(&segment, point(p), d, 3),
            );
            for (c, v) in channels
                .iter_mut()
                .zip([uaav.q, uaav.r, uaav.a, auv.q, auv.r, auv.a])
            {
                c[i] = v;
            }
        }
        let control = |c: &[[f64; LANES]]| Control {
            q: Lanes(c[0]),
            r: Lanes(c[1]),
            a: Lanes(c[2]),
        };
        (control(&channels[..3]), control(&channels[3..]))
    }
}

impl Flight {
    /// Every lane idle, at the phase's start.
    fn new(phase: &Phase2) -> Self {
        let (uaav, auv) = (phase.uaav0.lift::<Lanes>(), phase.auv0.lift::<Lanes>());
        let idle = Slot {
            point: None,
            k: 0,
            below: 0,
            tf: 1.0,
            whole: 0,
            last_step: 0.0,
        };
        Flight {
            uaav_attitude: Attitude::of(&uaav),
            auv_attitude: Attitude::of(&auv),
            uaav,
            auv,
            sink: BudgetedLanes::new([f64::INFINITY; LANES]),
            slots: [idle; LANES],
        }
    }

    /// Starts point `p` in lane `i` (or leaves the lane idle).
    fn load<'a>(
        &mut self,
        phase: &Phase2,
        i: usize,
        p: Option<usize>,
        point: impl Fn(usize) -> &'a [f64],
        budgets: &[f64],
    ) {
        let slot = &mut self.slots[i];
        slot.point = p;
        let Some(p) = p else { return };
        let tf = point(p)[6 * phase.collocation.points()];
        let (whole, last_step) = split_final_time(tf, phase.dt);
        (slot.k, slot.below, slot.tf) = (0, 0, tf);
        (slot.whole, slot.last_step) = (whole, last_step);
        self.uaav.set_lane(i, &phase.uaav0);
        self.uaav_attitude.set_lane(i, &Attitude::of(&phase.uaav0));
        self.auv.set_lane(i, &phase.auv0);
        self.auv_attitude.set_lane(i, &Attitude::of(&phase.auv0));
        self.sink.reset(i, budgets[p]);
    }

    /// The strike's rows of lane `i` (scalar code, as in
    /// [`Phase2::simulate`] after its loop) and its evaluation.
    fn finish(&self, phase: &Phase2, i: usize, x: &[f64]) -> nlp::Evaluation {
        let mut violations = self.sink.lane(i);
        let (uaav, auv) = (self.uaav.lane(i), self.auv.lane(i));
        let c = &phase.constraints;
        c.uaav_sample(&mut violations, &uaav, None);
        c.auv_sample(&mut violations, &auv, None);
        c.pair_sample(&mut violations, &uaav, &auv);
        c.strike(&mut violations, &uaav, &auv);
        let tf = self.slots[i].tf;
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
