//! The transcriptions on hand-built decision vectors: sampling
//! moments, the fractional final step, contact, the static AUV, J2.

use crate::support::{bundled, edited};
use nlp::Problem;
use uaav_auv_bench::harness::{
    planner_track_for_seed, row_budget, run_whole, whole_starts, Overrides, RunSettings,
};
use uaav_auv_bench::model::Family;
use uaav_auv_bench::transcription::Transcription;
use uaav_auv_bench::transcription::{Collocation, Phase1, Phase2, Whole, WholeFreeContact};

const D: usize = 20;

/// The UAAV starting 5 m above the AUV's position, diving at 0.5 rad and
/// 10 m/s: it enters the water within the contact distance in seconds.
fn near_start() -> uaav_auv_bench::scenario::Scenario {
    edited(
        "static",
        &[(
            "start = { position_m = [-2000.0, 500.0, -200.0], speed_mps = 100.0, theta_rad = 0.0, phi_rad = 0.0 }",
            "start = { position_m = [-1010.0, 100.0, -5.0], speed_mps = 10.0, theta_rad = 0.5, phi_rad = 0.0 }",
        )],
    )
}

/// Level flight at z = −200 m never reaches the water: no contact, the
/// phase fails at max_time with the miss distance as its violation.
#[test]
fn phase1_level_flight_never_makes_contact() {
    let s = bundled("static");
    let p = Phase1::new(&s, D);
    let x = vec![0.0; 3 * D];
    let (end, rec) = p.record(&x);
    assert_eq!(end.contact_time, None);
    assert!((rec.samples.last().unwrap().t - s.phase1.max_time_s).abs() < 1e-9);
    assert!(rec.violations.worst(Family::Contact) > 200.0);
    let e = p.evaluate(&x);
    assert!(!e.is_feasible());
    assert_eq!(e.objective, s.phase1.max_time_s);
}

/// A UAAV diving from just above the AUV makes contact at the first
/// sampling moment where it is under water and within d_com.
#[test]
fn phase1_dive_makes_contact_at_first_qualifying_moment() {
    let s = near_start();
    let p = Phase1::new(&s, D);
    let (end, rec) = p.record(&vec![0.0; 3 * D]);
    let tf1 = end.contact_time.expect("contact");
    // z(t) = −5 + 10 sin(0.5) t at constant speed and pitch: under water after 1.04 s.
    assert_eq!(tf1, 2.0);
    let last = rec.samples.last().unwrap();
    assert!(last.uaav.position[2] > 0.0);
    for s in &rec.samples {
        assert_eq!(s.auv, rec.samples[0].auv, "the AUV is static in phase 1");
    }
    assert!(rec.violations.worst(Family::Contact) <= 0.0);
}

fn phase2_from_start(tf: f64) -> (Phase2, Vec<f64>) {
    let s = bundled("static");
    let uaav = uaav_auv_bench::model::State {
        position: [-1000.0, 130.0, 25.0],
        speed: 20.0,
        theta: 0.0,
        phi: 0.0,
    };
    let p = Phase2::new(&s, D, (uaav, s.auv.start.state()), 17.0, s.true_track())
        .with_rows(row_budget(&s));
    let mut x = vec![0.0; 6 * D + 1];
    x[6 * D] = tf;
    (p, x)
}

/// A fractional tf2 ends with a shorter last step at exactly tf1 + tf2.
#[test]
fn phase2_samples_every_dt_and_the_fractional_end() {
    let (p, x) = phase2_from_start(20.5);
    let (strike, rec) = p.record(&x);
    let times: Vec<f64> = rec.samples.iter().map(|s| s.t).collect();
    assert_eq!(times.len(), 22);
    assert!((times[0] - 17.0).abs() < 1e-12);
    assert!((times[20] - 37.0).abs() < 1e-12);
    assert!((times[21] - 37.5).abs() < 1e-12);
    // Level flight at 20 m/s for 20.5 s.
    assert!((strike.uaav.position[0] - (-1000.0 + 20.0 * 20.5)).abs() < 1e-9);
    let (p, x) = phase2_from_start(20.0);
    assert_eq!(p.record(&x).1.samples.len(), 21);
}

