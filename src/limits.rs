//! Work and memory limits checked before any solve (issue 11): a scenario
//! or command-line setting that would run for hours or exhaust memory is
//! refused up front with the field and the limit, instead of running
//! silently or aborting in an allocation. The checks are estimates, made
//! from the settings alone: sampling steps per simulation, RK4 steps over
//! every evaluation of a run, and the bytes of the swarm, the SQP's dense
//! matrices and the recorded trajectories. `--allow-large` skips them.

use crate::harness::Overrides;
use crate::scenario::Scenario;
use crate::transcription::Sample;

/// The stated limits, per run (one scenario, both methods, one seed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkLimits {
    /// Collocation points per control channel (SPEC: 20).
    pub max_points: usize,
    /// Particles per swarm (SPEC: 100).
    pub max_swarm_size: usize,
    /// Swarm iterations (SPEC: 100).
    pub max_iterations: usize,
    /// Sampling moments of one simulation, horizon / Δt (SPEC: 61–161).
    pub max_steps: f64,
    /// Sub-steps of the between-samples check (default 10).
    pub max_subgrid_steps: usize,
    /// Debris spheres (bundled scenarios: 2).
    pub max_debris: usize,
    /// RK4 steps of one vehicle over a whole run, as estimated (default
    /// settings: about 1.6e8, most of it the SQP's derivatives; the PSO
    /// alone measured about 1.3e8 estimated steps per second on one core,
    /// so the limit is some ten minutes of swarm on one core).
    pub max_work_steps: f64,
    /// Estimated peak memory of a run (bytes).
    pub max_memory_bytes: f64,
    /// Work above which the default command shows a progress bar.
    pub progress_work_steps: f64,
}

/// The limits the command line enforces.
pub const LIMITS: WorkLimits = WorkLimits {
    max_points: 1000,
    max_swarm_size: 100_000,
    max_iterations: 100_000,
    max_steps: 100_000.0,
    max_subgrid_steps: 1000,
    max_debris: 1000,
    max_work_steps: 1e11,
    max_memory_bytes: 4.0 * 1024.0 * 1024.0 * 1024.0,
    progress_work_steps: 1e9,
};

/// What one run (or several, summed) is estimated to cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimate {
    /// RK4 steps of one vehicle, constraint checks included.
    pub work_steps: f64,
    /// PSO evaluations (every stage of both methods).
    pub evaluations: f64,
    /// Peak bytes.
    pub memory_bytes: f64,
}

impl Estimate {
    /// Adds another run's estimate: work and evaluations add up; memory
    /// too, runs of several scenarios going side by side.
    pub fn add(&mut self, other: &Estimate) {
        self.work_steps += other.work_steps;
        self.evaluations += other.evaluations;
        self.memory_bytes += other.memory_bytes;
    }
}

/// A setting beyond a limit: the scenario field (dotted path) it is, the
/// command-line flag that set it (if one did) and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    pub field: String,
    pub flag: Option<&'static str>,
    pub reason: String,
}

/// The settings the estimate is made from: the scenario's, overridden.
struct Sizes {
    points: usize,
    swarm: usize,
    iterations: usize,
}

impl Sizes {
    fn of(s: &Scenario, o: &Overrides) -> Sizes {
        Sizes {
            points: o.points.unwrap_or(s.collocation.points),
            swarm: o.swarm_size.unwrap_or(s.pso.solver.swarm_size),
            iterations: o.iterations.unwrap_or(s.pso.solver.iterations),
        }
    }
}

/// The flag of the command line that overrides `field`, when it did.
fn flag_of(field: &str, o: &Overrides) -> Option<&'static str> {
    match field {
        "collocation.points" if o.points.is_some() => Some("--points"),
        "pso.swarm_size" if o.swarm_size.is_some() => Some("--swarm-size"),
        "pso.iterations" if o.iterations.is_some() => Some("--iterations"),
        _ => None,
    }
}

fn refuse(field: &str, o: &Overrides, reason: String) -> Result<Estimate, Refusal> {
    Err(Refusal {
        field: field.to_string(),
        flag: flag_of(field, o),
        reason: format!("{reason} (pass --allow-large to run it anyway)"),
    })
}

