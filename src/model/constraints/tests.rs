//! Per-family tests: a hand-computed satisfied case and a violated one.
//!
//! Every expected value below is worked out by hand from SPEC §3 and the
//! SPEC §7 settings (see [`spec_set`]); the signed value is asserted to
//! within [`TOL`], not just its sign.
use super::*;
use std::f64::consts::PI;

/// Absolute tolerance on every hand-computed value.
const TOL: f64 = 1e-12;

/// Asserts `actual` is within [`TOL`] of `expected`.
#[track_caller]
fn close(actual: f64, expected: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= TOL,
        "{what}: got {actual:.17}, expected {expected:.17} (diff {:e})",
        actual - expected
    );
}

/// Degrees to radians.
fn deg(d: f64) -> f64 {
    d.to_radians()
}

/// The SPEC §7 UAAV limits (same in air and water).
fn uaav_limits() -> Limits {
    Limits {
        q_max: 0.1,
        r_max: 0.2,
        a_max: 10.0,
        v_max: 100.0,
    }
}

/// The constraint settings of SPEC §7, with one debris sphere (centre
/// (100, 200, 10), ρ = 20, so it pokes 10 m out of the water) and a sloped
/// seabed `z_seabed = 200 + 0.05 x − 0.025 y`, clearance 5 m.
fn spec_set() -> ConstraintSet {
    ConstraintSet {
        uaav_air: uaav_limits(),
        uaav_water: uaav_limits(),
        auv: Limits {
            v_max: 50.0,
            ..uaav_limits()
        },
        v_cri_mps: 30.0,
        z_cri_m: 10.0,
        d_com_m: 50.0,
        d_safe_m: 10.0,
        theta_min_rad: deg(30.0),
        phi_min_rad: deg(30.0),
        strict_margin_m: 1e-3,
        debris: vec![Sphere {
            center: [100.0, 200.0, 10.0],
            radius_m: 20.0,
        }],
        seabed: Seabed {
            depth_m: 200.0,
            slope_x: 0.05,
            slope_y: -0.025,
            clearance_m: 5.0,
        },
    }
}

/// [`spec_set`] with distinct UAAV water limits (half the air ones, V 60)
/// and distinct AUV control limits, so that choosing the wrong limits
/// changes the values.
fn split_set() -> ConstraintSet {
    ConstraintSet {
        uaav_water: Limits {
            q_max: 0.05,
            r_max: 0.1,
            a_max: 5.0,
            v_max: 60.0,
        },
        auv: Limits {
            q_max: 0.04,
            r_max: 0.08,
            a_max: 4.0,
            v_max: 50.0,
        },
        ..spec_set()
    }
}

/// A state at `(x, y, z)` with speed `v`, level and heading along x.
fn at(x: f64, y: f64, z: f64, v: f64) -> State<f64> {
    State {
        position: [x, y, z],
        speed: v,
        theta: 0.0,
        phi: 0.0,
    }
}

/// A state at the origin with the given pitch and yaw.
fn angles(theta: f64, phi: f64) -> State<f64> {
    State {
        position: [0.0, 0.0, 20.0],
        speed: 10.0,
        theta,
        phi,
    }
}

/// A control.
fn ctl(q: f64, r: f64, a: f64) -> Control<f64> {
    Control { q, r, a }
}

/// A sink that records every constraint value in order.
#[derive(Default)]
struct Rec(Vec<(Family, f64)>);

impl Sink<f64> for Rec {
    fn constraint(&mut self, family: Family, value: f64) {
        self.0.push((family, value));
    }
}

/// Asserts a recording equals `expected`, family by family and value by value.
#[track_caller]
fn assert_record(rec: &Rec, expected: &[(Family, f64)]) {
    let families: Vec<Family> = rec.0.iter().map(|e| e.0).collect();
    let wanted: Vec<Family> = expected.iter().map(|e| e.0).collect();
    assert_eq!(families, wanted, "families recorded: {:?}", rec.0);
    for (i, (&(f, got), &(_, want))) in rec.0.iter().zip(expected).enumerate() {
        close(got, want, &format!("entry {i} ({})", f.name()));
    }
}

mod family_list {
    use super::*;
    use std::collections::HashSet;

    /// Report position of every family, written as an exhaustive match so
    /// that a new variant does not compile until it is placed here.
    fn expected_position(f: Family) -> usize {
        match f {
            Family::ControlUaav => 0,
            Family::ControlAuv => 1,
            Family::SpeedUaav => 2,
            Family::SurfaceSpeed => 3,
            Family::Contact => 4,
            Family::Submerged => 5,
            Family::SpeedAuv => 6,
            Family::Debris => 7,
            Family::Seabed => 8,
            Family::Separation => 9,
            Family::StrikeAngle => 10,
        }
    }

