//! The `extern "C"` skin of FMI 3.0: every function of fmi3Functions.h, with the C types and
//! argument order of fmi3FunctionTypes.h. Each function only converts its arguments, catches
//! panics, and calls `fmi3::machine`; what the two versions share at the C boundary is
//! `crate::skin`'s.
//!
//! # Safety
//! Stated once for every `unsafe` function of this module (all that take a pointer): the
//! caller follows the FMI 3.0 argument rules — an instance is NULL or what an
//! fmi3Instantiate* function returned and has not been freed, an FMU state is NULL or one this
//! library made and has not been freed, arrays have the stated length (or are NULL), strings
//! are NUL-terminated, and no two calls on one instance overlap in time. NULL, a foreign tag,
//! an instance of FMI 2.0, and every value are checked; lengths and the liveness of memory
//! cannot be.
#![allow(clippy::missing_safety_doc)]
#![allow(clippy::too_many_arguments)]
// The functions have the standard's names; the export macro calls them with the model's type.
#![allow(non_snake_case)]

use super::machine::{self, allowed};
use crate::instance::{Instance, Interface, Version};
use crate::model::Model;
use crate::logger::{Callback, LogMessageFn, Logger};
use crate::skin::{self, arrays, code, instance, null_argument, outcome, panic_caught, slice, slice_mut, text, with};
use crate::status::Status;
use crate::variables::{Type, ValueReference, slot};
use std::ffi::{c_char, c_int, c_void};
use std::panic::catch_unwind;

pub use crate::skin::{Component, FmuState};
pub type InstanceEnvironment = *mut c_void;
/// `fmi3IntermediateUpdateCallback`: never called (providesIntermediateUpdate is false).
pub type IntermediateUpdateFn = unsafe extern "C" fn(InstanceEnvironment, f64, bool, bool, bool, bool, *mut bool, *mut f64);
pub type ClockUpdateFn = unsafe extern "C" fn(InstanceEnvironment);
pub type PreemptionFn = unsafe extern "C" fn();

/// The C types of the signatures, for `export_fmus!`.
pub mod abi {
    pub use super::{ClockUpdateFn, Component, FmuState, InstanceEnvironment, IntermediateUpdateFn, PreemptionFn};
    pub use crate::logger::LogMessageFn;
    pub use crate::variables::ValueReference;
    pub use std::ffi::{c_char, c_int};
}

/// `fmi3IntervalQualifier`
pub const INTERVAL_UNCHANGED: c_int = 1;
pub const INTERVAL_CHANGED: c_int = 2;
/// `fmi3DependencyKind`: fmi3Dependent
pub const DEPENDENT: c_int = 5;

/// Run `f` on the FMI 3.0 instance behind `c`, with panics caught; an fmi3Error leaves the
/// instance in Terminated (`machine::settle`).
unsafe fn run<M: Model>(c: Component, function: &'static str, f: impl FnOnce(&mut Instance<M>) -> c_int) -> c_int {
    with(unsafe { instance::<M>(c, Version::Fmi3) }, function, |inst| {
        let status = f(inst);
        if status == code(Status::Error) {
            machine::settle(inst, Status::Error);
        }
        status
    })
}

/// `nValues` must equal `nValueReferences`: every variable is a scalar.
fn scalars<M: Model>(inst: &Instance<M>, function: &str, n: usize, n_values: usize) -> Result<(), c_int> {
    if n != n_values {
        return Err(code(inst.fail(function, Status::Error, &format!("nValues = {n_values}, but the {n} value references are all scalars"))));
    }
    Ok(())
}

/// The value references and their values, `nValues` of them: one per scalar, an array's
/// elements for an array (a model without arrays checks the count before the pointers, as
/// the scalar functions of String and Binary do).
unsafe fn references_and_values<'a, T, M: Model>(inst: &Instance<M>, function: &str, vr: *const ValueReference, n: usize, values: *mut T, n_values: usize) -> Result<(&'a [ValueReference], &'a mut [T]), c_int> {
    if !Instance::<M>::HAS_ARRAYS {
        scalars(inst, function, n, n_values)?;
        return unsafe { arrays(inst, function, vr, n, values) };
    }
    let Some(vrs) = (unsafe { slice(vr, n) }) else { return Err(null_argument(inst, function, "valueReferences")) };
    let expected = Instance::<M>::count_values(vrs);
    if n_values != expected {
        return Err(code(inst.fail(function, Status::Error, &format!("nValues = {n_values}, but the {n} value references stand for {expected} values"))));
    }
    let Some(values) = (unsafe { slice_mut(values, n_values) }) else { return Err(null_argument(inst, function, "values")) };
    Ok((vrs, values))
}

