//! Scenario files: the bundled ones load, and each class of bad input is
//! refused with the file, the exact dotted field path and a reason.

use crate::support::{edit, edits, manifest, static_text};
use pso::ConstraintHandling;
use std::path::Path;
use uaav_auv_bench::scenario::{Knowledge, PsoPreset, Scenario, ScenarioError};

const FILE: &str = "bad/static-edited.toml";

/// Parses `text`, expects an `Invalid` error, checks the file is named in
/// it and in its Display, and returns (field, reason).
fn invalid(text: &str) -> (String, String) {
    let file = Path::new(FILE);
    match Scenario::parse(text, file) {
        Ok(_) => panic!("the edited scenario was accepted"),
        Err(err) => {
            let shown = err.to_string();
            match err {
                ScenarioError::Invalid {
                    file: f,
                    field,
                    reason,
                } => {
                    assert_eq!(f, file, "error names the wrong file");
                    assert!(
                        shown.starts_with(&format!("{FILE}: field `{field}`: ")),
                        "display is not `<file>: field `<path>`: <reason>`: {shown}"
                    );
                    assert!(
                        shown.ends_with(&reason),
                        "display lacks the reason: {shown}"
                    );
                    assert!(!reason.trim().is_empty(), "empty reason: {shown}");
                    assert!(!shown.contains('\n'), "multi-line error: {shown:?}");
                    eprintln!("{shown}");
                    (field, reason)
                }
                other => panic!("expected Invalid, got {other:?}"),
            }
        }
    }
}

/// Expects the error to name `field` and its reason to contain every one
/// of `words` (case-insensitive).
fn expect(text: &str, field: &str, words: &[&str]) {
    let (f, reason) = invalid(text);
    assert_eq!(f, field, "wrong field path (reason: {reason})");
    let lower = reason.to_lowercase();
    for w in words {
        assert!(
            lower.contains(&w.to_lowercase()),
            "reason `{reason}` lacks `{w}`"
        );
    }
}

// ---------------------------------------------------------------- bundled

#[test]
fn bundled_scenarios_load() {
    for (file, name, knowledge) in [
        ("scenarios/static.toml", "static", Knowledge::Exact),
        (
            "scenarios/moving-known.toml",
            "moving-known",
            Knowledge::Exact,
        ),
        (
            "scenarios/moving-kalman.toml",
            "moving-kalman",
            Knowledge::Kalman,
        ),
    ] {
        let s = Scenario::load(&manifest(file)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.name, name);
        assert_eq!(s.target.knowledge, knowledge);
        assert_eq!(s.target.kalman.is_some(), knowledge == Knowledge::Kalman);
        assert_eq!(s.debris.len(), 2, "{file}");
        assert!(s.uaav.start.position_m[2] < 0.0);
        assert!(s.auv.start.position_m[2] > 0.0);
    }
}

/// The scenario files kept beside the bundled ones (not run by the main
/// job or the study, measured in the README) still load and validate.
#[test]
fn scenarios_beside_the_bundled_ones_load() {
    for (file, name) in [
        ("scenarios/reference/numpy.toml", "numpy-reference"),
        ("scenarios/extra/south.toml", "south"),
    ] {
        let s = Scenario::load(&manifest(file)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.name, name, "{file}");
    }
}

#[test]
fn parse_of_unedited_text_succeeds() {
    let s = Scenario::parse(&static_text(), Path::new(FILE)).expect("static parses");
    assert_eq!(s.name, "static");
    assert_eq!(s.collocation.points, 20);
}

// ---------------------------------------------------------- unknown field

#[test]
fn unknown_top_level_field() {
    let text = edit(
        &static_text(),
        "name = \"static\"\n",
        "name = \"static\"\ncolour = \"blue\"\n",
    );
    expect(&text, "colour", &["unknown field"]);
}

#[test]
fn unknown_nested_field_in_table() {
    // A typo of `mission.dt_s`.
    let text = edit(&static_text(), "dt_s = 1.0", "dt_sec = 1.0");
    expect(&text, "mission.dt_sec", &["unknown field", "dt_sec"]);
}

#[test]
fn unknown_field_in_inline_table() {
    let text = edit(
        &static_text(),
        "air = { q_max = 0.1,",
        "air = { q_maxx = 0.1,",
    );
    expect(&text, "uaav.air.q_maxx", &["unknown field", "q_maxx"]);
}

