//! A minimal importer for the tests: loads the real shared library with dlopen (LoadLibraryA
//! on Windows, where tests/windows/rust-tests.sh runs these tests under wine on the DLL), as a
//! tool would, and calls the exported C functions through their addresses.
#![allow(dead_code)]

pub mod fmi3;
pub mod fmi3_states;
pub mod states;

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::PathBuf;
use std::sync::Mutex;

pub const OK: c_int = 0;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;

/// The file name cargo gives the cdylib.
#[cfg(unix)]
pub const LIBRARY_FILE: &str = "libaero_fmu.so";
#[cfg(windows)]
pub const LIBRARY_FILE: &str = "aero_fmu.dll";

/// The cdylib cargo built next to the test executable.
pub fn library_path() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap();
    let p = dir.join(LIBRARY_FILE);
    assert!(p.exists(), "{} not built: run `cargo build` first", p.display());
    // `cargo test` does not rebuild the cdylib: refuse to test an old one.
    let built = std::fs::metadata(&p).unwrap().modified().unwrap();
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut stack = vec![src];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(d).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() {
                stack.push(e.path());
            } else {
                assert!(e.metadata().unwrap().modified().unwrap() <= built, "{} is older than {}: run `cargo build` before `cargo test`", p.display(), e.path().display());
            }
        }
    }
    p
}

pub struct Library(*mut c_void);
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

/// The platform's loader: open a library by path, look a symbol up by name (NULL if absent).
/// Opening the same path again returns the same handle, so the library is loaded once.
#[cfg(unix)]
mod loader {
    use std::ffi::{CStr, c_void};
    pub unsafe fn open(path: &CStr) -> *mut c_void {
        unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) }
    }
    pub unsafe fn symbol(handle: *mut c_void, name: &CStr) -> *mut c_void {
        unsafe { libc::dlsym(handle, name.as_ptr()) }
    }
}

#[cfg(windows)]
mod loader {
    use std::ffi::{CStr, c_char, c_void};
    #[link(name = "kernel32")]
    unsafe extern "system" {
        fn LoadLibraryA(name: *const c_char) -> *mut c_void;
        fn GetProcAddress(module: *mut c_void, name: *const c_char) -> *mut c_void;
    }
    pub unsafe fn open(path: &CStr) -> *mut c_void {
        unsafe { LoadLibraryA(path.as_ptr()) }
    }
    pub unsafe fn symbol(handle: *mut c_void, name: &CStr) -> *mut c_void {
        unsafe { GetProcAddress(handle, name.as_ptr()) }
    }
}

impl Library {
    pub fn open() -> Library {
        let path = CString::new(library_path().to_str().unwrap()).unwrap();
        let h = unsafe { loader::open(&path) };
        assert!(!h.is_null(), "cannot load {path:?}");
        Library(h)
    }

    pub fn symbol(&self, name: &str) -> *mut c_void {
        let n = CString::new(name).unwrap();
        unsafe { loader::symbol(self.0, &n) }
    }

    /// # Safety: `F` must be the function's true C type.
    pub unsafe fn get<F: Copy>(&self, name: &str) -> F {
        let p = self.symbol(name);
        assert!(!p.is_null(), "{name} not exported");
        unsafe { std::mem::transmute_copy(&p) }
    }
}

pub type Component = *mut c_void;

/// `fmi2EventInfo`
#[repr(C)]
#[derive(Default, Debug)]
pub struct EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_changed: c_int,
    pub values_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}
pub type LoggerFn = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

#[repr(C)]
pub struct Callbacks {
    pub logger: Option<LoggerFn>,
    pub allocate: *const c_void,
    pub free: *const c_void,
    pub step_finished: *const c_void,
    pub env: *mut c_void,
}

/// Messages received by `record_logger`, as (environment, status, category, text).
pub static LOG: Mutex<Vec<(usize, c_int, String, String)>> = Mutex::new(Vec::new());

