//! What a model provides to the FMI layer. The instance owns the state machine, argument checks
//! and logging; a model only knows its equations and its value array.

use crate::variables::{Variable, ValueReference};

/// Why a step could not be completed. The instance turns it into fmi2Discard and keeps the
/// values of the last good communication point.
#[derive(Debug, Clone, PartialEq)]
pub struct StepFailure(pub String);

/// Static facts about a model: its identity and its variable table.
#[derive(Clone, Copy)]
pub struct ModelInfo {
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub variables: &'static [Variable],
    /// Documentation of the choices made where the paper is ambiguous (HTML fragments).
    pub documentation: &'static str,
    /// Continuous states (Model Exchange), and their derivatives in the same order.
    pub states: &'static [ValueReference],
    pub derivatives: &'static [ValueReference],
    pub event_indicators: usize,
    /// The model implements `Model::partial` (fmi2GetDirectionalDerivative).
    pub directional_derivatives: bool,
    /// The clock of a sampled-data model, if it has one.
    pub clock: Option<SampleClock>,
    /// The `DefaultExperiment` of both modelDescriptions.
    pub experiment: DefaultExperiment,
    /// The publication the equation numbers in the descriptions refer to (an HTML fragment for
    /// the documentation), if any.
    pub reference: Option<&'static str>,
}

/// The experiment an importer runs by default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// A model's periodic sample clock. FMI 3.0 declares it as a time-based Clock whose interval is
/// the parameter `period`, ticking the discrete variables `clocked`; FMI 2.0 has no clocks, and
/// the model schedules the same samples as time events. Its value reference lies outside the
/// variable table: a clock has no value in the value array.
#[derive(Clone, Copy)]
pub struct SampleClock {
    pub vr: ValueReference,
    pub name: &'static str,
    pub description: &'static str,
    /// The parameter that holds the interval [s]; a sampled model samples only while it is > 0.
    pub period: ValueReference,
    /// The discrete variables that change only at its ticks.
    pub clocked: &'static [ValueReference],
}

/// Which master drives a model: plain Co-Simulation (every communication point samples), FMI
/// 3.0 Co-Simulation with event mode (samples at the clock's ticks in Event Mode, steps between
/// them), or Model Exchange.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    CoSimulation,
    EventCoSimulation,
    ModelExchange,
}

/// What fmi2NewDiscreteStates / fmi3UpdateDiscreteStates report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// Continuous states were changed by the event (the importer must re-read them).
    pub states_changed: bool,
    pub next_event_time: Option<f64>,
}

impl ModelInfo {
    pub fn variable(&self, vr: ValueReference) -> Option<&'static Variable> {
        // Tables are dense and ordered by value reference (checked by a unit test).
        self.variables.get(vr as usize).filter(|v| v.vr == vr)
    }

    /// A fresh value array holding every start value (0 where there is none).
    pub fn start_values(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.start.unwrap_or(0.0)).collect()
    }
}

