//! A ball dropped from 1 m that bounces: der(h) = v, der(v) = g; when h <= 0, h := 0 and
//! v := -e·v. The Reference FMU `BouncingBall`, written from its documented equations and
//! variable list. The documentation's second rule, "when v < v_min then h := 0 and v := 0", is
//! read as the model's own implementation applies it: at a bounce, a rebound slower than v_min
//! leaves the ball at rest on the ground, where it stays (the discrete state `resting`, in the
//! FMU state), so that no bounce of zero height repeats for ever.

use fmu_core::model::{CoSimulation, DefaultExperiment, EventUpdate, Model, ModelInfo, StepFailure};
use fmu_core::variables::{Unit, Variable};

pub const H: u32 = 1;
pub const DER_H: u32 = 2;
pub const V: u32 = 3;
pub const DER_V: u32 = 4;
pub const G: u32 = 5;
pub const E: u32 = 6;
pub const V_MIN: u32 = 7;

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "BouncingBall",
    description: "This model calculates the trajectory, over time, of a ball dropped from a height of 1 m",
    variables: &[
        Variable::state_output(H, "h", 1.0, "Position of the ball").unit("m"),
        Variable::derivative(DER_H, "der(h)", H, "Derivative of h").unit("m/s").depends_on(&[V]),
        Variable::state_output(V, "v", 0.0, "Velocity of the ball").unit("m/s"),
        Variable::derivative(DER_V, "der(v)", V, "Derivative of v").unit("m/s2").depends_on(&[G]),
        Variable::parameter(G, "g", -9.81, "Gravity acting on the ball").unit("m/s2"),
        Variable::parameter(E, "e", 0.7, "Coefficient of restitution").tunable().range(0.5, 1.0),
        Variable::constant(V_MIN, "v_min", 0.1, "Velocity below which the ball stops bouncing").unit("m/s"),
    ],
    states: &[H, V],
    derivatives: &[DER_H, DER_V],
    event_indicators: 1,
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 3.0, step_size: 1e-2 },
    co_simulation: CoSimulation::FromModelExchange { step: 1e-3 },
    units: &[
        Unit { name: "m", base: [0, 1, 0, 0, 0, 0, 0, 0], display: &[] },
        Unit { name: "m/s", base: [0, 1, -1, 0, 0, 0, 0, 0], display: &[] },
        Unit { name: "m/s2", base: [0, 1, -2, 0, 0, 0, 0, 0], display: &[] },
    ],
    time: 0,
    first_event_indicator: 8,
    ..ModelInfo::DEFAULT
};

pub struct BouncingBall {
    v: [f64; 8],
    resting: bool,
}

impl Model for BouncingBall {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        BouncingBall { v: INFO.start_values().try_into().expect("one slot per value reference"), resting: false }
    }

    fn values(&self) -> &[f64] {
        &self.v
    }

    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.v
    }

    fn update_derivatives(&mut self, _t: f64) {
        let v = &mut self.v;
        (v[DER_H as usize], v[DER_V as usize]) = if self.resting { (0.0, 0.0) } else { (v[V as usize], v[G as usize]) };
    }

    fn event_indicators(&mut self, _t: f64, out: &mut [f64]) {
        out[0] = self.v[H as usize];
    }

    fn event_update(&mut self, _t: f64) -> Result<EventUpdate, StepFailure> {
        let v = &mut self.v;
        if self.resting || v[H as usize] > 0.0 {
            return Ok(EventUpdate::default());
        }
        v[H as usize] = 0.0;
        v[V as usize] *= -v[E as usize];
        if v[V as usize] < v[V_MIN as usize] {
            v[V as usize] = 0.0;
            self.resting = true;
        }
        Ok(EventUpdate { states_changed: true, ..EventUpdate::default() })
    }

    fn save_hidden(&self, out: &mut Vec<f64>) {
        out.push(self.resting as u8 as f64);
    }

    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String> {
        match hidden {
            [0.0 | 1.0] => Ok(()),
            _ => Err("the hidden state is one Boolean, resting".into()),
        }
    }

    fn restore_hidden(&mut self, hidden: &[f64]) {
        self.resting = hidden[0] == 1.0;
    }
}

fmu_core::export_fmus!(BouncingBall);
