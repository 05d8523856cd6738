//! Not in the paper: a practical controller for the same task, as a co-simulation FMU of its
//! own ([`crate::controller::practical`], docs/uuv-controller.md, "UuvFollowController"). It
//! estimates the submarine's motion from position samples (a Kalman filter) or time-stamped
//! acoustic fixes (a bank of motion models, whose jumps at each fix come into the reference
//! followed through a smooth correction), steers the vehicle onto that reference with a
//! saturated kinematic loop and integral action, heads along the desired velocity (bow first)
//! and respects the actuator limits.
//!
//! A sampled-data law: the forces are computed from the inputs at a communication point (direct
//! feed-through) and held by the master over the step; the estimator and the integrators
//! advance exactly over it.

use nalgebra::{Vector2, Vector3};

use super::nominal;
use super::units::*;
use crate::controller::bank::BankTuning;
use crate::controller::estimator::{EstimatorTuning, TargetEstimate};
use crate::controller::turn::TurnNoise;
use crate::controller::practical::{Practical, PracticalGains, PracticalOutput, PracticalState, Sample};
use crate::controller::NominalModel;
use crate::fmu::{Model, ModelError, StateReader, StateWriter, Values, Variable};
use crate::variables;

const PG: PracticalGains = PracticalGains::DEFAULT;

const INPUTS: &[u32] = &[V::x_r.vr(), V::y_r.vr(), V::t_fix.vr(), V::x.vr(), V::y.vr(), V::psi.vr(), V::u.vr(), V::v.vr(), V::r.vr()];
const TARGET: &[u32] = &[V::x_r.vr(), V::y_r.vr(), V::t_fix.vr()];

