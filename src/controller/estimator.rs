//! Not in the paper: the practical preset's estimate of the target's motion from position
//! samples or time-stamped fixes only (the controller still has no velocity input).
//!
//! Each earth axis has its own Kalman filter on a constant-acceleration model driven by white
//! jerk (the "Wiener-process acceleration" model, Bar-Shalom, Li, Kirubarajan, *Estimation
//! with Applications to Tracking and Navigation*, 2001, section 6.3.3): the state
//! s = [p, p', p''] obeys s' = A s + [0, 0, 1] w with E[w(t) w(t')] = q delta(t - t').
//! Its discretisation over any interval dt is exact (`transition`, `process_noise`), so the
//! filter does not depend on how time is split, and a fix is used at the time it was
//! measured, not when it arrived:
//!
//! - the filter's state is kept at the time `t` of the newest fix it has used;
//! - a fix measured at t_fix > t is a prediction from t to t_fix, then an update;
//! - the estimate at any later time is a prediction (exact for the model) from t;
//! - a fix not newer than t (a repeat, or one out of order) is ignored.
//!
//! So latency costs only the prediction over the latency, and a missing fix costs only the
//! longer prediction. With samples at every communication point (no time stamps) the same
//! filter runs with the noise density r_psd: R = r_psd / dt per sample, so that the filter
//! approximates one continuous-time filter whatever the communication step.

use nalgebra::{Matrix3, Vector2, Vector3};

/// The exact transition of the constant-acceleration model over `dt`, F = exp(A dt).
pub fn transition(dt: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0)
}

/// The exact process noise over `dt` for white jerk of density `q` (m^2/s^5):
/// Q = q [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2], [dt^3/6, dt^2/2, dt]].
pub fn process_noise(q: f64, dt: f64) -> Matrix3<f64> {
    let (d2, d3) = (dt * dt, dt * dt * dt);
    let (d4, d5) = (d3 * dt, d3 * d2);
    Matrix3::new(d5 / 20.0, d4 / 8.0, d3 / 6.0, d4 / 8.0, d3 / 3.0, d2 / 2.0, d3 / 6.0, d2 / 2.0, dt) * q
}

/// One axis: the estimate s = [p, p', p''] and its covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisFilter {
    pub s: Vector3<f64>,
    pub p: Matrix3<f64>,
}

impl AxisFilter {
    /// After the first fix z of variance `r`: the position is z, the velocity and the
    /// acceleration unknown (standard deviations `v_sd`, `a_sd`).
    pub fn start(z: f64, r: f64, v_sd: f64, a_sd: f64) -> Self {
        AxisFilter { s: Vector3::new(z, 0.0, 0.0), p: Matrix3::from_diagonal(&Vector3::new(r, v_sd * v_sd, a_sd * a_sd)) }
    }

    /// The prediction over `dt` >= 0 (exact for the model).
    pub fn predict(&self, q: f64, dt: f64) -> Self {
        let f = transition(dt);
        let p = f * self.p * f.transpose() + process_noise(q, dt);
        AxisFilter { s: f * self.s, p: 0.5 * (p + p.transpose()) }
    }

    /// The update with a position measurement z of variance r (Joseph form, so that the
    /// covariance stays symmetric and positive).
    pub fn update(&self, z: f64, r: f64) -> Self {
        let pht = self.p.column(0).into_owned(); // P H^T with H = [1, 0, 0]
        let s = self.p[(0, 0)] + r;
        let k = pht / s;
        let i_kh = Matrix3::identity() - k * Vector3::x().transpose();
        let p = i_kh * self.p * i_kh.transpose() + k * k.transpose() * r;
        AxisFilter { s: self.s + k * (z - self.s[0]), p: 0.5 * (p + p.transpose()) }
    }

    /// The state alone predicted over `dt` (what the controller uses between fixes).
    pub fn state_at(&self, dt: f64) -> Vector3<f64> {
        transition(dt) * self.s
    }

    pub fn is_finite(&self) -> bool {
        self.s.iter().chain(self.p.iter()).all(|v| v.is_finite())
    }
}

