//! No call sequence and no argument crashes the host: random sequences of calls to the
//! exported C functions of the real shared library, with random and hostile arguments (NULL
//! pointers, unknown value references, NaN/Inf, absurd times and step sizes, invalid enums,
//! garbage state bytes). Every result must be a valid fmi2Status; the process must survive.
//!
//! Each call is held against the driver's shadow of the standard's state machine
//! (tests/common/states.rs): a call the standard forbids must return fmi2Error; one it allows
//! must not be refused for its state; a saved state must restore on an instance of the same
//! model and interface. Panics are counted by the library itself (`fmu_core_caught_panics`),
//! so that they are seen in instances without a logger too.
//!
//! In Model Exchange the shadow keeps the instance's time and its bounds (random_support
//! `Times`, restored with a saved state) and predicts fmi2SetTime: fmi2Error, with the bound
//! named, before the start time, the second last fmi2CompletedIntegratorStep or the last
//! fmi2EnterEventMode, or past a defined stop time; the times are drawn relative to the bounds.
//!
//! AERO_FMU_RANDOM_CASES sets the number of sequences (default 200 of 600 calls: 120 000 calls).

mod common;
#[path = "random_support/mod.rs"]
mod random_support;
use common::states::*;
use common::*;
use random_support::{TimeArg, Times, count_messages, real, stop_time, tallies, time_arg, told};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, c_void};
use std::sync::Mutex;

const CALLS_PER_CASE: usize = 600;

