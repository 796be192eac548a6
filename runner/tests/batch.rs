//! Batch mode (`--batch`) and the 3-FMU loop (`--daq`) on the packaged FMUs. The metrics are
//! checked against the CSV mode's full time series of the same run (every step recorded), the
//! 3-FMU loop against a stand-in AeroDAQ (tests/daq_stub: C, compiled here) that passes every
//! value through, so it must give the 2-FMU loop's bits. Only the exchange is tested here; the
//! real AeroDAQ's effects are tested with the model (tests/daq.rs).

mod common;

use aero_fmu_run::batch::{self, Batch, BatchOptions, FINAL, RunSpec};
use aero_fmu_run::closed_loop::{ClosedLoop, Options, Table};
use common::{TempDir, fmu_dir, root, runner, text};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn spec(id: &str, l: f64, params: &[(&str, &str)]) -> RunSpec {
    RunSpec { id: id.into(), l, params: params.iter().map(|(n, v)| (n.to_string(), v.to_string())).collect() }
}

fn base(stop_time: f64) -> Options {
    Options { fmu_dir: fmu_dir(), stop_time, ..Options::default() }
}

/// The CSV mode's table of one run with every step recorded and the estimates among the columns.
fn full_table(options: &Options, l: f64) -> Table {
    let mut outputs: Vec<String> = ["z_norm", "mu"].iter().chain(FINAL.iter()).map(|s| s.to_string()).collect();
    outputs.push("u1".into());
    let o = Options { record_every: 1, outputs, ..options.clone() };
    ClosedLoop::load(&o).unwrap().run(l).unwrap().table
}

/// The metrics computed from a full table, independently of batch.rs.
fn expected(table: &Table, h: f64, mu0: f64, transient: f64) -> Vec<f64> {
    let t: Vec<f64> = table.column("time").unwrap().collect();
    let z: Vec<f64> = table.column("z_norm").unwrap().collect();
    let mu: Vec<f64> = table.column("mu").unwrap().collect();
    let late: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= transient).collect();
    let zmax = late.iter().map(|&i| z[i]).fold(f64::NEG_INFINITY, f64::max);
    let ratio = late.iter().map(|&i| z[i] / (mu0 + mu[i])).fold(f64::NEG_INFINITY, f64::max);
    let outside = late.iter().filter(|&&i| z[i] > mu0 + mu[i]).count() as f64 * h;
    let mut v = vec![table.last("z_track").unwrap(), table.last("u_total").unwrap(), zmax, outside, ratio];
    v.extend(FINAL[2..].iter().map(|n| table.last(n).unwrap()));
    v
}

