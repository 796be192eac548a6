//! Batch mode: the FMUs loaded once, many runs of the paper's loop read from a file or stdin,
//! and per run not a time series but the metrics a study needs.
//!
//! A run is one line `ID L [NAME=VALUE ...]` (whitespace-separated; blank lines and lines that
//! start with `#` are skipped): a run id without whitespace, the quantization interval
//! l1 = l2 = l, and start values as `--param` takes them, applied after l and after the
//! batch's own `--param`s, so a run's values win. Per run the runner reports ([`Metrics`]):
//!
//! - z_track (46) and u_total (47) of the controller at t_end;
//! - over the communication points t_k ≥ `transient` (5 s): max ‖z‖ (the controller's output
//!   `z_norm`), the time with ‖z‖ > μ0 + μ (`mu`, eq. 45, read from the controller at the same
//!   t_k; μ0 a batch option), counted as (number of such t_k) · h, and max ‖z‖/(μ0 + μ);
//! - the 9 final estimates θ̂1, θ̂2, β̂1, β̂2.
//!
//! The loop is the CSV mode's, call for call, except that what is read from the controller at
//! t_k is only u before the transient ends, u, ‖z‖ and μ from then on, and the final values at
//! t_end. A run that fails (an FMI status other than fmi2OK, an invalid start value) is a result
//! with its message, and the batch goes on.

use crate::Error;
use crate::closed_loop::{ClosedLoop, Param, STATES, VOLTAGES, real_refs, resolve_params};
use std::io::{BufRead, Write};
use std::time::{Duration, Instant};

/// The controller's outputs read at t_end, in the output's column order.
pub const FINAL: [&str; 11] = ["z_track", "u_total", "theta1_hat_1", "theta1_hat_2", "theta1_hat_3", "theta2_hat_1", "theta2_hat_2", "beta1_hat_1", "beta1_hat_2", "beta2_hat_1", "beta2_hat_2"];
/// Read at each t_k ≥ transient: the voltages (every step), then ‖z‖ and μ.
const LATE: [&str; 4] = ["u1", "u2", "z_norm", "mu"];

/// The output's columns (tab-separated, one header line).
pub const COLUMNS: [&str; 16] = [
    "id", "status", "z_track", "u_total", "z_norm_max", "time_outside", "ratio_max", "theta1_hat_1", "theta1_hat_2", "theta1_hat_3", "theta2_hat_1", "theta2_hat_2", "beta1_hat_1", "beta1_hat_2", "beta2_hat_1", "beta2_hat_2",
];
/// After [`COLUMNS`]: the loop's wall time and the message.
pub const TRAILING: [&str; 2] = ["loop_ms", "message"];

/// The batch's settings besides the loop's [`crate::Options`].
#[derive(Clone, Copy, Debug)]
pub struct BatchOptions {
    /// ‖z‖ is judged from this time on [s] (5, the end of the transient, Sec. IV-B).
    pub transient: f64,
    /// μ0 of Remark 4: the bound is μ0 + μ.
    pub mu0: f64,
}

impl Default for BatchOptions {
    fn default() -> BatchOptions {
        BatchOptions { transient: 5.0, mu0: 0.0 }
    }
}

/// One line of the batch input.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    pub id: String,
    pub l: f64,
    pub params: Vec<(String, String)>,
}

/// Parses the batch input; `Ok(None)` for a blank or comment line. A malformed line is an error
/// for the whole batch (its runs could not be told apart), unlike an invalid value.
pub fn parse_line(line: &str) -> Result<Option<RunSpec>, Error> {
    let trimmed = line.trim();
    if trimmed.is_empty() || trimmed.starts_with('#') {
        return Ok(None);
    }
    let mut fields = trimmed.split_whitespace();
    let id = fields.next().expect("not empty").to_owned();
    let l_text = fields.next().ok_or_else(|| Error::new(format!("run {id}: expected `ID L [NAME=VALUE ...]`, got no l")))?;
    let l = l_text.parse::<f64>().map_err(|_| Error::new(format!("run {id}: l {l_text:?} is not a number")))?;
    let params = fields
        .map(|f| match f.split_once('=') {
            Some((n, v)) if !n.is_empty() => Ok((n.to_owned(), v.to_owned())),
            _ => Err(Error::new(format!("run {id}: {f:?} is not NAME=VALUE"))),
        })
        .collect::<Result<_, _>>()?;
    Ok(Some(RunSpec { id, l, params }))
}

