//! AeroDAQ through the real shared library: each effect against a closed form or an
//! independent computation, the defaults' bit-for-bit pass-through, the 3-FMU loop against the
//! 2-FMU loop, the noise from a restored FMU state, and the same samples in FMI 2.0 Model
//! Exchange (time events) and FMI 3.0 (the clock, in Model Exchange and in Co-Simulation with
//! Event Mode) as in plain Co-Simulation.

mod common;
use aero_models::daq::*;
use common::fmi3::Fmi3;
use common::*;
use fmu_import::fmi2;
use std::f64::consts::TAU;
use std::ffi::{c_int, c_void};

const ID: &str = "AeroDAQ";
/// A dyadic step: sample times k·H and their differences are exact, so closed forms in T hold
/// to rounding and the modes' sample times agree to the bit.
const H: f64 = 1.0 / 1024.0;

fn loop_seconds() -> f64 {
    std::env::var("AERO_FMU_LOOP_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(50.0)
}

/// A Co-Simulation AeroDAQ initialized with `parameters` (Reals) and, if given, encoder_floor.
fn daq_cs(fmi: &Fmi, env: usize, parameters: &[(u32, f64)], floor: bool) -> Component {
    let c = fmi.instantiate_cs(ID, env);
    assert!(!c.is_null());
    unsafe {
        assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((fmi.enter_initialization_mode)(c), OK);
        for &(vr, x) in parameters {
            assert_eq!(fmi.set(c, vr, x), OK, "{}", VARIABLES[vr as usize].name);
        }
        assert_eq!((fmi.set_boolean)(c, &ENCODER_FLOOR, 1, &(floor as c_int)), OK);
        assert_eq!((fmi.exit_initialization_mode)(c), OK, "{:?}", messages(env));
    }
    c
}

/// One Co-Simulation sample: set the true values at t = k·H, read the measurements, step.
fn sample(fmi: &Fmi, c: Component, k: usize, x: [f64; 4]) -> [f64; 4] {
    let mut y = [f64::NAN; 4];
    unsafe {
        assert_eq!((fmi.set_real)(c, TRUE.as_ptr(), 4, x.as_ptr()), OK);
        assert_eq!((fmi.get_real)(c, MEAS.as_ptr(), 4, y.as_mut_ptr()), OK);
        assert_eq!((fmi.do_step)(c, k as f64 * H, H, 1), OK);
    }
    y
}

/// Inputs that change every sample, with the values that would betray an arithmetic
/// pass-through (−0, subnormals, huge and tiny magnitudes).
fn awkward(k: usize) -> [f64; 6] {
    let special = [-0.0, 5e-324, -1e300, 1e-300, 0.1, -7.25, 1e6, f64::MIN_POSITIVE];
    let mut z = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    std::array::from_fn(|_| {
        z ^= z >> 29;
        z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        if (z >> 60) < 4 { special[(z as usize >> 7) % special.len()] } else { (z >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0 }
    })
}

#[test]
fn defaults_pass_every_value_through_bit_for_bit() {
    let fmi = Fmi::load();
    let c = daq_cs(&fmi, 1101, &[], false);
    let inputs: Vec<u32> = TRUE.into_iter().chain(U_CMD).collect();
    let outputs: Vec<u32> = MEAS.into_iter().chain(U).collect();
    for k in 0..2000 {
        let x = awkward(k);
        let mut y = [f64::NAN; 6];
        unsafe {
            assert_eq!((fmi.set_real)(c, inputs.as_ptr(), 6, x.as_ptr()), OK);
            assert_eq!((fmi.get_real)(c, outputs.as_ptr(), 6, y.as_mut_ptr()), OK);
            assert_eq!((fmi.do_step)(c, k as f64 * H, H, 1), OK);
        }
        assert_eq!(y.map(f64::to_bits), x.map(f64::to_bits), "sample {k}");
    }
    unsafe { (fmi.free_instance)(c) };
}

/// Encoder readings worked by hand: 0.1 rad is 0.1·2048/2π = 32.595 counts of the pitch encoder
/// and 65.19 counts of the 4096-count yaw encoder.
#[test]
fn the_encoder_reads_whole_counts() {
    let fmi = Fmi::load();
    let (pitch_count, yaw_count) = (TAU / 2048.0, TAU / 4096.0);
    for (floor, pitch, yaw) in [(false, [33.0, -33.0, 0.0], [65.0, -65.0, 0.0]), (true, [32.0, -33.0, -1.0], [65.0, -66.0, -1.0])] {
        let c = daq_cs(&fmi, 1102, &[(ENCODER_COUNTS, 2048.0), (YAW_ENCODER_COUNTS, 4096.0)], floor);
        for (k, (x, (p, y))) in [0.1, -0.1, -1e-9].into_iter().zip(pitch.into_iter().zip(yaw)).enumerate() {
            let m = sample(&fmi, c, k, [x, x, 0.3, -0.4]);
            assert_eq!(m, [p * pitch_count, y * yaw_count, 0.3, -0.4], "floor {floor}, angle {x}");
        }
        unsafe { (fmi.free_instance)(c) };
    }
    // Without yaw_encoder_counts both axes use encoder_counts.
    let c = daq_cs(&fmi, 1102, &[(ENCODER_COUNTS, 2048.0)], false);
    assert_eq!(sample(&fmi, c, 0, [0.1, 0.1, 0.0, 0.0])[..2], [33.0 * pitch_count; 2]);
    unsafe { (fmi.free_instance)(c) };
}

/// A ramp θ = v·t through the filtered difference with a constant T: the difference quotient is
/// v exactly, so ω̂_k = v + (ω̂_0 − v)(1 − a)^k with a = 1 − e^{−2π f_c T} and ω̂_0 = the true
/// rate at the first sample. The true rates after it must not leak into the estimate.
#[test]
fn the_rate_filter_follows_a_ramp_in_closed_form() {
    let fmi = Fmi::load();
    let (fc, v) = (5.0, 0.5);
    let c = daq_cs(&fmi, 1103, &[(RATE_FILTER_CUTOFF, fc)], false);
    let a = 1.0 - (-TAU * fc * H).exp();
    let w0 = [0.0, -1.0];
    for k in 0..3000 {
        let t = k as f64 * H;
        // The true rates: w0 at the first sample, nonsense afterwards.
        let rate = if k == 0 { w0 } else { [3.0, 1e3] };
        let m = sample(&fmi, c, k, [v * t, -2.0 * v * t, rate[0], rate[1]]);
        for (i, slope) in [v, -2.0 * v].into_iter().enumerate() {
            let expected = slope + (w0[i] - slope) * (1.0 - a).powi(k as i32);
            assert!((m[2 + i] - expected).abs() <= 1e-12, "sample {k}, axis {i}: {} vs {expected}", m[2 + i]);
        }
        assert_eq!(m[..2], [v * t, -2.0 * v * t], "the angles are exact without the encoder");
    }
    unsafe { (fmi.free_instance)(c) };
}

#[test]
fn saturation_clamps_the_applied_voltage_only() {
    let fmi = Fmi::load();
    for (limit, expected) in [(24.0, [24.0, -24.0, 5.0, -0.0, 24.0]), (0.0, [30.0, -30.0, 5.0, -0.0, 1e9])] {
        let c = daq_cs(&fmi, 1104, &[(VOLTAGE_LIMIT, limit)], false);
        for (k, (cmd, want)) in [30.0, -30.0, 5.0, -0.0, 1e9].into_iter().zip(expected).enumerate() {
            let mut u = [f64::NAN; 2];
            unsafe {
                assert_eq!((fmi.set_real)(c, U_CMD.as_ptr(), 2, [cmd, -cmd].as_ptr()), OK);
                assert_eq!((fmi.get_real)(c, U.as_ptr(), 2, u.as_mut_ptr()), OK);
                assert_eq!((fmi.do_step)(c, k as f64 * H, H, 1), OK);
            }
            assert_eq!(u.map(f64::to_bits), [want, -want].map(f64::to_bits), "limit {limit}, command {cmd}");
        }
        unsafe { (fmi.free_instance)(c) };
    }
}

/// With d samples of delay the outputs at sample k are the measurement of sample k − d, and that
/// of sample 0 before d samples exist; the largest delay wraps the delay line several times.
#[test]
fn a_delay_of_k_samples_shifts_the_measurements_by_k() {
    let fmi = Fmi::load();
    for d in [1usize, 7, MAX_DELAY] {
        let c = daq_cs(&fmi, 1105, &[(DELAY_SAMPLES, d as f64)], false);
        let x = |k: usize| [k as f64, -(k as f64), 0.5 * k as f64 + 1.0, 1e-3 * k as f64];
        for k in 0..(3 * MAX_DELAY + 17) {
            let m = sample(&fmi, c, k, x(k));
            assert_eq!(m, x(k.saturating_sub(d)), "delay {d}, sample {k}");
        }
        unsafe { (fmi.free_instance)(c) };
    }
}

/// Mean, standard deviation and the correlation of two channels of 40 000 samples of seeded
/// noise, against bounds of five standard errors; another seed gives other noise, the same seed
/// the same.
#[test]
fn noise_has_the_stated_statistics() {
    let fmi = Fmi::load();
    let (sa, sr, n) = (0.01, 0.2, 40_000usize);
    let run = |seed: f64| -> Vec<[f64; 4]> {
        let c = daq_cs(&fmi, 1106, &[(NOISE_ANGLE_STD, sa), (NOISE_RATE_STD, sr), (NOISE_SEED, seed)], false);
        let out = (0..n).map(|k| sample(&fmi, c, k, [1.0, -2.0, 0.0, 3.0])).collect();
        unsafe { (fmi.free_instance)(c) };
        out
    };
    let a = run(7.0);
    let truth = [1.0, -2.0, 0.0, 3.0];
    let nf = n as f64;
    for i in 0..4 {
        let sigma = if i < 2 { sa } else { sr };
        let e: Vec<f64> = a.iter().map(|m| m[i] - truth[i]).collect();
        let mean = e.iter().sum::<f64>() / nf;
        let std = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
        assert!(mean.abs() < 5.0 * sigma / nf.sqrt(), "channel {i}: mean {mean}");
        // The standard error of a normal sample's standard deviation is σ/√(2n).
        assert!((std - sigma).abs() < 5.0 * sigma / (2.0 * nf).sqrt(), "channel {i}: std {std} vs {sigma}");
    }
    let corr = a.iter().map(|m| (m[0] - 1.0) * (m[1] + 2.0)).sum::<f64>() / (nf * sa * sa);
    assert!(corr.abs() < 5.0 / nf.sqrt(), "pitch and yaw noise correlate: {corr}");
    let lag = a.windows(2).map(|w| (w[0][2]) * (w[1][2])).sum::<f64>() / (nf * sr * sr);
    assert!(lag.abs() < 5.0 / nf.sqrt(), "successive samples correlate: {lag}");
    let b = run(8.0);
    assert!(a.iter().zip(&b).all(|(x, y)| x[0] != y[0]), "another seed, other noise");
    assert_eq!(run(7.0), a, "the same seed, the same noise");
}

/// The noise, the filter and the delay line are part of the FMU state: restored (in the same
/// instance, and deserialized into a fresh one), the continuation repeats to the bit. Extra gets
/// and sets between samples (lazy re-evaluation) draw nothing.
#[test]
fn a_restored_state_repeats_the_same_noise() {
    let fmi = Fmi::load();
    let params = [(NOISE_ANGLE_STD, 1e-3), (NOISE_RATE_STD, 0.05), (NOISE_SEED, 12345.0), (ENCODER_COUNTS, 2048.0), (RATE_FILTER_CUTOFF, 20.0), (DELAY_SAMPLES, 3.0)];
    let x = |k: usize| {
        let t = k as f64 * H;
        [0.6 * (t * 2.0).sin(), 0.3 * t, 1.2 * (t * 2.0).cos(), 0.3]
    };
    let c = daq_cs(&fmi, 1107, &params, false);
    for k in 0..500 {
        sample(&fmi, c, k, x(k));
    }
    let mut s = std::ptr::null_mut();
    unsafe { assert_eq!((fmi.get_fmu_state)(c, &mut s), OK) };
    let first: Vec<[f64; 4]> = (500..1500).map(|k| sample(&fmi, c, k, x(k))).collect();
    unsafe { assert_eq!((fmi.set_fmu_state)(c, s), OK) };
    let again: Vec<[f64; 4]> = (500..1500).map(|k| sample(&fmi, c, k, x(k))).collect();
    assert_eq!(again, first, "after fmi2SetFMUstate");

    // Serialized into a fresh instance.
    let bytes = {
        let mut n = 0;
        unsafe {
            assert_eq!((fmi.serialized_fmu_state_size)(c, s, &mut n), OK);
            let mut b = vec![0u8; n];
            assert_eq!((fmi.serialize_fmu_state)(c, s, b.as_mut_ptr() as *mut _, n), OK);
            b
        }
    };
    let fresh = daq_cs(&fmi, 1108, &params, false);
    unsafe {
        let mut t = std::ptr::null_mut();
        assert_eq!((fmi.deserialize_fmu_state)(fresh, bytes.as_ptr() as *const _, bytes.len(), &mut t), OK);
        assert_eq!((fmi.set_fmu_state)(fresh, t), OK);
        assert_eq!((fmi.free_fmu_state)(fresh, &mut t), OK);
    }
    let moved: Vec<[f64; 4]> = (500..1500).map(|k| sample(&fmi, fresh, k, x(k))).collect();
    assert_eq!(moved, first, "after deserialization into another instance");

    // A nervous importer: reads before setting, sets twice, reads three times.
    unsafe { assert_eq!((fmi.set_fmu_state)(c, s), OK) };
    let nervous: Vec<[f64; 4]> = (500..1500)
        .map(|k| {
            let mut y = [0.0; 4];
            unsafe {
                assert_eq!((fmi.get_real)(c, MEAS.as_ptr(), 4, y.as_mut_ptr()), OK);
                assert_eq!((fmi.set_real)(c, TRUE.as_ptr(), 4, [9.0; 4].as_ptr()), OK);
                assert_eq!((fmi.get_real)(c, MEAS.as_ptr(), 4, y.as_mut_ptr()), OK);
                assert_eq!((fmi.set_real)(c, TRUE.as_ptr(), 4, x(k).as_ptr()), OK);
                assert_eq!((fmi.get_real)(c, MEAS.as_ptr(), 4, y.as_mut_ptr()), OK);
                assert_eq!((fmi.get_real)(c, MEAS[1..].as_ptr(), 3, y[1..].as_mut_ptr()), OK);
                assert_eq!((fmi.do_step)(c, k as f64 * H, H, 1), OK);
            }
            y
        })
        .collect();
    assert_eq!(nervous, first, "extra gets and sets change the results");
    unsafe {
        assert_eq!((fmi.free_fmu_state)(c, &mut s), OK);
        (fmi.free_instance)(c);
        (fmi.free_instance)(fresh);
    }
}

/// A saved AeroDAQ state changed in any byte, or cut short, is refused and changes nothing.
#[test]
fn every_corruption_of_a_saved_state_is_refused() {
    let fmi = Fmi::load();
    let c = daq_cs(&fmi, 1109, &[(NOISE_ANGLE_STD, 1e-3), (DELAY_SAMPLES, 2.0)], false);
    for k in 0..10 {
        sample(&fmi, c, k, [0.1 * k as f64; 4]);
    }
    let mut s = std::ptr::null_mut();
    let good = unsafe {
        assert_eq!((fmi.get_fmu_state)(c, &mut s), OK);
        let mut n = 0;
        assert_eq!((fmi.serialized_fmu_state_size)(c, s, &mut n), OK);
        let mut b = vec![0u8; n];
        assert_eq!((fmi.serialize_fmu_state)(c, s, b.as_mut_ptr() as *mut _, n), OK);
        b
    };
    let before = fmi.reals(c, &VARIABLES);
    let try_bytes = |b: &[u8]| unsafe {
        let mut t: *mut c_void = std::ptr::null_mut();
        let r = (fmi.deserialize_fmu_state)(c, b.as_ptr() as *const _, b.len(), &mut t);
        assert!(r != OK || !t.is_null());
        if !t.is_null() {
            (fmi.free_fmu_state)(c, &mut t);
        }
        r
    };
    for n in (0..good.len()).step_by(7) {
        assert_eq!(try_bytes(&good[..n]), ERROR, "truncated to {n} bytes");
    }
    for i in 0..good.len() {
        let mut b = good.clone();
        b[i] ^= 0x10;
        assert_eq!(try_bytes(&b), ERROR, "byte {i} changed");
    }
    assert_eq!(fmi.reals(c, &VARIABLES), before);
    unsafe {
        assert_eq!((fmi.free_fmu_state)(c, &mut s), OK);
        (fmi.free_instance)(c);
    }
}

#[test]
fn integer_parameters_must_be_whole_numbers_in_range() {
    let fmi = Fmi::load();
    // Outside the declared range: refused by the set (fmi2Discard, nothing set); in it but not
    // whole, or a period of 0: refused when initialization ends.
    let outside = [(YAW_ENCODER_COUNTS, -4096.0), (NOISE_SEED, 1e17), (DELAY_SAMPLES, 101.0)];
    let not_whole = [(ENCODER_COUNTS, 2048.5), (DELAY_SAMPLES, 0.5), (SAMPLE_PERIOD, 0.0)];
    for (vr, bad) in outside.into_iter().chain(not_whole) {
        let env = 1110;
        let c = fmi.instantiate_cs(ID, env);
        let name = VARIABLES[vr as usize].name;
        unsafe {
            assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!((fmi.enter_initialization_mode)(c), OK);
            if outside.contains(&(vr, bad)) {
                assert_eq!(fmi.set(c, vr, bad), DISCARD, "{name} = {bad}");
                assert_eq!(fmi.reals(c, &VARIABLES[vr as usize..=vr as usize])[0], VARIABLES[vr as usize].start.unwrap().to_bits(), "{name} was set");
                assert_eq!((fmi.exit_initialization_mode)(c), OK);
            } else {
                assert_eq!(fmi.set(c, vr, bad), OK);
                assert_eq!((fmi.exit_initialization_mode)(c), ERROR, "{name} = {bad}");
            }
            (fmi.free_instance)(c);
        }
        let last = messages(env).into_iter().rfind(|m| m.0 != 0).unwrap();
        assert!(last.2.contains(name), "{last:?}");
    }
}

/// plant → AeroDAQ → controller → AeroDAQ → plant with the DAQ's defaults is the 2-FMU loop, to
/// the bit, over the paper's 50 s (l = 1): every value of plant and controller, every step.
#[test]
fn the_three_fmu_loop_with_defaults_is_the_two_fmu_loop() {
    use aero_models::controller;
    let fmi = Fmi::load();
    let h = 1e-3;
    let steps = (loop_seconds() / h) as usize;
    let mut two = Loop::new(&fmi, 1111, 1.0);
    let three = Loop::new(&fmi, 1112, 1.0);
    let daq = daq_cs(&fmi, 1112, &[], false);
    let (mut x, mut m, mut q, mut u) = ([0.0; 4], [0.0; 4], [0.0; 2], [0.0; 2]);
    let mut t = 0.0;
    let mut largest_pitch: f64 = 0.0;
    for k in 0..steps {
        unsafe {
            assert_eq!((fmi.get_real)(three.plant, PLANT_OUT.as_ptr(), 4, x.as_mut_ptr()), OK);
            assert_eq!((fmi.set_real)(daq, TRUE.as_ptr(), 4, x.as_ptr()), OK);
            assert_eq!((fmi.get_real)(daq, MEAS.as_ptr(), 4, m.as_mut_ptr()), OK);
            assert_eq!((fmi.set_real)(three.ctrl, CTRL_IN.as_ptr(), 4, m.as_ptr()), OK);
            assert_eq!((fmi.get_real)(three.ctrl, CTRL_U.as_ptr(), 2, q.as_mut_ptr()), OK);
            assert_eq!((fmi.set_real)(daq, U_CMD.as_ptr(), 2, q.as_ptr()), OK);
            assert_eq!((fmi.get_real)(daq, U.as_ptr(), 2, u.as_mut_ptr()), OK);
            assert_eq!((fmi.set_real)(three.plant, PLANT_U.as_ptr(), 2, u.as_ptr()), OK);
            assert_eq!((fmi.do_step)(three.ctrl, t, h, 1), OK);
            assert_eq!((fmi.do_step)(daq, t, h, 1), OK);
            assert_eq!((fmi.do_step)(three.plant, t, h, 1), OK);
        }
        largest_pitch = largest_pitch.max(x[0].abs());
        two.step(h);
        t += h;
        assert_eq!(two.t.to_bits(), t.to_bits());
        if k % 1000 == 999 || k + 1 == steps {
            assert_eq!(three.snapshot(), two.snapshot(), "the loops differ by t = {t}");
        }
    }
    // The loop really ran: the pitch follows the 40° reference (it reaches it at t = 5 s).
    assert!(largest_pitch > 0.6 || steps < 6000, "largest pitch {largest_pitch}");
    assert!(fmi.get(three.ctrl, controller::U_TOTAL) > 0.0);
    unsafe { (fmi.free_instance)(daq) };
    two.free();
    three.free();
}

const ALL_ON: [(u32, f64); 8] = [
    (SAMPLE_PERIOD, H),
    (NOISE_ANGLE_STD, 2e-3),
    (NOISE_RATE_STD, 0.02),
    (NOISE_SEED, 99.0),
    (ENCODER_COUNTS, 2048.0),
    (YAW_ENCODER_COUNTS, 4096.0),
    (RATE_FILTER_CUTOFF, 30.0),
    (DELAY_SAMPLES, 4.0),
];

fn truth(k: usize) -> [f64; 4] {
    let t = k as f64 * H;
    [0.7 * (3.0 * t).sin(), -0.4 * t, 2.1 * (3.0 * t).cos(), -0.4]
}

const SAMPLES: usize = 400;

/// Plain Co-Simulation, every effect on: the reference sequence of measurements.
fn co_simulation_samples(fmi: &Fmi) -> Vec<[f64; 4]> {
    let c = daq_cs(fmi, 1113, &ALL_ON, false);
    let out = (0..SAMPLES).map(|k| sample(fmi, c, k, truth(k))).collect();
    unsafe { (fmi.free_instance)(c) };
    out
}

/// FMI 2.0 Model Exchange: the DAQ schedules its samples as time events every sample_period,
/// samples at each (and at initialization), and holds the measurements between them while the
/// voltage path follows its input at once.
#[test]
fn model_exchange_samples_at_its_time_events_as_co_simulation_does() {
    let fmi = Fmi::load();
    let me: &fmi2::Functions = &fmi;
    let reference = co_simulation_samples(&fmi);
    let env = 1114;
    let c = fmi.instantiate_me(ID, env);
    let mut got = Vec::new();
    let read = |c| {
        let mut y = [0.0; 4];
        unsafe { assert_eq!((fmi.get_real)(c, MEAS.as_ptr(), 4, y.as_mut_ptr()), OK) };
        y
    };
    unsafe {
        assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((fmi.enter_initialization_mode)(c), OK);
        for (vr, x) in ALL_ON {
            assert_eq!(fmi.set(c, vr, x), OK);
        }
        assert_eq!((fmi.set_real)(c, TRUE.as_ptr(), 4, truth(0).as_ptr()), OK);
        assert_eq!((fmi.exit_initialization_mode)(c), OK);
        got.push(read(c));
        let mut info = EventInfo::default();
        assert_eq!((me.new_discrete_states)(c, &mut info), OK);
        for k in 1..SAMPLES {
            assert_eq!(info.next_event_time_defined, 1);
            assert_eq!(info.next_event_time, k as f64 * H, "the next sample time");
            assert_eq!((me.enter_continuous_time_mode)(c), OK);
            // Between samples the measurements hold, whatever the inputs do; u follows u_cmd.
            let held = read(c);
            assert_eq!((me.set_time)(c, (k as f64 - 0.5) * H), OK);
            assert_eq!((fmi.set_real)(c, TRUE.as_ptr(), 4, [5.0; 4].as_ptr()), OK);
            assert_eq!((fmi.set_real)(c, U_CMD.as_ptr(), 2, [k as f64, -(k as f64)].as_ptr()), OK);
            assert_eq!(read(c), held, "held between samples");
            assert_eq!(fmi.get(c, U[1]), -(k as f64));
            assert_eq!((me.set_time)(c, k as f64 * H), OK);
            assert_eq!((me.enter_event_mode)(c), OK);
            assert_eq!((fmi.set_real)(c, TRUE.as_ptr(), 4, truth(k).as_ptr()), OK);
            info = EventInfo::default();
            assert_eq!((me.new_discrete_states)(c, &mut info), OK);
            assert_eq!(info.new_discrete_states_needed, 0);
            got.push(read(c));
        }
        (fmi.free_instance)(c);
    }
    assert_eq!(got, reference);
}

/// FMI 3.0: Model Exchange and Co-Simulation with Event Mode take the same samples as plain
/// FMI 2.0 Co-Simulation, whether the importer activates the clock `sample` at each tick or
/// knows nothing of clocks and comes for the time events (nextEventTime) alone; plain FMI 3.0
/// Co-Simulation too.
#[test]
fn the_fmi3_clock_takes_the_same_samples() {
    let (fmi, fmi3) = (Fmi::load(), Fmi3::load());
    let reference = co_simulation_samples(&fmi);
    let clock = SAMPLE_CLOCK;
    let enter_step_mode: unsafe extern "C" fn(Component) -> c_int = unsafe { fmi3.lib.get("fmi3EnterStepMode") };
    let read = |c| {
        let mut y = [0.0; 4];
        unsafe { assert_eq!((fmi3.get_float64)(c, MEAS.as_ptr(), 4, y.as_mut_ptr(), 4), OK) };
        y
    };
    for (me, events, activate) in [(true, false, true), (true, false, false), (false, true, true), (false, true, false), (false, false, false)] {
        let env = 1115;
        let c = if me { fmi3.instantiate_me(ID, env) } else { fmi3.instantiate_cs_with(ID, env, events) };
        assert!(!c.is_null());
        let mut got = Vec::new();
        unsafe {
            assert_eq!((fmi3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0), OK);
            for (vr, x) in ALL_ON {
                assert_eq!(fmi3.set(c, vr, x), OK);
            }
            assert_eq!((fmi3.set_float64)(c, TRUE.as_ptr(), 4, truth(0).as_ptr(), 4), OK);
            assert_eq!((fmi3.exit_initialization_mode)(c), OK);
            if me || events {
                // Event Mode: the interval is sample_period.
                let (mut interval, mut qualifier) = (0.0, 0);
                assert_eq!((fmi3.get_interval_decimal)(c, &clock, 1, &mut interval, &mut qualifier), OK, "ME {me}: {:?}", messages(env));
                assert_eq!(interval, H);
            }
            for k in 0..SAMPLES {
                let t = k as f64 * H;
                if !me && !events {
                    assert_eq!((fmi3.set_float64)(c, TRUE.as_ptr(), 4, truth(k).as_ptr(), 4), OK);
                    got.push(read(c));
                    assert_eq!(fmi3.step(c, t, H).0, OK);
                    continue;
                }
                if k > 0 {
                    if me {
                        assert_eq!((fmi3.set_time)(c, t), OK);
                    }
                    assert_eq!((fmi3.enter_event_mode)(c), OK);
                }
                assert_eq!((fmi3.set_float64)(c, TRUE.as_ptr(), 4, truth(k).as_ptr(), 4), OK);
                if activate {
                    assert_eq!((fmi3.set_clock)(c, &clock, 1, &true), OK, "{:?}", messages(env));
                }
                let next = (k as f64 + 1.0) * H;
                assert_eq!(fmi3.update(c), (OK, Some(next)), "the next tick as a time event, ME {me}, clock {activate}: {:?}", messages(env));
                got.push(read(c));
                if me {
                    assert_eq!((fmi3.enter_continuous_time_mode)(c), OK);
                } else {
                    assert_eq!(enter_step_mode(c), OK);
                    assert_eq!(fmi3.step_events(c, t, H), (OK, true, t + H), "the step ends at the tick");
                }
            }
            (fmi3.free_instance)(c);
        }
        assert_eq!(got, reference, "ME {me}, event mode {events}, clock activated {activate}");
    }
}
