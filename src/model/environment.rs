//! The scenario's own obstacles (SPEC §3, choice): debris spheres and a
//! seabed depth function. The paper gives neither.

use serde::{Deserialize, Serialize};

/// A debris sphere that a vehicle under water must keep out of (Eq. 11).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sphere {
    /// Centre (m).
    pub center: [f64; 3],
    /// Radius ρ (m).
    pub radius_m: f64,
}

/// A planar seabed, depth `z_seabed(x, y) = depth_m + slope_x·x + slope_y·y`
/// (m, positive downward), with the clearance vehicles keep above it (Eq. 12).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Seabed {
    /// Depth at the origin (m).
    pub depth_m: f64,
    /// Depth gained per metre along x (m/m).
    pub slope_x: f64,
    /// Depth gained per metre along y (m/m).
    pub slope_y: f64,
    /// Clearance kept above the seabed (m).
    pub clearance_m: f64,
}

impl Sphere {
    /// The sphere lies wholly in the water (z ≥ 0 everywhere on it), so no
    /// point in air is inside it.
    pub fn wholly_submerged(&self) -> bool {
        self.center[2] >= self.radius_m
    }
}

impl Seabed {
    /// Seabed depth below `(x, y)` (m).
    pub fn depth(&self, x: f64, y: f64) -> f64 {
        self.depth_m + self.slope_x * x + self.slope_y * y
    }
}
