//! The plant's hardware-like effects (issue 10) through the real shared library in
//! Co-Simulation, each against a closed form written here from its equation, not from the
//! model's code: the motor lag's step response and its effect on the pitch, the thrust map, the
//! Coulomb friction's decay; and that with every effect off the plant computes the same bits
//! whatever the effects' other parameters are.

mod common;
use aero_models::helicopter::{self as heli, defaults};
use common::*;

/// A Co-Simulation plant with `parameters` set in initialization mode, at t = 0.
fn plant(fmi: &Fmi, parameters: &[(u32, f64)]) -> Component {
    let c = fmi.instantiate_cs("Helicopter2DOF", 0);
    fmi.initialize_with(c, 0.0, parameters);
    c
}

fn step(fmi: &Fmi, c: Component, t: f64, h: f64) {
    assert_eq!(unsafe { (fmi.do_step)(c, t, h, 1) }, OK);
}

/// No gravity or inertia coupling in the pitch row (l_cm = 0 makes θ1,2 = θ1,3 = θ2,2 = 0) and
/// no viscous damping: dx3/dt is the thrust term and, if on, the friction alone, which is what
/// has closed forms.
const BARE: [(u32, f64); 3] = [(heli::L_CM, 0.0), (heli::D_VP, 0.0), (heli::D_VY, 0.0)];

/// The motor lag's step response v(t) = u (1 − e^(−t/T)) from v(0) = 0, and what it does to the
/// pitch of the bare axis: dx3/dt = b v with b = K_pp/I_p, so
/// x3 = b u (t − T(1 − e^(−t/T))), x1 = b u (t²/2 − T t + T²(1 − e^(−t/T))),
/// at every communication point of 1, 10 and 100 ms steps over 1 s (at 100 ms, two time
/// constants per step: the substep choice must see the lag's 1/T).
#[test]
fn motor_lag_step_response_and_its_pitch_acceleration() {
    let fmi = Fmi::load();
    let (tau, u) = (0.05, 10.0);
    let b = defaults::K_PP / defaults::I_P;
    for h in [1e-3f64, 1e-2, 1e-1] {
        let mut parameters = BARE.to_vec();
        parameters.push((heli::MOTOR_TIME_CONSTANT[0], tau));
        let c = plant(&fmi, &parameters);
        assert_eq!(fmi.set(c, heli::U1, u), OK);
        let n = (1.0 / h).round() as usize;
        let mut worst: [f64; 4] = [0.0; 4];
        for k in 1..=n {
            step(&fmi, c, (k - 1) as f64 * h, h);
            let t = k as f64 * h;
            let decay = 1.0 - (-t / tau).exp();
            let v = u * decay;
            let expected = [v, b * u * (t - tau * decay), b * u * (t * t / 2.0 - tau * t + tau * tau * decay), b * v];
            let got = [heli::MOTOR_VOLTAGE[0], heli::PITCH_RATE, heli::PITCH, heli::DER[2]].map(|vr| fmi.get(c, vr));
            for i in 0..4 {
                let err = (got[i] - expected[i]).abs() / expected[i].abs().max(1.0);
                worst[i] = worst[i].max(err);
            }
        }
        eprintln!("h = {h}: largest relative error of v1, x3, x1, dx3/dt: {worst:?}");
        // RK4 at the solver tolerance 1e-10 per substep, over up to 1000 steps.
        assert!(worst.iter().all(|&e| e < 1e-9), "h = {h}: {worst:?}");
        // The tail motor has no lag and no voltage: its state stays at its start value.
        assert_eq!(fmi.get(c, heli::MOTOR_VOLTAGE[1]), 0.0);
        unsafe { (fmi.free_instance)(c) };
    }
}

/// Without a lag the thrust follows the voltage at once: the pitch acceleration at rest is
/// b·u from the first instant, and the unused state v1 keeps its start value.
#[test]
fn without_a_lag_the_thrust_follows_the_voltage() {
    let fmi = Fmi::load();
    let b = defaults::K_PP / defaults::I_P;
    let mut parameters = BARE.to_vec();
    parameters.extend([(heli::MOTOR_VOLTAGE[0], 3.0), (heli::COULOMB_YAW, 0.2)]);
    let c = plant(&fmi, &parameters);
    assert_eq!(fmi.set(c, heli::U1, 10.0), OK);
    assert_eq!(fmi.get(c, heli::DER[2]), b * 10.0);
    for k in 0..100 {
        step(&fmi, c, k as f64 * 1e-2, 1e-2);
    }
    assert_eq!([heli::MOTOR_VOLTAGE[0], heli::DER[4]].map(|vr| fmi.get(c, vr)), [3.0, 0.0]);
    let x3 = fmi.get(c, heli::PITCH_RATE);
    assert!((x3 - b * 10.0).abs() < 1e-12, "{x3}");
    unsafe { (fmi.free_instance)(c) };
}

