//! The FMI 2.0 co-simulation entry points, generic over the model: thin translations of the
//! C API onto the core ([`crate::fmu::Instance`]). [`crate::export_fmi2!`] instantiates them for
//! one model as the `#[no_mangle]` symbols of a cdylib.
//!
//! Every function: checks the component pointer, checks the state-machine table, checks its
//! arguments, and runs inside the panic guard, so that a panic becomes fmi2Fatal with a message
//! and never unwinds into the importer.
//!
//! # Safety
//! Every function here is `unsafe` for the same reason: its pointer arguments come from an FMI
//! importer and must be what the FMI 2.0 standard says they are (a component from
//! fmi2Instantiate of this binary, arrays of `nvr` elements, ...). Null pointers and components
//! or FMU states of another model are detected and refused; dangling ones cannot be.
#![allow(clippy::missing_safety_doc)]

use std::ffi::CStr;
use std::os::raw::c_char;
use std::ptr;
use std::slice;

use super::calls::{self, Call};
use super::description;
use super::instance::{instance_tag, snapshot_tag, Instance, Logger, Snapshot, SERIAL_HEADER};
use super::types::*;
use crate::fmu::guard::{guarded, panic_text, silence_panics};
use crate::fmu::log::{Category, LogFilter};
use crate::fmu::tagged::Tagged;
use crate::fmu::{saved, Model, Slot, VarType};

/// Runs `f` on the instance behind `c` after the state check; catches panics.
unsafe fn with_instance<M: Model>(c: Fmi2Component, call: &Call, f: impl FnOnce(&mut Instance<M>) -> Fmi2Status) -> Fmi2Status {
    let Some(tagged) = Instance::<M>::from_ptr(c) else {
        // No instance, so no logger to tell: the status is all an importer can get.
        return FMI2_ERROR;
    };
    let inst = &mut tagged.value;
    if !call.allows(inst.state()) {
        return not_allowed(inst, call);
    }
    if inst.log.enabled(Category::Calls) {
        log_call(inst, call);
    }
    let inst_ptr: *mut Instance<M> = inst;
    match guarded(|| f(&mut *inst_ptr)) {
        Ok(status) => status,
        Err(payload) => caught(&mut *inst_ptr, call, payload),
    }
}

// The rare branches of every call, out of line: the common path stays short.
#[cold]
fn not_allowed<M: Model>(inst: &Instance<M>, call: &Call) -> Fmi2Status {
    inst.error(call, &format!("not allowed in state {:?}", inst.state()))
}

#[cold]
fn log_call<M: Model>(inst: &Instance<M>, call: &Call) {
    inst.debug(&format!("{} (state {:?})", call.name, inst.state()));
}

#[cold]
fn caught<M: Model>(inst: &mut Instance<M>, call: &Call, payload: Box<dyn std::any::Any + Send>) -> Fmi2Status {
    inst.fatal(call, &format!("internal error (caught panic): {}", panic_text(&*payload)))
}

/// An array argument of length `n`; `None` (and an error) when it is null with n > 0.
unsafe fn array<'a, T>(inst: &Instance<impl Model>, call: &Call, what: &str, p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        inst.error(call, &format!("{what} is null with nvr = {n}"));
        return None;
    }
    Some(slice::from_raw_parts(p, n))
}

unsafe fn array_mut<'a, T>(inst: &Instance<impl Model>, call: &Call, what: &str, p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        inst.error(call, &format!("{what} is null with nvr = {n}"));
        return None;
    }
    Some(slice::from_raw_parts_mut(p, n))
}

// ------------------------------------------------------------------------------------------
// Inquire version and platform, instantiate, free

pub extern "C" fn get_types_platform() -> *const c_char {
    FMI2_TYPES_PLATFORM.as_ptr() as *const c_char
}

pub extern "C" fn get_version() -> *const c_char {
    FMI2_VERSION.as_ptr() as *const c_char
}

