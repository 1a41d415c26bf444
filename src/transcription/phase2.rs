//! Phase 2 (SPEC §4–5): from phase 1's end both vehicles travel under water
//! and strike the target at one shared final time tf2 (Eq. 8). Decision
//! vector: `D` values each of q_U, r_U, a_U, q_A, r_A, a_A collocated by
//! time over [0, tf2], then tf2 itself (6D + 1 values).
//! J2 = max(‖p_U − p_T‖, ‖p_A − p_T‖) at tf2 (Eq. 16, choice).

mod lanes;

use super::derivatives::linearize_with;
use super::lifted::{local_state, Block, BlockOut};
use super::{
    box_implies, control_at, control_local, final_time_cell, row_slots, smooth_cell,
    split_final_time, DecisionBox,
};
use super::{Collocation, RowBudget, Sample, Transcription};
use crate::model::real::{norm3, sub3};
use crate::model::{rk4_step, ConstraintSet, Integrator, Real, Sink, State};
use crate::scenario::Scenario;
use crate::target::Track;

/// The phase-2 transcription from given initial states.
#[derive(Clone, Debug)]
pub struct Phase2 {
    constraints: ConstraintSet,
    uaav0: State<f64>,
    auv0: State<f64>,
    start_time: f64,
    target: Track,
    collocation: Collocation,
    dt: f64,
    bounds: DecisionBox,
    /// Rows of the longest trajectory the final-time box allows.
    slots: usize,
    rows: RowBudget,
}

/// Both vehicles at the strike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strike<T> {
    /// tf2, the phase's duration (s).
    pub duration: T,
    pub uaav: State<T>,
    pub auv: State<T>,
    /// Planned target centre at the strike (m).
    pub target: [T; 3],
}

impl<T: Real> Strike<T> {
    /// The objective terms `p_U − p_T` and `p_A − p_T` at the strike, whose
    /// larger norm is J2 (Eq. 16).
    pub fn terms(&self) -> Vec<T> {
        let mut t = sub3(self.uaav.position, self.target).to_vec();
        t.extend(sub3(self.auv.position, self.target));
        t
    }

    /// J2 against the planned target (Eq. 16).
    pub fn j2(&self) -> T {
        let u = norm3(sub3(self.uaav.position, self.target));
        let a = norm3(sub3(self.auv.position, self.target));
        u.max(a)
    }
}

impl Strike<f64> {
    /// J2 against another track of the target, at the same mission time.
    pub fn j2_against(&self, track: &Track, mission_time: f64) -> f64 {
        let p = track.position(mission_time);
        let u = norm3(sub3(self.uaav.position, p));
        let a = norm3(sub3(self.auv.position, p));
        u.max(a)
    }
}

impl Phase2 {
    /// The same transcription with the refinement's row budget.
    pub fn with_rows(self, rows: RowBudget) -> Self {
        Self { rows, ..self }
    }

