//! The FMI 3.0 co-simulation functions (`fmi3Functions.h`), over [`Instance`].
#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_void};

use super::{Instance, Logger, Request, Status, free, instantiate, slices, text, with_instance};

/// `fmi3LogMessageCallback`: (environment, status, category, message).
pub type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// The FMI version of the functions.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// A new co-simulation instance, or null with the reason logged.
///
/// # Safety
/// The arguments are as FMI 3.0 defines them.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // FMI 3.0's signature
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    token: *const c_char,
    resource_path_arg: *const c_char,
    _visible: bool,
    logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const u32,
    _n_required: usize,
    environment: *mut c_void,
    log_message: Option<LogMessage>,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    // SAFETY: FMI passes NUL-terminated strings (or null).
    let (name, token, location) = unsafe {
        (
            text(instance_name, "blocksim"),
            text(token, ""),
            text(resource_path_arg, ""),
        )
    };
    let request = Request {
        name: &name,
        token: &token,
        resources: &location,
        logging: logging_on,
    };
    instantiate(&request, Logger::Three(log_message, environment))
}

/// Model exchange is not provided: null.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3InstantiateModelExchange(
    _name: *const c_char,
    _token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _environment: *mut c_void,
    _log_message: Option<LogMessage>,
) -> *mut c_void {
    std::ptr::null_mut()
}

/// Scheduled execution is not provided: null.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _environment: *mut c_void,
    _log_message: Option<LogMessage>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> *mut c_void {
    std::ptr::null_mut()
}

/// Frees an instance.
///
/// # Safety
/// `c` is null or an instance of this library not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    unsafe { free(c) }
}

/// Turns the logging of OK messages on or off (categories are not distinguished).
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: *mut c_void,
    logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    unsafe {
        with_instance(c, |i| {
            i.logging = logging_on;
            Status::Ok
        })
    }
}

/// Enters initialisation with the experiment's start and stop time.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> c_int {
    let stop = stop_time_defined.then_some(stop_time);
    unsafe { with_instance(c, |i| i.enter_initialization(Some((start_time, stop)))) }
}

/// Ends initialisation: the diagram is built with the parameters set.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, Instance::exit_initialization) }
}

/// Ends the simulation.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, Instance::terminate) }
}

/// Back to the state after instantiation.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, Instance::reset) }
}

/// Reads Float64 variables (all scalars: `nValues` equals `nValueReferences`).
///
/// # Safety
/// `vrs` points to `nvr` elements, `values` to `n_values`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: *mut c_void,
    vrs: *const u32,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> c_int {
    unsafe {
        with_instance(c, |i| match slices(vrs, nvr.min(n_values), values) {
            Some((vrs, out)) if nvr == n_values => i.get(vrs, out),
            _ => Status::Error,
        })
    }
}

/// Sets Float64 variables: parameters (before initialisation ends) and inputs.
///
/// # Safety
/// `vrs` points to `nvr` elements, `values` to `n_values`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: *mut c_void,
    vrs: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> c_int {
    unsafe {
        with_instance(c, |i| {
            match slices(vrs, nvr.min(n_values), values as *mut f64) {
                Some((vrs, values)) if nvr == n_values => i.set(vrs, values),
                _ => Status::Error,
            }
        })
    }
}

/// Step mode follows initialisation; nothing to do.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterStepMode(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, |_| Status::Ok) }
}

/// One communication step; never an early return, an event or a request to terminate.
///
/// # Safety
/// The pointers are null or point to one element each.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // FMI 3.0's signature
pub unsafe extern "C" fn fmi3DoStep(
    c: *mut c_void,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    unsafe {
        with_instance(c, |i| {
            let status = i.do_step(t, h);
            for flag in [event_handling_needed, early_return] {
                if !flag.is_null() {
                    *flag = false;
                }
            }
            if !terminate_simulation.is_null() {
                *terminate_simulation = status != Status::Ok;
            }
            if !last_successful_time.is_null() {
                *last_successful_time = i.slave.time();
            }
            status
        })
    }
}

