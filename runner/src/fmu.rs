//! One FMI 2.0 Co-Simulation FMU, loaded as any importer loads it, through the workspace's
//! importer (`fmu-import`: the archive unpacked into a private directory, modelDescription.xml
//! read, the binary `binaries/linux64/<modelIdentifier>.so` (`aarch64-linux` on ARM) opened with dlopen, and nothing but
//! the standard's C functions called through their addresses, with the C types transcribed from
//! the FMI 2.0 headers rather than taken from the aero-fmu crate). What stays here is the
//! runner's master: which calls it makes, and errors that carry the FMU's last message.

use crate::Error;
use fmu_import::archive::Unpacked;
use fmu_import::fmi2::{self, CO_SIMULATION, FALSE, FATAL, OK, Status, TRUE, status_name};
use fmu_import::Library;
use std::ffi::{CStr, CString, c_char, c_void};
use std::fmt::Display;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub use fmu_import::archive::{ModelDescription, Type, Variable};

// The runner loads the FMUs' Linux libraries (binaries/linux64 on x86-64, aarch64-linux on
// 64-bit ARM), and the logger below relies on how those two ABIs pass a variadic call's
// arguments (`fmi2::logger`).
#[cfg(not(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64"))))]
compile_error!("aero-fmu-run runs on x86-64 or aarch64 Linux");

fmu_import::functions! {
    /// The functions of the standard the runner calls: no more, so that an FMU exporting only
    /// those (the tests' stand-in AeroDAQ) loads.
    struct Functions {
        get_version: fmi2::GetVersion = "fmi2GetVersion",
        get_types_platform: fmi2::GetTypesPlatform = "fmi2GetTypesPlatform",
        instantiate: fmi2::Instantiate = "fmi2Instantiate",
        free_instance: fmi2::FreeInstance = "fmi2FreeInstance",
        setup_experiment: fmi2::SetupExperiment = "fmi2SetupExperiment",
        enter_initialization_mode: fmi2::EnterInitializationMode = "fmi2EnterInitializationMode",
        exit_initialization_mode: fmi2::ExitInitializationMode = "fmi2ExitInitializationMode",
        terminate: fmi2::Terminate = "fmi2Terminate",
        get_real: fmi2::GetReal = "fmi2GetReal",
        set_real: fmi2::SetReal = "fmi2SetReal",
        set_integer: fmi2::SetInteger = "fmi2SetInteger",
        set_boolean: fmi2::SetBoolean = "fmi2SetBoolean",
        set_string: fmi2::SetString = "fmi2SetString",
        do_step: fmi2::DoStep = "fmi2DoStep",
    }
}

/// A value for `fmi2Set*`, typed after the variable it is for.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    /// `text` read as a value of `variable`'s type; Booleans are true/false/1/0.
    pub fn parse(variable: &Variable, text: &str) -> Result<Value, Error> {
        let t = text.trim();
        let bad = |what: &str| Error::new(format!("{}: {text:?} is not {what}", variable.name));
        match variable.kind {
            Type::Real => t.parse().map(Value::Real).map_err(|_| bad("a Real number")),
            Type::Integer | Type::Enumeration => t.parse().map(Value::Integer).map_err(|_| bad("a 32-bit Integer")),
            Type::Boolean => match t {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(bad("a Boolean (true, false, 1 or 0)")),
            },
            Type::String => Ok(Value::String(text.to_owned())),
        }
    }
}

/// A loaded FMU. Field order is drop order: the library is closed before its directory goes.
pub struct Fmu {
    functions: Functions,
    /// Held only to keep the functions' code mapped.
    _library: Library,
    unpacked: Unpacked,
    pub path: PathBuf,
}

