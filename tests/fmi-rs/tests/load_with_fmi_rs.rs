//! The fmi crate (rust-fmi) as an independent Rust importer of the packaged FMUs (in `FMU_DIR`,
//! default target/fmu, as for the Python tests): it parses modelDescription.xml strictly, loads
//! binaries/linux64 and calls the FMUs through its own bindings. Every status it hands back must
//! be fmi2OK: the crate maps fmi2Warning to `Ok`, so `unwrap()` alone would let one through.
//!
//! The results are compared with references that share no code with aero-fmu, so that a wrong
//! constant or equation in the FMUs cannot be matched by the same mistake on the other side:
//!
//! * the plant alone against an RK4 integration of eqs. (3)–(7) written here from the paper,
//!   with θ and β the paper's Section IV values (the plant's documented defaults reproduce them);
//! * the closed loop against tests/python/reference_loop.py, the project's reference written
//!   from the paper in plain Python (plant, control law, adaptation, quantizer, metrics), run
//!   here with python3 so that its numbers are never a stale copy.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::FmiImport;
use std::path::PathBuf;
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn import(id: &str) -> Fmi2Import {
    let dir = std::env::var_os("FMU_DIR").map(PathBuf::from).unwrap_or_else(|| repo().join("target/fmu"));
    let path = dir.join(format!("{id}.fmu"));
    assert!(path.exists(), "{} is missing: run build/package.sh first", path.display());
    let imp: Fmi2Import = fmi::import::from_path(&path).unwrap_or_else(|e| panic!("{id}: import failed: {e}"));
    assert_eq!(imp.model_description().fmi_version, "2.0");
    imp
}

fn instantiate(imp: &Fmi2Import, name: &str) -> InstanceCS {
    let inst = imp.instantiate_cs(name, false, false).unwrap_or_else(|e| panic!("{name}: fmi2Instantiate failed: {e}"));
    assert_eq!(inst.get_version(), "2.0");
    inst
}

#[track_caller]
fn ok(what: &str, r: Result<Fmi2Res, Fmi2Error>) {
    match r {
        Ok(Fmi2Res::OK) => {}
        other => panic!("{what} returned {other:?}, not fmi2OK"),
    }
}

fn vrs(imp: &Fmi2Import, names: &[&str]) -> Vec<u32> {
    let md = imp.model_description();
    names
        .iter()
        .map(|n| md.model_variable_by_name(n).unwrap_or_else(|_| panic!("{} has no variable {n}", md.model_name)).value_reference)
        .collect()
}

const STATES: [&str; 4] = ["pitch", "yaw", "pitch_rate", "yaw_rate"];
const VOLTAGES: [&str; 2] = ["u1", "u2"];

// --- the plant alone ---------------------------------------------------------------------------

/// θ1, θ2 of eq. (5) and β1,1, β1,2, β2,1, β2,2 of eqs. (6)–(7), Section IV of the paper; its
/// β̂2(0) = [−0.0645, 0.0810] is the vector [−β2,1, β2,2] of eq. (23).
const THETA1: [f64; 3] = [0.322, 1.8436, 0.0007];
const THETA2: [f64; 2] = [0.4374, 0.0014];
const BETA: [f64; 4] = [0.0506, 0.0506, 0.0645, 0.081];

/// Eqs. (3)–(4). `printed` selects the Coriolis factor of φ2 as printed in the paper (x2) instead
/// of the Euler–Lagrange x3 that the plant uses by default (docs/fmus.md, "Choices where the paper is ambiguous").
fn rhs(x: [f64; 4], u: [f64; 2], printed: bool) -> [f64; 4] {
    let (s, c) = x[0].sin_cos();
    let phi1 = [-x[2], -s, x[3] * x[3] * c * s];
    let phi2 = [-x[3], -(if printed { x[1] } else { x[2] }) * x[3] * c * s];
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a * b).sum::<f64>();
    [
        x[2],
        x[3],
        dot(&phi1, &THETA1) + BETA[0] * u[0] + BETA[1] * u[1],
        dot(&phi2, &THETA2) - BETA[2] * u[0] + BETA[3] * u[1],
    ]
}