    /// `Family::ALL` holds each family exactly once, `index()` is its
    /// position there, and the order is the documented report order.
    #[test]
    fn all_lists_each_family_once_with_matching_index() {
        assert_eq!(Family::ALL.len(), FAMILY_COUNT);
        let distinct: HashSet<Family> = Family::ALL.iter().copied().collect();
        assert_eq!(distinct.len(), FAMILY_COUNT, "a family is listed twice");
        for (i, f) in Family::ALL.iter().enumerate() {
            assert_eq!(f.index(), i, "{f:?}.index()");
            assert_eq!(expected_position(*f), i, "{f:?} out of report order");
        }
    }

    /// Names (CSV columns) and equation labels are distinct per family.
    #[test]
    fn names_and_equations_are_distinct() {
        let names: HashSet<&str> = Family::ALL.iter().map(|f| f.name()).collect();
        let eqs: HashSet<&str> = Family::ALL.iter().map(|f| f.equation()).collect();
        assert_eq!(names.len(), FAMILY_COUNT);
        assert_eq!(eqs.len(), FAMILY_COUNT);
        assert_eq!(Family::StrikeAngle.unit(), "rad");
        assert_eq!(Family::SurfaceSpeed.unit(), "m/s");
        assert_eq!(Family::ControlAuv.unit(), "ratio");
        assert_eq!(Family::Seabed.unit(), "m");
    }
}

/// Eqs. 2–4: control limits.
mod control_ratio_eqs_2_to_4 {
    use super::*;

    /// Within the limits the value is the worst ratio minus 1:
    /// max(0.05/0.1, 0.15/0.2, 2/10) − 1 = 0.75 − 1 = −0.25.
    #[test]
    fn satisfied_is_worst_ratio_minus_one() {
        close(
            control_ratio(&ctl(-0.05, 0.15, 2.0), &uaav_limits()),
            -0.25,
            "inside",
        );
    }

    /// Exactly at every limit (either sign) the value is 0.
    #[test]
    fn at_the_limits_is_zero() {
        close(
            control_ratio(&ctl(0.1, -0.2, 10.0), &uaav_limits()),
            0.0,
            "+q −r +a",
        );
        close(
            control_ratio(&ctl(-0.1, 0.2, -10.0), &uaav_limits()),
            0.0,
            "−q +r −a",
        );
    }

    /// A violation is measured by the worst channel, whichever it is and
    /// whatever its sign: q −0.13 → 0.3, r −0.3 → 0.5, a −12 → 0.2.
    #[test]
    fn violated_by_each_channel() {
        let l = uaav_limits();
        close(control_ratio(&ctl(-0.13, 0.1, 5.0), &l), 0.3, "q");
        close(control_ratio(&ctl(0.05, -0.3, 5.0), &l), 0.5, "r");
        close(control_ratio(&ctl(0.05, 0.1, -12.0), &l), 0.2, "a");
    }

    /// `uaav_limits` picks the air limits for z < 0 and the water limits
    /// for z ≥ 0 (the surface itself is water, SPEC §2).
    #[test]
    fn uaav_limits_follow_the_medium() {
        let set = split_set();
        assert_eq!(set.uaav_limits(&at(0.0, 0.0, -0.5, 50.0)), &set.uaav_air);
        assert_eq!(set.uaav_limits(&at(0.0, 0.0, 0.0, 50.0)), &set.uaav_water);
        assert_eq!(set.uaav_limits(&at(0.0, 0.0, 3.0, 50.0)), &set.uaav_water);
    }

    /// Eq. 2 in air: q = 0.08 against q^a = 0.1 gives 0.8 − 1 = −0.2.
    #[test]
    fn uaav_sample_uses_air_limits_in_air() {
        let set = split_set();
        let mut rec = Rec::default();
        set.uaav_sample(
            &mut rec,
            &at(0.0, 0.0, -1.0, 50.0),
            Some(&ctl(0.08, 0.0, 0.0)),
        );
        assert_eq!(rec.0[0].0, Family::ControlUaav);
        close(rec.0[0].1, -0.2, "air");
    }

    /// Eq. 3 in water: the same q = 0.08 against q^w = 0.05 gives
    /// 1.6 − 1 = 0.6, at the surface (z = 0) and below it.
    #[test]
    fn uaav_sample_uses_water_limits_in_water() {
        let set = split_set();
        for z in [0.0, 5.0] {
            let mut rec = Rec::default();
            set.uaav_sample(&mut rec, &at(0.0, 0.0, z, 50.0), Some(&ctl(0.08, 0.0, 0.0)));
            assert_eq!(rec.0[0].0, Family::ControlUaav);
            close(rec.0[0].1, 0.6, &format!("water z = {z}"));
        }
    }

    /// Without a control (the final moment) no Eq. 2–3 value is emitted.
    #[test]
    fn uaav_sample_without_control_has_no_control_value() {
        let mut rec = Rec::default();
        spec_set().uaav_sample(&mut rec, &at(0.0, 0.0, -1.0, 50.0), None);
        assert!(
            rec.0.iter().all(|e| e.0 != Family::ControlUaav),
            "{:?}",
            rec.0
        );
        let mut rec = Rec::default();
        spec_set().auv_sample(&mut rec, &at(0.0, 0.0, 20.0, 0.0), None);
        assert!(
            rec.0.iter().all(|e| e.0 != Family::ControlAuv),
            "{:?}",
            rec.0
        );
    }

