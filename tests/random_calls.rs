//! No call sequence and no argument crashes the host: random sequences of calls to the
//! exported C functions of the real shared library, with random and hostile arguments (NULL
//! pointers, unknown value references, NaN/Inf, absurd times and step sizes, invalid enums,
//! garbage state bytes). Every result must be a valid fmi2Status; the process must survive.
//!
//! AERO_FMU_RANDOM_CASES sets the number of sequences (default 200 of 600 calls: 120 000 calls).

mod common;
use common::*;
use proptest::prelude::*;
use std::ffi::{c_char, c_int, c_void};
use std::sync::atomic::{AtomicUsize, Ordering};

const CALLS_PER_CASE: usize = 600;
static CALLS: AtomicUsize = AtomicUsize::new(0);

#[derive(Clone, Debug)]
enum Op {
    Instantiate { model: u8, fmu_type: c_int, with_logger: bool, null_name: bool },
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
    ModelExchange(usize, u8),
}

fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -50.0..50.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e-300),
        1 => Just(0.0),
    ]
}

fn vr() -> impl Strategy<Value = u32> {
    prop_oneof![8 => 0..100u32, 1 => Just(u32::MAX), 1 => 100..100_000u32]
}

fn op() -> impl Strategy<Value = Op> {
    let slot = 0..6usize;
    prop_oneof![
        2 => (0..3u8, prop_oneof![6 => Just(1), 1 => Just(0), 1 => -3..10], any::<bool>(), prop::bool::weighted(0.05))
            .prop_map(|(model, fmu_type, with_logger, null_name)| Op::Instantiate { model, fmu_type, with_logger, null_name }),
        1 => slot.clone().prop_map(Op::Free),
        2 => (slot.clone(), real(), any::<bool>(), real()).prop_map(|(s, a, d, b)| Op::Setup(s, a, d, b)),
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
        1 => (slot, 0..10u8).prop_map(|(s, f)| Op::ModelExchange(s, f)),
    ]
}

/// The importer's side of one random session: live instances and the states they saved.
struct Session<'a> {
    fmi: &'a Fmi,
    slots: [Component; 6],
    states: [*mut c_void; 6],
    state_owner: [Component; 6],
}

fn check(status: c_int) {
    CALLS.fetch_add(1, Ordering::Relaxed);
    assert!((0..=4).contains(&status), "invalid fmi2Status {status}");
}

