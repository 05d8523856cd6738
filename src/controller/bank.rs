//! Not in the paper: the practical law's estimate of the target from acoustic fixes, a bank
//! of filters with different motion models run side by side and weighed by how well each has
//! predicted the recent fixes (multiple-model adaptive estimation, Magill, "Optimal adaptive
//! estimation of sampled stochastic processes", IEEE TAC 10(4), 1965; Bar-Shalom, Li,
//! Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001, section 11.6.5,
//! here with a forgetting memory so that the weights follow a change of manoeuvre):
//!
//! - a quiet polynomial model of order 5 per axis ([`super::polynomial`]): a long, smooth
//!   window for a target that changes its speed and turn rate gently (eq. (41)'s figure);
//! - a lively constant-acceleration model (order 3) for the onset of a change;
//! - a coordinated turn ([`super::turn`]): exact on the arcs a submarine runs between changes.
//!
//! With l_j(k) the log-likelihood of fix k under member j (its innovation and covariance),
//!
//!   L_j(k) = exp(-dt / memory) L_j(k - 1) + l_j(k),   mu_j = exp(L_j) / sum_i exp(L_i),
//!
//! and the estimate is sum_j mu_j (p_j, v_j, a_j). Between fixes the weights are constant and
//! each member's estimate is its exact prediction, so the estimate's velocity and acceleration
//! are the derivatives of its position. As [`super::estimator`]: a fix is used at its
//! measurement time t_fix, a fix not newer than the newest one used is ignored, and nothing
//! depends on the communication step. The coordinated turn needs a direction: it starts at the
//! second fix, and weighs in from the third.

use nalgebra::Vector2;

use super::estimator::TargetEstimate;
use super::polynomial::{self, Axis};
use super::turn::{self, Turn, TurnNoise};

/// The polynomial members, and all members.
pub const POLYNOMIALS: usize = 2;
pub const MEMBERS: usize = POLYNOMIALS + 1;

/// The prior standard deviations of the derivatives at the first fix (m/s, m/s^2, ...), and of
/// the turn rate at the second (rad/s).
const DERIVATIVE_SD: [f64; polynomial::N - 1] = [3.0, 0.3, 0.03, 0.003];
const TURN_RATE_SD: f64 = 0.1;

/// The tuning of the bank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BankTuning {
    /// (order, density of the white noise on the order-th derivative) of each polynomial member.
    pub polynomials: [(usize, f64); POLYNOMIALS],
    pub turn: TurnNoise,
    /// The time over which past likelihoods are forgotten (s).
    pub memory: f64,
    /// The standard deviation of a fix on each axis (m).
    pub fix_sigma: f64,
}

impl BankTuning {
    pub fn is_valid(&self) -> bool {
        let orders = self.polynomials.iter().all(|(n, q)| (1..=polynomial::N).contains(n) && q.is_finite() && *q > 0.0);
        let positive = [self.turn.q_u, self.turn.q_r, self.memory, self.fix_sigma];
        orders && positive.iter().all(|g| g.is_finite() && *g > 0.0)
    }
}

/// The bank, kept at the time `t` of the newest fix used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bank {
    pub t: f64,
    /// The number of fixes used.
    pub count: u64,
    /// The first fix (the coordinated turn starts from the first two).
    pub first: Vector2<f64>,
    pub polynomials: Option<[[Axis; 2]; POLYNOMIALS]>,
    pub turn: Option<Turn>,
    /// L_j, shifted so that the largest is 0.
    pub log_w: [f64; MEMBERS],
}

impl Bank {
    pub const EMPTY: Bank =
        Bank { t: f64::NEG_INFINITY, count: 0, first: Vector2::new(0.0, 0.0), polynomials: None, turn: None, log_w: [0.0; MEMBERS] };

    /// The bank after a fix `z` measured at `t_fix`.
    pub fn with_fix(&self, tune: &BankTuning, t_fix: f64, z: Vector2<f64>) -> Bank {
        if t_fix <= self.t {
            return *self;
        }
        let r = tune.fix_sigma * tune.fix_sigma;
        let dt = t_fix - self.t;
        let mut next = Bank { t: t_fix, count: self.count + 1, ..*self };
        let mut log_l = [0.0; MEMBERS];
        let Some(polys) = &self.polynomials else {
            let start = |(n, _): (usize, f64)| [0, 1].map(|i| Axis::start(n, z[i], r, &DERIVATIVE_SD));
            return Bank { polynomials: Some(tune.polynomials.map(start)), first: z, ..next };
        };
        let mut updated = *polys;
        for (j, member) in updated.iter_mut().enumerate() {
            let (n, q) = tune.polynomials[j];
            for (i, axis) in member.iter_mut().enumerate() {
                let (a, l) = axis.predict(n, q, dt).update(z[i], r);
                *axis = a;
                log_l[j] += l;
            }
        }
        next.polynomials = Some(updated);
        match &self.turn {
            None => next.turn = Some(Turn::start(self.first, z, dt, r, TURN_RATE_SD)),
            Some(turn) => {
                let (t, l) = turn.predict(&tune.turn, dt).update(&z, r);
                next.turn = Some(t);
                log_l[POLYNOMIALS] = l;
                // L_j(k) = exp(-dt / memory) L_j(k - 1) + l_j(k), normalised to a largest 0.
                let keep = (-dt / tune.memory).exp();
                let mut log_w: [f64; MEMBERS] = std::array::from_fn(|j| keep * self.log_w[j] + log_l[j]);
                let top = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if top.is_finite() {
                    log_w.iter_mut().for_each(|w| *w -= top);
                    next.log_w = log_w;
                }
            }
        }
        next
    }

