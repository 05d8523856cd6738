//! Compile-time check of every exported FMI 2.0 function against the official headers'
//! typedefs, as bindgen sees them through fmi-sys: if a signature drifts, this does not compile.

use fmi_sys::fmi2 as h;
use std::mem::{align_of, offset_of, size_of};
use uuv_fmi::fmi2::types::Fmi2CallbackFunctions;

uuv_fmi::export_fmi2!(uuv_fmi::models::MotherSubmarine);

const _: h::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
const _: h::fmi2GetVersionTYPE = Some(fmi2GetVersion);
const _: h::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
const _: h::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
const _: h::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
const _: h::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
const _: h::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
const _: h::fmi2TerminateTYPE = Some(fmi2Terminate);
const _: h::fmi2ResetTYPE = Some(fmi2Reset);
const _: h::fmi2GetRealTYPE = Some(fmi2GetReal);
const _: h::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
const _: h::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
const _: h::fmi2GetStringTYPE = Some(fmi2GetString);
const _: h::fmi2SetRealTYPE = Some(fmi2SetReal);
const _: h::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
const _: h::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
const _: h::fmi2SetStringTYPE = Some(fmi2SetString);
const _: h::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
const _: h::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
const _: h::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
const _: h::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
const _: h::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
const _: h::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
const _: h::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
const _: h::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
const _: h::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
const _: h::fmi2DoStepTYPE = Some(fmi2DoStep);
const _: h::fmi2CancelStepTYPE = Some(fmi2CancelStep);
const _: h::fmi2GetStatusTYPE = Some(fmi2GetStatus);
const _: h::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
const _: h::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
const _: h::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
const _: h::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);

// fmi2Instantiate takes our own fmi2CallbackFunctions (the library needs no bindgen): its
// scalar arguments are checked against the header's types here, the struct field by field below.
const _: unsafe extern "C" fn(
    h::fmi2String,
    h::fmi2Type,
    h::fmi2String,
    h::fmi2String,
    *const Fmi2CallbackFunctions,
    h::fmi2Boolean,
    h::fmi2Boolean,
) -> h::fmi2Component = fmi2Instantiate;

#[test]
fn callback_functions_struct_matches_the_header() {
    assert_eq!(size_of::<Fmi2CallbackFunctions>(), size_of::<h::fmi2CallbackFunctions>());
    assert_eq!(align_of::<Fmi2CallbackFunctions>(), align_of::<h::fmi2CallbackFunctions>());
    assert_eq!(offset_of!(Fmi2CallbackFunctions, logger), offset_of!(h::fmi2CallbackFunctions, logger));
    assert_eq!(offset_of!(Fmi2CallbackFunctions, allocate_memory), offset_of!(h::fmi2CallbackFunctions, allocateMemory));
    assert_eq!(offset_of!(Fmi2CallbackFunctions, free_memory), offset_of!(h::fmi2CallbackFunctions, freeMemory));
    assert_eq!(offset_of!(Fmi2CallbackFunctions, step_finished), offset_of!(h::fmi2CallbackFunctions, stepFinished));
    assert_eq!(
        offset_of!(Fmi2CallbackFunctions, component_environment),
        offset_of!(h::fmi2CallbackFunctions, componentEnvironment)
    );
    // The fields' function-pointer types are the header's, to the letter.
    let ours = Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let _: h::fmi2CallbackLogger = ours.logger;
    let _: h::fmi2CallbackAllocateMemory = ours.allocate_memory;
    let _: h::fmi2CallbackFreeMemory = ours.free_memory;
    let _: h::fmi2StepFinished = ours.step_finished;
    let _: h::fmi2ComponentEnvironment = ours.component_environment;
}

#[test]
fn enum_values_match_the_header() {
    use uuv_fmi::fmi2::types::*;
    assert_eq!(FMI2_OK, h::fmi2Status_fmi2OK);
    assert_eq!(FMI2_WARNING, h::fmi2Status_fmi2Warning);
    assert_eq!(FMI2_DISCARD, h::fmi2Status_fmi2Discard);
    assert_eq!(FMI2_ERROR, h::fmi2Status_fmi2Error);
    assert_eq!(FMI2_FATAL, h::fmi2Status_fmi2Fatal);
    assert_eq!(FMI2_PENDING, h::fmi2Status_fmi2Pending);
    assert_eq!(FMI2_MODEL_EXCHANGE, h::fmi2Type_fmi2ModelExchange);
    assert_eq!(FMI2_CO_SIMULATION, h::fmi2Type_fmi2CoSimulation);
    assert_eq!(FMI2_DO_STEP_STATUS, h::fmi2StatusKind_fmi2DoStepStatus);
    assert_eq!(FMI2_PENDING_STATUS, h::fmi2StatusKind_fmi2PendingStatus);
    assert_eq!(FMI2_LAST_SUCCESSFUL_TIME, h::fmi2StatusKind_fmi2LastSuccessfulTime);
    assert_eq!(FMI2_TERMINATED, h::fmi2StatusKind_fmi2Terminated);
}
