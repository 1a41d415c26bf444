//! What the planner knows of the target (SPEC §7): the true track, or a
//! Kalman filter's estimate from the measurements available at plan time.

use crate::scenario::{KalmanConfig, Knowledge, Scenario};
use crate::target::{estimate_track, measure, Measurement, Track};

/// The track a planner plans against, with the measurements behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerTrack {
    pub track: Track,
    /// Measurements used (empty when the motion is known exactly).
    pub measurements: Vec<Measurement>,
}

/// [`planner_track_for_seed`] for the scenario's own `pso.seed`.
pub fn planner_track(scenario: &Scenario, plan_time: f64) -> PlannerTrack {
    planner_track_for_seed(scenario, scenario.pso.solver.seed, plan_time)
}

/// The planner's track at mission time `plan_time` in the run of seed
/// `run_seed`: the truth for a known target; for a Kalman scenario, the
/// filter over the measurements from `-window_s` up to `plan_time` (one per
/// Δt, noise drawn from [`noise_seed`]). The same measurement sequence
/// serves every method and the closed loop: each uses its prefix.
pub fn planner_track_for_seed(scenario: &Scenario, run_seed: u64, plan_time: f64) -> PlannerTrack {
    let truth = scenario.true_track();
    match (scenario.target.knowledge, &scenario.target.kalman) {
        (Knowledge::Kalman, Some(k)) => {
            let measurements = measurements(scenario, k, run_seed, plan_time);
            let settings = scenario.kalman_settings().expect("kalman settings present");
            let track = estimate_track(&measurements, plan_time, &settings)
                .expect("the window holds at least the measurement at its start");
            PlannerTrack {
                track,
                measurements,
            }
        }
        _ => PlannerTrack {
            track: truth,
            measurements: Vec::new(),
        },
    }
}

/// The random stream of the measurement noise, apart from every solver's.
const NOISE_STAGE: u64 = 1000;

/// The seed of a run's measurement noise (SPEC §7, issue 13): the
/// scenario's pin `target.kalman.noise_seed` if set, else a stream derived
/// from the run's seed, so that statistics over seeds sample the noise too.
pub fn noise_seed(k: &KalmanConfig, run_seed: u64) -> u64 {
    k.noise_seed
        .unwrap_or_else(|| super::derive_seed(run_seed, NOISE_STAGE))
}

/// Every measurement of the run's stream from `-window_s` up to `last`.
pub(crate) fn measurements(
    scenario: &Scenario,
    k: &KalmanConfig,
    run_seed: u64,
    last: f64,
) -> Vec<Measurement> {
    measure(
        &scenario.true_track(),
        -k.window_s,
        last,
        scenario.mission.dt_s,
        k.measurement_sigma_m,
        noise_seed(k, run_seed),
    )
}