/// The tuning of the estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorTuning {
    /// q: the density of the white jerk (m^2/s^5).
    pub q: f64,
    /// sigma of a time-stamped fix (m).
    pub fix_sigma: f64,
    /// The noise density of untimed samples (m^2 s): R = r_psd / dt.
    pub r_psd: f64,
    /// The prior standard deviations of the velocity (m/s) and acceleration (m/s^2) at the
    /// first fix.
    pub v_sd: f64,
    pub a_sd: f64,
}

/// The target's estimated position, velocity and acceleration (earth frame) at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetEstimate {
    pub p: Vector2<f64>,
    pub v: Vector2<f64>,
    pub a: Vector2<f64>,
}

/// Both axes, kept at the time `t` of the newest fix used (`None` before the first fix).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimator {
    pub t: f64,
    pub axes: Option<[AxisFilter; 2]>,
}

impl Estimator {
    pub const EMPTY: Estimator = Estimator { t: f64::NEG_INFINITY, axes: None };

    /// The filter after a fix `z` measured at `t_fix` with variance `r`. A fix not newer than
    /// the newest one used is ignored (returns the filter unchanged).
    pub fn with_fix(&self, tuning: &EstimatorTuning, t_fix: f64, z: Vector2<f64>, r: f64) -> Estimator {
        match &self.axes {
            None => Estimator {
                t: t_fix,
                axes: Some([0, 1].map(|i| AxisFilter::start(z[i], r, tuning.v_sd, tuning.a_sd))),
            },
            Some(axes) if t_fix > self.t => {
                let dt = t_fix - self.t;
                Estimator { t: t_fix, axes: Some([0, 1].map(|i| axes[i].predict(tuning.q, dt).update(z[i], r))) }
            }
            Some(_) => *self,
        }
    }

    /// The variance of the position estimate at the newest fix, the mean of the two axes (m^2;
    /// None before the first fix).
    pub fn position_variance(&self) -> Option<f64> {
        self.axes.as_ref().map(|[x, y]| 0.5 * (x.p[(0, 0)] + y.p[(0, 0)]))
    }

    /// The estimate at time `t` (a prediction from the newest fix; `None` before the first).
    /// A time before the newest fix is treated as that time (the practical law refuses fix
    /// time stamps later than the current time, so it does not happen there).
    pub fn at(&self, t: f64) -> Option<TargetEstimate> {
        let axes = self.axes.as_ref()?;
        let dt = (t - self.t).max(0.0);
        let [sx, sy] = [axes[0].state_at(dt), axes[1].state_at(dt)];
        Some(TargetEstimate {
            p: Vector2::new(sx[0], sy[0]),
            v: Vector2::new(sx[1], sy[1]),
            a: Vector2::new(sx[2], sy[2]),
        })
    }

    pub fn is_finite(&self) -> bool {
        self.axes.as_ref().is_none_or(|a| a.iter().all(AxisFilter::is_finite))
    }

    /// The state as numbers: [t, have, s_x (3), P_x (9), s_y (3), P_y (9)] (26 values).
    pub const LEN: usize = 26;

    pub fn to_array(&self) -> [f64; Self::LEN] {
        let mut out = [0.0; Self::LEN];
        out[0] = if self.axes.is_some() { self.t } else { 0.0 };
        if let Some(axes) = &self.axes {
            out[1] = 1.0;
            for (i, a) in axes.iter().enumerate() {
                let base = 2 + 12 * i;
                out[base..base + 3].copy_from_slice(a.s.as_slice());
                out[base + 3..base + 12].copy_from_slice(a.p.as_slice());
            }
        }
        out
    }

