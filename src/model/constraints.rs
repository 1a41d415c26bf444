//! The constraint families of SPEC §3 as signed violations: a value `≤ 0`
//! is satisfied, a positive value says by how much it is broken (in the
//! family's unit). Every function here is one equation of the paper.

use super::environment::{Seabed, Sphere};
use super::real::{norm3, sub3, Real};
use super::vehicle::{Control, Limits, State};

/// The constraint families, in report order. Eq. 8 (one final time for
/// both vehicles) holds by construction of the phase-2 transcription.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Eqs. 2–3: UAAV control limits of its medium (ratio to the limit − 1).
    ControlUaav,
    /// Eq. 4: AUV control limits (ratio to the limit − 1).
    ControlAuv,
    /// Eq. 5: UAAV speed within [0, V_max of its medium] (m/s).
    SpeedUaav,
    /// Eq. 6: UAAV speed ≤ V_Ucri near the surface, with the crossing rule (m/s).
    SurfaceSpeed,
    /// Eq. 7: contact at the end of phase 1 (m).
    Contact,
    /// Eq. 9: both vehicles under water in phase 2 (m).
    Submerged,
    /// Eq. 10: AUV speed within [0, V_Amax] (m/s).
    SpeedAuv,
    /// Eq. 11: outside every debris sphere while under water (m).
    Debris,
    /// Eq. 12: above the seabed by the clearance (m).
    Seabed,
    /// Eq. 13: UAAV–AUV distance ≥ d_safe in phase 2 (m).
    Separation,
    /// Eq. 14: strike-angle difference, pitch or yaw (rad).
    StrikeAngle,
}

/// Number of families.
pub const FAMILY_COUNT: usize = 11;

impl Family {
    /// Every family, in report order.
    pub const ALL: [Family; FAMILY_COUNT] = [
        Family::ControlUaav,
        Family::ControlAuv,
        Family::SpeedUaav,
        Family::SurfaceSpeed,
        Family::Contact,
        Family::Submerged,
        Family::SpeedAuv,
        Family::Debris,
        Family::Seabed,
        Family::Separation,
        Family::StrikeAngle,
    ];

    /// Position in [`Family::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The paper's equation(s).
    pub fn equation(self) -> &'static str {
        match self {
            Family::ControlUaav => "Eq. 2-3",
            Family::ControlAuv => "Eq. 4",
            Family::SpeedUaav => "Eq. 5",
            Family::SurfaceSpeed => "Eq. 6",
            Family::Contact => "Eq. 7",
            Family::Submerged => "Eq. 9",
            Family::SpeedAuv => "Eq. 10",
            Family::Debris => "Eq. 11",
            Family::Seabed => "Eq. 12",
            Family::Separation => "Eq. 13",
            Family::StrikeAngle => "Eq. 14",
        }
    }

    /// Short machine-friendly name (CSV columns).
    pub fn name(self) -> &'static str {
        match self {
            Family::ControlUaav => "control_uaav",
            Family::ControlAuv => "control_auv",
            Family::SpeedUaav => "speed_uaav",
            Family::SurfaceSpeed => "surface_speed",
            Family::Contact => "contact",
            Family::Submerged => "submerged",
            Family::SpeedAuv => "speed_auv",
            Family::Debris => "debris",
            Family::Seabed => "seabed",
            Family::Separation => "separation",
            Family::StrikeAngle => "strike_angle",
        }
    }

    /// Unit of the family's violation.
    pub fn unit(self) -> &'static str {
        match self {
            Family::ControlUaav | Family::ControlAuv => "ratio",
            Family::SpeedUaav | Family::SurfaceSpeed | Family::SpeedAuv => "m/s",
            Family::StrikeAngle => "rad",
            _ => "m",
        }
    }
}

