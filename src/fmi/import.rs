//! Calling an FMU's binary: its `modelDescription.xml` read, its shared library for this
//! platform loaded, one co-simulation instance driven through FMI 2.0 or 3.0.

use std::ffi::{CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::description::FmiVersion;

/// An FMU variable the `fmu` block uses.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuVariable {
    /// Its name.
    pub name: String,
    /// Its value reference.
    pub vr: u32,
    /// `parameter`, `input`, `output`, `local`, …
    pub causality: String,
    /// Its unit, or `-`.
    pub unit: String,
    /// Its start value, if the description gives one.
    pub start: Option<f64>,
}

/// What the block needs of a `modelDescription.xml`.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    /// FMI 2.0 or 3.0.
    pub version: FmiVersion,
    /// The binary's name without extension.
    pub model_identifier: String,
    /// FMI 2's `guid` or FMI 3's `instantiationToken`.
    pub token: String,
    /// The real (FMI 2) or Float64 (FMI 3) variables.
    pub variables: Vec<FmuVariable>,
}

/// Reads the description in `dir` (an unpacked FMU); `fmu` names it in messages. A variable
/// of a type the block does not handle is refused when it is an input, an output or a
/// parameter, and skipped otherwise.
pub fn read_description(dir: &Path, fmu: &Path) -> Result<ModelDescription, String> {
    let path = dir.join("modelDescription.xml");
    let named = |m: String| format!("`{}`: modelDescription.xml: {m}", fmu.display());
    let text = std::fs::read_to_string(&path).map_err(|e| named(e.to_string()))?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| named(e.to_string()))?;
    let root = doc.root_element();
    let version = match root.attribute("fmiVersion") {
        Some(v) if v.starts_with("2.") => FmiVersion::Two,
        Some(v) if v.starts_with("3.") => FmiVersion::Three,
        other => {
            return Err(named(format!(
                "fmiVersion is {other:?}; the `fmu` block reads FMI 2.0 and 3.0"
            )));
        }
    };
    let token = match version {
        FmiVersion::Two => root.attribute("guid"),
        FmiVersion::Three => root.attribute("instantiationToken"),
    }
    .unwrap_or_default()
    .to_string();
    let cs = root
        .children()
        .find(|n| n.has_tag_name("CoSimulation"))
        .ok_or_else(|| {
            named(
                "the FMU has no <CoSimulation> interface; the `fmu` block runs co-simulation FMUs"
                    .into(),
            )
        })?;
    let model_identifier = cs
        .attribute("modelIdentifier")
        .ok_or_else(|| named("<CoSimulation> has no modelIdentifier".into()))?
        .to_string();
    let variables_node = root
        .children()
        .find(|n| n.has_tag_name("ModelVariables"))
        .ok_or_else(|| named("no <ModelVariables>".into()))?;
    let mut variables = Vec::new();
    for v in variables_node.children().filter(|n| n.is_element()) {
        let (name, vr, causality) = (
            v.attribute("name").unwrap_or_default(),
            v.attribute("valueReference")
                .and_then(|r| r.parse::<u32>().ok()),
            v.attribute("causality").unwrap_or("local"),
        );
        let real = match version {
            FmiVersion::Two => v
                .children()
                .find(|n| n.is_element())
                .filter(|n| n.has_tag_name("Real")),
            FmiVersion::Three => v.has_tag_name("Float64").then_some(v),
        };
        let type_name = match version {
            FmiVersion::Two => v
                .children()
                .find(|n| n.is_element())
                .map_or("?", |n| n.tag_name().name()),
            FmiVersion::Three => v.tag_name().name(),
        };
        let used = matches!(causality, "input" | "output" | "parameter");
        let Some(real) = real else {
            if used {
                return Err(named(format!(
                    "variable `{name}` ({causality}) has type {type_name}; the `fmu` block handles {} variables only",
                    match version {
                        FmiVersion::Two => "Real",
                        FmiVersion::Three => "Float64",
                    }
                )));
            }
            continue;
        };
        if real.children().any(|n| n.has_tag_name("Dimension")) {
            if used {
                return Err(named(format!(
                    "variable `{name}` is an array; the `fmu` block handles scalar variables only"
                )));
            }
            continue;
        }
        let vr =
            vr.ok_or_else(|| named(format!("variable `{name}` has no valid valueReference")))?;
        variables.push(FmuVariable {
            name: name.to_string(),
            vr,
            causality: causality.to_string(),
            unit: real.attribute("unit").unwrap_or("-").to_string(),
            start: real.attribute("start").and_then(|s| s.trim().parse().ok()),
        });
    }
    Ok(ModelDescription {
        version,
        model_identifier,
        token,
        variables,
    })
}

