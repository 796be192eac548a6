//! The `extern "C"` skin: every FMI 2.0 function, with the standard's C types. Each function
//! only converts its arguments, catches panics, and calls the safe core in `instance.rs`.
//!
//! # Safety
//! Stated once for every `unsafe` function of this module (all that take a pointer): the
//! caller follows the FMI 2.0 argument rules — a component is NULL or what fmi2Instantiate
//! returned and has not been freed, an FMU state is NULL or one this library made and has not
//! been freed, arrays have the stated length (or are NULL), strings are NUL-terminated, and no
//! two calls on one component overlap in time. NULL, a foreign tag, and every value are checked;
//! lengths and the liveness of memory cannot be.
#![allow(clippy::missing_safety_doc)]
#![allow(clippy::too_many_arguments)]
// The functions have the standard's names; the export macro calls them with the model's type.
#![allow(non_snake_case)]

use super::machine;
use crate::instance::{Instance, Interface, Version};
use crate::logger::{Callback, Logger, LoggerFn};
use crate::model::Model;
use crate::skin::{self, arrays, code, instance, null_argument, outcome, slice, slice_mut, with};
use crate::status::{self, Status};
use crate::variables::{Type, ValueReference};
use std::ffi::{c_char, c_int, c_void};

pub use crate::skin::{Component, FmuState};
pub type Real = f64;
pub type Integer = c_int;
pub type Boolean = c_int;

/// The C types of the signatures, for `export_fmus!`.
pub mod abi {
    pub use super::{Boolean, CallbackFunctions, Component, EventInfo, FmuState, Integer, Real};
    pub use crate::variables::ValueReference;
    pub use std::ffi::{c_char, c_int};
}

/// `fmi2CallbackFunctions`; the memory functions are never used.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerFn>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

// ---------------------------------------------------------------------------------------------
// Inquire platform and version; logging

pub fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

pub fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn fmi2SetDebugLogging<M: Model>(c: Component, on: Boolean, n: usize, categories: *const *const c_char) -> c_int {
    const F: &str = "fmi2SetDebugLogging";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| unsafe { skin::debug_logging(inst, F, on != 0, n, categories, machine::set_debug_logging) })
}

// ---------------------------------------------------------------------------------------------
// Creation and destruction

/// fmi2Instantiate, over the models the library exports.
pub unsafe fn fmi2Instantiate(
    models: &[skin::Entry],
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    _resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    // The standard gives `functions` as a required argument; without it there is no logger
    // through which a refusal could be reported, so NULL is the only answer.
    // SAFETY: a non-NULL callbacks pointer points to the importer's struct.
    let Some(functions) = (unsafe { functions.as_ref() }) else { return std::ptr::null_mut() };
    let (callback, env) = (functions.logger.map(Callback::Fmi2), functions.component_environment);
    let interface = match fmu_type {
        status::CO_SIMULATION => Ok(Interface::CoSimulation),
        status::MODEL_EXCHANGE => Ok(Interface::ModelExchange),
        other => Err(format!("fmuType {other} is not a valid fmi2Type")),
    };
    let how = skin::Creation { function: "fmi2Instantiate", version: Version::Fmi2, token_name: "fmuGUID", interface, refusal: None, event_mode: false };
    unsafe { skin::instantiate(how, models, instance_name, fmu_guid, |name| Logger::new(callback, env, name, logging_on != 0), logging_on != 0) }
}

pub unsafe fn fmi2FreeInstance<M: Model>(c: Component) {
    unsafe { skin::free_instance::<M>(c, Version::Fmi2, machine::free_instance) }
}

// ---------------------------------------------------------------------------------------------
// Initialization, termination, reset

pub unsafe fn fmi2SetupExperiment<M: Model>(c: Component, tolerance_defined: Boolean, tolerance: Real, start: Real, stop_defined: Boolean, stop: Real) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2SetupExperiment", |inst| {
        outcome(machine::setup_experiment(inst, (tolerance_defined != 0).then_some(tolerance), start, (stop_defined != 0).then_some(stop)))
    })
}

pub unsafe fn fmi2EnterInitializationMode<M: Model>(c: Component) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2EnterInitializationMode", |inst| outcome(machine::enter_initialization(inst)))
}

pub unsafe fn fmi2ExitInitializationMode<M: Model>(c: Component) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2ExitInitializationMode", |inst| outcome(machine::exit_initialization(inst)))
}