#[test]
fn unknown_field_in_array_of_tables() {
    let text = edit(
        &static_text(),
        "center = [-200.0, 120.0, 40.0]\nradius_m = 30.0",
        "center = [-200.0, 120.0, 40.0]\nradius = 30.0",
    );
    expect(&text, "debris[1].radius", &["unknown field"]);
}

#[test]
fn unknown_table() {
    let text = format!("{}\n[extras]\nx = 1\n", static_text());
    expect(&text, "extras", &["unknown field"]);
}

// ---------------------------------------------------------- missing field

/// A missing field is named by its own dotted path, the reason says
/// "missing field" (serde names only the enclosing table).
fn expect_missing(text: &str, field: &str) {
    let (f, reason) = invalid(text);
    assert_eq!(f, field, "wrong field path (reason: {reason})");
    assert_eq!(reason, "missing field");
}

#[test]
fn missing_nested_field() {
    let text = edit(&static_text(), "d_com_m = 50.0\n", "");
    expect_missing(&text, "strike.d_com_m");
}

#[test]
fn missing_harness_field_of_a_solver_table() {
    let text = edit(&static_text(), "starts = 4 ", "");
    expect_missing(&text, "sqp.starts");
}

/// A solver crate's own field may be left out: it takes the crate's
/// default, as every other field of `pso::Settings` and `sqp::Settings`.
#[test]
fn absent_solver_fields_take_the_solver_defaults() {
    let text = edit(&static_text(), "swarm_size = 100\n", "");
    let text = edit(&text, "max_iterations = 200\n", "");
    let s = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.pso.solver.swarm_size, pso::Settings::default().swarm_size);
    assert_eq!(
        s.sqp.solver.max_iterations,
        sqp::Settings::default().max_iterations
    );
}

/// Every field of the SQP crate's settings is settable from a scenario.
#[test]
fn a_solver_field_beyond_the_bundled_ones_is_read_and_validated() {
    let text = edit(&static_text(), "[sqp]\n", "[sqp]\nstall_iterations = 7\n");
    let s = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.sqp.solver.stall_iterations, 7);
    let text = edit(
        &static_text(),
        "[sqp]\n",
        "[sqp]\ntrust_radius_min = -1.0\n",
    );
    expect(&text, "sqp.trust_radius_min", &["> 0"]);
    let text = edit(&static_text(), "[sqp]\n", "[sqp]\ntrust_radius = 1.0\n");
    expect(
        &text,
        "sqp.trust_radius",
        &["unknown field", "trust_radius_min", "`starts`"],
    );
}

#[test]
fn missing_table() {
    let text = edit(
        &static_text(),
        "[report]\nsubgrid_steps = 10       # between-samples check (SPEC §3)\n",
        "",
    );
    expect_missing(&text, "report");
}

#[test]
fn missing_top_level_table_mission() {
    let text = edit(
        &static_text(),
        "[mission]\ndt_s = 1.0               # sampling interval Δt (SPEC §2)\n\
         strict_margin_m = 0.001  # z > 0 of Eqs. 7 and 9 enforced as z ≥ this\n\
         hit_tolerance_m = 0.5    # hit: J2 ≤ target radius + this\n",
        "",
    );
    expect_missing(&text, "mission");
}

#[test]
fn missing_top_level_string() {
    let text = edit(
        &static_text(),
        "description = \"Static target at (0, 0, 30) m (paper §5.1)\"\n",
        "",
    );
    expect_missing(&text, "description");
}

#[test]
fn missing_field_in_inline_table() {
    let text = edit(&static_text(), "a_max = 10.0, v_max = 50.0", "a_max = 10.0");
    expect_missing(&text, "auv.limits.v_max");
}

#[test]
fn missing_field_in_array_of_tables() {
    let text = edit(
        &static_text(),
        "center = [-200.0, 120.0, 40.0]\nradius_m = 30.0",
        "center = [-200.0, 120.0, 40.0]",
    );
    expect_missing(&text, "debris[1].radius_m");
}

// ------------------------------------------------------------- wrong type

#[test]
fn string_where_a_number_goes() {
    let text = edit(&static_text(), "d_safe_m = 10.0", "d_safe_m = \"ten\"");
    expect(&text, "strike.d_safe_m", &["string"]);
}

#[test]
fn string_where_a_number_goes_in_inline_table() {
    let text = edit(
        &static_text(),
        "limits = { q_max = 0.1,",
        "limits = { q_max = \"0.1\",",
    );
    expect(&text, "auv.limits.q_max", &["string"]);
}