/// A logger that records its arguments; the format must be "%s" with the text as argument.
/// Rust cannot define a C-variadic function on stable, so this takes the one argument the FMU
/// passes after the format explicitly. A variadic call with pointer and int arguments puts them
/// where the fixed call expects them: on x86-64 System V in the same registers (the 6th in
/// r9), on Win64 the first four in rcx/rdx/r8/r9 and the 5th and 6th (format and text) in the
/// same stack slots above the 32-byte shadow space, for variadic and fixed calls alike.
pub unsafe extern "C" fn record_logger_fixed(env: *mut c_void, _name: *const c_char, status: c_int, category: *const c_char, fmt: *const c_char, text: *const c_char) {
    let fmt = unsafe { CStr::from_ptr(fmt) }.to_string_lossy().into_owned();
    assert_eq!(fmt, "%s", "the message must not be used as a format");
    assert!(!category.is_null());
    let text = unsafe { CStr::from_ptr(text) }.to_string_lossy().into_owned();
    let cat = unsafe { CStr::from_ptr(category) }.to_string_lossy().into_owned();
    LOG.lock().unwrap().push((env as usize, status, cat, text));
}

pub fn record_logger() -> LoggerFn {
    type Fixed = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, *const c_char);
    let f: Fixed = record_logger_fixed;
    // SAFETY: see record_logger_fixed.
    unsafe { std::mem::transmute::<Fixed, LoggerFn>(f) }
}

/// Typed access to the functions the tests use.
pub struct Fmi {
    pub lib: Library,
    pub instantiate: unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int) -> Component,
    pub free: unsafe extern "C" fn(Component),
    pub setup: unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int,
    pub enter_init: unsafe extern "C" fn(Component) -> c_int,
    pub exit_init: unsafe extern "C" fn(Component) -> c_int,
    pub terminate: unsafe extern "C" fn(Component) -> c_int,
    pub reset: unsafe extern "C" fn(Component) -> c_int,
    pub get_real: unsafe extern "C" fn(Component, *const u32, usize, *mut f64) -> c_int,
    pub set_real: unsafe extern "C" fn(Component, *const u32, usize, *const f64) -> c_int,
    pub get_boolean: unsafe extern "C" fn(Component, *const u32, usize, *mut c_int) -> c_int,
    pub set_boolean: unsafe extern "C" fn(Component, *const u32, usize, *const c_int) -> c_int,
    pub do_step: unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int,
    pub get_real_status: unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int,
    pub set_debug_logging: unsafe extern "C" fn(Component, c_int, usize, *const *const c_char) -> c_int,
    pub get_state: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int,
    pub set_state: unsafe extern "C" fn(Component, *mut c_void) -> c_int,
    pub free_state: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int,
    pub state_size: unsafe extern "C" fn(Component, *mut c_void, *mut usize) -> c_int,
    pub serialize: unsafe extern "C" fn(Component, *mut c_void, *mut c_char, usize) -> c_int,
    pub deserialize: unsafe extern "C" fn(Component, *const c_char, usize, *mut *mut c_void) -> c_int,
}

impl Fmi {
    pub fn load() -> Fmi {
        let lib = Library::open();
        unsafe {
            Fmi {
                instantiate: lib.get("fmi2Instantiate"),
                free: lib.get("fmi2FreeInstance"),
                setup: lib.get("fmi2SetupExperiment"),
                enter_init: lib.get("fmi2EnterInitializationMode"),
                exit_init: lib.get("fmi2ExitInitializationMode"),
                terminate: lib.get("fmi2Terminate"),
                reset: lib.get("fmi2Reset"),
                get_real: lib.get("fmi2GetReal"),
                set_real: lib.get("fmi2SetReal"),
                get_boolean: lib.get("fmi2GetBoolean"),
                set_boolean: lib.get("fmi2SetBoolean"),
                do_step: lib.get("fmi2DoStep"),
                get_real_status: lib.get("fmi2GetRealStatus"),
                set_debug_logging: lib.get("fmi2SetDebugLogging"),
                get_state: lib.get("fmi2GetFMUstate"),
                set_state: lib.get("fmi2SetFMUstate"),
                free_state: lib.get("fmi2FreeFMUstate"),
                state_size: lib.get("fmi2SerializedFMUstateSize"),
                serialize: lib.get("fmi2SerializeFMUstate"),
                deserialize: lib.get("fmi2DeSerializeFMUstate"),
                lib,
            }
        }
    }

