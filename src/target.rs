//! Target motion, noisy observation and constant-velocity Kalman estimation.
//!
//! The strike target is a sphere whose centre moves at constant velocity in the
//! mission frame (x, y horizontal, z positive downward, SI units, mission time
//! `t` measured from `t0 = 0`). Its motion is a [`Track`]:
//! `position(t) = start + velocity * t`.
//!
//! In the "moving-kalman" scenario the planner does not know the velocity. It
//! receives one position fix per `Δt` with independent Gaussian noise on each
//! axis ([`measure`]), typically during an observation window that starts
//! before `t0`, and plans against the prediction of a constant-velocity Kalman
//! filter ([`KalmanFilter`], [`estimate_track`]). Scoring always uses the true
//! track.
//!
//! The filter state is `[x, y, z, vx, vy, vz]`. Between measurements the state
//! evolves as `p ← p + v·dt`, perturbed by the discrete white-noise
//! acceleration model: per axis, with acceleration standard deviation `q`,
//! `Q = q²·[[dt⁴/4, dt³/2], [dt³/2, dt²]]` over (position, velocity). The
//! measurement is the position alone with covariance `σ²·I`. The filter starts
//! at the first measurement with position variance `σ²` and zero velocity of
//! variance `initial_velocity_sigma²`, a deliberately vague prior so that the
//! data, not the prior, decide the velocity.

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Slack on time comparisons, so that `first + k·dt` accumulating rounding
/// error still counts as reaching an end time given exactly.
const TIME_EPS: f64 = 1e-9;

/// Constant-velocity motion: position(t) = start + velocity * t (t = mission time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// Position at mission time 0 (m).
    pub start: [f64; 3],
    /// Constant velocity (m/s).
    pub velocity: [f64; 3],
}

impl Track {
    /// A target that stays at `p`.
    pub fn fixed(p: [f64; 3]) -> Self {
        Track {
            start: p,
            velocity: [0.0; 3],
        }
    }

    /// Position at mission time `t`.
    pub fn position(&self, t: f64) -> [f64; 3] {
        self.position_at(t)
    }

    /// Position at mission time `t` in any scalar, so that a transcription
    /// differentiates the strike point through tf.
    pub fn position_at<T: crate::model::Real>(&self, t: T) -> [T; 3] {
        std::array::from_fn(|i| t * self.velocity[i] + self.start[i])
    }
}

/// A position fix of the target centre taken at mission time `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Mission time of the fix (s).
    pub t: f64,
    /// Measured position (m).
    pub position: [f64; 3],
}

/// Noisy position measurements of `truth` at t = first, first+dt, ... while t <= last (+1e-9),
/// Gaussian noise sigma per axis, drawn from ChaCha8Rng::seed_from_u64(seed) in time order,
/// axis order x,y,z (rand_distr::Normal). sigma = 0 gives exact positions.
///
/// Times are computed as `first + k·dt`, not by repeated addition, so long
/// windows do not drift.
///
/// # Panics
/// If `dt` is not positive and finite, or `sigma` is negative or not finite.
pub fn measure(
    truth: &Track,
    first: f64,
    last: f64,
    dt: f64,
    sigma: f64,
    seed: u64,
) -> Vec<Measurement> {
    assert!(
        dt.is_finite() && dt > 0.0,
        "measurement interval must be positive, got {dt}"
    );
    assert!(
        sigma.is_finite() && sigma >= 0.0,
        "measurement sigma must be non-negative, got {sigma}"
    );
    let noise = Normal::new(0.0, sigma).expect("sigma checked finite");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0u64..)
        .map(|k| first + k as f64 * dt)
        .take_while(|&t| t <= last + TIME_EPS)
        .map(|t| {
            let exact = truth.position(t);
            let position = std::array::from_fn(|i| exact[i] + noise.sample(&mut rng));
            Measurement { t, position }
        })
        .collect()
}

/// Noise levels assumed by the [`KalmanFilter`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanSettings {
    /// Standard deviation of each measured position coordinate (m).
    pub measurement_sigma: f64,
    /// Standard deviation of the white acceleration that lets the filter
    /// follow small departures from constant velocity (m/s²).
    pub process_accel_sigma: f64,
    /// Prior standard deviation of each velocity component (m/s).
    pub initial_velocity_sigma: f64,
}

