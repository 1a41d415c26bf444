//! The benchmark commands of the CLI: `bench-run`, `report`, `merge`,
//! `gate`. Part of the binary (anyhow lives here), not of the library.

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use uaav_auv_bench::bench::gate::{judge, GateConfig};
use uaav_auv_bench::bench::matrix::{check_shards, merge, Matrix, Shard, Unit};
use uaav_auv_bench::harness::{Method, Overrides, Solver};
use uaav_auv_bench::report::journal::{read_finished_rows, Journal, OutputLock};
use uaav_auv_bench::report::lockfile::crate_versions;
use uaav_auv_bench::report::readme::{readme_markdown, ReadmeInputs};
use uaav_auv_bench::report::runs_csv::{read_csv, to_csv, RowSettings, RunRow};
use uaav_auv_bench::report::write_atomic;
use uaav_auv_bench::scenario::{Phase1Tf1, PsoPreset, Scenario};

/// Settings shared by the solving commands.
#[derive(Args, Debug, Clone)]
pub struct SolveArgs {
    /// Scenario file(s); default: the bundled scenarios.
    #[arg(long = "scenario", value_name = "FILE")]
    pub scenarios: Vec<PathBuf>,
    /// Particles per swarm (overrides pso.swarm_size).
    #[arg(long)]
    pub swarm_size: Option<usize>,
    /// Swarm iterations (overrides pso.iterations).
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Collocation points per control channel (overrides collocation.points).
    #[arg(long)]
    pub points: Option<usize>,
    /// `flat` or `graded` (overrides pso.constraint_handling).
    #[arg(long)]
    pub constraint_handling: Option<pso::ConstraintHandling>,
    /// `paper`: the paper's swarm (inertia 0.9 -> 0.4, c1 = c2 = 2, clamp 1,
    /// `absorb`) instead of the scenario's pso.* dynamics.
    #[arg(long, value_name = "PRESET")]
    pub pso_preset: Option<PsoPreset>,
    /// `absorb`, `reflect` or `redraw` (overrides pso.bound_handling, after a preset).
    #[arg(long)]
    pub bound_handling: Option<pso::BoundHandling>,
    /// Velocity clamp as a fraction of each range (overrides pso.velocity_clamp, after a preset).
    #[arg(long)]
    pub velocity_clamp: Option<f64>,
    /// Phase 2's bound handling (overrides pso.phase2.bound_handling).
    #[arg(long)]
    pub phase2_bound_handling: Option<pso::BoundHandling>,
    /// Phase 2's velocity clamp (overrides pso.phase2.velocity_clamp).
    #[arg(long)]
    pub phase2_velocity_clamp: Option<f64>,
    /// Ring radius of phase 1's social term, 0 for the whole swarm's best
    /// (overrides pso.neighbourhood, after a preset).
    #[arg(long)]
    pub neighbourhood: Option<usize>,
    /// Ring radius of phase 2's social term (overrides pso.phase2.neighbourhood).
    #[arg(long)]
    pub phase2_neighbourhood: Option<usize>,
    /// Where phase 1's refinement may move tf1 (overrides sqp.phase1_tf1):
    /// `free`, `start-cell` (the start's sampling interval, IPOPT's box)
    /// or `descend` (from there one interval lower while it pays).
    #[arg(long, value_name = "MODE")]
    pub phase1_tf1: Option<Phase1Tf1>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run settings beyond the work and memory limits anyway (see
    /// `uaav_auv_bench::limits`); a long run shows its progress on stderr.
    #[arg(long)]
    pub allow_large: bool,
}

impl SolveArgs {
    /// The scenarios of `--scenario` (the bundled ones by default) with the
    /// flags that override a scenario's own settings applied.
    pub(crate) fn scenarios(
        &self,
        load: impl Fn(&[PathBuf]) -> Result<Vec<Scenario>>,
    ) -> Result<Vec<Scenario>> {
        Ok(with_phase1_tf1(load(&self.scenarios)?, self.phase1_tf1))
    }

