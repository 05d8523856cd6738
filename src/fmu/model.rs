//! The small interface a model implements to become an FMU, in either FMI version: its
//! variables, its start, its step and its state. Nothing here knows of FMI's C API.

use super::state_io::{StateReader, StateWriter};
use super::variable::Variable;

/// The values of all of a model's variables, indexed by value reference.
///
/// Integers and Booleans are held as `f64` too (exact for every `i32`; Booleans as 0 or 1),
/// so that one flat store, copied whole for an FMU state, serves every type.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(Vec<f64>);

impl Values {
    /// The start values of a declaration.
    pub fn start(vars: &[Variable]) -> Self {
        Values(vars.iter().map(|v| v.start).collect())
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }

    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.0
    }

    #[inline]
    pub fn get(&self, idx: usize) -> f64 {
        self.0[idx]
    }

    #[inline]
    pub fn set(&mut self, idx: usize, value: f64) {
        self.0[idx] = value;
    }

    #[inline]
    pub fn get_bool(&self, idx: usize) -> bool {
        self.0[idx] != 0.0
    }

    #[inline]
    pub fn get_int(&self, idx: usize) -> i32 {
        self.0[idx] as i32
    }
}

/// How a model step (or initialisation) can fail.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// The step could not be completed; the model stopped at `last_successful_time`: its state
    /// and the outputs it wrote into the values are those at that time (FMI: fmi2Discard; the
    /// master may restore an earlier state and retry with a smaller step).
    Discard { message: String, last_successful_time: f64 },
    /// The model cannot go on (FMI: fmi2Error).
    Error(String),
}

impl ModelError {
    pub fn message(&self) -> &str {
        match self {
            ModelError::Discard { message, .. } => message,
            ModelError::Error(message) => message,
        }
    }
}

/// The text a model returns when a value it computed is not finite.
pub fn check_finite(what: &str, value: f64, t: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::Error(format!("{what} became {value} at t = {t}")))
    }
}

