//! The benchmark matrix: scenarios × methods × seeds, each unit solved by
//! the PSO and refined by the SQP, one row per solver. Units run spread
//! over the cores; each is isolated, so a unit that fails or panics is
//! recorded as failed and the others go on. A unit's result depends on
//! its seed only, never on the thread count or on the other units.

use crate::harness::{
    refine_two_phase, refine_whole, run_closed_loop, run_two_phase, run_whole, Method, Overrides,
    RunRecord, RunSettings, Solver,
};
use crate::report::runs_csv::{Provenance, RowSettings, RunRow};
use crate::scenario::Scenario;
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::Mutex;

/// One unit of work: a scenario, a method and a seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unit {
    pub scenario: usize,
    pub method: Method,
    pub seed: u64,
}

/// What to run.
#[derive(Clone, Debug)]
pub struct Matrix {
    pub scenarios: Vec<Scenario>,
    pub methods: Vec<Method>,
    pub solvers: Vec<Solver>,
    pub seeds: Vec<u64>,
    pub overrides: Overrides,
}

/// The `k`-th (1-based) of `n` slices: every unit whose index is `k − 1`
/// modulo `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 2/8")?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("K in {s:?} is not a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("N in {s:?} is not a whole number"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!("shard {s:?} needs 1 ≤ K ≤ N"));
        }
        Ok(Shard { k, n })
    }
}

impl Matrix {
    /// Every unit, in a fixed order: scenario, method, seed.
    pub fn units(&self) -> Vec<Unit> {
        let mut units = Vec::new();
        for scenario in 0..self.scenarios.len() {
            for &method in &self.methods {
                for &seed in &self.seeds {
                    units.push(Unit {
                        scenario,
                        method,
                        seed,
                    });
                }
            }
        }
        units
    }

    /// The units of one shard.
    pub fn shard(&self, shard: Shard) -> Vec<Unit> {
        self.units()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % shard.n == shard.k - 1)
            .map(|(_, u)| u)
            .collect()
    }

    /// Runs `units` in parallel; `progress` is called once per finished
    /// unit. Rows come back sorted by scenario, method, seed and solver.
    pub fn run(&self, units: &[Unit], progress: &(dyn Fn() + Sync)) -> Vec<RunRow> {
        self.run_each(units, &|_| progress())
    }

    /// Runs `units` in parallel like [`Matrix::run`]; `finished` gets each
    /// unit's rows as soon as the unit is done (to write them durably, so
    /// that an interrupted study keeps its finished runs).
    ///
    /// The units start in [`longest_first`] order, each taken by the next
    /// free thread, so the last to finish are short ones and no core idles
    /// through a long tail; the order changes no result.
    pub fn run_each(&self, units: &[Unit], finished: &(dyn Fn(&[RunRow]) + Sync)) -> Vec<RunRow> {
        let provenance = Provenance::here();
        let rows = Mutex::new(Vec::new());
        rayon::scope_fifo(|scope| {
            for unit in longest_first(units) {
                let (rows, provenance) = (&rows, &provenance);
                scope.spawn_fifo(move |_| {
                    let done = self.run_unit(unit, provenance);
                    finished(&done);
                    rows.lock().unwrap_or_else(|e| e.into_inner()).extend(done);
                });
            }
        });
        let mut rows = rows.into_inner().unwrap_or_else(|e| e.into_inner());
        rows.sort_by_key(RunRow::sort_key);
        rows
    }

    /// The settings a unit's rows record (swarm, iterations, points,
    /// constraint handling, phase 1's tf1, the `settings_id` of the rest),
    /// to tell whether rows of an earlier run were made with this matrix's.
    pub fn row_settings(&self, unit: &Unit) -> RowSettings {
        let scenario = &self.scenarios[unit.scenario];
        row_settings(scenario, &RunSettings::new(scenario, &self.overrides))
    }

    /// The row keys (scenario, method, seed, solver) of a unit, as
    /// [`RunRow::sort_key`] has them.
    pub fn unit_keys(&self, unit: &Unit) -> Vec<(String, Method, u64, Solver)> {
        let name = &self.scenarios[unit.scenario].name;
        self.solvers_for(unit.method)
            .map(|s| (name.clone(), unit.method, unit.seed, s))
            .collect()
    }

    /// The solvers that make rows for units of `method`.
    pub fn solvers_for(&self, method: Method) -> impl Iterator<Item = Solver> + '_ {
        self.solvers
            .iter()
            .copied()
            .filter(move |s| s.runs_for(method))
    }

    fn run_unit(&self, unit: &Unit, provenance: &Provenance) -> Vec<RunRow> {
        let scenario = &self.scenarios[unit.scenario];
        let overrides = Overrides {
            seed: Some(unit.seed),
            ..self.overrides.clone()
        };
        let settings = RunSettings::new(scenario, &overrides);
        let row_settings = row_settings(scenario, &settings);
        let result = catch_unwind(AssertUnwindSafe(|| {
            solve_unit(scenario, unit.method, &settings, &self.solvers)
        }));
        let reason = match result {
            Ok(Ok(records)) => {
                return records
                    .iter()
                    .map(|r| RunRow::from_record(r, &row_settings, provenance))
                    .collect();
            }
            Ok(Err(e)) => e.to_string(),
            Err(panic) => panic_message(&panic),
        };
        self.solvers_for(unit.method)
            .map(|s| {
                RunRow::failed(
                    (&scenario.name, unit.method, s, unit.seed),
                    &reason,
                    &row_settings,
                    provenance,
                )
            })
            .collect()
    }
}

