//! What the random-call drivers of both FMI versions share (tests/random_calls.rs,
//! tests/fmi3_random_calls.rs), each including it with `#[path = "random_support/mod.rs"] mod
//! random_support;`: the hostile Real arguments, reading what a call told the logger, and the
//! shadow of an instance's time (the bounds of fmiSetTime) with the times that probe them.

use crate::common::{ERROR, LOG, OK, messages};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::ffi::c_int;
use std::sync::Mutex;

/// A Real argument: mostly ordinary, often hostile (NaN, ±Inf, huge, tiny, zero).
pub fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -50.0..50.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e-300),
        1 => Just(0.0),
    ]
}

/// The number of messages logged for environment `env` so far.
pub fn count_messages(env: usize) -> usize {
    LOG.lock().unwrap().iter().filter(|m| m.0 == env).count()
}

/// What a call of `function` told the logger of environment `env` (None: no logger), which had
/// `before` messages when it was made.
pub struct Told {
    pub messages: Vec<String>,
    /// A message of `function` refuses it for the instance's state.
    pub refused_for_state: bool,
    /// A message names `function`, or none could: no logger, or error messages switched off
    /// (`errors_logged` false). A hostile argument (NULL array, say) may be reported before the
    /// state, so any message naming the function will do.
    pub said: bool,
    /// The instance has a logger that hears error messages: a refusal must give its reason.
    pub heard: bool,
}

pub fn told(function: &str, env: Option<usize>, before: Option<usize>, errors_logged: bool) -> Told {
    let messages: Vec<String> = match (env, before) {
        (Some(env), Some(n)) => messages(env).into_iter().skip(n).map(|m| m.2).collect(),
        _ => Vec::new(),
    };
    let refused_for_state = messages.iter().any(|m| m.starts_with(function) && m.contains("not allowed in state"));
    let said = env.is_none() || !errors_logged || messages.iter().any(|m| m.starts_with(function));
    let heard = env.is_some() && before.is_some() && errors_logged;
    Told { messages, refused_for_state, said, heard }
}

/// How often the shadows judged each rule (and abstained), over all sequences: printed, so
/// that a reader sees the rules exercised, and required for the default number of sequences.
static JUDGED: Mutex<BTreeMap<&'static str, usize>> = Mutex::new(BTreeMap::new());

pub fn tally(rule: &'static str) {
    *JUDGED.lock().unwrap().entry(rule).or_default() += 1;
}

pub fn tallies() -> BTreeMap<&'static str, usize> {
    JUDGED.lock().unwrap().clone()
}

/// A call whose status the shadow predicts, by `rule`: it must return `expected`, and a
/// refusal that the logger hears must say `reason` (a part of the message).
pub fn verdict(rule: &'static str, function: &str, status: c_int, expected: c_int, reason: Option<&str>, told: &Told, context: &dyn std::fmt::Debug) {
    tally(rule);
    assert_eq!(status, expected, "{function} ({rule}): returned {status}, the shadow expects {expected}: {:?} ({context:?})", told.messages);
    if let Some(reason) = reason.filter(|_| told.heard) {
        assert!(told.messages.iter().any(|m| m.starts_with(function) && m.contains(reason)), "{function} ({rule}): no message says {reason:?}: {:?} ({context:?})", told.messages);
    }
}

/// The number of sequences from which a coverage entry is judged. `FEW`, the valgrind run's
/// (build/valgrind.sh), for what more than 70 % of single sequences reach (counted over 300):
/// all eight miss it with a chance below 1e-4, so memcheck is seen to have watched the
/// instances stepped, read, written, saved, restored and reset, not only refusals. `MANY` for
/// the rarer rest; the rarest (3 % of single sequences: fmi2SetTime past the stop time or
/// before the second last completed step) escape the default 200 with a chance near 0.2 %.
pub const FEW: u32 = 8;
pub const MANY: u32 = 100;

/// The rules of fmiSetTime the shadows judge (`Times::rule`), each with the number of
/// sequences from which it must have been judged.
pub const SET_TIME_RULES: [(&str, u32); 6] = [
    ("SetTime within the bounds: OK", FEW), ("SetTime not finite: Error", MANY), ("SetTime before the start time: Error", MANY),
    ("SetTime before the second last completed step: Error", MANY), ("SetTime before the last event: Error", MANY), ("SetTime past the stop time: Error", MANY),
];

