//! Re-simulates the trajectory CSVs of real (small) solves the way an
//! outside reviewer would, independently of the crate's model code: Eq. 1
//! and a textbook RK4 are re-implemented here, the control of each CSV row
//! is held over the interval to the next row's time (the CSV's own times),
//! and Eqs. 2–14 are re-checked on plain values (SPEC §2–4).
//!
//! Nothing in `uaav_auv_bench::model` or `uaav_auv_bench::transcription` is
//! called: the crate is used only to load scenarios, run the harness and
//! write the CSV, and the scenario is read as plain numbers.
//!
//! Checks, per run (every bundled scenario × a few seeds × both methods,
//! for `pso` and refined `pso+sqp` runs, and closed loops of both):
//! 1. re-simulating each vehicle of each phase from its first row with the
//!    rows' controls reproduces every following row's state (1e-9; the
//!    worst seen is about 5e-12);
//! 2. phase 2 starts exactly where phase 1 ended; the AUV is static in
//!    phase 1 and, in the whole method, up to the contact moment tf1;
//! 3. J2 recomputed against the TRUE target equals `outcome.j2` (1e-6);
//! 4. the record says feasible iff the independent checks of Eqs. 2–14
//!    find no violation (tolerance 1e-9);
//! 5. one row per sampling moment, Δt apart except a shorter final
//!    interval, the final time being `outcome.strike_time`; a refined run
//!    ends phase 1 on its continuous tf1, and its whole mission has one
//!    more row, at its continuous contact time, where Eq. 7 is checked.

// `!(x <= tol)` is deliberate throughout: a NaN counts as a violation.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::support::{bundled, scenario_files};
use std::f64::consts::PI;
use std::fmt::Write as _;
use uaav_auv_bench::harness::{
    refine_two_phase, refine_whole, run_two_phase, run_whole, MissionOutcome, Overrides, RunRecord,
    RunSettings, Solver,
};
// `Family` only names the record's verdict families; nothing of the model
// is called to simulate or to check.
use uaav_auv_bench::model::Family;
use uaav_auv_bench::report::trajectory_csv;
use uaav_auv_bench::scenario::Scenario;

/// Small but real solves, following the whole swarm's best (the bundled
/// rings need about 70 iterations to spread theirs, README).
const SWARM: usize = 30;
const ITERATIONS: usize = 30;
const SEEDS: std::ops::Range<u64> = 0..10;

/// J2 and terminal-state agreement (m, m/s, rad).
const STATE_TOL: f64 = 1e-6;
/// One re-simulated RK4 step against the next row (m, m/s, rad): issue
/// 12's bound for the carried-attitude integrator against textbook RK4.
const RESIM_TOL: f64 = 1e-9;
/// A constraint is violated when its signed value exceeds this.
const CONSTRAINT_TOL: f64 = 1e-9;
/// Sampling times agree to this (s).
const TIME_TOL: f64 = 1e-9;

// ---------------------------------------------------------------------------
// Eq. 1 and RK4, re-implemented.

/// `[x, y, z, V, θ, φ]`.
type St = [f64; 6];
/// `[q, r, a]`.
type Ctl = [f64; 3];

const STATE_NAMES: [&str; 6] = ["x", "y", "z", "V", "theta", "phi"];

/// Eq. 1: ẋ = V cosθ cosφ, ẏ = V cosθ sinφ, ż = V sinθ, V̇ = a, θ̇ = q, φ̇ = r.
fn rhs(s: &St, u: &Ctl) -> St {
    let [_, _, _, v, theta, phi] = *s;
    let [q, r, a] = *u;
    [
        v * theta.cos() * phi.cos(),
        v * theta.cos() * phi.sin(),
        v * theta.sin(),
        a,
        q,
        r,
    ]
}

fn axpy(s: &St, h: f64, k: &St) -> St {
    std::array::from_fn(|i| s[i] + h * k[i])
}

/// Classical RK4, four full right-hand-side evaluations, control held.
fn rk4(s: &St, u: &Ctl, h: f64) -> St {
    let k1 = rhs(s, u);
    let k2 = rhs(&axpy(s, 0.5 * h, &k1), u);
    let k3 = rhs(&axpy(s, 0.5 * h, &k2), u);
    let k4 = rhs(&axpy(s, h, &k3), u);
    std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

fn dist(a: &St, b: &St) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn dist_to(a: &St, p: [f64; 3]) -> f64 {
    ((a[0] - p[0]).powi(2) + (a[1] - p[1]).powi(2) + (a[2] - p[2]).powi(2)).sqrt()
}

/// Wraps to (−π, π].
fn wrap(angle: f64) -> f64 {
    let w = angle.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

// ---------------------------------------------------------------------------
// The CSV, parsed.

#[derive(Clone, Debug)]
struct Row {
    t: f64,
    s: St,
    u: Ctl,
}

/// One phase of the CSV: the label and both vehicles' rows, in file order.
#[derive(Clone, Debug, Default)]
struct Phase {
    label: String,
    uaav: Vec<Row>,
    auv: Vec<Row>,
}

fn parse_csv(bytes: &[u8]) -> Result<Vec<Phase>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(bytes);
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| format!("csv header: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    let expected = [
        "phase", "vehicle", "t", "x", "y", "z", "V", "theta", "phi", "q", "r", "a",
    ];
    if header != expected {
        return Err(format!("csv header {header:?}, expected {expected:?}"));
    }
    let mut phases: Vec<Phase> = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| format!("csv row {line}: {e}"))?;
        if record.len() != 12 {
            return Err(format!("csv row {line}: {} fields", record.len()));
        }
        let num = |i: usize| -> Result<f64, String> {
            record[i]
                .parse::<f64>()
                .map_err(|e| format!("csv row {line}, column {}: {e}", expected[i]))
        };
        let row = Row {
            t: num(2)?,
            s: [num(3)?, num(4)?, num(5)?, num(6)?, num(7)?, num(8)?],
            u: [num(9)?, num(10)?, num(11)?],
        };
        let label = &record[0];
        if phases.last().map(|p| p.label.as_str()) != Some(label) {
            if phases.iter().any(|p| p.label == label) {
                return Err(format!("csv row {line}: phase {label} is not contiguous"));
            }
            phases.push(Phase {
                label: label.to_string(),
                ..Phase::default()
            });
        }
        let phase = phases.last_mut().expect("just pushed");
        match &record[1] {
            "UAAV" => phase.uaav.push(row),
            "AUV" => phase.auv.push(row),
            other => return Err(format!("csv row {line}: vehicle {other:?}")),
        }
    }
    Ok(phases)
}

