//! Model Exchange through the real shared library: the analytic directional derivatives of
//! the plant and the controller against central finite differences (the controller's in Co-Simulation and
//! Initialization Mode too), event handling of the controller, and FMU state in ME.

mod common;
use aero_models::{controller, helicopter};
use common::*;
use fmu_import::fmi2;
use std::ffi::{c_int, c_void};

/// xorshift64*: reproducible random numbers without another dependency.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * r
    }
}

/// The plant's analytic Jacobian over all six states (eq. 1's and the motor lags') and both
/// inputs against central differences of fmi2GetDerivatives, at random points with random
/// physical parameters, both forms of φ2, and in half the cases random hardware-like effects
/// (each motor lagged or not, the thrust map, Coulomb friction), so that every branch of the
/// effects' partials is compared.
#[test]
fn plant_jacobian_matches_central_differences() {
    let fmi = Fmi::load();
    let me: &fmi2::Functions = &fmi;
    let mut rng = Rng(0x9E3779B97F4A7C15);
    let [v1, v2] = helicopter::MOTOR_VOLTAGE;
    let unknowns = [helicopter::DER[0], helicopter::DER[1], helicopter::DER[2], helicopter::DER[3], helicopter::DER[4], helicopter::DER[5], helicopter::PITCH, helicopter::YAW, v1];
    let knowns = [helicopter::PITCH, helicopter::YAW, helicopter::PITCH_RATE, helicopter::YAW_RATE, v1, v2, helicopter::U1, helicopter::U2];
    const NU: usize = 9;
    const NK: usize = 8;
    let mut worst: f64 = 0.0;
    let (mut lagged, mut direct) = (0, 0);
    for case in 0..200 {
        let c = fmi.instantiate_me("Helicopter2DOF", 0);
        let printed = case % 2 == 1;
        let effects = case % 4 >= 2;
        unsafe {
            assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            // Random physical parameters around the defaults, both forms of φ2.
            for vr in [helicopter::M, helicopter::L_CM, helicopter::I_P, helicopter::I_Y, helicopter::D_VP, helicopter::D_VY, helicopter::K_PP, helicopter::K_PY, helicopter::K_YP, helicopter::K_YY] {
                let v = fmi.get_start(vr);
                assert_eq!(fmi.set(c, vr, v * rng.uniform(0.5, 1.5)), OK);
            }
            if effects {
                for vr in helicopter::MOTOR_TIME_CONSTANT {
                    // Each motor lagged or following its voltage at once.
                    let t = if rng.uniform(0.0, 1.0) < 0.5 { 0.0 } else { rng.uniform(0.02, 0.2) };
                    if t > 0.0 { lagged += 1 } else { direct += 1 }
                    assert_eq!(fmi.set(c, vr, t), OK);
                }
                assert_eq!(fmi.set(c, helicopter::THRUST_NONLINEARITY, rng.uniform(0.0, 1.0)), OK);
                assert_eq!(fmi.set(c, helicopter::THRUST_REFERENCE_VOLTAGE, rng.uniform(10.0, 24.0)), OK);
                assert_eq!(fmi.set(c, helicopter::COULOMB_PITCH, rng.uniform(0.0, 1.0)), OK);
                assert_eq!(fmi.set(c, helicopter::COULOMB_YAW, rng.uniform(0.0, 1.0)), OK);
                // Wide enough that a difference step of 1e-6 resolves the tanh's curvature.
                assert_eq!(fmi.set(c, helicopter::COULOMB_SMOOTHING_VELOCITY, rng.uniform(0.05, 0.5)), OK);
            }
            assert_eq!((fmi.set_boolean)(c, &helicopter::PHI2_PRINTED, 1, &(printed as c_int)), OK);
            assert_eq!((fmi.enter_initialization_mode)(c), OK);
            assert_eq!((fmi.exit_initialization_mode)(c), OK);
            assert_eq!((me.enter_continuous_time_mode)(c), OK);
        }
        // Rates near 0 half the time, where the friction's slope is largest.
        let rate = |rng: &mut Rng| if rng.uniform(0.0, 1.0) < 0.5 { rng.uniform(-0.3, 0.3) } else { rng.uniform(-2.0, 2.0) };
        let x = [rng.uniform(-1.2, 1.2), rng.uniform(-3.0, 3.0), rate(&mut rng), rate(&mut rng), rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0)];
        let u = [rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0)];
        // f(point): derivatives and the outputs pitch, yaw, motor_voltage_1 at states/inputs `p`.
        let eval = |p: &[f64; NK]| -> [f64; NU] {
            let mut d = [0.0; 6];
            unsafe {
                assert_eq!((me.set_continuous_states)(c, p.as_ptr(), 6), OK);
                assert_eq!((fmi.set_real)(c, [helicopter::U1, helicopter::U2].as_ptr(), 2, p[6..].as_ptr()), OK);
                assert_eq!((me.get_derivatives)(c, d.as_mut_ptr(), 6), OK);
            }
            [d[0], d[1], d[2], d[3], d[4], d[5], p[0], p[1], fmi.get(c, v1)]
        };
        let point = [x[0], x[1], x[2], x[3], x[4], x[5], u[0], u[1]];
        eval(&point);
        for (j, &known) in knowns.iter().enumerate() {
            let mut column = [0.0; NU];
            unsafe {
                assert_eq!((me.get_directional_derivative)(c, unknowns.as_ptr(), NU, &known, 1, &1.0, column.as_mut_ptr()), OK);
            }
            let h = 1e-6 * point[j].abs().max(1.0);
            let (mut plus, mut minus) = (point, point);
            plus[j] += h;
            minus[j] -= h;
            let (fp, fm) = (eval(&plus), eval(&minus));
            eval(&point);
            for i in 0..NU {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                // Relative to the size of the derivative's row, so that exact zeros compare too.
                let scale = fd.abs().max(1e-3);
                let err = (column[i] - fd).abs() / scale;
                worst = worst.max(err);
                assert!(err < 1e-6, "case {case}: d{}/d{} = {} analytic vs {fd} central difference", unknowns[i], known, column[i]);
            }
        }
        unsafe { (fmi.free_instance)(c) };
    }
    assert!(lagged > 20 && direct > 20, "both lag branches compared: {lagged} lagged, {direct} direct motors");
    eprintln!("largest relative difference analytic vs central differences: {worst:e}");
}

