//! The command line, run as a process: bad scenarios are refused cleanly,
//! a tiny run writes the summary and the trajectory CSVs, and the output
//! does not depend on the run or the thread count.

use crate::support::cli::{assert_refused, assert_success, command, run, text_of, write};
use crate::support::{edit, static_text};
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Output;

const HEADER: &str = "phase,vehicle,t,x,y,z,V,theta,phi,q,r,a";
const TWO_PHASE_CSV: &str = "trajectories/static-two-phase-pso.csv";
const WHOLE_CSV: &str = "trajectories/static-whole-pso.csv";

/// The tiny run of the brief on `scenario`, writing into `out`, plus
/// `extra`: swarm 8, 3 iterations, and the `pso` solver only. The tests
/// that use it check argument handling, refusals, the files written and
/// their determinism, all of the PSO's CSVs; a refinement from such a
/// swarm's bad start would only add minutes (the refinement's own tests
/// are in `refinement`, the bench-run tests below run `pso+sqp` through
/// the binary, and CI's main-job run covers the default solvers).
fn tiny_run(scenario: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<OsString> = vec![
        "--scenario".into(),
        scenario.into(),
        "--iterations".into(),
        "3".into(),
        "--swarm-size".into(),
        "8".into(),
        "--solver".into(),
        "pso".into(),
        "--out-dir".into(),
        out.into(),
    ];
    args.extend(extra.iter().map(Into::into));
    run(&args)
}

// -------------------------------------------------------- bad scenarios

#[test]
fn bad_scenario_is_refused_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(
        dir.path(),
        "negative-limit.toml",
        &edit(
            &static_text(),
            "air = { q_max = 0.1,",
            "air = { q_max = -0.1,",
        ),
    );
    let out_dir = dir.path().join("out");
    let out = tiny_run(&bad, &out_dir, &[]);
    assert_refused(
        &out,
        &[&bad.display().to_string(), "uaav.air.q_max", "positive"],
    );
    assert!(!out_dir.join("summary.md").exists());
    assert!(!out_dir.join(TWO_PHASE_CSV).exists());
}

/// A malformed `[closed_loop]` table (issue 13) stops the run with exit
/// code 1, the file, the dotted field and the reason, and no output.
#[test]
fn bad_closed_loop_table_is_refused_with_exit_code_1() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{}\n[closed_loop]\nperiod_s = -2.0\n", static_text());
    let bad = write(dir.path(), "bad-loop.toml", &text);
    let out_dir = dir.path().join("out");
    let out = tiny_run(&bad, &out_dir, &["--closed-loop"]);
    assert_refused(
        &out,
        &[
            &bad.display().to_string(),
            "closed_loop.period_s",
            "positive",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(!out_dir.join("summary.md").exists());
}

#[test]
fn unknown_field_is_refused_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(
        dir.path(),
        "typo.toml",
        &edit(&static_text(), "dt_s = 1.0", "dt_sec = 1.0"),
    );
    let out = tiny_run(&bad, &dir.path().join("out"), &[]);
    assert_refused(
        &out,
        &[
            &bad.display().to_string(),
            "mission.dt_sec",
            "unknown field",
        ],
    );
}

#[test]
fn malformed_toml_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(
        dir.path(),
        "syntax.toml",
        &edit(&static_text(), "d_com_m = 50.0", "d_com_m = = 50.0"),
    );
    let out = tiny_run(&bad, &dir.path().join("out"), &[]);
    assert_refused(&out, &[&bad.display().to_string()]);
}

#[test]
fn missing_scenario_file_is_refused_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-scenario.toml");
    let out = tiny_run(&missing, &dir.path().join("out"), &[]);
    assert_refused(&out, &[&missing.display().to_string()]);
}

#[test]
fn one_bad_scenario_among_good_ones_stops_the_run_before_any_output() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "good.toml", &static_text());
    let bad = write(
        dir.path(),
        "bad.toml",
        &edit(&static_text(), "radius_m = 25.0", "radius_m = 0.0"),
    );
    let out_dir = dir.path().join("out");
    let out = run(&[
        "--scenario".as_ref(),
        good.as_os_str(),
        "--scenario".as_ref(),
        bad.as_os_str(),
        "--iterations".as_ref(),
        "3".as_ref(),
        "--swarm-size".as_ref(),
        "8".as_ref(),
        "--out-dir".as_ref(),
        out_dir.as_os_str(),
    ]);
    assert_refused(&out, &[&bad.display().to_string(), "debris[0].radius_m"]);
    assert!(!out_dir.join(TWO_PHASE_CSV).exists());
    assert!(!out_dir.join("summary.md").exists());
}