    pub fn from_array(v: &[f64; Self::LEN]) -> Estimator {
        if v[1] == 0.0 {
            return Estimator::EMPTY;
        }
        let axis = |i: usize| {
            let base = 2 + 12 * i;
            AxisFilter {
                s: Vector3::from_column_slice(&v[base..base + 3]),
                p: Matrix3::from_column_slice(&v[base + 3..base + 12]),
            }
        };
        Estimator { t: v[0], axes: Some([axis(0), axis(1)]) }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    const TUNING: EstimatorTuning = EstimatorTuning { q: 1e-4, fix_sigma: 0.5, r_psd: 1e-6, v_sd: 3.0, a_sd: 0.3 };

    /// A counter-based standard normal sample (splitmix64 + Box-Muller), for the tests only.
    pub(crate) fn normal(seed: u64, k: u64) -> f64 {
        let mix = |mut z: u64| {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let u1 = ((mix(seed ^ (2 * k)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let u2 = ((mix(seed ^ (2 * k + 1)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    #[test]
    fn the_discretisation_is_exact_and_composes() {
        // F(a) F(b) = F(a + b), and Q(a + b) = F(b) Q(a) F(b)^T + Q(b).
        let (a, b, q) = (0.37, 1.21, 2.5);
        assert!((transition(a) * transition(b) - transition(a + b)).norm() < 1e-14);
        let q_ab = transition(b) * process_noise(q, a) * transition(b).transpose() + process_noise(q, b);
        assert!((q_ab - process_noise(q, a + b)).norm() < 1e-12);
        // Ten predictions of 0.1 s are one prediction of 1 s.
        let f0 = AxisFilter::start(1.0, 0.2, 2.0, 0.5);
        let mut f = f0;
        for _ in 0..10 {
            f = f.predict(q, 0.1);
        }
        let g = f0.predict(q, 1.0);
        assert!((f.s - g.s).norm() < 1e-13 && (f.p - g.p).norm() < 1e-12);
    }

    #[test]
    fn constant_velocity_and_constant_acceleration_are_recovered_exactly() {
        // Noise-free fixes of a target with constant acceleration: the model is exact, so the
        // estimate converges to the true position, velocity and acceleration.
        let truth = |t: f64| {
            let p = Vector2::new(3.0 + 2.0 * t + 0.5 * 0.05 * t * t, -1.0 - 1.5 * t - 0.5 * 0.02 * t * t);
            let v = Vector2::new(2.0 + 0.05 * t, -1.5 - 0.02 * t);
            (p, v, Vector2::new(0.05, -0.02))
        };
        let tuning = EstimatorTuning { fix_sigma: 0.01, ..TUNING };
        let mut est = Estimator::EMPTY;
        for k in 0..200 {
            let t = k as f64;
            est = est.with_fix(&tuning, t, truth(t).0, 1e-4);
        }
        let now = 199.4; // between fixes: the prediction
        let e = est.at(now).unwrap();
        let (p, v, a) = truth(now);
        assert!((e.p - p).norm() < 1e-4, "{} vs {p}", e.p);
        assert!((e.v - v).norm() < 1e-5, "{} vs {v}", e.v);
        assert!((e.a - a).norm() < 1e-6, "{} vs {a}", e.a);
        // A target at constant velocity: the acceleration estimate goes to zero.
        let mut est = Estimator::EMPTY;
        for k in 0..200 {
            let t = 0.5 * k as f64;
            est = est.with_fix(&tuning, t, Vector2::new(1.0 * t, 2.0 - 0.7 * t), 1e-4);
        }
        let e = est.at(99.5).unwrap();
        assert!((e.v - Vector2::new(1.0, -0.7)).norm() < 1e-6 && e.a.norm() < 1e-7);
    }

    #[test]
    fn a_delayed_fix_is_used_at_its_measurement_time() {
        // Fixes measured at k s and delivered 0.5 s late. Used at their measurement time, the
        // estimate at delivery is the truth (the model is exact for this target): latency costs
        // nothing. Stamped with their delivery time instead, as a filter without time stamps
        // would, the estimate lags by the latency times the speed (about 1 m here).
        let truth = |t: f64| Vector2::new(2.0 * t + 0.01 * t * t, 0.5 * t);
        let (mut stamped, mut naive) = (Estimator::EMPTY, Estimator::EMPTY);
        for k in 0..100 {
            let t_k = k as f64;
            let delivered = t_k + 0.5;
            stamped = stamped.with_fix(&TUNING, t_k, truth(t_k), 1e-4);
            naive = naive.with_fix(&TUNING, delivered, truth(t_k), 1e-4);
        }
        let now = 99.5;
        let err_stamped = (stamped.at(now).unwrap().p - truth(now)).norm();
        let err_naive = (naive.at(now).unwrap().p - truth(now)).norm();
        assert!(err_stamped < 1e-4, "{err_stamped}");
        let speed = (Vector2::new(2.0 + 0.02 * now, 0.5)).norm();
        assert!((err_naive - 0.5 * speed).abs() < 0.05 * speed, "{err_naive} vs {}", 0.5 * speed);
        // Repeats and out-of-order fixes are ignored.
        let again = stamped.with_fix(&TUNING, 99.0, truth(99.0) * 2.0, 1e-4);
        assert_eq!(again, stamped);
        let older = stamped.with_fix(&TUNING, 50.0, Vector2::zeros(), 1e-4);
        assert_eq!(older, stamped);
    }

    #[test]
    fn dropouts_cost_only_a_longer_prediction() {
        // A target with constant acceleration, noisy fixes (sigma 0.5 m per axis) at 1 Hz: the
        // filter averages the noise down, and losing 30 % of the fixes costs little.
        let truth = |t: f64| Vector2::new(1.5 * t + 0.02 * t * t, 40.0 - 1.0 * t);
        let tuning = EstimatorTuning { q: 1e-6, ..TUNING };
        let r = tuning.fix_sigma * tuning.fix_sigma;
        let run = |drop: bool| {
            let mut est = Estimator::EMPTY;
            let (mut sum, mut n, mut lost) = (0.0, 0, 0);
            for k in 0..400u64 {
                let t = k as f64;
                if drop && k > 5 && normal(7, 1000 + k) < -0.5244 {
                    lost += 1; // P(N < -0.5244) = 0.30
                } else {
                    let z = truth(t) + Vector2::new(normal(7, 2 * k), normal(7, 2 * k + 1)) * tuning.fix_sigma;
                    est = est.with_fix(&tuning, t, z, r);
                }
                if t > 60.0 {
                    // The error of the estimate the controller uses, half a second later.
                    sum += (est.at(t + 0.5).unwrap().p - truth(t + 0.5)).norm_squared();
                    n += 1;
                }
            }
            (est, (sum / n as f64).sqrt(), lost)
        };
        let (_, rms_all, _) = run(false);
        let (est, rms_drop, lost) = run(true);
        assert!((90..150).contains(&lost), "{lost} fixes lost");
        // Raw fixes are off by sqrt(2) * 0.5 = 0.71 m RMS; the filter (0.35 m here) is no
        // better than that by more than a factor of two: a constant-acceleration model needs
        // few fixes to follow a manoeuvre, so it averages few.
        assert!(rms_all < 0.45, "RMS {rms_all}");
        assert!(rms_drop < 1.3 * rms_all, "RMS {rms_drop} with dropouts vs {rms_all}");
        let e = est.at(399.0).unwrap();
        assert!((e.v - Vector2::new(1.5 + 0.04 * 399.0, -1.0)).norm() < 0.1, "{}", e.v);
        // A 10 s gap: the position variance grows, the estimate is the model's prediction.
        let axis = est.axes.unwrap()[0];
        let gap = axis.predict(tuning.q, 10.0);
        assert!(gap.p[(0, 0)] > axis.p[(0, 0)]);
        assert_eq!(est.at(est.t + 10.0).unwrap().p[0], gap.s[0]);
    }

    #[test]
    fn the_state_round_trips_through_numbers() {
        let mut est = Estimator::EMPTY;
        assert_eq!(Estimator::from_array(&est.to_array()), est);
        for k in 0..5 {
            est = est.with_fix(&TUNING, k as f64 * 0.7, Vector2::new(k as f64, -2.0 * k as f64), 0.25);
        }
        assert_eq!(Estimator::from_array(&est.to_array()), est);
    }
}
