//! FMI 2.0 Co-Simulation export of the Quanser Aero 2-DOF helicopter and of the quantized
//! adaptive backstepping controller of the paper in `shared/paper/`.
//!
//! Layout: `ffi` is the thin `extern "C"` skin; `instance` the state machine and argument
//! checks; `model` the trait every model implements; `models::*` the equations; `solver` the
//! integrator; `variables` and `model_description` the one table per model that drives both
//! the code and modelDescription.xml.

// Comparisons are written `!(a >= b)` on purpose where a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod ffi;
pub mod fmu_state;
pub mod handle;
pub mod instance;
pub mod logger;
pub mod model;
pub mod model_description;
pub mod models;
pub mod solver;
pub mod status;
pub mod variables;
