//! The C boundary: the bodies of the 34 FMI 2.0 Co-Simulation functions, generic over the
//! model. This is the only place with `unsafe`: it checks every pointer and size, enforces the
//! state machine, and catches panics so that none crosses into the host. The exported
//! `#[no_mangle]` symbols themselves are in `fmi2_functions.rs`, included by each FMU crate.
//!
//! # Safety
//!
//! Every `pub unsafe fn` here has the contract of the FMI 2.0 function it implements: the
//! component and FMU-state arguments are what this library returned (or null, or a pointer
//! the magic and state registry recognize as foreign and refuse), and every array argument
//! holds the number of elements its size argument gives. The functions check what can be
//! checked (null pointers, instance magic, state registry, value references, sizes) and
//! refuse the rest with fmi2Error; one shared contract, so it is stated here once.
#![allow(clippy::missing_safety_doc, reason = "the shared FMI 2.0 argument contract is stated in the module's Safety section")]

use crate::instance::{allowed, CallError, Instance, Model, Snapshot, State};
use crate::logger::{LogStatus, Logger};
use crate::sys::*;
use crate::variables::Kind;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Tag of our instance handles, distinct per model: a handle of another mfosc FMU loaded in
/// the same process (or a freed one) is refused instead of being misread.
fn instance_magic<M: Model>() -> u64 {
    0x6d66_6f73_635f_6932 ^ model_hash::<M>() // "mfosc_i2"
}

fn model_hash<M: Model>() -> u64 {
    crate::description::fnv1a64(M::info().model_identifier.as_bytes(), crate::description::FNV_OFFSET)
}

#[repr(C)]
struct Handle<M: Model> {
    magic: u64,
    instance: Instance<M>,
    /// The FMU states this instance made (fmi2GetFMUstate, fmi2DeSerializeFMUstate) and has
    /// not freed: a state pointer is used only if it is one of these, so that another
    /// instance's or another FMU's state is refused without being read, and the states still
    /// allocated are freed with the instance.
    states: Vec<*mut StateHandle<M>>,
}

struct StateHandle<M: Model> {
    snapshot: Snapshot<M>,
    /// Serialized form, computed by fmi2SerializedFMUstateSize and copied out by
    /// fmi2SerializeFMUstate.
    bytes: Option<Vec<u8>>,
}

/// Instances alive in this library (fmi2Instantiate minus fmi2FreeInstance): the library's
/// statics are freed at unload only when none is left.
static LIVE_INSTANCES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Free the model's statics when the library is unloaded (called from its `.fini_array`).
///
/// # Safety
/// Only from the library's destructor: nothing of the library runs afterwards.
pub unsafe fn release_statics<M: Model>() {
    if LIVE_INSTANCES.load(std::sync::atomic::Ordering::Acquire) == 0 {
        // SAFETY: no instance is left, and the library is being unloaded (caller's contract).
        unsafe { M::table_cell().release() };
    }
}

const ERROR: fmi2Status = fmi2Status_fmi2Error;
const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Run `f` on the handle behind `c` if `c` is a live instance of this model and its state
/// allows `function`; map errors and panics to a logged status.
unsafe fn with_handle<M: Model>(
    c: fmi2Component,
    function: &'static str,
    states: &[State],
    f: impl FnOnce(&mut Handle<M>) -> Result<LogStatus, CallError>,
) -> fmi2Status {
    unsafe { with_handle_showing::<M>(c, function, states, false, f) }
}