    /// Eq. 4 uses the AUV's own limits: r = 0.06 against 0.08 is
    /// satisfied (0.75 − 1 = −0.25); r = 0.1 is violated by 0.25 (it
    /// would be satisfied under the UAAV's 0.2).
    #[test]
    fn auv_sample_uses_auv_limits() {
        let set = split_set();
        let s = at(0.0, 0.0, 20.0, 10.0);
        let mut rec = Rec::default();
        set.auv_sample(&mut rec, &s, Some(&ctl(0.02, 0.06, 1.0)));
        assert_eq!(rec.0[0].0, Family::ControlAuv);
        close(rec.0[0].1, -0.25, "satisfied");
        let mut rec = Rec::default();
        set.auv_sample(&mut rec, &s, Some(&ctl(0.02, 0.1, 1.0)));
        assert_eq!(rec.0[0].0, Family::ControlAuv);
        close(rec.0[0].1, 0.25, "violated");
    }
}

/// Eqs. 5 and 10: speed limits.
mod speed_eqs_5_and_10 {
    use super::*;

    /// Inside [0, V_max] the value is the distance to the nearer bound,
    /// negated: V = 60 of 100 → −40; both bounds are inclusive.
    #[test]
    fn satisfied_and_boundaries() {
        close(speed(60.0, 100.0), -40.0, "V = 60");
        close(speed(20.0, 100.0), -20.0, "V = 20 (nearer the lower bound)");
        close(speed(100.0, 100.0), 0.0, "V = V_max");
        close(speed(0.0, 100.0), 0.0, "V = 0");
    }

    /// Above V_max the value is the excess; a negative speed is violated
    /// by |V| (the lower bound 0 of Eqs. 5 and 10).
    #[test]
    fn violated_above_and_negative() {
        close(speed(112.5, 100.0), 12.5, "V = 112.5");
        close(speed(-3.0, 100.0), 3.0, "V = −3");
    }

    /// Eq. 5 takes V_max of the UAAV's medium: V = 80 is −20 in air
    /// (V^a = 100) and +20 in water (V^w = 60 in the split set).
    #[test]
    fn uaav_speed_limit_follows_the_medium() {
        let set = split_set();
        let value = |z: f64| {
            let mut rec = Rec::default();
            set.uaav_sample(&mut rec, &at(0.0, 0.0, z, 80.0), None);
            assert_eq!(rec.0[0].0, Family::SpeedUaav);
            rec.0[0].1
        };
        close(value(-1.0), -20.0, "air");
        close(value(0.0), 20.0, "surface");
        close(value(4.0), 20.0, "water");
    }

    /// Eq. 5 with the SPEC numbers: 100.5 m/s in air is 0.5 over, −2 m/s
    /// is 2 under.
    #[test]
    fn uaav_speed_violations() {
        let set = spec_set();
        for (v, want) in [(100.5, 0.5), (-2.0, 2.0), (99.0, -1.0)] {
            let mut rec = Rec::default();
            set.uaav_sample(&mut rec, &at(0.0, 0.0, -50.0, v), None);
            assert_eq!(rec.0[0].0, Family::SpeedUaav);
            close(rec.0[0].1, want, &format!("V = {v}"));
        }
    }

    /// Eq. 10 uses V_Amax = 50 (not the UAAV's 100): 45 → −5, 55 → 5,
    /// −2 → 2.
    #[test]
    fn auv_speed_uses_auv_limit() {
        let set = spec_set();
        for (v, want) in [(45.0, -5.0), (55.0, 5.0), (-2.0, 2.0), (0.0, 0.0)] {
            let mut rec = Rec::default();
            set.auv_sample(&mut rec, &at(0.0, 0.0, 20.0, v), None);
            assert_eq!(rec.0[0].0, Family::SpeedAuv);
            close(rec.0[0].1, want, &format!("V = {v}"));
        }
    }
}

/// Eq. 6 with the crossing rule (V_cri = 30, z_cri = 10).
mod surface_speed_eq_6 {
    use super::*;

    /// Eq. 6 on a segment from depth `z0` at speed `v0` to `z1` at `v1`.
    fn eq6(z0: f64, v0: f64, z1: f64, v1: f64) -> (f64, f64) {
        surface_speed(&at(0.0, 0.0, z0, v0), &at(0.0, 0.0, z1, v1), 30.0, 10.0)
    }

