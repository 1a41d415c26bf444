//! Phase 1 with a continuous free final time, for the refinement (SPEC §2,
//! §4; issue: minimise the contact time, not only the first sampling
//! moment of contact). Decision vector: the 3D height-collocated controls
//! of [`Phase1`], then tf1. Eq. 7 must hold at tf1; J1 = tf1 as a single
//! positive objective term.

use super::derivatives::linearize_with;
use super::lifted::{local_state, Block, BlockOut, Input};
use super::{
    box_implies, control_local, envelope, final_time_cell, row_slots, split_final_time,
    DecisionBox, Phase1, RowBudget, Transcription,
};
use crate::model::{rk4_step, Control, Limits, Real, Sink, State};
use crate::scenario::Scenario;

/// Phase 1 to a free, continuous contact time.
#[derive(Clone, Debug)]
pub struct Phase1FreeTime {
    phase1: Phase1,
    bounds: DecisionBox,
    /// Rows of the longest phase 1 (tf1 = phase1.max_time_s).
    slots: usize,
    rows: RowBudget,
    /// The control box: the larger of the air and water limits.
    envelope: Limits,
}

impl Phase1FreeTime {
    /// The same transcription with the refinement's row budget.
    pub fn with_rows(self, rows: RowBudget) -> Self {
        Self { rows, ..self }
    }

    /// Phase 1 of `scenario` with `points` collocation points and tf1 free
    /// in [Δt, phase1.max_time_s].
    pub fn new(scenario: &Scenario, points: usize) -> Self {
        let phase1 = Phase1::new(scenario, points);
        let mut bounds = phase1.bounds.clone();
        bounds.final_time_between(scenario.mission.dt_s, scenario.phase1.max_time_s);
        let samples = (scenario.phase1.max_time_s / scenario.mission.dt_s).ceil() as usize + 1;
        Phase1FreeTime {
            phase1,
            bounds,
            slots: row_slots(samples, scenario.debris.len()),
            rows: RowBudget::default(),
            envelope: envelope(&scenario.uaav.air, &scenario.uaav.water),
        }
    }

    /// The same transcription with tf1 held in the sampling interval of
    /// `tf1`, `[WΔt, (W + 1)Δt]` with `tf1 = WΔt + last`, `0 < last ≤ Δt`
    /// (SPEC §2): the number of RK4 steps stays that of `tf1`. This is the
    /// final-time box of the IPOPT reference (`tools/ipopt`, its default
    /// `--cells start`), so that both solve the same problem in tf1
    /// (`sqp.phase1_tf1 = "start-cell"`).
    pub fn in_cell_of(&self, tf1: f64) -> Self {
        let dt = self.phase1.dt();
        let (whole, _) = split_final_time(tf1, dt);
        let mut confined = self.clone();
        confined
            .bounds
            .confine_final_time(whole as f64 * dt, (whole + 1) as f64 * dt);
        confined
    }

    /// The box of tf1, `(lower, upper)`.
    pub fn final_time_bounds(&self) -> (f64, f64) {
        self.bounds.final_time()
    }

    /// The decision vector of the PSO's phase 1 extended by its integer tf1.
    pub fn extend(x: &[f64], tf1: f64) -> Vec<f64> {
        let mut v = x.to_vec();
        v.push(tf1);
        v
    }

    /// The refinement's start from a point `x` of the PSO's phase 1: `x`
    /// with its own J1 as tf1, i.e. its first contact, or
    /// `phase1.max_time_s` when it makes none (Eq. 7 is then the violation
    /// the slacks work on).
    pub fn start(&self, x: &[f64]) -> Vec<f64> {
        let (end, _) = self.phase1.record(x);
        Self::extend(x, self.phase1.objective(x, &end))
    }
}

impl Transcription for Phase1FreeTime {
    type End<T: Real> = State<T>;

    /// Simulates `x` (controls, then tf1) into `sink`; the UAAV at tf1.
    fn simulate<T: Real, S: Sink<T>>(&self, x: &[T], sink: &mut S) -> State<T> {
        let (controls, tf) = x.split_at(x.len() - 1);
        self.phase1.simulate_to(controls, tf[0], sink)
    }

    /// J1 = tf1, the last variable (Eq. 15).
    fn objective(&self, x: &[f64], _end: &State<f64>) -> f64 {
        x[x.len() - 1]
    }
}

impl nlp::Problem for Phase1FreeTime {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.bounds.view()
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        self.evaluation(x)
    }
}