impl Session<'_> {
    fn c(&self, s: usize) -> Component {
        self.slots[s % 6]
    }

    fn apply(&mut self, op: &Op) {
        let f = self.fmi;
        let lib = &f.lib;
        unsafe {
            match op {
                Op::Instantiate { model, fmu_type, with_logger, null_name } => {
                    let ids = ["Helicopter2DOF", "QuantizedAdaptiveController"];
                    let guid = match *model {
                        2 => std::ffi::CString::new("{00000000-bad-guid}").unwrap(),
                        m => std::ffi::CString::new(aero_fmu::model_description::guid(aero_fmu::models::by_identifier(ids[m as usize]).unwrap())).unwrap(),
                    };
                    let cb = Callbacks { logger: Some(record_logger()), allocate: std::ptr::null(), free: std::ptr::null(), step_finished: std::ptr::null(), env: std::ptr::null_mut() };
                    let cbp = if *with_logger { &cb as *const Callbacks } else { std::ptr::null() };
                    let name = if *null_name { std::ptr::null() } else { c"random".as_ptr() };
                    let c = (f.instantiate)(name, *fmu_type, guid.as_ptr(), std::ptr::null(), cbp, 0, 0);
                    CALLS.fetch_add(1, Ordering::Relaxed);
                    if !c.is_null() {
                        if let Some(i) = self.slots.iter().position(|s| s.is_null()) {
                            self.slots[i] = c;
                        } else {
                            (f.free)(c);
                        }
                    }
                }
                Op::Free(s) => {
                    let c = self.c(*s);
                    self.drop_states_of(c);
                    (f.free)(c);
                    CALLS.fetch_add(1, Ordering::Relaxed);
                    self.slots[s % 6] = std::ptr::null_mut();
                }
                Op::Setup(s, start, defined, stop) => check((f.setup)(self.c(*s), 1, 1e-6, *start, *defined as c_int, *stop)),
                Op::EnterInit(s) => check((f.enter_init)(self.c(*s))),
                Op::ExitInit(s) => check((f.exit_init)(self.c(*s))),
                Op::Terminate(s) => check((f.terminate)(self.c(*s))),
                Op::Reset(s) => check((f.reset)(self.c(*s))),
                Op::SetReal(s, vrs, xs, null) => {
                    let p = if *null { std::ptr::null() } else { xs.as_ptr() };
                    check((f.set_real)(self.c(*s), vrs.as_ptr(), vrs.len(), p));
                }
                Op::GetReal(s, vrs, null) => {
                    let mut out = vec![0.0; vrs.len()];
                    let p = if *null { std::ptr::null_mut() } else { out.as_mut_ptr() };
                    let r = (f.get_real)(self.c(*s), vrs.as_ptr(), vrs.len(), p);
                    check(r);
                    assert!(r != OK || out.iter().all(|x| x.is_finite()), "fmi2OK with a non-finite value");
                }
                Op::SetBoolean(s, vrs, xs) => check((f.set_boolean)(self.c(*s), vrs.as_ptr(), vrs.len(), xs.as_ptr())),
                Op::GetBoolean(s, vrs) => {
                    let mut out = vec![0; vrs.len()];
                    check((f.get_boolean)(self.c(*s), vrs.as_ptr(), vrs.len(), out.as_mut_ptr()));
                }
                Op::GetInteger(s, vr) => {
                    let g: unsafe extern "C" fn(Component, *const u32, usize, *mut c_int) -> c_int = lib.get("fmi2GetInteger");
                    let mut x = 0;
                    check(g(self.c(*s), vr, 1, &mut x));
                }
                Op::DoStep(s, t, h, no_prior) => {
                    let c = self.c(*s);
                    // NaN stands for "the right communication point", the common case.
                    let t = if t.is_nan() { current_time(f, c) } else { *t };
                    check((f.do_step)(c, t, *h, *no_prior as c_int));
                }
                Op::GetState(s) => {
                    let c = self.c(*s);
                    let i = s % 6;
                    if !self.states[i].is_null() && self.state_owner[i] != c {
                        self.free_state(i);
                    }
                    check((f.get_state)(c, &mut self.states[i]));
                    if !self.states[i].is_null() {
                        self.state_owner[i] = c;
                    }
                }
                Op::SetState(s, k) => {
                    let c = self.c(*s);
                    // Only states that are alive: a freed one would be the importer's bug.
                    let st = self.states[k % 6];
                    check((f.set_state)(c, st));
                }
                Op::SerializeRoundTrip(s, k) => {
                    let (c, st) = (self.c(*s), self.states[k % 6]);
                    let mut n = 0usize;
                    let r = (f.state_size)(c, st, &mut n);
                    check(r);
                    if r == OK {
                        let mut b = vec![0u8; n];
                        check((f.serialize)(c, st, b.as_mut_ptr() as *mut c_char, n));
                        let mut out = std::ptr::null_mut();
                        let d = (f.deserialize)(c, b.as_ptr() as *const c_char, b.len(), &mut out);
                        check(d);
                        if !out.is_null() {
                            check((f.free_state)(c, &mut out));
                        }
                    }
                }
                Op::DeserializeGarbage(s, bytes) => {
                    let mut out = std::ptr::null_mut();
                    let r = (f.deserialize)(self.c(*s), bytes.as_ptr() as *const c_char, bytes.len(), &mut out);
                    check(r);
                    assert!(r == ERROR && out.is_null(), "random bytes were taken for an FMU state");
                }
                Op::Status(s, kind) => {
                    let g: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int = lib.get("fmi2GetStatus");
                    let r: unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int = lib.get("fmi2GetRealStatus");
                    let b: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int = lib.get("fmi2GetBooleanStatus");
                    let (mut i, mut x) = (0, 0.0);
                    check(g(self.c(*s), *kind, &mut i));
                    check(r(self.c(*s), *kind, &mut x));
                    check(b(self.c(*s), *kind, &mut i));
                }
                Op::DebugLogging(s, on, cat) => {
                    let names = [c"logEvents".as_ptr(), c"logStatusError".as_ptr(), c"nonsense%s".as_ptr(), std::ptr::null()];
                    let n = (*cat as usize) % 5;
                    check((f.set_debug_logging)(self.c(*s), *on as c_int, n.min(4), names.as_ptr()));
                }
                Op::NullComponent(k) => {
                    let n = std::ptr::null_mut();
                    check(match k {
                        0 => (f.do_step)(n, 0.0, 1.0, 0),
                        1 => (f.exit_init)(n),
                        2 => (f.get_real)(n, std::ptr::null(), 5, std::ptr::null_mut()),
                        3 => (f.set_state)(n, std::ptr::null_mut()),
                        4 => (f.reset)(n),
                        _ => (f.free_state)(n, std::ptr::null_mut()),
                    });
                }
                Op::ModelExchange(s, k) => {
                    let c = self.c(*s);
                    let mut buf = [0.5f64; 12];
                    let n = [0, 2, 4, 11, 12][(*k as usize) % 5];
                    let name = ["fmi2EnterEventMode", "fmi2EnterContinuousTimeMode"][(*k % 2) as usize];
                    let g: unsafe extern "C" fn(Component) -> c_int = lib.get(name);
                    check(g(c));
                    for f in ["fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates", "fmi2SetContinuousStates"] {
                        let d: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int = lib.get(f);
                        check(d(c, buf.as_mut_ptr(), n));
                    }
                    let t: unsafe extern "C" fn(Component, f64) -> c_int = lib.get("fmi2SetTime");
                    check(t(c, *k as f64 * 0.01));
                    let mut info = [0u64; 4];
                    let e: unsafe extern "C" fn(Component, *mut c_void) -> c_int = lib.get("fmi2NewDiscreteStates");
                    check(e(c, info.as_mut_ptr() as *mut c_void));
                    let (mut a, mut b) = (0, 0);
                    let ci: unsafe extern "C" fn(Component, c_int, *mut c_int, *mut c_int) -> c_int = lib.get("fmi2CompletedIntegratorStep");
                    check(ci(c, 1, &mut a, &mut b));
                    let dd: unsafe extern "C" fn(Component, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> c_int = lib.get("fmi2GetDirectionalDerivative");
                    let (unk, kn) = ([30u32, 2, 97], [2u32, 0, 5]);
                    let mut out = [0.0; 3];
                    check(dd(c, unk.as_ptr(), (*k as usize) % 4, kn.as_ptr(), 3, [1.0, 0.5, -1.0].as_ptr(), out.as_mut_ptr()));
                }
            }
        }
    }

    fn free_state(&mut self, i: usize) {
        unsafe { check((self.fmi.free_state)(self.state_owner[i], &mut self.states[i])) };
        self.states[i] = std::ptr::null_mut();
    }

    /// Snapshots are freed through the instance that made them, before it goes.
    fn drop_states_of(&mut self, c: Component) {
        for i in 0..6 {
            if !self.states[i].is_null() && self.state_owner[i] == c {
                self.free_state(i);
            }
        }
    }

    fn end(mut self) {
        for i in 0..6 {
            let c = self.slots[i];
            self.drop_states_of(c);
            unsafe { (self.fmi.free)(c) };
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
fn random_call_sequences_never_crash() {
    let fmi = Fmi::load();
    let cases: u32 = std::env::var("AERO_FMU_RANDOM_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(200);
    let config = ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() };
    proptest!(config, |(ops in prop::collection::vec(op(), CALLS_PER_CASE))| {
        let mut s = Session { fmi: &fmi, slots: [std::ptr::null_mut(); 6], states: [std::ptr::null_mut(); 6], state_owner: [std::ptr::null_mut(); 6] };
        for op in &ops {
            s.apply(op);
        }
        s.end();
        let mut log = LOG.lock().unwrap();
        let panics: Vec<_> = log.iter().filter(|m| m.3.contains("panic caught")).cloned().collect();
        log.clear();
        drop(log);
        prop_assert!(panics.is_empty(), "a panic was caught at the boundary: {panics:?}");
    });
    let calls = CALLS.load(Ordering::Relaxed);
    eprintln!("{calls} calls into the FMU");
    assert!(calls as u64 >= cases as u64 * CALLS_PER_CASE as u64, "only {calls} calls");
}