/// [`with_handle`]; `shows_refusal`: a call refused by the state check shows in the outputs
/// ([`Instance::show_refusal`]: fmi2DoStep, fmi2ExitInitializationMode).
unsafe fn with_handle_showing<M: Model>(
    c: fmi2Component,
    function: &'static str,
    states: &[State],
    shows_refusal: bool,
    f: impl FnOnce(&mut Handle<M>) -> Result<LogStatus, CallError>,
) -> fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: c is non-null; a live handle of ours starts with its model's instance magic (checked before
    // anything else is read). A pointer that never came from fmi2Instantiate is undefined
    // behaviour by the standard; the magic catches the common misuse (a freed or foreign one).
    let handle = unsafe { &mut *(c as *mut Handle<M>) };
    if handle.magic != instance_magic::<M>() {
        return ERROR;
    }
    let inst = &mut handle.instance;
    if !states.contains(&inst.state) {
        inst.log_error(&format!(
            "{function} may not be called in state {} (allowed in: {})",
            inst.state.name(),
            states.iter().map(|s| s.name()).collect::<Vec<_>>().join(", ")
        ));
        if shows_refusal && !matches!(inst.state, State::Error | State::Fatal) {
            let _ = catch_unwind(AssertUnwindSafe(|| inst.show_refusal()));
        }
        return ERROR;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *handle))) {
        Ok(Ok(status)) => status.to_fmi(),
        Ok(Err(e)) => {
            handle.instance.log_error(&e.to_string());
            ERROR
        }
        Err(p) => {
            let inst = &mut handle.instance;
            let _ = catch_unwind(AssertUnwindSafe(|| inst.fail_fatal()));
            inst.state = State::Fatal;
            inst.logger.log(LogStatus::Fatal, "", &format!("{function}: internal error (panic): {}", panic_message(&*p)));
            FATAL
        }
    }
}

/// [`with_handle`] for the functions that need only the instance.
unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    function: &'static str,
    states: &[State],
    f: impl FnOnce(&mut Instance<M>) -> Result<LogStatus, CallError>,
) -> fmi2Status {
    unsafe { with_handle::<M>(c, function, states, |h| f(&mut h.instance)) }
}

/// A slice from a C array, refusing a null pointer with a nonzero length.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str, function: &str) -> Result<&'a [T], CallError> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(CallError::Invalid(format!("{function}: {what} is NULL with {n} elements")));
    }
    // SAFETY: non-null, and the caller guarantees n elements (FMI 2.0 argument contract).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str, function: &str) -> Result<&'a mut [T], CallError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(CallError::Invalid(format!("{function}: {what} is NULL with {n} elements")));
    }
    // SAFETY: as in `slice`, for a writable array.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

unsafe fn c_str<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: FMI strings are NUL-terminated.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

