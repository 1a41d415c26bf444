//! The dual-number Jacobians of the smooth transcriptions (phase 2 and the
//! whole method) against central differences, on seeded random decision
//! vectors of the three bundled scenarios; the values `linearize` returns
//! against the plain f64 simulation; the smooth region in the final time;
//! and the selection of the most active rows.
//!
//! Method. `linearize` keeps only the `n_constraints()` most active rows,
//! so the set of rows it returns can change between x and x ± h. Every
//! derivative check therefore runs on a copy of the scenario with
//! `constraint_rows = 10000` ([`ALL_ROWS`]): the slots then hold every
//! row in emission order and the rows at x, x + h e_j and x − h e_j align
//! one to one (the family sequence of the plain simulation is compared to
//! make sure of it; a column where it changes is skipped and counted). The
//! central difference reads the terms and rows of the plain f64
//! simulation at x − h e_j, x and x + h e_j, with h = 3e-6 · max(1, |x_j|)
//! (see [`STEP`]) and the step actually taken in floating point as the
//! divisor. Those are the values `linearize` returns, less the constant
//! backoff of its non-constant rows (checked at x, to rounding), so their
//! differences are `linearize`'s own; reading them from `linearize` at
//! x ± h e_j formed a 121-direction dual Jacobian of 10 000 slots at each
//! of 242 probes a point, and made these the slowest tests of the suite
//! (phase 2 30 s, the whole method 21 s, single-threaded).
//!
//! An entry passes when |J_ad − J_fd| ≤ 1e-6 · max(1, |J_fd|). The
//! transcription is only piecewise smooth (medium switches, Eq. 6's
//! crossing rule, the max in the control ratios and speeds, the wrap and
//! min of Eq. 14, the Chebyshev segment a sampling moment falls in, the
//! contact moment), so the points keep the final time inside its sampling
//! interval (fractional part in [0.2, 0.8]) and an entry that fails is
//! skipped as a kink only when the data show one: the one-sided
//! differences d+ = (f(x+h) − f(x))/h and d− = (f(x) − f(x−h))/h differ by
//! at least the disagreement itself and by more than 1e-3 · max(1, |J|)
//! (far above h·|f''| of a smooth row), and the dual value matches one of
//! them to 1e-4 — the derivative on the side without the kink, which is
//! what an exact derivative at x is. Anything else is a failure. Skipped
//! entries must stay under 1 % of those compared. Run with
//! `-- --nocapture` for the measured errors and counts.
//!
//! Without contact the whole method's Eq. 7 row (the miss distance, the
//! smallest contact value over the sampling moments) is exempt from the
//! tally of `whole_jacobians_without_contact_match_central_differences`
//! and checked on its own, without kink skips, by
//! `whole_miss_distance_row_has_its_gradient`. (It once had a zero dual
//! gradient: the minimum was folded on real parts and emitted as a
//! constant; `Whole::simulate` now keeps the minimising dual value.)
//!
//! The differences, the steps and the verdict on an entry are
//! `support::central`'s, shared with `lifted_derivatives`.

use crate::support::central::{self, judge, probe, relative_error, Entry, Side};
use crate::support::{edit, scenario_path, scenario_text};
use nlp::{Linearization, Problem, Smooth};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use uaav_auv_bench::harness::row_budget;
use uaav_auv_bench::harness::{planner_track, run_two_phase, run_whole, Overrides, RunSettings};
use uaav_auv_bench::model::{Family, Sink, State, FAMILY_COUNT};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::{Phase2, Transcription, Whole};

const SCENARIOS: [&str; 3] = ["static", "moving-known", "moving-kalman"];
/// Random decision vectors per scenario and transcription (30 in all).
const POINTS_PER_SCENARIO: usize = 10;
/// Entry-wise relative tolerance of the dual Jacobian against the central difference.
const TOLERANCE: f64 = 1e-6;
/// Relative difference step. Rounding puts a floor of about
/// ε·|f|/h under a central difference: a row of value 10⁴ m (a random
/// trajectory far from the AUV) with a derivative of order 1 is at
/// 2e-16·1e4/(2·3e-6) ≈ 4e-7 per unit in the last place, and at
/// h = 1e-6 that floor sits at the tolerance itself; the truncation error
/// (h²/6 times the third derivative) stays below 1e-7 at this step and
/// passes 1e-6 near h = 1e-5, where the pitch-rate and final-time columns
/// start to disagree smoothly.
const STEP: f64 = 3e-6;
/// Rows enough for every constraint of any trajectory of the bundled
/// scenarios (a few thousand at most; `check_case` asserts that none
/// overflows). Every `linearize` fills and scans all slots, so a wider
/// margin only costs time: 100 000 slots made each call write and read
/// about 100 MB.
const ALL_ROWS: usize = 10_000;

// ---------------------------------------------------------------------------
// Problems and points
// ---------------------------------------------------------------------------

/// A bundled scenario, with `constraint_rows` replaced when `rows` is given.
fn scenario(name: &str, rows: Option<usize>) -> Scenario {
    let mut text = scenario_text(name);
    if let Some(rows) = rows {
        text = edit(
            &text,
            "constraint_rows = 60",
            &format!("constraint_rows = {rows}"),
        );
    }
    let mut s = Scenario::parse(&text, &scenario_path(name)).expect("edited scenario is valid");
    // The fixed final times and the kink tallies below were chosen for the
    // former hand-set boxes; derivatives do not depend on the box.
    s.phase2.tf_min_s = Some(20.0);
    s.phase2.tf_max_s = Some(70.0);
    s.whole.tf_min_s = Some(20.0);
    s.whole.tf_max_s = Some(160.0);
    s
}