pub fn read_runs(input: impl BufRead) -> Result<Vec<RunSpec>, Error> {
    let mut runs = Vec::new();
    for (i, line) in input.lines().enumerate() {
        let line = line.map_err(|e| Error::new(format!("reading the batch: {e}")))?;
        if let Some(spec) = parse_line(&line).map_err(|e| Error::new(format!("line {}: {e}", i + 1)))? {
            runs.push(spec);
        }
    }
    Ok(runs)
}

/// One run's results.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    pub z_track: f64,
    pub u_total: f64,
    /// max ‖z‖ over t_k ≥ transient (NaN when the run ends before).
    pub z_norm_max: f64,
    /// (number of t_k ≥ transient with ‖z‖ > μ0 + μ) · h.
    pub time_outside: f64,
    /// max ‖z‖/(μ0 + μ) over t_k ≥ transient.
    pub ratio_max: f64,
    /// θ̂1,1..3, θ̂2,1..2, β̂1,1..2, β̂2,1..2 at t_end.
    pub estimates: [f64; 9],
    pub simulation: Duration,
}

/// The runner's loaded FMUs with the value references batch mode reads.
pub struct Batch<'a> {
    lp: &'a ClosedLoop,
    options: BatchOptions,
    late: Vec<u32>,
    fin: Vec<u32>,
    /// First k with k·h ≥ transient (n + 1 when none).
    first_late: usize,
}