/// Write `value` through an output pointer, or refuse a NULL one.
unsafe fn put<T, M: Model>(inst: &Instance<M>, function: &str, what: &str, p: *mut T, value: T) -> Result<(), c_int> {
    if p.is_null() {
        return Err(null_argument(inst, function, what));
    }
    unsafe { p.write(value) };
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Inquire version number, logging

pub fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

pub unsafe fn fmi3SetDebugLogging<M: Model>(c: Component, logging_on: bool, n: usize, categories: *const *const c_char) -> c_int {
    const F: &str = "fmi3SetDebugLogging";
    unsafe { run::<M>(c, F, |inst| skin::debug_logging(inst, F, logging_on, n, categories, machine::set_debug_logging)) }
}

// ---------------------------------------------------------------------------------------------
// Creation and destruction

/// fmi3InstantiateModelExchange, fmi3InstantiateCoSimulation; `refusal` for what the
/// interface itself refuses.
unsafe fn instantiate(models: &[skin::Entry], function: &'static str, name: *const c_char, token: *const c_char, logging_on: bool, env: InstanceEnvironment, log: Option<LogMessageFn>, interface: Interface, refusal: Option<String>, event_mode: bool) -> Component {
    let how = skin::Creation { function, version: Version::Fmi3, token_name: "instantiationToken", interface: Ok(interface), refusal, event_mode };
    unsafe { skin::instantiate(how, models, name, token, |name| Logger::new(log.map(Callback::Fmi3), env, name, logging_on), logging_on) }
}

/// fmi3InstantiateModelExchange, over the models the library exports.
pub unsafe fn fmi3InstantiateModelExchange(
    models: &[skin::Entry],
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageFn>,
) -> Component {
    unsafe { instantiate(models, "fmi3InstantiateModelExchange", instance_name, instantiation_token, logging_on, instance_environment, log_message, Interface::ModelExchange, None, false) }
}

/// fmi3InstantiateCoSimulation, over the models the library exports.
pub unsafe fn fmi3InstantiateCoSimulation(
    models: &[skin::Entry],
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageFn>,
    _intermediate_update: Option<IntermediateUpdateFn>,
) -> Component {
    // earlyReturnAllowed changes nothing: steps never return early (a step that would pass a
    // clock tick is discarded instead).
    let refusal = if n_required_intermediate_variables > 0 {
        Some(format!("{n_required_intermediate_variables} requiredIntermediateVariables given, but no variable has intermediateUpdate = true"))
    } else {
        None
    };
    unsafe { instantiate(models, "fmi3InstantiateCoSimulation", instance_name, instantiation_token, logging_on, instance_environment, log_message, Interface::CoSimulation, refusal, event_mode_used) }
}

/// Scheduled Execution is not declared: NULL, with the reason logged.
pub unsafe fn fmi3InstantiateScheduledExecution(
    instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageFn>,
    _clock_update: Option<ClockUpdateFn>,
    _lock_preemption: Option<PreemptionFn>,
    _unlock_preemption: Option<PreemptionFn>,
) -> Component {
    let logged = catch_unwind(|| {
        let name = unsafe { text(instance_name) }.unwrap_or("");
        Logger::new(log_message.map(Callback::Fmi3), instance_environment, name, logging_on)
            .log(Status::Error, "fmi3InstantiateScheduledExecution: not provided: the FMU declares no <ScheduledExecution> interface");
    });
    if logged.is_err() {
        panic_caught();
    }
    std::ptr::null_mut()
}

pub unsafe fn fmi3FreeInstance<M: Model>(c: Component) {
    unsafe { skin::free_instance::<M>(c, Version::Fmi3, machine::free_instance) }
}

// ---------------------------------------------------------------------------------------------
// Initialization, events, termination, reset

pub unsafe fn fmi3EnterInitializationMode<M: Model>(c: Component, tolerance_defined: bool, tolerance: f64, start_time: f64, stop_time_defined: bool, stop_time: f64) -> c_int {
    unsafe {
        run::<M>(c, "fmi3EnterInitializationMode", |inst| {
            outcome(machine::enter_initialization(inst, tolerance_defined.then_some(tolerance), start_time, stop_time_defined.then_some(stop_time)))
        })
    }
}

pub unsafe fn fmi3ExitInitializationMode<M: Model>(c: Component) -> c_int {
    unsafe { run::<M>(c, "fmi3ExitInitializationMode", |inst| outcome(machine::exit_initialization(inst))) }
}

pub unsafe fn fmi3EnterEventMode<M: Model>(c: Component) -> c_int {
    unsafe { run::<M>(c, "fmi3EnterEventMode", |inst| outcome(machine::enter_event_mode(inst))) }
}

pub unsafe fn fmi3Terminate<M: Model>(c: Component) -> c_int {
    unsafe { run::<M>(c, "fmi3Terminate", |inst| outcome(machine::terminate(inst))) }
}

pub unsafe fn fmi3Reset<M: Model>(c: Component) -> c_int {
    unsafe { run::<M>(c, "fmi3Reset", |inst| outcome(machine::reset(inst))) }
}

// ---------------------------------------------------------------------------------------------
// Getting and setting variable values

unsafe fn get_values<M: Model, T>(c: Component, function: &'static str, ty: Type, vr: *const ValueReference, n: usize, out: *mut T, n_values: usize, conv: impl Fn(f64) -> T + Copy) -> c_int {
    unsafe {
        run::<M>(c, function, |inst| match references_and_values(inst, function, vr, n, out, n_values) {
            Ok((vrs, out)) => outcome(machine::get(inst, function, ty, vrs, out, conv)),
            Err(s) => s,
        })
    }
}

unsafe fn set_values<M: Model, T: Copy>(c: Component, function: &'static str, ty: Type, vr: *const ValueReference, n: usize, values: *const T, n_values: usize, conv: impl Fn(T) -> f64) -> c_int {
    unsafe {
        run::<M>(c, function, |inst| match references_and_values(inst, function, vr, n, values as *mut T, n_values) {
            Ok((vrs, values)) => outcome(machine::set(inst, function, ty, vrs, values, conv)),
            Err(s) => s,
        })
    }
}

pub unsafe fn fmi3GetFloat64<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *mut f64, n_values: usize) -> c_int {
    unsafe { get_values::<M, _>(c, "fmi3GetFloat64", Type::Float64, vr, n, values, n_values, |x| x) }
}

