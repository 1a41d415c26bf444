//! Cost of the solvers (SPEC §6) on the static scenario: whole PSO solves,
//! one SQP refinement, and how a phase-2 PSO solve grows with the number
//! of collocation points D and with the swarm size N.
//!
//! - `pso_solve`: one PSO solve at the paper's budget (N = 100, 100
//!   iterations, D = 20) of phase 1, of phase 2 and of the whole method.
//!   Phase 2 starts from the end of a fixed phase 1, solved once in set-up
//!   as `harness::run_two_phase` solves it (same seed stream, stage 1).
//! - `sqp_refine`: one refinement from the PSO's best point (solved once in
//!   set-up), with the scenario's SQP settings built as the `pso+sqp`
//!   harness builds them: `phase2`, `phase1` (free tf1),
//!   `phase1_start_cell` (tf1 held in the PSO's sampling interval, the
//!   IPOPT reference's box, `sqp.phase1_tf1 = "start-cell"`) and `whole` (free
//!   contact time, from the first re-timed start) by the default
//!   second-order `sqp::solve_lifted`, `phase2_first_order` by `sqp::solve`.
//! - `lifted_model`: one second-order linearisation (`nlp::Lifted::model`,
//!   every row weighted) of phase 2 and of phase 1 at those start points.
//! - `pso_solve_one_core`: the same three solves on a one-thread pool.
//! - Scaling groups, each printing the exponent `p` of `time ∝ x^p` fitted
//!   to its mean times: `pso_phase2_points` (D = 10–80),
//!   `pso_phase2_swarm` and `pso_phase2_iterations` (N = 50–400), on one
//!   core; `sqp_phase2_points` and `sqp_phase2_swarm`, the refinement
//!   against D and against the swarm size of the PSO that started it.
//!
//! Settings and seeds are the scenario's (`RunSettings::new`, per-stage
//! seeds of `RunSettings::pso_for_stage`), so each solve is the harness's
//! solve without its bookkeeping (counting, history, census). The PSO
//! evaluates its swarm in parallel (rayon), so times are for all cores of
//! the machine. Throughput of the PSO groups is the exact number of
//! evaluations, `N × iterations`, so criterion prints evaluations per
//! second. Every solve takes milliseconds or more: the groups use flat
//! sampling and few samples to keep the whole run short.
//!
//! Run with `cargo bench --bench solvers`.

mod common;

use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use nlp::Problem;
use uaav_auv_bench::harness::row_budget;
use uaav_auv_bench::harness::{
    planner_track, start_cell_settings, whole_starts, Overrides, RefinementStage, RunSettings,
};
use uaav_auv_bench::model::State;
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::Transcription;
use uaav_auv_bench::transcription::{Phase1, Phase1FreeTime, Phase2, Whole, WholeFreeContact};

/// Seed stages of `RunSettings::pso_for_stage`, as the harness numbers
/// them: phase 1, phase 2, whole.
const STAGE_PHASE1: u64 = 1;
const STAGE_PHASE2: u64 = 2;
const STAGE_WHOLE: u64 = 3;
/// Collocation points D of the `*_points` groups.
const POINTS: [usize; 4] = [10, 20, 40, 80];
/// Swarm sizes (and iteration counts) N of the `*_swarm` and
/// `pso_phase2_iterations` groups.
const SIZES: [usize; 4] = [50, 100, 200, 400];
/// Reduced budget of the scaling groups (the paper's is N = 100 and 100
/// iterations).
const SCALING_SWARM: usize = 50;
const SCALING_ITERATIONS: usize = 20;

fn static_scenario() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/static.toml");
    Scenario::load(&path).expect("scenarios/static.toml loads")
}

/// The scenario's run settings with `overrides` applied.
fn settings(scenario: &Scenario, overrides: Overrides) -> RunSettings {
    let settings = RunSettings::new(scenario, &overrides);
    settings.validate().expect("valid run settings");
    settings
}

/// The end of the scenario's phase 1 at its own settings (the paper's
/// budget): tf1 and the UAAV's state at contact.
struct Contact {
    tf1: f64,
    uaav: State<f64>,
    /// The PSO's phase-1 decision vector.
    x: Vec<f64>,
}

