//! The whole method with a free, continuous contact time, for the
//! refinement (SPEC §5: "+ t_c where it is made a decision variable"; issue
//! 8: the contact of [`Whole`] falls on the first sampling moment at which
//! Eq. 7 holds, a step function of the decision vector that no gradient
//! method can move).
//!
//! Decision vector: [`Whole`]'s 6D + 1 values (the UAAV's and the AUV's
//! collocated controls, tf), then t_c. The AUV waits at its start until
//! t_c and its controls are collocated by time over [t_c, tf]; Eq. 7 must
//! hold at t_c. The contact moment is a sampling moment of both vehicles:
//! the mission's moments are the whole Δt moments up to tf, t_c between
//! two of them, and tf last; the UAAV's interval that holds t_c is split
//! there, each part with the control held at its start (SPEC §2). With
//! t_c on a whole moment `kΔt` this is [`Whole`] with contact at `k` (the
//! split leaves a step of length zero), so a PSO result extended by its
//! contact moment is the same trajectory.

use super::derivatives::linearize_with;
use super::lifted::{local_state, Block, BlockOut, Input};
use super::whole::{auv_unit_time, WholeEnd};
use super::{box_implies, control_at, control_local, envelope, split_final_time};
use super::{segment_inputs, Collocation, RowBudget, Transcription, Whole};
use crate::model::State;
use crate::model::{rk4_step, ConstraintSet, Control, Family, Integrator, Limits, Real, Sink};
use crate::scenario::Scenario;
use crate::target::Track;

/// The whole mission with t_c a decision variable.
#[derive(Clone, Debug)]
pub struct WholeFreeContact {
    constraints: ConstraintSet,
    uaav0: State<f64>,
    auv0: State<f64>,
    target: Track,
    collocation: Collocation,
    dt: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    rows: RowBudget,
    /// The UAAV's control box: the larger of the air and water limits.
    envelope: Limits,
}

/// The sampling moments of a mission to `tf` with contact at `tc` (real
/// parts): `whole` full Δt intervals before tf's last one, t_c after
/// moment `before`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Grid {
    whole: usize,
    before: usize,
}

impl Grid {
    fn of(tf: f64, tc: f64, dt: f64) -> Grid {
        let (whole, _) = split_final_time(tf, dt);
        let before = (tc.min(tf).max(0.0) / dt).floor() as usize;
        Grid {
            whole,
            before: before.min(whole),
        }
    }

    /// Number of moments: the whole ones, t_c and tf.
    fn len(&self) -> usize {
        self.whole + 3
    }

    /// Index of the contact moment.
    fn contact(&self) -> usize {
        self.before + 1
    }

    /// Mission time of moment `i`.
    fn time<T: Real>(&self, i: usize, tf: T, tc: T, dt: f64) -> T {
        if i <= self.before {
            T::cst(i as f64 * dt)
        } else if i == self.contact() {
            tc
        } else if i < self.len() - 1 {
            T::cst((i - 1) as f64 * dt)
        } else {
            tf
        }
    }
}

impl WholeFreeContact {
    /// The whole mission of `scenario` with `points` collocation points
    /// against `target`: tf boxed as for [`Whole`], t_c in [0, tf's upper
    /// end] (t_c ≤ tf is a row).
    pub fn new(scenario: &Scenario, points: usize, target: Track) -> Self {
        let whole = Whole::new(scenario, points, target);
        let bounds = nlp::Problem::bounds(&whole);
        let (mut lower, mut upper) = (bounds.lower.to_vec(), bounds.upper.to_vec());
        lower.push(0.0);
        upper.push(whole.final_time_box().1);
        WholeFreeContact {
            constraints: scenario.constraints(),
            uaav0: scenario.uaav.start.state(),
            auv0: scenario.auv.start.state(),
            target,
            collocation: Collocation::new(points),
            dt: scenario.mission.dt_s,
            lower,
            upper,
            rows: RowBudget::default(),
            envelope: envelope(&scenario.uaav.air, &scenario.uaav.water),
        }
    }

