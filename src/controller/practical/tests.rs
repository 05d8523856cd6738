use super::*;

#[test]
fn saturation_jacobian_matches_finite_differences() {
    let e = Vector2::new(1.7, -3.1);
    let (_, j) = saturation(&e, 2.4);
    let h = 1e-6;
    for k in 0..2 {
        let mut d = Vector2::zeros();
        d[k] = h;
        let fd = (saturation(&(e + d), 2.4).0 - saturation(&(e - d), 2.4).0) / (2.0 * h);
        assert!((fd - j.column(k)).norm() < 1e-8);
    }
    // Bounded by e_0, and the identity near zero.
    assert!(saturation(&Vector2::new(1e6, 0.0), 2.4).0.norm() < 2.4);
    assert!((saturation(&Vector2::new(1e-4, 0.0), 2.4).0[0] - 1e-4).abs() < 1e-12);
}

#[test]
fn anti_windup_stops_only_the_push_into_the_limit() {
    assert_eq!(anti_windup(5.0, 9000.0, 8000.0), 0.0);
    assert_eq!(anti_windup(-5.0, 9000.0, 8000.0), -5.0);
    assert_eq!(anti_windup(5.0, 7000.0, 8000.0), 5.0);
    assert_eq!(anti_windup(-5.0, -9000.0, 8000.0), 0.0);
}

#[test]
fn on_the_target_at_its_velocity_the_law_asks_for_the_steady_forces() {
    // Vehicle on a target that moves north at 2 m/s, heading north, no sway: e = 0, w = v_t,
    // psi_d = 0, u_d = 2; tau_u is the nominal drag, tau_r zero.
    let c = Practical::new(PracticalGains::default(), NominalModel::TABLE_1).unwrap();
    let mut state = PracticalState::START;
    let tune = &c.gains.estimator;
    for k in 0..200 {
        let t = 0.01 * k as f64;
        state.estimator = state.estimator.with_fix(tune, t, Vector2::new(2.0 * t, 0.0), 1e-8);
    }
    let t = 1.99;
    let sample = Sample { z: Vector2::new(2.0 * t, 0.0), t_fix: t, eta: Vector3::new(2.0 * t, 0.0, 0.0), nu: Vector3::new(2.0, 0.0, 0.0) };
    let out = c.evaluate(&sample, &state, t).unwrap();
    let p = NominalModel::TABLE_1;
    assert!(out.signals.e.norm() < 1e-6, "{}", out.signals.e);
    assert!((out.signals.u_d - 2.0).abs() < 1e-5);
    assert!((out.tau_u - p.d11(2.0) * 2.0).abs() < 1e-2, "{}", out.tau_u);
    assert!(out.tau_r.abs() < 1e-2 && out.signals.psi_d.abs() < 1e-6);
}

/// A target on a straight line at constant velocity, its estimator converged on it.
fn converged(c: &Practical, v_t: Vector2<f64>, t_end: f64) -> PracticalState {
    let mut state = PracticalState::START;
    let tune = &c.gains.estimator;
    let mut t = t_end - 20.0;
    while t <= t_end + 1e-9 {
        state.estimator = state.estimator.with_fix(tune, t, v_t * t, 1e-10);
        t += 0.01;
    }
    state
}

