//! Not in the paper: the practical law, bound as the FMU UuvFollowController
//! (src/models/uuv_follow_controller.rs). It keeps the paper's structure where it works, a
//! kinematic loop on the position error that commands the surge speed and the heading, then
//! backstepping through the nominal model to tau_u and tau_r (eq. (18), (23), (31), (34)), and
//! replaces what does not (docs/uuv-controller.md, "The practical preset"):
//!
//! 1. the virtual guidance of eq. (4)-(7), which trails the target by its filter lag, is
//!    replaced by an estimate of the target's position, velocity and acceleration, fed
//!    forward: from position samples a constant-acceleration Kalman filter
//!    ([`super::estimator`]), from time-stamped acoustic fixes a bank of motion models
//!    ([`super::bank`]) whose jumps at each fix reach the law only through the smooth
//!    correction of [`super::reference`];
//! 2. the step-1 virtual controls of eq. (18) become one desired earth-frame velocity
//!    w = v_t - k_p sigma(e) - k_i zeta (e = eta - eta_t, sigma a smooth saturation at e_0,
//!    zeta the integral of e): the paper's u_d = v_p cos psi_e - k4 x_e / E and
//!    alpha_vd = -v - k5 y_e / E are the body-frame components of the same idea. The start
//!    is no sprint: |w - v_t| <= k_p e_0 + the integral's bound;
//! 3. the heading that realises w with the unactuated sway is psi_d = chi_d - beta_f, beta_f the
//!    sideslip asin(v / |w|) low-passed (chi_d the course of w: the forward branch, always),
//!    and u_d the body-x component of w; this replaces the alpha_v channel of eq. (26), whose r_d is singular at
//!    v_p cos psi_e = 0 and has a backward branch;
//! 4. integral action b_u, b_r in both force channels (the sigma-modified RBF of eq. (34)
//!    cannot remove a bias), with the actuator limits |tau_u| <= tau_u_max,
//!    |tau_r| <= tau_r_max and conditional integration (anti-windup) of every integrator;
//!    zeta's rate is weighted by a smooth function of |e| (1 inside e_0 / 2, 0 outside e_0),
//!    so that it switches in without a step in w' (and so in tau_r);
//! 5. the law is a sampled-data controller: the forces are computed from the samples at a
//!    communication point and held by the master; the integrators and the estimator advance
//!    over the step exactly ([`Practical::advance`]).
//! 6. the law never asks for a manoeuvre whose sway-yaw moment tau_r_max cannot hold
//!    ([`Practical::yaw_authority`]: u_d and r_d bounded), nor for more catch-up than u_catch
//!    over the reference's speed; and it pursues an uncertain estimate less hard
//!    ([`Practical::pursuit`]: the integral, the heading gain and the sideslip compensation
//!    weighed by how well the estimator knows the target's position).

use nalgebra::{Vector2, Vector3};

use super::estimator::{Estimator, EstimatorTuning, TargetEstimate};
use super::bank::{Bank, BankTuning};
use super::params::NominalModel;
use super::reference::Correction;
use super::turn::TurnNoise;
use super::ControlError;
use crate::gnc::ssa;