fn phase1_contact(scenario: &Scenario) -> Contact {
    let run = settings(scenario, Overrides::default());
    let phase1 = Phase1::new(scenario, run.points);
    let outcome = pso::solve(
        &phase1,
        &run.pso_for_stage(STAGE_PHASE1),
        &mut nlp::NoObserver,
    )
    .expect("phase 1 solves");
    let (end, recorder) = phase1.record(&outcome.solution.x);
    let tf1 = end
        .contact_time
        .expect("the default seed's phase 1 makes contact");
    let last = recorder
        .samples
        .last()
        .expect("a simulation records at least its start");
    Contact {
        tf1,
        uaav: last.uaav,
        x: outcome.solution.x.clone(),
    }
}

/// Phase 2 with `points` collocation points from `contact`, built as the
/// two-phase harness builds it.
fn phase2(scenario: &Scenario, contact: &Contact, points: usize) -> Phase2 {
    let start = (contact.uaav, scenario.auv.start.state());
    let track = planner_track(scenario, contact.tf1).track;
    Phase2::new(scenario, points, start, contact.tf1, track).with_rows(row_budget(scenario))
}

/// Evaluations of one PSO solve.
fn evaluations(pso: &pso::Settings) -> u64 {
    (pso.swarm_size * pso.iterations) as u64
}

/// Phase 2 counting the RK4 vehicle-steps (both vehicles') of its
/// evaluations, by re-simulating each point: for one untimed solve in
/// set-up. The PSO being deterministic, the timed solves evaluate the same
/// points, so the count is theirs exactly.
struct Stepped<'a> {
    inner: &'a Phase2,
    steps: AtomicU64,
}

impl Problem for Stepped<'_> {
    fn bounds(&self) -> nlp::Bounds<'_> {
        self.inner.bounds()
    }
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn evaluate(&self, x: &[f64]) -> nlp::Evaluation {
        let steps = 2 * (self.inner.record(x).1.samples.len() - 1) as u64;
        self.steps.fetch_add(steps, Ordering::Relaxed);
        self.inner.evaluate(x)
    }
}

/// RK4 vehicle-steps of one PSO solve of `problem` with `pso`.
fn phase2_steps(problem: &Phase2, pso: &pso::Settings) -> u64 {
    let stepped = Stepped {
        inner: problem,
        steps: AtomicU64::new(0),
    };
    pso::solve(&stepped, pso, &mut nlp::NoObserver).expect("phase 2 solves");
    stepped.steps.into_inner()
}

/// Prints what one phase-2 solve of a scaling group simulates.
fn describe(label: &str, problem: &Phase2, pso: &pso::Settings) {
    let steps = phase2_steps(problem, pso);
    eprintln!(
        "{label}: dim {}, {} evaluations, {steps} vehicle RK4 steps \
         ({:.1} per evaluation)",
        problem.dim(),
        evaluations(pso),
        steps as f64 / evaluations(pso) as f64
    );
}

fn bench_pso_solves(c: &mut Criterion) {
    let scenario = static_scenario();
    let run = settings(&scenario, Overrides::default());
    let contact = phase1_contact(&scenario);
    eprintln!(
        "pso_solve: N = {}, {} iterations, D = {}; phase 2 from tf1 = {} s",
        run.pso.swarm_size, run.pso.iterations, run.points, contact.tf1
    );
    let phase1 = Phase1::new(&scenario, run.points);
    let phase2 = phase2(&scenario, &contact, run.points);
    describe(
        "pso_solve/phase2",
        &phase2,
        &run.pso_for_stage(STAGE_PHASE2),
    );
    let whole = Whole::new(&scenario, run.points, planner_track(&scenario, 0.0).track)
        .with_rows(row_budget(&scenario));

    let mut group = c.benchmark_group("pso_solve");
    group.sampling_mode(SamplingMode::Flat);
    group.throughput(Throughput::Elements(evaluations(&run.pso)));
    let s1 = run.pso_for_stage(STAGE_PHASE1);
    group.bench_function("phase1", |b| {
        b.iter(|| pso::solve(black_box(&phase1), &s1, &mut nlp::NoObserver).unwrap())
    });
    let s2 = run.pso_for_stage(STAGE_PHASE2);
    group.bench_function("phase2", |b| {
        b.iter(|| pso::solve(black_box(&phase2), &s2, &mut nlp::NoObserver).unwrap())
    });
    let s3 = run.pso_for_stage(STAGE_WHOLE);
    group.bench_function("whole", |b| {
        b.iter(|| pso::solve(black_box(&whole), &s3, &mut nlp::NoObserver).unwrap())
    });
    group.finish();

    let mut group = c.benchmark_group("pso_solve_one_core");
    group.sampling_mode(SamplingMode::Flat);
    group.throughput(Throughput::Elements(evaluations(&run.pso)));
    group.bench_function("phase1", |b| {
        b.iter(|| on_one_core(|| pso::solve(black_box(&phase1), &s1, &mut nlp::NoObserver)))
    });
    group.bench_function("phase2", |b| {
        b.iter(|| on_one_core(|| pso::solve(black_box(&phase2), &s2, &mut nlp::NoObserver)))
    });
    group.bench_function("whole", |b| {
        b.iter(|| on_one_core(|| pso::solve(black_box(&whole), &s3, &mut nlp::NoObserver)))
    });
    group.finish();
}

