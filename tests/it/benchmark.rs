//! The benchmark harness: the run matrix, its rows, shards and merge, the
//! README generated from rows, and the CI gate's verdict.

use crate::support::bundled;
use std::path::Path;
use uaav_auv_bench::bench::gate::{judge, GateConfig};
use uaav_auv_bench::bench::matrix::{merge, Matrix, Shard};
use uaav_auv_bench::harness::{Method, Overrides, Solver};
use uaav_auv_bench::report::readme::{readme_markdown, ReadmeInputs};
use uaav_auv_bench::report::runs_csv::{read_csv, to_csv, RunRow};

fn small_matrix(solvers: &[Solver], seeds: std::ops::Range<u64>) -> Matrix {
    Matrix {
        scenarios: vec![bundled("static"), bundled("moving-kalman")],
        methods: vec![Method::TwoPhase, Method::Whole],
        solvers: solvers.to_vec(),
        seeds: seeds.collect(),
        overrides: Overrides {
            swarm_size: Some(12),
            iterations: Some(6),
            // Small swarms follow the whole swarm's best (the bundled rings
            // need about 70 iterations to spread theirs, README).
            neighbourhood: Some(0),
            phase2_neighbourhood: Some(0),
            ..Default::default()
        },
    }
}

/// Every column but the timings and the machine.
fn without_timings(rows: &[RunRow]) -> Vec<RunRow> {
    rows.iter()
        .map(|r| RunRow {
            time_phase1_s: None,
            time_phase2_s: None,
            time_pso_s: 0.0,
            time_sqp_s: 0.0,
            time_sqp_setup_s: 0.0,
            time_sqp_phase1_s: None,
            time_sqp_phase2_s: None,
            time_sqp_model_s: 0.0,
            time_sqp_clarabel_s: 0.0,
            time_total_s: 0.0,
            cpu: String::new(),
            ..r.clone()
        })
        .collect()
}

/// Shards of the matrix, merged, equal the single run row for row, and
/// rows survive a round trip through the CSV file.
#[test]
fn shards_merge_into_the_single_run() {
    let m = small_matrix(&[Solver::Pso], 0..3);
    let all = m.run(&m.units(), &|| {});
    assert_eq!(all.len(), 2 * 2 * 3);
    let mut pieces = Vec::new();
    for k in 1..=3 {
        let units = m.shard(Shard { k, n: 3 });
        pieces.extend(m.run(&units, &|| {}));
    }
    assert_eq!(without_timings(&merge(pieces)), without_timings(&all));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("runs.csv");
    std::fs::write(&path, to_csv(&all).unwrap()).unwrap();
    assert_eq!(read_csv(&path).unwrap(), all);
}

/// A unit that errors is recorded as failed; the others go on.
#[test]
fn a_failing_run_is_recorded_and_the_others_go_on() {
    let mut m = small_matrix(&[Solver::Pso], 0..1);
    m.scenarios.truncate(1);
    m.overrides.points = Some(1);
    let rows = m.run(&m.units(), &|| {});
    assert_eq!(rows.len(), 2);
    assert!(rows
        .iter()
        .all(|r| r.status.starts_with("failed: ") && r.status.contains("points")));
    m.overrides.points = None;
    assert!(m.run(&m.units(), &|| {}).iter().all(|r| r.status == "ok"));
}

/// "K/N" parses, and a bad shard is refused with a reason.
#[test]
fn shard_specifications_are_checked() {
    assert_eq!("2/8".parse::<Shard>().unwrap(), Shard { k: 2, n: 8 });
    for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
}

/// The README is a function of the rows: compared with the committed
/// insta snapshot `snapshots/it__benchmark__readme.snap`, timings, machine
/// and commit masked (`mask_timings`). After an intended change review it
/// with `cargo insta review` (cargo-insta) or rewrite it with
/// `INSTA_UPDATE=always cargo test --test it benchmark::`; under CI=true a
/// mismatch fails and nothing is written.
#[test]
fn the_readme_matches_its_snapshot() {
    let mut m = small_matrix(&[Solver::Pso, Solver::PsoClosedLoop], 0..2);
    m.overrides.swarm_size = Some(40);
    m.overrides.iterations = Some(40);
    let rows = m.run(&m.units(), &|| {});
    let inputs = ReadmeInputs {
        crate_versions: vec!["clarabel 0.11.1".into()],
        plots: vec!["plots/example.svg".into()],
        time_limit_s: 60.0,
        mask_timings: true,
    };
    let md = readme_markdown(&rows, &inputs);
    insta::assert_snapshot!("readme", md);
    assert!(md.contains("| static | two-phase | pso | 2 |"));
    assert!(md.contains("## Closed loop against open loop"));
    assert!(md.contains("| moving-kalman | pso-closed-loop | 2 |"));
}

