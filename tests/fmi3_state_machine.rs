//! The FMI 3.0 state machine, table-driven (tests/common/fmi3_states.rs, from the standard's
//! text): every exported function with an instance argument is called in every state of both
//! interfaces and every model, through the real shared library, and must either work or
//! return fmi3Error with a message that names the function and the state, after which the
//! instance is in Terminated (§2.2.4). Random sequences over the same table, with hostile
//! arguments and exact FMU-state restores, are tests/fmi3_random_calls.rs.

mod common;
use common::fmi3::Fmi3;
use common::fmi3_states::*;
use common::*;
use common::{Call, call};
use std::ffi::{c_char, c_int, c_void};

/// An instance of `m` in state `s`.
fn instance_in(fmi3: &Fmi3, m: &Subject, me: bool, events: bool, s: S, env: usize) -> Component {
    let c = if me { fmi3.instantiate_me(m.id, env) } else { fmi3.instantiate_cs_with(m.id, env, events) };
    assert!(!c.is_null(), "{:?}", messages(env));
    unsafe {
        if s == Instantiated {
            return c;
        }
        assert_eq!((fmi3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0), OK);
        if s == InitializationMode {
            return c;
        }
        assert_eq!((fmi3.exit_initialization_mode)(c), OK);
        match s {
            ContinuousTimeMode => assert_eq!((fmi3.enter_continuous_time_mode)(c), OK),
            StepMode if events => {
                let enter: unsafe extern "C" fn(Component) -> c_int = fmi3.lib.get("fmi3EnterStepMode");
                assert_eq!(enter(c), OK);
            }
            Terminated => assert_eq!((fmi3.terminate)(c), OK),
            _ => {}
        }
    }
    c
}

fn lib() -> Library {
    Library::open()
}

