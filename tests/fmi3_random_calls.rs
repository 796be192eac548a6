//! The FMI 3.0 counterpart of tests/random_calls.rs: random sequences of calls to the exported
//! fmi3* functions of the real shared library (dlopen), with random and hostile arguments (NULL
//! pointers, unknown value references, NaN/Inf/huge values, nValues that do not match, absurd
//! times and step sizes, garbage state bytes), on the three models and both interfaces.
//!
//! Each call is held against the driver's shadow of the standard's state machine, the table of
//! tests/common/fmi3_states.rs (§2.3, §3.2, §4.2 of FMI 3.0) with the transitions of the same
//! sections: a call the table forbids must return fmi3Error and say why, one it allows must not
//! be refused for its state, and any fmi3Error leaves the instance in Terminated (§2.2.4, as
//! tests/fmi3_state_machine.rs holds). Instantiation must give an instance exactly for valid
//! arguments; a saved FMU state must restore exactly (the state saved again serializes to the
//! same bytes, the state machine's state and the clock's activation come back); the library's
//! own count of caught panics (`fmu_core_caught_panics`) must not move.
//!
//! The shadow also keeps the instance's time and its bounds (random_support `Times`: the start
//! and stop time, the second last completed integrator step, the last fmi3EnterEventMode) and,
//! for the sampled controller and AeroDAQ, the sample clock's schedule (`Samples`: t0, period,
//! the last sample), both restored with a saved FMU state. From them it predicts fmi3SetTime
//! (fmi3Error, with the bound named, before the floor or past the stop time) and fmi3SetClock
//! (an activation only at a tick, never where the clock does not tick), and prints how often it
//! judged each rule and abstained; the times of fmi3SetTime are drawn relative to those bounds
//! and ticks, so that the calls land on both sides of them.
//!
//! Nine in ten operations are made only where the table allows them (with arguments that may
//! still be hostile), and one operation leads on from the shadow's state, so that sequences get
//! past the refusals that end in Terminated and reach every state of the three machines.
//!
//! AERO_FMU_RANDOM_CASES sets the number of sequences (default 200 of 600 operations, about
//! 120 000 calls; the number is printed).

mod common;
#[path = "random_support/mod.rs"]
mod random_support;
/// The value reference of `time`, the same in the three models (checked in `model_description`).
const TIME: u32 = aero_models::helicopter::INFO.time;
use aero_fmu::by_identifier;
use aero_models::controller;
use common::fmi3::{Fmi3, LogMessage, record_log_message};
use common::fmi3_states::*;
use common::*;
use random_support::{FEW, MANY, TimeArg, Times, count_messages, real, stop_time, tallies, tally, time_arg, told, verdict};
use proptest::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::ffi::{CString, c_char, c_int, c_void};
use std::sync::Mutex;

const OPS_PER_CASE: usize = 600;
const SLOTS: usize = 6;
const IDS: [&str; 3] = ["Helicopter2DOF", "QuantizedAdaptiveController", "AeroDAQ"];
/// The FMUs declare hasEventMode = true: Co-Simulation with eventModeUsed is a valid request.
const CS_EVENT_MODE: bool = true;

/// How often each function returned each status, over all sequences.
static OUTCOMES: Mutex<BTreeMap<(&'static str, c_int), usize>> = Mutex::new(BTreeMap::new());
/// The states the shadows were in when called: (Model Exchange, eventModeUsed, state).
static VISITED: Mutex<BTreeSet<(bool, bool, &'static str)>> = Mutex::new(BTreeSet::new());

/// The states that more than 70 % of single sequences call in (random_support::FEW): all but
/// Co-Simulation's StepComplete with eventModeUsed and Model Exchange's ContinuousTimeMode.
const FEW_STATES: [(bool, bool, &str); 12] = [
    (false, false, "Instantiated"), (false, false, "InitializationMode"), (false, false, "StepComplete"), (false, false, "Terminated"),
    (false, true, "Instantiated"), (false, true, "InitializationMode"), (false, true, "EventMode"), (false, true, "Terminated"),
    (true, false, "Instantiated"), (true, false, "InitializationMode"), (true, false, "EventMode"), (true, false, "Terminated"),
];

/// How the importer asks for an instance: which interface, and what may be wrong with it.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Me,
    Cs,
    CsEventMode,
    /// Co-Simulation with one required intermediate variable (none has intermediateUpdate).
    CsIntermediate,
    Scheduled,
}

#[derive(Clone, Debug)]
enum Op {
    /// model 3: a wrong token, 4: a NULL token; name 0: fine, 1: NULL, 2: blank.
    Instantiate { model: u8, kind: Kind, name: u8, logger: bool, logging_on: bool },
    Free(usize),
    EnterInit { s: usize, tolerance: Option<f64>, start: f64, stop: Option<f64> },
    ExitInit(usize),
    EnterEventMode(usize),
    EnterContinuousTimeMode(usize),
    EnterStepMode(usize),
    Update(usize, bool),
    Terminate(usize),
    Reset(usize),
    SetFloat64 { s: usize, vrs: Refs, xs: Vec<f64>, n_values: i8, null: bool },
    GetFloat64 { s: usize, vrs: Refs, n_values: i8, null: bool },
    SetBoolean { s: usize, vrs: Refs, xs: Vec<u8>, n_values: i8 },
    GetBoolean { s: usize, vrs: Refs, n_values: i8 },
    /// A type without variables: fmi3GetInt32 or fmi3SetFloat32 with 0 or 1 references.
    Untyped(usize, bool, Option<u32>),
    DoStep { s: usize, t: f64, h: f64, null: bool },
    SetTime(usize, TimeArg),
    /// fmi3SetFloat64 of the sample clock's period (a fixed parameter; 0 stops the
    /// controller's clock), before initialization ends.
    SetPeriod(usize, f64),
    /// The states, and their number (None: the model's).
    SetStates(usize, Vec<f64>, Option<usize>),
    /// The ME getters (derivatives, indicators, states, nominals) with this length (None: the
    /// model's).
    MeArrays(usize, Option<usize>),
    CompletedIntegratorStep(usize, bool),
    /// An integrator's step in Continuous-Time Mode: fmi3SetTime (mostly a little ahead), then
    /// fmi3CompletedIntegratorStep if the time was taken.
    IntegratorStep(usize, TimeArg),
    Numbers(usize),
    GetState(usize),
    SetState(usize, usize),
    FreeState(usize),
    /// Save the state, change the instance (0: lead on, 1: the other way on, 2: the clock,
    /// 3: the inputs to `f64`), set the state back: what the importer reads is what it read.
    StateRoundTrip(usize, u8, f64),
    SerializeRoundTrip(usize, usize, bool),
    DeserializeGarbage(usize, Vec<u8>),
    Derivative { s: usize, adjoint: bool, unknowns: Refs, knowns: Refs, seed: Vec<f64>, n_seed: i8, n_sensitivity: i8 },
    Dependencies(usize, Refs, i8),
    /// 0: fmi3GetClock, 1: fmi3SetClock, 2: fmi3GetIntervalDecimal, 3: fmi3SetIntervalDecimal,
    /// 4: fmi3GetShiftDecimal; the clock references, the value.
    Clock(usize, u8, Vec<u32>, bool, f64),
    NotProvided(usize, u8),
    DebugLogging(usize, bool, u8),
    NullInstance(u8),
    /// The call that leads on from the instance's state as the shadow has it, with valid
    /// arguments (one of two where there are two ways on), so that sequences reach every state
    /// of the machines in spite of fmi3Error leading to Terminated.
    Advance(usize, bool),
}

/// Value references: random ones, or picks (by index) from one class of the instance's model,
/// resolved when the operation is applied, so that sequences reach calls that work.
#[derive(Clone, Debug)]
enum Refs {
    Random(Vec<u32>),
    Of(Class, Vec<usize>),
}

#[derive(Clone, Copy, Debug)]
enum Class {
    Inputs,
    Reals,
    Flags,
    /// State derivatives and outputs: the unknowns of the partial derivatives.
    Unknowns,
    /// States and inputs: the knowns.
    Knowns,
}

impl Refs {
    fn resolve(&self, model: Option<u8>) -> Vec<u32> {
        use fmu_core::variables::{Causality, Type};
        match (self, model) {
            (Refs::Random(v), _) => v.clone(),
            (Refs::Of(_, picks), None) => picks.iter().map(|&i| i as u32).collect(),
            (Refs::Of(class, picks), Some(m)) => {
                let info = by_identifier(IDS[m as usize]).unwrap();
                let of = |c: Causality| info.variables.iter().filter(move |v| v.causality == c && v.ty == Type::Float64).map(|v| v.vr);
                let list: Vec<u32> = match class {
                    Class::Inputs => of(Causality::Input).collect(),
                    Class::Reals => info.variables.iter().filter(|v| v.ty == Type::Float64).map(|v| v.vr).chain([TIME]).collect(),
                    Class::Flags => info.variables.iter().filter(|v| v.ty == Type::Boolean).map(|v| v.vr).collect(),
                    Class::Unknowns => info.derivatives.iter().copied().chain(of(Causality::Output)).collect(),
                    Class::Knowns => info.states.iter().copied().chain(of(Causality::Input)).collect(),
                };
                picks.iter().map(|&i| list[i % list.len()]).collect()
            }
        }
    }
}

fn refs(class: Class, max: usize) -> impl Strategy<Value = Refs> {
    prop_oneof![
        6 => prop::collection::vec(0..1000usize, 0..max).prop_map(move |p| Refs::Of(class, p)),
        1 => vrs(max).prop_map(Refs::Random),
    ]
}

/// Mostly values a model takes, sometimes hostile ones.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![12 => -1.0..1.0f64, 1 => real()]
}

