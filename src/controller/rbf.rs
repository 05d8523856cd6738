//! The RBF compensation of eq. (33)-(35): Gaussian basis (Definition 1), outputs
//! f_i^ = theta_i^T phi(xi) and the sigma-modified adaptation law of eq. (34).

use nalgebra::{DMatrix, DVector, Vector4};

use super::ControlError;

/// The network's input, eq. (34): xi = [x_e, u_e, alpha_ve, r_e].
pub fn network_input(x_e: f64, u_e: f64, alpha_ve: f64, r_e: f64) -> Vector4<f64> {
    Vector4::new(x_e, u_e, alpha_ve, r_e)
}

/// A Gaussian RBF layer: one centre (a row of `centres`, in R^4) and one width per neuron.
#[derive(Clone, Debug, PartialEq)]
pub struct Rbf {
    centres: DMatrix<f64>,
    widths: DVector<f64>,
}

impl Rbf {
    /// The paper's network: five neurons, every centre c_i = [1, 1, 1, 1], every width b_i = 10.
    /// All five neurons are the same function, so this is one Gaussian in effect (see the docs).
    pub fn paper() -> Self {
        Rbf { centres: DMatrix::from_element(5, 4, 1.0), widths: DVector::from_element(5, 10.0) }
    }

    /// A network with the given centres (n x 4, one row per neuron) and widths (n, all > 0).
    pub fn new(centres: DMatrix<f64>, widths: DVector<f64>) -> Result<Self, ControlError> {
        let n = widths.len();
        if n == 0 || centres.nrows() != n || centres.ncols() != 4 {
            return Err(ControlError::Rbf(format!(
                "centres must be n x 4 and widths n long with n >= 1; got {}x{} and {}",
                centres.nrows(),
                centres.ncols(),
                n
            )));
        }
        if !centres.iter().all(|c| c.is_finite()) || !widths.iter().all(|b| b.is_finite() && *b > 0.0) {
            return Err(ControlError::Rbf("centres must be finite and widths finite and positive".into()));
        }
        Ok(Rbf { centres, widths })
    }

    /// The number of neurons n (the length of each weight vector).
    pub fn neurons(&self) -> usize {
        self.widths.len()
    }

    /// Definition 1 / the simulation section: phi_i(xi) = exp(-||xi - c_i||^2 / b_i^2).
    pub fn basis(&self, xi: &Vector4<f64>) -> DVector<f64> {
        DVector::from_fn(self.neurons(), |i, _| {
            let d2: f64 = (0..4).map(|j| (xi[j] - self.centres[(i, j)]).powi(2)).sum();
            (-d2 / (self.widths[i] * self.widths[i])).exp()
        })
    }
}

/// f_i^(xi, theta_i) = theta_i^T phi(xi), eq. (34).
pub fn output(theta: &DVector<f64>, phi: &DVector<f64>) -> f64 {
    theta.dot(phi)
}

/// The adaptation law of eq. (34): theta_i^' = -gamma (s_i phi(xi) + k theta_i^), with
/// (s_1, k) = (u_e, k9) for the surge network and (s_2, k) = (r_e, k10) for the yaw network.
/// The sign goes with the "+ f^" of eq. (34)'s control law (see the docs).
pub fn weight_rate(gamma: f64, k: f64, s: f64, phi: &DVector<f64>, theta: &DVector<f64>) -> DVector<f64> {
    -(phi * s + theta * k) * gamma
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_one_at_the_centre_and_gaussian_elsewhere() {
        let rbf = Rbf::new(
            DMatrix::from_row_slice(2, 4, &[0.0, 0.0, 0.0, 0.0, 1.0, -2.0, 0.5, 3.0]),
            DVector::from_vec(vec![2.0, 0.5]),
        )
        .unwrap();
        let phi = rbf.basis(&Vector4::new(1.0, -2.0, 0.5, 3.0));
        assert_eq!(phi[1], 1.0);
        assert!((phi[0] - (-(1.0 + 4.0 + 0.25 + 9.0) / 4.0_f64).exp()).abs() < 1e-15);
        let phi = rbf.basis(&Vector4::zeros());
        assert_eq!(phi[0], 1.0);
        assert!((phi[1] - (-14.25_f64 / 0.25).exp()).abs() < 1e-30);
    }

    #[test]
    fn papers_network_is_five_copies_of_one_gaussian() {
        let rbf = Rbf::paper();
        assert_eq!(rbf.neurons(), 5);
        assert_eq!(rbf.basis(&Vector4::new(1.0, 1.0, 1.0, 1.0)), DVector::from_element(5, 1.0));
        // At zero error every neuron is exp(-4 / 100) = 0.9608.
        let phi = rbf.basis(&Vector4::zeros());
        assert!(phi.iter().all(|p| (p - (-0.04_f64).exp()).abs() < 1e-15));
        let phi = rbf.basis(&network_input(20.0, -3.0, 0.2, 0.5));
        let want = (-(19.0_f64.powi(2) + 16.0 + 0.64 + 0.25) / 100.0).exp();
        assert!(phi.iter().all(|p| (p - want).abs() < 1e-15));
    }

    #[test]
    fn adaptation_law_on_a_simple_input() {
        let phi = DVector::from_vec(vec![1.0, 0.5, 0.0]);
        let theta = DVector::from_vec(vec![2.0, -1.0, 4.0]);
        let rate = weight_rate(50.0, 0.02, 0.3, &phi, &theta);
        // -gamma (s phi + k theta) = -50 ([0.3, 0.15, 0] + [0.04, -0.02, 0.08]).
        let want = DVector::from_vec(vec![-17.0, -6.5, -4.0]);
        assert!((rate - want).norm() < 1e-12);
        assert_eq!(output(&theta, &phi), 1.5);
    }

    #[test]
    fn identical_neurons_adapt_as_one_with_n_times_the_gain() {
        // S = sum_j theta_j obeys S' = -gamma (n s phi_0 + k S): one neuron, gain n gamma.
        let rbf = Rbf::paper();
        let xi = network_input(2.0, 0.1, -0.3, 0.05);
        let phi = rbf.basis(&xi);
        let theta = DVector::from_vec(vec![0.1, -0.2, 0.3, 0.0, 0.5]);
        let (gamma, k, s) = (50.0, 0.02, 0.1);
        let sum_rate = weight_rate(gamma, k, s, &phi, &theta).sum();
        assert!((sum_rate + gamma * (5.0 * s * phi[0] + k * theta.sum())).abs() < 1e-12);
        assert!((output(&theta, &phi) - phi[0] * theta.sum()).abs() < 1e-15);
    }

    #[test]
    fn bad_shapes_and_widths_are_errors() {
        assert!(Rbf::new(DMatrix::zeros(2, 3), DVector::from_element(2, 1.0)).is_err());
        assert!(Rbf::new(DMatrix::zeros(2, 4), DVector::from_element(3, 1.0)).is_err());
        assert!(Rbf::new(DMatrix::zeros(0, 4), DVector::zeros(0)).is_err());
        assert!(Rbf::new(DMatrix::zeros(1, 4), DVector::from_element(1, 0.0)).is_err());
        assert!(Rbf::new(DMatrix::from_element(1, 4, f64::NAN), DVector::from_element(1, 1.0)).is_err());
    }
}
