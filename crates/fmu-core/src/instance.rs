//! One FMU instance, whatever the FMI version: values and their refresh, argument checks,
//! stepping, events, FMU state, and the link to a model's equations. The state machines are
//! the skins' (`fmi2::machine`): each function checks its state there and makes its
//! transition, then calls in here with its own name for the messages. Everything here is
//! safe Rust; the `extern "C"` skins only convert arguments.

use crate::cosimulation::{self, Reached, Schedule};
use crate::fmu_state::Snapshot;
use crate::handle::Tagged;
use crate::logger::Logger;
use crate::model::{CoSimulation, Drive, EventUpdate, Model, SampleClock};
use crate::status::Status;
use crate::token::Token;
use crate::variables::{Access, Causality, SetPhase, Type, ValueReference};
use std::ffi::{CString, c_char};

/// The states an instance can be in. Which functions each allows, and the transitions between
/// them, are the skins' (FMI 2.0: Co-Simulation §4.2.4, Model Exchange §3.2.3, in
/// `fmi2::machine`; FMI 3.0 §2.3, §3.2, §4.2 in `fmi3::machine`). FMI 2.0's `StepInProgress`
/// and `StepCanceled` cannot occur: steps are synchronous. FMI 3.0's Step Mode is
/// `StepComplete` (the same state: between steps, ready for the next one; FMI 3.0 has no
/// StepFailed, a discarded step stays in it); Configuration, Reconfiguration and Intermediate
/// Update Mode cannot occur (no structural parameters, no intermediate update), and `Error`
/// is, in FMI 3.0, the state after a caught panic (fmi3Error otherwise leads to `Terminated`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepFailed = 1 << 3,
    Terminated = 1 << 4,
    Error = 1 << 5,
    EventMode = 1 << 6,
    ContinuousTimeMode = 1 << 7,
}

/// Which FMI version's functions created an instance; the other version's are refused on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    Fmi2 = 2,
    Fmi3 = 3,
}

/// Which interface an instance was created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl State {
    pub const ALL: [State; 8] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::Terminated,
        State::Error,
        State::EventMode,
        State::ContinuousTimeMode,
    ];

    /// The set of `states` as bits, for the skins' tables of allowed states.
    pub const fn mask(states: &[State]) -> u32 {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i] as u32;
            i += 1;
        }
        bits
    }

    /// Can an instance of `interface` be in this state?
    pub fn belongs_to(self, interface: Interface) -> bool {
        match self {
            State::StepComplete | State::StepFailed => interface == Interface::CoSimulation,
            // FMI 3.0 Co-Simulation with event mode has an Event Mode too.
            State::ContinuousTimeMode => interface == Interface::ModelExchange,
            _ => true,
        }
    }
}

#[repr(C)]
pub struct Instance<M: Model> {
    tag: u64,
    /// Set once by the skin that created the instance.
    pub version: Version,
    pub interface: Interface,
    /// FMI 3.0 Co-Simulation with eventModeUsed: samples at the clock's ticks in Event Mode.
    pub event_mode: bool,
    model: M,
    /// `Access::of` each variable, indexed by value reference.
    access: Box<[Access]>,
    /// Read and written by the skins' state machines only.
    pub state: State,
    time: f64,
    stop_time: Option<f64>,
    /// Model Exchange: how far back fmi2SetTime / fmi3SetTime may go.
    floor: TimeFloor,
    /// Parameters were written since calculated values were last derived.
    parameters_dirty: bool,
    /// The classes of calculated values that are out of date, in the bits of `Access`, so
    /// that a get tests each value reference against one byte: `DERIVED_VALUES` since inputs,
    /// states, parameters or time changed, `DERIVATIVES` as well, but the derivatives are
    /// computed only when asked for (Model Exchange, or a `der(...)` read), not on every step.
    stale: Access,
    logging_on: bool,
    /// FMI 3.0: the sample clock was activated by the importer in this Event Mode.
    clock_active: bool,
    /// FMI 3.0: the clock interval last reported with fmi3IntervalChanged, as bits.
    interval_reported: Option<u64>,
    /// `CoSimulation::FromModelExchange`: the next time event of the core's integration.
    schedule: Schedule,
    /// The model's event update asked to end the simulation (terminateSimulation).
    pub terminate_requested: bool,
    pub logger: Logger,
    /// The NUL-terminated copies of the Strings the last fmi2GetString / fmi3GetString
    /// returned, which stay valid until the next such call (FMI 3.0 §2.2.6.1). Last, so that
    /// the fields every call reads keep their places.
    strings: Vec<CString>,
}

pub type Outcome = Result<Status, Status>;

/// Model Exchange: the earliest time fmi2SetTime / fmi3SetTime may set. FMI 3.0 §3.2.1
/// (fmi3SetTime): "time must be larger or equal to startTime, the time at the second last call
/// to fmi3CompletedIntegratorStep, the time at the last call to fmi3EnterEventMode". FMI 2.0
/// §3.2.2 (fmi2CompletedIntegratorStep) says it in words: "it is not allowed to go back in
/// time over the previous fmi2CompletedIntegratorStep or the previous fmi2EnterEventMode
/// call", read as FMI 3.0 states it (the previous step of the one just completed), and the
/// start time, since initialization ends in Event Mode. The earliest time is kept as one
/// number and what set it, with the last completed step, which becomes a bound at the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeFloor {
    pub earliest: f64,
    pub since: Since,
    pub last_completed: Option<f64>,
}

/// Which rule set `TimeFloor::earliest`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Since {
    StartTime = 0,
    CompletedIntegratorStep = 1,
    EnterEventMode = 2,
}

impl TimeFloor {
    pub fn start(t: f64) -> TimeFloor {
        TimeFloor { earliest: t, since: Since::StartTime, last_completed: None }
    }

    fn raise(&mut self, t: f64, since: Since) {
        if t >= self.earliest {
            (self.earliest, self.since) = (t, since);
        }
    }

    fn completed_step(&mut self, t: f64) {
        if let Some(previous) = self.last_completed {
            self.raise(previous, Since::CompletedIntegratorStep);
        }
        self.last_completed = Some(t);
    }