/// Every constraint row of a plain f64 simulation, with its family.
#[derive(Debug, Default)]
struct Rows {
    families: Vec<Family>,
    values: Vec<f64>,
}

impl Sink<f64> for Rows {
    fn constraint(&mut self, family: Family, value: f64) {
        self.families.push(family);
        self.values.push(value);
    }
}

/// What the checks need of a transcription beyond `nlp::Smooth`.
trait Subject: Smooth + Sync {
    /// Objective terms and every row of the plain f64 simulation.
    fn plain(&self, x: &[f64]) -> (Vec<f64>, Rows);
    /// Objective terms through the trajectory recorder (`record`).
    fn recorded_terms(&self, x: &[f64]) -> Vec<f64>;
    /// Number of recorded sampling moments.
    fn moments(&self, x: &[f64]) -> usize;
}

impl Subject for Phase2 {
    fn plain(&self, x: &[f64]) -> (Vec<f64>, Rows) {
        let mut rows = Rows::default();
        let terms = self.simulate(x, &mut rows).terms();
        (terms, rows)
    }
    fn recorded_terms(&self, x: &[f64]) -> Vec<f64> {
        self.record(x).0.terms()
    }
    fn moments(&self, x: &[f64]) -> usize {
        self.record(x).1.samples.len()
    }
}

impl Subject for Whole {
    fn plain(&self, x: &[f64]) -> (Vec<f64>, Rows) {
        let mut rows = Rows::default();
        let terms = self.simulate(x, &mut rows).strike.terms();
        (terms, rows)
    }
    fn recorded_terms(&self, x: &[f64]) -> Vec<f64> {
        self.record(x).0.strike.terms()
    }
    fn moments(&self, x: &[f64]) -> usize {
        self.record(x).1.samples.len()
    }
}

/// A problem and a point to check it at.
struct Case<P> {
    label: String,
    problem: P,
    x: Vec<f64>,
    /// 2 × sqp.feasibility_tolerance of the case's scenario.
    backoff: f64,
}

fn small_run(seed: u64, swarm: usize, iterations: usize) -> Overrides {
    Overrides {
        seed: Some(seed),
        swarm_size: Some(swarm),
        iterations: Some(iterations),
        ..Default::default()
    }
}

/// A final time in `[lo, hi)` whose fractional part lies in [0.2, 0.8].
fn final_time(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let whole = rng.random_range(lo.ceil() as i64..hi.floor() as i64) as f64;
    whole + rng.random_range(0.2..0.8)
}

/// Controls drawn uniformly from the box, or from its central `shrink` part.
fn controls(rng: &mut ChaCha8Rng, p: &impl Problem, shrink: f64) -> Vec<f64> {
    let n = p.dim() - 1;
    (0..n)
        .map(|j| {
            let (lo, hi) = (p.lower()[j], p.upper()[j]);
            let mid = 0.5 * (lo + hi);
            mid + shrink * rng.random_range(lo - mid..hi - mid)
        })
        .collect()
}

/// A UAAV under water near the AUV, as phase 1 leaves it.
fn hand_built_start(rng: &mut ChaCha8Rng) -> State<f64> {
    State {
        position: [
            -1000.0 + rng.random_range(-60.0..-20.0),
            100.0 + rng.random_range(-30.0..30.0),
            rng.random_range(12.0..18.0),
        ],
        speed: rng.random_range(20.0..30.0),
        theta: rng.random_range(-0.2..0.3),
        phi: rng.random_range(-0.6..0.6),
    }
}

/// Phase-2 problems of `s` with points: half from the end of a small
/// two-phase run's phase 1 (when it made contact), half from hand-built
/// starts; controls from the whole box or its central 30 %.
fn phase2_cases(name: &str, s: &Scenario, seed: u64, count: usize) -> Vec<Case<Phase2>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let settings = RunSettings::new(s, &small_run(seed, 20, 10));
    let run = run_two_phase(s, &settings).expect("two-phase run");
    let from_run = run
        .outcome
        .tf1
        .map(|tf1| (run.phases[0].samples.last().unwrap().uaav, tf1));
    (0..count)
        .map(|i| {
            let (uaav, tf1, origin) = match from_run {
                Some((uaav, tf1)) if i % 2 == 0 => (uaav, tf1, "phase-1 end"),
                _ => (
                    hand_built_start(&mut rng),
                    rng.random_range(12.0..25.0),
                    "hand-built",
                ),
            };
            let track = planner_track(s, tf1).track;
            let points = s.collocation.points;
            let problem = Phase2::new(s, points, (uaav, s.auv.start.state()), tf1, track)
                .with_rows(row_budget(s));
            let shrink = if i % 4 < 2 { 1.0 } else { 0.3 };
            let mut x = controls(&mut rng, &problem, shrink);
            let (lo, hi) = problem.final_time_box();
            x.push(final_time(&mut rng, lo, hi));
            Case {
                label: format!("{name} phase 2 #{i} ({origin}, shrink {shrink})"),
                problem,
                x,
                backoff: 2.0 * s.sqp.solver.feasibility_tolerance,
            }
        })
        .collect()
}

/// The whole problem of `s` as the harness builds it.
fn whole_problem(s: &Scenario) -> Whole {
    Whole::new(s, s.collocation.points, planner_track(s, 0.0).track).with_rows(row_budget(s))
}

