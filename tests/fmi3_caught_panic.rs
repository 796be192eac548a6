//! FMI 3.0: a panic inside the library is caught by the same guard as in FMI 2.0, returned as
//! fmi3Error and reported, and leaves the instance in the state after a caught panic (not
//! Terminated: its values cannot be trusted), from which only the functions of the super state
//! FMU State Setable lead on: fmi3Reset (or fmi3FreeInstance). A test binary of its own: the
//! panic counter is global to the library.

mod common;
use aero_models::controller;
use common::fmi3::Fmi3;
use common::*;
use std::ffi::c_int;

#[test]
fn a_panic_is_caught_and_poisons_the_fmi3_instance_until_reset() {
    let fmi3 = Fmi3::load();
    let panic_for_test: unsafe extern "C" fn(Component) -> c_int = unsafe { fmi3.lib.get("fmu_core_panic_for_test") };
    let caught_panics: extern "C" fn() -> u64 = unsafe { fmi3.lib.get("fmu_core_caught_panics") };
    let reset: unsafe extern "C" fn(Component) -> c_int = unsafe { fmi3.lib.get("fmi3Reset") };
    for (me, env) in [(false, 950), (true, 951)] {
        let c = fmi3.instantiate_as("QuantizedAdaptiveController", env, me);
        fmi3.initialize_with(c, 0.0, &[]);
        let before = caught_panics();
        let mut x = 0.0;
        unsafe {
            assert_eq!(panic_for_test(c), ERROR);
            assert_eq!(caught_panics(), before + 1);
            assert_eq!((fmi3.get_float64)(c, &controller::U[0], 1, &mut x, 1), ERROR);
            assert_eq!((fmi3.terminate)(c), ERROR);
            assert_eq!(reset(c), OK);
        }
        fmi3.initialize_with(c, 0.0, &[]);
        assert_eq!(fmi3.get(c, controller::HAT[0]), 0.322);
        unsafe { (fmi3.free_instance)(c) };
        let msgs = messages(env);
        assert!(msgs.iter().any(|m| m.0 == ERROR && m.2.contains("internal error (panic caught)")), "{msgs:?}");
        assert!(msgs.iter().any(|m| m.2.contains("fmi3GetFloat64: not allowed in state Error")), "{msgs:?}");
    }
}
