//! One instance to drive, whichever way it is reached: through a C function table (the shared
//! library or a C baseline) or directly as `fmu_core::instance::Instance`. The timing loops
//! are generic over [`Fmu`], so the direct path has no dispatch of its own.

use crate::abi::{self, Api, Component, ValueReference};
use fmu_core::fmi2::machine;
use fmu_core::instance::{Instance, Interface};
use fmu_core::logger::Logger;
use fmu_core::model::ModelInfo;
use aero_models::{controller, helicopter};
use fmu_core::variables::Type;
use std::ffi::{CStr, CString, c_int};

/// The three calls of a master's step; each returns the fmi2Status code.
pub trait Fmu {
    fn set_real(&mut self, vrs: &[ValueReference], values: &[f64]) -> c_int;
    fn do_step(&mut self, t: f64, h: f64) -> c_int;
    fn get_real(&mut self, vrs: &[ValueReference], out: &mut [f64]) -> c_int;
}

/// A model as the bench drives it: the value references of its loop and where to find its
/// three implementations.
pub struct Model {
    pub name: &'static str,
    pub info: &'static ModelInfo,
    pub baseline: fn() -> Api,
    pub baseline_guid: &'static CStr,
    pub inputs: &'static [ValueReference],
    pub outputs: &'static [ValueReference],
}

pub static PLANT: Model = Model {
    name: "Helicopter2DOF",
    info: &helicopter::INFO,
    baseline: abi::c_plant,
    baseline_guid: c"{aero-fmu-bench-c-Helicopter2DOF}",
    inputs: &[helicopter::U1, helicopter::U2],
    // The states of eq. (1), as the C baseline and the harness read them.
    outputs: &helicopter::MECHANICAL_STATES,
};

pub static CONTROLLER: Model = Model {
    name: "QuantizedAdaptiveController",
    info: &controller::INFO,
    baseline: abi::c_controller,
    baseline_guid: c"{aero-fmu-bench-c-QuantizedAdaptiveController}",
    inputs: &[controller::PITCH, controller::YAW, controller::PITCH_RATE, controller::YAW_RATE],
    outputs: &controller::U,
};

fn split(init: &[(ValueReference, f64)]) -> (Vec<ValueReference>, Vec<f64>) {
    init.iter().copied().unzip()
}

fn status_error(call: &str, status: c_int) -> String {
    format!("{call} returned status {status}")
}

/// An instance behind a C function table; freed when dropped.
pub struct CFmu {
    api: Api,
    c: Component,
}

impl CFmu {
    /// fmi2Instantiate (no logger), fmi2SetupExperiment(start 0, no stop time), then `init`
    /// (parameters and first inputs) set in initialization mode.
    pub fn start(api: Api, guid: &CStr, init: &[(ValueReference, f64)]) -> Result<CFmu, String> {
        let (vrs, values) = split(init);
        // SAFETY: the table holds the FMI 2.0 functions with their C types; every pointer
        // passed lives across the call, the arrays have the lengths given.
        unsafe {
            let c = (api.instantiate)(c"bench".as_ptr(), abi::CO_SIMULATION, guid.as_ptr(), c"".as_ptr(), &abi::NO_CALLBACKS, 0, 0);
            if c.is_null() {
                return Err(format!("fmi2Instantiate returned NULL for GUID {} (is the library up to date? build/bench.sh rebuilds it)", guid.to_string_lossy()));
            }
            let fmu = CFmu { api, c };
            for (call, status) in [
                ("fmi2SetupExperiment", (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0)),
                ("fmi2EnterInitializationMode", (api.enter_initialization_mode)(c)),
                ("fmi2SetReal", (api.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr())),
                ("fmi2ExitInitializationMode", (api.exit_initialization_mode)(c)),
            ] {
                if status != abi::OK {
                    return Err(status_error(call, status));
                }
            }
            Ok(fmu)
        }
    }

