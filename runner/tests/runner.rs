//! The runner on the packaged FMUs: the main job's CSV layout, bit identity with the fmpy
//! master, and the --param errors. Missing FMUs or venv fail the tests with the command that
//! makes them: a silent skip would pass CI without checking anything.

mod common;

use aero_fmu_run::closed_loop::{ClosedLoop, Options};
use common::{TempDir, fmu_dir, root, runner, text, venv_python};
use std::path::Path;
use std::process::Command;

/// The main job's CSV header: "time", then experiment/run.py `OUTPUTS` in the order
/// experiment/cosim.py `recording_plan` gives them (the plant's outputs first, then the rest,
/// read from the controller). Written out here, not taken from the runner, so a change on
/// either side shows.
const MAIN_JOB_COLUMNS: &str = "time,pitch,yaw,pitch_rate,yaw_rate,pitch_ref,yaw_ref,u1,u2,u1_unquantized,u2_unquantized,z1,z2,z3,z4,z_norm,mu,z_track,u_total";

fn read_csv(path: &Path) -> (String, Vec<Vec<f64>>) {
    let content = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = content.lines();
    let header = lines.next().expect("a header line").to_owned();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap_or_else(|_| panic!("{}: {x:?} is not a number", path.display()))).collect()).collect();
    (header, rows)
}

#[test]
fn csv_has_the_main_jobs_names_columns_and_recording_points() {
    let out = TempDir::new("columns");
    let fmus = fmu_dir();
    // 0.105 s: the recorded points are every 10 ms and the last one, which is off that grid.
    let o = runner(&["--stop-time", "0.105", "--l", "0", "1.5", "0", "--out", out.0.to_str().unwrap(), "--fmu-dir", fmus.to_str().unwrap()]);
    assert!(o.status.success(), "runner failed:\n{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    for l in ["0", "1.5"] {
        let (header, rows) = read_csv(&out.0.join(format!("closed_loop_l{l}.csv")));
        assert_eq!(header, MAIN_JOB_COLUMNS);
        let steps = [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 105];
        assert_eq!(rows.len(), steps.len());
        for (row, k) in rows.iter().zip(steps) {
            assert_eq!(row.len(), header.split(',').count());
            assert_eq!(row[0].to_bits(), (k as f64 * 1e-3).to_bits(), "time of step {k}");
        }
        let line = stdout.lines().find(|s| s.starts_with(&format!("l={l}:"))).unwrap_or_else(|| panic!("no line for l={l} in\n{stdout}"));
        assert!(line.contains("simulation loop") && line.contains("total"), "{line}");
    }
    assert_eq!(stdout.lines().filter(|s| s.starts_with("l=")).count(), 2, "the repeated l runs once:\n{stdout}");
    assert_eq!(std::fs::read_dir(&out.0).unwrap().count(), 2);
}

/// The main job itself, `python -m experiment.run`, with numpy.savetxt made to write 17
/// significant digits (which read back to the same double) instead of its %.10g. Only the
/// main job's command line and its writing CSVs through numpy.savetxt are relied on, so the
/// comparison holds while experiment/*.py is refactored; if the main job stops writing
/// through savetxt the script fails and says so.
const MAIN_JOB_AT_FULL_PRECISION: &str = r#"
import runpy, sys
import numpy as np
written = []
savetxt = np.savetxt
def full_precision(fname, X, *args, **kwargs):
    written.append(str(fname))
    kwargs["fmt"] = "%.17g"
    return savetxt(fname, X, *args, **kwargs)
np.savetxt = full_precision
sys.argv = ["experiment.run"] + sys.argv[1:]
try:
    runpy.run_module("experiment.run", run_name="__main__", alter_sys=True)
except SystemExit as e:
    if e.code not in (0, None):
        raise
if not any(f.endswith(".csv") for f in written):
    sys.exit("experiment.run wrote no CSV through numpy.savetxt: update MAIN_JOB_AT_FULL_PRECISION in runner/tests/runner.rs")
"#;

#[test]
fn bit_identical_with_the_fmpy_master() {
    let python = venv_python();
    let fmus = fmu_dir();
    let (py_out, rs_out) = (TempDir::new("fmpy"), TempDir::new("native"));
    let common = ["--stop-time", "2", "--l", "1", "--fmu-dir", fmus.to_str().unwrap()];

    let py = Command::new(&python).current_dir(root()).arg("-c").arg(MAIN_JOB_AT_FULL_PRECISION).args(common).args(["--out", py_out.0.to_str().unwrap()]).output().expect("python starts");
    assert!(py.status.success(), "the main job failed:\n{}\n{}", text(&py.stdout), text(&py.stderr));
    let rs = runner(&[&common[..], &["--out", rs_out.0.to_str().unwrap()]].concat());
    assert!(rs.status.success(), "runner failed:\n{}", text(&rs.stderr));

    let (py_header, py_rows) = read_csv(&py_out.0.join("closed_loop_l1.csv"));
    let (rs_header, rs_rows) = read_csv(&rs_out.0.join("closed_loop_l1.csv"));
    assert_eq!(rs_header, py_header);
    assert_eq!(rs_header, MAIN_JOB_COLUMNS);
    assert_eq!(rs_rows.len(), py_rows.len());
    assert_eq!(rs_rows.len(), 201);
    let columns: Vec<&str> = rs_header.split(',').collect();
    let mut differing = Vec::new();
    for (i, (a, b)) in rs_rows.iter().zip(&py_rows).enumerate() {
        for (j, (x, y)) in a.iter().zip(b).enumerate() {
            if x.to_bits() != y.to_bits() {
                differing.push(format!("row {i} {}: runner {x:e}, fmpy {y:e}", columns[j]));
            }
        }
    }
    assert!(differing.is_empty(), "{} values differ, first: {:?}", differing.len(), &differing[..differing.len().min(5)]);
    // The quantized run must have exercised the loop, not compared zeros.
    assert!(rs_rows.last().unwrap()[columns.iter().position(|&c| c == "u_total").unwrap()] > 100.0);
}