/// The gains and limits of the practical law.
#[derive(Clone, Debug, PartialEq)]
pub struct PracticalGains {
    /// k_p: position gain of the kinematic loop (1/s).
    pub k_p: f64,
    /// e_0: the scale of the smooth saturation sigma(e) = e / sqrt(1 + |e|^2 / e_0^2) (m).
    pub e_0: f64,
    /// k_i: integral gain of the kinematic loop (1/s^2).
    pub k_i: f64,
    /// The bound on |k_i zeta| (m/s).
    pub w_i_max: f64,
    /// k_u: surge speed gain (1/s).
    pub k_u: f64,
    /// gamma_u: surge integral gain, b_u' = -gamma_u u_e (N s / m per s).
    pub gamma_u: f64,
    /// The bound on |b_u| (N).
    pub b_u_max: f64,
    /// k_psi: heading gain (1/s).
    pub k_psi: f64,
    /// k_r: yaw-rate gain (1/s).
    pub k_r: f64,
    /// gamma_r: yaw integral gain, b_r' = -gamma_r r_e.
    pub gamma_r: f64,
    /// The bound on |b_r| (N m).
    pub b_r_max: f64,
    /// The bound on the commanded yaw rate |r_d| (rad/s).
    pub r_max: f64,
    /// Below this speed of w, the divisions by |w| use it instead (m/s).
    pub u_min: f64,
    /// t_beta: time constant of the low-pass filter on the sideslip asin(v / |w|) (s).
    pub t_beta: f64,
    /// Actuator limits.
    pub tau_u_max: f64,
    pub tau_r_max: f64,
    /// kappa: the share of tau_r_max that the nominal model's sway-yaw (Munk) moment
    /// (m22 - m11) u v may take; the surge speed and the yaw rate the law asks for are bounded
    /// so that it stays inside, and the rest of tau_r_max is left to steer (see
    /// [`Practical::yaw_authority`]).
    pub yaw_margin: f64,
    /// s_0: the standard deviation of the estimate's position at which the law pursues it with
    /// half its weight ([`Practical::pursuit`]) (m).
    pub sigma_pursuit: f64,
    /// The catch-up margin: u_d <= |v_t| + u_catch, v_t the velocity of the reference the law
    /// follows (the estimate's, with fixes through the smooth correction, so that no fix steps u_d)
    /// (m/s).
    pub u_catch: f64,
    /// How the target arrives: false, a sample of its position at every communication point
    /// (no time stamps); true, time-stamped fixes (`Sample::t_fix`, negative before the first).
    pub fixes: bool,
    /// With fixes: the bandwidths (rad/s) of the triple poles through which each jump of the
    /// estimate comes into the reference ([`super::reference`]), across and along the
    /// estimated course.
    pub omega_cross: f64,
    pub omega_along: f64,
    /// The estimator with samples (`fixes` false).
    pub estimator: EstimatorTuning,
    /// The estimator with fixes.
    pub bank: BankTuning,
}

impl Default for PracticalGains {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl PracticalGains {
    /// The defaults (the FMU's parameters' start values).
    pub const DEFAULT: PracticalGains = PracticalGains {
        k_p: 0.5,
        e_0: 2.4,
        k_i: 0.0625,
        w_i_max: 0.5,
        k_u: 2.0,
        gamma_u: 215.0,
        b_u_max: 2000.0,
        k_psi: 1.5,
        k_r: 4.0,
        gamma_r: 320.0,
        b_r_max: 1000.0,
        r_max: 0.5,
        u_min: 0.2,
        t_beta: 2.0,
        tau_u_max: 8000.0,
        tau_r_max: 2100.0,
        yaw_margin: 0.8,
        u_catch: 1.0,
        sigma_pursuit: 0.1,
        fixes: false,
        omega_cross: 2.0,
        omega_along: 3.0,
        estimator: EstimatorTuning { q: 1e-4, fix_sigma: 0.5, r_psd: 1e-6, v_sd: 3.0, a_sd: 0.3 },
        bank: BankTuning {
            polynomials: [(5, 1e-10), (3, 1e-3)],
            turn: TurnNoise { q_u: 1e-2, q_r: 1e-4 },
            memory: 60.0,
            fix_sigma: 0.5,
        },
    };
}

impl PracticalGains {
    pub fn is_valid(&self) -> bool {
        let positive = [
            self.k_p,
            self.e_0,
            self.k_u,
            self.k_psi,
            self.k_r,
            self.r_max,
            self.u_min,
            self.t_beta,
            self.tau_u_max,
            self.tau_r_max,
            self.yaw_margin,
            self.u_catch,
            self.sigma_pursuit,
            self.estimator.q,
            self.estimator.fix_sigma,
            self.estimator.r_psd,
            self.estimator.v_sd,
            self.estimator.a_sd,
            self.omega_cross,
            self.omega_along,
        ];
        let non_negative = [self.k_i, self.w_i_max, self.gamma_u, self.b_u_max, self.gamma_r, self.b_r_max];
        positive.iter().all(|g| g.is_finite() && *g > 0.0)
            && non_negative.iter().all(|g| g.is_finite() && *g >= 0.0)
            && self.bank.is_valid()
    }
}

/// With fixes, the reference's correction starts at this fix: before it the estimator is still
/// converging from its prior, and its jumps are not the noise of converged fixes.
const SETTLE_FIXES: u64 = 10;

/// The time constant (s) of the low-pass filter through which the pursuit's weight comes in.
pub const PURSUIT_T: f64 = 10.0;

/// The largest |v / |w|| used in psi_d = chi_d - asin(v / |w|).
const SIDESLIP_MAX: f64 = 0.7;

/// What the practical law measures at a communication point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The target's position as sampled or fixed (m).
    pub z: Vector2<f64>,
    /// With fixes: the time the fix `z` was measured (negative: no fix yet). Without: unused,
    /// `z` is a sample at the evaluation time.
    pub t_fix: f64,
    /// The vehicle: eta = [x, y, psi], nu = [u, v, r].
    pub eta: Vector3<f64>,
    pub nu: Vector3<f64>,
}

