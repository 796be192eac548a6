//! The FMI 2.0 functions of `export_fmus!`: each `extern "C"` function a library exports, as
//! a signature that the macro expands into the function, which reads the handle's tag and calls
//! `fmi2::ffi`'s function of the same name for that model. The signatures are the standard's
//! (fmi2FunctionTypes.h); the compiler checks them against `fmi2::ffi`.

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_exports {
    ($models:tt) => {
        const _: () = {
            use $crate::fmi2::ffi::{self as f, abi as t};
            const MODELS: &[$crate::skin::Entry] = $crate::__entries!($models);

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const t::c_char {
                f::fmi2GetTypesPlatform()
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const t::c_char {
                f::fmi2GetVersion()
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(instance_name: *const t::c_char, fmu_type: t::c_int, fmu_guid: *const t::c_char, resource_location: *const t::c_char, functions: *const t::CallbackFunctions, visible: t::Boolean, logging_on: t::Boolean) -> t::Component {
                unsafe { f::fmi2Instantiate(MODELS, instance_name, fmu_type, fmu_guid, resource_location, functions, visible, logging_on) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: t::Component) {
                $crate::__dispatch!(c, $models, __Model => unsafe { f::fmi2FreeInstance::<__Model>(c) }, ())
            }

            $crate::__exports! { f, $models;
            fmi2SetDebugLogging(c: t::Component, on: t::Boolean, n: usize, categories: *const *const t::c_char);
            fmi2SetupExperiment(c: t::Component, tolerance_defined: t::Boolean, tolerance: t::Real, start: t::Real, stop_defined: t::Boolean, stop: t::Real);
            fmi2EnterInitializationMode(c: t::Component);
            fmi2ExitInitializationMode(c: t::Component);
            fmi2Terminate(c: t::Component);
            fmi2Reset(c: t::Component);
            fmi2GetReal(c: t::Component, vr: *const t::ValueReference, n: usize, value: *mut t::Real);
            fmi2GetBoolean(c: t::Component, vr: *const t::ValueReference, n: usize, value: *mut t::Boolean);
            fmi2SetReal(c: t::Component, vr: *const t::ValueReference, n: usize, value: *const t::Real);
            fmi2SetBoolean(c: t::Component, vr: *const t::ValueReference, n: usize, value: *const t::Boolean);
            fmi2GetInteger(c: t::Component, vr: *const t::ValueReference, n: usize, value: *mut t::Integer);
            fmi2GetString(c: t::Component, vr: *const t::ValueReference, n: usize, value: *mut *const t::c_char);
            fmi2SetInteger(c: t::Component, vr: *const t::ValueReference, n: usize, value: *const t::Integer);
            fmi2SetString(c: t::Component, vr: *const t::ValueReference, n: usize, value: *const *const t::c_char);
            fmi2GetFMUstate(c: t::Component, state: *mut t::FmuState);
            fmi2SetFMUstate(c: t::Component, state: t::FmuState);
            fmi2FreeFMUstate(c: t::Component, state: *mut t::FmuState);
            fmi2SerializedFMUstateSize(c: t::Component, state: t::FmuState, size: *mut usize);
            fmi2SerializeFMUstate(c: t::Component, state: t::FmuState, bytes: *mut t::c_char, size: usize);
            fmi2DeSerializeFMUstate(c: t::Component, bytes: *const t::c_char, size: usize, state: *mut t::FmuState);
            fmi2GetDirectionalDerivative(c: t::Component, unknown: *const t::ValueReference, nu: usize, known: *const t::ValueReference, nk: usize, dv_known: *const t::Real, dv_unknown: *mut t::Real);
            fmi2SetRealInputDerivatives(c: t::Component, vr: *const t::ValueReference, n: usize, order: *const t::Integer, value: *const t::Real);
            fmi2GetRealOutputDerivatives(c: t::Component, vr: *const t::ValueReference, n: usize, order: *const t::Integer, value: *mut t::Real);
            fmi2DoStep(c: t::Component, t: t::Real, h: t::Real, no_set_prior: t::Boolean);
            fmi2CancelStep(c: t::Component);
            fmi2GetStatus(c: t::Component, kind: t::c_int, value: *mut t::c_int);
            fmi2GetRealStatus(c: t::Component, kind: t::c_int, value: *mut t::Real);
            fmi2GetIntegerStatus(c: t::Component, kind: t::c_int, value: *mut t::Integer);
            fmi2GetBooleanStatus(c: t::Component, kind: t::c_int, value: *mut t::Boolean);
            fmi2GetStringStatus(c: t::Component, kind: t::c_int, value: *mut *const t::c_char);
            fmi2EnterEventMode(c: t::Component);
            fmi2NewDiscreteStates(c: t::Component, info: *mut t::EventInfo);
            fmi2EnterContinuousTimeMode(c: t::Component);
            fmi2CompletedIntegratorStep(c: t::Component, no_set_prior: t::Boolean, enter_event_mode: *mut t::Boolean, terminate: *mut t::Boolean);
            fmi2SetTime(c: t::Component, time: t::Real);
            fmi2SetContinuousStates(c: t::Component, x: *const t::Real, nx: usize);
            fmi2GetDerivatives(c: t::Component, dx: *mut t::Real, nx: usize);
            fmi2GetEventIndicators(c: t::Component, z: *mut t::Real, ni: usize);
            fmi2GetContinuousStates(c: t::Component, x: *mut t::Real, nx: usize);
            fmi2GetNominalsOfContinuousStates(c: t::Component, x: *mut t::Real, nx: usize);
            }
        };
    };
}
