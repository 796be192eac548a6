//! The Dahlquist test equation der(x) = -k·x, whose solution is x(t) = x(0)·exp(-k·t): the
//! Reference FMU `Dahlquist`, written from its documented equation and variable list.

use fmu_core::model::{CoSimulation, DefaultExperiment, Model, ModelInfo};
use fmu_core::variables::Variable;

pub const X: u32 = 1;
pub const DER_X: u32 = 2;
pub const K: u32 = 3;

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "Dahlquist",
    description: "This model implements the Dahlquist test equation",
    variables: &[
        Variable::state_output(X, "x", 1.0, "the only state"),
        Variable::derivative(DER_X, "der(x)", X, "the derivative of x").depends_on(&[X]),
        Variable::parameter(K, "k", 1.0, "the decay rate"),
    ],
    states: &[X],
    derivatives: &[DER_X],
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.1 },
    co_simulation: CoSimulation::FromModelExchange { step: 1e-3 },
    time: 0,
    ..ModelInfo::DEFAULT
};

pub struct Dahlquist([f64; 4]);

impl Model for Dahlquist {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Dahlquist(INFO.start_values().try_into().expect("one slot per value reference"))
    }

    fn values(&self) -> &[f64] {
        &self.0
    }

    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.0
    }

    fn update_derivatives(&mut self, _t: f64) {
        let v = &mut self.0;
        v[DER_X as usize] = -v[K as usize] * v[X as usize];
    }
}

fmu_core::export_fmus!(Dahlquist);
