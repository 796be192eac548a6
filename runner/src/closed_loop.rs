//! The main job's closed loop on the two FMUs: what experiment/cosim.py `run_closed_loop` does
//! when experiment/run.py drives it, call for call, so that the results are the same bits.
//!
//! At each t_k = k·h (k·h, not a running sum, as the master computes it): read x(t_k) from the
//! plant, set it on the controller, read q(u(t_k)) (direct feedthrough, so it already belongs
//! to those inputs) and, at a recorded point, the recorded values, set q(u) on the plant, then
//! fmi2DoStep(t_k, h) on the controller and then on the plant. Value references are looked up
//! once, when loading; the loop allocates nothing and formats nothing.

use crate::Error;
use crate::fmu::{Fmu, Instance, ModelDescription, Type, Value, Variable};
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

pub const PLANT_FILE: &str = "Helicopter2DOF.fmu";
pub const CONTROLLER_FILE: &str = "QuantizedAdaptiveController.fmu";
/// The optional data-acquisition FMU between plant and controller, used with
/// [`Options::daq`].
pub const DAQ_FILE: &str = "AeroDAQ.fmu";
/// The DAQ's outputs towards the controller: the measured x (its inputs are [`STATES`]).
pub const DAQ_MEASUREMENTS: [&str; 4] = ["pitch_meas", "yaw_meas", "pitch_rate_meas", "yaw_rate_meas"];
/// The DAQ's inputs from the controller (its outputs towards the plant are [`VOLTAGES`]).
pub const DAQ_COMMANDS: [&str; 2] = ["u1_cmd", "u2_cmd"];
/// x of eq. (1): plant outputs, controller inputs.
pub const STATES: [&str; 4] = ["pitch", "yaw", "pitch_rate", "yaw_rate"];
/// q(u) of eq. (8): controller outputs, plant inputs.
pub const VOLTAGES: [&str; 2] = ["u1", "u2"];
/// The controller's quantization intervals; the main job sets both to l.
pub const INTERVALS: [&str; 2] = ["l1", "l2"];
/// What the main job records: `OUTPUTS` of experiment/run.py.
pub const OUTPUTS: [&str; 18] = [
    "pitch", "yaw", "pitch_rate", "yaw_rate", "pitch_ref", "yaw_ref", "u1", "u2", "u1_unquantized", "u2_unquantized", "z1", "z2", "z3", "z4", "z_norm", "mu", "z_track", "u_total",
];
/// The main job's sweep (experiment/run.py `--l`).
pub const LEVELS: [f64; 5] = [0.0, 0.1, 0.5, 1.0, 1.5];

/// A run's set-up; the defaults are the main job's (experiment/run.py).
#[derive(Clone, Debug)]
pub struct Options {
    pub fmu_dir: PathBuf,
    pub stop_time: f64,
    pub step: f64,
    /// Record every n-th communication point, and always the last.
    pub record_every: usize,
    /// Recorded names: a plant output, or a name only the plant has, is read from the plant,
    /// any other from the controller (the master's `recording_plan`).
    pub outputs: Vec<String>,
    /// `NAME=VALUE` start values as (NAME, VALUE text), applied before initialization, after
    /// l1 = l2 = l: see [`resolve_params`].
    pub params: Vec<(String, String)>,
    /// The 3-FMU loop: [`DAQ_FILE`] from `fmu_dir` between plant and controller (see
    /// [`ClosedLoop`]). Off: the 2-FMU main job.
    pub daq: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            fmu_dir: PathBuf::from("target/fmu"),
            stop_time: 50.0,
            step: 1e-3,
            record_every: 10,
            outputs: OUTPUTS.iter().map(|s| s.to_string()).collect(),
            params: Vec::new(),
            daq: false,
        }
    }
}

/// Recorded values, row-major: `values.len()` is a multiple of `columns.len()`.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub values: Vec<f64>,
}

