//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::Path;
use uaav_auv_bench::scenario::Scenario;

/// A bundled scenario by name.
pub fn bundled(name: &str) -> Scenario {
    Scenario::load(Path::new(&format!("scenarios/{name}.toml"))).expect("bundled scenario loads")
}

/// A bundled scenario with some of its text replaced; panics when a
/// pattern is absent, so a test cannot silently test the original.
pub fn edited(name: &str, replacements: &[(&str, &str)]) -> Scenario {
    let path = format!("scenarios/{name}.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in replacements {
        assert!(text.contains(from), "pattern {from:?} not in {path}");
        text = text.replacen(from, to, 1);
    }
    Scenario::parse(&text, Path::new(&path)).expect("edited scenario is valid")
}
