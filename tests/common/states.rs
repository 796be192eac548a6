//! The FMI 2.0 state machines as tables (§4.2.4 Co-Simulation, §3.2.3 Model Exchange), written
//! from the standard: which function may be called in which state. Shared by the exhaustive
//! state-machine test and the random-call driver.

use std::ffi::c_int;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum S {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    EventMode,
    ContinuousTimeMode,
    Terminated,
}
pub use S::*;
pub const CS_STATES: [S; 5] = [Instantiated, InitializationMode, StepComplete, StepFailed, Terminated];
pub const ME_STATES: [S; 5] = [Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated];

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Expect {
    Works,
    WrongState,
    WrongInterface,
}

pub const CS: c_int = 1;
pub const ME: c_int = 0;

/// The standard's tables (§4.2.4 for CS, §3.2.3 for ME) for the functions with a component.
pub fn expect(interface: c_int, f: &str, s: S) -> Expect {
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
pub fn not_provided(f: &str) -> bool {
    matches!(f, "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives")
}

pub fn state_name(s: S) -> &'static str {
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

