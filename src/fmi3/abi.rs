//! The FMI 3.0 Co-Simulation entry points, generic over the model: thin translations of the
//! C API (the official signatures, through fmi-sys's bindgen of fmi3FunctionTypes.h) onto the
//! core ([`crate::fmu::Instance`]). Every function checks the instance pointer and the state
//! table ([`super::calls`]), checks its arguments, and runs inside the panic guard.
//! [`crate::export_fmi3!`] instantiates them for one model in a cdylib.
//!
//! Value references: FMI 3.0 VR = FMI 2.0 VR + 1; 0 is `time` (a Float64 that may be read).
//!
//! # Safety
//! Every function is `unsafe` for one reason: its pointer arguments come from an FMI importer
//! and must be what the FMI 3.0 standard says (an instance of this binary, arrays of the given
//! lengths). Null pointers and instances or FMU states of another model are refused; dangling
//! ones cannot be.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, CStr};
use std::ptr::null_mut;
use std::slice;

use fmi::fmi3::binding;

use super::calls::{self, mode, Call};
use super::description;
use super::instance::{instance_tag, snapshot_tag, Instance, Logger, Snapshot, Status, ERROR, FATAL, OK, SERIAL_HEADER};
use crate::fmu::guard::{guarded, panic_text, silence_panics};
use crate::fmu::log::{Category, LogFilter};
use crate::fmu::tagged::Tagged;
use crate::fmu::{saved, Model, Slot, VarType};

/// Runs `f` on the instance behind `ptr` after the state check; catches panics (fmi3Fatal,
/// logged). `name` is the function's own name for messages.
unsafe fn with_instance<M: Model>(ptr: binding::fmi3Instance, name: &str, call: Call, f: impl FnOnce(&mut Instance<M>) -> Status) -> Status {
    let Some(tagged) = Instance::<M>::from_ptr(ptr) else { return ERROR };
    let inst = &mut tagged.value;
    let phase = inst.fmu.phase();
    if !call.allows(phase) {
        return not_allowed(inst, name);
    }
    if inst.log.enabled(Category::Calls) {
        log_call(inst, name);
    }
    let raw: *mut Instance<M> = inst;
    match guarded(|| f(&mut *raw)) {
        Ok(s) => s,
        Err(payload) => caught(&mut *raw, name, payload),
    }
}

// The rare branches of every call, out of line: the common path stays short.
#[cold]
fn not_allowed<M: Model>(inst: &Instance<M>, name: &str) -> Status {
    inst.error(name, &format!("not allowed in {}", mode(inst.fmu.phase())))
}

#[cold]
fn log_call<M: Model>(inst: &Instance<M>, name: &str) {
    inst.log(OK, Category::Calls, &format!("{name} (in {})", mode(inst.fmu.phase())));
}

#[cold]
fn caught<M: Model>(inst: &mut Instance<M>, name: &str, payload: Box<dyn std::any::Any + Send>) -> Status {
    inst.fatal(name, &format!("internal error (caught panic): {}", panic_text(&*payload)))
}

unsafe fn c_str<'a>(p: binding::fmi3String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        CStr::from_ptr(p).to_str().ok()
    }
}

pub fn get_version() -> *const c_char {
    binding::fmi3Version.as_ptr() as *const c_char
}

/// fmi3InstantiateCoSimulation: NULL, with a message through the logger, for a wrong token,
/// Event Mode asked for, or a missing name. `loggingOn` needs no handling: status messages are
/// always on, and call tracing only when fmi3SetDebugLogging names it.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    instance_name: binding::fmi3String,
    token: binding::fmi3String,
    _resource_path: binding::fmi3String,
    _visible: bool,
    _logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const binding::fmi3ValueReference,
    _n_required_intermediate_variables: usize,
    env: binding::fmi3InstanceEnvironment,
    log_message: binding::fmi3LogMessageCallback,
    _intermediate_update: binding::fmi3IntermediateUpdateCallback,
) -> binding::fmi3Instance {
    silence_panics();
    let logger = Logger::new(log_message, env);
    let made = guarded(|| {
        c_str(instance_name).ok_or("instanceName is null or not UTF-8")?;
        let given = c_str(token).ok_or("instantiationToken is null or not UTF-8")?;
        let expected = description::instantiation_token::<M>();
        if given != expected {
            return Err(format!("instantiationToken {given} is not this binary's ({expected}): the model description and the binary come from different builds"));
        }
        if event_mode_used {
            return Err("eventModeUsed = true, but this FMU has no Event Mode (hasEventMode=\"false\")".into());
        }
        Ok(Tagged::boxed(instance_tag::<M>(), Instance::<M>::new(expected, logger)) as binding::fmi3Instance)
    });
    match made {
        Ok(Ok(ptr)) => ptr,
        Ok(Err(why)) => {
            logger.send(ERROR, Category::Error.name(), &format!("fmi3InstantiateCoSimulation: {why}"));
            null_mut()
        }
        Err(payload) => {
            logger.send(FATAL, Category::Fatal.name(), &format!("fmi3InstantiateCoSimulation: internal error (caught panic): {}", panic_text(&*payload)));
            null_mut()
        }
    }
}

