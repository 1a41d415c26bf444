//! The command line: `cargo run --release` runs the two-phase and the whole
//! method with the PSO on the bundled scenarios and writes the reports.

mod bench_cli;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use uaav_auv_bench::bench::matrix::solve_unit;
use uaav_auv_bench::harness::{Method, Overrides, RunRecord, RunSettings, Solver};
use uaav_auv_bench::limits::{self, Estimate};
use uaav_auv_bench::report::{summary_markdown, trajectory_csv, write_atomic};
use uaav_auv_bench::scenario::Scenario;

/// The bundled scenarios, run when none is named.
const BUNDLED: [&str; 4] = [
    "scenarios/static.toml",
    "scenarios/moving-known.toml",
    "scenarios/moving-kalman.toml",
    "scenarios/offset.toml",
];

#[derive(Parser, Debug)]
#[command(
    version,
    about = "Benchmark of coordinated UAAV-AUV strike path planning (Wu 2019)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve the scenarios and write trajectories and reports/summary.md (the default).
    Run(RunArgs),
    /// Run the benchmark matrix (scenarios × methods × solvers × seeds) into reports/runs.csv.
    BenchRun(bench_cli::BenchRunArgs),
    /// Regenerate reports/README.md from reports/runs.csv.
    Report(bench_cli::ReportArgs),
    /// Join shard files of bench-run into one runs CSV.
    Merge(bench_cli::MergeArgs),
    /// The CI gate: fail when the optimality gap exceeds the committed thresholds.
    Gate(bench_cli::GateArgs),
}

/// `run`: the bundled (or named) scenarios, both methods, into reports/.
#[derive(Args, Debug, Clone)]
struct RunArgs {
    #[command(flatten)]
    solve: bench_cli::SolveArgs,
    /// Seed of every random draw (overrides the scenario's pso.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Solver(s) to report: `pso`, `pso-paper` (the paper's swarm in every
    /// stage), `pso+sqp` (the PSO result refined by SQP on Clarabel),
    /// `pso+sqp-subgrid` (the same, safe between samples too: two-phase,
    /// `sqp.subgrid_safety`); default `pso` and `pso+sqp`.
    #[arg(long = "solver", value_name = "SOLVER")]
    solvers: Vec<Solver>,
    /// Also fly each two-phase run of the solvers above in the closed loop
    /// (issue 13): rows `<solver>-closed-loop`, replanned per the
    /// scenario's `[closed_loop]`. A scenario with its own `[closed_loop]`
    /// table is flown in the closed loop without the flag.
    #[arg(long)]
    closed_loop: bool,
    /// Folder the reports are written to.
    #[arg(long, default_value = "reports")]
    out_dir: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Run(args)) => run(&args),
        Some(Command::BenchRun(args)) => configure_threads(args.solve.threads)
            .and_then(|_| bench_cli::bench_run(&args, load_scenarios)),
        Some(Command::Report(args)) => bench_cli::report(&args),
        Some(Command::Merge(args)) => bench_cli::merge_files(&args),
        Some(Command::Gate(args)) => {
            configure_threads(args.threads).and_then(|_| bench_cli::gate(&args, load_scenarios))
        }
        None => run(&cli.run),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

fn run(args: &RunArgs) -> Result<()> {
    let solve = &args.solve;
    configure_threads(solve.threads)?;
    let scenarios = solve.scenarios(load_scenarios)?;
    let overrides = solve.overrides(args.seed);
    let solvers = bench_cli::or_all(&args.solvers, &[Solver::Pso, Solver::PsoSqp]);
    let paths = scenario_paths(&solve.scenarios);
    let with_sqp = solvers.iter().any(|s| s.open_loop() == Solver::PsoSqp);
    let estimate = check_limits(&paths, &scenarios, &overrides, with_sqp, solve.allow_large)?;
    use rayon::prelude::*;
    let solved: Vec<Result<Vec<RunRecord>>> = with_progress(&estimate, || {
        scenarios
            .par_iter()
            .map(|scenario| {
                let solvers = with_closed_loops(scenario, &solvers, args.closed_loop);
                solve_scenario(scenario, &overrides, &solvers)
            })
            .collect()
    });
    let mut records = Vec::new();
    for (result, scenario) in solved.into_iter().zip(&scenarios) {
        for record in result? {
            print_line(&record);
            write_trajectory(&args.out_dir, &record)?;
            write_plots(&args.out_dir, &record, scenario)?;
            records.push(record);
        }
    }
    records.sort_by(|a, b| {
        (&a.scenario, a.method, &a.solver).cmp(&(&b.scenario, b.method, &b.solver))
    });
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let path = args.out_dir.join("summary.md");
    write_atomic(&path, summary_markdown(&records, &command).as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    say(&format!("wrote {}", path.display()));
    Ok(())
}

/// `solvers` and, when the flag or the scenario's own `[closed_loop]`
/// table asks for it, their closed loops.
fn with_closed_loops(scenario: &Scenario, solvers: &[Solver], flag: bool) -> Vec<Solver> {
    let mut all = solvers.to_vec();
    if flag || scenario.closed_loop.is_some() {
        all.extend(solvers.iter().filter_map(|s| s.closed_loop()));
    }
    all
}

/// Both methods on one scenario with `solvers`; the two methods run side
/// by side.
fn solve_scenario(
    scenario: &Scenario,
    overrides: &Overrides,
    solvers: &[Solver],
) -> Result<Vec<RunRecord>> {
    let settings = RunSettings::new(scenario, overrides);
    let solve = |method| {
        solve_unit(scenario, method, &settings, solvers)
            .with_context(|| format!("solving scenario {}", scenario.name))
    };
    let (two, whole) = rayon::join(|| solve(Method::TwoPhase), || solve(Method::Whole));
    Ok(two?.into_iter().chain(whole?).collect())
}

fn configure_threads(threads: Option<usize>) -> Result<()> {
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("configuring the thread pool")?;
    }
    Ok(())
}

