//! What a model provides to the FMI layer. The instance owns the state machine, argument checks
//! and logging; a model only knows its equations and its value array.

use crate::variables::{Unit, ValueReference, Variable};

/// Why a step could not be completed. The instance turns it into fmi2Discard / fmi3Discard and keeps the
/// values of the last good communication point.
#[derive(Debug, Clone, PartialEq)]
pub struct StepFailure(pub String);

/// Static facts about a model: its identity and its variable table.
#[derive(Clone, Copy)]
pub struct ModelInfo {
    /// The `modelIdentifier` (and `modelName`): the name of the binary in the FMU and of the
    /// FMU itself, a C identifier.
    pub model_identifier: &'static str,
    /// The description attribute of the model.
    pub description: &'static str,
    /// The variable table, ordered by value reference.
    pub variables: &'static [Variable],
    /// Documentation of the choices made where the paper is ambiguous (HTML fragments).
    pub documentation: &'static str,
    /// Continuous states (Model Exchange), and their derivatives in the same order.
    pub states: &'static [ValueReference],
    /// The state derivatives, in the order of `states`.
    pub derivatives: &'static [ValueReference],
    /// The number of event indicators `Model::event_indicators` computes.
    pub event_indicators: usize,
    /// The model implements `Model::partial` (fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative
    /// and fmi3GetAdjointDerivative).
    pub directional_derivatives: bool,
    /// The clock of a sampled-data model, if it has one.
    pub clock: Option<SampleClock>,
    /// The `DefaultExperiment` of both modelDescriptions.
    pub experiment: DefaultExperiment,
    /// The publication the equation numbers in the descriptions refer to (an HTML fragment for
    /// the documentation), if any.
    pub reference: Option<&'static str>,
    /// The interfaces the model is exported for; the other is refused at instantiation.
    pub interfaces: Interfaces,
    /// How Co-Simulation advances: the model's own `do_step`, or the core's integration of its
    /// Model Exchange equations.
    pub co_simulation: CoSimulation,
    /// The units the variables refer to; a description lists those used.
    pub units: &'static [Unit],
    /// FMI 3.0: the value reference of the independent variable `time`.
    pub time: ValueReference,
    /// FMI 3.0: the value reference of the first event indicator; indicator `k` is this + k.
    /// FMI 3.0 lists event indicators as variables (§2.4.8, `<EventIndicator>`: "dummy
    /// variables have to be introduced" where an indicator is not a variable of the model).
    pub first_event_indicator: ValueReference,
}

impl ModelInfo {
    /// The facts a model usually leaves as they are, for `..ModelInfo::DEFAULT` after the ones
    /// it declares: both interfaces, its own `do_step`, no states, events, clock, units or
    /// publication, the experiment 0 to 1 s in steps of 1 ms, `time` and the event indicators
    /// at value references 1001 and 1002.
    pub const DEFAULT: ModelInfo = ModelInfo {
        model_identifier: "",
        description: "",
        variables: &[],
        documentation: "",
        states: &[],
        derivatives: &[],
        event_indicators: 0,
        directional_derivatives: false,
        clock: None,
        experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 },
        reference: None,
        interfaces: Interfaces { model_exchange: true, co_simulation: true },
        co_simulation: CoSimulation::Own,
        units: &[],
        time: 1001,
        first_event_indicator: 1002,
    };
}

/// Which interfaces a model is exported for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Interfaces {
    /// Model Exchange.
    pub model_exchange: bool,
    /// Co-Simulation.
    pub co_simulation: bool,
}

/// How a model is advanced in Co-Simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CoSimulation {
    /// `Model::do_step`.
    Own,
    /// The core integrates the Model Exchange equations (`crate::cosimulation`): classical RK4
    /// in steps of at most `step`, stopping at time events (`EventUpdate::next_event_time`)
    /// and at the sign changes of the event indicators, located by bisection, each followed by
    /// `Model::event_update`. The step is also FMI 3.0's `fixedInternalStepSize`.
    FromModelExchange {
        /// The largest internal step \[s\].
        step: f64,
    },
}

/// The experiment an importer runs by default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// `startTime` \[s\].
    pub start_time: f64,
    /// `stopTime` \[s\].
    pub stop_time: f64,
    /// `stepSize` \[s\], the communication step an importer uses by default.
    pub step_size: f64,
}

