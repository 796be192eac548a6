//! The C baselines compute what the Rust models compute, refuse what a conformant FMU must
//! refuse, and the bench runs. Behaviour only: no test here looks at a timing.

use aero_models::{controller as ctl, helicopter as heli};
use aero_fmu_bench::abi::{self, Api, Component};
use aero_fmu_bench::agreement::{self, CONTROLLER_TOLERANCE, PLANT_TOLERANCE, QUANTIZED};
use aero_fmu_bench::fmu::{CFmu, CONTROLLER, DirectFmu, Fmu, Model, PLANT, library_guid};
use std::ffi::{CStr, c_int};
use std::path::PathBuf;

const STEPS: usize = 1000;
const ERROR: c_int = 3;

/// The shared library cargo built with the rlib this test links: the dependency's own output.
fn library_path() -> PathBuf {
    let deps = std::env::current_exe().unwrap().parent().unwrap().to_path_buf();
    let p = deps.join("libaero_fmu.so");
    assert!(p.exists(), "{} is missing: cargo builds it with the aero-fmu dependency", p.display());
    p
}

fn library() -> Api {
    Api::open(&library_path()).unwrap()
}

fn c_plant() -> CFmu {
    CFmu::start((PLANT.baseline)(), PLANT.baseline_guid, &agreement::plant_init()).unwrap()
}

fn rust_plant() -> DirectFmu<aero_models::Helicopter> {
    DirectFmu::<aero_models::Helicopter>::start(&agreement::plant_init()).unwrap()
}

fn c_controller(init: &[(u32, f64)]) -> CFmu {
    CFmu::start((CONTROLLER.baseline)(), CONTROLLER.baseline_guid, init).unwrap()
}

fn rust_controller(init: &[(u32, f64)]) -> DirectFmu<aero_models::Controller> {
    DirectFmu::<aero_models::Controller>::start(init).unwrap()
}

fn read<const N: usize>(fmu: &mut impl Fmu, vrs: &[u32; N]) -> [f64; N] {
    let mut out = [0.0; N];
    assert_eq!(fmu.get_real(vrs, &mut out), abi::OK);
    out
}

#[test]
fn c_plant_follows_the_rust_plant() {
    let (mut c, mut rust) = (c_plant(), rust_plant());
    let d = agreement::plant_difference(&mut c, &mut rust, STEPS).unwrap();
    assert!(d <= PLANT_TOLERANCE, "largest difference {d:e}");
    // Not a comparison at rest: 8 + 4 sin, 6 + 3 cos V lift the pitch within the second.
    let [pitch, _, pitch_rate, _] = read(&mut c, &heli::MECHANICAL_STATES);
    assert!(pitch > 0.1 && pitch_rate > 0.1, "pitch {pitch}, rate {pitch_rate}");
}

#[test]
fn c_plant_derives_the_papers_coefficients() {
    let mut c = c_plant();
    let got = read(&mut c, &[heli::THETA1[0], heli::THETA1[1], heli::THETA1[2], heli::THETA2[0], heli::THETA2[1], heli::BETA11, heli::BETA12, heli::BETA21, heli::BETA22]);
    for (g, want) in got.iter().zip([0.322, 1.8436, 0.0007, 0.4374, 0.0014, 0.0506, 0.0506, 0.0645, 0.081]) {
        assert!((g - want).abs() <= 4.0 * f64::EPSILON * want, "{g} vs {want}");
    }
    // The derivatives read as the Rust plant's, which computes them at the same point (the C
    // baseline is the paper's plant: the derivatives of eq. (1)'s states, not the motor lags').
    let mut rust = rust_plant();
    let der = [heli::DER[0], heli::DER[1], heli::DER[2], heli::DER[3]];
    assert_eq!(read(&mut c, &der), read(&mut rust, &der));
}

#[test]
fn c_controller_follows_the_rust_controller_in_closed_loop() {
    let (mut c, mut rust, mut plant) = (c_controller(&QUANTIZED), rust_controller(&QUANTIZED), rust_plant());
    let d = agreement::controller_difference(&mut c, &mut rust, &mut plant, STEPS).unwrap();
    assert!(d <= CONTROLLER_TOLERANCE, "largest relative difference {d:e}");
    // The quantizer acted (l = 1: integer levels) and the estimates moved off their start.
    let [u1, u2] = read(&mut c, &ctl::U);
    let [v1, v2] = read(&mut c, &ctl::U_UNQUANTIZED);
    assert!(u1 == u1.round() && u2 == u2.round() && (u1 != v1 || u2 != v2), "q(u) = ({u1}, {u2}), u = ({v1}, {v2})");
    let hat = read(&mut c, &ctl::HAT);
    assert!(hat.iter().zip(ctl::HAT0_DEFAULT).any(|(h, h0)| h != &h0), "{hat:?}");
    let [z_track, u_total, mu] = read(&mut c, &[ctl::Z_TRACK, ctl::U_TOTAL, ctl::MU]);
    assert!(z_track > 0.0 && u_total > 0.0, "{z_track} {u_total}");
    assert_eq!(mu, read(&mut rust, &[ctl::MU])[0]);
    // The projected rates, computed only when read: the same in both, and renewed after new
    // inputs and after a step.
    let t = STEPS as f64 * agreement::H;
    for change in [|f: &mut dyn Fmu, _| f.set_real(CONTROLLER.inputs, &[0.3, 0.1, -0.2, 0.05]), |f: &mut dyn Fmu, t| f.do_step(t, agreement::H)] {
        assert_eq!(read(&mut c, &ctl::DER), read(&mut rust, &ctl::DER));
        assert_eq!((change(&mut c, t), change(&mut rust, t)), (abi::OK, abi::OK));
    }
    assert_eq!(read(&mut c, &ctl::DER), read(&mut rust, &ctl::DER));
}

