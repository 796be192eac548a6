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

use fmu_core::variables::Unit;

/// The publication the equation numbers of every model's descriptions refer to.
pub const PAPER: &str = "<em>Adaptive Backstepping Control of a 2-DOF Helicopter System with Uniform Quantized Inputs</em>";

const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

/// Every unit the models use; a description lists the ones its model refers to.
pub const UNITS: &[Unit] = &[
    Unit { name: "rad", base: [0, 0, 0, 0, 0, 0, 0, 1], display: &[("deg", DEG_PER_RAD)] },
    Unit { name: "rad/s", base: [0, 0, -1, 0, 0, 0, 0, 1], display: &[("deg/s", DEG_PER_RAD)] },
    Unit { name: "rad/s2", base: [0, 0, -2, 0, 0, 0, 0, 1], display: &[("deg/s2", DEG_PER_RAD)] },
    Unit { name: "V", base: [1, 2, -3, -1, 0, 0, 0, 0], display: &[] },
    Unit { name: "V/s", base: [1, 2, -4, -1, 0, 0, 0, 0], display: &[] },
    Unit { name: "V2.s", base: [2, 4, -5, -2, 0, 0, 0, 0], display: &[] },
    Unit { name: "V2", base: [2, 4, -6, -2, 0, 0, 0, 0], display: &[] },
    Unit { name: "rad2", base: [0, 0, 0, 0, 0, 0, 0, 2], display: &[] },
    Unit { name: "s", base: [0, 0, 1, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "rad2.s", base: [0, 0, 1, 0, 0, 0, 0, 2], display: &[] },
    Unit { name: "kg", base: [1, 0, 0, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "m", base: [0, 1, 0, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "m/s2", base: [0, 1, -2, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "kg.m2", base: [1, 2, 0, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "N.m.s/rad", base: [1, 2, -1, 0, 0, 0, 0, -1], display: &[] },
    Unit { name: "N.m/V", base: [0, 0, 1, 1, 0, 0, 0, 0], display: &[] },
    Unit { name: "Hz", base: [0, 0, -1, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "1/s", base: [0, 0, -1, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "1/s2", base: [0, 0, -2, 0, 0, 0, 0, 0], display: &[] },
];
