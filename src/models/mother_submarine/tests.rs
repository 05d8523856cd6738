//! The unit tests of [`super::MotherSubmarine`].

use super::*;
use std::f64::consts::PI;

fn values() -> Values {
    Values::start(V::ALL)
}

/// A submarine initialised at `t0` with the parameters `set`, and its values.
fn started(set: &[(V, f64)], t0: f64) -> (MotherSubmarine, Values) {
    let mut v = values();
    for &(var, x) in set {
        v.set(var.idx(), x);
    }
    let mut m = MotherSubmarine::new();
    m.initialize(&mut v, t0).unwrap();
    (m, v)
}

/// A step and a read after it, as through the FMI layer: the step is worked out at the read.
fn step(m: &mut MotherSubmarine, v: &mut Values, t: f64, h: f64) {
    m.do_step(v, t, h).unwrap();
    m.outputs_after_step(v, t + h).unwrap();
}

#[test]
fn follows_eq_41() {
    let (mut m, mut v) = started(&[], 0.0);
    let mut t = 0.0;
    for _ in 0..3000 {
        step(&mut m, &mut v, t, 0.1);
        t += 0.1;
        assert!((v.get(V::x.idx()) - 100.0 * (0.02 * t).sin()).abs() < 1e-12);
        assert!((v.get(V::y.idx()) - 50.0 * (0.04 * t).sin()).abs() < 1e-12);
    }
}

#[test]
fn heading_is_continuous_on_a_circle() {
    // A circle of radius 10 m at 1 rad/s: the heading grows without bound, no jumps.
    let (mut m, mut v) = started(&[(V::A_x, 10.0), (V::w_x, 1.0), (V::phi_x, PI / 2.0), (V::A_y, 10.0), (V::w_y, 1.0), (V::phi_y, 0.0)], 0.0);
    let psi0 = v.get(V::psi.idx());
    let mut t = 0.0;
    let mut prev = psi0;
    for _ in 0..200 {
        step(&mut m, &mut v, t, 0.5);
        t += 0.5;
        let psi = v.get(V::psi.idx());
        assert!((psi - prev - 0.5).abs() < 1e-9, "heading jumped: {prev} -> {psi}");
        assert!((v.get(V::r.idx()) - 1.0).abs() < 1e-12);
        assert!((v.get(V::U.idx()) - 10.0).abs() < 1e-12);
        prev = psi;
    }
    assert!((prev - psi0 - 100.0).abs() < 1e-9);
}

#[test]
fn heading_does_not_depend_on_the_communication_step() {
    let run = |h: f64, n: usize| {
        let (mut m, mut v) = started(&[], 0.0);
        for i in 0..n {
            step(&mut m, &mut v, i as f64 * h, h);
        }
        v.get(V::psi.idx())
    };
    let a = run(0.01, 30000);
    let b = run(5.0, 60);
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
}

#[test]
fn stationary_target_holds_its_heading() {
    let (mut m, mut v) = started(&[(V::A_x, 0.0), (V::A_y, 0.0)], 0.0);
    step(&mut m, &mut v, 0.0, 1.0);
    assert_eq!(v.get(V::psi.idx()), 0.0);
    assert_eq!(v.get(V::r.idx()), 0.0);
    assert_eq!(v.get(V::U.idx()), 0.0);
}

/// `n` steps of `h` with the parameters `set`; with `restore_at = Some(i)` the state is saved
/// before step i, the submarine runs on `ahead` steps' worth (other fixes made), and the
/// saved state comes back before step i is taken.
fn run_with_restore(set: &[(V, f64)], h: f64, n: usize, restore_at: Option<usize>, ahead: f64) -> Values {
    let (mut m, mut v) = started(set, 0.0);
    for i in 0..n {
        if restore_at == Some(i) {
            let mut w = StateWriter::default();
            m.save(&mut w);
            let saved = v.clone();
            step(&mut m, &mut v, i as f64 * h, ahead * h);
            v = saved;
            let mut r = StateReader::new(&w.bytes);
            m.load(&v, Some(i as f64 * h), &mut r).unwrap();
            assert_eq!(r.remaining(), 0);
        }
        step(&mut m, &mut v, i as f64 * h, h);
    }
    v
}

fn fix_outputs(v: &Values) -> (f64, f64, f64, f64) {
    (v.get(V::x_fix.idx()), v.get(V::y_fix.idx()), v.get(V::t_fix.idx()), v.get(V::n_fix.idx()))
}

