//! Co-Simulation from a model's Model Exchange equations (`CoSimulation::FromModelExchange`):
//! a model that declares its states, derivatives, event indicators and event update gets a
//! Co-Simulation interface without writing a step of its own.
//!
//! Between events the states are integrated by the classical fourth-order Runge–Kutta method
//! in steps of at most the declared internal step, with the inputs held. A step ends early at
//! the next time event (`EventUpdate::next_event_time`); a sign change of an event indicator
//! over a step is located by bisection on the length of that step (to a relative 1e-15 of the
//! time, or 200 halvings), and the step is taken again to that length. At each event the
//! model's event update runs, once. Why RK4 and not the Reference FMUs' forward Euler: the
//! same evaluations per step buy four orders, so that a Co-Simulation result agrees with the
//! exact solution to the accuracy a user expects of an FMU, not to the step size.

use crate::model::{EventUpdate, Model, StepFailure};

/// What the integration keeps from one communication step to the next, saved in FMU states.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Schedule {
    /// The next time event the model announced, if any.
    pub next_time_event: Option<f64>,
}

/// How a step ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reached {
    /// The end of the communication step.
    End,
    /// The model asked to terminate at an event at this time, which the values belong to.
    Terminated(f64),
}

/// The event update at the start of the simulation, which Model Exchange importers run when
/// initialization ends (it announces the first time event).
pub fn start<M: Model>(model: &mut M, t: f64, schedule: &mut Schedule) -> Result<EventUpdate, StepFailure> {
    let update = model.event_update(t)?;
    schedule.next_time_event = update.next_event_time;
    Ok(update)
}

/// Advance `model` from `t` to `t + h` in internal steps of at most `internal`. On an error
/// the caller restores the values it saved before the call.
pub fn step<M: Model>(model: &mut M, t: f64, h: f64, internal: f64, schedule: &mut Schedule) -> Result<Reached, StepFailure> {
    let info = M::INFO;
    let nz = info.event_indicators;
    let end = t + h;
    let mut time = t;
    let mut x = read(model, info.states);
    let mut z0 = vec![0.0; nz];
    indicators(model, time, &x, &mut z0);
    let mut z1 = vec![0.0; nz];
    // Each span ends at the next grid point t + k·internal, at the end or at an event; a span
    // that would end within a ten-thousandth of the internal step of the end is merged into
    // it, so that rounding in t never leaves a sliver of a step.
    let mut k = 1.0;
    while time < end {
        while t + k * internal <= time + 1e-4 * internal {
            k += 1.0;
        }
        let mut target = end.min(t + k * internal);
        if end - target < 1e-4 * internal {
            target = end;
        }
        let mut time_event = false;
        if let Some(te) = schedule.next_time_event.filter(|&te| te <= target && te > time) {
            (target, time_event) = (te, true);
        }
        let dt = target - time;
        let mut x1 = rk4(model, time, &x, dt);
        indicators(model, target, &x1, &mut z1);
        let mut event_at = time_event.then_some(target);
        if (0..nz).any(|i| crosses(z0[i], z1[i])) {
            // Bisection on the length of the step: `a` before the crossing, `b` after it.
            let (mut a, mut b) = (0.0, dt);
            let mut zm = vec![0.0; nz];
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if !(m > a && m < b) || b - a <= 1e-15 * time.abs().max(1.0) {
                    break;
                }
                let xm = rk4(model, time, &x, m);
                indicators(model, time + m, &xm, &mut zm);
                if (0..nz).any(|j| crosses(z0[j], zm[j])) {
                    b = m;
                } else {
                    a = m;
                }
            }
            if b < dt {
                x1 = rk4(model, time, &x, b);
                target = time + b;
            }
            event_at = Some(target);
        }
        time = target;
        x = x1;
        write(model, info.states, &x);
        if let Some(te) = event_at {
            model.update_outputs(te);
            let update = model.event_update(te)?;
            schedule.next_time_event = update.next_event_time;
            x = read(model, info.states);
            if update.terminate {
                return Ok(Reached::Terminated(te));
            }
        }
        indicators(model, time, &x, &mut z0);
    }
    model.update_outputs(end);
    Ok(Reached::End)
}

/// A sign change from `before` to `after`; an indicator that starts at 0 (an event just
/// handled left it there) starts none.
fn crosses(before: f64, after: f64) -> bool {
    (before > 0.0 && after <= 0.0) || (before < 0.0 && after >= 0.0)
}

fn read<M: Model>(model: &M, vrs: &[u32]) -> Vec<f64> {
    vrs.iter().map(|&vr| model.values()[vr as usize]).collect()
}

fn write<M: Model>(model: &mut M, vrs: &[u32], x: &[f64]) {
    let values = model.values_mut();
    for (&vr, &v) in vrs.iter().zip(x) {
        values[vr as usize] = v;
    }
}

/// The state derivatives at (t, x).
fn derivatives<M: Model>(model: &mut M, t: f64, x: &[f64]) -> Vec<f64> {
    write(model, M::INFO.states, x);
    model.update_outputs(t);
    model.update_derivatives(t);
    read(model, M::INFO.derivatives)
}

fn indicators<M: Model>(model: &mut M, t: f64, x: &[f64], out: &mut [f64]) {
    if out.is_empty() {
        return;
    }
    write(model, M::INFO.states, x);
    model.update_outputs(t);
    model.event_indicators(t, out);
}

/// One classical RK4 step of length `dt` from (t, x).
fn rk4<M: Model>(model: &mut M, t: f64, x: &[f64], dt: f64) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let axpy = |a: f64, k: &[f64]| -> Vec<f64> { x.iter().zip(k).map(|(x, k)| x + a * k).collect() };
    let k1 = derivatives(model, t, x);
    let k2 = derivatives(model, t + 0.5 * dt, &axpy(0.5 * dt, &k1));
    let k3 = derivatives(model, t + 0.5 * dt, &axpy(0.5 * dt, &k2));
    let k4 = derivatives(model, t + dt, &axpy(dt, &k3));
    let sixth = dt / 6.0;
    (0..x.len()).map(|i| x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])).collect()
}