pub fn types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn version() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: non-null, points to the environment's callback struct.
        let functions = unsafe { &*functions };
        let info = M::info();
        let name = unsafe { c_str(instance_name) };
        let logger = Logger::new(
            functions.logger,
            functions.componentEnvironment,
            name.unwrap_or("?"),
            info.all_log_categories().map(|(n, _)| *n).collect(),
            info.verbose_log_categories,
            logging_on != 0,
        );
        let fail = |msg: String| {
            logger.log(LogStatus::Error, "", &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        match name {
            None => return fail("instanceName is NULL or not UTF-8".into()),
            Some("") => return fail("instanceName is empty".into()),
            Some(_) => {}
        }
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return fail(format!("{} supports Co-Simulation only (fmuType = {})", info.model_identifier, fmu_type as i32));
        }
        let expected = info.guid(M::variables());
        match unsafe { c_str(guid) } {
            Some(g) if g == expected => {}
            g => {
                return fail(format!(
                    "GUID {g:?} does not match this binary's {expected}: the model description belongs to another build"
                ))
            }
        }
        let handle = Box::new(Handle { magic: instance_magic::<M>(), instance: Instance::<M>::new(logger), states: Vec::new() });
        handle.instance.log_event(&format!("instantiated {}", info.model_identifier));
        LIVE_INSTANCES.fetch_add(1, std::sync::atomic::Ordering::AcqRel);
        Box::into_raw(handle) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: as in `with_instance`: only a handle carrying our magic is touched.
    let handle = unsafe { &mut *(c as *mut Handle<M>) };
    if handle.magic != instance_magic::<M>() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| handle.instance.log_event("freeing the instance")));
    // Poison the magic before freeing so that a second fmi2FreeInstance is caught more often.
    handle.magic = 0;
    // SAFETY: a live handle from fmi2Instantiate, freed exactly once here, with the FMU states
    // it still owns (each a Box from get_fmu_state or deserialize_fmu_state, in the list once).
    let handle = unsafe { Box::from_raw(c as *mut Handle<M>) };
    let _ = catch_unwind(AssertUnwindSafe(move || {
        for s in &handle.states {
            drop(unsafe { Box::from_raw(*s) });
        }
        drop(handle);
    }));
    LIVE_INSTANCES.fetch_sub(1, std::sync::atomic::Ordering::AcqRel);
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetDebugLogging", allowed::ANY_BUT_FATAL, |inst| {
            let cats = slice(categories, n, "categories", "fmi2SetDebugLogging")?;
            let mut names = Vec::with_capacity(n);
            for &p in cats {
                names.push(
                    c_str(p).ok_or_else(|| CallError::Invalid("fmi2SetDebugLogging: a category is NULL".into()))?.to_string(),
                );
            }
            inst.logger.set_debug_logging(on != 0, &names).map_err(|bad| {
                CallError::Invalid(format!(
                    "fmi2SetDebugLogging: unknown log category {bad:?} (declared: {})",
                    M::info().all_log_categories().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                ))
            })?;
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tol_defined: fmi2Boolean,
    tol: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetupExperiment", allowed::SETUP, |inst| {
            inst.setup_experiment((tol_defined != 0).then_some(tol), start, (stop_defined != 0).then_some(stop))?;
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2EnterInitializationMode", allowed::SETUP, |inst| Ok(inst.enter_initialization())) }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_handle_showing::<M>(c, "fmi2ExitInitializationMode", allowed::EXIT_INIT, true, |h| {
            Ok(h.instance.exit_initialization())
        })
    }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2Terminate", allowed::TERMINATE, |inst| Ok(inst.terminate())) }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2Reset", allowed::ANY_BUT_FATAL, |inst| Ok(inst.reset())) }
}