fn row(solver: Solver, seed: u64, feasible: bool, hit: bool, gap: f64) -> RunRow {
    let mut r = RunRow::failed(
        ("static", Method::TwoPhase, solver, seed),
        "",
        &uaav_auv_bench::report::runs_csv::RowSettings {
            swarm_size: 1,
            pso_iterations: 1,
            points: 2,
            constraint_handling: "graded".into(),
            phase1_tf1: uaav_auv_bench::scenario::Phase1Tf1::Free,
            settings_id: String::new(),
        },
        &uaav_auv_bench::report::runs_csv::Provenance {
            commit: "c".into(),
            cpu: "x".into(),
            cores: 1,
        },
    );
    r.status = "ok".into();
    (r.feasible, r.hit, r.gap) = (feasible, hit, Some(gap));
    (r.j2, r.j2_planned) = (Some(5.0 + gap), Some(5.0 + gap));
    r
}

/// The gate passes at its thresholds, fails when one is tightened below
/// the measured median, and fails on any infeasible or missing refined
/// strike.
#[test]
fn the_gate_judges_against_its_thresholds() {
    let cfg = GateConfig::load(Path::new("gate.toml")).expect("the committed gate file loads");
    let rows = vec![
        row(Solver::Pso, 0, true, false, 0.3),
        row(Solver::Pso, 1, true, false, 0.4),
        row(Solver::PsoSqp, 0, true, true, 1e-6),
        row(Solver::PsoSqp, 1, true, true, 2e-6),
    ];
    assert!(judge(&rows, &cfg).passed);
    let tight = GateConfig {
        pso_sqp_median_gap_m: 1e-6,
        ..cfg.clone()
    };
    let verdict = judge(&rows, &tight);
    assert!(!verdict.passed);
    assert!(
        verdict
            .lines
            .iter()
            .any(|l| l.contains("FAIL") && l.contains("pso+sqp")),
        "{:?}",
        verdict.lines
    );
    let tight_pso = GateConfig {
        pso_median_gap_m: 0.1,
        ..cfg.clone()
    };
    assert!(!judge(&rows, &tight_pso).passed);
    let mut missing = rows.clone();
    missing[3] = row(Solver::PsoSqp, 1, true, false, 2.0);
    assert!(!judge(&missing, &cfg).passed);
    // An estimated target: judged on the gap it planned for, not on a hit.
    let mut estimated = rows.clone();
    estimated[3] = row(Solver::PsoSqp, 1, true, false, 2.5);
    estimated[3].j2_planned = Some(5.0 + 1e-6);
    assert!(judge(&estimated, &cfg).passed);
    estimated[3].j2_planned = Some(5.1);
    assert!(!judge(&estimated, &cfg).passed);
}

/// A gate file with an unknown field is refused naming the field.
#[test]
fn a_bad_gate_file_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gate.toml");
    let text = std::fs::read_to_string("gate.toml")
        .unwrap()
        .replace("pso_median_gap_m", "pso_median_gap");
    std::fs::write(&path, text).unwrap();
    let err = GateConfig::load(&path).unwrap_err();
    assert!(
        err.contains("pso_median_gap") && err.contains(&path.display().to_string()),
        "{err}"
    );
}

/// Issue 11: `reports/README.md` compares the refined plans between
/// samples without and with `sqp.subgrid_safety`, on the seeds both have.
#[test]
fn the_readme_compares_safety_between_samples_on_the_same_seeds() {
    let inputs = ReadmeInputs {
        crate_versions: vec![],
        plots: vec![],
        time_limit_s: 60.0,
        mask_timings: true,
    };
    let mut plain: Vec<RunRow> = (0..3)
        .map(|seed| row(Solver::PsoSqp, seed, true, true, 1e-6))
        .collect();
    plain[1].between_debris = Some(2.5);
    plain[2].between_separation = Some(0.75);
    let safe: Vec<RunRow> = (0..2)
        .map(|seed| {
            let mut r = row(Solver::PsoSqpSubgrid, seed, true, true, 1e-6);
            r.between_debris = Some(-0.5);
            r
        })
        .collect();
    let without = readme_markdown(&plain, &inputs);
    assert!(!without.contains("## Between sampling moments"));
    let md = readme_markdown(&[plain, safe].concat(), &inputs);
    assert!(md.contains("## Between sampling moments"), "{md}");
    // Seed 2 has no sub-grid run: its 0.75 m dip is left out.
    assert!(
        md.contains("| static | pso+sqp | 2 | 2 | 1 | — | 2.500 | — | — | — |"),
        "{md}"
    );
    assert!(
        md.contains("| static | pso+sqp-subgrid | 2 | 2 | 0 | — | 0.000 | — | — | — |"),
        "{md}"
    );
}
