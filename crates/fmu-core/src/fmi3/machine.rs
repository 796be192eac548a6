//! The FMI 3.0 state machine, common states (§2.3), Model Exchange (§3.2) and Co-Simulation
//! (§4.2): for each function, the states it may be called in and the transition it makes,
//! around the instance core's version-neutral work. `fmi3::ffi` converts the C arguments and
//! calls these.
//!
//! The states are `instance::State`: Step Mode is `StepComplete`. Configuration,
//! Reconfiguration and Intermediate Update Mode are never entered (no structural parameters,
//! no intermediate update), so the functions that only they allow are refused everywhere.
//! Error behaviour (§2.2.4 fmi3Error): "the FMU is in state Terminated" after any function
//! returns fmi3Error (`settle`); fmi3Fatal is never returned. A panic caught at the boundary
//! leaves the instance in `State::Error`, where only the functions of the super state FMU State
//! Setable remain (reset, free, logging, FMU state), since its values cannot be trusted.
//!
//! Co-Simulation with eventModeUsed (hasEventMode): Event Mode after initialization and at
//! every tick of the sample clock; a step may end at the tick (eventHandlingNeeded) but not
//! pass it (fmi3Discard); in Event Mode the clock, fmi3UpdateDiscreteStates and
//! fmi3EnterStepMode work as in Model Exchange's Event Mode.

use crate::fmu_state::Snapshot;
use crate::instance::{Instance, Interface, Outcome, State};
use crate::model::{EventUpdate, Model};
use crate::skin::{self, transition};
use crate::status::Status;
use crate::variables::{Type, ValueReference};

/// Sets of states in which each function may be called, from the "Allowed Function Calls" of
/// each state in §2.3 (common), §3.2 (ME) and §4.2 (CS).
pub mod allowed {
    use crate::instance::State::{self, *};
    const fn m(states: &[State]) -> u32 {
        State::mask(states)
    }
    /// Super state FMU State Setable: fmi3SetDebugLogging, fmi3Reset, fmi3FreeInstance and the
    /// FMU state functions; also the variable dependencies (constant facts).
    pub const ANY: u32 = m(&State::ALL);
    /// Every state but the one after a caught panic.
    pub const LIVE: u32 = ANY & !(Error as u32);
    pub const ENTER_INIT: u32 = m(&[Instantiated]);
    pub const EXIT_INIT: u32 = m(&[InitializationMode]);
    /// Super state Initialized, less Terminated.
    pub const TERMINATE: u32 = m(&[EventMode, ContinuousTimeMode, StepComplete]);
    /// Instantiated ("Get variable start values"), Initialization, Event, Continuous-Time and
    /// Step Mode, Terminated.
    pub const GET: u32 = m(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, StepComplete, Terminated]);
    /// Which variables each state lets be set is the variable table's (`Access`).
    pub const SET: u32 = m(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, StepComplete]);
    pub const DERIVATIVES: u32 = m(&[InitializationMode, EventMode, ContinuousTimeMode, StepComplete, Terminated]);
    /// Event Mode is entered from Continuous-Time Mode (ME) and Step Mode (CS with event mode).
    pub const ENTER_EVENT: u32 = m(&[ContinuousTimeMode, StepComplete]);
    pub const EVENT: u32 = m(&[EventMode]);
    pub const CONTINUOUS: u32 = m(&[ContinuousTimeMode]);
    /// Continuous-Time Mode alone (FMI 3.0 §3.2): unlike fmi2SetTime, fmi3SetTime is not among
    /// Event Mode's allowed calls, where the time is the event's and advances only in its
    /// super-dense part.
    pub const SET_TIME: u32 = m(&[ContinuousTimeMode]);
    /// fmi3GetContinuousStateDerivatives, fmi3GetEventIndicators, fmi3GetContinuousStates,
    /// fmi3GetNominalsOfContinuousStates.
    pub const STATES: u32 = m(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated]);
    /// fmi3GetNumberOfContinuousStates, fmi3GetNumberOfEventIndicators: the numbers never
    /// change (no structural parameters), so every live state.
    pub const NUMBERS: u32 = LIVE;
    pub const GET_INTERVAL: u32 = m(&[InitializationMode, EventMode]);
    pub const SET_INTERVAL: u32 = m(&[InitializationMode]);
    pub const STEP: u32 = m(&[StepComplete]);
    pub const OUTPUT_DERIVATIVES: u32 = m(&[StepComplete, Terminated]);
    pub const NEVER: u32 = 0;
}