/// How often each function returned each status, over all sequences: the driver must have
/// reached the interesting states, not only been refused.
static OUTCOMES: Mutex<BTreeMap<(&'static str, c_int), usize>> = Mutex::new(BTreeMap::new());

#[derive(Clone, Debug)]
enum Op {
    Instantiate { model: u8, fmu_type: c_int, logger: u8, null_name: bool },
    Free(usize),
    Setup(usize, f64, bool, f64),
    EnterInit(usize),
    ExitInit(usize),
    Terminate(usize),
    Reset(usize),
    SetReal(usize, Vec<u32>, Vec<f64>, bool),
    GetReal(usize, Vec<u32>, bool),
    SetBoolean(usize, Vec<u32>, Vec<c_int>),
    GetBoolean(usize, Vec<u32>),
    GetInteger(usize, u32),
    DoStep(usize, f64, f64, bool),
    GetState(usize),
    SetState(usize, usize),
    SerializeRoundTrip(usize, usize),
    DeserializeGarbage(usize, Vec<u8>),
    Status(usize, c_int),
    DebugLogging(usize, bool, u8),
    NullComponent(u8),
    /// fmi2EnterEventMode or fmi2EnterContinuousTimeMode, then the Model Exchange functions
    /// once each, fmi2SetTime at the time given.
    ModelExchange(usize, u8, TimeArg),
    SetTime(usize, TimeArg),
    /// An integrator's step: fmi2SetTime (mostly a little ahead), fmi2CompletedIntegratorStep.
    IntegratorStep(usize, TimeArg),
}

/// Mostly the low value references the models use for inputs and states, so that sequences
/// reach steps with hostile inputs, not only unknown-reference refusals.
fn vr() -> impl Strategy<Value = u32> {
    prop_oneof![6 => 0..6u32, 6 => 0..100u32, 1 => Just(u32::MAX), 1 => 100..100_000u32]
}

fn op() -> impl Strategy<Value = Op> {
    let slot = 0..6usize;
    prop_oneof![
        2 => (0..4u8, prop_oneof![4 => Just(CS), 3 => Just(ME), 1 => -3..10], 0..5u8, prop::bool::weighted(0.05))
            .prop_map(|(model, fmu_type, logger, null_name)| Op::Instantiate { model, fmu_type, logger, null_name }),
        1 => slot.clone().prop_map(Op::Free),
        2 => (slot.clone(), prop_oneof![2 => real(), 1 => Just(0.0)], stop_time(), real()).prop_map(|(s, start, stop, junk)| match stop.of(start) {
            Some(stop) => Op::Setup(s, start, true, stop),
            None => Op::Setup(s, start, false, junk),
        }),
        3 => slot.clone().prop_map(Op::EnterInit),
        3 => slot.clone().prop_map(Op::ExitInit),
        1 => slot.clone().prop_map(Op::Terminate),
        1 => slot.clone().prop_map(Op::Reset),
        6 => (slot.clone(), prop::collection::vec(vr(), 0..6), prop::collection::vec(real(), 6), prop::bool::weighted(0.05))
            .prop_map(|(s, v, x, null)| Op::SetReal(s, v, x, null)),
        6 => (slot.clone(), prop::collection::vec(vr(), 0..6), prop::bool::weighted(0.05)).prop_map(|(s, v, null)| Op::GetReal(s, v, null)),
        1 => (slot.clone(), prop::collection::vec(vr(), 0..3), prop::collection::vec(-2..3 as c_int, 3)).prop_map(|(s, v, x)| Op::SetBoolean(s, v, x)),
        1 => (slot.clone(), prop::collection::vec(vr(), 0..3)).prop_map(|(s, v)| Op::GetBoolean(s, v)),
        1 => (slot.clone(), vr()).prop_map(|(s, v)| Op::GetInteger(s, v)),
        8 => (slot.clone(), prop_oneof![4 => Just(f64::NAN), 1 => real()], prop_oneof![4 => 1e-4..0.2f64, 1 => real()], any::<bool>())
            .prop_map(|(s, t, h, f)| Op::DoStep(s, t, h, f)),
        2 => slot.clone().prop_map(Op::GetState),
        2 => (slot.clone(), slot.clone()).prop_map(|(a, b)| Op::SetState(a, b)),
        1 => (slot.clone(), slot.clone()).prop_map(|(a, b)| Op::SerializeRoundTrip(a, b)),
        1 => (slot.clone(), prop::collection::vec(any::<u8>(), 0..200)).prop_map(|(s, b)| Op::DeserializeGarbage(s, b)),
        1 => (slot.clone(), -2..6 as c_int).prop_map(|(s, k)| Op::Status(s, k)),
        1 => (slot.clone(), any::<bool>(), 0..8u8).prop_map(|(s, on, c)| Op::DebugLogging(s, on, c)),
        1 => (0..6u8).prop_map(Op::NullComponent),
        1 => (slot.clone(), 0..10u8, time_arg()).prop_map(|(s, f, t)| Op::ModelExchange(s, f, t)),
        3 => (slot.clone(), time_arg()).prop_map(|(s, t)| Op::SetTime(s, t)),
        3 => (slot, prop_oneof![3 => Just(TimeArg::Ahead(2.5e-4)), 1 => time_arg()]).prop_map(|(s, t)| Op::IntegratorStep(s, t)),
    ]
}

/// The driver's own model of an instance: its interface, the state the standard's state
/// machine puts it in after the calls so far, and where its messages go (None: no logger).
#[derive(Clone, Copy, Debug)]
struct Shadow {
    model: u8,
    interface: c_int,
    state: S,
    env: Option<usize>,
    /// Error messages reach the logger (fmi2SetDebugLogging can switch logStatusError off).
    errors_logged: bool,
    /// The time and how far fmi2SetTime may go (Model Exchange).
    times: Times,
}

/// A saved FMU state as the driver knows it: whose model and interface, in which state.
#[derive(Clone, Copy, Debug)]
struct SavedState {
    owner: Component,
    model: u8,
    interface: c_int,
    state: S,
    times: Times,
}

/// The importer's side of one random session: live instances and the states they saved.
struct Session<'a> {
    fmi: &'a Fmi,
    slots: [Component; 6],
    shadows: [Option<Shadow>; 6],
    states: [*mut c_void; 6],
    saved: [Option<SavedState>; 6],
    next_env: usize,
    /// The library's own count of panics caught at its boundary.
    caught_panics: extern "C" fn() -> u64,
}

fn record(function: &'static str, status: c_int) {
    assert!((0..=4).contains(&status), "{function}: invalid fmi2Status {status}");
    *OUTCOMES.lock().unwrap().entry((function, status)).or_default() += 1;
}

