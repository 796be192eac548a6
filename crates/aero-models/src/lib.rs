//! The models of the paper in `shared/paper/`, on the `fmu-core` exporter: the Quanser Aero
//! 2-DOF helicopter (`helicopter`, eqs. 1–7, with optional hardware-like effects), the
//! quantized adaptive backstepping controller (`controller`, eqs. 8–27, 44–47) and the
//! measurement chain between them (`daq`). Each module holds a model's equations and its
//! variable table; this crate knows nothing of FMI versions or platforms (the `aero-fmu` cdylib
//! exports them, `fmu-packager` packages them).

// Comparisons are written `!(a >= b)` on purpose where a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod controller;
pub mod cpu;
pub mod daq;
pub mod helicopter;

pub use controller::Controller;
pub use daq::Daq;
pub use helicopter::Helicopter;