/// Every function with an instance argument, with arguments valid in some state: the model's
/// own value references and sizes; the plant has no clock, so its clock calls pass none; the
/// types without variables are called with none.
fn calls(m: &Subject) -> Vec<(&'static str, Call)> {
    let (out, input, flag) = (m.output, m.input, m.flag);
    macro_rules! untyped {
        ($name:literal, $t:ty) => {
            call!($name, fn(*const u32, usize, *mut $t, usize), |f, c| f(c, [out].as_ptr(), 0, std::ptr::null_mut(), 0))
        };
    }
    let (nx, nz) = (m.states, m.indicators);
    let clocks: Vec<u32> = m.clock.into_iter().collect();
    let nc = clocks.len();
    let ck = move || clocks.clone();
    let (ck1, ck2, ck3, ck4, ck5, ck6, ck7, ck8, ck9, ck10) = (ck.clone(), ck.clone(), ck.clone(), ck.clone(), ck.clone(), ck.clone(), ck.clone(), ck.clone(), ck.clone(), ck.clone());
    vec![
        call!("fmi3SetDebugLogging", fn(bool, usize, *const *const c_char), |f, c| f(c, true, 0, std::ptr::null())),
        call!("fmi3EnterInitializationMode", fn(bool, f64, f64, bool, f64), |f, c| f(c, false, 0.0, 0.0, false, 0.0)),
        call!("fmi3ExitInitializationMode", fn(), |f, c| f(c)),
        call!("fmi3EnterEventMode", fn(), |f, c| f(c)),
        call!("fmi3Terminate", fn(), |f, c| f(c)),
        call!("fmi3Reset", fn(), |f, c| f(c)),
        call!("fmi3GetFloat64", fn(*const u32, usize, *mut f64, usize), |f, c| { let mut x = 0.0; f(c, &out, 1, &mut x, 1) }),
        call!("fmi3SetFloat64", fn(*const u32, usize, *const f64, usize), |f, c| f(c, &input, 1, &0.1, 1)),
        call!("fmi3GetBoolean", fn(*const u32, usize, *mut bool, usize), |f, c| { let mut x = false; f(c, &flag, 1, &mut x, 1) }),
        call!("fmi3SetBoolean", fn(*const u32, usize, *const bool, usize), |f, c| f(c, &flag, 1, &false, 1)),
        untyped!("fmi3GetFloat32", f32), untyped!("fmi3GetInt8", i8), untyped!("fmi3GetUInt8", u8), untyped!("fmi3GetInt16", i16),
        untyped!("fmi3GetUInt16", u16), untyped!("fmi3GetInt32", i32), untyped!("fmi3GetUInt32", u32), untyped!("fmi3GetInt64", i64),
        untyped!("fmi3GetUInt64", u64), untyped!("fmi3GetString", *const c_char),
        untyped!("fmi3SetFloat32", f32), untyped!("fmi3SetInt8", i8), untyped!("fmi3SetUInt8", u8), untyped!("fmi3SetInt16", i16),
        untyped!("fmi3SetUInt16", u16), untyped!("fmi3SetInt32", i32), untyped!("fmi3SetUInt32", u32), untyped!("fmi3SetInt64", i64),
        untyped!("fmi3SetUInt64", u64), untyped!("fmi3SetString", *const c_char),
        call!("fmi3GetBinary", fn(*const u32, usize, *mut usize, *mut *const u8, usize), |f, c| f(c, &out, 0, std::ptr::null_mut(), std::ptr::null_mut(), 0)),
        call!("fmi3SetBinary", fn(*const u32, usize, *const usize, *const *const u8, usize), |f, c| f(c, &out, 0, std::ptr::null(), std::ptr::null(), 0)),
        call!("fmi3GetClock", fn(*const u32, usize, *mut bool), |f, c| { let mut v = [false; 1]; f(c, ck1().as_ptr(), nc, v.as_mut_ptr()) }),
        call!("fmi3SetClock", fn(*const u32, usize, *const bool), |f, c| f(c, ck2().as_ptr(), nc, [true].as_ptr())),
        call!("fmi3GetIntervalDecimal", fn(*const u32, usize, *mut f64, *mut c_int), |f, c| { let (mut i, mut q) = ([0.0], [0]); f(c, ck3().as_ptr(), nc, i.as_mut_ptr(), q.as_mut_ptr()) }),
        call!("fmi3GetIntervalFraction", fn(*const u32, usize, *mut u64, *mut u64, *mut c_int), |f, c| { let (mut a, mut b, mut q) = ([0], [0], [0]); f(c, ck4().as_ptr(), 0, a.as_mut_ptr(), b.as_mut_ptr(), q.as_mut_ptr()) }),
        call!("fmi3GetShiftDecimal", fn(*const u32, usize, *mut f64), |f, c| { let mut v = [0.0]; f(c, ck5().as_ptr(), nc, v.as_mut_ptr()) }),
        call!("fmi3GetShiftFraction", fn(*const u32, usize, *mut u64, *mut u64), |f, c| { let (mut a, mut b) = ([0], [0]); f(c, ck6().as_ptr(), nc, a.as_mut_ptr(), b.as_mut_ptr()) }),
        call!("fmi3SetIntervalDecimal", fn(*const u32, usize, *const f64), |f, c| f(c, ck7().as_ptr(), nc, [1e-3].as_ptr())),
        call!("fmi3SetIntervalFraction", fn(*const u32, usize, *const u64, *const u64), |f, c| f(c, ck8().as_ptr(), nc, [1].as_ptr(), [1000].as_ptr())),
        call!("fmi3SetShiftDecimal", fn(*const u32, usize, *const f64), |f, c| f(c, ck9().as_ptr(), nc, [0.0].as_ptr())),
        call!("fmi3SetShiftFraction", fn(*const u32, usize, *const u64, *const u64), |f, c| f(c, ck10().as_ptr(), nc, [0].as_ptr(), [1].as_ptr())),
        call!("fmi3GetNumberOfVariableDependencies", fn(u32, *mut usize), |f, c| { let mut n = 0; f(c, out, &mut n) }),
        call!("fmi3GetVariableDependencies", fn(u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize), |f, c| {
            let n = dependencies_of(out, c);
            let (mut a, mut b, mut d, mut k) = (vec![0; n], vec![0; n], vec![0; n], vec![0; n]);
            f(c, out, a.as_mut_ptr(), b.as_mut_ptr(), d.as_mut_ptr(), k.as_mut_ptr(), n)
        }),
        call!("fmi3GetFMUState", fn(*mut *mut c_void), |f, c| {
            let mut s = std::ptr::null_mut();
            let r = f(c, &mut s);
            free_state(c, s);
            r
        }),
        call!("fmi3SetFMUState", fn(*mut c_void), |f, c| with_state(c, |s| f(c, *s))),
        call!("fmi3FreeFMUState", fn(*mut *mut c_void), |f, c| with_state(c, |s| f(c, s))),
        call!("fmi3SerializedFMUStateSize", fn(*mut c_void, *mut usize), |f, c| with_state(c, |s| { let mut n = 0; f(c, *s, &mut n) })),
        call!("fmi3SerializeFMUState", fn(*mut c_void, *mut u8, usize), |f, c| with_state(c, |s| { let mut b = [0u8; 4096]; f(c, *s, b.as_mut_ptr(), b.len()) })),
        call!("fmi3DeserializeFMUState", fn(*const u8, usize, *mut *mut c_void), |f, c| {
            let bytes = Fmi3::load().serialized(c);
            let mut s = std::ptr::null_mut();
            let r = f(c, bytes.as_ptr(), bytes.len(), &mut s);
            free_state(c, s);
            r
        }),
        call!("fmi3GetDirectionalDerivative", fn(*const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize), |f, c| { let mut d = 0.0; f(c, &out, 1, &input, 1, &1.0, 1, &mut d, 1) }),
        call!("fmi3GetAdjointDerivative", fn(*const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize), |f, c| { let mut d = 0.0; f(c, &out, 1, &input, 1, &1.0, 1, &mut d, 1) }),
        call!("fmi3EnterConfigurationMode", fn(), |f, c| f(c)),
        call!("fmi3ExitConfigurationMode", fn(), |f, c| f(c)),
        call!("fmi3EvaluateDiscreteStates", fn(), |f, c| f(c)),
        call!("fmi3UpdateDiscreteStates", fn(*mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64), |f, c| {
            let mut b = [false; 5];
            let mut t = 0.0;
            let p = b.as_mut_ptr();
            f(c, p, p.add(1), p.add(2), p.add(3), p.add(4), &mut t)
        }),
        call!("fmi3EnterContinuousTimeMode", fn(), |f, c| f(c)),
        call!("fmi3CompletedIntegratorStep", fn(bool, *mut bool, *mut bool), |f, c| { let (mut a, mut b) = (false, false); f(c, true, &mut a, &mut b) }),
        call!("fmi3SetTime", fn(f64), |f, c| f(c, 0.0)),
        call!("fmi3SetContinuousStates", fn(*const f64, usize), |f, c| {
            // Finite states of the right number (no other call: a refused one would change the
            // state before the call under test).
            f(c, [0.1; 16].as_ptr(), nx)
        }),
        call!("fmi3GetContinuousStateDerivatives", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nx)),
        call!("fmi3GetEventIndicators", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nz)),
        call!("fmi3GetContinuousStates", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nx)),
        call!("fmi3GetNominalsOfContinuousStates", fn(*mut f64, usize), |f, c| f(c, [0.0; 16].as_mut_ptr(), nx)),
        call!("fmi3GetNumberOfEventIndicators", fn(*mut usize), |f, c| { let mut n = 0; f(c, &mut n) }),
        call!("fmi3GetNumberOfContinuousStates", fn(*mut usize), |f, c| { let mut n = 0; f(c, &mut n) }),
        call!("fmi3EnterStepMode", fn(), |f, c| f(c)),
        call!("fmi3GetOutputDerivatives", fn(*const u32, usize, *const i32, *mut f64, usize), |f, c| { let mut d = 0.0; f(c, &out, 1, &1, &mut d, 1) }),
        call!("fmi3DoStep", fn(f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64), |f, c| {
            // From the instance's time (the independent variable, readable in every state).
            let (mut a, mut b, mut e, mut t) = (false, false, false, 0.0);
            let get: unsafe extern "C" fn(Component, *const u32, usize, *mut f64, usize) -> c_int = lib().get("fmi3GetFloat64");
            let mut now = 0.0;
            get(c, &aero_models::helicopter::INFO.time, 1, &mut now, 1);
            f(c, now, 1e-3, true, &mut a, &mut b, &mut e, &mut t)
        }),
        call!("fmi3ActivateModelPartition", fn(u32, f64), |f, c| f(c, 1000, 0.0)),
    ]
}

