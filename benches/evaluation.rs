//! Cost of the fitness evaluation (SPEC §2, §5): one RK4 step of one
//! vehicle (from its angles, as the first step of a simulation; with the
//! attitude carried from the previous step, as every later step; and the
//! textbook form for reference), one evaluation of each transcription (phase 1, phase 2, the
//! whole method) on the static scenario, one at a time and (phase 2's
//! swarm and the whole method) four at a time,
//! and one swarm iteration of phase 2 (100 evaluations on one core).
//!
//! Decision vectors are drawn uniformly in the bounds with a seeded
//! ChaCha8Rng. Each timed iteration of `phase1_evaluate` and
//! `phase2_evaluate` evaluates a handful of distinct vectors in turn, so
//! that branch prediction does not learn a single path; its throughput is
//! the exact number of RK4 vehicle-steps those evaluations perform
//! (phase 1: the UAAV's steps, the AUV being static; phase 2: both
//! vehicles' steps), so criterion prints vehicle-steps per second. Divide
//! the time per iteration by the vector count for the time per evaluation.
//!
//! The last target, `quiet_core`, prints the same figures as the fastest
//! of many short runs, which a shared machine's other work cannot slow,
//! and the carried-attitude step of four vehicles at once as the swarm's
//! lanes take it (per vehicle-step: the time of the four over four).
//!
//! Run with `cargo bench --bench evaluation`.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput};
use nlp::{Evaluation, Problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uaav_auv_bench::harness::planner_track;
use uaav_auv_bench::harness::row_budget;
use uaav_auv_bench::model::dynamics::textbook_rk4_step;
use uaav_auv_bench::model::{rk4_step, rk4_step_from, Attitude, Control, Lanes, State, LANES};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::Transcription;
use uaav_auv_bench::transcription::{Phase1, Phase2, Whole};

/// Distinct decision vectors per timed iteration of the single-evaluation
/// benches.
const VECTORS: usize = 8;
/// Evaluations in one swarm iteration (SPEC §6: N = 100).
const SWARM: usize = 100;
/// Seed of the decision vectors.
const SEED: u64 = 0x5eed;
/// Draws tried when looking for a phase-1 vector that makes contact.
const CONTACT_TRIES: usize = 1_000_000;

fn static_scenario() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/static.toml");
    Scenario::load(&path).expect("scenarios/static.toml loads")
}

/// One decision vector drawn uniformly in the bounds of `problem`.
fn draw(problem: &impl Problem, rng: &mut ChaCha8Rng) -> Vec<f64> {
    problem
        .lower()
        .iter()
        .zip(problem.upper())
        .map(|(&lo, &hi)| rng.random_range(lo..=hi))
        .collect()
}

fn draws(problem: &impl Problem, rng: &mut ChaCha8Rng, count: usize) -> Vec<Vec<f64>> {
    (0..count).map(|_| draw(problem, rng)).collect()
}

/// RK4 vehicle-steps of one phase-1 evaluation: the UAAV's only.
fn phase1_steps(phase1: &Phase1, x: &[f64]) -> u64 {
    (phase1.record(x).1.samples.len() - 1) as u64
}

/// RK4 vehicle-steps of one phase-2 evaluation: both vehicles'.
fn phase2_steps(phase2: &Phase2, x: &[f64]) -> u64 {
    2 * (phase2.record(x).1.samples.len() - 1) as u64
}

/// Phase 2 from the end of a phase 1 that made contact, built as the
/// two-phase harness builds it (`harness::two_phase`). The phase-1 vector
/// is the first seeded uniform draw that makes contact (about 1 in 1000).
fn phase2_from_contact(scenario: &Scenario, phase1: &Phase1) -> Phase2 {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ 1);
    for _ in 0..CONTACT_TRIES {
        let x = draw(phase1, &mut rng);
        let (end, recorder) = phase1.record(&x);
        let Some(tf1) = end.contact_time else {
            continue;
        };
        let last = recorder
            .samples
            .last()
            .expect("a simulation records at least its start");
        let start = (last.uaav, phase1.auv_start());
        let track = planner_track(scenario, tf1).track;
        return Phase2::new(scenario, scenario.collocation.points, start, tf1, track)
            .with_rows(row_budget(scenario));
    }
    panic!("no phase-1 contact in {CONTACT_TRIES} seeded draws");
}