/// J2 is the larger of the two distances to the target at the strike.
#[test]
fn phase2_objective_is_the_larger_distance() {
    let (p, x) = phase2_from_start(20.0);
    let (strike, _) = p.record(&x);
    let uaav = [-600.0f64, 130.0, 25.0];
    let auv = [-1000.0f64, 100.0, 20.0];
    let d = |a: [f64; 3]| (a[0].powi(2) + a[1].powi(2) + (a[2] - 30.0).powi(2)).sqrt();
    assert!((strike.j2() - d(uaav).max(d(auv))).abs() < 1e-9);
    assert!((p.evaluate(&x).objective - strike.j2()).abs() < 1e-12);
}

/// Whole method, no contact: the AUV never moves and the mission is infeasible.
#[test]
fn whole_without_contact_keeps_the_auv_static() {
    let s = bundled("static");
    let w = Whole::new(&s, D, s.true_track()).with_rows(row_budget(&s));
    let mut x = vec![0.0; 6 * D + 1];
    x[6 * D] = 40.0;
    for v in &mut x[5 * D..6 * D] {
        *v = 5.0; // the AUV would accelerate if it were allowed to move
    }
    let (end, rec) = w.record(&x);
    assert_eq!(end.contact_time, None);
    assert!(rec.samples.iter().all(|s| s.auv == rec.samples[0].auv));
    assert!(rec.violations.worst(Family::Contact) > 0.0);
    assert!(
        !rec.violations.applied(Family::Separation),
        "Eq. 13 applies only after contact"
    );
    assert!(!w.evaluate(&x).is_feasible());
}

/// Whole method with contact: the AUV is static up to t_c, then follows
/// its own controls collocated over [t_c, tf].
#[test]
fn whole_with_contact_releases_the_auv_at_contact() {
    let s = near_start();
    let w = Whole::new(&s, D, s.true_track()).with_rows(row_budget(&s));
    let mut x = vec![0.0; 6 * D + 1];
    x[6 * D] = 30.0;
    for v in &mut x[5 * D..6 * D] {
        *v = 1.0;
    }
    let (end, rec) = w.record(&x);
    let tc = end.contact_time.expect("contact");
    assert_eq!(tc, 2.0);
    let start = rec.samples[0].auv;
    for sample in &rec.samples {
        if sample.t <= tc {
            assert_eq!(
                sample.auv, start,
                "static before contact at t = {}",
                sample.t
            );
        }
    }
    let last = rec.samples.last().unwrap();
    assert!((last.t - 30.0).abs() < 1e-12);
    // 28 s at 1 m/s² from rest, straight ahead along x.
    assert!((last.auv.speed - 28.0).abs() < 1e-9);
    assert!((last.auv.position[0] - (start.position[0] + 0.5 * 28.0 * 28.0)).abs() < 1e-6);
    assert!(rec.violations.applied(Family::Separation));
}

/// The whole mission with a free contact time (issue 8): with t_c on the
/// whole moment at which [`Whole`] makes contact, it is the same mission
/// (the split step has length zero), sample for sample and row for row.
#[test]
fn whole_free_contact_on_the_contact_moment_is_the_whole_mission() {
    let s = near_start();
    let w = Whole::new(&s, D, s.true_track()).with_rows(row_budget(&s));
    let free = WholeFreeContact::new(&s, D, s.true_track());
    let mut x = vec![0.0; 6 * D + 1];
    x[6 * D] = 30.0;
    for v in &mut x[5 * D..6 * D] {
        *v = 1.0;
    }
    let (end, rec) = w.record(&x);
    let tc = end.contact_time.expect("contact");
    let xf = WholeFreeContact::extend(&x, tc);
    let (free_end, free_rec) = free.record_distinct(&xf);
    assert_eq!(free_end.contact_time, Some(tc));
    assert_eq!(free_rec.samples.len(), rec.samples.len());
    for (a, b) in rec.samples.iter().zip(&free_rec.samples) {
        assert_eq!(a.t, b.t);
        for (p, q) in a.uaav.components().iter().zip(b.uaav.components()) {
            assert!((p - q).abs() <= 1e-12 * (1.0 + p.abs()), "UAAV at {}", a.t);
        }
        for (p, q) in a.auv.components().iter().zip(b.auv.components()) {
            assert!((p - q).abs() <= 1e-12 * (1.0 + p.abs()), "AUV at {}", a.t);
        }
    }
    for f in Family::ALL {
        let (a, b) = (rec.violations.worst(f), free_rec.violations.worst(f));
        assert!(a == b || (a - b).abs() <= 1e-9, "{f:?}: {a} against {b}");
    }
    assert!((w.evaluate(&x).objective - free.evaluate(&xf).objective).abs() < 1e-9);
}