#[test]
fn existing_summary_survives_a_failed_run() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    std::fs::create_dir_all(out_dir.join("trajectories")).unwrap();
    let sentinel = "# sentinel: an earlier run's summary\n";
    std::fs::write(out_dir.join("summary.md"), sentinel).unwrap();
    std::fs::write(out_dir.join(TWO_PHASE_CSV), "sentinel csv\n").unwrap();
    let bad = write(
        dir.path(),
        "bad.toml",
        &edit(
            &static_text(),
            "constraint_handling = \"graded\"",
            "constraint_handling = \"gentle\"",
        ),
    );
    let out = tiny_run(&bad, &out_dir, &[]);
    assert_refused(&out, &["pso.constraint_handling"]);
    assert_eq!(
        std::fs::read_to_string(out_dir.join("summary.md")).unwrap(),
        sentinel
    );
    assert_eq!(
        std::fs::read_to_string(out_dir.join(TWO_PHASE_CSV)).unwrap(),
        "sentinel csv\n"
    );
    // No temporary files left behind either.
    let names: Vec<_> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut names = names;
    names.sort();
    assert_eq!(names, ["summary.md", "trajectories"]);
}

// ----------------------------------------------------------- a tiny run

/// One row of the trajectory CSV.
struct Row {
    phase: String,
    vehicle: String,
    t: f64,
}

/// Checks the trajectory CSV's shape and returns its rows.
fn parse_csv(text: &str, phases: &[&str]) -> Vec<Row> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER), "header");
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 12, "row {k}: `{line}`");
        assert!(
            phases.contains(&fields[0]),
            "row {k}: phase `{}`",
            fields[0]
        );
        assert!(
            fields[1] == "UAAV" || fields[1] == "AUV",
            "row {k}: vehicle `{}`",
            fields[1]
        );
        let values: Vec<f64> = fields[2..]
            .iter()
            .map(|v| {
                v.parse::<f64>()
                    .unwrap_or_else(|_| panic!("row {k}: `{v}` is not a number"))
            })
            .collect();
        assert!(
            values.iter().all(|v| v.is_finite()),
            "row {k}: non-finite value in `{line}`"
        );
        rows.push(Row {
            phase: fields[0].to_string(),
            vehicle: fields[1].to_string(),
            t: values[0],
        });
    }
    assert!(!rows.is_empty(), "no rows");
    rows
}

/// Times per (phase, vehicle), in file order.
fn times(rows: &[Row]) -> BTreeMap<(String, String), Vec<f64>> {
    let mut map: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    for r in rows {
        map.entry((r.phase.clone(), r.vehicle.clone()))
            .or_default()
            .push(r.t);
    }
    map
}

#[test]
fn tiny_run_writes_summary_and_trajectories() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "copy-of-static.toml", &static_text());
    let out_dir = dir.path().join("out");
    let out = tiny_run(&scenario, &out_dir, &[]);
    assert_success(&out);
    assert!(!text_of(&out.stderr).contains("panicked"));

    let summary = std::fs::read_to_string(out_dir.join("summary.md")).expect("summary.md");
    assert!(!summary.trim().is_empty());
    assert!(summary.contains("static"), "summary names the scenario");

    let csv = std::fs::read_to_string(out_dir.join(TWO_PHASE_CSV)).expect("two-phase CSV");
    let rows = parse_csv(&csv, &["1", "2"]);
    // The phases come in order: every phase-1 row before every phase-2 row.
    let first_p2 = rows.iter().position(|r| r.phase == "2");
    if let Some(p) = first_p2 {
        assert!(
            rows[p..].iter().all(|r| r.phase == "2"),
            "phases interleave"
        );
    }
    assert_eq!(rows[0].phase, "1");

    let by = times(&rows);
    for ((phase, vehicle), ts) in &by {
        assert!(
            ts.windows(2).all(|w| w[0] <= w[1]),
            "phase {phase} {vehicle}: times decrease: {ts:?}"
        );
    }
    for phase in ["1", "2"] {
        let u = by.get(&(phase.into(), "UAAV".into()));
        let a = by.get(&(phase.into(), "AUV".into()));
        assert_eq!(u, a, "phase {phase}: the vehicles' times differ");
    }
    let p1 = &by[&("1".to_string(), "UAAV".to_string())];
    assert_eq!(p1[0], 0.0, "phase 1 starts at t0 = 0");
    // Phase 2 starts where phase 1 ended.
    if let Some(p2) = by.get(&("2".to_string(), "UAAV".to_string())) {
        let end1 = *p1.last().unwrap();
        let start2 = p2[0];
        assert!(
            (start2 - end1).abs() <= 1e-9 * end1.abs().max(1.0),
            "phase 2 starts at {start2}, phase 1 ends at {end1}"
        );
    } else {
        // With a tiny swarm phase 1 may make no contact; then there is no
        // phase 2, and the summary must say so.
        assert!(summary.contains("phase 1"), "{summary}");
    }

    // The whole method's trajectory, with its own phase label.
    let whole = std::fs::read_to_string(out_dir.join(WHOLE_CSV)).expect("whole CSV");
    let rows = parse_csv(&whole, &["whole"]);
    for ((_, vehicle), ts) in times(&rows) {
        assert!(
            ts.windows(2).all(|w| w[0] <= w[1]),
            "whole {vehicle}: {ts:?}"
        );
    }
}

