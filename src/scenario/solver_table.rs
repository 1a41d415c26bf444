//! Scenario tables that hold a solver crate's own settings beside the
//! harness's keys (`[pso]`, `[sqp]`): each key goes to the struct that
//! declares it, both refusing unknown keys, and an error inside either
//! names its key's dotted path (serde's `flatten` would lose it).

use serde::de::{DeserializeOwned, Error};
use serde::{Deserialize, Deserializer};

/// The start of a nested error's message: "field `<path>`: <reason>",
/// turned back into a dotted path by [`super::validation::field_of_error`].
pub(super) const NESTED: &str = "field `";

/// Splits a table into the harness's keys (`harness_keys`, into `H`) and
/// the rest (the solver's, into `S`).
pub(super) fn split<'de, D, H, S>(d: D, harness_keys: &[&str]) -> Result<(H, S), D::Error>
where
    D: Deserializer<'de>,
    H: DeserializeOwned,
    S: DeserializeOwned,
{
    let table = toml::Table::deserialize(d)?;
    let (harness, solver): (toml::Table, toml::Table) = table
        .into_iter()
        .partition(|(key, _)| harness_keys.contains(&key.as_str()));
    let others = harness_keys
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>();
    let also = format!(", or the harness's {}", others.join(", "));
    Ok((nested(harness, "")?, nested(solver, &also)?))
}

/// Deserialises `table`; an unknown key's message lists `also`'s keys too.
fn nested<T: DeserializeOwned, E: Error>(table: toml::Table, also: &str) -> Result<T, E> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        let mut reason = e.inner().message().to_string();
        if reason.starts_with("unknown field") {
            reason.push_str(also);
        }
        if path == "." {
            E::custom(reason)
        } else {
            E::custom(format!("{NESTED}{path}`: {reason}"))
        }
    })
}
