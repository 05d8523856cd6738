//! The paper's controller as a co-simulation FMU: the virtual guidance system (eq. (4)-(7)),
//! backstepping (eq. (12)-(32)) and the RBF compensation (eq. (33)-(35)) of
//! [`crate::controller`], with its internal ODE state (guidance, filter, weights) integrated by
//! error-controlled RK4 on internal steps of at most `h_max`, the inputs held over the
//! communication step.
//!
//! The control forces depend directly on the inputs (eq. (23), (31), (34) are algebraic in the
//! measured state), so tau_u and tau_r declare all nine inputs as dependencies: after a master
//! sets the inputs of a communication point, it reads the forces computed from them. That
//! evaluation is also the first stage of the next step, and a step leaves its outputs to the
//! next read (which a master makes after it has set the next inputs).

use nalgebra::{SMatrix, SVector, Vector3};

use crate::controller::{backstepping, Controller, ControllerState, Gains, Inputs, NominalModel, Output, RateSource, Rbf, StateVector};
use crate::fmu::{Model, ModelError, StateReader, StateWriter, Values, Variable};
use crate::variables;
use super::nominal;
use super::units::*;

/// The network size: a structural choice of this FMU (the paper's five neurons), with one
/// centre and one width variable per neuron.
pub use crate::controller::NEURONS;

const INPUTS: &[u32] = &[V::x_r.vr(), V::y_r.vr(), V::psi_r.vr(), V::x.vr(), V::y.vr(), V::psi.vr(), V::u.vr(), V::v.vr(), V::r.vr()];
const TARGET: &[u32] = &[V::x_r.vr(), V::y_r.vr(), V::psi_r.vr()];