#[test]
fn the_integrators_and_the_filter_advance_exactly_whatever_the_step() {
    // The vehicle at rest beside a target passing at constant velocity: e(t) is linear, so
    // zeta (advanced along e + e' s) must be the exact integral of e for any split of the
    // interval; beta_f and b_u, whose inputs change within the interval, nearly so.
    let c = Practical::new(PracticalGains::default(), NominalModel::TABLE_1).unwrap();
    let v_t = Vector2::new(0.5, 0.2);
    let t0 = 30.0;
    let start = converged(&c, v_t, t0);
    let p = v_t * t0 + Vector2::new(0.3, -0.4);
    let run = |h: f64, n: usize| {
        let mut state = start;
        for k in 0..n {
            let t = t0 + k as f64 * h;
            let sample = Sample { z: v_t * t, t_fix: -1.0, eta: Vector3::new(p[0], p[1], 0.3), nu: Vector3::zeros() };
            let out = c.evaluate(&sample, &state, t).unwrap();
            assert_eq!(out.signals.zeta_weight, 1.0);
            state = c.advance(&out, h);
        }
        state
    };
    let (a, b, fine) = (run(0.1, 20), run(0.01, 200), run(0.001, 2000));
    // The exact integral of e(t) = p - v_t t over [t0, t0 + 2].
    let exact = (p - v_t * t0) * 2.0 - v_t * 2.0;
    for s in [&a, &b, &fine] {
        assert!((s.zeta - exact).norm() < 1e-6, "{} vs {exact}", s.zeta);
    }
    assert!((a.beta_f - fine.beta_f).abs() < 1e-3 * fine.beta_f.abs().max(1e-6), "{} vs {}", a.beta_f, fine.beta_f);
    // The surge integrator integrates the held u_e: the same total over the two splits.
    assert!((a.b_u - fine.b_u).abs() < 0.02 * fine.b_u.abs().max(1.0), "{} vs {}", a.b_u, fine.b_u);
}

#[test]
fn the_sideslip_filter_is_the_exact_exponential() {
    let c = Practical::new(PracticalGains::default(), NominalModel::TABLE_1).unwrap();
    let state = converged(&c, Vector2::new(1.5, 0.0), 30.0);
    let sample = Sample { z: Vector2::new(45.0, 0.0), t_fix: -1.0, eta: Vector3::new(45.0, 0.0, 0.0), nu: Vector3::new(1.5, 0.3, 0.0) };
    let out = c.evaluate(&sample, &state, 30.0).unwrap();
    let beta = out.beta.unwrap();
    let once = c.advance(&out, 0.1).beta_f;
    // Ten steps of 0.01 with the same held input: the same value.
    let mut s = out;
    for _ in 0..10 {
        s.state = c.advance(&s, 0.01);
    }
    let t_beta = c.gains.t_beta;
    assert!((once - beta * (1.0 - (-0.1 / t_beta).exp())).abs() < 1e-15);
    assert!((s.state.beta_f - once).abs() < 1e-15, "{} vs {once}", s.state.beta_f);
}

#[test]
fn a_prediction_uses_no_sample_and_a_future_fix_is_refused() {
    let c = Practical::new(PracticalGains::default(), NominalModel::TABLE_1).unwrap();
    let state = converged(&c, Vector2::new(2.0, 0.0), 30.0);
    // At 30.1 s the held sample of 30.0 s is not a measurement: the predicted estimate
    // is the target's position at 30.1 s, the "measured" one is pulled back towards 60 m.
    let held = Sample { z: Vector2::new(60.0, 0.0), t_fix: -1.0, eta: Vector3::new(60.0, 1.0, 0.0), nu: Vector3::new(2.0, 0.0, 0.0) };
    let predicted = c.evaluate_predicted(&held, &state, 30.1).unwrap().signals.target.unwrap();
    let measured = c.evaluate(&held, &state, 30.1).unwrap().signals.target.unwrap();
    assert!((predicted.p[0] - 60.2).abs() < 1e-4, "{}", predicted.p[0]);
    assert!(measured.p[0] < predicted.p[0] - 1e-6, "{} vs {}", measured.p[0], predicted.p[0]);
    let f = Practical::new(PracticalGains { fixes: true, ..PracticalGains::default() }, NominalModel::TABLE_1).unwrap();
    let future = Sample { t_fix: 31.0, ..held };
    assert!(f.evaluate(&future, &state, 30.1).is_err());
    assert!(f.evaluate(&Sample { t_fix: 30.1, ..held }, &state, 30.1).is_ok());
}