/// The practical law's state: the estimator at its newest sample or fix, the reference's
/// corrections and the integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PracticalState {
    /// With samples: the constant-acceleration filter.
    pub estimator: Estimator,
    /// With fixes: the bank, and the corrections across and along the course that smooth its
    /// jumps into the reference.
    pub bank: Bank,
    pub cross: Correction,
    pub along: Correction,
    /// zeta: the integral of the position error (m s).
    pub zeta: Vector2<f64>,
    /// b_u, b_r: the integral compensation of the surge force (N) and yaw moment (N m).
    pub b_u: f64,
    pub b_r: f64,
    /// beta_f: the low-passed sideslip that psi_d compensates (rad).
    pub beta_f: f64,
    /// lambda_f: the weight of the pursuit ([`Practical::pursuit`]) low-passed with
    /// [`PURSUIT_T`], so that a fix, which changes the estimate's variance at once, steps no
    /// force.
    pub lambda_f: f64,
}

impl PracticalState {
    pub const START: PracticalState = PracticalState {
        estimator: Estimator::EMPTY,
        bank: Bank::EMPTY,
        cross: Correction::NONE,
        along: Correction::NONE,
        zeta: Vector2::new(0.0, 0.0),
        b_u: 0.0,
        b_r: 0.0,
        beta_f: 0.0,
        lambda_f: 1.0,
    };

    const TAIL: usize = 6 + 2 * Correction::LEN;
    pub const LEN: usize = Estimator::LEN + Bank::LEN + Self::TAIL;

    pub fn to_array(&self) -> [f64; Self::LEN] {
        let mut out = [0.0; Self::LEN];
        let (n, m) = (Estimator::LEN, Estimator::LEN + Bank::LEN);
        out[..n].copy_from_slice(&self.estimator.to_array());
        out[n..m].copy_from_slice(&self.bank.to_array());
        out[m..m + 5].copy_from_slice(&[self.zeta[0], self.zeta[1], self.b_u, self.b_r, self.beta_f]);
        out[m + 5..m + 5 + Correction::LEN].copy_from_slice(&self.cross.to_array());
        out[m + 5 + Correction::LEN..m + 5 + 2 * Correction::LEN].copy_from_slice(&self.along.to_array());
        out[Self::LEN - 1] = self.lambda_f;
        out
    }

    pub fn from_array(v: &[f64; Self::LEN]) -> Self {
        let (n, m) = (Estimator::LEN, Estimator::LEN + Bank::LEN);
        let mut est = [0.0; Estimator::LEN];
        est.copy_from_slice(&v[..n]);
        let mut bank = [0.0; Bank::LEN];
        bank.copy_from_slice(&v[n..m]);
        let correction = |at: usize| {
            let mut c = [0.0; Correction::LEN];
            c.copy_from_slice(&v[at..at + Correction::LEN]);
            Correction::from_array(&c)
        };
        let t = &v[m..];
        PracticalState {
            estimator: Estimator::from_array(&est),
            bank: Bank::from_array(&bank),
            cross: correction(m + 5),
            along: correction(m + 5 + Correction::LEN),
            zeta: Vector2::new(t[0], t[1]),
            b_u: t[2],
            b_r: t[3],
            beta_f: t[4],
            lambda_f: v[Self::LEN - 1],
        }
    }