    /// Both ends in air above the band: the rule does not apply and the
    /// value is −d, d = −(−100) − 10 = 90 m, even at 100 m/s.
    #[test]
    fn both_above_band_is_negative_at_high_speed() {
        let (a, b) = eq6(-200.0, 100.0, -100.0, 100.0);
        close(a, -90.0, "from");
        close(b, -90.0, "to");
        // Slow: min(V − V_cri, −d) = min(−10, −90) = −90.
        let (a, _) = eq6(-200.0, 20.0, -100.0, 100.0);
        close(a, -90.0, "slow from");
        // Close to the band: d = 12 − 10 = 2.
        let (a, b) = eq6(-15.0, 100.0, -12.0, 100.0);
        close(a, -2.0, "near from");
        close(b, -2.0, "near to");
    }

    /// Both ends deep below the band: d = 30 − 10 = 20, value
    /// min(V − 30, −20), so −20 at 100 m/s and −25 at 5 m/s.
    #[test]
    fn both_below_band_is_negative() {
        let (a, b) = eq6(30.0, 100.0, 50.0, 5.0);
        close(a, -20.0, "from at 100 m/s");
        close(b, -25.0, "to at 5 m/s");
    }

    /// One end inside the band: both ends must satisfy V ≤ 30, including
    /// the one outside. 100 m/s outside → 70, 40 m/s inside → 10.
    #[test]
    fn one_end_inside_flags_both_ends() {
        let (a, b) = eq6(-20.0, 100.0, -5.0, 40.0);
        close(a, 70.0, "outside end");
        close(b, 10.0, "inside end");
        // Satisfied: 28 and 25 m/s → −2 and −5.
        let (a, b) = eq6(-20.0, 28.0, -5.0, 25.0);
        close(a, -2.0, "satisfied outside end");
        close(b, -5.0, "satisfied inside end");
    }

    /// Both ends inside the band (one in air, one in water): V − V_cri.
    #[test]
    fn both_inside_band() {
        let (a, b) = eq6(-3.0, 30.0, 4.0, 31.0);
        close(a, 0.0, "at V_cri");
        close(b, 1.0, "1 m/s over");
    }

    /// The loophole of SPEC §3: ends at −50 and +50 m, never sampled in the
    /// band, at 100 m/s must be flagged at both ends (70 m/s over).
    #[test]
    fn jump_over_band_is_flagged() {
        let (a, b) = eq6(-50.0, 100.0, 50.0, 100.0);
        close(a, 70.0, "from");
        close(b, 70.0, "to");
        // The same jump the other way (surfacing).
        let (a, b) = eq6(50.0, 100.0, -50.0, 100.0);
        close(a, 70.0, "reverse from");
        close(b, 70.0, "reverse to");
        // A jump at legal speed is satisfied: 30 → 0, 20 → −10.
        let (a, b) = eq6(-50.0, 30.0, 50.0, 20.0);
        close(a, 0.0, "slow from");
        close(b, -10.0, "slow to");
    }

    /// The band is closed: an end exactly at z = −z_cri or z = +z_cri makes
    /// the rule apply (d = 0).
    #[test]
    fn band_edges_are_inside() {
        let (a, b) = eq6(-30.0, 100.0, -10.0, 35.0);
        close(a, 70.0, "upper edge, far end");
        close(b, 5.0, "upper edge");
        let (a, b) = eq6(10.0, 31.0, 40.0, 100.0);
        close(a, 1.0, "lower edge");
        close(b, 70.0, "lower edge, far end");
    }

    /// As a segment approaches the band from above the value is
    /// min(V − V_cri, −d): at 100 m/s it is exactly −d and tends to 0, so
    /// it changes sign exactly at the edge; below V_cri it is V − V_cri on
    /// both sides of the edge (no jump).
    #[test]
    fn value_is_continuous_as_segment_approaches_band() {
        for gap in [8.0, 4.0, 1.0, 1e-3, 1e-9] {
            let (a, b) = eq6(-40.0, 100.0, -10.0 - gap, 100.0);
            close(a, -gap, &format!("fast from, gap {gap}"));
            close(b, -gap, &format!("fast to, gap {gap}"));
            // Same from below the band.
            let (a, _) = eq6(10.0 + gap, 100.0, 40.0, 100.0);
            close(a, -gap, &format!("fast from below, gap {gap}"));
        }
        // Below V_cri: −5 outside (while d < 5), at the edge and inside.
        for z1 in [-11.0, -10.0 - 1e-9, -10.0, -10.0 + 1e-9, -9.0] {
            let (_, b) = eq6(-40.0, 25.0, z1, 25.0);
            close(b, -5.0, &format!("slow, z1 = {z1}"));
        }
        // Farther than V_cri − V, the distance term takes over again
        // continuously: d = 7 > 5 → −7.
        let (_, b) = eq6(-40.0, 25.0, -17.0, 25.0);
        close(b, -7.0, "slow, far");
    }

    /// `surface_interval` emits the two ends' values in order (from, to),
    /// under `SurfaceSpeed`, with the set's V_cri and z_cri.
    #[test]
    fn surface_interval_emits_both_ends() {
        let mut rec = Rec::default();
        spec_set().surface_interval(
            &mut rec,
            &at(0.0, 0.0, -20.0, 100.0),
            &at(0.0, 0.0, -5.0, 40.0),
        );
        assert_record(
            &rec,
            &[(Family::SurfaceSpeed, 70.0), (Family::SurfaceSpeed, 10.0)],
        );
    }
}

