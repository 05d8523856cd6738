//! The version-neutral instance, what Reference-FMUs' cosimulation.c is to its two function
//! files: the model, its values, the phase of the state machine, the clock, and every
//! operation both FMI versions share (set up, initialise, get, set, step, terminate, reset,
//! save and restore). An adapter checks which calls its version allows in which [`Phase`],
//! translates the C arguments, calls these and reports a [`Fail`] with its own status and
//! logger; nothing here knows of either C API.

use super::clock::Clock;
use super::model::{too_long_a_step, Model, ModelError, Values};
use super::variable::{Causality, SetPhase, VarType, Variable};

/// The phases of an instance: the union of both versions' co-simulation states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    /// Between communication steps (FMI 2.0 StepComplete, FMI 3.0 Step Mode).
    Step,
    /// After a discarded step, at its last successful time (FMI 2.0 StepFailed; FMI 3.0 stays
    /// in Step Mode there).
    StepDiscarded,
    Terminated,
    /// The model failed; its state is the last good one.
    Error,
    /// A panic was caught: only freeing the instance is left.
    Fatal,
}

impl Phase {
    pub const ALL: [Phase; 7] =
        [Phase::Instantiated, Phase::Initialization, Phase::Step, Phase::StepDiscarded, Phase::Terminated, Phase::Error, Phase::Fatal];

    pub fn code(self) -> u64 {
        self as u64
    }

    pub fn from_code(code: u64) -> Option<Phase> {
        Phase::ALL.get(code as usize).copied()
    }

    /// Which variables may be set in this phase.
    fn set_phase(self) -> SetPhase {
        match self {
            Phase::Instantiated => SetPhase::Instantiated,
            Phase::Initialization => SetPhase::Initialization,
            Phase::Step | Phase::StepDiscarded => SetPhase::Step,
            _ => SetPhase::Other,
        }
    }
}

/// How a call failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Fail {
    /// A call or an argument refused: nothing changed (status Error).
    Refused(String),
    /// A step the model could not complete: the instance stands at its last successful time
    /// (status Discard).
    Discard(String),
    /// The model failed: the instance is in [`Phase::Error`] (status Error).
    Error(String),
}

impl Fail {
    pub fn message(&self) -> &str {
        match self {
            Fail::Refused(m) | Fail::Discard(m) | Fail::Error(m) => m,
        }
    }
}

/// Everything an FMU state holds: a copy of this is the whole of GetFMUState.
#[derive(Clone)]
pub struct Core<M: Model> {
    pub model: M,
    pub values: Values,
    pub phase: Phase,
    pub clock: Clock,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Values were set since the outputs were last computed.
    pub dirty: bool,
    /// The outputs are due from the step just taken ([`Model::OUTPUTS_READ_LATER`]) and no
    /// value was set since: [`Model::outputs_after_step`] computes them.
    pub after_step: bool,
    pub last_successful_time: f64,
}

impl<M: Model> Core<M> {
    pub fn fresh() -> Self {
        Core {
            model: M::new(),
            values: Values::start(M::variables()),
            phase: Phase::Instantiated,
            clock: Clock::at(0.0),
            start_time: 0.0,
            stop_time: None,
            dirty: true,
            after_step: false,
            last_successful_time: 0.0,
        }
    }

    /// Has the model been initialised (so that its own state belongs to the clock's time)?
    pub fn is_initialised(&self) -> bool {
        !matches!(self.phase, Phase::Instantiated | Phase::Initialization)
    }
}

/// What a value reference of a get names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// The independent variable (FMI 3.0's value reference 0).
    Time,
    /// The variable at this index of the declaration.
    Var(usize),
}

/// One instance, version-neutral.
pub struct Instance<M: Model> {
    pub core: Core<M>,
    /// The indices of the values a model computes (neither parameters nor inputs): the only
    /// ones a step or an update of the outputs writes ([`Model::do_step`]).
    computed: Box<[usize]>,
    /// The computed values before a computation that may fail, so that a failure puts them
    /// back (allocated once: a step allocates nothing).
    scratch: Box<[f64]>,
    /// A model that defers its step ([`Model::DEFERS_STEP`]) as it stood before its pending
    /// steps were worked out, so that a read whose work fails leaves the instance as it was,
    /// the steps still pending. On the heap, and only for such a model: the others' instances
    /// stay the size of one model.
    model_before: Option<Box<M>>,
}

impl<M: Model> Default for Instance<M> {
    fn default() -> Self {
        let computed: Box<[usize]> = M::variables().iter().enumerate().filter(|(_, v)| is_computed(v)).map(|(i, _)| i).collect();
        Instance { core: Core::fresh(), scratch: vec![0.0; computed.len()].into(), computed, model_before: M::DEFERS_STEP.then(|| Box::new(M::new())) }
    }
}