/// fmi3InstantiateModelExchange and fmi3InstantiateScheduledExecution: NULL, with a message.
pub unsafe fn refuse_instantiate(env: binding::fmi3InstanceEnvironment, log: binding::fmi3LogMessageCallback, call: &str, why: &str) -> binding::fmi3Instance {
    let _ = guarded(|| Logger::new(log, env).send(ERROR, Category::Error.name(), &format!("{call}: {why}")));
    null_mut()
}

pub unsafe fn free_instance<M: Model>(ptr: binding::fmi3Instance) {
    let _ = guarded(|| {
        if let Some(tagged) = Tagged::<Instance<M>>::from_live_ptr(ptr, instance_tag::<M>()) {
            Tagged::free(tagged);
        }
    });
}

pub unsafe fn set_debug_logging<M: Model>(ptr: binding::fmi3Instance, on: bool, n: usize, categories: *const binding::fmi3String) -> Status {
    const CALL: &str = "fmi3SetDebugLogging";
    with_instance::<M>(ptr, CALL, calls::SET_DEBUG_LOGGING, |inst| {
        if n > 0 && categories.is_null() {
            return inst.error(CALL, "categories is null");
        }
        let mut names = Vec::with_capacity(n);
        for &c in if n == 0 { &[][..] } else { slice::from_raw_parts(categories, n) } {
            match c_str(c) {
                Some(name) => names.push(name),
                None => return inst.error(CALL, "a category is null or not UTF-8"),
            }
        }
        match inst.log.apply(on, names) {
            Ok(()) => OK,
            Err(name) => inst.error(CALL, &format!("unknown log category '{name}' (known: {})", LogFilter::known())),
        }
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(
    ptr: binding::fmi3Instance,
    tolerance_defined: bool,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> Status {
    const CALL: &str = "fmi3EnterInitializationMode";
    with_instance::<M>(ptr, CALL, calls::ENTER_INITIALIZATION_MODE, |inst| {
        let result = inst.fmu.setup_experiment(tolerance_defined.then_some(tolerance), start_time, stop_time_defined.then_some(stop_time));
        if result.is_ok() {
            inst.fmu.enter_initialization();
        }
        inst.report(CALL, result)
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(ptr: binding::fmi3Instance) -> Status {
    const CALL: &str = "fmi3ExitInitializationMode";
    with_instance::<M>(ptr, CALL, calls::EXIT_INITIALIZATION_MODE, |inst| {
        let result = inst.fmu.exit_initialization();
        inst.report(CALL, result)
    })
}

/// fmi3EnterStepMode leaves Event Mode, which these FMUs do not have: they are in Step Mode
/// from fmi3ExitInitializationMode on.
pub unsafe fn enter_step_mode<M: Model>(ptr: binding::fmi3Instance) -> Status {
    not_provided::<M>(ptr, "fmi3EnterStepMode", "this FMU has no Event Mode (hasEventMode=\"false\"): it is in Step Mode from fmi3ExitInitializationMode on")
}

pub unsafe fn terminate<M: Model>(ptr: binding::fmi3Instance) -> Status {
    with_instance::<M>(ptr, "fmi3Terminate", calls::TERMINATE, |inst| {
        inst.fmu.terminate();
        OK
    })
}

pub unsafe fn reset<M: Model>(ptr: binding::fmi3Instance) -> Status {
    with_instance::<M>(ptr, "fmi3Reset", calls::RESET, |inst| {
        inst.fmu.reset();
        OK
    })
}

/// What an FMI 3.0 value reference names: 0 is time, the others are the declaration's one
/// place down.
fn slot<M: Model>(vr: u32) -> Result<Slot, String> {
    let vars = M::variables();
    match vr {
        0 => Ok(Slot::Time),
        vr if (vr as usize) <= vars.len() => Ok(Slot::Var(vr as usize - 1)),
        vr => Err(format!("unknown value reference {vr} (this model has 0..={})", vars.len())),
    }
}

/// The value references and values of a get or set: `None` when there is nothing to do;
/// an error when an array is null or the lengths differ (every variable is a scalar).
unsafe fn arrays<'a, M: Model>(inst: &Instance<M>, call: &str, vrs: *const u32, nvr: usize, values_null: bool, nvalues: usize) -> Result<Option<&'a [u32]>, Status> {
    if nvr == 0 {
        return Ok(None);
    }
    if vrs.is_null() || values_null {
        return Err(inst.error(call, "valueReferences or values is null"));
    }
    if nvalues != nvr {
        return Err(inst.error(call, &format!("nValues = {nvalues} but nValueReferences = {nvr} (every variable is a scalar)")));
    }
    Ok(Some(slice::from_raw_parts(vrs, nvr)))
}

/// A get of Float64, Int32 or Boolean (`convert` from the stored f64).
pub unsafe fn get<M: Model, T>(
    ptr: binding::fmi3Instance,
    call: &str,
    ty: VarType,
    (vrs, nvr): (*const u32, usize),
    (values, nvalues): (*mut T, usize),
    convert: impl Fn(f64) -> T,
) -> Status {
    with_instance::<M>(ptr, call, calls::GET, |inst| {
        let vrs = match arrays(inst, call, vrs, nvr, values.is_null(), nvalues) {
            Ok(Some(vrs)) => vrs,
            Ok(None) => return OK,
            Err(s) => return s,
        };
        let out = slice::from_raw_parts_mut(values, nvalues);
        let slot_of = |i: usize| match slot::<M>(vrs[i])? {
            Slot::Time if ty != VarType::Real => Err("value reference 0 is time, a Float64".to_string()),
            s => Ok(s),
        };
        let result = inst.fmu.get(ty, nvr, slot_of, |i, x| out[i] = convert(x));
        inst.report(call, result)
    })
}

/// A set of Float64, Int32 or Boolean (`convert` to the stored f64): all or nothing.
pub unsafe fn set<M: Model, T: Copy>(
    ptr: binding::fmi3Instance,
    call: &str,
    ty: VarType,
    (vrs, nvr): (*const u32, usize),
    (values, nvalues): (*const T, usize),
    convert: impl Fn(T) -> f64,
) -> Status {
    with_instance::<M>(ptr, call, calls::SET, |inst| {
        let vrs = match arrays(inst, call, vrs, nvr, values.is_null(), nvalues) {
            Ok(Some(vrs)) => vrs,
            Ok(None) => return OK,
            Err(s) => return s,
        };
        let vals = slice::from_raw_parts(values, nvalues);
        let index = |i: usize| match slot::<M>(vrs[i])? {
            Slot::Time => Err("value reference 0 is time, which cannot be set".to_string()),
            Slot::Var(idx) => Ok(idx),
        };
        let result = inst.fmu.set(ty, nvr, index, |i| convert(vals[i]));
        inst.report(call, result)
    })
}

/// A get or set of a type this model has no variable of (Float32, Int8, ..., String, Binary):
/// each value reference is answered with what it is instead.
pub unsafe fn no_such_type<M: Model>(ptr: binding::fmi3Instance, call: &str, set: bool, vrs: *const u32, nvr: usize) -> Status {
    let mask = if set { calls::SET } else { calls::GET };
    with_instance::<M>(ptr, call, mask, |inst| {
        if nvr == 0 {
            return OK;
        }
        if vrs.is_null() {
            return inst.error(call, "valueReferences is null");
        }
        let vr = *vrs;
        let what = match slot::<M>(vr) {
            Ok(Slot::Time) => "time, a Float64".to_string(),
            Ok(Slot::Var(idx)) => {
                let v = &M::variables()[idx];
                format!("{}, a {}", v.name, fmi3_type(v.ty))
            }
            Err(_) => "unknown".to_string(),
        };
        inst.error(call, &format!("value reference {vr} is {what}; this FMU has only Float64, Int32 and Boolean variables"))
    })
}

fn fmi3_type(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

/// A function of a capability this FMU declares it does not have.
pub unsafe fn not_provided<M: Model>(ptr: binding::fmi3Instance, call: &str, why: &str) -> Status {
    with_instance::<M>(ptr, call, calls::NOT_PROVIDED, |inst| inst.error(call, why))
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    ptr: binding::fmi3Instance,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    const CALL: &str = "fmi3DoStep";
    with_instance::<M>(ptr, CALL, calls::DO_STEP, |inst| {
        if event_handling_needed.is_null() || terminate_simulation.is_null() || early_return.is_null() || last_successful_time.is_null() {
            return inst.error(CALL, "an output argument is null");
        }
        let result = inst.fmu.do_step(t, h);
        (*event_handling_needed, *terminate_simulation, *early_return) = (false, false, false);
        *last_successful_time = inst.fmu.core.last_successful_time;
        inst.report(CALL, result)
    })
}

// ------------------------------------------------------------------------------------------
// FMU state: a copy of the core, restored in every phase (the phase comes back with it)

unsafe fn snapshot<'a, M: Model>(s: binding::fmi3FMUState) -> Option<&'a mut Snapshot<M>> {
    Tagged::from_live_ptr(s, snapshot_tag::<M>())
}

pub unsafe fn get_fmu_state<M: Model>(ptr: binding::fmi3Instance, state: *mut binding::fmi3FMUState) -> Status {
    const CALL: &str = "fmi3GetFMUState";
    with_instance::<M>(ptr, CALL, calls::GET_FMU_STATE, |inst| {
        let Some(slot) = state.as_mut() else { return inst.error(CALL, "FMUState is null") };
        match snapshot::<M>(*slot) {
            Some(old) => old.value.clone_from(&inst.fmu.core),
            None if slot.is_null() => *slot = Tagged::boxed(snapshot_tag::<M>(), inst.fmu.core.clone()) as binding::fmi3FMUState,
            None => return inst.error(CALL, "*FMUState is neither null nor a state of this model"),
        }
        OK
    })
}

pub unsafe fn set_fmu_state<M: Model>(ptr: binding::fmi3Instance, state: binding::fmi3FMUState) -> Status {
    const CALL: &str = "fmi3SetFMUState";
    with_instance::<M>(ptr, CALL, calls::SET_FMU_STATE, |inst| match snapshot::<M>(state) {
        Some(snap) => {
            inst.fmu.core.clone_from(&snap.value);
            OK
        }
        None => inst.error(CALL, "FMUState is null or not a state of this model"),
    })
}

pub unsafe fn free_fmu_state<M: Model>(ptr: binding::fmi3Instance, state: *mut binding::fmi3FMUState) -> Status {
    const CALL: &str = "fmi3FreeFMUState";
    with_instance::<M>(ptr, CALL, calls::FREE_FMU_STATE, |inst| {
        let Some(slot) = state.as_mut() else { return inst.error(CALL, "FMUState is null") };
        if slot.is_null() {
            return OK;
        }
        match snapshot::<M>(*slot) {
            Some(snap) => {
                Tagged::free(snap);
                *slot = null_mut();
                OK
            }
            None => inst.error(CALL, "not a state of this model"),
        }
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(ptr: binding::fmi3Instance, state: binding::fmi3FMUState, size: *mut usize) -> Status {
    const CALL: &str = "fmi3SerializedFMUStateSize";
    with_instance::<M>(ptr, CALL, calls::SERIALIZED_FMU_STATE_SIZE, |inst| match (snapshot::<M>(state), size.as_mut()) {
        (Some(snap), Some(size)) => {
            *size = saved::seal(SERIAL_HEADER, &inst.token, &snap.value).len();
            OK
        }
        _ => inst.error(CALL, "FMUState is not a state of this model, or size is null"),
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(ptr: binding::fmi3Instance, state: binding::fmi3FMUState, out: *mut u8, size: usize) -> Status {
    const CALL: &str = "fmi3SerializeFMUState";
    with_instance::<M>(ptr, CALL, calls::SERIALIZE_FMU_STATE, |inst| {
        let Some(snap) = snapshot::<M>(state) else { return inst.error(CALL, "FMUState is not a state of this model") };
        let bytes = saved::seal(SERIAL_HEADER, &inst.token, &snap.value);
        if out.is_null() || size != bytes.len() {
            return inst.error(CALL, &format!("the buffer must hold exactly {} bytes (size = {size})", bytes.len()));
        }
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), out, bytes.len());
        OK
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(ptr: binding::fmi3Instance, bytes: *const u8, size: usize, state: *mut binding::fmi3FMUState) -> Status {
    const CALL: &str = "fmi3DeserializeFMUState";
    with_instance::<M>(ptr, CALL, calls::DESERIALIZE_FMU_STATE, |inst| {
        let Some(slot) = state.as_mut() else { return inst.error(CALL, "FMUState is null") };
        if bytes.is_null() && size > 0 {
            return inst.error(CALL, "serializedState is null");
        }
        let bytes = if size == 0 { &[][..] } else { slice::from_raw_parts(bytes, size) };
        let core = match saved::open::<M>(SERIAL_HEADER, &inst.token, bytes) {
            Ok(core) => core,
            Err(why) => return inst.error(CALL, &why),
        };
        match snapshot::<M>(*slot) {
            Some(old) => old.value = core,
            None if slot.is_null() => *slot = Tagged::boxed(snapshot_tag::<M>(), core) as binding::fmi3FMUState,
            None => return inst.error(CALL, "*FMUState is neither null nor a state of this model"),
        }
        OK
    })
}
