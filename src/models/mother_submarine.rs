//! The mother submarine of the paper's simulation: the manoeuvring target, eq. (41),
//! x_r(t) = A_x sin(w_x t), y_r(t) = A_y sin(w_y t) (an "N"-like figure), with offsets and
//! phases added so that a scenario can move or shift it.
//!
//! Heading is the course angle psi_r = atan2(y_r', x_r'), kept continuous through ±pi by
//! unwrapping on the grid t_0 + k h_max from the start time, whatever the communication steps
//! and reads: the heading at any time is the branch nearest to the grid's last value before it. The true speed and yaw rate are outputs
//! for diagnostics and plots only: the paper's controller must never need them.
//!
//! `manoeuvre` = 1 replaces eq. (41) by a seeded sequence of turn-and-speed segments within
//! eq. (41)'s speed and turn-rate envelope ([`trajectory`]), a target that a follower was not
//! tuned to; its heading is the integral of its turn rate.
//!
//! Beside the true position, the acoustic fixes a UUV really gets ([`acoustic`]): noisy, late,
//! now and then lost, each stamped with its measurement time (x_fix, y_fix, t_fix, n_fix).

pub mod acoustic;
pub mod trajectory;

use crate::fmu::{Model, ModelError, StateReader, StateWriter, Values, Variable, MAX_INTERNAL_STEPS};
use crate::gnc::unwrap_towards;
use crate::variables;
use super::units::*;
use acoustic::{Fix, FixSchedule, Receiver};
use trajectory::{FigureEight, Kinematics, Segments, ENVELOPE, U_MIN};

variables! {
    /// The variables of [`MotherSubmarine`]; discriminants are the value references.
    pub enum V {
        A_x = Variable::real("Amplitude of the x motion, eq. (41)").parameter(100.0).tunable().unit(M),
        w_x = Variable::real("Angular frequency of the x motion, eq. (41)").parameter(0.02).tunable().unit(RAD_PER_S),
        phi_x = Variable::real("Phase of the x motion (0 in the paper)").parameter(0.0).tunable().unit(RAD),
        x_0 = Variable::real("Offset of the x motion (0 in the paper)").parameter(0.0).tunable().unit(M),
        A_y = Variable::real("Amplitude of the y motion, eq. (41)").parameter(50.0).tunable().unit(M),
        w_y = Variable::real("Angular frequency of the y motion, eq. (41)").parameter(0.04).tunable().unit(RAD_PER_S),
        phi_y = Variable::real("Phase of the y motion (0 in the paper)").parameter(0.0).tunable().unit(RAD),
        y_0 = Variable::real("Offset of the y motion (0 in the paper)").parameter(0.0).tunable().unit(M),
        h_max = Variable::real("Spacing of the grid t_0 + k h_max on which the heading is unwrapped, whatever the communication steps (the heading may turn less than pi per spacing)")
            .parameter(0.1).unit(S).min(1e-6),
        x = Variable::real("Position x_r = x_0 + A_x sin(w_x t + phi_x), eq. (41) (manoeuvre = 1: the segment path)")
            .output().unit(M).initial_depends_on(PATH_KNOWNS),
        y = Variable::real("Position y_r = y_0 + A_y sin(w_y t + phi_y), eq. (41) (manoeuvre = 1: the segment path)")
            .output().unit(M).initial_depends_on(PATH_KNOWNS),
        psi = Variable::real("Heading psi_r: the course angle atan2(y_r', x_r'), continuous (no jump at +-pi)")
            .output().unit(RAD).initial_depends_on(HEADING_KNOWNS),
        U = Variable::real("Diagnostic only, not for the controller: true speed sqrt(x_r'^2 + y_r'^2)")
            .output().unit(M_PER_S).initial_depends_on(HEADING_KNOWNS),
        r = Variable::real("Diagnostic only, not for the controller: true yaw rate psi_r'")
            .output().unit(RAD_PER_S).initial_depends_on(HEADING_KNOWNS),
        fix_period = Variable::real("Acoustic fixes: time between two measurements; fix k is measured at t_k = k fix_period")
            .parameter(1.0).unit(S).min(1e-3),
        fix_sigma = Variable::real("Acoustic fixes: standard deviation of the Gaussian position noise, on each of x and y")
            .parameter(0.5).unit(M).min(0.0),
        fix_latency = Variable::real("Acoustic fixes: delay from measurement to delivery; fix k arrives at t_k + fix_latency")
            .parameter(0.5).unit(S).min(0.0),
        fix_dropout = Variable::real("Acoustic fixes: probability that a fix is lost").parameter(0.0).unit(ONE).min(0.0).max(1.0),
        fix_seed = Variable::integer("Acoustic fixes: seed; the noise and dropout of fix k are a pure function of (fix_seed, k)").parameter(1.0),
        x_fix = Variable::real("Newest delivered acoustic fix of x: x_r(t_fix) + noise (0 before the first fix)")
            .output().unit(M).initial_depends_on(FIX_KNOWNS),
        y_fix = Variable::real("Newest delivered acoustic fix of y: y_r(t_fix) + noise (0 before the first fix)")
            .output().unit(M).initial_depends_on(FIX_KNOWNS),
        t_fix = Variable::real("Time at which the newest delivered fix was measured (its age is time - t_fix; -1 before the first fix)")
            .output().unit(S).initial_depends_on(FIX_TIME_KNOWNS),
        n_fix = Variable::integer("Number of acoustic fixes delivered so far (0 before the first): a new value means a new fix")
            .output().initial_depends_on(FIX_TIME_KNOWNS),
        manoeuvre = Variable::integer("Which path: 0 eq. (41) (the paper's); 1 seeded segments of 15-45 s whose speed and turn rate ramp over 8 s to new values within eq. (41)'s envelope (1.32-2.83 m/s, |r| <= 0.0634 rad/s), starting in eq. (41)'s initial state")
            .parameter(0.0).min(0.0).max(1.0),
        manoeuvre_seed = Variable::integer("Seed of the segment manoeuvre (manoeuvre = 1): its segments are a pure function of (manoeuvre_seed, segment index)").parameter(1.0),
    }
}

