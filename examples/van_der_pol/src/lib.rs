//! The van der Pol oscillator der(x0) = x1, der(x1) = mu·((1 - x0²)·x1) - x0, with its partial
//! derivatives: the Reference FMU `VanDerPol`, written from its documented equations and
//! variable list.

use fmu_core::model::{CoSimulation, DefaultExperiment, Model, ModelInfo};
use fmu_core::variables::Variable;

pub const X0: u32 = 1;
pub const DER_X0: u32 = 2;
pub const X1: u32 = 3;
pub const DER_X1: u32 = 4;
pub const MU: u32 = 5;

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "VanDerPol",
    description: "This model implements the van der Pol oscillator",
    variables: &[
        Variable::state_output(X0, "x0", 2.0, "the first state"),
        Variable::derivative(DER_X0, "der(x0)", X0, "the derivative of x0").depends_on(&[X1]),
        Variable::state_output(X1, "x1", 0.0, "the second state"),
        Variable::derivative(DER_X1, "der(x1)", X1, "the derivative of x1").depends_on(&[X0, X1]),
        Variable::parameter(MU, "mu", 1.0, "the damping"),
    ],
    states: &[X0, X1],
    derivatives: &[DER_X0, DER_X1],
    directional_derivatives: true,
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 20.0, step_size: 1e-2 },
    co_simulation: CoSimulation::FromModelExchange { step: 1e-3 },
    time: 0,
    ..ModelInfo::DEFAULT
};

pub struct VanDerPol([f64; 6]);

impl Model for VanDerPol {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        VanDerPol(INFO.start_values().try_into().expect("one slot per value reference"))
    }

    fn values(&self) -> &[f64] {
        &self.0
    }

    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.0
    }

    fn update_derivatives(&mut self, _t: f64) {
        let v = &mut self.0;
        let (x0, x1, mu) = (v[X0 as usize], v[X1 as usize], v[MU as usize]);
        v[DER_X0 as usize] = x1;
        v[DER_X1 as usize] = mu * ((1.0 - x0 * x0) * x1) - x0;
    }

    fn partial(&self, unknown: u32, known: u32) -> Option<f64> {
        let (x0, x1, mu) = (self.0[X0 as usize], self.0[X1 as usize], self.0[MU as usize]);
        Some(match (unknown, known) {
            (DER_X0, X0) => 0.0,
            (DER_X0, X1) => 1.0,
            (DER_X1, X0) => -2.0 * x0 * x1 * mu - 1.0,
            (DER_X1, X1) => mu * (1.0 - x0 * x0),
            (X0 | X1, X0 | X1) => (unknown == known) as u8 as f64,
            _ => return None,
        })
    }
}

fmu_core::export_fmus!(VanDerPol);