fn bench_sqp(c: &mut Criterion) {
    let scenario = static_scenario();
    let run = settings(&scenario, Overrides::default());
    let contact = phase1_contact(&scenario);
    let phase2 = phase2(&scenario, &contact, run.points);
    let x0 = pso_best(&phase2, &run.pso_for_stage(STAGE_PHASE2));
    // The harness's settings of each stage: phase 2 and the whole method
    // stop at the bound (`sqp.stop_at_bound_m`), phase 1 has none; phase 2
    // starts from `sqp.phase2_trust_radius_initial`.
    let phase2_settings = RefinementStage::Phase2.settings(&scenario);
    let whole_settings = RefinementStage::Whole.settings(&scenario);
    let sqp_settings = RefinementStage::Phase1.settings(&scenario);
    // The first-order solver takes the scenario's `[sqp]` as it is, as the
    // harness's `refine_first_order` does.
    let first_order_settings = scenario.sqp.solver.clone();
    let out = sqp::solve_lifted(&phase2, &x0, &phase2_settings, &mut nlp::NoObserver)
        .expect("sqp solves");
    describe_refinement("phase2", &out);
    let (whole, xw) = whole_start(&scenario, &run);
    let out =
        sqp::solve_lifted(&whole, &xw, &whole_settings, &mut nlp::NoObserver).expect("sqp solves");
    describe_refinement("whole", &out);
    let free = Phase1FreeTime::new(&scenario, run.points).with_rows(row_budget(&scenario));
    let x1 = Phase1FreeTime::extend(&contact.x, contact.tf1);
    let out =
        sqp::solve_lifted(&free, &x1, &sqp_settings, &mut nlp::NoObserver).expect("sqp solves");
    describe_refinement("phase1", &out);
    let in_cell = free.in_cell_of(contact.tf1);
    let in_cell_settings = start_cell_settings(&scenario, &in_cell);
    let out = sqp::solve_lifted(&in_cell, &x1, &in_cell_settings, &mut nlp::NoObserver)
        .expect("sqp solves");
    describe_refinement("phase1_start_cell", &out);

    // A refinement takes tens of milliseconds to seconds: flat sampling,
    // 10 samples.
    let mut group = c.benchmark_group("sqp_refine");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(2));
    group.bench_function("phase2", |b| {
        b.iter(|| {
            sqp::solve_lifted(
                black_box(&phase2),
                black_box(&x0),
                &phase2_settings,
                &mut nlp::NoObserver,
            )
            .unwrap()
        })
    });
    group.bench_function("whole", |b| {
        b.iter(|| {
            sqp::solve_lifted(
                black_box(&whole),
                black_box(&xw),
                &whole_settings,
                &mut nlp::NoObserver,
            )
            .unwrap()
        })
    });
    group.bench_function("phase1", |b| {
        b.iter(|| {
            sqp::solve_lifted(
                black_box(&free),
                black_box(&x1),
                &sqp_settings,
                &mut nlp::NoObserver,
            )
            .unwrap()
        })
    });
    group.bench_function("phase1_start_cell", |b| {
        b.iter(|| {
            sqp::solve_lifted(
                black_box(&in_cell),
                black_box(&x1),
                &in_cell_settings,
                &mut nlp::NoObserver,
            )
            .unwrap()
        })
    });
    group.bench_function("phase2_first_order", |b| {
        b.iter(|| {
            sqp::solve(
                black_box(&phase2),
                black_box(&x0),
                &first_order_settings,
                &mut nlp::NoObserver,
            )
            .unwrap()
        })
    });
    group.finish();

    let mut group = c.benchmark_group("lifted_model");
    bench_lifted_model(&mut group, "phase2", &phase2, &x0);
    bench_lifted_model(&mut group, "phase1", &free, &x1);
    group.finish();
}

