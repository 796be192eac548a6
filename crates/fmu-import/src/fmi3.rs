//! The C ABI of FMI 3.0, transcribed from the standard's fmi3PlatformTypes.h and
//! fmi3FunctionTypes.h, and the table of all its functions. Type names drop the `fmi3` prefix
//! (and the `TYPE` suffix of the function types); a table field is the function's name without
//! `fmi3` in snake case (`fmi3GetFMUState`: `get_fmu_state`).

use std::borrow::Cow;
use std::ffi::{c_char, c_int, c_void};

// fmi3PlatformTypes.h
pub type Instance = *mut c_void;
pub type InstanceEnvironment = *mut c_void;
pub type FmuState = *mut c_void;
pub type ValueReference = u32;
pub type Float32 = f32;
pub type Float64 = f64;
pub type Int8 = i8;
pub type UInt8 = u8;
pub type Int16 = i16;
pub type UInt16 = u16;
pub type Int32 = i32;
pub type UInt32 = u32;
pub type Int64 = i64;
pub type UInt64 = u64;
/// `fmi3Boolean`: C99 `bool`.
pub type Boolean = bool;
/// `fmi3String`: `const fmi3Char*`.
pub type Str = *const c_char;
pub type Byte = u8;
pub type Binary = *const Byte;
pub type Clock = bool;

/// What `fmi3GetVersion` returns.
pub const VERSION: &str = "3.0";

/// `fmi3Status`.
pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;

/// The enumerator's name (`fmi3OK`, ...), or the number of a value outside the enumeration.
pub fn status_name(status: Status) -> Cow<'static, str> {
    crate::status_name(&["fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal"], status)
}

/// `fmi3DependencyKind`.
pub type DependencyKind = c_int;
pub const INDEPENDENT: DependencyKind = 0;
pub const CONSTANT: DependencyKind = 1;
pub const FIXED: DependencyKind = 2;
pub const TUNABLE: DependencyKind = 3;
pub const DISCRETE: DependencyKind = 4;
pub const DEPENDENT: DependencyKind = 5;

/// `fmi3IntervalQualifier`.
pub type IntervalQualifier = c_int;
pub const INTERVAL_NOT_YET_KNOWN: IntervalQualifier = 0;
pub const INTERVAL_UNCHANGED: IntervalQualifier = 1;
pub const INTERVAL_CHANGED: IntervalQualifier = 2;

// Callbacks: fixed-argument, unlike FMI 2.0's logger.
/// (instanceEnvironment, status, category, message).
pub type LogMessageCallback = unsafe extern "C" fn(InstanceEnvironment, Status, Str, Str);
pub type ClockUpdateCallback = unsafe extern "C" fn(InstanceEnvironment);
/// (instanceEnvironment, intermediateUpdateTime, intermediateVariableSetRequested,
/// intermediateVariableGetAllowed, intermediateStepFinished, canReturnEarly,
/// earlyReturnRequested, earlyReturnTime).
pub type IntermediateUpdateCallback = unsafe extern "C" fn(InstanceEnvironment, Float64, Boolean, Boolean, Boolean, Boolean, *mut Boolean, *mut Float64);
pub type LockPreemptionCallback = unsafe extern "C" fn();
pub type UnlockPreemptionCallback = unsafe extern "C" fn();

// fmi3FunctionTypes.h: common functions.
pub type GetVersion = unsafe extern "C" fn() -> Str;
pub type SetDebugLogging = unsafe extern "C" fn(Instance, Boolean, usize, *const Str) -> Status;
/// (instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment,
/// logMessage).
pub type InstantiateModelExchange = unsafe extern "C" fn(Str, Str, Str, Boolean, Boolean, InstanceEnvironment, Option<LogMessageCallback>) -> Instance;
/// (instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed,
/// earlyReturnAllowed, requiredIntermediateVariables, nRequiredIntermediateVariables,
/// instanceEnvironment, logMessage, intermediateUpdate).
pub type InstantiateCoSimulation =
    unsafe extern "C" fn(Str, Str, Str, Boolean, Boolean, Boolean, Boolean, *const ValueReference, usize, InstanceEnvironment, Option<LogMessageCallback>, Option<IntermediateUpdateCallback>) -> Instance;
/// (instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment,
/// logMessage, clockUpdate, lockPreemption, unlockPreemption).
pub type InstantiateScheduledExecution =
    unsafe extern "C" fn(Str, Str, Str, Boolean, Boolean, InstanceEnvironment, Option<LogMessageCallback>, Option<ClockUpdateCallback>, Option<LockPreemptionCallback>, Option<UnlockPreemptionCallback>) -> Instance;