fn param_error(param: &str) -> String {
    let fmus = fmu_dir();
    let out = TempDir::new("param");
    let o = runner(&["--stop-time", "0.01", "--l", "1", "--out", out.0.to_str().unwrap(), "--fmu-dir", fmus.to_str().unwrap(), "--param", param]);
    assert_eq!(o.status.code(), Some(2), "--param {param} should be refused; stdout:\n{}", text(&o.stdout));
    assert!(!out.0.join("closed_loop_l1.csv").exists(), "nothing is run after a --param error");
    text(&o.stderr)
}

#[test]
fn param_errors_name_the_problem() {
    let cases: [(&str, &[&str]); 8] = [
        ("gama1_1=2", &["--param gama1_1: no such variable; close matches: QuantizedAdaptiveController.gamma1_1"]),
        ("Helicopter2DOF.l1=0.5", &["close matches: QuantizedAdaptiveController.l1"]),
        ("zzzzzz=1", &["none close; settable variables are", "Helicopter2DOF: u1, u2, pitch"]),
        ("phi2_printed=yes", &["\"yes\" is not a Boolean (true, false, 1 or 0)"]),
        ("c1=fast", &["QuantizedAdaptiveController.c1: \"fast\" is not a Real number"]),
        ("theta1_1=1", &["Helicopter2DOF.theta1_1 cannot be set before initialization (causality calculatedParameter"]),
        // the plant's input, but the controller's calculated output
        ("u1=1", &["QuantizedAdaptiveController.u1 cannot be set", "qualify the name"]),
        ("m", &["expected NAME=VALUE"]),
    ];
    for (param, expected) in cases {
        let e = param_error(param);
        for fragment in expected {
            assert!(e.contains(fragment), "--param {param}: {fragment:?} not in\n{e}");
        }
    }
}

#[test]
fn fmu_status_errors_carry_the_fmus_message() {
    let fmus = fmu_dir();
    let out = TempDir::new("status");
    let o = runner(&["--stop-time", "0.01", "--l", "-1", "--out", out.0.to_str().unwrap(), "--fmu-dir", fmus.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = text(&o.stderr);
    // l1 = -1 is outside its declared range: the FMU refuses the set (fmi2Discard).
    assert!(e.contains("QuantizedAdaptiveController (instance \"controller\"): fmi2SetReal(l1") && e.contains("returned fmi2Discard: ") && e.contains("l1 must not be negative"), "{e}");
    let missing = runner(&["--fmu-dir", out.0.to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(text(&missing.stderr).contains("(build them with build/package.sh)"), "{}", text(&missing.stderr));
}

/// Qualified and unqualified names reach the FMUs they name, through the library API.
#[test]
fn params_set_the_models_they_name() {
    let base = Options { fmu_dir: fmu_dir(), stop_time: 0.5, ..Options::default() };
    let with = |params: &[(&str, &str)]| {
        let options = Options { params: params.iter().map(|(n, v)| (n.to_string(), v.to_string())).collect(), ..base.clone() };
        ClosedLoop::load(&options).unwrap().run(1.0).unwrap().table
    };
    let default = with(&[]);
    assert_eq!(with(&[("phi2_printed", "false")]), default);
    let both = with(&[("phi2_printed", "1")]);
    let plant_only = with(&[("Helicopter2DOF.phi2_printed", "true")]);
    assert_ne!(both, default);
    assert_ne!(plant_only, both);
    assert_eq!(with(&[("QuantizedAdaptiveController.phi2_printed", "true"), ("Helicopter2DOF.phi2_printed", "true")]), both);
    // l1 = l2 = l first, then the parameters: l1 given as a parameter wins.
    let l1 = with(&[("l1", "0")]);
    assert_ne!(l1, default);
    let reference = Options { params: vec![("l2".into(), "1".into())], ..base.clone() };
    assert_eq!(ClosedLoop::load(&reference).unwrap().run(0.0).unwrap().table, l1);
    // x(0) of the plant is an initial="exact" output
    let tilted = with(&[("Helicopter2DOF.pitch", "0.1")]);
    assert_eq!(tilted.rows().next().unwrap()[1], 0.1);
}
