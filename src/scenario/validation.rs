//! Range checks of a parsed [`Scenario`]: everything serde cannot see.
//! Each check names the field in the file's own dotted path.

use crate::model::Limits;
use crate::scenario::{FinalTimeBounds, KalmanConfig, Knowledge, Scenario, Start};

type Check = Result<(), (String, String)>;

fn fail(field: &str, reason: impl Into<String>) -> Check {
    Err((field.to_string(), reason.into()))
}

fn finite(field: &str, v: f64) -> Check {
    if v.is_finite() {
        Ok(())
    } else {
        fail(field, format!("must be a finite number, got {v}"))
    }
}

fn positive(field: &str, v: f64) -> Check {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        fail(field, format!("must be positive, got {v}"))
    }
}

fn non_negative(field: &str, v: f64) -> Check {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        fail(field, format!("must not be negative, got {v}"))
    }
}

fn finite_all(field: &str, values: &[f64]) -> Check {
    values.iter().try_for_each(|&v| finite(field, v))
}

fn limits(field: &str, l: &Limits) -> Check {
    positive(&format!("{field}.q_max"), l.q_max)?;
    positive(&format!("{field}.r_max"), l.r_max)?;
    positive(&format!("{field}.a_max"), l.a_max)?;
    positive(&format!("{field}.v_max"), l.v_max)
}

fn start(field: &str, s: &Start, v_max: f64) -> Check {
    finite_all(&format!("{field}.position_m"), &s.position_m)?;
    non_negative(&format!("{field}.speed_mps"), s.speed_mps)?;
    if s.speed_mps > v_max {
        return fail(
            &format!("{field}.speed_mps"),
            format!("{} exceeds the speed limit {v_max}", s.speed_mps),
        );
    }
    finite(&format!("{field}.theta_rad"), s.theta_rad)?;
    finite(&format!("{field}.phi_rad"), s.phi_rad)
}

/// Only the bounds a file sets; absent ones are derived (final_time_box).
fn final_time(field: &str, b: &FinalTimeBounds) -> Check {
    if let Some(v) = b.tf_min_s {
        positive(&format!("{field}.tf_min_s"), v)?;
    }
    if let Some(v) = b.tf_max_s {
        positive(&format!("{field}.tf_max_s"), v)?;
    }
    if let (Some(lo), Some(hi)) = (b.tf_min_s, b.tf_max_s) {
        if lo >= hi {
            return fail(
                &format!("{field}.tf_min_s"),
                format!("bounds reversed: tf_min_s = {lo} is not below tf_max_s = {hi}"),
            );
        }
    }
    Ok(())
}

/// Every range check of the scenario, first failure first.
pub fn validate(s: &Scenario) -> Check {
    if s.name.trim().is_empty() || s.name.contains(['/', '\\']) {
        return fail("name", "must be a non-empty file-name-safe word");
    }
    mission(s)?;
    vehicles(s)?;
    target(s)?;
    environment(s)?;
    transcription(s)?;
    pso(s)?;
    super::consistency::consistent(s)?;
    closed_loop(s)
}

/// The `[closed_loop]` table: a period of whole sampling intervals, no
/// longer than the longest mission (phase 1's time limit plus the
/// whole method's largest final time), and a replan budget.
fn closed_loop(s: &Scenario) -> Check {
    let Some(c) = &s.closed_loop else {
        return Ok(());
    };
    positive("closed_loop.period_s", c.period_s)?;
    let steps = c.period_s / s.mission.dt_s;
    if (steps - steps.round()).abs() > 1e-9 * steps.max(1.0) {
        return fail(
            "closed_loop.period_s",
            format!(
                "must be a whole number of sampling intervals (mission.dt_s = {}), got {}",
                s.mission.dt_s, c.period_s
            ),
        );
    }
    let longest =
        s.phase1.max_time_s + crate::transcription::final_time_box::whole_box(s, &s.true_track()).1;
    if c.period_s >= longest {
        return fail(
            "closed_loop.period_s",
            format!(
                "{} s is not shorter than the longest mission ({longest:.1} s): it would never replan",
                c.period_s
            ),
        );
    }
    if c.sqp_max_iterations < 1 {
        return fail("closed_loop.sqp_max_iterations", "must be at least 1");
    }
    positive(
        "closed_loop.sqp_trust_radius_initial",
        c.sqp_trust_radius_initial,
    )?;
    let tolerance = "closed_loop.sqp_subproblem_tolerance";
    positive(tolerance, c.sqp_subproblem_tolerance)?;
    if c.sqp_subproblem_tolerance >= 1e-2 {
        return fail(
            tolerance,
            "must be below 1e-2 for the subproblems to mean anything",
        );
    }
    Ok(())
}

fn mission(s: &Scenario) -> Check {
    positive("mission.dt_s", s.mission.dt_s)?;
    positive("mission.strict_margin_m", s.mission.strict_margin_m)?;
    non_negative("mission.hit_tolerance_m", s.mission.hit_tolerance_m)
}