/// The scenario files a command runs: the named ones, or the bundled three.
pub(crate) fn scenario_paths(paths: &[PathBuf]) -> Vec<PathBuf> {
    if paths.is_empty() {
        BUNDLED.iter().map(PathBuf::from).collect()
    } else {
        paths.to_vec()
    }
}

fn load_scenarios(paths: &[PathBuf]) -> Result<Vec<Scenario>> {
    scenario_paths(paths)
        .iter()
        .map(|p| Scenario::load(p).map_err(anyhow::Error::from))
        .collect()
}

/// Refuses a run of any of `scenarios` (read from `paths`) beyond the work
/// or memory limits, unless `allow_large`; the error names the file and
/// field, or the flag, and the limit. Returns the estimate summed over the
/// scenarios (one run each).
pub(crate) fn check_limits(
    paths: &[PathBuf],
    scenarios: &[Scenario],
    overrides: &Overrides,
    with_sqp: bool,
    allow_large: bool,
) -> Result<Estimate> {
    let mut total = Estimate::default();
    for (path, scenario) in paths.iter().zip(scenarios) {
        if !allow_large {
            limits::check(scenario, overrides, with_sqp, &limits::LIMITS)
                .map_err(|r| refusal_error(path, &r))?;
        }
        total.add(&limits::estimate(scenario, overrides, with_sqp));
    }
    Ok(total)
}

/// `<file>: field `<path>`: <reason>`, or `<flag> (<path>): <reason>` when
/// a command-line flag set the value.
fn refusal_error(path: &Path, r: &limits::Refusal) -> anyhow::Error {
    match r.flag {
        Some(flag) => anyhow::anyhow!("{flag} ({}): {}", r.field, r.reason),
        None => anyhow::anyhow!("{}: field `{}`: {}", path.display(), r.field, r.reason),
    }
}

/// Runs `work`, showing a bar of PSO evaluations on stderr while it runs
/// when the estimated work is large enough to be worth watching.
fn with_progress<T>(estimate: &Estimate, work: impl FnOnce() -> T + Send) -> T
where
    T: Send,
{
    use std::sync::atomic::{AtomicBool, Ordering};
    if estimate.work_steps < limits::LIMITS.progress_work_steps {
        return work();
    }
    let done = AtomicBool::new(false);
    let start = uaav_auv_bench::harness::evaluations_so_far();
    let bar = indicatif::ProgressBar::new(estimate.evaluations as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} {bar:40} {pos}/{len} PSO evaluations, {elapsed} elapsed",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    std::thread::scope(|scope| {
        scope.spawn(|| {
            while !done.load(Ordering::Relaxed) {
                let now = uaav_auv_bench::harness::evaluations_so_far() - start;
                bar.set_length(bar.length().unwrap_or(0).max(now));
                bar.set_position(now);
                std::thread::sleep(std::time::Duration::from_millis(200));
            }
            bar.finish_and_clear();
        });
        // Stops the bar even if `work` unwinds, so the scope can end.
        let _stop = StopOnDrop(&done);
        work()
    })
}

/// Sets its flag when dropped.
struct StopOnDrop<'a>(&'a std::sync::atomic::AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

fn write_trajectory(out_dir: &Path, record: &RunRecord) -> Result<()> {
    let name = format!(
        "{}-{}-{}.csv",
        record.scenario,
        record.method.name(),
        record.solver
    );
    let path = out_dir.join("trajectories").join(name);
    let bytes = trajectory_csv(record).context("formatting the trajectory")?;
    write_atomic(&path, &bytes).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The SVG plots of one run under `<out>/plots/`.
fn write_plots(out_dir: &Path, record: &RunRecord, scenario: &Scenario) -> Result<()> {
    use uaav_auv_bench::report::plots;
    let stem = format!(
        "{}-{}-{}",
        record.scenario,
        record.method.name(),
        record.solver
    );
    let figures = [
        ("paths", plots::paths_svg(record, scenario)),
        ("states", plots::states_svg(record)),
        ("distance", plots::distance_svg(record, scenario)),
        ("convergence", plots::convergence_svg(record)),
    ];
    let replans = record.closed_loop.as_ref().map(|_| {
        (
            "replans",
            uaav_auv_bench::report::closed_loop::replans_svg(record),
        )
    });
    for (kind, svg) in figures.into_iter().chain(replans) {
        let svg = svg.with_context(|| format!("plotting {stem} {kind}"))?;
        let path = out_dir.join("plots").join(format!("{stem}-{kind}.svg"));
        write_atomic(&path, svg.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn print_line(r: &RunRecord) {
    let o = &r.outcome;
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
    say(&format!(
        "{:<14} {:<10} {:<4} feasible={:<5} hit={:<5} tf1={} J2={} gap={} time={:.2}s evals={}",
        r.scenario,
        r.method.name(),
        r.solver,
        o.feasible,
        o.hit,
        fmt(o.tf1),
        fmt(o.j2),
        fmt(r.gap()),
        r.wall_time_s(),
        r.evaluations()
    ));
}

/// Prints a progress line; a closed stdout (a pipe into `head`) is not an error.
pub(crate) fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}