    /// The flags as overrides of the scenario's settings, with `seed`.
    pub(crate) fn overrides(&self, seed: Option<u64>) -> Overrides {
        Overrides {
            seed,
            swarm_size: self.swarm_size,
            iterations: self.iterations,
            points: self.points,
            constraint_handling: self.constraint_handling,
            paper_pso: self.pso_preset.is_some(),
            bound_handling: self.bound_handling,
            velocity_clamp: self.velocity_clamp,
            phase2_bound_handling: self.phase2_bound_handling,
            phase2_velocity_clamp: self.phase2_velocity_clamp,
            neighbourhood: self.neighbourhood,
            phase2_neighbourhood: self.phase2_neighbourhood,
        }
    }
}

/// `bench-run`: the run matrix into `reports/runs.csv`.
#[derive(Args, Debug, Clone)]
pub struct BenchRunArgs {
    #[command(flatten)]
    pub solve: SolveArgs,
    /// Number of seeds, from --first-seed on.
    #[arg(long, default_value_t = 30)]
    pub seeds: u64,
    /// First seed.
    #[arg(long, default_value_t = 0)]
    pub first_seed: u64,
    /// Method(s): `two-phase`, `whole`; default both.
    #[arg(long = "method", value_name = "METHOD")]
    pub methods: Vec<Method>,
    /// Solver(s): `pso`, `pso-paper` (the paper's swarm in every stage),
    /// `pso+sqp`, and the closed loops `pso-closed-loop`, `pso+sqp-closed-loop`
    /// (two-phase only); default the first three.
    #[arg(long = "solver", value_name = "SOLVER")]
    pub solvers: Vec<Solver>,
    /// Add both closed-loop solvers (issue 13) to the solvers run.
    #[arg(long)]
    pub closed_loop: bool,
    /// Run only the K-th of N slices of the matrix (e.g. 3/8), for a batch scheduler.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Where the rows go, each run's as it finishes (the file is started
    /// afresh unless --resume).
    #[arg(long, default_value = "reports/runs.csv")]
    pub out: PathBuf,
    /// Also regenerate reports/README.md from the rows (not for shards).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub report: bool,
    /// Keep the finished runs already in --out (from an interrupted run
    /// with the same options) and run only the others.
    #[arg(long)]
    pub resume: bool,
}

/// `report`: reports/README.md from reports/runs.csv.
#[derive(Args, Debug, Clone)]
pub struct ReportArgs {
    /// The rows.
    #[arg(long, default_value = "reports/runs.csv")]
    pub runs: PathBuf,
    /// The README written.
    #[arg(long, default_value = "reports/README.md")]
    pub out: PathBuf,
    /// Wall time charged to an unsuccessful run in the time statistics (s).
    #[arg(long, default_value_t = 60.0)]
    pub time_limit_s: f64,
}

/// `merge`: shards' rows joined in the order of a single run.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// Shard files (runs CSVs).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The merged file.
    #[arg(long, default_value = "reports/runs.csv")]
    pub out: PathBuf,
}

/// `gate`: the CI gate on the optimality gap.
#[derive(Args, Debug, Clone)]
pub struct GateArgs {
    /// The committed thresholds and seeds.
    #[arg(long, default_value = "gate.toml")]
    pub config: PathBuf,
    /// Where phase 1's refinement may move tf1 (overrides sqp.phase1_tf1
    /// of the gate's scenarios): `free`, `start-cell` or `descend`.
    #[arg(long, value_name = "MODE")]
    pub phase1_tf1: Option<Phase1Tf1>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `scenarios` with `sqp.phase1_tf1` set to `mode`, when one was chosen.
fn with_phase1_tf1(mut scenarios: Vec<Scenario>, mode: Option<Phase1Tf1>) -> Vec<Scenario> {
    if let Some(mode) = mode {
        for s in &mut scenarios {
            s.sqp.refinement.phase1_tf1 = mode;
        }
    }
    scenarios
}

/// The chosen values, or every value when none was chosen, without repeats.
pub(crate) fn or_all<T: Copy + Ord>(chosen: &[T], all: &[T]) -> Vec<T> {
    let mut values = if chosen.is_empty() {
        all.to_vec()
    } else {
        chosen.to_vec()
    };
    values.sort_unstable();
    values.dedup();
    values
}

/// Runs the matrix (or one shard of it) and writes its rows.
pub fn bench_run(
    args: &BenchRunArgs,
    load: impl Fn(&[PathBuf]) -> Result<Vec<Scenario>>,
) -> Result<()> {
    let methods = or_all(&args.methods, &Method::ALL);
    let mut solvers = or_all(&args.solvers, &Solver::ALL);
    if args.closed_loop {
        solvers.extend(Solver::CLOSED_LOOP);
    }
    solvers.sort();
    solvers.dedup();
    let scenarios = args.solve.scenarios(load)?;
    let overrides = args.solve.overrides(None);
    super::check_limits(
        &super::scenario_paths(&args.solve.scenarios),
        &scenarios,
        &overrides,
        solvers.iter().any(|s| s.open_loop() == Solver::PsoSqp),
        args.solve.allow_large,
    )?;
    let matrix = Matrix {
        scenarios,
        methods,
        solvers,
        seeds: (args.first_seed..args.first_seed + args.seeds).collect(),
        overrides,
    };
    let units = match args.shard {
        Some(shard) => matrix.shard(shard),
        None => matrix.units(),
    };
    let lock = OutputLock::acquire(&args.out).map_err(anyhow::Error::msg)?;
    if let Some(pid) = lock.stale_pid {
        eprintln!("note: took over the lock of process {pid}, which no longer runs");
    }
    let (mut rows, todo) = if args.resume {
        resumed(&args.out, &matrix, &units)?
    } else {
        (Vec::new(), units)
    };
    let journal = Journal::create(&args.out, &rows)
        .with_context(|| format!("writing {}", args.out.display()))?;
    rows.extend(run_durably(&matrix, &todo, &journal, &args.out)?);
    rows.sort_by_key(RunRow::sort_key);
    write_rows(&args.out, &rows)?;
    drop(lock);
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    super::say(&format!(
        "wrote {} rows ({failed} failed) to {}",
        rows.len(),
        args.out.display()
    ));
    if args.report && args.shard.is_none() {
        report(&ReportArgs {
            runs: args.out.clone(),
            out: args.out.with_file_name("README.md"),
            time_limit_s: 60.0,
        })?;
    }
    Ok(())
}

fn run_with_progress(matrix: &Matrix, units: &[Unit]) -> Vec<RunRow> {
    run_with_progress_each(matrix, units, &|_| ())
}

/// Runs `units` under a progress bar; `finished` gets each unit's rows.
fn run_with_progress_each(
    matrix: &Matrix,
    units: &[Unit],
    finished: &(dyn Fn(&[RunRow]) + Sync),
) -> Vec<RunRow> {
    let bar = ProgressBar::new(units.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} elapsed, ~{eta} left")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let rows = matrix.run_each(units, &|rows| {
        finished(rows);
        bar.inc(1);
    });
    bar.finish_and_clear();
    rows
}

