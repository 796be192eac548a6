//! The FMI 2.0 state machines, Co-Simulation (§4.2.4) and Model Exchange (§3.2.3): for each
//! function, the states it may be called in and the transition it makes, around the instance
//! core's version-neutral work. `fmi2::ffi` converts the C arguments and calls these.

use std::ffi::c_char;
use crate::fmu_state::Snapshot;
use crate::instance::{Instance, Interface, Outcome, State};
use crate::model::{EventUpdate, Model};
use crate::skin::{self, transition};
use crate::status::Status;
use crate::variables::{Type, ValueReference};

/// Sets of states in which each function may be called (§4.2.4 and §3.2.3 tables).
pub mod allowed {
    use crate::instance::State::{self, *};
    const fn m(states: &[State]) -> u32 {
        State::mask(states)
    }
    pub const ANY: u32 = m(&State::ALL);
    pub const SETUP: u32 = m(&[Instantiated]);
    pub const EXIT_INIT: u32 = m(&[InitializationMode]);
    pub const TERMINATE: u32 = m(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
    pub const GET: u32 = m(&[InitializationMode, StepComplete, StepFailed, Terminated, Error, EventMode, ContinuousTimeMode]);
    pub const SET: u32 = m(&[Instantiated, InitializationMode, StepComplete, EventMode, ContinuousTimeMode]);
    pub const DIRECTIONAL: u32 = GET;
    pub const DO_STEP: u32 = m(&[StepComplete]);
    pub const STATUS: u32 = m(&[StepComplete, StepFailed, Terminated]);
    pub const ENTER_EVENT: u32 = m(&[EventMode, ContinuousTimeMode]);
    pub const EVENT: u32 = m(&[EventMode]);
    pub const CONTINUOUS: u32 = m(&[ContinuousTimeMode]);
    pub const SET_TIME: u32 = m(&[EventMode, ContinuousTimeMode]);
    pub const DERIVATIVES: u32 = m(&[EventMode, ContinuousTimeMode, Terminated, Error]);
    pub const STATES: u32 = m(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
    pub const NOMINALS: u32 = m(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error]);
    pub const NEVER: u32 = 0;
}

pub fn setup_experiment<M: Model>(inst: &mut Instance<M>, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
    const F: &str = "fmi2SetupExperiment";
    inst.check(F, allowed::SETUP)?;
    inst.setup_experiment(F, tolerance, start, stop)
}

pub fn enter_initialization<M: Model>(inst: &mut Instance<M>) -> Outcome {
    inst.check("fmi2EnterInitializationMode", allowed::SETUP)?;
    inst.state = State::InitializationMode;
    inst.logger.log(Status::Ok, "entered initialization mode");
    Ok(Status::Ok)
}

pub fn exit_initialization<M: Model>(inst: &mut Instance<M>) -> Outcome {
    skin::exit_initialization(inst, "fmi2ExitInitializationMode", allowed::EXIT_INIT, State::StepComplete, State::EventMode)
}

pub fn terminate<M: Model>(inst: &mut Instance<M>) -> Outcome {
    skin::terminate(inst, "fmi2Terminate", allowed::TERMINATE)
}

/// May the instance be freed? (Always, but the check is the table's.)
pub fn free_instance<M: Model>(inst: &Instance<M>) -> bool {
    inst.check("fmi2FreeInstance", allowed::ANY).is_ok()
}

crate::skin::checked_calls! {
    reset() -> Outcome = "fmi2Reset", Any, allowed::ANY => reset;
    set_debug_logging(on: bool, categories: &[&str]) -> Outcome = "fmi2SetDebugLogging", Any, allowed::ANY => set_debug_logging;
}

pub fn get<T, M: Model>(inst: &mut Instance<M>, function: &str, ty: Type, vrs: &[ValueReference], out: &mut [T], conv: impl Fn(f64) -> T) -> Outcome {
    inst.check(function, allowed::GET)?;
    inst.refuse_arrays(function, vrs)?;
    inst.get(function, ty, vrs, out, conv)
}

pub fn set<T: Copy, M: Model>(inst: &mut Instance<M>, function: &str, ty: Type, vrs: &[ValueReference], values: &[T], conv: impl Fn(T) -> f64) -> Outcome {
    inst.check(function, allowed::SET)?;
    inst.refuse_arrays(function, vrs)?;
    inst.set(function, ty, vrs, values, conv)
}

pub fn get_string<M: Model>(inst: &mut Instance<M>, function: &str, vrs: &[ValueReference], out: &mut [*const c_char]) -> Outcome {
    inst.check(function, allowed::GET)?;
    inst.get_string(function, vrs, out)
}

pub fn set_string<M: Model>(inst: &mut Instance<M>, function: &str, vrs: &[ValueReference], values: &[&[u8]]) -> Outcome {
    inst.check(function, allowed::SET)?;
    inst.set_bytes(function, Type::String, vrs, values)
}

pub fn save_state<M: Model>(inst: &mut Instance<M>, into: Option<&mut Snapshot>) -> Result<Option<Box<Snapshot>>, Status> {
    inst.check("fmi2GetFMUstate", allowed::ANY)?;
    inst.save_state(into)
}

pub fn restore_state<M: Model>(inst: &mut Instance<M>, function: &str, snap: &Snapshot) -> Outcome {
    inst.check(function, allowed::ANY)?;
    inst.restore_state(function, snap)
}

pub fn directional_derivative<M: Model>(inst: &mut Instance<M>, unknowns: &[ValueReference], knowns: &[ValueReference], dv_known: &[f64], out: &mut [f64]) -> Outcome {
    const F: &str = "fmi2GetDirectionalDerivative";
    inst.check(F, allowed::DIRECTIONAL)?;
    inst.directional_derivative(F, unknowns, knowns, dv_known, out)
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation

pub fn do_step<M: Model>(inst: &mut Instance<M>, t: f64, h: f64) -> Outcome {
    const F: &str = "fmi2DoStep";
    inst.check_for(F, Interface::CoSimulation, allowed::DO_STEP)?;
    let mut r = inst.do_step(F, t, h);
    // The model asked to end the simulation at an event inside the step: fmi2Discard, with
    // fmi2Terminated and fmi2LastSuccessfulTime (the event's time) to say so.
    if r.is_ok() && inst.terminate_requested {
        r = Err(inst.fail(F, Status::Discard, &format!("the model asks to end the simulation at t = {} (fmi2GetBooleanStatus(fmi2Terminated))", inst.time())));
    }
    if r == Err(Status::Discard) {
        inst.state = State::StepFailed;
    }
    r
}

pub fn cancel_step<M: Model>(inst: &Instance<M>) -> Outcome {
    inst.check("fmi2CancelStep", allowed::NEVER)?;
    Ok(Status::Ok)
}

/// fmi2GetRealStatus
pub fn real_status<M: Model>(inst: &Instance<M>, kind: i32) -> Result<f64, Status> {
    const F: &str = "fmi2GetRealStatus";
    inst.check_for(F, Interface::CoSimulation, allowed::STATUS)?;
    if kind == crate::status::LAST_SUCCESSFUL_TIME {
        Ok(inst.time())
    } else {
        Err(inst.fail(F, Status::Discard, &format!("status kind {kind} is not provided")))
    }
}

/// fmi2GetBooleanStatus: fmi2Terminated, whether the model asked to end the simulation.
pub fn boolean_status<M: Model>(inst: &Instance<M>, kind: i32) -> Result<bool, Status> {
    const F: &str = "fmi2GetBooleanStatus";
    inst.check_for(F, Interface::CoSimulation, allowed::STATUS)?;
    if kind == crate::status::TERMINATED {
        Ok(inst.terminate_requested)
    } else {
        Err(inst.fail(F, Status::Discard, &format!("status kind {kind} is not provided")))
    }
}

/// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: nothing asynchronous happens.
pub fn other_status<M: Model>(inst: &Instance<M>, function: &str, kind: i32) -> Status {
    if let Err(s) = inst.check_for(function, Interface::CoSimulation, allowed::STATUS) {
        return s;
    }
    inst.fail(function, Status::Discard, &format!("status kind {kind} is not provided (steps are synchronous)"))
}


// ---------------------------------------------------------------------------------------------
// Model Exchange

pub fn enter_event_mode<M: Model>(inst: &mut Instance<M>) -> Outcome {
    transition(inst, "fmi2EnterEventMode", Interface::ModelExchange, allowed::ENTER_EVENT, Some(State::EventMode))?;
    inst.entered_event_mode();
    Ok(Status::Ok)
}

crate::skin::checked_calls! {
    /// fmi2NewDiscreteStates: an event storm or another failure gives fmi2Discard, with
    /// terminateSimulation set by the skin.
    new_discrete_states() -> Result<EventUpdate, Status> = "fmi2NewDiscreteStates", ModelExchange, allowed::EVENT => new_discrete_states;
    set_continuous_states(x: &[f64]) -> Outcome = "fmi2SetContinuousStates", ModelExchange, allowed::CONTINUOUS => set_continuous_states;
    get_derivatives(out: &mut [f64]) -> Outcome = "fmi2GetDerivatives", ModelExchange, allowed::DERIVATIVES => get_derivatives;
    get_continuous_states(out: &mut [f64]) -> Outcome = "fmi2GetContinuousStates", ModelExchange, allowed::STATES => get_continuous_states;
    get_event_indicators(out: &mut [f64]) -> Outcome = "fmi2GetEventIndicators", ModelExchange, allowed::STATES => get_event_indicators;
    get_nominals(out: &mut [f64]) -> Outcome = "fmi2GetNominalsOfContinuousStates", ModelExchange, allowed::NOMINALS => get_nominals;
}

/// fmi2SetTime: a time the instance may not compute at (before a bound of `TimeFloor`, past
/// the stop time) ends the simulation: "The simulation cannot be continued with this FMU
/// instance" (§2.1.3, fmi2Error), so the instance goes to Terminated, where its values can
/// still be read and a saved FMU state set back, as FMI 3.0 makes every fmi3Error do. An
/// importer that swallows the error (fmpy's CVode callbacks print it and go on) then fails at
/// its next call instead of integrating with derivatives that were never computed. A time
/// that is not a number is only a refused argument.
pub fn set_time<M: Model>(inst: &mut Instance<M>, t: f64) -> Outcome {
    const F: &str = "fmi2SetTime";
    inst.check_for(F, Interface::ModelExchange, allowed::SET_TIME)?;
    let r = inst.set_time(F, t);
    if r.is_err() && t.is_finite() {
        inst.state = State::Terminated;
    }
    r
}

pub fn enter_continuous_time_mode<M: Model>(inst: &mut Instance<M>) -> Outcome {
    transition(inst, "fmi2EnterContinuousTimeMode", Interface::ModelExchange, allowed::EVENT, Some(State::ContinuousTimeMode))
}

pub fn completed_integrator_step<M: Model>(inst: &mut Instance<M>) -> Outcome {
    transition(inst, "fmi2CompletedIntegratorStep", Interface::ModelExchange, allowed::CONTINUOUS, None)?;
    inst.completed_integrator_step();
    Ok(Status::Ok)
}
