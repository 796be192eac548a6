//! An independent Rust importer, the `fmi` crate (rust-fmi): it parses the packaged
//! modelDescription.xml strictly (unknown attributes and elements are errors), loads the binary
//! from binaries/linux64 and runs the closed loop. Its loop must equal the same loop driven
//! through this crate's own C functions, bit for bit.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::path::PathBuf;

fn fmu(id: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu").join(format!("{id}.fmu"));
    assert!(p.exists(), "{} is missing: run build/package.sh first", p.display());
    p
}

fn vr(import: &Fmi2Import, name: &str) -> u32 {
    import.model_description().model_variable_by_name(name).unwrap().value_reference
}

const H: f64 = 1e-3;
const STEPS: usize = 10_000;

#[test]
fn both_fmus_load_and_the_closed_loop_matches_a_direct_run() {
    let plant_imp: Fmi2Import = fmi::import::from_path(fmu("Helicopter2DOF")).expect("plant FMU imports");
    let ctrl_imp: Fmi2Import = fmi::import::from_path(fmu("QuantizedAdaptiveController")).expect("controller FMU imports");
    assert_eq!(plant_imp.model_description().fmi_version, "2.0");
    assert_eq!(ctrl_imp.model_description().num_variables(), aero_fmu::models::controller::VARIABLES.len());

    let mut plant = plant_imp.instantiate_cs("plant", false, false).expect("plant instantiates");
    let mut ctrl = ctrl_imp.instantiate_cs("ctrl", false, false).expect("controller instantiates");
    assert_eq!(plant.get_version(), "2.0");

    let x_out: Vec<u32> = ["pitch", "yaw", "pitch_rate", "yaw_rate"].iter().map(|n| vr(&plant_imp, n)).collect();
    let x_in: Vec<u32> = ["pitch", "yaw", "pitch_rate", "yaw_rate"].iter().map(|n| vr(&ctrl_imp, n)).collect();
    let u_out = [vr(&ctrl_imp, "u1"), vr(&ctrl_imp, "u2")];
    let u_in = [vr(&plant_imp, "u1"), vr(&plant_imp, "u2")];
    let l = [vr(&ctrl_imp, "l1"), vr(&ctrl_imp, "l2")];
    let metrics = [vr(&ctrl_imp, "z_track"), vr(&ctrl_imp, "u_total")];

    plant.setup_experiment(None, 0.0, None).unwrap();
    ctrl.setup_experiment(None, 0.0, None).unwrap();
    plant.enter_initialization_mode().unwrap();
    ctrl.enter_initialization_mode().unwrap();
    ctrl.set_real(&l, &[1.0, 1.0]).unwrap();
    plant.exit_initialization_mode().unwrap();
    ctrl.exit_initialization_mode().unwrap();

    let (mut x, mut u) = ([0.0; 4], [0.0; 2]);
    for k in 0..STEPS {
        let t = k as f64 * H;
        plant.get_real(&x_out, &mut x).unwrap();
        ctrl.set_real(&x_in, &x).unwrap();
        ctrl.get_real(&u_out, &mut u).unwrap();
        plant.set_real(&u_in, &u).unwrap();
        plant.do_step(t, H, true).unwrap();
        ctrl.do_step(t, H, true).unwrap();
    }
    plant.get_real(&x_out, &mut x).unwrap();
    let mut m = [0.0; 2];
    ctrl.get_real(&metrics, &mut m).unwrap();
    assert_eq!(ctrl.last_successful_time().unwrap(), (STEPS - 1) as f64 * H + H);

    let (x_direct, m_direct) = direct_run();
    assert_eq!(x.map(f64::to_bits), x_direct.map(f64::to_bits), "plant states differ: {x:?} vs {x_direct:?}");
    assert_eq!(m.map(f64::to_bits), m_direct.map(f64::to_bits), "metrics differ: {m:?} vs {m_direct:?}");
    // And the loop tracks: pitch on 40° sin(2π 0.05 t) within μ-sized errors with l = 1.
    let r = 40f64.to_radians() * (2.0 * std::f64::consts::PI * 0.05 * STEPS as f64 * H).sin();
    assert!((x[0] - r).abs() < 0.01, "pitch {} vs reference {r}", x[0]);
}

/// The same loop through the crate's own exported functions, linked directly.
fn direct_run() -> ([f64; 4], [f64; 2]) {
    use aero_fmu::ffi::*;
    use aero_fmu::models::{controller, helicopter};
    let make = |info: &aero_fmu::model::ModelInfo| {
        let g = std::ffi::CString::new(aero_fmu::model_description::guid(info)).unwrap();
        let c = unsafe { fmi2Instantiate(c"d".as_ptr(), 1, g.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0) };
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        c
    };
    let (p, c) = (make(&helicopter::INFO), make(&controller::INFO));
    let x_vr = [helicopter::PITCH, helicopter::YAW, helicopter::PITCH_RATE, helicopter::YAW_RATE];
    let xi_vr = [controller::PITCH, controller::YAW, controller::PITCH_RATE, controller::YAW_RATE];
    let (mut x, mut u, mut m) = ([0.0; 4], [0.0; 2], [0.0; 2]);
    unsafe {
        assert_eq!(fmi2SetReal(c, controller::L.as_ptr(), 2, [1.0, 1.0].as_ptr()), 0);
        assert_eq!(fmi2ExitInitializationMode(p), 0);
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        for k in 0..STEPS {
            let t = k as f64 * H;
            fmi2GetReal(p, x_vr.as_ptr(), 4, x.as_mut_ptr());
            fmi2SetReal(c, xi_vr.as_ptr(), 4, x.as_ptr());
            fmi2GetReal(c, controller::U.as_ptr(), 2, u.as_mut_ptr());
            fmi2SetReal(p, [helicopter::U1, helicopter::U2].as_ptr(), 2, u.as_ptr());
            assert_eq!(fmi2DoStep(p, t, H, 1), 0);
            assert_eq!(fmi2DoStep(c, t, H, 1), 0);
        }
        fmi2GetReal(p, x_vr.as_ptr(), 4, x.as_mut_ptr());
        fmi2GetReal(c, [controller::Z_TRACK, controller::U_TOTAL].as_ptr(), 2, m.as_mut_ptr());
        fmi2FreeInstance(p);
        fmi2FreeInstance(c);
    }
    (x, m)
}