/// Best particles of small whole-method runs that make contact.
fn contact_bases(s: &Scenario) -> Vec<Vec<f64>> {
    let problem = whole_problem(s);
    let bases: Vec<Vec<f64>> = (0..12)
        .map(|seed| {
            let run = run_whole(s, &RunSettings::new(s, &small_run(seed, 30, 30))).unwrap();
            run.phases[0].x.clone()
        })
        .filter(|x| problem.record(x).0.contact_time.is_some())
        .collect();
    assert!(!bases.is_empty(), "no small whole run made contact");
    bases
}

/// `v` mirrored into [lo, hi] at the bound it passed: a best particle
/// holds many values on a bound, and three channels on their bounds at
/// once put the max of Eq. 2–4's ratios on a tie (a kink at the point).
fn reflect(v: f64, lo: f64, hi: f64) -> f64 {
    if v > hi {
        2.0 * hi - v
    } else if v < lo {
        2.0 * lo - v
    } else {
        v
    }
}

/// Whole-method points that make contact: a contact-making best particle
/// of a small run, every control moved by up to ±`spread` of its range and
/// the final time moved to a fractional one, kept when contact survives.
fn whole_cases(name: &str, s: &Scenario, seed: u64, count: usize) -> Vec<Case<Whole>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bases = contact_bases(s);
    let problem = whole_problem(s);
    let (lower, upper) = (problem.lower().to_vec(), problem.upper().to_vec());
    let n = problem.dim();
    let mut cases = Vec::new();
    let mut attempts = 0;
    while cases.len() < count {
        attempts += 1;
        assert!(
            attempts < 20_000,
            "{name}: too few perturbed points make contact"
        );
        let base = &bases[rng.random_range(0..bases.len())];
        let spread = [0.01, 0.03, 0.1][cases.len() % 3];
        let mut x: Vec<f64> = (0..n - 1)
            .map(|j| {
                let step = spread * (upper[j] - lower[j]) * rng.random_range(-1.0..1.0);
                reflect(base[j] + step, lower[j], upper[j])
            })
            .collect();
        let tf = base[n - 1].floor() + rng.random_range(0..4) as f64 + rng.random_range(0.2..0.8);
        if tf >= upper[n - 1] {
            continue;
        }
        x.push(tf);
        let end = problem.record(&x).0;
        let Some(tc) = end.contact_time else {
            continue;
        };
        cases.push(Case {
            label: format!(
                "{name} whole #{} (spread {spread}, contact at {tc}, tf {tf:.3})",
                cases.len()
            ),
            problem: problem.clone(),
            x,
            backoff: 2.0 * s.sqp.solver.feasibility_tolerance,
        });
    }
    cases
}

fn all_phase2_cases() -> Vec<Case<Phase2>> {
    SCENARIOS
        .iter()
        .enumerate()
        .flat_map(|(k, name)| {
            let s = scenario(name, Some(ALL_ROWS));
            phase2_cases(name, &s, 100 + k as u64, POINTS_PER_SCENARIO)
        })
        .collect()
}

fn all_whole_cases() -> Vec<Case<Whole>> {
    let cases: Vec<Case<Whole>> = SCENARIOS
        .iter()
        .enumerate()
        .flat_map(|(k, name)| {
            let s = scenario(name, Some(ALL_ROWS));
            whole_cases(name, &s, 200 + k as u64, POINTS_PER_SCENARIO)
        })
        .collect();
    let moments: Vec<String> = cases
        .iter()
        .map(|c| {
            let tc = c.problem.record(&c.x).0.contact_time.unwrap();
            format!("{tc:.2}/{:.2}", c.x[c.x.len() - 1])
        })
        .collect();
    println!("whole points, contact/tf: {}", moments.join(" "));
    cases
}

// ---------------------------------------------------------------------------
// The derivative check
// ---------------------------------------------------------------------------

/// Name of decision variable `j` (6D controls, then the final time).
fn variable(j: usize, points: usize) -> String {
    const CHANNELS: [&str; 6] = ["q_U", "r_U", "a_U", "q_A", "r_A", "a_A"];
    if j == 6 * points {
        "tf".into()
    } else {
        format!("{}[{}]", CHANNELS[j / points], j % points)
    }
}

/// Variable classes of the decision vector, for the report.
const CLASSES: [&str; 7] = ["q_U", "r_U", "a_U", "q_A", "r_A", "a_A", "tf"];

/// What the comparison found over some points.
#[derive(Clone, Debug, Default)]
struct Tally {
    points: usize,
    /// Entries compared (terms and constraint rows), kinks included.
    compared: usize,
    /// Entries failing the tolerance where a kink explains it, by
    /// family (objective terms last), with a few examples.
    kinks: usize,
    kinks_by_family: [usize; FAMILY_COUNT + 1],
    kink_examples: Vec<String>,
    /// Constraint columns whose row structure changed between x ± h.
    structural_columns: usize,
    structural_entries: usize,
    /// Largest relative error of an entry not skipped, with where it is,
    /// and by objective terms / row family and by variable class.
    worst: f64,
    worst_where: String,
    worst_terms: f64,
    worst_rows: [f64; FAMILY_COUNT],
    worst_variables: [f64; 7],
    /// Largest relative difference of values against the plain simulation.
    terms_value_error: f64,
    rows_value_error: f64,
    /// Rows with a zero gradient, which `linearize` leaves without backoff.
    constant_rows: usize,
    failures: Vec<String>,
    failure_count: usize,
    /// Failures of the family a check exempts (reported, not asserted).
    exempt: Option<Family>,
    exempt_failures: usize,
    exempt_examples: Vec<String>,
}