/// After a function returned `status`: fmi3Error leaves the instance in Terminated (§2.2.4),
/// except after a caught panic, which left it in `State::Error`.
pub fn settle<M: Model>(inst: &mut Instance<M>, status: Status) -> Status {
    if status == Status::Error && inst.state != State::Error {
        inst.state = State::Terminated;
    }
    status
}

pub fn enter_initialization<M: Model>(inst: &mut Instance<M>, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
    const F: &str = "fmi3EnterInitializationMode";
    inst.check(F, allowed::ENTER_INIT)?;
    inst.setup_experiment(F, tolerance, start, stop)?;
    inst.state = State::InitializationMode;
    inst.logger.log(Status::Ok, "entered initialization mode");
    Ok(Status::Ok)
}

/// Changes to Event Mode (ME, CS with event mode) or Step Mode (CS without).
pub fn exit_initialization<M: Model>(inst: &mut Instance<M>) -> Outcome {
    let co_simulation = if inst.event_mode { State::EventMode } else { State::StepComplete };
    skin::exit_initialization(inst, "fmi3ExitInitializationMode", allowed::EXIT_INIT, co_simulation, State::EventMode)
}

pub fn enter_event_mode<M: Model>(inst: &mut Instance<M>) -> Outcome {
    const F: &str = "fmi3EnterEventMode";
    inst.check(F, allowed::ENTER_EVENT)?;
    if inst.interface == Interface::CoSimulation && !inst.event_mode {
        // §4.2: "must not be called, if fmi3InstantiateCoSimulation signaled eventModeUsed =
        // fmi3False".
        return Err(inst.fail(F, Status::Error, "eventModeUsed is false for this instance"));
    }
    inst.state = State::EventMode;
    inst.entered_event_mode();
    Ok(Status::Ok)
}

pub fn terminate<M: Model>(inst: &mut Instance<M>) -> Outcome {
    skin::terminate(inst, "fmi3Terminate", allowed::TERMINATE)
}

/// May the instance be freed? (Always, but the check is the table's.)
pub fn free_instance<M: Model>(inst: &Instance<M>) -> bool {
    inst.check("fmi3FreeInstance", allowed::ANY).is_ok()
}

crate::skin::checked_calls! {
    reset() -> Outcome = "fmi3Reset", Any, allowed::ANY => reset;
    set_debug_logging(on: bool, categories: &[&str]) -> Outcome = "fmi3SetDebugLogging", Any, allowed::ANY => set_debug_logging;
}

/// fmi3GetFloat64, fmi3GetBoolean. The variables FMI 3.0 declares outside the model's table
/// (`description`): the independent variable `time` reads the instance's time, an event
/// indicator variable the model's event indicator.
pub fn get<T, M: Model>(inst: &mut Instance<M>, function: &str, ty: Type, vrs: &[ValueReference], out: &mut [T], conv: impl Fn(f64) -> T + Copy) -> Outcome {
    inst.check(function, allowed::GET)?;
    let first = M::INFO.first_event_indicator;
    let indicators = M::INFO.event_indicators;
    let special = |vr: ValueReference| vr == M::INFO.time || (first..first + indicators as ValueReference).contains(&vr);
    if ty != Type::Float64 || !vrs.iter().any(|&vr| special(vr)) {
        return inst.get(function, ty, vrs, out, conv);
    }
    let mut rest = out;
    for &vr in vrs {
        let (values, tail) = rest.split_at_mut(Instance::<M>::elements(vr));
        rest = tail;
        if vr == M::INFO.time {
            values[0] = conv(inst.time());
        } else if special(vr) {
            let mut z = vec![0.0; indicators];
            inst.get_event_indicators(function, &mut z)?;
            values[0] = conv(z[(vr - first) as usize]);
        } else {
            inst.get(function, ty, std::slice::from_ref(&vr), values, conv)?;
        }
    }
    Ok(Status::Ok)
}

pub fn set<T: Copy, M: Model>(inst: &mut Instance<M>, function: &str, ty: Type, vrs: &[ValueReference], values: &[T], conv: impl Fn(T) -> f64) -> Outcome {
    inst.check(function, allowed::SET)?;
    if let Some(&time) = vrs.iter().find(|&&vr| vr == M::INFO.time) {
        return Err(inst.fail(function, Status::Error, &format!("value reference {time} is the independent variable time: it cannot be set")));
    }
    inst.set(function, ty, vrs, values, conv)
}

