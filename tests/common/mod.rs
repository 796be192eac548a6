//! The tests' side of the workspace's importer (`fmu-import`): the real shared library, found
//! next to the test executable and refused if older than the sources (test policy, not the
//! importer's), opened with dlopen (LoadLibraryA on Windows, where tests/platforms/rust-tests.sh
//! runs these tests under wine on the DLL, as it runs them under qemu for aarch64) as a tool would, and the exported C functions called
//! through their addresses. The helpers assert what every test expects (fmi2OK, a logger that
//! records); the raw tables stay public for the calls the tests make wrong on purpose.
#![allow(dead_code)]

pub mod fmi3;
pub mod fmi3_states;
pub mod states;

use fmu_import::fmi2;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::PathBuf;
use std::sync::Mutex;

#[allow(unused_imports)] // each test binary uses its own subset
pub use fmu_import::fmi2::{Component, DISCARD, ERROR, EventInfo, OK};
pub type LoggerFn = fmi2::CallbackLogger;
pub type Callbacks = fmi2::CallbackFunctions;

/// The file name cargo gives the cdylib.
#[cfg(unix)]
pub const LIBRARY_FILE: &str = "libaero_fmu.so";
#[cfg(windows)]
pub const LIBRARY_FILE: &str = "aero_fmu.dll";

/// This test executable, to be run again as a child process. Under an emulator that cannot
/// follow an exec of a foreign program (qemu-user without binfmt_misc) the child is started
/// through it: `AERO_TEST_RUNNER` holds its command line (tests/platforms/rust-tests.sh).
pub fn this_test_again() -> std::process::Command {
    let exe = std::env::current_exe().unwrap();
    let runner = std::env::var("AERO_TEST_RUNNER").unwrap_or_default();
    let mut words = runner.split_whitespace();
    match words.next() {
        Some(program) => {
            let mut c = std::process::Command::new(program);
            c.args(words).arg(exe);
            c
        }
        None => std::process::Command::new(exe),
    }
}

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

/// The library, loaded once per process and never closed (as the tests always had it: a
/// cdylib unloaded under a running test would take its thread-local destructors with it).
#[derive(Clone, Copy)]
pub struct Library(pub &'static fmu_import::Library);

impl Library {
    pub fn open() -> Library {
        // Held by a static, so that memcheck sees it reachable, not lost (build/valgrind.sh).
        static LIBRARY: std::sync::OnceLock<&'static fmu_import::Library> = std::sync::OnceLock::new();
        Library(LIBRARY.get_or_init(|| fmu_import::Library::open(library_path()).unwrap_or_else(|e| panic!("{e}")).leak()))
    }

    /// The symbol's address, NULL if it is not exported.
    pub fn symbol(&self, name: &str) -> *mut c_void {
        self.0.symbol(name).map_or(std::ptr::null_mut(), |p| p.as_ptr())
    }

    /// # Safety: `F` must be the function's true C type.
    pub unsafe fn get<F: Copy>(&self, name: &str) -> F {
        unsafe { self.0.function(name) }.unwrap_or_else(|e| panic!("{e}"))
    }
}

/// Messages received by `record_logger`, as (environment, status, category, text).
pub static LOG: Mutex<Vec<(usize, c_int, String, String)>> = Mutex::new(Vec::new());

/// A logger that records its arguments; the format must be "%s" with the text as argument,
/// which is read as the fixed 6th argument ([`fmi2::logger`] says why that works).
pub unsafe extern "C" fn record_logger_fixed(env: *mut c_void, _name: *const c_char, status: c_int, category: *const c_char, fmt: *const c_char, text: *const c_char) {
    let fmt = unsafe { CStr::from_ptr(fmt) }.to_string_lossy().into_owned();
    assert_eq!(fmt, "%s", "the message must not be used as a format");
    assert!(!category.is_null());
    let text = unsafe { CStr::from_ptr(text) }.to_string_lossy().into_owned();
    let cat = unsafe { CStr::from_ptr(category) }.to_string_lossy().into_owned();
    LOG.lock().unwrap().push((env as usize, status, cat, text));
}

pub fn record_logger() -> LoggerFn {
    fmi2::logger(record_logger_fixed)
}

/// Every FMI 2.0 function, with the helpers the tests share; derefs to the table, so a test
/// calls `(fmi.do_step)(c, ...)` with any arguments it likes.
pub struct Fmi {
    pub lib: Library,
    pub functions: fmi2::Functions,
}

impl std::ops::Deref for Fmi {
    type Target = fmi2::Functions;
    fn deref(&self) -> &fmi2::Functions {
        &self.functions
    }
}

impl Fmi {
    pub fn load() -> Fmi {
        let lib = Library::open();
        Fmi { functions: fmi2::Functions::load(lib.0).unwrap_or_else(|e| panic!("{e}")), lib }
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
        let cb = Callbacks { logger: Some(record_logger()), allocate_memory: None, free_memory: None, step_finished: None, component_environment: env as *mut c_void };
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
        let vrs: Vec<u32> = table.iter().filter(|v| v.ty == fmu_core::variables::Type::Float64).map(|v| v.vr).collect();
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
            assert_eq!((self.setup_experiment)(c, 0, 0.0, start, 0, 0.0), OK);
            assert_eq!((self.enter_initialization_mode)(c), OK);
            for &(vr, x) in parameters {
                assert_eq!(self.set(c, vr, x), OK);
            }
            assert_eq!((self.exit_initialization_mode)(c), OK);
        }
    }
}

/// `free`, an fmi2FreeInstance or fmi3FreeInstance of an instance with environment `env` and
/// logging on, took its freeing path in the library: it said so and caught no panic. A free
/// returns nothing and swallows panics, so a free that did nothing would otherwise pass; that
/// the memory went back is for valgrind's leak check (build/valgrind.sh) and the memory-in-use
/// test of tests/robustness.rs to see.
pub fn assert_freed(lib: Library, env: usize, what: &str, free: impl FnOnce()) {
    assert_no_panic(lib, what, free);
    let said = messages(env);
    assert!(said.iter().any(|m| m.0 == OK && m.2 == "instance freed"), "{what}: the instance was not freed: {said:?}");
}

/// `f` caught no panic inside the library (its debug builds' count, `fmu_core_caught_panics`).
pub fn assert_no_panic(lib: Library, what: &str, f: impl FnOnce()) {
    let caught_panics: extern "C" fn() -> u64 = unsafe { lib.get("fmu_core_caught_panics") };
    let before = caught_panics();
    f();
    assert_eq!(caught_panics(), before, "{what}: a panic was caught in the library");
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
            (self.fmi.free_instance)(self.plant);
            (self.fmi.free_instance)(self.ctrl);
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
