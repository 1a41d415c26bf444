//! Collocated transcriptions of the mission (SPEC §5): decision vector,
//! bounds, forward simulation, constraint values and objective, in one
//! object that every solver uses.
//!
//! A transcription's `simulate` is generic over the scalar type and
//! streams every constraint value into a [`Sink`]: the
//! swarm's fitness folds them into worst values without allocating, the
//! trajectory writer records every sampling moment, and a gradient solver
//! can read them as constraint rows.

pub mod collocation;
pub mod derivatives;
pub mod final_time_box;
mod lane_segments;
mod lanes;
pub mod lifted;
pub mod phase1;
pub mod phase1_free;
pub mod phase2;
mod sym_dual;
pub mod violations;
pub mod whole;
pub mod whole_free;

pub use collocation::Collocation;
pub use phase1::Phase1;
pub use phase1_free::Phase1FreeTime;
pub use phase2::Phase2;
pub use violations::{Budgeted, Recorder, Sample, Violations};
pub use whole::Whole;
pub use whole_free::WholeFreeContact;

use crate::model::{Control, Limits, Real, Sink};

/// A transcription writes its simulation and its objective; its
/// violations, its recording and its evaluation follow from them.
pub trait Transcription: nlp::Problem {
    /// What a simulation returns at its end: the contact, the strike, the
    /// final state.
    type End<T: Real>;

    /// Simulates `x`, streaming every constraint value, in a fixed order,
    /// into `sink`.
    fn simulate<T: Real, S: Sink<T>>(&self, x: &[T], sink: &mut S) -> Self::End<T>;

    /// The objective of `x` from its simulated end.
    fn objective(&self, x: &[f64], end: &Self::End<f64>) -> f64;

    /// Simulates `x` and folds every constraint into its family's worst value.
    fn violations(&self, x: &[f64]) -> Violations {
        let mut v = Violations::default();
        self.simulate(x, &mut v);
        v
    }

    /// Simulates `x` and keeps every sampling moment.
    fn record(&self, x: &[f64]) -> (Self::End<f64>, Recorder) {
        let mut recorder = Recorder::default();
        let end = self.simulate(x, &mut recorder);
        (end, recorder)
    }

    /// The objective and the graded violation of `x`: what
    /// `nlp::Problem::evaluate` returns.
    fn evaluation(&self, x: &[f64]) -> nlp::Evaluation {
        self.evaluation_within(x, f64::INFINITY)
    }

    /// [`Transcription::evaluation`] that may stop once the graded measure
    /// exceeds `budget` ([`nlp::Problem::evaluate_within`]).
    fn evaluation_within(&self, x: &[f64], budget: f64) -> nlp::Evaluation {
        let mut sink = Budgeted::new(budget);
        let end = self.simulate(x, &mut sink);
        nlp::Evaluation {
            objective: self.objective(x, &end),
            violation: sink.violations.graded_measure(),
        }
    }
}
use collocation::Segment;

/// The control of one vehicle at a location of the collocation, from three
/// consecutive channels of `points` values each (q, r, a) starting at
/// channel `first` of `x`.
#[inline]
fn control_at<T: Real>(segment: &Segment<T>, x: &[T], points: usize, first: usize) -> Control<T> {
    let channel = |c: usize| &x[(first + c) * points..(first + c + 1) * points];
    Control {
        q: segment.interpolate(channel(0)),
        r: segment.interpolate(channel(1)),
        a: segment.interpolate(channel(2)),
    }
}

/// What a refinement model takes from the SQP's settings (SPEC §6): the
/// most nearly active rows a first-order subproblem sees at most, and how
/// much every row that depends on the decision vector is tightened, so
/// that a point the SQP accepts within its feasibility tolerance passes
/// the strict verdict. The harness derives it from `[sqp]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowBudget {
    /// Rows a first-order subproblem sees at most.
    pub max_rows: usize,
    /// Tightening of every row that depends on `x` (constraint units).
    pub backoff: f64,
    /// With `Some(n)`, the second-order model also holds Eqs. 9, 11, 12
    /// and 13 at the `n − 1` inner moments of the sub-grid of every
    /// sampling interval (SPEC §3: RK4 in `n` sub-steps with the interval's
    /// held control, as the harness's between-samples check integrates).
    pub subgrid_steps: Option<usize>,
    /// The second-order model's Eq. 11 rows of wholly submerged spheres
    /// at samples in air too ([`crate::model::Sink::debris_rows_in_air`]).
    pub debris_rows_in_air: bool,
}

impl RowBudget {
    /// Sub-steps of the sub-grid rows, if any (fewer than 2 have no inner
    /// moment).
    pub fn subgrid(&self) -> Option<usize> {
        self.subgrid_steps.filter(|&n| n >= 2)
    }
}