const FIX_TIME_KNOWNS: &[u32] = &[V::fix_period.vr(), V::fix_latency.vr(), V::fix_dropout.vr(), V::fix_seed.vr()];
const FIX_KNOWNS: &[u32] = &[
    V::A_x.vr(),
    V::w_x.vr(),
    V::phi_x.vr(),
    V::x_0.vr(),
    V::A_y.vr(),
    V::w_y.vr(),
    V::phi_y.vr(),
    V::y_0.vr(),
    V::fix_period.vr(),
    V::fix_sigma.vr(),
    V::fix_latency.vr(),
    V::fix_dropout.vr(),
    V::fix_seed.vr(),
    V::manoeuvre.vr(),
    V::manoeuvre_seed.vr(),
];

const HEADING_KNOWNS: &[u32] =
    &[V::A_x.vr(), V::w_x.vr(), V::phi_x.vr(), V::A_y.vr(), V::w_y.vr(), V::phi_y.vr(), V::manoeuvre.vr(), V::manoeuvre_seed.vr()];
/// The segment manoeuvre's position depends on all of eq. (41)'s parameters (it starts there).
const PATH_KNOWNS: &[u32] = &[
    V::A_x.vr(),
    V::w_x.vr(),
    V::phi_x.vr(),
    V::x_0.vr(),
    V::A_y.vr(),
    V::w_y.vr(),
    V::phi_y.vr(),
    V::y_0.vr(),
    V::manoeuvre.vr(),
    V::manoeuvre_seed.vr(),
];

fn figure_eight(v: &Values) -> FigureEight {
    FigureEight {
        a_x: v.get(V::A_x.idx()),
        w_x: v.get(V::w_x.idx()),
        phi_x: v.get(V::phi_x.idx()),
        x_0: v.get(V::x_0.idx()),
        a_y: v.get(V::A_y.idx()),
        w_y: v.get(V::w_y.idx()),
        phi_y: v.get(V::phi_y.idx()),
        y_0: v.get(V::y_0.idx()),
    }
}

/// The segment manoeuvre of the parameters, if `manoeuvre` = 1.
fn segments(v: &Values) -> Option<Segments> {
    (v.get_int(V::manoeuvre.idx()) == 1)
        .then(|| Segments::new(v.get_int(V::manoeuvre_seed.idx()), Segments::start_of(&figure_eight(v)), ENVELOPE))
}

/// The internal state: the heading's unwrapping grid, the heading worked out last, the fixes
/// received so far, for the segment manoeuvre its path, and the steps taken but not yet worked
/// out.
///
/// A step only takes note of itself ([`Model::DEFERS_STEP`]): the target has no input, so its
/// outputs at the end of a step are a function of time and the parameters, and the work (the
/// heading's unwrapping, the fixes delivered) is done when an output is first read after it.
/// The heading is unwrapped on a grid fixed by the start time and `h_max` ([`Grid`]), never on
/// the steps' or the reads' own times, so a master gets the same values, bit for bit, whether
/// it reads after every step or once in a while; one that steps faster than it reads pays for
/// the reads only.
#[derive(Clone, Debug, PartialEq)]
pub struct MotherSubmarine {
    /// The heading at the time worked out last (an output).
    psi: f64,
    grid: Grid,
    fixes: Receiver,
    /// `manoeuvre` = 1: the segment path twice, one cursor for the true outputs and one for
    /// the fixes (which read it a latency earlier), so that each only moves forward. Derived
    /// from the parameters (a cache): not part of the serialised state.
    paths: Option<[Segments; 2]>,
    /// The steps taken since the state above was last worked out.
    pending: Option<Pending>,
}