#[test]
fn run_subcommand_is_the_default() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    assert_success(&tiny_run(&scenario, &a, &["--seed", "3"]));
    let out = run(&[
        "run".as_ref(),
        "--scenario".as_ref(),
        scenario.as_os_str(),
        "--iterations".as_ref(),
        "3".as_ref(),
        "--swarm-size".as_ref(),
        "8".as_ref(),
        "--solver".as_ref(),
        "pso".as_ref(),
        "--seed".as_ref(),
        "3".as_ref(),
        "--out-dir".as_ref(),
        b.as_os_str(),
    ]);
    assert_success(&out);
    assert_eq!(
        std::fs::read(a.join(TWO_PHASE_CSV)).unwrap(),
        std::fs::read(b.join(TWO_PHASE_CSV)).unwrap()
    );
}

// ---------------------------------------------------------- determinism

/// Both trajectory CSVs of a tiny run with `extra` options.
fn csvs(scenario: &Path, out: &Path, extra: &[&str]) -> (Vec<u8>, Vec<u8>) {
    let o = tiny_run(scenario, out, extra);
    assert_success(&o);
    (
        std::fs::read(out.join(TWO_PHASE_CSV)).unwrap(),
        std::fs::read(out.join(WHOLE_CSV)).unwrap(),
    )
}

#[test]
fn same_seed_gives_identical_csvs() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    let first = csvs(&scenario, &dir.path().join("a"), &["--seed", "5"]);
    let second = csvs(&scenario, &dir.path().join("b"), &["--seed", "5"]);
    assert!(first.0 == second.0, "two-phase CSVs differ between runs");
    assert!(first.1 == second.1, "whole CSVs differ between runs");
}

#[test]
fn thread_count_does_not_change_the_csvs() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    let one = csvs(
        &scenario,
        &dir.path().join("t1"),
        &["--seed", "5", "--threads", "1"],
    );
    let two = csvs(
        &scenario,
        &dir.path().join("t2"),
        &["--seed", "5", "--threads", "2"],
    );
    assert!(
        one.0 == two.0,
        "two-phase CSVs differ between 1 and 2 threads"
    );
    assert!(one.1 == two.1, "whole CSVs differ between 1 and 2 threads");
    let default = csvs(&scenario, &dir.path().join("td"), &["--seed", "5"]);
    assert!(one.0 == default.0, "two-phase CSV differs on all cores");
}

#[test]
fn seed_changes_the_swarm() {
    // Guards the determinism tests: the seed reaches the solver, so equal
    // CSVs above are not equal merely because nothing is random.
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    let five = csvs(&scenario, &dir.path().join("s5"), &["--seed", "5"]);
    let six = csvs(&scenario, &dir.path().join("s6"), &["--seed", "6"]);
    assert!(
        five.0 != six.0 || five.1 != six.1,
        "seeds 5 and 6 gave the same CSVs"
    );
}

// ------------------------------------------------------------ overrides