pub type FreeInstance = unsafe extern "C" fn(Instance);
/// (toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime).
pub type EnterInitializationMode = unsafe extern "C" fn(Instance, Boolean, Float64, Float64, Boolean, Float64) -> Status;
pub type ExitInitializationMode = unsafe extern "C" fn(Instance) -> Status;
pub type EnterEventMode = unsafe extern "C" fn(Instance) -> Status;
pub type Terminate = unsafe extern "C" fn(Instance) -> Status;
pub type Reset = unsafe extern "C" fn(Instance) -> Status;

/// `fmi3Get<T>`: (valueReferences, nValueReferences, values, nValues).
pub type Get<T> = unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut T, usize) -> Status;
/// `fmi3Set<T>`: (valueReferences, nValueReferences, values, nValues).
pub type Set<T> = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const T, usize) -> Status;
pub type GetFloat32 = Get<Float32>;
pub type GetFloat64 = Get<Float64>;
pub type GetInt8 = Get<Int8>;
pub type GetUInt8 = Get<UInt8>;
pub type GetInt16 = Get<Int16>;
pub type GetUInt16 = Get<UInt16>;
pub type GetInt32 = Get<Int32>;
pub type GetUInt32 = Get<UInt32>;
pub type GetInt64 = Get<Int64>;
pub type GetUInt64 = Get<UInt64>;
pub type GetBoolean = Get<Boolean>;
pub type GetString = Get<Str>;
/// (valueReferences, nValueReferences, valueSizes, values, nValues).
pub type GetBinary = unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut usize, *mut Binary, usize) -> Status;
/// (valueReferences, nValueReferences, values): one value per clock, no nValues.
pub type GetClock = unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut Clock) -> Status;
pub type SetFloat32 = Set<Float32>;
pub type SetFloat64 = Set<Float64>;
pub type SetInt8 = Set<Int8>;
pub type SetUInt8 = Set<UInt8>;
pub type SetInt16 = Set<Int16>;
pub type SetUInt16 = Set<UInt16>;
pub type SetInt32 = Set<Int32>;
pub type SetUInt32 = Set<UInt32>;
pub type SetInt64 = Set<Int64>;
pub type SetUInt64 = Set<UInt64>;
pub type SetBoolean = Set<Boolean>;
pub type SetString = Set<Str>;
/// (valueReferences, nValueReferences, valueSizes, values, nValues).
pub type SetBinary = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const usize, *const Binary, usize) -> Status;
pub type SetClock = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const Clock) -> Status;

/// (valueReference, nDependencies).
pub type GetNumberOfVariableDependencies = unsafe extern "C" fn(Instance, ValueReference, *mut usize) -> Status;
/// (dependent, elementIndicesOfDependent, independents, elementIndicesOfIndependents,
/// dependencyKinds, nDependencies).
pub type GetVariableDependencies = unsafe extern "C" fn(Instance, ValueReference, *mut usize, *mut ValueReference, *mut usize, *mut DependencyKind, usize) -> Status;

pub type GetFmuState = unsafe extern "C" fn(Instance, *mut FmuState) -> Status;
pub type SetFmuState = unsafe extern "C" fn(Instance, FmuState) -> Status;
pub type FreeFmuState = unsafe extern "C" fn(Instance, *mut FmuState) -> Status;
pub type SerializedFmuStateSize = unsafe extern "C" fn(Instance, FmuState, *mut usize) -> Status;
pub type SerializeFmuState = unsafe extern "C" fn(Instance, FmuState, *mut Byte, usize) -> Status;
pub type DeserializeFmuState = unsafe extern "C" fn(Instance, *const Byte, usize, *mut FmuState) -> Status;

/// (unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity).
pub type GetDirectionalDerivative =
    unsafe extern "C" fn(Instance, *const ValueReference, usize, *const ValueReference, usize, *const Float64, usize, *mut Float64, usize) -> Status;
/// (unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity).
pub type GetAdjointDerivative = GetDirectionalDerivative;