// ---------------------------------------------------------------------------
// Independent constraint checks.

/// Worst signed value (≤ 0 satisfied) per equation, with where it was.
#[derive(Default)]
struct Worst {
    entries: Vec<(&'static str, f64, String)>,
}

impl Worst {
    fn record(&mut self, eq: &'static str, value: f64, at: impl FnOnce() -> String) {
        match self.entries.iter_mut().find(|e| e.0 == eq) {
            Some(e) => {
                if value > e.1 || value.is_nan() {
                    *e = (eq, value, at());
                }
            }
            None => self.entries.push((eq, value, at())),
        }
    }
    fn violated(&self) -> Vec<String> {
        self.entries
            .iter()
            .filter(|e| !(e.1 <= CONSTRAINT_TOL))
            .map(|e| format!("{} by {:.3e} at {}", e.0, e.1, e.2))
            .collect()
    }
    /// Worst value over the entries of one of the record's constraint
    /// families (by the family's CSV name), `None` if none applied.
    fn family(&self, family: &str) -> Option<f64> {
        self.entries
            .iter()
            .filter(|e| family_of(e.0) == Some(family))
            .map(|e| e.1)
            .reduce(|a, b| if b > a || b.is_nan() { b } else { a })
    }
    fn max(&self) -> f64 {
        self.entries
            .iter()
            .fold(f64::NEG_INFINITY, |m, e| m.max(e.1))
    }
}

/// The record's family (its `Family::name()`) that an equation checked
/// here belongs to.
fn family_of(eq: &str) -> Option<&'static str> {
    let map = [
        ("Eq. 2-3 ", "control_uaav"),
        ("Eq. 4 ", "control_auv"),
        ("Eq. 5 ", "speed_uaav"),
        ("Eq. 6 ", "surface_speed"),
        ("Eq. 7 ", "contact"),
        ("Eq. 9 ", "submerged"),
        ("Eq. 10 ", "speed_auv"),
        ("Eq. 11 ", "debris"),
        ("Eq. 12 ", "seabed"),
        ("Eq. 13 ", "separation"),
        ("Eq. 14 ", "strike_angle"),
    ];
    map.iter().find(|m| eq.starts_with(m.0)).map(|m| m.1)
}

/// `|c| ≤ max` for each channel, as the largest excess.
fn control_excess(u: &Ctl, q_max: f64, r_max: f64, a_max: f64) -> f64 {
    (u[0].abs() - q_max)
        .max(u[1].abs() - r_max)
        .max(u[2].abs() - a_max)
}

/// `0 ≤ V ≤ v_max`.
fn speed_excess(v: f64, v_max: f64) -> f64 {
    (-v).max(v - v_max)
}

/// Eq. 7 as a signed value: `z_U ≥ margin` and `‖p_U − p_A‖ ≤ d_com`.
fn contact_value(sc: &Scenario, u: &St, a: &St) -> f64 {
    (sc.mission.strict_margin_m - u[2]).max(dist(u, a) - sc.strike.d_com_m)
}

/// Eqs. 11 (under water, z ≥ 0) and 12 for one vehicle at one row.
fn environment(sc: &Scenario, w: &mut Worst, s: &St, at: &dyn Fn() -> String) {
    if s[2] >= 0.0 {
        for sphere in &sc.debris {
            let d = dist_to(s, sphere.center);
            w.record("Eq. 11 (debris)", sphere.radius_m - d, at);
        }
    }
    let b = &sc.seabed;
    let floor = b.depth_m + b.slope_x * s[0] + b.slope_y * s[1];
    w.record("Eq. 12 (seabed)", s[2] - (floor - b.clearance_m), at);
}

/// Everything the independent checks conclude about one run.
struct Verdict {
    worst: Worst,
    /// The contact moment found here (first row at which Eq. 7 holds, or
    /// the row at the given contact time).
    contact: Option<f64>,
}

