//! A panic inside the library never unwinds into the importer: the guard that every FMI
//! function runs in catches it, returns fmi2Error, tells the logger, counts it, and puts the
//! instance in the Error state, from which only fmi2Reset (or fmi2FreeInstance) leads out.
//! The panic comes from `fmu_core_panic_for_test`, a hook of debug builds that panics inside
//! that same guard. Run on Linux and, by tests/platforms/rust-tests.sh, on the DLL under wine and the aarch64 library under qemu.
//!
//! One test only: the panic counter is global to the library, and another test panicking in
//! the same process at the same time would change it.

mod common;
use aero_fmu::by_identifier;
use aero_models::{controller, daq, helicopter};
use common::states::{CS, ME};
use common::*;
use std::ffi::c_int;

const POISONED: &str = "fmu_core_panic_for_test: internal error (panic caught); the instance must be reset or freed";

#[test]
fn a_panic_is_caught_reported_and_poisons_the_instance_until_reset() {
    let fmi = Fmi::load();
    let panic_for_test: unsafe extern "C" fn(Component) -> c_int = unsafe { fmi.lib.get("fmu_core_panic_for_test") };
    let caught_panics: extern "C" fn() -> u64 = unsafe { fmi.lib.get("fmu_core_caught_panics") };
    let set_time: unsafe extern "C" fn(Component, f64) -> c_int = unsafe { fmi.lib.get("fmi2SetTime") };

    // No instance, nothing to run: refused before the guard, no panic.
    let before = caught_panics();
    assert_eq!(unsafe { panic_for_test(std::ptr::null_mut()) }, ERROR);
    assert_eq!(caught_panics(), before);

    let mut env = 900;
    for (id, input) in [("Helicopter2DOF", helicopter::U1), ("QuantizedAdaptiveController", controller::PITCH), ("AeroDAQ", daq::PITCH)] {
        let table = by_identifier(id).unwrap().variables;
        for interface in [CS, ME] {
            let what = format!("{id} {}", if interface == CS { "CS" } else { "ME" });
            // A running instance that has moved away from its start values.
            env += 1;
            let c = fmi.instantiate_as(id, env, interface);
            assert!(!c.is_null(), "{what}");
            fmi.initialize(c, 0.0);
            assert_eq!(fmi.set(c, input, 0.1), OK, "{what}");
            if interface == CS {
                assert_eq!(unsafe { (fmi.do_step)(c, 0.0, 0.01, 1) }, OK, "{what}");
            }

            let before = caught_panics();
            let logged = messages(env).len();
            assert_eq!(unsafe { panic_for_test(c) }, ERROR, "{what}: a caught panic is fmi2Error");
            assert_eq!(caught_panics(), before + 1, "{what}: the panic is counted");
            let new: Vec<_> = messages(env).into_iter().skip(logged).collect();
            assert_eq!(new, [(ERROR, "logStatusError".to_owned(), POISONED.to_owned())], "{what}");

            // Poisoned: everything that would compute or change the instance is refused ...
            let refused = |f: &str, status: c_int| {
                assert_eq!(status, ERROR, "{what}: {f} after the panic");
                let last = messages(env).pop().unwrap();
                assert_eq!(last.2, format!("{f}: not allowed in state Error"), "{what}");
            };
            refused("fmi2SetReal", fmi.set(c, input, 0.2));
            refused("fmi2Terminate", unsafe { (fmi.terminate)(c) });
            refused("fmi2EnterInitializationMode", unsafe { (fmi.enter_initialization_mode)(c) });
            if interface == CS {
                refused("fmi2DoStep", unsafe { (fmi.do_step)(c, 0.01, 0.01, 1) });
            } else {
                refused("fmi2SetTime", unsafe { set_time(c, 0.01) });
            }
            // ... but the standard lets an importer read values in state Error (§4.2.4, §3.2.3).
            assert_eq!(fmi.get(c, input), 0.1, "{what}");
            assert_eq!(caught_panics(), before + 1, "{what}: the refusals did not panic");

            // fmi2Reset gives a fresh instance: the same values as a new one, step by step.
            assert_eq!(unsafe { (fmi.reset)(c) }, OK, "{what}");
            let fresh = fmi.instantiate_as(id, env, interface);
            for c in [c, fresh] {
                fmi.initialize(c, 0.0);
            }
            assert_eq!(fmi.reals(c, table), fmi.reals(fresh, table), "{what}: reset instance differs from a new one");
            if interface == CS {
                for k in 0..10 {
                    for c in [c, fresh] {
                        assert_eq!(fmi.set(c, input, 0.1), OK, "{what}");
                        assert_eq!(unsafe { (fmi.do_step)(c, k as f64 * 0.01, 0.01, 1) }, OK, "{what}");
                    }
                    assert_eq!(fmi.reals(c, table), fmi.reals(fresh, table), "{what}: step {k} after reset");
                }
            }
            unsafe {
                (fmi.free_instance)(c);
                (fmi.free_instance)(fresh);
            }

            // A poisoned instance can also be freed without a reset.
            let c = fmi.instantiate_as(id, env, interface);
            fmi.initialize(c, 0.0);
            assert_eq!(unsafe { panic_for_test(c) }, ERROR, "{what}");
            unsafe { (fmi.free_instance)(c) };
            assert_eq!(caught_panics(), before + 2, "{what}");
        }
    }
}