variables! {
    /// The variables of [`UuvController`]; discriminants are the value references.
    pub enum V {
        alpha = Variable::real("Guidance gain alpha, eq. (6)-(7) (paper: 0.01)").parameter(0.01).unit(ONE).min(0.0),
        l1 = Variable::real("Saturation l_1 of beta_1 (x), eq. (5)-(6) (paper: 3)").parameter(3.0).unit(ONE).min(0.0),
        l2 = Variable::real("Saturation l_2 of beta_1 (y), eq. (5)-(6) (paper: 3)").parameter(3.0).unit(ONE).min(0.0),
        l3 = Variable::real("Saturation l_3 of beta_1 (psi), eq. (5)-(6) (paper: 0.5)").parameter(0.5).unit(ONE).min(0.0),
        k1 = Variable::real("Filter gain k_1 (x) of K in eq. (5), also the level of beta_2 (paper: 5)").parameter(5.0).unit(ONE).min(0.0),
        k2 = Variable::real("Filter gain k_2 (y) of K in eq. (5), also the level of beta_2 (paper: 10)").parameter(10.0).unit(ONE).min(0.0),
        k3 = Variable::real("Filter gain k_3 (psi) of K in eq. (5), also the level of beta_2 (paper: 0.5)").parameter(0.5).unit(ONE).min(0.0),
        k4 = Variable::real("Surge kinematic gain k_4 in u_d, eq. (18) (paper: 0.1)").parameter(0.1).unit(ONE).min(0.0),
        k5 = Variable::real("Sway kinematic gain k_5 in alpha_vd, eq. (18) (paper: 0.1)").parameter(0.1).unit(ONE).min(0.0),
        k6 = Variable::real("Surge gain k_6 on u_e in tau_u, eq. (23) (paper: 300)").parameter(300.0).unit(ONE).min(0.0),
        k7 = Variable::real("Gain k_7 on alpha_ve in r_d, eq. (26) (paper: 4)").parameter(4.0).unit(ONE).min(0.0),
        k8 = Variable::real("Yaw gain k_8 on r_e in tau_r, eq. (31) (paper: 200)").parameter(200.0).unit(ONE).min(0.0),
        k9 = Variable::real("Leakage k_9 of the surge weights, eq. (34) (paper: 0.02)").parameter(0.02).unit(ONE).min(0.0),
        k10 = Variable::real("Leakage k_10 of the yaw weights, eq. (34) (paper: 0.1)").parameter(0.1).unit(ONE).min(0.0),
        gamma = Variable::real("Adaptation gain gamma, eq. (34) (paper: 50)").parameter(50.0).unit(ONE).min(0.0),
        t_f = Variable::real("Not in the paper: time constant of the filter that estimates r_d' = (r_d - z)/t_f")
            .parameter(0.05).unit(S).min(0.0),
        v_min = Variable::real("Not in the paper: below this speed 1/v_p and 1/(v_p cos psi_e) in eq. (26) are regularised")
            .parameter(0.1).unit(M_PER_S).min(0.0),
        r_max = Variable::real("Not in the paper: bound on the commanded yaw rate |r_d| (a very large value gives the literal eq. (26))")
            .parameter(0.5).unit(RAD_PER_S).min(0.0),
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
        c_1 = Variable::real("RBF neuron 1: centre [c_1, c_1, c_1, c_1] in xi = [x_e, u_e, alpha_ve, r_e] (paper: 1)").parameter(1.0),
        c_2 = Variable::real("RBF neuron 2: centre [c_2, c_2, c_2, c_2] (paper: 1)").parameter(1.0),
        c_3 = Variable::real("RBF neuron 3: centre [c_3, c_3, c_3, c_3] (paper: 1)").parameter(1.0),
        c_4 = Variable::real("RBF neuron 4: centre [c_4, c_4, c_4, c_4] (paper: 1)").parameter(1.0),
        c_5 = Variable::real("RBF neuron 5: centre [c_5, c_5, c_5, c_5] (paper: 1)").parameter(1.0),
        b_1 = Variable::real("RBF neuron 1: width b_1, phi = exp(-|xi - c|^2 / b^2) (paper: 10)").parameter(10.0).min(0.0),
        b_2 = Variable::real("RBF neuron 2: width b_2 (paper: 10)").parameter(10.0).min(0.0),
        b_3 = Variable::real("RBF neuron 3: width b_3 (paper: 10)").parameter(10.0).min(0.0),
        b_4 = Variable::real("RBF neuron 4: width b_4 (paper: 10)").parameter(10.0).min(0.0),
        b_5 = Variable::real("RBF neuron 5: width b_5 (paper: 10)").parameter(10.0).min(0.0),
        guidance_start = Variable::integer("Where the virtual guidance starts (the paper is silent): 0 on the target, eta_v(0) = eta_r(0); 1 on the vehicle, eta_v(0) = eta(0)")
            .parameter(0.0).min(0.0).max(1.0),
        target_hold = Variable::integer("How the sampled target position is reconstructed inside a communication step: 0 held (zero-order hold); 1 extrapolated with the guidance's own velocity, eta_r(t) = eta_r(t_k) + eta_v'(t_k) (t - t_k) (no target velocity is used)")
            .parameter(1.0).min(0.0).max(1.0),
        rbf_on = Variable::boolean("RBF compensation on (the paper); off holds both weight vectors at zero, so f_hat = 0").parameter(1.0),
        h_max = Variable::real("Largest internal RK4 step of the controller's ODE state; the step is error-controlled (tol) and never below h_max / 16").parameter(H_MAX).unit(S).min(1e-6).max(1.0),
        x_r = Variable::real("Mother submarine: position x_r (earth frame)").input(0.0).unit(M),
        y_r = Variable::real("Mother submarine: position y_r (earth frame)").input(0.0).unit(M),
        psi_r = Variable::real("Mother submarine: heading psi_r").input(0.0).unit(RAD),
        x = nominal::MEASURED_X,
        y = nominal::MEASURED_Y,
        psi = nominal::MEASURED_PSI,
        u = nominal::MEASURED_U,
        v = nominal::MEASURED_V,
        r = nominal::MEASURED_R,
        tau_u = Variable::real("Surge force tau_u, eq. (34)").output().unit(N).depends_on(INPUTS),
        tau_r = Variable::real("Yaw moment tau_r, eq. (34)").output().unit(N_M).depends_on(INPUTS),
        x_v = Variable::real("Diagnostic: virtual guidance position x_v, eq. (6)").output().unit(M).depends_on(TARGET),
        y_v = Variable::real("Diagnostic: virtual guidance position y_v, eq. (6)").output().unit(M).depends_on(TARGET),
        psi_v = Variable::real("Diagnostic: course of the virtual point psi_v = atan2(y_v', x_v'), eq. (13)").output().unit(RAD).depends_on(INPUTS),
        v_p = Variable::real("Diagnostic: speed of the virtual point v_p, eq. (14)").output().unit(M_PER_S).depends_on(INPUTS),
        x_e = Variable::real("Diagnostic: body-frame error x_e, eq. (12)").output().unit(M).depends_on(INPUTS),
        y_e = Variable::real("Diagnostic: body-frame error y_e, eq. (12)").output().unit(M).depends_on(INPUTS),
        psi_e = Variable::real("Diagnostic: heading error psi_e = psi - psi_v, eq. (12)").output().unit(RAD).depends_on(INPUTS),
        u_e = Variable::real("Diagnostic: surge speed error u_e = u - u_d, eq. (19)").output().unit(M_PER_S).depends_on(INPUTS),
        alpha_ve = Variable::real("Diagnostic: alpha_ve = alpha_v - alpha_vd, eq. (19)").output().unit(M_PER_S).depends_on(INPUTS),
        r_e = Variable::real("Diagnostic: yaw rate error r_e = r - r_d, eq. (27)").output().unit(RAD_PER_S).depends_on(INPUTS),
        u_d = Variable::real("Diagnostic: desired surge speed u_d, eq. (18)").output().unit(M_PER_S).depends_on(INPUTS),
        r_d = Variable::real("Diagnostic: desired yaw rate r_d, eq. (26)").output().unit(RAD_PER_S).depends_on(INPUTS),
        u_d_dot = Variable::real("Diagnostic: u_d' as used in tau_u").output().unit(M_PER_S2).depends_on(INPUTS),
        r_d_dot = Variable::real("Diagnostic: r_d' as used in tau_r, from the first-order filter of r_d (t_f)").output().unit(RAD_PER_S2).depends_on(INPUTS),
        f_hat_1 = Variable::real("Diagnostic: RBF estimate f1^ = theta_1^T phi(xi) of the surge uncertainty, eq. (34)").output().unit(N).depends_on(INPUTS),
        f_hat_2 = Variable::real("Diagnostic: RBF estimate f2^ = theta_2^T phi(xi) of the yaw uncertainty, eq. (34)").output().unit(N_M).depends_on(INPUTS),
        theta_1_norm = Variable::real("Diagnostic: |theta_1^|, the surge weights' norm").output().unit(ONE),
        theta_2_norm = Variable::real("Diagnostic: |theta_2^|, the yaw weights' norm").output().unit(ONE),
        tol = Variable::real("Error tolerance of the internal step: the local error estimate of each state entry x_i within tol (1 + |x_i|) (1e-6: within 2e-5 m and 3 N.m of a converged run of the paper scenario)")
            .parameter(TOL).unit(ONE).min(1e-14).max(1.0),
    }
}