/// How the controller is driven while its partial derivatives are checked.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Drive {
    CoSimulation,
    /// Model Exchange, still in Initialization Mode: every mode samples its inputs there.
    Initialization,
    Sampled,
    Continuous,
}

/// ∂(every output and state derivative)/∂(every input and, in Model Exchange after
/// initialization, every state) of the controller against central differences of what the
/// FMU itself computes when the inputs and states are moved (fmi2SetReal,
/// fmi2SetContinuousStates, then fmi2GetReal), at random operating points in each mode, with
/// l = 0 and l = 1. Where the moved evaluations fall on another branch (q(u) jumps, a
/// projected rate starts or stops being held) the pair is skipped and counted; an estimate
/// placed exactly on a bound is compared with the one-sided difference outward, the clamped
/// branch the model documents. Pairs that ModelStructure lists as independent must be 0.
#[test]
fn controller_partials_match_central_differences() {
    use fmu_core::variables::{Causality, Dependencies};
    let fmi = Fmi::load();
    let me: &fmi2::Functions = &fmi;
    let table = &controller::VARIABLES;
    let start = |vr: u32| table[vr as usize].start.unwrap();
    let unknowns: Vec<u32> = table.iter().filter(|v| v.causality == Causality::Output || v.derivative_of.is_some()).map(|v| v.vr).collect();
    let inputs: Vec<u32> = table.iter().filter(|v| v.causality == Causality::Input).map(|v| v.vr).collect();
    let n = unknowns.len();
    let at = |vr: u32| unknowns.iter().position(|&u| u == vr).unwrap();
    let mut rng = Rng(0xD1B54A32D192ED03);
    let (mut worst, mut compared, mut skipped, mut on_bounds, mut nonzero) = (0.0f64, 0usize, 0usize, 0usize, 0usize);
    let mut env = 600;
    for drive in [Drive::CoSimulation, Drive::Initialization, Drive::Sampled, Drive::Continuous] {
        for l in [0.0, 1.0] {
            for case in 0..24 {
                env += 1;
                let c = if drive == Drive::CoSimulation {
                    fmi.instantiate_cs("QuantizedAdaptiveController", env)
                } else {
                    fmi.instantiate_me("QuantizedAdaptiveController", env)
                };
                let me_states = matches!(drive, Drive::Sampled | Drive::Continuous);
                unsafe {
                    assert_eq!((fmi.setup_experiment)(c, 0, 0.0, rng.uniform(0.0, 50.0), 0, 0.0), OK);
                    assert_eq!((fmi.enter_initialization_mode)(c), OK);
                    let mut parameters = vec![
                        (controller::SAMPLE_PERIOD, if drive == Drive::Continuous { 0.0 } else { 1e-3 }),
                        (controller::L[0], l),
                        (controller::L[1], l),
                        (controller::U0[0], l * rng.uniform(0.0, 0.3)),
                        (controller::U0[1], l * rng.uniform(0.0, 0.3)),
                        (controller::REF_GEN[3], rng.uniform(-0.5, 0.5)),
                    ];
                    parameters.extend(controller::C.map(|vr| (vr, rng.uniform(1.0, 10.0))));
                    for i in 0..9 {
                        parameters.push((controller::GAMMA[i], start(controller::GAMMA[i]) * rng.uniform(0.5, 2.0)));
                        parameters.push((controller::HAT0[i], start(controller::HAT0[i]) * rng.uniform(0.5, 2.0)));
                    }
                    for (vr, x) in parameters {
                        assert_eq!(fmi.set(c, vr, x), OK);
                    }
                    // Both references and both forms of φ2.
                    for (vr, flag) in [(controller::EXTERNAL_REFERENCE, case % 2), (controller::PHI2_PRINTED, (case / 2) % 2)] {
                        assert_eq!((fmi.set_boolean)(c, &vr, 1, &(flag as c_int)), OK);
                    }
                    if drive != Drive::Initialization {
                        assert_eq!((fmi.exit_initialization_mode)(c), OK);
                    }
                    if me_states {
                        let mut info = EventInfo::default();
                        assert_eq!((me.new_discrete_states)(c, &mut info), OK);
                        assert_eq!((me.enter_continuous_time_mode)(c), OK);
                    }
                }
                // The operating point: the inputs, then (Model Exchange) the states, the
                // estimates inside their box or, in every third case, two of them on a bound.
                let mut point: Vec<f64> = vec![rng.uniform(-1.2, 1.2), rng.uniform(-3.0, 3.0), rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
                point.extend((0..6).map(|_| rng.uniform(-1.0, 1.0)));
                let mut knowns = inputs.clone();
                // Which side of the box the state known j sits on: -1 lower, +1 upper.
                let mut bound = vec![0.0; inputs.len()];
                if me_states {
                    for i in 0..9 {
                        let (lo, hi) = (start(controller::HAT_MIN[i]), start(controller::HAT_MAX[i]));
                        let (x, side) = match (case % 3, case / 3 % 9) {
                            (0, k) if k == i => (lo, -1.0),
                            (0, k) if (k + 4) % 9 == i => (hi, 1.0),
                            _ => (start(controller::HAT0[i]) * rng.uniform(0.25, 4.0), 0.0),
                        };
                        point.push(x);
                        bound.push(side);
                    }
                    point.extend([rng.uniform(0.0, 10.0), rng.uniform(0.0, 1e4)]);
                    bound.extend([0.0, 0.0]);
                    knowns.extend(controller::STATES);
                }
                let eval = |p: &[f64]| -> Vec<f64> {
                    let mut f = vec![0.0; n];
                    unsafe {
                        assert_eq!((fmi.set_real)(c, inputs.as_ptr(), inputs.len(), p.as_ptr()), OK);
                        if me_states {
                            assert_eq!((me.set_continuous_states)(c, p[inputs.len()..].as_ptr(), 11), OK);
                        }
                        assert_eq!((fmi.get_real)(c, unknowns.as_ptr(), n, f.as_mut_ptr()), OK);
                    }
                    f
                };
                // The branch an evaluation is on: the quantizer's levels (with l > 0) and which
                // projected rates are held at zero.
                let branch = |f: &[f64]| -> Vec<u64> {
                    let mut b: Vec<u64> = controller::U.iter().filter(|_| l > 0.0).map(|&vr| f[at(vr)].to_bits()).collect();
                    b.extend(controller::DER[..9].iter().map(|&vr| (f[at(vr)] == 0.0) as u64));
                    b
                };
                for (j, &known) in knowns.iter().enumerate() {
                    let f0 = eval(&point);
                    let mut column = vec![0.0; n];
                    unsafe {
                        assert_eq!((me.get_directional_derivative)(c, unknowns.as_ptr(), n, &known, 1, &1.0, column.as_mut_ptr()), OK);
                    }
                    let h = 1e-6 * point[j].abs().max(1.0);
                    let (mut plus, mut minus) = (point.clone(), point.clone());
                    plus[j] += h;
                    minus[j] -= h;
                    let (fp, fm) = (eval(&plus), eval(&minus));
                    let jumps = branch(&fp) != branch(&f0) || branch(&fm) != branch(&f0);
                    for i in 0..n {
                        let what = format!("{drive:?}, l = {l}, case {case}: d {}/d {}", table[unknowns[i] as usize].name, table[known as usize].name);
                        if let Dependencies::On(deps) = table[unknowns[i] as usize].dependencies
                            && !deps.contains(&known)
                        {
                            assert_eq!(column[i], 0.0, "{what}: declared independent in ModelStructure");
                        }
                        let reference = match bound[j] {
                            -1.0 => (f0[i] - fm[i]) / h,
                            1.0 => (fp[i] - f0[i]) / h,
                            _ if jumps => {
                                skipped += 1;
                                continue;
                            }
                            _ => (fp[i] - fm[i]) / (2.0 * h),
                        };
                        on_bounds += (bound[j] != 0.0) as usize;
                        nonzero += (reference != 0.0) as usize;
                        compared += 1;
                        // Relative, with a floor for exact zeros and, where the unknown is
                        // large, for the rounding error of the difference (ε·|f|/h).
                        let floor = 1e-3 * f0[i].abs().max(1.0) / point[j].abs().max(1.0);
                        let err = (column[i] - reference).abs() / reference.abs().max(floor);
                        worst = worst.max(err);
                        assert!(err < 1e-6, "{what} = {} analytic vs {reference} finite difference", column[i]);
                    }
                }
                unsafe { (fmi.free_instance)(c) };
            }
        }
    }
    eprintln!("controller: {compared} pairs compared ({nonzero} nonzero, {on_bounds} one-sided on a bound), {skipped} skipped at a branch change; largest relative difference analytic vs central differences: {worst:e}");
    assert!(skipped * 100 < compared, "too many pairs skipped: {skipped} of {}", compared + skipped);
    assert!(on_bounds > 0 && nonzero * 10 > compared, "the points exercise too little: {nonzero} nonzero of {compared}");
}

#[test]
fn directional_derivative_refuses_what_it_cannot_answer() {
    let fmi = Fmi::load();
    let me: &fmi2::Functions = &fmi;
    let p = fmi.instantiate_me("Helicopter2DOF", 501);
    let c = fmi.instantiate_me("QuantizedAdaptiveController", 501);
    fmi.initialize(p, 0.0);
    fmi.initialize(c, 0.0);
    let mut out = 0.0;
    unsafe {
        // A parameter is no known, an input no unknown, and dvKnown must be finite.
        assert_eq!((me.get_directional_derivative)(p, &helicopter::DER[2], 1, &helicopter::M, 1, &1.0, &mut out), ERROR);
        assert_eq!((me.get_directional_derivative)(p, &helicopter::DER[2], 1, &helicopter::U1, 1, &f64::NAN, &mut out), ERROR);
        assert_eq!((me.get_directional_derivative)(c, &controller::U[0], 1, &controller::C[0], 1, &1.0, &mut out), ERROR);
        assert_eq!((me.get_directional_derivative)(c, &controller::PITCH, 1, &controller::YAW, 1, &1.0, &mut out), ERROR);
        assert_eq!((me.get_directional_derivative)(c, &controller::U[0], 1, &controller::PITCH, 1, &f64::INFINITY, &mut out), ERROR);
        assert_eq!((me.get_directional_derivative)(c, &controller::DER[0], 1, &controller::HAT[0], 1, &1.0, &mut out), OK);
        (fmi.free_instance)(p);
        (fmi.free_instance)(c);
    }
    let msgs = messages(501);
    let refused = |vr: u32, known: u32| msgs.iter().any(|m| m.0 == ERROR && m.2.contains(&format!("no partial derivative of value reference {vr} with respect to {known}")));
    assert!(refused(helicopter::DER[2], helicopter::M), "{msgs:?}");
    assert!(refused(controller::U[0], controller::C[0]) && refused(controller::PITCH, controller::YAW), "{msgs:?}");
    assert_eq!(msgs.iter().filter(|m| m.2.contains("dvKnown[0] is not finite")).count(), 2, "{msgs:?}");
}

#[test]
fn sampled_controller_announces_time_events_and_holds_its_output() {
    let fmi = Fmi::load();
    let me: &fmi2::Functions = &fmi;
    let c = fmi.instantiate_me("QuantizedAdaptiveController", 502);
    fmi.initialize(c, 0.0);
    let mut info = EventInfo::default();
    unsafe {
        assert_eq!((me.new_discrete_states)(c, &mut info), OK);
        assert_eq!(info.next_event_time_defined, 1);
        assert!((info.next_event_time - 1e-3).abs() < 1e-15, "{info:?}");
        assert_eq!((me.enter_continuous_time_mode)(c), OK);
        let u0 = fmi.get(c, controller::U[0]);
        // Between samples the output is held although the inputs move.
        assert_eq!((me.set_time)(c, 0.5e-3), OK);
        assert_eq!(fmi.set(c, controller::PITCH, 0.2), OK);
        assert_eq!(fmi.get(c, controller::U[0]), u0);
        // At the sample, the new input is taken.
        assert_eq!((me.set_time)(c, 1e-3), OK);
        assert_eq!((me.enter_event_mode)(c), OK);
        assert_eq!((me.new_discrete_states)(c, &mut info), OK);
        assert!((info.next_event_time - 2e-3).abs() < 1e-15);
        assert_ne!(fmi.get(c, controller::U[0]), u0);
        let mut z = [0.0; 2];
        assert_eq!((me.get_event_indicators)(c, z.as_mut_ptr(), 2), OK);
        assert_eq!(z, [1.0, 1.0], "no state events in sampled mode");
        (fmi.free_instance)(c);
    }
}

#[test]
fn continuous_controller_switches_levels_at_state_events_and_guards_against_storms() {
    let fmi = Fmi::load();
    let me: &fmi2::Functions = &fmi;
    let env = 503;
    let c = fmi.instantiate_me("QuantizedAdaptiveController", env);
    let parameters = [(controller::SAMPLE_PERIOD, 0.0), (controller::L[0], 1.0), (controller::L[1], 1.0), (controller::HYSTERESIS, 0.0), (controller::MAX_EVENT_RATE, 1e3)];
    fmi.initialize_with(c, 0.0, &parameters);
    unsafe {
        let mut info = EventInfo::default();
        assert_eq!((me.new_discrete_states)(c, &mut info), OK);
        assert_eq!(info.next_event_time_defined, 0);
        assert_eq!((me.enter_continuous_time_mode)(c), OK);
        let q0 = fmi.get(c, controller::U[0]);
        // Move the pitch input until u1 leaves its cell: the indicator changes sign, q holds.
        let mut z = [0.0; 2];
        assert_eq!((me.get_event_indicators)(c, z.as_mut_ptr(), 2), OK);
        assert!(z[0] > 0.0);
        let mut pitch = 0.0;
        while z[0] > 0.0 {
            pitch -= 1e-4;
            assert_eq!(fmi.set(c, controller::PITCH, pitch), OK);
            assert_eq!((me.get_event_indicators)(c, z.as_mut_ptr(), 2), OK);
            assert_eq!(fmi.get(c, controller::U[0]), q0, "q changes only at events");
        }
        let mut switches = 0;
        let mut status = OK;
        // Each event switches to the neighbouring level; going back and forth without time
        // passing is a storm, stopped at the end of the first block of 100 switches.
        for k in 0..300 {
            assert_eq!((me.enter_event_mode)(c), OK);
            status = (me.new_discrete_states)(c, &mut info);
            if status != OK {
                break;
            }
            switches += 1;
            let q = fmi.get(c, controller::U[0]);
            assert!((q - q0).abs() == 1.0 || q == q0, "one level at a time: {q0} -> {q}");
            assert_eq!((me.enter_continuous_time_mode)(c), OK);
            pitch += if k % 2 == 0 { 2e-3 } else { -2e-3 };
            assert_eq!(fmi.set(c, controller::PITCH, pitch), OK);
            let _ = (me.get_event_indicators)(c, z.as_mut_ptr(), 2);
        }
        assert_eq!(status, DISCARD, "the storm guard ends it");
        assert_eq!(info.terminate_simulation, 1);
        assert_eq!(switches, 99);
        (fmi.free_instance)(c);
    }
    assert!(messages(env).iter().any(|m| m.0 == DISCARD && m.2.contains("quantizer switches")), "{:?}", messages(env));
}

#[test]
fn model_exchange_state_round_trip_and_interface_mismatch() {
    let fmi = Fmi::load();
    let me: &fmi2::Functions = &fmi;
    let c = fmi.instantiate_me("QuantizedAdaptiveController", 504);
    let cs = fmi.instantiate_cs("QuantizedAdaptiveController", 504);
    fmi.initialize(c, 0.0);
    fmi.initialize(cs, 0.0);
    let mut info = EventInfo::default();
    let mut s: *mut c_void = std::ptr::null_mut();
    unsafe {
        assert_eq!((me.new_discrete_states)(c, &mut info), OK);
        assert_eq!((me.enter_continuous_time_mode)(c), OK);
        let x: Vec<f64> = (0..11).map(|i| 0.01 * (i + 1) as f64).collect();
        assert_eq!((me.set_continuous_states)(c, x.as_ptr(), 11), OK);
        assert_eq!((fmi.get_fmu_state)(c, &mut s), OK);
        assert_eq!((me.set_continuous_states)(c, [0.5; 11].as_ptr(), 11), OK);
        assert_eq!((fmi.set_fmu_state)(c, s), OK);
        let mut back = [0.0; 11];
        assert_eq!((me.get_continuous_states)(c, back.as_mut_ptr(), 11), OK);
        assert_eq!(back.to_vec(), x);
        // A Model Exchange state does not fit a Co-Simulation instance ...
        assert_eq!((fmi.set_fmu_state)(cs, s), ERROR);
        // ... not even one saved before initialization, in a state both interfaces have.
        let (pm, pc) = (fmi.instantiate_me("Helicopter2DOF", 504), fmi.instantiate_cs("Helicopter2DOF", 504));
        let mut early: *mut c_void = std::ptr::null_mut();
        assert_eq!((fmi.get_fmu_state)(pm, &mut early), OK);
        assert_eq!((fmi.set_fmu_state)(pc, early), ERROR);
        assert_eq!((fmi.set_fmu_state)(pm, early), OK);
        (fmi.free_fmu_state)(pm, &mut early);
        (fmi.free_instance)(pm);
        (fmi.free_instance)(pc);
        // Wrong lengths are refused.
        assert_eq!((me.set_continuous_states)(c, x.as_ptr(), 10), ERROR);
        assert_eq!((me.get_derivatives)(c, back.as_mut_ptr(), 12), ERROR);
        (fmi.free_fmu_state)(c, &mut s);
        (fmi.free_instance)(c);
        (fmi.free_instance)(cs);
    }
}