/// The shared library of the unpacked FMU in `dir` for this platform.
pub fn binary_path(dir: &Path, md: &ModelDescription, fmu: &Path) -> Result<PathBuf, String> {
    let platform = md.version.platform_folder();
    let path = dir
        .join("binaries")
        .join(platform)
        .join(format!("{}.so", md.model_identifier));
    if path.is_file() {
        return Ok(path);
    }
    let present: Vec<String> = std::fs::read_dir(dir.join("binaries"))
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    Err(format!(
        "`{}` has no binary for this platform: expected binaries/{platform}/{}.so; it has {}",
        fmu.display(),
        md.model_identifier,
        if present.is_empty() {
            "no binaries".to_string()
        } else {
            format!("binaries for {}", present.join(", "))
        }
    ))
}

/// What the FMU told its logger, kept for error messages.
#[derive(Default)]
struct Messages(Mutex<Vec<String>>);

impl Messages {
    fn push(&self, text: String) {
        if let Ok(mut m) = self.0.lock() {
            if m.len() == 100 {
                m.remove(0);
            }
            m.push(text);
        }
    }

    fn drain(&self) -> String {
        self.0
            .lock()
            .map(|mut m| std::mem::take(&mut *m).join("; "))
            .unwrap_or_default()
    }
}

// FMI 2's logger is variadic; a stable Rust function cannot be. Its fixed arguments arrive the
// same way on x86_64, so this reads those and shows the message, a printf format, with `%%`
// read as `%` and any other conversion left unexpanded (and said so).
unsafe extern "C" fn fmi2_logger(
    env: *mut c_void,
    _instance: *const c_char,
    _status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() || message.is_null() {
        return;
    }
    // SAFETY: `env` is the `Messages` this module passed as the component environment.
    let messages = unsafe { &*(env as *const Messages) };
    let format = unsafe { std::ffi::CStr::from_ptr(message) }.to_string_lossy();
    let text = format.replace("%%", "\u{0}");
    let text = if text.contains('%') {
        format!(
            "{} (its printf arguments are not shown)",
            text.replace('\u{0}', "%")
        )
    } else {
        text.replace('\u{0}', "%")
    };
    messages.push(text);
}

unsafe extern "C" fn fmi3_logger(
    env: *mut c_void,
    _status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() || message.is_null() {
        return;
    }
    // SAFETY: as for `fmi2_logger`; FMI 3's message is plain text.
    let messages = unsafe { &*(env as *const Messages) };
    let text = unsafe { std::ffi::CStr::from_ptr(message) }.to_string_lossy();
    messages.push(text.into_owned());
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

unsafe extern "C" fn fmi2_allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: the C library's allocator.
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn fmi2_free(p: *mut c_void) {
    // SAFETY: `p` came from `fmi2_allocate` (or is null).
    unsafe { free(p) }
}

/// `fmi2CallbackFunctions` as the importer passes it.
#[repr(C)]
struct Fmi2Callbacks {
    logger: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
    allocate: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    free: unsafe extern "C" fn(*mut c_void),
    step_finished: *const c_void,
    environment: *mut c_void,
}

type Status = c_int;
const OK: Status = 0;
const WARNING: Status = 1;

/// The FMI 2 functions the block calls.
struct Fmi2 {
    instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Fmi2Callbacks,
        c_int,
        c_int,
    ) -> *mut c_void,
    free_instance: unsafe extern "C" fn(*mut c_void),
    setup_experiment: unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> Status,
    enter_initialization: unsafe extern "C" fn(*mut c_void) -> Status,
    exit_initialization: unsafe extern "C" fn(*mut c_void) -> Status,
    terminate: unsafe extern "C" fn(*mut c_void) -> Status,
    get_real: unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64) -> Status,
    set_real: unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64) -> Status,
    do_step: unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> Status,
}

