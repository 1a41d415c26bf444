//! The `pso+sqp` solver on the mission: it reaches the triangle bound
//! where the PSO stops far from it, and never returns a worse point.

use crate::support::bundled;
use nlp::Problem;
use rand::{Rng, SeedableRng};
use uaav_auv_bench::harness::row_budget;
use uaav_auv_bench::harness::{refine_two_phase, run_two_phase, Overrides, RunSettings};
use uaav_auv_bench::transcription::{Phase2, Transcription};

/// Issue target: the refined static two-phase strike, default seed, is
/// feasible and within 1 mm of the 5 m bound (the PSO alone stops 0.87 m
/// from it).
#[test]
fn refined_static_strike_reaches_the_bound() {
    let s = bundled("static");
    let settings = RunSettings::new(&s, &Overrides::default());
    let pso = run_two_phase(&s, &settings).unwrap();
    let refined = refine_two_phase(&s, &settings, &pso).unwrap();
    let gap = refined.gap().expect("the refined strike is feasible");
    assert!(gap <= 1e-3, "gap {gap} m");
    assert!(
        gap >= -1e-9,
        "J2 below the bound: the verdict is wrong ({gap})"
    );
    assert!(refined.outcome.hit);
    // Phase 2's swarm (c1 = c2 = 1) ends near the bound; the refinement
    // closes what is left.
    let pso_gap = pso.gap().unwrap();
    assert!(
        pso_gap > 0.1 && pso_gap > 100.0 * gap,
        "PSO gap {pso_gap} m"
    );
    // Phase 1 was refined to an earlier, continuous contact time, and the
    // mission continues from it (sqp.chain_phase1, the default).
    let p1 = refined.phases[0]
        .refinement
        .as_ref()
        .expect("phase 1 refined");
    assert!(p1.objective <= p1.start_objective);
    assert_eq!(p1.start_objective, pso.outcome.tf1.unwrap());
    assert_eq!(refined.outcome.tf1, Some(p1.objective));
    assert!(refined.phase1_refinement.is_none());
}

/// Phase 1's correction floor (`sqp.phase1_correction_ratio_floor`): a
/// full step rejected with a merit ratio below it is not corrected, while
/// without the floor such steps are (static's seed 0 has several, rejected
/// at ratios of -1e4 to -5e4 after its halvings failed).
#[test]
fn phase1_corrects_no_step_rejected_below_its_floor() {
    let mut s = bundled("static");
    let floor = s.sqp.refinement.phase1_correction_ratio_floor;
    assert!(floor.is_finite(), "the default floor is set");
    let settings = RunSettings::new(&s, &Overrides::default());
    let pso = run_two_phase(&s, &settings).unwrap();
    let corrected_below = |s: &uaav_auv_bench::scenario::Scenario| {
        let refined = refine_two_phase(s, &settings, &pso).unwrap();
        let log = &refined.phases[0].refinement.as_ref().unwrap().log;
        let below: Vec<usize> = log
            .iter()
            .filter(|r| !r.accepted && r.ratio < floor)
            .map(|r| r.corrections)
            .collect();
        assert!(
            !below.is_empty(),
            "some full step is rejected below the floor"
        );
        below.iter().filter(|&&c| c > 0).count()
    };
    assert_eq!(corrected_below(&s), 0);
    s.sqp.refinement.phase1_correction_ratio_floor = f64::NEG_INFINITY;
    assert!(corrected_below(&s) > 0);
}

/// `sqp.phase1_tf1` (issue 8): `start-cell` ends phase 1 in the sampling
/// interval of the PSO's contact (on offset's seed 0 on its lower edge, 1 s
/// before the PSO's); `descend` starts the same way and then refines one
/// interval lower at a time, so it ends no later, here below that
/// interval. Both missions stay feasible.
#[test]
fn phase1_start_cell_keeps_its_interval_and_descend_goes_below_it() {
    use uaav_auv_bench::scenario::Phase1Tf1;
    let mut s = bundled("offset");
    let dt = s.mission.dt_s;
    let settings = RunSettings::new(&s, &Overrides::default());
    let pso = run_two_phase(&s, &settings).unwrap();
    let tf1_pso = pso.outcome.tf1.unwrap();
    let mut refined_tf1 = |tf1: Phase1Tf1| {
        s.sqp.refinement.phase1_tf1 = tf1;
        let refined = refine_two_phase(&s, &settings, &pso).unwrap();
        assert!(refined.outcome.feasible, "{tf1:?}");
        refined.outcome.tf1.unwrap()
    };
    let in_cell = refined_tf1(Phase1Tf1::StartCell);
    let descended = refined_tf1(Phase1Tf1::Descend);
    assert!(
        in_cell >= tf1_pso - dt && in_cell <= tf1_pso,
        "start-cell tf1 {in_cell} outside ({}, {tf1_pso})",
        tf1_pso - dt
    );
    assert!(
        in_cell - (tf1_pso - dt) < 1e-4,
        "on this seed the interval's lower edge: {in_cell}"
    );
    assert!(descended <= in_cell, "descend {descended} after {in_cell}");
    assert!(
        descended < tf1_pso - dt - 0.01,
        "descend {descended} stayed in the start's interval"
    );
}

