//! The status codes of both FMI versions and FMI 2.0's other enumerations that cross the C
//! boundary as plain ints.

use std::ffi::c_int;

/// The status every FMI function returns (`fmi2Status`, `fmi3Status`: the same codes, FMI 3.0
/// without `Pending`), ordered by severity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    /// All well.
    Ok = 0,
    /// Done, but something deserves attention (logged).
    Warning = 1,
    /// Not done; the instance is as before the call and the importer may try otherwise.
    Discard = 2,
    /// The call failed; the simulation cannot go on with this instance.
    Error = 3,
    /// The instance is unusable and every other one of this model may be too.
    Fatal = 4,
    /// FMI 2.0 asynchronous fmi2DoStep, which no model here uses.
    Pending = 5,
}

/// `fmi2Type`
pub const MODEL_EXCHANGE: c_int = 0;
/// `fmi2CoSimulation`.
pub const CO_SIMULATION: c_int = 1;

/// `fmi2StatusKind`
pub const DO_STEP_STATUS: c_int = 0;
/// `fmi2PendingStatus`.
pub const PENDING_STATUS: c_int = 1;
/// `fmi2LastSuccessfulTime`.
pub const LAST_SUCCESSFUL_TIME: c_int = 2;
/// `fmi2Terminated`.
pub const TERMINATED: c_int = 3;