    fn event(&mut self, t: f64) {
        self.raise(t, Since::EnterEventMode);
    }

    /// The message for a time before the floor, in the terms of the instance's version.
    fn refusal(&self, t: f64, version: Version) -> String {
        let (v, earliest) = (version as u8, self.earliest);
        match self.since {
            Since::StartTime => format!("time = {t} is before the start time {earliest}"),
            Since::CompletedIntegratorStep => format!(
                "time = {t} is before {earliest}, the time of the second last fmi{v}CompletedIntegratorStep: going back over a completed integrator step is not allowed"),
            Since::EnterEventMode => format!(
                "time = {t} is before {earliest}, the time of the last fmi{v}EnterEventMode: going back in time over an event is not allowed"),
        }
    }
}

// SAFETY: #[repr(C)] with the u64 tag first.
unsafe impl<M: Model> Tagged for Instance<M> {
    /// One tag per model, so that the exports can tell the model of a handle from its first
    /// word and dispatch to the code compiled for it.
    const TAG: u64 = crate::handle::tag_for("fmu-core instance", M::INFO.model_identifier);
}

impl<M: Model> Instance<M> {
    /// The FMI 2.0 GUID, which also names the model in its FMU states.
    pub const GUID: &'static str = Self::TOKENS[0].as_str();
    /// The model has array variables: a value reference may stand for several values.
    pub const HAS_ARRAYS: bool = M::INFO.has_arrays();

    /// The number of values `vr` stands for: its elements, 1 for a scalar or an unknown
    /// reference (which the checks refuse). A constant 1 for a model without arrays.
    #[inline]
    pub fn elements(vr: ValueReference) -> usize {
        if Self::HAS_ARRAYS { M::INFO.variable(vr).map_or(1, |v| v.elements()) } else { 1 }
    }

    /// FMI 2.0: refuse the arrays among `vrs`, which its description does not list (the
    /// FMI 3.0-only types are refused by their type).
    pub fn refuse_arrays(&self, function: &str, vrs: &[ValueReference]) -> Result<(), Status> {
        if !Self::HAS_ARRAYS {
            return Ok(());
        }
        match vrs.iter().find(|&&vr| M::INFO.variable(vr).is_some_and(|v| !v.dimensions.is_empty())) {
            Some(vr) => Err(self.fail(function, Status::Error, &format!("unknown value reference {vr}"))),
            None => Ok(()),
        }
    }

    /// The number of values `vrs` stand for (FMI 3.0's nValues).
    pub fn count_values(vrs: &[ValueReference]) -> usize {
        if Self::HAS_ARRAYS { vrs.iter().map(|&vr| Self::elements(vr)).sum() } else { vrs.len() }
    }

    /// The FMI 3.0 instantiationToken.
    pub const INSTANTIATION_TOKEN: &'static str = Self::TOKENS[1].as_str();
    const TOKENS: &'static [Token; 2] = &[Token::of(M::INFO, 2), Token::of(M::INFO, 3)];

    pub fn new(interface: Interface, logger: Logger, logging_on: bool) -> Self {
        let info = M::INFO;
        let inst = Instance {
            tag: Self::TAG,
            version: Version::Fmi2,
            interface,
            event_mode: false,
            model: Self::fresh_model(interface, false),
            access: Self::access_table(),
            state: State::Instantiated,
            time: 0.0,
            stop_time: None,
            floor: TimeFloor::start(0.0),
            parameters_dirty: true,
            stale: Access::CALCULATED,
            logging_on,
            clock_active: false,
            interval_reported: None,
            schedule: Schedule::default(),
            terminate_requested: false,
            logger,
            strings: Vec::new(),
        };
        inst.logger.log(Status::Ok, &format!("instantiated {} for {interface:?}", info.model_identifier));
        inst
    }

    /// `Access::of` each variable at its value reference, `Access::NONE` in the gaps.
    fn access_table() -> Box<[Access]> {
        let mut table = vec![Access::NONE; M::INFO.slots()];
        for v in M::INFO.variables {
            table[v.vr as usize] = Access::of(v);
        }
        table.into_boxed_slice()
    }

    fn fresh_model(interface: Interface, event_mode: bool) -> M {
        let mut model = M::new();
        model.configure(match (interface, event_mode) {
            (Interface::ModelExchange, _) => Drive::ModelExchange,
            (Interface::CoSimulation, false) => Drive::CoSimulation,
            (Interface::CoSimulation, true) => Drive::EventCoSimulation,
        });
        model
    }

    /// FMI 3.0 Co-Simulation with eventModeUsed, set once after instantiation.
    pub fn use_event_mode(&mut self) {
        self.event_mode = true;
        self.model = Self::fresh_model(self.interface, true);
    }

    /// Event mode of Co-Simulation: the next tick of the sample clock, which a step may reach
    /// but not pass.
    fn next_tick(&self) -> Option<(f64, f64)> {
        let clock = M::INFO.clock.as_ref().filter(|_| self.event_mode)?;
        let period = self.model.values()[clock.period as usize];
        Some((self.model.schedule()?.next(period), period))
    }

    /// Event mode of Co-Simulation: the last step ended at a tick of the sample clock, which the
    /// importer must handle in Event Mode (fmi3DoStep's eventHandlingNeeded).
    pub fn at_tick(&self) -> bool {
        self.next_tick().is_some_and(|(tick, period)| self.time >= tick - 1e-9 * period)
    }

    /// Log `message` with `status` for `function` and return the status.
    pub fn fail(&self, function: &str, status: Status, message: &str) -> Status {
        self.logger.log(status, &format!("{function}: {message}"));
        status
    }

    /// The check that opens every function of one interface only: the instance must be of it.
    #[inline]
    pub fn check_for(&self, function: &str, interface: Interface, mask: u32) -> Result<(), Status> {
        if self.interface != interface {
            return Err(self.wrong_interface(function, interface));
        }
        self.check(function, mask)
    }

    #[cold]
    fn wrong_interface(&self, function: &str, interface: Interface) -> Status {
        self.fail(function, Status::Error, &format!("is a {interface:?} function; this instance was created for {:?}", self.interface))
    }