impl Table {
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.values.chunks_exact(self.columns.len())
    }

    pub fn column(&self, name: &str) -> Option<impl Iterator<Item = f64> + '_> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows().map(move |r| r[i]))
    }

    /// The value at the last recorded point (e.g. the metrics (46)–(47) at t_end).
    pub fn last(&self, name: &str) -> Option<f64> {
        self.column(name)?.last()
    }

    /// The main job's CSV layout (a header line of the column names, comma-separated rows,
    /// '\n'), every value in its shortest round-tripping form (ryu), so that reading it back gives
    /// the same bits.
    pub fn write_csv(&self, out: impl Write) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
        writeln!(w, "{}", self.columns.join(","))?;
        let mut text = ryu::Buffer::new();
        for row in self.rows() {
            for (i, &x) in row.iter().enumerate() {
                if i > 0 {
                    w.write_all(b",")?;
                }
                w.write_all(text.format(x).as_bytes())?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    }
}

/// One run's results and wall times.
#[derive(Debug)]
pub struct Run {
    pub l: f64,
    pub table: Table,
    /// The communication loop alone.
    pub simulation: Duration,
    /// From fmi2Instantiate of the plant to fmi2FreeInstance of both.
    pub elapsed: Duration,
}

/// The main job's file name for a run: `closed_loop_l{l:g}.csv` (Python's `g` format).
pub fn csv_name(l: f64) -> String {
    format!("closed_loop_l{}.csv", format_g(l))
}

/// Python's `format(x, "g")`: 6 significant digits, trailing zeros dropped, exponent form
/// below 1e-4 and from 1e6.
pub fn format_g(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() { "nan".into() } else if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return if x.is_sign_negative() { "-0".into() } else { "0".into() };
    }
    // The exponent after rounding to 6 digits decides the form, as in Python.
    let sci = format!("{x:.5e}");
    let (mantissa, exponent) = sci.split_once('e').expect("LowerExp has an exponent");
    let exponent: i32 = exponent.parse().expect("LowerExp exponent is an integer");
    let trim = |s: &str| if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s.to_string() };
    if (-4..6).contains(&exponent) {
        trim(&format!("{x:.*}", (5 - exponent) as usize))
    } else {
        format!("{}e{}{:02}", trim(mantissa), if exponent < 0 { '-' } else { '+' }, exponent.abs())
    }
}

/// The number of communication steps, as the master computes and checks it (Python's round
/// is half-to-even).
pub fn n_steps(stop_time: f64, step: f64) -> Result<usize, Error> {
    let n = (stop_time / step).round_ties_even();
    let close = |a: f64, b: f64| (a - b).abs() <= (1e-9 * a.abs().max(b.abs())).max(1e-12);
    // Written so that a NaN (from a zero or non-finite step) fails it.
    if !(n >= 1.0 && n < usize::MAX as f64 && close(n * step, stop_time)) {
        return Err(Error::new(format!("stop time {stop_time} is not a positive multiple of step {step}")));
    }
    Ok(n as usize)
}

/// A start value resolved against a model description.
#[derive(Clone, Debug)]
pub struct Param {
    pub variable: Variable,
    pub value: Value,
}

/// `NAME=VALUE` split at the first '='.
pub fn parse_param(text: &str) -> Result<(String, String), Error> {
    match text.split_once('=') {
        Some((name, value)) if !name.trim().is_empty() => Ok((name.trim().to_owned(), value.to_owned())),
        _ => Err(Error::new(format!("--param {text:?}: expected NAME=VALUE"))),
    }
}