/// The thrust map g(w) = (1 − ε) w + ε w|w|/V_ref, read from the rates' derivatives at rest,
/// pitch 0 (no other term): dx3/dt = β1,1 g(w1) + β1,2 g(w2), dx4/dt = −β2,1 g(w1) + β2,2 g(w2),
/// with w the input voltage without a lag and the lag's state with one.
#[test]
fn thrust_map_is_the_documented_static_curve() {
    let fmi = Fmi::load();
    let map = |eps: f64, vref: f64, w: f64| if w >= 0.0 { (1.0 - eps) * w + eps * w * w / vref } else { (1.0 - eps) * w - eps * w * w / vref };
    let [b11, b12, b21, b22] = [0.0506, 0.0506, 0.0645, 0.081];
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1e-3);
    let mut checked = 0;
    for (eps, vref) in [(0.3, 18.0), (1.0, 18.0), (0.7, 12.0)] {
        for lagged in [false, true] {
            for w in [-24.0, -7.5, -0.5, 0.0, 3.0, 18.0, 24.0] {
                for motor in 0..2 {
                    let mut parameters = vec![(heli::THRUST_NONLINEARITY, eps), (heli::THRUST_REFERENCE_VOLTAGE, vref)];
                    if lagged {
                        // The lag's state drives the thrust; the input voltage does not yet.
                        parameters.extend([(heli::MOTOR_TIME_CONSTANT[motor], 0.1), (heli::MOTOR_VOLTAGE[motor], w)]);
                    }
                    let c = plant(&fmi, &parameters);
                    if !lagged {
                        assert_eq!(fmi.set(c, [heli::U1, heli::U2][motor], w), OK);
                    }
                    let g = map(eps, vref, w);
                    let expected = if motor == 0 { [b11 * g, -b21 * g] } else { [b12 * g, b22 * g] };
                    let got = [fmi.get(c, heli::DER[2]), fmi.get(c, heli::DER[3])];
                    assert!(close(got[0], expected[0]) && close(got[1], expected[1]), "ε {eps}, V_ref {vref}, lagged {lagged}, motor {motor}, w {w}: {got:?} vs {expected:?}");
                    checked += 1;
                    unsafe { (fmi.free_instance)(c) };
                }
            }
        }
    }
    // g(±V_ref) = ±V_ref and the map is really nonlinear in between.
    assert_eq!(map(0.3, 18.0, 18.0), 18.0);
    assert!((map(1.0, 18.0, 9.0) - 4.5).abs() < 1e-15);
    assert_eq!(checked, 84);
}

/// Coulomb friction alone on the bare axes: dω/dt = −F tanh(ω/ω_s), so
/// d/dt sinh(ω/ω_s) = −(F/ω_s) sinh(ω/ω_s) and ω(t) = ω_s asinh(sinh(ω0/ω_s) e^(−F t/ω_s)):
/// nearly linear deceleration at F while |ω| ≫ ω_s, then an exponential approach to rest at
/// the rate F/ω_s, the slope the substep choice must see. On each axis alone (so that each
/// axis's row of that bound is needed) and on both.
#[test]
fn coulomb_friction_decays_as_the_closed_form() {
    let fmi = Fmi::load();
    let ws = 0.05;
    let (w0p, w0y) = (1.0, -0.8);
    let exact = |f: f64, w0: f64, t: f64| ws * ((w0 / ws).sinh() * (-f * t / ws).exp()).asinh();
    for (fp, fy) in [(0.4, 0.0), (0.0, 0.7), (0.4, 0.7)] {
        for h in [1e-3f64, 1e-2, 1e-1] {
            let mut parameters = BARE.to_vec();
            parameters.extend([(heli::COULOMB_PITCH, fp), (heli::COULOMB_YAW, fy), (heli::COULOMB_SMOOTHING_VELOCITY, ws), (heli::PITCH_RATE, w0p), (heli::YAW_RATE, w0y)]);
            let c = plant(&fmi, &parameters);
            let n = (4.0 / h).round() as usize;
            let mut worst: f64 = 0.0;
            for k in 1..=n {
                step(&fmi, c, (k - 1) as f64 * h, h);
                let t = k as f64 * h;
                let err = (fmi.get(c, heli::PITCH_RATE) - exact(fp, w0p, t)).abs().max((fmi.get(c, heli::YAW_RATE) - exact(fy, w0y, t)).abs());
                worst = worst.max(err);
            }
            eprintln!("F = ({fp}, {fy}), h = {h}: largest |ω - closed form| over 4 s: {worst:.1e} rad/s");
            assert!(worst < 1e-9, "F = ({fp}, {fy}), h = {h}: {worst:e}");
            // An axis with friction came to rest (the pitch at ~2.5 s, the yaw at ~1.1 s).
            for (f, vr) in [(fp, heli::PITCH_RATE), (fy, heli::YAW_RATE)] {
                assert!(f == 0.0 || fmi.get(c, vr).abs() < 1e-6);
            }
            unsafe { (fmi.free_instance)(c) };
        }
    }
}

