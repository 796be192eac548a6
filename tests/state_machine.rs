//! The FMI 2.0 Co-Simulation state machine (§4.2.4), table-driven: every exported function is
//! called in every reachable state, through the real shared library, and must either work or
//! return fmi2Error with a message that names the function and the state.

mod common;
use common::states::*;
use common::*;
use common::{Call, call};
use std::ffi::{c_char, c_int, c_void};

/// An instance of `m` and `interface` driven into state `s`.
fn instance_in(fmi: &Fmi, m: &Subject, interface: c_int, s: S, env: usize) -> Component {
    use aero_models::{controller, daq, helicopter};
    let c = fmi.instantiate_as(m.id, env, interface);
    assert!(!c.is_null());
    unsafe {
        if s == Instantiated {
            return c;
        }
        assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((fmi.enter_initialization_mode)(c), OK);
        if s == InitializationMode {
            return c;
        }
        if s == StepFailed && m.id == "AeroDAQ" {
            // With the rate filter on, a jump of the angle by 2e308 overflows the difference.
            assert_eq!(fmi.set(c, daq::RATE_FILTER_CUTOFF, 10.0), OK);
        }
        if s == StepFailed && m.id == "QuantizedAdaptiveController" {
            // det B̂ may shrink to its minimum (as in tests/robustness.rs), which ends a step
            // with fmi2Discard while every output stays finite.
            let det0 = 0.0506 * 0.081 + 0.0506 * 0.0645;
            for (vr, x) in [(controller::DET_B_MIN, det0 * 0.999), (controller::HAT_MIN[5], 1e-6), (controller::GAMMA[5], 100.0), (controller::GAMMA[6], 100.0)] {
                assert_eq!(fmi.set(c, vr, x), OK);
            }
        }
        assert_eq!((fmi.exit_initialization_mode)(c), OK);
        match s {
            StepFailed if m.id == "Helicopter2DOF" => {
                assert_eq!(fmi.set(c, helicopter::U1, 1e300), OK);
                assert_eq!((fmi.do_step)(c, 0.0, 1.0, 1), DISCARD);
            }
            StepFailed if m.id == "AeroDAQ" => {
                assert_eq!(fmi.set(c, daq::PITCH, 1e308), OK);
                assert_eq!((fmi.do_step)(c, 0.0, 1e-3, 1), OK);
                assert_eq!(fmi.set(c, daq::PITCH, -1e308), OK);
                assert_eq!((fmi.do_step)(c, 1e-3, 1e-3, 1), DISCARD);
            }
            StepFailed => {
                assert_eq!(fmi.set(c, controller::PITCH, 0.5), OK);
                let mut t = 0.0;
                while (fmi.do_step)(c, t, 1e-3, 1) == OK {
                    t += 1e-3;
                    assert!(t < 1.0, "no discard");
                }
            }
            ContinuousTimeMode => {
                let f: unsafe extern "C" fn(Component) -> c_int = fmi.lib.get("fmi2EnterContinuousTimeMode");
                assert_eq!(f(c), OK);
            }
            Terminated => assert_eq!((fmi.terminate)(c), OK),
            _ => {}
        }
    }
    c
}

