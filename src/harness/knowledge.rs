//! What the planner knows of the target (SPEC §7): the true track, or a
//! Kalman filter's estimate from the measurements available at plan time.

use crate::scenario::{Knowledge, Scenario};
use crate::target::{estimate_track, measure, Measurement, Track};

/// The track a planner plans against, with the measurements behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerTrack {
    pub track: Track,
    /// Measurements used (empty when the motion is known exactly).
    pub measurements: Vec<Measurement>,
}

/// The planner's track at mission time `plan_time`: the truth for a known
/// target; for a Kalman scenario, the filter over the measurements from
/// `-window_s` up to `plan_time` (one per Δt, seeded noise). The same
/// measurement sequence serves every method: each uses its prefix.
pub fn planner_track(scenario: &Scenario, plan_time: f64) -> PlannerTrack {
    let truth = scenario.true_track();
    match (scenario.target.knowledge, &scenario.target.kalman) {
        (Knowledge::Kalman, Some(k)) => {
            let measurements = measure(
                &truth,
                -k.window_s,
                plan_time,
                scenario.mission.dt_s,
                k.measurement_sigma_m,
                k.noise_seed,
            );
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