    fn is_finite(&self) -> bool {
        self.estimator.is_finite()
            && self.bank.is_finite()
            && self.cross.is_finite()
            && self.along.is_finite()
            && self.zeta.iter().all(|v| v.is_finite())
            && [self.b_u, self.b_r, self.beta_f, self.lambda_f].iter().all(|v| v.is_finite())
    }
}

/// Every signal of one evaluation (for diagnostics and the FMU's outputs).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PracticalSignals {
    /// The reference the law follows at the evaluation time (None before the first fix): the
    /// estimate, with fixes plus the correction of [`super::reference`].
    pub target: Option<TargetEstimate>,
    /// The estimate of the target itself.
    pub estimate: Option<TargetEstimate>,
    /// e = [x, y] - p_t and its rate (earth frame).
    pub e: Vector2<f64>,
    pub e_dot: Vector2<f64>,
    /// [x_e, y_e]: e in the body frame, as eq. (12).
    pub e_body: Vector2<f64>,
    /// w and w' (earth frame), its speed and course.
    pub w: Vector2<f64>,
    pub w_dot: Vector2<f64>,
    pub u_w: f64,
    pub chi_d: f64,
    /// psi_d, psi_d' and psi~ = psi - psi_d.
    pub psi_d: f64,
    pub psi_d_dot: f64,
    pub psi_e: f64,
    pub u_d: f64,
    pub u_d_dot: f64,
    pub u_e: f64,
    pub r_d: f64,
    pub r_d_dot: f64,
    pub r_e: f64,
    /// The forces before the actuator limits.
    pub tau_u_raw: f64,
    pub tau_r_raw: f64,
    /// The weight of zeta' = lambda e at this instant: 1 inside e_0 / 2, 0 outside e_0 or
    /// at zeta's bound (outwards; smoothly from 0.9 of the bound).
    pub zeta_weight: f64,
}

/// The result of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PracticalOutput {
    pub tau_u: f64,
    pub tau_r: f64,
    /// The state with this sample used (the estimator updated; integrators unchanged).
    pub state: PracticalState,
    pub signals: PracticalSignals,
    /// The integrators' rates at this instant: zeta', b_u', b_r' (after anti-windup).
    pub zeta_dot: Vector2<f64>,
    pub b_u_dot: f64,
    pub b_r_dot: f64,
    /// The sideslip asin(v / |w|) that beta_f follows (None before the first fix).
    pub beta: Option<f64>,
    /// The weight of the pursuit that lambda_f follows.
    pub lambda: f64,
}

/// The practical controller: gains and the nominal model (Table 1 by default).
#[derive(Clone, Debug, PartialEq)]
pub struct Practical {
    gains: PracticalGains,
    model: NominalModel,
}

impl Practical {
    pub fn new(gains: PracticalGains, model: NominalModel) -> Result<Self, ControlError> {
        if !gains.is_valid() {
            return Err(ControlError::Gains);
        }
        if !model.is_valid() {
            return Err(ControlError::Model);
        }
        Ok(Practical { gains, model })
    }

    pub fn gains(&self) -> &PracticalGains {
        &self.gains
    }

    /// The constant-acceleration filter with the sample of time `t` used (samples at every
    /// communication point, variance r_psd / dt; see [`super::estimator`]).
    pub fn use_sample(&self, est: &Estimator, sample: &Sample, t: f64) -> Estimator {
        let tune = &self.gains.estimator;
        let dt = if est.t.is_finite() && t > est.t { t - est.t } else { 0.01 };
        est.with_fix(tune, t, sample.z, tune.r_psd / dt)
    }