fn is_computed(var: &Variable) -> bool {
    !matches!(var.causality, Causality::Parameter | Causality::Input)
}

/// Puts the computed values aside into `scratch`.
fn back_up(values: &Values, computed: &[usize], scratch: &mut [f64]) {
    let all = values.as_slice();
    for (kept, &i) in scratch.iter_mut().zip(computed) {
        *kept = all[i];
    }
}

/// Puts back what [`back_up`] put aside.
fn put_back(values: &mut Values, computed: &[usize], scratch: &[f64]) {
    let all = values.as_mut_slice();
    for (&kept, &i) in scratch.iter().zip(computed) {
        all[i] = kept;
    }
}

/// Every computed value (at `computed`) must be finite: an FMU never reports OK with a NaN.
fn check_computed<M: Model>(values: &Values, computed: &[usize]) -> Result<(), ModelError> {
    let all = values.as_slice();
    match computed.iter().find(|&&i| !all[i].is_finite()) {
        None => Ok(()),
        Some(&i) => Err(ModelError::Error(format!("{} became {}", M::variables()[i].name, all[i]))),
    }
}

/// The variable at `idx`, if it is of type `ty`.
#[inline]
pub fn variable<M: Model>(idx: usize, ty: VarType) -> Result<&'static Variable, String> {
    match M::variables().get(idx) {
        Some(var) if var.ty == ty => Ok(var),
        _ => Err(not_a_variable::<M>(idx, ty)),
    }
}

#[cold]
fn not_a_variable<M: Model>(idx: usize, ty: VarType) -> String {
    let vars = M::variables();
    match vars.get(idx) {
        None => format!("unknown value reference {idx} (this model has 0..{})", vars.len()),
        Some(var) => format!("value reference {idx} ({}) has type {}, not {}", var.name, var.ty.name(), ty.name()),
    }
}

/// A new value checked against its declaration (finite, within min and max).
#[inline]
pub fn check_value(var: &Variable, value: f64) -> Result<(), String> {
    let within = value.is_finite() && var.min.is_none_or(|min| value >= min) && var.max.is_none_or(|max| value <= max);
    if within {
        Ok(())
    } else {
        Err(refused_value(var, value))
    }
}

#[cold]
fn refused_value(var: &Variable, value: f64) -> String {
    if !value.is_finite() {
        format!("{} = {value} refused: not a finite number", var.name)
    } else if var.min.is_some_and(|min| value < min) {
        format!("{} = {value} refused: below its minimum {}", var.name, var.min.unwrap_or_default())
    } else {
        format!("{} = {value} refused: above its maximum {}", var.name, var.max.unwrap_or_default())
    }
}

/// A model step with its outputs checked: OK only with every output finite; a discarded step
/// (the model and its outputs at the last successful time) only with those finite too, else it
/// is an error.
fn checked_step<M: Model>(model: &mut M, values: &mut Values, computed: &[usize], t: f64, h: f64) -> Result<(), ModelError> {
    match model.do_step(values, t, h) {
        Ok(()) => check_computed::<M>(values, computed),
        Err(discard @ ModelError::Discard { .. }) => check_computed::<M>(values, computed).and(Err(discard)),
        Err(e) => Err(e),
    }
}

/// The tolerance of an experiment: a finite number, zero or more (these FMUs have no
/// error-controlled solver, so its value is not used).
pub fn check_tolerance(tolerance: f64) -> Result<(), String> {
    if tolerance.is_finite() && tolerance >= 0.0 {
        Ok(())
    } else {
        Err(format!("tolerance = {tolerance} must be a finite number, zero or more"))
    }
}

#[cold]
fn could_not_compute(why: &str, deferred: bool) -> String {
    if deferred {
        format!(
            "could not work out the steps taken since the outputs were last computed: {why}; the instance is as it was before this call, \
those steps still pending (reset it, or set an FMU state saved before them)"
        )
    } else {
        format!("could not compute the outputs: {why}")
    }
}

/// Why a communication step from `t` over `h` is refused (the checks of [`Instance::do_step`],
/// in order), out of line so that the common path stays short.
#[cold]
fn refused_step(clock: &Clock, stop_time: Option<f64>, t: f64, h: f64) -> String {
    let now = clock.now();
    if !(h.is_finite() && h > 0.0) {
        format!("communicationStepSize = {h} must be a positive number")
    } else if !t.is_finite() || (t - now).abs() > clock.tolerance(h) {
        format!("currentCommunicationPoint = {t:.17} does not match the FMU's time {now:.17} (difference {:e})", t - now)
    } else if let Some(stop) = stop_time.filter(|&stop| now + h > stop + clock.tolerance(h)) {
        format!("a step to {} goes beyond stopTime = {stop}", now + h)
    } else {
        format!("communicationStepSize = {h:e} is below the resolution of the time {now} (t + h = t)")
    }
}

