//! Eq. 1 and its integration: classical RK4 with the control held at its
//! value at the start of the interval (zero-order hold, SPEC §2).
//!
//! Two shortcuts make a step cheap without changing the method: the
//! sines and cosines of the mid and end angles come from those of the
//! start angle by angle addition, and [`Integrator`] carries the end
//! angles' sines and cosines on to the next step, so that a step evaluates
//! only the sines and cosines of its two small half-step angles
//! ([`Real::sin_cos_small`]). Both are exact mathematics: derivatives
//! through them stay exact; values differ from [`textbook_rk4_step`] by
//! rounding only (a test bounds the drift over a 160 s mission).

use super::real::Real;
use super::vehicle::{Control, State};

/// Sines and cosines of a vehicle's pitch θ and yaw φ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attitude<T> {
    pub sin_theta: T,
    pub cos_theta: T,
    pub sin_phi: T,
    pub cos_phi: T,
}

impl<T: Real> Attitude<T> {
    /// The attitude of `s`, from its angles.
    #[inline]
    pub fn of(s: &State<T>) -> Self {
        Self::from_pairs(s.theta.sin_cos(), s.phi.sin_cos())
    }

    /// The attitude after turning by angles whose sines and cosines are
    /// `pitch` and `yaw` (angle addition).
    #[inline]
    fn turned(&self, (sdt, cdt): (T, T), (sdp, cdp): (T, T)) -> Self {
        Self::from_pairs(
            rotate(self.sin_theta, self.cos_theta, sdt, cdt),
            rotate(self.sin_phi, self.cos_phi, sdp, cdp),
        )
    }

    /// From the (sine, cosine) pairs of θ and φ.
    #[inline]
    fn from_pairs((sin_theta, cos_theta): (T, T), (sin_phi, cos_phi): (T, T)) -> Self {
        Attitude {
            sin_theta,
            cos_theta,
            sin_phi,
            cos_phi,
        }
    }

    /// Velocity of Eq. 1 at speed `v`: `v (cosθ cosφ, cosθ sinφ, sinθ)`.
    #[inline]
    fn velocity(&self, v: T) -> [T; 3] {
        let horizontal = v * self.cos_theta;
        [
            horizontal * self.cos_phi,
            horizontal * self.sin_phi,
            v * self.sin_theta,
        ]
    }
}

/// Advances `s` by `h` seconds under the held control `u` (one RK4 step).
#[inline]
pub fn rk4_step<T: Real>(s: &State<T>, u: &Control<T>, h: T) -> State<T> {
    rk4_step_from(s, &Attitude::of(s), u, h).0
}

/// One RK4 step from `s`, whose attitude is `start`; returns the next
/// state and its attitude.
///
/// With `u` held, θ, φ and V are linear in time and do not depend on the
/// position, so the RK4 stages 2 and 3 see the same angles and speed
/// (θ + q h/2, φ + r h/2, V + a h/2) and the angle and speed updates are
/// exact. The position update is then `h/6 (w₀ + 4 w_mid + w₁)` with
/// `w = V (cosθ cosφ, cosθ sinφ, sinθ)`: classical RK4 term for term,
/// the mid and end attitudes obtained from `start` by turning twice by
/// the half-step angles.
#[inline(always)]
pub fn rk4_step_from<T: Real>(
    s: &State<T>,
    start: &Attitude<T>,
    u: &Control<T>,
    h: T,
) -> (State<T>, Attitude<T>) {
    let half = h * 0.5;
    let (pitch, yaw) = T::sin_cos_small_pair(u.q * half, u.r * half);
    let mid = start.turned(pitch, yaw);
    let end = mid.turned(pitch, yaw);
    let w0 = start.velocity(s.speed);
    let wm = mid.velocity(s.speed + u.a * half);
    let v1 = s.speed + u.a * h;
    let w1 = end.velocity(v1);
    let sixth = h / 6.0;
    let advance = |k: usize| s.position[k] + sixth * (w0[k] + wm[k] * 4.0 + w1[k]);
    let next = State {
        position: [advance(0), advance(1), advance(2)],
        speed: v1,
        theta: s.theta + u.q * h,
        phi: s.phi + u.r * h,
    };
    (next, end)
}

