//! The FMU's side: blocksim's library as an FMU binary. `fmi2.rs` and `fmi3.rs` export the C
//! functions of FMI 2.0 and FMI 3.0 co-simulation over one [`Instance`]; the diagram to run is
//! read from the FMU's `resources/` folder, where `export-fmu` put it with the files it uses.

/// Defines FMI functions this FMU does not provide: each logs so and returns an error.
macro_rules! unsupported {
    ($($name:ident($($ty:ty),*);)*) => {$(
        #[doc = concat!("`", stringify!($name), "`: not provided by blocksim FMUs (an error).")]
        ///
        /// # Safety
        /// `c` is an instance of this library.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: *mut std::ffi::c_void, $(_: $ty),*) -> std::ffi::c_int {
            unsafe {
                $crate::fmi::export::with_instance(c, |i| {
                    i.log($crate::fmi::export::Status::Error, concat!(stringify!($name), " is not provided by blocksim FMUs"));
                    $crate::fmi::export::Status::Error
                })
            }
        }
    )*};
}

mod fmi2;
mod fmi3;

use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use super::slave::Slave;

/// The file in `resources/` that names the diagram and the token it was exported with.
pub const MANIFEST: &str = "blocksim-fmu.json";

/// What `resources/blocksim-fmu.json` holds.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// The diagram, relative to `resources/`.
    pub diagram: String,
    /// The `guid` / `instantiationToken` of the model description.
    pub token: String,
    /// The `--set NAME=VALUE` pairs of the export.
    pub sets: Vec<(String, String)>,
    /// The `--variant SLOT=CHOICE` pairs of the export.
    pub variants: Vec<(String, String)>,
}

/// How an instance reports to its importer.
pub(crate) enum Logger {
    /// FMI 2's variadic logger and its environment.
    Two(Option<fmi2::CallbackLogger>, *mut std::ffi::c_void),
    /// FMI 3's message logger and its environment.
    Three(Option<fmi3::LogMessage>, *mut std::ffi::c_void),
}

/// Where an instance is in FMI's state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
    /// A fault ended the run: only reset, terminate or free remain.
    Failed,
}

/// One FMU instance.
pub(crate) struct Instance {
    name: String,
    slave: Slave,
    logger: Logger,
    phase: Phase,
    logging: bool,
}

/// FMI's status codes, the same numbers in FMI 2 and 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub(crate) enum Status {
    Ok = 0,
    Error = 3,
    Fatal = 4,
}

impl Instance {
    /// An instance of the FMU whose resources are at `resources`, after checking its token.
    pub fn new(
        name: String,
        resources: &Path,
        token: &str,
        logger: Logger,
    ) -> Result<Self, (Logger, String)> {
        let manifest = match read_manifest(resources) {
            Ok(m) => m,
            Err(e) => return Err((logger, e)),
        };
        if manifest.token != token {
            let e = format!(
                "the instantiation token `{token}` is not this FMU's (`{}`): the model description and the binary come from different exports",
                manifest.token
            );
            return Err((logger, e));
        }
        let base = crate::diagram::Overrides {
            sets: manifest.sets,
            variants: manifest.variants,
            ..Default::default()
        };
        match Slave::new(resources.join(&manifest.diagram), base) {
            Ok(slave) => Ok(Self {
                name,
                slave,
                logger,
                phase: Phase::Instantiated,
                logging: true,
            }),
            Err(e) => Err((logger, e)),
        }
    }

    /// Reports `message` with `status` through the importer's logger.
    pub fn log(&self, status: Status, message: &str) {
        if status == Status::Ok && !self.logging {
            return;
        }
        log_to(&self.logger, &self.name, status, message);
    }

    /// `result` as a status, an error logged (and the instance failed, when `fails_run`).
    fn report(&mut self, result: Result<(), String>, fails_run: bool) -> Status {
        match result {
            Ok(()) => Status::Ok,
            Err(message) => {
                self.log(Status::Error, &message);
                if fails_run {
                    self.phase = Phase::Failed;
                }
                Status::Error
            }
        }
    }