/// A UAAV in the air at its start, turning and accelerating: the state
/// and control of the single-step benches.
fn sample_vehicle() -> (State<f64>, Control<f64>) {
    let s = State {
        position: [-2000.0, 500.0, -200.0],
        speed: 100.0,
        theta: 0.3,
        phi: -1.2,
    };
    let u = Control {
        q: 0.07,
        r: -0.15,
        a: 4.0,
    };
    (s, u)
}

fn bench_rk4(c: &mut Criterion) {
    let (s, u) = sample_vehicle();
    let attitude = Attitude::of(&s);
    let mut group = c.benchmark_group("rk4_step");
    group.throughput(Throughput::Elements(1));
    group.bench_function("one vehicle", |b| {
        b.iter(|| rk4_step(black_box(&s), black_box(&u), black_box(1.0)))
    });
    group.bench_function("carried attitude", |b| {
        b.iter(|| {
            rk4_step_from(
                black_box(&s),
                black_box(&attitude),
                black_box(&u),
                black_box(1.0),
            )
        })
    });
    group.bench_function("textbook", |b| {
        b.iter(|| textbook_rk4_step(black_box(&s), black_box(&u), black_box(1.0)))
    });
    group.finish();
}

fn bench_phase1(c: &mut Criterion) {
    let scenario = static_scenario();
    let phase1 = Phase1::new(&scenario, scenario.collocation.points);
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let xs = draws(&phase1, &mut rng, VECTORS);
    let steps: Vec<u64> = xs.iter().map(|x| phase1_steps(&phase1, x)).collect();
    eprintln!("phase1_evaluate: UAAV RK4 steps per vector {steps:?}");
    let mut group = c.benchmark_group("phase1_evaluate");
    group.throughput(Throughput::Elements(steps.iter().sum()));
    group.bench_function(format!("{VECTORS} vectors"), |b| {
        b.iter(|| {
            for x in &xs {
                black_box(phase1.evaluate(black_box(x)));
            }
        })
    });
    group.finish();
}

fn bench_phase2(c: &mut Criterion) {
    let scenario = static_scenario();
    let phase1 = Phase1::new(&scenario, scenario.collocation.points);
    let phase2 = phase2_from_contact(&scenario, &phase1);
    let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ 2);
    let xs = draws(&phase2, &mut rng, VECTORS);
    let steps: Vec<u64> = xs.iter().map(|x| phase2_steps(&phase2, x)).collect();
    eprintln!(
        "phase2_evaluate: start time {} s; vehicle RK4 steps per vector {steps:?}",
        phase2.start_time()
    );
    let mut group = c.benchmark_group("phase2_evaluate");
    group.throughput(Throughput::Elements(steps.iter().sum()));
    group.bench_function(format!("{VECTORS} vectors"), |b| {
        b.iter(|| {
            for x in &xs {
                black_box(phase2.evaluate(black_box(x)));
            }
        })
    });
    group.finish();

    let swarm = draws(&phase2, &mut rng, SWARM);
    let total: u64 = swarm.iter().map(|x| phase2_steps(&phase2, x)).sum();
    eprintln!(
        "phase2_evaluate_swarm: {SWARM} vectors, {total} vehicle RK4 steps, {:.1} per evaluation",
        total as f64 / SWARM as f64
    );
    let mut group = c.benchmark_group("phase2_evaluate_swarm");
    group.throughput(Throughput::Elements(total));
    group.bench_function(format!("{SWARM} evaluations"), |b| {
        b.iter(|| {
            for x in &swarm {
                black_box(phase2.evaluate(black_box(x)));
            }
        })
    });
    bench_together(&mut group, format!("{SWARM} evaluations"), &phase2, &swarm);
    group.finish();
}

/// `"{label}, four at a time"` in `group`: `problem.evaluate_many` over
/// `points`, with unlimited budgets.
fn bench_together(
    group: &mut BenchmarkGroup<'_, WallTime>,
    label: String,
    problem: &impl Problem,
    points: &[Vec<f64>],
) {
    let (flat, budgets) = flattened(points);
    let unset = Evaluation {
        objective: 0.0,
        violation: 0.0,
    };
    let mut out = vec![unset; points.len()];
    group.bench_function(format!("{label}, four at a time"), |b| {
        b.iter(|| problem.evaluate_many(black_box(&flat), &budgets, black_box(&mut out)))
    });
}