/// The FMI 3 functions the block calls.
struct Fmi3 {
    #[allow(clippy::type_complexity)] // FMI 3.0's signature
    instantiate: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        *const u32,
        usize,
        *mut c_void,
        Option<unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char)>,
        *const c_void,
    ) -> *mut c_void,
    free_instance: unsafe extern "C" fn(*mut c_void),
    enter_initialization: unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> Status,
    exit_initialization: unsafe extern "C" fn(*mut c_void) -> Status,
    terminate: unsafe extern "C" fn(*mut c_void) -> Status,
    get_float64: unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> Status,
    set_float64: unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> Status,
    #[allow(clippy::type_complexity)] // FMI 3.0's signature
    do_step: unsafe extern "C" fn(
        *mut c_void,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> Status,
}

enum Api {
    Two(Fmi2),
    Three(Fmi3),
}

/// A loaded FMU binary with one instance.
pub struct Instance {
    api: Api,
    handle: *mut c_void,
    messages: Box<Messages>,
    /// FMI 2 keeps the pointer to its callbacks: they live as long as the instance.
    _callbacks: Option<Box<Fmi2Callbacks>>,
    /// Kept loaded for as long as the instance (its functions point into it).
    _library: libloading::Library,
    name: String,
}

// SAFETY: the instance is used by one thread at a time (the block holds it in a Mutex), which
// is all FMI asks; the handle and callbacks are owned by it alone.
unsafe impl Send for Instance {}

/// Why a binary did not load: the system's own message, and a hint for FMUs that expect to
/// run inside Python.
fn load_error(e: &libloading::Error) -> String {
    let said = match std::error::Error::source(e) {
        Some(source) => format!("{e}: {source}"),
        None => e.to_string(),
    };
    if said.contains("undefined symbol: Py") || said.contains("undefined symbol: _Py") {
        format!(
            "{said} (the FMU calls into Python, as pythonfmu's do: start blocksim with Python's library preloaded, e.g. LD_PRELOAD=$(python3 -c 'import sysconfig; print(sysconfig.get_config_var(\"LIBDIR\"))')/libpython3.so)"
        )
    } else {
        said
    }
}

/// A symbol of `library` as a function pointer of type `T`.
///
/// # Safety
/// `T` is the symbol's true function type.
unsafe fn symbol<T: Copy>(
    library: &libloading::Library,
    name: &str,
    binary: &Path,
) -> Result<T, String> {
    // SAFETY: as the caller promises.
    unsafe { library.get::<T>(name.as_bytes()) }
        .map(|s| *s)
        .map_err(|e| format!("`{}` does not export {name}: {e}", binary.display()))
}