impl Fmu {
    pub fn load(path: impl AsRef<Path>) -> Result<Fmu, Error> {
        let path = path.as_ref().to_path_buf();
        let ctx = |e: &dyn Display| Error::new(format!("{}: {e}", path.display()));
        let unpacked = Unpacked::open(&path, "aero-fmu-run")?;
        let library = Library::open(unpacked.binary()).map_err(|e| ctx(&e))?;
        let functions = Functions::load(&library).map_err(|e| ctx(&e))?;
        // SAFETY: functions without arguments that return NULL or a static string.
        for (what, got, want) in unsafe { [("fmi2GetVersion", (functions.get_version)(), fmi2::VERSION), ("fmi2GetTypesPlatform", (functions.get_types_platform)(), fmi2::TYPES_PLATFORM)] } {
            let got = if got.is_null() { "NULL".into() } else { unsafe { CStr::from_ptr(got) }.to_string_lossy() };
            if got != want {
                return Err(ctx(&format!("{what}() returned {got:?}, expected {want:?}")));
            }
        }
        Ok(Fmu { functions, _library: library, unpacked, path })
    }

    pub fn description(&self) -> &ModelDescription {
        &self.unpacked.description
    }
    pub fn name(&self) -> &str {
        &self.description().model_name
    }

    /// `fmi2Instantiate` as Co-Simulation, not visible, debug logging off (as the main job's
    /// master does); the FMU's messages go to stderr.
    pub fn instantiate(&self, instance_name: &str) -> Result<Instance<'_>, Error> {
        let label = format!("{} (instance {instance_name:?})", self.name());
        let name = CString::new(instance_name).map_err(|_| Error::new(format!("{label}: instance name contains NUL")))?;
        let guid = CString::new(self.description().guid.as_str()).map_err(|_| Error::new(format!("{label}: GUID contains NUL")))?;
        let resources = CString::new(self.unpacked.resource_location()).map_err(|_| Error::new(format!("{label}: resource path contains NUL")))?;
        let mut env = Box::new(Environment {
            callbacks: fmi2::CallbackFunctions {
                logger: Some(fmi2::logger(log_message)),
                // A general importer offers the memory functions; these FMUs never call them.
                allocate_memory: Some(libc::calloc),
                free_memory: Some(libc::free),
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            },
            log: LogSink { last: Mutex::new(None) },
        });
        env.callbacks.component_environment = (&env.log as *const LogSink).cast_mut().cast();
        // SAFETY: all strings are NUL-terminated and the callbacks live in `env`, which the
        // Instance keeps (at a fixed address: boxed) until after fmi2FreeInstance.
        let component = unsafe { (self.functions.instantiate)(name.as_ptr(), CO_SIMULATION, guid.as_ptr(), resources.as_ptr(), &env.callbacks, FALSE, FALSE) };
        if component.is_null() {
            let last = env.log.take();
            return Err(Error::new(format!("{label}: fmi2Instantiate returned NULL{}", last.map(|m| format!(": {m}")).unwrap_or_default())));
        }
        Ok(Instance { fmu: self, component, env, label, initialized: false, terminated: false, failed: None })
    }
}

struct LogSink {
    last: Mutex<Option<String>>,
}

impl LogSink {
    fn take(&self) -> Option<String> {
        self.last.lock().ok().and_then(|mut m| m.take())
    }
}

struct Environment {
    callbacks: fmi2::CallbackFunctions,
    log: LogSink,
}

fn c_str<'a>(p: *const c_char) -> std::borrow::Cow<'a, str> {
    // SAFETY: the FMU passes NULL or NUL-terminated strings that live for the call.
    if p.is_null() { "".into() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy() }
}

/// The logger handed to the FMU, through [`fmi2::logger`]: a call
/// `logger(env, name, status, category, "%s", text)` lands here with `text` intact. That is how
/// the aero-fmu FMUs always call it; any other format is printed as it is, and the argument,
/// which then may hold anything, is not read.
unsafe extern "C" fn log_message(env: *mut c_void, instance: *const c_char, status: Status, category: *const c_char, format: *const c_char, arg: *const c_char) {
    let format = c_str(format);
    let text = if format == "%s" { c_str(arg) } else { format };
    let _ = writeln!(std::io::stderr(), "[{}] {} {}: {}", c_str(instance), status_name(status), c_str(category), text);
    if !env.is_null() {
        // SAFETY: the environment is the LogSink set in Fmu::instantiate, alive while the
        // instance is.
        let sink = unsafe { &*(env as *const LogSink) };
        if let Ok(mut last) = sink.last.lock() {
            *last = Some(text.into_owned());
        }
    }
}

