//! The FMI 3.0 side of the test importer: the functions of fmi3Functions.h, a recording
//! logger of the FMI 3.0 signature (fixed, not variadic), and typed access to the functions the
//! tests call, from the same library the FMI 2.0 tests load.

use super::{Component, LOG, Library, OK};
use std::ffi::{CStr, CString, c_char, c_int, c_void};

/// Every function of fmi3Functions.h (FMI 3.0), in the header's order.
pub const FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution", "fmi3FreeInstance", "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode", "fmi3EnterEventMode", "fmi3Terminate", "fmi3Reset", "fmi3GetFloat32",
    "fmi3GetFloat64", "fmi3GetInt8", "fmi3GetUInt8", "fmi3GetInt16", "fmi3GetUInt16", "fmi3GetInt32",
    "fmi3GetUInt32", "fmi3GetInt64", "fmi3GetUInt64", "fmi3GetBoolean", "fmi3GetString", "fmi3GetBinary",
    "fmi3GetClock", "fmi3SetFloat32", "fmi3SetFloat64", "fmi3SetInt8", "fmi3SetUInt8", "fmi3SetInt16",
    "fmi3SetUInt16", "fmi3SetInt32", "fmi3SetUInt32", "fmi3SetInt64", "fmi3SetUInt64", "fmi3SetBoolean",
    "fmi3SetString", "fmi3SetBinary", "fmi3SetClock", "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies", "fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize", "fmi3SerializeFMUState", "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative", "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode", "fmi3GetIntervalDecimal", "fmi3GetIntervalFraction", "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction", "fmi3SetIntervalDecimal", "fmi3SetIntervalFraction", "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction", "fmi3EvaluateDiscreteStates", "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode", "fmi3CompletedIntegratorStep", "fmi3SetTime", "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators", "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates", "fmi3GetNumberOfEventIndicators", "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode", "fmi3GetOutputDerivatives", "fmi3DoStep", "fmi3ActivateModelPartition",
];

pub type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// `fmi3LogMessageCallback` recording into `LOG` like the FMI 2.0 logger (environment, status,
/// category, text).
pub unsafe extern "C" fn record_log_message(env: *mut c_void, status: c_int, category: *const c_char, message: *const c_char) {
    assert!(!category.is_null() && !message.is_null());
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    let cat = unsafe { CStr::from_ptr(category) }.to_string_lossy().into_owned();
    LOG.lock().unwrap().push((env as usize, status, cat, text));
}

type Vr = *const u32;