pub type EnterConfigurationMode = unsafe extern "C" fn(Instance) -> Status;
pub type ExitConfigurationMode = unsafe extern "C" fn(Instance) -> Status;
/// (valueReferences, nValueReferences, intervals, qualifiers).
pub type GetIntervalDecimal = unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut Float64, *mut IntervalQualifier) -> Status;
/// (valueReferences, nValueReferences, counters, resolutions, qualifiers).
pub type GetIntervalFraction = unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut UInt64, *mut UInt64, *mut IntervalQualifier) -> Status;
pub type GetShiftDecimal = unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut Float64) -> Status;
/// (valueReferences, nValueReferences, counters, resolutions).
pub type GetShiftFraction = unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut UInt64, *mut UInt64) -> Status;
pub type SetIntervalDecimal = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const Float64) -> Status;
/// (valueReferences, nValueReferences, counters, resolutions).
pub type SetIntervalFraction = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const UInt64, *const UInt64) -> Status;
pub type SetShiftDecimal = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const Float64) -> Status;
pub type SetShiftFraction = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const UInt64, *const UInt64) -> Status;
pub type EvaluateDiscreteStates = unsafe extern "C" fn(Instance) -> Status;
/// (discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged,
/// valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime).
pub type UpdateDiscreteStates = unsafe extern "C" fn(Instance, *mut Boolean, *mut Boolean, *mut Boolean, *mut Boolean, *mut Boolean, *mut Float64) -> Status;

// Model Exchange.
pub type EnterContinuousTimeMode = unsafe extern "C" fn(Instance) -> Status;
/// (noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation).
pub type CompletedIntegratorStep = unsafe extern "C" fn(Instance, Boolean, *mut Boolean, *mut Boolean) -> Status;
pub type SetTime = unsafe extern "C" fn(Instance, Float64) -> Status;
pub type SetContinuousStates = unsafe extern "C" fn(Instance, *const Float64, usize) -> Status;
pub type GetContinuousStateDerivatives = unsafe extern "C" fn(Instance, *mut Float64, usize) -> Status;
pub type GetEventIndicators = unsafe extern "C" fn(Instance, *mut Float64, usize) -> Status;
pub type GetContinuousStates = unsafe extern "C" fn(Instance, *mut Float64, usize) -> Status;
pub type GetNominalsOfContinuousStates = unsafe extern "C" fn(Instance, *mut Float64, usize) -> Status;
pub type GetNumberOfEventIndicators = unsafe extern "C" fn(Instance, *mut usize) -> Status;
pub type GetNumberOfContinuousStates = unsafe extern "C" fn(Instance, *mut usize) -> Status;

// Co-Simulation.
pub type EnterStepMode = unsafe extern "C" fn(Instance) -> Status;
/// (valueReferences, nValueReferences, orders, values, nValues).
pub type GetOutputDerivatives = unsafe extern "C" fn(Instance, *const ValueReference, usize, *const Int32, *mut Float64, usize) -> Status;
/// (currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint,
/// eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime).
pub type DoStep = unsafe extern "C" fn(Instance, Float64, Float64, Boolean, *mut Boolean, *mut Boolean, *mut Boolean, *mut Float64) -> Status;

// Scheduled Execution.
/// (clockReference, activationTime).
pub type ActivateModelPartition = unsafe extern "C" fn(Instance, ValueReference, Float64) -> Status;