    /// The state with the sample of time `t` used: with samples the filter updated; with fixes
    /// the bank updated by a new fix (none before the first, t_fix < 0) and, from the
    /// [`SETTLE_FIXES`]-th fix on, the jump of its estimate at t (position, velocity,
    /// acceleration) taken back into the corrections, split across and along the new estimate's
    /// course.
    fn measured(&self, state: &PracticalState, sample: &Sample, t: f64) -> PracticalState {
        let g = &self.gains;
        if !g.fixes {
            return PracticalState { estimator: self.use_sample(&state.estimator, sample, t), ..*state };
        }
        if sample.t_fix < 0.0 {
            return *state;
        }
        let bank = state.bank.with_fix(&g.bank, sample.t_fix, sample.z);
        if bank == state.bank {
            return *state;
        }
        let (Some(old), Some(new), true) = (state.bank.at(t), bank.at(t), bank.count >= SETTLE_FIXES) else {
            let none = Correction { t0: t, ..Correction::NONE };
            return PracticalState { bank, cross: none, along: none, ..*state };
        };
        let jump = [new.p - old.p, new.v - old.v, new.a - old.a];
        let along = new.v / new.v.norm().max(1e-9);
        let across = Vector2::new(-along[1], along[0]);
        PracticalState {
            bank,
            cross: state.cross.with_jump_along(g.omega_cross, t, jump, across),
            along: state.along.with_jump_along(g.omega_along, t, jump, along),
            ..*state
        }
    }

    /// The forces at time `t` from the sample and the state before it.
    pub fn evaluate(&self, sample: &Sample, state: &PracticalState, t: f64) -> Result<PracticalOutput, ControlError> {
        self.evaluate_with(sample, state, t, true)
    }

    /// The forces at time `t` with the target from the estimator's prediction alone: the
    /// sample's target position is not a measurement at `t` (the outputs a step writes at its
    /// end, before the master sets the next samples, are these).
    pub fn evaluate_predicted(&self, sample: &Sample, state: &PracticalState, t: f64) -> Result<PracticalOutput, ControlError> {
        self.evaluate_with(sample, state, t, false)
    }