/// A model's periodic sample clock. FMI 3.0 declares it as a time-based Clock whose interval is
/// the parameter `period`, ticking the discrete variables `clocked`; FMI 2.0 has no clocks, and
/// the model schedules the same samples as time events. Its value reference lies outside the
/// variable table: a clock has no value in the value array.
#[derive(Clone, Copy)]
pub struct SampleClock {
    /// The clock's value reference (FMI 3.0).
    pub vr: ValueReference,
    /// Its name.
    pub name: &'static str,
    /// Its description.
    pub description: &'static str,
    /// The parameter that holds the interval \[s\]; a sampled model samples only while it is > 0.
    pub period: ValueReference,
    /// The discrete variables that change only at its ticks.
    pub clocked: &'static [ValueReference],
}

/// Which master drives a model: plain Co-Simulation (every communication point samples), FMI
/// 3.0 Co-Simulation with event mode (samples at the clock's ticks in Event Mode, steps between
/// them), or Model Exchange.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// Co-Simulation without Event Mode: every communication point samples.
    CoSimulation,
    /// FMI 3.0 Co-Simulation with Event Mode: samples at the clock's ticks.
    EventCoSimulation,
    /// Model Exchange.
    ModelExchange,
}

/// What fmi2NewDiscreteStates / fmi3UpdateDiscreteStates report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// Continuous states were changed by the event (the importer must re-read them).
    pub states_changed: bool,
    /// The time of the next time event, if there is one.
    pub next_event_time: Option<f64>,
    /// The model asks the importer to end the simulation (terminateSimulation).
    pub terminate: bool,
}

impl ModelInfo {
    /// The variable of value reference `vr`. Tables are ordered by value reference; a
    /// reference may be unused (a gap), e.g. 0, which FMI 3.0 models often give `time`.
    pub fn variable(&self, vr: ValueReference) -> Option<&'static Variable> {
        let variables: &'static [Variable] = self.variables;
        variables.binary_search_by_key(&vr, |v| v.vr).ok().map(|i| &variables[i])
    }

    /// The length of the value array: one slot per value reference up to the last variable's.
    pub fn slots(&self) -> usize {
        self.variables.last().map_or(0, |v| v.vr as usize + v.elements())
    }

    /// Does any variable have dimensions?
    pub const fn has_arrays(&self) -> bool {
        let mut i = 0;
        while i < self.variables.len() {
            if !self.variables[i].dimensions.is_empty() {
                return true;
            }
            i += 1;
        }
        false
    }

    /// Why the table cannot be a model's, if it cannot: value references not increasing, or
    /// an array's elements overlapping the next variable, or an array of bytes.
    pub fn check_layout(&self) -> Result<(), String> {
        for w in self.variables.windows(2) {
            if w[1].vr < w[0].vr + w[0].elements() as ValueReference {
                return Err(format!("{} (value reference {}) overlaps {}, which holds {} slots from value reference {}", w[1].name, w[1].vr, w[0].name, w[0].elements(), w[0].vr));
            }
        }
        match self.variables.iter().find(|v| v.ty.is_bytes() && !v.dimensions.is_empty()) {
            Some(v) => Err(format!("{} is an array of {:?}: arrays hold numbers and Booleans only", v.name, v.ty)),
            None => Ok(()),
        }
    }

    /// A fresh value array, indexed by value reference, holding every start value (0 where
    /// there is none, and in the gaps).
    pub fn start_values(&self) -> Vec<f64> {
        let mut values = vec![0.0; self.slots()];
        for v in self.variables {
            values[v.vr as usize..][..v.elements()].fill(v.start.unwrap_or(0.0));
        }
        values
    }

    /// Does any variable hold bytes (String, Binary)?
    pub const fn has_bytes(&self) -> bool {
        let mut i = 0;
        while i < self.variables.len() {
            if self.variables[i].ty.is_bytes() {
                return true;
            }
            i += 1;
        }
        false
    }

    /// Fresh byte values, indexed by value reference like the value array, holding the start
    /// values of the String and Binary variables (empty elsewhere); no slots at all for a model
    /// without such variables.
    pub fn start_bytes(&self) -> Vec<Vec<u8>> {
        if !self.has_bytes() {
            return Vec::new();
        }
        let mut bytes = vec![Vec::new(); self.slots()];
        for v in self.variables {
            if let Some(start) = v.start_bytes {
                bytes[v.vr as usize] = start.to_vec();
            }
        }
        bytes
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

    /// The value array: one slot per value reference (`ModelInfo::start_values`).
    fn values(&self) -> &[f64];
    /// The value array, for the instance to write.
    fn values_mut(&mut self) -> &mut [f64];

    /// The String and Binary values (`ModelInfo::start_bytes`), for a model that has such
    /// variables.
    fn bytes(&self) -> &[Vec<u8>] {
        &[]
    }
    /// The byte values, for the instance to write.
    fn bytes_mut(&mut self) -> &mut [Vec<u8>] {
        &mut []
    }

    /// Check the parameters; the message names the offending one. Called when leaving
    /// initialization mode.
    fn validate(&self) -> Result<(), String> {
        Ok(())
    }

    /// Recompute calculated parameters and, before initialization ends, the initial values of
    /// calculated outputs. Called after parameters changed and before they are read.
    fn update_parameters(&mut self) {}

    /// Recompute outputs that depend directly on inputs, at the instance's time `t`.
    fn update_outputs(&mut self, _t: f64) {}

    /// Recompute the state derivatives (after `update_outputs`). Called only when they are
    /// read: Model Exchange, or a `der(...)` variable; `do_step` must not rely on them.
    fn update_derivatives(&mut self, _t: f64) {}

    /// Initialization is over: the model's internal state starts from the current values.
    fn exit_initialization(&mut self, _t: f64) {}

    /// Advance from `t` to `t + h`. On failure, every value must be as before the call.
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), StepFailure> {
        Err(StepFailure(format!("{} has no Co-Simulation step of its own: its ModelInfo declares CoSimulation::Own", Self::INFO.model_identifier)))
    }

    /// Append the state that is not in the value array (fmi2GetFMUstate, fmi3GetFMUState).
    fn save_hidden(&self, _out: &mut Vec<f64>) {}

    /// Would `hidden`, as made by `save_hidden`, be accepted?
    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String> {
        if hidden.is_empty() { Ok(()) } else { Err(format!("{} values of hidden state, where the model keeps none", hidden.len())) }
    }

    /// Take over `hidden`, already checked by `check_hidden`.
    fn restore_hidden(&mut self, _hidden: &[f64]) {}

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
    /// The time of sample 0 \[s\].
    pub t0: f64,
    /// The index of the last sample taken (a whole number).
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

    /// A sample was taken at t: the index of the sample time at or just before t. Where that
    /// index would be 2^53 or more (or infinite), consecutive indices are no longer distinct
    /// numbers and the period is below the resolution of time: the index stays as it was, so
    /// that the schedule, and an FMU state saved from it, only ever holds exact whole numbers,
    /// and the failure is `update`'s.
    pub fn taken(&mut self, t: f64, period: f64) -> Result<(), StepFailure> {
        let index = ((t - self.t0) / period + 1e-6).floor();
        if !(index < 9_007_199_254_740_992.0) {
            return Err(below_resolution(t, period));
        }
        self.index = index;
        Ok(())
    }

    /// What the event update at t reports: the next sample time as a time event; a failure
    /// only where time cannot resolve the period (the next sample time would not lie after t),
    /// since the importer would be handed the same event time for ever.
    pub fn update(&self, t: f64, period: f64) -> Result<EventUpdate, StepFailure> {
        let following = self.next(period);
        if !(following > t) {
            return Err(below_resolution(t, period));
        }
        Ok(EventUpdate { states_changed: false, next_event_time: Some(following), terminate: false })
    }
}