#[test]
fn string_in_a_position_array() {
    let text = edit(
        &static_text(),
        "position_m = [0.0, 0.0, 30.0]",
        "position_m = [0.0, \"zero\", 30.0]",
    );
    expect(&text, "target.position_m[1]", &["string"]);
}

#[test]
fn position_of_wrong_length() {
    let text = edit(
        &static_text(),
        "position_m = [0.0, 0.0, 30.0]",
        "position_m = [0.0, 30.0]",
    );
    let (field, reason) = invalid(&text);
    assert!(
        field.starts_with("target.position_m"),
        "field `{field}` (reason: {reason})"
    );
}

#[test]
fn float_where_an_integer_goes() {
    let text = edit(&static_text(), "points = 20 ", "points = 20.0 ");
    expect(&text, "collocation.points", &["float"]);
}

#[test]
fn negative_integer_where_a_count_goes() {
    let text = edit(&static_text(), "swarm_size = 100", "swarm_size = -3");
    let (field, reason) = invalid(&text);
    assert_eq!(field, "pso.swarm_size", "reason: {reason}");
}

#[test]
fn negative_ring_radius() {
    let text = edit(
        &static_text(),
        "neighbourhood = 4\n",
        "neighbourhood = -4\n",
    );
    let (field, reason) = invalid(&text);
    assert_eq!(field, "pso.neighbourhood", "reason: {reason}");
    let text = edit(
        &static_text(),
        "phase2 = { neighbourhood = 8,",
        "phase2 = { neighbourhood = 1.5,",
    );
    expect(&text, "pso.phase2.neighbourhood", &["float"]);
}

