//! The FMI 3.0 skin against the FMI 2.0 one, through the same shared library: the same models
//! must give the same bits through either version's functions, and what belongs to one
//! version (instances, FMU states) must be refused by the other.

mod common;
use aero_models::{controller, helicopter};
use common::fmi3::Fmi3;
use common::*;
use fmu_import::fmi2;
use std::ffi::{c_int, c_void};

const H: f64 = 1e-3;

/// The loops' length: 50 s, the paper's, unless AERO_FMU_LOOP_SECONDS says less (the valgrind
/// run's).
fn loop_steps() -> usize {
    let seconds: f64 = std::env::var("AERO_FMU_LOOP_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(50.0);
    (seconds / H) as usize
}

/// One communication step of the paper loop in the main job's order (runner/src/closed_loop.rs):
/// x from the plant to the controller, q(u) back, then the controller's step and the plant's.
/// `io` is (get, set, step) of one FMI version.
type Get<'a> = &'a dyn Fn(Component, &[u32], &mut [f64]);
type Set<'a> = &'a dyn Fn(Component, &[u32], &[f64]);

struct Io<'a> {
    get: Get<'a>,
    set: Set<'a>,
    step: &'a dyn Fn(Component, f64, f64),
}

fn paper_loop(io: &Io, plant: Component, ctrl: Component, n: usize, mut each: impl FnMut(usize, &[f64; 4], &[f64; 2])) {
    let (mut x, mut u) = ([0.0; 4], [0.0; 2]);
    for k in 0..=n {
        let t = k as f64 * H;
        (io.get)(plant, &PLANT_OUT, &mut x);
        (io.set)(ctrl, &CTRL_IN, &x);
        (io.get)(ctrl, &CTRL_U, &mut u);
        (io.set)(plant, &PLANT_U, &u);
        each(k, &x, &u);
        if k == n {
            break;
        }
        (io.step)(ctrl, t, H);
        (io.step)(plant, t, H);
    }
}

/// The 50 s paper loop (l = 1) through fmi3GetFloat64 / fmi3SetFloat64 / fmi3DoStep gives the
/// same bits as through fmi2GetReal / fmi2SetReal / fmi2DoStep, at every communication point
/// in x and q(u), and in every Real of both FMUs at the end.
const L1: [(u32, f64); 2] = [(controller::L[0], 1.0), (controller::L[1], 1.0)];

