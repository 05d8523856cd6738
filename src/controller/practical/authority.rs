//! Not in the paper: what the practical law asks of the vehicle, bounded by what its yaw can
//! hold, and how hard it pursues an uncertain estimate.

use super::{Practical, PracticalState};

impl Practical {
    /// Not in the paper: lambda = s_0^2 / (s_0^2 + s_p^2) in (0, 1], the weight with which the
    /// law pursues its estimate: s_p^2 the variance of the estimate's position at its newest
    /// sample or fix ([`crate::controller::estimator::Estimator::position_variance`], [`crate::controller::bank::Bank::position_variance`]), s_0 =
    /// `sigma_pursuit`. 1 before the first fix. The law uses it low-passed (lambda_f, time
    /// constant [`super::PURSUIT_T`]): k_i lambda_f for the integral's gain, k_psi (1 + lambda_f) / 2
    /// for the heading's and lambda_f beta_f for the sideslip it compensates.
    pub fn pursuit(&self, state: &PracticalState) -> f64 {
        let g = &self.gains;
        let var = if g.fixes { state.bank.position_variance() } else { state.estimator.position_variance() };
        let s0 = g.sigma_pursuit * g.sigma_pursuit;
        match var {
            Some(v) if v.is_finite() && v >= 0.0 => s0 / (s0 + v),
            _ => 1.0,
        }
    }

    /// Not in the paper: the yaw authority. The yaw equation (2) carries the sway-yaw (Munk)
    /// moment (m11 - m22) u v, which turns the vehicle further into its sideslip where
    /// m22 > m11 (Table 1: 50 kg, the bare hull directionally unstable): the law cancels it
    /// through tau_r, and where it outgrows tau_r_max the yaw departs (r runs against r_d with
    /// tau_r at its limit). With B = yaw_margin tau_r_max and dm = m22 - m11 of the nominal
    /// model, the law keeps |dm u v| <= B by bounding what drives it:
    ///
    /// - the surge speed at the measured sideslip: u_auth = B / (dm |v|);
    /// - the yaw rate at the measured speed, through the steady sideslip of a turn at r
    ///   (eq. (2) with v' = 0: d22(v_ss) v_ss = m11 |u| r): the sideslip may reach
    ///   v_max = B / (dm |u|), so r_auth = d22(v_max) v_max / (m11 |u|).
    ///
    /// (u_auth, r_auth); both infinite where dm <= 0 (the moment stabilises) or where the
    /// nominal model has no sway damping to hold a sideslip with.
    pub fn yaw_authority(&self, u: f64, v: f64) -> (f64, f64) {
        let (g, p) = (&self.gains, &self.model);
        let dm = p.m22() - p.m11();
        if !(dm > 0.0) {
            return (f64::INFINITY, f64::INFINITY);
        }
        let budget = g.yaw_margin * g.tau_r_max;
        let u_auth = budget / (dm * v.abs().max(1e-9));
        let speed = u.abs().max(g.u_min);
        let v_max = budget / (dm * speed);
        let d22 = p.d22(v_max);
        let r_auth = if d22 > 0.0 { d22 * v_max / (p.m11() * speed) } else { f64::INFINITY };
        (u_auth, r_auth)
    }
}