/// The independent verdict of `phases`. Eq. 7 binds at `contact_at` when
/// given (a refined run's continuous contact time: that row must exist),
/// otherwise at the first row at which it holds (SPEC §4).
fn check_constraints(
    sc: &Scenario,
    phases: &[Phase],
    whole: bool,
    contact_at: Option<f64>,
) -> Verdict {
    let mut w = Worst::default();
    let margin = sc.mission.strict_margin_m;
    let (air, water, auv) = (&sc.uaav.air, &sc.uaav.water, &sc.auv.limits);
    let (v_cri, z_cri) = (sc.uaav.v_cri_mps, sc.uaav.z_cri_m);
    let mut contact: Option<f64> = None;
    let mut complete = true;

    for ph in phases {
        let n = ph.uaav.len().min(ph.auv.len());
        // Eq. 7: the contact moment, first sampling moment at which it holds.
        let pair_from = if ph.label == "2" {
            Some(0)
        } else {
            let first = match contact_at {
                Some(tc) => (0..n).find(|&k| ph.uaav[k].t == tc),
                None => (0..n).find(|&k| contact_value(sc, &ph.uaav[k].s, &ph.auv[k].s) <= 0.0),
            };
            match first {
                Some(k) => {
                    let v = contact_value(sc, &ph.uaav[k].s, &ph.auv[k].s);
                    w.record("Eq. 7 (contact)", v, || {
                        format!("{} t={}", ph.label, ph.uaav[k].t)
                    });
                    contact = Some(ph.uaav[k].t);
                }
                None => {
                    let miss = (0..n)
                        .map(|k| contact_value(sc, &ph.uaav[k].s, &ph.auv[k].s))
                        .fold(f64::INFINITY, f64::min);
                    w.record("Eq. 7 (contact)", miss, || format!("{}: never", ph.label));
                    complete = false;
                }
            }
            if whole {
                first
            } else {
                None
            }
        };
        for k in 0..n {
            let (ru, ra) = (&ph.uaav[k], &ph.auv[k]);
            let at = || format!("{} t={}", ph.label, ru.t);
            let applied = k + 1 < n; // the last row's control is not applied
            let in_air = ru.s[2] < 0.0;
            let lim = if in_air { air } else { water };
            if applied {
                w.record(
                    "Eq. 2-3 (UAAV controls)",
                    control_excess(&ru.u, lim.q_max, lim.r_max, lim.a_max),
                    at,
                );
                w.record(
                    "Eq. 4 (AUV controls)",
                    control_excess(&ra.u, auv.q_max, auv.r_max, auv.a_max),
                    at,
                );
            }
            w.record("Eq. 5 (UAAV speed)", speed_excess(ru.s[3], lim.v_max), at);
            if ru.s[2].abs() <= z_cri {
                w.record("Eq. 6 (surface speed)", ru.s[3] - v_cri, at);
            }
            w.record("Eq. 10 (AUV speed)", speed_excess(ra.s[3], auv.v_max), at);
            environment(sc, &mut w, &ru.s, &|| {
                format!("{} t={} UAAV", ph.label, ru.t)
            });
            environment(sc, &mut w, &ra.s, &|| {
                format!("{} t={} AUV", ph.label, ru.t)
            });
            if pair_from.is_some_and(|from| k >= from) {
                w.record("Eq. 9 (UAAV submerged)", margin - ru.s[2], at);
                w.record("Eq. 9 (AUV submerged)", margin - ra.s[2], at);
                w.record(
                    "Eq. 13 (separation)",
                    sc.strike.d_safe_m - dist(&ru.s, &ra.s),
                    at,
                );
            }
            // Eq. 6, crossing rule: a segment reaching the band |z| ≤ z_cri
            // (one end inside, or the ends on opposite sides) binds both ends.
            if applied {
                let next = &ph.uaav[k + 1];
                let (lo, hi) = (ru.s[2].min(next.s[2]), ru.s[2].max(next.s[2]));
                if lo <= z_cri && hi >= -z_cri {
                    let excess = (ru.s[3] - v_cri).max(next.s[3] - v_cri);
                    w.record("Eq. 6 (surface speed, crossing rule)", excess, || {
                        format!("{} t={}..{}", ph.label, ru.t, next.t)
                    });
                }
            }
        }
    }

    // Eq. 14 at the strike: the last row of phase 2 (or of the whole mission).
    let strike_phase = phases.iter().find(|p| p.label == "2" || p.label == "whole");
    match strike_phase {
        Some(ph) if !ph.uaav.is_empty() && !ph.auv.is_empty() => {
            let (u, a) = (&ph.uaav.last().unwrap().s, &ph.auv.last().unwrap().s);
            let d_theta = wrap(u[4] - a[4]).abs();
            let d_phi = wrap(u[5] - a[5]).abs();
            let theta_min = sc.strike.theta_min_deg.to_radians();
            let phi_min = sc.strike.phi_min_deg.to_radians();
            let value = (theta_min - d_theta).min(phi_min - d_phi);
            w.record("Eq. 14 (strike angles)", value, || "strike".into());
        }
        _ => complete = false,
    }
    if !whole && !phases.iter().any(|p| p.label == "2") {
        complete = false;
    }
    if !complete {
        w.record("mission incomplete (no contact or no phase 2)", 1.0, || {
            "end".into()
        });
    }
    Verdict { worst: w, contact }
}

// ---------------------------------------------------------------------------
// The per-run checks.

struct RunSummary {
    feasible_record: bool,
    feasible_independent: bool,
    findings: Vec<String>,
    summary: String,
}

fn state_close(a: &St, b: &St, tol: f64) -> Option<(usize, f64)> {
    let (i, d) = (0..6)
        .map(|i| (i, (a[i] - b[i]).abs()))
        .fold(
            (0, 0.0),
            |m, x| if x.1 > m.1 || x.1.is_nan() { x } else { m },
        );
    (!(d <= tol)).then_some((i, d))
}

fn start_state(start: &uaav_auv_bench::scenario::Start) -> St {
    [
        start.position_m[0],
        start.position_m[1],
        start.position_m[2],
        start.speed_mps,
        start.theta_rad,
        start.phi_rad,
    ]
}

fn run_name(sc: &Scenario, record: &RunRecord, whole: bool) -> String {
    format!(
        "{} {} seed {}",
        sc.name,
        if whole { "whole" } else { "two-phase" },
        record.seed
    )
}