/// The largest internal step: one per communication step of the paper's 10 ms where the law
/// is smooth; the error control takes shorter ones where it is not (the start).
const H_MAX: f64 = 0.01;

/// The default error tolerance (see [`UuvController::advance`]).
const TOL: f64 = 1e-6;

/// The shortest internal step, as a fraction of h_max: a step this short is taken whatever its
/// error estimate, which bounds a communication step's work at 16 internal steps per h_max
/// (and [`SWITCH_RETRIES_PER_H_MAX`] more).
const H_MIN_FRACTION: f64 = 1.0 / 16.0;

/// The shortest step that [`UuvController::advance`] takes to a switch of the law, as a
/// fraction of h_max: closer than that, a switch is stepped across.
const H_SWITCH_FRACTION: f64 = 1e-3;

/// How many steps a communication step may take again to land on a switch of the law, per
/// h_max of its length (at least one h_max): beyond that, switches are stepped across under
/// the error control alone. A law that chatters (a switch crossed back and forth on every
/// step, as a very stiff filter gain makes it) would otherwise cost up to 1000 internal steps
/// per h_max; the scenarios never use this budget up.
const SWITCH_RETRIES_PER_H_MAX: f64 = 16.0;

fn gains(v: &Values) -> Gains {
    let g = |var: V| v.get(var.idx());
    Gains {
        alpha: g(V::alpha),
        l: Vector3::new(g(V::l1), g(V::l2), g(V::l3)),
        k: Vector3::new(g(V::k1), g(V::k2), g(V::k3)),
        k4: g(V::k4),
        k5: g(V::k5),
        k6: g(V::k6),
        k7: g(V::k7),
        k8: g(V::k8),
        k9: g(V::k9),
        k10: g(V::k10),
        gamma: g(V::gamma),
        t_f: g(V::t_f),
        v_min: g(V::v_min),
        r_max: g(V::r_max),
    }
}

