//! FMI 2.0 Co-Simulation export of the Quanser Aero 2-DOF helicopter and of the quantized
//! adaptive backstepping controller of the paper in `shared/paper/`.
//!
//! Layout: `fmi2` is the FMI 2.0 skin: its thin `extern "C"` functions (`fmi2::ffi`) and its
//! state machines (`fmi2::machine`); `skin` what the C boundary of every version shares;
//! `instance` the version-neutral core (values, refresh, argument checks, stepping, events,
//! FMU state); `model` the trait every model implements; `models::*` the equations; `solver` the
//! integrator; `variables` and `model_description` the one table per model that drives both
//! the code and modelDescription.xml.

// Comparisons are written `!(a >= b)` on purpose where a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod cpu;
pub mod fmi2;
pub mod fmi3;
pub mod fmu_state;
pub mod handle;
pub mod instance;
pub mod logger;
pub mod model;
pub mod model_description;
pub mod models;
pub mod skin;
pub mod solver;
pub mod status;
pub mod variables;