fn vehicles(s: &Scenario) -> Check {
    limits("uaav.air", &s.uaav.air)?;
    limits("uaav.water", &s.uaav.water)?;
    limits("auv.limits", &s.auv.limits)?;
    positive("uaav.v_cri_mps", s.uaav.v_cri_mps)?;
    positive("uaav.z_cri_m", s.uaav.z_cri_m)?;
    start("uaav.start", &s.uaav.start, s.uaav.air.v_max)?;
    start("auv.start", &s.auv.start, s.auv.limits.v_max)?;
    if s.uaav.start.position_m[2] >= 0.0 {
        return fail(
            "uaav.start.position_m",
            "the UAAV must start in air (z < 0; z is positive downward)",
        );
    }
    if s.auv.start.position_m[2] < s.mission.strict_margin_m {
        return fail(
            "auv.start.position_m",
            "the AUV must start under water (z > 0; z is positive downward)",
        );
    }
    Ok(())
}

fn target(s: &Scenario) -> Check {
    let t = &s.target;
    finite_all("target.position_m", &t.position_m)?;
    finite_all("target.velocity_mps", &t.velocity_mps)?;
    if t.position_m[2] < 0.0 {
        return fail(
            "target.position_m",
            "the target must not start above the surface (z ≥ 0)",
        );
    }
    positive("target.radius_m", t.radius_m)?;
    match (t.knowledge, &t.kalman) {
        (Knowledge::Kalman, None) => fail("target.kalman", "required when knowledge = \"kalman\""),
        (Knowledge::Exact, Some(_)) => {
            fail("target.kalman", "only allowed when knowledge = \"kalman\"")
        }
        (_, Some(k)) => kalman(k),
        _ => Ok(()),
    }?;
    positive("strike.d_com_m", s.strike.d_com_m)?;
    positive("strike.d_safe_m", s.strike.d_safe_m)?;
    non_negative("strike.theta_min_deg", s.strike.theta_min_deg)?;
    non_negative("strike.phi_min_deg", s.strike.phi_min_deg)
}

/// Noise levels the filter's arithmetic can square and invert: beyond
/// these its covariances overflow or vanish and the filter breaks down.
const KALMAN_SIGMA_RANGE: (f64, f64) = (1e-6, 1e6);

fn sigma(field: &str, v: f64, may_be_zero: bool) -> Check {
    let (low, high) = KALMAN_SIGMA_RANGE;
    if may_be_zero && v == 0.0 {
        return Ok(());
    }
    if !(low..=high).contains(&v) {
        return fail(
            field,
            format!("must lie in [{low:e}, {high:e}] for the filter to stay finite, got {v}"),
        );
    }
    Ok(())
}

fn kalman(k: &KalmanConfig) -> Check {
    positive("target.kalman.measurement_sigma_m", k.measurement_sigma_m)?;
    sigma(
        "target.kalman.measurement_sigma_m",
        k.measurement_sigma_m,
        false,
    )?;
    non_negative("target.kalman.window_s", k.window_s)?;
    let accel = "target.kalman.process_accel_sigma_mps2";
    non_negative(accel, k.process_accel_sigma_mps2)?;
    sigma(accel, k.process_accel_sigma_mps2, true)?;
    let velocity = "target.kalman.initial_velocity_sigma_mps";
    positive(velocity, k.initial_velocity_sigma_mps)?;
    sigma(velocity, k.initial_velocity_sigma_mps, false)
}

fn environment(s: &Scenario) -> Check {
    let b = &s.seabed;
    finite("seabed.depth_m", b.depth_m)?;
    finite("seabed.slope_x", b.slope_x)?;
    finite("seabed.slope_y", b.slope_y)?;
    non_negative("seabed.clearance_m", b.clearance_m)?;
    let auv = s.auv.start.position_m;
    if auv[2] > b.depth(auv[0], auv[1]) - b.clearance_m {
        return fail(
            "seabed.depth_m",
            "the AUV starts below the seabed's clearance",
        );
    }
    for (k, d) in s.debris.iter().enumerate() {
        finite_all(&format!("debris[{k}].center"), &d.center)?;
        positive(&format!("debris[{k}].radius_m"), d.radius_m)?;
    }
    Ok(())
}