/// Resolves each (NAME, VALUE) for the models, in order: `Model.NAME` (Model a modelName) sets
/// the variable in that model, a plain NAME in every model that has a variable of that name.
/// Returns one list per model. An unknown name is an error listing close matches; so is a
/// variable the standard does not allow to be set before initialization, or a value that is
/// not of the variable's type.
pub fn resolve_params(models: &[&ModelDescription], params: &[(String, String)]) -> Result<Vec<Vec<Param>>, Error> {
    let mut resolved = vec![Vec::new(); models.len()];
    for (name, text) in params {
        let qualified = models.iter().position(|m| name.strip_prefix(m.model_name.as_str()).is_some_and(|r| r.starts_with('.')));
        let (targets, var): (Vec<usize>, &str) = match qualified {
            Some(i) => (vec![i], &name[models[i].model_name.len() + 1..]),
            None => ((0..models.len()).collect(), name.as_str()),
        };
        let found: Vec<usize> = targets.into_iter().filter(|&i| models[i].variable(var).is_some()).collect();
        if found.is_empty() {
            return Err(Error::new(format!("--param {name}: no such variable{}", close_matches(models, name))));
        }
        let several = found.len() > 1;
        for i in found {
            let v = models[i].variable(var).expect("filtered on it");
            if !v.settable_before_initialization() {
                return Err(Error::new(format!(
                    "--param {name}: {}.{} cannot be set before initialization (causality {}, variability {}, initial {}){}",
                    models[i].model_name,
                    v.name,
                    v.causality,
                    v.variability,
                    v.initial.as_deref().unwrap_or("not given"),
                    if several { "; qualify the name (Model.NAME) to set it in one model only" } else { "" }
                )));
            }
            let value = Value::parse(v, text).map_err(|e| Error::new(format!("--param {name}: {}.{e}", models[i].model_name)))?;
            resolved[i].push(Param { variable: v.clone(), value });
        }
    }
    Ok(resolved)
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diagonal + usize::from(ca != cb)).min(row[j] + 1).min(row[j + 1] + 1);
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// "; close matches: …" among the settable variables of all models, compared by the part
/// after "Model." if there is one (so a name qualified with the wrong model still finds its
/// variable), or the whole list when nothing is close. A prefix of a candidate counts as
/// close too, so that "gama1" finds gamma1_1.
fn close_matches(models: &[&ModelDescription], name: &str) -> String {
    let needle = name.split_once('.').map_or(name, |(_, v)| v).to_lowercase();
    let limit = (needle.chars().count() / 3).max(1);
    let mut scored: Vec<(usize, usize, String)> = Vec::new();
    for m in models {
        for v in m.variables.iter().filter(|v| v.settable_before_initialization()) {
            let candidate = v.name.to_lowercase();
            let full = levenshtein(&needle, &candidate);
            let prefix = candidate.char_indices().map(|(i, _)| i).skip(1).chain([candidate.len()]).map(|i| levenshtein(&needle, &candidate[..i])).min().unwrap_or(full);
            if prefix <= limit || (needle.len() >= 3 && candidate.contains(&needle)) {
                scored.push((prefix, full, format!("{}.{}", m.model_name, v.name)));
            }
        }
    }
    scored.sort();
    if scored.is_empty() {
        let all: Vec<String> = models
            .iter()
            .map(|m| format!("{}: {}", m.model_name, m.variables.iter().filter(|v| v.settable_before_initialization()).map(|v| v.name.as_str()).collect::<Vec<_>>().join(", ")))
            .collect();
        return format!(" and none close; settable variables are\n  {}", all.join("\n  "));
    }
    let names: Vec<String> = scored.into_iter().take(8).map(|(_, _, s)| s).collect();
    format!("; close matches: {}", names.join(", "))
}

pub(crate) fn real_refs(model: &ModelDescription, names: &[&str]) -> Result<Vec<u32>, Error> {
    names
        .iter()
        .map(|n| {
            let v = model.require(n)?;
            if v.kind != Type::Real {
                return Err(Error::new(format!("{}.{n} is a {:?}, the loop exchanges and records Reals only", model.model_name, v.kind)));
            }
            Ok(v.value_reference)
        })
        .collect()
}

/// The DAQ FMU of the 3-FMU loop with its value references: x in ([`STATES`]), measured x out
/// ([`DAQ_MEASUREMENTS`]), u commands in ([`DAQ_COMMANDS`]), applied u out ([`VOLTAGES`]).
pub struct Daq {
    pub fmu: Fmu,
    pub(crate) params: Vec<Param>,
    pub(crate) x_in: Vec<u32>,
    pub(crate) x_out: Vec<u32>,
    pub(crate) u_in: Vec<u32>,
    pub(crate) u_out: Vec<u32>,
}

