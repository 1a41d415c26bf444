//! The whole method (SPEC §1, §5): the mission as one process with one set
//! of Chebyshev-by-time collocation points. The UAAV's controls span
//! [0, tf]; the AUV stays static until the contact moment t_c, the first
//! sampling moment at which Eq. 7 holds, and its controls span [t_c, tf].
//! Decision vector: `D` values each of q_U, r_U, a_U, q_A, r_A, a_A, then
//! tf (6D + 1 values, the same layout as phase 2). J2 at tf (Eq. 16).

mod lanes;

use super::derivatives::linearize_with;
use super::phase2::Strike;
use super::{
    control_at, envelope, split_final_time, Collocation, DecisionBox, Transcription, Violations,
};
use super::{final_time_cell, row_slots, smooth_cell, RowBudget};
use crate::model::{ConstraintSet, Control, Family, Integrator, Real, Sink, State};
use crate::scenario::Scenario;
use crate::target::Track;

/// The whole-mission transcription.
#[derive(Clone, Debug)]
pub struct Whole {
    constraints: ConstraintSet,
    uaav0: State<f64>,
    auv0: State<f64>,
    target: Track,
    collocation: Collocation,
    dt: f64,
    bounds: DecisionBox,
    /// Rows of the longest trajectory the final-time box allows.
    slots: usize,
    rows: RowBudget,
}

/// How a whole-mission simulation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WholeEnd<T> {
    /// t_c (s), or `None` when Eq. 7 never held by tf.
    pub contact_time: Option<f64>,
    /// Both vehicles at tf.
    pub strike: Strike<T>,
}

impl<T: Real> WholeEnd<T> {
    /// The end at `tf` with both vehicles' states, against `target`.
    pub(super) fn new(
        contact_time: Option<f64>,
        tf: T,
        (uaav, auv): (State<T>, State<T>),
        target: &Track,
    ) -> Self {
        WholeEnd {
            contact_time,
            strike: Strike {
                duration: tf,
                uaav,
                auv,
                target: target.position_at(tf),
            },
        }
    }
}

impl Whole {
    /// The same transcription with the refinement's row budget.
    pub fn with_rows(self, rows: RowBudget) -> Self {
        Self { rows, ..self }
    }

    /// The whole mission of `scenario` with `points` collocation points,
    /// planned against `target`; tf boxed by
    /// [`super::final_time_box::whole_box`].
    pub fn new(scenario: &Scenario, points: usize, target: Track) -> Self {
        let mut bounds = DecisionBox::default();
        bounds.controls(&envelope(&scenario.uaav.air, &scenario.uaav.water), points);
        bounds.controls(&scenario.auv.limits, points);
        let (tf_min, tf_max) = super::final_time_box::whole_box(scenario, &target);
        bounds.final_time_between(tf_min, tf_max);
        Whole {
            constraints: scenario.constraints(),
            uaav0: scenario.uaav.start.state(),
            auv0: scenario.auv.start.state(),
            target,
            collocation: Collocation::new(points),
            dt: scenario.mission.dt_s,
            slots: row_slots(
                (tf_max / scenario.mission.dt_s).ceil() as usize + 1,
                scenario.debris.len(),
            ),
            rows: RowBudget::default(),
            bounds,
        }
    }

    /// The box of tf (s).
    pub fn final_time_box(&self) -> (f64, f64) {
        self.bounds.final_time()
    }

    /// Eq. 7 at mission time `t`, before contact: `Some(t)` (and the row)
    /// when it holds, else `None`, `miss` keeping the closest approach.
    #[inline(always)]
    fn contact_at<T: Real, S: Sink<T>>(
        &self,
        sink: &mut S,
        (uaav, auv): (&State<T>, &State<T>),
        t: T,
        miss: &mut Option<T>,
    ) -> Option<f64> {
        let value = self.constraints.contact(uaav, auv);
        if value.re() <= 0.0 {
            sink.constraint(Family::Contact, value);
            return Some(t.re());
        }
        *miss = Some(nearer(*miss, value));
        None
    }

    /// The rows after the last simulated moment: the closest approach as
    /// Eq. 7's row when there was no contact, and Eq. 14.
    #[inline(always)]
    fn closing_rows<T: Real, S: Sink<T>>(
        &self,
        sink: &mut S,
        (uaav, auv): (&State<T>, &State<T>),
        contact: Option<f64>,
        miss: Option<T>,
    ) {
        if contact.is_none() {
            sink.constraint(Family::Contact, miss.unwrap_or(T::cst(f64::INFINITY)));
        }
        self.constraints.strike(sink, uaav, auv);
    }

    /// The AUV's control at mission time `t`: zero before contact, then
    /// collocated by time over [t_c, tf].
    fn auv_control<T: Real>(&self, x: &[T], t: T, tf: T, contact: Option<f64>) -> Control<T> {
        match contact {
            None => Control::zero(),
            Some(tc) => control_at(
                &self.collocation.locate(auv_unit_time(t, tf, T::cst(tc))),
                x,
                self.collocation.points(),
                3,
            ),
        }
    }
}