    /// The same transcription with the refinement's row budget (its
    /// sub-grid rows are not emitted here).
    pub fn with_rows(self, rows: RowBudget) -> Self {
        Self { rows, ..self }
    }

    /// A decision vector of [`Whole`] extended by its contact moment.
    pub fn extend(x: &[f64], tc: f64) -> Vec<f64> {
        let mut v = x.to_vec();
        v.push(tc);
        v
    }

    /// `x` with its final time moved to `tf` and the mission re-timed
    /// around it: the UAAV's controls are its old controls of mission time
    /// read at the new collocation times (held at their last value past
    /// the old tf), so its flight to the contact stays nearly the same,
    /// and the AUV's collocation over [t_c, tf] is stretched. A start for
    /// the refinement that gives the AUV more time than the swarm left it.
    /// Interpolation may round a value on the box's edge past it by an
    /// ulp: the result is clamped into the box.
    pub fn retimed(&self, x: &[f64], tf: f64) -> Vec<f64> {
        let d = self.points();
        let old_tf = x[6 * d];
        let mut out = x.to_vec();
        for (m, &node) in self.collocation.nodes().iter().enumerate() {
            let at = self.collocation.locate((node * tf / old_tf).min(1.0));
            let u = control_at(&at, x, d, 0);
            for (channel, value) in [u.q, u.r, u.a].into_iter().enumerate() {
                let j = channel * d + m;
                out[j] = value.clamp(self.lower[j], self.upper[j]);
            }
        }
        out[6 * d] = tf.clamp(self.lower[6 * d], self.upper[6 * d]);
        out
    }

    /// The earliest mission time at which the AUV, leaving its start at
    /// `tc`, can be within d_safe / 2 of the planned target
    /// ([`super::final_time_box::earliest_arrival`]).
    pub fn auv_arrival(&self, scenario: &Scenario, tc: f64) -> Option<f64> {
        let auv = super::final_time_box::Mover {
            state: self.auv0,
            limits: scenario.auv.limits,
            depart_s: tc,
        };
        super::final_time_box::earliest_arrival(&auv, &self.target, tc, scenario.lower_bound_m())
    }

    /// [`Transcription::record`] for the outputs: when t_c sits on a whole
    /// moment the contact moment repeats it (a step of length zero), and
    /// the two samples become one, the contact's (the AUV's control from
    /// there on). Same states, same verdict.
    pub fn record_distinct(&self, x: &[f64]) -> (WholeEnd<f64>, super::Recorder) {
        let (end, mut recorder) = self.record(x);
        let contact = self.grid_of(x).contact();
        if recorder.samples[contact].t == recorder.samples[contact - 1].t {
            recorder.samples.remove(contact - 1);
        }
        (end, recorder)
    }

    fn points(&self) -> usize {
        self.collocation.points()
    }

    /// t_c as the simulation uses it: at most tf (the ordering row says
    /// when it is not).
    fn contact_time<T: Real>(tf: T, tc: T) -> T {
        if tc.re() > tf.re() {
            tf
        } else {
            tc
        }
    }
}

impl Transcription for WholeFreeContact {
    type End<T: Real> = WholeEnd<T>;

