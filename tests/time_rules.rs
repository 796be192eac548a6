//! The rules of time in Model Exchange and of the sample clock, through the real shared library,
//! for every model and both FMI versions:
//! - how far back fmi2SetTime / fmi3SetTime may go (FMI 3.0 §3.2.1 fmi3SetTime: not before the
//!   start time, the second last fmi3CompletedIntegratorStep or the last fmi3EnterEventMode;
//!   FMI 2.0 §3.2.2 says the same of fmi2CompletedIntegratorStep and fmi2EnterEventMode);
//! - not past a defined stop time ("If the environment tries to compute past stopTime, the FMU
//!   has to return fmi3Error", fmi3EnterInitializationMode; fmi2SetupExperiment likewise);
//! - the sampled controller and the DAQ in an importer that never calls fmi3SetClock (the
//!   reproduction of issue 17 and of Reference-FMUs' fmusim), and an activation of the clock
//!   between its ticks.

mod common;
use aero_models::{controller, daq};
use common::fmi3::Fmi3;
use common::*;
use std::ffi::{c_int, c_void};

const IDS: [&str; 3] = ["Helicopter2DOF", "QuantizedAdaptiveController", "AeroDAQ"];

/// The Model Exchange calls of one FMI version, the same shape for both.
struct Me {
    version: u8,
    fmi2: Option<Fmi>,
    fmi3: Option<Fmi3>,
    set_time: unsafe extern "C" fn(Component, f64) -> c_int,
    enter_event_mode: unsafe extern "C" fn(Component) -> c_int,
    enter_continuous_time_mode: unsafe extern "C" fn(Component) -> c_int,
    get_state: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int,
    set_state: unsafe extern "C" fn(Component, *mut c_void) -> c_int,
    free_state: unsafe extern "C" fn(Component, *mut *mut c_void) -> c_int,
}

impl Me {
    fn load(version: u8) -> Me {
        if version == 2 {
            let fmi = Fmi::load();
            Me {
                version,
                set_time: fmi.set_time,
                enter_event_mode: fmi.enter_event_mode,
                enter_continuous_time_mode: fmi.enter_continuous_time_mode,
                get_state: fmi.get_fmu_state,
                set_state: fmi.set_fmu_state,
                free_state: fmi.free_fmu_state,
                fmi2: Some(fmi),
                fmi3: None,
            }
        } else {
            let fmi3 = Fmi3::load();
            Me {
                version,
                set_time: fmi3.set_time,
                enter_event_mode: fmi3.enter_event_mode,
                enter_continuous_time_mode: fmi3.enter_continuous_time_mode,
                get_state: fmi3.get_fmu_state,
                set_state: fmi3.set_fmu_state,
                free_state: fmi3.free_fmu_state,
                fmi2: None,
                fmi3: Some(fmi3),
            }
        }
    }

    /// A Model Exchange instance of `id`, initialized at `start` with `stop` (if any), in
    /// Continuous-Time Mode after the event of initialization.
    fn start(&self, id: &str, env: usize, start: f64, stop: Option<f64>) -> Component {
        unsafe {
            let c = match (&self.fmi2, &self.fmi3) {
                (Some(fmi), _) => {
                    let c = fmi.instantiate_me(id, env);
                    assert_eq!((fmi.setup_experiment)(c, 0, 0.0, start, stop.is_some() as c_int, stop.unwrap_or(0.0)), OK);
                    assert_eq!((fmi.enter_initialization_mode)(c), OK);
                    assert_eq!((fmi.exit_initialization_mode)(c), OK);
                    c
                }
                (_, Some(fmi3)) => {
                    let c = fmi3.instantiate_me(id, env);
                    assert_eq!((fmi3.enter_initialization_mode)(c, false, 0.0, start, stop.is_some(), stop.unwrap_or(0.0)), OK);
                    assert_eq!((fmi3.exit_initialization_mode)(c), OK);
                    c
                }
                _ => unreachable!(),
            };
            assert_eq!(self.update(c), OK);
            assert_eq!((self.enter_continuous_time_mode)(c), OK);
            c
        }
    }

