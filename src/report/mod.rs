//! Report writers: trajectory CSVs and Markdown summaries under `reports/`.

mod between;
pub mod closed_loop;
pub mod files;
pub mod journal;
pub mod lockfile;
pub mod paper;
pub mod plots;
pub mod readme;
pub mod runs_csv;
pub mod stats;
pub mod summary;
pub mod trajectory;

pub use files::write_atomic;
pub use summary::summary_markdown;
pub use trajectory::trajectory_csv;

use crate::model::Family;
use crate::transcription::Violations;

/// `value` with `digits` decimals, or `—` when absent.
pub fn fmt_opt(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "—".to_string(), |v| format!("{v:.digits$}"))
}

/// A family's worst violation with its verdict.
pub fn fmt_violation(v: &Violations, family: Family) -> String {
    if !v.applied(family) {
        return "n/a".to_string();
    }
    let w = v.worst(family);
    let mark = if w <= 0.0 { "ok" } else { "**VIOLATED**" };
    format!("{w:.3e} {mark}")
}