/// The nominal model's parameters, in the order of [`NominalModel::from_table_order`].
const TABLE_1_VARS: [V; 11] = [V::m, V::I_z, V::X_udot, V::Y_vdot, V::N_rdot, V::X_u, V::X_uu, V::Y_v, V::Y_vv, V::N_r, V::N_rr];

fn nominal(v: &Values) -> NominalModel {
    NominalModel::from_table_order(TABLE_1_VARS.map(|var| v.get(var.idx())))
}

fn rbf(v: &Values) -> Result<Rbf, ModelError> {
    let c = [V::c_1, V::c_2, V::c_3, V::c_4, V::c_5].map(|var| v.get(var.idx()));
    let b = [V::b_1, V::b_2, V::b_3, V::b_4, V::b_5].map(|var| v.get(var.idx()));
    Rbf::new(SMatrix::from_fn(|i, _| c[i]), SVector::from(b)).map_err(|e| ModelError::Error(e.to_string()))
}

fn controller(v: &Values) -> Result<Controller, ModelError> {
    Controller::new(gains(v), nominal(v), rbf(v)?).map_err(|e| ModelError::Error(format!("UuvController parameters: {e}")))
}

fn inputs(v: &Values) -> Inputs {
    let g = |var: V| v.get(var.idx());
    Inputs {
        eta_r: Vector3::new(g(V::x_r), g(V::y_r), g(V::psi_r)),
        eta: Vector3::new(g(V::x), g(V::y), g(V::psi)),
        nu: Vector3::new(g(V::u), g(V::v), g(V::r)),
    }
}

/// The law's derivative of the state at one instant, and the inputs it was evaluated at.
#[derive(Clone, Copy, Debug)]
struct Rate {
    inputs: Inputs,
    /// x' (the weights' part zero with the RBF off).
    state_dot: StateVector,
    /// The guidance's eta_v': how far the target is extrapolated over a step from here.
    eta_v_dot: Vector3<f64>,
    /// [`Controller::switches`]: where the law's slope jumps.
    switches: [f64; 3],
}

impl Rate {
    /// Bit j set where switch j is positive.
    fn side(&self) -> u8 {
        self.switches.iter().enumerate().fold(0, |m, (j, s)| m | u8::from(*s > 0.0) << j)
    }
}

/// The same inputs to the bit (the law's result then is too).
fn same_inputs(a: &Inputs, b: &Inputs) -> bool {
    let bits = |i: &Inputs| [i.eta_r, i.eta, i.nu].map(|v| v.map(f64::to_bits));
    bits(a) == bits(b)
}

/// The controller and its ODE state, `x` in the layout of [`ControllerState::to_vector`]
/// (fixed-size, like everything the law uses: a step allocates nothing).
#[derive(Clone, Debug)]
pub struct UuvController {
    law: Controller,
    x: StateVector,
    rbf_on: bool,
    /// The rate at `x` that the last evaluation computed: the first stage of the next step if
    /// that starts from the same inputs (the master's read after it set them).
    first: Option<Rate>,
}

impl UuvController {
    /// The law at `x`, its result handed to `then` where it lies: an [`Output`] holds every
    /// signal of the law, and moving it into another `Result` copied half a kilobyte per
    /// evaluation (5 % of a paper run's time). Its error names the time.
    fn with_output<T>(&self, inp: &Inputs, x: &StateVector, t: f64, then: impl FnOnce(&Output) -> T) -> Result<T, ModelError> {
        match self.law.evaluate(inp, &ControllerState::from_vector(x), &RateSource::Estimated) {
            Ok(out) => Ok(then(&out)),
            Err(e) => Err(ModelError::Error(format!("at t = {t}: {e}"))),
        }
    }