/// Both FMUs loaded (three with the DAQ), parameters resolved and value references looked up:
/// ready to run any l.
///
/// With the DAQ the exchange at each t_k is: plant.get(x) → daq.set(x) → daq.get(x_meas) →
/// controller.set(x = x_meas) → controller.get(u) → daq.set(u_cmd = u) → daq.get(u) →
/// plant.set(u); then fmi2DoStep on the controller, the DAQ and the plant.
pub struct ClosedLoop {
    pub plant: Fmu,
    pub controller: Fmu,
    pub daq: Option<Daq>,
    pub(crate) step: f64,
    pub(crate) n: usize,
    record_every: usize,
    pub(crate) plant_params: Vec<Param>,
    pub(crate) controller_params: Vec<Param>,
    pub(crate) intervals: [Variable; 2],
    columns: Vec<String>,
    pub(crate) x_out: Vec<u32>,
    pub(crate) x_in: Vec<u32>,
    /// The voltages first (read every step), then what is recorded from the controller.
    pub(crate) u_out: Vec<u32>,
    pub(crate) u_in: Vec<u32>,
    record_plant: Vec<u32>,
    /// Position in `u_out` of each controller column.
    controller_pick: Vec<usize>,
}

impl ClosedLoop {
    pub fn load(options: &Options) -> Result<ClosedLoop, Error> {
        let mut paths = vec![options.fmu_dir.join(PLANT_FILE), options.fmu_dir.join(CONTROLLER_FILE)];
        if options.daq {
            paths.push(options.fmu_dir.join(DAQ_FILE));
        }
        let missing: Vec<String> = paths.iter().filter(|p| !p.is_file()).map(|p| p.display().to_string()).collect();
        if !missing.is_empty() {
            return Err(Error::new(format!("missing FMU(s): {} (build them with build/package.sh)", missing.join(", "))));
        }
        let n = n_steps(options.stop_time, options.step)?;
        if options.record_every == 0 {
            return Err(Error::new("record every: must be at least 1"));
        }
        let plant = Fmu::load(&paths[0])?;
        let controller = Fmu::load(&paths[1])?;
        let daq_fmu = if options.daq { Some(Fmu::load(&paths[2])?) } else { None };
        let (p, c) = (plant.description(), controller.description());

        let mut models = vec![p, c];
        models.extend(daq_fmu.as_ref().map(|d| d.description()));
        let mut params = resolve_params(&models, &options.params)?.into_iter();
        let (plant_params, controller_params) = (params.next().unwrap_or_default(), params.next().unwrap_or_default());
        let daq = match daq_fmu {
            Some(fmu) => {
                let d = fmu.description();
                let (x_in, x_out, u_in, u_out) = (real_refs(d, &STATES)?, real_refs(d, &DAQ_MEASUREMENTS)?, real_refs(d, &DAQ_COMMANDS)?, real_refs(d, &VOLTAGES)?);
                Some(Daq { params: params.next().unwrap_or_default(), x_in, x_out, u_in, u_out, fmu })
            }
            None => None,
        };
        let interval = |name: &str| -> Result<Variable, Error> {
            real_refs(c, &[name])?;
            Ok(c.require(name)?.clone())
        };
        let intervals = [interval(INTERVALS[0])?, interval(INTERVALS[1])?];

        let is_plant_output = |o: &str| p.variable(o).is_some_and(|v| v.causality == "output");
        let from_plant: Vec<&str> = options.outputs.iter().map(String::as_str).filter(|&o| is_plant_output(o) || (c.variable(o).is_none() && p.variable(o).is_some())).collect();
        let from_controller: Vec<&str> = options.outputs.iter().map(String::as_str).filter(|o| !from_plant.contains(o)).collect();
        let mut controller_read: Vec<&str> = VOLTAGES.to_vec();
        controller_read.extend(from_controller.iter().filter(|o| !VOLTAGES.contains(o)));
        let controller_pick = from_controller.iter().map(|o| controller_read.iter().position(|r| r == o).expect("every controller column is read")).collect();

        let columns = std::iter::once("time").chain(from_plant.iter().copied()).chain(from_controller.iter().copied()).map(String::from).collect();
        Ok(ClosedLoop {
            x_out: real_refs(p, &STATES)?,
            x_in: real_refs(c, &STATES)?,
            u_out: real_refs(c, &controller_read)?,
            u_in: real_refs(p, &VOLTAGES)?,
            record_plant: real_refs(p, &from_plant)?,
            controller_pick,
            columns,
            step: options.step,
            n,
            record_every: options.record_every,
            plant_params,
            controller_params,
            intervals,
            plant,
            controller,
            daq,
        })
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    pub(crate) fn initialize<'f>(fmu: &'f Fmu, instance_name: &str, start: &[(&Variable, Value)], params: &[Param]) -> Result<Instance<'f>, Error> {
        let mut instance = fmu.instantiate(instance_name)?;
        instance.setup_experiment(0.0)?;
        for (variable, value) in start {
            instance.set(variable, value)?;
        }
        for p in params {
            instance.set(&p.variable, &p.value)?;
        }
        instance.enter_initialization_mode()?;
        instance.exit_initialization_mode()?;
        Ok(instance)
    }

    /// The instances of one run with l1 = l2 = l, initialized: start values l1 = l2 = l on the
    /// controller, then the loaded parameters of each model, then `extra[i]` for model i
    /// (plant, controller, DAQ).
    pub(crate) fn instantiate(&self, l: f64, extra: &[Vec<Param>]) -> Result<Loop<'_>, Error> {
        let with = |base: &[Param], i: usize| -> Vec<Param> { base.iter().chain(extra.get(i).into_iter().flatten()).cloned().collect() };
        let plant = Self::initialize(&self.plant, "plant", &[], &with(&self.plant_params, 0))?;
        let l_start = [(&self.intervals[0], Value::Real(l)), (&self.intervals[1], Value::Real(l))];
        let controller = Self::initialize(&self.controller, "controller", &l_start, &with(&self.controller_params, 1))?;
        let daq = match &self.daq {
            Some(d) => Some((d, Self::initialize(&d.fmu, "daq", &[], &with(&d.params, 2))?, [0.0; STATES.len()], [0.0; VOLTAGES.len()])),
            None => None,
        };
        Ok(Loop { lp: self, plant, controller, daq })
    }

    /// One run with l1 = l2 = l.
    pub fn run(&self, l: f64) -> Result<Run, Error> {
        let started = Instant::now();
        let (n, h, every) = (self.n, self.step, self.record_every);
        let rows = n / every + 1 + usize::from(n % every != 0);
        let width = self.columns.len();
        let mut values = Vec::with_capacity(rows * width);
        let mut x = [0.0; STATES.len()];
        let mut c = vec![0.0; self.u_out.len()];
        let mut p = vec![0.0; self.record_plant.len()];
        let nv = VOLTAGES.len();
        let mut lp = self.instantiate(l, &[])?;
        let loop_started = Instant::now();
        let mut next_record = 0;
        for k in 0..=n {
            let t = k as f64 * h;
            lp.x_to_controller(&mut x)?;
            if k == next_record {
                lp.controller.get_real(&self.u_out, &mut c)?;
                if !p.is_empty() {
                    lp.plant.get_real(&self.record_plant, &mut p)?;
                }
                values.push(t);
                values.extend_from_slice(&p);
                values.extend(self.controller_pick.iter().map(|&i| c[i]));
                next_record = if k + every <= n || k == n { k + every } else { n };
            } else {
                lp.controller.get_real(&self.u_out[..nv], &mut c[..nv])?;
            }
            lp.u_to_plant(&c[..nv])?;
            if k == n {
                break;
            }
            lp.do_step(t, h)?;
        }
        let simulation = loop_started.elapsed();
        debug_assert_eq!(values.len(), rows * width);
        lp.terminate()?;
        Ok(Run { l, table: Table { columns: self.columns.clone(), values }, simulation, elapsed: started.elapsed() })
    }
}