    fn evaluate_with(&self, sample: &Sample, state: &PracticalState, t: f64, measure: bool) -> Result<PracticalOutput, ControlError> {
        let finite3 = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !(sample.z.iter().all(|x| x.is_finite()) && sample.t_fix.is_finite()) {
            return Err(ControlError::NonFinite("the target sample"));
        }
        if !finite3(&sample.eta) || !finite3(&sample.nu) {
            return Err(ControlError::NonFinite("the vehicle state"));
        }
        if !state.is_finite() {
            return Err(ControlError::NonFinite("the controller state"));
        }
        let (g, p) = (&self.gains, &self.model);
        if g.fixes && sample.t_fix > t + 1e-9 * t.abs().max(1.0) {
            return Err(ControlError::FutureFix { t_fix: sample.t_fix, t });
        }
        let state_now = if measure { self.measured(state, sample, t) } else { *state };
        let estimate = if g.fixes { state_now.bank.at(t) } else { state_now.estimator.at(t) };
        let Some(estimate) = estimate else {
            // No fix yet: nothing to track, no force.
            return Ok(PracticalOutput {
                tau_u: 0.0,
                tau_r: 0.0,
                state: state_now,
                signals: PracticalSignals::default(),
                zeta_dot: Vector2::zeros(),
                b_u_dot: 0.0,
                b_r_dot: 0.0,
                beta: None,
                lambda: self.pursuit(&state_now),
            });
        };
        let target = if g.fixes {
            let across = state_now.cross.reference(g.omega_cross, t, &estimate);
            state_now.along.reference(g.omega_along, t, &across)
        } else {
            estimate
        };
        let (u, v, r) = (sample.nu[0], sample.nu[1], sample.nu[2]);
        let psi = sample.eta[2];
        let (sp, cp) = psi.sin_cos();
        let heading = Vector2::new(cp, sp);
        let starboard = Vector2::new(-sp, cp); // the body y axis in the earth frame

        // The kinematic loop: w = v_t - k_p sigma(e) - k_i zeta, and w'.
        let e = Vector2::new(sample.eta[0], sample.eta[1]) - target.p;
        let p_dot = heading * u + starboard * v; // J(psi) [u, v]
        let e_dot = p_dot - target.v;
        let (sig, dsig) = saturation(&e, g.e_0);
        // zeta integrates inside e_0 (not during a large transient such as the start), with a
        // weight that falls smoothly from 1 at e_0 / 2 to 0 at e_0 (a switch would step w' by
        // k_i e_0, and tau_r with it), and not outwards at its bound w_i_max / k_i (a stop that
        // comes in smoothly from 0.9 of the bound, `outward_stop`); w' uses the same rate.
        let bound = if g.k_i > 0.0 { g.w_i_max / g.k_i } else { 0.0 };
        let zeta_weight = integral_weight(e.norm(), g.e_0) * (1.0 - outward_stop(&state.zeta, &e, bound));
        let zeta_dot = e * zeta_weight;
        // How hard to pursue: lambda_f, lambda = s_0^2 / (s_0^2 + s_p^2) low-passed, s_p the
        // standard deviation of the estimate's position at its newest sample or fix and s_0 =
        // sigma_pursuit. About 1
        // with samples at every point (s_p of millimetres): the law as tuned on a clean target;
        // with acoustic fixes it falls with their noise, rate and losses, and with it the
        // integral's share of w, the heading gain and the sideslip compensation, each of which
        // turns the fixes' noise into yaw (see `pursuit`).
        let lambda = state.lambda_f;
        let k_i = g.k_i * lambda;
        let w = target.v - sig * g.k_p - state.zeta * k_i;
        let w_dot = target.a - dsig * e_dot * g.k_p - zeta_dot * k_i;

        // Course and heading: chi_d of w, psi_d = chi_d - beta_f (forward branch), where beta_f
        // is the sideslip asin(v / |w|) low-passed with t_beta. Not the sideslip itself: v
        // answers r at once (m22 v' = -m11 u r - ...), so compensating the raw sideslip feeds
        // r back positively into r_d (gain m11 u / (m22 |w|), 0.8 here) and the yaw loop wags.
        let u_w = w.norm();
        let speed = u_w.max(g.u_min);
        let chi_d = w[1].atan2(w[0]);
        let chi_d_dot = (w[0] * w_dot[1] - w[1] * w_dot[0]) / (speed * speed);
        let beta = (v / speed).clamp(-SIDESLIP_MAX, SIDESLIP_MAX).asin();
        let beta_f_dot = (beta - state.beta_f) / g.t_beta;
        let psi_d = chi_d - state.beta_f * lambda;
        let psi_d_dot = chi_d_dot - beta_f_dot * lambda;
        let psi_e = ssa(psi - psi_d);

        // Surge: u_d = the body-x component of w (not negative), and its rate, bounded smoothly
        // by what the yaw can hold: the catch-up margin over the reference's speed and the
        // speed at which the measured sideslip's sway-yaw moment would take the yaw margin.
        let (u_auth, r_auth) = self.yaw_authority(u, v);
        let u_d_max = (target.v.norm() + g.u_catch).min(u_auth);
        let u_d_raw = w.dot(&heading);
        let (u_d, u_d_dot) = if u_d_raw > 0.0 {
            let (u_d, slope) = smooth_bound(u_d_raw, u_d_max);
            (u_d, (w_dot.dot(&heading) + w.dot(&starboard) * r) * slope)
        } else {
            (0.0, 0.0)
        };
        let u_e = u - u_d;

        // Yaw: r_d = psi_d' - k_psi psi~, bounded smoothly by r_max and by the turn rate whose
        // steady sideslip the yaw can hold at this speed; r_d' along the measured r (psi_d''
        // left out) through the bound's slope, so that r_d' is continuous too.
        let r_d_max = g.r_max.min(r_auth);
        let k_psi = g.k_psi * 0.5 * (1.0 + lambda);
        let r_d_raw = psi_d_dot - k_psi * psi_e;
        let (r_d, slope) = smooth_bound(r_d_raw, r_d_max);
        let r_d_dot = -k_psi * (r - psi_d_dot) * slope;
        let r_e = r - r_d;

        // Backstepping through the nominal model (eq. (23), (31) with the paper's terms) plus
        // the integral compensation, then the actuator limits. Unlike eq. (34), the damping is
        // compensated at the desired speeds, d11(u_d) u_d and d33(r_d) r_d, not the measured
        // ones: a feed-forward. With d11(u) u the model's damping is fed back, and where the
        // plant has less (a lighter hull) its slope d(d11 u)/du = X_u + 2 X_uu |u| outgrows
        // k_u m11 and the speed runs away (measured: the REMUS 100 hull, at 3 m/s).
        let tau_u_raw = p.m11() * (u_d_dot - g.k_u * u_e) - p.m22() * v * r + p.d11(u_d) * u_d + state.b_u;
        let tau_r_raw = p.m33() * (r_d_dot - g.k_r * r_e) - (p.m11() - p.m22()) * u * v + p.d33(r_d) * r_d + state.b_r;
        let tau_u = tau_u_raw.clamp(-g.tau_u_max, g.tau_u_max);
        let tau_r = tau_r_raw.clamp(-g.tau_r_max, g.tau_r_max);
        let b_u_dot = anti_windup(-g.gamma_u * u_e, tau_u_raw, g.tau_u_max);
        let b_r_dot = anti_windup(-g.gamma_r * r_e, tau_r_raw, g.tau_r_max);

        if !(tau_u.is_finite() && tau_r.is_finite() && b_u_dot.is_finite() && b_r_dot.is_finite()) {
            return Err(ControlError::NonFinite("the practical law's result"));
        }
        let e_body = Vector2::new(heading.dot(&e), starboard.dot(&e));
        let signals = PracticalSignals {
            target: Some(target),
            estimate: Some(estimate),
            e,
            e_dot,
            e_body,
            w,
            w_dot,
            u_w,
            chi_d,
            psi_d,
            psi_d_dot,
            psi_e,
            u_d,
            u_d_dot,
            u_e,
            r_d,
            r_d_dot,
            r_e,
            tau_u_raw,
            tau_r_raw,
            zeta_weight,
        };
        Ok(PracticalOutput { tau_u, tau_r, state: state_now, signals, zeta_dot, b_u_dot, b_r_dot, beta: Some(beta), lambda: self.pursuit(&state_now) })
    }