    /// The rate of an evaluation; with the RBF off, the weights do not move.
    fn rate_of(&self, inputs: &Inputs, out: &Output) -> Rate {
        let mut state_dot = out.state_dot;
        if !self.rbf_on {
            state_dot.rows_mut(6, 2 * NEURONS).fill(0.0);
        }
        Rate { inputs: *inputs, state_dot, eta_v_dot: out.signals.guidance.eta_v_dot, switches: self.law.switches(out) }
    }

    fn rate(&self, inputs: &Inputs, x: &StateVector, t: f64) -> Result<Rate, ModelError> {
        #[cfg(test)]
        tests::EVALUATIONS.with(|n| n.set(n.get() + 1));
        self.with_output(inputs, x, t, |out| self.rate_of(inputs, out))
    }

    /// The state from `t` to `t + h` with the inputs `held` (the target extrapolated, see
    /// do_step), from the first stage `first` at `t`: classical RK4 (eq. (4)-(34) are the
    /// right-hand side) on internal steps of at most `h_max`, each step's error estimated by
    /// the embedded third-order solution that replaces RK4's last stage k4 = f(t + dt,
    /// x + dt k3) by the derivative at the new state, k5 = f(t + dt, x_new):
    /// err = dt/6 (k4 - k5). A step is accepted where |err_i| <= tol (1 + max(|x_i|, |x_new_i|))
    /// for every entry, and k5 is the next step's first stage. The next step is
    /// 0.9 (tol / err)^(1/4) times this one, within [0.2, 5] times it, [h_max / 16, h_max] and
    /// what is left of the communication step (in two equal steps where one would exceed it).
    ///
    /// The law is smooth but where the bound r_max on r_d and the regularisations below v_min
    /// switch ([`Controller::switches`]); there it is only continuous, which an error estimate
    /// of this kind does not see. So a step in which a switch changes sign (at any stage) is
    /// taken again up to the secant estimate of the crossing (down to h_max / 1000), and the
    /// next step starts there with the step size of before; at most
    /// [`SWITCH_RETRIES_PER_H_MAX`] such retakes per h_max of the communication step, so that
    /// the retakes cost at most 16 internal steps per h_max whatever the law does. Most communication steps take one
    /// internal step, four evaluations of the law; the start, where the switches are, takes
    /// short ones.
    #[allow(clippy::too_many_arguments)]
    fn advance(&self, first: &Rate, at: impl Fn(f64) -> Inputs, t: f64, h: f64, h_max: f64, tol: f64) -> Result<(StateVector, Rate), ModelError> {
        let (h_min, h_switch) = (h_max * H_MIN_FRACTION, h_max * H_SWITCH_FRACTION);
        // `done` of the communication step so far: the first step sees all of h as what remains.
        let (mut done, mut x, mut k1, mut dt) = (0.0, self.x, *first, h.min(h_max));
        let mut resume = None;
        let mut retries = (SWITCH_RETRIES_PER_H_MAX * (h / h_max).ceil().max(1.0)).min(u32::MAX as f64) as u32;
        loop {
            let remaining = h - done;
            let last = dt >= remaining;
            if last {
                dt = remaining;
            } else if dt > 0.5 * remaining {
                dt = 0.5 * remaining;
            }
            let (mid, next) = (t + (done + 0.5 * dt), if last { t + h } else { t + (done + dt) });
            let k2 = self.rate(&at(mid), &(x + k1.state_dot * (0.5 * dt)), mid)?;
            let k3 = self.rate(&at(mid), &(x + k2.state_dot * (0.5 * dt)), mid)?;
            let k4 = self.rate(&at(next), &(x + k3.state_dot * dt), next)?;
            let y = x + (k1.state_dot + k2.state_dot * 2.0 + k3.state_dot * 2.0 + k4.state_dot) * (dt / 6.0);
            let k5 = self.rate(&at(next), &y, next)?;
            let side = k1.side();
            let switched = [&k2, &k3, &k4, &k5].iter().fold(0, |m, k| m | (k.side() ^ side));
            if switched != 0 && dt > h_switch && retries > 0 {
                retries -= 1;
                // Up to the first switch that changed sign by the end (the secant of each), or
                // to the middle of the step where one changed at a stage only.
                let at_end = k5.side() ^ side;
                let mut frac: f64 = 1.0;
                for j in (0..3).filter(|j| at_end >> j & 1 == 1) {
                    let (a, b) = (k1.switches[j], k5.switches[j]);
                    frac = frac.min(a / (a - b));
                }
                let frac = if at_end == 0 { 0.5 } else { frac.clamp(1e-3, 1.0 - 1e-3) };
                resume.get_or_insert(dt);
                dt = (frac * dt).max(h_switch);
                continue;
            }
            let mut err: f64 = 0.0;
            for i in 0..y.len() {
                let scale = tol * (1.0 + x[i].abs().max(y[i].abs()));
                err = err.max((dt / 6.0 * (k4.state_dot[i] - k5.state_dot[i])).abs() / scale);
            }
            // 0.9 err^(-1/4): the step that would have met the tolerance, with a margin.
            let factor = 0.9 / err.sqrt().sqrt();
            if err <= 1.0 || dt <= h_min {
                (done, x, k1) = (done + dt, y, k5);
                if last {
                    return Ok((x, k1));
                }
                dt = resume.take().unwrap_or((dt * factor.clamp(0.2, 5.0)).clamp(h_min, h_max));
            } else {
                dt = (dt * factor.max(0.2)).max(h_min);
            }
        }
    }