#[test]
fn fixes_with_the_defaults_arrive_half_a_second_late_once_a_second() {
    let (mut m, mut v) = started(&[], 0.0);
    assert_eq!(fix_outputs(&v), (0.0, 0.0, -1.0, 0.0));
    let schedule = fix_schedule(&v);
    let mut t = 0.0;
    for i in 1..=1000i64 {
        step(&mut m, &mut v, t, 0.01);
        t += 0.01;
        // Fix k is delivered at k + 0.5 s: at step i (t = i/100) the newest is floor(t - 0.5).
        let newest = (i - 50).div_euclid(100);
        let (x, y, t_fix, n_fix) = fix_outputs(&v);
        if newest < 0 {
            assert_eq!((t_fix, n_fix), (-1.0, 0.0), "t = {t}");
            continue;
        }
        let k = newest as u64;
        let (zx, zy) = schedule.unit_noise(k);
        assert_eq!((t_fix, n_fix), (k as f64, (k + 1) as f64), "t = {t}");
        let tk = k as f64;
        assert_eq!((x, y), (100.0 * (0.02 * tk).sin() + 0.5 * zx, 50.0 * (0.04 * tk).sin() + 0.5 * zy));
    }
    // The true outputs are eq. (41) as before.
    assert!((v.get(V::x.idx()) - 100.0 * (0.02 * t).sin()).abs() < 1e-12);
}

#[test]
fn fixes_do_not_depend_on_the_communication_step_nor_on_a_restored_state() {
    let run = |h: f64, n: usize, restore_at: Option<usize>| {
        let v = run_with_restore(&[(V::fix_dropout, 0.25), (V::fix_period, 0.3), (V::fix_seed, 42.0)], h, n, restore_at, 17.0);
        fix_outputs(&v)
    };
    let fine = run(0.01, 6000, None);
    assert!(fine.3 > 100.0);
    assert_eq!(fine, run(1.5, 40, None));
    assert_eq!(fine, run(60.0, 1, None));
    assert_eq!(fine, run(0.01, 6000, Some(3001)));
}

#[test]
fn a_late_start_makes_no_fixes_before_it_and_zero_latency_delivers_at_once() {
    let (mut m, mut v) = started(&[(V::fix_latency, 0.0), (V::fix_sigma, 0.0)], 10.0);
    assert_eq!(fix_outputs(&v), (100.0 * 0.2f64.sin(), 50.0 * 0.4f64.sin(), 10.0, 1.0));
    step(&mut m, &mut v, 10.0, 2.5);
    assert_eq!(fix_outputs(&v), (100.0 * 0.24f64.sin(), 50.0 * 0.48f64.sin(), 12.0, 3.0));
}

#[test]
fn a_late_start_makes_only_the_fixes_of_its_own_time() {
    // At 1e15 s a relative tolerance of 1e-9 is 11.6 days: the start took in millions of
    // fixes, the newest measured long after it.
    for (t0, period) in [(1e15, 1.0), (4.5e12, 1e-3)] {
        let (_, v) = started(&[(V::fix_period, period), (V::fix_latency, 0.0)], t0);
        let (_, _, t_fix, n_fix) = fix_outputs(&v);
        assert!(n_fix <= 1.0 + 2.0 * t0 * f64::EPSILON / period, "{t0}: {n_fix} fixes at the start");
        assert!((t_fix - t0).abs() <= 2.0 * t0 * f64::EPSILON, "{t0}: the newest fix was measured at {t_fix}");
    }
}

#[test]
fn the_segment_manoeuvre_is_a_pure_function_of_time_whatever_the_step_or_a_restored_state() {
    let run = |h: f64, n: usize, restore_at: Option<usize>| {
        let v = run_with_restore(&[(V::manoeuvre, 1.0), (V::manoeuvre_seed, 9.0), (V::fix_dropout, 0.1)], h, n, restore_at, 40.0);
        let out = [V::x, V::y, V::psi, V::U, V::r].map(|var| v.get(var.idx()));
        (out, fix_outputs(&v))
    };
    let fine = run(0.01, 30_000, None);
    assert_eq!(fine, run(2.5, 120, None));
    assert_eq!(fine, run(300.0, 1, None));
    assert_eq!(fine, run(0.01, 30_000, Some(12_345)));
    // The outputs are the path's, and the fixes read it at their measurement times.
    let start = trajectory::Segments::start_of(&trajectory::FigureEight::PAPER);
    let mut path = Segments::new(9, start, ENVELOPE);
    let (k, psi) = path.at(300.0);
    assert_eq!(fine.0, [k.x, k.y, psi, k.speed(), k.yaw_rate()]);
    let (x_fix, _, t_fix, _) = fine.1;
    let schedule = FixSchedule { period: 1.0, sigma: 0.5, latency: 0.5, dropout: 0.1, seed: 1 };
    let f = schedule.measure(t_fix as u64, path.at(t_fix).0.x, 0.0);
    assert_eq!(x_fix, f.x);
    // Not eq. (41): the default manoeuvre is.
    assert!((k.x - 100.0 * 6.0f64.sin()).abs() > 1.0);
}