    /// Simulates the mission over [0, tf]: the UAAV's own constraints at
    /// every moment (Eqs. 2–3, 5, 11, 12) and Eq. 6 over every interval,
    /// the AUV's (Eqs. 4, 10–12), t_c ≤ tf, Eq. 7 at t_c, the pair's (Eqs.
    /// 9, 13) from t_c on and Eq. 14 at tf.
    fn simulate<T: Real, S: Sink<T>>(&self, x: &[T], sink: &mut S) -> WholeEnd<T> {
        let d = self.points();
        let tf = x[6 * d];
        sink.constraint(Family::Contact, x[6 * d + 1] - tf);
        let tc = Self::contact_time(tf, x[6 * d + 1]);
        let grid = Grid::of(tf.re(), tc.re(), self.dt);
        let c = &self.constraints;
        let (mut uaav, mut auv) = (self.uaav0.lift::<T>(), self.auv0.lift::<T>());
        let (mut uaav_rk4, mut auv_rk4) = (Integrator::new(&uaav), Integrator::new(&auv));
        for i in 0..grid.len() {
            let last = i == grid.len() - 1;
            let moving = i >= grid.contact();
            let t = grid.time(i, tf, tc, self.dt);
            if i == grid.contact() {
                c.emit_contact(sink, &uaav, &auv);
            }
            let uu = control_at(&self.collocation.locate(t / tf), x, d, 0);
            let ua = if moving {
                let at = self.collocation.locate(auv_unit_time(t, tf, tc));
                control_at(&at, x, d, 3)
            } else {
                Control::zero()
            };
            sink.sample(t, (&uaav, &uu), (&auv, &ua));
            c.uaav_sample(sink, &uaav, (!last).then_some(&uu));
            c.auv_sample(sink, &auv, (!last).then_some(&ua));
            if moving {
                c.pair_sample(sink, &uaav, &auv);
            }
            if last {
                break;
            }
            let h = grid.time(i + 1, tf, tc, self.dt) - t;
            let next = uaav_rk4.step(&uaav, &uu, h);
            c.surface_interval(sink, &uaav, &next);
            uaav = next;
            if moving {
                auv = auv_rk4.step(&auv, &ua, h);
            }
        }
        c.strike(sink, &uaav, &auv);
        WholeEnd::new(Some(tc.re()), tf, (uaav, auv), &self.target)
    }

    /// J2 against the planned target (Eq. 16).
    fn objective(&self, _x: &[f64], end: &WholeEnd<f64>) -> f64 {
        end.strike.j2()
    }
}

impl nlp::Problem for WholeFreeContact {
    fn bounds(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lower,
            upper: &self.upper,
        }
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        self.evaluation(x)
    }
}

impl WholeFreeContact {
    /// The box around `x` inside which the lifted model is exact in tf and
    /// t_c one at a time: the grid and every moment's collocation segment
    /// stay those of `x`. The box is their product, so at its corners a
    /// segment may switch; the solver's ratio test judges such steps.
    fn region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lower);
        upper.copy_from_slice(&self.upper);
        let d = self.points();
        let (tf, tc) = (x[6 * d], Self::contact_time(x[6 * d], x[6 * d + 1]));
        let (tf_lo, tf_hi) = self.final_time_cell(tf, tc);
        let (tc_lo, tc_hi) = self.contact_cell(tf, tc);
        lower[6 * d] = lower[6 * d].max(tf_lo.min(tf));
        upper[6 * d] = upper[6 * d].min(tf_hi.max(tf));
        lower[6 * d + 1] = lower[6 * d + 1].max(tc_lo.min(tc));
        upper[6 * d + 1] = upper[6 * d + 1].min(tc_hi.max(tc));
    }

    /// The final times at which, t_c held, the grid and the segments of the
    /// UAAV's moments (t / tf) and the AUV's ((t − t_c) / (tf − t_c)) stay.
    fn final_time_cell(&self, tf: f64, tc: f64) -> (f64, f64) {
        let nodes = self.collocation.nodes();
        let (lo, hi) = super::lifted_cell(tf, self.dt, 0.0, nodes);
        let (a_lo, a_hi) = super::lifted_cell(tf, self.dt, tc, nodes);
        let s = self.collocation.locate(tc / tf).index;
        let (left, right) = (nodes[s], nodes[s + 1]);
        let hi = if left > 0.0 { hi.min(tc / left) } else { hi };
        (lo.max(a_lo).max(tc / right), hi.min(a_hi))
    }

    /// The contact times at which, tf held, the grid and the same segments
    /// stay: t_c within its Δt interval, t_c / tf and every AUV moment's
    /// coordinate within their segments.
    fn contact_cell(&self, tf: f64, tc: f64) -> (f64, f64) {
        let nodes = self.collocation.nodes();
        let grid = Grid::of(tf, tc, self.dt);
        let s = self.collocation.locate(tc / tf).index;
        let mut lo = (grid.before as f64 * self.dt).max(nodes[s] * tf);
        let mut hi = (grid.contact() as f64 * self.dt)
            .min(tf)
            .min(nodes[s + 1] * tf);
        for i in grid.contact() + 1..grid.len() - 1 {
            let t = grid.time(i, tf, tc, self.dt);
            let s = self.collocation.locate(auv_unit_time(t, tf, tc)).index;
            let (left, right) = (nodes[s], nodes[s + 1]);
            if left < 1.0 {
                hi = hi.min((t - left * tf) / (1.0 - left));
            }
            if right < 1.0 {
                lo = lo.max((t - right * tf) / (1.0 - right));
            }
        }
        (lo, hi)
    }
}