/// RK4 integration of one vehicle that carries its attitude from each
/// step's end to the next step's start, so that a step needs no sine or
/// cosine of a full angle.
#[derive(Clone, Copy, Debug)]
pub struct Integrator<T> {
    attitude: Attitude<T>,
}

impl<T: Real> Integrator<T> {
    /// Starts at `s`.
    #[inline]
    pub fn new(s: &State<T>) -> Self {
        Integrator {
            attitude: Attitude::of(s),
        }
    }

    /// One RK4 step from `s`, which must be the state this integrator
    /// started at or last returned (its carried attitude is that state's).
    #[inline(always)]
    pub fn step(&mut self, s: &State<T>, u: &Control<T>, h: T) -> State<T> {
        // The stored angles round to their own ulp, which the carried
        // sines do not: the check allows for it (and says nothing of
        // non-finite states).
        let (theta, phi) = (s.theta.re(), s.phi.re());
        let tolerance = 1e-9 * (1.0 + theta.abs() + phi.abs());
        debug_assert!(
            !(theta.is_finite() && phi.is_finite())
                || ((self.attitude.sin_theta.re() - theta.sin()).abs() < tolerance
                    && (self.attitude.cos_phi.re() - phi.cos()).abs() < tolerance),
            "Integrator::step from a state it did not return"
        );
        let (next, attitude) = rk4_step_from(s, &self.attitude, u, h);
        self.attitude = attitude;
        next
    }
}

/// `(sin(a + b), cos(a + b))` from the sines and cosines of `a` and `b`.
#[inline]
fn rotate<T: Real>(sa: T, ca: T, sb: T, cb: T) -> (T, T) {
    (sa * cb + ca * sb, ca * cb - sa * sb)
}

/// Textbook classical RK4 with four full evaluations of Eq. 1: the
/// reference the fast step is tested against (not used by the model).
#[doc(hidden)]
pub fn textbook_rk4_step(s: &State<f64>, u: &Control<f64>, h: f64) -> State<f64> {
    let x = s.components();
    let f = |y: [f64; 6]| derivative(&State::from_components(y), u);
    let add = |y: [f64; 6], k: [f64; 6], c: f64| std::array::from_fn(|i| y[i] + c * k[i]);
    let k1 = f(x);
    let k2 = f(add(x, k1, h / 2.0));
    let k3 = f(add(x, k2, h / 2.0));
    let k4 = f(add(x, k3, h));
    State::from_components(std::array::from_fn(|i| {
        x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    }))
}