#[test]
fn zero_swarm_or_iterations_override_is_refused_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    for (flag, setting) in [
        ("--swarm-size", "swarm_size"),
        ("--iterations", "iterations"),
    ] {
        let out_dir = dir.path().join(setting);
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "--scenario".as_ref(),
            scenario.as_os_str(),
            "--out-dir".as_ref(),
            out_dir.as_os_str(),
            flag.as_ref(),
            "0".as_ref(),
        ];
        let other = if flag == "--swarm-size" {
            "--iterations"
        } else {
            "--swarm-size"
        };
        args.push(other.as_ref());
        args.push("3".as_ref());
        let out = run(&args);
        assert_refused(&out, &[setting]);
        assert!(!out_dir.join("summary.md").exists());
    }
}

/// `--points` below 2 is refused like a bad scenario value: a clean error
/// naming the setting, no panic.
#[test]
fn points_override_below_two_is_refused_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    for n in ["0", "1"] {
        let out = tiny_run(&scenario, &dir.path().join(n), &["--points", n]);
        assert_refused(&out, &["points"]);
    }
}

// ------------------------------------------- work limits (issue 11, part 1)

/// Runs the binary and expects a refusal within a second, exit code 1, no
/// panic or backtrace, naming every one of `needles`.
fn assert_refused_fast(args: &[&std::ffi::OsStr], needles: &[&str]) {
    let start = std::time::Instant::now();
    let out = run(args);
    let took = start.elapsed().as_secs_f64();
    assert_refused(&out, needles);
    assert_eq!(out.status.code(), Some(1), "{}", text_of(&out.stderr));
    assert!(!text_of(&out.stderr).contains("backtrace"));
    assert!(took < 1.0, "refused after {took:.2} s");
}

#[test]
fn runaway_scenarios_are_refused_within_a_second() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "points = 20 ",
            "points = 100000 ",
            "collocation.points",
            "limit",
        ),
        ("dt_s = 1.0", "dt_s = 1e-9", "mission.dt_s", "limit"),
        (
            "max_time_s = 60.0",
            "max_time_s = 1e12",
            "phase1.max_time_s",
            "limit",
        ),
        (
            "swarm_size = 100",
            "swarm_size = 100000000",
            "pso.swarm_size",
            "limit",
        ),
        (
            "position_m = [-1000.0, 100.0, 20.0]",
            "position_m = [-500.0, 50.0, 25.0]",
            "auv.start.position_m",
            "debris",
        ),
        (
            "position_m = [0.0, 0.0, 30.0]",
            "position_m = [0.0, 0.0, 3000.0]",
            "target.position_m",
            "seabed",
        ),
        (
            "[mission]\ndt_s = 1.0               # sampling interval Δt (SPEC §2)\n\
             strict_margin_m = 0.001  # z > 0 of Eqs. 7 and 9 enforced as z ≥ this\n\
             hit_tolerance_m = 0.5    # hit: J2 ≤ target radius + this\n",
            "",
            "field `mission`",
            "missing field",
        ),
    ];
    for (k, (from, to, field, word)) in cases.iter().enumerate() {
        let bad = write(
            dir.path(),
            &format!("bad{k}.toml"),
            &edit(&static_text(), from, to),
        );
        let out_dir = dir.path().join("out");
        let needles = [&bad.display().to_string() as &str, field, word];
        assert_refused_fast(
            &[
                "--scenario".as_ref(),
                bad.as_os_str(),
                "--threads".as_ref(),
                "1".as_ref(),
                "--out-dir".as_ref(),
                out_dir.as_os_str(),
            ],
            &needles,
        );
        assert!(!out_dir.join("summary.md").exists());
    }
}

#[test]
fn runaway_flags_are_refused_within_a_second() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    for (flag, value, field) in [
        ("--points", "100000", "collocation.points"),
        ("--swarm-size", "100000000", "pso.swarm_size"),
        ("--iterations", "100000000", "pso.iterations"),
    ] {
        for command in ["run", "bench-run"] {
            let out = dir.path().join("out");
            let out_csv = out.join("runs.csv");
            let target: &std::ffi::OsStr = if command == "run" {
                out.as_os_str()
            } else {
                out_csv.as_os_str()
            };
            let out_flag = if command == "run" {
                "--out-dir"
            } else {
                "--out"
            };
            assert_refused_fast(
                &[
                    command.as_ref(),
                    "--scenario".as_ref(),
                    scenario.as_os_str(),
                    flag.as_ref(),
                    value.as_ref(),
                    out_flag.as_ref(),
                    target,
                ],
                &[flag, field, "limit", "--allow-large"],
            );
        }
    }
}

