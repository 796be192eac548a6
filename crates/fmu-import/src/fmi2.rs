//! The C ABI of FMI 2.0, transcribed from the standard's fmi2TypesPlatform.h and
//! fmi2FunctionTypes.h (types platform "default"), and the table of all its functions. Type
//! names drop the `fmi2` prefix (and the `TYPE` suffix of the function types); a table field is
//! the function's name without `fmi2` in snake case (`fmi2DeSerializeFMUstate`:
//! `deserialize_fmu_state`).

use std::borrow::Cow;
use std::ffi::{c_char, c_int, c_void};

// fmi2TypesPlatform.h
pub type Component = *mut c_void;
pub type ComponentEnvironment = *mut c_void;
pub type FmuState = *mut c_void;
pub type ValueReference = u32;
pub type Real = f64;
pub type Integer = c_int;
pub type Boolean = c_int;
/// `fmi2String`: `const fmi2Char*`.
pub type Str = *const c_char;
pub type Byte = c_char;

pub const TRUE: Boolean = 1;
pub const FALSE: Boolean = 0;

/// The types platform an FMU built with these types reports (`fmi2GetTypesPlatform`).
pub const TYPES_PLATFORM: &str = "default";
/// What `fmi2GetVersion` returns.
pub const VERSION: &str = "2.0";

/// `fmi2Status`.
pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;
pub const PENDING: Status = 5;

/// The enumerator's name (`fmi2OK`, ...), or the number of a value outside the enumeration.
pub fn status_name(status: Status) -> Cow<'static, str> {
    crate::status_name(&["fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"], status)
}

/// `fmi2Type`.
pub type Type = c_int;
pub const MODEL_EXCHANGE: Type = 0;
pub const CO_SIMULATION: Type = 1;

/// `fmi2StatusKind`.
pub type StatusKind = c_int;
pub const DO_STEP_STATUS: StatusKind = 0;
pub const PENDING_STATUS: StatusKind = 1;
pub const LAST_SUCCESSFUL_TIME: StatusKind = 2;
pub const TERMINATED: StatusKind = 3;

/// `fmi2CallbackLogger`: C-variadic, printf-like.
pub type CallbackLogger = unsafe extern "C" fn(ComponentEnvironment, Str, Status, Str, Str, ...);
pub type CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type StepFinished = unsafe extern "C" fn(ComponentEnvironment, Status);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CallbackFunctions {
    pub logger: Option<CallbackLogger>,
    pub allocate_memory: Option<CallbackAllocateMemory>,
    pub free_memory: Option<CallbackFreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: ComponentEnvironment,
}

// SAFETY: plain data the FMU only reads; the environment pointer is never dereferenced here.
unsafe impl Sync for CallbackFunctions {}

/// No logger, no memory functions, no environment: messages are dropped, so that no call
/// formats or prints anything (the bench's measured path).
pub static NO_CALLBACKS: CallbackFunctions =
    CallbackFunctions { logger: None, allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() };

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: Boolean,
    pub terminate_simulation: Boolean,
    pub nominals_of_continuous_states_changed: Boolean,
    pub values_of_continuous_states_changed: Boolean,
    pub next_event_time_defined: Boolean,
    pub next_event_time: Real,
}

/// A logger that reads the one argument after the format, see [`logger`].
pub type FixedLogger = unsafe extern "C" fn(ComponentEnvironment, Str, Status, Str, Str, Str);

/// `f` as an `fmi2CallbackLogger`. Stable Rust cannot define a C-variadic function, so a logger
/// is written with the single argument an FMU passes after the format "%s" spelled out. A
/// variadic call with pointer and int arguments puts them where the fixed call expects them: on
/// x86-64 System V in the same registers (the 6th in r9; the %al the caller sets is ignored by
/// a non-variadic callee), on Win64 the first four in rcx/rdx/r8/r9 and the 5th and 6th in the
/// same stack slots above the shadow space, for variadic and fixed calls alike; on AArch64 Linux
/// (AAPCS64, not Apple's variant, which puts variadic arguments on the stack) in x0..x5 for both.
/// A logger must not read the 6th argument unless the format is "%s".
#[cfg(any(target_arch = "x86_64", all(target_arch = "aarch64", target_os = "linux")))]
pub fn logger(f: FixedLogger) -> CallbackLogger {
    // SAFETY: see above; both are C functions of the same first five arguments.
    unsafe { std::mem::transmute::<FixedLogger, CallbackLogger>(f) }
}