    fn write_outputs(&mut self, values: &mut Values, t: f64) -> Result<(), ModelError> {
        let inp = inputs(values);
        let (first, set) = self.with_output(&inp, &self.x, t, |out| (self.rate_of(&inp, out), self.outputs(&inp, out)))?;
        self.first = Some(first);
        for (var, value) in set {
            values.set(var.idx(), value);
        }
        Ok(())
    }

    /// The outputs of an evaluation at the current state.
    fn outputs(&self, inp: &Inputs, out: &Output) -> [(V, f64); 20] {
        let s = &out.signals;
        let n = NEURONS;
        let norm = |from: usize| self.x.rows(from, n).norm();
        [
            (V::tau_u, out.tau_u),
            (V::tau_r, out.tau_r),
            (V::x_v, self.x[0]),
            (V::y_v, self.x[1]),
            (V::psi_v, s.course.psi_v()),
            (V::v_p, s.course.v_p),
            (V::x_e, s.errors.x_e),
            (V::y_e, s.errors.y_e),
            (V::psi_e, backstepping::psi_e(inp.eta[2], &s.course)),
            (V::u_e, s.u_e),
            (V::alpha_ve, s.alpha_ve),
            (V::r_e, s.r_e),
            (V::u_d, s.u_d),
            (V::r_d, s.r_d),
            (V::u_d_dot, s.u_d_dot),
            (V::r_d_dot, s.r_d_dot),
            (V::f_hat_1, s.f1_hat),
            (V::f_hat_2, s.f2_hat),
            (V::theta_1_norm, norm(6)),
            (V::theta_2_norm, norm(6 + n)),
        ]
    }
}