pub unsafe fn fmi2Terminate<M: Model>(c: Component) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2Terminate", |inst| outcome(machine::terminate(inst)))
}

pub unsafe fn fmi2Reset<M: Model>(c: Component) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2Reset", |inst| outcome(machine::reset(inst)))
}

// ---------------------------------------------------------------------------------------------
// Getting and setting values

/// Shared by the typed getters: the arrays as slices, each value converted to the C type.
unsafe fn get_values<M: Model, T>(c: Component, function: &'static str, ty: Type, vr: *const ValueReference, n: usize, out: *mut T, conv: impl Fn(f64) -> T) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, function, |inst| match unsafe { arrays(inst, function, vr, n, out) } {
        Ok((vrs, out)) => outcome(machine::get(inst, function, ty, vrs, out, conv)),
        Err(s) => s,
    })
}

/// Shared by the typed setters.
unsafe fn set_values<M: Model, T: Copy>(c: Component, function: &'static str, ty: Type, vr: *const ValueReference, n: usize, values: *const T, conv: impl Fn(T) -> f64) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, function, |inst| match unsafe { arrays(inst, function, vr, n, values as *mut T) } {
        Ok((vrs, values)) => outcome(machine::set(inst, function, ty, vrs, values, conv)),
        Err(s) => s,
    })
}

pub unsafe fn fmi2GetReal<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *mut Real) -> c_int {
    unsafe { get_values::<M, _>(c, "fmi2GetReal", Type::Float64, vr, n, value, |x| x) }
}

pub unsafe fn fmi2GetBoolean<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *mut Boolean) -> c_int {
    unsafe { get_values::<M, _>(c, "fmi2GetBoolean", Type::Boolean, vr, n, value, |x| (x != 0.0) as Boolean) }
}

pub unsafe fn fmi2SetReal<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *const Real) -> c_int {
    unsafe { set_values::<M, _>(c, "fmi2SetReal", Type::Float64, vr, n, value, |x| x) }
}

pub unsafe fn fmi2SetBoolean<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *const Boolean) -> c_int {
    unsafe { set_values::<M, _>(c, "fmi2SetBoolean", Type::Boolean, vr, n, value, |x| if x != 0 { 1.0 } else { 0.0 }) }
}

pub unsafe fn fmi2GetInteger<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *mut Integer) -> c_int {
    unsafe { get_values::<M, _>(c, "fmi2GetInteger", Type::Int32, vr, n, value, |x| x as Integer) }
}

/// The pointers stay valid until the next fmi2GetString of this instance.
pub unsafe fn fmi2GetString<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *mut *const c_char) -> c_int {
    const F: &str = "fmi2GetString";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| match unsafe { arrays(inst, F, vr, n, value) } {
        Ok((vrs, out)) => outcome(machine::get_string(inst, F, vrs, out)),
        Err(s) => s,
    })
}

pub unsafe fn fmi2SetInteger<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *const Integer) -> c_int {
    unsafe { set_values::<M, _>(c, "fmi2SetInteger", Type::Int32, vr, n, value, |x| x as f64) }
}

pub unsafe fn fmi2SetString<M: Model>(c: Component, vr: *const ValueReference, n: usize, value: *const *const c_char) -> c_int {
    const F: &str = "fmi2SetString";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| match unsafe { arrays(inst, F, vr, n, value as *mut *const c_char) } {
        Ok((vrs, strings)) => match unsafe { skin::c_strings(inst, F, strings) } {
            Ok(bytes) => outcome(machine::set_string(inst, F, vrs, &bytes)),
            Err(s) => s,
        },
        Err(s) => s,
    })
}

// ---------------------------------------------------------------------------------------------
// Functions whose capability flag is false: exported, so loaders find them, and refused.

unsafe fn not_provided<M: Model>(c: Component, function: &'static str, what: &str) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, function, |inst| code(inst.fail(function, Status::Error, &format!("not provided: {what}"))))
}

// ---------------------------------------------------------------------------------------------
// FMU state

pub unsafe fn fmi2GetFMUstate<M: Model>(c: Component, state: *mut FmuState) -> c_int {
    const F: &str = "fmi2GetFMUstate";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| unsafe { skin::get_fmu_state(inst, F, state, machine::save_state) })
}

pub unsafe fn fmi2SetFMUstate<M: Model>(c: Component, state: FmuState) -> c_int {
    const F: &str = "fmi2SetFMUstate";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| unsafe { skin::set_fmu_state(inst, F, state, |inst, snap| machine::restore_state(inst, F, snap)) })
}