impl Tally {
    fn merge(mut self, other: Tally) -> Tally {
        self.points += other.points;
        self.compared += other.compared;
        self.kinks += other.kinks;
        for f in 0..=FAMILY_COUNT {
            self.kinks_by_family[f] += other.kinks_by_family[f];
        }
        self.kink_examples.extend(other.kink_examples);
        self.kink_examples.truncate(5);
        self.structural_columns += other.structural_columns;
        self.structural_entries += other.structural_entries;
        if other.worst > self.worst {
            self.worst = other.worst;
            self.worst_where = other.worst_where;
        }
        self.worst_terms = self.worst_terms.max(other.worst_terms);
        for f in 0..FAMILY_COUNT {
            self.worst_rows[f] = self.worst_rows[f].max(other.worst_rows[f]);
        }
        for c in 0..CLASSES.len() {
            self.worst_variables[c] = self.worst_variables[c].max(other.worst_variables[c]);
        }
        self.terms_value_error = self.terms_value_error.max(other.terms_value_error);
        self.constant_rows += other.constant_rows;
        self.rows_value_error = self.rows_value_error.max(other.rows_value_error);
        self.failure_count += other.failure_count;
        self.failures.extend(other.failures);
        self.failures.truncate(25);
        self.exempt = self.exempt.or(other.exempt);
        self.exempt_failures += other.exempt_failures;
        self.exempt_examples.extend(other.exempt_examples);
        self.exempt_examples.truncate(5);
        self
    }

    /// Files one entry's verdict.
    fn note(
        &mut self,
        verdict: Entry,
        family: Option<Family>,
        class: usize,
        what: impl Fn() -> String,
    ) {
        self.compared += 1;
        let error = match verdict {
            Entry::Pass(e) => e,
            Entry::Kink(detail) => {
                self.kinks += 1;
                self.kinks_by_family[family.map_or(FAMILY_COUNT, Family::index)] += 1;
                if self.kink_examples.len() < 5 {
                    self.kink_examples.push(format!("{}: {detail}", what()));
                }
                return;
            }
            Entry::Fail(_, detail) if family.is_some() && family == self.exempt => {
                self.exempt_failures += 1;
                if self.exempt_examples.len() < 5 {
                    self.exempt_examples.push(format!("{}: {detail}", what()));
                }
                return;
            }
            Entry::Fail(e, detail) => {
                self.failure_count += 1;
                if self.failures.len() < 25 {
                    self.failures.push(format!("{}: {detail}", what()));
                }
                e
            }
        };
        let by_family = match family {
            Some(f) => &mut self.worst_rows[f.index()],
            None => &mut self.worst_terms,
        };
        *by_family = by_family.max(error);
        self.worst_variables[class] = self.worst_variables[class].max(error);
        if error > self.worst {
            self.worst = error;
            self.worst_where = what();
        }
    }

    fn report(&self, what: &str) -> String {
        let families: Vec<String> = Family::ALL
            .iter()
            .filter(|f| self.worst_rows[f.index()] > 0.0)
            .map(|f| format!("{} {:.1e}", f.name(), self.worst_rows[f.index()]))
            .collect();
        let kinks: Vec<String> = Family::ALL
            .iter()
            .map(|f| (f.name(), self.kinks_by_family[f.index()]))
            .chain([("terms", self.kinks_by_family[FAMILY_COUNT])])
            .filter(|(_, k)| *k > 0)
            .map(|(name, k)| format!("{name} {k}"))
            .collect();
        let classes: Vec<String> = CLASSES
            .iter()
            .zip(self.worst_variables)
            .map(|(c, e)| format!("{c} {e:.1e}"))
            .collect();
        format!(
            "{what}: {} points, {} entries compared\n  max relative error {:.2e} at {}\n  \
             by function: terms {:.1e}, {}\n  by variable: {}\n  \
             kinks skipped {} ({:.4} %), structural columns skipped {} ({} entries)\n  \
             values against the plain simulation: terms {:.1e}, rows (less the backoff) {:.1e} \
             ({} constant rows without backoff)\n  \
             failures {}\n  kinks by function: {}\n  kink examples:\n    {}",
            self.points,
            self.compared,
            self.worst,
            self.worst_where,
            self.worst_terms,
            families.join(", "),
            classes.join(", "),
            self.kinks,
            100.0 * self.kinks as f64 / self.compared.max(1) as f64,
            self.structural_columns,
            self.structural_entries,
            self.terms_value_error,
            self.rows_value_error,
            self.constant_rows,
            self.failure_count,
            kinks.join(", "),
            self.kink_examples.join("\n    "),
        )
    }
}

/// Whether row `i` of `lin` has a zero gradient: a row that cannot move
/// (an initial state's, say), which `linearize` does not tighten by the
/// backoff; every other row is the true value plus the backoff.
fn depends_not(lin: &Linearization, i: usize, n: usize) -> bool {
    lin.constraints_jacobian[i * n..(i + 1) * n]
        .iter()
        .all(|&g| g == 0.0)
}

/// The difference step of variable `j` of `x`.
fn step(x: &[f64], j: usize) -> f64 {
    central::step(x[j], STEP)
}

