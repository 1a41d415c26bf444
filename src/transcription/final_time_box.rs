//! Final-time boxes from the physics (SPEC §6): the default bounds of tf2
//! (phase 2) and of the whole method's tf, derived from the vehicles'
//! limits, their start states and the planned target track, so that no
//! hand-set number puts the lower end below the shortest possible strike
//! (where the swarm gets trapped: 18 of 30 static seeds ended on a 20 s
//! bound the AUV cannot reach the target by).
//!
//! **Lower end.** Under Eq. 1 with a held control the speed is linear over
//! a sampling interval and RK4's position increment is Simpson's rule of
//! the speed along unit directions, so a vehicle that starts at speed `v0`
//! and keeps |a| ≤ a_max (Eqs. 3–4) and V ≤ v_max at the sampling moments
//! (Eqs. 5, 10) is never farther from its start at time t than
//! `reach(t) = ∫₀ᵗ min(max(v_max, |v0|), |v0| + a_max s) ds`
//! (accelerate at a_max to v_max, then cruise: [`reach_m`]). Every strike
//! has J2 ≥ d_safe / 2 (SPEC §4), and one reaching that bound has both
//! vehicles within d_safe / 2 of the target's centre p_T(t). So no strike
//! reaching the bound exists before the first t at which
//! `reach(t) ≥ ‖p_T(t) − p0‖ − d_safe / 2` for **both** vehicles
//! ([`earliest_arrival`]); that t is the lower end. Turning limits,
//! Eq. 6's surface speed and the strike angles (Eq. 14) only make the true
//! minimum later (static: 22.50 s derived, 22.55 s measured by an
//! independent solve, SPEC §5).
//!
//! **Upper end.** [`TF_MAX_FACTOR`] times the lower end. A strike needs no
//! more time than a detour of the slower vehicle, and the bound J2 = 5 m is
//! reachable up to about 61 s on static (SPEC §5), under the derived
//! 67.5 s; past it the collocation's fixed D points spread over a long
//! mission and the swarm searches mostly hopeless loiters.
//!
//! A scenario may still set `tf_min_s` / `tf_max_s` itself; an absent field
//! is derived.

use crate::model::{Limits, State};
use crate::scenario::{FinalTimeBounds, Scenario};
use crate::target::Track;

/// Upper end of a derived box as a multiple of its lower end (choice).
pub const TF_MAX_FACTOR: f64 = 3.0;

/// Longest phase searched for an arrival (s); beyond it the vehicle is
/// taken never to arrive (a target faster than the vehicle).
pub const HORIZON_S: f64 = 3600.0;

/// Largest distance (m) a vehicle starting at speed `v0` (m/s) can be from
/// its start after `t` seconds under `limits`: accelerate at a_max up to
/// v_max (or hold |v0| if it already exceeds v_max), then cruise.
pub fn reach_m(v0: f64, limits: &Limits, t: f64) -> f64 {
    let (v0, a) = (v0.abs(), limits.a_max);
    let cap = limits.v_max.max(v0);
    let t = t.max(0.0);
    let ramp = if a > 0.0 {
        (cap - v0) / a
    } else {
        f64::INFINITY
    };
    if t <= ramp {
        v0 * t + 0.5 * a * t * t
    } else {
        v0 * ramp + 0.5 * a * ramp * ramp + cap * (t - ramp)
    }
}

/// A vehicle that may start moving at mission time `depart_s` from
/// `state`, under `limits`.
#[derive(Clone, Copy, Debug)]
pub struct Mover {
    pub state: State<f64>,
    pub limits: Limits,
    pub depart_s: f64,
}