    /// Phase 2 of `scenario` starting at mission time `start_time` from the
    /// given states, planned against `target`; tf2 boxed by
    /// [`super::final_time_box::phase2_box`] (from these states and this
    /// track unless the scenario sets the bounds).
    pub fn new(
        scenario: &Scenario,
        points: usize,
        start: (State<f64>, State<f64>),
        start_time: f64,
        target: Track,
    ) -> Self {
        let mut bounds = DecisionBox::default();
        bounds.controls(&scenario.uaav.water, points);
        bounds.controls(&scenario.auv.limits, points);
        let (tf_min, tf_max) =
            super::final_time_box::phase2_box(scenario, (&start.0, &start.1), start_time, &target);
        bounds.final_time_between(tf_min, tf_max);
        Phase2 {
            constraints: scenario.constraints(),
            uaav0: start.0,
            auv0: start.1,
            start_time,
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

    /// The box of tf2 (s).
    pub fn final_time_box(&self) -> (f64, f64) {
        self.bounds.final_time()
    }

    /// Mission time at which the phase starts (tf1).
    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    /// Widens the box of tf2 to hold `tf` (s): a replan of the closed loop
    /// must be able to keep its warm start's final time, which a box
    /// derived for a strike at the bound may exclude.
    pub fn include_final_time(&mut self, tf: f64) {
        self.bounds.include_final_time(tf);
    }

    /// The plan `x` from phase time `elapsed` on, as a decision vector of a
    /// phase 2 of `points` points over the remaining `tf2 − elapsed`: each
    /// control channel read (Eq. 19) at the new collocation points' times
    /// (the closed loop's warm start, "the previous plan shifted in time").
    pub fn shifted(&self, x: &[f64], elapsed: f64, points: usize) -> Vec<f64> {
        let d = self.collocation.points();
        let tf = x[6 * d];
        let remaining = tf - elapsed;
        let nodes = Collocation::new(points);
        let at: Vec<_> = nodes
            .nodes()
            .iter()
            .map(|u| self.collocation.locate((elapsed + u * remaining) / tf))
            .collect();
        let mut out = Vec::with_capacity(6 * points + 1);
        for first in [0, 3] {
            let controls: Vec<_> = at.iter().map(|s| control_at(s, x, d, first)).collect();
            out.extend(controls.iter().map(|u| u.q));
            out.extend(controls.iter().map(|u| u.r));
            out.extend(controls.iter().map(|u| u.a));
        }
        out.push(remaining);
        out
    }

    /// The planned target track.
    pub fn target(&self) -> &Track {
        &self.target
    }

    /// The planned target centre at phase time `tf`.
    fn target_at<T: Real>(&self, tf: T) -> [T; 3] {
        self.target.position_at(tf + self.start_time)
    }
}

impl Transcription for Phase2 {
    type End<T: Real> = Strike<T>;

    /// Simulates both vehicles over [0, tf2], streaming every constraint
    /// into `sink`: Eqs. 3–5, 9–13 at every sampling moment, Eq. 6 over
    /// every interval, Eq. 14 at tf2.
    fn simulate<T: Real, S: Sink<T>>(&self, x: &[T], sink: &mut S) -> Strike<T> {
        let d = self.collocation.points();
        let tf = x[6 * d];
        let (whole, remainder) = split_final_time(tf, self.dt);
        let mut uaav = self.uaav0.lift::<T>();
        let mut auv = self.auv0.lift::<T>();
        let (mut uaav_rk4, mut auv_rk4) = (Integrator::new(&uaav), Integrator::new(&auv));
        let c = &self.constraints;
        for k in 0..=whole {
            if sink.exhausted() {
                break;
            }
            let t = k as f64 * self.dt;
            let segment = self.collocation.locate(T::cst(t) / tf);
            let (uu, ua) = (control_at(&segment, x, d, 0), control_at(&segment, x, d, 3));
            sink.sample(T::cst(self.start_time + t), (&uaav, &uu), (&auv, &ua));
            c.uaav_sample(sink, &uaav, Some(&uu));
            c.auv_sample(sink, &auv, Some(&ua));
            c.pair_sample(sink, &uaav, &auv);
            let h = if k == whole {
                remainder
            } else {
                T::cst(self.dt)
            };
            let next = uaav_rk4.step(&uaav, &uu, h);
            c.surface_interval(sink, &uaav, &next);
            uaav = next;
            auv = auv_rk4.step(&auv, &ua, h);
        }
        let segment = self.collocation.locate(T::cst(1.0));
        let (uu, ua) = (control_at(&segment, x, d, 0), control_at(&segment, x, d, 3));
        sink.sample(tf + self.start_time, (&uaav, &uu), (&auv, &ua));
        c.uaav_sample(sink, &uaav, None);
        c.auv_sample(sink, &auv, None);
        c.pair_sample(sink, &uaav, &auv);
        c.strike(sink, &uaav, &auv);
        Strike {
            duration: tf,
            uaav,
            auv,
            target: self.target_at(tf),
        }
    }

    /// J2 against the planned target (Eq. 16).
    fn objective(&self, _x: &[f64], strike: &Strike<f64>) -> f64 {
        strike.j2()
    }
}

impl nlp::Problem for Phase2 {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.bounds.view()
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        self.evaluation(x)
    }
    fn evaluate_within(&self, x: &[f64], budget: f64) -> nlp::Evaluation {
        self.evaluation_within(x, budget)
    }
    /// [`crate::model::LANES`] points side by side (`phase2/lanes.rs`).
    fn evaluate_many(&self, xs: &[f64], budgets: &[f64], out: &mut [nlp::Evaluation]) {
        self.evaluate_in_lanes(xs, budgets, out);
    }
}

/// The first-order model the refinement linearises: J2 as the larger of
/// two 3-vector norms, every constraint row of [`Phase2::simulate`], tf2
/// boxed to its sampling interval.
impl nlp::Smooth for Phase2 {
    fn term_dims(&self) -> &[usize] {
        &[3, 3]
    }
    fn n_constraints(&self) -> usize {
        self.slots.min(self.rows.max_rows)
    }
    fn linearize(&self, x: &[f64], out: &mut nlp::Linearization) {
        linearize_with(x, self.rows.backoff, out, |xd, sink| {
            self.simulate(xd, sink).terms()
        });
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        let tf = x[x.len() - 1];
        let cell = smooth_cell(
            tf,
            self.dt,
            0.0,
            self.collocation.nodes(),
            final_time_cell(tf, self.dt),
        );
        self.bounds.region(cell, lower, upper);
    }
}

/// One block of the lifted phase 2 (see [`super::lifted`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase2Block {
    /// One RK4 step of a vehicle (0 the UAAV, 1 the AUV) from moment `k`
    /// with that moment's own constraints (Eqs. 3–5, 6, 10–12); its control
    /// reads collocation segment `segment`. Inputs: the state, the six
    /// collocation values, tf2.
    Step {
        vehicle: usize,
        k: usize,
        segment: usize,
    },
    /// The pair's constraints at one moment (Eqs. 9, 13). Inputs: both states.
    Pair,
    /// The strike: both vehicles' constraints at tf2, Eq. 14 and the
    /// objective terms (Eq. 16). Inputs: both states, tf2.
    Final,
}