impl Default for RowBudget {
    /// Every row, tightened by 2e-6: twice the SQP's default feasibility
    /// tolerance.
    fn default() -> Self {
        RowBudget {
            max_rows: usize::MAX,
            backoff: 2e-6,
            subgrid_steps: None,
            debris_rows_in_air: true,
        }
    }
}

/// The box of a transcription's decision vector: control channels of
/// `points` values each, then (when free) the final time, the last
/// variable.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecisionBox {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl DecisionBox {
    /// Appends three control channels (q, r, a) bounded by `limits`.
    fn controls(&mut self, limits: &Limits, points: usize) {
        for bound in [limits.q_max, limits.r_max, limits.a_max] {
            self.lower.extend(std::iter::repeat_n(-bound, points));
            self.upper.extend(std::iter::repeat_n(bound, points));
        }
    }

    /// Appends the final time, in `[lo, hi]`.
    fn final_time_between(&mut self, lo: f64, hi: f64) {
        self.lower.push(lo);
        self.upper.push(hi);
    }

    /// Widens the final time's bounds to hold `tf`.
    fn include_final_time(&mut self, tf: f64) {
        let last = self.lower.len() - 1;
        self.lower[last] = self.lower[last].min(tf);
        self.upper[last] = self.upper[last].max(tf);
    }

    /// Narrows the final time's bounds to `[lo, hi]` (kept inside them).
    fn confine_final_time(&mut self, lo: f64, hi: f64) {
        let last = self.lower.len() - 1;
        self.lower[last] = self.lower[last].max(lo);
        self.upper[last] = self.upper[last].min(hi).max(self.lower[last]);
    }

    /// The bounds of the last variable, the final time.
    fn final_time(&self) -> (f64, f64) {
        (
            self.lower[self.lower.len() - 1],
            self.upper[self.upper.len() - 1],
        )
    }

    /// The box as the solvers see it.
    pub fn view(&self) -> nlp::Bounds<'_> {
        nlp::Bounds {
            lower: &self.lower,
            upper: &self.upper,
        }
    }

    /// Writes the box of a smooth region: these bounds, with the final
    /// time cut to `cell`.
    fn region(&self, cell: (f64, f64), lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lower);
        upper.copy_from_slice(&self.upper);
        let last = lower.len() - 1;
        lower[last] = lower[last].max(cell.0);
        upper[last] = upper[last].min(cell.1);
    }
}

/// The larger of two vehicles' limits, channel by channel: the box of a
/// control whose limit depends on the medium (Eqs. 2–3), the medium's own
/// limit being checked at every sampling moment.
fn envelope(a: &Limits, b: &Limits) -> Limits {
    Limits {
        q_max: a.q_max.max(b.q_max),
        r_max: a.r_max.max(b.r_max),
        a_max: a.a_max.max(b.a_max),
        v_max: a.v_max.max(b.v_max),
    }
}

/// Splits a final time into whole sampling intervals and the last one
/// (SPEC §2): `(whole, last)` with `tf = whole·Δt + last` and
/// `0 < last ≤ Δt`, so that a final time on a multiple of Δt ends with a
/// full last step whose length still carries the derivative in tf.
fn split_final_time<T: Real>(tf: T, dt: f64) -> (usize, T) {
    let whole = ((tf.re() / dt).ceil() - 1.0).max(0.0);
    (whole as usize, tf - whole * dt)
}

/// Constraint slots for a trajectory of at most `samples` sampling
/// moments: per moment each vehicle's own rows (control, speed, one per
/// debris sphere, seabed) and the pair's three, per interval the two of
/// Eq. 6, and two more for Eqs. 7 and 14.
fn row_slots(samples: usize, debris: usize) -> usize {
    samples * (2 * (3 + debris) + 3) + 2 * samples + 2
}

/// The box of final times inside which the number of sampling intervals
/// stays fixed, so the transcription is smooth in tf: `((k−1)Δt, kΔt]`,
/// widened to `kΔt + Δt` when tf sits on its upper edge so that a
/// gradient method can move on to the next interval (SPEC §5).
pub fn final_time_cell(tf: f64, dt: f64) -> (f64, f64) {
    let k = (tf / dt - 1e-9).ceil().max(1.0);
    let on_edge = (tf - k * dt).abs() <= 1e-9 * dt;
    (
        (k - 1.0) * dt,
        if on_edge { (k + 1.0) * dt } else { k * dt },
    )
}