/// A model, free of any FMI detail: its variables, its start, its step and its state.
///
/// The FMI layer owns the [`Values`] (every variable, indexed by value reference) and passes
/// them in; the model keeps whatever internal state it needs in `Self`.
pub trait Model: Clone + Send + 'static {
    /// `modelName` and `modelIdentifier` (the binary is `<MODEL_NAME>.so`).
    const MODEL_NAME: &'static str;
    /// One sentence for the model description.
    const DESCRIPTION: &'static str;
    /// The model's version, written into the model description (part of its GUID).
    const VERSION: &'static str;
    /// The default experiment: start, stop, step size.
    const DEFAULT_EXPERIMENT: (f64, f64, f64);
    /// An HTML fragment for documentation/index.html: what the model is, its equations.
    const DOCUMENTATION_HTML: &'static str = "";
    /// Whether [`Model::do_step`] leaves the outputs to [`Model::refresh_outputs`]: the layer
    /// then computes them when they are first read after the step (with the inputs set by
    /// then, as for any read after a set). For a model with direct feed-through whose master
    /// sets the next inputs before it reads: the outputs with the old inputs would be computed
    /// for nothing.
    const OUTPUTS_READ_LATER: bool = false;
    /// Whether [`Model::do_step`] only takes note of the step and leaves all its work to
    /// [`Model::outputs_after_step`], for a model without inputs whose outputs are a function of
    /// time and its parameters (a trajectory): a master that steps more often than it reads
    /// pays for the reads only. Such a step writes no value, so the layer neither backs the
    /// values up nor checks them around it: they are checked when the outputs are computed.
    /// The layer has the step worked out before a value is set (so that a tunable parameter
    /// takes effect from the communication point on, as after an eager step). The model bounds
    /// the work it leaves for one read by [`MAX_INTERNAL_STEPS`], and saves the steps it has
    /// not worked out with its state. Needs [`Model::OUTPUTS_READ_LATER`].
    const DEFERS_STEP: bool = false;

    /// The declaration, in value-reference order.
    fn variables() -> &'static [Variable];

    /// A model in its start state (before parameters are applied).
    fn new() -> Self;

    /// Compute the internal state and every output at `t0` from the parameters and inputs in
    /// `values`. Called in Initialization Mode (possibly more than once) and when it ends.
    fn initialize(&mut self, values: &mut Values, t0: f64) -> Result<(), ModelError>;

    /// Advance from `t` to `t + h` with the inputs in `values` held, and write the outputs.
    /// On [`ModelError::Error`] the model's own state must be left as it was at `t` (the
    /// layer puts the values back); on [`ModelError::Discard`] it is the state at the last
    /// successful time. Here and in the other computations, a model writes only the values it
    /// computes (outputs and locals), never a parameter or an input: those are what the layer
    /// backs up and checks.
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<(), ModelError>;

    /// The internal step that sets the work of one [`Model::do_step`], and the name of the
    /// parameter that sets it: a step of h takes about h / internal step units of work. The
    /// layer refuses a communication step that would take more than [`MAX_INTERNAL_STEPS`] of
    /// them, so that no call can keep the importer waiting, whatever its arguments. `None`: the
    /// work of a step does not grow with h.
    fn internal_step(_values: &Values) -> Option<(f64, &'static str)> {
        None
    }

    /// Recompute outputs with direct feed-through after inputs were set between steps.
    /// Models whose outputs have no direct feed-through keep the default.
    fn refresh_outputs(&mut self, _values: &mut Values, _t: f64) -> Result<(), ModelError> {
        Ok(())
    }

    /// With [`Model::OUTPUTS_READ_LATER`]: the outputs at the end of a step, computed when they
    /// are first read after it if no value was set in between (with the inputs of the step).
    /// By default those of [`Model::refresh_outputs`]; a model whose outputs at the end of a
    /// step differ from those after a set (e.g. a new sample is a measurement) tells them apart.
    fn outputs_after_step(&mut self, values: &mut Values, t: f64) -> Result<(), ModelError> {
        self.refresh_outputs(values, t)
    }

    /// Write the internal state (everything beyond `values`) for a serialised FMU state.
    fn save(&self, out: &mut StateWriter);

    /// Read back what [`Model::save`] wrote; `values` (already restored) holds the parameters
    /// the model may need to rebuild what it derived from them, and `t` is the time of the
    /// restored state once the model has been initialised (`None` before: initialisation will
    /// compute the model's state afresh). The bytes may come from another build or a hand
    /// edit: refuse a state the model could not have reached (not finite, inconsistent with
    /// `values` or `t`).
    fn load(&mut self, values: &Values, t: Option<f64>, input: &mut StateReader) -> Result<(), String>;
}

/// The most internal steps one doStep may take (see [`Model::internal_step`]). At the cost of
/// the dearest model's internal step (about 1.2 us, the paper's controller) that is about 0.1 s
/// of work per call on a 2019-era x86-64 core.
pub const MAX_INTERNAL_STEPS: f64 = 1e5;

/// Why a communication step of `h` would take too much work for one call, if it would.
#[inline]
pub fn too_long_a_step(h: f64, internal: Option<(f64, &'static str)>) -> Option<String> {
    let (dt, name) = internal?;
    let steps = h / dt;
    (steps > MAX_INTERNAL_STEPS).then(|| too_much_work(h, steps, dt, name))
}

#[cold]
fn too_much_work(h: f64, steps: f64, dt: f64, name: &str) -> String {
    format!(
        "communicationStepSize = {h} s would take {steps:.3e} internal steps of {name} = {dt} s; one call takes at most \
{MAX_INTERNAL_STEPS:.0e} of them ({} s): take smaller communication steps or a larger {name}",
        MAX_INTERNAL_STEPS * dt
    )
}