fn values(m: &batch::Metrics) -> Vec<f64> {
    let mut v = vec![m.z_track, m.u_total, m.z_norm_max, m.time_outside, m.ratio_max];
    v.extend_from_slice(&m.estimates);
    v
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn metrics_equal_those_of_the_full_time_series() {
    let options = base(8.0);
    let lp = ClosedLoop::load(&options).unwrap();
    // μ0 chosen so that ‖z‖ leaves μ0 + μ for part of the time at l = 1, and l = 0 (μ = 0)
    for (mu0, l, params) in [(0.0, 1.0, vec![]), (0.004, 0.0, vec![("m", "0.95"), ("Helicopter2DOF.K_pp", "0.0011")]), (1e-4, 1.5, vec![("D_Vy", "0.004")])] {
        let b = Batch::new(&lp, BatchOptions { mu0, transient: 5.0 }).unwrap();
        let m = b.run(&spec("r", l, &params)).unwrap();
        let with = Options { params: params.iter().map(|(n, v)| (n.to_string(), v.to_string())).collect(), ..options.clone() };
        let want = expected(&full_table(&with, l), 1e-3, mu0, 5.0);
        assert!(same_bits(&values(&m), &want), "l={l} mu0={mu0} {params:?}:\nbatch {:?}\nCSV   {want:?}", values(&m));
        assert!(want[4].is_finite() && want[2] > 0.0);
    }
    // l = 0 and μ0 = 0: a zero bound, every t_k from 5 to 8 s is outside (3001 points)
    let b = Batch::new(&lp, BatchOptions { mu0: 0.0, transient: 5.0 }).unwrap();
    assert_eq!(b.run(&spec("r", 0.0, &[])).unwrap().time_outside, 3001.0 * 1e-3);
    // a μ0 between the smallest and the largest ‖z‖ after 5 s: part of the time outside
    let z: Vec<f64> = full_table(&options, 1.0).rows().filter(|r| r[0] >= 5.0).map(|r| r[1]).collect();
    let (lo, hi) = (z.iter().copied().fold(f64::INFINITY, f64::min), z.iter().copied().fold(0.0, f64::max));
    let mu = full_table(&options, 1.0).last("mu").unwrap();
    let mu0 = 0.5 * (lo + hi) - mu;
    let m = Batch::new(&lp, BatchOptions { mu0, transient: 5.0 }).unwrap().run(&spec("r", 1.0, &[])).unwrap();
    let count = z.iter().filter(|&&x| x > mu0 + mu).count();
    assert!(count > 0 && count < z.len());
    assert_eq!(m.time_outside, count as f64 * 1e-3);
    // the transient option moves the window
    let early = Batch::new(&lp, BatchOptions { mu0: 0.0, transient: 0.0 }).unwrap().run(&spec("r", 1.0, &[])).unwrap();
    let late = Batch::new(&lp, BatchOptions { mu0: 0.0, transient: 5.0 }).unwrap().run(&spec("r", 1.0, &[])).unwrap();
    assert!(early.z_norm_max > late.z_norm_max);
    // ending before the transient: nothing to judge
    let short = Batch::new(&ClosedLoop::load(&base(1.0)).unwrap(), BatchOptions::default()).unwrap().run(&spec("r", 1.0, &[])).unwrap();
    assert!(short.z_norm_max.is_nan() && short.ratio_max.is_nan() && short.time_outside == 0.0);
}

/// The final z_track and u_total of a batch run over the paper's 50 s are the CSV mode's
/// (recorded every 10 steps, as the main job), so reading ‖z‖ after 5 s changes nothing.
#[test]
fn the_50_s_run_ends_where_the_csv_mode_does() {
    let options = base(50.0);
    let lp = ClosedLoop::load(&options).unwrap();
    let csv = lp.run(1.0).unwrap().table;
    let m = Batch::new(&lp, BatchOptions::default()).unwrap().run(&spec("r", 1.0, &[])).unwrap();
    assert_eq!(m.z_track.to_bits(), csv.last("z_track").unwrap().to_bits());
    assert_eq!(m.u_total.to_bits(), csv.last("u_total").unwrap().to_bits());
    // the README's l = 1 figures
    assert!((m.u_total - 6538.8).abs() < 0.05 && m.ratio_max > 0.5 && m.ratio_max < 0.65, "{m:?}");
}

fn batch_cli(args: &[&str], input: &str) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_aero-fmu-run")).args(args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let o = child.wait_with_output().unwrap();
    (o.status.code(), text(&o.stdout), text(&o.stderr))
}

fn rows(stdout: &str) -> Vec<Vec<String>> {
    let mut lines = stdout.lines();
    assert_eq!(lines.next().unwrap(), batch::header());
    lines.map(|l| l.split('\t').map(String::from).collect()).collect()
}

/// Through the command line: failed and invalid runs are results and the batch goes on; the
/// values are the library's to the bit, each run independent of the runs before it.
#[test]
fn failed_runs_are_results_and_the_batch_goes_on() {
    let fmus = fmu_dir();
    let input = "# a comment\n\nok1 1\nneg -1\nbad 1 gama1_1=2\nok2 1 m=0.9\nok1again 1\n";
    let (code, out, err) = batch_cli(&["--batch", "-", "--stop-time", "6", "--mu0", "0.001", "--fmu-dir", fmus.to_str().unwrap()], input);
    assert_eq!(code, Some(0), "{err}");
    let r = rows(&out);
    let ids: Vec<&str> = r.iter().map(|x| x[0].as_str()).collect();
    assert_eq!(ids, ["ok1", "neg", "bad", "ok2", "ok1again"]);
    let status: Vec<&str> = r.iter().map(|x| x[1].as_str()).collect();
    assert_eq!(status, ["ok", "failed", "invalid", "ok", "ok"]);
    // l1 = -1 is outside its declared range: the FMU refuses the set (fmi2Discard).
    assert!(r[1][17].contains("returned fmi2Discard") && r[1][17].contains("l1 must not be negative"), "{:?}", r[1]);
    assert!(r[2][17].contains("close matches: QuantizedAdaptiveController.gamma1_1"), "{:?}", r[2]);
    assert!(r[1][2..16].iter().all(|x| x == "NaN"));
    assert_eq!(r[0][1..16], r[4][1..16], "a run does not depend on the runs before it");
    assert_ne!(r[0][2..16], r[3][2..16]);
    assert!(err.contains("batch: 5 run(s), 2 failed"), "{err}");

    let lp = ClosedLoop::load(&Options { stop_time: 6.0, ..base(6.0) }).unwrap();
    let m = Batch::new(&lp, BatchOptions { mu0: 0.001, transient: 5.0 }).unwrap().run(&spec("ok2", 1.0, &[("m", "0.9")])).unwrap();
    let parsed: Vec<f64> = r[3][2..16].iter().map(|x| x.parse().unwrap()).collect();
    assert!(same_bits(&parsed, &values(&m)), "printed {parsed:?}, library {:?}", values(&m));

    // the batch's --param applies to every run, a run's own value wins
    let (_, out, _) = batch_cli(&["--batch", "-", "--stop-time", "6", "--mu0", "0.001", "--param", "m=0.9", "--fmu-dir", fmus.to_str().unwrap()], "a 1\nb 1 m=0.9\nc 1 m=1.07\n");
    let r2 = rows(&out);
    assert_eq!(r2[0][2..16], r[3][2..16]);
    assert_eq!(r2[1][2..16], r[3][2..16]);
    assert_eq!(r2[2][2..16], r[0][2..16], "m = 1.07 is the default");
}

