//! Property test of bad input (issue 11, part 3): the bundled scenario
//! files, mutated at random — numbers set to extremes, NaN, infinities,
//! negative, zero or huge; fields removed, duplicated or added; types
//! swapped; text cut short — must never panic. Each mutant is loaded and
//! validated; a refusal must read `<file>: field `<dotted.path>`: <reason>`
//! on one line; a mutant that loads goes through the work limits and, on a
//! subset, a tiny solve (swarm 4, 2 iterations, 4 points, PSO only, one
//! thread). Seeded (ChaCha8), so every case is reproducible.
//!
//! `cargo test --release --test it scenario_fuzz` runs the fast variant;
//! `cargo test --release --test it -- --ignored scenario_fuzz` the long
//! one (10^6 cases).
//!
//! The caught panics are kept quiet by a panic hook that is silent only
//! on the fuzz's own threads (see [`quiet_on_marked_threads`]), so that
//! the other tests of this binary, running beside it, keep their messages.

use crate::support::scenario_text;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Once;
use toml::{Table, Value};
use uaav_auv_bench::harness::{run_two_phase, run_whole, Overrides, RunSettings};
use uaav_auv_bench::limits::{self, LIMITS};
use uaav_auv_bench::scenario::{Scenario, ScenarioError};

const BUNDLED: [&str; 3] = ["static", "moving-known", "moving-kalman"];

/// One step into a TOML document: a table key or an array index.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