impl Model for UuvController {
    const MODEL_NAME: &'static str = "UuvController";
    const DESCRIPTION: &'static str = "The tracking controller of Xu, Wang, Zhang (2015): virtual guidance from the mother \
submarine's position and heading only, backstepping for the underactuated UUV, RBF compensation of model error and disturbance";
    const VERSION: &'static str = "1.0.0";
    const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 300.0, 0.01);
    const DOCUMENTATION_HTML: &'static str = include_str!("uuv_controller.html");
    const OUTPUTS_READ_LATER: bool = true;

    fn variables() -> &'static [Variable] {
        V::ALL
    }

    fn new() -> Self {
        UuvController { law: Controller::paper(), x: StateVector::zeros(), rbf_on: true, first: None }
    }

    /// The guidance starts on the target, eta_v(0) = eta_r(0) (or on the vehicle, by
    /// `guidance_start`), e~(0) = 0; zero weights; the r_d filter at the first r_d (the paper
    /// is silent; see docs/paper-reconstruction.md).
    fn initialize(&mut self, values: &mut Values, t0: f64) -> Result<(), ModelError> {
        self.law = controller(values)?;
        self.rbf_on = values.get_bool(V::rbf_on.idx());
        let inp = inputs(values);
        let eta_v0 = if values.get_int(V::guidance_start.idx()) == 1 { inp.eta } else { inp.eta_r };
        let start = self.law.initial_state(&eta_v0, &inp).map_err(|e| ModelError::Error(format!("initialisation: {e}")))?;
        self.x = start.to_vector();
        self.first = None;
        self.write_outputs(values, t0)
    }

    /// The error-controlled step's least (h_max / 16), so that the bound on one call's work
    /// holds where the law needs its shortest steps.
    fn internal_step(values: &Values) -> Option<(f64, &'static str)> {
        Some((values.get(V::h_max.idx()) * H_MIN_FRACTION, "h_max / 16"))
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        let held = inputs(values);
        let first = match self.first {
            Some(rate) if same_inputs(&rate.inputs, &held) => rate,
            _ => self.rate(&held, &self.x, t)?,
        };
        // The paper's guidance is driven by the continuous eta_r(t). Holding the sample over
        // the step delays it by h/2 on average and biases eta_v'' (so v_p', psi_v', u_d', r_d)
        // by about alpha U h; extrapolating with the guidance's own velocity removes that bias
        // without using the target's velocity (docs/uuv-controller.md).
        let eta_r_rate = if values.get_int(V::target_hold.idx()) == 1 { first.eta_v_dot } else { Vector3::zeros() };
        let at = |tau: f64| Inputs { eta_r: held.eta_r + eta_r_rate * (tau - t), ..held };
        let (h_max, tol) = (values.get(V::h_max.idx()), values.get(V::tol.idx()));
        let (x, last) = self.advance(&first, at, t, h, h_max, tol)?;
        if let Some(bad) = x.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::Error(format!("controller state entry {bad} became {} in the step from t = {t}", x[bad])));
        }
        self.x = x;
        self.first = Some(last);
        Ok(())
    }

    fn refresh_outputs(&mut self, values: &mut Values, t: f64) -> Result<(), ModelError> {
        self.write_outputs(values, t)
    }

    fn save(&self, out: &mut StateWriter) {
        out.f64s(self.x.as_slice());
    }

    fn load(&mut self, values: &Values, _t: Option<f64>, input: &mut StateReader) -> Result<(), String> {
        // A state saved before initialisation may hold parameters not yet checked: then the
        // law is rebuilt (and checked) when initialisation ends, as for a fresh instance.
        if let Ok(law) = controller(values) {
            self.law = law;
        }
        self.rbf_on = values.get_bool(V::rbf_on.idx());
        self.first = None;
        let mut x = StateVector::zeros();
        input.f64s_into(x.as_mut_slice())?;
        if !x.iter().all(|v| v.is_finite()) {
            return Err("the serialised UuvController state is not finite".into());
        }
        self.x = x;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    thread_local! {
        /// The evaluations of the law's right-hand side on this thread.
        pub static EVALUATIONS: Cell<u64> = const { Cell::new(0) };
    }

    /// A filter gain k_1 of 437,090 (the paper's is 5) makes the law chatter across its
    /// switches on every internal step: the retakes to a switch stay within their budget, so a
    /// communication step of 0.5 s at h_max = 2.27 ms costs at most 32 internal steps of five
    /// evaluations per h_max (it took 10^6 evaluations, two seconds, without the budget).
    #[test]
    fn a_chattering_law_costs_a_bounded_number_of_evaluations() {
        let mut v = Values::start(V::ALL);
        for (var, x) in [(V::k1, 437089.98), (V::k9, 0.00945), (V::k10, 0.0186), (V::I_z, 13.98), (V::X_udot, -82.64), (V::N_r, 122.26), (V::b_3, 13.93), (V::b_4, 86.87), (V::h_max, 0.0022661)] {
            v.set(var.idx(), x);
        }
        let mut m = UuvController::new();
        m.initialize(&mut v, 0.0).unwrap();
        m.do_step(&mut v, 0.0, 0.5).unwrap();
        for (var, x) in [(V::x_r, 0.342), (V::psi_r, -3.381), (V::u, -7.111), (V::v, 4.710), (V::r, 0.0)] {
            v.set(var.idx(), x);
        }
        EVALUATIONS.with(|n| n.set(0));
        let result = m.do_step(&mut v, 0.5, 0.5);
        let evaluations = EVALUATIONS.with(Cell::get);
        let per_h_max = (0.5f64 / 0.0022661).ceil();
        assert!(evaluations as f64 <= 5.0 * 32.0 * per_h_max + 10.0, "{evaluations} evaluations, {result:?}");
    }
}
