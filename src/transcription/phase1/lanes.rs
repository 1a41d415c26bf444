//! Phase 1's fitness for [`LANES`] particles at once, in
//! structure-of-arrays form (issue 12): the swarm's
//! [`nlp::Problem::evaluate_many`].
//!
//! It is [`Phase1`]'s `simulate` into a [`super::super::Budgeted`] sink,
//! lane by lane to the bit (as phase 2's lanes are): the same RK4 step and
//! constraint equations on [`Lanes`], with each lane's height segment,
//! medium, contact and early exit decided per lane. A lane whose
//! simulation ends takes the batch's next point.

// A lane's loop reads and writes the same lane of several arrays.
#![allow(clippy::needless_range_loop)]

use super::{control_at, Phase1, Phase1End};
use crate::model::{rk4_step_from, Attitude, Control, Family, Lanes, Mask, State, LANES};
use crate::transcription::lanes::{control_lanes, lane_entry_points, surface_rows, vehicle_rows};
use crate::transcription::lanes::{Batch, Vehicle};
use crate::transcription::violations::{BudgetedLanes, Violations};
use crate::transcription::Transcription;

/// The lanes' UAAV states, what each lane holds, and the AUV's rows at
/// the phase's start (the same for every point).
struct Flight {
    uaav: State<Lanes>,
    attitude: Attitude<Lanes>,
    sink: BudgetedLanes,
    /// The point each lane holds (`None`: idle), its sampling moment and
    /// its closest approach so far (Eq. 7's value, m).
    point: [Option<usize>; LANES],
    k: [usize; LANES],
    miss: [f64; LANES],
    /// Height collocation points at or below the lane's last depth
    /// ([`crate::transcription::Collocation::locate_from`]).
    below: [usize; LANES],
    auv_rows: Violations,
}

/// Which lanes do what at one sampling moment.
struct Moment {
    /// Lanes holding a point.
    active: Mask,
    /// Eq. 7 holds: contact, the lane's last moment.
    hit: Mask,
    /// The lane's last moment (contact, or `max_time` reached).
    last: Mask,
    /// The lane steps on to its next moment.
    continuing: Mask,
}

lane_entry_points!(Phase1);

impl Phase1 {
    #[inline(always)]
    fn lanes_body(&self, xs: &[f64], budgets: &[f64], out: &mut [nlp::Evaluation]) {
        let mut batch = Batch::new(xs, 3 * self.collocation.points(), budgets);
        let mut flight = Flight::new(self);
        for i in 0..LANES {
            flight.load(self, i, batch.take(), &batch);
        }
        loop {
            let exhausted = flight.sink.exhausted();
            for i in (0..LANES).filter(|&i| exhausted[i]) {
                if let Some(p) = flight.point[i] {
                    out[p] = flight.evaluation(self, i, None, batch.point(p));
                    flight.load(self, i, batch.take(), &batch);
                }
            }
            if !flight.point.iter().any(Option::is_some) {
                break;
            }
            let moment = self.step_lanes(&mut flight, &batch);
            for i in 0..LANES {
                if let (Some(p), true) = (flight.point[i], moment.last[i]) {
                    let contact_time = moment.hit[i].then(|| flight.k[i] as f64 * self.dt);
                    out[p] = flight.evaluation(self, i, contact_time, batch.point(p));
                    flight.load(self, i, batch.take(), &batch);
                } else if moment.continuing[i] {
                    flight.k[i] += 1;
                }
            }
        }
    }

    /// One sampling moment of every lane holding a point: its rows (Eqs.
    /// 2–3, 5, 11–12, and Eq. 7 when it is the last), then its RK4 step and
    /// Eq. 6 over the interval where the simulation goes on.
    #[inline(always)]
    fn step_lanes(&self, f: &mut Flight, batch: &Batch) -> Moment {
        let active: Mask = f.point.map(|p| p.is_some());
        let u = self.controls(f, active, batch);
        let contact = self
            .constraints
            .contact(&f.uaav, &self.auv0.lift::<Lanes>());
        let mut m = Moment {
            active,
            hit: [false; LANES],
            last: [false; LANES],
            continuing: [false; LANES],
        };
        for i in 0..LANES {
            let t = f.k[i] as f64 * self.dt;
            m.hit[i] = active[i] & (contact.0[i] <= 0.0);
            m.last[i] = active[i] & (m.hit[i] | (t + self.dt > self.max_time + 1e-9));
            m.continuing[i] = active[i] & !m.last[i];
        }
        let c = &self.constraints;
        let uaav = (&f.uaav, &u);
        vehicle_rows(c, &mut f.sink, Vehicle::Uaav, uaav, m.continuing, m.active);
        f.sink.record(Family::Contact, contact, m.hit);
        let mut missed = [false; LANES];
        for i in 0..LANES {
            if m.active[i] & !m.hit[i] {
                f.miss[i] = f.miss[i].min(contact.0[i]);
            }
            missed[i] = m.last[i] & !m.hit[i];
        }
        f.sink.record(Family::Contact, Lanes(f.miss), missed);
        let dt = Lanes::splat(self.dt);
        let (next, attitude) = rk4_step_from(&f.uaav, &f.attitude, &u, dt);
        surface_rows(c, &mut f.sink, &f.uaav, &next, m.continuing);
        f.uaav = State::select(m.continuing, &next, &f.uaav);
        f.attitude = Attitude::select(m.continuing, &attitude, &f.attitude);
        m
    }