/// Every path to a value in `v` (tables, arrays and leaves).
fn paths(v: &Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        Value::Table(t) => {
            for (k, child) in t {
                here.push(Step::Key(k.clone()));
                out.push(here.clone());
                paths(child, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                here.push(Step::Index(i));
                out.push(here.clone());
                paths(child, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

/// The value at `path`.
fn at<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, step| match (v, step) {
        (Value::Table(t), Step::Key(k)) => t.get_mut(k),
        (Value::Array(a), Step::Index(i)) => a.get_mut(*i),
        _ => None,
    })
}

/// Removes the value at `path`.
fn remove(v: &mut Value, path: &[Step]) {
    let Some((last, parent)) = path.split_last() else {
        return;
    };
    match (at(v, parent), last) {
        (Some(Value::Table(t)), Step::Key(k)) => {
            t.remove(k);
        }
        (Some(Value::Array(a)), Step::Index(i)) if *i < a.len() => {
            a.remove(*i);
        }
        _ => {}
    }
}

/// Duplicates the value at `path` inside its array, or adds an unknown
/// key beside it in its table.
fn duplicate(v: &mut Value, path: &[Step], rng: &mut ChaCha8Rng) {
    let Some((last, parent)) = path.split_last() else {
        return;
    };
    match (at(v, parent), last) {
        (Some(Value::Table(t)), Step::Key(k)) => {
            let copy = t.get(k).cloned().unwrap_or(Value::Integer(1));
            let name = if rng.random_bool(0.5) {
                format!("{k}_copy")
            } else {
                "bogus".to_string()
            };
            t.insert(name, copy);
        }
        (Some(Value::Array(a)), Step::Index(i)) if *i < a.len() => {
            let copy = a[*i].clone();
            a.insert(*i, copy);
        }
        _ => {}
    }
}

/// An extreme or odd number.
fn extreme(rng: &mut ChaCha8Rng, old: Option<f64>) -> Value {
    let floats = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        -1.0,
        1.0,
        1e308,
        -1e308,
        1e-308,
        5e-324,
        1e-9,
        1e9,
        1e12,
        -1e12,
    ];
    let ints = [0, -1, 1, 2, 3, 100_000_000, i64::MAX, i64::MIN, -100];
    match rng.random_range(0..4) {
        0 => Value::Float(floats[rng.random_range(0..floats.len())]),
        1 => Value::Integer(ints[rng.random_range(0..ints.len())]),
        2 => {
            let sign = if rng.random_bool(0.3) { -1.0 } else { 1.0 };
            Value::Float(sign * 10f64.powf(rng.random_range(-12.0..12.0)))
        }
        _ => {
            let factor = 10f64.powi(rng.random_range(-6..=6));
            let sign = if rng.random_bool(0.2) { -1.0 } else { 1.0 };
            Value::Float(sign * old.unwrap_or(1.0) * factor)
        }
    }
}

/// A value of another type than `old`.
fn swapped(rng: &mut ChaCha8Rng, old: &Value) -> Value {
    match (old, rng.random_range(0..7)) {
        (Value::Integer(i), 0) => Value::Float(*i as f64),
        (Value::Float(f), 0) => Value::Integer(*f as i64),
        (_, 1) => Value::String("x".into()),
        (_, 2) => Value::Boolean(true),
        (_, 3) => Value::Array(vec![]),
        (_, 4) => Value::Array(vec![Value::String("a".into()), Value::Integer(1)]),
        (_, 5) => {
            let mut t = Table::new();
            t.insert("a".into(), Value::Integer(1));
            Value::Table(t)
        }
        _ => Value::Datetime("1979-05-27T07:32:00Z".parse().expect("a datetime")),
    }
}

/// An odd string: empty, path-like, or another choice's name.
fn odd_string(rng: &mut ChaCha8Rng) -> Value {
    let s = [
        "", " ", "../x", "flat", "graded", "kalman", "exact", "gentle",
    ];
    Value::String(s[rng.random_range(0..s.len())].to_string())
}

/// One random mutation of the document `doc`.
fn mutate(doc: &mut Value, rng: &mut ChaCha8Rng) {
    let mut all = Vec::new();
    paths(doc, &mut Vec::new(), &mut all);
    let path = all[rng.random_range(0..all.len())].clone();
    let kind = rng.random_range(0..10);
    match kind {
        0 => remove(doc, &path),
        1 => duplicate(doc, &path, rng),
        _ => {
            let Some(v) = at(doc, &path) else { return };
            *v = match (kind, &*v) {
                (2..=5, Value::Integer(i)) => extreme(rng, Some(*i as f64)),
                (2..=5, Value::Float(f)) => extreme(rng, Some(*f)),
                (2..=5, Value::String(_)) => odd_string(rng),
                (2..=5, Value::Boolean(b)) => Value::Boolean(!b),
                (6..=7, old) => swapped(rng, old),
                _ => extreme(rng, None),
            };
        }
    }
}

/// Text-level damage the document model cannot express: a duplicated
/// line (a duplicate key or table) or a cut.
fn damage_text(text: &mut String, rng: &mut ChaCha8Rng) {
    if rng.random_bool(0.5) {
        let lines: Vec<&str> = text.lines().collect();
        let k = rng.random_range(0..lines.len());
        let mut out: Vec<&str> = lines[..=k].to_vec();
        out.extend(&lines[k..]);
        *text = out.join("\n");
    } else {
        let mut cut = rng.random_range(0..text.len());
        while !text.is_char_boundary(cut) {
            cut -= 1;
        }
        text.truncate(cut);
    }
}

/// What the fuzz saw.
#[derive(Debug, Default)]
struct Stats {
    cases: usize,
    loaded: usize,
    refused: usize,
    over_limits: usize,
    solved: usize,
    panics: Vec<String>,
    bad_messages: Vec<String>,
}

/// The case's mutated text: 1 to 3 document mutations, sometimes text damage.
fn mutant(sources: &[(String, Value)], rng: &mut ChaCha8Rng) -> (String, String) {
    let (name, doc) = &sources[rng.random_range(0..sources.len())];
    let mut doc = doc.clone();
    for _ in 0..rng.random_range(1..=3) {
        mutate(&mut doc, rng);
    }
    let mut text = toml::to_string(&doc).unwrap_or_default();
    if rng.random_bool(0.05) {
        damage_text(&mut text, rng);
    }
    (name.clone(), text)
}

/// Checks the form of a refusal: `<file>: field `<path>`: <reason>`.
fn check_refusal(err: &ScenarioError, file: &Path) -> Result<(), String> {
    let shown = err.to_string();
    let ScenarioError::Invalid { field, reason, .. } = err else {
        return Err(format!("not an Invalid error: {shown}"));
    };
    let expected = format!("{}: field `{field}`: {reason}", file.display());
    let plain = !field.is_empty() && field != "." && !field.contains(char::is_whitespace);
    if shown != expected || shown.contains('\n') || reason.trim().is_empty() {
        return Err(format!("badly formed: {shown:?}"));
    }
    if !plain && field != "(document)" {
        return Err(format!("field is no dotted path: {shown:?}"));
    }
    Ok(())
}

/// The tiny settings of a fuzz solve.
fn tiny() -> Overrides {
    Overrides {
        seed: Some(1),
        swarm_size: Some(4),
        iterations: Some(2),
        points: Some(4),
        ..Overrides::default()
    }
}

/// Limits, then (when `solve`) a tiny PSO solve of both methods.
fn exercise(s: &Scenario, solve: bool) -> Result<bool, String> {
    for o in [Overrides::default(), tiny()] {
        if let Err(r) = limits::check(s, &o, true, &LIMITS) {
            if r.field.is_empty() || r.reason.is_empty() {
                return Err(format!("empty refusal: {r:?}"));
            }
        }
    }
    if !solve || limits::check(s, &tiny(), false, &LIMITS).is_err() {
        return Ok(false);
    }
    let settings = RunSettings::new(s, &tiny());
    let _ = run_two_phase(s, &settings);
    let _ = run_whole(s, &settings);
    Ok(true)
}

thread_local! {
    /// Whether a panic on this thread is one the fuzz catches and counts.
    static QUIET: Cell<bool> = const { Cell::new(false) };
}

/// Installs, once per process, a panic hook that prints nothing on a
/// thread marked [`QUIET`] and hands every other panic to the hook it
/// replaced (libtest's default one).
fn quiet_on_marked_threads() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.get() {
                previous(info);
            }
        }));
    });
}

fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `cases` mutants from `seed`; every `solve_every`-th loaded mutant
/// (at most `max_solves`) is also solved.
fn fuzz(cases: usize, seed: u64, solve_every: usize, max_solves: usize) -> Stats {
    let sources: Vec<(String, Value)> = BUNDLED
        .iter()
        .map(|n| {
            let text = scenario_text(n);
            (
                n.to_string(),
                Value::Table(text.parse::<Table>().expect("bundled parses")),
            )
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = Stats::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .start_handler(|_| QUIET.set(true))
        .build()
        .expect("a one-thread pool");
    quiet_on_marked_threads();
    QUIET.set(true);
    for case in 0..cases {
        let (name, text) = mutant(&sources, &mut rng);
        let file = PathBuf::from(format!("fuzz/{name}-{case}.toml"));
        stats.cases += 1;
        let solve = stats.solved < max_solves && stats.loaded % solve_every == 0;
        let outcome = catch_unwind(AssertUnwindSafe(|| match Scenario::parse(&text, &file) {
            Ok(s) => pool.install(|| exercise(&s, solve)).map(Some),
            Err(e) => check_refusal(&e, &file).map(|_| None),
        }));
        match outcome {
            Ok(Ok(Some(solved))) => {
                stats.loaded += 1;
                stats.solved += usize::from(solved);
                stats.over_limits += usize::from(solve && !solved);
            }
            Ok(Ok(None)) => stats.refused += 1,
            Ok(Err(msg)) => stats.bad_messages.push(format!("case {case}: {msg}")),
            Err(p) => stats
                .panics
                .push(format!("case {case} ({name}): {}\n{text}", panic_text(&p))),
        }
    }
    QUIET.set(false);
    stats
}

fn assert_clean(stats: &Stats) {
    eprintln!(
        "fuzz: {} cases, {} loaded, {} refused, {} solved, {} over the limits, {} panics, \
         {} badly formed refusals",
        stats.cases,
        stats.loaded,
        stats.refused,
        stats.solved,
        stats.over_limits,
        stats.panics.len(),
        stats.bad_messages.len()
    );
    let summaries: Vec<&str> = stats
        .panics
        .iter()
        .map(|p| p.lines().next().unwrap_or(""))
        .collect();
    assert!(
        stats.panics.is_empty(),
        "{} panics: {summaries:#?}; first in full: {}",
        stats.panics.len(),
        stats.panics[0]
    );
    assert!(
        stats.bad_messages.is_empty(),
        "{} badly formed refusals; first: {}",
        stats.bad_messages.len(),
        stats.bad_messages[0]
    );
}

#[test]
fn mutated_scenarios_never_panic_fast() {
    let stats = fuzz(30_000, 11, 8, 400);
    assert_clean(&stats);
    assert!(stats.loaded > 100, "too few mutants load: {stats:?}");
    assert!(stats.solved >= 50, "too few tiny solves: {stats:?}");
}

#[test]
#[ignore = "long: 10^6 cases, several minutes; run with --ignored"]
fn mutated_scenarios_never_panic_long() {
    let stats = fuzz(1_000_000, 2026, 50, 5000);
    assert_clean(&stats);
}