impl Session<'_> {
    fn c(&self, s: usize) -> Component {
        self.slots[s % 6]
    }

    /// Call `function` on slot `s` and hold the outcome against the state machine: a call the
    /// standard forbids in the shadow state (or for the instance's interface) must return
    /// fmi2Error and say why; an allowed one must not be refused for its state. A NULL
    /// component always gives fmi2Error. Returns the status for the caller's transitions.
    fn call(&mut self, s: usize, function: &'static str, f: impl FnOnce(Component) -> c_int) -> c_int {
        let c = self.c(s);
        let shadow = self.shadows[s % 6];
        let before = shadow.and_then(|sh| sh.env).map(count_messages);
        let panics = (self.caught_panics)();
        let status = f(c);
        record(function, status);
        assert_eq!((self.caught_panics)(), panics, "{function} panicked inside the library ({shadow:?})");
        let Some(sh) = shadow else {
            assert_eq!(status, ERROR, "{function} on a NULL component");
            return status;
        };
        // tests/state_machine.rs checks the state messages themselves.
        let random_support::Told { messages: new, refused_for_state, said, .. } = told(function, sh.env, before, sh.errors_logged);
        match expect(sh.interface, function, sh.state) {
            Expect::Works => assert!(!refused_for_state, "{function} in {:?} refused: {new:?}", sh.state),
            Expect::WrongState => {
                assert_eq!(status, ERROR, "{function} in {:?} must be refused ({sh:?})", sh.state);
                assert!(said, "{function} in {:?}: {new:?}", sh.state);
            }
            Expect::WrongInterface => {
                assert_eq!(status, ERROR, "{function} on a {} instance must be refused", sh.interface);
                assert!(said, "{function}: {new:?}");
            }
        }
        status
    }

    /// The shadow state becomes `to` if the call returned `when`.
    fn moves(&mut self, s: usize, status: c_int, when: c_int, to: S) {
        if status == when
            && let Some(sh) = self.shadows[s % 6].as_mut()
        {
            sh.state = to;
        }
    }

    fn running_state(&self, s: usize) -> S {
        match self.shadows[s % 6] {
            Some(Shadow { interface: ME, .. }) => EventMode,
            _ => StepComplete,
        }
    }

    fn apply(&mut self, op: &Op) {
        let f = self.fmi;
        let lib = &f.lib;
        unsafe {
            match op {
                Op::Instantiate { model, fmu_type, logger, null_name } => {
                    let ids = ["Helicopter2DOF", "QuantizedAdaptiveController", "AeroDAQ"];
                    let guid = match *model {
                        3 => std::ffi::CString::new("{00000000-bad-guid}").unwrap(),
                        m => std::ffi::CString::new(fmu_core::model_description::guid(aero_fmu::by_identifier(ids[m as usize]).unwrap())).unwrap(),
                    };
                    // 0: no callback struct (must be refused), 1: a struct without a logger,
                    // otherwise the recording logger with an environment of this instance's own.
                    self.next_env += 1;
                    let env = (*logger >= 2).then_some(self.next_env);
                    let cb = Callbacks { logger: env.map(|_| record_logger()), allocate_memory: None, free_memory: None, step_finished: None, component_environment: env.unwrap_or(0) as *mut c_void };
                    let cbp = if *logger == 0 { std::ptr::null() } else { &cb as *const Callbacks };
                    let name = if *null_name { std::ptr::null() } else { c"random".as_ptr() };
                    let c = (f.instantiate)(name, *fmu_type, guid.as_ptr(), std::ptr::null(), cbp, 0, 0);
                    let valid = *model < 3 && (*fmu_type == CS || *fmu_type == ME) && *logger != 0 && !*null_name;
                    assert_eq!(!c.is_null(), valid, "fmi2Instantiate(model {model}, type {fmu_type}, logger {logger}, null name {null_name})");
                    record("fmi2Instantiate", if c.is_null() { ERROR } else { OK });
                    if !c.is_null() {
                        if let Some(i) = self.slots.iter().position(|s| s.is_null()) {
                            self.slots[i] = c;
                            self.shadows[i] = Some(Shadow { model: *model, interface: *fmu_type, state: Instantiated, env, errors_logged: true, times: Times::start(0.0, None) });
                        } else {
                            (f.free_instance)(c);
                        }
                    }
                }
                Op::Free(s) => {
                    let c = self.c(*s);
                    self.drop_states_of(c);
                    (f.free_instance)(c);
                    record("fmi2FreeInstance", OK);
                    self.slots[s % 6] = std::ptr::null_mut();
                    self.shadows[s % 6] = None;
                }
                Op::Setup(s, start, defined, stop) => {
                    let r = self.call(*s, "fmi2SetupExperiment", |c| (f.setup_experiment)(c, 1, 1e-6, *start, *defined as c_int, *stop));
                    if r == OK {
                        self.shadows[s % 6].as_mut().unwrap().times = Times::start(*start, defined.then_some(*stop));
                    }
                }
                Op::EnterInit(s) => {
                    let r = self.call(*s, "fmi2EnterInitializationMode", |c| (f.enter_initialization_mode)(c));
                    self.moves(*s, r, OK, InitializationMode);
                }
                Op::ExitInit(s) => {
                    let r = self.call(*s, "fmi2ExitInitializationMode", |c| (f.exit_initialization_mode)(c));
                    let to = self.running_state(*s);
                    self.moves(*s, r, OK, to);
                }
                Op::Terminate(s) => {
                    let r = self.call(*s, "fmi2Terminate", |c| (f.terminate)(c));
                    self.moves(*s, r, OK, Terminated);
                }
                Op::Reset(s) => {
                    let r = self.call(*s, "fmi2Reset", |c| (f.reset)(c));
                    self.moves(*s, r, OK, Instantiated);
                    if r == OK
                        && let Some(sh) = self.shadows[s % 6].as_mut()
                    {
                        (sh.errors_logged, sh.times) = (true, Times::start(0.0, None));
                    }
                }
                Op::SetReal(s, vrs, xs, null) => {
                    let p = if *null { std::ptr::null() } else { xs.as_ptr() };
                    self.call(*s, "fmi2SetReal", |c| (f.set_real)(c, vrs.as_ptr(), vrs.len(), p));
                }
                Op::GetReal(s, vrs, null) => {
                    let mut out = vec![0.0; vrs.len()];
                    let p = if *null { std::ptr::null_mut() } else { out.as_mut_ptr() };
                    let r = self.call(*s, "fmi2GetReal", |c| (f.get_real)(c, vrs.as_ptr(), vrs.len(), p));
                    assert!(r != OK || out.iter().all(|x| x.is_finite()), "fmi2OK with a non-finite value");
                }
                Op::SetBoolean(s, vrs, xs) => {
                    self.call(*s, "fmi2SetBoolean", |c| (f.set_boolean)(c, vrs.as_ptr(), vrs.len(), xs.as_ptr()));
                }
                Op::GetBoolean(s, vrs) => {
                    let mut out = vec![0; vrs.len()];
                    let r = self.call(*s, "fmi2GetBoolean", |c| (f.get_boolean)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()));
                    assert!(r != OK || out.iter().all(|&b| b == 0 || b == 1), "fmi2OK with a Boolean that is neither 0 nor 1: {out:?}");
                }
                Op::GetInteger(s, vr) => {
                    let g: unsafe extern "C" fn(Component, *const u32, usize, *mut c_int) -> c_int = lib.get("fmi2GetInteger");
                    let mut x = 0;
                    let r = self.call(*s, "fmi2GetInteger", |c| g(c, vr, 1, &mut x));
                    assert_eq!(r, ERROR, "the models have no Integer variables");
                }
                Op::DoStep(s, t, h, no_prior) => {
                    let c = self.c(*s);
                    // NaN stands for "the right communication point", the common case.
                    let t = if t.is_nan() { current_time(f, c) } else { *t };
                    let r = self.call(*s, "fmi2DoStep", |c| (f.do_step)(c, t, *h, *no_prior as c_int));
                    self.moves(*s, r, OK, StepComplete);
                    self.moves(*s, r, DISCARD, StepFailed);
                }
                Op::GetState(s) => {
                    let c = self.c(*s);
                    let i = s % 6;
                    if !self.states[i].is_null() && self.saved[i].is_some_and(|st| st.owner != c) {
                        self.free_state(i);
                    }
                    let mut st = self.states[i];
                    let r = self.call(*s, "fmi2GetFMUstate", |c| (f.get_fmu_state)(c, &mut st));
                    self.states[i] = st;
                    if r == OK {
                        let sh = self.shadows[i].expect("fmi2GetFMUstate worked on a NULL component");
                        assert!(!st.is_null());
                        self.saved[i] = Some(SavedState { owner: c, model: sh.model, interface: sh.interface, state: sh.state, times: sh.times });
                    }
                }
                Op::SetState(s, k) => {
                    // Only states that are alive: a freed one would be the importer's bug.
                    let (st, saved) = (self.states[k % 6], self.saved[k % 6]);
                    let r = self.call(*s, "fmi2SetFMUstate", |c| (f.set_fmu_state)(c, st));
                    if let (Some(sh), Some(saved)) = (self.shadows[s % 6], saved) {
                        let fits = saved.model == sh.model && saved.interface == sh.interface;
                        assert_eq!(r == OK, fits, "fmi2SetFMUstate of a state of model {} / type {} on model {} / type {}: {:?}", saved.model, saved.interface, sh.model, sh.interface, sh.env.map(messages).and_then(|m| m.last().cloned()));
                        self.moves(*s, r, OK, saved.state);
                        if r == OK {
                            self.shadows[s % 6].as_mut().unwrap().times = saved.times;
                        }
                    } else {
                        assert_eq!(r, ERROR, "fmi2SetFMUstate with a NULL component or state");
                    }
                }
                Op::SerializeRoundTrip(s, k) => {
                    let st = self.states[k % 6];
                    let mut n = 0usize;
                    let r = self.call(*s, "fmi2SerializedFMUstateSize", |c| (f.serialized_fmu_state_size)(c, st, &mut n));
                    if r == OK {
                        let mut b = vec![0u8; n];
                        let w = self.call(*s, "fmi2SerializeFMUstate", |c| (f.serialize_fmu_state)(c, st, b.as_mut_ptr() as *mut c_char, n));
                        assert_eq!(w, OK, "serializing a state whose size was given");
                        let mut out = std::ptr::null_mut();
                        let d = self.call(*s, "fmi2DeSerializeFMUstate", |c| (f.deserialize_fmu_state)(c, b.as_ptr() as *const c_char, b.len(), &mut out));
                        let fits = match (self.shadows[s % 6], self.saved[k % 6]) {
                            (Some(sh), Some(saved)) => saved.model == sh.model && saved.interface == sh.interface,
                            _ => false,
                        };
                        assert_eq!(d == OK, fits, "deserializing bytes of a state of the same model and interface: {:?}", self.shadows[s % 6].and_then(|sh| sh.env).map(messages).and_then(|m| m.last().cloned()));
                        if !out.is_null() {
                            let c = self.c(*s);
                            record("fmi2FreeFMUstate", (f.free_fmu_state)(c, &mut out));
                        }
                    }
                }
                Op::DeserializeGarbage(s, bytes) => {
                    let mut out = std::ptr::null_mut();
                    let r = self.call(*s, "fmi2DeSerializeFMUstate", |c| (f.deserialize_fmu_state)(c, bytes.as_ptr() as *const c_char, bytes.len(), &mut out));
                    assert!(r == ERROR && out.is_null(), "random bytes were taken for an FMU state");
                }
                Op::Status(s, kind) => {
                    let g: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int = lib.get("fmi2GetStatus");
                    let r: unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int = lib.get("fmi2GetRealStatus");
                    let b: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int = lib.get("fmi2GetBooleanStatus");
                    let (mut i, mut x) = (0, 0.0);
                    self.call(*s, "fmi2GetStatus", |c| g(c, *kind, &mut i));
                    self.call(*s, "fmi2GetRealStatus", |c| r(c, *kind, &mut x));
                    self.call(*s, "fmi2GetBooleanStatus", |c| b(c, *kind, &mut i));
                }
                Op::DebugLogging(s, on, cat) => {
                    let names = [c"logEvents".as_ptr(), c"logStatusError".as_ptr(), c"nonsense%s".as_ptr(), std::ptr::null()];
                    let n = (*cat as usize) % 5;
                    let r = self.call(*s, "fmi2SetDebugLogging", |c| (f.set_debug_logging)(c, *on as c_int, n.min(4), names.as_ptr()));
                    // No categories: every failure category on; the first two: logStatusError as asked.
                    if r == OK
                        && let Some(sh) = self.shadows[s % 6].as_mut()
                    {
                        match n {
                            0 => sh.errors_logged = true,
                            2 => sh.errors_logged = *on,
                            _ => {}
                        }
                    }
                }
                Op::NullComponent(k) => {
                    let n = std::ptr::null_mut();
                    let status = match k {
                        0 => (f.do_step)(n, 0.0, 1.0, 0),
                        1 => (f.exit_initialization_mode)(n),
                        2 => (f.get_real)(n, std::ptr::null(), 5, std::ptr::null_mut()),
                        3 => (f.set_fmu_state)(n, std::ptr::null_mut()),
                        4 => (f.reset)(n),
                        _ => (f.free_fmu_state)(n, std::ptr::null_mut()),
                    };
                    record("NULL component", status);
                    assert_eq!(status, ERROR, "a NULL component");
                }
                Op::SetTime(s, t) => self.set_time(*s, *t),
                Op::IntegratorStep(s, t) => {
                    self.set_time(*s, *t);
                    self.completed_integrator_step(*s);
                }
                Op::ModelExchange(s, k, time) => {
                    let mut buf = [0.5f64; 12];
                    let n = [0, 2, 4, 11, 12][(*k as usize) % 5];
                    let name = ["fmi2EnterEventMode", "fmi2EnterContinuousTimeMode"][(*k % 2) as usize];
                    let g: unsafe extern "C" fn(Component) -> c_int = lib.get(name);
                    let r = self.call(*s, name, |c| g(c));
                    self.moves(*s, r, OK, if *k % 2 == 0 { EventMode } else { ContinuousTimeMode });
                    if r == OK && *k % 2 == 0 {
                        self.shadows[s % 6].as_mut().unwrap().times.event();
                    }
                    for name in ["fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates", "fmi2SetContinuousStates"] {
                        let d: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int = lib.get(name);
                        self.call(*s, name, |c| d(c, buf.as_mut_ptr(), n));
                    }
                    self.set_time(*s, *time);
                    let mut info = [0u64; 4];
                    let e: unsafe extern "C" fn(Component, *mut c_void) -> c_int = lib.get("fmi2NewDiscreteStates");
                    self.call(*s, "fmi2NewDiscreteStates", |c| e(c, info.as_mut_ptr() as *mut c_void));
                    self.completed_integrator_step(*s);
                    let dd: unsafe extern "C" fn(Component, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> c_int = lib.get("fmi2GetDirectionalDerivative");
                    let (unk, kn) = ([30u32, 2, 97], [2u32, 0, 5]);
                    let mut out = [0.0; 3];
                    self.call(*s, "fmi2GetDirectionalDerivative", |c| dd(c, unk.as_ptr(), (*k as usize) % 4, kn.as_ptr(), 3, [1.0, 0.5, -1.0].as_ptr(), out.as_mut_ptr()));
                }
            }
        }
    }

    /// fmi2SetTime at a time relative to what the shadow knows of the instance; where the
    /// state allows the call, the shadow predicts whether the time is within its bounds.
    fn set_time(&mut self, s: usize, arg: TimeArg) {
        let sh = self.shadows[s % 6];
        let t = sh.map_or(Times::start(0.0, None), |sh| sh.times).resolve(arg, None);
        let before = sh.and_then(|sh| sh.env).map(count_messages);
        let set: unsafe extern "C" fn(Component, f64) -> c_int = unsafe { self.fmi.lib.get("fmi2SetTime") };
        let r = self.call(s, "fmi2SetTime", |c| unsafe { set(c, t) });
        if let Some(sh) = sh
            && expect(sh.interface, "fmi2SetTime", sh.state) == Expect::Works
        {
            let told = told("fmi2SetTime", sh.env, before, sh.errors_logged);
            let shadow = self.shadows[s % 6].as_mut().unwrap();
            shadow.times.judge_set_time(2, t, r, &told);
            // A refused time the instance may not compute at ends the simulation (Terminated);
            // a time that is not a number is only a refused argument.
            if r == ERROR && t.is_finite() {
                shadow.state = Terminated;
            }
        }
    }

    fn completed_integrator_step(&mut self, s: usize) {
        let (mut a, mut b) = (0, 0);
        let ci: unsafe extern "C" fn(Component, c_int, *mut c_int, *mut c_int) -> c_int = unsafe { self.fmi.lib.get("fmi2CompletedIntegratorStep") };
        if self.call(s, "fmi2CompletedIntegratorStep", |c| unsafe { ci(c, 1, &mut a, &mut b) }) == OK {
            self.shadows[s % 6].as_mut().unwrap().times.completed_step();
        }
    }

    /// fmi2SetTime goes to a Model Exchange instance in Event or Continuous-Time Mode if there
    /// is one (counting on from the slot drawn), an integrator's step to one in Continuous-Time
    /// Mode, so that the shadow judges them. None: `op` as drawn.
    fn aim(&self, op: &Op) -> Option<Op> {
        let find = |s: usize, states: &[S]| (0..6).map(|i| (s + i) % 6).find(|&i| self.shadows[i].is_some_and(|sh| sh.interface == ME && states.contains(&sh.state))).unwrap_or(s);
        match op {
            Op::SetTime(s, t) => Some(Op::SetTime(find(*s, &[EventMode, ContinuousTimeMode]), *t)),
            Op::IntegratorStep(s, t) => Some(Op::IntegratorStep(find(*s, &[ContinuousTimeMode]), *t)),
            _ => None,
        }
    }

    fn free_state(&mut self, i: usize) {
        let owner = self.saved[i].expect("a state without an owner").owner;
        let r = unsafe { (self.fmi.free_fmu_state)(owner, &mut self.states[i]) };
        record("fmi2FreeFMUstate", r);
        assert_eq!(r, OK, "freeing a live state through its owner");
        assert!(self.states[i].is_null(), "fmi2FreeFMUstate sets the pointer to NULL");
        self.saved[i] = None;
    }

    /// Snapshots are freed through the instance that made them, before it goes.
    fn drop_states_of(&mut self, c: Component) {
        for i in 0..6 {
            if !self.states[i].is_null() && self.saved[i].is_some_and(|st| st.owner == c) {
                self.free_state(i);
            }
        }
    }

    fn end(mut self) {
        for i in 0..6 {
            let c = self.slots[i];
            self.drop_states_of(c);
            unsafe { (self.fmi.free_instance)(c) };
        }
        for i in 0..6 {
            if !self.states[i].is_null() {
                // Owner already freed above would be a bug in this driver.
                panic!("state {i} outlived its instance");
            }
        }
    }
}