/// The first mission time t ≥ `from_s` at which `mover` can be within
/// `slack_m` of `goal(t)`, found by safe steps: `g(t) = reach − ‖goal −
/// p0‖ + slack` changes at most `L = v_cap + goal speed` per second, so a
/// step of `−g / L` never steps over a root. `None` when none by
/// `from_s + HORIZON_S`.
pub fn earliest_arrival(mover: &Mover, goal: &Track, from_s: f64, slack_m: f64) -> Option<f64> {
    let speed = mover.limits.v_max.max(mover.state.speed.abs());
    let lipschitz = speed + goal.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
    let gap = |t: f64| {
        let p = goal.position(t);
        let d: f64 = (0..3)
            .map(|i| (p[i] - mover.state.position[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        reach_m(mover.state.speed, &mover.limits, t - mover.depart_s) - d + slack_m
    };
    let mut t = from_s.max(mover.depart_s);
    for _ in 0..MAX_STEPS {
        if t > from_s + HORIZON_S || !t.is_finite() {
            return None;
        }
        let g = gap(t);
        if g >= -1e-9 {
            return Some(t);
        }
        t += (-g / lipschitz).max(1e-9);
    }
    None
}

/// Most steps of the search for an arrival: the steps shrink only near a
/// root, so this bounds the work on hostile inputs (a vehicle that can
/// barely move takes steps of the 1e-9 s floor) without cutting off any
/// arrival a real scenario has.
const MAX_STEPS: usize = 100_000;

/// The tf2 box of a phase 2 starting at mission time `start_time` from
/// `start` (UAAV, AUV), planned against `track`: the scenario's
/// `phase2.tf_*_s` where given, else derived (module doc).
pub fn phase2_box(
    scenario: &Scenario,
    start: (&State<f64>, &State<f64>),
    start_time: f64,
    track: &Track,
) -> (f64, f64) {
    let slack = scenario.lower_bound_m();
    let arrival = |state: &State<f64>, limits: Limits| {
        let mover = Mover {
            state: *state,
            limits,
            depart_s: start_time,
        };
        earliest_arrival(&mover, track, start_time, slack).map(|t| t - start_time)
    };
    let uaav = arrival(start.0, scenario.uaav.water);
    let auv = arrival(start.1, scenario.auv.limits);
    let lower = uaav.zip(auv).map(|(u, a)| u.max(a));
    resolve(&scenario.phase2, lower, scenario.mission.dt_s)
}

/// The whole method's tf box, planned against `track`: the scenario's
/// `whole.tf_*_s` where given, else derived. The AUV is static until
/// contact (SPEC §3), and contact needs the UAAV within d_com of it
/// (Eq. 7), so the AUV departs no earlier than the UAAV's earliest arrival
/// within d_com; the lower end is the later of the UAAV's and the AUV's
/// earliest arrival within d_safe / 2 of the target.
pub fn whole_box(scenario: &Scenario, track: &Track) -> (f64, f64) {
    let uaav = Mover {
        state: scenario.uaav.start.state(),
        limits: faster(&scenario.uaav.air, &scenario.uaav.water),
        depart_s: 0.0,
    };
    let auv0 = scenario.auv.start.state();
    let contact = earliest_arrival(
        &uaav,
        &Track::fixed(auv0.position),
        0.0,
        scenario.strike.d_com_m,
    );
    let slack = scenario.lower_bound_m();
    let lower = contact.and_then(|tc| {
        let auv = Mover {
            state: auv0,
            limits: scenario.auv.limits,
            depart_s: tc,
        };
        let a = earliest_arrival(&auv, track, tc, slack)?;
        let u = earliest_arrival(&uaav, track, 0.0, slack)?;
        Some(a.max(u))
    });
    resolve(&scenario.whole, lower, scenario.mission.dt_s)
}

/// Acceleration and speed limits of whichever medium allows more.
fn faster(a: &Limits, b: &Limits) -> Limits {
    Limits {
        a_max: a.a_max.max(b.a_max),
        v_max: a.v_max.max(b.v_max),
        ..*a
    }
}

/// The box from the scenario's overrides and a derived lower end (at
/// least one sampling interval; Δt when no arrival exists within the
/// horizon). An overridden upper end below the lower one collapses the
/// box onto it.
fn resolve(bounds: &FinalTimeBounds, derived: Option<f64>, dt: f64) -> (f64, f64) {
    let derived = derived.unwrap_or(dt).max(dt);
    let lower = bounds.tf_min_s.unwrap_or(derived);
    let upper = bounds.tf_max_s.unwrap_or(TF_MAX_FACTOR * lower);
    (lower.min(upper), upper)
}

#[cfg(test)]
mod tests {
    use super::*;

    const AUV: Limits = Limits {
        q_max: 0.1,
        r_max: 0.2,
        a_max: 10.0,
        v_max: 50.0,
    };

    #[test]
    fn reach_accelerates_then_cruises() {
        assert_eq!(reach_m(0.0, &AUV, 0.0), 0.0);
        assert!((reach_m(0.0, &AUV, 2.0) - 20.0).abs() < 1e-12);
        assert!((reach_m(0.0, &AUV, 5.0) - 125.0).abs() < 1e-12);
        assert!((reach_m(0.0, &AUV, 7.0) - 225.0).abs() < 1e-12);
        assert!((reach_m(60.0, &AUV, 1.0) - 60.0).abs() < 1e-12);
        assert!((reach_m(-20.0, &AUV, 1.0) - 25.0).abs() < 1e-12);
    }

    #[test]
    fn a_static_target_is_reached_at_the_closed_form_time() {
        let mover = Mover {
            state: State {
                position: [0.0; 3],
                speed: 0.0,
                theta: 0.0,
                phi: 0.0,
            },
            limits: AUV,
            depart_s: 0.0,
        };
        let t = earliest_arrival(&mover, &Track::fixed([1005.0, 0.0, 0.0]), 0.0, 5.0).unwrap();
        assert!((t - (5.0 + 875.0 / 50.0)).abs() < 1e-8, "{t}");
        let fleeing = Track {
            start: [100.0, 0.0, 0.0],
            velocity: [60.0, 0.0, 0.0],
        };
        assert_eq!(earliest_arrival(&mover, &fleeing, 0.0, 5.0), None);
    }
}