/// Issue 9: a seed whose PSO phase 1 is infeasible is not lost before the
/// refinement. The `pso` record stops after phase 1 and says why;
/// `pso+sqp` refines that phase 1 from the PSO's point and either repairs
/// it and goes on, or reports the run failed without solving phase 2.
#[test]
fn an_infeasible_phase1_is_repaired_or_reported_without_phase2() {
    let mut s = bundled("static");
    s.sqp.refinement.starts = 2;
    let (settings, pso) = (0..60)
        .map(|seed| {
            let overrides = Overrides {
                seed: Some(seed),
                swarm_size: Some(30),
                iterations: Some(30),
                ..Overrides::default()
            };
            let settings = RunSettings::new(&s, &overrides);
            let pso = run_two_phase(&s, &settings).unwrap();
            (settings, pso)
        })
        .find(|(_, r)| r.outcome.tf1.is_some() && !r.phases[0].violations.feasible())
        .expect("a seed whose PSO phase 1 makes contact but is infeasible");
    assert_eq!(
        pso.phases.len(),
        1,
        "phase 2 solved from an infeasible phase 1"
    );
    assert!(!pso.outcome.feasible);
    assert!(pso
        .outcome
        .note
        .as_deref()
        .unwrap()
        .contains("phase 2 not solved"));
    let refined = refine_two_phase(&s, &settings, &pso).unwrap();
    let run1 = &refined.phases[0];
    assert!(run1.refinement.is_some(), "phase 1 was refined");
    if run1.violations.feasible() {
        assert_eq!(refined.phases.len(), 2);
        assert_eq!(refined.outcome.tf1, Some(run1.objective));
        assert!(refined.phases[1].refinement.is_some());
    } else {
        assert_eq!(
            refined.phases.len(),
            1,
            "phase 2 refined from an infeasible phase 1"
        );
        assert!(!refined.outcome.feasible);
        let note = refined.outcome.note.as_deref().unwrap();
        assert!(note.contains("after refinement"), "{note}");
    }
}

/// Issue target: on moving-kalman the planned J2 (against the filter's
/// prediction) reaches the bound; the realised J2 differs by at most the
/// prediction error of the strike point.
#[test]
fn refined_kalman_strike_reaches_the_bound_it_planned_for() {
    let s = bundled("moving-kalman");
    let settings = RunSettings::new(&s, &Overrides::default());
    let pso = run_two_phase(&s, &settings).unwrap();
    let refined = refine_two_phase(&s, &settings, &pso).unwrap();
    let o = &refined.outcome;
    assert!(o.feasible);
    let planned = o.j2_planned.unwrap();
    assert!(planned - s.lower_bound_m() <= 1e-3, "planned J2 {planned}");
    let (p, t) = (o.target_planned.unwrap(), o.target_true.unwrap());
    let error = ((p[0] - t[0]).powi(2) + (p[1] - t[1]).powi(2) + (p[2] - t[2]).powi(2)).sqrt();
    assert!((o.j2.unwrap() - planned).abs() <= error + 1e-9);
}