#[test]
fn c_loop_follows_the_rust_loop() {
    let (states, readings) = agreement::loop_difference(
        (&mut c_plant(), &mut c_controller(&[])),
        (&mut rust_plant(), &mut rust_controller(&[])),
        STEPS,
    )
    .unwrap();
    assert!(states <= PLANT_TOLERANCE, "plant outputs differ by {states:e}");
    assert!(readings <= CONTROLLER_TOLERANCE, "controller readings differ by {readings:e}");
}

/// A call a conformant FMU must refuse, made on an initialized instance of `model`.
type Hostile = fn(&Api, Component, &Model) -> c_int;

fn hostile_calls() -> Vec<(&'static str, Hostile)> {
    vec![
        ("unknown value reference", |api, c, _| unsafe { (api.get_real)(c, [9999].as_ptr(), 1, [0.0].as_mut_ptr()) }),
        ("NULL value array", |api, c, m| unsafe { (api.get_real)(c, m.outputs.as_ptr(), 1, std::ptr::null_mut()) }),
        ("NULL vr array", |api, c, _| unsafe { (api.set_real)(c, std::ptr::null(), 1, [0.0].as_ptr()) }),
        ("NaN input", |api, c, m| unsafe { (api.set_real)(c, m.inputs.as_ptr(), 1, [f64::NAN].as_ptr()) }),
        ("infinite input", |api, c, m| unsafe { (api.set_real)(c, m.inputs.as_ptr(), 1, [f64::INFINITY].as_ptr()) }),
        ("an output set", |api, c, m| unsafe { (api.set_real)(c, m.outputs.as_ptr(), 1, [1.0].as_ptr()) }),
        ("a parameter set after initialization", |api, c, m| {
            let vr = if m.name == PLANT.name { heli::M } else { ctl::C[0] };
            unsafe { (api.set_real)(c, &vr, 1, [1.0].as_ptr()) }
        }),
        ("a Boolean read as Real", |api, c, m| {
            let vr = if m.name == PLANT.name { heli::PHI2_PRINTED } else { ctl::PHI2_PRINTED };
            unsafe { (api.get_real)(c, &vr, 1, [0.0].as_mut_ptr()) }
        }),
        ("communication point off the instance's time", |api, c, _| unsafe { (api.do_step)(c, 0.5, 1e-3, 1) }),
        ("zero step", |api, c, _| unsafe { (api.do_step)(c, 0.0, 0.0, 1) }),
        ("NaN step", |api, c, _| unsafe { (api.do_step)(c, 0.0, f64::NAN, 1) }),
        ("infinite communication point", |api, c, _| unsafe { (api.do_step)(c, f64::INFINITY, 1e-3, 1) }),
        ("setup after initialization", |api, c, _| unsafe { (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0) }),
        ("entering initialization twice", |api, c, _| unsafe { (api.enter_initialization_mode)(c) }),
        ("leaving initialization twice", |api, c, _| unsafe { (api.exit_initialization_mode)(c) }),
        ("NULL component", |api, _, m| unsafe { (api.get_real)(std::ptr::null_mut(), m.outputs.as_ptr(), 1, [0.0].as_mut_ptr()) }),
    ]
}

fn instantiate(api: &Api, guid: &CStr, kind: c_int) -> Component {
    unsafe { (api.instantiate)(c"t".as_ptr(), kind, guid.as_ptr(), c"".as_ptr(), &abi::NO_CALLBACKS, 0, 0) }
}

/// Each hostile call on a fresh, initialized instance: the baseline and the library both
/// refuse it with fmi2Error, and the instance keeps working.
#[test]
fn baselines_refuse_what_the_library_refuses() {
    let api = library();
    for model in [&PLANT, &CONTROLLER] {
        let init: Vec<_> = model.inputs.iter().map(|&vr| (vr, 1.0)).collect();
        for (what, call) in hostile_calls() {
            for (name, table, guid) in [("C baseline", (model.baseline)(), model.baseline_guid.to_owned()), ("library", api, library_guid(model))] {
                let mut fmu = CFmu::start(table, &guid, &init).unwrap();
                assert_eq!(call(&table, fmu.component(), model), ERROR, "{} {name}: {what}", model.name);
                let mut y = vec![0.0; model.outputs.len()];
                assert_eq!(fmu.do_step(0.0, 1e-3), abi::OK, "{} {name} after {what}", model.name);
                assert_eq!(fmu.get_real(model.outputs, &mut y), abi::OK);
            }
        }
        for (name, table, guid) in [("C baseline", (model.baseline)(), model.baseline_guid.to_owned()), ("library", api, library_guid(model))] {
            assert!(instantiate(&table, c"{not-a-guid}", abi::CO_SIMULATION).is_null(), "{name}: foreign GUID");
            let me = instantiate(&table, &guid, 0);
            if name == "C baseline" {
                assert!(me.is_null(), "the baseline provides Co-Simulation only");
            } else {
                unsafe { (table.free_instance)(me) };
            }
        }
    }
}

#[test]
fn quick_run_reports_every_implementation() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_aero-fmu-bench"))
        .args(["--quick", "--n", "300", "--m", "3000", "--runs", "1", "--cpu", "0", "--lib"])
        .arg(library_path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("pinned to core 0"), "{stdout}");
    for model in [&PLANT, &CONTROLLER] {
        for key in ["c", "so", "rust"] {
            let tag = format!("RESULT model={} impl={key} loop_ns=", model.name);
            assert!(stdout.contains(&tag), "{tag} missing:\n{stdout}");
        }
    }
    assert!(stdout.contains("| .so − direct Rust, ns |"), "{stdout}");
}