#[test]
fn no_fix_no_force_and_bad_input_refused() {
    let c = Practical::new(PracticalGains::default(), NominalModel::TABLE_1).unwrap();
    let sample = Sample { z: Vector2::new(5.0, 5.0), t_fix: -1.0, eta: Vector3::zeros(), nu: Vector3::zeros() };
    // Samples: the first one starts the estimator.
    let out = c.evaluate(&sample, &PracticalState::START, 0.0).unwrap();
    assert!(out.signals.target.is_some());
    // Fixes: none yet (t_fix < 0), no target and no force; a fix measured at 0 starts it.
    let f = Practical::new(PracticalGains { fixes: true, ..PracticalGains::default() }, NominalModel::TABLE_1).unwrap();
    let out = f.evaluate(&sample, &PracticalState::START, 0.3).unwrap();
    assert!(out.signals.target.is_none() && out.tau_u == 0.0 && out.tau_r == 0.0);
    let fix = Sample { t_fix: 0.0, ..sample };
    assert!(f.evaluate(&fix, &PracticalState::START, 0.5).unwrap().signals.target.is_some());
    let bad = Sample { z: Vector2::new(f64::NAN, 0.0), ..sample };
    assert!(c.evaluate(&bad, &PracticalState::START, 0.0).is_err());
    assert!(Practical::new(PracticalGains { k_p: -1.0, ..PracticalGains::default() }, NominalModel::TABLE_1).is_err());
}

#[test]
fn the_integral_comes_in_and_the_yaw_rate_bound_acts_without_a_step() {
    // lambda(|e|): 1 inside e_0 / 2, 0 outside e_0, continuous with a continuous slope.
    let e_0 = 2.4;
    assert_eq!((integral_weight(1.0, e_0), integral_weight(2.4, e_0), integral_weight(9.0, e_0)), (1.0, 0.0, 0.0));
    let h = 1e-7;
    for x in [1.2, 1.5, 1.8, 2.1, 2.4] {
        let step = (integral_weight(x + h, e_0) - integral_weight(x - h, e_0)).abs();
        assert!(step < 1e-6, "lambda steps at |e| = {x}");
    }
    // The bound on r_d: the identity up to 0.8 r_max, never beyond r_max, slope continuous.
    let r_max = 0.15;
    assert_eq!(smooth_bound(0.1, r_max), (0.1, 1.0));
    for x in [0.11, 0.12, 0.13, 0.2, 1.0, -0.5] {
        let (y, slope) = smooth_bound(x, r_max);
        let fd = (smooth_bound(x + h, r_max).0 - smooth_bound(x - h, r_max).0) / (2.0 * h);
        assert!(y.abs() <= r_max && (fd - slope).abs() < 1e-6, "at {x}: {y}, {slope} vs {fd}");
    }
    assert!((smooth_bound(0.12 + 1e-12, r_max).1 - 1.0).abs() < 1e-9);
}

/// The law fed fixes of a target on a straight line at 2 m/s (sigma 0.5 m, 1 Hz, measured at
/// k s and delivered 0.5 s later), its state after `until` s of 10 ms steps.
fn on_fixes(c: &Practical, until: f64) -> (PracticalState, Sample) {
    let mut state = PracticalState::START;
    let mut sample = Sample { z: Vector2::zeros(), t_fix: -1.0, eta: Vector3::new(0.0, 1.0, 0.0), nu: Vector3::new(2.0, 0.0, 0.0) };
    let n = (until / 0.01).round() as usize;
    for i in 0..n {
        let t = i as f64 * 0.01;
        let newest = ((t - 0.5) + 1e-9).floor();
        if newest >= 0.0 && newest > sample.t_fix {
            let k = newest as u64;
            let noise = Vector2::new(((k * 7919) % 101) as f64 / 101.0 - 0.5, ((k * 104729) % 97) as f64 / 97.0 - 0.5);
            sample.z = Vector2::new(2.0 * newest, 0.0) + noise;
            sample.t_fix = newest;
        }
        sample.eta = Vector3::new(2.0 * t, 1.0, 0.0);
        let out = c.evaluate(&sample, &state, t).unwrap();
        state = c.advance(&out, 0.01);
    }
    (state, sample)
}