#[test]
fn total_work_over_the_limit_is_refused_naming_the_biggest_setting() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    assert_refused_fast(
        &[
            "--scenario".as_ref(),
            scenario.as_os_str(),
            "--swarm-size".as_ref(),
            "100000".as_ref(),
            "--iterations".as_ref(),
            "10000".as_ref(),
            "--out-dir".as_ref(),
            dir.path().join("out").as_os_str(),
        ],
        &["--swarm-size", "RK4 steps", "limit"],
    );
}

#[test]
fn allow_large_runs_a_setting_beyond_the_limits() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", &static_text());
    let out_dir = dir.path().join("out");
    let args = |allow: bool| {
        let mut a: Vec<&std::ffi::OsStr> = vec![
            "--scenario".as_ref(),
            scenario.as_os_str(),
            "--points".as_ref(),
            "1001".as_ref(),
            "--swarm-size".as_ref(),
            "2".as_ref(),
            "--iterations".as_ref(),
            "2".as_ref(),
            "--solver".as_ref(),
            "pso".as_ref(),
            "--threads".as_ref(),
            "1".as_ref(),
            "--out-dir".as_ref(),
            out_dir.as_os_str(),
        ];
        if allow {
            a.push("--allow-large".as_ref());
        }
        a
    };
    assert_refused(&run(&args(false)), &["--points", "1000"]);
    assert_success(&run(&args(true)));
    assert!(out_dir.join("summary.md").exists());
}

// ---------------------------------------- resumable studies (issue 11, part 4)

use uaav_auv_bench::harness::{Method, Solver};
use uaav_auv_bench::report::runs_csv::{read_csv, RunRow};
use uaav_auv_bench::scenario::Phase1Tf1;

/// A scenario whose SQP is cut to a token budget, for quick studies.
fn quick_scenario(dir: &Path) -> PathBuf {
    let text = edit(&static_text(), "max_iterations = 200", "max_iterations = 2");
    let text = edit(&text, "starts = 4 ", "starts = 1 ");
    write(dir, "quick.toml", &text)
}

/// The tiny budget of [`bench_args`]: 3 seeds, swarm 4, 2 iterations.
const TINY: [&str; 6] = ["--seeds", "3", "--swarm-size", "4", "--iterations", "2"];

/// `bench-run` of a tiny matrix into `out`, plus `extra`.
fn bench_args(scenario: &Path, out: &Path, extra: &[&str]) -> Vec<OsString> {
    budget_args(scenario, out, &TINY, extra)
}

/// `bench-run` of both methods with `budget` into `out`, plus `extra`.
fn budget_args(scenario: &Path, out: &Path, budget: &[&str], extra: &[&str]) -> Vec<OsString> {
    let mut a: Vec<OsString> = [
        "bench-run",
        "--method",
        "two-phase",
        "--method",
        "whole",
        "--solver",
        "pso",
        "--solver",
        "pso+sqp",
        "--threads",
        "1",
        "--report",
        "false",
    ]
    .iter()
    .map(Into::into)
    .collect();
    a.extend(budget.iter().map(Into::into));
    a.extend([
        "--scenario".into(),
        scenario.into(),
        "--out".into(),
        out.into(),
    ]);
    a.extend(extra.iter().map(Into::into));
    a
}

/// The rows of a runs CSV with their timings blanked.
fn untimed(path: &Path) -> Vec<RunRow> {
    read_csv(path)
        .unwrap_or_else(|e| panic!("{e}"))
        .into_iter()
        .map(|r| RunRow {
            time_phase1_s: r.time_phase1_s.map(|_| 0.0),
            time_phase2_s: r.time_phase2_s.map(|_| 0.0),
            time_pso_s: 0.0,
            time_sqp_s: 0.0,
            time_sqp_setup_s: 0.0,
            time_sqp_phase1_s: r.time_sqp_phase1_s.map(|_| 0.0),
            time_sqp_phase2_s: r.time_sqp_phase2_s.map(|_| 0.0),
            time_sqp_model_s: 0.0,
            time_sqp_clarabel_s: 0.0,
            time_total_s: 0.0,
            cpu: String::new(),
            ..r
        })
        .collect()
}

