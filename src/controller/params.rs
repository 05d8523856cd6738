//! The controller's gains (the paper's simulation section) and its nominal model (Table 1).
//! See docs/paper-reconstruction.md for where each gain enters and for the reading of Table 1.

use nalgebra::Vector3;

/// Every gain of the controller. [`Gains::default`] is the paper's simulation section, plus
/// three implementation parameters the paper does not have (`t_f`, `v_min`, `r_max`).
#[derive(Clone, Debug, PartialEq)]
pub struct Gains {
    /// alpha: the guidance feedback gain, alpha = diag[alpha] in eq. (6)-(7).
    pub alpha: f64,
    /// l_1, l_2, l_3: the saturation levels of beta_1(e~), eq. (5)-(6).
    pub l: Vector3<f64>,
    /// k_1, k_2, k_3: the filter gain K = diag[k_i] of eq. (5), and also the saturation levels
    /// of beta_2(e~) in eq. (6) (the paper uses the same k_i for both).
    pub k: Vector3<f64>,
    /// k_4: surge kinematic gain in u_d, eq. (18).
    pub k4: f64,
    /// k_5: sway kinematic gain in alpha_vd, eq. (18).
    pub k5: f64,
    /// k_6: surge damping of u_e in tau_u, eq. (23)/(34).
    pub k6: f64,
    /// k_7: gain on alpha_ve in r_d, eq. (26).
    pub k7: f64,
    /// k_8: yaw damping of r_e in tau_r, eq. (31)/(34).
    pub k8: f64,
    /// k_9: sigma-modification (leakage) of the surge weights theta_1, eq. (34).
    pub k9: f64,
    /// k_10: sigma-modification (leakage) of the yaw weights theta_2, eq. (34).
    pub k10: f64,
    /// gamma: the adaptation gain of both weight vectors, eq. (34)-(35).
    pub gamma: f64,
    /// Not in the paper: time constant (s) of the first-order filter whose state z gives
    /// r_d' = (r_d - z) / t_f (see `RateSource::Estimated`).
    pub t_f: f64,
    /// Not in the paper: the speed (m/s) below which 1/v_p, 1/v_p^2 and 1/(v_p cos psi_e) are
    /// regularised so that r_d stays finite (eq. (26) is singular at v_p cos psi_e = 0).
    pub v_min: f64,
    /// Not in the paper: the bound (rad/s) on the commanded yaw rate, |r_d| <= r_max. Inactive
    /// while tracking (|r_d| < 0.13 rad/s after the first 10 s of the paper's scenario); it
    /// tames the start, where the virtual point is at rest and eq. (26) asks for tens of rad/s.
    /// 0.5 rad/s is the range of the paper's Figure 6; `f64::INFINITY` gives the literal eq. (26).
    pub r_max: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            alpha: 0.01,
            l: Vector3::new(3.0, 3.0, 0.5),
            k: Vector3::new(5.0, 10.0, 0.5),
            k4: 0.1,
            k5: 0.1,
            k6: 300.0,
            k7: 4.0,
            k8: 200.0,
            k9: 0.02,
            k10: 0.1,
            gamma: 50.0,
            t_f: 0.05,
            v_min: 0.1,
            r_max: 0.5,
        }
    }
}

impl Gains {
    /// Every gain finite and positive (the Lyapunov arguments need all of them > 0); r_max
    /// positive and possibly infinite.
    pub fn is_valid(&self) -> bool {
        let scalars = [
            self.alpha, self.k4, self.k5, self.k6, self.k7, self.k8, self.k9, self.k10, self.gamma, self.t_f,
            self.v_min,
        ];
        scalars.iter().chain(self.l.iter()).chain(self.k.iter()).all(|g| g.is_finite() && *g > 0.0) && self.r_max > 0.0
    }
}

/// The model the controller believes in (the "nominal model" m_ii^0, d_ii^0 of eq. (33)-(34)).
///
/// Fields follow Table 1's symbols. Added masses are in the SNAME sign convention (negative),
/// so that the paper's m11 = m - X_udot holds literally; the damping coefficients are the
/// positive magnitudes of the paper's d11 = X_u + X_u|u| |u|.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NominalModel {
    pub m: f64,
    pub i_z: f64,
    pub x_udot: f64,
    pub y_vdot: f64,
    pub n_rdot: f64,
    pub x_u: f64,
    pub x_uu: f64,
    pub y_v: f64,
    pub y_vv: f64,
    pub n_r: f64,
    pub n_rr: f64,
}

impl NominalModel {
    /// Table 1 read with its minus signs restored: the PDF text prints "230, 280, 230" where
    /// the extraction turned "-" into "2" (as in "2100 to 300 N m" for -100 to 300), so
    /// X_udot = -30, Y_vdot = -80, N_rdot = -30: m11 = 215 kg, m22 = 265 kg, m33 = 80 kg m^2.
    /// This is the reading of the plant model (src/models/uuv_plant) too.
    pub const TABLE_1: NominalModel = NominalModel {
        m: 185.0,
        i_z: 50.0,
        x_udot: -30.0,
        y_vdot: -80.0,
        n_rdot: -30.0,
        x_u: 70.0,
        x_uu: 100.0,
        y_v: 100.0,
        y_vv: 200.0,
        n_r: 50.0,
        n_rr: 100.0,
    };