impl super::lifted::Blocks for Phase2 {
    type Kind = Phase2Block;

    fn block_term_dims(&self) -> &[usize] {
        &[3, 3]
    }

    fn row_budget(&self) -> &super::RowBudget {
        &self.rows
    }

    fn trajectories(&self, x: &[f64]) -> Vec<Vec<State<f64>>> {
        let (_, recorder) = self.record(x);
        let uaav = recorder.samples.iter().map(|s| s.uaav).collect();
        let auv = recorder.samples.iter().map(|s| s.auv).collect();
        let mut trajectories = vec![uaav, auv];
        if let Some(steps) = self.rows.subgrid() {
            let tf = x[x.len() - 1];
            trajectories.extend(subgrid_trajectories(&recorder.samples, steps, tf, self.dt));
        }
        trajectories
    }

    fn blocks(&self, x: &[f64], trajectories: &[Vec<State<f64>>]) -> Vec<Block<Phase2Block>> {
        use super::lifted::Input;
        let d = self.collocation.points();
        let tf = Input::Decision(6 * d);
        let moments = trajectories[0].len() - 1;
        let state = |vehicle, moment| Input::State { vehicle, moment };
        let mut blocks = Vec::with_capacity(3 * moments + 1);
        for k in 0..moments {
            let t = k as f64 * self.dt;
            let segment = self.collocation.locate(t / x[6 * d]).index;
            for vehicle in 0..2 {
                let mut inputs = vec![state(vehicle, k)];
                inputs.extend(super::segment_inputs(d, 3 * vehicle, segment));
                inputs.push(tf);
                blocks.push(Block {
                    kind: Phase2Block::Step {
                        vehicle,
                        k,
                        segment,
                    },
                    inputs,
                });
            }
            blocks.push(Block {
                kind: Phase2Block::Pair,
                inputs: vec![state(0, k), state(1, k)],
            });
            for j in 1..self.rows.subgrid().unwrap_or(0) {
                let inner = |vehicle| state(subgrid_vehicle(j, vehicle), k + 1);
                blocks.push(Block {
                    kind: Phase2Block::Pair,
                    inputs: vec![inner(0), inner(1)],
                });
            }
        }
        blocks.push(Block {
            kind: Phase2Block::Final,
            inputs: vec![state(0, moments), state(1, moments), tf],
        });
        blocks
    }