/// Every check of one run, on its trajectory CSV.
fn check_run(sc: &Scenario, record: &RunRecord, whole: bool) -> RunSummary {
    let bytes = trajectory_csv(record).expect("trajectory CSV");
    match parse_csv(&bytes) {
        Ok(phases) => check_phases(sc, record, whole, &phases),
        Err(e) => RunSummary {
            feasible_record: record.outcome.feasible,
            feasible_independent: false,
            findings: vec![format!("[{}] {e}", run_name(sc, record, whole))],
            summary: run_name(sc, record, whole),
        },
    }
}

/// The findings of one run, each prefixed with the run's name.
struct Findings {
    name: String,
    list: Vec<String>,
}

impl Findings {
    fn fail(&mut self, finding: String) {
        self.list.push(format!("[{}] {finding}", self.name));
    }
}

/// One run as the checks see it: the scenario, the record and its
/// trajectory CSV, parsed (at least one phase).
struct Run<'a> {
    sc: &'a Scenario,
    record: &'a RunRecord,
    whole: bool,
    phases: &'a [Phase],
}

impl Run<'_> {
    /// A run refined by the SQP: its contact time is continuous (phase 1
    /// ends off the Δt grid; the whole method gains a row at the contact).
    fn refined(&self) -> bool {
        matches!(
            self.record.solver,
            Solver::PsoSqp | Solver::PsoSqpSubgrid | Solver::PsoSqpClosedLoop
        )
    }
    /// The contact time Eq. 7 is checked at: the record's, for a refined run.
    fn contact_at(&self) -> Option<f64> {
        self.refined().then_some(self.out().tf1).flatten()
    }
    fn out(&self) -> &MissionOutcome {
        &self.record.outcome
    }
    fn phase(&self, label: &str) -> Option<&Phase> {
        self.phases.iter().find(|p| p.label == label)
    }
    /// The phase that ends at the strike: phase 2, or the whole mission.
    fn strike_phase(&self) -> Option<&Phase> {
        self.phases
            .iter()
            .find(|p| p.label == "2" || p.label == "whole")
    }
    fn labels(&self) -> Vec<&str> {
        self.phases.iter().map(|p| p.label.as_str()).collect()
    }
    /// The AUV's start state, as the scenario gives it.
    fn auv_start(&self) -> St {
        start_state(&self.sc.auv.start)
    }
}

/// Every check of one run, on its parsed trajectory.
fn check_phases(sc: &Scenario, record: &RunRecord, whole: bool, phases: &[Phase]) -> RunSummary {
    let mut f = Findings {
        name: run_name(sc, record, whole),
        list: Vec::new(),
    };
    if phases.is_empty() {
        f.fail("no rows".into());
        return RunSummary {
            feasible_record: record.outcome.feasible,
            feasible_independent: false,
            findings: f.list,
            summary: f.name,
        };
    }
    let run = Run {
        sc,
        record,
        whole,
        phases,
    };
    check_labels(&run, &mut f);
    check_sampling_times(&run, &mut f);
    check_start_states(&run, &mut f);
    let worst_resim = check_resimulation(&run, &mut f);
    check_continuity(&run, &mut f);
    let verdict = check_constraint_verdict(&run, &mut f);
    check_families(&run, &verdict.worst, &mut f);
    check_terminal_states(&run, &mut f);
    check_hit_and_gap(&run, &mut f);
    check_j2(&run, &mut f);

    let out = run.out();
    let violated = verdict.worst.violated();
    let feasible_independent = violated.is_empty();
    let mut summary = String::new();
    let _ = write!(
        summary,
        "{}: rows {}, feasible record={} independent={}, tf1={:?}, strike={:?}, \
         J2={:?}, worst re-simulation error {worst_resim:.2e}",
        f.name,
        phases.iter().map(|p| p.uaav.len()).sum::<usize>(),
        out.feasible,
        feasible_independent,
        out.tf1,
        out.strike_time,
        out.j2
    );
    if !feasible_independent {
        let _ = write!(summary, "; violated: {}", violated.join("; "));
    }
    RunSummary {
        feasible_record: out.feasible,
        feasible_independent,
        findings: f.list,
        summary,
    }
}

/// The phases are `1` or `1, 2` (two-phase) or `whole`.
fn check_labels(run: &Run, f: &mut Findings) {
    let labels = run.labels();
    let expected: &[&[&str]] = if run.whole {
        &[&["whole"]]
    } else {
        &[&["1"], &["1", "2"]]
    };
    if !expected.contains(&labels.as_slice()) {
        f.fail(format!("phase labels {labels:?}"));
    }
}

