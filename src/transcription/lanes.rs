//! The constraint rows of one sampling moment for [`LANES`] particles at
//! once (the swarm's fitness in lanes, [`super::phase1`],
//! [`super::phase2`] and [`super::whole`]): [`ConstraintSet::uaav_sample`], `auv_sample`,
//! `pair_sample` and `surface_interval` into a [`BudgetedLanes`], with
//! what those decide by branching (the UAAV's medium, Eq. 11 under water
//! only) decided per lane.

use super::split_final_time;
use super::violations::BudgetedLanes;
use crate::model::constraints::{
    control_ratio, debris, seabed, separation, speed, submerged, surface_speed,
};
use crate::model::{rk4_step_from, Attitude, ConstraintSet, Control, Family, Lanes, Limits, Mask};
use crate::model::{State, LANES};

/// Writes a phase's `evaluate_in_lanes(&self, xs, budgets, out)`: its
/// `lanes_body` (`#[inline(always)]`), compiled for AVX2 when the
/// processor has it, whose registers hold four lanes each, and portable
/// otherwise. The arithmetic is IEEE's either way (no fused multiply-add),
/// so the results are the same to the bit. A macro, not a function taking
/// the body as a closure: that measured 23–24 against 28–31 M
/// vehicle-steps/s (the lanes' loops no longer came out as AVX2 code).
macro_rules! lane_entry_points {
    ($phase:ty) => {
        impl $phase {
            /// `out[i] = evaluate_within(point i of xs, budgets[i])` for
            /// every point, [`LANES`] simulated side by side; a lane whose
            /// simulation ends (or is cut short) takes the next point, so
            /// that lanes idle only at the end of the batch.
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

            /// `evaluate_in_lanes` compiled for AVX2.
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
        }
    };
}
pub(super) use lane_entry_points;

/// The points a lane loop works through (`evaluate_many`'s `xs`, one
/// point of `dim` values after another, and their `budgets`), handed to
/// the lanes in order.
pub(super) struct Batch<'a> {
    xs: &'a [f64],
    dim: usize,
    budgets: &'a [f64],
    handed: usize,
}

impl<'a> Batch<'a> {
    pub(super) fn new(xs: &'a [f64], dim: usize, budgets: &'a [f64]) -> Self {
        Batch {
            xs,
            dim,
            budgets,
            handed: 0,
        }
    }

    /// The next point not yet handed to a lane, if any.
    #[inline(always)]
    pub(super) fn take(&mut self) -> Option<usize> {
        let p = self.handed;
        (p < self.budgets.len()).then(|| {
            self.handed += 1;
            p
        })
    }

    /// Point `p`'s values.
    #[inline(always)]
    pub(super) fn point(&self, p: usize) -> &'a [f64] {
        &self.xs[p * self.dim..(p + 1) * self.dim]
    }

    /// Point `p`'s budget.
    #[inline(always)]
    pub(super) fn budget(&self, p: usize) -> f64 {
        self.budgets[p]
    }
}

/// Which vehicle's rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Vehicle {
    Uaav,
    Auv,
}