    /// Refuses a call outside the phases it is allowed in.
    fn expect(&mut self, call: &str, allowed: &[Phase]) -> Result<(), String> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(format!(
                "{call} is not allowed now (the instance is {:?})",
                self.phase
            ))
        }
    }

    /// Enters initialisation, with the experiment's start and stop time when the call gives
    /// them (FMI 3; FMI 2 gave them to `fmi2SetupExperiment`).
    fn enter_initialization(&mut self, setup: Option<(f64, Option<f64>)>) -> Status {
        let r = self
            .expect("EnterInitializationMode", &[Phase::Instantiated])
            .map(|()| {
                if let Some((start, stop)) = setup {
                    self.slave.setup(start, stop);
                }
                self.phase = Phase::Initialization;
            });
        self.report(r, false)
    }

    fn exit_initialization(&mut self) -> Status {
        let r = self
            .expect("ExitInitializationMode", &[Phase::Initialization])
            .and_then(|()| self.slave.initialize())
            .map(|()| self.phase = Phase::Stepping);
        self.report(r, true)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Status {
        let r = self
            .expect("DoStep", &[Phase::Stepping])
            .and_then(|()| self.slave.do_step(t, h));
        self.report(r, true)
    }

    fn terminate(&mut self) -> Status {
        self.phase = Phase::Terminated;
        Status::Ok
    }

    fn reset(&mut self) -> Status {
        self.slave.reset();
        self.phase = Phase::Instantiated;
        Status::Ok
    }

    /// Reads `n` variables into `out` (`out` has room for `n`).
    fn get(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let r = vrs.iter().zip(out.iter_mut()).try_for_each(|(vr, value)| {
            *value = self.slave.get(*vr)?;
            Ok(())
        });
        self.report(r, false)
    }

    fn set(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        let r = self
            .expect(
                "SetReal / SetFloat64",
                &[Phase::Instantiated, Phase::Initialization, Phase::Stepping],
            )
            .and_then(|()| {
                vrs.iter()
                    .zip(values)
                    .try_for_each(|(vr, v)| self.slave.set(*vr, *v))
            });
        self.report(r, false)
    }
}

/// What an instantiate call was given, as text.
pub(crate) struct Request<'a> {
    name: &'a str,
    token: &'a str,
    /// FMI 2's resource URI or FMI 3's resource path.
    resources: &'a str,
    logging: bool,
}

/// A new instance as the pointer an instantiate function returns, or null with the reason
/// logged; a panic is caught (an FMU must not unwind into its importer).
fn instantiate(request: &Request, logger: Logger) -> *mut std::ffi::c_void {
    let created = catch_unwind(AssertUnwindSafe(|| {
        let resources = match resource_path(request.resources) {
            Ok(p) => p,
            Err(e) => return Err((logger, e)),
        };
        Instance::new(request.name.to_string(), &resources, request.token, logger)
    }));
    match created {
        Ok(Ok(mut instance)) => {
            instance.logging = request.logging;
            Box::into_raw(Box::new(instance)) as *mut std::ffi::c_void
        }
        Ok(Err((logger, e))) => {
            log_to(&logger, request.name, Status::Error, &e);
            std::ptr::null_mut()
        }
        Err(_) => std::ptr::null_mut(),
    }
}

/// Frees an instance made by [`instantiate`].
///
/// # Safety
/// `c` is null or an instance of this library not yet freed.
unsafe fn free(c: *mut std::ffi::c_void) {
    if !c.is_null() {
        // SAFETY: `c` came from `Box::into_raw` in `instantiate`.
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    }
}

/// Reports through `logger`. FMI 2's logger takes a printf format: the message is passed as
/// the format itself with every `%` doubled, so that an importer that cannot expand arguments
/// (one written in a language without C varargs) still reads it whole.
fn log_to(logger: &Logger, name: &str, status: Status, message: &str) {
    let clean = message.replace('\0', " ");
    let category = if status == Status::Ok {
        c"logStatusOK"
    } else {
        c"logStatusError"
    };
    match *logger {
        Logger::Two(Some(log), env) => {
            let name = std::ffi::CString::new(name.replace('\0', " ")).unwrap_or_default();
            let format = std::ffi::CString::new(clean.replace('%', "%%")).unwrap_or_default();
            // SAFETY: the importer gave this function for exactly these arguments; the format
            // has no conversion that would read a variadic argument.
            unsafe {
                log(
                    env,
                    name.as_ptr(),
                    status as i32,
                    category.as_ptr(),
                    format.as_ptr(),
                )
            }
        }
        Logger::Three(Some(log), env) => {
            let text = std::ffi::CString::new(clean).unwrap_or_default();
            // SAFETY: as above.
            unsafe { log(env, status as i32, category.as_ptr(), text.as_ptr()) }
        }
        _ => {}
    }
}