/// An interruption: the first `rows` rows of `full` and half of the next
/// line (a write cut short), at `to`.
fn interrupted_copy(full: &Path, to: &Path, rows: usize) {
    let text = std::fs::read_to_string(full).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut cut = lines[..=rows].join("\n");
    cut.push('\n');
    cut.push_str(&lines[rows + 1][..lines[rows + 1].len() / 2]);
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::fs::write(to, cut).unwrap();
}

#[test]
fn an_interrupted_bench_run_resumes_to_the_same_rows() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = quick_scenario(dir.path());
    let full = dir.path().join("full/runs.csv");
    assert_success(&run(&bench_args(&scenario, &full, &[])));
    let reference = untimed(&full);
    assert_eq!(reference.len(), 12, "2 methods × 3 seeds × 2 solvers");
    // Cut after 3 rows: a unit whose pso row is in but not its pso+sqp row
    // is run again; the half-written fourth line is dropped.
    let cut = dir.path().join("cut/runs.csv");
    interrupted_copy(&full, &cut, 3);
    let out = run(&bench_args(&scenario, &cut, &["--resume"]));
    assert_success(&out);
    assert!(
        text_of(&out.stdout).contains("2 finished runs kept"),
        "{}",
        text_of(&out.stdout)
    );
    assert_eq!(untimed(&cut), reference);
    assert!(!cut.with_file_name("runs.csv.lock").exists());
    // Resuming a finished study runs nothing and keeps its rows.
    assert_success(&run(&bench_args(&scenario, &cut, &["--resume"])));
    assert_eq!(untimed(&cut), reference);
}

#[test]
fn a_killed_bench_run_resumes_to_the_same_rows() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = quick_scenario(dir.path());
    let budget = ["--seeds", "8", "--swarm-size", "30", "--iterations", "10"];
    let full = dir.path().join("full/runs.csv");
    assert_success(&run(&budget_args(&scenario, &full, &budget, &[])));
    let killed = dir.path().join("killed/runs.csv");
    let args = budget_args(&scenario, &killed, &budget, &[]);
    let mut child = command(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once a few runs are on disk (or when it is done anyway).
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::time::Instant::now() < deadline {
        let lines = std::fs::read_to_string(&killed).map_or(0, |t| t.lines().count());
        if lines >= 4 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    let mut resume = args.clone();
    resume.push("--resume".into());
    assert_success(&run(&resume));
    assert_eq!(untimed(&killed), untimed(&full));
}

#[test]
fn a_second_writer_to_the_same_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = quick_scenario(dir.path());
    let out = dir.path().join("runs.csv");
    let lock = dir.path().join("runs.csv.lock");
    // This test's own process: alive while the binary runs.
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    let o = run(&bench_args(&scenario, &out, &[]));
    assert_refused(&o, &[&lock.display().to_string(), "another bench-run"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(lock.exists(), "the other writer's lock was removed");
    assert!(!out.exists());
}

#[test]
fn resuming_with_other_settings_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = quick_scenario(dir.path());
    let out = dir.path().join("runs.csv");
    assert_success(&run(&bench_args(&scenario, &out, &["--solver", "pso"])));
    let before = std::fs::read(&out).unwrap();
    let o = run(&bench_args(
        &scenario,
        &out,
        &["--solver", "pso", "--resume", "--points", "6"],
    ));
    assert_refused(&o, &["runs.csv", "points 20", "points 6", "same settings"]);
    let o = run(&bench_args(
        &scenario,
        &out,
        &[
            "--solver",
            "pso",
            "--resume",
            "--constraint-handling",
            "flat",
        ],
    ));
    assert_refused(&o, &["runs.csv", "constraint_handling graded", "flat"]);
    let o = run(&bench_args(
        &scenario,
        &out,
        &["--solver", "pso", "--resume", "--bound-handling", "redraw"],
    ));
    assert_refused(&o, &["runs.csv", "settings_id", "same settings"]);
    assert_eq!(
        std::fs::read(&out).unwrap(),
        before,
        "the rows were touched"
    );
    assert!(!dir.path().join("runs.csv.lock").exists());
}

#[test]
fn phase1_tf1_flag_reaches_the_refinement_and_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = quick_scenario(dir.path());
    let rows_with = |extra: &[&str]| {
        let out = dir.path().join("runs.csv");
        assert_success(&run(&bench_args(&scenario, &out, extra)));
        untimed(&out)
    };
    let free = rows_with(&[]);
    let free_file = dir.path().join("free.csv");
    std::fs::copy(dir.path().join("runs.csv"), &free_file).unwrap();
    let start_cell = rows_with(&["--phase1-tf1", "start-cell"]);
    assert!(free.iter().all(|r| r.phase1_tf1 == Phase1Tf1::Free));
    assert!(start_cell
        .iter()
        .all(|r| r.phase1_tf1 == Phase1Tf1::StartCell));
    let refined = |rows: &[RunRow]| -> Vec<Option<f64>> {
        rows.iter()
            .filter(|r| r.solver == Solver::PsoSqp && r.method == Method::TwoPhase)
            .map(|r| r.tf1)
            .collect()
    };
    assert_ne!(
        refined(&free),
        refined(&start_cell),
        "the flag left phase 1 alone"
    );
    let swarm_only = |rows: &[RunRow]| -> Vec<RunRow> {
        let mut rows: Vec<RunRow> = rows
            .iter()
            .filter(|r| r.solver == Solver::Pso)
            .cloned()
            .collect();
        rows.iter_mut().for_each(|r| {
            r.phase1_tf1 = Phase1Tf1::Free;
            r.settings_id.clear();
        });
        rows
    };
    assert_eq!(
        swarm_only(&free),
        swarm_only(&start_cell),
        "the PSO's rows changed"
    );

    let out = dir.path().join("runs.csv");
    let o = run(&bench_args(&scenario, &out, &["--resume"]));
    assert_refused(&o, &["runs.csv", "phase1_tf1 start-cell", "free"]);
    let o = run(&bench_args(&scenario, &out, &["--phase1-tf1", "sideways"]));
    assert_refused(&o, &["--phase1-tf1", "sideways"]);

    let merged = dir.path().join("merged.csv");
    let merge = |inputs: &[&Path]| {
        let mut args: Vec<OsString> = vec!["merge".into(), "--out".into(), merged.clone().into()];
        args.extend(inputs.iter().map(|p| p.as_os_str().to_owned()));
        run(&args)
    };
    let o = merge(&[&free_file, &out]);
    assert_refused(
        &o,
        &[
            "runs.csv: line 2",
            "phase1_tf1 start-cell",
            "free.csv line 2",
        ],
    );
    let o = merge(&[&free_file, &free_file]);
    assert_refused(&o, &["free.csv: line 2 repeats", "free.csv line 2"]);
    assert!(!merged.exists(), "a refused merge wrote its output");
    assert_success(&merge(&[&free_file]));
    assert_eq!(untimed(&merged), free, "one shard merges into itself");
}

