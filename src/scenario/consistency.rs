//! Consistency of a range-checked [`Scenario`] (issue 11, part 2): values
//! each in range that together leave no mission to plan — a vehicle that
//! starts in breach of a constraint, a target it may not reach, a contact
//! distance inside the target, a time limit no mission can meet. Each
//! check names the field and the reason, in the file's dotted path.

use crate::model::{Seabed, Sphere};
use crate::scenario::Scenario;

type Check = Result<(), (String, String)>;

fn fail(field: &str, reason: impl Into<String>) -> Check {
    Err((field.to_string(), reason.into()))
}

/// Every consistency check, first failure first.
pub fn consistent(s: &Scenario) -> Check {
    uaav_start(s)?;
    auv_start(s)?;
    target(s)?;
    strike(s)?;
    contact_time(s)
}

/// The first debris sphere containing `p`, with its index and distance.
fn inside_debris(debris: &[Sphere], p: [f64; 3]) -> Option<(usize, f64, f64)> {
    debris.iter().enumerate().find_map(|(k, d)| {
        let dist = distance(p, d.center);
        (dist < d.radius_m).then_some((k, dist, d.radius_m))
    })
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Deepest allowed z below `(x, y)`: the seabed less its clearance (Eq. 12).
fn floor(b: &Seabed, p: [f64; 3]) -> f64 {
    b.depth(p[0], p[1]) - b.clearance_m
}

/// The UAAV starts above the seabed's clearance (Eq. 12) and, inside the
/// surface band, no faster than V_Ucri (Eq. 6). It starts in air, where
/// debris (Eq. 11) does not apply.
fn uaav_start(s: &Scenario) -> Check {
    let start = &s.uaav.start;
    let p = start.position_m;
    if p[2] > floor(&s.seabed, p) {
        return fail(
            "uaav.start.position_m",
            format!(
                "the UAAV starts below the seabed's clearance (z = {} m, seabed {} m, \
                 clearance {} m)",
                p[2],
                s.seabed.depth(p[0], p[1]),
                s.seabed.clearance_m
            ),
        );
    }
    if p[2].abs() <= s.uaav.z_cri_m && start.speed_mps > s.uaav.v_cri_mps {
        return fail(
            "uaav.start.speed_mps",
            format!(
                "the UAAV starts inside the surface band |z| <= uaav.z_cri_m = {} m at {} m/s, \
                 faster than uaav.v_cri_mps = {} m/s (Eq. 6)",
                s.uaav.z_cri_m, start.speed_mps, s.uaav.v_cri_mps
            ),
        );
    }
    Ok(())
}

/// The AUV starts under water (checked with the ranges), above the
/// seabed's clearance (likewise) and outside every debris sphere (Eq. 11).
fn auv_start(s: &Scenario) -> Check {
    let p = s.auv.start.position_m;
    if let Some((k, dist, radius)) = inside_debris(&s.debris, p) {
        return fail(
            "auv.start.position_m",
            format!(
                "the AUV starts inside debris[{k}] ({dist:.3} m from its centre, radius \
                 {radius} m; Eq. 11)"
            ),
        );
    }
    Ok(())
}

/// The target's centre at mission time 0 lies where a vehicle may go:
/// above the seabed's clearance and outside every debris sphere.
fn target(s: &Scenario) -> Check {
    let p = s.target.position_m;
    if p[2] > floor(&s.seabed, p) {
        return fail(
            "target.position_m",
            format!(
                "the target's centre lies below the seabed's clearance (z = {} m, seabed \
                 {} m, clearance {} m): no vehicle may reach it (Eq. 12)",
                p[2],
                s.seabed.depth(p[0], p[1]),
                s.seabed.clearance_m
            ),
        );
    }
    if let Some((k, dist, radius)) = inside_debris(&s.debris, p) {
        return fail(
            "target.position_m",
            format!(
                "the target's centre lies inside debris[{k}] ({dist:.3} m from its centre, \
                 radius {radius} m): no vehicle may reach it (Eq. 11)"
            ),
        );
    }
    Ok(())
}

/// d_com reaches beyond the target's radius, and a hit is possible at all:
/// the triangle bound d_safe / 2 (SPEC §4) within radius + hit tolerance.
fn strike(s: &Scenario) -> Check {
    let (d_com, radius) = (s.strike.d_com_m, s.target.radius_m);
    if d_com < radius {
        return fail(
            "strike.d_com_m",
            format!("{d_com} m is smaller than the target radius target.radius_m = {radius} m"),
        );
    }
    let bound = 0.5 * s.strike.d_safe_m;
    let reach = radius + s.mission.hit_tolerance_m;
    if bound > reach {
        return fail(
            "strike.d_safe_m",
            format!(
                "no strike can hit: J2 >= d_safe / 2 = {bound} m exceeds the target radius \
                 plus mission.hit_tolerance_m = {reach} m (SPEC §4)"
            ),
        );
    }
    Ok(())
}

/// Shortest time to contact (Eq. 7): the UAAV covers the distance to the
/// AUV less d_com at no more than its top speed.
fn shortest_contact_s(s: &Scenario) -> f64 {
    let gap = distance(s.uaav.start.position_m, s.auv.start.position_m) - s.strike.d_com_m;
    gap.max(0.0) / s.uaav.air.v_max.max(s.uaav.water.v_max)
}

/// Phase 1's time limit and the whole method's latest final time leave
/// room for contact: a sampling moment at or after the shortest contact
/// time, and no later than the limit.
fn contact_time(s: &Scenario) -> Check {
    let shortest = shortest_contact_s(s);
    let dt = s.mission.dt_s;
    let first_moment = (shortest / dt - 1e-9).ceil() * dt;
    let limits = [
        Some(("phase1.max_time_s", s.phase1.max_time_s)),
        s.whole.tf_max_s.map(|t| ("whole.tf_max_s", t)),
    ];
    for (field, limit) in limits.into_iter().flatten() {
        let moment = if field == "whole.tf_max_s" {
            shortest
        } else {
            first_moment
        };
        if moment > limit + 1e-9 {
            return fail(
                field,
                format!(
                    "{limit} s leaves no feasible final time: the UAAV needs at least \
                     {shortest:.3} s at its top speed to come within strike.d_com_m of the \
                     AUV (Eq. 7)"
                ),
            );
        }
    }
    Ok(())
}