variables! {
    /// The variables of [`UuvFollowController`]; discriminants are the value references.
    pub enum V {
        m = nominal::M,
        I_z = nominal::I_Z,
        X_udot = nominal::X_UDOT,
        Y_vdot = nominal::Y_VDOT,
        N_rdot = nominal::N_RDOT,
        X_u = nominal::X_U,
        X_uu = nominal::X_UU,
        Y_v = nominal::Y_V,
        Y_vv = nominal::Y_VV,
        N_r = nominal::N_R,
        N_rr = nominal::N_RR,
        target_input = Variable::integer("How x_r, y_r arrive: 0 samples of the target position at every communication point; 1 acoustic fixes, measured at the time t_fix (MotherSubmarine's x_fix, y_fix, t_fix)")
            .parameter(0.0).min(0.0).max(1.0),
        k_p = Variable::real("Position gain k_p of the desired velocity w = v_t - k_p sigma(e) - k_i zeta").parameter(0.5).unit(PER_S).min(0.0),
        e_0 = Variable::real("Scale e_0 of the smooth saturation sigma(e) = e / sqrt(1 + |e|^2/e_0^2); |k_p sigma| <= k_p e_0").parameter(2.4).unit(M).min(0.0),
        k_i = Variable::real("Integral gain k_i on the position error").parameter(0.0625).unit(PER_S2).min(0.0),
        w_i_max = Variable::real("Bound on |k_i zeta|, the integral's share of w").parameter(0.5).unit(M_PER_S).min(0.0),
        k_u = Variable::real("Surge speed gain k_u in tau_u = m11 (u_d' - k_u u_e) + ...").parameter(2.0).unit(PER_S).min(0.0),
        gamma_u = Variable::real("Surge integral gain, b_u' = -gamma_u u_e").parameter(215.0).unit(KG_PER_S2).min(0.0),
        b_u_max = Variable::real("Bound on the surge integral compensation |b_u|").parameter(2000.0).unit(N).min(0.0),
        k_psi = Variable::real("Heading gain k_psi in r_d = psi_d' - k_psi (psi - psi_d)").parameter(1.5).unit(PER_S).min(0.0),
        k_r = Variable::real("Yaw-rate gain k_r in tau_r = m33 (r_d' - k_r r_e) + ...").parameter(4.0).unit(PER_S).min(0.0),
        gamma_r = Variable::real("Yaw integral gain, b_r' = -gamma_r r_e").parameter(320.0).unit(KG_M2_PER_S2).min(0.0),
        b_r_max = Variable::real("Bound on the yaw integral compensation |b_r|").parameter(1000.0).unit(N_M).min(0.0),
        r_max = Variable::real("Bound on the commanded yaw rate |r_d| (also bounded by the yaw authority, see yaw_margin)").parameter(PG.r_max).unit(RAD_PER_S).min(0.0),
        u_min = Variable::real("Below this speed of w, divisions by |w| use it instead").parameter(0.2).unit(M_PER_S).min(0.0),
        t_beta = Variable::real("Time constant of the low-pass filter on the sideslip asin(v/|w|) that psi_d compensates").parameter(2.0).unit(S).min(0.0),
        tau_u_max = Variable::real("Actuator limit |tau_u| <= tau_u_max").parameter(8000.0).unit(N).min(0.0),
        tau_r_max = Variable::real("Actuator limit |tau_r| <= tau_r_max").parameter(2100.0).unit(N_M).min(0.0),
        q_jerk = Variable::real("Target estimator: density q of the white jerk of its constant-acceleration model").parameter(1e-4).unit(M2_PER_S5).min(0.0),
        fix_sigma = Variable::real("Target estimator: standard deviation of a fix per axis (target_input = 1)").parameter(0.5).unit(M).min(0.0),
        r_psd = Variable::real("Target estimator: noise density of the samples (target_input = 0): variance r_psd / h per sample").parameter(1e-6).unit(M2_S).min(0.0),
        omega_cross = Variable::real("With fixes: bandwidth of the triple pole through which the cross-track part of each jump of the estimate comes into the reference x_ref, y_ref").parameter(PG.omega_cross).unit(RAD_PER_S).min(0.0),
        omega_along = Variable::real("With fixes: bandwidth of the triple pole through which the along-track part of each jump of the estimate comes into the reference x_ref, y_ref").parameter(PG.omega_along).unit(RAD_PER_S).min(0.0),
        mm_q_smooth = Variable::real("With fixes: estimator bank, the quiet polynomial model (order 5 per axis): density of its white noise on the 5th derivative").parameter(PG.bank.polynomials[0].1).unit(M2_PER_S9).min(0.0),
        mm_q_lively = Variable::real("With fixes: estimator bank, the lively constant-acceleration model: density of its white jerk").parameter(PG.bank.polynomials[1].1).unit(M2_PER_S5).min(0.0),
        mm_q_speed = Variable::real("With fixes: estimator bank, the coordinated-turn model: density of the white noise on the speed's rate").parameter(PG.bank.turn.q_u).unit(M2_PER_S3).min(0.0),
        mm_q_turn = Variable::real("With fixes: estimator bank, the coordinated-turn model: density of the white noise on the turn rate's rate").parameter(PG.bank.turn.q_r).unit(RAD2_PER_S3).min(0.0),
        mm_memory = Variable::real("With fixes: estimator bank, the time over which the models' past likelihoods are forgotten").parameter(PG.bank.memory).unit(S).min(0.0),
        x_r = Variable::real("Mother submarine: position x_r (earth frame), a sample or the newest acoustic fix").input(0.0).unit(M),
        y_r = Variable::real("Mother submarine: position y_r (earth frame), a sample or the newest acoustic fix").input(0.0).unit(M),
        t_fix = Variable::real("With acoustic fixes (target_input = 1): the time at which the fix x_r, y_r was measured; negative before the first fix").input(-1.0).unit(S),
        x = nominal::MEASURED_X,
        y = nominal::MEASURED_Y,
        psi = nominal::MEASURED_PSI,
        u = nominal::MEASURED_U,
        v = nominal::MEASURED_V,
        r = nominal::MEASURED_R,
        tau_u = Variable::real("Surge force tau_u, within the actuator limit").output().unit(N).depends_on(INPUTS),
        tau_r = Variable::real("Yaw moment tau_r, within the actuator limit").output().unit(N_M).depends_on(INPUTS),
        x_t = Variable::real("Diagnostic: estimated target position x, the estimator's own (0 before the first sample or fix)").output().unit(M).depends_on(TARGET),
        y_t = Variable::real("Diagnostic: estimated target position y, the estimator's own (0 before the first sample or fix)").output().unit(M).depends_on(TARGET),
        x_dot_t = Variable::real("Diagnostic: estimated target velocity x', the estimator's own").output().unit(M_PER_S).depends_on(TARGET),
        y_dot_t = Variable::real("Diagnostic: estimated target velocity y', the estimator's own").output().unit(M_PER_S).depends_on(TARGET),
        x_ref = Variable::real("Diagnostic: position x of the reference the law follows: the estimate x_t, with fixes plus the correction that smooths its jumps (0 before the first sample or fix)").output().unit(M).depends_on(TARGET),
        y_ref = Variable::real("Diagnostic: position y of the reference the law follows: the estimate y_t, with fixes plus the correction that smooths its jumps (0 before the first sample or fix)").output().unit(M).depends_on(TARGET),
        x_dot_ref = Variable::real("Diagnostic: velocity x' of the reference the law follows, fed forward in w").output().unit(M_PER_S).depends_on(TARGET),
        y_dot_ref = Variable::real("Diagnostic: velocity y' of the reference the law follows, fed forward in w").output().unit(M_PER_S).depends_on(TARGET),
        chi_d = Variable::real("Diagnostic: course of the desired velocity w").output().unit(RAD).depends_on(INPUTS),
        w = Variable::real("Diagnostic: speed |w| of the desired velocity").output().unit(M_PER_S).depends_on(INPUTS),
        x_e = Variable::real("Diagnostic: position error towards the target estimate, body x, as eq. (12)").output().unit(M).depends_on(INPUTS),
        y_e = Variable::real("Diagnostic: position error towards the target estimate, body y, as eq. (12)").output().unit(M).depends_on(INPUTS),
        psi_d = Variable::real("Diagnostic: desired heading psi_d = chi_d - beta_f, beta_f the low-passed sideslip asin(v/|w|)").output().unit(RAD).depends_on(INPUTS),
        psi_e = Variable::real("Diagnostic: heading error psi - psi_d").output().unit(RAD).depends_on(INPUTS),
        u_d = Variable::real("Diagnostic: desired surge speed u_d, the body-x component of w").output().unit(M_PER_S).depends_on(INPUTS),
        u_e = Variable::real("Diagnostic: surge speed error u - u_d").output().unit(M_PER_S).depends_on(INPUTS),
        u_d_dot = Variable::real("Diagnostic: u_d' as used in tau_u").output().unit(M_PER_S2).depends_on(INPUTS),
        r_d = Variable::real("Diagnostic: desired yaw rate r_d = psi_d' - k_psi psi_e, bounded smoothly by r_max").output().unit(RAD_PER_S).depends_on(INPUTS),
        r_e = Variable::real("Diagnostic: yaw rate error r - r_d").output().unit(RAD_PER_S).depends_on(INPUTS),
        r_d_dot = Variable::real("Diagnostic: r_d' as used in tau_r, -k_psi (r - psi_d')").output().unit(RAD_PER_S2).depends_on(INPUTS),
        b_u = Variable::real("Diagnostic: the surge integral compensation b_u").output().unit(N).depends_on(INPUTS),
        b_r = Variable::real("Diagnostic: the yaw integral compensation b_r").output().unit(N_M).depends_on(INPUTS),
        yaw_margin = Variable::real("Share of tau_r_max that the nominal model's sway-yaw moment (m22 - m11) u v may take: the surge speed and the yaw rate the law asks for are bounded to keep it inside (a large value leaves only the actuator limit)").parameter(PG.yaw_margin).unit(ONE).min(0.0),
        u_catch = Variable::real("Catch-up margin: the desired surge speed stays below the speed of the reference the law follows (x_dot_ref, y_dot_ref) plus u_catch").parameter(PG.u_catch).unit(M_PER_S).min(0.0),
        sigma_pursuit = Variable::real("Standard deviation of the estimate's position at which the law pursues it with half its weight: the integral, the heading gain's upper half and the sideslip compensation are weighed by s_0^2 / (s_0^2 + s_p^2)").parameter(PG.sigma_pursuit).unit(M).min(0.0),
    }
}

