//! Runs of the harness: a seed fixes every result whatever the thread
//! count, and the reports are generated from the run records.

use crate::support::bundled;
use uaav_auv_bench::bench::matrix::solve_unit;
use uaav_auv_bench::harness::{
    run_two_phase, run_whole, Method, Overrides, RunRecord, RunSettings, Solver,
};
use uaav_auv_bench::report::summary_markdown;

fn small(seed: u64) -> Overrides {
    Overrides {
        seed: Some(seed),
        swarm_size: Some(20),
        iterations: Some(15),
        ..Default::default()
    }
}

fn run_in_pool(threads: usize, f: impl FnOnce() -> RunRecord + Send) -> RunRecord {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn fingerprint(r: &RunRecord) -> Vec<u64> {
    let mut bits: Vec<u64> = r
        .phases
        .iter()
        .flat_map(|p| p.x.iter().map(|v| v.to_bits()))
        .collect();
    bits.extend(r.outcome.j2.map(f64::to_bits));
    bits.extend(r.outcome.tf1.map(f64::to_bits));
    bits
}

/// The same seed gives bit-identical runs on one and on two threads.
#[test]
fn a_seed_fixes_the_result_whatever_the_thread_count() {
    let s = bundled("moving-kalman");
    let settings = RunSettings::new(&s, &small(3));
    let one = run_in_pool(1, || run_two_phase(&s, &settings).unwrap());
    let two = run_in_pool(2, || run_two_phase(&s, &settings).unwrap());
    assert_eq!(fingerprint(&one), fingerprint(&two));
    let whole_one = run_in_pool(1, || run_whole(&s, &settings).unwrap());
    let whole_two = run_in_pool(2, || run_whole(&s, &settings).unwrap());
    assert_eq!(fingerprint(&whole_one), fingerprint(&whole_two));
    let other = run_two_phase(&s, &RunSettings::new(&s, &small(4))).unwrap();
    assert_ne!(
        fingerprint(&one),
        fingerprint(&other),
        "another seed gives another run"
    );
}

/// Every evaluation is counted: N × iterations per swarm, per phase.
#[test]
fn budgets_are_the_same_per_phase_and_method() {
    let s = bundled("static");
    let settings = RunSettings::new(&s, &small(1));
    let two = run_two_phase(&s, &settings).unwrap();
    let whole = run_whole(&s, &settings).unwrap();
    for p in two.phases.iter().chain(&whole.phases) {
        assert_eq!(p.evaluations, 20 * 15, "phase {}", p.label);
        assert_eq!(p.history.len(), 15);
        assert_eq!(p.final_swarm.particles, 20);
    }
}

/// The comparison table and verdict come from the records: change a
/// record and the report changes with it.
#[test]
fn the_summary_is_generated_from_the_records() {
    let s = bundled("static");
    let settings = RunSettings::new(&s, &small(2));
    let mut records = vec![
        run_two_phase(&s, &settings).unwrap(),
        run_whole(&s, &settings).unwrap(),
    ];
    let md = summary_markdown(&records, "test");
    for r in &records {
        if let Some(j2) = r.outcome.j2 {
            assert!(
                md.contains(&format!("{j2:.4}")),
                "J2 {j2:.4} of {} missing",
                r.method.name()
            );
        }
    }
    assert!(md.contains("## Two-phase against whole"));
    assert!(md.contains("Table 4"));
    // Make the whole method a perfect hit: the verdict must follow.
    let whole = &mut records[1];
    whole.outcome.feasible = true;
    whole.outcome.hit = true;
    whole.outcome.j2 = Some(5.0);
    records[0].outcome.hit = false;
    let md = summary_markdown(&records, "test");
    assert!(
        md.contains("whole is better (disagrees with the paper)"),
        "{md}"
    );
    assert!(md.contains("5.0000"));
}

/// Two vehicles that pass through each other between two samples are
/// 20 m apart at both samples but 0 m apart half-way: only the sub-grid
/// sees it.
#[test]
fn the_sub_grid_sees_a_crossing_between_samples() {
    use uaav_auv_bench::harness::between_samples;
    use uaav_auv_bench::model::{Control, Family, State};
    use uaav_auv_bench::transcription::{Sample, Violations};
    let s = bundled("static");
    let state = |x: f64, phi: f64| State {
        position: [x, 500.0, 20.0],
        speed: 20.0,
        theta: 0.0,
        phi,
    };
    let sample = |t: f64, xu: f64, xa: f64| Sample {
        t,
        uaav: state(xu, 0.0),
        uaav_control: Control::zero(),
        auv: state(xa, std::f64::consts::PI),
        auv_control: Control::zero(),
    };
    let samples = [sample(0.0, 0.0, 20.0), sample(1.0, 20.0, 0.0)];
    let mut v = Violations::default();
    between_samples(&s.constraints(), &samples, 10, Some(0.0), &mut v);
    let d_safe = s.strike.d_safe_m;
    assert!(
        (v.worst(Family::Separation) - d_safe).abs() < 1e-9,
        "{}",
        v.worst(Family::Separation)
    );
    let mut before_contact = Violations::default();
    between_samples(&s.constraints(), &samples, 10, None, &mut before_contact);
    assert!(!before_contact.applied(Family::Separation));
}

/// Each stage's swarm takes its own table (`pso.phase2`, `pso.whole`) over
/// phase 1's `[pso]` fields, field by field; the paper's swarm ignores
/// them, and the command line's phase-2 clamp and handling come on top.
#[test]
fn stage_swarms_take_their_own_dynamics() {
    let mut s = bundled("static");
    s.pso.solver.c1 = 2.0;
    s.pso.solver.c2 = 1.8;
    s.pso.stages.phase2.c1 = Some(1.0);
    s.pso.stages.phase2.c2 = None;
    s.pso.stages.whole.c1 = None;
    s.pso.stages.whole.c2 = Some(0.5);
    let settings = RunSettings::new(&s, &Overrides::default());
    let coefficients = |stage| {
        let p = settings.pso_for_stage(stage);
        (p.c1, p.c2)
    };
    assert_eq!(coefficients(1), (2.0, 1.8));
    assert_eq!(coefficients(2), (1.0, 1.8));
    assert_eq!(coefficients(3), (2.0, 0.5));
    let paper = RunSettings::new(
        &s,
        &Overrides {
            paper_pso: true,
            ..Default::default()
        },
    );
    for stage in 1..=3 {
        let p = paper.pso_for_stage(stage);
        assert_eq!((p.c1, p.c2), (2.0, 2.0), "stage {stage}");
    }
    let pso_paper = settings.paper().pso_for_stage(2);
    assert_eq!((pso_paper.c1, pso_paper.c2), (2.0, 2.0));
    let overridden = RunSettings::new(
        &s,
        &Overrides {
            phase2_velocity_clamp: Some(0.05),
            ..Default::default()
        },
    )
    .pso_for_stage(2);
    assert_eq!((overridden.velocity_clamp, overridden.c1), (0.05, 1.0));
}

/// The ring radii: the bundled scenarios' 4 (phase 1), 8 (phase 2) and 0
/// (the whole method's paper swarm); the command line's radii override
/// phase 1's and phase 2's; the paper's swarm uses the whole swarm's best
/// in every stage.
#[test]
fn each_stage_takes_its_own_ring_radius() {
    let s = bundled("static");
    let radii = |settings: &RunSettings| -> Vec<usize> {
        (1..=3)
            .map(|stage| settings.pso_for_stage(stage).neighbourhood)
            .collect()
    };
    assert_eq!(
        radii(&RunSettings::new(&s, &Overrides::default())),
        [4, 8, 0]
    );
    let overridden = Overrides {
        neighbourhood: Some(1),
        phase2_neighbourhood: Some(0),
        ..Default::default()
    };
    assert_eq!(radii(&RunSettings::new(&s, &overridden)), [1, 0, 0]);
    let paper = Overrides {
        paper_pso: true,
        ..Default::default()
    };
    assert_eq!(radii(&RunSettings::new(&s, &paper)), [0, 0, 0]);
    let default = RunSettings::new(&s, &Overrides::default());
    assert_eq!(radii(&default.paper()), [0, 0, 0]);
}

/// A unit's rows come in the solvers' fixed order, whichever way they are
/// asked for, and each is the row its solver gives alone: running the
/// refinement beside the other solvers changes no result.
#[test]
fn a_units_solvers_side_by_side_give_their_own_rows_in_order() {
    let s = bundled("moving-kalman");
    let settings = RunSettings::new(&s, &small(3));
    let order = [
        Solver::Pso,
        Solver::PsoPaper,
        Solver::PsoClosedLoop,
        Solver::PsoSqpSubgrid,
        Solver::PsoSqpClosedLoop,
        Solver::PsoSqp,
    ];
    let mut asked = order;
    asked.reverse();
    let rows = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| solve_unit(&s, Method::TwoPhase, &settings, &asked).unwrap());
    let solvers: Vec<Solver> = rows.iter().map(|r| r.solver).collect();
    assert_eq!(solvers, order);
    assert!(
        rows[1..].iter().any(|r| r.outcome.j2.is_some()),
        "some row reaches phase 2"
    );
    for row in &rows {
        let alone = solve_unit(&s, Method::TwoPhase, &settings, &[row.solver]).unwrap();
        assert_eq!(alone.len(), 1, "{:?}", row.solver);
        assert_eq!(fingerprint(&alone[0]), fingerprint(row), "{:?}", row.solver);
    }
}
