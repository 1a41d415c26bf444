//! Phase 1 with a continuous free final time, for the refinement (SPEC §2,
//! §4; issue: minimise the contact time, not only the first sampling
//! moment of contact). Decision vector: the 3D height-collocated controls
//! of [`Phase1`], then tf1. Eq. 7 must hold at tf1; J1 = tf1 as a single
//! positive objective term.

use super::derivatives::linearize_with;
use super::{
    final_time_cell, final_time_region, row_slots, Phase1, Recorder, Transcription, Violations,
};
use crate::model::{Real, Sink, State};
use crate::scenario::Scenario;

/// Phase 1 to a free, continuous contact time.
#[derive(Clone, Debug)]
pub struct Phase1FreeTime {
    phase1: Phase1,
    lower: Vec<f64>,
    upper: Vec<f64>,
    slots: usize,
    backoff: f64,
}

impl Phase1FreeTime {
    /// Phase 1 of `scenario` with `points` collocation points and tf1 free
    /// in [Δt, phase1.max_time_s].
    pub fn new(scenario: &Scenario, points: usize) -> Self {
        let phase1 = Phase1::new(scenario, points);
        let (mut lower, mut upper) = (
            nlp::Problem::lower(&phase1).to_vec(),
            nlp::Problem::upper(&phase1).to_vec(),
        );
        lower.push(scenario.mission.dt_s);
        upper.push(scenario.phase1.max_time_s);
        let samples = (scenario.phase1.max_time_s / scenario.mission.dt_s).ceil() as usize + 1;
        Phase1FreeTime {
            phase1,
            lower,
            upper,
            slots: row_slots(samples, scenario.debris.len()).min(scenario.sqp.constraint_rows),
            backoff: 2.0 * scenario.sqp.feasibility_tolerance,
        }
    }

    /// The decision vector of the PSO's phase 1 extended by its integer tf1.
    pub fn extend(x: &[f64], tf1: f64) -> Vec<f64> {
        let mut v = x.to_vec();
        v.push(tf1);
        v
    }

    /// Simulates `x` (controls, then tf1) into `sink`; the UAAV at tf1.
    pub fn simulate<T: Real, S: Sink<T>>(&self, x: &[T], sink: &mut S) -> State<T> {
        let (controls, tf) = x.split_at(x.len() - 1);
        self.phase1.simulate_to(controls, tf[0], sink)
    }

    /// Simulates `x` and keeps every sampling moment.
    pub fn record(&self, x: &[f64]) -> (State<f64>, Recorder) {
        let mut recorder = Recorder::default();
        let end = self.simulate(x, &mut recorder);
        (end, recorder)
    }
}

impl Transcription for Phase1FreeTime {
    fn violations(&self, x: &[f64]) -> Violations {
        let mut v = Violations::default();
        self.simulate(x, &mut v);
        v
    }
}

impl nlp::Problem for Phase1FreeTime {
    fn dim(&self) -> usize {
        self.lower.len()
    }
    fn lower(&self) -> &[f64] {
        &self.lower
    }
    fn upper(&self) -> &[f64] {
        &self.upper
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        nlp::Evaluation {
            objective: x[x.len() - 1],
            violation: self.violations(x).graded_measure(),
        }
    }
}

impl nlp::Smooth for Phase1FreeTime {
    fn term_dims(&self) -> &[usize] {
        &[1]
    }
    fn n_constraints(&self) -> usize {
        self.slots
    }
    fn linearize(&self, x: &[f64], out: &mut nlp::Linearization) {
        linearize_with(x, self.backoff, out, |xd, sink| {
            self.simulate(xd, sink);
            vec![xd[xd.len() - 1]]
        });
    }
    fn smooth_region(&self, x: &[f64], lower: &mut [f64], upper: &mut [f64]) {
        let cell = final_time_cell(x[x.len() - 1], self.phase1.dt());
        final_time_region((&self.lower, &self.upper), cell, lower, upper);
    }
}