    /// The state-machine check that opens every function.
    #[inline]
    pub fn check(&self, function: &str, mask: u32) -> Result<(), Status> {
        if self.state as u32 & mask == 0 {
            return Err(self.wrong_state(function));
        }
        Ok(())
    }

    #[cold]
    fn wrong_state(&self, function: &str) -> Status {
        self.fail(function, Status::Error, &format!("not allowed in state {:?}", self.state))
    }

    /// Log a panic caught at the boundary; the instance's values may be half-updated, so it
    /// may only be reset or freed from now on.
    pub fn poison(&mut self, function: &str) -> Status {
        self.state = State::Error;
        self.fail(function, Status::Error, "internal error (panic caught); the instance must be reset or freed")
    }

    /// The access of `vr`, `Access::NONE` for an unknown reference: no branch on the hot path.
    fn access_of(&self, vr: ValueReference) -> Access {
        self.access.get(vr as usize).copied().unwrap_or(Access::NONE)
    }

    #[cold]
    fn wrong_reference(&self, function: &str, vr: ValueReference, ty: Type) -> Status {
        // FMI 2.0 knows only the variables its description lists.
        match M::INFO.variable(vr).filter(|v| self.version == Version::Fmi3 || v.in_fmi2()) {
            Some(v) => self.fail(function, Status::Error, &format!("value reference {vr} ({}) is not of type {ty:?}", v.name)),
            None => self.fail(function, Status::Error, &format!("unknown value reference {vr}")),
        }
    }

    /// Inputs, states or time changed: outputs and derivatives must be computed again.
    fn mark_stale(&mut self) {
        self.stale = Access::CALCULATED;
    }

    /// `refresh` and the state derivatives.
    fn refresh_derivatives(&mut self) {
        self.refresh();
        if self.stale.overlaps(Access::DERIVATIVES) {
            self.model.update_derivatives(self.time);
            self.stale = self.stale.without(Access::DERIVATIVES);
        }
    }

    #[inline]
    fn refresh(&mut self) {
        if self.parameters_dirty {
            self.model.update_parameters();
            self.parameters_dirty = false;
        }
        if self.stale.overlaps(Access::DERIVED_VALUES) {
            self.model.update_outputs(self.time);
            self.stale = self.stale.without(Access::DERIVED_VALUES);
        }
    }

    /// Bring the class of a value with access `a` up to date before it is read. Computing
    /// one class changes no value of another that was read before it in the same call.
    #[inline(never)]
    fn refresh_for(&mut self, a: Access) {
        if a.derivative() {
            self.refresh_derivatives();
        } else {
            self.refresh();
        }
    }

    /// fmi2Get*, fmi3Get*: `out` receives the values of `vrs` in order (an array's elements
    /// in row-major order) converted to the C type by `conv`, in place, without a buffer: a
    /// first pass checks each reference and computes its class if it is out of date (computing
    /// one class changes no value of another), a second reads. A refused reference leaves `out`
    /// untouched. Reading states and inputs alone (the plant's outputs) needs no model
    /// evaluation. `out` holds `count_values(vrs)` values (the skins check).
    pub fn get<T>(&mut self, function: &str, ty: Type, vrs: &[ValueReference], out: &mut [T], conv: impl Fn(f64) -> T) -> Outcome {
        self.readable(function, ty, vrs)?;
        // Finite inputs far outside the physical range (say 1e300 rad) can overflow an output;
        // say so rather than hand a NaN or Inf to the importer's solver.
        let values = self.model.values();
        // A model without arrays has one value per reference: the plain loop of the hot path
        // (the element loop costs the plant's fmi2GetReal(4) 0.4 ns, `build/bench.sh`).
        if !Self::HAS_ARRAYS {
            for (&vr, o) in vrs.iter().zip(out) {
                let x = values[vr as usize];
                if !x.is_finite() && ty.is_float() {
                    return Err(self.not_finite(function, vr, x));
                }
                *o = conv(x);
            }
            return Ok(Status::Ok);
        }
        let mut out = out.iter_mut();
        for &vr in vrs {
            for (&x, o) in values[vr as usize..][..Self::elements(vr)].iter().zip(out.by_ref()) {
                if !x.is_finite() && ty.is_float() {
                    return Err(self.not_finite(function, vr, x));
                }
                *o = conv(x);
            }
        }
        Ok(Status::Ok)
    }

    #[cold]
    fn not_finite(&self, function: &str, vr: ValueReference, x: f64) -> Status {
        let name = M::INFO.variable(vr).map_or("?", |v| v.name);
        self.fail(function, Status::Error, &format!("{name} is not finite ({x}) for the current inputs and parameters"))
    }

    /// fmi2Set*, fmi3Set*: the values of `vrs` are `values` converted by `conv`, in the order
    /// of `get`. Every one is checked before any is written, so that a refused call changes
    /// nothing.
    pub fn set<T: Copy>(&mut self, function: &str, ty: Type, vrs: &[ValueReference], values: &[T], conv: impl Fn(T) -> f64) -> Outcome {
        let required = Access::writable(ty, self.set_phase());
        // The first pass checks what every value needs and collects the variables' access bits,
        // so that the rarer checks (declared ranges) and the parameters' bookkeeping run once per
        // call: with them in the loop its state no longer fit in registers (the plant's
        // fmi2SetReal(2) cost 1.4 ns more, build/bench.sh).
        let mut all = Access::NONE;
        // As in `get`: the plain loops for a model without arrays.
        if !Self::HAS_ARRAYS {
            for (&vr, &value) in vrs.iter().zip(values) {
                let a = self.access_of(vr);
                self.check_set(function, required, a, vr, ty, conv(value))?;
                all = all.with(a);
            }
        } else {
            let mut given = values.iter();
            for &vr in vrs {
                let a = self.access_of(vr);
                for &value in given.by_ref().take(Self::elements(vr)) {
                    self.check_set(function, required, a, vr, ty, conv(value))?;
                }
                all = all.with(a);
            }
        }
        let outside = all.ranged() && self.check_ranges(function, vrs, values, &conv)?;
        let store = self.model.values_mut();
        if !Self::HAS_ARRAYS {
            for (&vr, &value) in vrs.iter().zip(values) {
                store[vr as usize] = conv(value);
            }
        } else {
            let mut given = values.iter();
            for &vr in vrs {
                for (slot, &value) in store[vr as usize..][..Self::elements(vr)].iter_mut().zip(given.by_ref()) {
                    *slot = conv(value);
                }
            }
        }
        self.parameters_dirty |= all.parameter();
        self.mark_stale();
        Ok(if outside { Status::Warning } else { Status::Ok })
    }