/// Checks the terms and constraint Jacobians of `case` against central
/// differences, and the values against the plain simulation.
fn check_case<P: Subject>(case: &Case<P>, exempt: Option<Family>) -> Tally {
    let (p, x, backoff) = (&case.problem, &case.x, case.backoff);
    let n = p.dim();
    let points = (n - 1) / 6;
    let mut tally = Tally {
        points: 1,
        exempt,
        ..Default::default()
    };
    let mut lin = Linearization::for_problem(p);
    p.linearize(x, &mut lin);
    let (terms, rows) = p.plain(x);
    let m = rows.values.len();
    assert!(m <= p.n_constraints(), "{}: {m} rows overflow", case.label);

    // Values: terms as simulated and recorded, rows plus the backoff, padding.
    let recorded = p.recorded_terms(x);
    assert_eq!(lin.terms.len(), terms.len(), "{}: terms", case.label);
    for (k, &t) in lin.terms.iter().enumerate() {
        for reference in [terms[k], recorded[k]] {
            let e = (t - reference).abs() / reference.abs().max(1.0);
            tally.terms_value_error = tally.terms_value_error.max(e);
        }
    }
    for (i, &v) in rows.values.iter().enumerate() {
        let c = lin.constraints[i];
        let constant = depends_not(&lin, i, n);
        tally.constant_rows += usize::from(constant);
        let offset = if constant { 0.0 } else { backoff };
        let e = ((c - v) - offset).abs() / v.abs().max(1.0);
        tally.rows_value_error = tally.rows_value_error.max(e);
    }
    for i in m..p.n_constraints() {
        assert_eq!(lin.constraints[i], -1.0, "{}: padding row {i}", case.label);
        assert!(
            lin.constraints_jacobian[i * n..(i + 1) * n]
                .iter()
                .all(|&g| g == 0.0),
            "{}: padding row {i} has a gradient",
            case.label
        );
    }

    let row_name = |i: usize| {
        let f = rows.families[i];
        let nth = rows.families[..i].iter().filter(|&&g| g == f).count();
        format!("row {i} ({} #{nth})", f.name())
    };
    let (mut plus, mut minus) = ((Vec::new(), Rows::default()), (Vec::new(), Rows::default()));
    for j in 0..n {
        let class = (j / points).min(6);
        let steps = probe(x, j, step(x, j), |side, xs| {
            let values = match side {
                Side::Plus => &mut plus,
                Side::Minus => &mut minus,
            };
            *values = p.plain(xs);
        });
        let (same_p, same_m) = (
            plus.1.families == rows.families,
            minus.1.families == rows.families,
        );

        for (k, &f0) in terms.iter().enumerate() {
            let ad = lin.terms_jacobian[k * n + j];
            let f = (minus.0[k], f0, plus.0[k]);
            let what = || format!("{}: term {k} wrt {}", case.label, variable(j, points));
            tally.note(judge(ad, f, steps, TOLERANCE), None, class, what);
        }
        if !(same_p && same_m) {
            tally.structural_columns += 1;
            tally.structural_entries += m;
            continue;
        }
        for i in 0..m {
            let ad = lin.constraints_jacobian[i * n + j];
            let f = (minus.1.values[i], rows.values[i], plus.1.values[i]);
            let what = || {
                format!(
                    "{}: {} wrt {}",
                    case.label,
                    row_name(i),
                    variable(j, points)
                )
            };
            let verdict = judge(ad, f, steps, TOLERANCE);
            tally.note(verdict, Some(rows.families[i]), class, what);
        }
    }
    tally
}

fn check_all<P: Subject>(what: &str, cases: &[Case<P>], exempt: Option<Family>) -> Tally {
    let tally = cases
        .par_iter()
        .map(|c| check_case(c, exempt))
        .reduce(Tally::default, Tally::merge);
    println!("{}", tally.report(what));
    if let Some(f) = tally.exempt {
        println!(
            "  exempt family {}: {} failing entries\n    {}",
            f.name(),
            tally.exempt_failures,
            tally.exempt_examples.join("\n    ")
        );
    }
    tally
}

/// The verdict on a tally: no failure, few kinks, values equal to the
/// plain simulation (rows plus the backoff) to rounding.
fn assert_tally(what: &str, tally: &Tally, expected_points: usize) {
    assert_eq!(tally.points, expected_points);
    assert!(
        tally.failures.is_empty(),
        "{what}: {} entries disagree with central differences, e.g.\n{}",
        tally.failure_count,
        tally.failures.join("\n")
    );
    let skipped = tally.kinks + tally.structural_entries;
    assert!(
        (skipped as f64) < 0.01 * tally.compared as f64,
        "{what}: {skipped} of {} entries skipped as kinks",
        tally.compared
    );
    assert!(
        tally.terms_value_error <= 1e-11,
        "{what}: terms differ from the plain simulation by {:e}",
        tally.terms_value_error
    );
    assert!(
        tally.rows_value_error <= 1e-11,
        "{what}: rows differ from the plain simulation plus the backoff by {:e}",
        tally.rows_value_error
    );
}

/// Phase 2: dual Jacobians of the terms and of every constraint row equal
/// central differences; values equal the plain simulation plus the backoff.
#[test]
fn phase2_jacobians_match_central_differences() {
    let cases = all_phase2_cases();
    let tally = check_all("phase 2", &cases, None);
    assert_tally("phase 2", &tally, 3 * POINTS_PER_SCENARIO);
}

/// The whole method at points that make contact: the same checks.
#[test]
fn whole_jacobians_match_central_differences() {
    let cases = all_whole_cases();
    let tally = check_all("whole", &cases, None);
    assert_tally("whole", &tally, 3 * POINTS_PER_SCENARIO);
}