    /// The other reading of Table 1: the printed 230, 280, 230 as magnitudes of negative SNAME
    /// derivatives, m11 = 415 kg, m22 = 465 kg, m33 = 280 kg m^2 (added mass larger than the
    /// vehicle's own mass in surge, which is implausible for a torpedo-like UUV).
    pub const TABLE_1_PRINTED_MAGNITUDES: NominalModel =
        NominalModel { x_udot: -230.0, y_vdot: -280.0, n_rdot: -230.0, ..NominalModel::TABLE_1 };

    /// m11 = m - X_udot, eq. (1).
    pub fn m11(&self) -> f64 {
        self.m - self.x_udot
    }

    /// m22 = m - Y_vdot, eq. (1).
    pub fn m22(&self) -> f64 {
        self.m - self.y_vdot
    }

    /// m33 = I_z - N_rdot, eq. (1).
    pub fn m33(&self) -> f64 {
        self.i_z - self.n_rdot
    }

    /// d11 = X_u + X_u|u| |u|, eq. (1).
    pub fn d11(&self, u: f64) -> f64 {
        self.x_u + self.x_uu * u.abs()
    }

    /// d22 = Y_v + Y_v|v| |v|, eq. (1).
    pub fn d22(&self, v: f64) -> f64 {
        self.y_v + self.y_vv * v.abs()
    }

    /// d33 = N_r + N_r|r| |r|, eq. (1).
    pub fn d33(&self, r: f64) -> f64 {
        self.n_r + self.n_rr * r.abs()
    }

    /// The sway acceleration of eq. (2) without disturbance: v' = (-m11 u r - d22 v) / m22.
    /// Sway is unactuated, so this needs no control input: it is what alpha_vd' is built from.
    pub fn sway_acceleration(&self, nu: &Vector3<f64>) -> f64 {
        let (u, v, r) = (nu[0], nu[1], nu[2]);
        (-self.m11() * u * r - self.d22(v) * v) / self.m22()
    }

    /// All masses positive and all damping coefficients non-negative.
    pub fn is_valid(&self) -> bool {
        let all = [
            self.m,
            self.i_z,
            self.x_udot,
            self.y_vdot,
            self.n_rdot,
            self.x_u,
            self.x_uu,
            self.y_v,
            self.y_vv,
            self.n_r,
            self.n_rr,
        ];
        all.iter().all(|p| p.is_finite())
            && self.m11() > 0.0
            && self.m22() > 0.0
            && self.m33() > 0.0
            && [self.x_u, self.x_uu, self.y_v, self.y_vv, self.n_r, self.n_rr].iter().all(|d| *d >= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_simulation_section() {
        let g = Gains::default();
        assert_eq!((g.alpha, g.l, g.k), (0.01, Vector3::new(3.0, 3.0, 0.5), Vector3::new(5.0, 10.0, 0.5)));
        assert_eq!((g.k4, g.k5, g.k6, g.k7, g.k8), (0.1, 0.1, 300.0, 4.0, 200.0));
        assert_eq!((g.k9, g.k10, g.gamma), (0.02, 0.1, 50.0));
        assert!(g.is_valid());
        assert!(!Gains { k7: 0.0, ..Gains::default() }.is_valid());
        assert!(!Gains { t_f: f64::NAN, ..Gains::default() }.is_valid());
        assert!(Gains { r_max: f64::INFINITY, ..Gains::default() }.is_valid());
        assert!(!Gains { r_max: f64::NAN, ..Gains::default() }.is_valid());
    }

    #[test]
    fn both_readings_of_table_1() {
        let a = NominalModel::TABLE_1;
        assert_eq!((a.m11(), a.m22(), a.m33()), (215.0, 265.0, 80.0));
        let b = NominalModel::TABLE_1_PRINTED_MAGNITUDES;
        assert_eq!((b.m11(), b.m22(), b.m33()), (415.0, 465.0, 280.0));
        assert_eq!((a.d11(-2.0), a.d22(0.5), a.d33(-0.1)), (270.0, 200.0, 60.0));
        assert!(a.is_valid() && b.is_valid());
        assert!(!NominalModel { x_udot: 200.0, ..a }.is_valid());
    }

    #[test]
    fn sway_acceleration_is_the_second_row_of_eq_2() {
        let p = NominalModel::TABLE_1;
        let nu = Vector3::new(1.5, -0.2, 0.3);
        let want = (-215.0 * 1.5 * 0.3 - (100.0 + 200.0 * 0.2) * -0.2) / 265.0;
        assert!((p.sway_acceleration(&nu) - want).abs() < 1e-15);
    }
}