/// Runs `units`, appending each finished unit's rows to `journal` (synced
/// to disk) as it ends; the first write error fails the command.
fn run_durably(
    matrix: &Matrix,
    units: &[Unit],
    journal: &Journal,
    out: &Path,
) -> Result<Vec<RunRow>> {
    let failure = std::sync::Mutex::new(None::<std::io::Error>);
    let rows = run_with_progress_each(matrix, units, &|rows| {
        if let Err(e) = journal.append(rows) {
            failure
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .get_or_insert(e);
        }
    });
    match failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        Some(e) => Err(e).with_context(|| format!("writing {}", out.display())),
        None => Ok(rows),
    }
}

/// The rows already in `out` of fully finished units of `units`, and the
/// units still to run. A row that belongs to no unit of this matrix, or was
/// made with other settings, is an error: resuming must not mix studies.
fn resumed(out: &Path, matrix: &Matrix, units: &[Unit]) -> Result<(Vec<RunRow>, Vec<Unit>)> {
    let rows = read_finished_rows(out)?;
    let mut owner = std::collections::HashMap::new();
    for (i, unit) in units.iter().enumerate() {
        for key in matrix.unit_keys(unit) {
            owner.insert(key, i);
        }
    }
    let mut found = vec![0usize; units.len()];
    for (n, row) in rows.iter().enumerate() {
        let line = n + 2;
        let Some(&i) = owner.get(&row.sort_key()) else {
            bail!(
                "{}: line {line} ({} {} seed {} {}) is no run of this matrix: resume with \
                 the options of the interrupted run, or run without --resume",
                out.display(),
                row.scenario,
                row.method,
                row.seed,
                row.solver
            );
        };
        check_row_settings(out, line, row, &matrix.row_settings(&units[i]))?;
        found[i] += 1;
    }
    let complete = |i: usize| found[i] == matrix.solvers_for(units[i].method).count();
    let keep: Vec<RunRow> = rows
        .into_iter()
        .filter(|r| complete(owner[&r.sort_key()]))
        .collect();
    let todo: Vec<Unit> = (0..units.len())
        .filter(|&i| !complete(i))
        .map(|i| units[i])
        .collect();
    super::say(&format!(
        "resuming {}: {} finished runs kept, {} to run",
        out.display(),
        keep.len(),
        todo.iter()
            .map(|u| matrix.solvers_for(u.method).count())
            .sum::<usize>()
    ));
    Ok((keep, todo))
}

/// Refuses a kept row made with other swarm, iteration, point,
/// constraint-handling or phase-1 tf1 settings, or another scenario file
/// or swarm flag (its `settings_id`).
fn check_row_settings(out: &Path, line: usize, row: &RunRow, want: &RowSettings) -> Result<()> {
    let had = row.settings();
    if !had.agrees(want) {
        bail!(
            "{}: line {line} was made with {had}; this run uses {want}: resume with the same \
             settings, or run without --resume",
            out.display(),
        );
    }
    Ok(())
}

fn write_rows(path: &Path, rows: &[RunRow]) -> Result<()> {
    let bytes = to_csv(rows).context("formatting the rows")?;
    write_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))
}