/// Every rule in `rules` judged at least once, if `cases` sequences are enough to expect it.
pub fn assert_judged(rules: &[(&str, u32)], cases: u32) {
    let judged = tallies();
    for (rule, _) in rules.iter().filter(|(_, from)| cases >= *from) {
        assert!(judged.get(rule).is_some_and(|&n| n > 0), "no call was judged by the rule {rule:?} in {cases} sequences");
    }
}

/// Every (function, status) of `must` returned at least once, if `cases` sequences are enough
/// to expect it; fewer than `FEW` are not judged at all, and say so.
pub fn assert_reached(outcomes: &BTreeMap<(&'static str, c_int), usize>, must: &[(&str, c_int, u32)], cases: u32) {
    if cases < FEW {
        eprintln!("coverage not judged for {cases} sequences (judged from {FEW} on)");
    }
    for (f, status, _) in must.iter().filter(|(_, _, from)| cases >= *from) {
        assert!(outcomes.get(&(*f, *status)).is_some_and(|&n| n > 0), "no call of {f} returned {status} in {cases} sequences");
    }
}

/// Model Exchange: which rule set the earliest time fmiSetTime may set (FMI 3.0 §3.2.1
/// fmi3SetTime, FMI 2.0 §3.2.2 fmi2CompletedIntegratorStep).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Since {
    StartTime,
    CompletedIntegratorStep,
    EnterEventMode,
}

/// The shadow's account of an instance's time: the time itself, the stop time, and how far
/// back fmiSetTime may go (not before the start time, the time of the second last completed
/// integrator step or of the last fmiEnterEventMode), with the last completed step, which
/// becomes a bound at the next. Part of a saved FMU state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Times {
    pub time: f64,
    pub stop: Option<f64>,
    pub earliest: f64,
    pub since: Since,
    pub last_completed: Option<f64>,
}

/// A bound that fmiSetTime(t) breaks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    NotFinite,
    Floor(Since),
    Stop,
}

impl Times {
    /// At instantiation (start 0, no stop time), fmiReset, fmi2SetupExperiment,
    /// fmi3EnterInitializationMode.
    pub fn start(start: f64, stop: Option<f64>) -> Times {
        Times { time: start, stop, earliest: start, since: Since::StartTime, last_completed: None }
    }

    fn raise(&mut self, t: f64, since: Since) {
        if t >= self.earliest {
            (self.earliest, self.since) = (t, since);
        }
    }

    /// fmiCompletedIntegratorStep at the current time: the step before it is now a bound.
    pub fn completed_step(&mut self) {
        if let Some(previous) = self.last_completed {
            self.raise(previous, Since::CompletedIntegratorStep);
        }
        self.last_completed = Some(self.time);
    }

    /// fmiEnterEventMode at the current time.
    pub fn event(&mut self) {
        self.raise(self.time, Since::EnterEventMode);
    }

    /// The bound fmiSetTime(t) breaks, if any, in the order the instance checks them.
    pub fn refusal(&self, t: f64) -> Option<Bound> {
        if !t.is_finite() {
            Some(Bound::NotFinite)
        } else if t < self.earliest {
            Some(Bound::Floor(self.since))
        } else if self.stop.is_some_and(|stop| t > stop + 1e-9 * t.abs().max(1.0)) {
            Some(Bound::Stop)
        } else {
            None
        }
    }

    /// The rule a call of fmiSetTime(t) is judged by, and the part of the message that names
    /// the bound it breaks (`v`: the FMI version).
    pub fn rule(&self, t: f64, v: u8) -> (&'static str, Option<String>) {
        let earliest = self.earliest;
        match self.refusal(t) {
            None => ("SetTime within the bounds: OK", None),
            Some(Bound::NotFinite) => ("SetTime not finite: Error", Some(format!("time = {t} is not finite"))),
            Some(Bound::Floor(Since::StartTime)) => ("SetTime before the start time: Error", Some(format!("time = {t} is before the start time {earliest}"))),
            Some(Bound::Floor(Since::CompletedIntegratorStep)) => (
                "SetTime before the second last completed step: Error",
                Some(format!("time = {t} is before {earliest}, the time of the second last fmi{v}CompletedIntegratorStep")),
            ),
            Some(Bound::Floor(Since::EnterEventMode)) => (
                "SetTime before the last event: Error",
                Some(format!("time = {t} is before {earliest}, the time of the last fmi{v}EnterEventMode")),
            ),
            Some(Bound::Stop) => ("SetTime past the stop time: Error", Some(format!("time = {t} is past the stop time {}", self.stop.unwrap()))),
        }
    }