/// The number of dependencies of `vr` as the instance reports it (allowed in every state).
fn dependencies_of(vr: u32, c: Component) -> usize {
    let f: unsafe extern "C" fn(Component, u32, *mut usize) -> c_int = unsafe { lib().get("fmi3GetNumberOfVariableDependencies") };
    let mut n = 0;
    unsafe { f(c, vr, &mut n) };
    n
}

fn free_state(c: Component, mut s: *mut c_void) {
    if !s.is_null() {
        let free: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int = unsafe { lib().get("fmi3FreeFMUState") };
        unsafe { free(c, &mut s) };
    }
}

/// Run `body` with a state taken from `c` itself (fmi3GetFMUState is allowed in every state);
/// freed afterwards unless `body` freed it.
fn with_state(c: Component, body: impl FnOnce(&mut *mut c_void) -> c_int) -> c_int {
    let fmi3 = Fmi3::load();
    let mut s = std::ptr::null_mut();
    unsafe {
        assert_eq!((fmi3.get_fmu_state)(c, &mut s), OK);
        let r = body(&mut s);
        free_state(c, s);
        r
    }
}

#[test]
fn every_fmi3_function_in_every_state_of_both_interfaces_and_every_model() {
    let fmi3 = Fmi3::load();
    let terminate: unsafe extern "C" fn(Component) -> c_int = unsafe { fmi3.lib.get("fmi3Terminate") };
    let mut checked = 0;
    let mut env = 700;
    for m in subjects() {
        for (me, events, states) in [(false, false, &CS_STATES[..]), (false, true, &CS_EVENT_STATES[..]), (true, false, &ME_STATES[..])] {
            for (name, call) in calls(&m) {
                for &s in states {
                    env += 1;
                    let c = instance_in(&fmi3, &m, me, events, s, env);
                    let before = messages(env).len();
                    let status = call(&fmi3.lib, c);
                    let new: Vec<_> = messages(env).into_iter().skip(before).collect();
                    let said = |text: &str| new.iter().any(|msg| msg.2.starts_with(name) && msg.2.contains(text));
                    let what = format!("{} {name} in {s:?} ({})", m.id, if me { "ME" } else if events { "CS with event mode" } else { "CS" });
                    // Refusals that come from the variable or the capability, not the state.
                    let fixed_after_init = name == "fmi3SetBoolean" && !matches!(s, Instantiated | InitializationMode);
                    let no_event_mode = name == "fmi3EnterEventMode" && s == StepMode && !events;
                    let no_derivatives = matches!(name, "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative") && !m.directional;
                    let refused = match expect(me, events, name, s) {
                        _ if not_provided(name) => {
                            assert_eq!(status, ERROR, "{what}");
                            assert!(said("not provided"), "{what}: {new:?}");
                            true
                        }
                        Expect::Works if fixed_after_init => {
                            assert_eq!(status, ERROR, "{what}: a fixed parameter after initialization");
                            assert!(said("cannot be set in state"), "{what}: {new:?}");
                            true
                        }
                        Expect::Works if no_derivatives => {
                            assert_eq!(status, ERROR, "{what}");
                            assert!(said("not provided: providesDirectionalDerivative is false"), "{what}: {new:?}");
                            true
                        }
                        Expect::Works if no_event_mode => {
                            assert_eq!(status, ERROR, "{what}");
                            assert!(said("eventModeUsed is false"), "{what}: {new:?}");
                            true
                        }
                        Expect::Works => {
                            assert!(!said("not allowed in state"), "{what} refused: {new:?}");
                            assert!(status == OK || status == DISCARD, "{what} returned {status}: {new:?}");
                            false
                        }
                        Expect::WrongState => {
                            assert_eq!(status, ERROR, "{what} must be refused");
                            assert!(said(&format!("not allowed in state {}", state_name(s))), "{what}: message must name function and state, got {new:?}");
                            true
                        }
                        Expect::WrongInterface => {
                            assert_eq!(status, ERROR, "{what} must be refused");
                            assert!(said("function; this instance was created for"), "{what}: {new:?}");
                            true
                        }
                    };
                    // fmi3Error: "the FMU is in state Terminated" (§2.2.4); fmi3Terminate, allowed
                    // in the running states only, tells.
                    if refused && s != Terminated {
                        let after = messages(env).len();
                        assert_eq!(unsafe { terminate(c) }, ERROR, "{what}: not in Terminated after fmi3Error");
                        assert!(messages(env)[after..].iter().any(|msg| msg.2.contains("fmi3Terminate: not allowed in state Terminated")), "{what}");
                    }
                    unsafe { (fmi3.free_instance)(c) };
                    checked += 1;
                }
            }
        }
    }
    // 75 functions less fmi3GetVersion, the three fmi3Instantiate* and fmi3FreeInstance.
    assert_eq!(checked, 3 * 70 * (CS_STATES.len() + CS_EVENT_STATES.len() + ME_STATES.len()));
}