#[test]
fn with_fixes_the_reference_does_not_jump_where_the_estimate_does() {
    let c = Practical::new(PracticalGains { fixes: true, ..PracticalGains::default() }, NominalModel::TABLE_1).unwrap();
    let (state, mut sample) = on_fixes(&c, 40.0);
    // At 40.5 s the fix measured at 40 s arrives: the estimate jumps, the reference does not.
    let t = 40.5;
    let before = c.evaluate_predicted(&sample, &state, t).unwrap().signals;
    sample.z = Vector2::new(80.4, -0.3);
    sample.t_fix = 40.0;
    let after = c.evaluate(&sample, &state, t).unwrap().signals;
    let (e0, e1) = (before.estimate.unwrap(), after.estimate.unwrap());
    let (r0, r1) = (before.target.unwrap(), after.target.unwrap());
    assert!((e1.p - e0.p).norm() > 0.05, "the estimate moved by {}", (e1.p - e0.p).norm());
    assert!((r1.p - r0.p).norm() < 1e-9 && (r1.v - r0.v).norm() < 1e-9 && (r1.a - r0.a).norm() < 1e-9);
    assert!((after.tau_r_raw - before.tau_r_raw).abs() < 1e-6 && (after.tau_u_raw - before.tau_u_raw).abs() < 1e-6, "{} {} / {} {} / {} {}", before.tau_r_raw, after.tau_r_raw, before.tau_u_raw, after.tau_u_raw, before.u_d, after.u_d);
    // Between fixes the reference's velocity and acceleration are its derivatives.
    let out = c.evaluate(&sample, &state, t).unwrap();
    let next = c.advance(&out, 0.01);
    let at = |s: &PracticalState, t: f64| c.evaluate_predicted(&sample, s, t).unwrap().signals.target.unwrap();
    let h = 1e-4;
    let (m, p, mid) = (at(&next, 40.7 - h), at(&next, 40.7 + h), at(&next, 40.7));
    assert!(((p.p - m.p) / (2.0 * h) - mid.v).norm() < 1e-7 && ((p.v - m.v) / (2.0 * h) - mid.a).norm() < 1e-7);
    // The state round-trips through numbers.
    assert_eq!(PracticalState::from_array(&next.to_array()), next);
}

#[test]
fn the_yaw_authority_keeps_the_sway_yaw_moment_inside_its_share_of_tau_r_max() {
    // Table 1: dm = m22 - m11 = 50 kg. With tau_r_max 100 N m and yaw_margin 0.8 the moment
    // dm u v may take 80 N m.
    let gains = PracticalGains { tau_r_max: 100.0, ..PracticalGains::default() };
    let c = Practical::new(gains, NominalModel::TABLE_1).unwrap();
    let p = NominalModel::TABLE_1;
    let dm = p.m22() - p.m11();
    let budget = 0.8 * 100.0;
    for (u, v) in [(1.0, 0.2), (2.5, 0.6), (4.0, -1.5), (0.05, 0.0)] {
        let (u_auth, r_auth) = c.yaw_authority(u, v);
        assert!(dm * u_auth * f64::abs(v) <= budget * (1.0 + 1e-12), "u {u} v {v}: {u_auth}");
        // The steady sideslip of a turn at r_auth, d22(v) v = m11 |u| r, is the one whose moment
        // is the budget.
        let speed = f64::max(u.abs(), 0.2);
        let v_ss = budget / (dm * speed);
        assert!((p.d22(v_ss) * v_ss - p.m11() * speed * r_auth).abs() < 1e-9 * p.m11() * speed * r_auth.max(1.0));
    }
    // The larger the speed, the less the vehicle may turn; the moment stabilising (m22 <= m11)
    // or the margin large, nothing is bounded but by r_max.
    assert!(c.yaw_authority(3.0, 0.0).1 < c.yaw_authority(1.5, 0.0).1);
    let stable = NominalModel { y_vdot: -20.0, x_udot: -30.0, ..NominalModel::TABLE_1 };
    let c2 = Practical::new(PracticalGains::default(), stable).unwrap();
    assert_eq!(c2.yaw_authority(3.0, 1.0), (f64::INFINITY, f64::INFINITY));
}

