//! The FMI 2.0 functions a stepping loop calls, as a table of function pointers: filled by
//! name from the real shared library through the workspace's importer (`fmu-import`, whose C
//! types are written from the standard, not taken from fmu-core), or with the plain C baselines
//! compiled into this crate. Both are then called the same way, straight through the pointers.

use fmu_import::{Library, fmi2};
use std::ffi::{c_char, c_int};
use std::path::Path;

pub use fmu_import::fmi2::{CO_SIMULATION, CallbackFunctions, Component, NO_CALLBACKS, OK, ValueReference};

fmu_import::functions! {
    /// The eight calls of the bench: set-up, and the loop's fmi2SetReal, fmi2DoStep, fmi2GetReal.
    pub struct Api {
        instantiate: fmi2::Instantiate = "fmi2Instantiate",
        free_instance: fmi2::FreeInstance = "fmi2FreeInstance",
        setup_experiment: fmi2::SetupExperiment = "fmi2SetupExperiment",
        enter_initialization_mode: fmi2::EnterInitializationMode = "fmi2EnterInitializationMode",
        exit_initialization_mode: fmi2::ExitInitializationMode = "fmi2ExitInitializationMode",
        set_real: fmi2::SetReal = "fmi2SetReal",
        get_real: fmi2::GetReal = "fmi2GetReal",
        do_step: fmi2::DoStep = "fmi2DoStep",
    }
}

impl Api {
    /// Load `path` and look the functions up by name, as an importer does. The library is
    /// never closed: the table may be used until the process ends.
    pub fn open(path: &Path) -> Result<Api, String> {
        let library = Library::open(path).map_err(|e| e.to_string())?.leak();
        Api::load(library).map_err(|e| e.to_string())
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