impl Instance {
    /// Loads the binary of the unpacked FMU in `dir` and instantiates it as `name`.
    pub fn new(dir: &Path, md: &ModelDescription, fmu: &Path, name: &str) -> Result<Self, String> {
        let binary = binary_path(dir, md, fmu)?;
        // SAFETY: loading runs the library's initialisers: an FMU's binary is trusted code, as
        // in every FMI importer.
        let library = unsafe { libloading::Library::new(&binary) }
            .map_err(|e| format!("cannot load `{}`: {}", binary.display(), load_error(&e)))?;
        let messages = Box::new(Messages::default());
        let env = &*messages as *const Messages as *mut c_void;
        let cname = CString::new(name).map_err(|e| e.to_string())?;
        let token = CString::new(md.token.clone()).map_err(|e| e.to_string())?;
        let resources = dir.join("resources");
        let named = |m: &str| format!("`{}`: {m}", fmu.display());
        // SAFETY: each symbol has the type FMI gives its function.
        let (api, handle, callbacks) = unsafe {
            match md.version {
                FmiVersion::Two => {
                    let api = Fmi2 {
                        instantiate: symbol(&library, "fmi2Instantiate", &binary)?,
                        free_instance: symbol(&library, "fmi2FreeInstance", &binary)?,
                        setup_experiment: symbol(&library, "fmi2SetupExperiment", &binary)?,
                        enter_initialization: symbol(
                            &library,
                            "fmi2EnterInitializationMode",
                            &binary,
                        )?,
                        exit_initialization: symbol(
                            &library,
                            "fmi2ExitInitializationMode",
                            &binary,
                        )?,
                        terminate: symbol(&library, "fmi2Terminate", &binary)?,
                        get_real: symbol(&library, "fmi2GetReal", &binary)?,
                        set_real: symbol(&library, "fmi2SetReal", &binary)?,
                        do_step: symbol(&library, "fmi2DoStep", &binary)?,
                    };
                    let callbacks = Box::new(Fmi2Callbacks {
                        logger: fmi2_logger,
                        allocate: fmi2_allocate,
                        free: fmi2_free,
                        step_finished: std::ptr::null(),
                        environment: env,
                    });
                    let uri = CString::new(format!("file://{}", resources.display()))
                        .map_err(|e| e.to_string())?;
                    let handle = (api.instantiate)(
                        cname.as_ptr(),
                        1,
                        token.as_ptr(),
                        uri.as_ptr(),
                        &*callbacks,
                        0,
                        0,
                    );
                    (Api::Two(api), handle, Some(callbacks))
                }
                FmiVersion::Three => {
                    let api = Fmi3 {
                        instantiate: symbol(&library, "fmi3InstantiateCoSimulation", &binary)?,
                        free_instance: symbol(&library, "fmi3FreeInstance", &binary)?,
                        enter_initialization: symbol(
                            &library,
                            "fmi3EnterInitializationMode",
                            &binary,
                        )?,
                        exit_initialization: symbol(
                            &library,
                            "fmi3ExitInitializationMode",
                            &binary,
                        )?,
                        terminate: symbol(&library, "fmi3Terminate", &binary)?,
                        get_float64: symbol(&library, "fmi3GetFloat64", &binary)?,
                        set_float64: symbol(&library, "fmi3SetFloat64", &binary)?,
                        do_step: symbol(&library, "fmi3DoStep", &binary)?,
                    };
                    let path = CString::new(format!("{}/", resources.display()))
                        .map_err(|e| e.to_string())?;
                    let handle = (api.instantiate)(
                        cname.as_ptr(),
                        token.as_ptr(),
                        path.as_ptr(),
                        false,
                        false,
                        false,
                        false,
                        std::ptr::null(),
                        0,
                        env,
                        Some(fmi3_logger),
                        std::ptr::null(),
                    );
                    (Api::Three(api), handle, None)
                }
            }
        };
        if handle.is_null() {
            let said = messages.drain();
            return Err(named(&format!(
                "the FMU refused to instantiate{}",
                if said.is_empty() {
                    String::new()
                } else {
                    format!(": {said}")
                }
            )));
        }
        Ok(Self {
            api,
            handle,
            messages,
            _callbacks: callbacks,
            _library: library,
            name: fmu.display().to_string(),
        })
    }

    /// A status as a result: an error names the call and what the FMU logged.
    fn check(&self, call: &str, status: Status) -> Result<(), String> {
        if status == OK || status == WARNING {
            return Ok(());
        }
        let said = self.messages.drain();
        Err(format!(
            "`{}`: {call} returned status {status}{}",
            self.name,
            if said.is_empty() {
                String::new()
            } else {
                format!(": {said}")
            }
        ))
    }