/// `gate --phase1-tf1` runs the gate's scenarios with that mode: the
/// refined strikes, and so their median gap, change, and the mode is said.
#[test]
fn gate_takes_the_phase1_tf1_mode() {
    let dir = tempfile::tempdir().unwrap();
    let static_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/static.toml");
    let config = write(
        dir.path(),
        "gate.toml",
        &format!(
            "pso_sqp_median_gap_m = 1.0\npso_median_gap_m = 1000.0\n\n[[runs]]\n\
             scenario = {:?}\nseeds = [0]\n",
            static_file.display().to_string()
        ),
    );
    let gate = |extra: &[&str]| {
        let mut args: Vec<OsString> = vec!["gate".into(), "--config".into(), config.clone().into()];
        args.extend(extra.iter().map(OsString::from));
        let out = run(&args);
        assert_success(&out);
        text_of(&out.stdout)
    };
    let median = |text: &str| -> String {
        text.lines()
            .find(|l| l.starts_with("gate: pso+sqp two-phase median gap"))
            .unwrap_or_else(|| panic!("no median line in {text}"))
            .to_string()
    };
    let free = gate(&[]);
    let descend = gate(&["--phase1-tf1", "descend"]);
    assert!(!free.contains("phase 1's tf1"), "{free}");
    assert!(
        descend.contains("gate: phase 1's tf1 descend (--phase1-tf1)"),
        "{descend}"
    );
    assert_ne!(
        median(&free),
        median(&descend),
        "the mode left the refinement alone"
    );
    let mut args: Vec<OsString> = vec!["gate".into(), "--config".into(), config.into()];
    args.extend(["--phase1-tf1", "sideways"].map(OsString::from));
    assert_refused(&run(&args), &["--phase1-tf1", "sideways"]);
}