/// Where eq. (41)'s heading is unwrapped: the points t_k = t0 + k h_max. The heading is
/// tracked from one grid point to the next (the branch nearest to the last), and its value at
/// any other time t is the branch nearest to that of the last grid point at or before t. So the
/// heading at t depends on t and the parameters only, not on which times it was computed at
/// before: a read after every step and a read after many give the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Grid {
    t0: f64,
    /// The last grid point reached: the largest k with t_k <= `t`.
    k: u64,
    /// The heading at t_k.
    psi: f64,
    /// The time worked out last (the end of the last span).
    t: f64,
}

impl Grid {
    fn at(&self, k: u64, h_max: f64) -> f64 {
        self.t0 + k as f64 * h_max
    }

    /// The grid point after t_k: t_{k+1}, or where the time's resolution is coarser than
    /// h_max, the first one whose time is later than t_k's (a function of k alone, so the
    /// same however the work is split).
    fn next(&self, h_max: f64) -> (u64, f64) {
        let t = self.at(self.k, h_max);
        let mut ahead = 1u64;
        loop {
            let k = self.k.saturating_add(ahead);
            let t_k = self.at(k, h_max);
            if t_k > t || k == u64::MAX {
                return (k, t_k);
            }
            ahead = ahead.saturating_mul(2);
        }
    }

    /// Is the grid where work stopped at `t`: t_k at or before it, the next point after it?
    fn is_sound(&self, h_max: f64) -> bool {
        [self.t0, self.psi, self.t].iter().all(|x| x.is_finite()) && self.at(self.k, h_max) <= self.t && self.next(h_max).1 > self.t
    }
}

/// Steps taken and not worked out: from `from` (where the heading and the fixes stand) over `h`
/// to `to`. One step of h from t is exactly (t, h, t + h), as an eager step evaluates it; steps
/// taken one after another without a read merge into one span, up to `limit`: one call's work
/// ([`MAX_INTERNAL_STEPS`] internal steps) from `from`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pending {
    from: f64,
    h: f64,
    to: f64,
    limit: f64,
}

impl Pending {
    fn step(values: &Values, t: f64, h: f64) -> Self {
        let dt = MotherSubmarine::internal_step(values).map_or(f64::INFINITY, |(dt, _)| dt);
        Pending { from: t, h, to: t + h, limit: t + MAX_INTERNAL_STEPS * dt }
    }

    /// Takes the step of h from t after it into the span, if within the limit.
    #[inline]
    fn then(&mut self, t: f64, h: f64) -> bool {
        let to = t + h;
        let within = to <= self.limit;
        if within {
            (self.h, self.to) = (to - self.from, to);
        }
        within
    }
}

/// How far, relative to the time, the time worked out last may lie from where the next steps
/// begin in a serialised state: a span ends at t + h, the clock's next time is t_0 + n h, a few
/// roundings apart.
const WORKED_OUT_SLACK: f64 = 1.0 / (1u64 << 40) as f64;

fn fix_schedule(v: &Values) -> FixSchedule {
    FixSchedule {
        period: v.get(V::fix_period.idx()),
        sigma: v.get(V::fix_sigma.idx()),
        latency: v.get(V::fix_latency.idx()),
        dropout: v.get(V::fix_dropout.idx()),
        seed: v.get_int(V::fix_seed.idx()),
    }
}

impl MotherSubmarine {
    /// The heading of the motion `k` (of speed `u`) on the branch nearest to `previous`, or
    /// `previous` where the target is too slow to have a course.
    fn heading_towards(k: &Kinematics, u: f64, previous: f64) -> f64 {
        if u >= U_MIN {
            unwrap_towards(k.y_dot, k.x_dot, previous).0
        } else {
            previous
        }
    }

    /// The segment path follows eq. (41)'s tunable parameters, where it starts.
    fn sync_paths(&mut self, values: &Values) {
        if let Some(paths) = &mut self.paths {
            let start = Segments::start_of(&figure_eight(values));
            paths.iter_mut().for_each(|p| p.restart_from(start));
        }
    }