#[test]
fn batch_usage_errors() {
    let fmus = fmu_dir();
    let f = fmus.to_str().unwrap();
    // The packaged directory holds AeroDAQ.fmu too: --daq without it needs one that lacks it.
    let two = std::env::temp_dir().join(format!("aero-fmu-batch-two-{}", std::process::id()));
    std::fs::create_dir_all(&two).unwrap();
    for name in ["Helicopter2DOF.fmu", "QuantizedAdaptiveController.fmu"] {
        std::fs::copy(fmus.join(name), two.join(name)).unwrap();
    }
    let t = two.to_str().unwrap();
    for (args, input, fragment) in [
        (vec!["--batch", "-", "--fmu-dir", f], "r1 1\nr2 x\n", "line 2: run r2: l \"x\" is not a number"),
        (vec!["--batch", "-", "--fmu-dir", f], "r1 1 m\n", "\"m\" is not NAME=VALUE"),
        (vec!["--batch", "-", "--l", "1", "--fmu-dir", f], "", "--l is not used with --batch"),
        (vec!["--batch", "-", "--out", "x", "--fmu-dir", f], "", "--out is not used with --batch"),
        (vec!["--mu0", "0.1", "--fmu-dir", f], "", "--mu0 is for --batch only"),
        (vec!["--batch", "/nonexistent/runs.txt", "--fmu-dir", f], "", "/nonexistent/runs.txt"),
        (vec!["--batch", "-", "--daq", "--fmu-dir", t], "", "AeroDAQ.fmu (build them"),
    ] {
        let (code, out, err) = batch_cli(&args, input);
        assert_eq!(code, Some(2), "{args:?}: {out}\n{err}");
        assert!(err.contains(fragment), "{args:?}: {fragment:?} not in {err}");
        assert!(out.is_empty(), "nothing is run: {out}");
    }
    std::fs::remove_dir_all(&two).unwrap();
}

/// A directory with the two real FMUs and the stand-in AeroDAQ.fmu built from tests/daq_stub.
fn fmus_with_daq_stub(dir: &Path) -> PathBuf {
    let stub = root().join("runner/tests/daq_stub");
    let so = dir.join("AeroDAQ.so");
    let cc = Command::new("cc").args(["-shared", "-fPIC", "-O2", "-Wall", "-Werror", "-o"]).arg(&so).arg(stub.join("daq_stub.c")).output().expect("cc (gcc) runs");
    assert!(cc.status.success(), "compiling the DAQ stub: {}", text(&cc.stderr));
    let fmus = dir.join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    for f in ["Helicopter2DOF.fmu", "QuantizedAdaptiveController.fmu"] {
        std::fs::copy(fmu_dir().join(f), fmus.join(f)).unwrap();
    }
    let mut zip = zip::ZipWriter::new(std::fs::File::create(fmus.join("AeroDAQ.fmu")).unwrap());
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    zip.start_file("modelDescription.xml", stored).unwrap();
    zip.write_all(&std::fs::read(stub.join("modelDescription.xml")).unwrap()).unwrap();
    zip.start_file("binaries/linux64/AeroDAQ.so", stored).unwrap();
    zip.write_all(&std::fs::read(&so).unwrap()).unwrap();
    zip.finish().unwrap();
    fmus
}