// fmi2FunctionTypes.h: common functions.
pub type GetTypesPlatform = unsafe extern "C" fn() -> Str;
pub type GetVersion = unsafe extern "C" fn() -> Str;
pub type SetDebugLogging = unsafe extern "C" fn(Component, Boolean, usize, *const Str) -> Status;
pub type Instantiate = unsafe extern "C" fn(Str, Type, Str, Str, *const CallbackFunctions, Boolean, Boolean) -> Component;
pub type FreeInstance = unsafe extern "C" fn(Component);
pub type SetupExperiment = unsafe extern "C" fn(Component, Boolean, Real, Real, Boolean, Real) -> Status;
pub type EnterInitializationMode = unsafe extern "C" fn(Component) -> Status;
pub type ExitInitializationMode = unsafe extern "C" fn(Component) -> Status;
pub type Terminate = unsafe extern "C" fn(Component) -> Status;
pub type Reset = unsafe extern "C" fn(Component) -> Status;
pub type GetReal = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Real) -> Status;
pub type GetInteger = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Integer) -> Status;
pub type GetBoolean = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Boolean) -> Status;
pub type GetString = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Str) -> Status;
pub type SetReal = unsafe extern "C" fn(Component, *const ValueReference, usize, *const Real) -> Status;
pub type SetInteger = unsafe extern "C" fn(Component, *const ValueReference, usize, *const Integer) -> Status;
pub type SetBoolean = unsafe extern "C" fn(Component, *const ValueReference, usize, *const Boolean) -> Status;
pub type SetString = unsafe extern "C" fn(Component, *const ValueReference, usize, *const Str) -> Status;
pub type GetFmuState = unsafe extern "C" fn(Component, *mut FmuState) -> Status;
pub type SetFmuState = unsafe extern "C" fn(Component, FmuState) -> Status;
pub type FreeFmuState = unsafe extern "C" fn(Component, *mut FmuState) -> Status;
pub type SerializedFmuStateSize = unsafe extern "C" fn(Component, FmuState, *mut usize) -> Status;
pub type SerializeFmuState = unsafe extern "C" fn(Component, FmuState, *mut Byte, usize) -> Status;
pub type DeserializeFmuState = unsafe extern "C" fn(Component, *const Byte, usize, *mut FmuState) -> Status;
/// (unknowns, nUnknown, knowns, nKnown, dvKnown, dvUnknown).
pub type GetDirectionalDerivative = unsafe extern "C" fn(Component, *const ValueReference, usize, *const ValueReference, usize, *const Real, *mut Real) -> Status;

// Model Exchange.
pub type EnterEventMode = unsafe extern "C" fn(Component) -> Status;
pub type NewDiscreteStates = unsafe extern "C" fn(Component, *mut EventInfo) -> Status;
pub type EnterContinuousTimeMode = unsafe extern "C" fn(Component) -> Status;
/// (noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation).
pub type CompletedIntegratorStep = unsafe extern "C" fn(Component, Boolean, *mut Boolean, *mut Boolean) -> Status;
pub type SetTime = unsafe extern "C" fn(Component, Real) -> Status;
pub type SetContinuousStates = unsafe extern "C" fn(Component, *const Real, usize) -> Status;
pub type GetDerivatives = unsafe extern "C" fn(Component, *mut Real, usize) -> Status;
pub type GetEventIndicators = unsafe extern "C" fn(Component, *mut Real, usize) -> Status;
pub type GetContinuousStates = unsafe extern "C" fn(Component, *mut Real, usize) -> Status;
pub type GetNominalsOfContinuousStates = unsafe extern "C" fn(Component, *mut Real, usize) -> Status;