/// Mostly the low references (inputs, states) of the models, the ones FMI 3.0 adds outside the
/// tables (the clock 1000, time 1001, event indicators 1002..), and unknown ones.
fn vr() -> impl Strategy<Value = u32> {
    prop_oneof![6 => 0..6u32, 6 => 0..110u32, 2 => 1000..1005u32, 1 => Just(u32::MAX), 1 => 110..100_000u32]
}

fn vrs(max: usize) -> impl Strategy<Value = Vec<u32>> {
    prop::collection::vec(vr(), 0..max)
}

/// nValues relative to nValueReferences: mostly equal.
fn n_delta() -> impl Strategy<Value = i8> {
    prop_oneof![40 => Just(0i8), 1 => Just(1), 1 => Just(-1)]
}

fn op() -> impl Strategy<Value = Op> {
    let slot = 0..SLOTS;
    let kind = prop_oneof![6 => Just(Kind::Cs), 6 => Just(Kind::Me), 4 => Just(Kind::CsEventMode), 1 => Just(Kind::CsIntermediate), 1 => Just(Kind::Scheduled)];
    let time = || prop_oneof![12 => Just(f64::NAN), 1 => real()];
    prop_oneof![
        3 => (prop_oneof![8 => 0..3u8, 1 => 3..5u8], kind, prop_oneof![18 => Just(0u8), 1 => 1..3u8], prop::bool::weighted(0.8), any::<bool>())
            .prop_map(|(model, kind, name, logger, logging_on)| Op::Instantiate { model, kind, name, logger, logging_on }),
        1 => slot.clone().prop_map(Op::Free),
        4 => (slot.clone(), prop::option::weighted(0.1, real()), prop_oneof![12 => Just(0.0), 1 => real()], stop_time())
            .prop_map(|(s, tolerance, start, stop)| Op::EnterInit { s, tolerance, start, stop: stop.of(start) }),
        4 => slot.clone().prop_map(Op::ExitInit),
        3 => slot.clone().prop_map(Op::EnterEventMode),
        3 => slot.clone().prop_map(Op::EnterContinuousTimeMode),
        3 => slot.clone().prop_map(Op::EnterStepMode),
        3 => (slot.clone(), prop::bool::weighted(0.05)).prop_map(|(s, null)| Op::Update(s, null)),
        1 => slot.clone().prop_map(Op::Terminate),
        3 => slot.clone().prop_map(Op::Reset),
        6 => (slot.clone(), refs(Class::Inputs, 6), prop::collection::vec(value(), 7), n_delta(), prop::bool::weighted(0.02))
            .prop_map(|(s, vrs, xs, n_values, null)| Op::SetFloat64 { s, vrs, xs, n_values, null }),
        6 => (slot.clone(), refs(Class::Reals, 6), n_delta(), prop::bool::weighted(0.02)).prop_map(|(s, vrs, n_values, null)| Op::GetFloat64 { s, vrs, n_values, null }),
        1 => (slot.clone(), refs(Class::Flags, 3), prop::collection::vec(prop_oneof![Just(0u8), Just(1), Just(2), Just(255)], 4), n_delta())
            .prop_map(|(s, vrs, xs, n_values)| Op::SetBoolean { s, vrs, xs, n_values }),
        1 => (slot.clone(), refs(Class::Flags, 3), n_delta()).prop_map(|(s, vrs, n_values)| Op::GetBoolean { s, vrs, n_values }),
        1 => (slot.clone(), any::<bool>(), prop::option::weighted(0.3, vr())).prop_map(|(s, g, v)| Op::Untyped(s, g, v)),
        10 => (slot.clone(), time(), prop_oneof![8 => 1e-4..0.02f64, 1 => 0.02..0.2f64, 1 => real()], prop::bool::weighted(0.02))
            .prop_map(|(s, t, h, null)| Op::DoStep { s, t, h, null }),
        6 => (slot.clone(), time_arg()).prop_map(|(s, t)| Op::SetTime(s, t)),
        3 => (slot.clone(), prop_oneof![3 => Just(0.0), 2 => Just(2.5e-3), 1 => Just(1e-3), 1 => Just(0.01), 1 => value()]).prop_map(|(s, x)| Op::SetPeriod(s, x)),
        2 => (slot.clone(), prop::collection::vec(prop_oneof![30 => -1.0..1.0f64, 1 => real()], 12), prop::option::weighted(0.1, 0..13usize))
            .prop_map(|(s, x, n)| Op::SetStates(s, x, n)),
        3 => (slot.clone(), prop::option::weighted(0.1, 0..13usize)).prop_map(|(s, n)| Op::MeArrays(s, n)),
        2 => (slot.clone(), prop::bool::weighted(0.05)).prop_map(|(s, null)| Op::CompletedIntegratorStep(s, null)),
        4 => (slot.clone(), prop_oneof![3 => Just(TimeArg::Ahead(2.5e-4)), 1 => time_arg()]).prop_map(|(s, t)| Op::IntegratorStep(s, t)),
        1 => slot.clone().prop_map(Op::Numbers),
        2 => slot.clone().prop_map(Op::GetState),
        2 => (slot.clone(), slot.clone()).prop_map(|(a, b)| Op::SetState(a, b)),
        1 => slot.clone().prop_map(Op::FreeState),
        3 => (slot.clone(), 0..4u8, value()).prop_map(|(s, k, x)| Op::StateRoundTrip(s, k, x)),
        1 => (slot.clone(), slot.clone(), any::<bool>()).prop_map(|(a, b, set)| Op::SerializeRoundTrip(a, b, set)),
        1 => (slot.clone(), prop::collection::vec(any::<u8>(), 0..200)).prop_map(|(s, b)| Op::DeserializeGarbage(s, b)),
        2 => (slot.clone(), any::<bool>(), refs(Class::Unknowns, 4), refs(Class::Knowns, 4), prop::collection::vec(value(), 5), n_delta(), n_delta())
            .prop_map(|(s, adjoint, unknowns, knowns, seed, n_seed, n_sensitivity)| Op::Derivative { s, adjoint, unknowns, knowns, seed, n_seed, n_sensitivity }),
        1 => (slot.clone(), refs(Class::Unknowns, 2), n_delta()).prop_map(|(s, v, d)| Op::Dependencies(s, v, d)),
        4 => (slot.clone(), 0..5u8, prop_oneof![16 => Just(vec![controller::SAMPLE_CLOCK]), 1 => Just(vec![]), 1 => vrs(3)], any::<bool>(), prop_oneof![4 => Just(1e-3), 1 => Just(0.0), 1 => real()])
            .prop_map(|(s, f, v, on, x)| Op::Clock(s, f, v, on, x)),
        // fmi3SetClock of the clock, mostly an activation.
        3 => (slot.clone(), prop::bool::weighted(0.75)).prop_map(|(s, on)| Op::Clock(s, 1, vec![controller::SAMPLE_CLOCK], on, 0.0)),
        1 => (slot.clone(), 0..3u8).prop_map(|(s, k)| Op::NotProvided(s, k)),
        1 => (slot.clone(), any::<bool>(), 0..8u8).prop_map(|(s, on, c)| Op::DebugLogging(s, on, c)),
        1 => (0..8u8).prop_map(Op::NullInstance),
        20 => (slot, any::<bool>()).prop_map(|(s, k)| Op::Advance(s, k)),
    ]
}

/// The driver's model of an instance: what it was made as, the state the standard's state
/// machine puts it in after the calls so far, and where its messages go.
#[derive(Clone, Copy, Debug)]
struct Shadow {
    model: u8,
    me: bool,
    event_mode_used: bool,
    state: S,
    env: Option<usize>,
    /// Error messages reach the logger (fmi3SetDebugLogging can switch logStatusError off).
    errors_logged: bool,
    /// Whether the controller's clock is active, where the standard says: inactive until
    /// fmi3SetClock in Event Mode, inactive again after fmi3UpdateDiscreteStates (§2.3 "Any
    /// Clock active during fmi3UpdateDiscreteStates must be deactivated by the FMU itself");
    /// None where the driver does not judge (after a change of mode).
    clock: Option<bool>,
    /// The time and how far fmi3SetTime may go (Model Exchange; the time in Co-Simulation too).
    times: Times,
    /// A model with a sample clock, after initialization: its schedule, which says where
    /// fmi3SetClock may activate it; None where the driver does not judge (before
    /// initialization, after an event update that did not work).
    samples: Option<Samples>,
}

/// The sample clock's ticks as the instance has them (crates/fmu-core/src/model.rs `SampleSchedule`, written
/// again from its documentation): sample k is due at t0 + k·period; `index` is the last taken;
/// the clock may be activated at the tick due (or late) and at the tick just taken, within a
/// billionth of the period.
#[derive(Clone, Copy, Debug)]
struct Samples {
    t0: f64,
    period: f64,
    index: f64,
}

impl Samples {
    fn next(&self) -> f64 {
        self.t0 + (self.index + 1.0) * self.period
    }