    /// Sets the start values `(vr, value)`, then initialises the experiment from `start`.
    pub fn initialize(&self, start: f64, values: &[(u32, f64)]) -> Result<(), String> {
        let h = self.handle;
        // SAFETY: `h` is this library's live instance; the buffers have the lengths given.
        unsafe {
            match &self.api {
                Api::Two(api) => {
                    self.check(
                        "fmi2SetupExperiment",
                        (api.setup_experiment)(h, 0, 0.0, start, 0, 0.0),
                    )?;
                    self.set(values)?;
                    self.check("fmi2EnterInitializationMode", (api.enter_initialization)(h))?;
                    self.check("fmi2ExitInitializationMode", (api.exit_initialization)(h))
                }
                Api::Three(api) => {
                    self.check(
                        "fmi3EnterInitializationMode",
                        (api.enter_initialization)(h, false, 0.0, start, false, 0.0),
                    )?;
                    self.set(values)?;
                    self.check("fmi3ExitInitializationMode", (api.exit_initialization)(h))
                }
            }
        }
    }

    /// Sets variables `(vr, value)`.
    pub fn set(&self, values: &[(u32, f64)]) -> Result<(), String> {
        let (vrs, vals): (Vec<u32>, Vec<f64>) = values.iter().copied().unzip();
        self.set_inputs(&vrs, &vals)
    }

    /// Sets variables `vrs` to `values` (no allocation: the step loop's call).
    pub fn set_inputs(&self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: as in `initialize`.
        unsafe {
            match &self.api {
                Api::Two(api) => self.check(
                    "fmi2SetReal",
                    (api.set_real)(self.handle, vrs.as_ptr(), vrs.len(), values.as_ptr()),
                ),
                Api::Three(api) => self.check(
                    "fmi3SetFloat64",
                    (api.set_float64)(
                        self.handle,
                        vrs.as_ptr(),
                        vrs.len(),
                        values.as_ptr(),
                        values.len(),
                    ),
                ),
            }
        }
    }

    /// Reads variables `vrs` into `out`.
    pub fn get(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: as in `initialize`.
        unsafe {
            match &self.api {
                Api::Two(api) => self.check(
                    "fmi2GetReal",
                    (api.get_real)(self.handle, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                ),
                Api::Three(api) => self.check(
                    "fmi3GetFloat64",
                    (api.get_float64)(
                        self.handle,
                        vrs.as_ptr(),
                        vrs.len(),
                        out.as_mut_ptr(),
                        out.len(),
                    ),
                ),
            }
        }
    }

    /// One communication step from `t` to `t + h`.
    pub fn do_step(&self, t: f64, h: f64) -> Result<(), String> {
        // SAFETY: as in `initialize`.
        unsafe {
            match &self.api {
                Api::Two(api) => self.check("fmi2DoStep", (api.do_step)(self.handle, t, h, 1)),
                Api::Three(api) => {
                    let (mut event, mut terminate, mut early, mut last) =
                        (false, false, false, 0.0);
                    let status = (api.do_step)(
                        self.handle,
                        t,
                        h,
                        true,
                        &mut event,
                        &mut terminate,
                        &mut early,
                        &mut last,
                    );
                    self.check("fmi3DoStep", status)?;
                    if terminate {
                        return Err(format!(
                            "`{}`: the FMU asked to terminate at t = {last} s",
                            self.name
                        ));
                    }
                    Ok(())
                }
            }
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the instance is live until here; the library outlives this call.
        unsafe {
            match &self.api {
                Api::Two(api) => {
                    (api.terminate)(self.handle);
                    (api.free_instance)(self.handle);
                }
                Api::Three(api) => {
                    (api.terminate)(self.handle);
                    (api.free_instance)(self.handle);
                }
            }
        }
    }
}
