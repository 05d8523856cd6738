//! The smooth shaping functions of the practical law: the saturation of the position error, the
//! smooth bound, the integral's weights and the conditional integration.

use nalgebra::{Matrix2, Vector2};

/// sigma(e) = e / sqrt(1 + |e|^2 / e_0^2) and its Jacobian.
pub(super) fn saturation(e: &Vector2<f64>, e_0: f64) -> (Vector2<f64>, Matrix2<f64>) {
    let n = 1.0 + e.norm_squared() / (e_0 * e_0);
    let s = n.sqrt();
    (e / s, Matrix2::identity() / s - e * e.transpose() / (e_0 * e_0 * n * s))
}

/// x bounded by x_max, smoothly: x itself for |x| <= 0.8 x_max, then a tanh that meets it with
/// the same slope and tends to x_max; (the value, its slope).
pub(super) fn smooth_bound(x: f64, x_max: f64) -> (f64, f64) {
    let a = 0.8 * x_max;
    if x.abs() <= a {
        return (x, 1.0);
    }
    let w = x_max - a;
    let t = ((x.abs() - a) / w).tanh();
    (x.signum() * (a + w * t), 1.0 - t * t)
}

/// The weight lambda(|e|) of zeta' = lambda e: 1 for |e| <= e_0 / 2, 0 for |e| >= e_0, and the
/// smoothstep 1 - 3 s^2 + 2 s^3 (s = 2 |e| / e_0 - 1) between, so that the integral comes in
/// with a continuous rate (and w', which carries -k_i zeta', stays continuous).
pub(super) fn integral_weight(e_norm: f64, e_0: f64) -> f64 {
    let s = (2.0 * e_norm / e_0 - 1.0).clamp(0.0, 1.0);
    1.0 - s * s * (3.0 - 2.0 * s)
}

/// How much of zeta's rate lambda e is stopped at its bound: 1 where zeta is at the bound and e
/// points outwards, 0 inside 0.9 of the bound or where e points inwards, and smooth between (a
/// smoothstep in |zeta| / bound from 0.9 to 1 times one in the cosine of the angle between zeta
/// and e from 0 to 0.2), so that no ulp of zeta or e switches zeta' (and with it w').
pub(super) fn outward_stop(zeta: &Vector2<f64>, e: &Vector2<f64>, bound: f64) -> f64 {
    let smoothstep = |x: f64| {
        let x = x.clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    };
    let (nz, ne) = (zeta.norm(), e.norm());
    if !(bound > 0.0) {
        return if zeta.dot(e) > 0.0 { 1.0 } else { 0.0 };
    }
    if nz == 0.0 || ne == 0.0 {
        return 0.0;
    }
    smoothstep((nz / bound - 0.9) / 0.1) * smoothstep(zeta.dot(e) / (nz * ne) / 0.2)
}

/// The integrator rate `rate`, or 0 where the actuator is at its limit and the rate would
/// push the force further into it (conditional integration).
pub(super) fn anti_windup(rate: f64, raw: f64, limit: f64) -> f64 {
    if raw.abs() > limit && rate * raw > 0.0 {
        0.0
    } else {
        rate
    }
}