#[test]
fn integer_where_a_float_goes_is_accepted() {
    // TOML integers are accepted for f64 fields: `dt_s = 1` is 1.0 s.
    let text = edit(&static_text(), "dt_s = 1.0", "dt_s = 1");
    match Scenario::parse(&text, Path::new(FILE)) {
        Ok(s) => assert_eq!(s.mission.dt_s, 1.0),
        Err(ScenarioError::Invalid { field, .. }) => assert_eq!(field, "mission.dt_s"),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn string_where_a_table_goes() {
    let text = edit(
        &static_text(),
        "[collocation]\npoints = 20              # D (SPEC §5)\n",
        "",
    );
    let text = edit(
        &text,
        "name = \"static\"\n",
        "name = \"static\"\ncollocation = \"twenty\"\n",
    );
    expect(&text, "collocation", &["string"]);
}

// -------------------------------------------------------------- non-finite

#[test]
fn infinite_number() {
    let text = edit(&static_text(), "[whole]\n", "[whole]\ntf_max_s = inf\n");
    expect(&text, "whole.tf_max_s", &["finite"]);
}

#[test]
fn negative_infinite_number() {
    let text = edit(&static_text(), "slope_y = 0.0", "slope_y = -inf");
    expect(&text, "seabed.slope_y", &["finite"]);
}

#[test]
fn nan_number() {
    let text = edit(
        &static_text(),
        "hit_tolerance_m = 0.5",
        "hit_tolerance_m = nan",
    );
    expect(&text, "mission.hit_tolerance_m", &["finite"]);
}

#[test]
fn nan_in_a_position() {
    let text = edit(
        &static_text(),
        "position_m = [-1000.0, 100.0, 20.0]",
        "position_m = [-1000.0, nan, 20.0]",
    );
    expect(&text, "auv.start.position_m", &["finite"]);
}

#[test]
fn infinite_limit() {
    let text = edit(
        &static_text(),
        "water = { q_max = 0.1, r_max = 0.2, a_max = 10.0,",
        "water = { q_max = 0.1, r_max = 0.2, a_max = inf,",
    );
    expect(&text, "uaav.water.a_max", &["finite"]);
}

#[test]
fn nan_in_pso_settings() {
    let text = edit(
        &static_text(),
        "infeasible_score = 1000.0",
        "infeasible_score = nan",
    );
    expect(&text, "pso.infeasible_score", &["finite"]);
}

// ---------------------------------------------------------- out of range

#[test]
fn negative_limit() {
    let text = edit(
        &static_text(),
        "air = { q_max = 0.1,",
        "air = { q_max = -0.1,",
    );
    expect(&text, "uaav.air.q_max", &["positive", "-0.1"]);
}

#[test]
fn zero_limit() {
    let text = edit(
        &static_text(),
        "a_max = 10.0, v_max = 50.0",
        "a_max = 0.0, v_max = 50.0",
    );
    expect(&text, "auv.limits.a_max", &["positive"]);
}

#[test]
fn negative_target_radius() {
    let text = edit(&static_text(), "radius_m = 5.0", "radius_m = -5.0");
    expect(&text, "target.radius_m", &["positive"]);
}

#[test]
fn zero_target_radius() {
    let text = edit(&static_text(), "radius_m = 5.0", "radius_m = 0.0");
    expect(&text, "target.radius_m", &["positive"]);
}

#[test]
fn negative_debris_radius() {
    let text = edit(&static_text(), "radius_m = 30.0", "radius_m = -30.0");
    expect(&text, "debris[1].radius_m", &["positive"]);
}

#[test]
fn zero_debris_radius() {
    let text = edit(&static_text(), "radius_m = 25.0", "radius_m = 0.0");
    expect(&text, "debris[0].radius_m", &["positive"]);
}

#[test]
fn negative_strike_distance() {
    let text = edit(&static_text(), "d_com_m = 50.0", "d_com_m = -50.0");
    expect(&text, "strike.d_com_m", &["positive"]);
}

#[test]
fn negative_clearance() {
    let text = edit(&static_text(), "clearance_m = 5.0", "clearance_m = -1.0");
    expect(&text, "seabed.clearance_m", &["negative"]);
}

#[test]
fn negative_start_speed() {
    let text = edit(&static_text(), "speed_mps = 0.0", "speed_mps = -1.0");
    expect(&text, "auv.start.speed_mps", &["negative"]);
}

#[test]
fn start_speed_over_the_limit() {
    let text = edit(&static_text(), "speed_mps = 100.0", "speed_mps = 150.0");
    expect(&text, "uaav.start.speed_mps", &["exceeds"]);
}

// ------------------------------------------------------ geometry checks

#[test]
fn uaav_starting_under_water() {
    let text = edit(
        &static_text(),
        "position_m = [-2000.0, 500.0, -200.0]",
        "position_m = [-2000.0, 500.0, 5.0]",
    );
    expect(&text, "uaav.start.position_m", &["air"]);
}

#[test]
fn uaav_starting_on_the_surface() {
    let text = edit(
        &static_text(),
        "position_m = [-2000.0, 500.0, -200.0]",
        "position_m = [-2000.0, 500.0, 0.0]",
    );
    expect(&text, "uaav.start.position_m", &["air"]);
}

#[test]
fn auv_starting_in_air() {
    let text = edit(
        &static_text(),
        "position_m = [-1000.0, 100.0, 20.0]",
        "position_m = [-1000.0, 100.0, -20.0]",
    );
    expect(&text, "auv.start.position_m", &["water"]);
}

#[test]
fn auv_starting_on_the_surface() {
    let text = edit(
        &static_text(),
        "position_m = [-1000.0, 100.0, 20.0]",
        "position_m = [-1000.0, 100.0, 0.0]",
    );
    expect(&text, "auv.start.position_m", &["water"]);
}

#[test]
fn auv_starting_under_the_seabed() {
    // The seabed at x = -1000 is 300 - 30 = 270 m deep, 265 m with clearance.
    let text = edit(
        &static_text(),
        "position_m = [-1000.0, 100.0, 20.0]",
        "position_m = [-1000.0, 100.0, 268.0]",
    );
    expect(&text, "seabed.depth_m", &["seabed"]);
}

#[test]
fn target_above_the_surface() {
    let text = edit(
        &static_text(),
        "position_m = [0.0, 0.0, 30.0]",
        "position_m = [0.0, 0.0, -1.0]",
    );
    expect(&text, "target.position_m", &["surface"]);
}

#[test]
fn phase1_z_end_above_the_uaav() {
    let text = edit(&static_text(), "z_end_m = 20.0", "z_end_m = -300.0");
    expect(&text, "phase1.z_end_m", &["below"]);
}

// ------------------------------------------------------- final times

#[test]
fn phase2_tf_bounds_reversed() {
    let text = edits(
        &static_text(),
        &[("[phase2]\n", "[phase2]\ntf_min_s = 70.0\ntf_max_s = 20.0\n")],
    );
    expect(&text, "phase2.tf_min_s", &["reversed"]);
}

#[test]
fn whole_tf_bounds_reversed() {
    let text = edit(
        &static_text(),
        "[whole]\n",
        "[whole]\ntf_min_s = 160.0\ntf_max_s = 20.0\n",
    );
    expect(&text, "whole.tf_min_s", &["reversed"]);
}

#[test]
fn tf_bounds_equal() {
    let text = edit(
        &static_text(),
        "[phase2]\n",
        "[phase2]\ntf_min_s = 70.0\ntf_max_s = 70.0\n",
    );
    expect(&text, "phase2.tf_min_s", &["reversed"]);
}

#[test]
fn tf_min_not_positive() {
    let text = edit(
        &static_text(),
        "[whole]\n",
        "[whole]\ntf_min_s = 0.0\ntf_max_s = 160.0\n",
    );
    expect(&text, "whole.tf_min_s", &["positive"]);
}

#[test]
fn absent_tf_bounds_are_derived_and_one_bound_may_be_set() {
    let s = Scenario::parse(&static_text(), Path::new(FILE)).unwrap();
    assert_eq!((s.phase2.tf_min_s, s.phase2.tf_max_s), (None, None));
    assert_eq!((s.whole.tf_min_s, s.whole.tf_max_s), (None, None));
    let text = edit(&static_text(), "[phase2]\n", "[phase2]\ntf_max_s = 65.0\n");
    let s = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((s.phase2.tf_min_s, s.phase2.tf_max_s), (None, Some(65.0)));
}

// ------------------------------------------------------ solver settings

#[test]
fn unknown_bound_handling_and_preset() {
    let text = edit(
        &static_text(),
        "\nbound_handling = ",
        "\nbound_handling = \"bounce\" # ",
    );
    expect(
        &text,
        "pso.bound_handling",
        &["bounce", "reflect", "redraw"],
    );
    let text = edit(&static_text(), "# preset = \"paper\"", "preset = \"wu\"");
    expect(&text, "pso.preset", &["wu", "paper"]);
}

#[test]
fn the_paper_preset_and_every_bound_handling_are_accepted() {
    let text = edit(&static_text(), "# preset = \"paper\"", "preset = \"paper\"");
    let bundled = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(bundled.pso.stages.preset, Some(PsoPreset::Paper));
    let line = format!(
        "\nbound_handling = \"{}\"",
        bundled.pso.solver.bound_handling
    );
    for b in ["absorb", "reflect", "redraw"] {
        let text = text.replacen(&line, &format!("\nbound_handling = \"{b}\""), 1);
        let s = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.pso.solver.bound_handling.to_string(), b);
    }
}

#[test]
fn unknown_constraint_handling() {
    let text = edit(
        &static_text(),
        "constraint_handling = \"graded\"",
        "constraint_handling = \"gentle\"",
    );
    expect(
        &text,
        "pso.constraint_handling",
        &["gentle", "flat", "graded"],
    );
}

#[test]
fn both_constraint_handlings_are_accepted() {
    let graded = Scenario::parse(&static_text(), Path::new(FILE)).unwrap();
    assert_eq!(
        graded.pso.solver.constraint_handling,
        ConstraintHandling::Graded
    );
    let text = edit(
        &static_text(),
        "constraint_handling = \"graded\"",
        "constraint_handling = \"flat\"",
    );
    let flat = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        flat.pso.solver.constraint_handling,
        ConstraintHandling::Flat
    );
}

