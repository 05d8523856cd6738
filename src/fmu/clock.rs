//! Communication time without drift, as Reference-FMUs keep it: `base + n h`, `base` moved
//! only when the step size changes, and a master's communication point compared with it
//! within a tolerance.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    pub base: f64,
    pub h: f64,
    pub n: u64,
}

/// `n as f64`, by the one-instruction signed conversion where it gives the same value (any n
/// a run reaches; a restored state may hold more).
#[inline]
fn steps_as_f64(n: u64) -> f64 {
    if n <= i64::MAX as u64 {
        n as i64 as f64
    } else {
        n as f64
    }
}

impl Clock {
    pub fn at(t: f64) -> Self {
        Clock { base: t, h: 0.0, n: 0 }
    }

    pub fn now(&self) -> f64 {
        if self.n == 0 {
            self.base
        } else {
            self.base + steps_as_f64(self.n) * self.h
        }
    }

    pub fn advance(&mut self, h: f64) {
        if h == self.h {
            self.n += 1;
        } else {
            self.base = self.now();
            self.h = h;
            self.n = 1;
        }
    }

    /// How far a master's communication point may be from ours and still be the same point:
    /// a master that adds h up step after step drifts by about n ulp(t), far below this.
    pub fn tolerance(&self, h: f64) -> f64 {
        1e-9 * self.now().abs().max(1.0) + 1e-6 * h
    }

    /// A clock whose every time is finite, with a step that is not negative.
    pub fn is_valid(&self) -> bool {
        [self.base, self.h, self.now()].iter().all(|t| t.is_finite()) && self.h >= 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_million_steps_land_exactly() {
        let mut c = Clock::at(12.5);
        for _ in 0..1_000_000 {
            c.advance(0.001);
        }
        assert_eq!(c.now(), 12.5 + 1_000_000.0 * 0.001);
        c.advance(0.5);
        assert_eq!((c.base, c.n), (12.5 + 1000.0, 1));
    }

    #[test]
    fn every_step_count_converts_as_an_unsigned_number() {
        for n in [1, 1 << 53, i64::MAX as u64, i64::MAX as u64 + 1, u64::MAX] {
            assert_eq!(Clock { base: 0.5, h: 0.25, n }.now(), 0.5 + n as f64 * 0.25, "n = {n}");
        }
    }
}