/// Check 5, times: paired rows, Δt apart, a shorter final interval only; the
/// mission starts at t = 0 and ends at `outcome.strike_time`.
fn check_sampling_times(run: &Run, f: &mut Findings) {
    let dt = run.sc.mission.dt_s;
    for ph in run.phases {
        if ph.uaav.len() != ph.auv.len() || ph.uaav.is_empty() {
            f.fail(format!(
                "phase {}: {} UAAV rows, {} AUV rows",
                ph.label,
                ph.uaav.len(),
                ph.auv.len()
            ));
            continue;
        }
        for (k, (ru, ra)) in ph.uaav.iter().zip(&ph.auv).enumerate() {
            if ru.t != ra.t {
                f.fail(format!(
                    "phase {} row {k}: UAAV t={} AUV t={}",
                    ph.label, ru.t, ra.t
                ));
            }
        }
        // A refined whole run's row at its contact time lies between two
        // grid moments; the grid is checked without it.
        let contact = run.contact_at().filter(|_| ph.label == "whole");
        let times: Vec<f64> = ph
            .uaav
            .iter()
            .map(|r| r.t)
            .enumerate()
            .filter(|&(k, t)| !(Some(t) == contact && k > 0 && k + 1 < ph.uaav.len()))
            .map(|(_, t)| t)
            .collect();
        let n = times.len();
        let short_last = ph.label != "1" || run.refined();
        for k in 1..n {
            let h = times[k] - times[k - 1];
            let last = k + 1 == n;
            let ok = if last && short_last {
                h > 0.0 && h <= dt + TIME_TOL
            } else {
                (h - dt).abs() <= TIME_TOL
            };
            if !ok {
                f.fail(format!(
                    "phase {}: interval {} -> {} is {h} s (Δt = {dt})",
                    ph.label,
                    times[k - 1],
                    times[k]
                ));
            }
        }
    }
    let first_phase = &run.phases[0];
    if first_phase.uaav.first().map(|r| r.t) != Some(0.0) {
        f.fail(format!(
            "mission does not start at t = 0 ({:?})",
            first_phase.uaav.first().map(|r| r.t)
        ));
    }
    let final_t = run.strike_phase().and_then(|p| p.uaav.last()).map(|r| r.t);
    match (run.out().strike_time, final_t) {
        (Some(ts), Some(tf)) if !((ts - tf).abs() <= TIME_TOL) => {
            f.fail(format!("final row t={tf}, outcome.strike_time={ts}"))
        }
        (Some(ts), None) => f.fail(format!("outcome.strike_time={ts} but no strike phase")),
        (None, Some(tf)) if !run.whole => f.fail(format!("phase 2 ends at t={tf}, no strike_time")),
        _ => {}
    }
}

/// The start states are the scenario's.
fn check_start_states(run: &Run, f: &mut Findings) {
    let (u0, a0) = (start_state(&run.sc.uaav.start), run.auv_start());
    let first_phase = &run.phases[0];
    if let (Some(ru), Some(ra)) = (first_phase.uaav.first(), first_phase.auv.first()) {
        if ru.s != u0 {
            f.fail(format!("UAAV starts at {:?}, scenario says {u0:?}", ru.s));
        }
        if ra.s != a0 {
            f.fail(format!("AUV starts at {:?}, scenario says {a0:?}", ra.s));
        }
    }
}

/// Check 1: re-simulation of each vehicle of each phase from its first row, the
/// rows' controls held; returns the largest state error.
fn check_resimulation(run: &Run, f: &mut Findings) -> f64 {
    let mut worst_resim = 0.0f64;
    for ph in run.phases {
        for (vehicle, rows) in [("UAAV", &ph.uaav), ("AUV", &ph.auv)] {
            let Some(first) = rows.first() else { continue };
            let mut s = first.s;
            for k in 1..rows.len() {
                let h = rows[k].t - rows[k - 1].t;
                s = rk4(&s, &rows[k - 1].u, h);
                let d = state_close(&s, &rows[k].s, 0.0).map_or(0.0, |x| x.1);
                worst_resim = worst_resim.max(d);
                if let Some((i, d)) = state_close(&s, &rows[k].s, RESIM_TOL) {
                    f.fail(format!(
                        "re-simulation: phase {} {vehicle} t={}: {} differs by {d:.3e} \
                         (re-simulated {:?}, CSV {:?})",
                        ph.label, rows[k].t, STATE_NAMES[i], s, rows[k].s
                    ));
                    break;
                }
            }
        }
    }
    worst_resim
}

/// Check 2: phase 2 starts exactly where phase 1 ended, at `outcome.tf1`; the
/// AUV is static in phase 1 and, in the whole method, up to tf1.
fn check_continuity(run: &Run, f: &mut Findings) {
    let out = run.out();
    if let (Some(p1), Some(p2)) = (run.phase("1"), run.phase("2")) {
        for (vehicle, a, b) in [
            ("UAAV", p1.uaav.last(), p2.uaav.first()),
            ("AUV", p1.auv.last(), p2.auv.first()),
        ] {
            if let (Some(a), Some(b)) = (a, b) {
                if a.t != b.t || a.s != b.s {
                    f.fail(format!(
                        "{vehicle}: phase 1 ends at t={} {:?}, phase 2 starts at t={} {:?}",
                        a.t, a.s, b.t, b.s
                    ));
                }
            }
        }
        if Some(p1.uaav.last().map_or(f64::NAN, |r| r.t)) != out.tf1 {
            f.fail(format!(
                "phase 1 ends at t={:?}, outcome.tf1={:?}",
                p1.uaav.last().map(|r| r.t),
                out.tf1
            ));
        }
    }
    let a0 = run.auv_start();
    for ph in run.phases {
        let until = match ph.label.as_str() {
            "1" => f64::INFINITY,
            "whole" => out.tf1.unwrap_or(f64::INFINITY),
            _ => continue,
        };
        for r in ph.auv.iter().filter(|r| r.t <= until) {
            if r.s != a0 {
                f.fail(format!(
                    "AUV moves before contact: phase {} t={} (tf1={:?}) at {:?}",
                    ph.label, r.t, out.tf1, r.s
                ));
                break;
            }
        }
    }
}