#[test]
fn three_fmu_loop_with_a_pass_through_daq_is_the_two_fmu_loop() {
    let dir = TempDir::new("daq");
    let fmus = fmus_with_daq_stub(&dir.0);
    let two = Options { fmu_dir: fmus.clone(), stop_time: 6.0, ..Options::default() };
    let three = Options { daq: true, ..two.clone() };
    let with = |o: &Options, params: &[(&str, &str)]| Options { params: params.iter().map(|(n, v)| (n.to_string(), v.to_string())).collect(), ..o.clone() };

    // CSV mode
    let (lp2, lp3) = (ClosedLoop::load(&two).unwrap(), ClosedLoop::load(&three).unwrap());
    let table2 = lp2.run(1.0).unwrap().table;
    assert_eq!(lp3.run(1.0).unwrap().table, table2);
    let halved = ClosedLoop::load(&with(&three, &[("AeroDAQ.gain", "0.5")])).unwrap().run(1.0).unwrap().table;
    assert_ne!(halved, table2, "the DAQ's u reaches the plant");
    let offset = ClosedLoop::load(&with(&three, &[("AeroDAQ.offset", "0.01")])).unwrap().run(1.0).unwrap().table;
    assert_ne!(offset, table2, "the DAQ's x reaches the controller");
    // the plant's columns are the plant's own x, not the measurement
    let pitch = |t: &Table| t.column("pitch").unwrap().next().unwrap();
    assert_eq!(pitch(&offset), pitch(&table2));

    // batch mode
    let opts = BatchOptions { mu0: 0.002, transient: 5.0 };
    let (b2, b3) = (Batch::new(&lp2, opts).unwrap(), Batch::new(&lp3, opts).unwrap());
    let m2 = b2.run(&spec("r", 1.0, &[("m", "0.9")])).unwrap();
    let m3 = b3.run(&spec("r", 1.0, &[("m", "0.9")])).unwrap();
    assert!(same_bits(&values(&m2), &values(&m3)), "{m2:?}\n{m3:?}");
    assert_ne!(values(&b3.run(&spec("r", 1.0, &[("m", "0.9"), ("AeroDAQ.gain", "0.9")])).unwrap()), values(&m2));
    assert_ne!(values(&b3.run(&spec("r", 1.0, &[("m", "0.9"), ("AeroDAQ.offset", "0.01")])).unwrap()), values(&m2));
    // without --daq the DAQ's names are unknown
    assert!(b2.run(&spec("r", 1.0, &[("AeroDAQ.gain", "1")])).unwrap_err().0.contains("no such variable"));

    // a DAQ that discards a step: the run is a failed result and the next run is fine
    let f = fmus.to_str().unwrap();
    let (code, out, err) = batch_cli(&["--batch", "-", "--daq", "--stop-time", "6", "--mu0", "0.002", "--fmu-dir", f], "fails 1 AeroDAQ.fail_at=2.5\nfine 1 m=0.9\n");
    assert_eq!(code, Some(0), "{err}");
    let r = rows(&out);
    assert_eq!((r[0][1].as_str(), r[1][1].as_str()), ("failed", "ok"));
    assert!(r[0][17].contains("AeroDAQ (instance \"daq\"): fmi2DoStep(t = 2.5, h = 0.001) returned fmi2Discard"), "{}", r[0][17]);
    let parsed: Vec<f64> = r[1][2..16].iter().map(|x| x.parse().unwrap()).collect();
    assert!(same_bits(&parsed, &values(&m2)));
    // and the CSV mode takes --daq as well
    let out = TempDir::new("daq-csv");
    let o = runner(&["--daq", "--stop-time", "0.1", "--l", "1", "--fmu-dir", f, "--out", out.0.to_str().unwrap(), "--param", "AeroDAQ.gain=0.5"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(out.0.join("closed_loop_l1.csv").is_file());
}

/// The packaged AeroDAQ.fmu (not the stand-in): with its defaults the 3-FMU loop is the 2-FMU
/// loop to the bit, and its saturation and encoder reach the loop.
#[test]
fn the_packaged_daq_with_defaults_is_the_two_fmu_loop() {
    let two = Options { fmu_dir: fmu_dir(), stop_time: 6.0, ..Options::default() };
    let three = Options { daq: true, ..two.clone() };
    let lp2 = ClosedLoop::load(&two).unwrap();
    let table2 = lp2.run(1.0).unwrap().table;
    let lp3 = ClosedLoop::load(&three).unwrap();
    assert_eq!(lp3.run(1.0).unwrap().table, table2);
    let b3 = Batch::new(&lp3, BatchOptions { mu0: 0.002, transient: 5.0 }).unwrap();
    let b2 = Batch::new(&lp2, BatchOptions { mu0: 0.002, transient: 5.0 }).unwrap();
    let ideal = values(&b2.run(&spec("r", 1.0, &[])).unwrap());
    assert!(same_bits(&values(&b3.run(&spec("r", 1.0, &[])).unwrap()), &ideal));
    for effect in [("AeroDAQ.voltage_limit", "2"), ("AeroDAQ.encoder_counts", "2048")] {
        assert!(!same_bits(&values(&b3.run(&spec("r", 1.0, &[effect])).unwrap()), &ideal), "{effect:?} changes nothing");
    }
}