#[test]
fn the_segment_heading_is_continuous_and_its_rate_is_r() {
    let (mut m, mut v) = started(&[(V::manoeuvre, 1.0)], 0.0);
    let mut prev = v.get(V::psi.idx());
    for i in 0..3000 {
        let r0 = v.get(V::r.idx());
        step(&mut m, &mut v, i as f64 * 0.1, 0.1);
        let psi = v.get(V::psi.idx());
        // |r| <= 0.0634 rad/s and continuous: the heading moves by about r h per step.
        let r1 = v.get(V::r.idx());
        assert!((psi - prev - 0.05 * (r0 + r1)).abs() < 1e-3, "step {i}: {prev} -> {psi}");
        prev = psi;
    }
}

#[test]
fn a_late_start_on_the_segment_manoeuvre_is_bounded_work() {
    let (mut m, mut v) = started(&[(V::manoeuvre, 1.0)], 1e15);
    step(&mut m, &mut v, 1e15, 1.0);
    assert!([V::x, V::y, V::psi, V::U, V::r].iter().all(|var| v.get(var.idx()).is_finite()));
}

#[test]
fn an_inconsistent_state_is_refused() {
    // At 1.6 s, two fixes delivered (at 0.5 and 1.5 s), the heading grid's last point 1.6 s.
    let (mut at_1_6, mut v) = started(&[], 0.0);
    step(&mut at_1_6, &mut v, 0.0, 1.6);
    assert_eq!((at_1_6.fixes.next, at_1_6.fixes.count, at_1_6.grid.t), (2, 2, 1.6));
    let mut w = StateWriter::default();
    MotherSubmarine { fixes: Receiver { next: 2, count: 3, last: None }, ..at_1_6.clone() }.save(&mut w);
    assert!(MotherSubmarine::new().load(&values(), Some(1.6), &mut StateReader::new(&w.bytes)).is_err());
    // A heading grid that does not end at the state's time: behind it (a backlog of work), or
    // not the grid's last point before it.
    for grid in [Grid { t: 1.0, ..at_1_6.grid }, Grid { k: 3, ..at_1_6.grid }, Grid { k: 17, ..at_1_6.grid }] {
        let mut w = StateWriter::default();
        MotherSubmarine { grid, ..at_1_6.clone() }.save(&mut w);
        assert!(MotherSubmarine::new().load(&values(), Some(1.6), &mut StateReader::new(&w.bytes)).is_err(), "{grid:?}");
    }
    let mut w = StateWriter::default();
    MotherSubmarine { fixes: Receiver { next: 2, count: 2, last: None }, ..at_1_6 }.save(&mut w);
    assert!(MotherSubmarine::new().load(&values(), Some(1.6), &mut StateReader::new(&w.bytes)).is_ok());
    // Behind the time: a step would take in a backlog of a million fixes.
    assert!(MotherSubmarine::new().load(&values(), Some(1e6), &mut StateReader::new(&w.bytes)).is_err());
    let mut w = StateWriter::default();
    MotherSubmarine::new().save(&mut w);
    assert!(MotherSubmarine::new().load(&values(), None, &mut StateReader::new(&w.bytes[..12])).is_err());
}

/// The outputs after `n` steps of `h` (with the parameters `set`), read after every step or,
/// with `read_every` = k, after every k-th step only (and after the last if `read_last`).
fn deferred_run(set: &[(V, f64)], h: f64, n: usize, read_every: usize, read_last: bool) -> (Vec<f64>, MotherSubmarine) {
    let (mut m, mut v) = started(set, 0.0);
    for i in 0..n {
        let t = i as f64 * h;
        m.do_step(&mut v, t, h).unwrap();
        if (i + 1) % read_every == 0 || (read_last && i + 1 == n) {
            m.outputs_after_step(&mut v, t + h).unwrap();
        }
    }
    (v.as_slice().to_vec(), m)
}

