//! The whole method's fitness for [`LANES`] particles at once, in
//! structure-of-arrays form (issue 12): the swarm's
//! [`nlp::Problem::evaluate_many`].
//!
//! It is [`Whole`]'s `simulate` into a [`super::super::Budgeted`] sink,
//! lane by lane to the bit (as phase 1's and phase 2's lanes are): the
//! same RK4 step and constraint equations on [`Lanes`], with what the
//! scalar simulation decides by branching decided per lane: the contact
//! moment t_c (Eq. 7) and the closest approach until then, the AUV held
//! still (not stepped, zero control) before t_c and collocated over
//! [t_c, tf] after it, the pair's rows from t_c on, the UAAV's medium,
//! each particle's number of steps, its fractional last step and its
//! early exit. The moment at tf (no step, no control rows) and the rows
//! after it run as scalar code on the lane's plain states; the lane then
//! takes the batch's next point, so lanes idle only at the batch's end.

// A lane's loop reads and writes the same lane of several arrays.
#![allow(clippy::needless_range_loop)]

use super::{auv_unit_time, nearer, Whole, WholeEnd};
use crate::model::{Control, Family, Lanes, Mask, LANES};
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
    /// The sampling moment the lane stands at (`whole + 1`: at tf), and
    /// the point's tf.
    clock: Clock,
    /// t_c once Eq. 7 has held, and the closest approach before it.
    contact: Option<f64>,
    miss: Option<f64>,
}

/// The lanes' states in structure-of-arrays form.
type Flight = PairFlight<Slot, [LaneSegments<3>; 2]>;

lane_entry_points!(Whole);

impl Whole {
    #[inline(always)]
    fn lanes_body(&self, xs: &[f64], budgets: &[f64], out: &mut [nlp::Evaluation]) {
        let mut batch = Batch::new(xs, 6 * self.collocation.points() + 1, budgets);
        let mut flight = Flight::new(
            &self.uaav0,
            &self.auv0,
            Slot::IDLE,
            [LaneSegments::new(); 2],
        );
        for i in 0..LANES {
            flight.load(self, i, batch.take(), &batch);
        }
        loop {
            // The scalar loop's check before each moment: a lane cut short
            // ends here, and so does one standing at tf (its last moment).
            let exhausted = flight.sink.exhausted();
            for i in 0..LANES {
                let slot = &flight.slots[i];
                let Some(p) = slot.point else { continue };
                if exhausted[i] || slot.clock.k > slot.clock.whole {
                    out[p] = flight.finish(self, i, batch.point(p), !exhausted[i]);
                    flight.load(self, i, batch.take(), &batch);
                }
            }
            let active: Mask = flight.slots.map(|s| s.point.is_some());
            if !active.contains(&true) {
                break;
            }
            self.step_lanes(&mut flight, active, &batch);
            for slot in flight.slots.iter_mut().filter(|s| s.point.is_some()) {
                slot.clock.k += 1;
            }
        }
    }

    /// One sampling moment before tf of every active lane: Eq. 7 until
    /// contact, both vehicles' rows (Eqs. 2–5, 10–12), the pair's (Eqs. 9,
    /// 13) after contact, then the UAAV's RK4 step with Eq. 6 over the
    /// interval and the AUV's step in the lanes after contact.
    #[inline(always)]
    fn step_lanes(&self, f: &mut Flight, active: Mask, batch: &Batch) {
        let c = &self.constraints;
        let after = self.contact_lanes(f, active);
        let (uu, ua) = self.controls(f, (active, after), batch);
        let (uaav, auv) = (&f.pair.uaav, &f.pair.auv);
        vehicle_rows(c, &mut f.sink, Vehicle::Uaav, (uaav, &uu), active, active);
        let auv_rows = Self::auv_rows_lanes(f, active, after);
        if auv_rows.contains(&true) {
            vehicle_rows(c, &mut f.sink, Vehicle::Auv, (auv, &ua), auv_rows, auv_rows);
        }
        let moving = after.contains(&true);
        if moving {
            pair_rows(c, &mut f.sink, uaav, auv, after);
        }
        let h = Lanes::from_fn(|i| f.slots[i].clock.step(self.dt));
        f.pair.step_uaav(c, &mut f.sink, (&uu, h), active);
        if moving {
            f.pair.step_auv((&ua, h), after);
        }
    }

    /// Lanes whose AUV rows can change the verdict at this moment: at the
    /// first moment, and from the contact on. Before its contact a lane's
    /// AUV waits at its start with zero control, so its rows repeat the
    /// first moment's values, and each family keeps only its worst value
    /// ([`crate::transcription::Violations`]): leaving them out changes no
    /// result.
    #[inline(always)]
    fn auv_rows_lanes(f: &Flight, active: Mask, after: Mask) -> Mask {
        std::array::from_fn(|i| active[i] && (after[i] || f.slots[i].clock.k == 0))
    }