/// Check 4: the independent checks of Eqs. 2–14 against the record's verdict:
/// the contact moment and feasible iff nothing is violated.
fn check_constraint_verdict(run: &Run, f: &mut Findings) -> Verdict {
    let out = run.out();
    let verdict = check_constraints(run.sc, run.phases, run.whole, run.contact_at());
    if verdict.contact != out.tf1 {
        f.fail(format!(
            "first sampling moment with Eq. 7 here: {:?}; outcome.tf1: {:?}",
            verdict.contact, out.tf1
        ));
    }
    let violated = verdict.worst.violated();
    if out.feasible && !violated.is_empty() {
        f.fail(format!(
            "record says feasible, independent checks find: {violated:?}"
        ));
    }
    if !out.feasible && verdict.worst.max() <= 0.0 {
        f.fail(format!(
            "record says infeasible ({:?}, note {:?}), independent checks find every \
             equation satisfied (worst {:.3e})",
            out.violations.violated(),
            out.note,
            verdict.worst.max()
        ));
    }
    verdict
}

/// Check 4, family by family: the same families violated (values within the
/// tolerance of 0 are undecided and skipped), and the same amount where
/// the units agree (not the control ratios).
fn check_families(run: &Run, worst: &Worst, f: &mut Findings) {
    let out = run.out();
    for family in Family::ALL {
        let theirs = out.violations.worst(family);
        let mine = worst.family(family.name());
        let their_violated = !(theirs <= 0.0);
        let (my_violated, undecided) = match mine {
            Some(m) => (!(m <= CONSTRAINT_TOL), m.abs() <= CONSTRAINT_TOL),
            None => (false, false),
        };
        if !undecided && their_violated != my_violated {
            f.fail(format!(
                "{} ({}): record worst {theirs:.6e}, independent worst {mine:?}",
                family.name(),
                family.equation()
            ));
        } else if their_violated && my_violated && family.unit() != "ratio" {
            let m = mine.expect("violated");
            if !((m - theirs).abs() <= STATE_TOL * (1.0 + m.abs())) {
                f.fail(format!(
                    "{} ({}): record worst {theirs:.9e}, independent worst {m:.9e}",
                    family.name(),
                    family.equation()
                ));
            }
        }
    }
}

/// The record's terminal states are the strike phase's last rows.
fn check_terminal_states(run: &Run, f: &mut Findings) {
    let (Some(ph), Some((tu, ta))) = (run.strike_phase(), run.out().terminal) else {
        return;
    };
    for (vehicle, rec, rows) in [("UAAV", tu, &ph.uaav), ("AUV", ta, &ph.auv)] {
        let rec: St = [
            rec.position[0],
            rec.position[1],
            rec.position[2],
            rec.speed,
            rec.theta,
            rec.phi,
        ];
        if rows.last().map(|r| r.s) != Some(rec) {
            f.fail(format!(
                "{vehicle}: outcome.terminal {rec:?}, last row {:?}",
                rows.last().map(|r| r.s)
            ));
        }
    }
}

/// The strike verdict: hit iff feasible and J2 within the target's radius
/// plus the tolerance, the gap to the bound as recorded, and no hit or
/// feasible mission without a J2.
fn check_hit_and_gap(run: &Run, f: &mut Findings) {
    let (sc, out) = (run.sc, run.out());
    if let Some(j2) = out.j2 {
        let hit = out.feasible && j2 <= sc.target.radius_m + sc.mission.hit_tolerance_m;
        if out.hit != hit {
            f.fail(format!(
                "outcome.hit={} with feasible={} J2={j2}",
                out.hit, out.feasible
            ));
        }
        let gap = out.feasible.then_some(j2 - 0.5 * sc.strike.d_safe_m);
        let agree = match (run.record.gap(), gap) {
            (Some(a), Some(b)) => (a - b).abs() <= 1e-12,
            (a, b) => a.is_none() && b.is_none(),
        };
        if !agree {
            f.fail(format!("gap {:?}, expected {gap:?}", run.record.gap()));
        }
    } else if out.hit || out.feasible {
        f.fail(format!(
            "no J2 but hit={} feasible={}",
            out.hit, out.feasible
        ));
    }
}

/// Check 3: J2 recomputed at the last rows against the TRUE target.
fn check_j2(run: &Run, f: &mut Findings) {
    let (sc, out) = (run.sc, run.out());
    let strike_phase = run.strike_phase();
    if let (Some(ph), Some(j2)) = (strike_phase, out.j2) {
        if let (Some(u), Some(a)) = (ph.uaav.last(), ph.auv.last()) {
            let t = u.t;
            let target: [f64; 3] =
                std::array::from_fn(|i| sc.target.position_m[i] + sc.target.velocity_mps[i] * t);
            let mine = dist_to(&u.s, target).max(dist_to(&a.s, target));
            if !((mine - j2).abs() <= STATE_TOL) {
                f.fail(format!("J2: recomputed {mine}, outcome.j2 {j2}"));
            }
        }
    } else if out.j2.is_some() != strike_phase.is_some() && !run.whole {
        f.fail(format!(
            "outcome.j2={:?} with phases {:?}",
            out.j2,
            run.labels()
        ));
    }
}

// ---------------------------------------------------------------------------
// Self-checks of the re-implementation (so that a finding is the crate's).

