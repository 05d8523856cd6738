//! A run's communication grid, t_k = k h for k = 0..N with N h = the stop time: the one rule
//! for a step and a stop time that every master and tool of this project applies, the Rust
//! master to its options and to each line of a batch (`cosim::cli`), every reader of
//! examples/scenarios.json to each scenario ([`crate::system::Declaration`]: the Rust master and
//! fmu-build's SSP and OSP files); examples/uuv_loop.py has the same rule with the same messages
//! (`uuv_loop.grid_steps`).
//!
//! The step and the stop time are finite and positive, the stop time is a whole multiple of the
//! step (to a relative 1e-9, so that 300 s at 0.01 s is 30000 steps although 300 / 0.01 is not
//! exactly 30000 in binary), and N is at most [`MAX_STEPS`].

/// The most steps a run may have: 10^7, 27.8 hours at the loops' 10 ms, 1000 times a paper
/// run. A run without `--csv` or with it keeps no row (the master takes each as it comes), so
/// the maximum bounds the time a run takes, not its memory; the fmpy master keeps every row
/// (about 40 values of 8 bytes each, 3.2 GB at the maximum).
pub const MAX_STEPS: usize = 10_000_000;

/// How close N h must be to the stop time, relative to the larger of the two.
pub const TOLERANCE: f64 = 1e-9;

/// The number of steps N of the grid of `step` that ends at `stop`, or why there is none.
pub fn steps(stop: f64, step: f64) -> Result<usize, String> {
    if !(step.is_finite() && step > 0.0) {
        return Err(format!("step {step:?} s: must be finite and positive"));
    }
    if !(stop.is_finite() && stop > 0.0) {
        return Err(format!("stop time {stop:?} s: must be finite and positive"));
    }
    let n = (stop / step).round_ties_even();
    // stop / step may overflow to infinity: the comparison is then false as well.
    if !(n <= MAX_STEPS as f64) {
        return Err(format!("stop time {stop:?} s at step {step:?} s: more than the {MAX_STEPS} steps a run may have"));
    }
    if !(n >= 1.0 && (n * step - stop).abs() <= TOLERANCE * (n * step).max(stop)) {
        return Err(format!("stop time {stop:?} s: not a whole multiple of the step {step:?} s"));
    }
    Ok(n as usize)
}

/// The time of communication point k of the grid of `step` (the masters compute it so, never
/// by accumulation).
pub fn time(k: usize, step: f64) -> f64 {
    k as f64 * step
}

/// Whether [`time`] of some k in 0..=`n_steps` lies in [a, b].
pub fn holds_a_point(n_steps: usize, step: f64, (a, b): (f64, f64)) -> bool {
    // The first k with t_k >= a, from a guess that rounding may put one off.
    let guess = (a / step).ceil().max(0.0);
    if !(guess <= n_steps as f64) {
        return false;
    }
    let mut k = guess as usize;
    if k > 0 && time(k - 1, step) >= a {
        k -= 1;
    }
    if time(k, step) < a {
        k += 1;
    }
    k <= n_steps && time(k, step) <= b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_a_whole_number_of_steps_within_the_maximum() {
        assert_eq!(steps(300.0, 0.01), Ok(30_000));
        assert_eq!(steps(300.5, 0.5), Ok(601));
        assert_eq!(steps(0.01, 0.01), Ok(1));
        assert_eq!(steps(1e5, 0.01), Ok(MAX_STEPS), "the maximum itself is a run");
        let refused = [
            (300.0, 0.0, "step 0.0 s: must be finite and positive"),
            (300.0, -0.01, "step -0.01 s: must be finite and positive"),
            (300.0, f64::NAN, "step NaN s: must be finite and positive"),
            (300.0, f64::INFINITY, "step inf s: must be finite and positive"),
            (0.0, 0.01, "stop time 0.0 s: must be finite and positive"),
            (-1.0, 0.01, "stop time -1.0 s: must be finite and positive"),
            (f64::NAN, 0.01, "stop time NaN s: must be finite and positive"),
            (f64::INFINITY, 0.01, "stop time inf s: must be finite and positive"),
            (300.0, 0.007, "stop time 300.0 s: not a whole multiple of the step 0.007 s"),
            (1.005, 0.01, "stop time 1.005 s: not a whole multiple of the step 0.01 s"),
            (0.005, 0.01, "stop time 0.005 s: not a whole multiple of the step 0.01 s"),
            (1e308, 0.01, "stop time 1e308 s at step 0.01 s: more than the 10000000 steps a run may have"),
            (1e15, 0.01, "stop time 1000000000000000.0 s at step 0.01 s: more than the 10000000 steps a run may have"),
            (1e7, 0.01, "stop time 10000000.0 s at step 0.01 s: more than the 10000000 steps a run may have"),
            (1e300, 1.0, "stop time 1e300 s at step 1.0 s: more than the 10000000 steps a run may have"),
            (1.0, 1e-300, "stop time 1.0 s at step 1e-300 s: more than the 10000000 steps a run may have"),
            (100000.01, 0.01, "stop time 100000.01 s at step 0.01 s: more than the 10000000 steps a run may have"),
        ];
        for (stop, step, message) in refused {
            assert_eq!(steps(stop, step), Err(message.to_string()), "{stop} at {step}");
        }
    }

    #[test]
    fn a_window_holds_a_point_of_the_grid_or_not() {
        assert!(holds_a_point(30_000, 0.01, (100.0, 300.0)));
        assert!(holds_a_point(100, 0.01, (0.0, 1.0)));
        assert!(holds_a_point(100, 0.01, (-5.0, 0.0)), "t_0 = 0");
        assert!(holds_a_point(100, 0.01, (0.3, 0.3)), "3 x 0.01 is 0.030000000000000002, 30 x 0.01 is 0.3");
        assert!(!holds_a_point(100, 0.01, (100.0, 300.0)), "a run of 1 s");
        assert!(!holds_a_point(100, 0.01, (0.001, 0.009)), "between two points");
        assert!(!holds_a_point(100, 0.01, (-5.0, -1.0)));
        assert!(!holds_a_point(100, 0.01, (1e300, 1e301)));
        assert!(holds_a_point(100, 0.01, (1.0, 1e301)));
    }
}