/// Regenerates the README from the rows.
pub fn report(args: &ReportArgs) -> Result<()> {
    let rows = read_csv(&args.runs)?;
    if rows.is_empty() {
        bail!("{}: no runs", args.runs.display());
    }
    let dir = args.out.parent().unwrap_or(Path::new("."));
    write_gap_plots(dir, &rows)?;
    let lock = std::fs::read_to_string("Cargo.lock").unwrap_or_default();
    let inputs = ReadmeInputs {
        crate_versions: crate_versions(&lock),
        plots: plot_files(dir),
        time_limit_s: args.time_limit_s,
        mask_timings: false,
    };
    let md = readme_markdown(&rows, &inputs);
    write_atomic(&args.out, md.as_bytes())
        .with_context(|| format!("writing {}", args.out.display()))?;
    super::say(&format!("wrote {}", args.out.display()));
    Ok(())
}

/// One gap-across-seeds plot per scenario and method, a series per solver.
fn write_gap_plots(dir: &Path, rows: &[RunRow]) -> Result<()> {
    let mut groups: Vec<(String, Method)> = rows
        .iter()
        .map(|r| (r.scenario.clone(), r.method))
        .collect();
    groups.sort();
    groups.dedup();
    for (scenario, method) in groups {
        let mut solvers: Vec<Solver> = rows.iter().map(|r| r.solver).collect();
        solvers.sort();
        solvers.dedup();
        let series: Vec<(String, Vec<f64>)> = solvers
            .into_iter()
            .map(|solver| {
                let gaps = rows
                    .iter()
                    .filter(|r| r.scenario == scenario && r.method == method && r.solver == solver)
                    .map(|r| {
                        if r.feasible {
                            r.gap.unwrap_or(f64::NAN)
                        } else {
                            f64::NAN
                        }
                    })
                    .collect();
                (solver.name().to_string(), gaps)
            })
            .collect();
        let svg = uaav_auv_bench::report::plots::gap_across_seeds_svg(&series)
            .context("plotting the gaps")?;
        let path = dir
            .join("plots")
            .join(format!("gap-{scenario}-{method}.svg"));
        write_atomic(&path, svg.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// The SVG plots the README embeds, sorted, relative to it: the gaps
/// across seeds, every run's paths, and every figure of the refined static
/// two-phase run (the default seed's, written by the default command).
fn plot_files(dir: &Path) -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(dir.join("plots"))
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .filter_map(|e| e.file_name().into_string().ok())
                .filter(|n| {
                    n.ends_with(".svg")
                        && (n.starts_with("gap-")
                            || n.contains("-paths")
                            || n.starts_with("static-two-phase-pso+sqp"))
                })
                .map(|n| format!("plots/{n}"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

/// Joins shard files.
pub fn merge_files(args: &MergeArgs) -> Result<()> {
    let shards = args
        .inputs
        .iter()
        .map(|path| Ok((path.as_path(), read_csv(path)?)))
        .collect::<Result<Vec<_>>>()?;
    let views: Vec<(&Path, &[RunRow])> = shards.iter().map(|(p, r)| (*p, r.as_slice())).collect();
    check_shards(&views)?;
    let rows = merge(shards.into_iter().flat_map(|(_, rows)| rows).collect());
    write_rows(&args.out, &rows)?;
    super::say(&format!(
        "merged {} rows into {}",
        rows.len(),
        args.out.display()
    ));
    Ok(())
}

/// Runs the gate's seeds and judges them; an error when it fails.
pub fn gate(args: &GateArgs, load: impl Fn(&[PathBuf]) -> Result<Vec<Scenario>>) -> Result<()> {
    let cfg = GateConfig::load(&args.config).map_err(anyhow::Error::msg)?;
    let mut rows = Vec::new();
    for runs in &cfg.runs {
        let matrix = Matrix {
            scenarios: with_phase1_tf1(
                load(std::slice::from_ref(&runs.scenario))?,
                args.phase1_tf1,
            ),
            methods: vec![Method::TwoPhase],
            solvers: vec![Solver::Pso, Solver::PsoSqp],
            seeds: runs.seeds.clone(),
            overrides: Overrides::default(),
        };
        rows.extend(run_with_progress(&matrix, &matrix.units()));
    }
    if let Some(mode) = args.phase1_tf1 {
        super::say(&format!(
            "gate: phase 1's tf1 {} (--phase1-tf1)",
            mode.name()
        ));
    }
    let verdict = judge(&rows, &cfg);
    for line in &verdict.lines {
        super::say(&format!("gate: {line}"));
    }
    if !verdict.passed {
        bail!(
            "the optimality gate failed (thresholds in {})",
            args.config.display()
        );
    }
    super::say("gate: passed");
    Ok(())
}