/// The first-order model (for `sqp.method = "first-order"`).
impl nlp::Smooth for WholeFreeContact {
    fn term_dims(&self) -> &[usize] {
        &[3, 3]
    }
    fn n_constraints(&self) -> usize {
        self.rows.max_rows.min(
            super::row_slots(
                (self.upper[6 * self.points()] / self.dt).ceil() as usize + 2,
                self.constraints.debris.len(),
            ) + 1,
        )
    }
    fn linearize(&self, x: &[f64], out: &mut nlp::Linearization) {
        linearize_with(x, self.rows.backoff, out, |xd, sink| {
            self.simulate(xd, sink).strike.terms()
        });
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        self.region(x, lower, upper);
    }
}

/// One block of the lifted whole mission (see [`super::lifted`]). The
/// UAAV is lifted vehicle 0 at every moment of the grid; the AUV is lifted
/// vehicle 1 from t_c on (its moment 0, the start, at t_c).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WholeBlock {
    /// t_c ≤ tf. Inputs: tf, t_c.
    Order,
    /// One RK4 step of the UAAV from moment `i` with that moment's own
    /// constraints and Eq. 6 over the interval; its control reads segment
    /// `segment`. Inputs: the state, six collocation values, tf, t_c.
    Uaav { i: usize, segment: usize },
    /// Eq. 7 and the pair's constraints at t_c. Inputs: the UAAV's state.
    Contact,
    /// One RK4 step of the AUV from its moment `m` (grid moment t_c + m)
    /// with its own constraints. Inputs as for `Uaav`.
    Auv { m: usize, segment: usize },
    /// The pair's constraints at grid moment `i`. Inputs: both states.
    Pair,
    /// The strike (Eqs. 14, 16) and both vehicles' rows at tf. Inputs:
    /// both states, tf.
    Final,
}

impl WholeFreeContact {
    fn grid_of(&self, x: &[f64]) -> Grid {
        let d = self.points();
        let tf = x[6 * d];
        Grid::of(tf, Self::contact_time(tf, x[6 * d + 1]), self.dt)
    }
}

impl super::lifted::Blocks for WholeFreeContact {
    type Kind = WholeBlock;

    fn block_term_dims(&self) -> &[usize] {
        &[3, 3]
    }

    fn row_budget(&self) -> &super::RowBudget {
        &self.rows
    }

    fn trajectories(&self, x: &[f64]) -> Vec<Vec<State<f64>>> {
        let (_, recorder) = self.record(x);
        let contact = self.grid_of(x).contact();
        let uaav = recorder.samples.iter().map(|s| s.uaav).collect();
        let auv = recorder.samples[contact..].iter().map(|s| s.auv).collect();
        vec![uaav, auv]
    }

