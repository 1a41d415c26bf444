//! The command line: `cargo run --release` runs the two-phase and the whole
//! method with the PSO on the bundled scenarios and writes the reports.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use uaav_auv_bench::harness::{refine_two_phase, refine_whole, run_two_phase, run_whole};
use uaav_auv_bench::harness::{Overrides, RunRecord, RunSettings};
use uaav_auv_bench::report::{summary_markdown, trajectory_csv, write_atomic};
use uaav_auv_bench::scenario::Scenario;

/// The bundled scenarios, run when none is named.
const BUNDLED: [&str; 3] = [
    "scenarios/static.toml",
    "scenarios/moving-known.toml",
    "scenarios/moving-kalman.toml",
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
    };
    let wants_pso = args.solvers.is_empty() || args.solvers.iter().any(|s| s == "pso");
    let wants_sqp = args.solvers.is_empty() || args.solvers.iter().any(|s| s == "pso+sqp");
    let mut records = Vec::new();
    for scenario in &scenarios {
        let settings = RunSettings::new(scenario, &overrides);
        let context = || format!("solving scenario {}", scenario.name);
        let two = run_two_phase(scenario, &settings).with_context(context)?;
        let two_sqp = wants_sqp
            .then(|| refine_two_phase(scenario, &settings, &two))
            .transpose()
            .with_context(context)?;
        let whole = run_whole(scenario, &settings).with_context(context)?;
        let whole_sqp = wants_sqp
            .then(|| refine_whole(scenario, &settings, &whole))
            .transpose()
            .with_context(context)?;
        let pso = [Some(two), Some(whole)].into_iter().filter(|_| wants_pso);
        for record in pso.chain([two_sqp, whole_sqp]).flatten() {
            print_line(&record);
            write_trajectory(&args.out_dir, &record)?;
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
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}