/// One linearisation of `problem` at `x` with every row weighted by one, so
/// that every block's Lagrangian Hessian is formed, as in an SQP iteration
/// after the first.
fn bench_lifted_model<P: nlp::Lifted>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    problem: &P,
    x: &[f64],
) {
    let mut model = nlp::SparseModel::default();
    problem.model(x, None, &mut model);
    let ones = |n: usize| vec![1.0; n];
    let multipliers = nlp::Multipliers {
        terms: ones(model.terms.len()),
        equalities: ones(model.equalities.len()),
        inequalities: ones(model.inequalities.len()),
    };
    group.bench_function(name, |b| {
        b.iter(|| problem.model(black_box(x), Some(&multipliers), &mut model))
    });
}

/// The PSO's best point of `problem` (a set-up solve, outside the timing).
fn pso_best<P: Problem + Sync>(problem: &P, settings: &pso::Settings) -> Vec<f64> {
    pso::solve(problem, settings, &mut nlp::NoObserver)
        .expect("the PSO solves")
        .solution
        .x
}

/// The whole method's first refinement start, as `harness::refine_whole`
/// builds it from the PSO's best (stage 3): `harness::whole_starts`.
fn whole_start(scenario: &Scenario, run: &RunSettings) -> (WholeFreeContact, Vec<f64>) {
    let track = planner_track(scenario, 0.0).track;
    let pso_whole = Whole::new(scenario, run.points, track).with_rows(row_budget(scenario));
    let x = pso_best(&pso_whole, &run.pso_for_stage(STAGE_WHOLE));
    let free = WholeFreeContact::new(scenario, run.points, track).with_rows(row_budget(scenario));
    let start = whole_starts(&free, &pso_whole, &x, scenario).swap_remove(0);
    (free, start)
}

/// Prints what one refinement of the `sqp_refine` group does, with the
/// split of its time.
fn describe_refinement(label: &str, out: &sqp::Outcome) {
    let t = &out.timing;
    eprintln!(
        "sqp_refine/{label}: {} after {} iterations; J {:.6} -> {:.6}, violation {:.2e} -> {:.2e}; \
         {:.1} ms in all: linearisation {:.1} ms, values {:.1} ms, Clarabel set-up {:.1} ms, \
         Clarabel solve {:.1} ms",
        out.solution.status,
        out.solution.iterations,
        out.start_objective,
        out.objective,
        out.start_max_violation,
        out.max_violation,
        1e3 * t.total_s,
        1e3 * t.model_s,
        1e3 * t.values_s,
        1e3 * t.subproblem_setup_s,
        1e3 * t.subproblem_solve_s,
    );
}

/// Runs `f` on a pool of one worker thread: the PSO's parallel evaluation
/// then uses one core, whatever the machine has.
fn on_one_core<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool")
        .install(f)
}

/// The scenario's settings at a scaling budget: `swarm` particles,
/// `iterations` iterations, `points` collocation points.
fn scaled(scenario: &Scenario, swarm: usize, iterations: usize, points: usize) -> RunSettings {
    settings(
        scenario,
        Overrides {
            swarm_size: Some(swarm),
            iterations: Some(iterations),
            points: Some(points),
            ..Overrides::default()
        },
    )
}

/// One scaling group of phase-2 PSO solves on one core: one solve per
/// `(parameter, budget)`, each from the same phase-1 contact (solved at
/// D = 20). Set-up prints each solve's exact RK4 step count, so that the
/// time can also be read per vehicle-step (the steps of an evaluation
/// follow the particle's own tf2, so they differ between budgets); the
/// end prints the exponent fitted to the mean times.
fn pso_scaling(c: &mut Criterion, group_name: &str, budgets: &[(usize, RunSettings)]) {
    let scenario = static_scenario();
    let contact = phase1_contact(&scenario);
    let mut group = c.benchmark_group(group_name);
    group.sampling_mode(SamplingMode::Flat);
    for (parameter, run) in budgets {
        let problem = phase2(&scenario, &contact, run.points);
        let pso = run.pso_for_stage(STAGE_PHASE2);
        describe(&format!("{group_name}/{parameter}"), &problem, &pso);
        group.throughput(Throughput::Elements(evaluations(&pso)));
        group.bench_with_input(BenchmarkId::from_parameter(parameter), &problem, |b, p| {
            b.iter(|| on_one_core(|| pso::solve(black_box(p), &pso, &mut nlp::NoObserver).unwrap()))
        });
    }
    group.finish();
    let parameters: Vec<usize> = budgets.iter().map(|b| b.0).collect();
    common::report_growth(group_name, &parameters);
}