    fn last(&self) -> f64 {
        self.t0 + self.index * self.period
    }

    fn due(&self, t: f64) -> bool {
        t >= self.next() - 1e-9 * self.period
    }

    fn on_tick(&self, t: f64) -> bool {
        self.due(t) || (t - self.last()).abs() <= 1e-9 * self.period
    }

    /// An event update at t took the sample due: the index of the tick at or just before t.
    fn taken(&mut self, t: f64) {
        self.index = ((t - self.t0) / self.period + 1e-6).floor();
    }
}

impl Shadow {
    /// The clock's schedule where it ticks: Model Exchange and Co-Simulation with event mode,
    /// with a positive period (the controller's 0 is its continuous mode; AeroDAQ refuses 0).
    /// Some(None): it does not tick; None: not known.
    fn ticks(&self) -> Option<Option<Samples>> {
        let samples = self.samples?;
        Some(((self.me || self.event_mode_used) && samples.period > 0.0).then_some(samples))
    }
}

/// A saved FMU state as the driver knows it: whose it is, what it was saved in, its bytes.
#[derive(Clone, Debug)]
struct Saved {
    owner: Component,
    shadow: Shadow,
    bytes: Vec<u8>,
}

/// The functions the driver calls that `Fmi3` has no field for.
struct More {
    get_boolean: unsafe extern "C" fn(Component, *const u32, usize, *mut u8, usize) -> c_int,
    set_boolean: unsafe extern "C" fn(Component, *const u32, usize, *const u8, usize) -> c_int,
    get_int32: unsafe extern "C" fn(Component, *const u32, usize, *mut i32, usize) -> c_int,
    set_float32: unsafe extern "C" fn(Component, *const u32, usize, *const f32, usize) -> c_int,
    get_clock: unsafe extern "C" fn(Component, *const u32, usize, *mut bool) -> c_int,
    set_interval: unsafe extern "C" fn(Component, *const u32, usize, *const f64) -> c_int,
    get_shift: unsafe extern "C" fn(Component, *const u32, usize, *mut f64) -> c_int,
    reset: unsafe extern "C" fn(Component) -> c_int,
    set_debug_logging: unsafe extern "C" fn(Component, bool, usize, *const *const c_char) -> c_int,
    array: [(&'static str, unsafe extern "C" fn(Component, *mut f64, usize) -> c_int); 4],
    numbers: [(&'static str, unsafe extern "C" fn(Component, *mut usize) -> c_int); 2],
    not_provided: [(&'static str, unsafe extern "C" fn(Component) -> c_int); 3],
    enter_step_mode: unsafe extern "C" fn(Component) -> c_int,
    n_dependencies: unsafe extern "C" fn(Component, u32, *mut usize) -> c_int,
    dependencies: unsafe extern "C" fn(Component, u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize) -> c_int,
    scheduled: unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Option<LogMessage>, *const c_void, *const c_void, *const c_void) -> Component,
    caught_panics: extern "C" fn() -> u64,
}

impl More {
    fn load(lib: &Library) -> More {
        unsafe {
            More {
                get_boolean: lib.get("fmi3GetBoolean"),
                set_boolean: lib.get("fmi3SetBoolean"),
                get_int32: lib.get("fmi3GetInt32"),
                set_float32: lib.get("fmi3SetFloat32"),
                get_clock: lib.get("fmi3GetClock"),
                set_interval: lib.get("fmi3SetIntervalDecimal"),
                get_shift: lib.get("fmi3GetShiftDecimal"),
                reset: lib.get("fmi3Reset"),
                set_debug_logging: lib.get("fmi3SetDebugLogging"),
                array: ["fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators", "fmi3GetContinuousStates", "fmi3GetNominalsOfContinuousStates"]
                    .map(|f| (f, lib.get(f))),
                numbers: ["fmi3GetNumberOfContinuousStates", "fmi3GetNumberOfEventIndicators"].map(|f| (f, lib.get(f))),
                not_provided: ["fmi3EvaluateDiscreteStates", "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode"].map(|f| (f, lib.get(f))),
                enter_step_mode: lib.get("fmi3EnterStepMode"),
                n_dependencies: lib.get("fmi3GetNumberOfVariableDependencies"),
                dependencies: lib.get("fmi3GetVariableDependencies"),
                scheduled: lib.get("fmi3InstantiateScheduledExecution"),
                caught_panics: lib.get("fmu_core_caught_panics"),
            }
        }
    }
}

fn record(function: &'static str, status: c_int) {
    assert!((0..=4).contains(&status), "{function}: invalid fmi3Status {status}");
    *OUTCOMES.lock().unwrap().entry((function, status)).or_default() += 1;
}

/// `n` changed by `delta`, for nValues, nSeed, nSensitivity.
fn off(n: usize, delta: i8) -> usize {
    n.saturating_add_signed(delta as isize)
}

/// The standard's answer for `f` on instance `sh`: the shared table, and §4.2 where the table
/// leaves it to the instance: fmi3EnterEventMode "must not be called" in Co-Simulation unless
/// eventModeUsed was true.
fn expected(sh: &Shadow, f: &str) -> Expect {
    match expect(sh.me, sh.event_mode_used, f, sh.state) {
        Expect::Works if f == "fmi3EnterEventMode" && !sh.me && !sh.event_mode_used => Expect::WrongState,
        e => e,
    }
}

impl Op {
    /// The instance and the function an operation calls first, where it has both.
    fn first_call(&self) -> Option<(usize, &'static str)> {
        Some(match self {
            Op::EnterInit { s, .. } => (*s, "fmi3EnterInitializationMode"),
            Op::ExitInit(s) => (*s, "fmi3ExitInitializationMode"),
            Op::EnterEventMode(s) => (*s, "fmi3EnterEventMode"),
            Op::EnterContinuousTimeMode(s) => (*s, "fmi3EnterContinuousTimeMode"),
            Op::EnterStepMode(s) => (*s, "fmi3EnterStepMode"),
            Op::Update(s, _) => (*s, "fmi3UpdateDiscreteStates"),
            Op::Terminate(s) => (*s, "fmi3Terminate"),
            Op::SetFloat64 { s, .. } => (*s, "fmi3SetFloat64"),
            Op::SetBoolean { s, .. } => (*s, "fmi3SetBoolean"),
            Op::Untyped(s, false, _) => (*s, "fmi3SetFloat32"),
            Op::DoStep { s, .. } => (*s, "fmi3DoStep"),
            Op::SetTime(s, _) => (*s, "fmi3SetTime"),
            Op::SetPeriod(s, _) => (*s, "fmi3SetFloat64"),
            Op::SetStates(s, ..) => (*s, "fmi3SetContinuousStates"),
            Op::MeArrays(s, _) => (*s, "fmi3GetContinuousStateDerivatives"),
            Op::CompletedIntegratorStep(s, _) | Op::IntegratorStep(s, _) => (*s, "fmi3CompletedIntegratorStep"),
            Op::Numbers(s) => (*s, "fmi3GetNumberOfContinuousStates"),
            Op::Derivative { s, .. } => (*s, "fmi3GetDirectionalDerivative"),
            Op::SetState(s, _) => (*s, "fmi3SetFMUState"),
            Op::Clock(s, 0 | 1, ..) => (*s, "fmi3GetClock"),
            Op::Clock(s, 2 | 4, ..) => (*s, "fmi3GetIntervalDecimal"),
            Op::Clock(s, ..) => (*s, "fmi3SetIntervalDecimal"),
            _ => return None,
        })
    }
}

/// The states of `sh`'s state machine (the table's lists).
fn states_of(sh: &Shadow) -> &'static [S] {
    match (sh.me, sh.event_mode_used) {
        (true, _) => &ME_STATES,
        (false, false) => &CS_STATES,
        (false, true) => &CS_EVENT_STATES,
    }
}

/// May a state saved as `saved` be set on `sh`? A state of the same model and interface, in a
/// state that `sh`'s machine has (Event Mode is Co-Simulation's only with eventModeUsed).
fn fits(saved: &Shadow, sh: &Shadow) -> bool {
    saved.model == sh.model && saved.me == sh.me && states_of(sh).contains(&saved.state)
}

/// The importer's side of one random session: live instances and the states they saved.
struct Session<'a> {
    f: &'a Fmi3,
    m: &'a More,
    slots: [Component; SLOTS],
    shadows: [Option<Shadow>; SLOTS],
    states: [*mut c_void; SLOTS],
    saved: [Option<Saved>; SLOTS],
    next_env: usize,
    calls: usize,
}

impl Session<'_> {
    fn new<'a>(f: &'a Fmi3, m: &'a More) -> Session<'a> {
        Session { f, m, slots: [std::ptr::null_mut(); SLOTS], shadows: [None; SLOTS], states: [std::ptr::null_mut(); SLOTS], saved: Default::default(), next_env: 200_000, calls: 0 }
    }

    fn c(&self, s: usize) -> Component {
        self.slots[s % SLOTS]
    }

    fn shadow(&mut self, s: usize) -> Option<&mut Shadow> {
        self.shadows[s % SLOTS].as_mut()
    }

    /// Call `function` on slot `s` and hold the outcome against the state machine: a call the
    /// standard forbids must return fmi3Error and say why, an allowed one must not be refused
    /// for its state; any fmi3Error puts the shadow in Terminated. A NULL instance always gives
    /// fmi3Error.
    fn call(&mut self, s: usize, function: &'static str, f: impl FnOnce(Component) -> c_int) -> c_int {
        let c = self.c(s);
        let shadow = self.shadows[s % SLOTS];
        let before = shadow.and_then(|sh| sh.env).map(count_messages);
        let panics = (self.m.caught_panics)();
        let status = f(c);
        self.calls += 1;
        record(function, status);
        assert_eq!((self.m.caught_panics)(), panics, "{function} panicked inside the library ({shadow:?})");
        let Some(sh) = shadow else {
            assert_eq!(status, ERROR, "{function} on a NULL instance");
            return status;
        };
        let random_support::Told { messages: new, refused_for_state, said, .. } = told(function, sh.env, before, sh.errors_logged);
        assert!(status != ERROR || said, "{function} returned fmi3Error without a message ({sh:?})");
        match expected(&sh, function) {
            Expect::Works => assert!(!refused_for_state, "{function} in {:?} refused: {new:?}", sh.state),
            Expect::WrongState => assert_eq!(status, ERROR, "{function} in {:?} must be refused ({sh:?})", sh.state),
            Expect::WrongInterface => assert_eq!(status, ERROR, "{function} on a {} instance must be refused", if sh.me { "ME" } else { "CS" }),
        }
        if status == ERROR {
            self.moves(s, Terminated);
        }
        VISITED.lock().unwrap().insert((sh.me, sh.event_mode_used, state_name(sh.state)));
        status
    }

    fn moves(&mut self, s: usize, to: S) {
        if let Some(sh) = self.shadow(s) {
            sh.state = to;
        }
    }

    /// The shadow state becomes `to` if the call returned fmi3OK.
    fn moves_on_ok(&mut self, s: usize, status: c_int, to: S) {
        if status == OK {
            self.moves(s, to);
        }
    }

    /// The instance's time through the variable `time` (allowed in every live state, never
    /// refused): the right communication point of the common step.
    fn time_of(&self, c: Component) -> f64 {
        let mut t = f64::NAN;
        let r = unsafe { (self.f.get_float64)(c, &TIME, 1, &mut t, 1) };
        assert_eq!(r, OK, "reading time");
        t
    }

    fn instantiate(&mut self, model: u8, kind: Kind, name: u8, logger: bool, logging_on: bool) {
        let token = match model {
            0..3 => Some(CString::new(fmu_core::fmi3::description::instantiation_token(by_identifier(IDS[model as usize]).unwrap())).unwrap()),
            3 => Some(CString::new("{00000000-bad-token}").unwrap()),
            _ => None,
        };
        let token_p = token.as_ref().map_or(std::ptr::null(), |t| t.as_ptr());
        let name_p = [c"random".as_ptr(), std::ptr::null(), c" ".as_ptr()][name as usize];
        self.next_env += 1;
        let env = logger.then_some(self.next_env);
        let env_p = env.unwrap_or(0) as *mut c_void;
        let log = logger.then_some(record_log_message as LogMessage);
        let required = [controller::U[0]];
        let (c, function) = unsafe {
            match kind {
                Kind::Me => ((self.f.instantiate_model_exchange)(name_p, token_p, std::ptr::null(), false, logging_on, env_p, log), "fmi3InstantiateModelExchange"),
                Kind::Scheduled => (
                    (self.m.scheduled)(name_p, token_p, std::ptr::null(), false, logging_on, env_p, log, std::ptr::null(), std::ptr::null(), std::ptr::null()),
                    "fmi3InstantiateScheduledExecution",
                ),
                Kind::Cs | Kind::CsEventMode | Kind::CsIntermediate => {
                    let event_mode = matches!(kind, Kind::CsEventMode);
                    let n = matches!(kind, Kind::CsIntermediate) as usize;
                    let c = (self.f.instantiate_co_simulation)(name_p, token_p, std::ptr::null(), false, logging_on, event_mode, false, required.as_ptr(), n, env_p, log, None);
                    (c, "fmi3InstantiateCoSimulation")
                }
            }
        };
        self.calls += 1;
        let valid = model < 3
            && name == 0
            && match kind {
                Kind::Me | Kind::Cs => true,
                Kind::CsEventMode => CS_EVENT_MODE,
                Kind::CsIntermediate | Kind::Scheduled => false,
            };
        let what = format!("{function}(model {model}, {kind:?}, name {name}, logger {logger})");
        assert_eq!(!c.is_null(), valid, "{what}: {:?}", env.map(messages));
        if let Some(env) = env.filter(|_| c.is_null()) {
            assert!(messages(env).iter().any(|m| m.0 == ERROR && m.2.starts_with(function)), "{what}: NULL without a reason: {:?}", messages(env));
        }
        record(function, if c.is_null() { ERROR } else { OK });
        if c.is_null() {
            return;
        }
        match self.slots.iter().position(|s| s.is_null()) {
            Some(i) => {
                self.slots[i] = c;
                let (me, event_mode_used) = (matches!(kind, Kind::Me), matches!(kind, Kind::CsEventMode));
                self.shadows[i] = Some(Shadow { model, me, event_mode_used, state: Instantiated, env, errors_logged: true, clock: Some(false), times: Times::start(0.0, None), samples: None });
            }
            None => unsafe { (self.f.free_instance)(c) },
        }
    }

    /// Would the standard refuse `op`'s first call for the instance's state or interface (or is
    /// there no state to set)? A polite importer does not make it.
    fn refused(&self, op: &Op) -> bool {
        let no_state = matches!(op, Op::SetState(_, k) if self.states[k % SLOTS].is_null());
        no_state || op.first_call().is_some_and(|(s, f)| self.shadows[s % SLOTS].is_some_and(|sh| expected(&sh, f) != Expect::Works))
    }

    /// The calls whose status the shadow predicts go to an instance that can take them, if
    /// one can (counting on from the slot drawn): fmi3SetTime to a Model Exchange instance in
    /// Event or Continuous-Time Mode (an integrator's step to one in Continuous-Time Mode),
    /// fmi3SetClock to a clocked model's in Event Mode (its period to one not yet initialized). None:
    /// `op` as drawn.
    fn aim(&self, op: &Op) -> Option<Op> {
        let find = |s: usize, fits: &dyn Fn(&Shadow) -> bool| (0..SLOTS).map(|i| (s + i) % SLOTS).find(|&i| self.shadows[i].is_some_and(|sh| fits(&sh))).unwrap_or(s);
        match op {
            Op::SetTime(s, t) => Some(Op::SetTime(find(*s, &|sh| sh.me && matches!(sh.state, EventMode | ContinuousTimeMode)), *t)),
            Op::IntegratorStep(s, t) => Some(Op::IntegratorStep(find(*s, &|sh| sh.state == ContinuousTimeMode), *t)),
            Op::Clock(s, 1, v, on, x) => Some(Op::Clock(find(*s, &|sh| subjects()[sh.model as usize].clock.is_some() && sh.state == EventMode), 1, v.clone(), *on, *x)),
            Op::SetPeriod(s, x) => Some(Op::SetPeriod(find(*s, &|sh| subjects()[sh.model as usize].clock.is_some() && matches!(sh.state, Instantiated | InitializationMode)), *x)),
            _ => None,
        }
    }

    fn model(&self, s: usize) -> Option<u8> {
        self.shadows[s % SLOTS].map(|sh| sh.model)
    }

    /// The model's number of continuous states, or `n` if given.
    fn nx(&self, s: usize, n: Option<usize>) -> usize {
        n.unwrap_or_else(|| self.model(s).map_or(4, |m| subjects()[m as usize].states))
    }

    fn apply(&mut self, op: &Op) {
        let (f, m) = (self.f, self.m);
        unsafe {
            match op {
                Op::Instantiate { model, kind, name, logger, logging_on } => self.instantiate(*model, *kind, *name, *logger, *logging_on),
                Op::Free(s) => {
                    let c = self.c(*s);
                    self.drop_states_of(c);
                    (f.free_instance)(c);
                    self.calls += 1;
                    record("fmi3FreeInstance", OK);
                    self.slots[s % SLOTS] = std::ptr::null_mut();
                    self.shadows[s % SLOTS] = None;
                }
                Op::EnterInit { s, tolerance, start, stop } => {
                    let r = self.call(*s, "fmi3EnterInitializationMode", |c| {
                        (f.enter_initialization_mode)(c, tolerance.is_some(), tolerance.unwrap_or(f64::NAN), *start, stop.is_some(), stop.unwrap_or(f64::NAN))
                    });
                    self.moves_on_ok(*s, r, InitializationMode);
                    if r == OK {
                        let sh = self.shadow(*s).unwrap();
                        (sh.times, sh.samples) = (Times::start(*start, *stop), None);
                    }
                }
                Op::ExitInit(s) => {
                    let r = self.call(*s, "fmi3ExitInitializationMode", |c| (f.exit_initialization_mode)(c));
                    // §3.2: Model Exchange goes to Event Mode; §4.2: Co-Simulation without event
                    // mode to Step Mode.
                    let to = if self.shadows[s % SLOTS].is_some_and(|sh| sh.me || sh.event_mode_used) { EventMode } else { StepMode };
                    self.moves_on_ok(*s, r, to);
                    if r == OK {
                        let samples = self.schedule_at_start(*s);
                        let sh = self.shadow(*s).unwrap();
                        (sh.clock, sh.samples) = (None, samples);
                    }
                }
                Op::EnterEventMode(s) => {
                    let r = self.call(*s, "fmi3EnterEventMode", |c| (f.enter_event_mode)(c));
                    self.moves_on_ok(*s, r, EventMode);
                    if r == OK {
                        let sh = self.shadow(*s).unwrap();
                        sh.clock = None;
                        sh.times.event();
                    }
                }
                Op::EnterContinuousTimeMode(s) => {
                    let r = self.call(*s, "fmi3EnterContinuousTimeMode", |c| (f.enter_continuous_time_mode)(c));
                    self.moves_on_ok(*s, r, ContinuousTimeMode);
                    if r == OK {
                        self.shadow(*s).unwrap().clock = None;
                    }
                }
                Op::EnterStepMode(s) => {
                    let r = self.call(*s, "fmi3EnterStepMode", |c| (m.enter_step_mode)(c));
                    self.moves_on_ok(*s, r, StepMode);
                    if r == OK {
                        self.shadow(*s).unwrap().clock = None;
                    }
                }
                Op::Update(s, null) => {
                    let mut b = [true; 5];
                    let mut next = f64::NAN;
                    let p = if *null { std::ptr::null_mut() } else { b.as_mut_ptr() };
                    let r = self.call(*s, "fmi3UpdateDiscreteStates", |c| (f.update_discrete_states)(c, p, b.as_mut_ptr().add(1), b.as_mut_ptr().add(2), b.as_mut_ptr().add(3), b.as_mut_ptr().add(4), &mut next));
                    if r == OK || r == DISCARD {
                        // discreteStatesNeedUpdate, terminateSimulation (on Discard), nominals changed.
                        assert!(!b[0] && b[1] == (r == DISCARD) && !b[2], "fmi3UpdateDiscreteStates: {b:?} with status {r}");
                        assert!(!b[4] || next.is_finite(), "nextEventTime {next}");
                        self.shadow(*s).unwrap().clock = Some(false);
                    }
                    if let Some(sh) = self.shadow(*s) {
                        // The sample due is taken by an update that works; after one that does
                        // not, the driver does not judge the clock.
                        match sh.ticks() {
                            Some(Some(mut samples)) if r == OK => {
                                if samples.due(sh.times.time) {
                                    samples.taken(sh.times.time);
                                }
                                sh.samples = Some(samples);
                            }
                            Some(None) if r == OK => {}
                            _ => sh.samples = None,
                        }
                    }
                }
                Op::Terminate(s) => {
                    let r = self.call(*s, "fmi3Terminate", |c| (f.terminate)(c));
                    self.moves_on_ok(*s, r, Terminated);
                }
                Op::Reset(s) => {
                    let r = self.call(*s, "fmi3Reset", |c| (m.reset)(c));
                    if r == OK
                        && let Some(sh) = self.shadow(*s)
                    {
                        (sh.state, sh.errors_logged, sh.clock, sh.times, sh.samples) = (Instantiated, true, Some(false), Times::start(0.0, None), None);
                    }
                }
                Op::SetFloat64 { s, vrs, xs, n_values, null } => {
                    let vrs = &vrs.resolve(self.model(*s));
                    let n = off(vrs.len(), *n_values);
                    let p = if *null { std::ptr::null() } else { xs.as_ptr() };
                    let r = self.call(*s, "fmi3SetFloat64", |c| (f.set_float64)(c, vrs.as_ptr(), vrs.len(), p, n));
                    assert!(n == vrs.len() || r == ERROR, "nValues {n} for {} references accepted", vrs.len());
                }
                Op::GetFloat64 { s, vrs, n_values, null } => {
                    let vrs = &vrs.resolve(self.model(*s));
                    let mut out = vec![0.0; vrs.len() + 1];
                    let n = off(vrs.len(), *n_values);
                    let p = if *null { std::ptr::null_mut() } else { out.as_mut_ptr() };
                    let r = self.call(*s, "fmi3GetFloat64", |c| (f.get_float64)(c, vrs.as_ptr(), vrs.len(), p, n));
                    assert!(n == vrs.len() || r == ERROR, "nValues {n} for {} references accepted", vrs.len());
                    assert!(r != OK || out[..vrs.len()].iter().all(|x| x.is_finite()), "fmi3OK with a non-finite value: {out:?}");
                }
                Op::SetBoolean { s, vrs, xs, n_values } => {
                    let vrs = &vrs.resolve(self.model(*s));
                    let n = off(vrs.len(), *n_values);
                    let r = self.call(*s, "fmi3SetBoolean", |c| (m.set_boolean)(c, vrs.as_ptr(), vrs.len(), xs.as_ptr(), n));
                    assert!(n == vrs.len() || r == ERROR, "nValues {n} for {} references accepted", vrs.len());
                }
                Op::GetBoolean { s, vrs, n_values } => {
                    let vrs = &vrs.resolve(self.model(*s));
                    let mut out = vec![7u8; vrs.len() + 1];
                    let n = off(vrs.len(), *n_values);
                    let r = self.call(*s, "fmi3GetBoolean", |c| (m.get_boolean)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n));
                    assert!(n == vrs.len() || r == ERROR, "nValues {n} for {} references accepted", vrs.len());
                    assert!(r != OK || out[..vrs.len()].iter().all(|&b| b <= 1), "fmi3OK with a Boolean that is neither 0 nor 1: {out:?}");
                }
                Op::Untyped(s, getter, vr) => {
                    let (vrs, n) = (vr.as_slice(), vr.is_some() as usize);
                    let r = if *getter {
                        let mut x = [0i32];
                        self.call(*s, "fmi3GetInt32", |c| (m.get_int32)(c, vrs.as_ptr(), n, x.as_mut_ptr(), n))
                    } else {
                        self.call(*s, "fmi3SetFloat32", |c| (m.set_float32)(c, vrs.as_ptr(), n, [0.5f32].as_ptr(), n))
                    };
                    assert!(n == 0 || r == ERROR, "the models have no Int32 or Float32 variables");
                }
                Op::DoStep { s, t, h, null } => {
                    let c = self.c(*s);
                    // NaN stands for the right communication point, the common case.
                    let t = if t.is_nan() && !c.is_null() { self.time_of(c) } else { *t };
                    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
                    let before = if c.is_null() { f64::NAN } else { self.time_of(c) };
                    let e = if *null { std::ptr::null_mut() } else { &mut event as *mut bool };
                    let r = self.call(*s, "fmi3DoStep", |c| (f.do_step)(c, t, *h, true, e, &mut terminate, &mut early, &mut last));
                    if r == OK || r == DISCARD {
                        let events = self.shadows[s % SLOTS].unwrap().event_mode_used;
                        assert!((!event || (events && r == OK)) && !terminate && !early, "event handling (event mode: {events}), termination or early return: {event} {terminate} {early}");
                        let expected = if r == OK { t + *h } else { before };
                        assert_eq!(last.to_bits(), expected.to_bits(), "lastSuccessfulTime after status {r}");
                        self.moves(*s, StepMode);
                        self.shadow(*s).unwrap().times.time = expected;
                    }
                }
                Op::SetTime(s, arg) => self.set_time(*s, *arg),
                Op::SetPeriod(s, x) => {
                    let Some(sh) = self.shadows[s % SLOTS].filter(|sh| matches!(sh.state, Instantiated | InitializationMode)) else { return };
                    let Some(clock) = by_identifier(IDS[sh.model as usize]).unwrap().clock.as_ref() else { return };
                    self.call(*s, "fmi3SetFloat64", |c| (f.set_float64)(c, &clock.period, 1, x, 1));
                }
                Op::SetStates(s, x, n) => {
                    let n = self.nx(*s, *n);
                    self.call(*s, "fmi3SetContinuousStates", |c| (f.set_continuous_states)(c, x.as_ptr(), n));
                }
                Op::MeArrays(s, n) => {
                    let nx = self.nx(*s, *n);
                    let nz = n.unwrap_or_else(|| self.model(*s).map_or(0, |m| subjects()[m as usize].indicators));
                    for (name, g) in m.array {
                        let n = &if name == "fmi3GetEventIndicators" { nz } else { nx };
                        let mut buf = [0.5f64; 12];
                        let r = self.call(*s, name, |c| g(c, buf.as_mut_ptr(), *n));
                        assert!(r != OK || buf[..*n].iter().all(|x| x.is_finite()), "{name}: fmi3OK with {buf:?}");
                    }
                }
                Op::CompletedIntegratorStep(s, null) => {
                    let (mut enter, mut terminate) = (true, true);
                    let p = if *null { std::ptr::null_mut() } else { &mut enter as *mut bool };
                    let r = self.call(*s, "fmi3CompletedIntegratorStep", |c| (f.completed_integrator_step)(c, true, p, &mut terminate));
                    assert!(r != OK || (!enter && !terminate), "no step events: {enter} {terminate}");
                    if r == OK {
                        self.shadow(*s).unwrap().times.completed_step();
                    }
                }
                Op::IntegratorStep(s, t) => {
                    self.set_time(*s, *t);
                    if self.shadows[s % SLOTS].is_some_and(|sh| sh.state == ContinuousTimeMode) {
                        self.apply(&Op::CompletedIntegratorStep(*s, false));
                    }
                }
                Op::Numbers(s) => {
                    let sh = self.shadows[s % SLOTS];
                    for ((name, g), k) in m.numbers.into_iter().zip(0..) {
                        let mut n = usize::MAX;
                        let r = self.call(*s, name, |c| g(c, &mut n));
                        if r == OK {
                            // As documented in tests/common/mod.rs::subjects.
                            let subject = &subjects()[sh.unwrap().model as usize];
                            assert_eq!(n, [subject.states, subject.indicators][k], "{name}");
                        }
                    }
                }
                Op::GetState(s) => self.get_state(*s),
                Op::SetState(s, k) => {
                    let st = self.states[k % SLOTS];
                    let saved = self.saved[k % SLOTS].clone();
                    let r = self.call(*s, "fmi3SetFMUState", |c| (f.set_fmu_state)(c, st));
                    match (self.shadows[s % SLOTS], saved) {
                        (Some(sh), Some(saved)) => {
                            let fits = fits(&saved.shadow, &sh);
                            assert_eq!(r == OK, fits, "fmi3SetFMUState of a state of {:?} on {sh:?}: {:?}", saved.shadow, sh.env.map(messages).and_then(|m| m.last().cloned()));
                            if r == OK {
                                self.restored(*s, &saved);
                            }
                        }
                        _ => assert_eq!(r, ERROR, "fmi3SetFMUState with a NULL instance or state"),
                    }
                }
                Op::FreeState(k) => {
                    if self.saved[k % SLOTS].is_some() {
                        self.free_state(k % SLOTS);
                    }
                }
                Op::SerializeRoundTrip(s, k, set) => self.serialize_round_trip(*s, *k, *set),
                Op::StateRoundTrip(s, k, x) => self.state_round_trip(*s, *k, *x),
                Op::DeserializeGarbage(s, bytes) => {
                    let mut out = std::ptr::null_mut();
                    let r = self.call(*s, "fmi3DeserializeFMUState", |c| (f.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut out));
                    assert!(r == ERROR && out.is_null(), "random bytes were taken for an FMU state");
                }
                Op::Derivative { s, adjoint, unknowns, knowns, seed, n_seed, n_sensitivity } => {
                    let (unknowns, knowns) = (unknowns.resolve(self.model(*s)), knowns.resolve(self.model(*s)));
                    let (nu, nk) = (unknowns.len(), knowns.len());
                    let (seed_len, out_len) = if *adjoint { (nu, nk) } else { (nk, nu) };
                    let mut out = [0.0; 5];
                    let (ns, no) = (off(seed_len, *n_seed), off(out_len, *n_sensitivity));
                    let (name, g) = if *adjoint { ("fmi3GetAdjointDerivative", f.get_adjoint_derivative) } else { ("fmi3GetDirectionalDerivative", f.get_directional_derivative) };
                    let r = self.call(*s, name, |c| g(c, unknowns.as_ptr(), nu, knowns.as_ptr(), nk, seed.as_ptr(), ns, out.as_mut_ptr(), no));
                    assert!((ns == seed_len && no == out_len) || r == ERROR, "{name}: nSeed {ns}, nSensitivity {no} accepted for {nu} unknowns, {nk} knowns");
                }
                Op::Dependencies(s, vr, delta) => {
                    let vr = &vr.resolve(self.model(*s)).first().copied().unwrap_or(u32::MAX);
                    let mut n = usize::MAX;
                    let r = self.call(*s, "fmi3GetNumberOfVariableDependencies", |c| (m.n_dependencies)(c, *vr, &mut n));
                    if r == OK {
                        let k = off(n, *delta);
                        let (mut de, mut ind, mut ie, mut kinds) = (vec![0; k], vec![0; k], vec![0; k], vec![0; k]);
                        let r = self.call(*s, "fmi3GetVariableDependencies", |c| (m.dependencies)(c, *vr, de.as_mut_ptr(), ind.as_mut_ptr(), ie.as_mut_ptr(), kinds.as_mut_ptr(), k));
                        assert_eq!(r == OK, k == n, "fmi3GetVariableDependencies with nDependencies {k} of {n}");
                    }
                }
                Op::Clock(s, which, vrs, on, x) => self.clock(*s, *which, vrs, *on, *x),
                Op::NotProvided(s, k) => {
                    let (name, g) = m.not_provided[*k as usize];
                    let r = self.call(*s, name, |c| g(c));
                    assert_eq!(r, ERROR, "{name} is never allowed here");
                }
                Op::DebugLogging(s, on, cat) => {
                    let names = [c"logEvents".as_ptr(), c"logStatusError".as_ptr(), c"nonsense%s".as_ptr(), std::ptr::null()];
                    let n = (*cat as usize) % 5;
                    let r = self.call(*s, "fmi3SetDebugLogging", |c| (m.set_debug_logging)(c, *on, n.min(4), names.as_ptr()));
                    // No categories: every failure category on; the first two: logStatusError as asked.
                    if r == OK
                        && let Some(sh) = self.shadow(*s)
                    {
                        match n {
                            0 => sh.errors_logged = true,
                            2 => sh.errors_logged = *on,
                            _ => {}
                        }
                    }
                }
                Op::Advance(s, k) => {
                    let Some(sh) = self.shadows[s % SLOTS] else { return };
                    let s = *s;
                    let next = match (sh.state, *k) {
                        // Model Exchange: half of the runs with a stop time, which fmi3SetTime
                        // must not pass.
                        (Instantiated, _) => Op::EnterInit { s, tolerance: None, start: 0.0, stop: (sh.me && *k).then_some(1.0) },
                        (InitializationMode, _) => Op::ExitInit(s),
                        (EventMode, true) => Op::Update(s, false),
                        (EventMode, false) if sh.me => Op::EnterContinuousTimeMode(s),
                        (EventMode, false) => Op::EnterStepMode(s),
                        (ContinuousTimeMode, true) => Op::IntegratorStep(s, TimeArg::Ahead(2.5e-4)),
                        (ContinuousTimeMode, false) => Op::EnterEventMode(s),
                        (StepMode, true) | (StepMode, false) if !sh.event_mode_used => Op::DoStep { s, t: f64::NAN, h: 1e-3, null: false },
                        (StepMode, true) => Op::DoStep { s, t: f64::NAN, h: 5e-4, null: false },
                        (StepMode, false) => Op::EnterEventMode(s),
                        (Terminated, _) => Op::Reset(s),
                    };
                    self.apply(&next);
                }
                Op::NullInstance(k) => {
                    let n = std::ptr::null_mut();
                    let (mut x, mut b, mut t) = (0.0, false, 0.0);
                    let status = match k {
                        0 => (f.do_step)(n, 0.0, 1.0, true, &mut b, &mut b, &mut b, &mut t),
                        1 => (f.exit_initialization_mode)(n),
                        2 => (f.get_float64)(n, std::ptr::null(), 5, std::ptr::null_mut(), 5),
                        3 => (f.set_fmu_state)(n, std::ptr::null_mut()),
                        4 => (m.reset)(n),
                        5 => (f.get_interval_decimal)(n, &controller::SAMPLE_CLOCK, 1, &mut x, &mut 0),
                        6 => {
                            (f.free_instance)(n);
                            ERROR
                        }
                        _ => (f.free_fmu_state)(n, std::ptr::null_mut()),
                    };
                    self.calls += 1;
                    record("NULL instance", status);
                    assert_eq!(status, ERROR, "a NULL instance");
                }
            }
        }
    }

    fn clock(&mut self, s: usize, which: u8, vrs: &[u32], on: bool, x: f64) {
        let (f, m) = (self.f, self.m);
        let n = vrs.len();
        // Every reference is the instance's clock (the controller's or AeroDAQ's; vacuously so
        // for none).
        let is_clock = |sh: Option<Shadow>| vrs.iter().all(|&v| sh.is_some_and(|sh| subjects()[sh.model as usize].clock == Some(v)));
        let sh = self.shadows[s % SLOTS];
        unsafe {
            match which {
                0 => {
                    let mut out = vec![false; n];
                    let r = self.call(s, "fmi3GetClock", |c| (m.get_clock)(c, vrs.as_ptr(), n, out.as_mut_ptr()));
                    assert!(r == ERROR || is_clock(sh), "fmi3GetClock of {vrs:?} on {sh:?}");
                    if r == OK
                        && let Some(known) = sh.and_then(|sh| sh.clock)
                    {
                        assert!(out.iter().all(|&a| a == known), "fmi3GetClock gives {out:?}, the clock's activation is {known} ({sh:?})");
                    }
                }
                1 => {
                    let values = vec![on; n];
                    let before = sh.and_then(|sh| sh.env).map(count_messages);
                    let r = self.call(s, "fmi3SetClock", |c| (f.set_clock)(c, vrs.as_ptr(), n, values.as_ptr()));
                    assert!(r == ERROR || is_clock(sh), "fmi3SetClock of {vrs:?} on {sh:?}");
                    if let Some(sh) = sh
                        && n > 0
                        && is_clock(Some(sh))
                        && expected(&sh, "fmi3SetClock") == Expect::Works
                    {
                        let told = told("fmi3SetClock", sh.env, before, sh.errors_logged);
                        judge_set_clock(&sh, on, r, &told);
                    }
                    if r == OK && n > 0 {
                        self.shadow(s).unwrap().clock = Some(on);
                    }
                }
                2 => {
                    let (mut interval, mut qualifier) = (vec![f64::NAN; n], vec![0; n]);
                    let r = self.call(s, "fmi3GetIntervalDecimal", |c| (f.get_interval_decimal)(c, vrs.as_ptr(), n, interval.as_mut_ptr(), qualifier.as_mut_ptr()));
                    assert!(r == ERROR || is_clock(sh), "fmi3GetIntervalDecimal of {vrs:?} on {sh:?}");
                    if r == OK && n > 0 {
                        // The interval is the parameter sample_period (issue 9).
                        let period = {
                            let mut p = f64::NAN;
                            let vr = by_identifier(IDS[sh.unwrap().model as usize]).unwrap().clock.as_ref().unwrap().period;
                            assert_eq!((f.get_float64)(self.c(s), &vr, 1, &mut p, 1), OK);
                            p
                        };
                        assert!(interval.iter().all(|&i| i == period) && qualifier.iter().all(|q| [1, 2].contains(q)), "{interval:?} {qualifier:?} for sample_period {period}");
                    }
                }
                3 => {
                    let values = vec![x; n];
                    let r = self.call(s, "fmi3SetIntervalDecimal", |c| (m.set_interval)(c, vrs.as_ptr(), n, values.as_ptr()));
                    assert!(r == ERROR || is_clock(sh), "fmi3SetIntervalDecimal of {vrs:?} on {sh:?}");
                }
                _ => {
                    let mut shift = vec![f64::NAN; n];
                    let r = self.call(s, "fmi3GetShiftDecimal", |c| (m.get_shift)(c, vrs.as_ptr(), n, shift.as_mut_ptr()));
                    assert!(r != OK || shift.iter().all(|&x| x == 0.0), "{shift:?}");
                }
            }
        }
    }

    /// The bytes of state `st` as instance `c` serializes it, without the state machine's
    /// judgement (serializing is allowed in every state; used only where it must work).
    fn bytes_of(&mut self, s: usize, st: *mut c_void) -> Vec<u8> {
        let mut n = 0usize;
        let r = self.call(s, "fmi3SerializedFMUStateSize", |c| unsafe { (self.f.serialized_fmu_state_size)(c, st, &mut n) });
        assert_eq!(r, OK, "the size of a live state");
        let mut b = vec![0u8; n];
        let r = self.call(s, "fmi3SerializeFMUState", |c| unsafe { (self.f.serialize_fmu_state)(c, st, b.as_mut_ptr(), n) });
        assert_eq!(r, OK, "serializing a state whose size was given");
        b
    }

    fn get_state(&mut self, s: usize) {
        let c = self.c(s);
        let i = s % SLOTS;
        if self.saved[i].as_ref().is_some_and(|st| st.owner != c) {
            self.free_state(i);
        }
        let mut st = self.states[i];
        let r = self.call(s, "fmi3GetFMUState", |c| unsafe { (self.f.get_fmu_state)(c, &mut st) });
        self.states[i] = st;
        if r == OK {
            let shadow = self.shadows[i].expect("fmi3GetFMUState worked on a NULL instance");
            assert!(!st.is_null());
            let bytes = self.bytes_of(s, st);
            self.saved[i] = Some(Saved { owner: c, shadow, bytes });
        } else {
            // A refused call leaves a state handed back for reuse as it was.
            assert!(self.saved[i].is_none() || !st.is_null());
        }
    }

    /// After a state was set on slot `s`: the shadow is the saved one's (state machine, clock),
    /// and the instance saves again the very bytes that were saved.
    fn restored(&mut self, s: usize, saved: &Saved) {
        let sh = self.shadow(s).unwrap();
        (sh.state, sh.clock, sh.times, sh.samples) = (saved.shadow.state, saved.shadow.clock, saved.shadow.times, saved.shadow.samples);
        let mut again = std::ptr::null_mut();
        let r = self.call(s, "fmi3GetFMUState", |c| unsafe { (self.f.get_fmu_state)(c, &mut again) });
        assert_eq!(r, OK);
        let bytes = self.bytes_of(s, again);
        let c = self.c(s);
        let r = unsafe { (self.f.free_fmu_state)(c, &mut again) };
        self.calls += 1;
        record("fmi3FreeFMUState", r);
        assert!(bytes == saved.bytes, "the restored instance does not save what was saved ({:?})", saved.shadow);
    }

    /// What an importer can read of the instance that the calls so far determine: every
    /// input, state, parameter and the time, the flags, and in Event Mode the clock's activation
    /// (outputs are computed from these). None if a read was refused (the instance is then in
    /// Terminated, as the shadow has it).
    fn observe(&mut self, s: usize) -> Option<Vec<u64>> {
        use fmu_core::variables::{Causality, Type};
        let sh = self.shadows[s % SLOTS]?;
        let info = by_identifier(IDS[sh.model as usize]).unwrap();
        let reals: Vec<u32> = info.variables.iter().filter(|v| (v.ty == Type::Float64 && matches!(v.causality, Causality::Input | Causality::Parameter)) || info.states.contains(&v.vr))
            .map(|v| v.vr).chain([TIME]).collect();
        let flags: Vec<u32> = info.variables.iter().filter(|v| v.ty == Type::Boolean).map(|v| v.vr).collect();
        let (mut x, mut b) = (vec![0.0; reals.len()], vec![0u8; flags.len()]);
        let (f, m) = (self.f, self.m);
        let r = self.call(s, "fmi3GetFloat64", |c| unsafe { (f.get_float64)(c, reals.as_ptr(), reals.len(), x.as_mut_ptr(), reals.len()) });
        let q = self.call(s, "fmi3GetBoolean", |c| unsafe { (m.get_boolean)(c, flags.as_ptr(), flags.len(), b.as_mut_ptr(), flags.len()) });
        let mut seen: Vec<u64> = x.iter().map(|v| v.to_bits()).chain(b.iter().map(|&v| v as u64)).collect();
        if subjects()[sh.model as usize].clock.is_some() && sh.state == EventMode {
            let mut active = false;
            let r = self.call(s, "fmi3GetClock", |c| unsafe { (m.get_clock)(c, &controller::SAMPLE_CLOCK, 1, &mut active) });
            (r == OK).then_some(())?;
            seen.push(active as u64);
        }
        (r == OK && q == OK).then_some(seen)
    }

    /// fmi3SetTime at a time relative to what the shadow knows of the instance. Where the
    /// state allows the call, the shadow predicts whether the time is within its bounds; a
    /// refusal (fmi3Error) leaves the instance in Terminated, as `call` has it.
    fn set_time(&mut self, s: usize, arg: TimeArg) {
        let sh = self.shadows[s % SLOTS];
        let times = sh.map_or(Times::start(0.0, None), |sh| sh.times);
        let ticks = sh.and_then(|sh| sh.ticks()).flatten().map(|k| (k.t0, k.period, k.index));
        let t = times.resolve(arg, ticks);
        let before = sh.and_then(|sh| sh.env).map(count_messages);
        let r = self.call(s, "fmi3SetTime", |c| unsafe { (self.f.set_time)(c, t) });
        if let Some(sh) = sh
            && expected(&sh, "fmi3SetTime") == Expect::Works
        {
            let told = told("fmi3SetTime", sh.env, before, sh.errors_logged);
            self.shadow(s).unwrap().times.judge_set_time(3, t, r, &told);
        }
    }

    /// After fmi3ExitInitializationMode: a model with a sample clock starts its schedule at
    /// the start time, with the period its parameter has now (fixed from here on; set before by
    /// fmi3SetFloat64 or fmi3SetIntervalDecimal, or the default).
    fn schedule_at_start(&self, s: usize) -> Option<Samples> {
        let sh = self.shadows[s % SLOTS]?;
        let clock = by_identifier(IDS[sh.model as usize]).unwrap().clock.as_ref()?;
        let mut period = f64::NAN;
        let r = unsafe { (self.f.get_float64)(self.c(s), &clock.period, 1, &mut period, 1) };
        assert_eq!(r, OK, "reading the sample period");
        Some(Samples { t0: sh.times.time, period, index: 0.0 })
    }

    fn state_round_trip(&mut self, s: usize, k: u8, x: f64) {
        let i = s % SLOTS;
        let c = self.c(s);
        if c.is_null() {
            return;
        }
        self.get_state(s);
        let Some(saved) = self.saved[i].clone().filter(|st| st.owner == c) else { return };
        let Some(before) = self.observe(s) else { return };
        let perturb = match k {
            0 | 1 => Op::Advance(s, k == 0),
            2 => Op::Clock(s, 1, vec![controller::SAMPLE_CLOCK], x > 0.0, 0.0),
            _ => Op::SetFloat64 { s, vrs: Refs::Of(Class::Inputs, (0..6).collect()), xs: vec![x; 7], n_values: 0, null: false },
        };
        self.apply(&perturb);
        let st = self.states[i];
        let r = self.call(s, "fmi3SetFMUState", |c| unsafe { (self.f.set_fmu_state)(c, st) });
        assert_eq!(r, OK, "setting the instance's own state back");
        self.restored(s, &saved);
        if let Some(after) = self.observe(s) {
            assert!(after == before, "after fmi3SetFMUState the instance reads otherwise than when the state was saved, in {:?} (after {perturb:?})", saved.shadow);
        }
    }

    fn serialize_round_trip(&mut self, s: usize, k: usize, set: bool) {
        let Some(saved) = self.saved[k % SLOTS].clone() else { return };
        if self.c(s).is_null() {
            return;
        }
        let f = self.f;
        // Another instance of the same FMU may serialize it (the state is the FMU's).
        let bytes = self.bytes_of(s, self.states[k % SLOTS]);
        assert!(bytes == saved.bytes, "the same state serializes to other bytes");
        let mut out = std::ptr::null_mut();
        let d = self.call(s, "fmi3DeserializeFMUState", |c| unsafe { (f.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut out) });
        let Some(sh) = self.shadows[s % SLOTS] else { return };
        let fits = fits(&saved.shadow, &sh);
        assert_eq!(d == OK, fits, "deserializing the bytes of a state of {:?} on {sh:?}: {:?}", saved.shadow, sh.env.map(messages).and_then(|m| m.last().cloned()));
        if out.is_null() {
            return;
        }
        assert!(self.bytes_of(s, out) == saved.bytes, "a deserialized state serializes to other bytes");
        if set {
            let r = self.call(s, "fmi3SetFMUState", |c| unsafe { (f.set_fmu_state)(c, out) });
            assert_eq!(r, OK, "setting a deserialized state of the same model and interface");
            self.restored(s, &saved);
        }
        let c = self.c(s);
        let r = unsafe { (f.free_fmu_state)(c, &mut out) };
        self.calls += 1;
        record("fmi3FreeFMUState", r);
        assert_eq!(r, OK);
    }

    fn free_state(&mut self, i: usize) {
        let owner = self.saved[i].as_ref().expect("a state without an owner").owner;
        let s = self.slots.iter().position(|&c| c == owner).expect("the owner of a live state is alive");
        let mut st = self.states[i];
        let r = self.call(s, "fmi3FreeFMUState", |c| unsafe { (self.f.free_fmu_state)(c, &mut st) });
        assert_eq!(r, OK, "freeing a live state through its owner");
        assert!(st.is_null(), "fmi3FreeFMUState sets the pointer to NULL");
        self.states[i] = st;
        self.saved[i] = None;
    }

    /// States are freed through the instance that made them, before it goes.
    fn drop_states_of(&mut self, c: Component) {
        for i in 0..SLOTS {
            if self.saved[i].as_ref().is_some_and(|st| st.owner == c) {
                self.free_state(i);
            }
        }
    }

    fn end(mut self) -> usize {
        for i in 0..SLOTS {
            let c = self.slots[i];
            self.drop_states_of(c);
            unsafe { (self.f.free_instance)(c) };
        }
        assert!(self.states.iter().all(|s| s.is_null()), "a state outlived its instance");
        self.calls
    }
}

/// fmi3SetClock of the instance's clock in Event Mode: a deactivation always works, an
/// activation only at a tick (`Samples::on_tick`) and never where the clock does not tick;
/// where the shadow does not know the schedule it abstains.
fn judge_set_clock(sh: &Shadow, on: bool, status: c_int, told: &random_support::Told) {
    let t = sh.times.time;
    let (rule, reason) = match sh.ticks() {
        _ if !on => ("SetClock(false) in Event Mode: OK", None),
        None => return tally("SetClock(true): abstained, the schedule not known"),
        Some(None) => ("SetClock(true) where the clock does not tick: Error", Some("does not tick in this run".to_string())),
        Some(Some(k)) if k.on_tick(t) => ("SetClock(true) at a tick: OK", None),
        Some(Some(k)) => ("SetClock(true) between ticks: Error", Some(format!("activated at t = {t}, between its ticks at {} and {}", k.last(), k.next()))),
    };
    verdict(rule, "fmi3SetClock", status, if reason.is_some() { ERROR } else { OK }, reason.as_deref(), told, sh);
}

/// The rules of fmi3SetClock the shadow judges (`judge_set_clock`), each of which the default
/// number of sequences reaches.
const CLOCK_RULES: [(&str, u32); 4] = [
    ("SetClock(false) in Event Mode: OK", MANY), ("SetClock(true) where the clock does not tick: Error", MANY), ("SetClock(true) at a tick: OK", FEW),
    ("SetClock(true) between ticks: Error", MANY),
];

#[test]
fn random_fmi3_call_sequences_never_crash_and_follow_the_state_machine() {
    let fmi3 = Fmi3::load();
    let more = More::load(&fmi3.lib);
    let cases: u32 = std::env::var("AERO_FMU_RANDOM_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(200);
    // Shrinking a failing sequence of hundreds of calls runs it again and again; bounded, so
    // that a failure is reported within minutes instead of running into CI's time limit.
    let config = ProptestConfig { cases, failure_persistence: None, max_shrink_iters: 200, max_shrink_time: 120_000, ..ProptestConfig::default() };
    let calls = std::cell::Cell::new(0usize);
    let started = std::time::Instant::now();
    // Nine in ten operations are those of an importer that keeps to the state machine (their
    // arguments may still be hostile); the tenth is made whatever the state.
    proptest!(config, |(ops in prop::collection::vec((op(), prop::bool::weighted(0.9)), OPS_PER_CASE))| {
        let panics_before = (more.caught_panics)();
        let mut s = Session::new(&fmi3, &more);
        for (op, polite) in &ops {
            let aimed = s.aim(op);
            let op = aimed.as_ref().unwrap_or(op);
            if !(*polite && s.refused(op)) {
                s.apply(op);
            }
        }
        calls.set(calls.get() + s.end());
        LOG.lock().unwrap().clear();
        prop_assert_eq!((more.caught_panics)(), panics_before, "a panic was caught at the boundary");
    });
    let outcomes = OUTCOMES.lock().unwrap();
    eprintln!("{} calls in {cases} sequences of {OPS_PER_CASE} operations, {:.1} s", calls.get(), started.elapsed().as_secs_f64());
    eprintln!("outcomes (function, status) -> count: {outcomes:?}");
    let judged = tallies();
    let activations: usize = judged.iter().filter(|(r, _)| r.starts_with("SetClock(true)") && !r.contains("abstained")).map(|(_, n)| n).sum();
    eprintln!("the shadow judged (rule -> calls): {judged:?}");
    eprintln!("fmi3SetClock(true) in Event Mode: {activations} judged, {} abstained", judged.get("SetClock(true): abstained, the schedule not known").unwrap_or(&0));
    random_support::assert_judged(&random_support::SET_TIME_RULES, cases);
    random_support::assert_judged(&CLOCK_RULES, cases);
    // Three in four operations become calls, however few the sequences (558 a sequence of
    // 600 on average, 48 the standard deviation, 442 the fewest, counted over 150).
    assert!(calls.get() * 4 >= cases as usize * OPS_PER_CASE * 3, "{} calls", calls.get());
    // The states of the three machines (CS 4, CS with event mode 5, ME 5) called in.
    let visited = VISITED.lock().unwrap();
    if cases >= MANY {
        assert_eq!(visited.len(), CS_STATES.len() + CS_EVENT_STATES.len() + ME_STATES.len(), "{visited:?}");
    } else if cases >= FEW {
        for state in &FEW_STATES {
            assert!(visited.contains(state), "never called in {state:?} in {cases} sequences: {visited:?}");
        }
    }
    random_support::assert_reached(&outcomes, &[
        ("fmi3InstantiateModelExchange", OK, FEW), ("fmi3InstantiateCoSimulation", OK, FEW), ("fmi3InstantiateCoSimulation", ERROR, FEW),
        ("fmi3InstantiateScheduledExecution", ERROR, MANY), ("fmi3EnterInitializationMode", OK, FEW), ("fmi3ExitInitializationMode", OK, FEW),
        ("fmi3DoStep", OK, FEW), ("fmi3DoStep", ERROR, FEW), ("fmi3DoStep", DISCARD, MANY), ("fmi3GetFloat64", OK, FEW), ("fmi3SetFloat64", OK, FEW),
        ("fmi3SetFloat64", ERROR, FEW), ("fmi3GetBoolean", OK, FEW), ("fmi3SetBoolean", OK, FEW), ("fmi3GetFMUState", OK, FEW), ("fmi3SetFMUState", OK, FEW),
        ("fmi3SetFMUState", ERROR, FEW), ("fmi3DeserializeFMUState", OK, MANY), ("fmi3Terminate", OK, MANY), ("fmi3Reset", OK, FEW),
        ("fmi3EnterEventMode", OK, MANY), ("fmi3EnterContinuousTimeMode", OK, FEW), ("fmi3EnterStepMode", OK, MANY), ("fmi3UpdateDiscreteStates", OK, FEW),
        ("fmi3SetTime", OK, FEW), ("fmi3SetContinuousStates", OK, MANY), ("fmi3GetContinuousStateDerivatives", OK, FEW), ("fmi3GetEventIndicators", OK, FEW),
        ("fmi3CompletedIntegratorStep", OK, MANY), ("fmi3GetDirectionalDerivative", OK, MANY), ("fmi3GetAdjointDerivative", OK, MANY),
        ("fmi3GetVariableDependencies", OK, MANY), ("fmi3GetClock", OK, MANY), ("fmi3SetClock", OK, FEW), ("fmi3GetIntervalDecimal", OK, MANY),
        ("fmi3SetIntervalDecimal", OK, MANY), ("fmi3GetNumberOfEventIndicators", OK, MANY),
    ], cases);
}