    fn update(&self, c: Component) -> c_int {
        match (&self.fmi2, &self.fmi3) {
            (Some(fmi), _) => unsafe {
                let f: unsafe extern "C" fn(Component, *mut EventInfo) -> c_int = fmi.lib.get("fmi2NewDiscreteStates");
                f(c, &mut EventInfo::default())
            },
            (_, Some(fmi3)) => fmi3.update(c).0,
            _ => unreachable!(),
        }
    }

    fn completed(&self, c: Component) -> c_int {
        let (mut enter, mut terminate) = (1 as c_int, 1 as c_int);
        unsafe {
            match (&self.fmi2, &self.fmi3) {
                (Some(fmi), _) => {
                    let f: unsafe extern "C" fn(Component, c_int, *mut c_int, *mut c_int) -> c_int = fmi.lib.get("fmi2CompletedIntegratorStep");
                    f(c, 1, &mut enter, &mut terminate)
                }
                (_, Some(fmi3)) => {
                    let (mut e, mut t) = (true, true);
                    (fmi3.completed_integrator_step)(c, true, &mut e, &mut t)
                }
                _ => unreachable!(),
            }
        }
    }

    fn free(&self, c: Component) {
        unsafe {
            match (&self.fmi2, &self.fmi3) {
                (Some(fmi), _) => (fmi.free_instance)(c),
                (_, Some(fmi3)) => (fmi3.free_instance)(c),
                _ => unreachable!(),
            }
        }
    }

    fn said(&self, env: usize, text: &str) -> bool {
        messages(env).iter().any(|m| m.0 == ERROR && m.2.contains(&format!("fmi{}SetTime", self.version)) && m.2.contains(text))
    }
}

/// Going back in time: allowed within the last completed integrator step (event location),
/// refused before the second last one, before the last event and before the start time, each
/// with a message naming the bound; an FMU state restores the bounds with the time.
#[test]
fn set_time_may_go_back_only_within_the_standards_bounds() {
    for version in [2, 3] {
        let me = Me::load(version);
        for (m, id) in IDS.iter().enumerate() {
            let env = 3000 + 10 * version as usize + m;
            let c = me.start(id, env, 1.0, None);
            let what = format!("FMI {version} {id}: {:?}", messages(env));
            unsafe {
                assert_eq!((me.set_time)(c, 1.1), OK, "{what}");
                assert_eq!(me.completed(c), OK);
                assert_eq!((me.set_time)(c, 1.2), OK);
                assert_eq!(me.completed(c), OK);
                // Back between the two completed steps, and to the second last itself: allowed.
                assert_eq!((me.set_time)(c, 1.3), OK);
                assert_eq!((me.set_time)(c, 1.15), OK, "{what}");
                assert_eq!((me.set_time)(c, 1.1), OK, "{what}");
                assert_eq!((me.set_time)(c, 1.2), OK);
                // An event at 1.2, saved; then on to 2.0.
                assert_eq!((me.enter_event_mode)(c), OK);
                assert_eq!(me.update(c), OK);
                let mut saved: *mut c_void = std::ptr::null_mut();
                assert_eq!((me.get_state)(c, &mut saved), OK);
                assert_eq!((me.enter_continuous_time_mode)(c), OK);
                assert_eq!((me.set_time)(c, 1.5), OK);
                assert_eq!((me.set_time)(c, 1.2), OK, "the time of the last event itself");
                assert_eq!((me.set_time)(c, 1.19), ERROR, "before the last event");
                assert!(me.said(env, &format!("before 1.2, the time of the last fmi{version}EnterEventMode")), "{what}");
                // The simulation cannot go on (Terminated in both versions): time is refused,
                // even a time within the bounds.
                assert_eq!((me.set_time)(c, 1.5), ERROR, "after the refusal");
                assert!(messages(env).iter().any(|m| m.2.contains(&format!("fmi{version}SetTime: not allowed in state Terminated"))), "{what}");
                // A restored state carries its bounds: from the event at 1.2, 1.19 is still
                // refused and 1.3 is fine.
                assert_eq!((me.set_state)(c, saved), OK);
                assert_eq!((me.enter_continuous_time_mode)(c), OK);
                assert_eq!((me.set_time)(c, 1.3), OK, "{what}");
                assert_eq!(me.completed(c), OK);
                assert_eq!((me.set_time)(c, 1.4), OK);
                assert_eq!(me.completed(c), OK);
                assert_eq!((me.set_time)(c, 1.29), ERROR, "before the second last completed step");
                assert!(me.said(env, &format!("before 1.3, the time of the second last fmi{version}CompletedIntegratorStep")), "{what}");
                assert_eq!((me.set_state)(c, saved), OK);
                assert_eq!((me.free_state)(c, &mut saved), OK);
            }
            me.free(c);
            // The start time.
            let c = me.start(id, env, 1.0, None);
            unsafe {
                assert_eq!((me.set_time)(c, 1.0), OK);
                assert_eq!((me.set_time)(c, 0.999), ERROR);
            }
            assert!(me.said(env, "time = 0.999 is before the start time 1"), "FMI {version} {id}: {:?}", messages(env));
            me.free(c);
        }
    }
}

