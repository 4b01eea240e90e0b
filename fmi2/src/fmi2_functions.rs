//! The 34 functions of FMI 2.0 Co-Simulation, exported with the exact C signatures of
//! `fmi2FunctionTypes.h`. Not a module of the glue crate: each FMU crate includes this file
//! with `#[path]` next to a `type FmuModel = ...;`, so that exactly one set of symbols exists
//! per shared library, and cbindgen reads this one file to write the C header.
//! Every body is one call into `mfosc_fmi2::export`, which checks and catches everything.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::FmuModel as M;
use mfosc_fmi2::export as glue;
use mfosc_fmi2::sys::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer, fmi2Real, fmi2Status, fmi2StatusKind,
    fmi2String, fmi2Type, fmi2ValueReference,
};
use std::ffi::c_char;

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    glue::types_platform()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    glue::version()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe { glue::set_debug_logging::<M>(c, loggingOn, nCategories, categories) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    unsafe { glue::instantiate::<M>(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    unsafe { glue::free_instance::<M>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    unsafe { glue::setup_experiment::<M>(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { glue::enter_initialization_mode::<M>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { glue::exit_initialization_mode::<M>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe { glue::terminate::<M>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe { glue::reset::<M>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe { glue::get_real::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { glue::get_integer::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe { glue::get_boolean::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe { glue::get_string::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe { glue::set_real::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe { glue::set_integer::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe { glue::set_boolean::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe { glue::set_string::<M>(c, vr, nvr, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { glue::get_fmu_state::<M>(c, FMUstate) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    unsafe { glue::set_fmu_state::<M>(c, FMUstate) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { glue::free_fmu_state::<M>(c, FMUstate) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    unsafe { glue::serialized_fmu_state_size::<M>(c, FMUstate, size) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe { glue::serialize_fmu_state::<M>(c, FMUstate, serializedState, size) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe { glue::deserialize_fmu_state::<M>(c, serializedState, size, FMUstate) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown);
    unsafe { glue::unsupported::<M>(c, "fmi2GetDirectionalDerivative", "not supported (providesDirectionalDerivative = false)") }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    unsafe { glue::set_real_input_derivatives::<M>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    unsafe { glue::get_real_output_derivatives::<M>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    unsafe { glue::do_step::<M>(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsafe { glue::unsupported::<M>(c, "fmi2CancelStep", "no step is ever in progress (canRunAsynchronuously = false)") }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    unsafe { glue::get_status::<M>(c, s, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe { glue::get_real_status::<M>(c, s, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    let _ = value;
    unsafe { glue::get_integer_status::<M>(c, s) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe { glue::get_boolean_status::<M>(c, s, value) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    unsafe { glue::get_string_status::<M>(c, s, value) }
}

/// Not part of FMI: the model description this binary was built from (NUL-terminated UTF-8,
/// owned by the library). `fmu-build` writes `modelDescription.xml` from it, so that the XML
/// in an FMU always matches its binary.
#[no_mangle]
pub extern "C" fn mfosc_model_description() -> *const c_char {
    let mut xml = MODEL_DESCRIPTION.lock().unwrap_or_else(|e| e.into_inner());
    if xml.is_none() {
        // A NUL inside the XML cannot happen (the generator escapes text); it would read as
        // no description (NULL) rather than unwind across the C boundary.
        *xml = std::ffi::CString::new(<M as mfosc_fmi2::Model>::description_xml()).ok();
    }
    xml.as_ref().map_or(std::ptr::null(), |x| x.as_ptr())
}

/// The text behind [`mfosc_model_description`], built at the first call, freed at unload.
static MODEL_DESCRIPTION: std::sync::Mutex<Option<std::ffi::CString>> = std::sync::Mutex::new(None);

/// The library's destructor (run by the dynamic loader at `dlclose`): frees the model's
/// variable table when no instance is left, and the model description text, so that loading
/// and unloading the FMU leaks nothing. ELF only (`.fini_array`); elsewhere the statics live
/// until the process ends.
#[cfg(target_os = "linux")]
#[used]
#[link_section = ".fini_array"]
static RELEASE_ON_UNLOAD: unsafe extern "C" fn() = release_on_unload;

#[cfg(target_os = "linux")]
unsafe extern "C" fn release_on_unload() {
    *MODEL_DESCRIPTION.lock().unwrap_or_else(|e| e.into_inner()) = None;
    unsafe { glue::release_statics::<M>() }
}