pub unsafe fn fmi3SetFloat64<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *const f64, n_values: usize) -> c_int {
    unsafe { set_values::<M, _>(c, "fmi3SetFloat64", Type::Float64, vr, n, values, n_values, |x| x) }
}

/// fmi3Boolean is C's `bool`, one byte; read as a byte, so that no value is undefined.
pub unsafe fn fmi3GetBoolean<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *mut bool, n_values: usize) -> c_int {
    unsafe { get_values::<M, _>(c, "fmi3GetBoolean", Type::Boolean, vr, n, values, n_values, |x| x != 0.0) }
}

pub unsafe fn fmi3SetBoolean<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *const u8, n_values: usize) -> c_int {
    unsafe { set_values::<M, _>(c, "fmi3SetBoolean", Type::Boolean, vr, n, values, n_values, |x| if x != 0 { 1.0 } else { 0.0 }) }
}

pub unsafe fn fmi3GetInt32<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *mut i32, n_values: usize) -> c_int {
    unsafe { get_values::<M, _>(c, "fmi3GetInt32", Type::Int32, vr, n, values, n_values, |x| x as i32) }
}

pub unsafe fn fmi3SetInt32<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *const i32, n_values: usize) -> c_int {
    unsafe { set_values::<M, _>(c, "fmi3SetInt32", Type::Int32, vr, n, values, n_values, |x| x as f64) }
}

/// The getters and setters of the numeric types beside Float64, Boolean and Int32: each value
/// converted between the C type and its slot (`variables::Type`).
macro_rules! numeric {
    ($($get:ident, $set:ident, $c:ty, $ty:expr, |$g:ident| $to_c:expr, |$s:ident| $to_slot:expr;)*) => {$(
        pub unsafe fn $get<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *mut $c, n_values: usize) -> c_int {
            unsafe { get_values::<M, _>(c, stringify!($get), $ty, vr, n, values, n_values, |$g| $to_c) }
        }

        pub unsafe fn $set<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *const $c, n_values: usize) -> c_int {
            unsafe { set_values::<M, _>(c, stringify!($set), $ty, vr, n, values, n_values, |$s: $c| $to_slot) }
        }
    )*};
}

numeric! {
    fmi3GetFloat32, fmi3SetFloat32, f32, Type::Float32, |x| x as f32, |x| x as f64;
    fmi3GetInt8, fmi3SetInt8, i8, Type::Int8, |x| x as i8, |x| x as f64;
    fmi3GetUInt8, fmi3SetUInt8, u8, Type::UInt8, |x| x as u8, |x| x as f64;
    fmi3GetInt16, fmi3SetInt16, i16, Type::Int16, |x| x as i16, |x| x as f64;
    fmi3GetUInt16, fmi3SetUInt16, u16, Type::UInt16, |x| x as u16, |x| x as f64;
    fmi3GetUInt32, fmi3SetUInt32, u32, Type::UInt32, |x| x as u32, |x| x as f64;
    fmi3GetInt64, fmi3SetInt64, i64, Type::Int64, |x| slot::int64(x), |x| slot::from_int64(x);
    fmi3GetUInt64, fmi3SetUInt64, u64, Type::UInt64, |x| slot::uint64(x), |x| slot::from_uint64(x);
}