    /// The outputs of the motion `k` of speed `u` (`k.speed()`, computed once).
    fn write_outputs(&self, values: &mut Values, k: &Kinematics, u: f64) {
        values.set(V::x.idx(), k.x);
        values.set(V::y.idx(), k.y);
        values.set(V::psi.idx(), self.psi);
        values.set(V::U.idx(), u);
        values.set(V::r.idx(), k.yaw_rate());
        let (x, y, t_fix) = self.fixes.last.map_or((0.0, 0.0, -1.0), |f| (f.x, f.y, f.t));
        values.set(V::x_fix.idx(), x);
        values.set(V::y_fix.idx(), y);
        values.set(V::t_fix.idx(), t_fix);
        values.set(V::n_fix.idx(), self.fixes.count as f64);
    }

    /// Takes in the fixes delivered by time `t`.
    fn receive_fixes(&mut self, values: &Values, t: f64) {
        let fig = figure_eight(values);
        let mut path = self.paths.as_mut().map(|p| &mut p[1]);
        let position = |t_k: f64| {
            let k = match path.as_mut() {
                Some(p) => p.at(t_k).0,
                None => fig.at(t_k),
            };
            (k.x, k.y)
        };
        self.fixes.advance(&fix_schedule(values), t, position);
    }

    /// A new span with the step of h from t, once the one before (if any) is worked out.
    #[inline(never)]
    fn start_span(&mut self, values: &Values, t: f64, h: f64) {
        if let Some(span) = self.pending.take() {
            self.work_out(values, span);
        }
        self.pending = Some(Pending::step(values, t, h));
    }

    /// Works out the steps of `span` with the parameters in `values`: the heading tracked on
    /// the grid points up to its end ([`Grid`]), the fixes delivered by its end. The motion at
    /// its end and its speed.
    #[inline(never)]
    fn work_out(&mut self, values: &Values, span: Pending) -> (Kinematics, f64) {
        self.sync_paths(values);
        let (k, u) = match &mut self.paths {
            Some(p) => {
                // The heading is the path's own integral of r: continuous, nothing to unwrap.
                let (k, psi) = p[0].at(span.to);
                self.psi = psi;
                (k, k.speed())
            }
            None => {
                let fig = figure_eight(values);
                let h_max = values.get(V::h_max.idx());
                let grid = &mut self.grid;
                loop {
                    let (next, t) = grid.next(h_max);
                    if !(t <= span.to) {
                        break;
                    }
                    let k = fig.at(t);
                    grid.psi = Self::heading_towards(&k, k.speed(), grid.psi);
                    grid.k = next;
                }
                let k = fig.at(span.to);
                let u = k.speed();
                self.psi = Self::heading_towards(&k, u, grid.psi);
                (k, u)
            }
        };
        self.grid.t = span.to;
        self.receive_fixes(values, span.to);
        (k, u)
    }
}