/// The closest approach so far: `miss`, or `value` when nearer (or when
/// `miss` is unset or NaN).
#[inline(always)]
fn nearer<T: Real>(miss: Option<T>, value: T) -> T {
    match miss {
        Some(m) if m.re() <= value.re() => m,
        _ => value,
    }
}

/// Mission time `t` as the AUV's collocation coordinate over [t_c, tf]:
/// `(t − t_c) / (tf − t_c)`, 1 when that span is empty (here and in
/// [`super::WholeFreeContact`]).
#[inline(always)]
pub(super) fn auv_unit_time<T: Real>(t: T, tf: T, tc: T) -> T {
    let span = tf - tc;
    if span.re() > 0.0 {
        (t - tc) / span
    } else {
        T::cst(1.0)
    }
}

impl Transcription for Whole {
    type End<T: Real> = WholeEnd<T>;

    /// Simulates the mission over [0, tf], streaming every constraint into
    /// `sink`: the UAAV's own constraints throughout (Eqs. 2–3, 5, 6, 11,
    /// 12), the AUV's (Eqs. 4, 10–12), the pair's (Eqs. 9, 13) from t_c on,
    /// Eq. 7 at t_c and Eq. 14 at tf.
    fn simulate<T: Real, S: Sink<T>>(&self, x: &[T], sink: &mut S) -> WholeEnd<T> {
        let d = self.collocation.points();
        let tf = x[6 * d];
        let (whole, remainder) = split_final_time(tf, self.dt);
        let steps = whole + 1;
        let c = &self.constraints;
        let (mut uaav, mut auv) = (self.uaav0.lift::<T>(), self.auv0.lift::<T>());
        let (mut uaav_rk4, mut auv_rk4) = (Integrator::new(&uaav), Integrator::new(&auv));
        let mut contact: Option<f64> = None;
        let mut miss: Option<T> = None;
        for k in 0..=steps {
            if sink.exhausted() {
                break;
            }
            let last = k == steps;
            let t = if last { tf } else { T::cst(k as f64 * self.dt) };
            if contact.is_none() {
                contact = self.contact_at(sink, (&uaav, &auv), t, &mut miss);
            }
            let uu = control_at(&self.collocation.locate(t / tf), x, d, 0);
            let ua = self.auv_control(x, t, tf, contact);
            sink.sample(t, (&uaav, &uu), (&auv, &ua));
            c.uaav_sample(sink, &uaav, (!last).then_some(&uu));
            c.auv_sample(sink, &auv, (!last).then_some(&ua));
            if contact.is_some() {
                c.pair_sample(sink, &uaav, &auv);
            }
            if last {
                break;
            }
            let h = if k == whole {
                remainder
            } else {
                T::cst(self.dt)
            };
            let next = uaav_rk4.step(&uaav, &uu, h);
            c.surface_interval(sink, &uaav, &next);
            uaav = next;
            if contact.is_some() {
                auv = auv_rk4.step(&auv, &ua, h);
            }
        }
        self.closing_rows(sink, (&uaav, &auv), contact, miss);
        WholeEnd::new(contact, tf, (uaav, auv), &self.target)
    }

    /// J2 against the planned target (Eq. 16).
    fn objective(&self, _x: &[f64], end: &WholeEnd<f64>) -> f64 {
        end.strike.j2()
    }
}

impl nlp::Problem for Whole {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.bounds.view()
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        self.evaluation(x)
    }
    fn evaluate_within(&self, x: &[f64], budget: f64) -> nlp::Evaluation {
        self.evaluation_within(x, budget)
    }
    /// [`crate::model::LANES`] points side by side (`whole/lanes.rs`).
    fn evaluate_many(&self, xs: &[f64], budgets: &[f64], out: &mut [nlp::Evaluation]) {
        self.evaluate_in_lanes(xs, budgets, out);
    }
}

/// The refinement's model of the whole mission. The contact moment t_c is
/// decided on the real part, so the linearisation holds t_c fixed; a step
/// that moves it is judged on the re-simulated transcription.
impl nlp::Smooth for Whole {
    fn term_dims(&self) -> &[usize] {
        &[3, 3]
    }
    fn n_constraints(&self) -> usize {
        self.slots.min(self.rows.max_rows)
    }
    fn linearize(&self, x: &[f64], out: &mut nlp::Linearization) {
        linearize_with(x, self.rows.backoff, out, |xd, sink| {
            self.simulate(xd, sink).strike.terms()
        });
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        let tf = x[x.len() - 1];
        let nodes = self.collocation.nodes();
        let mut cell = smooth_cell(tf, self.dt, 0.0, nodes, final_time_cell(tf, self.dt));
        if let Some(tc) = self.simulate(x, &mut Violations::default()).contact_time {
            cell = smooth_cell(tf, self.dt, tc, nodes, cell);
        }
        self.bounds.region(cell, lower, upper);
    }
}