/// Typed access to the FMI 3.0 functions the loops and checks call.
pub struct Fmi3 {
    pub lib: Library,
    pub instantiate_me: unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Option<LogMessage>) -> Component,
    pub instantiate_cs: unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, bool, bool, Vr, usize, *mut c_void, Option<LogMessage>, *const c_void) -> Component,
    pub free: unsafe extern "C" fn(Component),
    pub enter_init: unsafe extern "C" fn(Component, bool, f64, f64, bool, f64) -> c_int,
    pub exit_init: unsafe extern "C" fn(Component) -> c_int,
    pub enter_event_mode: unsafe extern "C" fn(Component) -> c_int,
    pub terminate: unsafe extern "C" fn(Component) -> c_int,
    pub get_float64: unsafe extern "C" fn(Component, Vr, usize, *mut f64, usize) -> c_int,
    pub set_float64: unsafe extern "C" fn(Component, Vr, usize, *const f64, usize) -> c_int,
    pub do_step: unsafe extern "C" fn(Component, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int,
    pub set_clock: unsafe extern "C" fn(Component, Vr, usize, *const bool) -> c_int,
    pub get_interval: unsafe extern "C" fn(Component, Vr, usize, *mut f64, *mut c_int) -> c_int,
    pub update_discrete_states: unsafe extern "C" fn(Component, *mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int,
    pub enter_continuous_time_mode: unsafe extern "C" fn(Component) -> c_int,
    pub set_time: unsafe extern "C" fn(Component, f64) -> c_int,
    pub set_states: unsafe extern "C" fn(Component, *const f64, usize) -> c_int,
    pub get_states: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    pub get_derivatives: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    pub completed_integrator_step: unsafe extern "C" fn(Component, bool, *mut bool, *mut bool) -> c_int,
    pub directional: unsafe extern "C" fn(Component, Vr, usize, Vr, usize, *const f64, usize, *mut f64, usize) -> c_int,
    pub adjoint: unsafe extern "C" fn(Component, Vr, usize, Vr, usize, *const f64, usize, *mut f64, usize) -> c_int,
    pub get_state: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int,
    pub set_state: unsafe extern "C" fn(Component, *mut c_void) -> c_int,
    pub free_state: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int,
    pub state_size: unsafe extern "C" fn(Component, *mut c_void, *mut usize) -> c_int,
    pub serialize: unsafe extern "C" fn(Component, *mut c_void, *mut u8, usize) -> c_int,
    pub deserialize: unsafe extern "C" fn(Component, *const u8, usize, *mut *mut c_void) -> c_int,
}

impl Fmi3 {
    pub fn load() -> Fmi3 {
        let lib = Library::open();
        unsafe {
            Fmi3 {
                instantiate_me: lib.get("fmi3InstantiateModelExchange"),
                instantiate_cs: lib.get("fmi3InstantiateCoSimulation"),
                free: lib.get("fmi3FreeInstance"),
                enter_init: lib.get("fmi3EnterInitializationMode"),
                exit_init: lib.get("fmi3ExitInitializationMode"),
                enter_event_mode: lib.get("fmi3EnterEventMode"),
                terminate: lib.get("fmi3Terminate"),
                get_float64: lib.get("fmi3GetFloat64"),
                set_float64: lib.get("fmi3SetFloat64"),
                do_step: lib.get("fmi3DoStep"),
                set_clock: lib.get("fmi3SetClock"),
                get_interval: lib.get("fmi3GetIntervalDecimal"),
                update_discrete_states: lib.get("fmi3UpdateDiscreteStates"),
                enter_continuous_time_mode: lib.get("fmi3EnterContinuousTimeMode"),
                set_time: lib.get("fmi3SetTime"),
                set_states: lib.get("fmi3SetContinuousStates"),
                get_states: lib.get("fmi3GetContinuousStates"),
                get_derivatives: lib.get("fmi3GetContinuousStateDerivatives"),
                completed_integrator_step: lib.get("fmi3CompletedIntegratorStep"),
                directional: lib.get("fmi3GetDirectionalDerivative"),
                adjoint: lib.get("fmi3GetAdjointDerivative"),
                get_state: lib.get("fmi3GetFMUState"),
                set_state: lib.get("fmi3SetFMUState"),
                free_state: lib.get("fmi3FreeFMUState"),
                state_size: lib.get("fmi3SerializedFMUStateSize"),
                serialize: lib.get("fmi3SerializeFMUState"),
                deserialize: lib.get("fmi3DeserializeFMUState"),
                lib,
            }
        }
    }

    fn token(id: &str) -> CString {
        let info = aero_fmu::by_identifier(id).unwrap();
        CString::new(fmu_core::fmi3::description::instantiation_token(info)).unwrap()
    }

    /// A Model Exchange instance of `id` logging to environment `env`.
    pub fn instantiate_me(&self, id: &str, env: usize) -> Component {
        let name = CString::new(format!("{id}_{env}")).unwrap();
        unsafe { (self.instantiate_me)(name.as_ptr(), Self::token(id).as_ptr(), std::ptr::null(), false, false, env as *mut c_void, Some(record_log_message)) }
    }

    /// A Co-Simulation instance without event mode, likewise.
    pub fn instantiate_cs(&self, id: &str, env: usize) -> Component {
        self.instantiate_cs_with(id, env, false)
    }

    pub fn instantiate_cs_with(&self, id: &str, env: usize, event_mode_used: bool) -> Component {
        let name = CString::new(format!("{id}_{env}")).unwrap();
        unsafe {
            (self.instantiate_cs)(name.as_ptr(), Self::token(id).as_ptr(), std::ptr::null(), false, false, event_mode_used, false, std::ptr::null(), 0, env as *mut c_void, Some(record_log_message), std::ptr::null())
        }
    }

    /// An instance of either interface: `me` true for Model Exchange.
    pub fn instantiate_as(&self, id: &str, env: usize, me: bool) -> Component {
        if me { self.instantiate_me(id, env) } else { self.instantiate_cs(id, env) }
    }

    pub fn set(&self, c: Component, vr: u32, x: f64) -> c_int {
        unsafe { (self.set_float64)(c, &vr, 1, &x, 1) }
    }

    pub fn get(&self, c: Component, vr: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(unsafe { (self.get_float64)(c, &vr, 1, &mut x, 1) }, OK);
        x
    }

    /// Initialization at `start` with the Real `parameters` set in Initialization Mode.
    pub fn initialize_with(&self, c: Component, start: f64, parameters: &[(u32, f64)]) {
        unsafe {
            assert_eq!((self.enter_init)(c, false, 0.0, start, false, 0.0), OK);
            for &(vr, x) in parameters {
                assert_eq!(self.set(c, vr, x), OK);
            }
            assert_eq!((self.exit_init)(c), OK);
        }
    }

    /// One fmi3DoStep without event mode; the status, with lastSuccessfulTime.
    pub fn step(&self, c: Component, t: f64, h: f64) -> (c_int, f64) {
        let (s, event, last) = self.step_events(c, t, h);
        assert!(!event, "no event handling without event mode");
        (s, last)
    }

    /// One fmi3DoStep: the status, eventHandlingNeeded, lastSuccessfulTime.
    pub fn step_events(&self, c: Component, t: f64, h: f64) -> (c_int, bool, f64) {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        let s = unsafe { (self.do_step)(c, t, h, true, &mut event, &mut terminate, &mut early, &mut last) };
        assert!(!terminate && !early, "no termination or early return is ever asked for");
        (s, event, last)
    }

    /// fmi3UpdateDiscreteStates: the status, and nextEventTime if defined.
    pub fn update(&self, c: Component) -> (c_int, Option<f64>) {
        let (mut again, mut terminate, mut nominals, mut values, mut defined, mut next) = (true, true, true, true, false, 0.0);
        let s = unsafe { (self.update_discrete_states)(c, &mut again, &mut terminate, &mut nominals, &mut values, &mut defined, &mut next) };
        assert!(!again && !nominals);
        (s, defined.then_some(next))
    }

    /// The serialized bytes of a state taken from `c` now.
    pub fn serialized(&self, c: Component) -> Vec<u8> {
        let (mut s, mut n) = (std::ptr::null_mut(), 0);
        unsafe {
            assert_eq!((self.get_state)(c, &mut s), OK);
            assert_eq!((self.state_size)(c, s, &mut n), OK);
            let mut b = vec![0u8; n];
            assert_eq!((self.serialize)(c, s, b.as_mut_ptr(), n), OK);
            assert_eq!((self.free_state)(c, &mut s), OK);
            b
        }
    }

    /// The bits of every Real of `table` in instance `c`, in one get.
    pub fn reals(&self, c: Component, table: &[fmu_core::variables::Variable]) -> Vec<u64> {
        let vrs: Vec<u32> = table.iter().filter(|v| v.ty == fmu_core::variables::Type::Real).map(|v| v.vr).collect();
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(unsafe { (self.get_float64)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), vrs.len()) }, OK);
        v.iter().map(|x| x.to_bits()).collect()
    }
}