/// Every setting the constraints need, taken from the scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintSet {
    /// UAAV limits in air (Eqs. 2, 5).
    pub uaav_air: Limits,
    /// UAAV limits in water (Eqs. 3, 5).
    pub uaav_water: Limits,
    /// AUV limits (Eqs. 4, 10).
    pub auv: Limits,
    /// Speed limit near the surface V_Ucri (m/s, Eq. 6).
    pub v_cri_mps: f64,
    /// Half-width of the surface band z_Ucri (m, Eq. 6).
    pub z_cri_m: f64,
    /// Communication distance d_com (m, Eq. 7).
    pub d_com_m: f64,
    /// Safety distance d_safe (m, Eq. 13).
    pub d_safe_m: f64,
    /// Minimum pitch difference θ_min (rad, Eq. 14).
    pub theta_min_rad: f64,
    /// Minimum yaw difference φ_min (rad, Eq. 14).
    pub phi_min_rad: f64,
    /// Margin turning the strict `z > 0` of Eqs. 7 and 9 into `z ≥ margin` (m).
    pub strict_margin_m: f64,
    /// Debris spheres (Eq. 11).
    pub debris: Vec<Sphere>,
    /// Seabed (Eq. 12).
    pub seabed: Seabed,
}

/// Receives every constraint value of a simulated trajectory, in a fixed
/// order, and optionally every sampling moment.
pub trait Sink<T: Real> {
    /// One constraint value (`≤ 0` satisfied).
    fn constraint(&mut self, family: Family, value: T);
    /// One sampling moment: mission time and both vehicles' states and controls.
    fn sample(&mut self, _t: T, _uaav: (&State<T>, &Control<T>), _auv: (&State<T>, &Control<T>)) {}
    /// Emit each smooth piece of a maximum as its own row (Eqs. 2–5, 7, 10)
    /// instead of the maximum, for a gradient solver that linearises them;
    /// the largest row is then the same value. Default `false`: one row
    /// per constraint.
    fn smooth_rows(&self) -> bool {
        false
    }
    /// Emit Eq. 11's rows of every sphere that lies wholly under water at
    /// every sampling moment, in air too, where its row is satisfied by
    /// geometry: the same verdict, and rows that do not come and go as a
    /// sample crosses the surface (a gradient solver's second-order
    /// correction needs the rows of a trial point to match its model's).
    /// Default `false`: under water only, as SPEC §3 states Eq. 11.
    fn debris_rows_in_air(&self) -> bool {
        false
    }
    /// The sink has seen enough (its violation is past a caller's budget):
    /// a simulation may stop at its next sampling moment, its end value
    /// then partial. Default `false`.
    fn exhausted(&self) -> bool {
        false
    }
}

impl ConstraintSet {
    /// UAAV limits of the medium it is in (Eqs. 2, 3, 5).
    pub fn uaav_limits(&self, s: &State<f64>) -> &Limits {
        if s.in_water() {
            &self.uaav_water
        } else {
            &self.uaav_air
        }
    }

    /// Constraints of the UAAV on its own at one sampling moment: Eqs. 2–3
    /// (when `control` is applied from this moment), 5, 11, 12.
    pub fn uaav_sample<T: Real, S: Sink<T>>(
        &self,
        sink: &mut S,
        s: &State<T>,
        control: Option<&Control<T>>,
    ) {
        let limits = self.uaav_limits(&s.re());
        if let Some(u) = control {
            emit_control(sink, Family::ControlUaav, u, limits);
        }
        emit_speed(sink, Family::SpeedUaav, s.speed, limits.v_max);
        self.environment(sink, s);
    }

    /// Constraints of the AUV on its own at one sampling moment: Eqs. 4,
    /// 10, 11, 12.
    pub fn auv_sample<T: Real, S: Sink<T>>(
        &self,
        sink: &mut S,
        s: &State<T>,
        control: Option<&Control<T>>,
    ) {
        if let Some(u) = control {
            emit_control(sink, Family::ControlAuv, u, &self.auv);
        }
        emit_speed(sink, Family::SpeedAuv, s.speed, self.auv.v_max);
        self.environment(sink, s);
    }

    /// Phase-2 constraints on the pair at one sampling moment: Eqs. 9, 13.
    pub fn pair_sample<T: Real, S: Sink<T>>(&self, sink: &mut S, uaav: &State<T>, auv: &State<T>) {
        sink.constraint(Family::Submerged, submerged(uaav.z(), self.strict_margin_m));
        sink.constraint(Family::Submerged, submerged(auv.z(), self.strict_margin_m));
        sink.constraint(Family::Separation, separation(uaav, auv, self.d_safe_m));
    }