/// What the rows of `scenario` run with `settings` record of them.
fn row_settings(scenario: &Scenario, settings: &RunSettings) -> RowSettings {
    RowSettings {
        swarm_size: settings.pso.swarm_size,
        pso_iterations: settings.pso.iterations,
        points: settings.points,
        constraint_handling: settings.pso.constraint_handling.to_string(),
        phase1_tf1: scenario.sqp.refinement.phase1_tf1,
        settings_id: settings_id(scenario, settings),
    }
}

/// A fingerprint of everything a unit's rows depend on but its seed: the
/// scenario as run (its file with the flags that override it) and the run
/// settings after the flags. FNV-1a (64 bits) over their debug text, which
/// holds every field in a fixed order.
fn settings_id(scenario: &Scenario, settings: &RunSettings) -> String {
    let mut unseeded = settings.clone();
    unseeded.seed = 0;
    unseeded.pso.seed = 0;
    let text = format!("{scenario:?}{unseeded:?}");
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{hash:016x}")
}

/// The PSO run of a unit and, when asked for, its refinement and the
/// paper's swarm (`Solver::PsoPaper`, a solver of its own so that reports
/// show it beside the default `pso`).
///
/// Everything after the PSO run depends on it alone or on the refinement,
/// so the refinement (with the closed loop it plans) runs beside the other
/// solvers, which run beside each other: a unit with closed loops no
/// longer holds one core for all of them in turn. Each result is what it
/// would be alone, and the rows keep their order.
pub fn solve_unit(
    scenario: &Scenario,
    method: Method,
    settings: &RunSettings,
    solvers: &[Solver],
) -> Result<Vec<RunRecord>, nlp::Error> {
    let wants = |solver: Solver| solvers.contains(&solver) && solver.runs_for(method);
    let pso = run_pso(scenario, method, settings)?;
    let after = AfterPso {
        scenario,
        method,
        settings,
        pso: &pso,
    };
    let (refined, others) = rayon::join(|| after.refined_rows(wants), || after.other_rows(wants));
    let mut records = others?;
    records.extend(refined?);
    if wants(Solver::Pso) {
        records.insert(0, pso);
    }
    Ok(records)
}

/// The swarm of `method` under `settings`.
fn run_pso(
    scenario: &Scenario,
    method: Method,
    settings: &RunSettings,
) -> Result<RunRecord, nlp::Error> {
    match method {
        Method::TwoPhase => run_two_phase(scenario, settings),
        Method::Whole => run_whole(scenario, settings),
    }
}

/// What a unit's solvers after its PSO run start from.
#[derive(Clone, Copy)]
struct AfterPso<'a> {
    scenario: &'a Scenario,
    method: Method,
    settings: &'a RunSettings,
    pso: &'a RunRecord,
}