/// A model's equations over its value array (indexed by value reference).
///
/// `update_outputs` computes everything that follows from time, inputs, states and discrete
/// states into the value array, except the state derivatives, which `update_derivatives`
/// computes on demand.
pub trait Model: Sized + Send + 'static {
    /// The model's facts: identity, variable table, interfaces, experiment.
    const INFO: &'static ModelInfo;

    /// A new instance's model, holding every start value.
    fn new() -> Self;

    /// Called once after instantiation: which master drives this model.
    fn configure(&mut self, _drive: Drive) {}

    /// A sampled-data model, while it samples on its schedule (Model Exchange, Co-Simulation
    /// with event mode, after initialization): the samples taken. The instance reads the period
    /// from the clock's parameter.
    fn schedule(&self) -> Option<&SampleSchedule> {
        None
    }

    fn values(&self) -> &[f64];
    fn values_mut(&mut self) -> &mut [f64];

    /// Check the parameters; the message names the offending one. Called when leaving
    /// initialization mode.
    fn validate(&self) -> Result<(), String>;

    /// Recompute calculated parameters and, before initialization ends, the initial values of
    /// calculated outputs. Called after parameters changed and before they are read.
    fn update_parameters(&mut self);

    /// Recompute outputs that depend directly on inputs, at the instance's time `t`.
    fn update_outputs(&mut self, t: f64);

    /// Recompute the state derivatives (after `update_outputs`). Called only when they are
    /// read: Model Exchange, or a `der(...)` variable; `do_step` must not rely on them.
    fn update_derivatives(&mut self, _t: f64) {}

    /// Initialization is over: the model's internal state starts from the current values.
    fn exit_initialization(&mut self, t: f64);

    /// Advance from `t` to `t + h`. On failure, every value must be as before the call.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure>;

    /// Append the state that is not in the value array (fmi2GetFMUstate).
    fn save_hidden(&self, out: &mut Vec<f64>);

    /// Would `hidden`, as made by `save_hidden`, be accepted?
    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String>;

    /// Take over `hidden`, already checked by `check_hidden`.
    fn restore_hidden(&mut self, hidden: &[f64]);

    /// Model Exchange: the event indicators at the current values.
    fn event_indicators(&mut self, _t: f64, _out: &mut [f64]) {}

    /// Event Mode: update the discrete states at time `t`; a sampled-data model takes the
    /// sample that is due at `t` (`SampleSchedule::due`), however the importer came to the
    /// event.
    fn event_update(&mut self, _t: f64) -> Result<EventUpdate, StepFailure> {
        Ok(EventUpdate::default())
    }

    /// Nominal values of the continuous states, in the order of `ModelInfo::states`.
    fn nominals(&self, out: &mut [f64]) {
        out.fill(1.0);
    }

    /// ∂unknown/∂known at the current values, where `unknown` is a state derivative or an
    /// output and `known` a state or an input; `None` if the pair is not one of those.
    fn partial(&self, _unknown: ValueReference, _known: ValueReference) -> Option<f64> {
        None
    }
}

/// The samples of a sampled-data model in Model Exchange and in FMI 3.0 Co-Simulation with
/// Event Mode: sample k is due at t0 + k·T, computed from k so that the times do not drift.
/// `index` is the last sample taken; the sample of initialization is sample 0.
///
/// The same schedule serves every importer, in both versions: each event update reports the
/// next sample time as a time event (nextEventTime), and the sample due at an event is taken
/// whether the importer came for that time event, for the clock's tick (FMI 3.0, fmi3SetClock:
/// the clock's ticks are the same times) or for both, once per tick. FMI 3.0 counts
/// nextEventTime and the clock's interval alike as announcements of time events (§2.3, Event
/// Mode), so an importer that knows nothing of clocks still samples at every tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampleSchedule {
    pub t0: f64,
    pub index: f64,
}

impl SampleSchedule {
    /// Initialization at t took sample 0.
    pub fn start(t: f64) -> SampleSchedule {
        SampleSchedule { t0: t, index: 0.0 }
    }

    /// The time of the next sample.
    pub fn next(&self, period: f64) -> f64 {
        self.t0 + (self.index + 1.0) * period
    }

    /// The time of the last sample taken.
    pub fn last(&self, period: f64) -> f64 {
        self.t0 + self.index * period
    }

    /// Is the next sample due at t (within a billionth of the period, the rounding of an
    /// importer's time; an event after its time takes it late, as nextEventTime allows)?
    pub fn due(&self, t: f64, period: f64) -> bool {
        t >= self.next(period) - 1e-9 * period
    }

    /// May the clock be activated at t? At the tick of the sample due, or again at the tick
    /// of the sample just taken (the time event came first, or initialization took it), which
    /// takes no second sample.
    pub fn on_tick(&self, t: f64, period: f64) -> bool {
        self.due(t, period) || (t - self.last(period)).abs() <= 1e-9 * period
    }

    /// A sample was taken at t: the index of the sample time at or just before t.
    pub fn taken(&mut self, t: f64, period: f64) {
        self.index = ((t - self.t0) / period + 1e-6).floor();
    }

    /// What the event update at t reports: the next sample time as a time event; a failure
    /// only where time cannot resolve the period (the next sample time would not lie after t),
    /// since the importer would be handed the same event time for ever.
    pub fn update(&self, t: f64, period: f64) -> Result<EventUpdate, StepFailure> {
        let following = self.next(period);
        if !(following > t) {
            return Err(StepFailure(format!(
                "sample_period = {period} is below the resolution of time at t = {t}: the next sample time would not advance")));
        }
        Ok(EventUpdate { states_changed: false, next_event_time: Some(following) })
    }
}