#[test]
fn a_vehicle_in_a_sideslip_behind_the_target_is_not_asked_to_sprint_or_to_turn_beyond_its_authority() {
    // The target estimated at 2 m/s along x, the vehicle 20 m behind it
    // with 1.2 m/s of sideslip at 4 m/s: without the bounds u_d would be the target's speed plus
    // the whole catch-up of the kinematic loop, and r_d r_max.
    let gains = PracticalGains { tau_r_max: 100.0, r_max: 0.5, ..PracticalGains::default() };
    let c = Practical::new(gains, NominalModel::TABLE_1).unwrap();
    let v_t = Vector2::new(2.0, 0.0);
    let t = 60.0;
    let state = converged(&c, v_t, t);
    let sample = Sample { z: v_t * t, t_fix: t, eta: Vector3::new(2.0 * t - 20.0, 3.0, 0.6), nu: Vector3::new(4.0, 1.2, 0.0) };
    let out = c.evaluate(&sample, &state, t).unwrap();
    let (u_auth, r_auth) = c.yaw_authority(4.0, 1.2);
    let s = out.signals;
    assert!(s.u_d <= u_auth + 1e-9 && s.u_d <= 2.0 + c.gains.u_catch + 1e-9, "u_d {} u_auth {u_auth}", s.u_d);
    assert!(s.r_d.abs() <= r_auth + 1e-12 && r_auth < 0.5, "r_d {} r_auth {r_auth}", s.r_d);
    // And with the bounds off the same sample asks for both.
    let off = Practical::new(PracticalGains { yaw_margin: 1e9, u_catch: 1e9, ..c.gains.clone() }, NominalModel::TABLE_1).unwrap();
    let s_off = off.evaluate(&sample, &state, t).unwrap().signals;
    assert!(s_off.u_d > s.u_d + 0.1 && s_off.r_d.abs() > r_auth, "{} {}", s_off.u_d, s_off.r_d);
}

#[test]
fn the_law_pursues_a_clean_estimate_fully_and_a_noisy_one_less_hard() {
    // Samples at every point: the filter's position is known to millimetres, lambda is 1 to
    // a few parts in a thousand, and the law is the one tuned on the clean target.
    let c = Practical::new(PracticalGains::default(), NominalModel::TABLE_1).unwrap();
    let clean = converged(&c, Vector2::new(2.0, 0.0), 30.0);
    assert!(c.pursuit(&clean) > 0.99, "{}", c.pursuit(&clean));
    assert_eq!(c.pursuit(&PracticalState::START), 1.0);
    // Fixes of +-0.5 m at 1 Hz: the bank's position is known to decimetres, lambda well below 1,
    // and lower with noisier fixes.
    let fixes = |sigma: f64| {
        let mut g = PracticalGains { fixes: true, ..PracticalGains::default() };
        g.bank.fix_sigma = sigma;
        let c = Practical::new(g, NominalModel::TABLE_1).unwrap();
        let (state, _) = on_fixes(&c, 60.0);
        (c.pursuit(&state), state.bank.position_variance().unwrap())
    };
    let (l_1, var_1) = fixes(0.3);
    let (l_2, var_2) = fixes(1.0);
    assert!(var_1 > 1e-3 && var_2 > var_1, "{var_1} {var_2}");
    assert!(l_1 < 0.7 && l_2 < l_1, "{l_1} {l_2}");
    let s0 = 0.1f64 * 0.1;
    assert!((l_2 - s0 / (s0 + var_2)).abs() < 1e-12);
}

#[test]
fn the_integral_stops_at_its_bound_without_a_switch() {
    let e = Vector2::new(1.0, 0.0);
    // Inside 0.9 of the bound, or e pointing inwards: no stop; at the bound and outwards: all.
    assert_eq!(outward_stop(&Vector2::new(7.0, 0.0), &e, 8.0), 0.0);
    assert_eq!(outward_stop(&Vector2::new(-8.0, 0.0), &e, 8.0), 0.0);
    assert_eq!(outward_stop(&Vector2::new(8.0, 0.0), &e, 8.0), 1.0);
    // Continuous: an ulp of zeta or e moves it by next to nothing, across the old switch
    // (|zeta| = bound, zeta . e = 0) too.
    for zeta in [Vector2::new(8.0, 0.0), Vector2::new(0.0, 8.0), Vector2::new(7.6, 0.3)] {
        for de in [Vector2::new(1e-12, 0.0), Vector2::new(0.0, 1e-12)] {
            let a = outward_stop(&zeta, &Vector2::new(0.0, 1.0), 8.0);
            let b = outward_stop(&(zeta + de), &(Vector2::new(0.0, 1.0) + de), 8.0);
            assert!((a - b).abs() < 1e-9, "{zeta} {de}: {a} {b}");
        }
    }
}