/// Narrows a final-time cell `(lo, hi)` to the stretch between two
/// consecutive final times at which a sampling moment crosses a
/// collocation point. Controls are interpolated linearly, so the segment
/// a sampling moment falls in switches there: the transcription has a kink
/// in tf. `start` is when the collocation begins (0, or t_c for the AUV of
/// the whole method): a moment `t` sits at unit coordinate
/// `(t − start) / (tf − start)`. When tf sits on a crossing, the cell
/// spans both neighbours so that a gradient method can move on.
pub fn smooth_cell(
    tf: f64,
    dt: f64,
    start: f64,
    nodes: &[f64],
    (lo, hi): (f64, f64),
) -> (f64, f64) {
    let eps = 1e-9 * dt.max(tf.abs());
    let mut crossings: Vec<f64> = Vec::new();
    let last_moment = (hi / dt).ceil() as usize;
    for k in 1..=last_moment {
        let t = k as f64 * dt;
        if t <= start {
            continue;
        }
        for &u in &nodes[1..nodes.len() - 1] {
            let c = start + (t - start) / u;
            if c > lo && c < hi {
                crossings.push(c);
            }
        }
    }
    crossings.sort_by(f64::total_cmp);
    let below = crossings
        .iter()
        .rev()
        .find(|&&c| c < tf - eps)
        .copied()
        .unwrap_or(lo);
    let above = crossings
        .iter()
        .find(|&&c| c > tf + eps)
        .copied()
        .unwrap_or(hi);
    (below, above)
}

/// The control of one vehicle from the six collocation values of its
/// segment, `[q_i, q_i+1, r_i, r_i+1, a_i, a_i+1]`, at `segment`'s weight:
/// [`control_at`] on a block's local inputs, with the same arithmetic.
#[inline]
fn control_local<T: Real>(segment: &Segment<T>, c: &[T]) -> Control<T> {
    let local = collocation::Segment {
        index: 0,
        weight: segment.weight,
    };
    Control {
        q: local.interpolate(&c[0..2]),
        r: local.interpolate(&c[2..4]),
        a: local.interpolate(&c[4..6]),
    }
}

/// The decision variables a block reads for one vehicle's control on
/// segment `index`: channels `first..first + 3` at points `index` and
/// `index + 1`, in the order of [`control_local`].
fn segment_inputs(points: usize, first: usize, index: usize) -> [lifted::Input; 6] {
    std::array::from_fn(|p| {
        let channel = first + p / 2;
        lifted::Input::Decision(channel * points + index + p % 2)
    })
}

/// The final times around `tf` at which the lifted model of `tf` is
/// exact: the number of whole sampling intervals and the collocation
/// segment of every sampling moment stay those of `tf` (as
/// `split_final_time` and [`Collocation::locate`] decide them). The box
/// is closed on the side the model comes from, so an iterate on an edge is
/// modelled from inside; a solver crosses an edge by stepping just past it.
/// `start` is when the collocation begins (0, or t_c).
pub fn lifted_cell(tf: f64, dt: f64, start: f64, nodes: &[f64]) -> (f64, f64) {
    let (whole, _) = split_final_time(tf, dt);
    let (mut lo, mut hi) = (whole as f64 * dt, (whole + 1) as f64 * dt);
    let collocation = Collocation::from_nodes(nodes);
    for k in 1..=whole {
        let t = k as f64 * dt - start;
        if t <= 0.0 {
            continue;
        }
        let segment = collocation.locate((k as f64 * dt - start) / (tf - start));
        let (left, right) = (nodes[segment.index], nodes[segment.index + 1]);
        if right < 1.0 {
            lo = lo.max(start + t / right);
        }
        if left > 0.0 {
            hi = hi.min(start + t / left);
        }
    }
    (lo, hi)
}

/// The inner moments of one sampling interval's sub-grid (SPEC §3): RK4 in
/// `steps` sub-steps of `h / steps` from `s` with the held control `u`, as
/// the harness's between-samples check integrates them. Eqs. 11 and 12
/// are emitted at each inner moment, which is then handed to `each` with
/// its index `j` (1 ≤ j < steps).
fn subgrid_inner<T: Real>(
    c: &crate::model::ConstraintSet,
    out: &mut lifted::BlockOut<T>,
    (s, u, h): (&crate::model::State<T>, &Control<T>, T),
    steps: usize,
    mut each: impl FnMut(&mut lifted::BlockOut<T>, usize, crate::model::State<T>),
) {
    let sub = h / T::cst(steps as f64);
    let mut inner = *s;
    for j in 1..steps {
        inner = crate::model::rk4_step(&inner, u, sub);
        c.environment(out, &inner);
        each(out, j, inner);
    }
}

/// The box of a control channel triple already implies Eqs. 2–4 for
/// `limits` (every interpolated value lies within the box): the lifted
/// model then leaves those rows out, which changes no feasible point.
fn box_implies(limits: &Limits, bounds: &Limits) -> bool {
    limits.q_max >= bounds.q_max && limits.r_max >= bounds.r_max && limits.a_max >= bounds.a_max
}
