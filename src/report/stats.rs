//! Statistics of the benchmark per scenario × method × solver, computed
//! from `runs.csv` rows only. Success is the harness's verdict from the
//! re-simulated trajectory (feasible and hit), never a solver's status.

use super::runs_csv::RunRow;
use crate::harness::{Method, Solver};

/// Gap targets (m) whose attainment is counted.
pub const GAP_TARGETS_M: [f64; 4] = [1e-1, 1e-2, 1e-3, 1e-4];

/// Shift (s) of the shifted geometric mean of wall times.
pub const TIME_SHIFT_S: f64 = 1.0;

/// Statistics of one group of runs.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupStats {
    pub scenario: String,
    pub method: Method,
    pub solver: Solver,
    pub runs: usize,
    pub failed_runs: usize,
    /// Verified feasible and hit.
    pub successes: usize,
    pub feasible: usize,
    /// Runs whose solver's own claim of feasibility matches the verdict.
    pub claims_agreeing: usize,
    /// Gaps of the feasible runs, ascending.
    pub gaps: Vec<f64>,
    /// Runs reaching each of [`GAP_TARGETS_M`].
    pub reaching: [usize; 4],
    /// Shifted geometric mean of total wall time, failures charged `time_limit_s`.
    pub time_sgm_s: f64,
    /// The same for the solver time apart from Clarabel's set-up.
    pub solve_time_sgm_s: f64,
    pub evaluations_median: f64,
}

impl GroupStats {
    /// Share of runs that succeeded.
    pub fn success_rate(&self) -> f64 {
        ratio(self.successes, self.runs)
    }
    /// Share of runs whose solver claim agrees with the verdict.
    pub fn agreement_rate(&self) -> f64 {
        ratio(self.claims_agreeing, self.runs)
    }
    /// Quantile `q` of the feasible gaps (linear interpolation).
    pub fn gap_quantile(&self, q: f64) -> Option<f64> {
        quantile(&self.gaps, q)
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// Quantile of sorted values, linearly interpolated; `None` when empty.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64))
}

/// Shifted geometric mean `exp(mean(ln(t + s))) − s`.
pub fn shifted_geometric_mean(times: &[f64], shift: f64) -> f64 {
    if times.is_empty() {
        return 0.0;
    }
    let mean = times.iter().map(|t| (t + shift).ln()).sum::<f64>() / times.len() as f64;
    mean.exp() - shift
}

/// Groups `rows` by scenario, method and solver (in row order of first
/// appearance) and computes their statistics; a failed or unsuccessful run
/// is charged `time_limit_s`.
pub fn group_stats(rows: &[RunRow], time_limit_s: f64) -> Vec<GroupStats> {
    let mut keys: Vec<(String, Method, Solver)> = Vec::new();
    for r in rows {
        let key = (r.scenario.clone(), r.method, r.solver);
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    keys.into_iter()
        .map(|key| {
            let group: Vec<&RunRow> = rows
                .iter()
                .filter(|r| (&r.scenario, &r.method, &r.solver) == (&key.0, &key.1, &key.2))
                .collect();
            stats_of(key, &group, time_limit_s)
        })
        .collect()
}

fn stats_of(key: (String, Method, Solver), group: &[&RunRow], time_limit_s: f64) -> GroupStats {
    let success = |r: &RunRow| r.status == "ok" && r.feasible && r.hit;
    let mut gaps: Vec<f64> = group
        .iter()
        .filter(|r| r.feasible)
        .filter_map(|r| r.gap)
        .collect();
    gaps.sort_by(f64::total_cmp);
    let reaching = GAP_TARGETS_M.map(|t| gaps.iter().filter(|&&g| g <= t).count());
    let charged = |r: &RunRow, t: f64| if success(r) { t } else { time_limit_s };
    let times: Vec<f64> = group.iter().map(|r| charged(r, r.time_total_s)).collect();
    let solve_times: Vec<f64> = group
        .iter()
        .map(|r| charged(r, r.time_total_s - r.time_sqp_setup_s))
        .collect();
    let mut evaluations: Vec<f64> = group.iter().map(|r| r.evaluations as f64).collect();
    evaluations.sort_by(f64::total_cmp);
    GroupStats {
        scenario: key.0,
        method: key.1,
        solver: key.2,
        runs: group.len(),
        failed_runs: group.iter().filter(|r| r.status != "ok").count(),
        successes: group.iter().filter(|r| success(r)).count(),
        feasible: group.iter().filter(|r| r.feasible).count(),
        claims_agreeing: group
            .iter()
            .filter(|r| r.claimed_feasible == r.feasible)
            .count(),
        gaps,
        reaching,
        time_sgm_s: shifted_geometric_mean(&times, TIME_SHIFT_S),
        solve_time_sgm_s: shifted_geometric_mean(&solve_times, TIME_SHIFT_S),
        evaluations_median: quantile(&evaluations, 0.5).unwrap_or(0.0),
    }
}

/// Empirical distribution of gaps across seeds: for each threshold τ of
/// `thresholds`, the share of runs (all runs, failures included) whose gap
/// is at most τ.
pub fn gap_ecdf(stats: &GroupStats, thresholds: &[f64]) -> Vec<f64> {
    thresholds
        .iter()
        .map(|&t| ratio(stats.gaps.iter().filter(|&&g| g <= t).count(), stats.runs))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_sorted_values() {
        let v = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(8.0));
        assert!((quantile(&v, 0.5).unwrap() - 3.0).abs() < 1e-12);
        assert!((quantile(&v, 0.25).unwrap() - 1.75).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn shifted_geometric_mean_matches_hand_values() {
        // (1+1)(3+1) = 8, sqrt = 2.828..., minus 1.
        let m = shifted_geometric_mean(&[1.0, 3.0], 1.0);
        assert!((m - (8f64.sqrt() - 1.0)).abs() < 1e-12);
        assert!((shifted_geometric_mean(&[5.0, 5.0, 5.0], 1.0) - 5.0).abs() < 1e-12);
    }
}