#[test]
fn rk4_reimplementation_is_exact_on_closed_forms() {
    // Straight line at constant speed: exact for any h.
    let s: St = [1.0, 2.0, 3.0, 10.0, 0.3, -0.7];
    let n = rk4(&s, &[0.0, 0.0, 0.0], 0.6);
    let exact = [
        1.0 + 6.0 * 0.3f64.cos() * (-0.7f64).cos(),
        2.0 + 6.0 * 0.3f64.cos() * (-0.7f64).sin(),
        3.0 + 6.0 * 0.3f64.sin(),
        10.0,
        0.3,
        -0.7,
    ];
    assert!(
        state_close(&n, &exact, 1e-12).is_none(),
        "{n:?} vs {exact:?}"
    );
    // Constant acceleration along x: x = V t + a t²/2 is a polynomial, exact.
    let n = rk4(&[0.0; 6], &[0.0, 0.0, 2.0], 1.0);
    assert!(
        (n[0] - 1.0).abs() < 1e-12 && (n[3] - 2.0).abs() < 1e-12,
        "{n:?}"
    );
    // A level turn: yaw rate r at speed V is a circle of radius V/r.
    let (v, r) = (20.0, 0.1);
    let mut s: St = [0.0, 0.0, 0.0, v, 0.0, 0.0];
    for _ in 0..100 {
        s = rk4(&s, &[0.0, r, 0.0], 0.1);
    }
    let t = 10.0;
    let exact_x = v / r * (r * t).sin();
    let exact_y = v / r * (1.0 - (r * t).cos());
    assert!((s[0] - exact_x).abs() < 1e-6 && (s[1] - exact_y).abs() < 1e-6);
    assert!((wrap(PI) - PI).abs() < 1e-15 && (wrap(-PI) - PI).abs() < 1e-15);
    assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
}

/// The small swarm of [`SWARM`] × [`ITERATIONS`] with the whole swarm's
/// best, at `seed`.
fn small_settings(sc: &Scenario, seed: u64) -> RunSettings {
    RunSettings::new(
        sc,
        &Overrides {
            swarm_size: Some(SWARM),
            iterations: Some(ITERATIONS),
            seed: Some(seed),
            neighbourhood: Some(0),
            phase2_neighbourhood: Some(0),
            ..Default::default()
        },
    )
}

fn small_run(sc: &Scenario, seed: u64, whole: bool) -> RunRecord {
    let settings = small_settings(sc, seed);
    if whole {
        run_whole(sc, &settings)
    } else {
        run_two_phase(sc, &settings)
    }
    .expect("run")
}

/// Fails with every finding listed.
fn assert_no_findings(findings: &[String]) {
    assert!(
        findings.is_empty(),
        "{} discrepancies:\n{}",
        findings.len(),
        findings.join("\n")
    );
}

/// A small run refined by the SQP (`pso+sqp`), as the harness refines it.
fn small_refined_run(sc: &Scenario, seed: u64, whole: bool) -> RunRecord {
    let settings = small_settings(sc, seed);
    let pso = small_run(sc, seed, whole);
    if whole {
        refine_whole(sc, &settings, &pso)
    } else {
        refine_two_phase(sc, &settings, &pso)
    }
    .expect("refinement")
}

/// The refined trajectories (continuous tf1, the whole method's free
/// contact time, phase 2 chained to the refined phase 1) pass the same
/// independent checks: re-simulation to 1e-9, the verdict family by
/// family, J2 against the true target.
#[test]
fn refined_trajectories_resimulate_and_verdicts_hold() {
    let mut findings: Vec<String> = Vec::new();
    let mut feasible = [0usize; 2];
    for file in scenario_files() {
        let sc = Scenario::load(&file).expect("bundled scenario");
        for seed in 0..2 {
            for whole in [false, true] {
                let record = small_refined_run(&sc, seed, whole);
                let summary = check_run(&sc, &record, whole);
                eprintln!("{}", summary.summary);
                feasible[usize::from(whole)] += usize::from(summary.feasible_record);
                findings.extend(summary.findings);
            }
        }
    }
    assert_no_findings(&findings);
    assert!(
        feasible.iter().all(|&n| n >= 1),
        "feasible refined runs (two-phase, whole): {feasible:?}: the checks were vacuous"
    );
}

#[test]
fn independent_checks_catch_the_surface_loophole() {
    // Two samples 15 m either side of the surface at 80 m/s: no sample is
    // in the band |z| ≤ 10 m, but the segment crosses it (SPEC §3).
    let sc = bundled("static");
    let a0 = start_state(&sc.auv.start);
    let row = |t: f64, z: f64, v: f64| Row {
        t,
        s: [-1000.0, 100.0, z, v, 0.5, 0.0],
        u: [0.0; 3],
    };
    let still = |t: f64| Row {
        t,
        s: a0,
        u: [0.0; 3],
    };
    let phase = Phase {
        label: "1".into(),
        uaav: vec![row(0.0, -15.0, 80.0), row(1.0, 15.0, 80.0)],
        auv: vec![still(0.0), still(1.0)],
    };
    let verdict = check_constraints(&sc, &[phase], false, None);
    let violated = verdict.worst.violated();
    assert!(
        violated
            .iter()
            .any(|v| v.starts_with("Eq. 6 (surface speed, crossing rule) by 5.000e1")),
        "{violated:?}"
    );
    assert!(
        !violated
            .iter()
            .any(|v| v.starts_with("Eq. 6 (surface speed) ")),
        "{violated:?}"
    );
    assert_eq!(verdict.contact, Some(1.0), "z = 15 m, 5 m from the AUV");
}