/// From random points of the static phase 2, a short refinement by
/// `solve` never returns a point that the true transcription finds less
/// feasible or, equally feasible, worse.
fn never_worse_from_random_points(
    seed: u64,
    solve: impl Fn(&Phase2, &[f64], &sqp::Settings) -> sqp::Outcome,
) {
    let s = bundled("static");
    let settings = RunSettings::new(&s, &Overrides::default());
    let pso = run_two_phase(&s, &settings).unwrap();
    let tf1 = pso.outcome.tf1.unwrap();
    let start = (
        pso.phases[0].samples.last().unwrap().uaav,
        s.auv.start.state(),
    );
    let p2 = Phase2::new(&s, settings.points, start, tf1, s.true_track()).with_rows(row_budget(&s));
    let sqp_settings = sqp::Settings {
        max_iterations: 8,
        ..sqp::Settings::default()
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut improved = 0;
    for _ in 0..8 {
        let x0: Vec<f64> = p2
            .lower()
            .iter()
            .zip(p2.upper())
            .map(|(l, u)| rng.random_range(*l..=*u))
            .collect();
        let out = solve(&p2, &x0, &sqp_settings);
        let (v0, v1) = (
            p2.violations(&x0).max_violation(),
            p2.violations(&out.solution.x).max_violation(),
        );
        let (j0, j1) = (
            p2.evaluate(&x0).objective,
            p2.evaluate(&out.solution.x).objective,
        );
        // The refinement's own tolerance on the rows it sees is 1e-6.
        assert!(v1 <= v0.max(2e-6) + 1e-9, "less feasible: {v0} -> {v1}");
        if v0 <= 2e-6 && v1 <= 2e-6 {
            assert!(j1 <= j0 + 1e-9, "worse: {j0} -> {j1}");
        }
        if v1 < v0 || j1 < j0 {
            improved += 1;
        }
    }
    assert!(
        improved >= 4,
        "the refinement should usually improve a random start ({improved}/8)"
    );
}

#[test]
fn first_order_refinement_is_never_worse_than_its_start() {
    never_worse_from_random_points(11, |p, x0, s| {
        sqp::solve(p, x0, s, &mut nlp::NoObserver).unwrap()
    });
}

#[test]
fn second_order_refinement_is_never_worse_than_its_start() {
    never_worse_from_random_points(12, |p, x0, s| {
        sqp::solve_lifted(p, x0, s, &mut nlp::NoObserver).unwrap()
    });
}

/// A seed fixes the refined mission whatever the thread count.
#[test]
fn refined_mission_is_identical_at_one_and_two_threads() {
    let s = bundled("moving-known");
    let settings = RunSettings::new(&s, &Overrides::default());
    let solve = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let pso = run_two_phase(&s, &settings).unwrap();
            refine_two_phase(&s, &settings, &pso).unwrap()
        })
    };
    let (one, two) = (solve(1), solve(2));
    assert_eq!(one.phases.len(), two.phases.len());
    for (a, b) in one.phases.iter().zip(&two.phases) {
        assert_eq!(a.x, b.x, "phase {} differs", a.label);
    }
    assert_eq!(one.outcome.j2, two.outcome.j2);
}

/// Issue 11 part 5: with `sqp.subgrid_safety` the refined plan keeps
/// Eqs. 9, 11, 12 and 13 between samples too (the harness's sub-grid
/// check), still at the bound. The seed is the first of static's whose
/// refined plan without it breaks a between-samples row by more than 5 cm
/// (`reports/runs.csv` has several, by up to a metre).
#[test]
fn subgrid_safety_keeps_the_refined_plan_safe_between_samples() {
    use uaav_auv_bench::model::Family;
    let between = [
        Family::Submerged,
        Family::Debris,
        Family::Seabed,
        Family::Separation,
    ];
    let worst = |r: &uaav_auv_bench::harness::RunRecord| {
        between
            .map(|f| r.outcome.between_samples.worst(f))
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut s = bundled("static");
    let (settings, pso) = (0..15)
        .map(|seed| {
            let overrides = Overrides {
                seed: Some(seed),
                ..Overrides::default()
            };
            let settings = RunSettings::new(&s, &overrides);
            let pso = run_two_phase(&s, &settings).unwrap();
            (settings, pso)
        })
        .find(|(settings, pso)| worst(&refine_two_phase(&s, settings, pso).unwrap()) > 0.05)
        .expect("a seed of 15 whose refined plan is unsafe between samples");
    s.sqp.refinement.subgrid_safety = true;
    let safe = refine_two_phase(&s, &settings, &pso).unwrap();
    assert!(worst(&safe) <= 0.0, "{}", worst(&safe));
    let gap = safe.gap().expect("the safe strike is feasible");
    assert!(gap <= 1e-3, "gap {gap} m");
}

/// Issue 8, the whole method: with a free contact time and re-timed
/// starts, the refined whole mission of the default seed reaches the
/// bound, verified by re-simulation, where its PSO stops hundreds of
/// metres away; the contact moment moved off the sampling grid. With the
/// PSO's contact rule (`first-sample`) the refinement stays far from it.
#[test]
fn refined_whole_mission_reaches_the_bound_with_a_free_contact_time() {
    use uaav_auv_bench::harness::{refine_whole, run_whole};
    use uaav_auv_bench::scenario::WholeContact;
    let mut s = bundled("static");
    let settings = RunSettings::new(&s, &Overrides::default());
    let pso = run_whole(&s, &settings).unwrap();
    let refined = refine_whole(&s, &settings, &pso).unwrap();
    let gap = refined
        .gap()
        .expect("the refined whole mission is feasible");
    assert!((-1e-9..=1e-3).contains(&gap), "gap {gap} m");
    assert!(
        pso.gap().unwrap() > 100.0,
        "the PSO alone is far from the bound"
    );
    let tc = refined.outcome.tf1.expect("a contact time");
    assert!(tc.fract() != 0.0, "t_c = {tc} stayed on a sampling moment");
    s.sqp.refinement.whole_contact = WholeContact::FirstSample;
    let held = refine_whole(&s, &settings, &pso).unwrap();
    assert!(held.gap().unwrap() > 100.0);
}