fn rk4(mut x: [f64; 4], u: [f64; 2], h: f64, n: usize, printed: bool) -> [f64; 4] {
    let dt = h / n as f64;
    let add = |x: [f64; 4], k: [f64; 4], a: f64| std::array::from_fn(|i| x[i] + a * k[i]);
    for _ in 0..n {
        let k1 = rhs(x, u, printed);
        let k2 = rhs(add(x, k1, dt / 2.0), u, printed);
        let k3 = rhs(add(x, k2, dt / 2.0), u, printed);
        let k4 = rhs(add(x, k3, dt), u, printed);
        x = std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    x
}

/// Voltages held over each step: large enough to swing pitch by tenths of a radian and spin the
/// yaw (so that both Coriolis terms and the cross gains matter), varying so that every step
/// starts from new inputs.
fn voltages(t: f64) -> [f64; 2] {
    [10.0 + 8.0 * (0.9 * t).sin(), -6.0 + 5.0 * (1.7 * t).cos()]
}

const X0: [f64; 4] = [0.3, -0.2, 0.1, 0.05];
const PLANT_STEP: f64 = 0.01;
const PLANT_STEPS: usize = 500;
/// dt = 1e-4 s puts RK4 at round-off here (the yaw reaches 9 rad): 25, 100 and 400 substeps
/// agree within 1.2e-13 rad.
const RK4_SUBSTEPS: usize = 100;
/// The plant integrates each step with RK4 in substeps chosen for its default `solver_tolerance`
/// of 1e-10, so it promises errors of order 1e-10 rad over these 500 steps (measured with the
/// earlier Dormand–Prince integrator: 1.3e-13 derived φ2, 2.0e-13 printed φ2).
const PLANT_TOL: f64 = 1e-9;

fn plant_against_eqs_3_to_7(printed: bool) {
    let imp = import("Helicopter2DOF");
    let mut p = instantiate(&imp, "plant");
    let x_vr = vrs(&imp, &STATES);
    let u_vr = vrs(&imp, &VOLTAGES);
    let coeff_vr = vrs(&imp, &["theta1_1", "theta1_2", "theta1_3", "theta2_1", "theta2_2", "beta11", "beta12", "beta21", "beta22"]);

    ok("fmi2SetupExperiment", p.setup_experiment(None, 0.0, None));
    ok("fmi2SetReal(x(0))", p.set_real(&x_vr, &X0));
    ok("fmi2SetBoolean(phi2_printed)", p.set_boolean(&vrs(&imp, &["phi2_printed"]), &[printed as i32]));
    ok("fmi2EnterInitializationMode", p.enter_initialization_mode());
    ok("fmi2ExitInitializationMode", p.exit_initialization_mode());

    let mut coeff = [0.0; 9];
    ok("fmi2GetReal(θ, β)", p.get_real(&coeff_vr, &mut coeff));
    for (i, (got, paper)) in coeff.iter().zip(THETA1.iter().chain(&THETA2).chain(&BETA)).enumerate() {
        assert!((got - paper).abs() <= 1e-12 * paper.abs(), "coefficient {i} (θ1, θ2, β order) is {got}, the paper's {paper}");
    }

    let mut x = [0.0; 4];
    ok("fmi2GetReal(x(0))", p.get_real(&x_vr, &mut x));
    assert_eq!(x, X0, "x(0) is not the start values set");
    let (mut x_ref, mut worst, mut worst_at) = (X0, 0.0f64, 0.0);
    for k in 0..PLANT_STEPS {
        let t = k as f64 * PLANT_STEP;
        let u = voltages(t);
        ok("fmi2SetReal(u)", p.set_real(&u_vr, &u));
        ok(&format!("fmi2DoStep({t})"), p.do_step(t, PLANT_STEP, true));
        ok("fmi2GetReal(x)", p.get_real(&x_vr, &mut x));
        x_ref = rk4(x_ref, u, PLANT_STEP, RK4_SUBSTEPS, printed);
        for i in 0..4 {
            if (x[i] - x_ref[i]).abs() > worst {
                (worst, worst_at) = ((x[i] - x_ref[i]).abs(), t + PLANT_STEP);
            }
        }
    }
    eprintln!("plant (phi2_printed = {printed}) vs RK4 of eqs. (3)-(7): largest state difference {worst:.2e} at t = {worst_at} s; x(5 s) = {x:?}");
    assert!(worst <= PLANT_TOL, "plant differs from eqs. (3)-(7) by {worst:e} at t = {worst_at} s (x = {x:?}, reference {x_ref:?})");
    let end = p.last_successful_time().unwrap_or_else(|e| panic!("fmi2GetRealStatus(fmi2LastSuccessfulTime): {e:?}"));
    assert_eq!(end, (PLANT_STEPS - 1) as f64 * PLANT_STEP + PLANT_STEP);
    ok("fmi2Terminate", p.terminate());
}

#[test]
fn plant_follows_eqs_3_to_7_with_the_derived_coriolis_term() {
    plant_against_eqs_3_to_7(false);
}

#[test]
fn plant_follows_eqs_3_to_7_with_the_printed_coriolis_term() {
    plant_against_eqs_3_to_7(true);
}

// --- the closed loop -------------------------------------------------------------------------

const H: f64 = 1e-3;
const LOOP_STEPS: usize = 10_000;
const RECORD_EVERY: usize = 1000;
const L: f64 = 1.0;

/// The paper's scenario (Section IV) with l1 = l2 = L in reference_loop.py, every RECORD_EVERY-th
/// communication point as `t x1 x2 x3 x4 q(u1) q(u2) z_track u_total` (repr: exact doubles).
const REFERENCE: &str = r#"
import sys
import reference_loop as r
l, t_end, h, every = (float(a) for a in sys.argv[1:])
out = r.simulate(r.Scenario(l=(l, l)), t_end=t_end, h=h, record_every=int(every))
cols = out["columns"]
pick = [cols.index(c) for c in ("time", "pitch", "yaw", "pitch_rate", "yaw_rate", "u1", "u2", "z_track", "u_total")]
for row in out["rows"]:
    print(" ".join(repr(row[i]) for i in pick))
"#;

fn reference_rows() -> Vec<[f64; 9]> {
    let args = [L, LOOP_STEPS as f64 * H, H, RECORD_EVERY as f64].map(|a| a.to_string());
    let out = Command::new("python3")
        .arg("-c")
        .arg(REFERENCE)
        .args(&args)
        .env("PYTHONPATH", repo().join("tests/python"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 for tests/python/reference_loop.py: {e}"));
    assert!(out.status.success(), "reference_loop.py failed: {}", String::from_utf8_lossy(&out.stderr));
    let rows: Vec<[f64; 9]> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|line| {
            let v: Vec<f64> = line.split(' ').map(|a| a.parse().unwrap_or_else(|_| panic!("not a number: {a}"))).collect();
            v.try_into().unwrap_or_else(|v: Vec<f64>| panic!("{} columns in {line:?}", v.len()))
        })
        .collect();
    assert_eq!(rows.len(), LOOP_STEPS / RECORD_EVERY + 1, "reference rows");
    rows
}

/// reference_loop.py integrates the plant with RK4 at h = 1 ms and the estimates and metrics
/// with forward Euler over the held values, as the controller FMU does, so the two loops differ
/// by plant integration error only, which the plant's tolerance (above) puts at 1e-10 rad;
/// measured: 2.2e-13 rad over the 11 recorded points.
const LOOP_STATE_TOL: f64 = 1e-9;
/// z_track (46) integrates z1² + z2² with |z| ~ 2e-3 rad, so LOOP_STATE_TOL in the states is up
/// to ~1e-6 of it; u_total (47) is a sum of whole-volt squares, equal while q(u) is. Measured:
/// 1.9e-12.
const LOOP_METRIC_RTOL: f64 = 1e-6;

#[test]
fn closed_loop_matches_the_independent_reference() {
    let (plant_imp, ctrl_imp) = (import("Helicopter2DOF"), import("QuantizedAdaptiveController"));
    let mut plant = instantiate(&plant_imp, "plant");
    let mut ctrl = instantiate(&ctrl_imp, "controller");
    let (x_out, x_in) = (vrs(&plant_imp, &STATES), vrs(&ctrl_imp, &STATES));
    let (u_out, u_in) = (vrs(&ctrl_imp, &VOLTAGES), vrs(&plant_imp, &VOLTAGES));
    let metrics = vrs(&ctrl_imp, &["z_track", "u_total"]);

    for (name, i) in [("plant", &mut plant), ("controller", &mut ctrl)] {
        ok(&format!("{name}: fmi2SetupExperiment"), i.setup_experiment(None, 0.0, None));
        ok(&format!("{name}: fmi2EnterInitializationMode"), i.enter_initialization_mode());
    }
    ok("fmi2SetReal(l1, l2)", ctrl.set_real(&vrs(&ctrl_imp, &["l1", "l2"]), &[L, L]));
    ok("plant: fmi2ExitInitializationMode", plant.exit_initialization_mode());
    ok("controller: fmi2ExitInitializationMode", ctrl.exit_initialization_mode());

    // The main job's order (README): x(t_k) into the controller, q(u(t_k)) into the plant, step.
    let (mut x, mut u, mut m) = ([0.0; 4], [0.0; 2], [0.0; 2]);
    let mut rows = Vec::new();
    for k in 0..=LOOP_STEPS {
        let t = k as f64 * H;
        ok("plant: fmi2GetReal(x)", plant.get_real(&x_out, &mut x));
        ok("controller: fmi2SetReal(x)", ctrl.set_real(&x_in, &x));
        ok("controller: fmi2GetReal(q(u))", ctrl.get_real(&u_out, &mut u));
        ok("plant: fmi2SetReal(q(u))", plant.set_real(&u_in, &u));
        if k % RECORD_EVERY == 0 {
            ok("controller: fmi2GetReal(z_track, u_total)", ctrl.get_real(&metrics, &mut m));
            rows.push([t, x[0], x[1], x[2], x[3], u[0], u[1], m[0], m[1]]);
        }
        if k == LOOP_STEPS {
            break;
        }
        ok(&format!("controller: fmi2DoStep({t})"), ctrl.do_step(t, H, true));
        ok(&format!("plant: fmi2DoStep({t})"), plant.do_step(t, H, true));
    }
    ok("plant: fmi2Terminate", plant.terminate());
    ok("controller: fmi2Terminate", ctrl.terminate());

    let reference = reference_rows();
    let (mut worst_x, mut worst_m, mut q_differs) = (0.0f64, 0.0f64, Vec::new());
    for (got, want) in rows.iter().zip(&reference) {
        assert_eq!(got[0], want[0], "recorded times differ");
        for i in 1..5 {
            worst_x = worst_x.max((got[i] - want[i]).abs());
        }
        for i in 7..9 {
            worst_m = worst_m.max((got[i] - want[i]).abs() / want[i].abs().max(f64::MIN_POSITIVE));
        }
        if got[5..7] != want[5..7] {
            q_differs.push(format!("t = {} s: {:?} vs {:?}", got[0], &got[5..7], &want[5..7]));
        }
    }
    eprintln!("closed loop vs reference_loop.py (l = {L}, 10 s): largest state difference {worst_x:.2e} rad, largest relative metric difference {worst_m:.2e}, q(u) differs at {} of {} points", q_differs.len(), rows.len());
    let (got, want) = (rows.last().unwrap(), reference.last().unwrap());
    assert!(worst_x <= LOOP_STATE_TOL, "states differ by {worst_x:e}; at 10 s {:?} vs {:?}", &got[1..5], &want[1..5]);
    assert!(worst_m <= LOOP_METRIC_RTOL, "z_track/u_total differ by {worst_m:e} relative; at 10 s {:?} vs {:?}", &got[7..], &want[7..]);
    assert!(q_differs.is_empty(), "applied voltages q(u) differ (FMU vs reference): {}", q_differs.join("; "));
    // Quantized with l = 1 V: applied voltages are whole volts, and the loop is not idle.
    assert!(rows.iter().all(|r| r[5] == r[5].round() && r[6] == r[6].round()));
    assert!(got[8] > 0.0);
}