/// Checks one run of `scenario` with `overrides` against `limits`;
/// `with_sqp` counts the refinement's work too. Returns the estimate.
pub fn check(
    scenario: &Scenario,
    overrides: &Overrides,
    with_sqp: bool,
    limits: &WorkLimits,
) -> Result<Estimate, Refusal> {
    let sizes = Sizes::of(scenario, overrides);
    counts(scenario, &sizes, overrides, limits)?;
    steps(scenario, overrides, limits)?;
    let estimate = estimate_sizes(scenario, &sizes, with_sqp);
    if estimate.memory_bytes > limits.max_memory_bytes {
        let field = culprit(scenario, &sizes, false);
        return refuse(
            field,
            overrides,
            format!(
                "a run needs an estimated {:.1} GiB of memory (swarm {} × {} variables, \
                 trajectories of up to {:.0} samples), above the limit of {:.1} GiB",
                estimate.memory_bytes / GIB,
                sizes.swarm,
                6 * sizes.points + 1,
                longest_steps(scenario),
                limits.max_memory_bytes / GIB
            ),
        );
    }
    if estimate.work_steps > limits.max_work_steps {
        let field = culprit(scenario, &sizes, with_sqp);
        return refuse(
            field,
            overrides,
            format!(
                "a run is estimated at {:.2e} RK4 steps (swarm {} × {} iterations × up to \
                 {:.0} steps per evaluation{}), above the limit of {:.0e}",
                estimate.work_steps,
                sizes.swarm,
                sizes.iterations,
                steps_per_evaluation(scenario),
                if with_sqp {
                    ", plus the SQP refinement"
                } else {
                    ""
                },
                limits.max_work_steps
            ),
        );
    }
    Ok(estimate)
}

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// Per-field caps on the sizes.
fn counts(s: &Scenario, z: &Sizes, o: &Overrides, l: &WorkLimits) -> Result<(), Refusal> {
    let caps = [
        (
            "collocation.points",
            z.points,
            l.max_points,
            "collocation points",
        ),
        ("pso.swarm_size", z.swarm, l.max_swarm_size, "particles"),
        (
            "pso.iterations",
            z.iterations,
            l.max_iterations,
            "iterations",
        ),
        (
            "report.subgrid_steps",
            s.report.subgrid_steps,
            l.max_subgrid_steps,
            "sub-steps",
        ),
        ("debris", s.debris.len(), l.max_debris, "debris spheres"),
    ];
    for (field, value, cap, what) in caps {
        if value > cap {
            return refuse(
                field,
                o,
                format!("{value} exceeds the limit of {cap} {what}"),
            )
            .map(|_| ());
        }
    }
    Ok(())
}

/// Sampling moments of every simulated horizon. A horizon that would be
/// within the limit at the SPEC's Δt = 1 s blames `mission.dt_s`.
fn steps(s: &Scenario, o: &Overrides, l: &WorkLimits) -> Result<(), Refusal> {
    let dt = s.mission.dt_s;
    for (field, horizon) in horizons(s) {
        let n = horizon / dt;
        if n <= l.max_steps {
            continue;
        }
        let reason = format!(
            "a horizon of {horizon} s (from {field}) at mission.dt_s = {dt} s is {n:.3e} \
             sampling steps per simulation, above the limit of {:.0}",
            l.max_steps
        );
        let blamed = if horizon <= l.max_steps {
            "mission.dt_s"
        } else {
            field
        };
        return refuse(blamed, o, reason).map(|_| ());
    }
    Ok(())
}

/// Every simulated horizon (s) with the field that sets it (the Kalman
/// measurements span the window and phase 1).
fn horizons(s: &Scenario) -> Vec<(&'static str, f64)> {
    let mut h = vec![
        ("phase1.max_time_s", s.phase1.max_time_s),
        ("phase2.tf_max_s", phase2_horizon(s)),
        ("whole.tf_max_s", whole_horizon(s)),
    ];
    if let Some(k) = &s.target.kalman {
        // Measurements run from -window_s up to the planning time.
        h.push(("target.kalman.window_s", k.window_s + s.phase1.max_time_s));
    }
    h
}

/// The whole method's latest final time: the scenario's, else the derived
/// box's upper end (`transcription::final_time_box`).
fn whole_horizon(s: &Scenario) -> f64 {
    s.whole
        .tf_max_s
        .unwrap_or_else(|| crate::transcription::final_time_box::whole_box(s, &s.true_track()).1)
}