impl Default for KalmanSettings {
    /// σ = 1 m (the scenario's sensor), q = 0.05 m/s², prior velocity σ = 10 m/s.
    fn default() -> Self {
        KalmanSettings {
            measurement_sigma: 1.0,
            process_accel_sigma: 0.05,
            initial_velocity_sigma: 10.0,
        }
    }
}

/// Constant-velocity Kalman filter on nalgebra (state `[x, y, z, vx, vy, vz]`), position measurements.
#[derive(Clone, Debug)]
pub struct KalmanFilter {
    state: Vector6<f64>,
    covariance: Matrix6<f64>,
    time: f64,
    settings: KalmanSettings,
}

impl KalmanFilter {
    /// Starts at `first`: position from the measurement (variance σ²), velocity 0
    /// with variance `initial_velocity_sigma²`.
    pub fn new(first: &Measurement, settings: &KalmanSettings) -> Self {
        let p = first.position;
        let pos_var = settings.measurement_sigma.powi(2);
        let vel_var = settings.initial_velocity_sigma.powi(2);
        KalmanFilter {
            state: Vector6::new(p[0], p[1], p[2], 0.0, 0.0, 0.0),
            covariance: Matrix6::from_diagonal(&Vector6::new(
                pos_var, pos_var, pos_var, vel_var, vel_var, vel_var,
            )),
            time: first.t,
            settings: *settings,
        }
    }

    /// Predicts to `m.t` and corrects with the measured position.
    ///
    /// # Panics
    /// If `m.t` is earlier than [`time`](Self::time) (beyond 1e-9 s).
    pub fn update(&mut self, m: &Measurement) {
        assert!(
            m.t >= self.time - TIME_EPS,
            "measurement at t = {} precedes filter time {}",
            m.t,
            self.time
        );
        self.predict((m.t - self.time).max(0.0));
        self.time = m.t;
        self.correct(&Vector3::from(m.position));
    }

    /// Mission time of the current estimate.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The current estimate as a Track on the mission clock: start = p̂ − v̂·time, velocity = v̂.
    pub fn track(&self) -> Track {
        let p = self.state.fixed_rows::<3>(0);
        let v = self.state.fixed_rows::<3>(3);
        Track {
            start: std::array::from_fn(|i| p[i] - v[i] * self.time),
            velocity: std::array::from_fn(|i| v[i]),
        }
    }

    /// Standard deviation of each estimated position coordinate at [`time`](Self::time).
    pub fn position_sigma(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.covariance[(i, i)].sqrt())
    }

    /// Standard deviation of the predicted position at mission time `t`
    /// (no later observation) along the unit vector `n`: `√(nᵀ P_pos(t) n)`,
    /// `P_pos(t)` the position block of the covariance predicted from
    /// [`time`](Self::time) to `t`. The covariance does not depend on the
    /// measured values, only on their times, so this is the spread of
    /// `(p̂(t) − p(t))·n` over noise realisations.
    pub fn prediction_sigma_along(&self, t: f64, n: [f64; 3]) -> f64 {
        let p = self.predicted_covariance(t - self.time);
        let n = Vector3::from(n);
        (n.transpose() * p.fixed_view::<3, 3>(0, 0) * n)[(0, 0)]
            .max(0.0)
            .sqrt()
    }

    fn predict(&mut self, dt: f64) {
        self.state = transition(dt) * self.state;
        self.covariance = self.predicted_covariance(dt);
    }

    /// The covariance `dt` after [`time`](Self::time), no observation between.
    fn predicted_covariance(&self, dt: f64) -> Matrix6<f64> {
        let f = transition(dt);
        f * self.covariance * f.transpose()
            + process_noise(dt.max(0.0), self.settings.process_accel_sigma)
    }

    /// Joseph-form correction, which keeps the covariance symmetric and
    /// positive semi-definite despite rounding.
    fn correct(&mut self, z: &Vector3<f64>) {
        let h = observation();
        let r = Matrix3::from_diagonal_element(self.settings.measurement_sigma.powi(2));
        let innovation = z - h * self.state;
        let s = h * self.covariance * h.transpose() + r;
        let gain = s
            .cholesky()
            .expect("innovation covariance is positive definite")
            .solve(&(h * self.covariance))
            .transpose();
        self.state += gain * innovation;
        let a = Matrix6::identity() - gain * h;
        let p = a * self.covariance * a.transpose() + gain * r * gain.transpose();
        self.covariance = (p + p.transpose()) * 0.5;
    }
}

