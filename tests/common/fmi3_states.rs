//! The FMI 3.0 state machine as a table, written from the standard's text (FMI 3.0 §2.3
//! "State Machine and Semantics": the "Allowed Function Calls" of the super state FMU State
//! Setable and of the states Instantiated, Initialization Mode, Initialized, Event Mode and
//! Terminated; §3.2 Continuous-Time Mode; §4.2 Step Mode), for the functions with an instance
//! argument, for Model Exchange and for Co-Simulation without and with event mode
//! (eventModeUsed). The FMUs declare no structural parameters, no intermediate update, no
//! Scheduled Execution, no output derivatives and no fmi3EvaluateDiscreteStates, so
//! Configuration, Reconfiguration, Intermediate Update and Clock Activation Mode never occur and
//! their functions are refused everywhere.

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum S {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated,
}
pub use S::*;
pub const CS_STATES: [S; 4] = [Instantiated, InitializationMode, StepMode, Terminated];
/// Co-Simulation with eventModeUsed: fmi3ExitInitializationMode leads to Event Mode.
pub const CS_EVENT_STATES: [S; 5] = [Instantiated, InitializationMode, EventMode, StepMode, Terminated];
pub const ME_STATES: [S; 5] = [Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated];

pub use super::states::Expect;

/// What the standard allows for `f` in state `s` of an instance of Model Exchange (`me`) or
/// Co-Simulation, with event mode used or not (`events`, Co-Simulation only).
pub fn expect(me: bool, events: bool, f: &str, s: S) -> Expect {
    let me_only = matches!(
        f,
        "fmi3EnterContinuousTimeMode" | "fmi3CompletedIntegratorStep" | "fmi3SetTime" | "fmi3SetContinuousStates"
            | "fmi3GetContinuousStateDerivatives" | "fmi3GetEventIndicators" | "fmi3GetContinuousStates"
            | "fmi3GetNominalsOfContinuousStates" | "fmi3GetNumberOfEventIndicators" | "fmi3GetNumberOfContinuousStates"
    );
    let cs_only = matches!(f, "fmi3DoStep" | "fmi3EnterStepMode");
    if (me_only && !me) || (cs_only && me) {
        return Expect::WrongInterface;
    }
    let initialized: &[S] = match (me, events) {
        (true, _) => &[EventMode, ContinuousTimeMode],
        (false, false) => &[StepMode],
        (false, true) => &[EventMode, StepMode],
    };
    let ok = match f {
        // Super state FMU State Setable; the variable dependencies are facts of the description.
        "fmi3SetDebugLogging" | "fmi3Reset" | "fmi3GetFMUState" | "fmi3SetFMUState" | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize" | "fmi3SerializeFMUState" | "fmi3DeserializeFMUState"
        | "fmi3GetNumberOfVariableDependencies" | "fmi3GetVariableDependencies" => true,
        "fmi3EnterInitializationMode" => s == Instantiated,
        "fmi3ExitInitializationMode" => s == InitializationMode,
        // Super state Initialized.
        "fmi3Terminate" => initialized.contains(&s),
        // Instantiated: "Get variable start values"; Initialization, Event, Continuous-Time,
        // Step Mode; Terminated: "the final values of all variables".
        "fmi3GetFloat32" | "fmi3GetFloat64" | "fmi3GetInt8" | "fmi3GetUInt8" | "fmi3GetInt16" | "fmi3GetUInt16"
        | "fmi3GetInt32" | "fmi3GetUInt32" | "fmi3GetInt64" | "fmi3GetUInt64" | "fmi3GetBoolean" | "fmi3GetString"
        | "fmi3GetBinary" => true,
        // Which variables may be set is each state's, but the function is allowed in all but
        // Terminated.
        "fmi3SetFloat32" | "fmi3SetFloat64" | "fmi3SetInt8" | "fmi3SetUInt8" | "fmi3SetInt16" | "fmi3SetUInt16"
        | "fmi3SetInt32" | "fmi3SetUInt32" | "fmi3SetInt64" | "fmi3SetUInt64" | "fmi3SetBoolean" | "fmi3SetString"
        | "fmi3SetBinary" => s != Terminated,
        // Initialization Mode, Event Mode, Continuous-Time Mode (§3.2), Step Mode (§4.2), Terminated.
        "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => s != Instantiated,
        // The transition from Continuous-Time Mode (ME) and from Step Mode (CS; without
        // eventModeUsed refused by the instance: see the test).
        "fmi3EnterEventMode" => matches!(s, ContinuousTimeMode | StepMode),
        "fmi3UpdateDiscreteStates" | "fmi3EnterContinuousTimeMode" | "fmi3GetClock" | "fmi3SetClock" => s == EventMode,
        // §3.2: Continuous-Time Mode only; Event Mode's list has no fmi3SetTime (FMI 2.0's
        // table allows fmi2SetTime in Event Mode, FMI 3.0's text does not).
        "fmi3CompletedIntegratorStep" | "fmi3SetContinuousStates" | "fmi3SetTime" => s == ContinuousTimeMode,
        "fmi3GetContinuousStateDerivatives" | "fmi3GetEventIndicators" | "fmi3GetContinuousStates"
        | "fmi3GetNominalsOfContinuousStates" => matches!(s, InitializationMode | EventMode | ContinuousTimeMode | Terminated),
        // Listed under Instantiated and Event Mode; the numbers never change here (no
        // structural parameters), so every state answers them.
        "fmi3GetNumberOfEventIndicators" | "fmi3GetNumberOfContinuousStates" => true,
        // Initialization Mode (fmi3GetInterval, fmi3GetShift) and Event Mode (fmi3GetInterval);
        // fmi3SetInterval in Initialization Mode for fixed periodic clocks.
        "fmi3GetIntervalDecimal" | "fmi3GetIntervalFraction" | "fmi3GetShiftDecimal" | "fmi3GetShiftFraction" => {
            matches!(s, InitializationMode | EventMode)
        }
        "fmi3SetIntervalDecimal" | "fmi3SetIntervalFraction" | "fmi3SetShiftDecimal" | "fmi3SetShiftFraction" => s == InitializationMode,
        // From Event Mode in Co-Simulation, entered with eventModeUsed only.
        "fmi3EnterStepMode" => s == EventMode,
        "fmi3DoStep" => s == StepMode,
        f if not_provided(f) => false,
        other => panic!("{other} has no row in the table"),
    };
    if ok { Expect::Works } else { Expect::WrongState }
}

/// Capabilities or interfaces the FMUs do not declare: refused in every state with "not
/// provided".
pub fn not_provided(f: &str) -> bool {
    matches!(
        f,
        "fmi3EnterConfigurationMode" | "fmi3ExitConfigurationMode" | "fmi3EvaluateDiscreteStates"
            | "fmi3ActivateModelPartition" | "fmi3GetOutputDerivatives"
    )
}

pub fn state_name(s: S) -> &'static str {
    match s {
        Instantiated => "Instantiated",
        InitializationMode => "InitializationMode",
        EventMode => "EventMode",
        ContinuousTimeMode => "ContinuousTimeMode",
        // The instance core's name of Step Mode.
        StepMode => "StepComplete",
        Terminated => "Terminated",
    }
}