/// Phase 2's latest final time: the scenario's, else an estimate from the
/// whole method's derived box (phase 2's own box depends on where phase 1
/// ends, which is not known before solving).
fn phase2_horizon(s: &Scenario) -> f64 {
    s.phase2.tf_max_s.unwrap_or_else(|| whole_horizon(s))
}

/// Sampling moments of a horizon (its start included).
fn samples(horizon: f64, dt: f64) -> f64 {
    (horizon / dt).ceil() + 1.0
}

/// The longest trajectory (sampling moments) of a run.
fn longest_steps(s: &Scenario) -> f64 {
    let dt = s.mission.dt_s;
    (samples(s.phase1.max_time_s, dt) + samples(phase2_horizon(s), dt))
        .max(samples(whole_horizon(s), dt))
}

/// Cost of one sampling step relative to a bare RK4 step: each debris
/// sphere adds a distance check (about a quarter of a step).
fn step_cost(s: &Scenario) -> f64 {
    1.0 + 0.25 * s.debris.len() as f64
}

/// Vehicle steps of one evaluation of each stage: phase 1 (the UAAV; the
/// AUV is static), phase 2 and the whole mission (both vehicles).
fn stage_steps(s: &Scenario) -> [f64; 3] {
    let dt = s.mission.dt_s;
    [
        samples(s.phase1.max_time_s, dt),
        2.0 * samples(phase2_horizon(s), dt),
        2.0 * samples(whole_horizon(s), dt),
    ]
}

/// Vehicle steps of one evaluation of every stage together.
fn steps_per_evaluation(s: &Scenario) -> f64 {
    stage_steps(s).iter().sum()
}

/// The estimate of one run of `scenario` with `overrides`, whatever the
/// limits (a run allowed with `--allow-large` still shows progress).
pub fn estimate(scenario: &Scenario, overrides: &Overrides, with_sqp: bool) -> Estimate {
    estimate_sizes(scenario, &Sizes::of(scenario, overrides), with_sqp)
}

/// The estimate of one run: both methods, every stage.
fn estimate_sizes(s: &Scenario, z: &Sizes, with_sqp: bool) -> Estimate {
    let evaluations_per_stage = z.swarm as f64 * z.iterations as f64;
    let per_eval = steps_per_evaluation(s) * step_cost(s);
    let census = z.swarm as f64 * per_eval;
    let subgrid = s.report.subgrid_steps as f64 * 2.0 * longest_steps(s);
    let mut work = evaluations_per_stage * per_eval + census + subgrid;
    let dim = 6.0 * z.points as f64 + 1.0;
    if with_sqp {
        // Forward-mode derivatives cost about one simulation per variable.
        let starts = s.sqp.refinement.starts.min(9) as f64;
        let iterations = s.sqp.solver.max_iterations as f64;
        work += iterations * starts * (dim + 1.0) * per_eval;
    }
    let swarm_bytes = 4.0 * 8.0 * z.swarm as f64 * dim + 96.0 * z.swarm as f64;
    let sample_bytes = std::mem::size_of::<Sample>() as f64;
    let trajectory_bytes = 8.0 * sample_bytes * longest_steps(s);
    let sqp_bytes = if with_sqp {
        8.0 * (3.0 * dim * dim + s.sqp.refinement.constraint_rows as f64 * dim)
    } else {
        0.0
    };
    Estimate {
        work_steps: work,
        evaluations: 3.0 * evaluations_per_stage,
        // Both methods run side by side.
        memory_bytes: 2.0 * (swarm_bytes + sqp_bytes) + trajectory_bytes,
    }
}

/// The setting that most exceeds its SPEC value, blamed for an estimate
/// over its limit: the swarm, the iterations, the collocation points or
/// (with the refinement) the SQP's iterations.
fn culprit(s: &Scenario, z: &Sizes, with_sqp: bool) -> &'static str {
    let mut ratios = vec![
        ("pso.swarm_size", z.swarm as f64 / 100.0),
        ("pso.iterations", z.iterations as f64 / 100.0),
        ("collocation.points", z.points as f64 / 20.0),
    ];
    if with_sqp {
        ratios.push((
            "sqp.max_iterations",
            s.sqp.solver.max_iterations as f64 / 200.0,
        ));
    }
    ratios
        .into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or("pso.swarm_size", |r| r.0)
}