    fn blocks(&self, x: &[f64], _trajectories: &[Vec<State<f64>>]) -> Vec<Block<WholeBlock>> {
        let d = self.points();
        let grid = self.grid_of(x);
        let (tf, tc) = (x[6 * d], Self::contact_time(x[6 * d], x[6 * d + 1]));
        let times = [Input::Decision(6 * d), Input::Decision(6 * d + 1)];
        let state = |vehicle, moment| Input::State { vehicle, moment };
        let step = |vehicle: usize, moment: usize, segment: usize| {
            let mut inputs = vec![state(vehicle, moment)];
            inputs.extend(segment_inputs(d, 3 * vehicle, segment));
            inputs.extend(times);
            inputs
        };
        let last = grid.len() - 1;
        let mut blocks = vec![Block {
            kind: WholeBlock::Order,
            inputs: times.to_vec(),
        }];
        for i in 0..last {
            let t = grid.time(i, tf, tc, self.dt);
            let segment = self.collocation.locate(t / tf).index;
            blocks.push(Block {
                kind: WholeBlock::Uaav { i, segment },
                inputs: step(0, i, segment),
            });
        }
        blocks.push(Block {
            kind: WholeBlock::Contact,
            inputs: vec![state(0, grid.contact())],
        });
        for i in grid.contact()..last {
            let m = i - grid.contact();
            let t = grid.time(i, tf, tc, self.dt);
            let segment = self.collocation.locate(auv_unit_time(t, tf, tc)).index;
            blocks.push(Block {
                kind: WholeBlock::Auv { m, segment },
                inputs: step(1, m, segment),
            });
            if m > 0 {
                blocks.push(Block {
                    kind: WholeBlock::Pair,
                    inputs: vec![state(0, i), state(1, m)],
                });
            }
        }
        blocks.push(Block {
            kind: WholeBlock::Final,
            inputs: vec![state(0, last), state(1, last - grid.contact()), times[0]],
        });
        blocks
    }

    fn evaluate_block<T: Real>(&self, kind: &WholeBlock, local: &[T], out: &mut BlockOut<T>) {
        let c = &self.constraints;
        let auv0 = self.auv0.lift::<T>();
        let step_times = |local: &[T]| {
            let (tf, tc) = (local[12], Self::contact_time(local[12], local[13]));
            (tf, tc, Grid::of(tf.re(), tc.re(), self.dt))
        };
        match *kind {
            WholeBlock::Order => out.constraint(Family::Contact, local[1] - local[0]),
            WholeBlock::Uaav { i, segment } => {
                let s = local_state(&local[..6]);
                let (tf, tc, grid) = step_times(local);
                let t = grid.time(i, tf, tc, self.dt);
                let at = self.collocation.segment(segment, t / tf);
                let u = control_local(&at, &local[6..12]);
                let implied = box_implies(c.uaav_limits(&s.re()), &self.envelope);
                c.uaav_sample(out, &s, (!implied).then_some(&u));
                let next = rk4_step(&s, &u, grid.time(i + 1, tf, tc, self.dt) - t);
                c.surface_interval(out, &s, &next);
                out.defect(0, i + 1, next);
            }
            WholeBlock::Contact => {
                let s = local_state(&local[..6]);
                c.emit_contact(out, &s, &auv0);
                c.pair_sample(out, &s, &auv0);
            }
            WholeBlock::Auv { m, segment } => {
                let s = local_state(&local[..6]);
                let (tf, tc, grid) = step_times(local);
                let i = grid.contact() + m;
                let t = grid.time(i, tf, tc, self.dt);
                let at = self.collocation.segment(segment, auv_unit_time(t, tf, tc));
                let u = control_local(&at, &local[6..12]);
                c.auv_sample(out, &s, None);
                let next = rk4_step(&s, &u, grid.time(i + 1, tf, tc, self.dt) - t);
                out.defect(1, m + 1, next);
            }
            WholeBlock::Pair => {
                c.pair_sample(out, &local_state(&local[..6]), &local_state(&local[6..12]));
            }
            WholeBlock::Final => {
                super::phase2::strike_block(c, local, self.target.position_at(local[12]), out)
            }
        }
    }
}

/// The second-order model of the refinement: both vehicles' states lifted,
/// every row, tf and t_c boxed to their smooth cells.
impl nlp::Lifted for WholeFreeContact {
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
        self.region(x, lower, upper);
    }
}