/// Between two whole moments, t_c is a sampling moment of both vehicles:
/// the AUV waits there until t_c, then accelerates for tf − t_c.
#[test]
fn whole_free_contact_releases_the_auv_at_its_contact_time() {
    let s = near_start();
    let free = WholeFreeContact::new(&s, D, s.true_track());
    let mut x = vec![0.0; 6 * D + 2];
    x[6 * D] = 30.0;
    x[6 * D + 1] = 2.5;
    for v in &mut x[5 * D..6 * D] {
        *v = 1.0;
    }
    let (end, rec) = free.record(&x);
    assert_eq!(end.contact_time, Some(2.5));
    let times: Vec<f64> = rec.samples.iter().map(|s| s.t).collect();
    assert_eq!(&times[..5], &[0.0, 1.0, 2.0, 2.5, 3.0]);
    assert_eq!(times.len(), 32);
    let start = rec.samples[0].auv;
    assert!(rec.samples[..4].iter().all(|s| s.auv == start));
    let last = rec.samples.last().unwrap();
    assert!((last.auv.speed - 27.5).abs() < 1e-9);
    assert!((last.auv.position[0] - (start.position[0] + 0.5 * 27.5 * 27.5)).abs() < 1e-6);
    // t_c after tf breaks the ordering row.
    x[6 * D + 1] = 31.0;
    assert!(free.violations(&x).worst(Family::Contact) >= 1.0 - 1e-12);
}

/// The re-timed start keeps the UAAV's controls of mission time at the new
/// collocation times (held past the old tf) and moves only tf; the
/// refinement tries the re-timed starts in the order of the factors.
#[test]
fn retimed_whole_start_keeps_the_uaav_controls_of_mission_time() {
    let s = bundled("static");
    let free = WholeFreeContact::new(&s, D, s.true_track());
    let mut x: Vec<f64> = (0..6 * D).map(|j| ((j * 7) % 11) as f64 / 110.0).collect();
    x.extend([40.0, 20.0]);
    let y = free.retimed(&x, 60.0);
    assert_eq!((y[6 * D], y[6 * D + 1]), (60.0, 20.0));
    assert_eq!(
        &y[3 * D..6 * D],
        &x[3 * D..6 * D],
        "the AUV's nodes are stretched"
    );
    // Static seed 15's whole PSO result ends on the acceleration's lower
    // edge: its interpolation rounds past the box by an ulp unless clamped.
    let settings = RunSettings::new(
        &s,
        &Overrides {
            seed: Some(15),
            ..Overrides::default()
        },
    );
    let pso = run_whole(&s, &settings).unwrap();
    let planned = planner_track_for_seed(&s, 15, 0.0).track;
    let (w, free) = (
        Whole::new(&s, D, planned),
        WholeFreeContact::new(&s, D, planned),
    );
    let tc = w
        .record(&pso.phases[0].x)
        .0
        .contact_time
        .expect("a contact");
    let x0 = WholeFreeContact::extend(&pso.phases[0].x, tc);
    let arrival = free.auv_arrival(&s, tc).expect("an arrival");
    for factor in [1.0, 1.15, 1.3, 1.6, 2.0] {
        let z = free.retimed(&x0, tc + factor * (arrival - tc));
        assert!((0..z.len()).all(|j| free.lower()[j] <= z[j] && z[j] <= free.upper()[j]));
    }
    // The refinement's starts: the bundled factors (1.3 first) that
    // lengthen the mission, in their order, then the PSO's best as it is.
    let starts = whole_starts(&free, &w, &pso.phases[0].x, &s);
    let (tf, box_tf) = (x0[6 * D], (free.lower()[6 * D], free.upper()[6 * D]));
    let expected: Vec<f64> = [1.3, 1.15, 1.0, 1.6, 2.0]
        .iter()
        .map(|f| tc + f * (arrival - tc))
        .filter(|&t| t > tf)
        .map(|t| t.clamp(box_tf.0, box_tf.1))
        .collect();
    let retimed: Vec<f64> = starts[..starts.len() - 1]
        .iter()
        .map(|z| z[6 * D])
        .collect();
    assert!(!expected.is_empty());
    assert_eq!(retimed, expected);
    assert_eq!(starts.last(), Some(&x0));
    let c = Collocation::new(D);
    for (m, &node) in c.nodes().iter().enumerate() {
        let at = c.locate((node * 60.0 / 40.0).min(1.0));
        for channel in 0..3 {
            let old = at.interpolate(&x[channel * D..(channel + 1) * D]);
            assert!((y[channel * D + m] - old).abs() < 1e-15);
        }
    }
}