fn read_manifest(resources: &Path) -> Result<Manifest, String> {
    let path = resources.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "cannot read `{}`: {e}; the FMU's resources/ folder holds the diagram",
            path.display()
        )
    })?;
    serde_json::from_str(&text).map_err(|e| format!("`{}`: {e}", path.display()))
}

/// A C string argument, or `default` when null.
///
/// # Safety
/// `text` is null or a NUL-terminated string.
unsafe fn text(text: *const c_char, default: &str) -> String {
    if text.is_null() {
        default.to_string()
    } else {
        // SAFETY: as the caller promises.
        unsafe { CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned()
    }
}

/// A local path from FMI 2's `fmuResourceLocation` URI (`file:///tmp/x/resources`, percent
/// decoded) or FMI 3's `resourcePath`.
fn resource_path(location: &str) -> Result<PathBuf, String> {
    let path = match location.strip_prefix("file://") {
        Some(rest) => rest.to_string(),
        None => match location.strip_prefix("file:") {
            Some(rest) => rest.to_string(),
            None if location.starts_with('/') => location.to_string(),
            None => {
                return Err(format!(
                    "the resource location `{location}` is not a file: URI or an absolute path"
                ));
            }
        },
    };
    // `file://host/path`: only the local host
    let path = match path.strip_prefix("localhost") {
        Some(rest) => rest.to_string(),
        None => path,
    };
    let mut bytes = Vec::with_capacity(path.len());
    let mut rest = path.as_bytes();
    while let Some((&b, tail)) = rest.split_first() {
        if b == b'%' && tail.len() >= 2 {
            let hex = std::str::from_utf8(&tail[..2]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                bytes.push(v);
                rest = &tail[2..];
                continue;
            }
        }
        bytes.push(b);
        rest = tail;
    }
    let text = String::from_utf8(bytes).map_err(|_| format!("`{location}` is not UTF-8"))?;
    Ok(PathBuf::from(text))
}

/// Runs `body` on the instance behind `c`, catching a panic (an FMU must not unwind into its
/// importer) and reporting it as fatal.
///
/// # Safety
/// `c` is null or a pointer returned by this library's instantiate functions, not yet freed.
unsafe fn with_instance(
    c: *mut std::ffi::c_void,
    body: impl FnOnce(&mut Instance) -> Status,
) -> i32 {
    if c.is_null() {
        return Status::Error as i32;
    }
    // SAFETY: as the caller promises; the importer does not call one instance from two threads
    // at once (FMI's rule).
    let instance = unsafe { &mut *(c as *mut Instance) };
    match catch_unwind(AssertUnwindSafe(|| body(instance))) {
        Ok(status) => status as i32,
        Err(_) => {
            instance.phase = Phase::Failed;
            instance.log(
                Status::Fatal,
                "internal error (a panic in blocksim); please report it",
            );
            Status::Fatal as i32
        }
    }
}

/// The slices of a value-reference call.
///
/// # Safety
/// `vrs` and `values` point to `n` elements each (or `n` is 0).
unsafe fn slices<'a, T>(
    vrs: *const u32,
    n: usize,
    values: *mut T,
) -> Option<(&'a [u32], &'a mut [T])> {
    if n == 0 {
        return Some((&[], &mut []));
    }
    if vrs.is_null() || values.is_null() {
        return None;
    }
    // SAFETY: as the caller promises.
    Some(unsafe {
        (
            std::slice::from_raw_parts(vrs, n),
            std::slice::from_raw_parts_mut(values, n),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_locations_become_paths() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
        assert_eq!(
            resource_path("file:/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert_eq!(
            resource_path("file://localhost/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert_eq!(resource_path("/tmp/x/").unwrap(), PathBuf::from("/tmp/x/"));
        assert!(resource_path("http://example.com/x").is_err());
    }
}