/// Every function with component argument, called with arguments valid in some state: the
/// model's own value references and array sizes. The models have no Integer or String
/// variables, so for those four functions n = 0 is the only valid call.
fn calls(m: &Subject) -> Vec<(&'static str, Call)> {
    let vr = [m.output];
    let flag_vr = [m.flag];
    let input_vr = [m.input];
    let (nx, nz) = (m.states, m.indicators);
    vec![
        call!("fmi2SetDebugLogging", fn(c_int, usize, *const *const c_char), |f, c| f(c, 1, 0, std::ptr::null())),
        call!("fmi2SetupExperiment", fn(c_int, f64, f64, c_int, f64), |f, c| f(c, 0, 0.0, 0.0, 0, 0.0)),
        call!("fmi2EnterInitializationMode", fn(), |f, c| f(c)),
        call!("fmi2ExitInitializationMode", fn(), |f, c| f(c)),
        call!("fmi2Terminate", fn(), |f, c| f(c)),
        call!("fmi2Reset", fn(), |f, c| f(c)),
        call!("fmi2GetReal", fn(*const u32, usize, *mut f64), |f, c| { let mut x = 0.0; f(c, vr.as_ptr(), 1, &mut x) }),
        call!("fmi2GetInteger", fn(*const u32, usize, *mut c_int), |f, c| { let mut x = 0; f(c, vr.as_ptr(), 0, &mut x) }),
        call!("fmi2GetBoolean", fn(*const u32, usize, *mut c_int), |f, c| { let mut x = 0; f(c, flag_vr.as_ptr(), 1, &mut x) }),
        call!("fmi2GetString", fn(*const u32, usize, *mut *const c_char), |f, c| { let mut x = std::ptr::null(); f(c, vr.as_ptr(), 0, &mut x) }),
        call!("fmi2SetReal", fn(*const u32, usize, *const f64), |f, c| f(c, input_vr.as_ptr(), 1, &1.0)),
        call!("fmi2SetInteger", fn(*const u32, usize, *const c_int), |f, c| f(c, vr.as_ptr(), 0, &0)),
        call!("fmi2SetBoolean", fn(*const u32, usize, *const c_int), |f, c| f(c, flag_vr.as_ptr(), 1, &0)),
        call!("fmi2SetString", fn(*const u32, usize, *const *const c_char), |f, c| f(c, vr.as_ptr(), 0, std::ptr::null())),
        call!("fmi2GetFMUstate", fn(*mut *mut c_void), |f, c| {
            let mut s = std::ptr::null_mut();
            let r = f(c, &mut s);
            if !s.is_null() {
                let free: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int = lib_free();
                free(c, &mut s);
            }
            r
        }),
        call!("fmi2SetFMUstate", fn(*mut c_void), |f, c| with_state(c, |s| f(c, *s))),
        call!("fmi2FreeFMUstate", fn(*mut *mut c_void), |f, c| with_state(c, |s| f(c, s))),
        call!("fmi2SerializedFMUstateSize", fn(*mut c_void, *mut usize), |f, c| with_state(c, |s| { let mut n = 0; f(c, *s, &mut n) })),
        call!("fmi2SerializeFMUstate", fn(*mut c_void, *mut c_char, usize), |f, c| with_state(c, |s| { let mut b = [0 as c_char; 4096]; f(c, *s, b.as_mut_ptr(), b.len()) })),
        call!("fmi2DeSerializeFMUstate", fn(*const c_char, usize, *mut *mut c_void), |f, c| {
            let bytes = serialized(c);
            let mut s = std::ptr::null_mut();
            let r = f(c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s);
            if !s.is_null() {
                let free: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int = lib_free();
                free(c, &mut s);
            }
            r
        }),
        call!("fmi2GetDirectionalDerivative", fn(*const u32, usize, *const u32, usize, *const f64, *mut f64), |f, c| { let mut d = 0.0; f(c, vr.as_ptr(), 1, input_vr.as_ptr(), 1, &1.0, &mut d) }),
        call!("fmi2SetRealInputDerivatives", fn(*const u32, usize, *const c_int, *const f64), |f, c| f(c, input_vr.as_ptr(), 1, &1, &0.0)),
        call!("fmi2GetRealOutputDerivatives", fn(*const u32, usize, *const c_int, *mut f64), |f, c| { let mut d = 0.0; f(c, vr.as_ptr(), 1, &1, &mut d) }),
        call!("fmi2DoStep", fn(f64, f64, c_int), |f, c| f(c, current_time(c), 1e-3, 1)),
        call!("fmi2CancelStep", fn(), |f, c| f(c)),
        call!("fmi2GetStatus", fn(c_int, *mut c_int), |f, c| { let mut s = 0; f(c, 0, &mut s) }),
        call!("fmi2GetRealStatus", fn(c_int, *mut f64), |f, c| { let mut t = 0.0; f(c, 2, &mut t) }),
        call!("fmi2GetIntegerStatus", fn(c_int, *mut c_int), |f, c| { let mut s = 0; f(c, 1, &mut s) }),
        call!("fmi2GetBooleanStatus", fn(c_int, *mut c_int), |f, c| { let mut s = 0; f(c, 3, &mut s) }),
        call!("fmi2GetStringStatus", fn(c_int, *mut *const c_char), |f, c| { let mut s = std::ptr::null(); f(c, 1, &mut s) }),
        call!("fmi2EnterEventMode", fn(), |f, c| f(c)),
        call!("fmi2NewDiscreteStates", fn(*mut c_void), |f, c| { let mut info = [0u8; 64]; f(c, info.as_mut_ptr() as *mut c_void) }),
        call!("fmi2EnterContinuousTimeMode", fn(), |f, c| f(c)),
        call!("fmi2CompletedIntegratorStep", fn(c_int, *mut c_int, *mut c_int), |f, c| { let (mut a, mut b) = (0, 0); f(c, 1, &mut a, &mut b) }),
        call!("fmi2SetTime", fn(f64), |f, c| f(c, 0.0)),
        call!("fmi2SetContinuousStates", fn(*const f64, usize), |f, c| {
            // The instance's own states, so that the call is valid whatever the model.
            let get: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int = lib().get("fmi2GetContinuousStates");
            let mut x = [0.0; 16];
            get(c, x.as_mut_ptr(), nx);
            f(c, x.as_ptr(), nx)
        }),
        call!("fmi2GetDerivatives", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nx)),
        call!("fmi2GetEventIndicators", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nz)),
        call!("fmi2GetContinuousStates", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nx)),
        call!("fmi2GetNominalsOfContinuousStates", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nx)),
    ]
}