/// A transcription seen through `evaluate` only: the swarm cannot cut its
/// simulations short.
struct FullOnly<'a, P: ?Sized>(&'a P);

impl<P: Problem + ?Sized> Problem for FullOnly<'_, P> {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.0.bounds()
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        self.0.evaluate(x)
    }
}

/// Issue 12's early exit: a simulation stopped once its violation is past
/// the budget returns a violation above it and no larger than the full
/// one; a point within the budget is evaluated in full; and the PSO of
/// phase 1, of phase 2 and of the whole method (each four particles at a
/// time) chooses exactly as with full evaluations one at a time.
#[test]
fn early_exit_changes_no_choice_of_the_swarm() {
    let s = bundled("static");
    let p1 = Phase1::new(&s, D);
    let mut x = vec![0.0; p1.dim()];
    for (j, v) in x.iter_mut().enumerate() {
        *v = p1.upper()[j] * if j % 3 == 0 { 0.9 } else { -0.4 };
    }
    let full = p1.evaluate(&x);
    assert!(full.violation > 1.0, "the test point is infeasible");
    let cut = p1.evaluate_within(&x, 0.0);
    assert!(
        cut.violation > 0.0 && cut.violation < full.violation,
        "{cut:?} {full:?}"
    );
    assert_eq!(p1.evaluate_within(&x, f64::INFINITY), full);
    assert_eq!(p1.evaluate_within(&x, full.violation), full);
    let settings = pso::Settings {
        iterations: 30,
        ..s.pso.solver.clone()
    };
    let w = Whole::new(&s, D, s.true_track()).with_rows(row_budget(&s));
    let (p2, _) = phase2_from_start(30.0);
    for problem in [&p1 as &dyn Problem, &w, &p2] {
        let a = pso::solve(problem, &settings, &mut nlp::NoObserver).unwrap();
        let b = pso::solve(&FullOnly(problem), &settings, &mut nlp::NoObserver).unwrap();
        assert_eq!(a.solution.x, b.solution.x);
        assert_eq!(a.solution.evaluation, b.solution.evaluation);
        assert_eq!(a.final_evaluations, b.final_evaluations);
    }
}

/// Evaluates groups of random points of `p` (in and beyond the box, a
/// third of them with every range six times wider; tf, when `final_time`,
/// on whole seconds for a quarter) with `evaluate_many`, and asserts that
/// each result is the point's `evaluate_within` to the bit. Returns how
/// many points were checked and how many of them the budget cut short.
fn assert_lanes_match(p: &dyn Problem, seed: u64, final_time: bool) -> (usize, usize) {
    assert_lanes_match_each(p, seed, final_time, |_| {})
}