/// fmi3GetString, fmi3GetBinary: `read` once the state allows a get.
pub fn get_bytes<M: Model>(inst: &mut Instance<M>, function: &str, read: impl FnOnce(&mut Instance<M>) -> Outcome) -> Outcome {
    inst.check(function, allowed::GET)?;
    read(inst)
}

pub fn set_bytes<M: Model>(inst: &mut Instance<M>, function: &str, ty: Type, vrs: &[ValueReference], values: &[&[u8]]) -> Outcome {
    inst.check(function, allowed::SET)?;
    inst.set_bytes(function, ty, vrs, values)
}

pub fn save_state<M: Model>(inst: &mut Instance<M>, into: Option<&mut Snapshot>) -> Result<Option<Box<Snapshot>>, Status> {
    inst.check("fmi3GetFMUState", allowed::ANY)?;
    inst.save_state(into)
}

pub fn restore_state<M: Model>(inst: &mut Instance<M>, function: &str, snap: &Snapshot) -> Outcome {
    inst.check(function, allowed::ANY)?;
    inst.restore_state(function, snap)
}

pub fn directional_derivative<M: Model>(inst: &mut Instance<M>, unknowns: &[ValueReference], knowns: &[ValueReference], seed: &[f64], out: &mut [f64]) -> Outcome {
    const F: &str = "fmi3GetDirectionalDerivative";
    inst.check(F, allowed::DERIVATIVES)?;
    inst.directional_derivative(F, unknowns, knowns, seed, out)
}

pub fn adjoint_derivative<M: Model>(inst: &mut Instance<M>, unknowns: &[ValueReference], knowns: &[ValueReference], seed: &[f64], out: &mut [f64]) -> Outcome {
    const F: &str = "fmi3GetAdjointDerivative";
    inst.check(F, allowed::DERIVATIVES)?;
    inst.adjoint_derivative(F, unknowns, knowns, seed, out)
}

/// The direct dependencies of an output or a state derivative, with the independent variable
/// `time` last where it depends on time (as the description lists them). An event indicator's
/// are not listed in the description, which means every known: the inputs, the continuous
/// states and time.
pub fn dependencies<M: Model>(inst: &Instance<M>, function: &str, vr: ValueReference) -> Result<Vec<ValueReference>, Status> {
    inst.check(function, allowed::ANY)?;
    let first = M::INFO.first_event_indicator;
    if (first..first + inst.number_of_event_indicators() as ValueReference).contains(&vr) {
        let inputs = M::INFO.variables.iter().filter(|v| v.causality == crate::variables::Causality::Input).map(|v| v.vr);
        return Ok(inputs.chain(M::INFO.states.iter().copied()).chain([M::INFO.time]).collect());
    }
    let (list, on_time) = inst.dependencies(function, vr)?;
    Ok(list.iter().copied().chain(on_time.then_some(M::INFO.time)).collect())
}

/// Functions of a capability the FMUs do not declare, or of states never entered: refused in
/// every state.
pub fn not_provided<M: Model>(inst: &Instance<M>, function: &str, what: &str) -> Status {
    inst.fail(function, Status::Error, &format!("not provided: {what}"))
}

// ---------------------------------------------------------------------------------------------
// Clocks

/// The state check of each clock function, made before its value references are looked at.
pub fn clock_gate<M: Model>(inst: &Instance<M>, function: &str) -> Result<(), Status> {
    match function {
        "fmi3GetClock" | "fmi3SetClock" => inst.check(function, allowed::EVENT),
        "fmi3SetIntervalDecimal" | "fmi3SetIntervalFraction" | "fmi3SetShiftDecimal" | "fmi3SetShiftFraction" => inst.check(function, allowed::SET_INTERVAL),
        _ => inst.check(function, allowed::GET_INTERVAL),
    }
}

pub fn get_interval<M: Model>(inst: &mut Instance<M>, function: &str, vr: ValueReference) -> Result<(f64, bool), Status> {
    inst.check(function, allowed::GET_INTERVAL)?;
    inst.clock_interval(function, vr)
}

pub fn set_interval<M: Model>(inst: &mut Instance<M>, function: &str, vr: ValueReference, interval: f64) -> Outcome {
    inst.check(function, allowed::SET_INTERVAL)?;
    inst.set_clock_interval(function, vr, interval)
}