/// The FMI 2.0 run of the 50 s paper loop (l = 1): x and q(u) at every communication point,
/// every Real of the plant and of the controller at the end.
fn fmi2_paper_loop(fmi: &Fmi, n: usize, env: usize) -> (Vec<u64>, Vec<u64>, Vec<u64>) {
    let io2 = Io {
        get: &|c, vr, out| assert_eq!(unsafe { (fmi.get_real)(c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }, OK),
        set: &|c, vr, x| assert_eq!(unsafe { (fmi.set_real)(c, vr.as_ptr(), vr.len(), x.as_ptr()) }, OK),
        step: &|c, t, h| assert_eq!(unsafe { (fmi.do_step)(c, t, h, 1) }, OK),
    };
    let (p2, c2) = (fmi.instantiate_cs("Helicopter2DOF", env), fmi.instantiate_cs("QuantizedAdaptiveController", env));
    fmi.initialize(p2, 0.0);
    fmi.initialize_with(c2, 0.0, &L1);
    let mut trace = Vec::with_capacity(6 * (n + 1));
    paper_loop(&io2, p2, c2, n, |_, x, u| trace.extend(x.iter().chain(u).map(|v| v.to_bits())));
    // The loop moved: a non-trivial comparison.
    assert!(fmi.get(c2, controller::Z_TRACK) > 0.0 && fmi.get(c2, controller::U_TOTAL) > 0.0);
    let result = (trace, fmi.reals(p2, &helicopter::VARIABLES), fmi.reals(c2, &controller::VARIABLES));
    unsafe {
        (fmi.free_instance)(p2);
        (fmi.free_instance)(c2);
    }
    result
}

/// The first communication point at which `trace` (x, q(u) per point) differs from `reference`.
fn first_difference(trace: &[u64], reference: &[u64]) -> Option<f64> {
    (0..reference.len() / 6).find(|&k| trace.get(6 * k..6 * k + 6) != Some(&reference[6 * k..6 * k + 6])).map(|k| k as f64 * H)
}

#[test]
fn the_paper_loop_through_fmi3_is_bit_identical_to_fmi2() {
    let (fmi, fmi3) = (Fmi::load(), Fmi3::load());
    let l = L1;
    let io3 = Io {
        get: &|c, vr, out| assert_eq!(unsafe { (fmi3.get_float64)(c, vr.as_ptr(), vr.len(), out.as_mut_ptr(), out.len()) }, OK),
        set: &|c, vr, x| assert_eq!(unsafe { (fmi3.set_float64)(c, vr.as_ptr(), vr.len(), x.as_ptr(), x.len()) }, OK),
        step: &|c, t, h| assert_eq!(fmi3.step(c, t, h), (OK, t + h)),
    };
    let n = loop_steps();
    let (trace2, plant2, ctrl2) = fmi2_paper_loop(&fmi, n, 601);

    let (p3, c3) = (fmi3.instantiate_cs("Helicopter2DOF", 602), fmi3.instantiate_cs("QuantizedAdaptiveController", 602));
    assert!(!p3.is_null() && !c3.is_null(), "{:?}", messages(602));
    fmi3.initialize_with(p3, 0.0, &[]);
    fmi3.initialize_with(c3, 0.0, &l);
    let mut trace3 = Vec::with_capacity(trace2.len());
    paper_loop(&io3, p3, c3, n, |_, x, u| trace3.extend(x.iter().chain(u).map(|v| v.to_bits())));
    assert_eq!(first_difference(&trace3, &trace2), None, "x or q(u) differ first at this t");
    assert_eq!(fmi3.reals(p3, &helicopter::VARIABLES), plant2);
    assert_eq!(fmi3.reals(c3, &controller::VARIABLES), ctrl2);
    unsafe {
        (fmi3.free_instance)(p3);
        (fmi3.free_instance)(c3);
    }
}

/// The independent variable `time` reads the instance's time and cannot be set.
#[test]
fn time_is_the_independent_variable() {
    let fmi3 = Fmi3::load();
    let time = aero_models::helicopter::INFO.time;
    let p = fmi3.instantiate_cs("Helicopter2DOF", 603);
    fmi3.initialize_with(p, 0.5, &[]);
    assert_eq!(fmi3.step(p, 0.5, 0.25).0, OK);
    let vrs = [helicopter::PITCH, time];
    let mut out = [0.0; 2];
    assert_eq!(unsafe { (fmi3.get_float64)(p, vrs.as_ptr(), 2, out.as_mut_ptr(), 2) }, OK);
    assert_eq!(out[1], 0.75);
    assert_eq!(fmi3.set(p, time, 1.0), ERROR);
    unsafe { (fmi3.free_instance)(p) };
}

/// nValues must equal nValueReferences (every variable is a scalar).
#[test]
fn n_values_must_match_the_scalars() {
    let fmi3 = Fmi3::load();
    let p = fmi3.instantiate_cs("Helicopter2DOF", 604);
    fmi3.initialize_with(p, 0.0, &[]);
    let vrs = [helicopter::PITCH, helicopter::YAW];
    let mut out = [0.0; 3];
    unsafe {
        assert_eq!((fmi3.get_float64)(p, vrs.as_ptr(), 2, out.as_mut_ptr(), 3), ERROR);
        (fmi3.free_instance)(p);
    }
    assert!(messages(604).iter().any(|m| m.2.contains("nValues = 3, but the 2 value references are all scalars")), "{:?}", messages(604));
}

/// An instance made by one version's functions is refused by the other's, with a message, and
/// left as it was.
#[test]
fn an_instance_of_one_version_is_refused_by_the_other() {
    let (fmi, fmi3) = (Fmi::load(), Fmi3::load());
    let c2 = fmi.instantiate_cs("Helicopter2DOF", 605);
    let c3 = fmi3.instantiate_cs("Helicopter2DOF", 606);
    let mut x = 0.0;
    unsafe {
        assert_eq!((fmi3.enter_initialization_mode)(c2, false, 0.0, 0.0, false, 0.0), ERROR);
        assert_eq!((fmi3.get_float64)(c2, &helicopter::PITCH, 1, &mut x, 1), ERROR);
        (fmi3.free_instance)(c2);
        assert_eq!((fmi.setup_experiment)(c3, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert_eq!((fmi.get_real)(c3, &helicopter::PITCH, 1, &mut x), ERROR);
        (fmi.free_instance)(c3);
        // Neither was freed nor changed by the other version's calls.
        fmi.initialize(c2, 0.0);
        fmi3.initialize_with(c3, 0.0, &[]);
        assert_eq!(fmi.get(c2, helicopter::PITCH), fmi3.get(c3, helicopter::PITCH));
        (fmi.free_instance)(c2);
        (fmi3.free_instance)(c3);
    }
    assert!(messages(605).iter().any(|m| m.2.contains("an FMI 3 function was called with an instance of FMI 2")), "{:?}", messages(605));
    assert!(messages(606).iter().any(|m| m.2.contains("an FMI 2 function was called with an instance of FMI 3")), "{:?}", messages(606));
}

/// Plant, Model Exchange: the adjoint derivatives are the transposed directional derivatives
/// (to 1e-12 relative), every pair of the Jacobian of the state derivatives and outputs with
/// respect to the states and inputs.
#[test]
fn adjoint_derivatives_are_the_transposed_directional_derivatives() {
    let fmi3 = Fmi3::load();
    let p = fmi3.instantiate_me("Helicopter2DOF", 607);
    // With the hardware-like effects on (one motor lagged, the other not), so that every
    // column, the motor lags' included, is compared.
    let effects = [
        (helicopter::MOTOR_TIME_CONSTANT[0], 0.05),
        (helicopter::THRUST_NONLINEARITY, 0.4),
        (helicopter::COULOMB_PITCH, 0.3),
        (helicopter::COULOMB_YAW, 0.2),
        (helicopter::COULOMB_SMOOTHING_VELOCITY, 0.2),
    ];
    fmi3.initialize_with(p, 0.0, &effects);
    let knowns: Vec<u32> = helicopter::INFO.states.iter().copied().chain([helicopter::U1, helicopter::U2]).collect();
    let unknowns: Vec<u32> = helicopter::INFO.derivatives.iter().copied().chain(PLANT_OUT).collect();
    unsafe {
        assert_eq!((fmi3.enter_continuous_time_mode)(p), OK);
        // A state away from the origin and non-zero inputs, so that the Jacobian is full
        // (the same point as x0, u0 of the central differences below).
        let x = [0.3, -0.2, 0.5, -0.4, 2.0, -1.0];
        assert_eq!((fmi3.set_continuous_states)(p, x.as_ptr(), 6), OK);
        assert_eq!(fmi3.set(p, helicopter::U1, 3.0), OK);
        assert_eq!(fmi3.set(p, helicopter::U2, -2.0), OK);
    }
    let (nu, nk) = (unknowns.len(), knowns.len());
    // J by columns (directional, one known at a time) and by rows (adjoint, one unknown at a time).
    let mut by_columns = vec![vec![0.0; nk]; nu];
    for j in 0..nk {
        let mut seed = vec![0.0; nk];
        seed[j] = 1.0;
        let mut col = vec![0.0; nu];
        assert_eq!(unsafe { (fmi3.get_directional_derivative)(p, unknowns.as_ptr(), nu, knowns.as_ptr(), nk, seed.as_ptr(), nk, col.as_mut_ptr(), nu) }, OK);
        for i in 0..nu {
            by_columns[i][j] = col[i];
        }
    }
    // Each column against central differences of what the FMU computes through its fmi3
    // functions (the derivatives and outputs after moving one known), as FMI 2.0's are checked.
    let (x0, u0): ([f64; 6], [f64; 2]) = ([0.3, -0.2, 0.5, -0.4, 2.0, -1.0], [3.0, -2.0]);
    let evaluate = |x: &[f64; 6], u: &[f64; 2]| -> Vec<f64> {
        let mut dx = [0.0; 6];
        unsafe { assert_eq!((fmi3.set_continuous_states)(p, x.as_ptr(), 6), OK) };
        assert_eq!(fmi3.set(p, helicopter::U1, u[0]), OK);
        assert_eq!(fmi3.set(p, helicopter::U2, u[1]), OK);
        unsafe { assert_eq!((fmi3.get_continuous_state_derivatives)(p, dx.as_mut_ptr(), 6), OK) };
        dx.iter().copied().chain(PLANT_OUT.iter().map(|&vr| fmi3.get(p, vr))).collect()
    };
    let mut worst_fd = 0.0f64;
    for j in 0..nk {
        let step = 1e-6 * if j < 6 { x0[j].abs().max(1.0) } else { u0[j - 6].abs().max(1.0) };
        let (mut xp, mut xm, mut up, mut um) = (x0, x0, u0, u0);
        if j < 6 {
            (xp[j], xm[j]) = (x0[j] + step, x0[j] - step);
        } else {
            (up[j - 6], um[j - 6]) = (u0[j - 6] + step, u0[j - 6] - step);
        }
        let (fp, fm) = (evaluate(&xp, &up), evaluate(&xm, &um));
        for i in 0..nu {
            let fd = (fp[i] - fm[i]) / (2.0 * step);
            let d = by_columns[i][j];
            let err = (d - fd).abs() / d.abs().max(1e-3);
            worst_fd = worst_fd.max(err);
            assert!(err <= 1e-6, "d{}/d{}: directional {d}, central difference {fd}", unknowns[i], knowns[j]);
        }
    }
    eprintln!("plant, FMI 3.0: directional derivatives vs central differences, largest relative difference {worst_fd:.1e}");
    // Back to the operating point of the columns, for the adjoint below.
    evaluate(&x0, &u0);
    let mut nonzero = 0;
    for i in 0..nu {
        let mut seed = vec![0.0; nu];
        seed[i] = 1.0;
        let mut row = vec![0.0; nk];
        assert_eq!(unsafe { (fmi3.get_adjoint_derivative)(p, unknowns.as_ptr(), nu, knowns.as_ptr(), nk, seed.as_ptr(), nu, row.as_mut_ptr(), nk) }, OK);
        for j in 0..nk {
            let (d, a) = (by_columns[i][j], row[j]);
            assert!((d - a).abs() <= 1e-12 * d.abs().max(a.abs()), "d{}/d{}: directional {d}, adjoint {a}", unknowns[i], knowns[j]);
            nonzero += (d != 0.0) as usize;
        }
    }
    assert!(nonzero >= 10, "a Jacobian with {nonzero} non-zero entries tests little");
    // A general seed: sᵀ(J v) = (Jᵀ s)ᵀ v.
    let v: Vec<f64> = (0..nk).map(|j| 0.5 + j as f64).collect();
    let s: Vec<f64> = (0..nu).map(|i| 1.0 - 0.3 * i as f64).collect();
    let (mut jv, mut jts) = (vec![0.0; nu], vec![0.0; nk]);
    unsafe {
        assert_eq!((fmi3.get_directional_derivative)(p, unknowns.as_ptr(), nu, knowns.as_ptr(), nk, v.as_ptr(), nk, jv.as_mut_ptr(), nu), OK);
        assert_eq!((fmi3.get_adjoint_derivative)(p, unknowns.as_ptr(), nu, knowns.as_ptr(), nk, s.as_ptr(), nu, jts.as_mut_ptr(), nk), OK);
        // nSeed and nSensitivity are checked: the adjoint's seed has one entry per unknown.
        assert_eq!((fmi3.get_adjoint_derivative)(p, unknowns.as_ptr(), nu, knowns.as_ptr(), nk, s.as_ptr(), nk, jts.as_mut_ptr(), nk), ERROR);
        (fmi3.free_instance)(p);
    }
    let lhs: f64 = s.iter().zip(&jv).map(|(a, b)| a * b).sum();
    let rhs: f64 = jts.iter().zip(&v).map(|(a, b)| a * b).sum();
    assert!((lhs - rhs).abs() <= 1e-12 * lhs.abs().max(rhs.abs()), "{lhs} vs {rhs}");
}

/// FMU state: an FMI 3.0 state restores in the same process and the loop continues with the
/// same bits, from the state and from its bytes; an FMI 2.0 state (object or bytes) is refused
/// by an FMI 3.0 instance and the reverse, with a message.
#[test]
fn fmu_state_restores_within_its_version_and_is_refused_by_the_other() {
    let (fmi, fmi3) = (Fmi::load(), Fmi3::load());
    let c3 = fmi3.instantiate_cs("QuantizedAdaptiveController", 608);
    fmi3.initialize_with(c3, 0.0, &[(controller::L[0], 1.0), (controller::L[1], 1.0)]);
    let run = |c: Component, from: usize, steps: usize| -> Vec<u64> {
        for k in from..from + steps {
            assert_eq!(fmi3.set(c, controller::PITCH, 0.2 * (k as f64 * 0.01).sin()), OK);
            assert_eq!(fmi3.step(c, k as f64 * H, H).0, OK);
        }
        fmi3.reals(c, &controller::VARIABLES)
    };
    run(c3, 0, 200);
    let mut state: *mut c_void = std::ptr::null_mut();
    unsafe { assert_eq!((fmi3.get_fmu_state)(c3, &mut state), OK) };
    let bytes = fmi3.serialized(c3);
    let reference = run(c3, 200, 300);
    // The same instance, set back.
    unsafe { assert_eq!((fmi3.set_fmu_state)(c3, state), OK) };
    assert_eq!(run(c3, 200, 300), reference, "restored FMU state continues bit-identically");
    // Another instance, from the bytes.
    let other = fmi3.instantiate_cs("QuantizedAdaptiveController", 608);
    let mut restored: *mut c_void = std::ptr::null_mut();
    unsafe {
        assert_eq!((fmi3.deserialize_fmu_state)(other, bytes.as_ptr(), bytes.len(), &mut restored), OK);
        assert_eq!((fmi3.set_fmu_state)(other, restored), OK);
    }
    assert_eq!(run(other, 200, 300), reference, "deserialized FMU state continues bit-identically");

    // Across versions: an FMI 2.0 instance of the same model refuses the FMI 3.0 state and bytes.
    let c2 = fmi.instantiate_cs("QuantizedAdaptiveController", 609);
    fmi.initialize(c2, 0.0);
    let mut s2: *mut c_void = std::ptr::null_mut();
    unsafe {
        assert_eq!((fmi.set_fmu_state)(c2, state), ERROR);
        assert_eq!((fmi.deserialize_fmu_state)(c2, bytes.as_ptr() as *const _, bytes.len(), &mut s2), ERROR);
        assert!(s2.is_null());
        // ... and the FMI 3.0 instance the FMI 2.0 state.
        assert_eq!((fmi.get_fmu_state)(c2, &mut s2), OK);
        assert_eq!((fmi3.set_fmu_state)(other, s2), ERROR);
        let (mut n, mut b) = (0, vec![0u8; 4096]);
        assert_eq!((fmi.serialized_fmu_state_size)(c2, s2, &mut n), OK);
        assert_eq!((fmi.serialize_fmu_state)(c2, s2, b.as_mut_ptr() as *mut _, n), OK);
        let mut s3: *mut c_void = std::ptr::null_mut();
        assert_eq!((fmi3.deserialize_fmu_state)(c3, b.as_ptr(), n, &mut s3), ERROR);
        assert!(s3.is_null());
        assert_eq!((fmi.free_fmu_state)(c2, &mut s2), OK);
        assert_eq!((fmi3.free_fmu_state)(c3, &mut state), OK);
        assert_eq!((fmi3.free_fmu_state)(other, &mut restored), OK);
        (fmi.free_instance)(c2);
        (fmi3.free_instance)(c3);
        (fmi3.free_instance)(other);
    }
    let said = |env: usize, text: &str| messages(env).iter().any(|m| m.0 == ERROR && m.2.contains(text));
    assert!(said(609, "the FMU state was saved by an FMI 3 instance, this one is FMI 2"), "{:?}", messages(609));
    assert!(said(608, "the FMU state was saved by an FMI 2 instance, this one is FMI 3"), "{:?}", messages(608));
}

/// Model Exchange, the controller's sampled mode at 1 ms over 50 s with l = 1 against a plant
/// held by explicit Euler steps of its own ME instance: FMI 2.0 schedules the samples as time
/// events (nextEventTime); FMI 3.0 announces the same time events, and the importer either
/// activates the clock at each tick in Event Mode as well (`activate`) or knows nothing of
/// clocks. q(u) must agree bit for bit at every sample and the states too; the clock's
/// interval is sample_period.
#[test]
fn the_clocked_controller_equals_the_fmi2_sampled_mode() {
    clocked_controller_against_fmi2(true, 610);
}

/// The same without fmi3SetClock: an importer that knows nothing of clocks samples at the
/// time events alone.
#[test]
fn the_controller_without_clock_activation_equals_the_fmi2_sampled_mode() {
    clocked_controller_against_fmi2(false, 620);
}

fn clocked_controller_against_fmi2(activate: bool, env: usize) {
    let (fmi, fmi3) = (Fmi::load(), Fmi3::load());
    let me2: &fmi2::Functions = &fmi;
    let l = [(controller::L[0], 1.0), (controller::L[1], 1.0)];
    let period = 1e-3;
    let n = loop_steps();
    let clock = controller::SAMPLE_CLOCK;

    // The plant's state is integrated by the test (explicit Euler on the same right-hand side,
    // which the controller sees only through its inputs); both runs drive the controller with
    // the same x(t) sequence, computed from the FMI 2.0 run's u.
    let plant = fmi.instantiate_me("Helicopter2DOF", env);
    fmi.initialize(plant, 0.0);
    unsafe {
        let mut info = EventInfo::default();
        assert_eq!((me2.new_discrete_states)(plant, &mut info), OK);
        assert_eq!((me2.enter_continuous_time_mode)(plant), OK);
    }
    let c2 = fmi.instantiate_me("QuantizedAdaptiveController", env);
    fmi.initialize_with(c2, 0.0, &l);
    let c3 = fmi3.instantiate_me("QuantizedAdaptiveController", env + 1);
    fmi3.initialize_with(c3, 0.0, &l);

    let mut interval = 0.0;
    let mut qualifier = 0;
    unsafe {
        assert_eq!((fmi3.get_interval_decimal)(c3, &clock, 1, &mut interval, &mut qualifier), OK);
        assert_eq!((interval, qualifier), (period, 2), "fmi3IntervalChanged the first time");
        assert_eq!((fmi3.get_interval_decimal)(c3, &clock, 1, &mut interval, &mut qualifier), OK);
        assert_eq!((interval, qualifier), (period, 1), "fmi3IntervalUnchanged after");
    }
    let nx = controller::STATES.len();
    let mut x_plant = [0.0; 6];
    let (mut u2, mut u3) = ([0.0; 2], [0.0; 2]);
    let (mut s2, mut s3) = (vec![0.0; nx], vec![0.0; nx]);
    let (mut d2, mut d3) = (vec![0.0; nx], vec![0.0; nx]);
    let mut next2 = None;
    for k in 0..=n {
        let t = k as f64 * period;
        unsafe {
            // Event Mode at t: FMI 2.0 by its scheduled time event, FMI 3.0 by the clock tick.
            if k > 0 {
                assert_eq!((me2.enter_event_mode)(c2), OK);
                assert_eq!((fmi3.enter_event_mode)(c3), OK);
            }
            assert_eq!((fmi.set_real)(c2, CTRL_IN.as_ptr(), 4, x_plant.as_ptr()), OK);
            assert_eq!((fmi3.set_float64)(c3, CTRL_IN.as_ptr(), 4, x_plant.as_ptr(), 4), OK);
            let mut info = EventInfo::default();
            assert_eq!((me2.new_discrete_states)(c2, &mut info), OK);
            assert_eq!(info.next_event_time_defined, 1);
            if let Some(expected) = next2 {
                assert_eq!(expected, t, "FMI 2.0 asked for this event at {expected}");
            }
            next2 = Some(info.next_event_time);
            if activate {
                assert_eq!((fmi3.set_clock)(c3, &clock, 1, &true), OK);
            }
            assert_eq!(fmi3.update(c3), (OK, Some(info.next_event_time)), "FMI 3.0 announces the FMI 2.0 time events");
            assert_eq!((fmi.get_real)(c2, CTRL_U.as_ptr(), 2, u2.as_mut_ptr()), OK);
            assert_eq!((fmi3.get_float64)(c3, CTRL_U.as_ptr(), 2, u3.as_mut_ptr(), 2), OK);
            assert_eq!(u2.map(f64::to_bits), u3.map(f64::to_bits), "q(u) at t = {t}");
            if k == n {
                break;
            }
            assert_eq!((me2.enter_continuous_time_mode)(c2), OK);
            assert_eq!((fmi3.enter_continuous_time_mode)(c3), OK);
            // The plant: one Euler step with q(u), from its ME derivatives.
            assert_eq!((fmi.set_real)(plant, PLANT_U.as_ptr(), 2, u2.as_ptr()), OK);
            let mut dx = [0.0; 6];
            assert_eq!((me2.get_derivatives)(plant, dx.as_mut_ptr(), 6), OK);
            // Both controllers: one Euler step of their estimates and integrals to t + T.
            assert_eq!((me2.get_continuous_states)(c2, s2.as_mut_ptr(), nx), OK);
            assert_eq!((fmi3.get_continuous_states)(c3, s3.as_mut_ptr(), nx), OK);
            assert_eq!((me2.get_derivatives)(c2, d2.as_mut_ptr(), nx), OK);
            assert_eq!((fmi3.get_continuous_state_derivatives)(c3, d3.as_mut_ptr(), nx), OK);
            for i in 0..nx {
                s2[i] += period * d2[i];
                s3[i] += period * d3[i];
            }
            for i in 0..6 {
                x_plant[i] += period * dx[i];
            }
            assert_eq!((me2.set_time)(plant, t + period), OK);
            assert_eq!((me2.set_continuous_states)(plant, x_plant.as_ptr(), 6), OK);
            let t1 = (k + 1) as f64 * period;
            assert_eq!((me2.set_time)(c2, t1), OK);
            assert_eq!((fmi3.set_time)(c3, t1), OK);
            assert_eq!((me2.set_continuous_states)(c2, s2.as_ptr(), nx), OK);
            assert_eq!((fmi3.set_continuous_states)(c3, s3.as_ptr(), nx), OK);
            let (mut enter, mut terminate) = (true, true);
            assert_eq!((fmi3.completed_integrator_step)(c3, true, &mut enter, &mut terminate), OK);
            assert!(!enter && !terminate);
        }
        assert_eq!(s2.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), s3.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "states at t = {t}");
    }
    // The controller did sample: q(u) left its initial level.
    assert!(fmi.get(c2, controller::Z_TRACK) > 0.0 && u2.iter().any(|&q| q != 0.0), "{u2:?}");
    unsafe {
        (fmi.free_instance)(plant);
        (fmi.free_instance)(c2);
        (fmi3.free_instance)(c3);
    }
}

/// The event indicators are variables too in FMI 3.0 (value references from
/// first_event_indicator): fmi3GetFloat64 of them equals fmi3GetEventIndicators.
#[test]
fn event_indicator_variables_read_the_event_indicators() {
    let fmi3 = Fmi3::load();
    let c = fmi3.instantiate_me("QuantizedAdaptiveController", 612);
    // Continuous mode with quantization: the indicators are the distances to the cell edges.
    fmi3.initialize_with(c, 0.0, &[(controller::SAMPLE_PERIOD, 0.0), (controller::L[0], 1.0), (controller::L[1], 1.0), (controller::PITCH, 0.3)]);
    let first = controller::INFO.first_event_indicator;
    let vrs = [first, first + 1];
    let (mut by_variable, mut by_function) = ([0.0; 2], [0.0; 2]);
    let get_indicators: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int = unsafe { fmi3.lib.get("fmi3GetEventIndicators") };
    unsafe {
        assert_eq!((fmi3.get_float64)(c, vrs.as_ptr(), 2, by_variable.as_mut_ptr(), 2), OK);
        assert_eq!(get_indicators(c, by_function.as_mut_ptr(), 2), OK);
        (fmi3.free_instance)(c);
    }
    assert_eq!(by_variable, by_function);
    assert!(by_variable.iter().all(|&z| z != 1.0), "the continuous mode's indicators, not the placeholder: {by_variable:?}");
}

/// fmi3GetNumberOfVariableDependencies / fmi3GetVariableDependencies give each output's and
/// state derivative's `dependencies` of the variable table.
#[test]
fn variable_dependencies_are_the_tables() {
    let fmi3 = Fmi3::load();
    let number: unsafe extern "C" fn(Component, u32, *mut usize) -> c_int = unsafe { fmi3.lib.get("fmi3GetNumberOfVariableDependencies") };
    type Deps = unsafe extern "C" fn(Component, u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize) -> c_int;
    let deps: Deps = unsafe { fmi3.lib.get("fmi3GetVariableDependencies") };
    for (id, table) in [("Helicopter2DOF", &helicopter::VARIABLES[..]), ("QuantizedAdaptiveController", &controller::VARIABLES[..]), ("AeroDAQ", &aero_models::daq::VARIABLES[..])] {
        let c = fmi3.instantiate_cs(id, 613);
        let mut checked = 0;
        for v in table.iter().filter(|v| v.causality == fmu_core::variables::Causality::Output || v.derivative_of.is_some()) {
            let fmu_core::variables::Dependencies::On(list) = v.dependencies else { panic!("{} has no explicit list", v.name) };
            let mut n = usize::MAX;
            assert_eq!(unsafe { number(c, v.vr, &mut n) }, OK);
            assert_eq!(n, list.len() + v.depends_on_time as usize, "{}", v.name);
            let (mut de, mut ind, mut ie, mut kinds) = (vec![9; n], vec![0; n], vec![9; n], vec![0; n]);
            assert_eq!(unsafe { deps(c, v.vr, de.as_mut_ptr(), ind.as_mut_ptr(), ie.as_mut_ptr(), kinds.as_mut_ptr(), n) }, OK);
            assert_eq!(&ind[..list.len()], list, "{}", v.name);
            assert!(de.iter().chain(&ie).all(|&i| i == 0) && kinds.iter().all(|&k| k == 5), "{}: scalars, fmi3Dependent", v.name);
            checked += 1;
        }
        assert!(checked >= 4);
        // The event indicators, not listed (every known): the inputs, the states, time.
        let info = aero_fmu::by_identifier(id).unwrap();
        let inputs = table.iter().filter(|v| v.causality == fmu_core::variables::Causality::Input).count();
        for k in 0..info.event_indicators {
            let mut n = 0;
            assert_eq!(unsafe { number(c, fmu_core::fmi3::description::event_indicator_vr(info, k), &mut n) }, OK);
            assert_eq!(n, inputs + info.states.len() + 1, "{id} event indicator {k}");
        }
        // A parameter is neither: refused.
        let mut n = 0;
        assert_eq!(unsafe { number(c, table.iter().find(|v| v.causality == fmu_core::variables::Causality::Parameter).unwrap().vr, &mut n) }, ERROR);
        unsafe { (fmi3.free_instance)(c) };
    }
}

/// `steps` communication steps of the paper loop from t = k0·H through the FMI 3.0 functions;
/// the bits of every Real of both instances after them.
fn continue3(fmi3: &Fmi3, plant: Component, ctrl: Component, k0: usize, steps: usize) -> Vec<u64> {
    let (mut x, mut u) = ([0.0; 4], [0.0; 2]);
    for k in k0..k0 + steps {
        let t = k as f64 * H;
        unsafe {
            assert_eq!((fmi3.get_float64)(plant, PLANT_OUT.as_ptr(), 4, x.as_mut_ptr(), 4), OK);
            assert_eq!((fmi3.set_float64)(ctrl, CTRL_IN.as_ptr(), 4, x.as_ptr(), 4), OK);
            assert_eq!((fmi3.get_float64)(ctrl, CTRL_U.as_ptr(), 2, u.as_mut_ptr(), 2), OK);
            assert_eq!((fmi3.set_float64)(plant, PLANT_U.as_ptr(), 2, u.as_ptr(), 2), OK);
        }
        assert_eq!(fmi3.step(ctrl, t, H).0, OK);
        assert_eq!(fmi3.step(plant, t, H).0, OK);
    }
    let mut out = fmi3.reals(plant, &helicopter::VARIABLES);
    out.extend(fmi3.reals(ctrl, &controller::VARIABLES));
    out
}

fn paper_pair3(fmi3: &Fmi3, env: usize) -> (Component, Component) {
    paper_pair3_with(fmi3, env, 1.0)
}

fn paper_pair3_with(fmi3: &Fmi3, env: usize, l: f64) -> (Component, Component) {
    let (p, c) = (fmi3.instantiate_cs("Helicopter2DOF", env), fmi3.instantiate_cs("QuantizedAdaptiveController", env));
    fmi3.initialize_with(p, 0.0, &[]);
    fmi3.initialize_with(c, 0.0, &[(controller::L[0], l), (controller::L[1], l)]);
    (p, c)
}

const SAVED_AT: usize = 2000;
const CONTINUED: usize = 1500;

/// The FMI 3.0 states of the paper loop, serialized at t = 2 s, restored in a fresh process
/// (this test binary run again for the ignored child below) continue with the same bits as
/// the loop that was not interrupted.
#[test]
fn fmi3_state_restores_in_a_fresh_process_bit_identically() {
    let fmi3 = Fmi3::load();
    let (p, c) = paper_pair3(&fmi3, 614);
    continue3(&fmi3, p, c, 0, SAVED_AT);
    let (bp, bc) = (fmi3.serialized(p), fmi3.serialized(c));
    let uninterrupted = continue3(&fmi3, p, c, SAVED_AT, CONTINUED);
    let dir = std::env::temp_dir().join(format!("aero-fmu3-state-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("plant.bin"), &bp).unwrap();
    std::fs::write(dir.join("ctrl.bin"), &bc).unwrap();
    let status = common::this_test_again()
        .args(["--exact", "child_continues_from_serialized_fmi3_state", "--include-ignored", "--nocapture"])
        .env("AERO_FMU3_STATE_DIR", &dir)
        .status()
        .unwrap();
    assert!(status.success());
    let child: Vec<u64> = std::fs::read_to_string(dir.join("result")).unwrap().split_whitespace().map(|s| s.parse().unwrap()).collect();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(child, uninterrupted, "continuation in a fresh process differs");
    unsafe {
        (fmi3.free_instance)(p);
        (fmi3.free_instance)(c);
    }
}

#[test]
#[ignore = "run by fmi3_state_restores_in_a_fresh_process_bit_identically in a child process"]
fn child_continues_from_serialized_fmi3_state() {
    let Ok(dir) = std::env::var("AERO_FMU3_STATE_DIR") else { return };
    let dir = std::path::PathBuf::from(dir);
    let fmi3 = Fmi3::load();
    // Fresh instances, initialized at t = 0, then set to the saved states.
    let (p, c) = paper_pair3(&fmi3, 615);
    for (inst, file) in [(p, "plant.bin"), (c, "ctrl.bin")] {
        let b = std::fs::read(dir.join(file)).unwrap();
        let mut s = std::ptr::null_mut();
        unsafe {
            assert_eq!((fmi3.deserialize_fmu_state)(inst, b.as_ptr(), b.len(), &mut s), OK);
            assert_eq!((fmi3.set_fmu_state)(inst, s), OK);
            assert_eq!((fmi3.free_fmu_state)(inst, &mut s), OK);
        }
    }
    let result = continue3(&fmi3, p, c, SAVED_AT, CONTINUED);
    let text: Vec<String> = result.iter().map(|x| x.to_string()).collect();
    std::fs::write(dir.join("result"), text.join(" ")).unwrap();
    unsafe {
        (fmi3.free_instance)(p);
        (fmi3.free_instance)(c);
    }
}

/// Co-Simulation with event mode (eventModeUsed), the sampled controller as FMI 3.0 intends it:
/// each fmi3DoStep of one sample period ends at the clock's tick with eventHandlingNeeded, the
/// importer enters Event Mode, sets x, activates the clock, fmi3UpdateDiscreteStates samples,
/// it reads q(u) and returns to Step Mode. The plant runs without event mode. The 50 s paper
/// loop (l = 1) gives the bits of plain FMI 2.0 Co-Simulation (x set in Initialization Mode,
/// where the first sample is taken). A step over a tick is discarded.
#[test]
fn the_event_mode_loop_equals_plain_co_simulation() {
    event_mode_loop(true, 616);
}

/// The same in an importer that never calls fmi3SetClock (the reproduction of a clock-unaware
/// importer: Reference-FMUs' fmusim with --event-mode-used): the event the step asks for takes
/// the sample, and fmi3UpdateDiscreteStates announces the next tick as a time event.
#[test]
fn the_event_mode_loop_without_clock_activation_equals_plain_co_simulation() {
    event_mode_loop(false, 622);
}

fn event_mode_loop(activate: bool, env: usize) {
    let (fmi, fmi3) = (Fmi::load(), Fmi3::load());
    let n = loop_steps();
    let (trace2, plant2, ctrl2) = fmi2_paper_loop(&fmi, n, env);
    let clock = controller::SAMPLE_CLOCK;
    let p = fmi3.instantiate_cs("Helicopter2DOF", env + 1);
    let c = fmi3.instantiate_cs_with("QuantizedAdaptiveController", env + 1, true);
    assert!(!c.is_null(), "{:?}", messages(env + 1));
    fmi3.initialize_with(p, 0.0, &[]);
    let enter_step_mode: unsafe extern "C" fn(Component) -> c_int = unsafe { fmi3.lib.get("fmi3EnterStepMode") };
    let (mut x, mut u) = ([0.0; 4], [0.0; 2]);
    let mut trace = Vec::with_capacity(trace2.len());
    unsafe {
        assert_eq!((fmi3.get_float64)(p, PLANT_OUT.as_ptr(), 4, x.as_mut_ptr(), 4), OK);
        assert_eq!((fmi3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0), OK);
        for (vr, v) in L1 {
            assert_eq!(fmi3.set(c, vr, v), OK);
        }
        assert_eq!((fmi3.set_float64)(c, CTRL_IN.as_ptr(), 4, x.as_ptr(), 4), OK);
        assert_eq!((fmi3.exit_initialization_mode)(c), OK);
        let (mut interval, mut qualifier) = (0.0, 0);
        assert_eq!((fmi3.get_interval_decimal)(c, &clock, 1, &mut interval, &mut qualifier), OK);
        assert_eq!(interval, H);
        for k in 0..=n {
            let t = k as f64 * H;
            assert_eq!((fmi3.get_float64)(p, PLANT_OUT.as_ptr(), 4, x.as_mut_ptr(), 4), OK);
            if k > 0 {
                assert_eq!((fmi3.enter_event_mode)(c), OK);
            }
            assert_eq!((fmi3.set_float64)(c, CTRL_IN.as_ptr(), 4, x.as_ptr(), 4), OK);
            if activate {
                assert_eq!((fmi3.set_clock)(c, &clock, 1, &true), OK);
            }
            assert_eq!(fmi3.update(c), (OK, Some((k + 1) as f64 * H)), "{:?}", messages(env + 1));
            assert_eq!((fmi3.get_float64)(c, CTRL_U.as_ptr(), 2, u.as_mut_ptr(), 2), OK);
            assert_eq!(enter_step_mode(c), OK);
            assert_eq!((fmi3.set_float64)(p, PLANT_U.as_ptr(), 2, u.as_ptr(), 2), OK);
            trace.extend(x.iter().chain(&u).map(|v| v.to_bits()));
            if k == n {
                break;
            }
            let (status, event, last) = fmi3.step_events(c, t, H);
            assert_eq!((status, event, last), (OK, true, t + H), "the step to the tick at {}", t + H);
            assert_eq!(fmi3.step(p, t, H).0, OK);
        }
    }
    assert_eq!(first_difference(&trace, &trace2), None, "x or q(u) differ first at this t");
    assert_eq!(fmi3.reals(p, &helicopter::VARIABLES), plant2);
    assert_eq!(fmi3.reals(c, &controller::VARIABLES), ctrl2);
    // Half a period ends before the tick (no event), and a step past the tick is discarded.
    unsafe { assert_eq!(enter_step_mode(c), ERROR, "already in Step Mode") };
    let c2 = fmi3.instantiate_cs_with("QuantizedAdaptiveController", env + 2, true);
    fmi3.initialize_with(c2, 0.0, &L1);
    unsafe { assert_eq!(enter_step_mode(c2), OK) };
    assert_eq!(fmi3.step_events(c2, 0.0, 0.5 * H), (OK, false, 0.5 * H));
    assert_eq!(fmi3.step_events(c2, 0.5 * H, H).0, DISCARD);
    assert!(messages(env + 2).iter().any(|m| m.0 == DISCARD && m.2.contains("would pass the sample clock's tick")), "{:?}", messages(env + 2));
    assert_eq!(fmi3.step_events(c2, 0.5 * H, 0.5 * H), (OK, true, H));
    unsafe {
        (fmi3.free_instance)(p);
        (fmi3.free_instance)(c);
        (fmi3.free_instance)(c2);
    }
}

/// An FMU state saved in Event Mode keeps the clock's activation: set back after the clock was
/// deactivated, the clock is active again.
#[test]
fn fmu_state_keeps_the_clock_activation() {
    let fmi3 = Fmi3::load();
    let get_clock: unsafe extern "C" fn(Component, *const u32, usize, *mut bool) -> c_int = unsafe { fmi3.lib.get("fmi3GetClock") };
    let clock = controller::SAMPLE_CLOCK;
    let c = fmi3.instantiate_me("QuantizedAdaptiveController", 619);
    fmi3.initialize_with(c, 0.0, &[]);
    let mut state: *mut c_void = std::ptr::null_mut();
    let mut active = false;
    unsafe {
        assert_eq!((fmi3.set_clock)(c, &clock, 1, &true), OK);
        assert_eq!((fmi3.get_fmu_state)(c, &mut state), OK);
        assert_eq!((fmi3.set_clock)(c, &clock, 1, &false), OK);
        assert_eq!(get_clock(c, &clock, 1, &mut active), OK);
        assert!(!active);
        assert_eq!((fmi3.set_fmu_state)(c, state), OK);
        assert_eq!(get_clock(c, &clock, 1, &mut active), OK);
        assert!(active, "the activation saved with the state");
        // ... through the bytes too.
        let bytes = fmi3.serialized(c);
        assert_eq!((fmi3.set_clock)(c, &clock, 1, &false), OK);
        let mut restored: *mut c_void = std::ptr::null_mut();
        assert_eq!((fmi3.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut restored), OK);
        assert_eq!((fmi3.set_fmu_state)(c, restored), OK);
        assert_eq!(get_clock(c, &clock, 1, &mut active), OK);
        assert!(active);
        assert_eq!((fmi3.free_fmu_state)(c, &mut state), OK);
        assert_eq!((fmi3.free_fmu_state)(c, &mut restored), OK);
        (fmi3.free_instance)(c);
    }
}

/// A list of value references that names a clock and a variable that is no clock is refused
/// as a whole (fmi3Error for the unknown clock), also where the clock alone would give
/// fmi3Discard because it does not tick (sample_period = 0): the error is not hidden behind the
/// first element's weaker status. This is what the random call sequences met once under qemu.
#[test]
fn a_clock_list_with_a_variable_that_is_no_clock_is_an_error() {
    let fmi3 = Fmi3::load();
    let clock = controller::SAMPLE_CLOCK;
    let not_a_clock = controller::L[0];
    let c = fmi3.instantiate_me("QuantizedAdaptiveController", 640);
    fmi3.initialize_with(c, 0.0, &[(controller::SAMPLE_PERIOD, 0.0)]);
    let (mut interval, mut qualifier) = ([f64::NAN; 2], [0; 2]);
    unsafe {
        assert_eq!((fmi3.get_interval_decimal)(c, &clock, 1, interval.as_mut_ptr(), qualifier.as_mut_ptr()), DISCARD, "{:?}", messages(640));
        assert_eq!((fmi3.get_interval_decimal)(c, [clock, not_a_clock].as_ptr(), 2, interval.as_mut_ptr(), qualifier.as_mut_ptr()), ERROR, "{:?}", messages(640));
        (fmi3.free_instance)(c);
    }
    assert!(messages(640).iter().any(|m| m.2.contains(&format!("unknown value reference {not_a_clock}"))), "{:?}", messages(640));
}

/// Sixteen FMI 3.0 instances on eight threads (a plant and a controller each, l = 0 … 1.75)
/// give the bits of the same loops run one after the other, and eight FMI 2.0 loops on further
/// threads at the same time give them too: the versions share nothing but the code.
#[test]
fn fmi3_and_fmi2_instances_on_sixteen_threads_match_sequential_runs() {
    let (fmi, fmi3) = (Fmi::load(), Fmi3::load());
    let run3 = |l: f64| -> Vec<u64> {
        let (p, c) = paper_pair3_with(&fmi3, 0, l);
        let result = continue3(&fmi3, p, c, 0, 3000);
        unsafe {
            (fmi3.free_instance)(p);
            (fmi3.free_instance)(c);
        }
        result
    };
    // The FMI 2.0 loop in the same order (runner/src): the controller steps first.
    let run2 = |l: f64| -> Vec<u64> {
        let (p, c) = (fmi.instantiate_cs("Helicopter2DOF", 0), fmi.instantiate_cs("QuantizedAdaptiveController", 0));
        fmi.initialize(p, 0.0);
        fmi.initialize_with(c, 0.0, &[(controller::L[0], l), (controller::L[1], l)]);
        let (mut x, mut u) = ([0.0; 4], [0.0; 2]);
        for k in 0..3000 {
            unsafe {
                assert_eq!((fmi.get_real)(p, PLANT_OUT.as_ptr(), 4, x.as_mut_ptr()), OK);
                assert_eq!((fmi.set_real)(c, CTRL_IN.as_ptr(), 4, x.as_ptr()), OK);
                assert_eq!((fmi.get_real)(c, CTRL_U.as_ptr(), 2, u.as_mut_ptr()), OK);
                assert_eq!((fmi.set_real)(p, PLANT_U.as_ptr(), 2, u.as_ptr()), OK);
                assert_eq!((fmi.do_step)(c, k as f64 * H, H, 1), OK);
                assert_eq!((fmi.do_step)(p, k as f64 * H, H, 1), OK);
            }
        }
        let mut out = fmi.reals(p, &helicopter::VARIABLES);
        out.extend(fmi.reals(c, &controller::VARIABLES));
        unsafe {
            (fmi.free_instance)(p);
            (fmi.free_instance)(c);
        }
        out
    };
    let ls: Vec<f64> = (0..8).map(|k| k as f64 * 0.25).collect();
    let sequential: Vec<Vec<u64>> = ls.iter().map(|&l| run3(l)).collect();
    let (parallel3, parallel2): (Vec<Vec<u64>>, Vec<Vec<u64>>) = std::thread::scope(|s| {
        let h3: Vec<_> = ls.iter().map(|&l| s.spawn(move || run3(l))).collect();
        let h2: Vec<_> = ls.iter().map(|&l| s.spawn(move || run2(l))).collect();
        (h3.into_iter().map(|h| h.join().unwrap()).collect(), h2.into_iter().map(|h| h.join().unwrap()).collect())
    });
    assert_eq!(parallel3, sequential);
    assert_eq!(parallel2, sequential);
}