/// [`assert_lanes_match`], handing every checked point to `each`.
fn assert_lanes_match_each(
    p: &dyn Problem,
    seed: u64,
    final_time: bool,
    mut each: impl FnMut(&[f64]),
) -> (usize, usize) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = p.dim();
    let (mut checked, mut cut) = (0, 0);
    for group in (1..=9).chain([23]) {
        let mut xs = Vec::with_capacity(group * n);
        let mut budgets = Vec::with_capacity(group);
        for k in 0..group {
            let widen = if k % 3 == 0 { 6.0 } else { 1.0 };
            xs.extend((0..n).map(|j| {
                let (lo, hi) = (p.lower()[j], p.upper()[j]);
                0.5 * (lo + hi) + widen * (rng.random::<f64>() - 0.5) * (hi - lo)
            }));
            if final_time {
                let tf = xs.last_mut().unwrap();
                *tf = match k % 4 {
                    0 => tf.round().max(1.0),
                    _ => tf.clamp(p.lower()[n - 1], 3.0 * p.upper()[n - 1]),
                };
            }
            budgets.push(match k % 4 {
                0 => f64::INFINITY,
                1 => 0.0,
                _ => rng.random::<f64>() * 20.0,
            });
        }
        let unset = nlp::Evaluation {
            objective: f64::NAN,
            violation: f64::NAN,
        };
        let mut together = vec![unset; group];
        p.evaluate_many(&xs, &budgets, &mut together);
        for (k, e) in together.iter().enumerate() {
            let x = &xs[k * n..(k + 1) * n];
            let alone = p.evaluate_within(x, budgets[k]);
            let bits = |e: &nlp::Evaluation| (e.objective.to_bits(), e.violation.to_bits());
            assert_eq!(
                bits(e),
                bits(&alone),
                "group {group}, point {k}: {e:?} {alone:?}"
            );
            checked += 1;
            cut += usize::from(alone != p.evaluate(x));
            each(x);
        }
    }
    (checked, cut)
}

/// Scenario `name` with the UAAV's limits in water other than in air, so
/// that choosing a lane's medium matters.
fn water_limits_apart(name: &str) -> uaav_auv_bench::scenario::Scenario {
    edited(
        name,
        &[(
            "water = { q_max = 0.1, r_max = 0.2, a_max = 10.0, v_max = 100.0 }",
            "water = { q_max = 0.05, r_max = 0.1, a_max = 4.0, v_max = 30.0 }",
        )],
    )
}

/// Issue 12's structure-of-arrays fitness: phase 2 evaluating its points
/// side by side (`evaluate_many`) gives each point's `evaluate_within` to
/// the bit, over random points in and beyond the box (half-step turns
/// past the small-angle polynomial, a UAAV starting in air, with other
/// limits than in water, across the surface band or staying in air, the
/// debris spheres), tf2 on and off the sampling grid, budgets that cut
/// some simulations short and leave others whole, and groups of one to
/// nine points and of 23 (lanes taking new points as theirs end).
#[test]
fn phase2_in_lanes_evaluates_every_point_as_alone() {
    let s = water_limits_apart("moving-known");
    let (mut checked, mut cut) = (0, 0);
    for (seed, start) in [
        [-1000.0, 130.0, 25.0],
        [-1040.0, 120.0, -3.0],
        [-1040.0, 120.0, -40.0],
        [-500.0, 900.0, 60.0],
    ]
    .into_iter()
    .enumerate()
    {
        let uaav = uaav_auv_bench::model::State {
            position: start,
            speed: 20.0,
            theta: if start[2] < -10.0 { -0.1 } else { 0.2 },
            phi: 0.4,
        };
        let p = Phase2::new(&s, D, (uaav, s.auv.start.state()), 17.0, s.true_track());
        let (c, k) = assert_lanes_match(&p, seed as u64, true);
        (checked, cut) = (checked + c, cut + k);
    }
    assert_eq!(checked, 4 * (45 + 23));
    assert!(cut >= 10, "only {cut} simulations were cut short");
}

