//! The C ABI of the FMI 2.0 functions a stepping loop calls, as a table of function pointers:
//! filled by dlsym from the real shared library, or with the plain C baselines compiled into
//! this crate. Both are then called the same way, through the pointers.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::Path;

pub type Component = *mut c_void;
pub type ValueReference = u32;

pub const OK: c_int = 0;
pub const CO_SIMULATION: c_int = 1;

pub type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`, declared here from the standard rather than taken from
/// `fmu_core::fmi2::ffi`, so that a layout mistake there would show here as a failing call.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

// Only ever read by the FMUs; it holds no pointer that could be written through.
unsafe impl Sync for CallbackFunctions {}

/// No logger and no memory functions: messages are dropped, so that no call on the measured
/// path formats or prints anything (both FMUs accept NULL memory callbacks).
pub static NO_CALLBACKS: CallbackFunctions = CallbackFunctions {
    logger: None,
    allocate_memory: None,
    free_memory: None,
    step_finished: None,
    component_environment: std::ptr::null_mut(),
};

pub type Instantiate =
    unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const CallbackFunctions, c_int, c_int) -> Component;
pub type FreeInstance = unsafe extern "C" fn(Component);
pub type SetupExperiment = unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int;
pub type ModeChange = unsafe extern "C" fn(Component) -> c_int;
pub type SetReal = unsafe extern "C" fn(Component, *const ValueReference, usize, *const f64) -> c_int;
pub type GetReal = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut f64) -> c_int;
pub type DoStep = unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int;

#[derive(Clone, Copy)]
pub struct Api {
    pub instantiate: Instantiate,
    pub free_instance: FreeInstance,
    pub setup_experiment: SetupExperiment,
    pub enter_initialization_mode: ModeChange,
    pub exit_initialization_mode: ModeChange,
    pub set_real: SetReal,
    pub get_real: GetReal,
    pub do_step: DoStep,
}

impl Api {
    /// dlopen `path` and look the functions up by name, as an importer does. The library is
    /// never closed: the table may be used until the process ends.
    pub fn load(path: &Path) -> Result<Api, String> {
        let c_path = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|e| e.to_string())?;
        // SAFETY: a NUL-terminated path; the library's initialisers are the FMU's own.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            // SAFETY: dlerror returns NULL or a NUL-terminated message.
            let why = unsafe { libc::dlerror() };
            let why = if why.is_null() { "unknown error".into() } else { unsafe { CStr::from_ptr(why) }.to_string_lossy() };
            return Err(format!("dlopen {}: {why}", path.display()));
        }
        let symbol = |name: &CStr| {
            // SAFETY: a live handle and a NUL-terminated name.
            let p = unsafe { libc::dlsym(handle, name.as_ptr()) };
            if p.is_null() { Err(format!("{} does not export {}", path.display(), name.to_string_lossy())) } else { Ok(p) }
        };
        // SAFETY: the FMI 2.0 standard gives each function's C type; these are those types.
        unsafe {
            Ok(Api {
                instantiate: std::mem::transmute::<*mut c_void, Instantiate>(symbol(c"fmi2Instantiate")?),
                free_instance: std::mem::transmute::<*mut c_void, FreeInstance>(symbol(c"fmi2FreeInstance")?),
                setup_experiment: std::mem::transmute::<*mut c_void, SetupExperiment>(symbol(c"fmi2SetupExperiment")?),
                enter_initialization_mode: std::mem::transmute::<*mut c_void, ModeChange>(symbol(c"fmi2EnterInitializationMode")?),
                exit_initialization_mode: std::mem::transmute::<*mut c_void, ModeChange>(symbol(c"fmi2ExitInitializationMode")?),
                set_real: std::mem::transmute::<*mut c_void, SetReal>(symbol(c"fmi2SetReal")?),
                get_real: std::mem::transmute::<*mut c_void, GetReal>(symbol(c"fmi2GetReal")?),
                do_step: std::mem::transmute::<*mut c_void, DoStep>(symbol(c"fmi2DoStep")?),
            })
        }
    }
}

/// A baseline's table. `black_box` hides the constant addresses from the optimiser, so that
/// its calls stay indirect like those through dlsym and the call overhead compares.
macro_rules! baseline {
    ($(#[$doc:meta])* $name:ident: $instantiate:ident, $free:ident, $setup:ident, $enter:ident, $exit:ident, $set:ident, $get:ident, $step:ident) => {
        $(#[$doc])*
        pub fn $name() -> Api {
            unsafe extern "C" {
                fn $instantiate(name: *const c_char, kind: c_int, guid: *const c_char, resources: *const c_char,
                    functions: *const CallbackFunctions, visible: c_int, logging_on: c_int) -> Component;
                fn $free(c: Component);
                fn $setup(c: Component, tolerance_defined: c_int, tolerance: f64, start: f64, stop_defined: c_int, stop: f64) -> c_int;
                fn $enter(c: Component) -> c_int;
                fn $exit(c: Component) -> c_int;
                fn $set(c: Component, vr: *const ValueReference, n: usize, value: *const f64) -> c_int;
                fn $get(c: Component, vr: *const ValueReference, n: usize, value: *mut f64) -> c_int;
                fn $step(c: Component, t: f64, h: f64, no_set_prior: c_int) -> c_int;
            }
            std::hint::black_box(Api {
                instantiate: $instantiate,
                free_instance: $free,
                setup_experiment: $setup,
                enter_initialization_mode: $enter,
                exit_initialization_mode: $exit,
                set_real: $set,
                get_real: $get,
                do_step: $step,
            })
        }
    };
}

baseline!(
    /// The plain C `Helicopter2DOF` of `c/plant.c`.
    c_plant: c_plant_fmi2Instantiate, c_plant_fmi2FreeInstance, c_plant_fmi2SetupExperiment,
    c_plant_fmi2EnterInitializationMode, c_plant_fmi2ExitInitializationMode, c_plant_fmi2SetReal,
    c_plant_fmi2GetReal, c_plant_fmi2DoStep
);

baseline!(
    /// The plain C `QuantizedAdaptiveController` of `c/controller.c`.
    c_controller: c_controller_fmi2Instantiate, c_controller_fmi2FreeInstance, c_controller_fmi2SetupExperiment,
    c_controller_fmi2EnterInitializationMode, c_controller_fmi2ExitInitializationMode, c_controller_fmi2SetReal,
    c_controller_fmi2GetReal, c_controller_fmi2DoStep
);