    /// A Co-Simulation instance of `id` with the recording logger and environment `env`.
    pub fn instantiate_cs(&self, id: &str, env: usize) -> Component {
        self.instantiate_as(id, env, 1)
    }

    /// A Model Exchange instance, likewise.
    pub fn instantiate_me(&self, id: &str, env: usize) -> Component {
        self.instantiate_as(id, env, 0)
    }

    pub fn instantiate_as(&self, id: &str, env: usize, fmu_type: c_int) -> Component {
        let info = aero_fmu::by_identifier(id).unwrap();
        let guid = CString::new(fmu_core::model_description::guid(info)).unwrap();
        let cb = Callbacks { logger: Some(record_logger()), allocate: std::ptr::null(), free: std::ptr::null(), step_finished: std::ptr::null(), env: env as *mut c_void };
        let name = CString::new(format!("{id}_{env}")).unwrap();
        unsafe { (self.instantiate)(name.as_ptr(), fmu_type, guid.as_ptr(), std::ptr::null(), &cb, 0, 0) }
    }

    pub fn set(&self, c: Component, vr: u32, x: f64) -> c_int {
        unsafe { (self.set_real)(c, &vr, 1, &x) }
    }

    pub fn get(&self, c: Component, vr: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(unsafe { (self.get_real)(c, &vr, 1, &mut x) }, OK);
        x
    }

    /// The bits of every Real of `table` (the model's variables) in instance `c`, in one get.
    pub fn reals(&self, c: Component, table: &[fmu_core::variables::Variable]) -> Vec<u64> {
        let vrs: Vec<u32> = table.iter().filter(|v| v.ty == fmu_core::variables::Type::Real).map(|v| v.vr).collect();
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(unsafe { (self.get_real)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) }, OK);
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// The start value of a variable of either model, from the table.
    pub fn get_start(&self, vr: u32) -> f64 {
        aero_models::helicopter::VARIABLES[vr as usize].start.unwrap()
    }

    pub fn initialize(&self, c: Component, start: f64) {
        self.initialize_with(c, start, &[]);
    }

    /// Set up at `start`, set the Real `parameters` in initialization mode, leave it.
    pub fn initialize_with(&self, c: Component, start: f64, parameters: &[(u32, f64)]) {
        unsafe {
            assert_eq!((self.setup)(c, 0, 0.0, start, 0, 0.0), OK);
            assert_eq!((self.enter_init)(c), OK);
            for &(vr, x) in parameters {
                assert_eq!(self.set(c, vr, x), OK);
            }
            assert_eq!((self.exit_init)(c), OK);
        }
    }
}

/// Messages logged for environment `env` so far.
pub fn messages(env: usize) -> Vec<(c_int, String, String)> {
    LOG.lock().unwrap().iter().filter(|m| m.0 == env).map(|m| (m.1, m.2.clone(), m.3.clone())).collect()
}

/// The paper's closed loop, both FMUs in one: plant outputs to the controller, u back, step.
pub struct Loop<'a> {
    pub fmi: &'a Fmi,
    pub plant: Component,
    pub ctrl: Component,
    pub t: f64,
}

pub const PLANT_OUT: [u32; 4] = [2, 3, 4, 5];
pub const CTRL_IN: [u32; 4] = [0, 1, 2, 3];
pub const CTRL_U: [u32; 2] = [10, 11];
pub const PLANT_U: [u32; 2] = [0, 1];