// The helpers below reach the library through the process-wide handle that dlopen returns
// again for the same path.
fn lib() -> Library {
    Library::open()
}
fn lib_free() -> unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int {
    unsafe { lib().get("fmi2FreeFMUstate") }
}
fn current_time(c: Component) -> f64 {
    let f: unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int = unsafe { lib().get("fmi2GetRealStatus") };
    let mut t = 0.0;
    unsafe { f(c, 2, &mut t) };
    t
}
/// Run `body` with a state taken from `c` itself (fmi2GetFMUstate is allowed in every state);
/// the state is freed afterwards unless `body` freed it (fmi2FreeFMUstate clears the pointer).
fn with_state(c: Component, body: impl FnOnce(&mut *mut c_void) -> c_int) -> c_int {
    let fmi = Fmi::load();
    let mut s = std::ptr::null_mut();
    unsafe {
        assert_eq!((fmi.get_fmu_state)(c, &mut s), OK);
        let r = body(&mut s);
        if !s.is_null() {
            assert_eq!((fmi.free_fmu_state)(c, &mut s), OK);
        }
        r
    }
}

fn serialized(c: Component) -> Vec<u8> {
    let fmi = Fmi::load();
    let (mut s, mut n) = (std::ptr::null_mut(), 0);
    unsafe {
        assert_eq!((fmi.get_fmu_state)(c, &mut s), OK);
        assert_eq!((fmi.serialized_fmu_state_size)(c, s, &mut n), OK);
        let mut b = vec![0u8; n];
        assert_eq!((fmi.serialize_fmu_state)(c, s, b.as_mut_ptr() as *mut c_char, n), OK);
        assert_eq!((fmi.free_fmu_state)(c, &mut s), OK);
        b
    }
}

#[test]
fn every_function_in_every_state_of_both_interfaces_and_every_model() {
    let fmi = Fmi::load();
    let mut checked = 0;
    let mut env = 400;
    for m in subjects() {
        for (interface, states) in [(CS, CS_STATES), (ME, ME_STATES)] {
            for (name, call) in calls(&m) {
                for s in states {
                    env += 1;
                    let c = instance_in(&fmi, &m, interface, s, env);
                    let before = messages(env).len();
                    let status = call(&fmi.lib, c);
                    let new: Vec<_> = messages(env).into_iter().skip(before).collect();
                    let said = |text: &str| new.iter().any(|msg| msg.2.starts_with(name) && msg.2.contains(text));
                    let what = format!("{} {name} in {s:?} ({})", m.id, if interface == CS { "CS" } else { "ME" });
                    // Refusals that come from the variable or the capability, not the state.
                    let fixed_after_init = name == "fmi2SetBoolean" && !matches!(s, Instantiated | InitializationMode);
                    let no_derivatives = name == "fmi2GetDirectionalDerivative" && !m.directional;
                    match expect(interface, name, s) {
                        _ if not_provided(name) => {
                            assert_eq!(status, ERROR, "{what}");
                            assert!(said("not provided"), "{what}: {new:?}");
                        }
                        Expect::Works if fixed_after_init => {
                            assert_eq!(status, ERROR, "{what}: a fixed parameter after initialization");
                            assert!(said("cannot be set in state"), "{what}: {new:?}");
                        }
                        Expect::Works if no_derivatives => {
                            assert_eq!(status, ERROR, "{what}");
                            assert!(said("not provided: providesDirectionalDerivative is false"), "{what}: {new:?}");
                        }
                        Expect::Works => {
                            assert!(!said("not allowed in state"), "{what} refused: {new:?}");
                            assert!(status == OK || status == DISCARD, "{what} returned {status}: {new:?}");
                        }
                        Expect::WrongState => {
                            assert_eq!(status, ERROR, "{what} must be refused");
                            assert!(said(&format!("not allowed in state {}", state_name(s))), "{what}: message must name function and state, got {new:?}");
                        }
                        Expect::WrongInterface => {
                            assert_eq!(status, ERROR, "{what} must be refused");
                            assert!(said("function; this instance was created for"), "{what}: {new:?}");
                        }
                    }
                    // Refused calls leave the instance usable: free works in every state.
                    unsafe { (fmi.free_instance)(c) };
                    checked += 1;
                }
            }
        }
    }
    // 44 functions less the three that take no instance (fmi2GetTypesPlatform, fmi2GetVersion,
    // fmi2Instantiate) and fmi2FreeInstance, which has its own test below.
    assert_eq!(checked, 3 * 2 * 40 * 5);
}

#[test]
fn free_instance_works_in_every_state_and_null_is_ignored() {
    let fmi = Fmi::load();
    let mut env = 9000;
    for m in subjects() {
        for (interface, states) in [(CS, CS_STATES), (ME, ME_STATES)] {
            for s in states {
                env += 1;
                let c = instance_in(&fmi, &m, interface, s, env);
                unsafe { assert_eq!((fmi.set_debug_logging)(c, 1, 0, std::ptr::null()), OK) };
                assert_freed(fmi.lib, env, &format!("{} in {s:?}", m.id), || unsafe { (fmi.free_instance)(c) });
            }
        }
    }
    assert_no_panic(fmi.lib, "fmi2FreeInstance(NULL)", || unsafe { (fmi.free_instance)(std::ptr::null_mut()) });
}