/// The nominal model's parameters, in the order of [`NominalModel::from_table_order`].
const TABLE_1_VARS: [V; 11] = [V::m, V::I_z, V::X_udot, V::Y_vdot, V::N_rdot, V::X_u, V::X_uu, V::Y_v, V::Y_vv, V::N_r, V::N_rr];

/// The law's gains from the parameters (also for a study of the law on its own).
pub fn gains(v: &Values) -> PracticalGains {
    let g = |var: V| v.get(var.idx());
    PracticalGains {
        k_p: g(V::k_p),
        e_0: g(V::e_0),
        k_i: g(V::k_i),
        w_i_max: g(V::w_i_max),
        k_u: g(V::k_u),
        gamma_u: g(V::gamma_u),
        b_u_max: g(V::b_u_max),
        k_psi: g(V::k_psi),
        k_r: g(V::k_r),
        gamma_r: g(V::gamma_r),
        b_r_max: g(V::b_r_max),
        r_max: g(V::r_max),
        u_min: g(V::u_min),
        t_beta: g(V::t_beta),
        tau_u_max: g(V::tau_u_max),
        tau_r_max: g(V::tau_r_max),
        yaw_margin: g(V::yaw_margin),
        u_catch: g(V::u_catch),
        sigma_pursuit: g(V::sigma_pursuit),
        fixes: v.get_int(V::target_input.idx()) == 1,
        omega_cross: g(V::omega_cross),
        omega_along: g(V::omega_along),
        estimator: EstimatorTuning { q: g(V::q_jerk), fix_sigma: g(V::fix_sigma), r_psd: g(V::r_psd), ..PG.estimator },
        bank: BankTuning {
            polynomials: [(PG.bank.polynomials[0].0, g(V::mm_q_smooth)), (PG.bank.polynomials[1].0, g(V::mm_q_lively))],
            turn: TurnNoise { q_u: g(V::mm_q_speed), q_r: g(V::mm_q_turn) },
            memory: g(V::mm_memory),
            fix_sigma: g(V::fix_sigma),
        },
    }
}