impl<'a> Loop<'a> {
    pub fn new(fmi: &'a Fmi, env: usize, l: f64) -> Loop<'a> {
        let plant = fmi.instantiate_cs("Helicopter2DOF", env);
        let ctrl = fmi.instantiate_cs("QuantizedAdaptiveController", env);
        fmi.initialize(plant, 0.0);
        let quantizer = aero_models::controller::L;
        fmi.initialize_with(ctrl, 0.0, &[(quantizer[0], l), (quantizer[1], l)]);
        Loop { fmi, plant, ctrl, t: 0.0 }
    }

    pub fn step(&mut self, h: f64) {
        let mut x = [0.0; 4];
        let mut u = [0.0; 2];
        unsafe {
            assert_eq!((self.fmi.get_real)(self.plant, PLANT_OUT.as_ptr(), 4, x.as_mut_ptr()), OK);
            assert_eq!((self.fmi.set_real)(self.ctrl, CTRL_IN.as_ptr(), 4, x.as_ptr()), OK);
            assert_eq!((self.fmi.get_real)(self.ctrl, CTRL_U.as_ptr(), 2, u.as_mut_ptr()), OK);
            assert_eq!((self.fmi.set_real)(self.plant, PLANT_U.as_ptr(), 2, u.as_ptr()), OK);
            assert_eq!((self.fmi.do_step)(self.plant, self.t, h, 1), OK);
            assert_eq!((self.fmi.do_step)(self.ctrl, self.t, h, 1), OK);
        }
        self.t += h;
    }

    /// Every Real of both instances, for bit-wise comparison.
    pub fn snapshot(&self) -> Vec<u64> {
        use aero_models::{controller, helicopter};
        let mut out = self.fmi.reals(self.plant, &helicopter::VARIABLES);
        out.extend(self.fmi.reals(self.ctrl, &controller::VARIABLES));
        out
    }

    pub fn free(self) {
        unsafe {
            (self.fmi.free)(self.plant);
            (self.fmi.free)(self.ctrl);
        }
    }
}

/// One call of an exported function with an instance, for the state-machine tables: the name,
/// and a closure that looks the function up and calls it with valid arguments.
pub type Call = Box<dyn Fn(&Library, Component) -> c_int>;

/// `call!("fmiXName", fn(argument types), |f, c| body)`: a `(name, Call)` in which `f` is the
/// function of that C type and `c` the instance.
#[allow(unused_macros)]
macro_rules! call {
    ($name:literal, fn($($t:ty),*), |$f:ident, $c:ident| $body:expr) => {
        ($name, Box::new(move |lib: &$crate::common::Library, $c: $crate::common::Component| {
            let $f: unsafe extern "C" fn($crate::common::Component $(, $t)*) -> std::ffi::c_int = unsafe { lib.get($name) };
            #[allow(unused_unsafe)]
            unsafe { $body }
        }) as $crate::common::Call)
    };
}
#[allow(unused_imports)]
pub(crate) use call;

/// What the state-machine tables need to know of a model: value references of each kind and
/// the sizes of its Model Exchange arrays, as documented (plant: 6 states, eq. (1)'s and the two
/// motor lags'; controller: 9 estimates and the 2 integrals, 2 quantizer event indicators;
/// AeroDAQ: none), not read back from the code; and its clock (FMI 3.0: the sample clocks of
/// the controller and AeroDAQ).
pub struct Subject {
    pub id: &'static str,
    pub output: u32,
    pub input: u32,
    pub flag: u32,
    pub states: usize,
    pub indicators: usize,
    pub directional: bool,
    pub clock: Option<u32>,
}

pub fn subjects() -> [Subject; 3] {
    use aero_models::{controller, daq, helicopter};
    [
        Subject { id: "Helicopter2DOF", output: helicopter::PITCH, input: helicopter::U1, flag: helicopter::PHI2_PRINTED, states: 6, indicators: 0, directional: true, clock: None },
        Subject {
            id: "QuantizedAdaptiveController",
            output: controller::U[0],
            input: controller::PITCH,
            flag: controller::PHI2_PRINTED,
            states: 11,
            indicators: 2,
            directional: true,
            clock: Some(controller::SAMPLE_CLOCK),
        },
        Subject { id: "AeroDAQ", output: daq::MEAS[0], input: daq::PITCH, flag: daq::ENCODER_FLOOR, states: 0, indicators: 0, directional: false, clock: Some(daq::SAMPLE_CLOCK) },
    ]
}
