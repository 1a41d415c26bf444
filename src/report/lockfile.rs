//! Versions of the crates behind the numbers, read from `Cargo.lock`.

/// The crates whose versions a report names.
pub const KEY_CRATES: [&str; 7] = [
    "clarabel",
    "faer",
    "nalgebra",
    "num-dual",
    "rand_chacha",
    "rayon",
    "criterion",
];

/// `name version` of each of [`KEY_CRATES`] found in the lock file text
/// (every version, when a crate appears more than once).
pub fn crate_versions(lock: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut name: Option<&str> = None;
    for line in lock.lines() {
        if let Some(n) = line.strip_prefix("name = ") {
            name = Some(n.trim_matches('"'));
        } else if let (Some(v), Some(n)) = (line.strip_prefix("version = "), name.take()) {
            if KEY_CRATES.contains(&n) {
                found.push(format!("{n} {}", v.trim_matches('"')));
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    #[test]
    fn reads_names_and_versions() {
        let lock = "[[package]]\nname = \"clarabel\"\nversion = \"0.11.1\"\n\n[[package]]\nname = \"other\"\nversion = \"1.0.0\"\n";
        assert_eq!(
            super::crate_versions(lock),
            vec!["clarabel 0.11.1".to_string()]
        );
    }
}