    /// May `x` be written to `vr` (access `a`), ranges aside?
    #[inline(always)]
    fn check_set(&self, function: &str, required: Access, a: Access, vr: ValueReference, ty: Type, x: f64) -> Result<(), Status> {
        if !(a.meets(required) && (x.is_finite() || !ty.is_float())) {
            return Err(self.refuse_set(function, vr, ty, x));
        }
        Ok(())
    }

    /// The declared ranges of a set whose values passed `check_set`: Ok(true) where an input
    /// lies outside (set, with a warning), Err where a parameter or state would.
    #[cold]
    #[inline(never)]
    fn check_ranges<T: Copy>(&self, function: &str, vrs: &[ValueReference], values: &[T], conv: &impl Fn(T) -> f64) -> Result<bool, Status> {
        let mut outside = false;
        let mut given = values.iter();
        for &vr in vrs {
            let ranged = self.access_of(vr).ranged();
            for &value in given.by_ref().take(Self::elements(vr)) {
                if ranged {
                    outside |= self.check_range(function, vr, conv(value))?;
                }
            }
        }
        Ok(outside)
    }

    /// The first pass of every get: each reference of type `ty`, its class computed if out
    /// of date.
    #[inline]
    fn readable(&mut self, function: &str, ty: Type, vrs: &[ValueReference]) -> Result<(), Status> {
        let required = Access::readable(ty);
        for &vr in vrs {
            let a = self.access_of(vr);
            if !a.meets(required) {
                return Err(self.wrong_reference(function, vr, ty));
            }
            if a.overlaps(self.stale) {
                self.refresh_for(a);
            }
        }
        Ok(())
    }

    /// `readable`, and the model keeps the byte values it declares.
    fn readable_bytes(&mut self, function: &str, ty: Type, vrs: &[ValueReference]) -> Result<(), Status> {
        self.readable(function, ty, vrs)?;
        if vrs.iter().any(|&vr| self.model.bytes().get(vr as usize).is_none()) {
            return Err(self.no_bytes(function));
        }
        Ok(())
    }

    #[cold]
    fn no_bytes(&self, function: &str) -> Status {
        self.fail(function, Status::Error, &format!("{} declares String or Binary variables but keeps no byte values (Model::bytes)", M::INFO.model_identifier))
    }

    /// fmi3GetBinary: the bytes of each reference, which stay valid until the values change.
    pub fn get_binary(&mut self, function: &str, vrs: &[ValueReference], sizes: &mut [usize], out: &mut [*const u8]) -> Outcome {
        self.readable_bytes(function, Type::Binary, vrs)?;
        let bytes = self.model.bytes();
        for ((&vr, size), o) in vrs.iter().zip(sizes).zip(out) {
            let b = &bytes[vr as usize];
            *size = b.len();
            *o = b.as_ptr();
        }
        Ok(Status::Ok)
    }

    /// fmi2GetString, fmi3GetString: NUL-terminated copies, valid until the next such call.
    pub fn get_string(&mut self, function: &str, vrs: &[ValueReference], out: &mut [*const c_char]) -> Outcome {
        self.readable_bytes(function, Type::String, vrs)?;
        let mut strings = std::mem::take(&mut self.strings);
        strings.clear();
        for &vr in vrs {
            match CString::new(self.model.bytes()[vr as usize].as_slice()) {
                Ok(s) => strings.push(s),
                Err(_) => {
                    let name = M::INFO.variable(vr).map_or("?", |v| v.name);
                    return Err(self.fail(function, Status::Error, &format!("{name} holds a NUL byte, which a C string cannot")));
                }
            }
        }
        for (s, o) in strings.iter().zip(out) {
            *o = s.as_ptr();
        }
        self.strings = strings;
        Ok(Status::Ok)
    }