#[test]
fn free_instance_works_in_every_state_and_null_is_ignored() {
    let fmi3 = Fmi3::load();
    let mut env = 9000;
    for m in subjects() {
        for (me, events, states) in [(false, false, &CS_STATES[..]), (false, true, &CS_EVENT_STATES[..]), (true, false, &ME_STATES[..])] {
            for &s in states {
                env += 1;
                let c = instance_in(&fmi3, &m, me, events, s, env);
                unsafe { assert_eq!((fmi3.set_debug_logging)(c, true, 0, std::ptr::null()), OK) };
                assert_freed(fmi3.lib, env, &format!("{} in {s:?}", m.id), || unsafe { (fmi3.free_instance)(c) });
            }
        }
    }
    assert_no_panic(fmi3.lib, "fmi3FreeInstance(NULL)", || unsafe { (fmi3.free_instance)(std::ptr::null_mut()) });
}

/// Scheduled Execution is not declared: NULL, with the reason logged; required intermediate
/// variables and an unknown token are refused likewise.
#[test]
fn what_the_fmus_do_not_declare_is_refused_at_instantiation() {
    let fmi3 = Fmi3::load();
    type Se = unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Option<common::fmi3::LogMessage>, *const c_void, *const c_void, *const c_void) -> Component;
    let se: Se = unsafe { fmi3.lib.get("fmi3InstantiateScheduledExecution") };
    let token = std::ffi::CString::new(fmu_core::fmi3::description::instantiation_token(&aero_models::helicopter::INFO)).unwrap();
    let env = 790;
    unsafe {
        let c = se(c"plant".as_ptr(), token.as_ptr(), std::ptr::null(), false, false, env as *mut c_void, Some(common::fmi3::record_log_message), std::ptr::null(), std::ptr::null(), std::ptr::null());
        assert!(c.is_null());
    }
    let vr = [aero_models::helicopter::U1];
    let name = c"plant";
    let with_intermediate = unsafe {
        (fmi3.instantiate_co_simulation)(name.as_ptr(), token.as_ptr(), std::ptr::null(), false, false, false, false, vr.as_ptr(), 1, env as *mut c_void, Some(common::fmi3::record_log_message), None)
    };
    assert!(with_intermediate.is_null());
    let bad_token = unsafe { (fmi3.instantiate_model_exchange)(name.as_ptr(), c"{0}".as_ptr(), std::ptr::null(), false, false, env as *mut c_void, Some(common::fmi3::record_log_message)) };
    assert!(bad_token.is_null());
    let msgs = messages(env);
    for text in ["fmi3InstantiateScheduledExecution: not provided", "requiredIntermediateVariables given", "unknown instantiationToken {0}"] {
        assert!(msgs.iter().any(|m| m.0 == ERROR && m.2.contains(text)), "{text}: {msgs:?}");
    }
}