    /// mu_j; the coordinated turn weighs in once it has predicted a fix.
    pub fn weights(&self) -> [f64; MEMBERS] {
        let turn_active = self.turn.is_some() && self.count > 2;
        let w: [f64; MEMBERS] = std::array::from_fn(|j| if j < POLYNOMIALS || turn_active { self.log_w[j].exp() } else { 0.0 });
        let total: f64 = w.iter().sum();
        w.map(|x| x / total)
    }

    /// The variance of the position estimate at the newest fix (m^2, the mean of the two axes):
    /// the polynomial members' variances and the spread of their positions, weighed by their
    /// weights among them (the coordinated turn, whose state is not a position, left out; it
    /// agrees with them where it weighs in). None before the first fix.
    pub fn position_variance(&self) -> Option<f64> {
        let polys = self.polynomials.as_ref()?;
        let w = self.weights();
        let total: f64 = w[..POLYNOMIALS].iter().sum();
        let weight = |j: usize| if total > 0.0 { w[j] / total } else { 1.0 / POLYNOMIALS as f64 };
        let mean: Vector2<f64> = (0..POLYNOMIALS).map(|j| Vector2::new(polys[j][0].s[0], polys[j][1].s[0]) * weight(j)).sum();
        let var = (0..POLYNOMIALS)
            .map(|j| {
                let [x, y] = &polys[j];
                let spread = (Vector2::new(x.s[0], y.s[0]) - mean).norm_squared();
                weight(j) * (0.5 * (x.p[(0, 0)] + y.p[(0, 0)]) + 0.5 * spread)
            })
            .sum();
        Some(var)
    }

    /// The estimate at time t >= the newest fix (an earlier time is taken as that time).
    pub fn at(&self, t: f64) -> Option<TargetEstimate> {
        let polys = self.polynomials.as_ref()?;
        let tau = (t - self.t).max(0.0);
        let w = self.weights();
        let mut e = TargetEstimate { p: Vector2::zeros(), v: Vector2::zeros(), a: Vector2::zeros() };
        for (j, member) in polys.iter().enumerate() {
            let [x, y] = [member[0].kinematics_at(tau), member[1].kinematics_at(tau)];
            e.p += Vector2::new(x[0], y[0]) * w[j];
            e.v += Vector2::new(x[1], y[1]) * w[j];
            e.a += Vector2::new(x[2], y[2]) * w[j];
        }
        if let (Some(turn), true) = (&self.turn, w[POLYNOMIALS] > 0.0) {
            let [p, v, a] = turn.kinematics_at(tau);
            e.p += p * w[POLYNOMIALS];
            e.v += v * w[POLYNOMIALS];
            e.a += a * w[POLYNOMIALS];
        }
        Some(e)
    }

    /// The state as numbers: [t, count, kind (0 none, 1 polynomials, 2 all), first (2),
    /// log_w (MEMBERS), per polynomial member and axis s (N) and P (N^2), the turn's s and P].
    const AXIS: usize = polynomial::N + polynomial::N * polynomial::N;
    const TURN: usize = turn::N + turn::N * turn::N;
    pub const LEN: usize = 5 + MEMBERS + 2 * POLYNOMIALS * Self::AXIS + Self::TURN;

    pub fn to_array(&self) -> [f64; Self::LEN] {
        let mut out = [0.0; Self::LEN];
        out[0] = if self.t.is_finite() { self.t } else { 0.0 };
        out[1] = self.count as f64;
        out[2] = if self.turn.is_some() { 2.0 } else if self.polynomials.is_some() { 1.0 } else { 0.0 };
        out[3..5].copy_from_slice(self.first.as_slice());
        out[5..5 + MEMBERS].copy_from_slice(&self.log_w);
        let mut at = 5 + MEMBERS;
        if let Some(polys) = &self.polynomials {
            for axis in polys.iter().flatten() {
                out[at..at + polynomial::N].copy_from_slice(axis.s.as_slice());
                out[at + polynomial::N..at + Self::AXIS].copy_from_slice(axis.p.as_slice());
                at += Self::AXIS;
            }
        }
        if let Some(turn) = &self.turn {
            let at = Self::LEN - Self::TURN;
            out[at..at + turn::N].copy_from_slice(turn.s.as_slice());
            out[at + turn::N..].copy_from_slice(turn.p.as_slice());
        }
        out
    }

    pub fn from_array(v: &[f64; Self::LEN]) -> Bank {
        let kind = v[2];
        if kind == 0.0 {
            return Bank::EMPTY;
        }
        let axis = |k: usize| {
            let at = 5 + MEMBERS + k * Self::AXIS;
            Axis {
                s: polynomial::AxisState::from_column_slice(&v[at..at + polynomial::N]),
                p: polynomial::AxisCovariance::from_column_slice(&v[at + polynomial::N..at + Self::AXIS]),
            }
        };
        let at = Self::LEN - Self::TURN;
        let turn = (kind == 2.0).then(|| Turn {
            s: turn::State::from_column_slice(&v[at..at + turn::N]),
            p: turn::Covariance::from_column_slice(&v[at + turn::N..]),
        });
        Bank {
            t: v[0],
            count: v[1] as u64,
            first: Vector2::new(v[3], v[4]),
            polynomials: Some(std::array::from_fn(|j| [axis(2 * j), axis(2 * j + 1)])),
            turn,
            log_w: std::array::from_fn(|j| v[5 + j]),
        }
    }

    /// Every number of the state is finite (a restored state may not be).
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests;