pub unsafe fn fmi2FreeFMUstate<M: Model>(c: Component, state: *mut FmuState) -> c_int {
    const F: &str = "fmi2FreeFMUstate";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| unsafe { skin::free_fmu_state(inst, F, state) })
}

pub unsafe fn fmi2SerializedFMUstateSize<M: Model>(c: Component, state: FmuState, size: *mut usize) -> c_int {
    const F: &str = "fmi2SerializedFMUstateSize";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| unsafe { skin::serialized_size(inst, F, state, size) })
}

pub unsafe fn fmi2SerializeFMUstate<M: Model>(c: Component, state: FmuState, bytes: *mut c_char, size: usize) -> c_int {
    const F: &str = "fmi2SerializeFMUstate";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| unsafe { skin::serialize(inst, F, state, bytes as *mut u8, size) })
}

pub unsafe fn fmi2DeSerializeFMUstate<M: Model>(c: Component, bytes: *const c_char, size: usize, state: *mut FmuState) -> c_int {
    const F: &str = "fmi2DeSerializeFMUstate";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| unsafe { skin::deserialize(inst, F, bytes as *const u8, size, state) })
}

pub unsafe fn fmi2GetDirectionalDerivative<M: Model>(c: Component, unknown: *const ValueReference, nu: usize, known: *const ValueReference, nk: usize, dv_known: *const Real, dv_unknown: *mut Real) -> c_int {
    const F: &str = "fmi2GetDirectionalDerivative";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| {
        let (Some(u), Some(k), Some(dk), Some(out)) = (unsafe { slice(unknown, nu) }, unsafe { slice(known, nk) }, unsafe { slice(dv_known, nk) }, unsafe { slice_mut(dv_unknown, nu) }) else {
            return null_argument(inst, F, "an array argument");
        };
        outcome(machine::directional_derivative(inst, u, k, dk, out))
    })
}

pub unsafe fn fmi2SetRealInputDerivatives<M: Model>(c: Component, _vr: *const ValueReference, _n: usize, _order: *const Integer, _value: *const Real) -> c_int {
    unsafe { not_provided::<M>(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false") }
}

pub unsafe fn fmi2GetRealOutputDerivatives<M: Model>(c: Component, _vr: *const ValueReference, _n: usize, _order: *const Integer, _value: *mut Real) -> c_int {
    unsafe { not_provided::<M>(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0") }
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation

pub unsafe fn fmi2DoStep<M: Model>(c: Component, t: Real, h: Real, _no_set_prior: Boolean) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2DoStep", |inst| outcome(machine::do_step(inst, t, h)))
}

pub unsafe fn fmi2CancelStep<M: Model>(c: Component) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2CancelStep", |inst| outcome(machine::cancel_step(inst)))
}

pub unsafe fn fmi2GetStatus<M: Model>(c: Component, kind: c_int, _value: *mut c_int) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2GetStatus", |inst| code(machine::other_status(inst, "fmi2GetStatus", kind)))
}

pub unsafe fn fmi2GetRealStatus<M: Model>(c: Component, kind: c_int, value: *mut Real) -> c_int {
    const F: &str = "fmi2GetRealStatus";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| {
        if value.is_null() {
            return null_argument(inst, F, "value");
        }
        match machine::real_status(inst, kind) {
            Ok(t) => {
                unsafe { *value = t };
                code(Status::Ok)
            }
            Err(s) => code(s),
        }
    })
}

pub unsafe fn fmi2GetIntegerStatus<M: Model>(c: Component, kind: c_int, _value: *mut Integer) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2GetIntegerStatus", |inst| code(machine::other_status(inst, "fmi2GetIntegerStatus", kind)))
}

pub unsafe fn fmi2GetBooleanStatus<M: Model>(c: Component, kind: c_int, value: *mut Boolean) -> c_int {
    const F: &str = "fmi2GetBooleanStatus";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| {
        if value.is_null() {
            return null_argument(inst, F, "value");
        }
        match machine::boolean_status(inst, kind) {
            Ok(b) => {
                unsafe { *value = b as Boolean };
                code(Status::Ok)
            }
            Err(s) => code(s),
        }
    })
}

