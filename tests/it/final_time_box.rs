//! The derived final-time boxes hold against brute force (issue 9): with
//! the model's own RK4 and held controls, no control of a coarse grid (nor
//! the straight-line pursuit at full speed) brings a vehicle within
//! d_safe / 2 of the target before the derived lower end, and a pursuit
//! with an arrival-time speed law gets there at the lower end plus a
//! second, mid-box and at the upper end.

use uaav_auv_bench::harness::planner_track;
use uaav_auv_bench::harness::row_budget;
use uaav_auv_bench::model::{rk4_step, Control, Limits, State};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::target::Track;
use uaav_auv_bench::transcription::final_time_box::{
    earliest_arrival, phase2_box, whole_box, Mover, TF_MAX_FACTOR,
};
use uaav_auv_bench::transcription::Phase2;

use crate::support::bundled as scenario;

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// Simulates `policy` from `s0` over `t` seconds in Δt = 1 steps (the
/// last one fractional), the control held over each step.
fn fly(
    s0: &State<f64>,
    t: f64,
    mut policy: impl FnMut(&State<f64>, f64) -> Control<f64>,
) -> State<f64> {
    let mut s = *s0;
    let mut now = 0.0;
    while now < t - 1e-12 {
        let h = (t - now).min(1.0);
        let u = policy(&s, now);
        s = rk4_step(&s, &u, h);
        now += h;
    }
    s
}

