//! The vehicle's hydrodynamic parameters (Table 1 of the paper), shared by the plant model
//! (the "actual" vehicle) and the controller (its "nominal model" m_ii^0, d_ii^0, eq. (33)).
//! One struct, so that the two can only differ by the values a scenario gives them.

use nalgebra::{Matrix3, Vector3};

/// The hydrodynamic parameters of Table 1, in the SNAME sign convention: the added-mass
/// derivatives are negative (X_udot = -30 kg makes m11 = m - X_udot = 215 kg), the damping
/// coefficients are the positive magnitudes that eq. (2)'s d11, d22, d33 are built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hydrodynamics {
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

impl Hydrodynamics {
    /// The eleven coefficients in Table 1's order: m, I_z, X_udot, Y_vdot, N_rdot, X_u, X_u|u|,
    /// Y_v, Y_v|v|, N_r, N_r|r| (the order in which the FMUs declare them).
    pub fn from_table_order(p: [f64; 11]) -> Self {
        let [m, i_z, x_udot, y_vdot, n_rdot, x_u, x_uu, y_v, y_vv, n_r, n_rr] = p;
        Hydrodynamics { m, i_z, x_udot, y_vdot, n_rdot, x_u, x_uu, y_v, y_vv, n_r, n_rr }
    }

    /// Table 1 as this project reads it (see docs/uuv-plant.md for the added-mass signs).
    pub const TABLE_1: Hydrodynamics = Hydrodynamics {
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

    /// Every mass, inertia, added mass and damping coefficient times `k` (the paper's actual
    /// plant is the nominal one with every parameter 10 % larger, k = 1.1).
    pub fn scaled(&self, k: f64) -> Hydrodynamics {
        Hydrodynamics {
            m: k * self.m,
            i_z: k * self.i_z,
            x_udot: k * self.x_udot,
            y_vdot: k * self.y_vdot,
            n_rdot: k * self.n_rdot,
            x_u: k * self.x_u,
            x_uu: k * self.x_uu,
            y_v: k * self.y_v,
            y_vv: k * self.y_vv,
            n_r: k * self.n_r,
            n_rr: k * self.n_rr,
        }
    }

    /// The diagonal of M: [m11, m22, m33].
    pub fn m_diag(&self) -> Vector3<f64> {
        Vector3::new(self.m11(), self.m22(), self.m33())
    }

    /// M = diag(m11, m22, m33).
    pub fn m_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.m_diag())
    }

    /// C(nu), skew-symmetric, so that nu^T C(nu) nu = 0.
    pub fn c_matrix(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let m = self.m_diag();
        let (u, v) = (nu[0], nu[1]);
        Matrix3::new(0.0, 0.0, -m[1] * v, 0.0, 0.0, m[0] * u, m[1] * v, -m[0] * u, 0.0)
    }

    /// D(nu) = diag(d11(u), d22(v), d33(r)).
    pub fn d_matrix(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(self.d11(nu[0]), self.d22(nu[1]), self.d33(nu[2])))
    }

    /// The kinetic energy 1/2 nu^T M nu (rigid body plus added mass).
    pub fn kinetic_energy(&self, nu: &Vector3<f64>) -> f64 {
        0.5 * nu.dot(&(self.m_matrix() * nu))
    }

    /// The other reading of Table 1: the printed 230, 280, 230 as magnitudes of negative SNAME
    /// derivatives, m11 = 415 kg, m22 = 465 kg, m33 = 280 kg m^2 (added mass larger than the
    /// vehicle's own mass in surge, which is implausible for a torpedo-like UUV).
    pub const TABLE_1_PRINTED_MAGNITUDES: Hydrodynamics =
        Hydrodynamics { x_udot: -230.0, y_vdot: -280.0, n_rdot: -230.0, ..Hydrodynamics::TABLE_1 };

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
    fn both_readings_of_table_1() {
        let a = Hydrodynamics::TABLE_1;
        assert_eq!((a.m11(), a.m22(), a.m33()), (215.0, 265.0, 80.0));
        let b = Hydrodynamics::TABLE_1_PRINTED_MAGNITUDES;
        assert_eq!((b.m11(), b.m22(), b.m33()), (415.0, 465.0, 280.0));
        assert_eq!((a.d11(-2.0), a.d22(0.5), a.d33(-0.1)), (270.0, 200.0, 60.0));
        assert!(a.is_valid() && b.is_valid());
        assert!(!Hydrodynamics { x_udot: 200.0, ..a }.is_valid());
    }

        #[test]
    fn sway_acceleration_is_the_second_row_of_eq_2() {
        let p = Hydrodynamics::TABLE_1;
        let nu = Vector3::new(1.5, -0.2, 0.3);
        let want = (-215.0 * 1.5 * 0.3 - (100.0 + 200.0 * 0.2) * -0.2) / 265.0;
        assert!((p.sway_acceleration(&nu) - want).abs() < 1e-15);
    }

    #[test]
    fn scaled_multiplies_every_coefficient() {
        let p = Hydrodynamics::TABLE_1.scaled(1.1);
        assert!((p.m11() - 1.1 * 215.0).abs() < 1e-12 && (p.d33(0.0) - 55.0).abs() < 1e-12);
    }
}