/// The same for phase 1: from the bundled start (no contact, every
/// simulation to `max_time`) and from one 5 m above the water near the
/// AUV (contact within seconds), with the UAAV's limits in water apart.
#[test]
fn phase1_in_lanes_evaluates_every_point_as_alone() {
    let near = near_start();
    let apart = water_limits_apart("static");
    let (mut checked, mut cut, mut contacts) = (0, 0, 0);
    for (seed, s) in [&near, &apart].into_iter().enumerate() {
        let p = Phase1::new(s, D);
        let (c, k) = assert_lanes_match(&p, seed as u64, false);
        (checked, cut) = (checked + c, cut + k);
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(9);
        contacts += (0..200)
            .filter(|_| {
                let x: Vec<f64> = (0..p.dim())
                    .map(|j| rand::Rng::random_range(&mut rng, p.lower()[j]..=p.upper()[j]))
                    .collect();
                p.evaluate(&x).objective < s.phase1.max_time_s
            })
            .count();
    }
    assert_eq!(checked, 2 * (45 + 23));
    assert!(cut >= 10, "only {cut} simulations were cut short");
    assert!(contacts >= 10, "only {contacts} contacts");
}

/// The same for the whole method: from a start 20 m above the water and
/// 100 m from the AUV (contact in many points; the AUV, given a speed,
/// held still until t_c, then collocated over [t_c, tf]; the pair's rows
/// from then on), from the same start with the AUV over its speed limit
/// (its rows violated before t_c), and from the bundled start of the
/// static scenario and of the moving one, each with the UAAV's limits in
/// water apart; tf on and off the sampling grid.
/// Both points that make contact and points that never do (Eq. 7's row
/// the closest approach) occur.
#[test]
fn whole_in_lanes_evaluates_every_point_as_alone() {
    let apart = water_limits_apart("static");
    let mut near = near_start();
    near.uaav.start.position_m = [-1100.0, 100.0, -20.0];
    near.uaav.water = apart.uaav.water;
    // A moving start that the AUV must not follow before t_c.
    (near.auv.start.speed_mps, near.auv.start.theta_rad) = (3.0, 0.2);
    let moving = water_limits_apart("moving-known");
    // An AUV over its speed limit from its start: its rows, the same at
    // every moment before t_c, count from the first moment on.
    let mut fast = near.clone();
    fast.auv.start.speed_mps = fast.auv.limits.v_max + 1.0;
    let (mut checked, mut cut, mut contacts) = (0, 0, 0);
    for (seed, s) in [&near, &apart, &moving, &fast].into_iter().enumerate() {
        let w = Whole::new(s, D, s.true_track());
        let (c, k) = assert_lanes_match_each(&w, seed as u64, true, |x| {
            contacts += usize::from(w.record(x).0.contact_time.is_some());
        });
        (checked, cut) = (checked + c, cut + k);
    }
    assert_eq!(checked, 4 * (45 + 23));
    assert!(cut >= 10, "only {cut} simulations were cut short");
    assert!(
        contacts >= 20 && checked - contacts >= 20,
        "{contacts} of {checked} points make contact"
    );
}

/// The IPOPT reference's final-time box (`sqp.phase1_tf1 = "start-cell"`):
/// tf1 held in the sampling interval `[WΔt, (W + 1)Δt]` of a given tf1, a
/// tf1 on a multiple of Δt belonging to the interval below it (SPEC §2's
/// last step of length Δt); the rest of the box unchanged.
#[test]
fn phase1_in_cell_of_holds_tf1_in_its_sampling_interval() {
    use nlp::Problem;
    let s = bundled("static");
    let dt = s.mission.dt_s;
    let free = uaav_auv_bench::transcription::Phase1FreeTime::new(&s, s.collocation.points);
    assert_eq!(free.final_time_bounds(), (dt, s.phase1.max_time_s));
    for (tf1, cell) in [
        (18.0, (17.0, 18.0)),
        (17.4, (17.0, 18.0)),
        (17.0, (16.0, 17.0)),
    ] {
        let confined = free.in_cell_of(tf1 * dt);
        assert_eq!(
            confined.final_time_bounds(),
            (cell.0 * dt, cell.1 * dt),
            "tf1 {tf1}"
        );
        let n = free.dim() - 1;
        assert_eq!(confined.lower()[..n], free.lower()[..n]);
        assert_eq!(confined.upper()[..n], free.upper()[..n]);
    }
    // Cut by the free box: an interval below Δt keeps tf1 at Δt.
    assert_eq!(free.in_cell_of(0.5 * dt).final_time_bounds(), (dt, dt));
}
