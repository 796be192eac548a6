//! A stair signal: time events every second, each incrementing `counter`: the Reference FMU
//! `Stair`, written from its documented behaviour and variable list. `counter` is declared with
//! max = 10; the event that brings it to 10 asks the importer to end the simulation, since no
//! event after it can increment it.

use fmu_core::model::{CoSimulation, DefaultExperiment, EventUpdate, Model, ModelInfo, StepFailure};
use fmu_core::variables::Variable;

pub const COUNTER: u32 = 1;

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "Stair",
    description: "This model generates a stair signal using time events",
    variables: &[Variable::state_output(COUNTER, "counter", 1.0, "counts the seconds").int32().discrete().max(10.0).depends_on_all()],
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.2 },
    co_simulation: CoSimulation::FromModelExchange { step: 0.2 },
    time: 0,
    ..ModelInfo::DEFAULT
};

pub struct Stair {
    v: [f64; 2],
    /// The time of the next increment.
    next: f64,
}

impl Model for Stair {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Stair { v: INFO.start_values().try_into().expect("one slot per value reference"), next: 1.0 }
    }

    fn values(&self) -> &[f64] {
        &self.v
    }

    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.v
    }

    fn exit_initialization(&mut self, t: f64) {
        self.next = t.floor() + 1.0;
    }

    fn event_update(&mut self, t: f64) -> Result<EventUpdate, StepFailure> {
        let counter = &mut self.v[COUNTER as usize];
        // Due within a billionth of a second: an importer's time is a sum of steps.
        if t >= self.next - 1e-9 && *counter < 10.0 {
            *counter += 1.0;
            self.next += 1.0;
        }
        Ok(EventUpdate { next_event_time: Some(self.next), terminate: *counter >= 10.0, ..EventUpdate::default() })
    }

    fn save_hidden(&self, out: &mut Vec<f64>) {
        out.push(self.next);
    }

    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String> {
        match hidden {
            [next] if next.is_finite() => Ok(()),
            _ => Err("the hidden state is one finite time, the next increment's".into()),
        }
    }

    fn restore_hidden(&mut self, hidden: &[f64]) {
        self.next = hidden[0];
    }
}

fmu_core::export_fmus!(Stair);