    /// Eq. 6 over one sampling interval of the UAAV, with the crossing rule.
    pub fn surface_interval<T: Real, S: Sink<T>>(
        &self,
        sink: &mut S,
        from: &State<T>,
        to: &State<T>,
    ) {
        let (a, b) = surface_speed(from, to, self.v_cri_mps, self.z_cri_m);
        sink.constraint(Family::SurfaceSpeed, a);
        sink.constraint(Family::SurfaceSpeed, b);
    }

    /// Eq. 7 for the pair.
    pub fn contact<T: Real>(&self, uaav: &State<T>, auv: &State<T>) -> T {
        contact(uaav, auv, self.d_com_m, self.strict_margin_m)
    }

    /// Eq. 7 into `sink`: one row, or its two pieces when the sink asks for
    /// smooth rows.
    pub fn emit_contact<T: Real, S: Sink<T>>(&self, sink: &mut S, uaav: &State<T>, auv: &State<T>) {
        if sink.smooth_rows() {
            for v in contact_rows(uaav, auv, self.d_com_m, self.strict_margin_m) {
                sink.constraint(Family::Contact, v);
            }
        } else {
            sink.constraint(Family::Contact, self.contact(uaav, auv));
        }
    }

    /// Eq. 14 at the strike.
    pub fn strike<T: Real, S: Sink<T>>(&self, sink: &mut S, uaav: &State<T>, auv: &State<T>) {
        sink.constraint(
            Family::StrikeAngle,
            strike_angles(uaav, auv, self.theta_min_rad, self.phi_min_rad),
        );
    }

    /// Eqs. 11 (one value per sphere, under water only unless the sink asks
    /// for [`Sink::debris_rows_in_air`]) and 12.
    pub fn environment<T: Real, S: Sink<T>>(&self, sink: &mut S, s: &State<T>) {
        let water = s.in_water();
        if water || sink.debris_rows_in_air() {
            for sphere in self.debris.iter().filter(|d| water || d.wholly_submerged()) {
                sink.constraint(Family::Debris, debris(s.position, sphere));
            }
        }
        sink.constraint(Family::Seabed, seabed(s.position, &self.seabed));
    }
}

/// Eqs. 2–4 into `sink`: one row, or six linear ones when the sink asks
/// for smooth rows (`±q/q_max − 1`, `±r/r_max − 1`, `±a/a_max − 1`).
fn emit_control<T: Real, S: Sink<T>>(
    sink: &mut S,
    family: Family,
    u: &Control<T>,
    limits: &Limits,
) {
    if sink.smooth_rows() {
        for (v, max) in [
            (u.q, limits.q_max),
            (u.r, limits.r_max),
            (u.a, limits.a_max),
        ] {
            sink.constraint(family, v / max - 1.0);
            sink.constraint(family, -v / max - 1.0);
        }
    } else {
        sink.constraint(family, control_ratio(u, limits));
    }
}

/// Eqs. 5 and 10 into `sink`: one row, or `−V` and `V − v_max` apart when
/// the sink asks for smooth rows.
fn emit_speed<T: Real, S: Sink<T>>(sink: &mut S, family: Family, v: T, v_max: f64) {
    if sink.smooth_rows() {
        sink.constraint(family, -v);
        sink.constraint(family, v - v_max);
    } else {
        sink.constraint(family, speed(v, v_max));
    }
}

/// Eq. 7's two pieces, `−z_U + margin` and `‖p_U − p_A‖ − d_com`, whose
/// larger is [`contact`].
pub fn contact_rows<T: Real>(uaav: &State<T>, auv: &State<T>, d_com: f64, margin: f64) -> [T; 2] {
    let distance = norm3(sub3(uaav.position, auv.position));
    [-uaav.z() + margin, distance - d_com]
}