/// Eq. 7: contact at the end of phase 1 (d_com = 50, margin 1e-3).
mod contact_eq_7 {
    use super::*;

    /// The AUV of SPEC §7.
    fn auv() -> State<f64> {
        at(-1000.0, 100.0, 20.0, 0.0)
    }

    /// Under water at 25 m (offset (12, 16, 15)): max(−35 + 0.001, 25 − 50)
    /// = −25.
    #[test]
    fn satisfied_within_d_com() {
        let u = at(-988.0, 116.0, 35.0, 30.0);
        close(spec_set().contact(&u, &auv()), -25.0, "contact");
    }

    /// Too far: offset (36, 48, 0) is 60 m, 10 m beyond d_com.
    #[test]
    fn violated_by_distance() {
        let u = at(-964.0, 148.0, 20.0, 30.0);
        close(spec_set().contact(&u, &auv()), 10.0, "contact");
    }

    /// Close but still in air at z = −2: violated by 2 + margin = 2.001.
    #[test]
    fn violated_in_air() {
        let u = at(-1000.0, 100.0, -2.0, 30.0);
        close(spec_set().contact(&u, &auv()), 2.001, "contact");
    }

    /// The strict z > 0: z = 0 is violated by exactly the margin; z =
    /// margin is satisfied at the boundary (distance term −30.001).
    #[test]
    fn strict_margin_on_depth() {
        let set = spec_set();
        close(
            set.contact(&at(-1000.0, 100.0, 0.0, 30.0), &auv()),
            1e-3,
            "z = 0",
        );
        close(
            set.contact(&at(-1000.0, 100.0, 1e-3, 30.0), &auv()),
            0.0,
            "z = margin",
        );
        close(
            contact(&at(-1000.0, 100.0, 0.0, 30.0), &auv(), 50.0, 0.25),
            0.25,
            "margin passed through",
        );
    }
}

/// Eq. 9: both vehicles under water in phase 2 (margin 1e-3).
mod submerged_eq_9 {
    use super::*;

    /// z = 5 is satisfied by 5 − 0.001; z = margin sits on the boundary.
    #[test]
    fn satisfied() {
        close(submerged(5.0, 1e-3), -4.999, "z = 5");
        close(submerged(1e-3, 1e-3), 0.0, "z = margin");
    }

    /// z = 0 (on the surface) is violated by the margin; z = −2 by 2.001.
    #[test]
    fn violated_with_strict_margin() {
        close(submerged(0.0, 1e-3), 1e-3, "z = 0");
        close(submerged(-2.0, 1e-3), 2.001, "z = −2");
    }

    /// `pair_sample` emits Submerged for the UAAV, Submerged for the AUV,
    /// then Separation, with the set's margin and d_safe.
    #[test]
    fn pair_sample_order_and_values() {
        let set = spec_set();
        // Offset (12, 16, 15): 25 m apart.
        let mut rec = Rec::default();
        set.pair_sample(
            &mut rec,
            &at(12.0, 16.0, 20.0, 30.0),
            &at(0.0, 0.0, 5.0, 10.0),
        );
        assert_record(
            &rec,
            &[
                (Family::Submerged, -19.999),
                (Family::Submerged, -4.999),
                (Family::Separation, -15.0),
            ],
        );
        // UAAV in air, AUV on the surface, offset (2, 3, 6): 7 m apart.
        let mut rec = Rec::default();
        set.pair_sample(
            &mut rec,
            &at(2.0, 3.0, -6.0, 30.0),
            &at(0.0, 0.0, 0.0, 10.0),
        );
        assert_record(
            &rec,
            &[
                (Family::Submerged, 6.001),
                (Family::Submerged, 1e-3),
                (Family::Separation, 3.0),
            ],
        );
    }
}

/// Eq. 11: debris spheres (centre (100, 200, 10), ρ = 20).
mod debris_eq_11 {
    use super::*;

    fn sphere() -> Sphere {
        spec_set().debris[0]
    }

    /// Outside: offset (12, 16, 15) is 25 m from the centre → 20 − 25 = −5;
    /// on the sphere (offset (12, 16, 0), 20 m) → 0.
    #[test]
    fn satisfied_outside_and_on_sphere() {
        close(debris([112.0, 216.0, 25.0], &sphere()), -5.0, "outside");
        close(debris([112.0, 216.0, 10.0], &sphere()), 0.0, "on sphere");
    }

    /// Inside: offset (2, 3, 6) is 7 m from the centre → 20 − 7 = 13.
    #[test]
    fn violated_inside() {
        close(debris([102.0, 203.0, 16.0], &sphere()), 13.0, "inside");
    }

