//! Shared by the benches: the fitted growth exponent of a scaling group.

use std::path::PathBuf;

/// Criterion's output folder: `$CRITERION_HOME`, else
/// `$CARGO_TARGET_DIR/criterion`, else `target/criterion`.
fn criterion_home() -> PathBuf {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return home.into();
    }
    let target = std::env::var_os("CARGO_TARGET_DIR").unwrap_or_else(|| "target".into());
    PathBuf::from(target).join("criterion")
}

/// The mean time (ns) criterion estimated for `group/parameter` in its
/// latest run, read from its `estimates.json`.
fn mean_ns(group: &str, parameter: &str) -> Option<f64> {
    let path = criterion_home()
        .join(group)
        .join(parameter)
        .join("new/estimates.json");
    let text = std::fs::read_to_string(path).ok()?;
    let mean = &text[text.find("\"mean\"")?..];
    let value = &mean[mean.find("\"point_estimate\":")? + "\"point_estimate\":".len()..];
    let end = value.find([',', '}'])?;
    value[..end].trim().parse().ok()
}

/// Least-squares slope of `ln y` against `ln x`: the exponent `p` of
/// `y ∝ x^p`.
pub fn fitted_exponent(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Prints the mean time of every parameter of a finished scaling group and
/// the exponent fitted to them (`time ∝ parameter^p`).
pub fn report_growth(group: &str, parameters: &[usize]) {
    let times: Option<Vec<(f64, f64)>> = parameters
        .iter()
        .map(|&p| mean_ns(group, &p.to_string()).map(|t| (p as f64, t)))
        .collect();
    let Some(times) = times else {
        eprintln!("{group}: no criterion estimates found, no exponent fitted");
        return;
    };
    let listed: Vec<String> = times
        .iter()
        .map(|(p, t)| format!("{p} -> {:.3} ms", t / 1e6))
        .collect();
    eprintln!(
        "{group}: {}; fitted exponent {:.2}",
        listed.join(", "),
        fitted_exponent(&times)
    );
}