/// With every effect off (motor time constants, ε and friction all 0), the reference voltage
/// and the smoothing velocity change nothing: the plant takes the paper's path, to the bit, in
/// Co-Simulation and in the derivatives.
#[test]
fn effects_off_are_bit_identical_whatever_their_other_parameters() {
    let fmi = Fmi::load();
    let run = |parameters: &[(u32, f64)]| {
        let c = plant(&fmi, parameters);
        let mut trace = Vec::new();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            assert_eq!(fmi.set(c, heli::U1, 8.0 + 4.0 * (0.5 * t).sin()), OK);
            assert_eq!(fmi.set(c, heli::U2, 6.0 + 3.0 * (0.3 * t).cos()), OK);
            step(&fmi, c, t, 1e-3);
            trace.push(fmi.reals(c, &heli::VARIABLES));
        }
        unsafe { (fmi.free_instance)(c) };
        trace
    };
    let defaults = run(&[]);
    let others = run(&[(heli::THRUST_REFERENCE_VOLTAGE, 7.0), (heli::COULOMB_SMOOTHING_VELOCITY, 3.0)]);
    let index = |vr: u32| heli::VARIABLES.iter().filter(|v| v.ty == fmu_core::variables::Type::Float64).position(|v| v.vr == vr).unwrap();
    let (vref, ws) = (index(heli::THRUST_REFERENCE_VOLTAGE), index(heli::COULOMB_SMOOTHING_VELOCITY));
    for (a, b) in defaults.iter().zip(&others) {
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            if i != vref && i != ws {
                assert_eq!(x, y, "{}", heli::VARIABLES[i].name);
            }
        }
    }
    // An effect that is on changes the trajectory (so the comparison above can fail).
    let lagged = run(&[(heli::MOTOR_TIME_CONSTANT[1], 1e-3)]);
    assert_ne!(defaults.last().unwrap()[index(heli::YAW)], lagged.last().unwrap()[index(heli::YAW)]);
}

/// The FMU state holds the motor lags' states like the others: a state saved mid-run with every
/// effect on continues to the same bits.
#[test]
fn fmu_state_with_effects_continues_bit_identically() {
    let fmi = Fmi::load();
    let parameters = [(heli::MOTOR_TIME_CONSTANT[0], 0.04), (heli::MOTOR_TIME_CONSTANT[1], 0.07), (heli::THRUST_NONLINEARITY, 0.5), (heli::COULOMB_PITCH, 0.3), (heli::COULOMB_YAW, 0.2)];
    let c = plant(&fmi, &parameters);
    let drive = |from: usize, to: usize| {
        for k in from..to {
            let t = k as f64 * 1e-2;
            assert_eq!(fmi.set(c, heli::U1, 8.0 + 4.0 * (0.5 * t).sin()), OK);
            assert_eq!(fmi.set(c, heli::U2, -6.0 + 3.0 * (0.3 * t).cos()), OK);
            step(&fmi, c, t, 1e-2);
        }
        fmi.reals(c, &heli::VARIABLES)
    };
    drive(0, 50);
    let mut state = std::ptr::null_mut();
    assert_eq!(unsafe { (fmi.get_fmu_state)(c, &mut state) }, OK);
    let mid = fmi.get(c, heli::MOTOR_VOLTAGE[0]);
    assert!(mid > 1.0, "the lag moved: v1 = {mid}");
    let first = drive(50, 100);
    assert_eq!(unsafe { (fmi.set_fmu_state)(c, state) }, OK);
    assert_eq!(fmi.get(c, heli::MOTOR_VOLTAGE[0]), mid);
    assert_eq!(drive(50, 100), first);
    unsafe {
        assert_eq!((fmi.free_fmu_state)(c, &mut state), OK);
        (fmi.free_instance)(c);
    }
}