fn law(v: &Values) -> Result<Practical, ModelError> {
    let nominal = NominalModel::from_table_order(TABLE_1_VARS.map(|var| v.get(var.idx())));
    Practical::new(gains(v), nominal).map_err(|e| ModelError::Error(format!("UuvFollowController parameters: {e}")))
}

fn sample(v: &Values) -> Sample {
    let g = |var: V| v.get(var.idx());
    Sample {
        z: Vector2::new(g(V::x_r), g(V::y_r)),
        t_fix: g(V::t_fix),
        eta: Vector3::new(g(V::x), g(V::y), g(V::psi)),
        nu: Vector3::new(g(V::u), g(V::v), g(V::r)),
    }
}

/// The same sample to the bit, at the same time (the law's result then is the same too).
fn same_point(a: &(Sample, f64), b: &(Sample, f64)) -> bool {
    let bits = |(s, t): &(Sample, f64)| (s.z.map(f64::to_bits), s.t_fix.to_bits(), s.eta.map(f64::to_bits), s.nu.map(f64::to_bits), t.to_bits());
    bits(a) == bits(b)
}

/// The law and its state (fixed-size: a step allocates nothing). `law` is `None` only before
/// initialisation has checked the parameters.
#[derive(Clone, Debug)]
pub struct UuvFollowController {
    law: Option<Practical>,
    x: PracticalState,
    /// The last evaluation with a measured sample, at `x`, and its sample and time: the
    /// evaluation that the next step starts from if the master read the outputs after it set
    /// the inputs (and set nothing since). On the heap (allocated with the instance, written
    /// in place), so that the instance stays small.
    measured: Box<Option<(Sample, f64, PracticalOutput)>>,
}

impl UuvFollowController {
    /// `measure`: the inputs' target position is a sample at `t` (after the master set it);
    /// otherwise only the estimator's prediction is used (the outputs at the end of a step,
    /// where the inputs still hold the previous point's samples).
    fn write_outputs(&mut self, values: &mut Values, t: f64, measure: bool) -> Result<(), ModelError> {
        let Some(law) = &self.law else {
            return Err(ModelError::Error("UuvFollowController: not initialised".into()));
        };
        let s = sample(values);
        let out = if measure { law.evaluate(&s, &self.x, t) } else { law.evaluate_predicted(&s, &self.x, t) };
        // Taken out of the law's Result where it lies (not moved into another Result: it is large).
        let out: PracticalOutput = match out {
            Ok(out) => out,
            Err(e) => return Err(ModelError::Error(format!("at t = {t}: {e}"))),
        };
        let sig = &out.signals;
        let none = TargetEstimate { p: Vector2::zeros(), v: Vector2::zeros(), a: Vector2::zeros() };
        let (reference, estimate) = (sig.target.unwrap_or(none), sig.estimate.unwrap_or(none));
        let set = [
            (V::tau_u, out.tau_u),
            (V::tau_r, out.tau_r),
            (V::x_t, estimate.p[0]),
            (V::y_t, estimate.p[1]),
            (V::x_dot_t, estimate.v[0]),
            (V::y_dot_t, estimate.v[1]),
            (V::x_ref, reference.p[0]),
            (V::y_ref, reference.p[1]),
            (V::x_dot_ref, reference.v[0]),
            (V::y_dot_ref, reference.v[1]),
            (V::chi_d, sig.chi_d),
            (V::w, sig.u_w),
            (V::x_e, sig.e_body[0]),
            (V::y_e, sig.e_body[1]),
            (V::psi_d, sig.psi_d),
            (V::psi_e, sig.psi_e),
            (V::u_d, sig.u_d),
            (V::u_e, sig.u_e),
            (V::u_d_dot, sig.u_d_dot),
            (V::r_d, sig.r_d),
            (V::r_e, sig.r_e),
            (V::r_d_dot, sig.r_d_dot),
            (V::b_u, self.x.b_u),
            (V::b_r, self.x.b_r),
        ];
        for (var, value) in set {
            values.set(var.idx(), value);
        }
        // Kept for the next step only if the layer's check of the outputs will pass.
        *self.measured = (measure && set.iter().all(|(_, value)| value.is_finite())).then_some((s, t, out));
        Ok(())
    }
}