unsupported! {
    fmi3EnterEventMode();
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3EvaluateDiscreteStates();
    fmi3UpdateDiscreteStates(*mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64);
    fmi3GetFloat32(*const u32, usize, *mut f32, usize);
    fmi3GetInt8(*const u32, usize, *mut i8, usize);
    fmi3GetUInt8(*const u32, usize, *mut u8, usize);
    fmi3GetInt16(*const u32, usize, *mut i16, usize);
    fmi3GetUInt16(*const u32, usize, *mut u16, usize);
    fmi3GetInt32(*const u32, usize, *mut i32, usize);
    fmi3GetUInt32(*const u32, usize, *mut u32, usize);
    fmi3GetInt64(*const u32, usize, *mut i64, usize);
    fmi3GetUInt64(*const u32, usize, *mut u64, usize);
    fmi3GetBoolean(*const u32, usize, *mut bool, usize);
    fmi3GetString(*const u32, usize, *mut *const c_char, usize);
    fmi3GetBinary(*const u32, usize, *mut usize, *mut *const u8, usize);
    fmi3GetClock(*const u32, usize, *mut bool);
    fmi3SetFloat32(*const u32, usize, *const f32, usize);
    fmi3SetInt8(*const u32, usize, *const i8, usize);
    fmi3SetUInt8(*const u32, usize, *const u8, usize);
    fmi3SetInt16(*const u32, usize, *const i16, usize);
    fmi3SetUInt16(*const u32, usize, *const u16, usize);
    fmi3SetInt32(*const u32, usize, *const i32, usize);
    fmi3SetUInt32(*const u32, usize, *const u32, usize);
    fmi3SetInt64(*const u32, usize, *const i64, usize);
    fmi3SetUInt64(*const u32, usize, *const u64, usize);
    fmi3SetBoolean(*const u32, usize, *const bool, usize);
    fmi3SetString(*const u32, usize, *const *const c_char, usize);
    fmi3SetBinary(*const u32, usize, *const usize, *const *const u8, usize);
    fmi3SetClock(*const u32, usize, *const bool);
    fmi3GetNumberOfVariableDependencies(u32, *mut usize);
    fmi3GetVariableDependencies(u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize);
    fmi3GetFMUState(*mut *mut c_void);
    fmi3SetFMUState(*mut c_void);
    fmi3FreeFMUState(*mut *mut c_void);
    fmi3SerializedFMUStateSize(*mut c_void, *mut usize);
    fmi3SerializeFMUState(*mut c_void, *mut u8, usize);
    fmi3DeserializeFMUState(*const u8, usize, *mut *mut c_void);
    fmi3GetDirectionalDerivative(*const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize);
    fmi3GetAdjointDerivative(*const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize);
    fmi3GetIntervalDecimal(*const u32, usize, *mut f64, *mut c_int);
    fmi3GetIntervalFraction(*const u32, usize, *mut u64, *mut u64, *mut c_int);
    fmi3GetShiftDecimal(*const u32, usize, *mut f64);
    fmi3GetShiftFraction(*const u32, usize, *mut u64, *mut u64);
    fmi3SetIntervalDecimal(*const u32, usize, *const f64);
    fmi3SetIntervalFraction(*const u32, usize, *const u64, *const u64);
    fmi3SetShiftDecimal(*const u32, usize, *const f64);
    fmi3SetShiftFraction(*const u32, usize, *const u64, *const u64);
    fmi3GetOutputDerivatives(*const u32, usize, *const i32, *mut f64, usize);
    fmi3EnterContinuousTimeMode();
    fmi3CompletedIntegratorStep(bool, *mut bool, *mut bool);
    fmi3SetTime(f64);
    fmi3SetContinuousStates(*const f64, usize);
    fmi3GetContinuousStateDerivatives(*mut f64, usize);
    fmi3GetEventIndicators(*mut f64, usize);
    fmi3GetContinuousStates(*mut f64, usize);
    fmi3GetNominalsOfContinuousStates(*mut f64, usize);
    fmi3GetNumberOfEventIndicators(*mut usize);
    fmi3GetNumberOfContinuousStates(*mut usize);
    fmi3ActivateModelPartition(u32, f64);
}