/// The instances of one run and the exchange between them (see [`ClosedLoop`]).
pub(crate) struct Loop<'a> {
    lp: &'a ClosedLoop,
    pub(crate) plant: Instance<'a>,
    pub(crate) controller: Instance<'a>,
    /// The DAQ with its buffers for the measured x and the applied u.
    daq: Option<(&'a Daq, Instance<'a>, [f64; STATES.len()], [f64; VOLTAGES.len()])>,
}

impl Loop<'_> {
    /// x(t_k) from the plant into `x`, and to the controller (through the DAQ if there is one).
    #[inline]
    pub(crate) fn x_to_controller(&mut self, x: &mut [f64; STATES.len()]) -> Result<(), Error> {
        self.plant.get_real(&self.lp.x_out, x)?;
        match &mut self.daq {
            Some((d, daq, x_meas, _)) => {
                daq.set_real(&d.x_in, x)?;
                daq.get_real(&d.x_out, x_meas)?;
                self.controller.set_real(&self.lp.x_in, x_meas)
            }
            None => self.controller.set_real(&self.lp.x_in, x),
        }
    }

    /// The controller's u to the plant (through the DAQ if there is one).
    #[inline]
    pub(crate) fn u_to_plant(&mut self, u: &[f64]) -> Result<(), Error> {
        match &mut self.daq {
            Some((d, daq, _, u_applied)) => {
                daq.set_real(&d.u_in, u)?;
                daq.get_real(&d.u_out, u_applied)?;
                self.plant.set_real(&self.lp.u_in, u_applied)
            }
            None => self.plant.set_real(&self.lp.u_in, u),
        }
    }

    /// fmi2DoStep(t, h) on the controller, the DAQ and the plant, in that order.
    #[inline]
    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        self.controller.do_step(t, h)?;
        if let Some((_, daq, _, _)) = &mut self.daq {
            daq.do_step(t, h)?;
        }
        self.plant.do_step(t, h)
    }

    /// The master releases the controller first, then the DAQ, then the plant.
    pub(crate) fn terminate(self) -> Result<(), Error> {
        let Loop { mut plant, mut controller, daq, .. } = self;
        controller.terminate()?;
        drop(controller);
        if let Some((_, mut daq, _, _)) = daq {
            daq.terminate()?;
        }
        plant.terminate()
    }
}