fn below_resolution(t: f64, period: f64) -> StepFailure {
    StepFailure(format!("sample_period = {period} is below the resolution of time at t = {t}: the next sample time would not advance"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_array_holds_its_slots_and_the_layout_is_checked() {
        static GOOD: [Variable; 2] = [Variable::input(1, "u", 2.0, "").array(&[3]), Variable::output(4, "y", "")];
        let info = ModelInfo { variables: &GOOD, ..ModelInfo::DEFAULT };
        assert!(info.check_layout().is_ok());
        assert_eq!(info.slots(), 5);
        assert_eq!(info.start_values(), [0.0, 2.0, 2.0, 2.0, 0.0]);
        static OVERLAP: [Variable; 2] = [Variable::input(1, "u", 2.0, "").array(&[3]), Variable::output(3, "y", "")];
        let err = ModelInfo { variables: &OVERLAP, ..ModelInfo::DEFAULT }.check_layout().unwrap_err();
        assert!(err.contains("y (value reference 3) overlaps u"), "{err}");
        static TEXTS: [Variable; 1] = [Variable::input(1, "s", 0.0, "").string("a").array(&[2])];
        assert!(ModelInfo { variables: &TEXTS, ..ModelInfo::DEFAULT }.check_layout().is_err());
    }

    #[test]
    fn byte_values_start_at_their_start() {
        static TABLE: [Variable; 2] = [Variable::input(2, "s", 0.0, "").string("Set me!"), Variable::output(3, "b", "").binary(b"")];
        let info = ModelInfo { variables: &TABLE, ..ModelInfo::DEFAULT };
        assert_eq!(info.start_bytes(), [vec![], vec![], b"Set me!".to_vec(), vec![]]);
        assert!(ModelInfo::DEFAULT.start_bytes().is_empty());
    }
}