/// One vehicle's rows at a sampling moment: Eqs. 2–4 for the lanes in
/// `controlled` (those whose control applies from this moment), 5 or 10,
/// then 11 under water and 12 for the lanes in `active`.
#[inline(always)]
pub(super) fn vehicle_rows(
    c: &ConstraintSet,
    sink: &mut BudgetedLanes,
    vehicle: Vehicle,
    (s, u): (&State<Lanes>, &Control<Lanes>),
    controlled: Mask,
    active: Mask,
) {
    let water = s.position[2].test(|z| z >= 0.0);
    let (control, speed_family) = match vehicle {
        Vehicle::Uaav => (Family::ControlUaav, Family::SpeedUaav),
        Vehicle::Auv => (Family::ControlAuv, Family::SpeedAuv),
    };
    let rows = |limits: &Limits| (control_ratio(u, limits), speed(s.speed, limits.v_max));
    let (ratio, v) = if vehicle == Vehicle::Auv {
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
    sink.record(control, ratio, controlled);
    sink.record(speed_family, v, active);
    let mut under_water = [false; LANES];
    for i in 0..LANES {
        under_water[i] = active[i] & water[i];
    }
    if under_water.contains(&true) {
        for sphere in &c.debris {
            sink.record(Family::Debris, debris(s.position, sphere), under_water);
        }
    }
    sink.record(Family::Seabed, seabed(s.position, &c.seabed), active);
}

/// The pair's rows at a sampling moment (Eqs. 9, 13).
#[inline(always)]
pub(super) fn pair_rows(
    c: &ConstraintSet,
    sink: &mut BudgetedLanes,
    uaav: &State<Lanes>,
    auv: &State<Lanes>,
    active: Mask,
) {
    let margin = c.strict_margin_m;
    sink.record(
        Family::Submerged,
        submerged(uaav.position[2], margin),
        active,
    );
    sink.record(
        Family::Submerged,
        submerged(auv.position[2], margin),
        active,
    );
    sink.record(
        Family::Separation,
        separation(uaav, auv, c.d_safe_m),
        active,
    );
}

/// Both vehicles' states and carried attitudes in every lane (phase 2's
/// and the whole method's lanes).
pub(super) struct PairLanes {
    pub(super) uaav: State<Lanes>,
    pub(super) auv: State<Lanes>,
    uaav_attitude: Attitude<Lanes>,
    auv_attitude: Attitude<Lanes>,
}

impl PairLanes {
    /// Every lane at `(uaav, auv)`.
    pub(super) fn new(uaav: &State<f64>, auv: &State<f64>) -> Self {
        let (uaav, auv) = (uaav.lift::<Lanes>(), auv.lift::<Lanes>());
        PairLanes {
            uaav_attitude: Attitude::of(&uaav),
            auv_attitude: Attitude::of(&auv),
            uaav,
            auv,
        }
    }

    /// Lane `i` back at `(uaav, auv)`.
    pub(super) fn set_lane(&mut self, i: usize, uaav: &State<f64>, auv: &State<f64>) {
        self.uaav.set_lane(i, uaav);
        self.uaav_attitude.set_lane(i, &Attitude::of(uaav));
        self.auv.set_lane(i, auv);
        self.auv_attitude.set_lane(i, &Attitude::of(auv));
    }

    /// The UAAV's RK4 step over `h` in the lanes of `active`, with Eq. 6
    /// over the interval.
    #[inline(always)]
    pub(super) fn step_uaav(
        &mut self,
        c: &ConstraintSet,
        sink: &mut BudgetedLanes,
        (u, h): (&Control<Lanes>, Lanes),
        active: Mask,
    ) {
        let (next, attitude) = rk4_step_from(&self.uaav, &self.uaav_attitude, u, h);
        surface_rows(c, sink, &self.uaav, &next, active);
        self.uaav = State::select(active, &next, &self.uaav);
        self.uaav_attitude = Attitude::select(active, &attitude, &self.uaav_attitude);
    }

    /// The AUV's RK4 step over `h` in the lanes of `moving`.
    #[inline(always)]
    pub(super) fn step_auv(&mut self, (u, h): (&Control<Lanes>, Lanes), moving: Mask) {
        let (next, attitude) = rk4_step_from(&self.auv, &self.auv_attitude, u, h);
        self.auv = State::select(moving, &next, &self.auv);
        self.auv_attitude = Attitude::select(moving, &attitude, &self.auv_attitude);
    }
}

/// A lane's sampling moment `k`, and its point's final time split into
/// whole sampling intervals and a last, fractional step.
#[derive(Clone, Copy, Debug)]
pub(super) struct Clock {
    pub(super) k: usize,
    pub(super) tf: f64,
    pub(super) whole: usize,
    last_step: f64,
}

impl Clock {
    /// The clock of an idle lane.
    pub(super) const IDLE: Clock = Clock {
        k: 0,
        tf: 1.0,
        whole: 0,
        last_step: 0.0,
    };

    /// At moment 0 of a simulation to `tf` by steps of `dt`.
    pub(super) fn start(tf: f64, dt: f64) -> Self {
        let (whole, last_step) = split_final_time(tf, dt);
        Clock {
            k: 0,
            tf,
            whole,
            last_step,
        }
    }

    /// The step from moment `k`: `dt`, or the last step at the last whole
    /// moment.
    #[inline(always)]
    pub(super) fn step(&self, dt: f64) -> f64 {
        if self.k == self.whole {
            self.last_step
        } else {
            dt
        }
    }
}

/// Phase 2's and the whole method's lanes: both vehicles, the sink, the
/// held segments of the vehicles' controls (`G`: one segment for both
/// vehicles' six channels where they share a coordinate, as in phase 2,
/// or one per vehicle), and what each lane holds (`S`: the
/// transcription's slot).
pub(super) struct PairFlight<S, G> {
    pub(super) pair: PairLanes,
    pub(super) sink: BudgetedLanes,
    pub(super) segments: G,
    pub(super) slots: [S; LANES],
}

impl<S: Copy, G> PairFlight<S, G> {
    /// Every lane at `(uaav, auv)`, holding `idle` and no segment.
    pub(super) fn new(uaav: &State<f64>, auv: &State<f64>, idle: S, segments: G) -> Self {
        PairFlight {
            pair: PairLanes::new(uaav, auv),
            sink: BudgetedLanes::new([f64::INFINITY; LANES]),
            segments,
            slots: [idle; LANES],
        }
    }
}

/// A control of every lane from its three channels (q, r, a).
#[inline(always)]
pub(super) fn control_lanes([q, r, a]: [Lanes; 3]) -> Control<Lanes> {
    Control { q, r, a }
}

/// Eq. 6 over the UAAV's sampling interval from `from` to `to`.
#[inline(always)]
pub(super) fn surface_rows(
    c: &ConstraintSet,
    sink: &mut BudgetedLanes,
    from: &State<Lanes>,
    to: &State<Lanes>,
    active: Mask,
) {
    let (a, b) = surface_speed(from, to, c.v_cri_mps, c.z_cri_m);
    sink.record(Family::SurfaceSpeed, a, active);
    sink.record(Family::SurfaceSpeed, b, active);
}

/// For the lane tests: the static scenario with the UAAV starting at
/// `position_m`, at 10 m/s, climbing at 0.5 rad (diving once it turns).
#[cfg(test)]
pub(super) fn static_from(position_m: [f64; 3]) -> crate::scenario::Scenario {
    let file = format!("{}/scenarios/static.toml", env!("CARGO_MANIFEST_DIR"));
    let mut s = crate::scenario::Scenario::load(file.as_ref()).expect("the bundled scenario loads");
    s.uaav.start.position_m = position_m;
    (s.uaav.start.speed_mps, s.uaav.start.theta_rad) = (10.0, 0.5);
    s
}

/// For the phases' lane tests: evaluates 11 random points of `p` in its
/// box through `lanes` (a phase's portable lane code) and asserts that each
/// result is the point's own `evaluate_within` to the bit, within budgets
/// of ∞, 0 and 3 in turn; returns the results.
#[cfg(test)]
pub(super) fn assert_portable_lanes_match(
    p: &dyn nlp::Problem,
    seed: u64,
    lanes: impl Fn(&[f64], &[f64], &mut [nlp::Evaluation]),
) -> Vec<nlp::Evaluation> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (n, count) = (p.dim(), 11);
    let xs: Vec<f64> = (0..count * n)
        .map(|j| rng.random_range(p.lower()[j % n]..=p.upper()[j % n]))
        .collect();
    let budgets: Vec<f64> = (0..count)
        .map(|k| [f64::INFINITY, 0.0, 3.0][k % 3])
        .collect();
    let unset = nlp::Evaluation {
        objective: f64::NAN,
        violation: f64::NAN,
    };
    let mut out = vec![unset; count];
    lanes(&xs, &budgets, &mut out);
    for (k, e) in out.iter().enumerate() {
        let alone = p.evaluate_within(&xs[k * n..(k + 1) * n], budgets[k]);
        assert_eq!(
            e.objective.to_bits(),
            alone.objective.to_bits(),
            "point {k}"
        );
        assert_eq!(
            e.violation.to_bits(),
            alone.violation.to_bits(),
            "point {k}"
        );
    }
    out
}
