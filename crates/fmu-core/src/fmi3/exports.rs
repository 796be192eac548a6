//! The FMI 3.0 functions of `export_fmus!`, as `fmi2::exports` has those of FMI 2.0: the
//! signatures of fmi3FunctionTypes.h, checked by the compiler against `fmi3::ffi`.

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_exports {
    ($models:tt) => {
        const _: () = {
            use $crate::fmi3::ffi::{self as f, abi as t};
            const MODELS: &[$crate::skin::Entry] = $crate::__entries!($models);

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const t::c_char {
                f::fmi3GetVersion()
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(instance_name: *const t::c_char, instantiation_token: *const t::c_char, resource_path: *const t::c_char, visible: bool, logging_on: bool, instance_environment: t::InstanceEnvironment, log_message: Option<t::LogMessageFn>) -> t::Component {
                unsafe { f::fmi3InstantiateModelExchange(MODELS, instance_name, instantiation_token, resource_path, visible, logging_on, instance_environment, log_message) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(instance_name: *const t::c_char, instantiation_token: *const t::c_char, resource_path: *const t::c_char, visible: bool, logging_on: bool, event_mode_used: bool, early_return_allowed: bool, required_intermediate_variables: *const t::ValueReference, n_required_intermediate_variables: usize, instance_environment: t::InstanceEnvironment, log_message: Option<t::LogMessageFn>, intermediate_update: Option<t::IntermediateUpdateFn>) -> t::Component {
                unsafe { f::fmi3InstantiateCoSimulation(MODELS, instance_name, instantiation_token, resource_path, visible, logging_on, event_mode_used, early_return_allowed, required_intermediate_variables, n_required_intermediate_variables, instance_environment, log_message, intermediate_update) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(instance_name: *const t::c_char, instantiation_token: *const t::c_char, resource_path: *const t::c_char, visible: bool, logging_on: bool, instance_environment: t::InstanceEnvironment, log_message: Option<t::LogMessageFn>, clock_update: Option<t::ClockUpdateFn>, lock_preemption: Option<t::PreemptionFn>, unlock_preemption: Option<t::PreemptionFn>) -> t::Component {
                unsafe { f::fmi3InstantiateScheduledExecution(instance_name, instantiation_token, resource_path, visible, logging_on, instance_environment, log_message, clock_update, lock_preemption, unlock_preemption) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: t::Component) {
                $crate::__dispatch!(c, $models, __Model => unsafe { f::fmi3FreeInstance::<__Model>(c) }, ())
            }

            $crate::__exports! { f, $models;
            fmi3SetDebugLogging(c: t::Component, logging_on: bool, n: usize, categories: *const *const t::c_char);
            fmi3EnterInitializationMode(c: t::Component, tolerance_defined: bool, tolerance: f64, start_time: f64, stop_time_defined: bool, stop_time: f64);
            fmi3ExitInitializationMode(c: t::Component);
            fmi3EnterEventMode(c: t::Component);
            fmi3Terminate(c: t::Component);
            fmi3Reset(c: t::Component);
            fmi3GetFloat64(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut f64, n_values: usize);
            fmi3SetFloat64(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const f64, n_values: usize);
            fmi3GetBoolean(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut bool, n_values: usize);
            fmi3SetBoolean(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const u8, n_values: usize);
            fmi3GetInt32(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut i32, n_values: usize);
            fmi3SetInt32(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const i32, n_values: usize);
            fmi3GetBinary(c: t::Component, vr: *const t::ValueReference, n: usize, value_sizes: *mut usize, values: *mut *const u8, n_values: usize);
            fmi3GetFloat32(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut f32, n_values: usize);
            fmi3GetInt16(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut i16, n_values: usize);
            fmi3GetInt64(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut i64, n_values: usize);
            fmi3GetInt8(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut i8, n_values: usize);
            fmi3GetString(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut *const t::c_char, n_values: usize);
            fmi3GetUInt16(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut u16, n_values: usize);
            fmi3GetUInt32(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut u32, n_values: usize);
            fmi3GetUInt64(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut u64, n_values: usize);
            fmi3GetUInt8(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut u8, n_values: usize);
            fmi3SetBinary(c: t::Component, vr: *const t::ValueReference, n: usize, value_sizes: *const usize, values: *const *const u8, n_values: usize);
            fmi3SetFloat32(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const f32, n_values: usize);
            fmi3SetInt16(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const i16, n_values: usize);
            fmi3SetInt64(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const i64, n_values: usize);
            fmi3SetInt8(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const i8, n_values: usize);
            fmi3SetString(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const *const t::c_char, n_values: usize);
            fmi3SetUInt16(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const u16, n_values: usize);
            fmi3SetUInt32(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const u32, n_values: usize);
            fmi3SetUInt64(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const u64, n_values: usize);
            fmi3SetUInt8(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const u8, n_values: usize);
            fmi3GetClock(c: t::Component, vr: *const t::ValueReference, n: usize, values: *mut bool);
            fmi3SetClock(c: t::Component, vr: *const t::ValueReference, n: usize, values: *const u8);
            fmi3GetIntervalDecimal(c: t::Component, vr: *const t::ValueReference, n: usize, intervals: *mut f64, qualifiers: *mut t::c_int);
            fmi3GetIntervalFraction(c: t::Component, vr: *const t::ValueReference, n: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut t::c_int);
            fmi3GetShiftDecimal(c: t::Component, vr: *const t::ValueReference, n: usize, shifts: *mut f64);
            fmi3GetShiftFraction(c: t::Component, vr: *const t::ValueReference, n: usize, counters: *mut u64, resolutions: *mut u64);
            fmi3SetIntervalDecimal(c: t::Component, vr: *const t::ValueReference, n: usize, intervals: *const f64);
            fmi3SetIntervalFraction(c: t::Component, vr: *const t::ValueReference, n: usize, counters: *const u64, resolutions: *const u64);
            fmi3SetShiftDecimal(c: t::Component, vr: *const t::ValueReference, n: usize, shifts: *const f64);
            fmi3SetShiftFraction(c: t::Component, vr: *const t::ValueReference, n: usize, counters: *const u64, resolutions: *const u64);
            fmi3EvaluateDiscreteStates(c: t::Component);
            fmi3ActivateModelPartition(c: t::Component, clock_reference: t::ValueReference, activation_time: f64);
            fmi3EnterConfigurationMode(c: t::Component);
            fmi3ExitConfigurationMode(c: t::Component);
            fmi3GetNumberOfVariableDependencies(c: t::Component, vr: t::ValueReference, n_dependencies: *mut usize);
            fmi3GetVariableDependencies(c: t::Component, dependent: t::ValueReference, element_indices_of_dependent: *mut usize, independents: *mut t::ValueReference, element_indices_of_independents: *mut usize, dependency_kinds: *mut t::c_int, n_dependencies: usize);
            fmi3GetFMUState(c: t::Component, state: *mut t::FmuState);
            fmi3SetFMUState(c: t::Component, state: t::FmuState);
            fmi3FreeFMUState(c: t::Component, state: *mut t::FmuState);
            fmi3SerializedFMUStateSize(c: t::Component, state: t::FmuState, size: *mut usize);
            fmi3SerializeFMUState(c: t::Component, state: t::FmuState, serialized_state: *mut u8, size: usize);
            fmi3DeserializeFMUState(c: t::Component, serialized_state: *const u8, size: usize, state: *mut t::FmuState);
            fmi3GetDirectionalDerivative(c: t::Component, unknowns: *const t::ValueReference, n_unknowns: usize, knowns: *const t::ValueReference, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize);
            fmi3GetAdjointDerivative(c: t::Component, unknowns: *const t::ValueReference, n_unknowns: usize, knowns: *const t::ValueReference, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize);
            fmi3UpdateDiscreteStates(c: t::Component, discrete_states_need_update: *mut bool, terminate_simulation: *mut bool, nominals_of_continuous_states_changed: *mut bool, values_of_continuous_states_changed: *mut bool, next_event_time_defined: *mut bool, next_event_time: *mut f64);
            fmi3EnterContinuousTimeMode(c: t::Component);
            fmi3CompletedIntegratorStep(c: t::Component, no_set_fmu_state_prior: bool, enter_event_mode: *mut bool, terminate_simulation: *mut bool);
            fmi3SetTime(c: t::Component, time: f64);
            fmi3SetContinuousStates(c: t::Component, x: *const f64, nx: usize);
            fmi3GetContinuousStateDerivatives(c: t::Component, derivatives: *mut f64, nx: usize);
            fmi3GetEventIndicators(c: t::Component, event_indicators: *mut f64, ni: usize);
            fmi3GetContinuousStates(c: t::Component, x: *mut f64, nx: usize);
            fmi3GetNominalsOfContinuousStates(c: t::Component, nominals: *mut f64, nx: usize);
            fmi3GetNumberOfEventIndicators(c: t::Component, n_event_indicators: *mut usize);
            fmi3GetNumberOfContinuousStates(c: t::Component, n_continuous_states: *mut usize);
            fmi3EnterStepMode(c: t::Component);
            fmi3GetOutputDerivatives(c: t::Component, vr: *const t::ValueReference, n: usize, orders: *const i32, values: *mut f64, n_values: usize);
            fmi3DoStep(c: t::Component, current_communication_point: f64, communication_step_size: f64, no_set_fmu_state_prior: bool, event_handling_needed: *mut bool, terminate_simulation: *mut bool, early_return: *mut bool, last_successful_time: *mut f64);
            }
        };
    };
}