pub unsafe fn fmi3GetString<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *mut *const c_char, n_values: usize) -> c_int {
    const F: &str = "fmi3GetString";
    unsafe {
        run::<M>(c, F, |inst| {
            if let Err(s) = scalars(inst, F, n, n_values) {
                return s;
            }
            match arrays(inst, F, vr, n, values) {
                Ok((vrs, out)) => outcome(machine::get_bytes(inst, F, |inst| inst.get_string(F, vrs, out))),
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn fmi3SetString<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *const *const c_char, n_values: usize) -> c_int {
    const F: &str = "fmi3SetString";
    unsafe {
        run::<M>(c, F, |inst| {
            if let Err(s) = scalars(inst, F, n, n_values) {
                return s;
            }
            match arrays(inst, F, vr, n, values as *mut *const c_char) {
                Ok((vrs, strings)) => match skin::c_strings(inst, F, strings) {
                    Ok(bytes) => outcome(machine::set_bytes(inst, F, Type::String, vrs, &bytes)),
                    Err(s) => s,
                },
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn fmi3GetBinary<M: Model>(c: Component, vr: *const ValueReference, n: usize, value_sizes: *mut usize, values: *mut *const u8, n_values: usize) -> c_int {
    const F: &str = "fmi3GetBinary";
    unsafe {
        run::<M>(c, F, |inst| {
            if let Err(s) = scalars(inst, F, n, n_values) {
                return s;
            }
            let Some(sizes) = slice_mut(value_sizes, n) else { return null_argument(inst, F, "valueSizes") };
            match arrays(inst, F, vr, n, values) {
                Ok((vrs, out)) => outcome(machine::get_bytes(inst, F, |inst| inst.get_binary(F, vrs, sizes, out))),
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn fmi3SetBinary<M: Model>(c: Component, vr: *const ValueReference, n: usize, value_sizes: *const usize, values: *const *const u8, n_values: usize) -> c_int {
    const F: &str = "fmi3SetBinary";
    unsafe {
        run::<M>(c, F, |inst| {
            if let Err(s) = scalars(inst, F, n, n_values) {
                return s;
            }
            let Some(sizes) = slice(value_sizes, n) else { return null_argument(inst, F, "valueSizes") };
            match arrays(inst, F, vr, n, values as *mut *const u8) {
                Ok((vrs, pointers)) => {
                    let mut bytes = Vec::with_capacity(n);
                    for (&p, &size) in pointers.iter().zip(sizes) {
                        match slice(p, size) {
                            Some(b) => bytes.push(b),
                            None => return null_argument(inst, F, "values[i] (with valueSizes[i] > 0)"),
                        }
                    }
                    outcome(machine::set_bytes(inst, F, Type::Binary, vrs, &bytes))
                }
                Err(s) => s,
            }
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Clocks

/// Each clock reference of `vr` in turn, `f(inst, i, vr[i])`, once all are known to be clocks.
unsafe fn each_clock<M: Model>(c: Component, function: &'static str, vr: *const ValueReference, n: usize, mut f: impl FnMut(&mut Instance<M>, usize, ValueReference) -> Result<(), c_int>) -> c_int {
    unsafe {
        run::<M>(c, function, |inst| {
            // The state first, so that no call escapes it by passing no clocks.
            if let Err(s) = machine::clock_gate(inst, function) {
                return code(s);
            }
            let Some(vrs) = slice(vr, n) else { return null_argument(inst, function, "valueReferences") };
            // Every reference a clock before any is read or set: a list naming something else
            // is an error as a whole, not hidden behind a clock's Discard nor half applied.
            for &vr in vrs {
                if let Err(s) = inst.clock(function, vr) {
                    return code(s);
                }
            }
            for (i, &vr) in vrs.iter().enumerate() {
                if let Err(s) = f(inst, i, vr) {
                    return s;
                }
            }
            code(Status::Ok)
        })
    }
}

/// The element `i` of an array of `n` elements given by the importer, or NULL refused.
unsafe fn element<'a, T, M: Model>(inst: &Instance<M>, function: &str, what: &str, p: *mut T, n: usize, i: usize) -> Result<&'a mut T, c_int> {
    match unsafe { slice_mut(p, n) } {
        Some(a) => Ok(&mut a[i]),
        None => Err(null_argument(inst, function, what)),
    }
}

unsafe fn read<T: Copy, M: Model>(inst: &Instance<M>, function: &str, what: &str, p: *const T, n: usize, i: usize) -> Result<T, c_int> {
    match unsafe { slice(p, n) } {
        Some(a) => Ok(a[i]),
        None => Err(null_argument(inst, function, what)),
    }
}

/// A clock function with one output per clock: `out[i] = get(inst, vr[i])`.
unsafe fn clock_out<M: Model, T>(c: Component, function: &'static str, vr: *const ValueReference, n: usize, what: &str, out: *mut T, get: impl Fn(&mut Instance<M>, ValueReference) -> Result<T, Status>) -> c_int {
    unsafe {
        each_clock::<M>(c, function, vr, n, |inst, i, vr| {
            let value = get(inst, vr).map_err(code)?;
            *element(inst, function, what, out, n, i)? = value;
            Ok(())
        })
    }
}

/// A clock function with one input per clock: `set(inst, vr[i], input[i])`.
unsafe fn clock_in<M: Model, T: Copy>(c: Component, function: &'static str, vr: *const ValueReference, n: usize, what: &str, input: *const T, set: impl Fn(&mut Instance<M>, ValueReference, T) -> Result<Status, Status>) -> c_int {
    unsafe {
        each_clock::<M>(c, function, vr, n, |inst, i, vr| {
            let value = read(inst, function, what, input, n, i)?;
            set(inst, vr, value).map(|_| ()).map_err(code)
        })
    }
}

/// A clock function with a fraction per clock: `set(inst, vr[i], counters[i] / resolutions[i])`.
unsafe fn clock_fraction<M: Model>(c: Component, function: &'static str, vr: *const ValueReference, n: usize, counters: *const u64, resolutions: *const u64, set: impl Fn(&mut Instance<M>, ValueReference, f64) -> Result<Status, Status>) -> c_int {
    unsafe {
        each_clock::<M>(c, function, vr, n, |inst, i, vr| {
            let counter = read(inst, function, "counters", counters, n, i)?;
            let resolution = read(inst, function, "resolutions", resolutions, n, i)?;
            if resolution == 0 {
                return Err(code(inst.fail(function, Status::Error, "resolution = 0")));
            }
            set(inst, vr, counter as f64 / resolution as f64).map(|_| ()).map_err(code)
        })
    }
}

pub unsafe fn fmi3GetClock<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *mut bool) -> c_int {
    unsafe { clock_out::<M, _>(c, "fmi3GetClock", vr, n, "values", values, machine::get_clock) }
}

pub unsafe fn fmi3SetClock<M: Model>(c: Component, vr: *const ValueReference, n: usize, values: *const u8) -> c_int {
    unsafe { clock_in::<M, _>(c, "fmi3SetClock", vr, n, "values", values, |inst, vr, x| machine::set_clock(inst, vr, x != 0)) }
}

pub unsafe fn fmi3GetIntervalDecimal<M: Model>(c: Component, vr: *const ValueReference, n: usize, intervals: *mut f64, qualifiers: *mut c_int) -> c_int {
    const F: &str = "fmi3GetIntervalDecimal";
    unsafe {
        each_clock::<M>(c, F, vr, n, |inst, i, vr| {
            let (interval, changed) = machine::get_interval(inst, F, vr).map_err(code)?;
            *element(inst, F, "intervals", intervals, n, i)? = interval;
            *element(inst, F, "qualifiers", qualifiers, n, i)? = if changed { INTERVAL_CHANGED } else { INTERVAL_UNCHANGED };
            Ok(())
        })
    }
}

/// The interval is a Float64 parameter, not a fraction: the clock declares no resolution.
pub unsafe fn fmi3GetIntervalFraction<M: Model>(c: Component, vr: *const ValueReference, n: usize, _counters: *mut u64, _resolutions: *mut u64, _qualifiers: *mut c_int) -> c_int {
    const F: &str = "fmi3GetIntervalFraction";
    unsafe {
        each_clock::<M>(c, F, vr, n, |inst, _, vr| {
            inst.check(F, allowed::GET_INTERVAL).map_err(code)?;
            inst.clock(F, vr).map_err(code)?;
            Err(code(machine::not_provided(inst, F, "the clock declares no resolution: its interval is the Float64 parameter sample_period (fmi3GetIntervalDecimal)")))
        })
    }
}

pub unsafe fn fmi3GetShiftDecimal<M: Model>(c: Component, vr: *const ValueReference, n: usize, shifts: *mut f64) -> c_int {
    unsafe { clock_out::<M, _>(c, "fmi3GetShiftDecimal", vr, n, "shifts", shifts, |inst, vr| machine::get_shift(inst, "fmi3GetShiftDecimal", vr)) }
}

pub unsafe fn fmi3GetShiftFraction<M: Model>(c: Component, vr: *const ValueReference, n: usize, counters: *mut u64, resolutions: *mut u64) -> c_int {
    const F: &str = "fmi3GetShiftFraction";
    // The shift 0 is exactly 0/1.
    let r = unsafe { clock_out::<M, _>(c, F, vr, n, "counters", counters, |inst, vr| machine::get_shift(inst, F, vr).map(|_| 0)) };
    if r != code(Status::Ok) {
        return r;
    }
    unsafe { clock_out::<M, _>(c, F, vr, n, "resolutions", resolutions, |inst, vr| machine::get_shift(inst, F, vr).map(|_| 1)) }
}

pub unsafe fn fmi3SetIntervalDecimal<M: Model>(c: Component, vr: *const ValueReference, n: usize, intervals: *const f64) -> c_int {
    const F: &str = "fmi3SetIntervalDecimal";
    unsafe { clock_in::<M, _>(c, F, vr, n, "intervals", intervals, |inst, vr, x| machine::set_interval(inst, F, vr, x)) }
}

pub unsafe fn fmi3SetIntervalFraction<M: Model>(c: Component, vr: *const ValueReference, n: usize, counters: *const u64, resolutions: *const u64) -> c_int {
    const F: &str = "fmi3SetIntervalFraction";
    unsafe { clock_fraction::<M>(c, F, vr, n, counters, resolutions, |inst, vr, x| machine::set_interval(inst, F, vr, x)) }
}

pub unsafe fn fmi3SetShiftDecimal<M: Model>(c: Component, vr: *const ValueReference, n: usize, shifts: *const f64) -> c_int {
    const F: &str = "fmi3SetShiftDecimal";
    unsafe { clock_in::<M, _>(c, F, vr, n, "shifts", shifts, |inst, vr, x| machine::set_shift(inst, F, vr, x)) }
}

pub unsafe fn fmi3SetShiftFraction<M: Model>(c: Component, vr: *const ValueReference, n: usize, counters: *const u64, resolutions: *const u64) -> c_int {
    const F: &str = "fmi3SetShiftFraction";
    unsafe { clock_fraction::<M>(c, F, vr, n, counters, resolutions, |inst, vr, x| machine::set_shift(inst, F, vr, x)) }
}

/// Functions of capabilities or interfaces the FMUs do not declare.
unsafe fn not_provided<M: Model>(c: Component, function: &'static str, what: &'static str) -> c_int {
    unsafe { run::<M>(c, function, |inst| code(machine::not_provided(inst, function, what))) }
}

pub unsafe fn fmi3EvaluateDiscreteStates<M: Model>(c: Component) -> c_int {
    unsafe { not_provided::<M>(c, "fmi3EvaluateDiscreteStates", "providesEvaluateDiscreteStates is false") }
}

pub unsafe fn fmi3ActivateModelPartition<M: Model>(c: Component, _clock_reference: ValueReference, _activation_time: f64) -> c_int {
    unsafe { not_provided::<M>(c, "fmi3ActivateModelPartition", "Scheduled Execution is not declared") }
}

pub unsafe fn fmi3EnterConfigurationMode<M: Model>(c: Component) -> c_int {
    unsafe { not_provided::<M>(c, "fmi3EnterConfigurationMode", "the FMU has no structural parameters") }
}

pub unsafe fn fmi3ExitConfigurationMode<M: Model>(c: Component) -> c_int {
    unsafe { not_provided::<M>(c, "fmi3ExitConfigurationMode", "the FMU has no structural parameters (Configuration Mode is never entered)") }
}

// ---------------------------------------------------------------------------------------------
// Variable dependencies

pub unsafe fn fmi3GetNumberOfVariableDependencies<M: Model>(c: Component, vr: ValueReference, n_dependencies: *mut usize) -> c_int {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    unsafe {
        run::<M>(c, F, |inst| match machine::dependencies(inst, F, vr) {
            Ok(list) => put(inst, F, "nDependencies", n_dependencies, list.len()).map_or_else(|s| s, |_| code(Status::Ok)),
            Err(s) => code(s),
        })
    }
}

pub unsafe fn fmi3GetVariableDependencies<M: Model>(
    c: Component,
    dependent: ValueReference,
    element_indices_of_dependent: *mut usize,
    independents: *mut ValueReference,
    element_indices_of_independents: *mut usize,
    dependency_kinds: *mut c_int,
    n_dependencies: usize,
) -> c_int {
    const F: &str = "fmi3GetVariableDependencies";
    unsafe {
        run::<M>(c, F, |inst| {
            let list = match machine::dependencies(inst, F, dependent) {
                Ok(l) => l,
                Err(s) => return code(s),
            };
            if n_dependencies != list.len() {
                return code(inst.fail(F, Status::Error, &format!("nDependencies = {n_dependencies}, but value reference {dependent} has {}", list.len())));
            }
            let n = list.len();
            let (Some(de), Some(ind), Some(ie), Some(kinds)) =
                (slice_mut(element_indices_of_dependent, n), slice_mut(independents, n), slice_mut(element_indices_of_independents, n), slice_mut(dependency_kinds, n))
            else {
                return null_argument(inst, F, "an array argument");
            };
            // Scalars only: element index 0; a direct, non-linear dependence.
            for (k, &vr) in list.iter().enumerate() {
                (de[k], ind[k], ie[k], kinds[k]) = (0, vr, 0, DEPENDENT);
            }
            code(Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state

pub unsafe fn fmi3GetFMUState<M: Model>(c: Component, state: *mut FmuState) -> c_int {
    const F: &str = "fmi3GetFMUState";
    unsafe { run::<M>(c, F, |inst| skin::get_fmu_state(inst, F, state, machine::save_state)) }
}

pub unsafe fn fmi3SetFMUState<M: Model>(c: Component, state: FmuState) -> c_int {
    const F: &str = "fmi3SetFMUState";
    unsafe { run::<M>(c, F, |inst| skin::set_fmu_state(inst, F, state, |inst, snap| machine::restore_state(inst, F, snap))) }
}

pub unsafe fn fmi3FreeFMUState<M: Model>(c: Component, state: *mut FmuState) -> c_int {
    const F: &str = "fmi3FreeFMUState";
    unsafe { run::<M>(c, F, |inst| skin::free_fmu_state(inst, F, state)) }
}

pub unsafe fn fmi3SerializedFMUStateSize<M: Model>(c: Component, state: FmuState, size: *mut usize) -> c_int {
    const F: &str = "fmi3SerializedFMUStateSize";
    unsafe { run::<M>(c, F, |inst| skin::serialized_size(inst, F, state, size)) }
}

pub unsafe fn fmi3SerializeFMUState<M: Model>(c: Component, state: FmuState, serialized_state: *mut u8, size: usize) -> c_int {
    const F: &str = "fmi3SerializeFMUState";
    unsafe { run::<M>(c, F, |inst| skin::serialize(inst, F, state, serialized_state, size)) }
}

pub unsafe fn fmi3DeserializeFMUState<M: Model>(c: Component, serialized_state: *const u8, size: usize, state: *mut FmuState) -> c_int {
    const F: &str = "fmi3DeserializeFMUState";
    unsafe { run::<M>(c, F, |inst| skin::deserialize(inst, F, serialized_state, size, state)) }
}

// ---------------------------------------------------------------------------------------------
// Partial derivatives

/// What the directional and the adjoint derivative share: the arrays as slices, with `nSeed`
/// and `nSensitivity` checked against the sizes `product` takes (`seed_rows` entries of the
/// seed are unknowns for the adjoint, knowns for the directional derivative).
unsafe fn derivative<M: Model>(
    c: Component,
    function: &'static str,
    unknowns: *const ValueReference,
    n_unknowns: usize,
    knowns: *const ValueReference,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
    adjoint: bool,
) -> c_int {
    unsafe {
        run::<M>(c, function, |inst| {
            let (seed_len, out_len) = if adjoint { (n_unknowns, n_knowns) } else { (n_knowns, n_unknowns) };
            if n_seed != seed_len || n_sensitivity != out_len {
                return code(inst.fail(function, Status::Error, &format!(
                    "nSeed = {n_seed} and nSensitivity = {n_sensitivity} must be {seed_len} and {out_len} for {n_unknowns} unknowns and {n_knowns} knowns")));
            }
            let (Some(u), Some(k), Some(s), Some(out)) = (slice(unknowns, n_unknowns), slice(knowns, n_knowns), slice(seed, n_seed), slice_mut(sensitivity, n_sensitivity)) else {
                return null_argument(inst, function, "an array argument");
            };
            let product = if adjoint { machine::adjoint_derivative } else { machine::directional_derivative };
            outcome(product(inst, u, k, s, out))
        })
    }
}

pub unsafe fn fmi3GetDirectionalDerivative<M: Model>(
    c: Component,
    unknowns: *const ValueReference,
    n_unknowns: usize,
    knowns: *const ValueReference,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> c_int {
    unsafe { derivative::<M>(c, "fmi3GetDirectionalDerivative", unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity, false) }
}

pub unsafe fn fmi3GetAdjointDerivative<M: Model>(
    c: Component,
    unknowns: *const ValueReference,
    n_unknowns: usize,
    knowns: *const ValueReference,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> c_int {
    unsafe { derivative::<M>(c, "fmi3GetAdjointDerivative", unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity, true) }
}

// ---------------------------------------------------------------------------------------------
// Model Exchange

pub unsafe fn fmi3UpdateDiscreteStates<M: Model>(
    c: Component,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_of_continuous_states_changed: *mut bool,
    values_of_continuous_states_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> c_int {
    const F: &str = "fmi3UpdateDiscreteStates";
    unsafe {
        run::<M>(c, F, |inst| {
            let outputs = [discrete_states_need_update, terminate_simulation, nominals_of_continuous_states_changed, values_of_continuous_states_changed, next_event_time_defined];
            if outputs.iter().any(|p| p.is_null()) || next_event_time.is_null() {
                return null_argument(inst, F, "an output argument");
            }
            let (update, status) = match machine::update_discrete_states(inst) {
                Ok(u) => (Some(u), Status::Ok),
                Err(s) => (None, s),
            };
            let next = update.and_then(|u| u.next_event_time);
            for (p, value) in outputs.into_iter().zip([
                false,
                status == Status::Discard || update.is_some_and(|u| u.terminate),
                false,
                update.is_some_and(|u| u.states_changed),
                next.is_some(),
            ]) {
                *p = value;
            }
            *next_event_time = next.unwrap_or(0.0);
            code(status)
        })
    }
}

pub unsafe fn fmi3EnterContinuousTimeMode<M: Model>(c: Component) -> c_int {
    unsafe { run::<M>(c, "fmi3EnterContinuousTimeMode", |inst| outcome(machine::enter_continuous_time_mode(inst))) }
}

pub unsafe fn fmi3CompletedIntegratorStep<M: Model>(c: Component, _no_set_fmu_state_prior: bool, enter_event_mode: *mut bool, terminate_simulation: *mut bool) -> c_int {
    const F: &str = "fmi3CompletedIntegratorStep";
    unsafe {
        run::<M>(c, F, |inst| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return null_argument(inst, F, "enterEventMode or terminateSimulation");
            }
            let r = machine::completed_integrator_step(inst);
            if r.is_ok() {
                // No step events: every event is a state event, a time event or a clock tick.
                *enter_event_mode = false;
                *terminate_simulation = false;
            }
            outcome(r)
        })
    }
}

pub unsafe fn fmi3SetTime<M: Model>(c: Component, time: f64) -> c_int {
    unsafe { run::<M>(c, "fmi3SetTime", |inst| outcome(machine::set_time(inst, time))) }
}

pub unsafe fn fmi3SetContinuousStates<M: Model>(c: Component, x: *const f64, nx: usize) -> c_int {
    const F: &str = "fmi3SetContinuousStates";
    unsafe {
        run::<M>(c, F, |inst| match slice(x, nx) {
            Some(x) => outcome(machine::set_continuous_states(inst, x)),
            None => null_argument(inst, F, "continuousStates"),
        })
    }
}

unsafe fn fill<M: Model>(c: Component, function: &'static str, p: *mut f64, n: usize, f: fn(&mut Instance<M>, &mut [f64]) -> Result<Status, Status>) -> c_int {
    unsafe { run::<M>(c, function, |inst| skin::fill(inst, function, p, n, f)) }
}

pub unsafe fn fmi3GetContinuousStateDerivatives<M: Model>(c: Component, derivatives: *mut f64, nx: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi3GetContinuousStateDerivatives", derivatives, nx, machine::get_derivatives) }
}

pub unsafe fn fmi3GetEventIndicators<M: Model>(c: Component, event_indicators: *mut f64, ni: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi3GetEventIndicators", event_indicators, ni, machine::get_event_indicators) }
}

pub unsafe fn fmi3GetContinuousStates<M: Model>(c: Component, x: *mut f64, nx: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi3GetContinuousStates", x, nx, machine::get_continuous_states) }
}

pub unsafe fn fmi3GetNominalsOfContinuousStates<M: Model>(c: Component, nominals: *mut f64, nx: usize) -> c_int {
    unsafe { fill::<M>(c, "fmi3GetNominalsOfContinuousStates", nominals, nx, machine::get_nominals) }
}

/// fmi3GetNumberOfEventIndicators, fmi3GetNumberOfContinuousStates.
unsafe fn number<M: Model>(c: Component, function: &'static str, out: *mut usize, f: fn(&Instance<M>) -> Result<usize, Status>) -> c_int {
    unsafe {
        run::<M>(c, function, |inst| match f(inst) {
            Ok(n) => put(inst, function, "the count", out, n).map_or_else(|s| s, |_| code(Status::Ok)),
            Err(s) => code(s),
        })
    }
}

pub unsafe fn fmi3GetNumberOfEventIndicators<M: Model>(c: Component, n_event_indicators: *mut usize) -> c_int {
    unsafe { number::<M>(c, "fmi3GetNumberOfEventIndicators", n_event_indicators, machine::number_of_event_indicators) }
}

pub unsafe fn fmi3GetNumberOfContinuousStates<M: Model>(c: Component, n_continuous_states: *mut usize) -> c_int {
    unsafe { number::<M>(c, "fmi3GetNumberOfContinuousStates", n_continuous_states, machine::number_of_states) }
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation

pub unsafe fn fmi3EnterStepMode<M: Model>(c: Component) -> c_int {
    unsafe { run::<M>(c, "fmi3EnterStepMode", |inst| outcome(machine::enter_step_mode(inst))) }
}

pub unsafe fn fmi3GetOutputDerivatives<M: Model>(c: Component, _vr: *const ValueReference, _n: usize, _orders: *const i32, _values: *mut f64, _n_values: usize) -> c_int {
    unsafe { not_provided::<M>(c, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0") }
}

pub unsafe fn fmi3DoStep<M: Model>(
    c: Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    const F: &str = "fmi3DoStep";
    unsafe {
        run::<M>(c, F, |inst| {
            if event_handling_needed.is_null() || terminate_simulation.is_null() || early_return.is_null() || last_successful_time.is_null() {
                return null_argument(inst, F, "an output argument");
            }
            let r = machine::do_step(inst, current_communication_point, communication_step_size);
            // Event mode: a step that ends at the sample clock's tick asks for Event Mode. No
            // early return; a discarded step stays at its start.
            *event_handling_needed = r.is_ok() && inst.at_tick();
            *terminate_simulation = r.is_ok() && inst.terminate_requested;
            *early_return = false;
            *last_successful_time = inst.time();
            outcome(r)
        })
    }
}