impl Model for UuvFollowController {
    const MODEL_NAME: &'static str = "UuvFollowController";
    const DESCRIPTION: &'static str = "A practical tracking controller for the underactuated UUV of Xu, Wang, Zhang (2015), not in the paper: \
target estimate from position samples (a Kalman filter) or acoustic fixes (a bank of motion models, its jumps smoothed into the reference), saturated kinematic loop with integral action, bow-first heading, actuator limits";
    const VERSION: &'static str = "1.0.0";
    const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 300.0, 0.01);
    const DOCUMENTATION_HTML: &'static str = include_str!("uuv_follow_controller.html");
    const OUTPUTS_READ_LATER: bool = true;

    fn variables() -> &'static [Variable] {
        V::ALL
    }

    fn new() -> Self {
        UuvFollowController { law: None, x: PracticalState::START, measured: Box::new(None) }
    }

    fn initialize(&mut self, values: &mut Values, t0: f64) -> Result<(), ModelError> {
        self.law = Some(law(values)?);
        self.x = PracticalState::START;
        *self.measured = None;
        self.write_outputs(values, t0, true)
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        if self.law.is_none() {
            return Err(ModelError::Error("UuvFollowController: not initialised".into()));
        }
        // The forces of the samples at t are held over the step by the master; the estimator
        // and the integrators advance exactly over it. The outputs at t + h are left to the
        // first read after the step.
        // Without a read since the inputs were set, the outputs at t are computed (and checked)
        // here, as a read would have.
        let s = sample(values);
        // The evaluation is used where it lies (it is large): not copied out of the cache.
        let cached = |m: &Option<(Sample, f64, PracticalOutput)>| m.as_ref().is_some_and(|(at, when, _)| same_point(&(*at, *when), &(s, t)));
        if !cached(&self.measured) {
            self.write_outputs(values, t, true)?;
            if !cached(&self.measured) {
                return Err(ModelError::Error(format!("at t = {t}: an output became non-finite")));
            }
        }
        let (Some(law), Some((_, _, out))) = (&self.law, self.measured.as_ref()) else {
            return Err(ModelError::Error(format!("at t = {t}: no evaluation to step from")));
        };
        self.x = law.advance(out, h);
        *self.measured = None;
        Ok(())
    }

    fn refresh_outputs(&mut self, values: &mut Values, t: f64) -> Result<(), ModelError> {
        self.write_outputs(values, t, true)
    }

    fn outputs_after_step(&mut self, values: &mut Values, t: f64) -> Result<(), ModelError> {
        self.write_outputs(values, t, false)
    }

    fn save(&self, out: &mut StateWriter) {
        out.f64s(&self.x.to_array());
    }

    fn load(&mut self, values: &Values, _t: Option<f64>, input: &mut StateReader) -> Result<(), String> {
        // A state saved before initialisation may hold parameters not yet checked: then the law
        // is built (and checked) when initialisation ends, as for a fresh instance.
        self.law = law(values).ok();
        let mut x = [0.0; PracticalState::LEN];
        input.f64s_into(&mut x)?;
        if !x.iter().all(|v| v.is_finite()) {
            return Err("the serialised UuvFollowController state is not finite".into());
        }
        self.x = PracticalState::from_array(&x);
        *self.measured = None;
        Ok(())
    }
}
