//! The FMI 2.0 Co-Simulation state machine (§4.2.4), table-driven: every exported function is
//! called in every reachable state, through the real shared library, and must either work or
//! return fmi2Error with a message that names the function and the state.

mod common;
use common::*;
use std::ffi::{c_char, c_int, c_void};

#[derive(Clone, Copy, Debug, PartialEq)]
enum S {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    EventMode,
    ContinuousTimeMode,
    Terminated,
}
use S::*;
const CS_STATES: [S; 5] = [Instantiated, InitializationMode, StepComplete, StepFailed, Terminated];
const ME_STATES: [S; 5] = [Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated];

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    Works,
    WrongState,
    WrongInterface,
}

const CS: c_int = 1;
const ME: c_int = 0;

/// The standard's tables (§4.2.4 for CS, §3.2.3 for ME) for the functions with a component.
fn expect(interface: c_int, f: &str, s: S) -> Expect {
    let me_only = matches!(f, "fmi2EnterEventMode" | "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" | "fmi2CompletedIntegratorStep"
        | "fmi2SetTime" | "fmi2SetContinuousStates" | "fmi2GetDerivatives" | "fmi2GetEventIndicators" | "fmi2GetContinuousStates"
        | "fmi2GetNominalsOfContinuousStates");
    let cs_only = matches!(f, "fmi2DoStep" | "fmi2GetStatus" | "fmi2GetRealStatus" | "fmi2GetIntegerStatus" | "fmi2GetBooleanStatus" | "fmi2GetStringStatus");
    if (me_only && interface == CS) || (cs_only && interface == ME) {
        return Expect::WrongInterface;
    }
    let running: &[S] = if interface == CS { &[StepComplete, StepFailed] } else { &[EventMode, ContinuousTimeMode] };
    let ok = match f {
        "fmi2SetDebugLogging" | "fmi2Reset" | "fmi2GetFMUstate" | "fmi2SetFMUstate" | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate" | "fmi2DeSerializeFMUstate" => true,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => s == Instantiated,
        "fmi2ExitInitializationMode" => s == InitializationMode,
        "fmi2Terminate" => running.contains(&s),
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" | "fmi2GetDirectionalDerivative" => {
            s == InitializationMode || s == Terminated || running.contains(&s)
        }
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => matches!(s, Instantiated | InitializationMode | StepComplete | EventMode | ContinuousTimeMode),
        "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives" => false, // not provided, see below
        "fmi2DoStep" => s == StepComplete,
        "fmi2CancelStep" => false, // only in StepInProgress, which synchronous steps never enter
        "fmi2GetStatus" | "fmi2GetRealStatus" | "fmi2GetIntegerStatus" | "fmi2GetBooleanStatus" | "fmi2GetStringStatus" => {
            matches!(s, StepComplete | StepFailed | Terminated)
        }
        "fmi2EnterEventMode" | "fmi2SetTime" => matches!(s, EventMode | ContinuousTimeMode),
        "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => s == EventMode,
        "fmi2CompletedIntegratorStep" | "fmi2SetContinuousStates" => s == ContinuousTimeMode,
        "fmi2GetDerivatives" => matches!(s, EventMode | ContinuousTimeMode | Terminated),
        "fmi2GetEventIndicators" | "fmi2GetContinuousStates" => matches!(s, InitializationMode | EventMode | ContinuousTimeMode | Terminated),
        "fmi2GetNominalsOfContinuousStates" => matches!(s, Instantiated | EventMode | ContinuousTimeMode | Terminated),
        other => panic!("{other} has no row in the table"),
    };
    if ok { Expect::Works } else { Expect::WrongState }
}

/// Capabilities the FMUs declare false: refused in every state with "not provided".
fn not_provided(f: &str) -> bool {
    matches!(f, "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives")
}

fn state_name(s: S) -> &'static str {
    match s {
        Instantiated => "Instantiated",
        InitializationMode => "InitializationMode",
        StepComplete => "StepComplete",
        StepFailed => "StepFailed",
        EventMode => "EventMode",
        ContinuousTimeMode => "ContinuousTimeMode",
        Terminated => "Terminated",
    }
}

