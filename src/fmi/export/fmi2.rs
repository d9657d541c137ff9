//! The FMI 2.0 co-simulation functions (`fmi2Functions.h`), over [`Instance`].
#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_void};

use super::{Instance, Logger, Request, Status, free, instantiate, slices, text, with_instance};

/// `fmi2CallbackLogger`: (environment, instance name, status, category, format, ...).
pub type CallbackLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Option<CallbackLogger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    component_environment: *mut c_void,
}

const CO_SIMULATION: c_int = 1;

/// The platform of the types: the standard's default.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// The FMI version of the functions.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// A new instance of the FMU (co-simulation only), or null with the reason logged.
///
/// # Safety
/// The arguments are as FMI 2.0 defines them.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    // SAFETY: FMI passes NUL-terminated strings and a valid callback table (or null).
    let (name, guid, location) = unsafe {
        (
            text(instance_name, "blocksim"),
            text(guid, ""),
            text(resource_location, ""),
        )
    };
    let (log, env) = match unsafe { functions.as_ref() } {
        Some(f) => (f.logger, f.component_environment),
        None => (None, std::ptr::null_mut()),
    };
    let logger = Logger::Two(log, env);
    if fmu_type != CO_SIMULATION {
        let refusal = "this FMU is for co-simulation only (fmi2CoSimulation); model exchange is not supported";
        super::log_to(&logger, &name, Status::Error, refusal);
        return std::ptr::null_mut();
    }
    let request = Request {
        name: &name,
        token: &guid,
        resources: &location,
        logging: logging_on != 0,
    };
    instantiate(&request, logger)
}

/// Frees an instance.
///
/// # Safety
/// `c` is null or an instance of this library not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    unsafe { free(c) }
}

/// Turns the instance's logging of OK messages on or off (categories are not distinguished).
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    unsafe {
        with_instance(c, |i| {
            i.logging = logging_on != 0;
            Status::Ok
        })
    }
}

/// Sets the experiment's start and stop time (the tolerance is the diagram's own).
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> c_int {
    unsafe {
        with_instance(c, |i| {
            i.slave
                .setup(start_time, (stop_time_defined != 0).then_some(stop_time));
            Status::Ok
        })
    }
}

/// Enters initialisation mode.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, |i| i.enter_initialization(None)) }
}

/// Ends initialisation: the diagram is built with the parameters set.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, Instance::exit_initialization) }
}

/// Ends the simulation.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, Instance::terminate) }
}

/// Back to the state after instantiation.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
    unsafe { with_instance(c, Instance::reset) }
}

/// Reads Real variables.
///
/// # Safety
/// `vr` and `value` point to `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    value: *mut f64,
) -> c_int {
    unsafe {
        with_instance(c, |i| match slices(vr, nvr, value) {
            Some((vrs, out)) => i.get(vrs, out),
            None => Status::Error,
        })
    }
}

/// Sets Real variables: parameters (before initialisation ends) and inputs.
///
/// # Safety
/// `vr` and `value` point to `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    value: *const f64,
) -> c_int {
    unsafe {
        with_instance(c, |i| match slices(vr, nvr, value as *mut f64) {
            Some((vrs, values)) => i.set(vrs, values),
            None => Status::Error,
        })
    }
}

/// One communication step.
///
/// # Safety
/// `c` is an instance of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> c_int {
    unsafe { with_instance(c, |i| i.do_step(t, h)) }
}

/// The instance's status: a step is never pending (doStep is synchronous).
///
/// # Safety
/// `value` points to one element.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, value: *mut c_int) -> c_int {
    unsafe {
        with_instance(c, |_| {
            if !value.is_null() {
                *value = Status::Ok as c_int;
            }
            Status::Ok
        })
    }
}

/// The time of the last successful step (`fmi2LastSuccessfulTime`).
///
/// # Safety
/// `value` points to one element.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    const LAST_SUCCESSFUL_TIME: c_int = 2;
    unsafe {
        with_instance(c, |i| {
            if kind != LAST_SUCCESSFUL_TIME || value.is_null() {
                return Status::Error;
            }
            *value = i.slave.time();
            Status::Ok
        })
    }
}

unsupported! {
    fmi2GetInteger(*const u32, usize, *mut c_int);
    fmi2GetBoolean(*const u32, usize, *mut c_int);
    fmi2GetString(*const u32, usize, *mut *const c_char);
    fmi2SetInteger(*const u32, usize, *const c_int);
    fmi2SetBoolean(*const u32, usize, *const c_int);
    fmi2SetString(*const u32, usize, *const *const c_char);
    fmi2GetFMUstate(*mut *mut c_void);
    fmi2SetFMUstate(*mut c_void);
    fmi2FreeFMUstate(*mut *mut c_void);
    fmi2SerializedFMUstateSize(*mut c_void, *mut usize);
    fmi2SerializeFMUstate(*mut c_void, *mut c_char, usize);
    fmi2DeSerializeFMUstate(*const c_char, usize, *mut *mut c_void);
    fmi2GetDirectionalDerivative(*const u32, usize, *const u32, usize, *const f64, *mut f64);
    fmi2SetRealInputDerivatives(*const u32, usize, *const c_int, *const f64);
    fmi2GetRealOutputDerivatives(*const u32, usize, *const c_int, *mut f64);
    fmi2CancelStep();
    fmi2GetIntegerStatus(c_int, *mut c_int);
    fmi2GetBooleanStatus(c_int, *mut c_int);
    fmi2GetStringStatus(c_int, *mut *const c_char);
}
