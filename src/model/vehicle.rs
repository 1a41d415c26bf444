//! Vehicle state and control (SPEC §2).

use super::real::Real;

/// State of one vehicle: position (m, z positive downward), speed `V` (m/s),
/// pitch `theta` and yaw `phi` (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<T> {
    pub position: [T; 3],
    pub speed: T,
    pub theta: T,
    pub phi: T,
}

/// Control of one vehicle: pitch rate `q` (rad/s), yaw rate `r` (rad/s),
/// acceleration `a` (m/s²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control<T> {
    pub q: T,
    pub r: T,
    pub a: T,
}

impl<T: Copy> State<T> {
    /// The six components in the order x, y, z, V, θ, φ (the order of the
    /// trajectory files and of the lifted states).
    pub fn components(&self) -> [T; 6] {
        let [x, y, z] = self.position;
        [x, y, z, self.speed, self.theta, self.phi]
    }

    /// The state of six components in the order of [`State::components`].
    pub fn from_components([x, y, z, speed, theta, phi]: [T; 6]) -> State<T> {
        State {
            position: [x, y, z],
            speed,
            theta,
            phi,
        }
    }
}

impl<T: Real> State<T> {
    /// Depth `z` (m); negative in air.
    pub fn z(&self) -> T {
        self.position[2]
    }
    /// In water when `z ≥ 0` (SPEC §2).
    pub fn in_water(&self) -> bool {
        self.position[2].re() >= 0.0
    }
    /// The same state as plain values.
    pub fn re(&self) -> State<f64> {
        State {
            position: self.position.map(Real::re),
            speed: self.speed.re(),
            theta: self.theta.re(),
            phi: self.phi.re(),
        }
    }
}

impl State<f64> {
    /// Lifts a value state into any scalar type, as constants.
    pub fn lift<T: Real>(&self) -> State<T> {
        State {
            position: self.position.map(T::cst),
            speed: T::cst(self.speed),
            theta: T::cst(self.theta),
            phi: T::cst(self.phi),
        }
    }
}

impl<T: Real> Control<T> {
    /// No rates, no acceleration: a vehicle holding its state.
    pub fn zero() -> Self {
        Control {
            q: T::cst(0.0),
            r: T::cst(0.0),
            a: T::cst(0.0),
        }
    }
    /// The same control as plain values.
    pub fn re(&self) -> Control<f64> {
        Control {
            q: self.q.re(),
            r: self.r.re(),
            a: self.a.re(),
        }
    }
}

/// Bounds of one vehicle in one medium: `|q| ≤ q_max`, `|r| ≤ r_max`,
/// `|a| ≤ a_max` (Eqs. 2–4) and `0 ≤ V ≤ v_max` (Eqs. 5, 10).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Pitch-rate limit (rad/s).
    pub q_max: f64,
    /// Yaw-rate limit (rad/s).
    pub r_max: f64,
    /// Acceleration limit (m/s²).
    pub a_max: f64,
    /// Speed limit (m/s).
    pub v_max: f64,
}