/// The fastest of `repetitions` passes of `problem.evaluate_many` over
/// `points`, with unlimited budgets (s).
fn fastest_together(problem: &impl Problem, points: &[Vec<f64>], repetitions: usize) -> f64 {
    let (flat, budgets) = flattened(points);
    let unset = Evaluation {
        objective: 0.0,
        violation: 0.0,
    };
    let mut out = vec![unset; points.len()];
    fastest(repetitions, || {
        problem.evaluate_many(black_box(&flat), &budgets, black_box(&mut out));
    })
}

/// The points one after another, and an unlimited budget for each
/// (`Problem::evaluate_many`'s arguments).
fn flattened(points: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    (points.concat(), vec![f64::INFINITY; points.len()])
}

/// RK4 vehicle-steps of one whole-method evaluation: the UAAV's every
/// step, the AUV's from the contact moment on.
fn whole_steps(whole: &Whole, x: &[f64]) -> u64 {
    let (end, recorder) = whole.record(x);
    let samples = &recorder.samples;
    let uaav = samples.len() - 1;
    let auv = end
        .contact_time
        .map_or(0, |tc| samples.iter().filter(|s| s.t >= tc).count() - 1);
    (uaav + auv) as u64
}

fn bench_whole(c: &mut Criterion) {
    let scenario = static_scenario();
    let whole = Whole::new(
        &scenario,
        scenario.collocation.points,
        planner_track(&scenario, 0.0).track,
    )
    .with_rows(row_budget(&scenario));
    let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ 3);
    let xs = draws(&whole, &mut rng, VECTORS);
    let steps: Vec<u64> = xs.iter().map(|x| whole_steps(&whole, x)).collect();
    eprintln!("whole_evaluate: vehicle RK4 steps per vector {steps:?}");
    let mut group = c.benchmark_group("whole_evaluate");
    group.throughput(Throughput::Elements(steps.iter().sum()));
    group.bench_function(format!("{VECTORS} vectors"), |b| {
        b.iter(|| {
            for x in &xs {
                black_box(whole.evaluate(black_box(x)));
            }
        })
    });
    bench_together(&mut group, format!("{VECTORS} vectors"), &whole, &xs);
    group.finish();
}