/// One instantiated FMU. Every call's status is checked: anything but fmi2OK is an error that
/// names the model, the instance, the call and the status, with the last message the FMU
/// logged.
pub struct Instance<'f> {
    fmu: &'f Fmu,
    component: fmi2::Component,
    env: Box<Environment>,
    label: String,
    initialized: bool,
    terminated: bool,
    failed: Option<Status>,
}

impl Instance<'_> {
    #[cold]
    #[inline(never)]
    fn fail(&mut self, what: &dyn Display, status: Status) -> Error {
        self.failed = Some(status);
        let last = self.env.log.take().map(|m| format!(": {m}")).unwrap_or_else(|| " (the FMU logged no message)".into());
        Error::new(format!("{}: {what} returned {}{last}", self.label, status_name(status)))
    }

    /// `what` is formatted only on failure (format_args! merely captures references).
    #[inline]
    fn check(&mut self, status: Status, what: &dyn Display) -> Result<(), Error> {
        if status == OK { Ok(()) } else { Err(self.fail(what, status)) }
    }

    /// `fmi2SetupExperiment` with tolerance and stop time undefined, as the main job's master
    /// calls it.
    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), Error> {
        // SAFETY: a live component.
        let s = unsafe { (self.fmu.functions.setup_experiment)(self.component, FALSE, 0.0, start_time, FALSE, 0.0) };
        self.check(s, &"fmi2SetupExperiment")
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component.
        let s = unsafe { (self.fmu.functions.enter_initialization_mode)(self.component) };
        self.check(s, &"fmi2EnterInitializationMode")
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component.
        let s = unsafe { (self.fmu.functions.exit_initialization_mode)(self.component) };
        self.initialized = true;
        self.check(s, &"fmi2ExitInitializationMode")
    }

    /// One value through the setter of its type.
    pub fn set(&mut self, variable: &Variable, value: &Value) -> Result<(), Error> {
        let vr = &variable.value_reference;
        let f = &self.fmu.functions;
        // SAFETY: one value reference and one value of the setter's type.
        let (s, call) = unsafe {
            match value {
                Value::Real(x) => ((f.set_real)(self.component, vr, 1, x), "fmi2SetReal"),
                Value::Integer(i) => ((f.set_integer)(self.component, vr, 1, i), "fmi2SetInteger"),
                Value::Boolean(b) => ((f.set_boolean)(self.component, vr, 1, &if *b { TRUE } else { FALSE }), "fmi2SetBoolean"),
                Value::String(text) => {
                    let c = CString::new(text.as_str()).map_err(|_| Error::new(format!("{}: the value of {} contains NUL", self.label, variable.name)))?;
                    ((f.set_string)(self.component, vr, 1, &c.as_ptr()), "fmi2SetString")
                }
            }
        };
        self.check(s, &format_args!("{call}({} = {value:?})", variable.name))
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { (self.fmu.functions.get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.check(s, &format_args!("fmi2GetReal(value references {vrs:?})"))
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { (self.fmu.functions.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check(s, &format_args!("fmi2SetReal(value references {vrs:?}, values {values:?})"))
    }

    /// `fmi2DoStep(t, h)`; the master never rolls back, so noSetFMUStatePriorToCurrentPoint.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        // SAFETY: a live component.
        let s = unsafe { (self.fmu.functions.do_step)(self.component, t, h, TRUE) };
        self.check(s, &format_args!("fmi2DoStep(t = {t}, h = {h})"))
    }

    pub fn terminate(&mut self) -> Result<(), Error> {
        self.terminated = true;
        // SAFETY: a live component.
        let s = unsafe { (self.fmu.functions.terminate)(self.component) };
        self.check(s, &"fmi2Terminate")
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // After fmi2Fatal the standard allows no further call, not even fmi2FreeInstance; after
        // another failure only freeing is certain to be allowed.
        if self.failed == Some(FATAL) {
            return;
        }
        // SAFETY: a live component, freed once; `env` outlives the call.
        unsafe {
            if self.initialized && !self.terminated && self.failed.is_none() {
                (self.fmu.functions.terminate)(self.component);
            }
            (self.fmu.functions.free_instance)(self.component);
        }
    }
}