crate::functions! {
    /// Every function of FMI 3.0 (fmi3Functions.h), in the header's order.
    pub struct Functions {
        get_version: GetVersion = "fmi3GetVersion",
        set_debug_logging: SetDebugLogging = "fmi3SetDebugLogging",
        instantiate_model_exchange: InstantiateModelExchange = "fmi3InstantiateModelExchange",
        instantiate_co_simulation: InstantiateCoSimulation = "fmi3InstantiateCoSimulation",
        instantiate_scheduled_execution: InstantiateScheduledExecution = "fmi3InstantiateScheduledExecution",
        free_instance: FreeInstance = "fmi3FreeInstance",
        enter_initialization_mode: EnterInitializationMode = "fmi3EnterInitializationMode",
        exit_initialization_mode: ExitInitializationMode = "fmi3ExitInitializationMode",
        enter_event_mode: EnterEventMode = "fmi3EnterEventMode",
        terminate: Terminate = "fmi3Terminate",
        reset: Reset = "fmi3Reset",
        get_float32: GetFloat32 = "fmi3GetFloat32",
        get_float64: GetFloat64 = "fmi3GetFloat64",
        get_int8: GetInt8 = "fmi3GetInt8",
        get_uint8: GetUInt8 = "fmi3GetUInt8",
        get_int16: GetInt16 = "fmi3GetInt16",
        get_uint16: GetUInt16 = "fmi3GetUInt16",
        get_int32: GetInt32 = "fmi3GetInt32",
        get_uint32: GetUInt32 = "fmi3GetUInt32",
        get_int64: GetInt64 = "fmi3GetInt64",
        get_uint64: GetUInt64 = "fmi3GetUInt64",
        get_boolean: GetBoolean = "fmi3GetBoolean",
        get_string: GetString = "fmi3GetString",
        get_binary: GetBinary = "fmi3GetBinary",
        get_clock: GetClock = "fmi3GetClock",
        set_float32: SetFloat32 = "fmi3SetFloat32",
        set_float64: SetFloat64 = "fmi3SetFloat64",
        set_int8: SetInt8 = "fmi3SetInt8",
        set_uint8: SetUInt8 = "fmi3SetUInt8",
        set_int16: SetInt16 = "fmi3SetInt16",
        set_uint16: SetUInt16 = "fmi3SetUInt16",
        set_int32: SetInt32 = "fmi3SetInt32",
        set_uint32: SetUInt32 = "fmi3SetUInt32",
        set_int64: SetInt64 = "fmi3SetInt64",
        set_uint64: SetUInt64 = "fmi3SetUInt64",
        set_boolean: SetBoolean = "fmi3SetBoolean",
        set_string: SetString = "fmi3SetString",
        set_binary: SetBinary = "fmi3SetBinary",
        set_clock: SetClock = "fmi3SetClock",
        get_number_of_variable_dependencies: GetNumberOfVariableDependencies = "fmi3GetNumberOfVariableDependencies",
        get_variable_dependencies: GetVariableDependencies = "fmi3GetVariableDependencies",
        get_fmu_state: GetFmuState = "fmi3GetFMUState",
        set_fmu_state: SetFmuState = "fmi3SetFMUState",
        free_fmu_state: FreeFmuState = "fmi3FreeFMUState",
        serialized_fmu_state_size: SerializedFmuStateSize = "fmi3SerializedFMUStateSize",
        serialize_fmu_state: SerializeFmuState = "fmi3SerializeFMUState",
        deserialize_fmu_state: DeserializeFmuState = "fmi3DeserializeFMUState",
        get_directional_derivative: GetDirectionalDerivative = "fmi3GetDirectionalDerivative",
        get_adjoint_derivative: GetAdjointDerivative = "fmi3GetAdjointDerivative",
        enter_configuration_mode: EnterConfigurationMode = "fmi3EnterConfigurationMode",
        exit_configuration_mode: ExitConfigurationMode = "fmi3ExitConfigurationMode",
        get_interval_decimal: GetIntervalDecimal = "fmi3GetIntervalDecimal",
        get_interval_fraction: GetIntervalFraction = "fmi3GetIntervalFraction",
        get_shift_decimal: GetShiftDecimal = "fmi3GetShiftDecimal",
        get_shift_fraction: GetShiftFraction = "fmi3GetShiftFraction",
        set_interval_decimal: SetIntervalDecimal = "fmi3SetIntervalDecimal",
        set_interval_fraction: SetIntervalFraction = "fmi3SetIntervalFraction",
        set_shift_decimal: SetShiftDecimal = "fmi3SetShiftDecimal",
        set_shift_fraction: SetShiftFraction = "fmi3SetShiftFraction",
        evaluate_discrete_states: EvaluateDiscreteStates = "fmi3EvaluateDiscreteStates",
        update_discrete_states: UpdateDiscreteStates = "fmi3UpdateDiscreteStates",
        enter_continuous_time_mode: EnterContinuousTimeMode = "fmi3EnterContinuousTimeMode",
        completed_integrator_step: CompletedIntegratorStep = "fmi3CompletedIntegratorStep",
        set_time: SetTime = "fmi3SetTime",
        set_continuous_states: SetContinuousStates = "fmi3SetContinuousStates",
        get_continuous_state_derivatives: GetContinuousStateDerivatives = "fmi3GetContinuousStateDerivatives",
        get_event_indicators: GetEventIndicators = "fmi3GetEventIndicators",
        get_continuous_states: GetContinuousStates = "fmi3GetContinuousStates",
        get_nominals_of_continuous_states: GetNominalsOfContinuousStates = "fmi3GetNominalsOfContinuousStates",
        get_number_of_event_indicators: GetNumberOfEventIndicators = "fmi3GetNumberOfEventIndicators",
        get_number_of_continuous_states: GetNumberOfContinuousStates = "fmi3GetNumberOfContinuousStates",
        enter_step_mode: EnterStepMode = "fmi3EnterStepMode",
        get_output_derivatives: GetOutputDerivatives = "fmi3GetOutputDerivatives",
        do_step: DoStep = "fmi3DoStep",
        activate_model_partition: ActivateModelPartition = "fmi3ActivateModelPartition",
    }
}

/// The names of [`Functions`], in the header's order.
pub const FUNCTIONS: &[&str] = Functions::SYMBOLS;