    /// The raw component, for calls beyond the loop's three.
    pub fn component(&self) -> Component {
        self.c
    }
}

impl Drop for CFmu {
    fn drop(&mut self) {
        // SAFETY: `c` came from this table's fmi2Instantiate and is freed once.
        unsafe { (self.api.free_instance)(self.c) }
    }
}

impl Fmu for CFmu {
    #[inline]
    fn set_real(&mut self, vrs: &[ValueReference], values: &[f64]) -> c_int {
        debug_assert_eq!(vrs.len(), values.len());
        // SAFETY: a live component; both arrays have vrs.len() elements.
        unsafe { (self.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> c_int {
        // SAFETY: a live component.
        unsafe { (self.api.do_step)(self.c, t, h, 1) }
    }
    #[inline]
    fn get_real(&mut self, vrs: &[ValueReference], out: &mut [f64]) -> c_int {
        debug_assert_eq!(vrs.len(), out.len());
        // SAFETY: a live component; both arrays have vrs.len() elements.
        unsafe { (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
}

/// The Rust instance itself, with no C boundary: what the shared library's functions call.
pub struct DirectFmu<M: fmu_core::model::Model>(Box<Instance<M>>);

fn code(r: Result<fmu_core::status::Status, fmu_core::status::Status>) -> c_int {
    r.unwrap_or_else(|s| s) as c_int
}

impl<M: fmu_core::model::Model> DirectFmu<M> {
    /// The same set-up as [`CFmu::start`], through the instance's methods.
    pub fn start(init: &[(ValueReference, f64)]) -> Result<DirectFmu<M>, String> {
        let logger = Logger::new(None, std::ptr::null_mut(), "bench", false);
        let mut inst = Box::new(Instance::<M>::new(Interface::CoSimulation, logger, false));
        let (vrs, values) = split(init);
        for (call, status) in [
            ("setup_experiment", code(machine::setup_experiment(&mut inst, None, 0.0, None))),
            ("enter_initialization", code(machine::enter_initialization(&mut inst))),
            ("set", code(machine::set(&mut inst, "fmi2SetReal", Type::Float64, &vrs, &values, |x| x))),
            ("exit_initialization", code(machine::exit_initialization(&mut inst))),
        ] {
            if status != abi::OK {
                return Err(status_error(call, status));
            }
        }
        Ok(DirectFmu(inst))
    }
}

// Not inlined: the library's functions cannot be inlined into an importer's loop either, and
// with the whole program optimised at once (LTO) an inlined instance would have its parameters
// hoisted out of the bench loop. What remains between this row and the library's is the C skin.
impl<M: fmu_core::model::Model> Fmu for DirectFmu<M> {
    #[inline(never)]
    fn set_real(&mut self, vrs: &[ValueReference], values: &[f64]) -> c_int {
        code(machine::set(&mut self.0, "fmi2SetReal", Type::Float64, vrs, values, |x| x))
    }
    #[inline(never)]
    fn do_step(&mut self, t: f64, h: f64) -> c_int {
        code(machine::do_step(&mut self.0, t, h))
    }
    #[inline(never)]
    fn get_real(&mut self, vrs: &[ValueReference], out: &mut [f64]) -> c_int {
        code(machine::get(&mut self.0, "fmi2GetReal", Type::Float64, vrs, out, |x| x))
    }
}

/// The GUID the shared library expects for `model`.
pub fn library_guid(model: &Model) -> CString {
    CString::new(fmu_core::model_description::guid(model.info)).expect("a GUID has no NUL")
}

/// A status other than fmi2OK as an error that names the call.
#[inline]
pub fn check(status: c_int, call: &'static str) -> Result<(), String> {
    if status == abi::OK { Ok(()) } else { Err(failed(call, status)) }
}

#[cold]
#[inline(never)]
fn failed(call: &'static str, status: c_int) -> String {
    status_error(call, status)
}
