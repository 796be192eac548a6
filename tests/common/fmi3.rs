//! The FMI 3.0 side of the tests' importer: every function of fmi3Functions.h from the same
//! library the FMI 2.0 tests load, a recording logger of the FMI 3.0 signature (fixed, not
//! variadic), and the helpers the tests share.

use super::{Component, LOG, Library, OK};
use fmu_import::fmi3;
use std::ffi::{CStr, CString, c_char, c_int, c_void};

#[allow(unused_imports)] // used by tests/ffi.rs only
pub use fmu_import::fmi3::FUNCTIONS;
pub type LogMessage = fmi3::LogMessageCallback;

/// `fmi3LogMessageCallback` recording into `LOG` like the FMI 2.0 logger (environment, status,
/// category, text).
pub unsafe extern "C" fn record_log_message(env: *mut c_void, status: c_int, category: *const c_char, message: *const c_char) {
    assert!(!category.is_null() && !message.is_null());
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    let cat = unsafe { CStr::from_ptr(category) }.to_string_lossy().into_owned();
    LOG.lock().unwrap().push((env as usize, status, cat, text));
}

/// Every FMI 3.0 function, with the helpers the tests share; derefs to the table.
pub struct Fmi3 {
    pub lib: Library,
    pub functions: fmi3::Functions,
}

impl std::ops::Deref for Fmi3 {
    type Target = fmi3::Functions;
    fn deref(&self) -> &fmi3::Functions {
        &self.functions
    }
}

impl Fmi3 {
    pub fn load() -> Fmi3 {
        let lib = Library::open();
        Fmi3 { functions: fmi3::Functions::load(lib.0).unwrap_or_else(|e| panic!("{e}")), lib }
    }

    fn token(id: &str) -> CString {
        let info = aero_fmu::by_identifier(id).unwrap();
        CString::new(fmu_core::fmi3::description::instantiation_token(info)).unwrap()
    }

    /// A Model Exchange instance of `id` logging to environment `env`.
    pub fn instantiate_me(&self, id: &str, env: usize) -> Component {
        let name = CString::new(format!("{id}_{env}")).unwrap();
        unsafe { (self.instantiate_model_exchange)(name.as_ptr(), Self::token(id).as_ptr(), std::ptr::null(), false, false, env as *mut c_void, Some(record_log_message)) }
    }

    /// A Co-Simulation instance without event mode, likewise.
    pub fn instantiate_cs(&self, id: &str, env: usize) -> Component {
        self.instantiate_cs_with(id, env, false)
    }

    pub fn instantiate_cs_with(&self, id: &str, env: usize, event_mode_used: bool) -> Component {
        let name = CString::new(format!("{id}_{env}")).unwrap();
        unsafe {
            (self.instantiate_co_simulation)(name.as_ptr(), Self::token(id).as_ptr(), std::ptr::null(), false, false, event_mode_used, false, std::ptr::null(), 0, env as *mut c_void, Some(record_log_message), None)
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
            assert_eq!((self.enter_initialization_mode)(c, false, 0.0, start, false, 0.0), OK);
            for &(vr, x) in parameters {
                assert_eq!(self.set(c, vr, x), OK);
            }
            assert_eq!((self.exit_initialization_mode)(c), OK);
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
            assert_eq!((self.get_fmu_state)(c, &mut s), OK);
            assert_eq!((self.serialized_fmu_state_size)(c, s, &mut n), OK);
            let mut b = vec![0u8; n];
            assert_eq!((self.serialize_fmu_state)(c, s, b.as_mut_ptr(), n), OK);
            assert_eq!((self.free_fmu_state)(c, &mut s), OK);
            b
        }
    }

    /// The bits of every Real of `table` in instance `c`, in one get.
    pub fn reals(&self, c: Component, table: &[fmu_core::variables::Variable]) -> Vec<u64> {
        let vrs: Vec<u32> = table.iter().filter(|v| v.ty == fmu_core::variables::Type::Float64).map(|v| v.vr).collect();
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(unsafe { (self.get_float64)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), vrs.len()) }, OK);
        v.iter().map(|x| x.to_bits()).collect()
    }
}
