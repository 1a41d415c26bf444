//! The command line: `cargo run --release` runs the two-phase and the whole
//! method with the PSO on the bundled scenarios and writes the reports.

mod bench_cli;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use uaav_auv_bench::harness::{refine_two_phase, refine_whole, run_two_phase, run_whole};
use uaav_auv_bench::harness::{Overrides, RunRecord, RunSettings};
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

#[derive(Args, Debug, Clone)]
struct RunArgs {
    /// Scenario file(s) to run; default: the three bundled scenarios.
    #[arg(long = "scenario", value_name = "FILE")]
    scenarios: Vec<PathBuf>,
    /// Seed of every random draw (overrides the scenario's pso.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Particles per swarm (overrides pso.swarm_size).
    #[arg(long)]
    swarm_size: Option<usize>,
    /// Swarm iterations (overrides pso.iterations).
    #[arg(long)]
    iterations: Option<usize>,
    /// Collocation points per control channel (overrides collocation.points).
    #[arg(long)]
    points: Option<usize>,
    /// `flat` or `graded` (overrides pso.constraint_handling).
    #[arg(long)]
    constraint_handling: Option<pso::ConstraintHandling>,
    /// `paper`: the paper's swarm (inertia 0.9 -> 0.4, c1 = c2 = 2, clamp 1,
    /// `absorb`) instead of the scenario's pso.* dynamics.
    #[arg(long, value_name = "PRESET", value_parser = ["paper"])]
    pso_preset: Option<String>,
    /// `absorb`, `reflect` or `redraw` (overrides pso.bound_handling, after a preset).
    #[arg(long)]
    bound_handling: Option<pso::BoundHandling>,
    /// Velocity clamp as a fraction of each range (overrides pso.velocity_clamp, after a preset).
    #[arg(long)]
    velocity_clamp: Option<f64>,
    /// Phase 2's bound handling (overrides pso.phase2.bound_handling).
    #[arg(long)]
    phase2_bound_handling: Option<pso::BoundHandling>,
    /// Phase 2's velocity clamp (overrides pso.phase2.velocity_clamp).
    #[arg(long)]
    phase2_velocity_clamp: Option<f64>,
    /// Solver(s) to report, `pso` or `pso+sqp` (the PSO result refined by
    /// SQP on Clarabel); default both.
    #[arg(long = "solver", value_name = "SOLVER", value_parser = ["pso", "pso+sqp"])]
    solvers: Vec<String>,
    /// Folder the reports are written to.
    #[arg(long, default_value = "reports")]
    out_dir: PathBuf,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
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
    configure_threads(args.threads)?;
    let scenarios = load_scenarios(&args.scenarios)?;
    let overrides = Overrides {
        seed: args.seed,
        swarm_size: args.swarm_size,
        iterations: args.iterations,
        points: args.points,
        constraint_handling: args.constraint_handling,
        paper_pso: args.pso_preset.is_some(),
        bound_handling: args.bound_handling,
        velocity_clamp: args.velocity_clamp,
        phase2_bound_handling: args.phase2_bound_handling,
        phase2_velocity_clamp: args.phase2_velocity_clamp,
    };
    let wants_pso = args.solvers.is_empty() || args.solvers.iter().any(|s| s == "pso");
    let wants_sqp = args.solvers.is_empty() || args.solvers.iter().any(|s| s == "pso+sqp");
    use rayon::prelude::*;
    let solved: Vec<Result<Vec<RunRecord>>> = scenarios
        .par_iter()
        .map(|scenario| solve_scenario(scenario, &overrides, wants_pso, wants_sqp))
        .collect();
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

/// Both methods on one scenario, the PSO then (when asked for) its
/// refinement; the two methods run side by side.
fn solve_scenario(
    scenario: &Scenario,
    overrides: &Overrides,
    wants_pso: bool,
    wants_sqp: bool,
) -> Result<Vec<RunRecord>> {
    let settings = RunSettings::new(scenario, overrides);
    let context = || format!("solving scenario {}", scenario.name);
    let keep = |pso: RunRecord, refined: Option<RunRecord>| -> Vec<RunRecord> {
        [wants_pso.then_some(pso), refined]
            .into_iter()
            .flatten()
            .collect()
    };
    let two_phase = || -> Result<Vec<RunRecord>> {
        let pso = run_two_phase(scenario, &settings).with_context(context)?;
        let refined = wants_sqp
            .then(|| refine_two_phase(scenario, &settings, &pso))
            .transpose()
            .with_context(context)?;
        Ok(keep(pso, refined))
    };
    let whole = || -> Result<Vec<RunRecord>> {
        let pso = run_whole(scenario, &settings).with_context(context)?;
        let refined = wants_sqp
            .then(|| refine_whole(scenario, &settings, &pso))
            .transpose()
            .with_context(context)?;
        Ok(keep(pso, refined))
    };
    let (two, whole) = rayon::join(two_phase, whole);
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

fn load_scenarios(paths: &[PathBuf]) -> Result<Vec<Scenario>> {
    let paths: Vec<PathBuf> = if paths.is_empty() {
        BUNDLED.iter().map(PathBuf::from).collect()
    } else {
        paths.to_vec()
    };
    paths
        .iter()
        .map(|p| Scenario::load(p).map_err(anyhow::Error::from))
        .collect()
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
    for (kind, svg) in figures {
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