/// Right-hand side of Eq. 1, for tests and independent checks.
pub fn derivative(s: &State<f64>, u: &Control<f64>) -> [f64; 6] {
    let (st, ct) = s.theta.sin_cos();
    let (sp, cp) = s.phi.sin_cos();
    [
        s.speed * ct * cp,
        s.speed * ct * sp,
        s.speed * st,
        u.a,
        u.q,
        u.r,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest difference of `ours` from `theirs`, relative to the size of
    /// each part of the state (position, speed, each angle; at least 1).
    fn relative_difference(ours: &State<f64>, theirs: &State<f64>) -> f64 {
        let (a, b) = (ours.components(), theirs.components());
        let scale = [
            b[0].hypot(b[1]).hypot(b[2]).max(1.0),
            b[3].abs().max(1.0),
            b[4].abs().max(1.0),
            b[5].abs().max(1.0),
        ];
        let part = [0, 0, 0, 1, 2, 3];
        (0..6)
            .map(|i| (a[i] - b[i]).abs() / scale[part[i]])
            .fold(0.0, f64::max)
    }

    #[test]
    fn matches_textbook_rk4() {
        let s = State {
            position: [-2000.0, 500.0, -200.0],
            speed: 100.0,
            theta: 0.3,
            phi: -1.2,
        };
        for (q, r, a, h) in [
            (0.1, -0.2, 10.0, 1.0),
            (-0.07, 0.15, -4.0, 0.37),
            (0.0, 0.0, 0.0, 1.0),
            (0.8, -1.5, 3.0, 1.0),
        ] {
            let u = Control { q, r, a };
            let ours = rk4_step(&s, &u, h).components();
            let theirs = textbook_rk4_step(&s, &u, h).components();
            for i in 0..6 {
                assert!(
                    (ours[i] - theirs[i]).abs() < 1e-10,
                    "component {i}: {} vs {}",
                    ours[i],
                    theirs[i]
                );
            }
        }
    }

    /// The carried attitude drifts from the angles' own sines and cosines
    /// by rounding only: over a 160 s mission of changing controls at the
    /// limits of SPEC §7 (and beyond), the integrated state stays within
    /// 1e-10 relative of textbook RK4.
    #[test]
    fn carried_attitude_stays_on_textbook_rk4_over_a_mission() {
        let start = State {
            position: [-2000.0, 500.0, -200.0],
            speed: 100.0,
            theta: 0.0,
            phi: 0.0,
        };
        for scale in [1.0, 3.0] {
            let mut ours = start;
            let mut theirs = start;
            let mut integrator = Integrator::new(&ours);
            let mut worst = 0.0f64;
            for k in 0..160 {
                let t = k as f64;
                let u = Control {
                    q: scale * 0.1 * (0.13 * t).sin(),
                    r: scale * 0.2 * (0.07 * t + 1.0).cos(),
                    a: 10.0 * (0.05 * t).sin(),
                };
                let h = if k == 159 { 0.37 } else { 1.0 };
                ours = integrator.step(&ours, &u, h);
                theirs = textbook_rk4_step(&theirs, &u, h);
                worst = worst.max(relative_difference(&ours, &theirs));
            }
            assert!(
                worst <= 1e-10,
                "scale {scale}: relative difference {worst:e}"
            );
            eprintln!("scale {scale}: largest relative difference to textbook RK4 {worst:e}");
        }
    }

    #[test]
    fn integrator_starts_where_rk4_step_does() {
        let s = State {
            position: [10.0, -20.0, 30.0],
            speed: 12.0,
            theta: -0.4,
            phi: 2.9,
        };
        let u = Control {
            q: 0.05,
            r: -0.1,
            a: 2.0,
        };
        assert_eq!(Integrator::new(&s).step(&s, &u, 1.0), rk4_step(&s, &u, 1.0));
    }

    #[test]
    fn straight_level_flight_moves_v_h_along_x() {
        let s = State {
            position: [0.0, 0.0, 5.0],
            speed: 20.0,
            theta: 0.0,
            phi: 0.0,
        };
        let n = rk4_step(&s, &Control::zero(), 2.0);
        assert!((n.position[0] - 40.0).abs() < 1e-12);
        assert!(n.position[1].abs() < 1e-12 && (n.position[2] - 5.0).abs() < 1e-12);
    }

    #[test]
    fn constant_turn_stays_on_its_circle() {
        // Level turn at V = 10 m/s, r = 0.1 rad/s: radius 100 m around (0, 100).
        let mut s = State {
            position: [0.0, 0.0, 0.0],
            speed: 10.0,
            theta: 0.0,
            phi: 0.0,
        };
        let u = Control {
            q: 0.0,
            r: 0.1,
            a: 0.0,
        };
        let mut integrator = Integrator::new(&s);
        for _ in 0..63 {
            s = integrator.step(&s, &u, 1.0);
        }
        let radius = (s.position[0].powi(2) + (s.position[1] - 100.0).powi(2)).sqrt();
        assert!((radius - 100.0).abs() < 1e-3, "radius {radius}");
    }
}
