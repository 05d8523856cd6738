//! Guidance, navigation and control helpers shared by the models (names after Fossen's MSS).

use std::f64::consts::PI;

/// Smallest signed angle: maps an angle to [-pi, pi).
pub fn ssa(angle: f64) -> f64 {
    (angle + PI).rem_euclid(2.0 * PI) - PI
}

/// The branch of `atan2(y, x) + 2 pi k` nearest to `previous`, as (angle, k): an angle that
/// stays continuous through ±pi. The result depends only on the new direction and the branch
/// index, not on the path of earlier rounding, so it does not depend on how time was split.
pub fn unwrap_towards(y: f64, x: f64, previous: f64) -> (f64, i64) {
    let a = y.atan2(x);
    let k = ((previous - a) / (2.0 * PI)).round() as i64;
    (a + 2.0 * PI * k as f64, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ssa_wraps_into_half_open_interval() {
        assert_eq!(ssa(0.0), 0.0);
        assert!((ssa(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((ssa(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-15);
        assert_eq!(ssa(PI), -PI);
        for i in -100..100 {
            let a = i as f64 * 0.37;
            let w = ssa(a);
            assert!((-PI..PI).contains(&w));
            assert!(((a - w) / (2.0 * PI) - ((a - w) / (2.0 * PI)).round()).abs() < 1e-9);
        }
    }

    #[test]
    fn unwrap_crosses_pi_without_a_jump() {
        let mut prev = 0.0;
        for i in 0..=400 {
            let th = i as f64 * 0.05; // 0 .. 20 rad, several turns
            let (a, _) = unwrap_towards(th.sin(), th.cos(), prev);
            assert!((a - th).abs() < 1e-12, "at {th}: {a}");
            prev = a;
        }
    }
}