/// The fastest of `repetitions` timed runs of `f` (s). On a machine shared
/// with other work, a run short enough to fit in one time slice is either
/// undisturbed or slower, so the fastest is the quiet-core time.
fn fastest(repetitions: usize, mut f: impl FnMut()) -> f64 {
    (0..repetitions)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Quiet-core figures beside criterion's means: each measure is the
/// fastest of 2000 runs of about 10–100 µs (see [`fastest`]), printed per
/// RK4 step and in M vehicle-steps/s.
fn quiet_core(_c: &mut Criterion) {
    const REPETITIONS: usize = 2000;
    const STEPS: usize = 1000;
    let (s, u) = sample_vehicle();
    let attitude = Attitude::of(&s);
    let per_step = |t: f64| 1e9 * t / STEPS as f64;
    let first = fastest(REPETITIONS, || {
        for _ in 0..STEPS {
            black_box(rk4_step(black_box(&s), black_box(&u), black_box(1.0)));
        }
    });
    let carried = fastest(REPETITIONS, || {
        for _ in 0..STEPS {
            black_box(rk4_step_from(
                black_box(&s),
                black_box(&attitude),
                black_box(&u),
                black_box(1.0),
            ));
        }
    });
    let textbook = fastest(REPETITIONS, || {
        for _ in 0..STEPS {
            black_box(textbook_rk4_step(
                black_box(&s),
                black_box(&u),
                black_box(1.0),
            ));
        }
    });
    let lanes = fastest(REPETITIONS, || lane_steps(&s, &u, STEPS));
    eprintln!(
        "quiet core: RK4 step {:.1} ns (from the angles), {:.1} ns (carried attitude), \
         {:.1} ns (textbook); {LANES} vehicles at once as the swarm steps them: \
         {:.1} ns per vehicle-step ({:.1} ns per step of the {LANES})",
        per_step(first),
        per_step(carried),
        per_step(textbook),
        per_step(lanes) / LANES as f64,
        per_step(lanes)
    );

    let scenario = static_scenario();
    let phase1 = Phase1::new(&scenario, scenario.collocation.points);
    let phase2 = phase2_from_contact(&scenario, &phase1);
    let whole = Whole::new(
        &scenario,
        scenario.collocation.points,
        planner_track(&scenario, 0.0).track,
    )
    .with_rows(row_budget(&scenario));
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let xs1 = draws(&phase1, &mut rng, VECTORS);
    let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ 2);
    let xs2 = draws(&phase2, &mut rng, VECTORS);
    let swarm = draws(&phase2, &mut rng, SWARM);
    let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ 3);
    let xs3 = draws(&whole, &mut rng, VECTORS);
    let rate = |steps: u64, t: f64| steps as f64 / t / 1e6;
    let report = |label: &str, steps: u64, t: f64| {
        eprintln!(
            "quiet core: {label}: {:.1} M vehicle-steps/s ({:.1} us per pass)",
            rate(steps, t),
            1e6 * t
        )
    };
    let steps1: u64 = xs1.iter().map(|x| phase1_steps(&phase1, x)).sum();
    let t = fastest(REPETITIONS, || {
        xs1.iter().for_each(|x| {
            black_box(phase1.evaluate(black_box(x)));
        })
    });
    report("phase1_evaluate", steps1, t);
    let t = fastest_together(&phase1, &xs1, REPETITIONS);
    report("phase1_evaluate, four at a time", steps1, t);
    let steps2: u64 = xs2.iter().map(|x| phase2_steps(&phase2, x)).sum();
    let t = fastest(REPETITIONS, || {
        xs2.iter().for_each(|x| {
            black_box(phase2.evaluate(black_box(x)));
        })
    });
    report("phase2_evaluate", steps2, t);
    let t = fastest_together(&phase2, &xs2, REPETITIONS);
    report("phase2_evaluate, four at a time", steps2, t);
    let steps_swarm: u64 = swarm.iter().map(|x| phase2_steps(&phase2, x)).sum();
    let t = fastest(REPETITIONS / 10, || {
        swarm.iter().for_each(|x| {
            black_box(phase2.evaluate(black_box(x)));
        })
    });
    report("phase2_evaluate_swarm", steps_swarm, t);
    let t = fastest_together(&phase2, &swarm, REPETITIONS / 10);
    report("phase2_evaluate_swarm, four at a time", steps_swarm, t);
    let steps3: u64 = xs3.iter().map(|x| whole_steps(&whole, x)).sum();
    let t = fastest(REPETITIONS, || {
        xs3.iter().for_each(|x| {
            black_box(whole.evaluate(black_box(x)));
        })
    });
    report("whole_evaluate", steps3, t);
    let t = fastest_together(&whole, &xs3, REPETITIONS);
    report("whole_evaluate, four at a time", steps3, t);
}

/// `steps` carried-attitude RK4 steps of [`LANES`] copies of `(s, u)` at
/// once, compiled as the swarm's lanes are: for AVX2 where the processor
/// has it (`transcription::lanes`), portable otherwise.
fn lane_steps(s: &State<f64>, u: &Control<f64>, steps: usize) {
    let s = s.lift::<Lanes>();
    let attitude = Attitude::of(&s);
    let u = Control {
        q: Lanes::splat(u.q),
        r: Lanes::splat(u.r),
        a: Lanes::splat(u.a),
    };
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { lane_steps_avx2(&s, &attitude, &u, steps) };
    }
    lane_steps_body(&s, &attitude, &u, steps)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lane_steps_avx2(s: &State<Lanes>, a: &Attitude<Lanes>, u: &Control<Lanes>, steps: usize) {
    lane_steps_body(s, a, u, steps)
}

#[inline(always)]
fn lane_steps_body(s: &State<Lanes>, a: &Attitude<Lanes>, u: &Control<Lanes>, steps: usize) {
    for _ in 0..steps {
        black_box(rk4_step_from(
            black_box(s),
            black_box(a),
            black_box(u),
            black_box(Lanes::splat(1.0)),
        ));
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_rk4, bench_phase1, bench_phase2, bench_whole, quiet_core
}
criterion_main!(benches);