#[test]
fn steps_left_to_the_read_give_the_outputs_of_eager_steps_bit_for_bit() {
    for set in [&[(V::fix_dropout, 0.2)][..], &[(V::manoeuvre, 1.0), (V::manoeuvre_seed, 4.0), (V::fix_latency, 1.7)]] {
        let (every_step, _) = deferred_run(set, 0.01, 30_000, 1, true);
        for k in [7, 100, 30_000] {
            assert_eq!(deferred_run(set, 0.01, 30_000, k, true).0, every_step, "read every {k} steps, {set:?}");
        }
    }
}

#[test]
fn no_span_left_to_a_read_is_more_than_one_call_of_work() {
    // h_max = 1 ms: one call works out at most 1e5 of them, 100 s; 300 s of steps unread.
    let (_, m) = deferred_run(&[(V::h_max, 1e-3)], 0.01, 30_000, 30_001, false);
    let span = m.pending.expect("the steps since the last span was worked out");
    assert!(span.h <= 100.0 * (1.0 + 1e-9) && span.to > 299.0, "{span:?}");
    let (out, _) = deferred_run(&[(V::h_max, 1e-3)], 0.01, 30_000, 30_000, true);
    assert_eq!(out, deferred_run(&[(V::h_max, 1e-3)], 0.01, 30_000, 1, true).0);
}

#[test]
fn a_saved_state_keeps_the_steps_not_worked_out() {
    let (_, m) = deferred_run(&[], 0.01, 1234, 1000, false);
    assert!(m.pending.is_some());
    let mut w = StateWriter::default();
    m.save(&mut w);
    let mut back = MotherSubmarine::new();
    back.load(&values(), Some(12.34), &mut StateReader::new(&w.bytes)).unwrap();
    assert_eq!(back, m);
    // The same bytes at another time, or a span of more than one call's work, are refused.
    assert!(MotherSubmarine::new().load(&values(), Some(20.0), &mut StateReader::new(&w.bytes)).is_err());
    let forged = MotherSubmarine { pending: Some(Pending { from: -1e6, h: 1e6 + 12.34, to: 12.34, limit: 0.0 }), ..m.clone() };
    let mut w = StateWriter::default();
    forged.save(&mut w);
    assert!(MotherSubmarine::new().load(&values(), Some(12.34), &mut StateReader::new(&w.bytes)).is_err());
}

/// The outputs after the steps `hs` (from t = 0, with the parameters `set`), read after the
/// steps whose index `read(i)` says (and after the last).
fn scheduled_run(set: &[(V, f64)], hs: &[f64], read: impl Fn(usize) -> bool) -> Vec<f64> {
    let (mut m, mut v) = started(set, 0.0);
    let mut t = 0.0;
    for (i, &h) in hs.iter().enumerate() {
        m.do_step(&mut v, t, h).unwrap();
        if read(i) || i + 1 == hs.len() {
            m.outputs_after_step(&mut v, t + h).unwrap();
        }
        t += h;
    }
    v.as_slice().to_vec()
}

#[test]
fn the_heading_does_not_depend_on_how_often_it_is_read() {
    // A grid coarser than the heading's turns (h_max 10 s on a fast figure), and one that does
    // not divide the step (0.084 s against 0.1 s): the same bits read once or after every step.
    for (set, h, n) in [(&[(V::h_max, 10.0), (V::w_x, 0.2), (V::w_y, 0.4)][..], 0.01, 30_000), (&[(V::h_max, 0.084)][..], 0.1, 3000)] {
        let hs = vec![h; n];
        let every_step = scheduled_run(set, &hs, |_| true);
        assert_eq!(scheduled_run(set, &hs, |_| false), every_step, "{set:?}");
        assert_eq!(scheduled_run(set, &hs, |i| i % 977 == 3), every_step, "{set:?}");
    }
}