fn current_time(f: &Fmi, c: Component) -> f64 {
    let mut t = 0.0;
    unsafe { (f.get_real_status)(c, 2, &mut t) };
    t
}

#[test]
fn random_call_sequences_never_crash_and_follow_the_state_machine() {
    let fmi = Fmi::load();
    // Counted by the library itself: a panic caught in an instance without a logger is seen too.
    let caught_panics: extern "C" fn() -> u64 = unsafe { fmi.lib.get("fmu_core_caught_panics") };
    let cases: u32 = std::env::var("AERO_FMU_RANDOM_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(200);
    // Shrinking a failing sequence of hundreds of calls runs it again and again; bounded, so
    // that a failure is reported within minutes instead of running into CI's time limit.
    let config = ProptestConfig { cases, failure_persistence: None, max_shrink_iters: 200, max_shrink_time: 120_000, ..ProptestConfig::default() };
    proptest!(config, |(ops in prop::collection::vec(op(), CALLS_PER_CASE))| {
        let panics_before = caught_panics();
        let mut s = Session { fmi: &fmi, slots: [std::ptr::null_mut(); 6], shadows: [None; 6], states: [std::ptr::null_mut(); 6], saved: [None; 6], next_env: 100_000, caught_panics };
        for op in &ops {
            let aimed = s.aim(op);
            s.apply(aimed.as_ref().unwrap_or(op));
        }
        s.end();
        LOG.lock().unwrap().clear();
        prop_assert_eq!(caught_panics(), panics_before, "a panic was caught at the boundary");
    });
    // The sequences reached every part of both state machines, not only refusals (a broken
    // driver or a library that refuses everything fails here), as far as their number lets
    // one expect: random_support::FEW says what the valgrind run's 8 are held to.
    let outcomes = OUTCOMES.lock().unwrap();
    eprintln!("outcomes (function, status) -> count: {outcomes:?}");
    let judged = tallies();
    eprintln!("the shadow judged (rule -> calls): {judged:?}");
    random_support::assert_judged(&random_support::SET_TIME_RULES, cases);
    use random_support::{FEW, MANY};
    random_support::assert_reached(&outcomes, &[
        ("fmi2ExitInitializationMode", OK, FEW), ("fmi2DoStep", OK, FEW), ("fmi2DoStep", ERROR, FEW), ("fmi2DoStep", DISCARD, MANY),
        ("fmi2GetReal", OK, FEW), ("fmi2SetReal", OK, FEW), ("fmi2SetReal", ERROR, FEW), ("fmi2GetFMUstate", OK, FEW), ("fmi2SetFMUstate", OK, FEW),
        ("fmi2SetFMUstate", ERROR, FEW), ("fmi2DeSerializeFMUstate", OK, MANY), ("fmi2Terminate", OK, MANY), ("fmi2Reset", OK, FEW),
        ("fmi2EnterContinuousTimeMode", OK, MANY), ("fmi2GetDerivatives", OK, MANY), ("fmi2NewDiscreteStates", OK, MANY),
    ], cases);
}