    /// The UAAV's control in every active lane, from its depth (Eqs.
    /// 18–19); zero in idle lanes.
    #[inline(always)]
    fn controls(&self, f: &mut Flight, active: Mask, batch: &Batch) -> Control<Lanes> {
        let d = self.collocation.points();
        let mut channels = [[0.0; LANES]; 3];
        for i in 0..LANES {
            let Some(p) = f.point[i].filter(|_| active[i]) else {
                continue;
            };
            let u = self.unit_height(f.uaav.position[2].0[i]);
            let segment = self.collocation.locate_from(&mut f.below[i], u);
            let u = control_at(&segment, batch.point(p), d, 0);
            (channels[0][i], channels[1][i], channels[2][i]) = (u.q, u.r, u.a);
        }
        control_lanes(channels.map(Lanes))
    }
}

impl Flight {
    /// Every lane idle, at the phase's start.
    fn new(phase: &Phase1) -> Self {
        let uaav = phase.uaav0.lift::<Lanes>();
        let mut auv_rows = Violations::default();
        let still = Control::zero();
        phase
            .constraints
            .auv_sample(&mut auv_rows, &phase.auv0, Some(&still));
        Flight {
            attitude: Attitude::of(&uaav),
            uaav,
            sink: BudgetedLanes::new([f64::INFINITY; LANES]),
            point: [None; LANES],
            k: [0; LANES],
            miss: [f64::INFINITY; LANES],
            below: [0; LANES],
            auv_rows,
        }
    }

    /// Starts point `p` in lane `i` (or leaves the lane idle), its sink
    /// holding the AUV's rows as the scalar simulation's first rows.
    fn load(&mut self, phase: &Phase1, i: usize, p: Option<usize>, batch: &Batch) {
        self.point[i] = p;
        let Some(p) = p else { return };
        (self.k[i], self.miss[i], self.below[i]) = (0, f64::INFINITY, 0);
        self.uaav.set_lane(i, &phase.uaav0);
        self.attitude.set_lane(i, &Attitude::of(&phase.uaav0));
        self.sink.reset_to(i, batch.budget(p), &self.auv_rows);
    }

    /// Lane `i`'s evaluation, its simulation ended with `contact_time`:
    /// [`Phase1`]'s objective (Eq. 15) and the graded violation.
    fn evaluation(
        &self,
        phase: &Phase1,
        i: usize,
        contact_time: Option<f64>,
        x: &[f64],
    ) -> nlp::Evaluation {
        let end = Phase1End {
            contact_time,
            uaav: self.uaav.lane(i),
        };
        nlp::Evaluation {
            objective: phase.objective(x, &end),
            violation: self.sink.lane(i).graded_measure(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::transcription::lanes::{assert_portable_lanes_match, static_from};
    use crate::transcription::Phase1;

    /// The portable build of the lanes gives every point's own
    /// `evaluate_within` to the bit, contacts included (the UAAV starts
    /// 5 m above the water near the AUV, diving).
    #[test]
    fn the_portable_lanes_agree_with_the_scalar_simulation() {
        let s = static_from([-1010.0, 100.0, -5.0]);
        let p = Phase1::new(&s, 12);
        let out =
            assert_portable_lanes_match(&p, 5, |xs, budgets, out| p.lanes_body(xs, budgets, out));
        let contacts = out
            .iter()
            .filter(|e| e.objective < s.phase1.max_time_s)
            .count();
        assert!(contacts >= 3, "{contacts} contacts");
    }
}
