//! Helpers shared by the test modules: the bundled scenarios as files,
//! text and values, and edits of a bundled file's text that must hit.

pub mod central;
pub mod cli;

use std::path::{Path, PathBuf};
use uaav_auv_bench::scenario::Scenario;

/// `rel` inside the crate's folder.
pub fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The path of the bundled scenario `name` (`scenarios/<name>.toml`).
pub fn scenario_path(name: &str) -> PathBuf {
    manifest(&format!("scenarios/{name}.toml"))
}

/// The text of the bundled scenario `name`.
pub fn scenario_text(name: &str) -> String {
    let path = scenario_path(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()))
}

/// The text of `scenarios/static.toml`, the file most edits start from.
pub fn static_text() -> String {
    scenario_text("static")
}

/// A bundled scenario by name.
pub fn bundled(name: &str) -> Scenario {
    Scenario::load(&scenario_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Every bundled scenario file (`scenarios/*.toml`), sorted.
pub fn scenario_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(manifest("scenarios"))
        .expect("scenarios directory")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// `text` with `from` replaced by `to`; panics unless `from` occurs exactly
/// once and the replacement changes the text, so that a test cannot pass
/// on an unedited file.
pub fn edit(text: &str, from: &str, to: &str) -> String {
    let n = text.matches(from).count();
    assert_eq!(n, 1, "`{from}` occurs {n} times, expected once");
    let edited = text.replacen(from, to, 1);
    assert_ne!(edited, text, "replacement of `{from}` changed nothing");
    edited
}

/// Several [`edit`]s in turn.
pub fn edits(text: &str, pairs: &[(&str, &str)]) -> String {
    pairs
        .iter()
        .fold(text.to_string(), |t, (from, to)| edit(&t, from, to))
}

/// The bundled scenario `name` with [`edits`] applied, parsed and
/// validated (under its own path); panics when the result is refused.
pub fn edited(name: &str, pairs: &[(&str, &str)]) -> Scenario {
    let text = edits(&scenario_text(name), pairs);
    Scenario::parse(&text, &scenario_path(name)).unwrap_or_else(|e| panic!("{e}"))
}