    /// In air, Eq. 11 is skipped even inside the sphere's part above the
    /// water (z = −6 is 16 m from the centre, which would be +4): the UAAV
    /// sample is exactly [control 0, speed 0, seabed −201].
    #[test]
    fn uaav_sample_skips_debris_in_air() {
        let mut rec = Rec::default();
        spec_set().uaav_sample(
            &mut rec,
            &at(100.0, 200.0, -6.0, 100.0),
            Some(&ctl(0.1, 0.0, 0.0)),
        );
        // Seabed: −6 − (200 + 5 − 5) + 5 = −201.
        assert_record(
            &rec,
            &[
                (Family::ControlUaav, 0.0),
                (Family::SpeedUaav, 0.0),
                (Family::Seabed, -201.0),
            ],
        );
    }

    /// A sink that asks for [`Sink::debris_rows_in_air`]: a sphere wholly
    /// under water (centre z 30, ρ 20) gets its row in air too, satisfied
    /// by geometry (at z = −6 the UAAV is 36 m from its centre: −16), while
    /// the sphere that pokes out of the water (centre z 10) still gets none.
    #[test]
    fn debris_rows_in_air_hold_only_wholly_submerged_spheres() {
        struct InAir(Rec);
        impl Sink<f64> for InAir {
            fn constraint(&mut self, family: Family, value: f64) {
                self.0.constraint(family, value);
            }
            fn debris_rows_in_air(&self) -> bool {
                true
            }
        }
        let mut set = spec_set();
        set.debris.push(Sphere {
            center: [100.0, 200.0, 30.0],
            radius_m: 20.0,
        });
        let mut rec = InAir(Rec::default());
        set.environment(&mut rec, &at(100.0, 200.0, -6.0, 100.0));
        assert_record(&rec.0, &[(Family::Debris, -16.0), (Family::Seabed, -201.0)]);
        let mut plain = Rec::default();
        set.environment(&mut plain, &at(100.0, 200.0, -6.0, 100.0));
        assert_record(&plain, &[(Family::Seabed, -201.0)]);
    }

    /// Under water Eq. 11 is applied, from z = 0 on: at (100, 200, 0) the
    /// UAAV is 10 m from the centre → violated by 10.
    #[test]
    fn uaav_sample_applies_debris_in_water() {
        let set = spec_set();
        let mut rec = Rec::default();
        set.uaav_sample(&mut rec, &at(100.0, 200.0, 0.0, 20.0), None);
        // Speed: max(−20, 20 − 100) = −20; seabed: 0 − 200 + 5 = −195.
        assert_record(
            &rec,
            &[
                (Family::SpeedUaav, -20.0),
                (Family::Debris, 10.0),
                (Family::Seabed, -195.0),
            ],
        );
        // Full sample at (112, 216, 25), 40 m/s, control at half the limits:
        // control −0.5, speed max(−40, −60) = −40, debris −5,
        // seabed 25 − (200 + 5.6 − 5.4) + 5 = −170.2.
        let mut rec = Rec::default();
        set.uaav_sample(
            &mut rec,
            &at(112.0, 216.0, 25.0, 40.0),
            Some(&ctl(0.05, 0.1, 5.0)),
        );
        assert_record(
            &rec,
            &[
                (Family::ControlUaav, -0.5),
                (Family::SpeedUaav, -40.0),
                (Family::Debris, -5.0),
                (Family::Seabed, -170.2),
            ],
        );
    }

    /// `auv_sample` emits [control, speed, one debris value per sphere in
    /// order, seabed]: at (102, 203, 16), 20 m/s, no control:
    /// control −1, speed max(−20, −30) = −20, debris 13 and (second sphere, centre
    /// (102, 203, 41), ρ 5: 25 m away) −20, seabed 16 − 200.025 + 5.
    #[test]
    fn auv_sample_one_value_per_sphere() {
        let mut set = spec_set();
        set.debris.push(Sphere {
            center: [102.0, 203.0, 41.0],
            radius_m: 5.0,
        });
        let mut rec = Rec::default();
        set.auv_sample(
            &mut rec,
            &at(102.0, 203.0, 16.0, 20.0),
            Some(&Control::zero()),
        );
        assert_record(
            &rec,
            &[
                (Family::ControlAuv, -1.0),
                (Family::SpeedAuv, -20.0),
                (Family::Debris, 13.0),
                (Family::Debris, -20.0),
                (Family::Seabed, -179.025),
            ],
        );
    }
}

/// Eq. 12: sloped seabed `z_seabed = 200 + 0.05 x − 0.025 y`, clearance 5.
mod seabed_eq_12 {
    use super::*;

    fn bed() -> Seabed {
        spec_set().seabed
    }

    /// At (400, −800) the seabed is 200 + 20 + 20 = 240 m, so the limit is
    /// 235: z = 230 → −5, z = 235 → 0.
    #[test]
    fn satisfied_on_deep_side() {
        close(bed().depth(400.0, -800.0), 240.0, "depth");
        close(seabed([400.0, -800.0, 230.0], &bed()), -5.0, "z = 230");
        close(seabed([400.0, -800.0, 235.0], &bed()), 0.0, "z = 235");
    }

