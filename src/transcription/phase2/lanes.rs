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
//! Measured (README, "Benchmarks and performance"): 29–32 M vehicle-steps
//! per second against the scalar simulation's 15–17 M/s, and a 100 × 100
//! phase-2 swarm in 35 ms instead of 55 ms on one core.

use super::{control_at, split_final_time, Phase2, Strike};
use crate::model::constraints::{control_ratio, debris, seabed, speed, surface_speed};
use crate::model::{rk4_step_from, Attitude, Control, Family, Lanes, Limits, Mask, State, LANES};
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
    /// ([`crate::transcription::Collocation::locate_onward`]).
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

impl Phase2 {
    /// `out[i] = evaluate_within(point i of xs, budgets[i])` for every
    /// point, [`LANES`] simulated side by side; a lane whose simulation
    /// ends (or is cut short) takes the next point, so that lanes idle
    /// only at the end of the batch.
    pub(super) fn evaluate_in_lanes(
        &self,
        xs: &[f64],
        budgets: &[f64],
        out: &mut [nlp::Evaluation],
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { self.evaluate_in_lanes_avx2(xs, budgets, out) };
        }
        self.lanes_body(xs, budgets, out)
    }

    /// [`Phase2::evaluate_in_lanes`] compiled for AVX2, whose registers
    /// hold four lanes each. The arithmetic is IEEE's either way (no fused
    /// multiply-add), so the results are the same to the bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn evaluate_in_lanes_avx2(
        &self,
        xs: &[f64],
        budgets: &[f64],
        out: &mut [nlp::Evaluation],
    ) {
        self.lanes_body(xs, budgets, out)
    }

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
        self.vehicle_rows(&mut f.sink, &f.uaav, &uu, active, true);
        self.vehicle_rows(&mut f.sink, &f.auv, &ua, active, false);
        self.pair_rows(&mut f.sink, &f.uaav, &f.auv, active);
        let h = Lanes::from_fn(|i| {
            let slot = &f.slots[i];
            if slot.k == slot.whole {
                slot.last_step
            } else {
                self.dt
            }
        });
        let (next, attitude) = rk4_step_from(&f.uaav, &f.uaav_attitude, &uu, h);
        let c = &self.constraints;
        let (a, b) = surface_speed(&f.uaav, &next, c.v_cri_mps, c.z_cri_m);
        f.sink.record(Family::SurfaceSpeed, a, active);
        f.sink.record(Family::SurfaceSpeed, b, active);
        (f.uaav, f.uaav_attitude) = kept(active, (next, attitude), (f.uaav, f.uaav_attitude));
        let next = rk4_step_from(&f.auv, &f.auv_attitude, &ua, h);
        (f.auv, f.auv_attitude) = kept(active, next, (f.auv, f.auv_attitude));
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
        let d = self.collocation.points();
        let mut channels = [[0.0; LANES]; 6];
        for (i, slot) in slots.iter_mut().enumerate() {
            let Some(p) = slot.point else { continue };
            let u = slot.k as f64 * dt / slot.tf;
            let segment = self.collocation.locate_onward(&mut slot.below, u);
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

    /// One vehicle's rows at a sampling moment with its control applied
    /// ([`crate::model::ConstraintSet::uaav_sample`] or `auv_sample`):
    /// Eqs. 2–5 or 4 and 10, then 11 under water and 12.
    #[inline(always)]
    fn vehicle_rows(
        &self,
        sink: &mut BudgetedLanes,
        s: &State<Lanes>,
        u: &Control<Lanes>,
        active: Mask,
        is_uaav: bool,
    ) {
        let c = &self.constraints;
        let water = s.position[2].test(|z| z >= 0.0);
        let (control, speed_family) = if is_uaav {
            (Family::ControlUaav, Family::SpeedUaav)
        } else {
            (Family::ControlAuv, Family::SpeedAuv)
        };
        let rows = |limits: &Limits| (control_ratio(u, limits), speed(s.speed, limits.v_max));
        let (ratio, v) = if !is_uaav {
            rows(&c.auv)
        } else if water.iter().all(|&w| w) {
            rows(&c.uaav_water)
        } else if !water.contains(&true) {
            rows(&c.uaav_air)
        } else {
            let (in_water, in_air) = (rows(&c.uaav_water), rows(&c.uaav_air));
            (
                Lanes::select(water, in_water.0, in_air.0),
                Lanes::select(water, in_water.1, in_air.1),
            )
        };
        sink.record(control, ratio, active);
        sink.record(speed_family, v, active);
        let under_water: Mask = std::array::from_fn(|i| active[i] && water[i]);
        if under_water.contains(&true) {
            for sphere in &c.debris {
                sink.record(Family::Debris, debris(s.position, sphere), under_water);
            }
        }
        sink.record(Family::Seabed, seabed(s.position, &c.seabed), active);
    }

    /// The pair's rows at a sampling moment (Eqs. 9, 13).
    #[inline(always)]
    fn pair_rows(
        &self,
        sink: &mut BudgetedLanes,
        uaav: &State<Lanes>,
        auv: &State<Lanes>,
        active: Mask,
    ) {
        use crate::model::constraints::{separation, submerged};
        let c = &self.constraints;
        sink.record(
            Family::Submerged,
            submerged(uaav.position[2], c.strict_margin_m),
            active,
        );
        sink.record(
            Family::Submerged,
            submerged(auv.position[2], c.strict_margin_m),
            active,
        );
        sink.record(
            Family::Separation,
            separation(uaav, auv, c.d_safe_m),
            active,
        );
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
        let start = |s: &mut State<Lanes>, a: &mut Attitude<Lanes>, s0: &State<f64>| {
            let a0 = Attitude::of(s0);
            for k in 0..3 {
                s.position[k].0[i] = s0.position[k];
            }
            (s.speed.0[i], s.theta.0[i], s.phi.0[i]) = (s0.speed, s0.theta, s0.phi);
            (a.sin_theta.0[i], a.cos_theta.0[i]) = (a0.sin_theta, a0.cos_theta);
            (a.sin_phi.0[i], a.cos_phi.0[i]) = (a0.sin_phi, a0.cos_phi);
        };
        start(&mut self.uaav, &mut self.uaav_attitude, &phase.uaav0);
        start(&mut self.auv, &mut self.auv_attitude, &phase.auv0);
        self.sink.reset(i, budgets[p]);
    }

    /// The strike's rows of lane `i` (scalar code, as in
    /// [`Phase2::simulate`] after its loop) and its evaluation.
    fn finish(&self, phase: &Phase2, i: usize, x: &[f64]) -> nlp::Evaluation {
        let mut violations = self.sink.lane(i);
        let (uaav, auv) = (lane(&self.uaav, i), lane(&self.auv, i));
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

/// `next` in the lanes marked in `active`, `old` elsewhere.
#[inline(always)]
fn kept(
    active: Mask,
    next: (State<Lanes>, Attitude<Lanes>),
    old: (State<Lanes>, Attitude<Lanes>),
) -> (State<Lanes>, Attitude<Lanes>) {
    let pick = |a: Lanes, b: Lanes| Lanes::select(active, a, b);
    let ((s, a), (s0, a0)) = (next, old);
    (
        State {
            position: [
                pick(s.position[0], s0.position[0]),
                pick(s.position[1], s0.position[1]),
                pick(s.position[2], s0.position[2]),
            ],
            speed: pick(s.speed, s0.speed),
            theta: pick(s.theta, s0.theta),
            phi: pick(s.phi, s0.phi),
        },
        Attitude {
            sin_theta: pick(a.sin_theta, a0.sin_theta),
            cos_theta: pick(a.cos_theta, a0.cos_theta),
            sin_phi: pick(a.sin_phi, a0.sin_phi),
            cos_phi: pick(a.cos_phi, a0.cos_phi),
        },
    )
}

/// Lane `i` of a state.
fn lane(s: &State<Lanes>, i: usize) -> State<f64> {
    State {
        position: s.position.map(|p| p.0[i]),
        speed: s.speed.0[i],
        theta: s.theta.0[i],
        phi: s.phi.0[i],
    }
}