pub unsafe fn get_real<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2Real) -> fmi2Status {
    const F: &str = "fmi2GetReal";
    unsafe {
        with_instance::<M>(c, F, allowed::GET, |inst| {
            let vrs = slice(vr, n, "vr", F)?;
            let out = slice_mut(value, n, "value", F)?;
            inst.get(F, Kind::Real, vrs, out, |v, i| v.real[i])
        })
    }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetInteger";
    unsafe {
        with_instance::<M>(c, F, allowed::GET, |inst| {
            let vrs = slice(vr, n, "vr", F)?;
            let out = slice_mut(value, n, "value", F)?;
            inst.get(F, Kind::Integer, vrs, out, |v, i| v.integer[i])
        })
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBoolean";
    unsafe {
        with_instance::<M>(c, F, allowed::GET, |inst| {
            let vrs = slice(vr, n, "vr", F)?;
            let out = slice_mut(value, n, "value", F)?;
            inst.get(F, Kind::Boolean, vrs, out, |v, i| fmi2Boolean::from(v.boolean[i]))
        })
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetString";
    unsafe {
        with_instance::<M>(c, F, allowed::GET, |_| {
            let vrs = slice(vr, n, "vr", F)?;
            slice_mut(value, n, "value", F)?;
            match vrs.first() {
                Some(&vr) => Err(no_string(F, vr)),
                None => Ok(LogStatus::Ok),
            }
        })
    }
}

fn no_string(function: &'static str, vr: u32) -> CallError {
    CallError::Invalid(format!("{function}: unknown value reference {vr} (this FMU has no String variables)"))
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetReal";
    unsafe {
        with_instance::<M>(c, F, allowed::SET, |inst| {
            inst.set_real(slice(vr, n, "vr", F)?, slice(value, n, "value", F)?)?;
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2SetInteger";
    unsafe {
        with_instance::<M>(c, F, allowed::SET, |inst| {
            inst.set_integer(slice(vr, n, "vr", F)?, slice(value, n, "value", F)?)?;
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2SetBoolean";
    unsafe {
        with_instance::<M>(c, F, allowed::SET, |inst| {
            let values: Vec<bool> = slice(value, n, "value", F)?.iter().map(|&b| b != 0).collect();
            inst.set_boolean(slice(vr, n, "vr", F)?, &values)?;
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetString";
    unsafe {
        with_instance::<M>(c, F, allowed::SET, |_| {
            let vrs = slice(vr, n, "vr", F)?;
            slice(value, n, "value", F)?;
            match vrs.first() {
                Some(&vr) => Err(no_string(F, vr)),
                None => Ok(LogStatus::Ok),
            }
        })
    }
}

/// Resolve an fmi2FMUstate to one of this instance's state handles, or explain why it is not
/// one (without reading it).
///
/// # Safety
/// The returned reference aliases a box that `h` owns: the caller must not use it after that
/// state is freed (fmi2FreeFMUstate, fmi2FreeInstance), nor hold two at once for one state.
unsafe fn state_handle<'a, M: Model>(
    h: &Handle<M>,
    s: fmi2FMUstate,
    function: &str,
) -> Result<&'a mut StateHandle<M>, CallError> {
    if s.is_null() {
        return Err(CallError::Invalid(format!("{function}: FMUstate is NULL")));
    }
    let s = s as *mut StateHandle<M>;
    if !h.states.contains(&s) {
        return Err(CallError::Invalid(format!(
            "{function}: this FMUstate was not made by this instance (or was freed): a state belongs to the instance \
             that made it; to move a state to another instance, serialize it and deserialize it there"
        )));
    }
    // SAFETY: one of this instance's live state boxes (made by `new_state`, not yet freed).
    Ok(unsafe { &mut *s })
}

/// A new state owned by the instance.
fn new_state<M: Model>(h: &mut Handle<M>, snapshot: Snapshot<M>) -> fmi2FMUstate {
    let s = Box::into_raw(Box::new(StateHandle { snapshot, bytes: None }));
    h.states.push(s);
    s as fmi2FMUstate
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    unsafe {
        with_handle::<M>(c, F, allowed::ANY_BUT_FATAL, |h| {
            if s.is_null() {
                return Err(CallError::Invalid(format!("{F}: FMUstate pointer is NULL")));
            }
            let snapshot = h.instance.snapshot();
            if (*s).is_null() {
                *s = new_state(h, snapshot);
            } else {
                let st = state_handle::<M>(h, *s, F)?;
                st.snapshot = snapshot;
                st.bytes = None;
            }
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    unsafe {
        with_handle::<M>(c, F, allowed::ANY_BUT_FATAL, |h| {
            let st = state_handle::<M>(h, s, F)?;
            h.instance.restore(&st.snapshot);
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    unsafe {
        with_handle::<M>(c, F, allowed::ANY, |h| {
            if s.is_null() || (*s).is_null() {
                return Ok(LogStatus::Ok);
            }
            let st = state_handle::<M>(h, *s, F)? as *mut StateHandle<M>;
            h.states.retain(|&p| p != st);
            drop(Box::from_raw(st));
            *s = std::ptr::null_mut();
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    unsafe {
        with_handle::<M>(c, F, allowed::ANY_BUT_FATAL, |h| {
            let st = state_handle::<M>(h, s, F)?;
            if size.is_null() {
                return Err(CallError::Invalid(format!("{F}: size is NULL")));
            }
            let bytes = Instance::<M>::serialize(&st.snapshot)?;
            *size = bytes.len();
            st.bytes = Some(bytes);
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(c: fmi2Component, s: fmi2FMUstate, buffer: *mut fmi2Byte, size: usize) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    unsafe {
        with_handle::<M>(c, F, allowed::ANY_BUT_FATAL, |h| {
            let st = state_handle::<M>(h, s, F)?;
            let bytes = match st.bytes.take() {
                Some(b) => b,
                None => Instance::<M>::serialize(&st.snapshot)?,
            };
            if size < bytes.len() {
                let n = bytes.len();
                st.bytes = Some(bytes);
                return Err(CallError::Invalid(format!("{F}: buffer of {size} bytes is smaller than the state ({n} bytes)")));
            }
            let out = slice_mut(buffer as *mut u8, bytes.len(), "serializedState", F)?;
            out.copy_from_slice(&bytes);
            st.bytes = Some(bytes);
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    s: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        with_handle::<M>(c, F, allowed::ANY_BUT_FATAL, |h| {
            if s.is_null() {
                return Err(CallError::Invalid(format!("{F}: FMUstate pointer is NULL")));
            }
            let bytes = slice(buffer as *const u8, size, "serializedState", F)?;
            let snapshot = h.instance.deserialize(bytes)?;
            if !(*s).is_null() {
                let st = state_handle::<M>(h, *s, F)?;
                st.snapshot = snapshot;
                st.bytes = None;
            } else {
                *s = new_state(h, snapshot);
            }
            Ok(LogStatus::Ok)
        })
    }
}

/// A capability this FMU declares false: the function exists, logs why, returns fmi2Error.
pub unsafe fn unsupported<M: Model>(c: fmi2Component, function: &'static str, why: &'static str) -> fmi2Status {
    unsafe { with_instance::<M>(c, function, allowed::ANY_BUT_FATAL, |_| Err(CallError::Invalid(format!("{function}: {why}")))) }
}

pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetRealInputDerivatives", allowed::DERIVATIVES, |_| {
            Err(CallError::Invalid("fmi2SetRealInputDerivatives: not supported (canInterpolateInputs = false)".into()))
        })
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetRealOutputDerivatives", allowed::GET, |_| {
            Err(CallError::Invalid("fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = 0)".into()))
        })
    }
}

pub unsafe fn do_step<M: Model>(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_set_prior: fmi2Boolean) -> fmi2Status {
    unsafe { with_handle_showing::<M>(c, "fmi2DoStep", allowed::STEP, true, |handle| handle.instance.do_step(t, h)) }
}

pub unsafe fn get_status<M: Model>(c: fmi2Component, _kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    unsafe {
        with_instance::<M>(c, F, allowed::STATUS, |_| {
            if !value.is_null() {
                *value = ERROR;
            }
            Err(CallError::Invalid(format!("{F}: no asynchronous step exists (canRunAsynchronuously = false)")))
        })
    }
}

pub unsafe fn get_real_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    unsafe {
        with_instance::<M>(c, F, allowed::STATUS, |inst| {
            if value.is_null() {
                return Err(CallError::Invalid(format!("{F}: value is NULL")));
            }
            if kind != fmi2StatusKind_fmi2LastSuccessfulTime {
                return Err(CallError::Invalid(format!("{F}: only fmi2LastSuccessfulTime is a Real status (kind {kind})")));
            }
            *value = inst.time;
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn get_integer_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    unsafe {
        with_instance::<M>(c, F, allowed::STATUS, |_| {
            Err(CallError::Invalid(format!("{F}: there is no Integer status (kind {kind})")))
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    unsafe {
        with_instance::<M>(c, F, allowed::STATUS, |inst| {
            if value.is_null() {
                return Err(CallError::Invalid(format!("{F}: value is NULL")));
            }
            if kind != fmi2StatusKind_fmi2Terminated {
                return Err(CallError::Invalid(format!("{F}: only fmi2Terminated is a Boolean status (kind {kind})")));
            }
            *value = fmi2Boolean::from(inst.state == State::StepFailed);
            Ok(LogStatus::Ok)
        })
    }
}

pub unsafe fn get_string_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    unsafe {
        with_instance::<M>(c, F, allowed::STATUS, |_| {
            if !value.is_null() {
                *value = std::ptr::null();
            }
            Err(CallError::Invalid(format!(
                "{F}: there is no String status (kind {kind}; asynchronous stepping is not supported)"
            )))
        })
    }
}