/// With a stop time, fmiSetTime past it is refused (and up to it, with the rounding of an
/// importer's time, allowed); without one, any time ahead is fine.
#[test]
fn set_time_past_the_stop_time_is_refused() {
    for version in [2, 3] {
        let me = Me::load(version);
        for (m, id) in IDS.iter().enumerate() {
            let env = 3100 + 10 * version as usize + m;
            let c = me.start(id, env, 0.0, Some(2.0));
            unsafe {
                assert_eq!((me.set_time)(c, 2.0), OK);
                assert_eq!((me.set_time)(c, 2.0 + 1e-12), OK, "the rounding of the importer's time");
                assert_eq!((me.set_time)(c, 2.001), ERROR);
            }
            assert!(me.said(env, "time = 2.001 is past the stop time 2"), "FMI {version} {id}: {:?}", messages(env));
            me.free(c);
            let c = me.start(id, env, 0.0, None);
            unsafe { assert_eq!((me.set_time)(c, 1e6), OK, "no stop time defined") };
            me.free(c);
        }
    }
}

/// Issue 17's reproduction: the FMI 3.0 controller (defaults) in Co-Simulation with event mode,
/// no fmi3SetClock anywhere. The step to the tick asks for Event Mode, and there the update
/// takes the sample (u follows the reference, z_track grows) and announces the next tick;
/// stepping goes on. Before the fix the update returned fmi3Discard with "sample_period = 0.001
/// is below the resolution of time at t = 0.001" and every later step was refused.
#[test]
fn a_clock_unaware_co_simulation_importer_gets_the_samples() {
    let fmi3 = Fmi3::load();
    let env = 3200;
    let c = fmi3.instantiate_cs_with("QuantizedAdaptiveController", env, true);
    let enter_step_mode: unsafe extern "C" fn(Component) -> c_int = unsafe { fmi3.lib.get("fmi3EnterStepMode") };
    let u = |c| [fmi3.get(c, controller::U[0]), fmi3.get(c, controller::U[1])];
    unsafe {
        assert_eq!((fmi3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!((fmi3.exit_initialization_mode)(c), OK);
        assert_eq!(fmi3.update(c), (OK, Some(0.001)));
        assert_eq!(enter_step_mode(c), OK);
        let mut t = 0.0;
        let mut seen = vec![u(c)];
        for k in 1..=20 {
            let (status, event, last) = fmi3.step_events(c, t, 0.001);
            assert_eq!((status, event), (OK, true), "step {k}: {:?}", messages(env));
            t = last;
            assert_eq!((fmi3.enter_event_mode)(c), OK);
            assert_eq!(fmi3.update(c), (OK, Some((k + 1) as f64 * 0.001)), "tick {k}: {:?}", messages(env));
            seen.push(u(c));
            assert_eq!(enter_step_mode(c), OK);
        }
        assert!(fmi3.get(c, controller::Z_TRACK) > 0.0);
        seen.dedup();
        assert!(seen.len() > 1, "q(u) never left its initial level: {seen:?}");
        (fmi3.free_instance)(c);
    }
    assert!(!messages(env).iter().any(|m| m.2.contains("resolution of time")), "{:?}", messages(env));
}

/// The same in Model Exchange: Event Mode at the time event, no fmi3SetClock, for the
/// controller and the DAQ.
#[test]
fn a_clock_unaware_model_exchange_importer_gets_the_samples() {
    let fmi3 = Fmi3::load();
    for (id, period, watched) in [("QuantizedAdaptiveController", controller::SAMPLE_PERIOD, controller::U[0]), ("AeroDAQ", daq::SAMPLE_PERIOD, daq::MEAS[0])] {
        let env = 3210;
        let c = fmi3.instantiate_me(id, env);
        unsafe {
            assert_eq!((fmi3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0), OK);
            assert_eq!((fmi3.exit_initialization_mode)(c), OK);
            let t_sample = fmi3.get(c, period);
            let (status, mut next) = fmi3.update(c);
            assert_eq!(status, OK);
            assert_eq!((fmi3.enter_continuous_time_mode)(c), OK);
            let mut seen = vec![fmi3.get(c, watched)];
            for k in 1..=10 {
                let t = next.expect("the next sample announced as a time event");
                assert_eq!(t, k as f64 * t_sample);
                assert_eq!((fmi3.set_time)(c, t), OK);
                if id == "AeroDAQ" {
                    // A moving pitch, so that each sample reads something new.
                    assert_eq!(fmi3.set(c, daq::TRUE[0], 0.1 * k as f64), OK);
                }
                assert_eq!((fmi3.enter_event_mode)(c), OK);
                let (status, n) = fmi3.update(c);
                assert_eq!(status, OK, "{id} at {t}: {:?}", messages(env));
                next = n;
                seen.push(fmi3.get(c, watched));
                assert_eq!((fmi3.enter_continuous_time_mode)(c), OK);
            }
            seen.dedup();
            assert!(seen.len() > 1, "{id}: the samples never changed {watched}: {seen:?}");
            (fmi3.free_instance)(c);
        }
    }
}

/// fmi3SetClock between two ticks is the importer's error, refused with the ticks named; an
/// activation at the tick a time event has just sampled takes no second sample; a clock that
/// does not tick (the controller's continuous mode) cannot be activated.
#[test]
fn the_clock_is_activated_only_at_its_ticks() {
    let fmi3 = Fmi3::load();
    let clock = controller::SAMPLE_CLOCK;
    let env = 3220;
    let c = fmi3.instantiate_me("QuantizedAdaptiveController", env);
    fmi3.initialize_with(c, 0.0, &[]);
    unsafe {
        assert_eq!((fmi3.set_clock)(c, &clock, 1, &true), OK, "at the start, the tick of initialization's sample");
        assert_eq!(fmi3.update(c), (OK, Some(0.001)));
        assert_eq!((fmi3.enter_continuous_time_mode)(c), OK);
        assert_eq!((fmi3.set_time)(c, 0.001), OK);
        assert_eq!((fmi3.enter_event_mode)(c), OK);
        assert_eq!(fmi3.update(c), (OK, Some(0.002)), "the time event samples");
        let z = fmi3.get(c, controller::Z_TRACK);
        let u = fmi3.get(c, controller::U[0]);
        assert_eq!((fmi3.set_clock)(c, &clock, 1, &true), OK, "the tick just sampled");
        assert_eq!(fmi3.update(c), (OK, Some(0.002)), "no second sample");
        assert_eq!((fmi3.get(c, controller::Z_TRACK), fmi3.get(c, controller::U[0])), (z, u));
        assert_eq!((fmi3.enter_continuous_time_mode)(c), OK);
        assert_eq!((fmi3.set_time)(c, 0.0015), OK);
        assert_eq!((fmi3.enter_event_mode)(c), OK);
        assert_eq!((fmi3.set_clock)(c, &clock, 1, &true), ERROR);
        (fmi3.free_instance)(c);
    }
    assert!(messages(env).iter().any(|m| m.0 == ERROR && m.2.contains("fmi3SetClock: activated at t = 0.0015, between its ticks at 0.001 and 0.002")), "{:?}", messages(env));
    let env = 3221;
    let c = fmi3.instantiate_me("QuantizedAdaptiveController", env);
    fmi3.initialize_with(c, 0.0, &[(controller::SAMPLE_PERIOD, 0.0)]);
    unsafe { assert_eq!((fmi3.set_clock)(c, &clock, 1, &true), ERROR) };
    assert!(messages(env).iter().any(|m| m.0 == ERROR && m.2.contains("does not tick in this run")), "{:?}", messages(env));
    unsafe { (fmi3.free_instance)(c) };
}

/// The storm guard stays where time truly cannot resolve the period (t = 1e17, FMI 3.0, no
/// clock), and says so; at 1e6 the same update announces the next sample.
#[test]
fn the_storm_guard_fires_only_where_time_cannot_resolve_the_period() {
    let fmi3 = Fmi3::load();
    let env = 3230;
    for (start, expected) in [(1e17, DISCARD), (1e6, OK)] {
        let c = fmi3.instantiate_me("QuantizedAdaptiveController", env);
        fmi3.initialize_with(c, start, &[]);
        let (status, next) = fmi3.update(c);
        assert_eq!(status, expected, "at {start}");
        if expected == OK {
            assert!(next.unwrap() > start);
        }
        unsafe { (fmi3.free_instance)(c) };
    }
    assert!(messages(env).iter().any(|m| m.0 == DISCARD && m.2.contains("is below the resolution of time at t = 100000000000000000")), "{:?}", messages(env));
}

/// A period so small that the index of the sample taken is no longer an exact whole number
/// (beyond 2^53 at t = 1 ms for 1e-300 s; infinite for the smallest subnormal) ends the run at
/// that event with the storm guard's message, and the FMU state saved there, by either model,
/// restores: the schedule never holds an index its own state check refuses.
#[test]
fn a_period_below_the_resolution_of_time_leaves_a_state_that_restores() {
    let fmi3 = Fmi3::load();
    let env = 3240;
    for (id, period) in [("QuantizedAdaptiveController", controller::SAMPLE_PERIOD), ("AeroDAQ", daq::SAMPLE_PERIOD)] {
        for p in [1e-300, 5e-324] {
            let what = format!("{id}, sample_period = {p:e}");
            let c = fmi3.instantiate_me(id, env);
            fmi3.initialize_with(c, 0.0, &[(period, p)]);
            unsafe {
                assert_eq!(fmi3.update(c).0, OK, "{what}: {:?}", messages(env));
                assert_eq!((fmi3.enter_continuous_time_mode)(c), OK);
                assert_eq!((fmi3.set_time)(c, 0.001), OK);
                assert_eq!((fmi3.enter_event_mode)(c), OK);
                assert_eq!(fmi3.update(c).0, DISCARD, "{what}: {:?}", messages(env));
                let mut state: *mut c_void = std::ptr::null_mut();
                assert_eq!((fmi3.get_fmu_state)(c, &mut state), OK);
                assert_eq!((fmi3.set_fmu_state)(c, state), OK, "{what}: {:?}", messages(env));
                let bytes = fmi3.serialized(c);
                let mut restored: *mut c_void = std::ptr::null_mut();
                assert_eq!((fmi3.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut restored), OK, "{what}: {:?}", messages(env));
                assert_eq!((fmi3.free_fmu_state)(c, &mut state), OK);
                assert_eq!((fmi3.free_fmu_state)(c, &mut restored), OK);
                (fmi3.free_instance)(c);
            }
        }
    }
    assert!(messages(env).iter().any(|m| m.0 == DISCARD && m.2.contains("is below the resolution of time at t = 0.001")), "{:?}", messages(env));
}