/// The main job's levels in order, duplicates dropped (as experiment/run.py does).
pub fn unique_levels(levels: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(levels.len());
    for &l in levels {
        if !out.contains(&l) {
            out.push(l);
        }
    }
    out
}

/// Loads the FMUs once and runs every l (duplicates dropped), in order.
pub fn run(options: &Options, levels: &[f64]) -> Result<Vec<Run>, Error> {
    let lp = ClosedLoop::load(options)?;
    unique_levels(levels).into_iter().map(|l| lp.run(l)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_g_is_pythons() {
        // Expected strings printed by Python 3.11's f"{x:g}".
        let cases = [
            (0.0, "0"),
            (-0.0, "-0"),
            (0.1, "0.1"),
            (1.0, "1"),
            (1.5, "1.5"),
            (1e-5, "1e-05"),
            (0.0001, "0.0001"),
            (123456.0, "123456"),
            (999999.5, "1e+06"),
            (1234567.0, "1.23457e+06"),
            (2.5e-7, "2.5e-07"),
            (0.30000000000000004, "0.3"),
            (100.0, "100"),
            (-3.25, "-3.25"),
            (1e22, "1e+22"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "nan"),
        ];
        for (x, want) in cases {
            assert_eq!(format_g(x), want, "{x:?}");
        }
        assert_eq!(csv_name(0.5), "closed_loop_l0.5.csv");
    }

    #[test]
    fn n_steps_is_the_masters() {
        assert_eq!(n_steps(50.0, 1e-3), Ok(50_000));
        assert_eq!(n_steps(0.105, 1e-3), Ok(105));
        assert!(n_steps(0.0, 1e-3).is_err());
        assert!(n_steps(1.0, 0.0).is_err());
        assert!(n_steps(1.0005, 1e-3).is_err());
    }
}