pub unsafe fn fmi2GetStringStatus<M: Model>(c: Component, kind: c_int, _value: *mut *const c_char) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2GetStringStatus", |inst| code(machine::other_status(inst, "fmi2GetStringStatus", kind)))
}

// ---------------------------------------------------------------------------------------------
// Model Exchange

/// `fmi2EventInfo`
#[repr(C)]
pub struct EventInfo {
    pub new_discrete_states_needed: Boolean,
    pub terminate_simulation: Boolean,
    pub nominals_of_continuous_states_changed: Boolean,
    pub values_of_continuous_states_changed: Boolean,
    pub next_event_time_defined: Boolean,
    pub next_event_time: Real,
}

pub unsafe fn fmi2EnterEventMode<M: Model>(c: Component) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2EnterEventMode", |inst| outcome(machine::enter_event_mode(inst)))
}

pub unsafe fn fmi2NewDiscreteStates<M: Model>(c: Component, info: *mut EventInfo) -> c_int {
    const F: &str = "fmi2NewDiscreteStates";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| {
        // SAFETY: a non-NULL pointer is the importer's fmi2EventInfo.
        let Some(info) = (unsafe { info.as_mut() }) else { return null_argument(inst, F, "fmi2EventInfo") };
        let (update, status) = match machine::new_discrete_states(inst) {
            Ok(u) => (Some(u), Status::Ok),
            Err(s) => (None, s),
        };
        *info = EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: (status == Status::Discard || update.is_some_and(|u| u.terminate)) as Boolean,
            nominals_of_continuous_states_changed: 0,
            values_of_continuous_states_changed: update.is_some_and(|u| u.states_changed) as Boolean,
            next_event_time_defined: update.and_then(|u| u.next_event_time).is_some() as Boolean,
            next_event_time: update.and_then(|u| u.next_event_time).unwrap_or(0.0),
        };
        code(status)
    })
}

pub unsafe fn fmi2EnterContinuousTimeMode<M: Model>(c: Component) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2EnterContinuousTimeMode", |inst| outcome(machine::enter_continuous_time_mode(inst)))
}

pub unsafe fn fmi2CompletedIntegratorStep<M: Model>(c: Component, _no_set_prior: Boolean, enter_event_mode: *mut Boolean, terminate: *mut Boolean) -> c_int {
    const F: &str = "fmi2CompletedIntegratorStep";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| {
        if enter_event_mode.is_null() || terminate.is_null() {
            return null_argument(inst, F, "enterEventMode or terminateSimulation");
        }
        let r = machine::completed_integrator_step(inst);
        if r.is_ok() {
            // No step events: every event is a state or a time event.
            unsafe {
                *enter_event_mode = 0;
                *terminate = 0;
            }
        }
        outcome(r)
    })
}

pub unsafe fn fmi2SetTime<M: Model>(c: Component, time: Real) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, "fmi2SetTime", |inst| outcome(machine::set_time(inst, time)))
}

pub unsafe fn fmi2SetContinuousStates<M: Model>(c: Component, x: *const Real, nx: usize) -> c_int {
    const F: &str = "fmi2SetContinuousStates";
    with(unsafe { instance::<M>(c, Version::Fmi2) }, F, |inst| match unsafe { slice(x, nx) } {
        Some(x) => outcome(machine::set_continuous_states(inst, x)),
        None => null_argument(inst, F, "x"),
    })
}

/// The ME functions that fill an array of the instance's size.
unsafe fn fill<M: Model>(c: Component, function: &'static str, p: *mut Real, n: usize, f: fn(&mut Instance<M>, &mut [f64]) -> Result<Status, Status>) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi2) }, function, |inst| unsafe { skin::fill(inst, function, p, n, f) })
}

pub unsafe fn fmi2GetDerivatives<M: Model>(c: Component, dx: *mut Real, nx: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi2GetDerivatives", dx, nx, machine::get_derivatives) }
}

pub unsafe fn fmi2GetEventIndicators<M: Model>(c: Component, z: *mut Real, ni: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi2GetEventIndicators", z, ni, machine::get_event_indicators) }
}

pub unsafe fn fmi2GetContinuousStates<M: Model>(c: Component, x: *mut Real, nx: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi2GetContinuousStates", x, nx, machine::get_continuous_states) }
}

pub unsafe fn fmi2GetNominalsOfContinuousStates<M: Model>(c: Component, x: *mut Real, nx: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi2GetNominalsOfContinuousStates", x, nx, machine::get_nominals) }
}