impl nlp::Smooth for Phase1FreeTime {
    fn term_dims(&self) -> &[usize] {
        &[1]
    }
    fn n_constraints(&self) -> usize {
        self.slots.min(self.rows.max_rows)
    }
    fn linearize(&self, x: &[f64], out: &mut nlp::Linearization) {
        linearize_with(x, self.rows.backoff, out, |xd, sink| {
            self.simulate(xd, sink);
            vec![xd[xd.len() - 1]]
        });
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        let cell = final_time_cell(x[x.len() - 1], self.phase1.dt());
        self.bounds.region(cell, lower, upper);
    }
}

/// One block of the lifted phase 1 (see [`super::lifted`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase1Block {
    /// The static AUV's own constraints (constant rows).
    AuvStart,
    /// One RK4 step of the UAAV from moment `k` with that moment's
    /// constraints (Eqs. 2–3, 5, 6, 11, 12); its control reads height
    /// segment `segment`. Inputs: the state, six collocation values, tf1.
    Step { k: usize, segment: usize },
    /// Eq. 7 and the UAAV's constraints at tf1; the objective tf1.
    /// Inputs: the state, tf1.
    Final,
}

impl super::lifted::Blocks for Phase1FreeTime {
    type Kind = Phase1Block;

    fn block_term_dims(&self) -> &[usize] {
        &[1]
    }

    fn row_budget(&self) -> &super::RowBudget {
        &self.rows
    }

    fn trajectories(&self, x: &[f64]) -> Vec<Vec<State<f64>>> {
        let (_, recorder) = self.record(x);
        vec![recorder.samples.iter().map(|s| s.uaav).collect()]
    }

    fn blocks(&self, x: &[f64], trajectories: &[Vec<State<f64>>]) -> Vec<Block<Phase1Block>> {
        let d = self.phase1.collocation.points();
        let tf = Input::Decision(x.len() - 1);
        let moments = trajectories[0].len() - 1;
        let state = |moment| Input::State { vehicle: 0, moment };
        let mut blocks = vec![Block {
            kind: Phase1Block::AuvStart,
            inputs: Vec::new(),
        }];
        for (k, s) in trajectories[0][..moments].iter().enumerate() {
            let segment = self.phase1.segment_at(s.z()).index;
            let mut inputs = vec![state(k)];
            inputs.extend(super::segment_inputs(d, 0, segment));
            inputs.push(tf);
            blocks.push(Block {
                kind: Phase1Block::Step { k, segment },
                inputs,
            });
        }
        blocks.push(Block {
            kind: Phase1Block::Final,
            inputs: vec![state(moments), tf],
        });
        blocks
    }

    fn evaluate_block<T: Real>(&self, kind: &Phase1Block, local: &[T], out: &mut BlockOut<T>) {
        let p = &self.phase1;
        let c = &p.constraints;
        let auv = p.auv0.lift::<T>();
        match *kind {
            Phase1Block::AuvStart => c.auv_sample(out, &auv, Some(&Control::zero())),
            Phase1Block::Step { k, segment } => {
                let s = local_state(&local[..6]);
                let tf = local[12];
                let (whole, last) = split_final_time(tf, p.dt);
                let at = p.collocation.segment(segment, p.unit_height(s.z()));
                let u = control_local(&at, &local[6..12]);
                let implied = box_implies(c.uaav_limits(&s.re()), &self.envelope);
                c.uaav_sample(out, &s, (!implied).then_some(&u));
                let h = if k == whole { last } else { T::cst(p.dt) };
                let next = rk4_step(&s, &u, h);
                c.surface_interval(out, &s, &next);
                out.defect(0, k + 1, next);
                if let Some(steps) = self.rows.subgrid() {
                    super::subgrid_inner(c, out, (&s, &u, h), steps, |_, _, _| {});
                }
            }
            Phase1Block::Final => {
                let s = local_state(&local[..6]);
                c.uaav_sample(out, &s, None);
                c.emit_contact(out, &s, &auv);
                out.terms(vec![local[6]]);
            }
        }
    }
}

/// The second-order model of the refinement: the UAAV's states lifted,
/// every row, tf1 boxed to its sampling interval.
impl nlp::Lifted for Phase1FreeTime {
    fn term_dims(&self) -> &[usize] {
        &[1]
    }
    fn model(&self, x: &[f64], multipliers: Option<&nlp::Multipliers>, out: &mut nlp::SparseModel) {
        super::lifted::model(self, x, multipliers, out);
    }
    fn values(&self, x: &[f64], out: &mut nlp::RowValues) {
        super::lifted::values(self, x, out);
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        let cell = super::lifted_cell(x[x.len() - 1], self.phase1.dt, 0.0, &[0.0, 1.0]);
        self.bounds.region(cell, lower, upper);
    }
}