/// Constant-velocity state transition over `dt`.
fn transition(dt: f64) -> Matrix6<f64> {
    let mut f = Matrix6::identity();
    f.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::from_diagonal_element(dt));
    f
}

/// Discrete white-noise acceleration covariance over `dt` for acceleration σ `q`.
fn process_noise(dt: f64, q: f64) -> Matrix6<f64> {
    let q2 = q * q;
    let mut m = Matrix6::zeros();
    for i in 0..3 {
        m[(i, i)] = q2 * dt.powi(4) / 4.0;
        m[(i, i + 3)] = q2 * dt.powi(3) / 2.0;
        m[(i + 3, i)] = q2 * dt.powi(3) / 2.0;
        m[(i + 3, i + 3)] = q2 * dt * dt;
    }
    m
}

/// Position-only observation matrix `[I 0]`.
fn observation() -> Matrix3x6<f64> {
    let mut h = Matrix3x6::zeros();
    h.fixed_view_mut::<3, 3>(0, 0).fill_with_identity();
    h
}

/// Filter every measurement with m.t <= up_to (+1e-9) and return the estimated Track;
/// None if there is no such measurement.
///
/// The selected measurements are filtered in time order whatever their order
/// in the slice.
pub fn estimate_track(
    measurements: &[Measurement],
    up_to: f64,
    settings: &KalmanSettings,
) -> Option<Track> {
    filter_up_to(measurements, up_to, settings).map(|f| f.track())
}