    /// fmi2SetString, fmi3SetString, fmi3SetBinary: `values[i]` becomes the bytes of `vrs[i]`.
    /// A String must be UTF-8 (FMI 3.0 §2.2.6.1: "The encoding of a string is UTF-8"). Every
    /// value is checked before any is written.
    pub fn set_bytes(&mut self, function: &str, ty: Type, vrs: &[ValueReference], values: &[&[u8]]) -> Outcome {
        let required = Access::writable(ty, self.set_phase());
        let mut touches_parameters = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let a = self.access_of(vr);
            if !a.meets(required) {
                return Err(self.refuse_set(function, vr, ty, 0.0));
            }
            if ty == Type::String && std::str::from_utf8(value).is_err() {
                let name = M::INFO.variable(vr).map_or("?", |v| v.name);
                return Err(self.fail(function, Status::Error, &format!("the value of {name} is not UTF-8")));
            }
            if self.model.bytes().get(vr as usize).is_none() {
                return Err(self.no_bytes(function));
            }
            touches_parameters |= a.parameter();
        }
        let store = self.model.bytes_mut();
        for (&vr, &value) in vrs.iter().zip(values) {
            let slot = &mut store[vr as usize];
            slot.clear();
            slot.extend_from_slice(value);
        }
        self.parameters_dirty |= touches_parameters;
        self.mark_stale();
        Ok(Status::Ok)
    }

    /// A value outside the declared range: refused for a parameter or a state (fmiDiscard,
    /// the strategy of FMI 2.0 §2.2.7 for parameters: nothing is set), set with a warning for
    /// an input, which a solver's iteration may take slightly outside. Ok(true) for that
    /// warning.
    #[cold]
    fn check_range(&self, function: &str, vr: ValueReference, x: f64) -> Result<bool, Status> {
        let v = M::INFO.variable(vr).expect("a reference that passed the access check");
        let Some(message) = v.out_of_range(x) else { return Ok(false) };
        if v.causality == Causality::Input {
            self.fail(function, Status::Warning, &format!("{message}: set, but the model is not designed for it"));
            Ok(true)
        } else {
            Err(self.fail(function, Status::Discard, &format!("{message}: not set")))
        }
    }

    fn set_phase(&self) -> SetPhase {
        match self.state {
            State::Instantiated => SetPhase::Instantiated,
            State::InitializationMode => SetPhase::Initialization,
            _ => SetPhase::Stepping,
        }
    }

    /// Why fmi2Set* / fmi3Set* refuses `vr` = `x`: unknown, of another type, not settable now, not finite.
    #[cold]
    fn refuse_set(&self, function: &str, vr: ValueReference, ty: Type, x: f64) -> Status {
        let access = self.access_of(vr);
        if !access.meets(Access::readable(ty)) {
            return self.wrong_reference(function, vr, ty);
        }
        let v = M::INFO.variable(vr).expect("a reference that passed the access check");
        let message = if !access.settable(self.set_phase()) {
            format!("{} ({:?}, {:?}) cannot be set in state {:?}", v.name, v.causality, v.variability, self.state)
        } else {
            format!("{} = {x} is not a finite number", v.name)
        };
        self.fail(function, Status::Error, &message)
    }

    /// The experiment's tolerance, start and stop time (fmi2SetupExperiment,
    /// fmi3EnterInitializationMode).
    pub fn setup_experiment(&mut self, function: &str, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
        // The tolerance is only a hint (the plant has its own `solver_tolerance`), but a defined
        // one that no solver could use is the importer's error, not something to pass over.
        if let Some(tol) = tolerance
            && !(tol > 0.0 && tol.is_finite())
        {
            return Err(self.fail(function, Status::Error, &format!("tolerance = {tol} must be positive and finite")));
        }
        if !start.is_finite() {
            return Err(self.fail(function, Status::Error, &format!("startTime = {start} is not finite")));
        }
        if let Some(stop) = stop
            && !(stop >= start && stop.is_finite())
        {
            return Err(self.fail(function, Status::Error, &format!("stopTime = {stop} must be finite and not before startTime = {start}")));
        }
        self.time = start;
        self.stop_time = stop;
        self.floor = TimeFloor::start(start);
        self.mark_stale();
        Ok(Status::Ok)
    }

    /// Leaving initialization: the parameters are checked and the model takes its start values.
    pub fn exit_initialization(&mut self, function: &str) -> Outcome {
        self.refresh();
        if let Err(msg) = self.model.validate() {
            return Err(self.fail(function, Status::Error, &format!("invalid parameters: {msg}")));
        }
        self.model.exit_initialization(self.time);
        self.stale = self.stale.without(Access::DERIVED_VALUES);
        // Co-Simulation from the Model Exchange equations, without event mode: the event
        // update a Model Exchange importer would run now, which announces the first time event.
        if self.interface == Interface::CoSimulation && !self.event_mode && Self::from_model_exchange().is_some() {
            match cosimulation::start(&mut self.model, self.time, &mut self.schedule) {
                Ok(update) => self.terminate_requested = update.terminate,
                Err(failure) => return Err(self.fail(function, Status::Error, &format!("the event update at the start time failed: {}", failure.0))),
            }
            self.mark_stale();
        }
        self.logger.log(Status::Ok, &format!("initialized at t = {}", self.time));
        Ok(Status::Ok)
    }

    /// The internal step, if Co-Simulation is the core's integration of the ME equations.
    fn from_model_exchange() -> Option<f64> {
        match M::INFO.co_simulation {
            CoSimulation::Own => None,
            CoSimulation::FromModelExchange { step } => Some(step),
        }
    }

    /// `CoSimulation::FromModelExchange`: integrate from `t` to `t + h`, every value restored
    /// if the model fails; the values at the event if the model asks to terminate there.
    fn integrate(&mut self, function: &str, t: f64, h: f64, internal: f64) -> Outcome {
        let (values, mut hidden) = (self.model.values().to_vec(), Vec::new());
        self.model.save_hidden(&mut hidden);
        let schedule = self.schedule;
        match cosimulation::step(&mut self.model, t, h, internal, &mut self.schedule) {
            Ok(Reached::End) => {
                self.time = t + h;
                self.mark_stale();
                Ok(Status::Ok)
            }
            Ok(Reached::Terminated(at)) => {
                self.time = at;
                self.terminate_requested = true;
                self.mark_stale();
                self.logger.log(Status::Ok, &format!("{function}: the model asks to end the simulation at t = {at}"));
                Ok(Status::Ok)
            }
            Err(failure) => {
                self.model.values_mut().copy_from_slice(&values);
                self.model.restore_hidden(&hidden);
                self.schedule = schedule;
                self.mark_stale();
                Err(self.fail(function, Status::Discard, &format!("{}; values are those of t = {}", failure.0, self.time)))
            }
        }
    }

    /// One communication step from `t` to `t + h`. A failed step gives Err(Discard) with the
    /// values of the last good communication point (the skin's state machine records it).
    pub fn do_step(&mut self, function: &str, t: f64, h: f64) -> Outcome {
        // One expression for the common case; `refuse_step` says which part failed. A finite
        // end after t covers a non-finite t or h, an overflowing t + h and a step that time
        // cannot resolve; communication points accumulate rounding in the master, so t may
        // differ from the instance's time by that much, not more.
        let end = t + h;
        let acceptable = h > 0.0
            && end.is_finite()
            && end > t
            && (t == self.time || (t - self.time).abs() <= Self::slack(t, h))
            && self.stop_time.is_none_or(|stop| end <= stop + Self::slack(t, h));
        if !acceptable {
            return Err(self.refuse_step(function, t, h));
        }
        if let Some((tick, period)) = self.next_tick()
            && end > tick + 1e-9 * period
        {
            return Err(self.fail(function, Status::Discard, &format!(
                "the step to {end} would pass the sample clock's tick at {tick}: step to the tick, then handle it in Event Mode")));
        }
        self.refresh();
        if self.terminate_requested {
            return Err(self.fail(function, Status::Error, &format!("the model asked to end the simulation at t = {}", self.time)));
        }
        if let Some(internal) = Self::from_model_exchange() {
            return self.integrate(function, t, h, internal);
        }
        match self.model.do_step(t, h) {
            Ok(()) => {
                self.time = end;
                self.mark_stale();
                Ok(Status::Ok)
            }
            Err(failure) => Err(self.fail(function, Status::Discard, &format!("{}; values are those of t = {}", failure.0, self.time))),
        }
    }

    fn slack(t: f64, h: f64) -> f64 {
        1e-9 * t.abs().max(h).max(1.0)
    }

    #[cold]
    fn refuse_step(&self, function: &str, t: f64, h: f64) -> Status {
        let end = t + h;
        let message = if !(h > 0.0 && h.is_finite()) {
            format!("communicationStepSize = {h} must be positive and finite")
        } else if !t.is_finite() {
            format!("currentCommunicationPoint = {t} is not finite")
        } else if !(end.is_finite() && end > t) {
            format!("currentCommunicationPoint + communicationStepSize = {t} + {h} = {end}: the step would not advance time")
        } else if !((t - self.time).abs() <= Self::slack(t, h)) {
            format!("currentCommunicationPoint = {t} does not match the instance's time {}", self.time)
        } else {
            format!("step to {end} goes past the stop time {}", self.stop_time.unwrap_or(f64::NAN))
        };
        self.fail(function, Status::Error, &message)
    }

    /// The time of the last completed step or event, or of the start.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Back to the freshly instantiated instance, keeping the logger and its settings
    /// (`function`, fmi2Reset or fmi3Reset, cannot fail).
    pub fn reset(&mut self, _function: &str) -> Outcome {
        let mut logger = std::mem::replace(&mut self.logger, Logger::new(None, std::ptr::null_mut(), "", false));
        logger.set_all(self.logging_on);
        let (version, event_mode) = (self.version, self.event_mode);
        *self = Instance::new(self.interface, logger, self.logging_on);
        self.version = version;
        if event_mode {
            self.use_event_mode();
        }
        self.logger.log(Status::Ok, "reset to the freshly instantiated state");
        Ok(Status::Ok)
    }

    pub fn set_debug_logging(&mut self, function: &str, on: bool, categories: &[&str]) -> Outcome {
        if let Some(bad) = categories.iter().find(|c| !crate::logger::CATEGORIES.iter().any(|(n, _)| n == *c)) {
            return Err(self.fail(function, Status::Error, &format!("unknown log category '{bad}'")));
        }
        if categories.is_empty() {
            self.logger.set_all(on);
        }
        for c in categories {
            self.logger.set_category(c, on);
        }
        Ok(Status::Ok)
    }

    /// fmi2GetFMUstate, fmi3GetFMUState: fill `into` (a snapshot handed back by the importer) or a new one.
    pub fn save_state(&mut self, into: Option<&mut Snapshot>) -> Result<Option<Box<Snapshot>>, Status> {
        // Everything computed, so that the snapshot's values are complete and consistent.
        self.refresh_derivatives();
        let guid = Self::GUID;
        let mut fresh = None;
        let snap = match into {
            Some(s) => s,
            None => fresh.insert(Box::new(Snapshot::new(guid))),
        };
        snap.guid = guid;
        snap.version = self.version;
        snap.interface = self.interface;
        snap.state = self.state;
        snap.time = self.time;
        snap.stop_time = self.stop_time;
        snap.floor = self.floor;
        snap.clock_active = self.clock_active;
        snap.next_time_event = self.schedule.next_time_event;
        snap.terminate_requested = self.terminate_requested;
        snap.values.clear();
        snap.values.extend_from_slice(self.model.values());
        snap.hidden.clear();
        self.model.save_hidden(&mut snap.hidden);
        snap.bytes.clear();
        snap.bytes.extend(self.model.bytes().iter().cloned());
        Ok(fresh)
    }

    /// fmi2SetFMUstate, fmi3SetFMUState: checked (`check_state`, which deserialization runs as
    /// well) before anything is changed.
    pub fn restore_state(&mut self, function: &str, snap: &Snapshot) -> Outcome {
        self.check_state(function, snap)?;
        self.model.values_mut().copy_from_slice(&snap.values);
        for (slot, saved) in self.model.bytes_mut().iter_mut().zip(&snap.bytes) {
            slot.clone_from(saved);
        }
        self.model.restore_hidden(&snap.hidden);
        self.state = snap.state;
        self.time = snap.time;
        self.stop_time = snap.stop_time;
        self.floor = snap.floor;
        self.clock_active = snap.clock_active;
        self.schedule.next_time_event = snap.next_time_event;
        self.terminate_requested = snap.terminate_requested;
        // Calculated parameters are in the snapshot, but a model may keep what it derives from
        // them outside the value array (the plant's coefficients): derive again, to the same bits.
        self.parameters_dirty = true;
        self.stale = Access::NONE;
        Ok(Status::Ok)
    }

    /// Does `snap` fit this instance's model?
    pub fn check_state(&self, function: &str, snap: &Snapshot) -> Result<(), Status> {
        let guid = Self::GUID;
        if snap.guid != guid {
            return Err(self.fail(function, Status::Error, &format!("the FMU state belongs to another model ({})", snap.guid)));
        }
        if snap.version != self.version {
            return Err(self.fail(function, Status::Error, &format!(
                "the FMU state was saved by an FMI {} instance, this one is FMI {}", snap.version as u8, self.version as u8)));
        }
        if snap.interface != self.interface || !snap.state.belongs_to(self.interface) {
            return Err(self.fail(function, Status::Error, &format!(
                "the FMU state was saved by a {:?} instance, this one is {:?}", snap.interface, self.interface)));
        }
        if snap.state == State::EventMode && self.interface == Interface::CoSimulation && !self.event_mode {
            return Err(self.fail(function, Status::Error, "the FMU state was saved in Event Mode of Co-Simulation, this instance does not use event mode"));
        }
        if snap.values.len() != self.model.values().len() {
            return Err(self.fail(function, Status::Error, "the FMU state has the wrong number of values"));
        }
        if snap.bytes.len() != self.model.bytes().len() {
            return Err(self.fail(function, Status::Error, "the FMU state has the wrong number of String and Binary values"));
        }
        if let Some(v) = M::INFO.variables.iter().find(|v| v.ty == Type::String && std::str::from_utf8(&snap.bytes[v.vr as usize]).is_err()) {
            return Err(self.fail(function, Status::Error, &format!("invalid FMU state: {} is not UTF-8", v.name)));
        }
        if let Err(msg) = self.model.check_hidden(&snap.hidden) {
            return Err(self.fail(function, Status::Error, &format!("invalid FMU state: {msg}")));
        }
        for v in M::INFO.variables {
            let x = snap.values[v.vr as usize];
            if let Some(problem) = v.ty.refuses(x) {
                return Err(self.fail(function, Status::Error, &format!("invalid FMU state: {} = {x} is not {problem}", v.name)));
            }
        }
        Ok(())
    }

    pub fn guid(&self) -> &'static str {
        Self::GUID
    }

    // -----------------------------------------------------------------------------------------
    // Model Exchange

    /// fmi2NewDiscreteStates, fmi3UpdateDiscreteStates: the model's event update at the
    /// current time. An event storm or another failure gives Discard with `terminate` set.
    /// A sampled-data model takes the sample due now in either version (`SampleSchedule`);
    /// the update deactivates the FMI 3.0 clock (§2.3: "Any Clock active during
    /// fmi3UpdateDiscreteStates must be deactivated by the FMU itself").
    pub fn new_discrete_states(&mut self, function: &str) -> Result<EventUpdate, Status> {
        self.refresh();
        self.clock_active = false;
        match self.model.event_update(self.time) {
            Ok(update) => {
                self.mark_stale();
                self.schedule.next_time_event = update.next_event_time;
                self.terminate_requested |= update.terminate;
                Ok(update)
            }
            Err(failure) => {
                self.fail(function, Status::Discard, &format!("{}; the simulation must be terminated", failure.0));
                Err(Status::Discard)
            }
        }
    }

    /// fmi2SetTime, fmi3SetTime: within the bounds of `TimeFloor` and, with a stop time,
    /// not past it. Refused here, before anything is computed at that time, rather than at
    /// the first computation: the importer learns it at the call that moved time, and no value
    /// of the instance ever belongs to a time the standard does not let it compute.
    pub fn set_time(&mut self, function: &str, t: f64) -> Outcome {
        if !t.is_finite() {
            return Err(self.fail(function, Status::Error, &format!("time = {t} is not finite")));
        }
        if t < self.floor.earliest {
            return Err(self.fail(function, Status::Error, &self.floor.refusal(t, self.version)));
        }
        if let Some(stop) = self.stop_time
            && t > stop + Self::slack(t, 0.0)
        {
            return Err(self.fail(function, Status::Error, &format!(
                "time = {t} is past the stop time {stop}: with stopTimeDefined, computing past stopTime is not allowed")));
        }
        self.time = t;
        self.mark_stale();
        Ok(Status::Ok)
    }

    /// fmi2CompletedIntegratorStep, fmi3CompletedIntegratorStep: the step to the current time
    /// is accepted, and the one before it can no longer be gone back over.
    pub fn completed_integrator_step(&mut self) {
        self.floor.completed_step(self.time);
    }

    /// Event Mode entered at the current time: time cannot go back before it.
    pub fn entered_event_mode(&mut self) {
        self.floor.event(self.time);
    }

    fn check_length(&self, function: &str, what: &str, n: usize, expected: usize) -> Result<(), Status> {
        if n != expected {
            return Err(self.fail(function, Status::Error, &format!("{what} = {n}, but the model has {expected}")));
        }
        Ok(())
    }

    pub fn set_continuous_states(&mut self, function: &str, x: &[f64]) -> Outcome {
        self.check_length(function, "nx", x.len(), M::INFO.states.len())?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(self.fail(function, Status::Error, &format!("x[{i}] = {} is not finite", x[i])));
        }
        let values = self.model.values_mut();
        for (&vr, &v) in M::INFO.states.iter().zip(x) {
            values[vr as usize] = v;
        }
        self.mark_stale();
        Ok(Status::Ok)
    }

    /// Copy the values of `vrs` (states or derivatives) after a refresh.
    fn read(&mut self, vrs: &[ValueReference], out: &mut [f64]) {
        self.refresh_derivatives();
        let values = self.model.values();
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = values[vr as usize];
        }
    }

    pub fn get_derivatives(&mut self, function: &str, out: &mut [f64]) -> Outcome {
        self.check_length(function, "nx", out.len(), M::INFO.derivatives.len())?;
        self.read(M::INFO.derivatives, out);
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(self.fail(function, Status::Discard, &format!("derivative {i} is not finite at t = {}", self.time)));
        }
        Ok(Status::Ok)
    }

    pub fn get_continuous_states(&mut self, function: &str, out: &mut [f64]) -> Outcome {
        self.check_length(function, "nx", out.len(), M::INFO.states.len())?;
        self.read(M::INFO.states, out);
        Ok(Status::Ok)
    }

    pub fn get_event_indicators(&mut self, function: &str, out: &mut [f64]) -> Outcome {
        self.check_length(function, "ni", out.len(), M::INFO.event_indicators)?;
        self.refresh();
        self.model.event_indicators(self.time, out);
        Ok(Status::Ok)
    }

    pub fn get_nominals(&mut self, function: &str, out: &mut [f64]) -> Outcome {
        self.check_length(function, "nx", out.len(), M::INFO.states.len())?;
        self.refresh();
        self.model.nominals(out);
        Ok(Status::Ok)
    }

    /// fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative: dv_unknown = J · dv_known
    /// with J the partial derivatives of the unknowns (state derivatives, outputs) with respect
    /// to the knowns (states, inputs).
    pub fn directional_derivative(&mut self, function: &str, unknowns: &[ValueReference], knowns: &[ValueReference], dv_known: &[f64], out: &mut [f64]) -> Outcome {
        self.derivative_product(function, unknowns, knowns, dv_known, out, false)
    }

    /// fmi3GetAdjointDerivative: sensitivity = Jᵀ · seed, the same J as the directional
    /// derivative, transposed: `seed` has one entry per unknown, `out` one per known.
    pub fn adjoint_derivative(&mut self, function: &str, unknowns: &[ValueReference], knowns: &[ValueReference], seed: &[f64], out: &mut [f64]) -> Outcome {
        self.derivative_product(function, unknowns, knowns, seed, out, true)
    }

    /// J · seed, or Jᵀ · seed when `transposed`, from `Model::partial`.
    fn derivative_product(&mut self, function: &str, unknowns: &[ValueReference], knowns: &[ValueReference], seed: &[f64], out: &mut [f64], transposed: bool) -> Outcome {
        if !M::INFO.directional_derivatives {
            return Err(self.fail(function, Status::Error, "not provided: providesDirectionalDerivative is false"));
        }
        if let Some(i) = seed.iter().position(|v| !v.is_finite()) {
            // The argument's name in each version's header.
            let name = if self.version == Version::Fmi2 { "dvKnown" } else { "seed" };
            return Err(self.fail(function, Status::Error, &format!("{name}[{i}] is not finite")));
        }
        self.refresh();
        let (rows, columns) = if transposed { (knowns, unknowns) } else { (unknowns, knowns) };
        for (o, &row) in out.iter_mut().zip(rows) {
            let mut sum = 0.0;
            for (&column, &dv) in columns.iter().zip(seed) {
                let (unknown, known) = if transposed { (column, row) } else { (row, column) };
                match self.model.partial(unknown, known) {
                    Some(p) => sum += p * dv,
                    None => {
                        return Err(self.fail(function, Status::Error, &format!(
                            "no partial derivative of value reference {unknown} with respect to {known}: unknowns are state derivatives or outputs, knowns states or inputs")));
                    }
                }
            }
            *o = sum;
        }
        Ok(Status::Ok)
    }

    /// The direct dependencies of an output or a state derivative on inputs and states, as
    /// ModelStructure declares them, and whether it depends on time directly.
    pub fn dependencies(&self, function: &str, vr: ValueReference) -> Result<(&'static [ValueReference], bool), Status> {
        let Some(v) = M::INFO.variable(vr) else {
            return Err(self.fail(function, Status::Error, &format!("unknown value reference {vr}")));
        };
        match v.dependencies {
            crate::variables::Dependencies::On(list) if v.causality == crate::variables::Causality::Output || v.derivative_of.is_some() => Ok((list, v.depends_on_time)),
            _ => Err(self.fail(function, Status::Error, &format!("{} is neither an output nor a state derivative: it has no declared dependencies", v.name))),
        }
    }

    // -----------------------------------------------------------------------------------------
    // The sample clock (FMI 3.0)

    /// The model's sample clock if `vr` is it.
    pub fn clock(&self, function: &str, vr: ValueReference) -> Result<&'static crate::model::SampleClock, Status> {
        match &M::INFO.clock {
            Some(c) if c.vr == vr => Ok(c),
            _ => Err(self.fail(function, Status::Error, &format!("unknown value reference {vr}: {} has no clock of that reference", M::INFO.model_identifier))),
        }
    }

    /// fmi3SetClock: an activation only at a tick of the clock (`SampleSchedule::on_tick`);
    /// the sample itself is the event update's, which takes it at its time either way.
    pub fn set_clock(&mut self, function: &str, vr: ValueReference, active: bool) -> Outcome {
        let clock = self.clock(function, vr)?;
        if active && let Err(message) = self.activation(clock) {
            return Err(self.fail(function, Status::Error, &message));
        }
        self.clock_active = active;
        Ok(Status::Ok)
    }

    /// Why the clock cannot be activated now, if it cannot.
    fn activation(&self, clock: &SampleClock) -> Result<(), String> {
        let period = self.model.values()[clock.period as usize];
        let name = M::INFO.variable(clock.period).map_or("?", |v| v.name);
        let Some(schedule) = self.model.schedule() else {
            return Err(format!("{name} = {period}: the clock {} does not tick in this run (fmi3GetIntervalDecimal returns fmi3Discard), so it cannot be activated", clock.name));
        };
        if !schedule.on_tick(self.time, period) {
            return Err(format!(
                "activated at t = {}, between its ticks at {} and {}: the clock {} is time-based (interval {name} = {period}, shift 0) and is activated only at its ticks",
                self.time, schedule.last(period), schedule.next(period), clock.name));
        }
        Ok(())
    }

    pub fn clock_active(&self, function: &str, vr: ValueReference) -> Result<bool, Status> {
        self.clock(function, vr)?;
        Ok(self.clock_active)
    }

    /// The clock's interval, the parameter it names, with whether it changed since it was last
    /// reported (fmi3IntervalChanged the first time and after a change, fmi3IntervalUnchanged
    /// otherwise). An interval of 0 (the controller's continuous mode) never ticks: Discard.
    pub fn clock_interval(&mut self, function: &str, vr: ValueReference) -> Result<(f64, bool), Status> {
        let clock = self.clock(function, vr)?;
        let interval = self.model.values()[clock.period as usize];
        if !(interval > 0.0) {
            return Err(self.fail(function, Status::Discard, &format!(
                "{} = {interval}: the clock {} does not tick (continuous mode)", M::INFO.variable(clock.period).map_or("?", |v| v.name), clock.name)));
        }
        let changed = self.interval_reported != Some(interval.to_bits());
        self.interval_reported = Some(interval.to_bits());
        Ok((interval, changed))
    }

    /// fmi3SetInterval*: the clock's interval is its parameter, set as the parameter is.
    pub fn set_clock_interval(&mut self, function: &str, vr: ValueReference, interval: f64) -> Outcome {
        let clock = self.clock(function, vr)?;
        if !(interval > 0.0 && interval.is_finite()) {
            return Err(self.fail(function, Status::Error, &format!("interval = {interval} must be positive and finite")));
        }
        self.set(function, Type::Float64, &[clock.period], &[interval], |x| x)
    }

    pub fn number_of_states(&self) -> usize {
        M::INFO.states.len()
    }

    pub fn number_of_event_indicators(&self) -> usize {
        M::INFO.event_indicators
    }
}