impl Model for MotherSubmarine {
    const MODEL_NAME: &'static str = "MotherSubmarine";
    const DESCRIPTION: &'static str =
        "The manoeuvring mother submarine of Xu, Wang, Zhang (2015), eq. (41) or a seeded segment manoeuvre: position and heading of the target, and its acoustic fixes";
    const VERSION: &'static str = "1.0.0";
    const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 300.0, 0.01);
    const DOCUMENTATION_HTML: &'static str = include_str!("mother_submarine.html");
    const OUTPUTS_READ_LATER: bool = true;
    const DEFERS_STEP: bool = true;

    fn variables() -> &'static [Variable] {
        V::ALL
    }

    fn new() -> Self {
        MotherSubmarine {
            psi: 0.0,
            grid: Grid { t0: 0.0, k: 0, psi: 0.0, t: 0.0 },
            fixes: Receiver { next: 0, count: 0, last: None },
            paths: None,
            pending: None,
        }
    }

    fn initialize(&mut self, values: &mut Values, t0: f64) -> Result<(), ModelError> {
        self.paths = segments(values).map(|p| [p, p]);
        let k = match &mut self.paths {
            Some(p) => {
                let (k, psi) = p[0].at(t0);
                self.psi = psi;
                k
            }
            None => {
                let k = figure_eight(values).at(t0);
                self.psi = if k.speed() >= U_MIN { k.y_dot.atan2(k.x_dot) } else { 0.0 };
                k
            }
        };
        self.grid = Grid { t0, k: 0, psi: self.psi, t: t0 };
        self.fixes = Receiver::new(&fix_schedule(values), t0);
        self.receive_fixes(values, t0);
        self.pending = None;
        self.write_outputs(values, &k, k.speed());
        Ok(())
    }

    /// The heading is tracked on the grid of h_max, and a step takes in every fix
    /// delivered during it: the smaller of the two sets the work.
    fn internal_step(values: &Values) -> Option<(f64, &'static str)> {
        let (h_max, period) = (values.get(V::h_max.idx()), values.get(V::fix_period.idx()));
        Some(if h_max <= period { (h_max, "h_max") } else { (period, "fix_period") })
    }

    /// Takes note of the step; [`Model::outputs_after_step`] works it out. Steps taken without
    /// a read in between are worked out as one span, except that no span grows beyond one
    /// call's work: the span before this step is then worked out here.
    #[inline]
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        if !self.pending.as_mut().is_some_and(|span| span.then(t, h)) {
            self.start_span(values, t, h);
        }
        Ok(())
    }

    fn outputs_after_step(&mut self, values: &mut Values, _t: f64) -> Result<(), ModelError> {
        if let Some(span) = self.pending.take() {
            let (k, u) = self.work_out(values, span);
            self.write_outputs(values, &k, u);
        }
        Ok(())
    }

    fn save(&self, out: &mut StateWriter) {
        out.bool(self.pending.is_some());
        if let Some(p) = self.pending {
            out.f64s(&[p.from, p.h, p.to]);
        }
        out.f64(self.psi);
        out.f64s(&[self.grid.t0, self.grid.psi, self.grid.t]);
        out.u64(self.grid.k);
        out.u64(self.fixes.next);
        out.u64(self.fixes.count);
        out.bool(self.fixes.last.is_some());
        if let Some(f) = self.fixes.last {
            out.u64(f.k);
            out.f64s(&[f.t, f.x, f.y]);
        }
    }

    fn load(&mut self, values: &Values, t: Option<f64>, input: &mut StateReader) -> Result<(), String> {
        let pending = if input.bool()? {
            let mut span = [0.0; 3];
            input.f64s_into(&mut span)?;
            let p = Pending::step(values, span[0], span[1]);
            Some(Pending { to: span[2], ..p })
        } else {
            None
        };
        let psi = input.f64()?;
        let mut grid = [0.0; 3];
        input.f64s_into(&mut grid)?;
        let grid = Grid { t0: grid[0], psi: grid[1], t: grid[2], k: input.u64()? };
        let (next, count) = (input.u64()?, input.u64()?);
        let last = if input.bool()? {
            let k = input.u64()?;
            let mut txy = [0.0; 3];
            input.f64s_into(&mut txy)?;
            Some(Fix { k, t: txy[0], x: txy[1], y: txy[2] })
        } else {
            None
        };
        let fixes = Receiver { next, count, last };
        // The heading and the fixes stand where the steps not worked out begin.
        let at = |t: f64| pending.map_or(t, |p| p.from);
        // The time worked out last is where the steps not worked out begin (within the few
        // roundings by which a span's end and the clock's next time differ), and on eq. (41)
        // the heading grid ends there, which also bounds the work of the next read.
        let figure = values.get_int(V::manoeuvre.idx()) == 0;
        let h_max = values.get(V::h_max.idx());
        let grid_sound = [grid.t0, grid.psi, grid.t].iter().all(|x| x.is_finite())
            && (!figure || grid.is_sound(h_max))
            && t.is_none_or(|t| (grid.t - at(t)).abs() <= at(t).abs().max(1.0) * WORKED_OUT_SLACK);
        if !psi.is_finite() || !grid_sound || t.is_some_and(|t| !fixes.is_consistent_at(&fix_schedule(values), at(t))) {
            return Err(
                "the serialised MotherSubmarine state is not consistent with its time (a non-finite heading, a heading grid that does not end there, or fixes that are not the ones made by then)"
                    .into(),
            );
        }
        if let Some(p) = pending {
            let sound = t.is_some_and(|t| (p.to - t).abs() <= 1e-9 * t.abs().max(1.0))
                && [p.from, p.h, p.to].iter().all(|x| x.is_finite())
                && p.h > 0.0
                && (p.from + p.h - p.to).abs() <= 1e-9 * p.to.abs().max(1.0)
                && p.h <= (p.limit - p.from) * (1.0 + 1e-9);
            if !sound {
                return Err(format!(
                    "the serialised MotherSubmarine state holds steps from {} over {} to {} that cannot be worked out at its time",
                    p.from, p.h, p.to
                ));
            }
        }
        self.psi = psi;
        self.grid = grid;
        self.fixes = fixes;
        self.pending = pending;
        self.paths = segments(values).map(|p| [p, p]);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