/// The filter of [`estimate_track`] itself, for its covariance.
pub fn filter_up_to(
    measurements: &[Measurement],
    up_to: f64,
    settings: &KalmanSettings,
) -> Option<KalmanFilter> {
    let mut used: Vec<&Measurement> = measurements
        .iter()
        .filter(|m| m.t <= up_to + TIME_EPS)
        .collect();
    used.sort_by(|a, b| a.t.total_cmp(&b.t));
    let (first, rest) = used.split_first()?;
    let mut filter = KalmanFilter::new(first, settings);
    for m in rest {
        filter.update(m);
    }
    Some(filter)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
        (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
    }

    fn moving() -> Track {
        Track {
            start: [0.0, 0.0, 30.0],
            velocity: [3.0, 4.0, 5.0],
        }
    }

    /// Prediction error `horizon` s after the last of `n` noisy measurements
    /// (σ = 1 m, Δt = 1 s) ending at t = 0, RMS over `seeds` seeds.
    fn rms_prediction_error(n: u32, horizon: f64, seeds: u64) -> f64 {
        let truth = moving();
        let first = -f64::from(n - 1);
        let settings = KalmanSettings::default();
        let sum_sq: f64 = (0..seeds)
            .map(|seed| {
                let ms = measure(&truth, first, 0.0, 1.0, 1.0, seed);
                assert_eq!(ms.len(), n as usize);
                let est = estimate_track(&ms, 0.0, &settings).unwrap();
                distance(est.position(horizon), truth.position(horizon)).powi(2)
            })
            .sum();
        (sum_sq / seeds as f64).sqrt()
    }

    #[test]
    fn track_position_is_linear_in_time() {
        let track = moving();
        assert_eq!(track.position(0.0), [0.0, 0.0, 30.0]);
        assert_eq!(track.position(2.0), [6.0, 8.0, 40.0]);
        assert_eq!(track.position(-1.0), [-3.0, -4.0, 25.0]);
        let fixed = Track::fixed([1.0, -2.0, 3.0]);
        assert_eq!(fixed.position(1e4), [1.0, -2.0, 3.0]);
    }

    #[test]
    fn measure_times_cover_window_inclusive() {
        let ms = measure(&moving(), -10.0, 0.0, 1.0, 1.0, 7);
        let times: Vec<f64> = ms.iter().map(|m| m.t).collect();
        let expected: Vec<f64> = (-10..=0).map(f64::from).collect();
        assert_eq!(times, expected);
        let tenths = measure(&moving(), 0.0, 1.0, 0.1, 0.0, 0);
        assert_eq!(tenths.len(), 11);
    }

    #[test]
    fn measure_is_deterministic_per_seed_and_varies_across_seeds() {
        let truth = moving();
        let a = measure(&truth, -10.0, 0.0, 1.0, 1.0, 42);
        let b = measure(&truth, -10.0, 0.0, 1.0, 1.0, 42);
        let c = measure(&truth, -10.0, 0.0, 1.0, 1.0, 43);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().zip(&c).all(|(x, y)| x.position != y.position));
    }

    #[test]
    fn measure_without_noise_is_exact() {
        let truth = moving();
        for m in measure(&truth, -10.0, 10.0, 0.5, 0.0, 3) {
            assert_eq!(m.position, truth.position(m.t));
        }
    }

    #[test]
    fn measurement_noise_has_requested_mean_and_sigma() {
        let truth = moving();
        let sigma = 2.5;
        let ms = measure(&truth, 0.0, 9_999.0, 1.0, sigma, 11);
        let noise: Vec<f64> = ms
            .iter()
            .flat_map(|m| {
                let exact = truth.position(m.t);
                (0..3).map(move |i| m.position[i] - exact[i])
            })
            .collect();
        let n = noise.len() as f64;
        let mean = noise.iter().sum::<f64>() / n;
        let std = (noise.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert_eq!(noise.len(), 30_000);
        assert!(mean.abs() < 4.0 * sigma / n.sqrt(), "mean {mean}");
        assert!((std / sigma - 1.0).abs() < 0.02, "std {std}");
    }

    #[test]
    fn filter_converges_on_noiseless_track() {
        let truth = moving();
        let ms = measure(&truth, -10.0, 9.0, 1.0, 0.0, 0);
        assert_eq!(ms.len(), 20);
        let est = estimate_track(&ms, 9.0, &KalmanSettings::default()).unwrap();
        let v_err = distance(est.velocity, truth.velocity);
        let p_err = distance(est.position(60.0), truth.position(60.0));
        assert!(v_err < 1e-3, "velocity error {v_err}");
        assert!(p_err < 0.05, "prediction error at t = 60: {p_err}");
    }

    #[test]
    fn prediction_error_shrinks_with_more_measurements() {
        let e3 = rms_prediction_error(3, 40.0, 200);
        let e10 = rms_prediction_error(10, 40.0, 200);
        let e30 = rms_prediction_error(30, 40.0, 200);
        assert!(
            e30 < e10 && e10 < e3,
            "RMS errors: 3 → {e3}, 10 → {e10}, 30 → {e30}"
        );
    }

    #[test]
    fn position_sigma_shrinks_with_updates() {
        let settings = KalmanSettings::default();
        let ms = measure(&moving(), -10.0, 0.0, 1.0, 1.0, 5);
        let mut filter = KalmanFilter::new(&ms[0], &settings);
        assert_eq!(filter.position_sigma(), [1.0; 3]);
        let mut history = vec![filter.position_sigma()[0]];
        for m in &ms[1..] {
            filter.update(m);
            assert_eq!(filter.time(), m.t);
            history.push(filter.position_sigma()[0]);
        }
        assert!(history.windows(2).all(|w| w[1] < w[0]), "{history:?}");
        assert!(history.last().unwrap() < &0.6, "{history:?}");
    }

    #[test]
    fn position_sigma_matches_actual_error() {
        let truth = moving();
        let settings = KalmanSettings::default();
        let seeds = 400;
        let mut sum_sq = [0.0; 3];
        let mut sigma = [0.0; 3];
        for seed in 0..seeds {
            let ms = measure(&truth, -10.0, 0.0, 1.0, 1.0, seed);
            let mut filter = KalmanFilter::new(&ms[0], &settings);
            ms[1..].iter().for_each(|m| filter.update(m));
            let est = filter.track().position(0.0);
            let exact = truth.position(0.0);
            (0..3).for_each(|i| sum_sq[i] += (est[i] - exact[i]).powi(2));
            sigma = filter.position_sigma();
        }
        for i in 0..3 {
            let rms = (sum_sq[i] / seeds as f64).sqrt();
            assert!(
                (rms / sigma[i] - 1.0).abs() < 0.15,
                "axis {i}: rms {rms}, sigma {}",
                sigma[i]
            );
        }
    }

    /// The predicted spread along a direction is the RMS of the prediction
    /// error along it over noise realisations, and grows with the horizon
    /// (a filter without process noise, like the constant-velocity truth).
    #[test]
    fn prediction_sigma_along_matches_actual_error() {
        let truth = moving();
        let settings = KalmanSettings {
            process_accel_sigma: 0.0,
            ..KalmanSettings::default()
        };
        let n = [0.6, 0.0, 0.8];
        let (seeds, horizon) = (400, 20.0);
        let mut sum_sq = 0.0;
        let mut sigma = 0.0;
        for seed in 0..seeds {
            let ms = measure(&truth, -10.0, 0.0, 1.0, 1.0, seed);
            let filter = filter_up_to(&ms, 0.0, &settings).unwrap();
            let (est, exact) = (filter.track().position(horizon), truth.position(horizon));
            sum_sq += (0..3)
                .map(|i| (est[i] - exact[i]) * n[i])
                .sum::<f64>()
                .powi(2);
            sigma = filter.prediction_sigma_along(horizon, n);
            assert!(filter.prediction_sigma_along(0.0, n) < sigma);
        }
        let rms = (sum_sq / seeds as f64).sqrt();
        assert!((rms / sigma - 1.0).abs() < 0.15, "rms {rms}, sigma {sigma}");
    }

    #[test]
    fn track_is_on_mission_clock() {
        let truth = moving();
        let ms = measure(&truth, 5.0, 25.0, 1.0, 0.0, 0);
        let est = estimate_track(&ms, 25.0, &KalmanSettings::default()).unwrap();
        assert!(distance(est.start, truth.start) < 1e-2, "{est:?}");
    }

    #[test]
    fn estimate_track_without_measurements_is_none() {
        let ms = measure(&moving(), 0.0, 10.0, 1.0, 1.0, 1);
        let settings = KalmanSettings::default();
        assert_eq!(estimate_track(&ms, -0.5, &settings), None);
        assert_eq!(estimate_track(&[], 100.0, &settings), None);
        assert!(estimate_track(&ms, 0.0, &settings).is_some());
    }

    #[test]
    fn estimate_track_ignores_later_measurements_and_order() {
        let truth = moving();
        let settings = KalmanSettings::default();
        let ms = measure(&truth, -10.0, 10.0, 1.0, 1.0, 9);
        let up_to_zero = estimate_track(&ms[..11], 0.0, &settings);
        assert_eq!(estimate_track(&ms, 0.0, &settings), up_to_zero);
        let mut reversed = ms.clone();
        reversed.reverse();
        assert_eq!(estimate_track(&reversed, 0.0, &settings), up_to_zero);
        assert_ne!(estimate_track(&ms, 10.0, &settings), up_to_zero);
    }

    #[test]
    fn static_target_has_near_zero_velocity() {
        let truth = Track::fixed([100.0, -50.0, 20.0]);
        let settings = KalmanSettings::default();
        let seeds = 100;
        let mut worst: f64 = 0.0;
        let mut mean = [0.0; 3];
        for seed in 0..seeds {
            let ms = measure(&truth, -20.0, 0.0, 1.0, 1.0, seed);
            let v = estimate_track(&ms, 0.0, &settings).unwrap().velocity;
            worst = worst.max(distance(v, [0.0; 3]));
            (0..3).for_each(|i| mean[i] += v[i] / seeds as f64);
        }
        assert!(worst < 0.4, "worst speed {worst}");
        assert!(distance(mean, [0.0; 3]) < 0.05, "mean velocity {mean:?}");
    }

    #[test]
    #[should_panic(expected = "precedes")]
    fn update_rejects_earlier_measurement() {
        let settings = KalmanSettings::default();
        let mut filter = KalmanFilter::new(
            &Measurement {
                t: 1.0,
                position: [0.0; 3],
            },
            &settings,
        );
        filter.update(&Measurement {
            t: 0.0,
            position: [0.0; 3],
        });
    }
}