#[test]
fn collocation_points_below_two() {
    for n in [0, 1] {
        let text = edit(&static_text(), "points = 20 ", &format!("points = {n} "));
        expect(&text, "collocation.points", &["2"]);
    }
}

#[test]
fn collocation_points_two_are_accepted() {
    let text = edit(&static_text(), "points = 20 ", "points = 2 ");
    let s = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.collocation.points, 2);
}

#[test]
fn zero_swarm_size() {
    let text = edit(&static_text(), "swarm_size = 100", "swarm_size = 0");
    expect(&text, "pso.swarm_size", &["at least 1"]);
}

#[test]
fn zero_iterations() {
    let text = edit(&static_text(), "iterations = 100", "iterations = 0");
    expect(&text, "pso.iterations", &["at least 1"]);
}

#[test]
fn zero_subgrid_steps() {
    let text = edit(&static_text(), "subgrid_steps = 10", "subgrid_steps = 0");
    expect(&text, "report.subgrid_steps", &["at least 1"]);
}

#[test]
fn unsafe_name() {
    let text = edit(&static_text(), "name = \"static\"", "name = \"../static\"");
    expect(&text, "name", &["file-name"]);
}

// ------------------------------------------------------------- kalman

const KALMAN_TABLE: &str = "\n[target.kalman]\nmeasurement_sigma_m = 1.0\nwindow_s = 10.0\n\
    process_accel_sigma_mps2 = 0.05\ninitial_velocity_sigma_mps = 10.0\nnoise_seed = 7\n";