/// Eqs. 2–4: the largest of |q|/q_max, |r|/r_max, |a|/a_max, minus 1.
pub fn control_ratio<T: Real>(u: &Control<T>, limits: &Limits) -> T {
    let q = u.q.abs() / limits.q_max;
    let r = u.r.abs() / limits.r_max;
    let a = u.a.abs() / limits.a_max;
    q.max(r).max(a) - 1.0
}

/// Eqs. 5 and 10: `0 ≤ V ≤ v_max`.
pub fn speed<T: Real>(v: T, v_max: f64) -> T {
    (-v).max(v - v_max)
}

/// Eq. 6 with the crossing rule over one sampling interval: when the
/// segment between the two samples reaches the band |z| ≤ z_cri (one end
/// inside, or the ends on opposite sides), both ends must satisfy
/// V ≤ V_cri. Returns one value per end.
///
/// Outside the band the value is `min(V − V_cri, −d)`, `d > 0` being the
/// segment's distance from the band, so that its sign changes exactly where
/// the rule starts to apply. It is continuous there only when V ≤ V_cri;
/// above V_cri it jumps by V − V_cri at the band's edge (no signed value
/// can be negative outside and V − V_cri inside without that jump), which
/// a linearisation across the edge must expect.
pub fn surface_speed<T: Real>(from: &State<T>, to: &State<T>, v_cri: f64, z_cri: f64) -> (T, T) {
    let (z0, z1) = (from.z(), to.z());
    let (lo, hi) = (z0.min(z1), z0.max(z1));
    let d = (lo - z_cri).max(-hi - z_cri);
    let end = |v: T| {
        let excess = v - v_cri;
        d.if_nonpositive(excess, excess.min(-d))
    };
    (end(from.speed), end(to.speed))
}

/// Eq. 7: `z_U ≥ margin` and `‖p_U − p_A‖ ≤ d_com`.
pub fn contact<T: Real>(uaav: &State<T>, auv: &State<T>, d_com: f64, margin: f64) -> T {
    let distance = norm3(sub3(uaav.position, auv.position));
    (-uaav.z() + margin).max(distance - d_com)
}

/// Eq. 9: `z ≥ margin`.
pub fn submerged<T: Real>(z: T, margin: f64) -> T {
    -z + margin
}

/// Eq. 11: `‖p − c‖ ≥ ρ`.
pub fn debris<T: Real>(p: [T; 3], sphere: &Sphere) -> T {
    let c = sphere.center.map(T::cst);
    -norm3(sub3(p, c)) + sphere.radius_m
}

/// Eq. 12: `z ≤ z_seabed(x, y) − clearance`.
pub fn seabed<T: Real>(p: [T; 3], seabed: &Seabed) -> T {
    let floor = p[0] * seabed.slope_x + p[1] * seabed.slope_y + seabed.depth_m;
    p[2] - floor + seabed.clearance_m
}

/// Eq. 13: `‖p_U − p_A‖ ≥ d_safe`.
pub fn separation<T: Real>(uaav: &State<T>, auv: &State<T>, d_safe: f64) -> T {
    -norm3(sub3(uaav.position, auv.position)) + d_safe
}

/// Eq. 14, a disjunction (SPEC §3, choice): `|Δθ| ≥ θ_min` or `|Δφ| ≥ φ_min`,
/// both differences wrapped to (−π, π]. The value is the smaller of the two
/// branch values, so it is satisfied when either branch is.
pub fn strike_angles<T: Real>(uaav: &State<T>, auv: &State<T>, theta_min: f64, phi_min: f64) -> T {
    let d_theta = wrap_angle(uaav.theta - auv.theta).abs();
    let d_phi = wrap_angle(uaav.phi - auv.phi).abs();
    (-d_theta + theta_min).min(-d_phi + phi_min)
}

/// Wraps an angle to (−π, π] (the shift is decided on the real part; a
/// final correction keeps the range exact where the division rounds).
pub fn wrap_angle<T: Real>(angle: T) -> T {
    use std::f64::consts::PI;
    let turns = ((PI - angle.re()) / (2.0 * PI)).floor();
    let wrapped = angle + 2.0 * PI * turns;
    if wrapped.re() > PI {
        wrapped - 2.0 * PI
    } else if wrapped.re() <= -PI {
        wrapped + 2.0 * PI
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests;