    /// Eq. 7 in the active lanes still before contact (computed only
    /// while there is one): the row and t_c where it holds, the closest
    /// approach where it does not. Returns the lanes after contact.
    #[inline(always)]
    fn contact_lanes(&self, f: &mut Flight, active: Mask) -> Mask {
        let before: Mask = std::array::from_fn(|i| active[i] && f.slots[i].contact.is_none());
        if before.contains(&true) {
            let value = self.constraints.contact(&f.pair.uaav, &f.pair.auv);
            let mut hit = [false; LANES];
            for i in (0..LANES).filter(|&i| before[i]) {
                let (slot, v) = (&mut f.slots[i], value.0[i]);
                if v <= 0.0 {
                    hit[i] = true;
                    slot.contact = Some(slot.clock.k as f64 * self.dt);
                } else {
                    slot.miss = Some(nearer(slot.miss, v));
                }
            }
            f.sink.record(Family::Contact, value, hit);
        }
        std::array::from_fn(|i| active[i] && f.slots[i].contact.is_some())
    }

    /// Both vehicles' controls at each lane's sampling moment (Eq. 19):
    /// the UAAV's collocated by t/tf in the `active` lanes, the AUV's
    /// collocated over [t_c, tf] in the lanes `after` contact; zero
    /// elsewhere.
    #[inline(always)]
    fn controls(
        &self,
        f: &mut Flight,
        (active, after): (Mask, Mask),
        batch: &Batch,
    ) -> (Control<Lanes>, Control<Lanes>) {
        let (c, slots, [uaav, auv]) = (&self.collocation, &f.slots, &mut f.segments);
        let point = |i: usize| slots[i].point.map_or(&[][..], |p| batch.point(p));
        let t = Lanes::from_fn(|i| slots[i].clock.k as f64 * self.dt);
        let tf = Lanes::from_fn(|i| slots[i].clock.tf);
        let uaav = uaav.values(c, t / tf, active, 0, point);
        if !after.contains(&true) {
            return (control_lanes(uaav), Control::zero());
        }
        let u = Lanes::from_fn(|i| {
            let tc = slots[i].contact.unwrap_or(0.0);
            auv_unit_time(t.0[i], tf.0[i], tc)
        });
        (
            control_lanes(uaav),
            control_lanes(auv.values(c, u, after, 3, point)),
        )
    }
}

impl Slot {
    /// An idle lane.
    const IDLE: Slot = Slot {
        point: None,
        clock: Clock::IDLE,
        contact: None,
        miss: None,
    };
}

impl Flight {
    /// Starts point `p` in lane `i` (or leaves the lane idle).
    fn load(&mut self, whole: &Whole, i: usize, p: Option<usize>, batch: &Batch) {
        let slot = &mut self.slots[i];
        slot.point = p;
        let Some(p) = p else { return };
        let tf = batch.point(p)[6 * whole.collocation.points()];
        slot.clock = Clock::start(tf, whole.dt);
        (slot.contact, slot.miss) = (None, None);
        self.segments.iter_mut().for_each(|s| s.reset(i));
        self.pair.set_lane(i, &whole.uaav0, &whole.auv0);
        self.sink.reset(i, batch.budget(p));
    }

    /// Lane `i`'s evaluation (scalar code on its plain states): when
    /// `at_tf`, the moment at tf (Eq. 7 before contact, both vehicles'
    /// rows without controls, the pair's after contact); then the rows
    /// after the loop of [`Whole`]'s `simulate`, J2 and the graded
    /// violation.
    fn finish(&self, whole: &Whole, i: usize, x: &[f64], at_tf: bool) -> nlp::Evaluation {
        let mut violations = self.sink.lane(i);
        let (uaav, auv) = (self.pair.uaav.lane(i), self.pair.auv.lane(i));
        let Slot {
            clock,
            mut contact,
            mut miss,
            ..
        } = self.slots[i];
        let tf = clock.tf;
        if at_tf {
            let c = &whole.constraints;
            if contact.is_none() {
                contact = whole.contact_at(&mut violations, (&uaav, &auv), tf, &mut miss);
            }
            c.uaav_sample(&mut violations, &uaav, None);
            c.auv_sample(&mut violations, &auv, None);
            if contact.is_some() {
                c.pair_sample(&mut violations, &uaav, &auv);
            }
        }
        whole.closing_rows(&mut violations, (&uaav, &auv), contact, miss);
        let end = WholeEnd::new(contact, tf, (uaav, auv), &whole.target);
        nlp::Evaluation {
            objective: whole.objective(x, &end),
            violation: violations.graded_measure(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::transcription::lanes::{assert_portable_lanes_match, static_from};
    use crate::transcription::{Transcription, Whole};

    /// The portable build of the lanes gives every point's own
    /// `evaluate_within` to the bit, with points that make contact (the
    /// UAAV starts 20 m above the water, 100 m from the AUV, diving) and
    /// points that do not.
    #[test]
    fn the_portable_lanes_agree_with_the_scalar_simulation() {
        let mut s = static_from([-1100.0, 100.0, -20.0]);
        s.auv.start.speed_mps = 3.0; // held still until contact all the same
        let w = Whole::new(&s, 12, s.true_track());
        let contacts = std::cell::Cell::new(0);
        for seed in [5, 6, 7] {
            assert_portable_lanes_match(&w, seed, |xs, budgets, out| {
                for x in xs.chunks(xs.len() / budgets.len()) {
                    let hit = w.record(x).0.contact_time.is_some();
                    contacts.set(contacts.get() + usize::from(hit));
                }
                w.lanes_body(xs, budgets, out)
            });
        }
        let contacts = contacts.get();
        assert!(
            (5..=28).contains(&contacts),
            "{contacts} of 33 make contact"
        );
    }
}