#[test]
fn kalman_table_missing_when_knowledge_is_kalman() {
    let text = edit(
        &static_text(),
        "knowledge = \"exact\"",
        "knowledge = \"kalman\"",
    );
    expect(&text, "target.kalman", &["required", "kalman"]);
}

#[test]
fn kalman_table_present_when_knowledge_is_exact() {
    let text = edit(
        &static_text(),
        "knowledge = \"exact\"      # \"exact\" or \"kalman\"\n",
        &format!("knowledge = \"exact\"\n{KALMAN_TABLE}"),
    );
    expect(&text, "target.kalman", &["only allowed"]);
}

#[test]
fn kalman_table_with_knowledge_kalman_is_accepted() {
    let text = edit(
        &static_text(),
        "knowledge = \"exact\"      # \"exact\" or \"kalman\"\n",
        &format!("knowledge = \"kalman\"\n{KALMAN_TABLE}"),
    );
    let s = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.target.knowledge, Knowledge::Kalman);
    assert_eq!(
        s.target.kalman.as_ref().map(|k| k.noise_seed),
        Some(Some(7))
    );
}

#[test]
fn kalman_bad_sigma() {
    let text = edit(
        &static_text(),
        "knowledge = \"exact\"      # \"exact\" or \"kalman\"\n",
        &format!(
            "knowledge = \"kalman\"\n{}",
            KALMAN_TABLE.replace("measurement_sigma_m = 1.0", "measurement_sigma_m = -1.0")
        ),
    );
    expect(&text, "target.kalman.measurement_sigma_m", &["positive"]);
}

#[test]
fn kalman_unknown_field() {
    let text = edit(
        &static_text(),
        "knowledge = \"exact\"      # \"exact\" or \"kalman\"\n",
        &format!(
            "knowledge = \"kalman\"\n{}",
            KALMAN_TABLE.replace("window_s", "window_sec")
        ),
    );
    expect(&text, "target.kalman.window_sec", &["unknown field"]);
}

#[test]
fn unknown_knowledge() {
    let text = edit(
        &static_text(),
        "knowledge = \"exact\"",
        "knowledge = \"psychic\"",
    );
    expect(&text, "target.knowledge", &["psychic"]);
}

// ---------------------------------------------------------- malformed

#[test]
fn malformed_toml_syntax() {
    let text = edit(&static_text(), "d_com_m = 50.0", "d_com_m = = 50.0");
    let (field, reason) = invalid(&text);
    assert_eq!(field, "(document)", "reason: {reason}");
    // The parser's reason points at the offending line.
    assert!(reason.contains("line"), "{reason}");
}

#[test]
fn unterminated_string() {
    let text = edit(&static_text(), "name = \"static\"", "name = \"static");
    let (field, _) = invalid(&text);
    assert_eq!(field, "(document)");
}

#[test]
fn duplicate_key() {
    let text = edit(
        &static_text(),
        "d_com_m = 50.0",
        "d_com_m = 50.0\nd_com_m = 40.0",
    );
    let (field, _) = invalid(&text);
    assert_eq!(field, "(document)");
}

#[test]
fn empty_file() {
    // The first field of the scenario is the first one missing.
    expect_missing("", "name");
}

// ----------------------------------------------------------------- io

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-such-scenario.toml");
    match Scenario::load(&path) {
        Ok(_) => panic!("a missing file loaded"),
        Err(err) => {
            let shown = err.to_string();
            assert!(
                shown.contains(&path.display().to_string()),
                "error does not name the path: {shown}"
            );
            match err {
                ScenarioError::Io { file, source } => {
                    assert_eq!(file, path);
                    assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
                }
                other => panic!("expected Io, got {other:?}"),
            }
        }
    }
}

#[test]
fn load_names_the_file_it_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        edit(&static_text(), "radius_m = 5.0", "radius_m = -5.0"),
    )
    .unwrap();
    match Scenario::load(&path) {
        Err(ScenarioError::Invalid { file, field, .. }) => {
            assert_eq!(file, path);
            assert_eq!(field, "target.radius_m");
        }
        other => panic!("expected Invalid, got {other:?}"),
    }
}