    fn evaluate_block<T: Real>(&self, kind: &Phase2Block, local: &[T], out: &mut BlockOut<T>) {
        let c = &self.constraints;
        match *kind {
            Phase2Block::Step {
                vehicle,
                k,
                segment,
            } => {
                let s = local_state(&local[..6]);
                let tf = local[12];
                let (whole, remainder) = split_final_time(tf, self.dt);
                let t = k as f64 * self.dt;
                let at = self.collocation.segment(segment, T::cst(t) / tf);
                let u = control_local(&at, &local[6..12]);
                let h = if k == whole {
                    remainder
                } else {
                    T::cst(self.dt)
                };
                let next = rk4_step(&s, &u, h);
                if let Some(steps) = self.rows.subgrid() {
                    super::subgrid_inner(c, out, (&s, &u, h), steps, |out, j, inner| {
                        out.defect(subgrid_vehicle(j, vehicle), k + 1, inner)
                    });
                }
                if vehicle == 0 {
                    let implied = box_implies(c.uaav_limits(&s.re()), &c.uaav_water);
                    c.uaav_sample(out, &s, (!implied).then_some(&u));
                    c.surface_interval(out, &s, &next);
                } else {
                    c.auv_sample(out, &s, None);
                }
                out.defect(vehicle, k + 1, next);
            }
            Phase2Block::Pair => {
                c.pair_sample(out, &local_state(&local[..6]), &local_state(&local[6..12]));
            }
            Phase2Block::Final => strike_block(c, local, self.target_at(local[12]), out),
        }
    }
}

/// The strike block of a lifted mission: both vehicles' rows at the
/// final time, Eqs. 9, 13 and 14, and the objective terms (Eq. 16)
/// against `target`. Inputs: both states, the final time.
pub(super) fn strike_block<T: Real>(
    c: &ConstraintSet,
    local: &[T],
    target: [T; 3],
    out: &mut BlockOut<T>,
) {
    let (uaav, auv) = (local_state(&local[..6]), local_state(&local[6..12]));
    c.uaav_sample(out, &uaav, None);
    c.auv_sample(out, &auv, None);
    c.pair_sample(out, &uaav, &auv);
    c.strike(out, &uaav, &auv);
    let strike = Strike {
        duration: local[12],
        uaav,
        auv,
        target,
    };
    out.terms(strike.terms());
}

/// The lifted trajectory of sub-grid moment `j` (1 ≤ j < n) of `vehicle`:
/// its moment `k + 1` is the state `j` sub-steps into interval `k`.
fn subgrid_vehicle(j: usize, vehicle: usize) -> usize {
    2 * j + vehicle
}

/// The sub-grid states of both vehicles, in [`subgrid_vehicle`] order
/// (moment 0 a placeholder, never lifted): RK4 in `steps` sub-steps of
/// every sampling interval with its held controls, as the step blocks
/// integrate them.
fn subgrid_trajectories(
    samples: &[Sample],
    steps: usize,
    tf: f64,
    dt: f64,
) -> Vec<Vec<State<f64>>> {
    let (whole, remainder) = split_final_time(tf, dt);
    let mut out = vec![vec![samples[0].uaav; samples.len()]; 2 * (steps - 1)];
    for (k, a) in samples[..samples.len() - 1].iter().enumerate() {
        let h = (if k == whole { remainder } else { dt }) / steps as f64;
        let (mut u, mut v) = (a.uaav, a.auv);
        for j in 1..steps {
            u = rk4_step(&u, &a.uaav_control, h);
            v = rk4_step(&v, &a.auv_control, h);
            out[subgrid_vehicle(j, 0) - 2][k + 1] = u;
            out[subgrid_vehicle(j, 1) - 2][k + 1] = v;
        }
    }
    out
}

/// The second-order model of the refinement: the states lifted (SPEC §5),
/// every row, tf2 boxed to its smooth cell as for [`nlp::Smooth`].
impl nlp::Lifted for Phase2 {
    fn term_dims(&self) -> &[usize] {
        &[3, 3]
    }
    fn model(&self, x: &[f64], multipliers: Option<&nlp::Multipliers>, out: &mut nlp::SparseModel) {
        super::lifted::model(self, x, multipliers, out);
    }
    fn values(&self, x: &[f64], out: &mut nlp::RowValues) {
        super::lifted::values(self, x, out);
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        let tf = x[x.len() - 1];
        let cell = super::lifted_cell(tf, self.dt, 0.0, self.collocation.nodes());
        self.bounds.region(cell, lower, upper);
    }
}