/// Whole-method points that make no contact: controls from the whole box.
fn no_contact_cases(count_per_scenario: usize) -> Vec<Case<Whole>> {
    let mut cases = Vec::new();
    for (k, name) in SCENARIOS.iter().enumerate() {
        let s = scenario(name, Some(ALL_ROWS));
        let problem = whole_problem(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(300 + k as u64);
        let mut found = 0;
        while found < count_per_scenario {
            let mut x = controls(&mut rng, &problem, 1.0);
            let (lo, hi) = problem.final_time_box();
            x.push(final_time(&mut rng, lo, hi));
            if problem.record(&x).0.contact_time.is_some() {
                continue;
            }
            cases.push(Case {
                label: format!("{name} whole without contact #{found}"),
                problem: problem.clone(),
                x,
                backoff: 2.0 * s.sqp.solver.feasibility_tolerance,
            });
            found += 1;
        }
    }
    cases
}

/// The whole method where the UAAV never makes contact: every row but the
/// miss distance (Eq. 7's row after the loop) matches central differences;
/// the miss distance row is checked by
/// `whole_miss_distance_row_has_its_gradient`.
#[test]
fn whole_jacobians_without_contact_match_central_differences() {
    let cases = no_contact_cases(2);
    let tally = check_all("whole without contact", &cases, Some(Family::Contact));
    assert_tally("whole without contact", &tally, cases.len());
}

/// Without contact the whole method's Eq. 7 row is the miss distance, the
/// smallest contact value over the sampling moments; its value moves with
/// every control and with tf, and so must its dual gradient, or a
/// refinement started from a particle that misses (refine_whole does
/// start from one) sees a violated row it cannot reduce to first order.
/// Every entry of the row must match the central difference of the plain
/// simulation's row, no kink skipped. (The row was once emitted as a
/// constant, with a zero gradient; this test guards the fix.)
#[test]
fn whole_miss_distance_row_has_its_gradient() {
    let cases = no_contact_cases(2);
    let mut failures = Vec::new();
    for case in &cases {
        let (p, x) = (&case.problem, &case.x);
        let n = p.dim();
        let (_, rows) = p.plain(x);
        let i = rows
            .families
            .iter()
            .position(|&f| f == Family::Contact)
            .expect("the miss distance row");
        let mut lin = Linearization::for_problem(p);
        p.linearize(x, &mut lin);
        let gradient = &lin.constraints_jacobian[i * n..(i + 1) * n];
        for (j, &dual) in gradient.iter().enumerate() {
            let (mut fp, mut fm) = (0.0, 0.0);
            let steps = probe(x, j, step(x, j), |side, xs| {
                let value = p.plain(xs).1.values[i];
                match side {
                    Side::Plus => fp = value,
                    Side::Minus => fm = value,
                }
            });
            let fd = steps.central(fm, fp);
            if relative_error(dual, fd) > TOLERANCE {
                failures.push(format!(
                    "{}: contact (miss) row {i} wrt {}: dual {:e}, central {fd:e}",
                    case.label,
                    variable(j, (n - 1) / 6),
                    dual
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} entries wrong, e.g.\n{}",
        failures.len(),
        failures[..failures.len().min(10)].join("\n")
    );
}

// ---------------------------------------------------------------------------
// The smooth region in the final time
// ---------------------------------------------------------------------------

/// The box of `smooth_region` at `x` with the final time set to `tf`.
fn region(p: &impl Smooth, x: &mut [f64], tf: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    x[n - 1] = tf;
    let (mut lower, mut upper) = (vec![0.0; n], vec![0.0; n]);
    p.smooth_region(x, &mut lower, &mut upper);
    (lower, upper)
}

/// Checks `smooth_region` of `p` at several final times: (tf, lower, upper).
fn check_region<P: Subject>(what: &str, p: &P, dt: f64, expected: &[(f64, f64, f64)]) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = p.dim();
    let mut x = controls(&mut rng, p, 1.0);
    x.push(0.0);
    for &(tf, lo, hi) in expected {
        let (lower, upper) = region(p, &mut x, tf);
        assert_eq!(&lower[..n - 1], &p.lower()[..n - 1], "{what}: tf {tf}");
        assert_eq!(&upper[..n - 1], &p.upper()[..n - 1], "{what}: tf {tf}");
        assert!(
            (lower[n - 1] - lo).abs() < 1e-12 && (upper[n - 1] - hi).abs() < 1e-12,
            "{what}: tf {tf}: box [{}, {}], expected [{lo}, {hi}]",
            lower[n - 1],
            upper[n - 1]
        );
        assert!(lower[n - 1] <= tf && tf <= upper[n - 1], "{what}: tf {tf}");
        // Inside its sampling interval ((k−1)Δt, kΔt] the number of
        // sampling moments stays that of tf; one more Δt-step starts just
        // past the interval, one fewer at its lower end.
        let on_edge = (tf / dt - (tf / dt).round()).abs() < 1e-9;
        if !on_edge {
            let count = |t: f64| {
                let mut y = x.clone();
                y[n - 1] = t;
                p.moments(&y)
            };
            let here = count(tf);
            for t in [lo + 1e-6 * dt, 0.5 * (lo + hi), hi] {
                assert_eq!(count(t), here, "{what}: moments at {t} (tf {tf})");
            }
            if hi < p.upper()[n - 1] {
                assert_eq!(count(hi + 1e-6 * dt), here + 1, "{what}: past {hi}");
            }
            if lo > p.lower()[n - 1] {
                assert_eq!(count(lo), here - 1, "{what}: at {lo}");
            }
        }
    }
}

/// With two collocation points (no interior point a sampling moment can
/// cross), tf's box is its sampling interval [(k−1)Δt, kΔt], widened to
/// [(k−1)Δt, (k+1)Δt] when tf sits on kΔt, cut to the global bounds;
/// every other variable keeps its global bounds.
#[test]
fn smooth_region_boxes_the_final_time_to_its_sampling_interval() {
    let s = scenario("static", None);
    let start = (
        hand_built_start(&mut ChaCha8Rng::seed_from_u64(1)),
        s.auv.start.state(),
    );
    let phase2 = Phase2::new(&s, 2, start, 16.0, s.true_track()).with_rows(row_budget(&s));
    let common = [
        (37.4, 37.0, 38.0),
        (37.0, 36.0, 38.0),
        (37.0 + 1e-7, 37.0, 38.0),
        (37.0 - 1e-7, 36.0, 37.0),
        (20.5, 20.0, 21.0),
        (20.0, 20.0, 21.0),
        (45.999, 45.0, 46.0),
    ];
    let mut p2 = common.to_vec();
    p2.extend([(69.5, 69.0, 70.0), (70.0, 69.0, 70.0)]);
    check_region("phase 2", &phase2, 1.0, &p2);
    let mut w = common.to_vec();
    w.extend([
        (159.5, 159.0, 160.0),
        (160.0, 159.0, 160.0),
        (70.0, 69.0, 71.0),
    ]);
    check_region(
        "whole",
        &Whole::new(&s, 2, planner_track(&s, 0.0).track).with_rows(row_budget(&s)),
        1.0,
        &w,
    );

    // A sampling interval of 0.5 s.
    let mut half = crate::support::edited("static", &[("dt_s = 1.0", "dt_s = 0.5")]);
    (half.phase2.tf_min_s, half.phase2.tf_max_s) = (Some(20.0), Some(70.0));
    (half.whole.tf_min_s, half.whole.tf_max_s) = (Some(20.0), Some(160.0));
    let fine = [
        (37.3, 37.0, 37.5),
        (37.7, 37.5, 38.0),
        (37.5, 37.0, 38.0),
        (20.25, 20.0, 20.5),
    ];
    let phase2 = Phase2::new(&half, 2, start, 16.0, half.true_track()).with_rows(row_budget(&half));
    check_region("phase 2, dt 0.5", &phase2, 0.5, &fine);
    check_region(
        "whole, dt 0.5",
        &Whole::new(&half, 2, planner_track(&half, 0.0).track).with_rows(row_budget(&half)),
        0.5,
        &fine,
    );
}

/// With interior collocation points the box is narrowed further to the
/// stretch between two final times at which a sampling moment crosses a
/// point (the interpolation's kinks in tf): it lies inside the sampling
/// interval, contains tf, and each end is a crossing or the interval's end.
#[test]
fn smooth_region_stops_at_collocation_crossings() {
    let s = scenario("static", None);
    let start = (
        hand_built_start(&mut ChaCha8Rng::seed_from_u64(1)),
        s.auv.start.state(),
    );
    let p = Phase2::new(&s, s.collocation.points, start, 16.0, s.true_track())
        .with_rows(row_budget(&s));
    let nodes: Vec<f64> = uaav_auv_bench::transcription::Collocation::new(s.collocation.points)
        .nodes()
        .to_vec();
    let is_crossing = |tf: f64| {
        (1..=80).any(|k| {
            nodes[1..nodes.len() - 1]
                .iter()
                .any(|u| ((k as f64) / u - tf).abs() < 1e-9)
        })
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut x = controls(&mut rng, &p, 1.0);
    x.push(0.0);
    for tf in [21.3, 33.33, 47.9, 60.05] {
        let n = x.len();
        let (lower, upper) = region(&p, &mut x, tf);
        let (lo, hi) = (lower[n - 1], upper[n - 1]);
        assert!(lo <= tf && tf <= hi, "tf {tf}: [{lo}, {hi}]");
        assert!(
            lo >= tf.ceil() - 1.0 - 1e-12 && hi <= tf.ceil() + 1e-12,
            "tf {tf}: [{lo}, {hi}] leaves its interval"
        );
        assert!(
            hi - lo < 1.0,
            "tf {tf}: crossings should narrow [{lo}, {hi}]"
        );
        assert!(
            is_crossing(lo) || (lo - (tf.ceil() - 1.0)).abs() < 1e-12,
            "tf {tf}: lower end {lo}"
        );
        assert!(
            is_crossing(hi) || (hi - tf.ceil()).abs() < 1e-12,
            "tf {tf}: upper end {hi}"
        );
    }
}

// ---------------------------------------------------------------------------
// The most active rows
// ---------------------------------------------------------------------------

/// Checks that the bundled problem `small` (60 slots) keeps, at `x`, the 60
/// largest rows of `big` (every row), ties to the earlier, in emission
/// order, with their gradients, and so the largest violation. Returns the
/// kept rows and how many rows tied with the cut were dropped.
fn check_selection<P: Subject>(
    label: &str,
    small: &P,
    big: &P,
    x: &[f64],
    backoff: f64,
) -> (Vec<usize>, usize) {
    let n = small.dim();
    let slots = small.n_constraints();
    assert_eq!(slots, 60, "{label}: the bundled constraint_rows");
    let (_, rows) = big.plain(x);
    let raw = &rows.values;
    let m = raw.len();
    assert!(m > slots, "{label}: only {m} rows");
    let mut ls = Linearization::for_problem(small);
    let mut lb = Linearization::for_problem(big);
    small.linearize(x, &mut ls);
    big.linearize(x, &mut lb);
    assert_eq!(ls.terms, lb.terms, "{label}");
    assert_eq!(ls.terms_jacobian, lb.terms_jacobian, "{label}");

    // The 60 largest values (before the backoff) of all m rows, ties to
    // the earlier, in emission order.
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| raw[b].total_cmp(&raw[a]).then(a.cmp(&b)));
    let mut keep = order[..slots].to_vec();
    keep.sort_unstable();
    for (slot, &i) in keep.iter().enumerate() {
        assert_eq!(
            ls.constraints[slot].to_bits(),
            lb.constraints[i].to_bits(),
            "{label}: slot {slot} should hold row {i} ({})",
            rows.families[i].name()
        );
        assert_eq!(
            ls.constraints_jacobian[slot * n..(slot + 1) * n],
            lb.constraints_jacobian[i * n..(i + 1) * n],
            "{label}: gradient of slot {slot} (row {i})"
        );
        let offset = if depends_not(&ls, slot, n) {
            0.0
        } else {
            backoff
        };
        assert!(
            (ls.constraints[slot] - raw[i] - offset).abs() <= 1e-11 * raw[i].abs().max(1.0),
            "{label}: slot {slot}: {} is not row {i}'s {} plus {offset}",
            ls.constraints[slot],
            raw[i]
        );
    }
    // Independently of the order used above: nothing dropped beats a kept row.
    let cut = keep.iter().map(|&i| raw[i]).fold(f64::INFINITY, f64::min);
    let dropped: Vec<usize> = (0..m).filter(|i| keep.binary_search(i).is_err()).collect();
    assert!(dropped.iter().all(|&i| raw[i] <= cut), "{label}");
    // The largest violation is among them.
    let largest = (0..m).max_by(|&a, &b| raw[a].total_cmp(&raw[b])).unwrap();
    assert!(keep.contains(&largest), "{label}: row {largest} dropped");
    let tied = dropped.iter().filter(|&&i| raw[i] == cut).count();
    (keep, tied)
}

/// With the bundled 60 slots the kept rows are the 60 largest of the full
/// set at the same point, in emission order, gradients included.
#[test]
fn the_bundled_slots_keep_the_most_active_rows() {
    for (k, name) in SCENARIOS.iter().enumerate() {
        let (small, big) = (scenario(name, None), scenario(name, Some(ALL_ROWS)));
        assert_eq!(small.sqp.solver.feasibility_tolerance, 1e-6);
        let cs = phase2_cases(name, &small, 400 + k as u64, 6);
        let cb = phase2_cases(name, &big, 400 + k as u64, 6);
        for (a, b) in cs.iter().zip(&cb) {
            assert_eq!(a.x, b.x);
            check_selection(&a.label, &a.problem, &b.problem, &a.x, a.backoff);
        }
        let cs = whole_cases(name, &small, 500 + k as u64, 4);
        let cb = whole_cases(name, &big, 500 + k as u64, 4);
        for (a, b) in cs.iter().zip(&cb) {
            assert_eq!(a.x, b.x);
            check_selection(&a.label, &a.problem, &b.problem, &a.x, a.backoff);
        }
    }
}

/// Ties at the cut go to the earlier rows: a static AUV's speed rows are
/// all exactly 0 (Eq. 10 active at V = 0), more of them than the slots
/// left after the violated rows, and the earliest fill the slots.
#[test]
fn ties_at_the_cut_keep_the_earlier_rows() {
    let (small, big) = (scenario("static", None), scenario("static", Some(ALL_ROWS)));
    let uaav = State {
        position: [-1000.0, 130.0, 15.0],
        speed: 25.0,
        theta: 0.0,
        phi: 0.0,
    };
    let make = |s: &Scenario| {
        let start = (uaav, s.auv.start.state());
        Phase2::new(s, s.collocation.points, start, 16.0, s.true_track()).with_rows(row_budget(s))
    };
    let (ps, pb) = (make(&small), make(&big));
    let mut x = vec![0.0; pb.dim()];
    x[pb.dim() - 1] = 65.5;
    let backoff = 2.0 * small.sqp.solver.feasibility_tolerance;
    let (keep, tied) = check_selection("ties", &ps, &pb, &x, backoff);
    let (_, rows) = pb.plain(&x);
    let positive = rows.values.iter().filter(|&&v| v > 0.0).count();
    let zeros: Vec<usize> = (0..rows.values.len())
        .filter(|&i| rows.values[i] == 0.0)
        .collect();
    assert!(zeros.iter().all(|&i| rows.families[i] == Family::SpeedAuv));
    assert!(
        positive < 60 && positive + zeros.len() > 60,
        "{positive} violated, {} at zero",
        zeros.len()
    );
    assert_eq!(tied, positive + zeros.len() - 60, "dropped ties");
    let kept_zeros: Vec<usize> = keep.iter().copied().filter(|i| zeros.contains(i)).collect();
    assert_eq!(kept_zeros, zeros[..60 - positive], "the earliest zeros");
    println!(
        "ties: {positive} violated rows, {} tied at 0, the first {} kept",
        zeros.len(),
        kept_zeros.len()
    );
}