// Co-Simulation.
pub type SetRealInputDerivatives = unsafe extern "C" fn(Component, *const ValueReference, usize, *const Integer, *const Real) -> Status;
pub type GetRealOutputDerivatives = unsafe extern "C" fn(Component, *const ValueReference, usize, *const Integer, *mut Real) -> Status;
/// (currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint).
pub type DoStep = unsafe extern "C" fn(Component, Real, Real, Boolean) -> Status;
pub type CancelStep = unsafe extern "C" fn(Component) -> Status;
pub type GetStatus = unsafe extern "C" fn(Component, StatusKind, *mut Status) -> Status;
pub type GetRealStatus = unsafe extern "C" fn(Component, StatusKind, *mut Real) -> Status;
pub type GetIntegerStatus = unsafe extern "C" fn(Component, StatusKind, *mut Integer) -> Status;
pub type GetBooleanStatus = unsafe extern "C" fn(Component, StatusKind, *mut Boolean) -> Status;
pub type GetStringStatus = unsafe extern "C" fn(Component, StatusKind, *mut Str) -> Status;

crate::functions! {
    /// Every function of FMI 2.0 (fmi2Functions.h), common, Model Exchange and Co-Simulation,
    /// in the header's order.
    pub struct Functions {
        get_types_platform: GetTypesPlatform = "fmi2GetTypesPlatform",
        get_version: GetVersion = "fmi2GetVersion",
        set_debug_logging: SetDebugLogging = "fmi2SetDebugLogging",
        instantiate: Instantiate = "fmi2Instantiate",
        free_instance: FreeInstance = "fmi2FreeInstance",
        setup_experiment: SetupExperiment = "fmi2SetupExperiment",
        enter_initialization_mode: EnterInitializationMode = "fmi2EnterInitializationMode",
        exit_initialization_mode: ExitInitializationMode = "fmi2ExitInitializationMode",
        terminate: Terminate = "fmi2Terminate",
        reset: Reset = "fmi2Reset",
        get_real: GetReal = "fmi2GetReal",
        get_integer: GetInteger = "fmi2GetInteger",
        get_boolean: GetBoolean = "fmi2GetBoolean",
        get_string: GetString = "fmi2GetString",
        set_real: SetReal = "fmi2SetReal",
        set_integer: SetInteger = "fmi2SetInteger",
        set_boolean: SetBoolean = "fmi2SetBoolean",
        set_string: SetString = "fmi2SetString",
        get_fmu_state: GetFmuState = "fmi2GetFMUstate",
        set_fmu_state: SetFmuState = "fmi2SetFMUstate",
        free_fmu_state: FreeFmuState = "fmi2FreeFMUstate",
        serialized_fmu_state_size: SerializedFmuStateSize = "fmi2SerializedFMUstateSize",
        serialize_fmu_state: SerializeFmuState = "fmi2SerializeFMUstate",
        deserialize_fmu_state: DeserializeFmuState = "fmi2DeSerializeFMUstate",
        get_directional_derivative: GetDirectionalDerivative = "fmi2GetDirectionalDerivative",
        enter_event_mode: EnterEventMode = "fmi2EnterEventMode",
        new_discrete_states: NewDiscreteStates = "fmi2NewDiscreteStates",
        enter_continuous_time_mode: EnterContinuousTimeMode = "fmi2EnterContinuousTimeMode",
        completed_integrator_step: CompletedIntegratorStep = "fmi2CompletedIntegratorStep",
        set_time: SetTime = "fmi2SetTime",
        set_continuous_states: SetContinuousStates = "fmi2SetContinuousStates",
        get_derivatives: GetDerivatives = "fmi2GetDerivatives",
        get_event_indicators: GetEventIndicators = "fmi2GetEventIndicators",
        get_continuous_states: GetContinuousStates = "fmi2GetContinuousStates",
        get_nominals_of_continuous_states: GetNominalsOfContinuousStates = "fmi2GetNominalsOfContinuousStates",
        set_real_input_derivatives: SetRealInputDerivatives = "fmi2SetRealInputDerivatives",
        get_real_output_derivatives: GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives",
        do_step: DoStep = "fmi2DoStep",
        cancel_step: CancelStep = "fmi2CancelStep",
        get_status: GetStatus = "fmi2GetStatus",
        get_real_status: GetRealStatus = "fmi2GetRealStatus",
        get_integer_status: GetIntegerStatus = "fmi2GetIntegerStatus",
        get_boolean_status: GetBooleanStatus = "fmi2GetBooleanStatus",
        get_string_status: GetStringStatus = "fmi2GetStringStatus",
    }
}

/// The names of [`Functions`], in the header's order.
pub const FUNCTIONS: &[&str] = Functions::SYMBOLS;