    /// The state at t + h from the evaluation at t: the estimator with the sample used (its
    /// prediction to any later time is exact, so it is kept at its newest fix; so is the
    /// reference's correction), the integrators advanced with their rates at t, zeta along the
    /// extrapolated error e(t + s) = e + e' s with its weight held (zeta += lambda (h e +
    /// h^2/2 e')), each clamped to its bound.
    pub fn advance(&self, out: &PracticalOutput, h: f64) -> PracticalState {
        let g = &self.gains;
        let mut next = out.state;
        let lambda = out.signals.zeta_weight;
        if lambda > 0.0 {
            let zeta = next.zeta + (out.signals.e * h + out.signals.e_dot * (0.5 * h * h)) * lambda;
            let bound = if g.k_i > 0.0 { g.w_i_max / g.k_i } else { 0.0 };
            let n = zeta.norm();
            next.zeta = if n > bound { zeta * (bound / n) } else { zeta };
        }
        next.b_u = (next.b_u + out.b_u_dot * h).clamp(-g.b_u_max, g.b_u_max);
        next.b_r = (next.b_r + out.b_r_dot * h).clamp(-g.b_r_max, g.b_r_max);
        // lambda_f' = (lambda - lambda_f) / PURSUIT_T, lambda held: exact over the step.
        next.lambda_f = out.lambda + (next.lambda_f - out.lambda) * (-h / PURSUIT_T).exp();
        // beta_f' = (beta - beta_f) / t_beta with beta held: exact over the step.
        if let Some(beta) = out.beta {
            next.beta_f = beta + (next.beta_f - beta) * (-h / g.t_beta).exp();
        }
        next
    }
}

mod authority;
mod shaping;
use shaping::{anti_windup, integral_weight, outward_stop, saturation, smooth_bound};

#[cfg(test)]
mod tests;