/// Turn towards the target's position at `t_end` at the rate limits and
/// hold the speed that arrives at `t_end` (at least, full acceleration).
fn pursuit(
    limits: Limits,
    goal: [f64; 3],
    t_end: f64,
) -> impl FnMut(&State<f64>, f64) -> Control<f64> {
    move |s, now| {
        let d = [0, 1, 2].map(|i| goal[i] - s.position[i]);
        let horizontal = d[0].hypot(d[1]);
        let (phi, theta) = (d[1].atan2(d[0]), d[2].atan2(horizontal));
        let wrap = |a: f64| {
            (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
        };
        let remaining = distance(goal, s.position);
        let v_want = (remaining / (t_end - now).max(1e-9)).min(limits.v_max);
        let h = (t_end - now).min(1.0);
        Control {
            q: (wrap(theta - s.theta) / h).clamp(-limits.q_max, limits.q_max),
            r: (wrap(phi - s.phi) / h).clamp(-limits.r_max, limits.r_max),
            a: ((v_want - s.speed) / h).clamp(-limits.a_max, limits.a_max),
        }
    }
}

/// The closest any grid control (constant q, r, full acceleration capped
/// at v_max) or the full-speed pursuit comes to `track` at time `t`.
fn closest_at(s0: &State<f64>, limits: Limits, track: &Track, t0: f64, t: f64) -> f64 {
    let goal = track.position(t0 + t);
    let mut best = distance(fly(s0, t, pursuit(limits, goal, 0.0)).position, goal);
    for i in -5..=5 {
        for j in -20..=20 {
            let (q, r) = (
                limits.q_max * i as f64 / 5.0,
                limits.r_max * j as f64 / 20.0,
            );
            let end = fly(s0, t, |s, _| Control {
                q,
                r,
                a: (limits.v_max - s.speed).clamp(-limits.a_max, limits.a_max),
            });
            best = best.min(distance(end.position, goal));
        }
    }
    best
}

/// One vehicle: nothing within `slack` before its own derived arrival
/// time, a pursuit within it from the box's lower end `lo` + 1 s (the
/// later vehicle's arrival: the earlier one may need the time to turn,
/// which the bound ignores) up to `upper`.
fn check_vehicle(
    label: &str,
    s0: &State<f64>,
    limits: Limits,
    track: &Track,
    t0: f64,
    slack: f64,
    (lo, upper): (f64, f64),
) {
    let mover = Mover {
        state: *s0,
        limits,
        depart_s: t0,
    };
    let lb = earliest_arrival(&mover, track, t0, slack).expect("an arrival") - t0;
    for t in [0.5 * lb, lb - 1.0, lb - 0.05] {
        let d = closest_at(s0, limits, track, t0, t);
        assert!(
            d > slack,
            "{label}: within {d:.3} m at {t:.2} s, below the derived {lb:.3} s"
        );
    }
    for t in [lo + 1.0, 0.5 * (lo + upper), upper] {
        let goal = track.position(t0 + t);
        let end = fly(s0, t, pursuit(limits, goal, t));
        let d = distance(end.position, goal);
        assert!(
            d <= slack,
            "{label}: no pursuit within {slack} m at {t:.2} s ({d:.3} m; lower {lb:.3} s)"
        );
    }
}

fn check_phase2(name: &str, uaav: State<f64>, tf1: f64) {
    let s = scenario(name);
    let track = planner_track(&s, tf1).track;
    let auv = s.auv.start.state();
    let (lo, hi) = phase2_box(&s, (&uaav, &auv), tf1, &track);
    assert!((hi - TF_MAX_FACTOR * lo).abs() < 1e-9);
    let slack = s.lower_bound_m();
    check_vehicle(
        &format!("{name} AUV"),
        &auv,
        s.auv.limits,
        &track,
        tf1,
        slack,
        (lo, hi),
    );
    check_vehicle(
        &format!("{name} UAAV"),
        &uaav,
        s.uaav.water,
        &track,
        tf1,
        slack,
        (lo, hi),
    );
    let problem = Phase2::new(&s, 20, (uaav, auv), tf1, track).with_rows(row_budget(&s));
    assert_eq!(problem.final_time_box(), (lo, hi));
}

/// A UAAV just after contact: 30 m from the AUV, diving, heading off.
fn uaav_near(s: &Scenario, speed: f64, theta: f64, phi: f64) -> State<f64> {
    let p = s.auv.start.position_m;
    State {
        position: [p[0] + 20.0, p[1] - 20.0, p[2] - 10.0],
        speed,
        theta,
        phi,
    }
}

#[test]
fn static_phase2_box_holds_and_sits_at_the_auvs_minimum_time() {
    let s = scenario("static");
    check_phase2("static", uaav_near(&s, 40.0, 0.3, -0.5), 17.0);
    let (lo, hi) = phase2_box(
        &s,
        (&uaav_near(&s, 40.0, 0.3, -0.5), &s.auv.start.state()),
        17.0,
        &s.true_track(),
    );
    // 5 s to 50 m/s (125 m), then (1005.03 - 5 - 125) / 50: below the
    // 22.55 s an independent solve found with the turning limits.
    assert!((lo - 22.5006).abs() < 1e-3 && lo < 22.55, "{lo}");
    assert!(
        hi > 61.0,
        "the bound is reachable up to about 61 s (SPEC §5): {hi}"
    );
}

#[test]
fn moving_phase2_boxes_hold() {
    let s = scenario("moving-known");
    check_phase2("moving-known", uaav_near(&s, 60.0, 0.1, 0.4), 16.0);
    let s = scenario("moving-kalman");
    check_phase2("moving-kalman", uaav_near(&s, 50.0, 0.0, 0.0), 17.0);
    let s = scenario("offset");
    check_phase2("offset", uaav_near(&s, 30.0, 0.2, 2.0), 18.0);
}

#[test]
fn whole_box_waits_for_contact_before_the_auv_departs() {
    for name in ["static", "moving-known", "moving-kalman", "offset"] {
        let s = scenario(name);
        let track = planner_track(&s, 0.0).track;
        let (lo, hi) = whole_box(&s, &track);
        let auv = Mover {
            state: s.auv.start.state(),
            limits: s.auv.limits,
            depart_s: 0.0,
        };
        let from_rest = earliest_arrival(&auv, &track, 0.0, s.lower_bound_m()).unwrap();
        assert!(lo > from_rest + 5.0, "{name}: {lo} vs {from_rest}");
        assert!((hi - TF_MAX_FACTOR * lo).abs() < 1e-9);
    }
}

#[test]
fn a_scenario_may_override_either_end() {
    let mut s = scenario("static");
    let (uaav, auv) = (uaav_near(&s, 40.0, 0.3, -0.5), s.auv.start.state());
    s.phase2.tf_max_s = Some(50.0);
    assert!((phase2_box(&s, (&uaav, &auv), 17.0, &s.true_track()).1 - 50.0).abs() < 1e-12);
    s.phase2.tf_min_s = Some(25.0);
    assert_eq!(
        phase2_box(&s, (&uaav, &auv), 17.0, &s.true_track()),
        (25.0, 50.0)
    );
}
