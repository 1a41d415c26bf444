//! Phase 1 (SPEC §4–5): the UAAV dives from the air to meet the static AUV.
//! Decision vector: `D` values each of q_U, r_U, a_U collocated by height
//! over [z_U(t0), z_end] (Eqs. 17–19); J1 = tf1 (Eq. 15), the first
//! sampling moment at which Eq. 7 holds.

mod lanes;

use super::{control_at, envelope, split_final_time, Collocation, DecisionBox, Transcription};
use crate::model::{ConstraintSet, Control, Family, Integrator, Real, Sink, State};
use crate::scenario::Scenario;

/// The phase-1 transcription.
#[derive(Clone, Debug)]
pub struct Phase1 {
    pub(super) constraints: ConstraintSet,
    pub(super) uaav0: State<f64>,
    pub(super) auv0: State<f64>,
    pub(super) collocation: Collocation,
    z_start: f64,
    z_end: f64,
    pub(super) dt: f64,
    max_time: f64,
    pub(super) bounds: DecisionBox,
}

/// How a phase-1 simulation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase1End<T> {
    /// tf1 (s), or `None` when Eq. 7 never held by `max_time`.
    pub contact_time: Option<f64>,
    /// The UAAV at the last simulated moment.
    pub uaav: State<T>,
}

impl Phase1 {
    /// Phase 1 of `scenario` with `points` collocation points.
    pub fn new(scenario: &Scenario, points: usize) -> Self {
        let limits = envelope(&scenario.uaav.air, &scenario.uaav.water);
        let mut bounds = DecisionBox::default();
        bounds.controls(&limits, points);
        let uaav0 = scenario.uaav.start.state();
        Phase1 {
            constraints: scenario.constraints(),
            uaav0,
            auv0: scenario.auv.start.state(),
            collocation: Collocation::new(points),
            z_start: uaav0.position[2],
            z_end: scenario.phase1.z_end_m,
            dt: scenario.mission.dt_s,
            max_time: scenario.phase1.max_time_s,
            bounds,
        }
    }

    /// The UAAV's control at depth `z`: interpolated by height, end values
    /// held above z_U(t0) and below z_end (Eq. 19).
    fn control<T: Real>(&self, x: &[T], z: T) -> Control<T> {
        control_at(&self.segment_at(z), x, self.collocation.points(), 0)
    }

    /// Where depth `z` falls in the height collocation (Eq. 18).
    pub(super) fn segment_at<T: Real>(&self, z: T) -> super::collocation::Segment<T> {
        self.collocation.locate(self.unit_height(z))
    }

    /// Depth `z` as the collocation's unit coordinate.
    pub(super) fn unit_height<T: Real>(&self, z: T) -> T {
        (z - self.z_start) / (self.z_end - self.z_start)
    }

    /// Simulates phase 1 to the fixed final time `tf` (the last interval
    /// may be fractional), streaming every constraint into `sink`, Eq. 7
    /// at `tf` included; returns the UAAV at `tf`.
    pub fn simulate_to<T: Real, S: Sink<T>>(&self, x: &[T], tf: T, sink: &mut S) -> State<T> {
        let auv = self.auv0.lift::<T>();
        let still = Control::zero();
        self.constraints.auv_sample(sink, &auv, Some(&still));
        let (whole, last) = split_final_time(tf, self.dt);
        let mut s = self.uaav0.lift::<T>();
        let mut rk4 = Integrator::new(&s);
        for k in 0..=whole {
            let u = self.control(x, s.z());
            sink.sample(T::cst(k as f64 * self.dt), (&s, &u), (&auv, &still));
            self.constraints.uaav_sample(sink, &s, Some(&u));
            let h = if k == whole { last } else { T::cst(self.dt) };
            let next = rk4.step(&s, &u, h);
            self.constraints.surface_interval(sink, &s, &next);
            s = next;
        }
        let u = self.control(x, s.z());
        sink.sample(tf, (&s, &u), (&auv, &still));
        self.constraints.uaav_sample(sink, &s, None);
        sink.constraint(Family::Contact, self.constraints.contact(&s, &auv));
        s
    }

    /// The AUV's state during phase 1.
    pub fn auv_start(&self) -> State<f64> {
        self.auv0
    }

    /// Sampling interval (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
}

impl Transcription for Phase1 {
    type End<T: Real> = Phase1End<T>;

    /// Simulates phase 1 from t0 until contact or `max_time`, streaming
    /// every constraint into `sink`. The AUV is static throughout.
    fn simulate<T: Real, S: Sink<T>>(&self, x: &[T], sink: &mut S) -> Phase1End<T> {
        let auv = self.auv0.lift::<T>();
        let still = Control::zero();
        self.constraints.auv_sample(sink, &auv, Some(&still));
        let mut s = self.uaav0.lift::<T>();
        let mut rk4 = Integrator::new(&s);
        let mut miss = f64::INFINITY;
        let mut k = 0usize;
        loop {
            if sink.exhausted() {
                return Phase1End {
                    contact_time: None,
                    uaav: s,
                };
            }
            let t = k as f64 * self.dt;
            let u = self.control(x, s.z());
            let contact = self.constraints.contact(&s, &auv);
            let last = contact.re() <= 0.0 || t + self.dt > self.max_time + 1e-9;
            sink.sample(T::cst(t), (&s, &u), (&auv, &still));
            self.constraints
                .uaav_sample(sink, &s, (!last).then_some(&u));
            if contact.re() <= 0.0 {
                sink.constraint(Family::Contact, contact);
                return Phase1End {
                    contact_time: Some(t),
                    uaav: s,
                };
            }
            miss = miss.min(contact.re());
            if last {
                sink.constraint(Family::Contact, T::cst(miss));
                return Phase1End {
                    contact_time: None,
                    uaav: s,
                };
            }
            let next = rk4.step(&s, &u, T::cst(self.dt));
            self.constraints.surface_interval(sink, &s, &next);
            s = next;
            k += 1;
        }
    }

    /// J1 = tf1 (Eq. 15); a phase without contact scores `max_time` and is
    /// infeasible, its miss distance counting in the violation.
    fn objective(&self, _x: &[f64], end: &Phase1End<f64>) -> f64 {
        end.contact_time.unwrap_or(self.max_time)
    }
}

impl nlp::Problem for Phase1 {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.bounds.view()
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        self.evaluation(x)
    }
    fn evaluate_within(&self, x: &[f64], budget: f64) -> nlp::Evaluation {
        self.evaluation_within(x, budget)
    }
    /// [`crate::model::LANES`] points side by side (`phase1/lanes.rs`).
    fn evaluate_many(&self, xs: &[f64], budgets: &[f64], out: &mut [nlp::Evaluation]) {
        self.evaluate_in_lanes(xs, budgets, out);
    }
}