/// fmi3GetShift*: the first tick is at the start time (shift 0), where the sample of
/// initialization is already taken.
pub fn get_shift<M: Model>(inst: &Instance<M>, function: &str, vr: ValueReference) -> Result<f64, Status> {
    inst.check(function, allowed::GET_INTERVAL)?;
    inst.clock(function, vr)?;
    Ok(0.0)
}

/// fmi3SetShift*: only the shift the clock has, 0.
pub fn set_shift<M: Model>(inst: &Instance<M>, function: &str, vr: ValueReference, shift: f64) -> Outcome {
    inst.check(function, allowed::SET_INTERVAL)?;
    inst.clock(function, vr)?;
    if shift != 0.0 {
        return Err(inst.fail(function, Status::Error, &format!("shift = {shift}: the sample clock ticks from the start time, shift 0")));
    }
    Ok(Status::Ok)
}

// ---------------------------------------------------------------------------------------------
// Model Exchange

crate::skin::checked_calls! {
    /// fmi3UpdateDiscreteStates: the event update (the samples at the clock's ticks); an event
    /// storm or another failure gives fmi3Discard, with terminateSimulation set by the skin.
    update_discrete_states() -> Result<EventUpdate, Status> = "fmi3UpdateDiscreteStates", Any, allowed::EVENT => new_discrete_states;
    set_time(t: f64) -> Outcome = "fmi3SetTime", ModelExchange, allowed::SET_TIME => set_time;
    set_continuous_states(x: &[f64]) -> Outcome = "fmi3SetContinuousStates", ModelExchange, allowed::CONTINUOUS => set_continuous_states;
    get_derivatives(out: &mut [f64]) -> Outcome = "fmi3GetContinuousStateDerivatives", ModelExchange, allowed::STATES => get_derivatives;
    get_continuous_states(out: &mut [f64]) -> Outcome = "fmi3GetContinuousStates", ModelExchange, allowed::STATES => get_continuous_states;
    get_event_indicators(out: &mut [f64]) -> Outcome = "fmi3GetEventIndicators", ModelExchange, allowed::STATES => get_event_indicators;
    get_nominals(out: &mut [f64]) -> Outcome = "fmi3GetNominalsOfContinuousStates", ModelExchange, allowed::STATES => get_nominals;
    set_clock(vr: ValueReference, active: bool) -> Outcome = "fmi3SetClock", Any, allowed::EVENT => set_clock;
    get_clock(vr: ValueReference) -> Result<bool, Status> = "fmi3GetClock", Any, allowed::EVENT => clock_active;
    /// fmi3DoStep: a discarded step leaves the instance as it was, in Step Mode (§4.2: "the
    /// function can return with fmi3Discard, if the FMU is in the same state as before the
    /// call").
    do_step(t: f64, h: f64) -> Outcome = "fmi3DoStep", CoSimulation, allowed::STEP => do_step;
}

pub fn enter_continuous_time_mode<M: Model>(inst: &mut Instance<M>) -> Outcome {
    transition(inst, "fmi3EnterContinuousTimeMode", Interface::ModelExchange, allowed::EVENT, Some(State::ContinuousTimeMode))
}

pub fn completed_integrator_step<M: Model>(inst: &mut Instance<M>) -> Outcome {
    transition(inst, "fmi3CompletedIntegratorStep", Interface::ModelExchange, allowed::CONTINUOUS, None)?;
    inst.completed_integrator_step();
    Ok(Status::Ok)
}

pub fn number_of_states<M: Model>(inst: &Instance<M>) -> Result<usize, Status> {
    inst.check_for("fmi3GetNumberOfContinuousStates", Interface::ModelExchange, allowed::NUMBERS)?;
    Ok(inst.number_of_states())
}

pub fn number_of_event_indicators<M: Model>(inst: &Instance<M>) -> Result<usize, Status> {
    inst.check_for("fmi3GetNumberOfEventIndicators", Interface::ModelExchange, allowed::NUMBERS)?;
    Ok(inst.number_of_event_indicators())
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation

/// fmi3EnterStepMode: from Event Mode, which a Co-Simulation instance without event mode never
/// enters.
pub fn enter_step_mode<M: Model>(inst: &mut Instance<M>) -> Outcome {
    transition(inst, "fmi3EnterStepMode", Interface::CoSimulation, allowed::EVENT, Some(State::StepComplete))
}