    /// The time `arg` stands for, for an instance with these times and (FMI 3.0, a sampled
    /// model) its sample schedule as (t0, period, index of the last sample).
    pub fn resolve(&self, arg: TimeArg, ticks: Option<(f64, f64, f64)>) -> f64 {
        match arg {
            TimeArg::Raw(t) => t,
            TimeArg::Ahead(d) => self.time + d,
            TimeArg::Floor(d) => self.earliest + d,
            TimeArg::LastCompleted(d) => self.last_completed.unwrap_or(self.earliest) + d,
            TimeArg::Stop(d) => self.stop.unwrap_or(self.time + 0.05) + d,
            TimeArg::Tick(k, frac) => match ticks {
                // The library's own arithmetic for a tick (SampleSchedule::next, ::last).
                Some((t0, period, index)) => t0 + (index + k as f64) * period + frac * period,
                None => self.time + 1e-3 * (k as f64 + frac),
            },
        }
    }

    /// The standard's rule for fmiSetTime, judged on a call in a state that allows it: the
    /// status the shadow predicts, and the message naming the bound of a refusal. The time is
    /// the new one if the call worked.
    pub fn judge_set_time(&mut self, v: u8, t: f64, status: c_int, told: &Told) {
        let (rule, reason) = self.rule(t, v);
        let expected = if reason.is_some() { ERROR } else { OK };
        verdict(rule, &format!("fmi{v}SetTime"), status, expected, reason.as_deref(), told, &(t, *self));
        if status == OK {
            self.time = t;
        }
    }
}

/// A time for fmiSetTime, relative to what the shadow knows of the instance, so that random
/// calls land on both sides of each bound.
#[derive(Clone, Copy, Debug)]
pub enum TimeArg {
    /// As it is (mostly in [0, 1), sometimes hostile).
    Raw(f64),
    /// The instance's time plus this.
    Ahead(f64),
    /// The earliest time allowed plus this.
    Floor(f64),
    /// The time of the last completed integrator step plus this.
    LastCompleted(f64),
    /// The stop time plus this.
    Stop(f64),
    /// FMI 3.0, a sampled model: the k-th tick from the last sample, plus this share of the
    /// period.
    Tick(u8, f64),
}

/// A small difference: none, beyond the rounding an importer's time may have (1e-12) and the
/// slack of the stop time (1e-9), or a little more.
fn nudge() -> impl Strategy<Value = f64> {
    prop_oneof![3 => Just(0.0), 1 => Just(-1e-12), 1 => Just(1e-12), 1 => Just(-1e-6), 1 => Just(1e-6), 2 => -0.01..0.01f64]
}

pub fn time_arg() -> impl Strategy<Value = TimeArg> {
    prop_oneof![
        3 => prop_oneof![4 => 0.0..1.0f64, 1 => real()].prop_map(TimeArg::Raw),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)].prop_map(TimeArg::Raw),
        6 => prop_oneof![3 => 0.0..0.02f64, 1 => -0.01..0.0f64].prop_map(TimeArg::Ahead),
        3 => nudge().prop_map(TimeArg::Floor),
        1 => nudge().prop_map(TimeArg::LastCompleted),
        2 => nudge().prop_map(TimeArg::Stop),
        4 => (0..3u8, prop_oneof![3 => Just(0.0), 1 => Just(0.5), 1 => Just(-0.5), 1 => Just(-5e-10), 1 => Just(-2e-9), 1 => Just(2e-9)]).prop_map(|(k, f)| TimeArg::Tick(k, f)),
    ]
}

/// A stop time for fmi2SetupExperiment / fmi3EnterInitializationMode: none, a hostile one, or
/// one a little after `start`, within reach of the times of `time_arg`.
pub fn stop_time() -> impl Strategy<Value = StopTime> {
    prop_oneof![4 => Just(StopTime::None), 1 => real().prop_map(StopTime::Raw), 3 => (0.01..0.5f64).prop_map(StopTime::After)]
}

#[derive(Clone, Copy, Debug)]
pub enum StopTime {
    None,
    Raw(f64),
    After(f64),
}

impl StopTime {
    pub fn of(self, start: f64) -> Option<f64> {
        match self {
            StopTime::None => None,
            StopTime::Raw(t) => Some(t),
            StopTime::After(d) => Some(start + d),
        }
    }
}