// ------------------------------------------------- consistency (issue 11)

#[test]
fn auv_starting_inside_debris() {
    let text = edit(
        &static_text(),
        "position_m = [-1000.0, 100.0, 20.0]",
        "position_m = [-510.0, 50.0, 25.0]",
    );
    expect(&text, "auv.start.position_m", &["inside debris[0]"]);
}

#[test]
fn uaav_starting_below_the_seabeds_clearance() {
    // A seabed rising steeply towards +y reaches above the UAAV at y = 500
    // (300 - 60 - 500 = -260 m) while the AUV and the target stay clear.
    let text = edit(&static_text(), "slope_y = 0.0", "slope_y = -1.0");
    expect(&text, "uaav.start.position_m", &["seabed"]);
}

#[test]
fn uaav_starting_in_the_surface_band_too_fast() {
    let text = edit(
        &static_text(),
        "position_m = [-2000.0, 500.0, -200.0]",
        "position_m = [-2000.0, 500.0, -5.0]",
    );
    expect(&text, "uaav.start.speed_mps", &["surface band", "Eq. 6"]);
}

#[test]
fn target_below_the_seabed() {
    let text = edit(
        &static_text(),
        "position_m = [0.0, 0.0, 30.0]",
        "position_m = [0.0, 0.0, 3000.0]",
    );
    expect(&text, "target.position_m", &["below the seabed"]);
}

#[test]
fn target_within_the_seabeds_clearance() {
    // The seabed at the origin is 300 m deep, 295 m with the clearance.
    let text = edit(
        &static_text(),
        "position_m = [0.0, 0.0, 30.0]",
        "position_m = [0.0, 0.0, 297.0]",
    );
    expect(&text, "target.position_m", &["clearance"]);
}

#[test]
fn target_inside_debris() {
    let text = edit(
        &static_text(),
        "position_m = [0.0, 0.0, 30.0]",
        "position_m = [-200.0, 120.0, 40.0]",
    );
    expect(&text, "target.position_m", &["inside debris[1]"]);
}

#[test]
fn contact_distance_smaller_than_the_target() {
    let text = edit(&static_text(), "d_com_m = 50.0", "d_com_m = 4.0");
    expect(&text, "strike.d_com_m", &["target radius"]);
}

#[test]
fn separation_that_no_strike_can_hit_with() {
    let text = edit(&static_text(), "d_safe_m = 10.0", "d_safe_m = 20.0");
    expect(&text, "strike.d_safe_m", &["no strike can hit"]);
}

#[test]
fn phase1_time_limit_shorter_than_any_contact() {
    // The UAAV is about 1099 m from the AUV: 10.5 s at 100 m/s to d_com.
    let text = edit(&static_text(), "max_time_s = 60.0", "max_time_s = 10.0");
    expect(
        &text,
        "phase1.max_time_s",
        &["no feasible final time", "10.49"],
    );
}