/// A phase-2 PSO solve against the number of collocation points D (N = 50,
/// 20 iterations): what grows with D is the dimension (3 controls per
/// vehicle per point, plus tf2) and the interpolation of the controls.
fn bench_points(c: &mut Criterion) {
    let scenario = static_scenario();
    let budgets: Vec<(usize, RunSettings)> = POINTS
        .iter()
        .map(|&d| (d, scaled(&scenario, SCALING_SWARM, SCALING_ITERATIONS, d)))
        .collect();
    pso_scaling(c, "pso_phase2_points", &budgets);
}

/// A phase-2 PSO solve (D = 20) against the swarm size N, at 20 iterations.
fn bench_swarm(c: &mut Criterion) {
    let scenario = static_scenario();
    let d = scenario.collocation.points;
    let budgets: Vec<(usize, RunSettings)> = SIZES
        .iter()
        .map(|&n| (n, scaled(&scenario, n, SCALING_ITERATIONS, d)))
        .collect();
    pso_scaling(c, "pso_phase2_swarm", &budgets);
}

/// A phase-2 PSO solve (D = 20) against the number of iterations, with
/// N = 50 particles.
fn bench_iterations(c: &mut Criterion) {
    let scenario = static_scenario();
    let d = scenario.collocation.points;
    let budgets: Vec<(usize, RunSettings)> = SIZES
        .iter()
        .map(|&n| (n, scaled(&scenario, SCALING_SWARM, n, d)))
        .collect();
    pso_scaling(c, "pso_phase2_iterations", &budgets);
}

/// One scaling group of phase-2 refinements (the default second-order
/// SQP, settings as `harness::refine` builds them), each from the PSO
/// point of its own `(parameter, budget)` (solved in set-up), from the
/// same phase-1 contact; the end prints the fitted exponent.
fn sqp_scaling(c: &mut Criterion, group_name: &str, budgets: &[(usize, RunSettings)]) {
    let scenario = static_scenario();
    let contact = phase1_contact(&scenario);
    let sqp_settings = RefinementStage::Phase2.settings(&scenario);
    let mut group = c.benchmark_group(group_name);
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(2));
    for (parameter, run) in budgets {
        let problem = phase2(&scenario, &contact, run.points);
        let x0 = pso_best(&problem, &run.pso_for_stage(STAGE_PHASE2));
        let out = sqp::solve_lifted(&problem, &x0, &sqp_settings, &mut nlp::NoObserver)
            .expect("sqp solves");
        describe_refinement(&format!("{group_name}/{parameter}"), &out);
        group.bench_with_input(BenchmarkId::from_parameter(parameter), &problem, |b, p| {
            b.iter(|| {
                sqp::solve_lifted(
                    black_box(p),
                    black_box(&x0),
                    &sqp_settings,
                    &mut nlp::NoObserver,
                )
                .unwrap()
            })
        });
    }
    group.finish();
    let parameters: Vec<usize> = budgets.iter().map(|b| b.0).collect();
    common::report_growth(group_name, &parameters);
}

/// A phase-2 refinement against the number of collocation points D, each
/// from a PSO point at the scenario's budget and that D.
fn bench_sqp_points(c: &mut Criterion) {
    let scenario = static_scenario();
    let (n, iterations) = (
        scenario.pso.solver.swarm_size,
        scenario.pso.solver.iterations,
    );
    let budgets: Vec<(usize, RunSettings)> = POINTS
        .iter()
        .map(|&d| (d, scaled(&scenario, n, iterations, d)))
        .collect();
    sqp_scaling(c, "sqp_phase2_points", &budgets);
}

/// A phase-2 refinement (D = 20) against the swarm size N of the PSO that
/// found its start (the scenario's iterations): its cost does not depend
/// on N directly, only through how good a start the swarm hands it.
fn bench_sqp_swarm(c: &mut Criterion) {
    let scenario = static_scenario();
    let (d, iterations) = (scenario.collocation.points, scenario.pso.solver.iterations);
    let budgets: Vec<(usize, RunSettings)> = SIZES
        .iter()
        .map(|&n| (n, scaled(&scenario, n, iterations, d)))
        .collect();
    sqp_scaling(c, "sqp_phase2_swarm", &budgets);
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_pso_solves, bench_sqp, bench_points, bench_swarm, bench_iterations,
        bench_sqp_points, bench_sqp_swarm
}
criterion_main!(benches);