#[test]
fn the_outputs_do_not_depend_on_the_read_schedule_for_random_grids_and_steps() {
    // A small xorshift so that the test needs no crate: grids of 0.003-30 s, figures up to
    // 20 times faster than eq. (41), steps of 1 ms to 3 s in runs of one size, random reads.
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for trial in 0..200 {
        let set = [(V::h_max, 0.003 * 10f64.powf(4.0 * next())), (V::w_x, 0.02 * 20f64.powf(next())), (V::w_y, 0.04 * 20f64.powf(next())), (V::fix_period, 0.5 + next())];
        let mut hs = Vec::new();
        while hs.len() < 400 {
            let h = 0.001 * 3000f64.powf(next());
            hs.extend(std::iter::repeat_n(h, 1 + (next() * 50.0) as usize));
        }
        let p = next();
        let reads: Vec<bool> = (0..hs.len()).map(|_| next() < p).collect();
        assert_eq!(scheduled_run(&set, &hs, |i| reads[i]), scheduled_run(&set, &hs, |_| true), "trial {trial}: {set:?}");
    }
}

/// Through the FMI layer: an instance initialised at 0 and stepped `n` times by `h`.
fn instance_stepped(n: usize, h: f64) -> crate::fmu::Instance<MotherSubmarine> {
    let mut inst = crate::fmu::Instance::<MotherSubmarine>::default();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization();
    inst.exit_initialization().unwrap();
    for _ in 0..n {
        inst.do_step(inst.now(), h).unwrap();
    }
    inst
}

fn set_real(inst: &mut crate::fmu::Instance<MotherSubmarine>, var: V, x: f64) -> Result<(), crate::fmu::Fail> {
    inst.set(crate::fmu::VarType::Real, 1, |_| Ok(var.idx()), |_| x)
}

fn read_all(inst: &mut crate::fmu::Instance<MotherSubmarine>) -> Result<Vec<f64>, crate::fmu::Fail> {
    let n = V::ALL.len();
    let mut out = vec![0.0; n];
    let ty = |i: usize| V::ALL[i].ty;
    // Each type read on its own, as a master does.
    for want in [crate::fmu::VarType::Real, crate::fmu::VarType::Integer] {
        let idx: Vec<usize> = (0..n).filter(|&i| ty(i) == want).collect();
        inst.get(want, idx.len(), |k| Ok(crate::fmu::Slot::Var(idx[k])), |k, x| out[idx[k]] = x)?;
    }
    Ok(out)
}

#[test]
fn a_read_whose_steps_cannot_be_worked_out_changes_nothing() {
    // w_x = 1e308 makes x' infinite: the steps go through (they are worked out later) and the
    // read that works them out fails, leaving the instance as it was, the steps pending.
    let mut inst = instance_stepped(10, 0.01);
    set_real(&mut inst, V::w_x, 1e308).unwrap();
    for _ in 0..1000 {
        inst.do_step(inst.now(), 0.01).unwrap();
    }
    let snapshot = |inst: &crate::fmu::Instance<MotherSubmarine>| {
        let c = &inst.core;
        (c.model.clone(), c.values.as_slice().to_vec(), c.clock, c.dirty, c.after_step, c.phase, crate::fmu::saved::seal(b"testtest", "id", c))
    };
    let before = snapshot(&inst);
    assert!(before.0.pending.is_some());
    let first = read_all(&mut inst).unwrap_err();
    assert!(first.message().contains("became") && first.message().contains("as it was before this call"), "{}", first.message());
    assert!(snapshot(&inst) == before, "the failed read changed the instance");
    assert_eq!(read_all(&mut inst).unwrap_err(), first);
    // A set works the steps out first: it is refused, nothing set.
    assert!(set_real(&mut inst, V::w_x, 0.02).is_err());
    assert!(snapshot(&inst) == before);
    // The instance takes its own serialised state back, and it fails the same way.
    let mut restored = crate::fmu::Instance::<MotherSubmarine>::default();
    restored.core = crate::fmu::saved::open(b"testtest", "id", &before.6).unwrap();
    assert_eq!(read_all(&mut restored).unwrap_err(), first);
    // A state saved before the parameter was set brings a working instance back.
    let mut good = instance_stepped(10, 0.01);
    let saved = crate::fmu::saved::seal(b"testtest", "id", &good.core);
    good.core = crate::fmu::saved::open(b"testtest", "id", &saved).unwrap();
    for _ in 0..1000 {
        good.do_step(good.now(), 0.01).unwrap();
    }
    assert_eq!(read_all(&mut good).unwrap(), read_all(&mut instance_stepped(1010, 0.01)).unwrap());
}