    /// Inside the clearance: z = 238 at (400, −800) → 3.
    #[test]
    fn violated_within_clearance() {
        close(seabed([400.0, -800.0, 238.0], &bed()), 3.0, "z = 238");
    }

    /// The slopes matter: z = 230 is fine at (400, −800) but 35 m too deep
    /// at the origin (seabed 200) and on the shallow side (−400, 800)
    /// (seabed 160) z = 150 → −5 while z = 160, on the floor, → 5.
    #[test]
    fn slopes_move_the_floor() {
        close(seabed([0.0, 0.0, 230.0], &bed()), 35.0, "origin");
        close(bed().depth(-400.0, 800.0), 160.0, "shallow depth");
        close(seabed([-400.0, 800.0, 150.0], &bed()), -5.0, "shallow ok");
        close(seabed([-400.0, 800.0, 160.0], &bed()), 5.0, "on the floor");
        // x and y slopes act separately: (400, 0) → 220, (0, −800) → 220.
        close(seabed([400.0, 0.0, 216.0], &bed()), 1.0, "x slope");
        close(seabed([0.0, -800.0, 214.0], &bed()), -1.0, "y slope");
    }

    /// Eq. 12 is emitted in air too (both vehicles, always), for the UAAV
    /// and the AUV: (0, 0, −200) → −200 − 200 + 5 = −395 (debris removed
    /// for the AUV so that the sample is only speed and seabed).
    #[test]
    fn emitted_in_air_and_for_auv() {
        let mut set = spec_set();
        let mut rec = Rec::default();
        set.uaav_sample(&mut rec, &at(0.0, 0.0, -200.0, 100.0), None);
        assert_record(&rec, &[(Family::SpeedUaav, 0.0), (Family::Seabed, -395.0)]);
        set.debris.clear();
        let mut rec = Rec::default();
        set.auv_sample(&mut rec, &at(400.0, -800.0, 238.0, 0.0), None);
        assert_record(&rec, &[(Family::SpeedAuv, 0.0), (Family::Seabed, 3.0)]);
    }
}

/// Eq. 13: UAAV–AUV separation (d_safe = 10).
mod separation_eq_13 {
    use super::*;

    /// 25 m apart (offset (12, 16, 15)) → 10 − 25 = −15; exactly 10 m
    /// (offset (6, 8, 0)) → 0.
    #[test]
    fn satisfied() {
        let a = at(-50.0, 30.0, 40.0, 10.0);
        close(
            separation(&at(-38.0, 46.0, 55.0, 10.0), &a, 10.0),
            -15.0,
            "25 m",
        );
        close(
            separation(&at(-44.0, 38.0, 40.0, 10.0), &a, 10.0),
            0.0,
            "10 m",
        );
    }

    /// 7 m apart (offset (2, 3, 6)) → 3, in either order.
    #[test]
    fn violated() {
        let a = at(-50.0, 30.0, 40.0, 10.0);
        let u = at(-48.0, 33.0, 46.0, 10.0);
        close(separation(&u, &a, 10.0), 3.0, "U, A");
        close(separation(&a, &u, 10.0), 3.0, "A, U");
    }
}

/// Eq. 14: strike angles (θ_min = φ_min = 30°), a disjunction.
mod strike_angles_eq_14 {
    use super::*;

    /// Eq. 14 through the set's `strike`, which must emit one value.
    fn strike(u: State<f64>, a: State<f64>) -> f64 {
        let mut rec = Rec::default();
        spec_set().strike(&mut rec, &u, &a);
        assert_eq!(rec.0.len(), 1);
        assert_eq!(rec.0[0].0, Family::StrikeAngle);
        rec.0[0].1
    }

    /// The paper's Table 2: Δθ = 18.64° (< 30°) but Δφ = 89.33°, so it is
    /// satisfied through the yaw branch: min(11.36°, −59.33°) = −59.33°.
    #[test]
    fn table_2_disjunction_is_satisfied() {
        let u = angles(deg(-10.0), deg(40.0));
        let a = angles(deg(8.64), deg(-49.33));
        close(strike(u, a), deg(-59.33), "Table 2");
        close(strike(a, u), deg(-59.33), "swapped");
    }

    /// The pitch branch alone can satisfy it: Δθ = 45°, Δφ = 5° →
    /// min(−15°, 25°) = −15°.
    #[test]
    fn pitch_branch_satisfies() {
        close(
            strike(angles(deg(20.0), deg(5.0)), angles(deg(-25.0), 0.0)),
            deg(-15.0),
            "pitch",
        );
    }

    /// Both differences too small: Δθ = 10°, Δφ = 20° → min(20°, 10°) = 10°.
    #[test]
    fn violated_when_both_small() {
        close(
            strike(angles(deg(5.0), deg(-10.0)), angles(deg(-5.0), deg(10.0))),
            deg(10.0),
            "both small",
        );
        // Exactly 30° in yaw sits on the boundary.
        close(
            strike(angles(0.0, deg(30.0)), angles(0.0, 0.0)),
            0.0,
            "boundary",
        );
    }