impl AfterPso<'_> {
    /// The rows of the refinement: the `pso+sqp-closed-loop` run planned
    /// from it, then `pso+sqp` itself, each when asked for.
    fn refined_rows(&self, wants: impl Fn(Solver) -> bool) -> Result<Vec<RunRecord>, nlp::Error> {
        if !(wants(Solver::PsoSqp) || wants(Solver::PsoSqpClosedLoop)) {
            return Ok(Vec::new());
        }
        let (scenario, settings, pso) = (self.scenario, self.settings, self.pso);
        let refined = match self.method {
            Method::TwoPhase => refine_two_phase(scenario, settings, pso)?,
            Method::Whole => refine_whole(scenario, settings, pso)?,
        };
        let mut records = Vec::new();
        if wants(Solver::PsoSqpClosedLoop) {
            let plan = converged_plan(scenario, settings, pso)?;
            let first = plan.as_ref().unwrap_or(&refined);
            records.push(run_closed_loop(scenario, settings, first)?);
        }
        if wants(Solver::PsoSqp) {
            records.push(refined);
        }
        Ok(records)
    }

    /// The rows that need the PSO run but not its refinement, in this
    /// order: the paper's swarm, the PSO's closed loop, the sub-grid
    /// refinement; each when asked for, side by side.
    fn other_rows(&self, wants: impl Fn(Solver) -> bool) -> Result<Vec<RunRecord>, nlp::Error> {
        use rayon::prelude::*;
        type Job<'a> = Box<dyn Fn() -> Result<RunRecord, nlp::Error> + Send + Sync + 'a>;
        let Self {
            scenario,
            method,
            settings,
            pso,
        } = *self;
        let mut jobs: Vec<Job> = Vec::new();
        if wants(Solver::PsoPaper) {
            jobs.push(Box::new(move || {
                let mut record = run_pso(scenario, method, &settings.paper())?;
                record.solver = Solver::PsoPaper;
                Ok(record)
            }));
        }
        if wants(Solver::PsoClosedLoop) {
            jobs.push(Box::new(move || run_closed_loop(scenario, settings, pso)));
        }
        if wants(Solver::PsoSqpSubgrid) {
            jobs.push(Box::new(move || {
                let mut safe = scenario.clone();
                safe.sqp.refinement.subgrid_safety = true;
                let mut record = refine_two_phase(&safe, settings, pso)?;
                record.solver = Solver::PsoSqpSubgrid;
                Ok(record)
            }));
        }
        jobs.par_iter().map(|job| job()).collect()
    }
}

/// The first plan of the `pso+sqp` closed loop: the two-phase refinement
/// run to convergence, without `sqp.stop_at_bound_m` (`None` when the
/// scenario has no such stop, the `pso+sqp` row's plan then being it).
/// Measured on moving-kalman seeds 0–59 and moving-kalman-noisy seeds
/// 0–29, the closed loop's realised gap median was smaller from the
/// converged plan in all three sets (0.171 against 0.238 m, 0.158 against
/// 0.191 m, 0.249 against 0.309 m), with 80 hits against 79.
fn converged_plan(
    scenario: &Scenario,
    settings: &RunSettings,
    pso: &RunRecord,
) -> Result<Option<RunRecord>, nlp::Error> {
    if scenario.sqp.refinement.stop_at_bound_m <= 0.0 {
        return Ok(None);
    }
    let mut converged = scenario.clone();
    converged.sqp.refinement.stop_at_bound_m = 0.0;
    refine_two_phase(&converged, settings, pso).map(Some)
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    let text = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("panicked: {text}")
}

/// Joins shards' rows into the order of a single run.
pub fn merge(mut rows: Vec<RunRow>) -> Vec<RunRow> {
    rows.sort_by_key(RunRow::sort_key);
    rows
}

/// Why shards cannot be joined into one study. `at` and `first` name a
/// file and a line of it.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// One run (scenario, method, seed, solver) in two places.
    #[error(
        "{at} repeats the run {run} of {first}: merge each shard once, and only shards \
         of one study"
    )]
    Repeated {
        at: String,
        run: String,
        first: String,
    },
    /// Rows of one scenario made with other settings: its tables would mix
    /// them, and the row key cannot tell them apart.
    #[error("{at} ({scenario}) was made with {had}, but {first} with {want}: merge shards run with the same settings")]
    Settings {
        at: String,
        scenario: String,
        had: String,
        first: String,
        want: String,
    },
}

/// Refuses shards that [`merge`] cannot join into one study: a scenario
/// whose rows were made with different settings (`--phase1-tf1`, swarm
/// size, iterations, points, constraint handling, the `settings_id` of the
/// rest), or a run that appears twice. Each shard is a file and its rows;
/// lines are counted as in the file, header first.
pub fn check_shards(shards: &[(&Path, &[RunRow])]) -> Result<(), MergeError> {
    let mut runs = HashMap::new();
    let mut settings: HashMap<&str, (RowSettings, String)> = HashMap::new();
    for &(file, rows) in shards {
        for (n, row) in rows.iter().enumerate() {
            let line = n + 2;
            let here = format!("{} line {line}", file.display());
            let at = format!("{}: line {line}", file.display());
            let had = row.settings();
            let (want, first) = settings
                .entry(&row.scenario)
                .or_insert_with(|| (had.clone(), here.clone()));
            if !had.agrees(want) {
                return Err(MergeError::Settings {
                    at,
                    scenario: row.scenario.clone(),
                    had: had.to_string(),
                    first: first.clone(),
                    want: want.to_string(),
                });
            }
            if let Some(first) = runs.insert(row.sort_key(), here) {
                return Err(MergeError::Repeated {
                    at,
                    run: format!(
                        "{} {} seed {} {}",
                        row.scenario, row.method, row.seed, row.solver
                    ),
                    first,
                });
            }
        }
    }
    Ok(())
}