impl<M: Model> Instance<M> {
    pub fn phase(&self) -> Phase {
        self.core.phase
    }

    pub fn now(&self) -> f64 {
        self.core.clock.now()
    }

    pub fn reset(&mut self) {
        self.core = Core::fresh();
    }

    /// The experiment: its tolerance (if given), start and stop time.
    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), Fail> {
        if let Some(tol) = tolerance {
            check_tolerance(tol).map_err(Fail::Refused)?;
        }
        if !start.is_finite() {
            return Err(Fail::Refused(format!("startTime = {start} is not finite")));
        }
        if let Some(stop) = stop.filter(|&stop| !(stop.is_finite() && stop >= start)) {
            return Err(Fail::Refused(format!("stopTime = {stop} must be finite and not before startTime = {start}")));
        }
        let core = &mut self.core;
        core.start_time = start;
        core.stop_time = stop;
        core.clock = Clock::at(start);
        core.last_successful_time = start;
        core.dirty = true;
        core.after_step = false;
        Ok(())
    }

    pub fn enter_initialization(&mut self) {
        self.core.phase = Phase::Initialization;
        self.core.dirty = true;
        self.core.after_step = false;
    }

    /// Initialises the model (again, with the values now set) and moves to Step. A failure
    /// leaves the instance in Initialization, so that a master can correct a parameter.
    pub fn exit_initialization(&mut self) -> Result<(), Fail> {
        self.core.dirty = true;
        self.core.after_step = false;
        self.update_outputs().map_err(|e| Fail::Refused(format!("initialisation failed: {}", e.message())))?;
        self.core.clock = Clock::at(self.core.start_time);
        self.core.phase = Phase::Step;
        Ok(())
    }

    pub fn terminate(&mut self) {
        self.core.phase = Phase::Terminated;
    }

    /// Brings the outputs up to date before they are read (lazy, like Reference-FMUs' dirty
    /// flag). The new values are checked before they are kept: if the model fails, or an
    /// output is not finite, every value is put back and the outputs stay out of date, so that
    /// no later call (in this phase or after Terminate) can return them. A failed step leaves
    /// the model as it was ([`Model::do_step`]), so in Error too the outputs are those of the
    /// last communication point with the inputs now set. A model that defers its step is put
    /// back too, its steps still pending: a failed read changes nothing, and fails again the
    /// same way until the instance is reset or given an FMU state.
    pub fn update_outputs(&mut self) -> Result<(), ModelError> {
        if !self.core.dirty {
            return Ok(());
        }
        let core = &mut self.core;
        back_up(&core.values, &self.computed, &mut self.scratch);
        let before = self.model_before.as_deref_mut().filter(|_| M::DEFERS_STEP && core.after_step);
        let deferred = before.is_some();
        if let Some(before) = before {
            before.clone_from(&core.model);
        }
        let result = match core.phase {
            Phase::Initialization => core.model.initialize(&mut core.values, core.start_time),
            Phase::Step | Phase::StepDiscarded | Phase::Terminated | Phase::Error if core.after_step => {
                core.model.outputs_after_step(&mut core.values, core.clock.now())
            }
            Phase::Step | Phase::StepDiscarded | Phase::Terminated | Phase::Error => {
                core.model.refresh_outputs(&mut core.values, core.clock.now())
            }
            // Nothing may be read before initialisation, or after a panic.
            Phase::Instantiated | Phase::Fatal => return Ok(()),
        }
        .and_then(|()| check_computed::<M>(&core.values, &self.computed));
        match result {
            Ok(()) => (core.dirty, core.after_step) = (false, false),
            Err(_) => {
                put_back(&mut core.values, &self.computed, &self.scratch);
                if let Some(before) = self.model_before.as_deref().filter(|_| deferred) {
                    core.model.clone_from(before);
                }
            }
        }
        result
    }

    /// Reads `n` values of type `ty`: `slot(i)` names the i-th (or says why it cannot be
    /// read), `write(i, x)` takes its value. Every slot is checked before anything is read.
    pub fn get(
        &mut self,
        ty: VarType,
        n: usize,
        slot: impl Fn(usize) -> Result<Slot, String>,
        mut write: impl FnMut(usize, f64),
    ) -> Result<(), Fail> {
        for i in 0..n {
            if let Slot::Var(idx) = slot(i).map_err(Fail::Refused)? {
                variable::<M>(idx, ty).map_err(Fail::Refused)?;
            }
        }
        if n > 0 {
            let deferred = M::DEFERS_STEP && self.core.after_step;
            self.update_outputs().map_err(|e| Fail::Refused(could_not_compute(e.message(), deferred)))?;
        }
        for i in 0..n {
            match slot(i).map_err(Fail::Refused)? {
                Slot::Time => write(i, self.now()),
                Slot::Var(idx) => write(i, self.core.values.get(idx)),
            }
        }
        Ok(())
    }

    /// Sets `n` values of type `ty` all or nothing: `index(i)` names the i-th variable,
    /// `value(i)` is its new value; every one is checked (type, whether it may be set now, its
    /// range) before the first is written.
    pub fn set(
        &mut self,
        ty: VarType,
        n: usize,
        index: impl Fn(usize) -> Result<usize, String>,
        value: impl Fn(usize) -> f64,
    ) -> Result<(), Fail> {
        let phase = self.core.phase;
        for i in 0..n {
            let checked = index(i).and_then(|idx| variable::<M>(idx, ty)).and_then(|var| {
                if !var.settable_in(phase.set_phase()) {
                    return Err(format!(
                        "{} (causality {:?}, variability {:?}) cannot be set in {phase:?}",
                        var.name, var.causality, var.variability
                    ));
                }
                check_value(var, value(i))
            });
            checked.map_err(|e| Fail::Refused(format!("{e}; no value of this call was set")))?;
        }
        if M::DEFERS_STEP && n > 0 && self.core.after_step {
            self.update_outputs().map_err(|e| {
                Fail::Refused(format!("could not work out the last step before the set: {}; no value of this call was set", e.message()))
            })?;
        }
        for i in 0..n {
            let idx = index(i).map_err(Fail::Refused)?;
            self.core.values.set(idx, value(i));
        }
        if n > 0 {
            self.core.dirty = true;
            self.core.after_step = false;
        }
        Ok(())
    }

    /// A communication step from `t` over `h`. Refused (nothing changed) when `h` is not a
    /// positive number, `t` is not the instance's time, the step goes beyond the stop time or
    /// below the time's resolution, or it would take more internal work than one call may
    /// ([`Model::internal_step`]).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Fail> {
        let core = &mut self.core;
        let now = core.clock.now();
        // Comparisons that a NaN or an infinity fails: h positive and finite, t within the
        // tolerance of the clock (so finite).
        let tolerance = core.clock.tolerance(h);
        let refused = !(h > 0.0 && h < f64::INFINITY)
            || !((t - now).abs() <= tolerance)
            || core.stop_time.is_some_and(|stop| now + h > stop + tolerance)
            || now + h == now;
        if refused {
            return Err(Fail::Refused(refused_step(&core.clock, core.stop_time, t, h)));
        }
        if let Some(why) = too_long_a_step(h, M::internal_step(&core.values)) {
            return Err(Fail::Refused(why));
        }
        const { assert!(!M::DEFERS_STEP || M::OUTPUTS_READ_LATER, "a model that defers its step reads its outputs later") };
        let result = if M::DEFERS_STEP {
            // The step writes no value: nothing to back up, nothing to check yet.
            core.model.do_step(&mut core.values, now, h)
        } else {
            back_up(&core.values, &self.computed, &mut self.scratch);
            checked_step(&mut core.model, &mut core.values, &self.computed, now, h)
        };
        match result {
            Ok(()) => {
                core.clock.advance(h);
                core.last_successful_time = core.clock.now();
                core.dirty = M::OUTPUTS_READ_LATER;
                core.after_step = M::OUTPUTS_READ_LATER;
                Ok(())
            }
            Err(ModelError::Discard { message, last_successful_time }) => {
                // The model, its outputs and the time all stand at the last successful time
                // (FMI 2.0, section 4.2.2): what a get and the status functions report agree.
                core.phase = Phase::StepDiscarded;
                core.clock = Clock::at(last_successful_time);
                core.last_successful_time = last_successful_time;
                (core.dirty, core.after_step) = (false, false);
                Err(Fail::Discard(format!("step from t = {now} with h = {h} not completed: {message}")))
            }
            Err(ModelError::Error(message)) => {
                if !M::DEFERS_STEP {
                    put_back(&mut core.values, &self.computed, &self.scratch);
                }
                core.phase = Phase::Error;
                Err(Fail::Error(format!("step from t = {now} with h = {h} failed: {message}")))
            }
        }
    }
}