    /// Yaw wraps across ±π: 170° and −170° differ by 20°, not 340°, so
    /// the value is 30° − 20° = 10° (unwrapped it would be satisfied).
    #[test]
    fn yaw_difference_wraps_across_pi() {
        close(
            strike(angles(0.0, deg(170.0)), angles(0.0, deg(-170.0))),
            deg(10.0),
            "170 vs −170",
        );
        // In radians: π − 0.1 and −π + 0.1 differ by 0.2.
        close(
            strike(angles(0.0, PI - 0.1), angles(0.0, -PI + 0.1)),
            PI / 6.0 - 0.2,
            "π − 0.1 vs −π + 0.1",
        );
        // Satisfied across the cut: 150° and −100° differ by 110° → −80°.
        close(
            strike(angles(0.0, deg(150.0)), angles(0.0, deg(-100.0))),
            deg(-80.0),
            "150 vs −100",
        );
        // Whole extra turns do not count: 10° and 370° + 5° differ by 5°.
        close(
            strike(angles(0.0, deg(10.0)), angles(0.0, deg(375.0))),
            deg(25.0),
            "extra turn",
        );
    }

    /// Pitch wraps too: 3 and −3 rad differ by 2π − 6 ≈ 0.283 rad; with
    /// equal yaw the value is π/6 − (2π − 6).
    #[test]
    fn pitch_difference_wraps() {
        close(
            strike_angles(&angles(3.0, 1.0), &angles(-3.0, 1.0), PI / 6.0, PI / 6.0),
            PI / 6.0 - (2.0 * PI - 6.0),
            "pitch wrap",
        );
    }

    /// The set's own θ_min and φ_min are used: the free function with
    /// θ_min = 50°, φ_min = 100° on Table 2's case gives
    /// min(31.36°, 10.67°) = 10.67°.
    #[test]
    fn thresholds_are_passed_through() {
        let u = angles(deg(-10.0), deg(40.0));
        let a = angles(deg(8.64), deg(-49.33));
        close(
            strike_angles(&u, &a, deg(50.0), deg(100.0)),
            deg(100.0 - 89.33),
            "thresholds",
        );
    }
}

/// `wrap_angle` onto (−π, π].
mod wrap_angle_range {
    use super::*;

    /// π stays π and −π maps to π (the interval is open at −π).
    #[test]
    fn pi_and_minus_pi_map_to_pi() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        close(wrap_angle(3.0 * PI), PI, "3π");
        close(wrap_angle(-3.0 * PI), PI, "−3π");
    }

    /// Hand values: 0 → 0, 3π/2 → −π/2, −3π/2 → π/2, 2π → 0, 7 → 7 − 2π,
    /// −7 → 2π − 7, π + 1e-9 → −π + 1e-9, and values inside stay put.
    #[test]
    fn hand_values() {
        close(wrap_angle(0.0), 0.0, "0");
        close(wrap_angle(1.5 * PI), -0.5 * PI, "3π/2");
        close(wrap_angle(-1.5 * PI), 0.5 * PI, "−3π/2");
        close(wrap_angle(2.0 * PI), 0.0, "2π");
        close(wrap_angle(7.0), 7.0 - 2.0 * PI, "7");
        close(wrap_angle(-7.0), 2.0 * PI - 7.0, "−7");
        close(wrap_angle(PI + 1e-9), -PI + 1e-9, "π + 1e-9");
        close(wrap_angle(-PI + 1e-9), -PI + 1e-9, "−π + 1e-9");
        assert_eq!(wrap_angle(1.0), 1.0);
        assert_eq!(wrap_angle(-3.0), -3.0);
    }

    /// Over a sweep of ±5 turns the result is in (−π, π] and differs from
    /// the input by a whole number of turns.
    #[test]
    fn sweep_lands_in_range() {
        for i in -1000..=1000 {
            let angle = i as f64 * 0.0314159 + 0.001;
            let w = wrap_angle(angle);
            assert!(w > -PI && w <= PI, "wrap_angle({angle}) = {w}");
            let turns = (angle - w) / (2.0 * PI);
            assert!(
                (turns - turns.round()).abs() < 1e-12,
                "wrap_angle({angle}) = {w} is not a whole number of turns away"
            );
        }
    }

    /// One ulp above −π is inside (−π, π], but `(π − a)/(2π)` rounds to 1;
    /// 13π lands a few ulps above π before the final correction.
    #[test]
    fn range_is_exact_at_the_ends() {
        // One ulp toward zero from −π (MSRV 1.85 has no f64::next_up).
        let just_above = f64::from_bits((-PI).to_bits() - 1);
        assert!(just_above > -PI);
        let w = wrap_angle(just_above);
        assert!(w > -PI && w <= PI, "wrap_angle({just_above:e}) = {w:e}");
        let w = wrap_angle(13.0 * PI);
        assert!(w > -PI && w <= PI, "wrap_angle(13π) = {w:e}");
    }
}