/// A plant instance of `interface` driven into state `s`.
fn instance_in(fmi: &Fmi, interface: c_int, s: S, env: usize) -> Component {
    let c = if interface == CS { fmi.instantiate_cs("Helicopter2DOF", env) } else { fmi.instantiate_me("Helicopter2DOF", env) };
    assert!(!c.is_null());
    unsafe {
        if s == Instantiated {
            return c;
        }
        assert_eq!((fmi.setup)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((fmi.enter_init)(c), OK);
        if s == InitializationMode {
            return c;
        }
        assert_eq!((fmi.exit_init)(c), OK);
        match s {
            StepFailed => {
                assert_eq!(fmi.set(c, 0, 1e300), OK);
                assert_eq!((fmi.do_step)(c, 0.0, 1.0, 1), DISCARD);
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

type Call = Box<dyn Fn(&Library, Component) -> c_int>;

/// Every function with component argument, called with arguments valid in some state.
fn calls() -> Vec<(&'static str, Call)> {
    macro_rules! call {
        ($name:literal, fn($($t:ty),*), |$f:ident, $c:ident| $body:expr) => {
            ($name, Box::new(move |lib: &Library, $c: Component| {
                let $f: unsafe extern "C" fn(Component $(, $t)*) -> c_int = unsafe { lib.get($name) };
                #[allow(unused_unsafe)]
                unsafe { $body }
            }) as Call)
        };
    }
    let vr = [2u32];
    let flag_vr = [17u32];
    let input_vr = [0u32];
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
        call!("fmi2SetBoolean", fn(*const u32, usize, *const c_int), |f, c| f(c, flag_vr.as_ptr(), 0, &0)),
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
        call!("fmi2SetContinuousStates", fn(*const f64, usize), |f, c| f(c, [0.0; 4].as_ptr(), 4)),
        call!("fmi2GetDerivatives", fn(*mut f64, usize), |f, c| f(c, [0.0; 4].as_mut_ptr(), 4)),
        call!("fmi2GetEventIndicators", fn(*mut f64, usize), |f, c| f(c, std::ptr::null_mut(), 0)),
        call!("fmi2GetContinuousStates", fn(*mut f64, usize), |f, c| f(c, [0.0; 4].as_mut_ptr(), 4)),
        call!("fmi2GetNominalsOfContinuousStates", fn(*mut f64, usize), |f, c| f(c, [0.0; 4].as_mut_ptr(), 4)),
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
        assert_eq!((fmi.get_state)(c, &mut s), OK);
        let r = body(&mut s);
        if !s.is_null() {
            assert_eq!((fmi.free_state)(c, &mut s), OK);
        }
        r
    }
}

fn serialized(c: Component) -> Vec<u8> {
    let fmi = Fmi::load();
    let (mut s, mut n) = (std::ptr::null_mut(), 0);
    unsafe {
        assert_eq!((fmi.get_state)(c, &mut s), OK);
        assert_eq!((fmi.state_size)(c, s, &mut n), OK);
        let mut b = vec![0u8; n];
        assert_eq!((fmi.serialize)(c, s, b.as_mut_ptr() as *mut c_char, n), OK);
        assert_eq!((fmi.free_state)(c, &mut s), OK);
        b
    }
}

#[test]
fn every_function_in_every_state_of_both_interfaces() {
    let fmi = Fmi::load();
    let mut checked = 0;
    let mut env = 400;
    for (interface, states) in [(CS, CS_STATES), (ME, ME_STATES)] {
        for (name, call) in calls() {
            for s in states {
                env += 1;
                let c = instance_in(&fmi, interface, s, env);
                let before = messages(env).len();
                let status = call(&fmi.lib, c);
                let new: Vec<_> = messages(env).into_iter().skip(before).collect();
                let said = |text: &str| new.iter().any(|m| m.2.starts_with(name) && m.2.contains(text));
                let what = format!("{name} in {s:?} ({})", if interface == CS { "CS" } else { "ME" });
                match expect(interface, name, s) {
                    _ if not_provided(name) => {
                        assert_eq!(status, ERROR, "{what}");
                        assert!(said("not provided"), "{what}: {new:?}");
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
                unsafe { (fmi.free)(c) };
                checked += 1;
            }
        }
    }
    // 44 functions less the two without a component, fmi2Instantiate and fmi2FreeInstance.
    assert_eq!(checked, 2 * 40 * 5);
}

#[test]
fn free_instance_works_in_every_state_and_null_is_ignored() {
    let fmi = Fmi::load();
    for (interface, states) in [(CS, CS_STATES), (ME, ME_STATES)] {
        for s in states {
            let c = instance_in(&fmi, interface, s, 0);
            unsafe { (fmi.free)(c) };
        }
    }
    unsafe { (fmi.free)(std::ptr::null_mut()) };
}