/// `units` with the whole method's first: its refinement takes most of a
/// study's time (README, "Where the open issues' targets stand"), so
/// started first it does not end last.
fn longest_first(units: &[Unit]) -> Vec<&Unit> {
    let mut order: Vec<&Unit> = units.iter().collect();
    order.sort_by_key(|u| u.method != Method::Whole);
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Phase1Tf1;

    #[test]
    fn the_whole_method_starts_first_and_every_unit_once() {
        let unit = |scenario, method, seed| Unit {
            scenario,
            method,
            seed,
        };
        let units = [
            unit(0, Method::TwoPhase, 0),
            unit(0, Method::Whole, 0),
            unit(1, Method::TwoPhase, 1),
            unit(1, Method::Whole, 1),
        ];
        let order: Vec<Unit> = longest_first(&units).into_iter().copied().collect();
        assert_eq!(
            order,
            [units[1], units[3], units[0], units[2]],
            "the whole method's units first, each kind in its given order"
        );
    }

    fn row(scenario: &str, seed: u64, phase1_tf1: Phase1Tf1) -> RunRow {
        let settings = RowSettings {
            swarm_size: 100,
            pso_iterations: 100,
            points: 10,
            constraint_handling: "graded".into(),
            phase1_tf1,
            settings_id: String::new(),
        };
        let provenance = Provenance {
            commit: "c".into(),
            cpu: "cpu".into(),
            cores: 2,
        };
        let key = (scenario, Method::TwoPhase, Solver::PsoSqp, seed);
        RunRow::failed(key, "test", &settings, &provenance)
    }

    #[test]
    fn the_settings_id_ignores_the_seed_and_sees_the_scenario_and_the_flags() {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/static.toml");
        let scenario = Scenario::load(&file).unwrap();
        let id = |scenario: &Scenario, overrides: &Overrides| {
            settings_id(scenario, &RunSettings::new(scenario, overrides))
        };
        let plain = Overrides::default();
        let base = id(&scenario, &plain);
        assert_eq!(base.len(), 16);
        let seeded = Overrides {
            seed: Some(7),
            ..Overrides::default()
        };
        assert_eq!(id(&scenario, &seeded), base, "the seed changed the id");
        let redraw = Overrides {
            bound_handling: Some(pso::BoundHandling::Redraw),
            ..Overrides::default()
        };
        assert_ne!(id(&scenario, &redraw), base, "a swarm flag left the id");
        let mut edited = scenario.clone();
        edited.strike.d_safe_m += 1.0;
        assert_ne!(id(&edited, &plain), base, "a scenario field left the id");
    }

    #[test]
    fn shards_of_one_study_pass_the_check() {
        let a = [
            row("static", 0, Phase1Tf1::Free),
            row("static", 1, Phase1Tf1::Free),
        ];
        let b = [
            row("static", 2, Phase1Tf1::Free),
            row("offset", 0, Phase1Tf1::Descend),
        ];
        let shards = [(Path::new("a.csv"), &a[..]), (Path::new("b.csv"), &b[..])];
        assert!(
            check_shards(&shards).is_ok(),
            "one mode per scenario may differ between scenarios"
        );
    }

    /// `check_shards`' message on shards `a.csv` and `b.csv`.
    fn refusal(a: &[RunRow], b: &[RunRow]) -> String {
        let shards = [(Path::new("a.csv"), a), (Path::new("b.csv"), b)];
        check_shards(&shards).unwrap_err().to_string()
    }

    #[test]
    fn a_run_in_two_shards_is_refused_with_both_places() {
        let a = [
            row("static", 0, Phase1Tf1::Free),
            row("static", 1, Phase1Tf1::Free),
        ];
        let message = refusal(&a, &[row("static", 1, Phase1Tf1::Free)]);
        assert!(message.starts_with("b.csv: line 2 repeats"), "{message}");
        assert!(
            message.contains("static two-phase seed 1 pso+sqp of a.csv line 3"),
            "{message}"
        );
    }

    #[test]
    fn a_scenario_made_in_two_modes_is_refused_naming_both() {
        let message = refusal(
            &[row("static", 0, Phase1Tf1::Free)],
            &[row("static", 1, Phase1Tf1::StartCell)],
        );
        assert!(message.starts_with("b.csv: line 2 (static)"), "{message}");
        assert!(
            message.contains("phase1_tf1 start-cell, settings_id unrecorded, but a.csv line 2"),
            "{message}"
        );
        assert!(message.contains("phase1_tf1 free"), "{message}");
    }
}