/// fmi2Instantiate: null, with a message through the logger where there is one, for a wrong
/// GUID, a Model Exchange request, or missing arguments. `loggingOn` needs no handling:
/// status messages are always on, and call tracing only when fmi2SetDebugLogging names it.
pub unsafe fn instantiate<M: Model>(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    guid: Fmi2String,
    _resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    _logging_on: Fmi2Boolean,
) -> Fmi2Component {
    silence_panics();
    let result = guarded(|| {
        let functions = functions.as_ref()?;
        let refuse = |message: &str| {
            let name = if instance_name.is_null() { c"?".as_ptr() } else { instance_name };
            Logger::new(functions).send(name, FMI2_ERROR, Category::Error.name(), &format!("fmi2Instantiate: {message}"));
            None
        };
        if instance_name.is_null() {
            return refuse("instanceName is null");
        }
        let name = CStr::from_ptr(instance_name).to_owned();
        if fmu_type != FMI2_CO_SIMULATION {
            return refuse(&format!(
                "{} supports Co-Simulation only (fmuType = {fmu_type}, expected fmi2CoSimulation = {FMI2_CO_SIMULATION})",
                M::MODEL_NAME
            ));
        }
        let own_guid = description::guid::<M>();
        if guid.is_null() {
            return refuse("fmuGUID is null");
        }
        let given = CStr::from_ptr(guid).to_string_lossy();
        if given != own_guid {
            return refuse(&format!(
                "fmuGUID {given} does not match this binary of {} ({own_guid}): the modelDescription.xml and the binary come from different builds",
                M::MODEL_NAME
            ));
        }
        Some(Tagged::boxed(instance_tag::<M>(), Instance::<M>::new(name, own_guid, functions)) as Fmi2Component)
    });
    result.ok().flatten().unwrap_or(ptr::null_mut())
}

pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    let _ = guarded(|| {
        if let Some(tagged) = Tagged::<Instance<M>>::from_live_ptr(c, instance_tag::<M>()) {
            tagged.value.debug("fmi2FreeInstance");
            Tagged::free(tagged);
        }
    });
}

pub unsafe fn set_debug_logging<M: Model>(c: Fmi2Component, logging_on: Fmi2Boolean, n_categories: usize, categories: *const Fmi2String) -> Fmi2Status {
    let call = calls::SET_DEBUG_LOGGING;
    with_instance::<M>(c, &call, |inst| {
        let Some(cats) = array(inst, &call, "categories[]", categories, n_categories) else { return FMI2_ERROR };
        if cats.iter().any(|c| c.is_null()) {
            return inst.error(&call, "categories[] holds a null string");
        }
        let names: Vec<String> = cats.iter().map(|&c| CStr::from_ptr(c).to_string_lossy().into_owned()).collect();
        match inst.log.apply(logging_on != FMI2_FALSE, names.iter().map(String::as_str)) {
            Ok(()) => FMI2_OK,
            Err(name) => inst.error(&call, &format!("unknown log category '{name}' (known: {})", LogFilter::known())),
        }
    })
}

// ------------------------------------------------------------------------------------------
// Initialisation, termination, reset

pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    let call = calls::SETUP_EXPERIMENT;
    with_instance::<M>(c, &call, |inst| {
        let tolerance = (tolerance_defined != FMI2_FALSE).then_some(tolerance);
        let stop = (stop_time_defined != FMI2_FALSE).then_some(stop_time);
        let result = inst.fmu.setup_experiment(tolerance, start_time, stop);
        inst.report(&call, result)
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    with_instance::<M>(c, &calls::ENTER_INITIALIZATION_MODE, |inst| {
        inst.fmu.enter_initialization();
        FMI2_OK
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    let call = calls::EXIT_INITIALIZATION_MODE;
    with_instance::<M>(c, &call, |inst| {
        let result = inst.fmu.exit_initialization();
        inst.report(&call, result)
    })
}

pub unsafe fn terminate<M: Model>(c: Fmi2Component) -> Fmi2Status {
    with_instance::<M>(c, &calls::TERMINATE, |inst| {
        inst.fmu.terminate();
        FMI2_OK
    })
}

pub unsafe fn reset<M: Model>(c: Fmi2Component) -> Fmi2Status {
    with_instance::<M>(c, &calls::RESET, |inst| {
        inst.fmu.reset();
        FMI2_OK
    })
}

// ------------------------------------------------------------------------------------------
// Getting and setting values

unsafe fn get_values<M: Model, T>(
    c: Fmi2Component,
    call: Call,
    ty: VarType,
    (vr, nvr): (*const Fmi2ValueReference, usize),
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> Fmi2Status {
    with_instance::<M>(c, &call, |inst| {
        let Some(vrs) = array(inst, &call, "vr[]", vr, nvr) else { return FMI2_ERROR };
        let Some(out) = array_mut(inst, &call, "value[]", value, nvr) else { return FMI2_ERROR };
        let result = inst.fmu.get(ty, nvr, |i| Ok(Slot::Var(vrs[i] as usize)), |i, x| out[i] = convert(x));
        inst.report(&call, result)
    })
}

/// Sets values all or nothing: every value is checked before the first one is written.
unsafe fn set_values<M: Model, T: Copy>(
    c: Fmi2Component,
    call: Call,
    ty: VarType,
    (vr, nvr): (*const Fmi2ValueReference, usize),
    value: *const T,
    convert: impl Fn(T) -> f64,
) -> Fmi2Status {
    with_instance::<M>(c, &call, |inst| {
        let Some(vrs) = array(inst, &call, "vr[]", vr, nvr) else { return FMI2_ERROR };
        let Some(vals) = array(inst, &call, "value[]", value, nvr) else { return FMI2_ERROR };
        let result = inst.fmu.set(ty, nvr, |i| Ok(vrs[i] as usize), |i| convert(vals[i]));
        inst.report(&call, result)
    })
}

pub unsafe fn get_real<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *mut Fmi2Real) -> Fmi2Status {
    get_values::<M, _>(c, calls::GET_REAL, VarType::Real, (vr, nvr), value, |x| x)
}

pub unsafe fn get_integer<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *mut Fmi2Integer) -> Fmi2Status {
    get_values::<M, _>(c, calls::GET_INTEGER, VarType::Integer, (vr, nvr), value, |x| x as Fmi2Integer)
}

pub unsafe fn get_boolean<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *mut Fmi2Boolean) -> Fmi2Status {
    get_values::<M, _>(c, calls::GET_BOOLEAN, VarType::Boolean, (vr, nvr), value, |x| (x != 0.0) as Fmi2Boolean)
}

pub unsafe fn set_real<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *const Fmi2Real) -> Fmi2Status {
    set_values::<M, _>(c, calls::SET_REAL, VarType::Real, (vr, nvr), value, |x| x)
}

pub unsafe fn set_integer<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *const Fmi2Integer) -> Fmi2Status {
    set_values::<M, _>(c, calls::SET_INTEGER, VarType::Integer, (vr, nvr), value, |x| x as f64)
}

pub unsafe fn set_boolean<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *const Fmi2Boolean) -> Fmi2Status {
    set_values::<M, _>(c, calls::SET_BOOLEAN, VarType::Boolean, (vr, nvr), value, |x| (x != FMI2_FALSE) as u8 as f64)
}

/// These models declare no String variables: any value reference is unknown.
unsafe fn strings<M: Model>(c: Fmi2Component, call: Call, vr: *const Fmi2ValueReference, nvr: usize, values_null: bool) -> Fmi2Status {
    with_instance::<M>(c, &call, |inst| {
        let Some(vrs) = array(inst, &call, "vr[]", vr, nvr) else { return FMI2_ERROR };
        if nvr > 0 && values_null {
            return inst.error(&call, &format!("value[] is null with nvr = {nvr}"));
        }
        match vrs.first() {
            None => FMI2_OK,
            Some(&r) => inst.error(&call, &no_string::<M>(r)),
        }
    })
}

pub unsafe fn get_string<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *mut Fmi2String) -> Fmi2Status {
    strings::<M>(c, calls::GET_STRING, vr, nvr, value.is_null())
}

pub unsafe fn set_string<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *const Fmi2String) -> Fmi2Status {
    strings::<M>(c, calls::SET_STRING, vr, nvr, value.is_null())
}

fn no_string<M: Model>(vr: Fmi2ValueReference) -> String {
    match M::variables().get(vr as usize) {
        Some(var) => format!("value reference {vr} ({}) has type {}, not String", var.name, var.ty.name()),
        None => format!("unknown value reference {vr}: {} has no String variables", M::MODEL_NAME),
    }
}

// ------------------------------------------------------------------------------------------
// FMU state

unsafe fn snapshot<'a, M: Model>(s: Fmi2FmuState) -> Option<&'a mut Snapshot<M>> {
    Tagged::from_live_ptr(s, snapshot_tag::<M>())
}

pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, fmu_state: *mut Fmi2FmuState) -> Fmi2Status {
    let call = calls::GET_FMU_STATE;
    with_instance::<M>(c, &call, |inst| {
        let Some(slot) = fmu_state.as_mut() else { return inst.error(&call, "FMUstate is null") };
        if slot.is_null() {
            *slot = Tagged::boxed(snapshot_tag::<M>(), inst.fmu.core.clone()) as Fmi2FmuState;
            return FMI2_OK;
        }
        match snapshot::<M>(*slot) {
            Some(snap) => {
                snap.value.clone_from(&inst.fmu.core);
                FMI2_OK
            }
            None => inst.error(&call, "*FMUstate is neither null nor a state of this model"),
        }
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, fmu_state: Fmi2FmuState) -> Fmi2Status {
    let call = calls::SET_FMU_STATE;
    with_instance::<M>(c, &call, |inst| match snapshot::<M>(fmu_state) {
        Some(snap) => {
            inst.fmu.core.clone_from(&snap.value);
            FMI2_OK
        }
        None => inst.error(&call, "FMUstate is null or not a state of this model"),
    })
}

pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, fmu_state: *mut Fmi2FmuState) -> Fmi2Status {
    let call = calls::FREE_FMU_STATE;
    with_instance::<M>(c, &call, |inst| {
        let Some(slot) = fmu_state.as_mut() else { return inst.error(&call, "FMUstate is null") };
        if slot.is_null() {
            return FMI2_OK;
        }
        match snapshot::<M>(*slot) {
            Some(snap) => {
                Tagged::free(snap);
                *slot = ptr::null_mut();
                FMI2_OK
            }
            None => inst.error(&call, "*FMUstate is not a state of this model"),
        }
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(c: Fmi2Component, fmu_state: Fmi2FmuState, size: *mut usize) -> Fmi2Status {
    let call = calls::SERIALIZED_FMU_STATE_SIZE;
    with_instance::<M>(c, &call, |inst| {
        let Some(size) = size.as_mut() else { return inst.error(&call, "size is null") };
        match snapshot::<M>(fmu_state) {
            Some(snap) => {
                *size = saved::seal(SERIAL_HEADER, &inst.guid, &snap.value).len();
                FMI2_OK
            }
            None => inst.error(&call, "FMUstate is null or not a state of this model"),
        }
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(c: Fmi2Component, fmu_state: Fmi2FmuState, buffer: *mut Fmi2Byte, size: usize) -> Fmi2Status {
    let call = calls::SERIALIZE_FMU_STATE;
    with_instance::<M>(c, &call, |inst| {
        let Some(snap) = snapshot::<M>(fmu_state) else {
            return inst.error(&call, "FMUstate is null or not a state of this model");
        };
        let bytes = saved::seal(SERIAL_HEADER, &inst.guid, &snap.value);
        if size != bytes.len() {
            return inst.error(&call, &format!("size = {size}, but the serialised state takes {} bytes (fmi2SerializedFMUstateSize)", bytes.len()));
        }
        if buffer.is_null() {
            return inst.error(&call, "serializedState is null");
        }
        ptr::copy_nonoverlapping(bytes.as_ptr() as *const Fmi2Byte, buffer, size);
        FMI2_OK
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(c: Fmi2Component, buffer: *const Fmi2Byte, size: usize, fmu_state: *mut Fmi2FmuState) -> Fmi2Status {
    let call = calls::DESERIALIZE_FMU_STATE;
    with_instance::<M>(c, &call, |inst| {
        let Some(slot) = fmu_state.as_mut() else { return inst.error(&call, "FMUstate is null") };
        if buffer.is_null() && size > 0 {
            return inst.error(&call, "serializedState is null");
        }
        let bytes = if size == 0 { &[][..] } else { slice::from_raw_parts(buffer as *const u8, size) };
        let core = match saved::open::<M>(SERIAL_HEADER, &inst.guid, bytes) {
            Ok(core) => core,
            Err(e) => return inst.error(&call, &format!("refused: {e}")),
        };
        if slot.is_null() {
            *slot = Tagged::boxed(snapshot_tag::<M>(), core) as Fmi2FmuState;
            return FMI2_OK;
        }
        match snapshot::<M>(*slot) {
            Some(snap) => {
                snap.value = core;
                FMI2_OK
            }
            None => inst.error(&call, "*FMUstate is neither null nor a state of this model"),
        }
    })
}

// ------------------------------------------------------------------------------------------
// Optional functions this FMU does not provide (its capability flags say so)

unsafe fn not_provided<M: Model>(c: Fmi2Component, call: Call, why: &str) -> Fmi2Status {
    with_instance::<M>(c, &call, |inst| inst.error(&call, why))
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: Fmi2Component,
    _v_unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _v_known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    not_provided::<M>(c, calls::GET_DIRECTIONAL_DERIVATIVE, "not provided (providesDirectionalDerivative = false)")
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    not_provided::<M>(c, calls::SET_REAL_INPUT_DERIVATIVES, "not provided (canInterpolateInputs = false)")
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    not_provided::<M>(c, calls::GET_REAL_OUTPUT_DERIVATIVES, "not provided (maxOutputDerivativeOrder = 0)")
}

// ------------------------------------------------------------------------------------------
// Stepping

pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Fmi2Status {
    let call = calls::DO_STEP;
    with_instance::<M>(c, &call, |inst| {
        let result = inst.fmu.do_step(current_communication_point, communication_step_size);
        inst.report(&call, result)
    })
}

pub unsafe fn cancel_step<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // Reachable only in StepInProgress, which a synchronous fmi2DoStep never leaves behind.
    not_provided::<M>(c, calls::CANCEL_STEP, "no asynchronous step to cancel")
}

unsafe fn status_query<M: Model, T>(c: Fmi2Component, call: Call, value: *mut T, answer: impl FnOnce(&Instance<M>) -> Result<T, String>) -> Fmi2Status {
    with_instance::<M>(c, &call, |inst| {
        let Some(out) = value.as_mut() else { return inst.error(&call, "value is null") };
        match answer(inst) {
            Ok(v) => {
                *out = v;
                FMI2_OK
            }
            Err(why) => inst.discard(&call, &why),
        }
    })
}

const NEVER_PENDING: &str = "not available: fmi2DoStep is synchronous and never returns fmi2Pending";

pub unsafe fn get_status<M: Model>(c: Fmi2Component, kind: Fmi2StatusKind, value: *mut Fmi2Status) -> Fmi2Status {
    status_query::<M, _>(c, calls::GET_STATUS, value, |_| Err(format!("status kind {kind}: {NEVER_PENDING}")))
}

pub unsafe fn get_real_status<M: Model>(c: Fmi2Component, kind: Fmi2StatusKind, value: *mut Fmi2Real) -> Fmi2Status {
    status_query::<M, _>(c, calls::GET_REAL_STATUS, value, |inst| match kind {
        FMI2_LAST_SUCCESSFUL_TIME => Ok(inst.fmu.core.last_successful_time),
        _ => Err(format!("status kind {kind} has no Real value (fmi2LastSuccessfulTime = {FMI2_LAST_SUCCESSFUL_TIME} has)")),
    })
}

pub unsafe fn get_integer_status<M: Model>(c: Fmi2Component, kind: Fmi2StatusKind, value: *mut Fmi2Integer) -> Fmi2Status {
    status_query::<M, _>(c, calls::GET_INTEGER_STATUS, value, |_| Err(format!("status kind {kind}: FMI 2.0 defines no Integer status")))
}

/// fmi2Terminated: these models never ask to end a simulation themselves.
pub unsafe fn get_boolean_status<M: Model>(c: Fmi2Component, kind: Fmi2StatusKind, value: *mut Fmi2Boolean) -> Fmi2Status {
    status_query::<M, _>(c, calls::GET_BOOLEAN_STATUS, value, |_| match kind {
        FMI2_TERMINATED => Ok(FMI2_FALSE),
        _ => Err(format!("status kind {kind} has no Boolean value (fmi2Terminated = {FMI2_TERMINATED} has)")),
    })
}

pub unsafe fn get_string_status<M: Model>(c: Fmi2Component, kind: Fmi2StatusKind, value: *mut Fmi2String) -> Fmi2Status {
    status_query::<M, _>(c, calls::GET_STRING_STATUS, value, |_| Err(format!("status kind {kind}: {NEVER_PENDING}")))
}
