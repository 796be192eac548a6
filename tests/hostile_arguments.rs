//! Arguments the standard forbids or that no finite arithmetic can honour, through the real
//! shared library, for the three models and both interfaces: each is refused with fmi2Error (or ends
//! the simulation with fmi2Discard where the standard asks for that), with a message naming the
//! function, and the instance stays usable.

mod common;
use aero_models::controller;
use common::*;
use std::ffi::{CString, c_int};

const MODELS: [&str; 3] = ["Helicopter2DOF", "QuantizedAdaptiveController", "AeroDAQ"];
const CS: c_int = 1;
const ME: c_int = 0;
const INF: f64 = f64::INFINITY;

/// The last message logged for `env`, which must name `function`.
fn last_message_names(env: usize, function: &str) {
    let msgs = messages(env);
    let last = msgs.last().unwrap_or_else(|| panic!("nothing logged for {env}"));
    assert!(last.2.starts_with(function), "{last:?}");
}

#[test]
fn instantiate_without_callback_functions_returns_null() {
    let fmi = Fmi::load();
    for id in MODELS {
        let guid = CString::new(fmu_core::model_description::guid(aero_fmu::by_identifier(id).unwrap())).unwrap();
        for fmu_type in [CS, ME] {
            let c = unsafe { (fmi.instantiate)(c"x".as_ptr(), fmu_type, guid.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 1) };
            assert!(c.is_null(), "{id} type {fmu_type}: functions = NULL must give NULL");
        }
        // A struct without a logger is allowed: the messages are dropped, the FMU works.
        let cb = Callbacks { logger: None, allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() };
        let c = unsafe { (fmi.instantiate)(c"x".as_ptr(), CS, guid.as_ptr(), std::ptr::null(), &cb, 0, 1) };
        assert!(!c.is_null());
        fmi.initialize(c, 0.0);
        unsafe {
            assert_eq!((fmi.do_step)(c, 0.0, 1e-3, 1), OK);
            assert_eq!((fmi.do_step)(c, INF, 1e-3, 1), ERROR);
            (fmi.free_instance)(c);
        }
    }
}

#[test]
fn non_finite_communication_points_are_refused() {
    let fmi = Fmi::load();
    for (k, id) in MODELS.iter().enumerate() {
        let env = 2000 + k;
        let c = fmi.instantiate_cs(id, env);
        fmi.initialize(c, 0.0);
        unsafe {
            for t in [INF, -INF, f64::NAN] {
                assert_eq!((fmi.do_step)(c, t, 1e-3, 1), ERROR, "{id}: currentCommunicationPoint = {t}");
                last_message_names(env, "fmi2DoStep");
            }
            assert_eq!((fmi.do_step)(c, 0.0, INF, 1), ERROR, "{id}: h = inf");
            // Still usable, still at t = 0.
            assert_eq!((fmi.do_step)(c, 0.0, 1e-3, 1), OK);
            let mut t = f64::NAN;
            assert_eq!((fmi.get_real_status)(c, 2, &mut t), OK);
            assert_eq!(t, 1e-3);
            (fmi.free_instance)(c);
        }
    }
}

#[test]
fn steps_whose_end_time_is_not_representable_are_refused() {
    let fmi = Fmi::load();
    for (k, id) in MODELS.iter().enumerate() {
        let env = 2010 + k;
        // t + h overflows.
        let c = fmi.instantiate_cs(id, env);
        fmi.initialize(c, 1e308);
        unsafe {
            assert_eq!((fmi.do_step)(c, 1e308, 1e308, 1), ERROR, "{id}: t + h = inf");
            last_message_names(env, "fmi2DoStep");
            (fmi.free_instance)(c);
        }
        // t + h rounds back to t: the step would not advance time.
        let c = fmi.instantiate_cs(id, env);
        fmi.initialize(c, 1e17);
        unsafe {
            assert_eq!((fmi.do_step)(c, 1e17, 1.0, 1), ERROR, "{id}: t + h = t");
            last_message_names(env, "fmi2DoStep");
            assert_eq!((fmi.do_step)(c, 1e17, 64.0, 1), OK, "{id}: a step the time can resolve works");
            (fmi.free_instance)(c);
        }
    }
}

#[test]
fn setup_experiment_refuses_non_finite_stop_times_and_tolerances() {
    let fmi = Fmi::load();
    for (k, id) in MODELS.iter().enumerate() {
        for interface in [CS, ME] {
            let env = 2020 + 2 * k + interface as usize;
            let c = fmi.instantiate_as(id, env, interface);
            unsafe {
                for stop in [INF, f64::NAN, -INF] {
                    assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 1, stop), ERROR, "{id}: stopTime = {stop}");
                    last_message_names(env, "fmi2SetupExperiment");
                }
                for tol in [f64::NAN, INF, -1e-6, 0.0] {
                    assert_eq!((fmi.setup_experiment)(c, 1, tol, 0.0, 0, 0.0), ERROR, "{id}: tolerance = {tol}");
                    last_message_names(env, "fmi2SetupExperiment");
                }
                // Undefined stop time and tolerance are not looked at.
                assert_eq!((fmi.setup_experiment)(c, 0, f64::NAN, 0.0, 0, f64::NAN), OK);
                assert_eq!((fmi.enter_initialization_mode)(c), OK);
                assert_eq!((fmi.exit_initialization_mode)(c), OK);
                (fmi.free_instance)(c);
            }
        }
    }
}

/// In the sampled mode, a sample period that time cannot resolve would hand the importer the
/// same event time forever; the controller ends the simulation instead.
#[test]
fn a_sample_period_below_the_resolution_of_time_ends_the_simulation() {
    let fmi = Fmi::load();
    let env = 2030;
    let c = fmi.instantiate_me("QuantizedAdaptiveController", env);
    let new_discrete: unsafe extern "C" fn(Component, *mut EventInfo) -> c_int = unsafe { fmi.lib.get("fmi2NewDiscreteStates") };
    fmi.initialize_with(c, 1e17, &[(controller::SAMPLE_PERIOD, 1e-3)]);
    let mut info = EventInfo::default();
    let status = unsafe { new_discrete(c, &mut info) };
    assert_eq!(status, DISCARD, "{info:?}");
    assert_eq!(info.terminate_simulation, 1);
    last_message_names(env, "fmi2NewDiscreteStates");
    // At a time that resolves the period the same call schedules the next sample.
    let c2 = fmi.instantiate_me("QuantizedAdaptiveController", env);
    fmi.initialize_with(c2, 1e6, &[(controller::SAMPLE_PERIOD, 1e-3)]);
    let mut info = EventInfo::default();
    assert_eq!(unsafe { new_discrete(c2, &mut info) }, OK);
    assert_eq!(info.next_event_time_defined, 1);
    assert!(info.next_event_time > 1e6, "{info:?}");
    unsafe {
        (fmi.free_instance)(c);
        (fmi.free_instance)(c2);
    }
}