#[test]
fn phase1_time_limit_just_long_enough_is_accepted() {
    let text = edit(&static_text(), "max_time_s = 60.0", "max_time_s = 11.0");
    Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn whole_final_times_shorter_than_any_contact() {
    // The bundled files leave the box to be derived; this one sets it.
    let text = edit(
        &static_text(),
        "[whole]\n",
        "[whole]\ntf_min_s = 2.0\ntf_max_s = 8.0\n",
    );
    expect(&text, "whole.tf_max_s", &["no feasible final time"]);
}

/// Found by the fuzz test: a velocity prior of 1e300 m/s overflowed the
/// filter's covariance and its Cholesky factorisation panicked.
#[test]
fn kalman_sigmas_the_filter_cannot_square() {
    for (from, to, field) in [
        (
            "initial_velocity_sigma_mps = 10.0",
            "initial_velocity_sigma_mps = 1e300",
            "target.kalman.initial_velocity_sigma_mps",
        ),
        (
            "measurement_sigma_m = 1.0",
            "measurement_sigma_m = 1e-200",
            "target.kalman.measurement_sigma_m",
        ),
        (
            "process_accel_sigma_mps2 = 0.05",
            "process_accel_sigma_mps2 = 1e200",
            "target.kalman.process_accel_sigma_mps2",
        ),
    ] {
        let text = edit(
            &static_text(),
            "knowledge = \"exact\"      # \"exact\" or \"kalman\"\n",
            &format!("knowledge = \"kalman\"\n{}", KALMAN_TABLE.replace(from, to)),
        );
        expect(&text, field, &["finite"]);
    }
}

/// The refinement keys of issue 8: an unknown contact rule, a re-timing
/// factor below 1 and a negative stop distance are refused by name.
#[test]
fn whole_refinement_keys_are_validated() {
    let text = edit(
        &static_text(),
        "[sqp]\n",
        "[sqp]\nwhole_contact = \"sometimes\"\n",
    );
    expect(
        &text,
        "sqp.whole_contact",
        &["unknown variant", "free", "first-sample"],
    );
    let text = edit(
        &static_text(),
        "[sqp]\n",
        "[sqp]\nphase1_tf1 = \"lowest\"\n",
    );
    expect(
        &text,
        "sqp.phase1_tf1",
        &["unknown variant", "free", "start-cell", "descend"],
    );
    let text = edit(
        &static_text(),
        "[sqp]\n",
        "[sqp]\nwhole_retime_factors = [1.3, 0.5]\n",
    );
    expect(&text, "sqp.whole_retime_factors", &["at least 1", "0.5"]);
    for field in ["c1", "c2"] {
        let text = static_text().replacen(
            "phase2 = { neighbourhood = 8, velocity_clamp = 0.2,",
            &format!("phase2 = {{ {field} = -1.0, neighbourhood = 8, velocity_clamp = 0.2,"),
            1,
        );
        let text = text.replacen(&format!(", {field} = 1.0"), "", 1);
        expect(&text, &format!("pso.phase2.{field}"), &["-1"]);
    }
    let text = edit(&static_text(), "[sqp]\n", "[sqp]\nstop_at_bound_m = -1.0\n");
    expect(&text, "sqp.stop_at_bound_m", &[">= 0", "-1"]);
    for (bad, shown) in [
        ("0.0", "got 0"),
        ("-0.1", "-0.1"),
        ("nan", "NaN"),
        ("2.0", "got 2"),
    ] {
        let line = format!("[sqp]\nphase2_trust_radius_initial = {bad}\n");
        let text = edit(&static_text(), "[sqp]\n", &line);
        expect(
            &text,
            "sqp.phase2_trust_radius_initial",
            &["trust_radius_min", shown],
        );
    }
    for (bad, shown) in [("2.0", "got 2"), ("-0.1", "-0.1"), ("nan", "NaN")] {
        let line = format!("[sqp]\ninfeasible_stall_fraction = {bad}\n");
        let text = edit(&static_text(), "[sqp]\n", &line);
        expect(&text, "sqp.infeasible_stall_fraction", &["[0, 1]", shown]);
    }
    for key in [
        "j2_subproblem_tolerance_far",
        "phase1_subproblem_tolerance_far",
    ] {
        for (bad, shown) in [("1.0", "got 1"), ("-1e-6", "-0.000001"), ("nan", "NaN")] {
            let line = format!("[sqp]\n{key} = {bad}\n");
            let text = edit(&static_text(), "[sqp]\n", &line);
            expect(&text, &format!("sqp.{key}"), &["[0, 1)", shown]);
        }
    }
    for (bad, shown) in [("1.0", "got 1"), ("-0.5", "-0.5"), ("nan", "NaN")] {
        let line = format!("[sqp]\nphase1_correction_below_ratio = {bad}\n");
        let text = edit(&static_text(), "[sqp]\n", &line);
        expect(
            &text,
            "sqp.phase1_correction_below_ratio",
            &["[0, 1)", shown],
        );
    }
    let text = edit(
        &static_text(),
        "[sqp]\n",
        "[sqp]\nphase1_correction_rounds = 0\n",
    );
    expect(&text, "sqp.phase1_correction_rounds", &["at least 1"]);
    for (bad, shown) in [("0.5", "got 0.5"), ("nan", "NaN")] {
        let line = format!("[sqp]\nphase1_correction_ratio_floor = {bad}\n");
        let text = edit(&static_text(), "[sqp]\n", &line);
        expect(
            &text,
            "sqp.phase1_correction_ratio_floor",
            &["at most sqp.ratio_reject", shown],
        );
    }
    let text = edit(
        &static_text(),
        "[sqp]\n",
        "[sqp]\nwhole_contact = \"first-sample\"\nwhole_retime_factors = []\n",
    );
    let s = Scenario::parse(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.sqp.refinement.whole_retime_factors.is_empty());
}