fn transcription(s: &Scenario) -> Check {
    positive("phase1.max_time_s", s.phase1.max_time_s)?;
    finite("phase1.z_end_m", s.phase1.z_end_m)?;
    if s.phase1.z_end_m <= s.uaav.start.position_m[2] {
        return fail(
            "phase1.z_end_m",
            "must lie below the UAAV's starting height (z_end > z_U(t0))",
        );
    }
    final_time("phase2", &s.phase2)?;
    final_time("whole", &s.whole)?;
    if s.collocation.points < 2 {
        return fail(
            "collocation.points",
            format!("needs at least 2 points, got {}", s.collocation.points),
        );
    }
    s.sqp
        .solver
        .validate()
        .map_err(|e| solver_error("sqp", e))?;
    if s.sqp.solver.max_iterations < 1 {
        return fail("sqp.max_iterations", "must be at least 1");
    }
    if s.sqp.refinement.starts < 1 {
        return fail("sqp.starts", "must be at least 1");
    }
    if s.sqp.refinement.constraint_rows < 1 {
        return fail("sqp.constraint_rows", "must be at least 1");
    }
    let stop = s.sqp.refinement.stop_at_bound_m;
    if !(stop.is_finite() && stop >= 0.0) {
        return fail(
            "sqp.stop_at_bound_m",
            format!("must be finite and >= 0, got {stop}"),
        );
    }
    let radius = s.sqp.refinement.phase2_trust_radius_initial;
    let (min, max) = (s.sqp.solver.trust_radius_min, s.sqp.solver.trust_radius_max);
    if !(radius.is_finite() && radius >= min && radius <= max) {
        return fail(
            "sqp.phase2_trust_radius_initial",
            format!(
                "must lie in [trust_radius_min, trust_radius_max] = [{min}, {max}], got {radius}"
            ),
        );
    }
    let tolerances = [
        (
            "sqp.j2_subproblem_tolerance_far",
            s.sqp.refinement.j2_subproblem_tolerance_far,
        ),
        (
            "sqp.phase1_subproblem_tolerance_far",
            s.sqp.refinement.phase1_subproblem_tolerance_far,
        ),
    ];
    for (field, far) in tolerances {
        if !(0.0..1.0).contains(&far) {
            return fail(field, format!("must lie in [0, 1), got {far}"));
        }
    }
    let below = s.sqp.refinement.phase1_correction_below_ratio;
    if !(0.0..1.0).contains(&below) {
        return fail(
            "sqp.phase1_correction_below_ratio",
            format!("must lie in [0, 1), got {below}"),
        );
    }
    let floor = s.sqp.refinement.phase1_correction_ratio_floor;
    if floor.is_nan() || floor > s.sqp.solver.ratio_reject {
        return fail(
            "sqp.phase1_correction_ratio_floor",
            format!("must be a number at most sqp.ratio_reject (-inf corrects every rejected step), got {floor}"),
        );
    }
    if s.sqp.refinement.phase1_correction_rounds < 1 {
        return fail("sqp.phase1_correction_rounds", "must be at least 1");
    }
    for &factor in &s.sqp.refinement.whole_retime_factors {
        if !(factor.is_finite() && factor >= 1.0) {
            return fail(
                "sqp.whole_retime_factors",
                format!("every factor must be finite and at least 1, got {factor}"),
            );
        }
    }
    if s.report.subgrid_steps < 1 {
        return fail("report.subgrid_steps", "must be at least 1");
    }
    Ok(())
}

/// The swarm's own checks ([`pso::Settings::validate`]), then the
/// harness's stage clamps and coefficients.
fn pso(s: &Scenario) -> Check {
    let p = &s.pso;
    p.solver.validate().map_err(|e| solver_error("pso", e))?;
    for (name, stage) in [("phase2", &p.stages.phase2), ("whole", &p.stages.whole)] {
        for (field, value) in [
            ("velocity_clamp", stage.velocity_clamp),
            ("c1", stage.c1),
            ("c2", stage.c2),
        ] {
            if let Some(v) = value {
                positive(&format!("pso.{name}.{field}"), v)?;
            }
        }
    }
    Ok(())
}

/// A solver crate's refusal of one of its settings, as `table.field`.
fn solver_error(table: &str, e: nlp::Error) -> (String, String) {
    match e {
        nlp::Error::InvalidSetting { name, reason } => (format!("{table}.{name}"), reason),
        other => (table.to_string(), other.to_string()),
    }
}

/// The field and reason of a deserialisation error. serde names the table
/// that lacks a missing field (`.` at the top level) and puts the field in
/// its message, "missing field `x`": the missing field's own dotted path
/// is the table's path with `x` appended. Other errors keep serde's path
/// and the parser's full one-line message (`shown`, with the line).
pub(crate) fn field_of_error(path: &str, message: &str, shown: &str) -> (String, String) {
    if let Some((inner, reason)) = nested_error(message) {
        return field_of_error(&format!("{path}.{inner}"), reason, reason);
    }
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.strip_suffix('`'));
    match missing {
        Some(name) if path == "." || path.is_empty() => (name.to_string(), "missing field".into()),
        Some(name) => (format!("{path}.{name}"), "missing field".into()),
        None => (path.to_string(), shown.to_string()),
    }
}

/// The inner path and reason of an error raised inside a solver table
/// (`super::solver_table`).
fn nested_error(message: &str) -> Option<(&str, &str)> {
    message
        .strip_prefix(super::solver_table::NESTED)?
        .split_once("`: ")
}