impl<'a> Batch<'a> {
    pub fn new(lp: &'a ClosedLoop, options: BatchOptions) -> Result<Batch<'a>, Error> {
        let c = lp.controller.description();
        let first_late = (0..=lp.n).find(|&k| k as f64 * lp.step >= options.transient).unwrap_or(lp.n + 1);
        Ok(Batch { late: real_refs(c, &LATE)?, fin: real_refs(c, &FINAL)?, lp, options, first_late })
    }

    /// The start values of one run, per model (plant, controller, DAQ).
    fn resolve(&self, spec: &RunSpec) -> Result<Vec<Vec<Param>>, Error> {
        let lp = self.lp;
        let mut models = vec![lp.plant.description(), lp.controller.description()];
        models.extend(lp.daq.as_ref().map(|d| d.fmu.description()));
        resolve_params(&models, &spec.params)
    }

    /// One run: [`Metrics`], or the error that ended it.
    pub fn run(&self, spec: &RunSpec) -> Result<Metrics, Error> {
        let own = self.resolve(spec)?;
        let lp = self.lp;
        let (n, h) = (lp.n, lp.step);
        let nv = VOLTAGES.len();
        let mut x = [0.0; STATES.len()];
        let mut u = [0.0; LATE.len()];
        let (mut z_max, mut ratio_max, mut outside) = (f64::NEG_INFINITY, f64::NEG_INFINITY, 0usize);
        let u_refs = &lp.u_out[..nv];

        let mut run = lp.instantiate(spec.l, &own)?;
        let started = Instant::now();
        for k in 0..=n {
            let t = k as f64 * h;
            run.x_to_controller(&mut x)?;
            if k >= self.first_late {
                run.controller.get_real(&self.late, &mut u)?;
                let (z, bound) = (u[2], self.options.mu0 + u[3]);
                z_max = nan_max(z_max, z);
                ratio_max = nan_max(ratio_max, z / bound);
                // A NaN counts as outside.
                outside += usize::from(z > bound || z.is_nan() || bound.is_nan());
            } else {
                run.controller.get_real(u_refs, &mut u[..nv])?;
            }
            run.u_to_plant(&u[..nv])?;
            if k == n {
                break;
            }
            run.do_step(t, h)?;
        }
        let simulation = started.elapsed();
        let mut fin = [0.0; FINAL.len()];
        run.controller.get_real(&self.fin, &mut fin)?;
        run.terminate()?;
        if self.first_late > n {
            (z_max, ratio_max) = (f64::NAN, f64::NAN);
        }
        let mut estimates = [0.0; 9];
        estimates.copy_from_slice(&fin[2..]);
        Ok(Metrics { z_track: fin[0], u_total: fin[1], z_norm_max: z_max, time_outside: outside as f64 * h, ratio_max, estimates, simulation })
    }
}

/// The larger of the two, NaN if either is (f64::max would drop a NaN ‖z‖).
fn nan_max(acc: f64, x: f64) -> f64 {
    if acc.is_nan() || x.is_nan() { f64::NAN } else { acc.max(x) }
}

/// The header line of the output.
pub fn header() -> String {
    COLUMNS.iter().chain(TRAILING.iter()).copied().collect::<Vec<_>>().join("\t")
}

/// One output line: the id, `ok` and the values at full precision (shortest round-trip form),
/// or the id, `failed` (an FMI call failed) or `invalid` (a start value was refused before any
/// FMU call), NaN for every value and the message.
pub fn format_result(id: &str, result: &Result<Metrics, (bool, Error)>) -> String {
    let mut out = String::with_capacity(400);
    let mut text = ryu::Buffer::new();
    out.push_str(id);
    let nan = [f64::NAN; COLUMNS.len() - 2];
    let (status, values, loop_ms, message) = match result {
        Ok(m) => {
            let mut v = vec![m.z_track, m.u_total, m.z_norm_max, m.time_outside, m.ratio_max];
            v.extend_from_slice(&m.estimates);
            ("ok", v, m.simulation.as_secs_f64() * 1e3, String::new())
        }
        Err((invalid, e)) => (if *invalid { "invalid" } else { "failed" }, nan.to_vec(), f64::NAN, e.0.replace(['\t', '\n', '\r'], " ")),
    };
    out.push('\t');
    out.push_str(status);
    for x in values {
        out.push('\t');
        out.push_str(text.format(x));
    }
    out.push('\t');
    out.push_str(&format!("{loop_ms:.3}"));
    out.push('\t');
    out.push_str(&message);
    out
}

/// Runs every spec in order and writes the header and one line per run to `out` (flushed per
/// run). Returns (runs, failed runs).
pub fn run_all(batch: &Batch, runs: &[RunSpec], mut out: impl Write) -> std::io::Result<(usize, usize)> {
    writeln!(out, "{}", header())?;
    let mut failed = 0;
    for spec in runs {
        let result = match batch.resolve(spec) {
            Err(e) => Err((true, e)),
            Ok(_) => batch.run(spec).map_err(|e| (false, e)),
        };
        failed += usize::from(result.is_err());
        writeln!(out, "{}", format_result(&spec.id, &result))?;
        out.flush()?;
    }
    Ok((runs.len(), failed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_parse() {
        assert_eq!(parse_line("  # comment").unwrap(), None);
        assert_eq!(parse_line("").unwrap(), None);
        assert_eq!(parse_line("r7 1.5 m=0.9 Helicopter2DOF.I_p=1e-3").unwrap(), Some(RunSpec { id: "r7".into(), l: 1.5, params: vec![("m".into(), "0.9".into()), ("Helicopter2DOF.I_p".into(), "1e-3".into())] }));
        assert_eq!(parse_line("a\t0").unwrap().unwrap().params, vec![]);
        assert!(parse_line("r1").unwrap_err().0.contains("got no l"));
        assert!(parse_line("r1 x").unwrap_err().0.contains("is not a number"));
        assert!(parse_line("r1 1 m").unwrap_err().0.contains("\"m\" is not NAME=VALUE"));
        assert!(parse_line("r1 1 =3").unwrap_err().0.contains("is not NAME=VALUE"));
    }

    #[test]
    fn results_format_at_full_precision() {
        let m = Metrics { z_track: 0.1 + 0.2, u_total: 6538.8, z_norm_max: 1e-300, time_outside: 0.0, ratio_max: f64::INFINITY, estimates: [1.0; 9], simulation: Duration::from_micros(12345) };
        let line = format_result("x", &Ok(m));
        let f: Vec<&str> = line.split('\t').collect();
        assert_eq!(f.len(), COLUMNS.len() + TRAILING.len());
        assert_eq!(&f[..7], &["x", "ok", "0.30000000000000004", "6538.8", "1e-300", "0.0", "inf"]);
        assert_eq!((f[16], f[17]), ("12.345", ""));
        let line = format_result("y", &Err((false, Error::new("a\tb\nc"))));
        let f: Vec<&str> = line.split('\t').collect();
        assert_eq!((f[1], f[2], f[17]), ("failed", "NaN", "a b c"));
        assert_eq!(format_result("z", &Err((true, Error::new("e")))).split('\t').nth(1), Some("invalid"));
    }
}