/// The refined runs' contact rule is checked, not assumed: a refined whole
/// run whose contact row is moved, dropped, or whose AUV starts before it
/// is caught.
#[test]
fn corrupted_refined_contacts_are_caught() {
    let sc = bundled("static");
    let record = small_refined_run(&sc, 0, true);
    assert!(
        record.outcome.feasible,
        "static whole seed 0, refined, was feasible"
    );
    let tc = record.outcome.tf1.expect("a contact time");
    assert!(
        tc.fract() != 0.0,
        "the refined contact {tc} s lies between samples"
    );
    let phases = parse_csv(&trajectory_csv(&record).unwrap()).unwrap();
    assert!(check_phases(&sc, &record, true, &phases)
        .findings
        .is_empty());
    let c = phases[0]
        .uaav
        .iter()
        .position(|r| r.t == tc)
        .expect("a row at the contact");
    let found = |edit: &dyn Fn(&mut Vec<Phase>)| {
        let mut edited = phases.clone();
        edit(&mut edited);
        check_phases(&sc, &record, true, &edited).findings
    };
    let shifted = found(&|p| {
        p[0].uaav[c].t += 0.01;
        p[0].auv[c].t += 0.01;
    });
    assert!(
        shifted.iter().any(|f| f.contains("Eq. 7 here: None")),
        "{shifted:?}"
    );
    let dropped = found(&|p| {
        p[0].uaav.remove(c);
        p[0].auv.remove(c);
    });
    assert!(
        dropped.iter().any(|f| f.contains("Eq. 7 here: None")),
        "{dropped:?}"
    );
    let early = found(&|p| p[0].auv[c - 1].s[3] = 0.5);
    assert!(
        early.iter().any(|f| f.contains("AUV moves before contact")),
        "{early:?}"
    );
}

#[test]
fn corrupted_trajectories_are_caught() {
    // A feasible two-phase run, then one state or one control changed.
    let sc = bundled("static");
    let record = small_run(&sc, 6, false);
    assert!(
        record.outcome.feasible,
        "static two-phase seed 6 was feasible"
    );
    let phases = parse_csv(&trajectory_csv(&record).unwrap()).unwrap();
    assert!(check_phases(&sc, &record, false, &phases)
        .findings
        .is_empty());

    let mut moved = phases.clone();
    moved[1].uaav[5].s[0] += 1e-5;
    let found = check_phases(&sc, &record, false, &moved).findings;
    assert!(
        found
            .iter()
            .any(|f| f.contains("re-simulation: phase 2 UAAV")),
        "{found:?}"
    );

    let mut pushed = phases.clone();
    pushed[0].uaav[3].u[0] = 0.2; // q above 0.1 rad/s
    let found = check_phases(&sc, &record, false, &pushed).findings;
    assert!(
        found
            .iter()
            .any(|f| f.contains("re-simulation: phase 1 UAAV")),
        "{found:?}"
    );
    assert!(
        found.iter().any(|f| f.contains("record says feasible")),
        "{found:?}"
    );

    let mut cut = phases.clone();
    cut[1].auv[0].s[3] = 1.0; // phase 2 does not start where phase 1 ended
    let found = check_phases(&sc, &record, false, &cut).findings;
    assert!(
        found.iter().any(|f| f.contains("AUV: phase 1 ends")),
        "{found:?}"
    );
}

#[test]
fn trajectories_resimulate_and_verdicts_hold() {
    let started = std::time::Instant::now();
    let mut findings: Vec<String> = Vec::new();
    let mut runs = 0usize;
    let mut feasible_two_phase = 0usize;
    let mut feasible_whole = 0usize;
    let mut feasible_independent = 0usize;
    let files = scenario_files();
    assert_eq!(
        files.len(),
        6,
        "bundled scenarios (SPEC §7, moving-kalman-noisy, offset, reverse): {files:?}"
    );
    for file in &files {
        let sc = Scenario::load(file).expect("bundled scenario");
        for seed in SEEDS {
            for whole in [false, true] {
                let record = small_run(&sc, seed, whole);
                let summary = check_run(&sc, &record, whole);
                eprintln!("{}", summary.summary);
                runs += 1;
                if summary.feasible_record {
                    if whole {
                        feasible_whole += 1;
                    } else {
                        feasible_two_phase += 1;
                    }
                }
                feasible_independent += usize::from(summary.feasible_independent);
                findings.extend(summary.findings);
            }
        }
    }
    eprintln!(
        "{runs} runs in {:.1} s: feasible per the record: {feasible_two_phase} two-phase, \
         {feasible_whole} whole; feasible per the independent checks: {feasible_independent}",
        started.elapsed().as_secs_f64()
    );
    assert_no_findings(&findings);
    assert!(
        feasible_two_phase >= 1,
        "no feasible two-phase run among {runs}: the verdict checks were vacuous"
    );
}

/// The closed loop's executed trajectory (issue 13) passes the same
/// independent checks: it re-simulates from its own rows, its verdict
/// holds, and its J2 is against the true target; for the PSO's replans
/// from a `pso` run and for the SQP's from a refined one (its phase 1
/// ending on the refined, continuous tf1).
#[test]
fn closed_loop_trajectories_resimulate_and_verdicts_hold() {
    let sc = bundled("moving-kalman");
    let mut findings = Vec::new();
    let mut checked = [0; 2];
    for seed in 0..3 {
        for refined in [false, true] {
            let open = if refined {
                small_refined_run(&sc, seed, false)
            } else {
                small_run(&sc, seed, false)
            };
            let settings = small_settings(&sc, seed);
            let closed = uaav_auv_bench::harness::run_closed_loop(&sc, &settings, &open).unwrap();
            let solver = [Solver::PsoClosedLoop, Solver::PsoSqpClosedLoop][usize::from(refined)];
            assert_eq!(closed.solver, solver);
            checked[usize::from(refined)] += usize::from(closed.closed_loop.is_some());
            findings.extend(check_run(&sc, &closed, false).findings);
        }
    }
    assert!(
        checked.iter().all(|&n| n >= 1),
        "closed loops checked (pso, pso+sqp): {checked:?}"
    );
    assert_no_findings(&findings);
}
