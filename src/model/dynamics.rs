//! Eq. 1 and its integration: classical RK4 with the control held at its
//! value at the start of the interval (zero-order hold, SPEC §2).

use super::real::Real;
use super::vehicle::{Control, State};

/// Advances `s` by `h` seconds under the held control `u` (one RK4 step).
///
/// With `u` held, θ, φ and V are linear in time and do not depend on the
/// position, so the RK4 stages 2 and 3 see the same angles and speed
/// (θ + q h/2, φ + r h/2, V + a h/2) and the angle and speed updates are
/// exact. The position update is then `h/6 (w₀ + 4 w_mid + w₁)` with
/// `w = V (cosθ cosφ, cosθ sinφ, sinθ)`: classical RK4 term for term, with
/// four `sin_cos` evaluations instead of sixteen.
#[inline]
pub fn rk4_step<T: Real>(s: &State<T>, u: &Control<T>, h: T) -> State<T> {
    let half = h * 0.5;
    let (st0, ct0) = s.theta.sin_cos();
    let (sp0, cp0) = s.phi.sin_cos();
    let (sdt, cdt) = (u.q * half).sin_cos();
    let (sdp, cdp) = (u.r * half).sin_cos();
    // Angle addition gives the mid and end angles from the start angle.
    let (stm, ctm) = rotate(st0, ct0, sdt, cdt);
    let (spm, cpm) = rotate(sp0, cp0, sdp, cdp);
    let (st1, ct1) = rotate(stm, ctm, sdt, cdt);
    let (sp1, cp1) = rotate(spm, cpm, sdp, cdp);
    let v0 = s.speed;
    let vm = s.speed + u.a * half;
    let v1 = s.speed + u.a * h;
    let w = |v: T, st: T, ct: T, sp: T, cp: T| [v * ct * cp, v * ct * sp, v * st];
    let w0 = w(v0, st0, ct0, sp0, cp0);
    let wm = w(vm, stm, ctm, spm, cpm);
    let w1 = w(v1, st1, ct1, sp1, cp1);
    let sixth = h / 6.0;
    let advance = |k: usize| s.position[k] + sixth * (w0[k] + wm[k] * 4.0 + w1[k]);
    State {
        position: [advance(0), advance(1), advance(2)],
        speed: v1,
        theta: s.theta + u.q * h,
        phi: s.phi + u.r * h,
    }
}

/// `(sin(a + b), cos(a + b))` from the sines and cosines of `a` and `b`.
#[inline]
fn rotate<T: Real>(sa: T, ca: T, sb: T, cb: T) -> (T, T) {
    (sa * cb + ca * sb, ca * cb - sa * sb)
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

    fn to_vec(s: &State<f64>) -> [f64; 6] {
        [
            s.position[0],
            s.position[1],
            s.position[2],
            s.speed,
            s.theta,
            s.phi,
        ]
    }

    fn from_vec(v: [f64; 6]) -> State<f64> {
        State {
            position: [v[0], v[1], v[2]],
            speed: v[3],
            theta: v[4],
            phi: v[5],
        }
    }

    /// Textbook RK4 with four full right-hand-side evaluations.
    fn textbook(s: &State<f64>, u: &Control<f64>, h: f64) -> State<f64> {
        let x = to_vec(s);
        let f = |y: [f64; 6]| derivative(&from_vec(y), u);
        let add = |y: [f64; 6], k: [f64; 6], c: f64| std::array::from_fn(|i| y[i] + c * k[i]);
        let k1 = f(x);
        let k2 = f(add(x, k1, h / 2.0));
        let k3 = f(add(x, k2, h / 2.0));
        let k4 = f(add(x, k3, h));
        from_vec(std::array::from_fn(|i| {
            x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        }))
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
        ] {
            let u = Control { q, r, a };
            let ours = to_vec(&rk4_step(&s, &u, h));
            let theirs = to_vec(&textbook(&s, &u, h));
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
        for _ in 0..63 {
            s = rk4_step(&s, &u, 1.0);
        }
        let radius = (s.position[0].powi(2) + (s.position[1] - 100.0).powi(2)).sqrt();
        assert!((radius - 100.0).abs() < 1e-3, "radius {radius}");
    }
}
