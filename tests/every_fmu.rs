//! Conformance of every packaged FMU, known only as an importer knows it: the .fmu under
//! target/fmu (the helicopter, controller and DAQ, and each re-exported Reference FMU of
//! examples/), its modelDescription.xml and its binary. One generic code path for all of them,
//! both versions and both interfaces, so that a new model is covered by being packaged:
//! - every variable reads through the getter of its own type, with its number of values, and
//!   through no other; an unknown value reference, NULL arrays and non-finite floats are
//!   errors with a message, and the instance can still be freed;
//! - Model Exchange's directional derivatives of the state derivatives, where declared, are
//!   their central differences;
//! - an FMU state, serialized and restored after every input was changed and time moved on,
//!   continues with the same bits (Co-Simulation steps, and Model Exchange by forward Euler with
//!   its events handled);
//! - the standard's state machine (the tables of tests/common): every call in every state of
//!   each interface, on an instance brought there, and random call sequences, half of them
//!   following a lifecycle, held against a shadow of it: a call forbidden in the state fails
//!   with a message, an allowed one is not refused for its state, every call works somewhere
//!   and every state is reached.
//!
//! The model-specific suites (every call in every state with hostile arguments, random
//! sequences whose shadow also predicts times, clocks and values, the paper's loop) stay with
//! the models they know.

mod common;
use common::LOG;
use common::fmi3_states::S as S3;
use common::states::{Expect, S as S2};
use common::fmi3::record_log_message;
use fmu_import::archive::AnyFmu;
use fmu_import::summary::{Summary, SummaryVariable};
use fmu_import::{Library, fmi2, fmi3};
use std::ffi::{CString, c_char, c_int, c_void};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Environments of this file start high, apart from those of tests/common's users.
static ENV: AtomicUsize = AtomicUsize::new(1 << 40);

fn next_env() -> usize {
    ENV.fetch_add(1, Ordering::Relaxed)
}

fn logged(env: usize) -> bool {
    LOG.lock().unwrap().iter().any(|m| m.0 == env)
}

/// Every packaged .fmu of one FMI version.
/// Each library is closed when the test is done with it (no instance outlives its test).
fn packaged(version: &str) -> Vec<(PathBuf, AnyFmu, Library)> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu");
    let dirs = if version == "2.0" { [root.clone(), root.join("examples")] } else { [root.join("fmi3"), root.join("examples/fmi3")] };
    let mut out = Vec::new();
    for dir in dirs {
        let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}; run build/package.sh first", dir.display()));
        let mut paths: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|x| x == "fmu")).collect();
        paths.sort();
        for path in paths {
            let fmu = AnyFmu::open(&path, "every-fmu").unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(fmu.summary.fmi_version, version, "{}", path.display());
            let lib = Library::open(fmu.binary()).unwrap_or_else(|e| panic!("{e}"));
            out.push((path, fmu, lib));
        }
    }
    // The three models and the five examples.
    assert!(out.len() >= 8, "{} FMI {version} FMUs under {}: run build/package.sh first", out.len(), root.display());
    out
}

/// The interfaces an FMU declares: true for Model Exchange.
fn interfaces(s: &Summary) -> Vec<bool> {
    [(true, s.model_exchange), (false, s.co_simulation)].into_iter().filter(|i| i.1).map(|i| i.0).collect()
}

/// The variables whose values can be read (Clocks have no value of this kind).
fn valued(s: &Summary) -> impl Iterator<Item = &SummaryVariable> {
    s.variables.iter().filter(|v| v.ty != "Clock")
}

/// Each FMU's failures, collected so that one run reports every FMU.
#[derive(Default)]
struct Findings(Vec<String>);

impl Findings {
    fn check(&mut self, ok: bool, what: impl FnOnce() -> String) {
        if !ok {
            self.0.push(what());
        }
    }

    fn assert_none(self) {
        assert!(self.0.is_empty(), "{} findings:\n{}", self.0.len(), self.0.join("\n"));
    }
}

// ---------------------------------------------------------------------------------------------
// FMI 3.0

struct Fmu3<'a> {
    name: String,
    s: &'a Summary,
    f: fmi3::Functions,
}

impl<'a> Fmu3<'a> {
    fn instantiate(&self, me: bool, env: usize) -> fmi3::Instance {
        let name = CString::new(format!("{}_{env}", self.name)).unwrap();
        let token = CString::new(self.s.token.clone()).unwrap();
        let e = env as *mut c_void;
        let c = unsafe {
            if me {
                (self.f.instantiate_model_exchange)(name.as_ptr(), token.as_ptr(), std::ptr::null(), false, true, e, Some(record_log_message))
            } else {
                (self.f.instantiate_co_simulation)(name.as_ptr(), token.as_ptr(), std::ptr::null(), false, true, false, false, std::ptr::null(), 0, e, Some(record_log_message), None)
            }
        };
        assert!(!c.is_null(), "{}: instantiation failed", self.name);
        c
    }

    /// A new instance out of initialization mode, in Continuous-Time Mode for Model Exchange.
    fn initialized(&self, me: bool, env: usize) -> fmi3::Instance {
        let c = self.instantiate(me, env);
        unsafe {
            assert_eq!((self.f.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0), fmi3::OK, "{}", self.name);
            assert_eq!((self.f.exit_initialization_mode)(c), fmi3::OK, "{}", self.name);
            if me {
                self.settle_events(c);
                assert_eq!((self.f.enter_continuous_time_mode)(c), fmi3::OK, "{}", self.name);
            }
        }
        c
    }

    /// Model Exchange in Event Mode: update the discrete states until they settle.
    fn settle_events(&self, c: fmi3::Instance) {
        let mut flags = [false; 5];
        let mut next = 0.0;
        for _ in 0..100 {
            let [needed, terminate, nominals, values, defined] = &mut flags;
            assert_eq!(unsafe { (self.f.update_discrete_states)(c, needed, terminate, nominals, values, defined, &mut next) }, fmi3::OK, "{}", self.name);
            if !flags[0] {
                return;
            }
        }
        panic!("{}: the discrete states do not settle", self.name);
    }

    /// Read `v` through the getter of type `ty`: the status and the values as bits (Strings
    /// and Binaries as their bytes).
    fn read(&self, c: fmi3::Instance, ty: &str, vr: u32, n: usize) -> (c_int, Vec<u64>) {
        macro_rules! number {
            ($get:ident, $t:ty, $bits:expr) => {{
                let mut v = vec![<$t>::default(); n];
                let status = unsafe { (self.f.$get)(c, &vr, 1, v.as_mut_ptr(), n) };
                (status, v.into_iter().map($bits).collect())
            }};
        }
        match ty {
            "Float64" => number!(get_float64, f64, |x: f64| x.to_bits()),
            "Float32" => number!(get_float32, f32, |x: f32| x.to_bits() as u64),
            "Int8" => number!(get_int8, i8, |x: i8| x as u64),
            "UInt8" => number!(get_uint8, u8, |x: u8| x as u64),
            "Int16" => number!(get_int16, i16, |x: i16| x as u64),
            "UInt16" => number!(get_uint16, u16, |x: u16| x as u64),
            "Int32" => number!(get_int32, i32, |x: i32| x as u64),
            "UInt32" => number!(get_uint32, u32, |x: u32| x as u64),
            "Int64" => number!(get_int64, i64, |x: i64| x as u64),
            "UInt64" => number!(get_uint64, u64, |x: u64| x),
            "Boolean" => number!(get_boolean, bool, |x: bool| x as u64),
            "String" => {
                let mut p: Vec<*const c_char> = vec![std::ptr::null(); n];
                let status = unsafe { (self.f.get_string)(c, &vr, 1, p.as_mut_ptr(), n) };
                let bytes = if status == fmi3::OK { p.iter().flat_map(|&s| unsafe { std::ffi::CStr::from_ptr(s) }.to_bytes().iter().map(|&b| b as u64).chain([u64::MAX])).collect() } else { vec![] };
                (status, bytes)
            }
            "Binary" => {
                let mut p: Vec<*const u8> = vec![std::ptr::null(); n];
                let mut sizes = vec![0usize; n];
                let status = unsafe { (self.f.get_binary)(c, &vr, 1, sizes.as_mut_ptr(), p.as_mut_ptr(), n) };
                let bytes = if status == fmi3::OK { p.iter().zip(&sizes).flat_map(|(&b, &len)| unsafe { std::slice::from_raw_parts(b, len) }.iter().map(|&b| b as u64).chain([u64::MAX])).collect() } else { vec![] };
                (status, bytes)
            }
            other => panic!("{}: type {other}", self.name),
        }
    }

    /// Change every input, so that a restored state has something to undo.
    fn perturb(&self, c: fmi3::Instance) {
        for v in self.s.variables.iter().filter(|v| v.causality == "input") {
            let (vr, n) = (v.value_reference, v.elements);
            let status = unsafe {
                match v.ty.as_str() {
                    "Float64" => (self.f.set_float64)(c, &vr, 1, vec![0.25; n].as_ptr(), n),
                    "Float32" => (self.f.set_float32)(c, &vr, 1, vec![0.25; n].as_ptr(), n),
                    "Int8" => (self.f.set_int8)(c, &vr, 1, vec![3; n].as_ptr(), n),
                    "UInt8" => (self.f.set_uint8)(c, &vr, 1, vec![3; n].as_ptr(), n),
                    "Int16" => (self.f.set_int16)(c, &vr, 1, vec![3; n].as_ptr(), n),
                    "UInt16" => (self.f.set_uint16)(c, &vr, 1, vec![3; n].as_ptr(), n),
                    "Int32" => (self.f.set_int32)(c, &vr, 1, vec![3; n].as_ptr(), n),
                    "UInt32" => (self.f.set_uint32)(c, &vr, 1, vec![3; n].as_ptr(), n),
                    "Int64" => (self.f.set_int64)(c, &vr, 1, vec![-(1 << 60); n].as_ptr(), n),
                    "UInt64" => (self.f.set_uint64)(c, &vr, 1, vec![u64::MAX; n].as_ptr(), n),
                    "Boolean" => (self.f.set_boolean)(c, &vr, 1, vec![true; n].as_ptr(), n),
                    "String" => (self.f.set_string)(c, &vr, 1, [c"perturbed".as_ptr()].as_ptr(), 1),
                    "Binary" => (self.f.set_binary)(c, &vr, 1, [2usize].as_ptr(), [b"xy".as_ptr()].as_ptr(), 1),
                    _ => fmi3::OK,
                }
            };
            assert!(status == fmi3::OK || status == fmi3::WARNING, "{}: setting {}: status {status}", self.name, v.name);
        }
    }

    /// Every value of the instance.
    fn snapshot(&self, c: fmi3::Instance) -> Vec<(String, Vec<u64>)> {
        valued(self.s).map(|v| {
            let (status, bits) = self.read(c, &v.ty, v.value_reference, v.elements);
            assert_eq!(status, fmi3::OK, "{}: reading {}", self.name, v.name);
            (v.name.clone(), bits)
        }).collect()
    }

    /// Advance by `steps` of `h` from `t`: doStep, or forward Euler with events.
    fn advance(&self, c: fmi3::Instance, me: bool, t: &mut f64, steps: usize, h: f64) {
        for _ in 0..steps {
            unsafe {
                if me {
                    let n = self.s.states;
                    let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
                    assert_eq!((self.f.get_continuous_states)(c, x.as_mut_ptr(), n), fmi3::OK, "{}", self.name);
                    assert_eq!((self.f.get_continuous_state_derivatives)(c, dx.as_mut_ptr(), n), fmi3::OK, "{}", self.name);
                    *t += h;
                    assert_eq!((self.f.set_time)(c, *t), fmi3::OK, "{}", self.name);
                    let x: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
                    assert_eq!((self.f.set_continuous_states)(c, x.as_ptr(), n), fmi3::OK, "{}", self.name);
                    let (mut event, mut terminate) = (false, false);
                    assert_eq!((self.f.completed_integrator_step)(c, true, &mut event, &mut terminate), fmi3::OK, "{}", self.name);
                    if event {
                        assert_eq!((self.f.enter_event_mode)(c), fmi3::OK, "{}", self.name);
                        self.settle_events(c);
                        assert_eq!((self.f.enter_continuous_time_mode)(c), fmi3::OK, "{}", self.name);
                    }
                } else {
                    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
                    assert_eq!((self.f.do_step)(c, *t, h, false, &mut event, &mut terminate, &mut early, &mut last), fmi3::OK, "{}", self.name);
                    *t += h;
                }
            }
        }
    }
}

fn each_fmi3(mut f: impl FnMut(&Fmu3, bool)) {
    for (path, fmu, lib) in packaged("3.0") {
        let f3 = Fmu3 { name: path.file_stem().unwrap().to_string_lossy().into_owned(), s: &fmu.summary, f: fmi3::Functions::load(&lib).unwrap_or_else(|e| panic!("{e}")) };
        for me in interfaces(&fmu.summary) {
            f(&f3, me);
        }
    }
}

#[test]
fn fmi3_every_variable_reads_through_its_own_type_and_no_other() {
    let mut findings = Findings::default();
    each_fmi3(|m, me| {
        let c = m.initialized(me, next_env());
        for v in valued(m.s) {
            let (status, _) = m.read(c, &v.ty, v.value_reference, v.elements);
            findings.check(status == fmi3::OK, || format!("{} (ME {me}): {} through fmi3Get{}: status {status}", m.name, v.name, v.ty));
        }
        unsafe { (m.f.free_instance)(c) };
        // A refused call ends the simulation (FMI 3.0: only free or reset after fmi3Error),
        // so each probe has an instance of its own.
        let unknown = m.s.variables.iter().map(|v| v.value_reference + v.elements as u32).max().unwrap_or(0) + 1000;
        let mut probes: Vec<(String, String, u32, usize)> = valued(m.s)
            .map(|v| (v.name.clone(), if v.ty == "Float64" { "Int32".to_string() } else { "Float64".to_string() }, v.value_reference, v.elements))
            .collect();
        probes.push(("an unknown value reference".into(), "Float64".into(), unknown, 1));
        for (name, ty, vr, n) in probes {
            let env = next_env();
            let c = m.initialized(me, env);
            let (status, _) = m.read(c, &ty, vr, n);
            findings.check(status == fmi3::ERROR && logged(env), || format!("{} (ME {me}): {name} through fmi3Get{ty}: status {status}, logged {}", m.name, logged(env)));
            unsafe { (m.f.free_instance)(c) };
        }
        // NULL value references with n = 1, and NULL values.
        let env = next_env();
        let c = m.initialized(me, env);
        let mut x = 0.0;
        let status = unsafe { (m.f.get_float64)(c, std::ptr::null(), 1, &mut x, 1) };
        findings.check(status == fmi3::ERROR && logged(env), || format!("{} (ME {me}): NULL valueReferences: status {status}", m.name));
        unsafe { (m.f.free_instance)(c) };
    });
    findings.assert_none();
}

#[test]
fn fmi3_non_finite_floats_and_null_strings_are_refused() {
    let mut findings = Findings::default();
    each_fmi3(|m, me| {
        for v in m.s.variables.iter().filter(|v| v.causality == "input") {
            let env = next_env();
            let c = m.initialized(me, env);
            let vr = v.value_reference;
            let n = v.elements;
            let status = unsafe {
                match v.ty.as_str() {
                    "Float64" => (m.f.set_float64)(c, &vr, 1, vec![f64::NAN; n].as_ptr(), n),
                    "Float32" => (m.f.set_float32)(c, &vr, 1, vec![f32::INFINITY; n].as_ptr(), n),
                    "String" => (m.f.set_string)(c, &vr, 1, [std::ptr::null()].as_ptr(), 1),
                    "Binary" => (m.f.set_binary)(c, &vr, 1, [3usize].as_ptr(), [std::ptr::null()].as_ptr(), 1),
                    _ => {
                        (m.f.free_instance)(c);
                        continue;
                    }
                }
            };
            findings.check(status == fmi3::ERROR && logged(env), || format!("{} (ME {me}): {} set to a non-finite or NULL value: status {status}", m.name, v.name));
            unsafe { (m.f.free_instance)(c) };
        }
    });
    findings.assert_none();
}

#[test]
fn fmi3_fmu_states_restore_to_the_same_bits() {
    let mut findings = Findings::default();
    each_fmi3(|m, me| state_round_trip(m, me, &mut findings));
    findings.assert_none();
}

// ---------------------------------------------------------------------------------------------
// FMI 2.0

struct Fmu2<'a> {
    name: String,
    s: &'a Summary,
    f: fmi2::Functions,
}

impl<'a> Fmu2<'a> {
    fn instantiate(&self, me: bool, env: usize) -> fmi2::Component {
        let name = CString::new(format!("{}_{env}", self.name)).unwrap();
        let guid = CString::new(self.s.token.clone()).unwrap();
        let cb = fmi2::CallbackFunctions { logger: Some(common::record_logger()), allocate_memory: None, free_memory: None, step_finished: None, component_environment: env as *mut c_void };
        let kind = if me { fmi2::MODEL_EXCHANGE } else { fmi2::CO_SIMULATION };
        let c = unsafe { (self.f.instantiate)(name.as_ptr(), kind, guid.as_ptr(), std::ptr::null(), &cb, 0, 1) };
        assert!(!c.is_null(), "{}: instantiation failed", self.name);
        c
    }

    fn initialized(&self, me: bool, env: usize) -> fmi2::Component {
        let c = self.instantiate(me, env);
        unsafe {
            assert_eq!((self.f.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), fmi2::OK, "{}", self.name);
            assert_eq!((self.f.enter_initialization_mode)(c), fmi2::OK, "{}", self.name);
            assert_eq!((self.f.exit_initialization_mode)(c), fmi2::OK, "{}", self.name);
            if me {
                self.settle_events(c);
                assert_eq!((self.f.enter_continuous_time_mode)(c), fmi2::OK, "{}", self.name);
            }
        }
        c
    }

    fn settle_events(&self, c: fmi2::Component) {
        for _ in 0..100 {
            let mut info = fmi2::EventInfo { new_discrete_states_needed: 0, terminate_simulation: 0, nominals_of_continuous_states_changed: 0, values_of_continuous_states_changed: 0, next_event_time_defined: 0, next_event_time: 0.0 };
            assert_eq!(unsafe { (self.f.new_discrete_states)(c, &mut info) }, fmi2::OK, "{}", self.name);
            if info.new_discrete_states_needed == 0 {
                return;
            }
        }
        panic!("{}: the discrete states do not settle", self.name);
    }

    fn read(&self, c: fmi2::Component, ty: &str, vr: u32) -> (c_int, Vec<u64>) {
        unsafe {
            match ty {
                "Float64" => {
                    let mut x = 0.0;
                    ((self.f.get_real)(c, &vr, 1, &mut x), vec![x.to_bits()])
                }
                "Int32" | "Enumeration" => {
                    let mut x = 0;
                    ((self.f.get_integer)(c, &vr, 1, &mut x), vec![x as u64])
                }
                "Boolean" => {
                    let mut x = 0;
                    ((self.f.get_boolean)(c, &vr, 1, &mut x), vec![x as u64])
                }
                "String" => {
                    let mut p: *const c_char = std::ptr::null();
                    let status = (self.f.get_string)(c, &vr, 1, &mut p);
                    (status, if status == fmi2::OK { std::ffi::CStr::from_ptr(p).to_bytes().iter().map(|&b| b as u64).collect() } else { vec![] })
                }
                other => panic!("{}: type {other}", self.name),
            }
        }
    }

    fn perturb(&self, c: fmi2::Component) {
        for v in self.s.variables.iter().filter(|v| v.causality == "input") {
            let vr = v.value_reference;
            let status = unsafe {
                match v.ty.as_str() {
                    "Float64" => (self.f.set_real)(c, &vr, 1, &0.25),
                    "Int32" => (self.f.set_integer)(c, &vr, 1, &3),
                    "Boolean" => (self.f.set_boolean)(c, &vr, 1, &fmi2::TRUE),
                    "String" => (self.f.set_string)(c, &vr, 1, &c"perturbed".as_ptr()),
                    _ => fmi2::OK,
                }
            };
            assert!(status == fmi2::OK || status == fmi2::WARNING, "{}: setting {}: status {status}", self.name, v.name);
        }
    }

    fn snapshot(&self, c: fmi2::Component) -> Vec<(String, Vec<u64>)> {
        self.s.variables.iter().map(|v| {
            let (status, bits) = self.read(c, &v.ty, v.value_reference);
            assert_eq!(status, fmi2::OK, "{}: reading {}", self.name, v.name);
            (v.name.clone(), bits)
        }).collect()
    }

    fn advance(&self, c: fmi2::Component, me: bool, t: &mut f64, steps: usize, h: f64) {
        for _ in 0..steps {
            unsafe {
                if me {
                    let n = self.s.states;
                    let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
                    assert_eq!((self.f.get_continuous_states)(c, x.as_mut_ptr(), n), fmi2::OK, "{}", self.name);
                    assert_eq!((self.f.get_derivatives)(c, dx.as_mut_ptr(), n), fmi2::OK, "{}", self.name);
                    *t += h;
                    assert_eq!((self.f.set_time)(c, *t), fmi2::OK, "{}", self.name);
                    let x: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
                    assert_eq!((self.f.set_continuous_states)(c, x.as_ptr(), n), fmi2::OK, "{}", self.name);
                    let (mut event, mut terminate) = (0, 0);
                    assert_eq!((self.f.completed_integrator_step)(c, 1, &mut event, &mut terminate), fmi2::OK, "{}", self.name);
                    if event != 0 {
                        assert_eq!((self.f.enter_event_mode)(c), fmi2::OK, "{}", self.name);
                        self.settle_events(c);
                        assert_eq!((self.f.enter_continuous_time_mode)(c), fmi2::OK, "{}", self.name);
                    }
                } else {
                    assert_eq!((self.f.do_step)(c, *t, h, 1), fmi2::OK, "{}", self.name);
                    *t += h;
                }
            }
        }
    }
}

fn each_fmi2(mut f: impl FnMut(&Fmu2, bool)) {
    for (path, fmu, lib) in packaged("2.0") {
        let f2 = Fmu2 { name: path.file_stem().unwrap().to_string_lossy().into_owned(), s: &fmu.summary, f: fmi2::Functions::load(&lib).unwrap_or_else(|e| panic!("{e}")) };
        for me in interfaces(&fmu.summary) {
            f(&f2, me);
        }
    }
}

#[test]
fn fmi2_every_variable_reads_through_its_own_type_and_no_other() {
    let mut findings = Findings::default();
    each_fmi2(|m, me| {
        let env = next_env();
        let c = m.initialized(me, env);
        for v in &m.s.variables {
            let (status, _) = m.read(c, &v.ty, v.value_reference);
            findings.check(status == fmi2::OK, || format!("{} (ME {me}): {} through its getter: status {status}", m.name, v.name));
        }
        // FMI 2.0 leaves an instance usable after a refused get: one instance for every probe.
        let unknown = m.s.variables.iter().map(|v| v.value_reference).max().unwrap_or(0) + 1000;
        let mut probes: Vec<(String, &str, u32)> = m.s.variables.iter().map(|v| (v.name.clone(), if v.ty == "Float64" { "Int32" } else { "Float64" }, v.value_reference)).collect();
        probes.push(("an unknown value reference".into(), "Float64", unknown));
        for (name, ty, vr) in probes {
            LOG.lock().unwrap().retain(|e| e.0 != env);
            let (status, _) = m.read(c, ty, vr);
            findings.check(status == fmi2::ERROR && logged(env), || format!("{} (ME {me}): {name} through the {ty} getter: status {status}", m.name));
        }
        LOG.lock().unwrap().retain(|e| e.0 != env);
        let mut x = 0.0;
        let status = unsafe { (m.f.get_real)(c, std::ptr::null(), 1, &mut x) };
        findings.check(status == fmi2::ERROR && logged(env), || format!("{} (ME {me}): NULL vr: status {status}", m.name));
        for v in m.s.variables.iter().filter(|v| v.causality == "input") {
            LOG.lock().unwrap().retain(|e| e.0 != env);
            let vr = v.value_reference;
            let status = unsafe {
                match v.ty.as_str() {
                    "Float64" => (m.f.set_real)(c, &vr, 1, &f64::NAN),
                    "String" => (m.f.set_string)(c, &vr, 1, &std::ptr::null()),
                    _ => continue,
                }
            };
            findings.check(status == fmi2::ERROR && logged(env), || format!("{} (ME {me}): {} set to NaN or NULL: status {status}", m.name, v.name));
        }
        unsafe { (m.f.free_instance)(c) };
    });
    findings.assert_none();
}

#[test]
fn fmi2_fmu_states_restore_to_the_same_bits() {
    let mut findings = Findings::default();
    each_fmi2(|m, me| state_round_trip(m, me, &mut findings));
    findings.assert_none();
}

// ---------------------------------------------------------------------------------------------
// Both versions

/// What the generic tests do with an instance, in either version.
trait Importer {
    type C: Copy;
    fn name(&self) -> &str;
    fn initialized(&self, me: bool, env: usize) -> Self::C;
    fn advance(&self, c: Self::C, me: bool, t: &mut f64, steps: usize, h: f64);
    fn perturb(&self, c: Self::C);
    fn snapshot(&self, c: Self::C) -> Vec<(String, Vec<u64>)>;
    /// Get the FMU state, serialize it and free it.
    fn save(&self, c: Self::C) -> Vec<u8>;
    /// Deserialize `bytes`, set the state and free it.
    fn restore(&self, c: Self::C, bytes: &[u8]);
    fn free(&self, c: Self::C);
    fn summary(&self) -> &Summary;
    fn continuous_states(&self, c: Self::C) -> Vec<f64>;
    /// The state derivatives with the continuous states set to `x`.
    fn derivatives_at(&self, c: Self::C, x: &[f64]) -> Vec<f64>;
    /// ∂unknowns/∂known at the states `x` (a seed of 1).
    fn directional(&self, c: Self::C, x: &[f64], unknowns: &[u32], known: u32) -> Vec<f64>;
}

/// Save at t1; run on to t2 and take every value; change every input and run on; restore the
/// state saved at t1 and run to t2 again: every value must have the same bits.
fn state_round_trip<I: Importer>(m: &I, me: bool, findings: &mut Findings) {
    let c = m.initialized(me, next_env());
    let h = 0.01;
    let mut t = 0.0;
    m.advance(c, me, &mut t, 5, h);
    let bytes = m.save(c);
    let saved_t = t;
    m.advance(c, me, &mut t, 5, h);
    let first = m.snapshot(c);
    // Inputs, states and time move on; the restored state must bring back all of them.
    m.perturb(c);
    m.advance(c, me, &mut t, 3, h);
    m.restore(c, &bytes);
    t = saved_t;
    m.advance(c, me, &mut t, 5, h);
    let second = m.snapshot(c);
    for (a, b) in first.iter().zip(&second) {
        findings.check(a == b, || format!("{} (ME {me}): {} after the restored state: {:?}, before {:?}", m.name(), a.0, b.1, a.1));
    }
    m.free(c);
}

impl Importer for Fmu3<'_> {
    type C = fmi3::Instance;
    fn name(&self) -> &str {
        &self.name
    }
    fn initialized(&self, me: bool, env: usize) -> fmi3::Instance {
        Fmu3::initialized(self, me, env)
    }
    fn advance(&self, c: fmi3::Instance, me: bool, t: &mut f64, steps: usize, h: f64) {
        Fmu3::advance(self, c, me, t, steps, h)
    }
    fn perturb(&self, c: fmi3::Instance) {
        Fmu3::perturb(self, c)
    }
    fn snapshot(&self, c: fmi3::Instance) -> Vec<(String, Vec<u64>)> {
        Fmu3::snapshot(self, c)
    }
    fn save(&self, c: fmi3::Instance) -> Vec<u8> {
        let mut state: fmi3::FmuState = std::ptr::null_mut();
        unsafe {
            assert_eq!((self.f.get_fmu_state)(c, &mut state), fmi3::OK, "{}", self.name);
            let mut size = 0;
            assert_eq!((self.f.serialized_fmu_state_size)(c, state, &mut size), fmi3::OK, "{}", self.name);
            let mut bytes = vec![0u8; size];
            assert_eq!((self.f.serialize_fmu_state)(c, state, bytes.as_mut_ptr(), size), fmi3::OK, "{}", self.name);
            assert_eq!((self.f.free_fmu_state)(c, &mut state), fmi3::OK, "{}", self.name);
            bytes
        }
    }
    fn restore(&self, c: fmi3::Instance, bytes: &[u8]) {
        let mut state: fmi3::FmuState = std::ptr::null_mut();
        unsafe {
            assert_eq!((self.f.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut state), fmi3::OK, "{}", self.name);
            assert_eq!((self.f.set_fmu_state)(c, state), fmi3::OK, "{}", self.name);
            assert_eq!((self.f.free_fmu_state)(c, &mut state), fmi3::OK, "{}", self.name);
        }
    }
    fn free(&self, c: fmi3::Instance) {
        unsafe { (self.f.free_instance)(c) }
    }
    fn summary(&self) -> &Summary {
        self.s
    }
    fn continuous_states(&self, c: fmi3::Instance) -> Vec<f64> {
        let mut x = vec![0.0; self.s.states];
        assert_eq!(unsafe { (self.f.get_continuous_states)(c, x.as_mut_ptr(), x.len()) }, fmi3::OK, "{}", self.name);
        x
    }
    fn derivatives_at(&self, c: fmi3::Instance, x: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; x.len()];
        unsafe {
            assert_eq!((self.f.set_continuous_states)(c, x.as_ptr(), x.len()), fmi3::OK, "{}", self.name);
            assert_eq!((self.f.get_continuous_state_derivatives)(c, dx.as_mut_ptr(), dx.len()), fmi3::OK, "{}", self.name);
        }
        dx
    }
    fn directional(&self, c: fmi3::Instance, x: &[f64], unknowns: &[u32], known: u32) -> Vec<f64> {
        let mut column = vec![0.0; unknowns.len()];
        unsafe {
            assert_eq!((self.f.set_continuous_states)(c, x.as_ptr(), x.len()), fmi3::OK, "{}", self.name);
            let status = (self.f.get_directional_derivative)(c, unknowns.as_ptr(), unknowns.len(), &known, 1, &1.0, 1, column.as_mut_ptr(), column.len());
            assert_eq!(status, fmi3::OK, "{}", self.name);
        }
        column
    }
}

impl Importer for Fmu2<'_> {
    type C = fmi2::Component;
    fn name(&self) -> &str {
        &self.name
    }
    fn initialized(&self, me: bool, env: usize) -> fmi2::Component {
        Fmu2::initialized(self, me, env)
    }
    fn advance(&self, c: fmi2::Component, me: bool, t: &mut f64, steps: usize, h: f64) {
        Fmu2::advance(self, c, me, t, steps, h)
    }
    fn perturb(&self, c: fmi2::Component) {
        Fmu2::perturb(self, c)
    }
    fn snapshot(&self, c: fmi2::Component) -> Vec<(String, Vec<u64>)> {
        Fmu2::snapshot(self, c)
    }
    fn save(&self, c: fmi2::Component) -> Vec<u8> {
        let mut state: fmi2::FmuState = std::ptr::null_mut();
        unsafe {
            assert_eq!((self.f.get_fmu_state)(c, &mut state), fmi2::OK, "{}", self.name);
            let mut size = 0;
            assert_eq!((self.f.serialized_fmu_state_size)(c, state, &mut size), fmi2::OK, "{}", self.name);
            let mut bytes = vec![0 as fmi2::Byte; size];
            assert_eq!((self.f.serialize_fmu_state)(c, state, bytes.as_mut_ptr(), size), fmi2::OK, "{}", self.name);
            assert_eq!((self.f.free_fmu_state)(c, &mut state), fmi2::OK, "{}", self.name);
            bytes.into_iter().map(|b| b as u8).collect()
        }
    }
    fn restore(&self, c: fmi2::Component, bytes: &[u8]) {
        let mut state: fmi2::FmuState = std::ptr::null_mut();
        unsafe {
            assert_eq!((self.f.deserialize_fmu_state)(c, bytes.as_ptr() as *const fmi2::Byte, bytes.len(), &mut state), fmi2::OK, "{}", self.name);
            assert_eq!((self.f.set_fmu_state)(c, state), fmi2::OK, "{}", self.name);
            assert_eq!((self.f.free_fmu_state)(c, &mut state), fmi2::OK, "{}", self.name);
        }
    }
    fn free(&self, c: fmi2::Component) {
        unsafe { (self.f.free_instance)(c) }
    }
    fn summary(&self) -> &Summary {
        self.s
    }
    fn continuous_states(&self, c: fmi2::Component) -> Vec<f64> {
        let mut x = vec![0.0; self.s.states];
        assert_eq!(unsafe { (self.f.get_continuous_states)(c, x.as_mut_ptr(), x.len()) }, fmi2::OK, "{}", self.name);
        x
    }
    fn derivatives_at(&self, c: fmi2::Component, x: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; x.len()];
        unsafe {
            assert_eq!((self.f.set_continuous_states)(c, x.as_ptr(), x.len()), fmi2::OK, "{}", self.name);
            assert_eq!((self.f.get_derivatives)(c, dx.as_mut_ptr(), dx.len()), fmi2::OK, "{}", self.name);
        }
        dx
    }
    fn directional(&self, c: fmi2::Component, x: &[f64], unknowns: &[u32], known: u32) -> Vec<f64> {
        let mut column = vec![0.0; unknowns.len()];
        unsafe {
            assert_eq!((self.f.set_continuous_states)(c, x.as_ptr(), x.len()), fmi2::OK, "{}", self.name);
            let status = (self.f.get_directional_derivative)(c, unknowns.as_ptr(), unknowns.len(), &known, 1, &1.0, column.as_mut_ptr());
            assert_eq!(status, fmi2::OK, "{}", self.name);
        }
        column
    }
}

// ---------------------------------------------------------------------------------------------
// Directional derivatives (Model Exchange, where the description declares them)

#[test]
fn fmi3_directional_derivatives_are_the_jacobian() {
    let mut findings = Findings::default();
    let mut checked = Vec::new();
    each_fmi3(|m, me| directional_check(m, me, &mut checked, &mut findings));
    // The plant, the controller and VanDerPol declare them.
    assert!(checked.len() >= 3, "directional derivatives checked for {checked:?} only");
    findings.assert_none();
}

#[test]
fn fmi2_directional_derivatives_are_the_jacobian() {
    let mut findings = Findings::default();
    let mut checked = Vec::new();
    each_fmi2(|m, me| directional_check(m, me, &mut checked, &mut findings));
    assert!(checked.len() >= 3, "directional derivatives checked for {checked:?} only");
    findings.assert_none();
}

/// Model Exchange with directional derivatives: at a point two Euler steps in, each column of
/// ∂der/∂x by the FMU against central differences of its own derivatives.
fn directional_check<I: Importer>(m: &I, me: bool, checked: &mut Vec<String>, findings: &mut Findings) {
    let s = m.summary();
    if !me || !s.directional_derivatives || s.derivatives.is_empty() {
        return;
    }
    checked.push(m.name().to_string());
    let c = m.initialized(true, next_env());
    let mut t = 0.0;
    m.advance(c, true, &mut t, 2, 0.01);
    let x0 = m.continuous_states(c);
    let unknowns: Vec<u32> = s.derivatives.iter().map(|d| d.0).collect();
    for (j, &(_, state)) in s.derivatives.iter().enumerate() {
        let eps = 1e-6 * x0[j].abs().max(1.0);
        let mut up = x0.clone();
        up[j] += eps;
        let mut down = x0.clone();
        down[j] -= eps;
        let (fu, fd) = (m.derivatives_at(c, &up), m.derivatives_at(c, &down));
        let column = m.directional(c, &x0, &unknowns, state);
        for (i, ((u, d), dd)) in fu.iter().zip(&fd).zip(&column).enumerate() {
            let fd = (u - d) / (2.0 * eps);
            findings.check((fd - dd).abs() <= 1e-5 * (1.0 + fd.abs()), || format!("{} (FMI {}): d der[{i}] / d x[{j}]: directional {dd}, central difference {fd}", m.name(), s.fmi_version));
        }
    }
    m.free(c);
}

// ---------------------------------------------------------------------------------------------
// Random call sequences: every function, in any order

/// A small deterministic generator (64-bit LCG, Knuth's MMIX constants), so that a finding
/// names a sequence that can be replayed.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

/// The standard's state machine of one version and interface, as the sequences hold the
/// instance to it: the table of tests/common (which call is allowed in which state) and the
/// transitions of the same sections of the standard.
struct Machine<S: 'static> {
    me: bool,
    /// Every state, each of which the sequences must reach; a new instance is in the first.
    states: &'static [S],
    expect: fn(bool, &str, S) -> Expect,
    /// The state after a call that returned `status`, given whether the table allowed it.
    next: fn(bool, &str, c_int, bool, S) -> S,
}

/// FMI 2.0 (§3.2.3, §4.2.4): a refused call leaves the state as it was; an fmi2SetTime the
/// instance refuses for a finite time ends the simulation.
fn fmi2_next(me: bool, f: &str, status: c_int, allowed: bool, s: S2) -> S2 {
    use common::states::*;
    match (f, status) {
        (_, _) if !allowed => s,
        ("fmi2Reset", 0) => Instantiated,
        ("fmi2EnterInitializationMode", 0) => InitializationMode,
        ("fmi2ExitInitializationMode", 0) if me => EventMode,
        ("fmi2ExitInitializationMode", 0) => StepComplete,
        ("fmi2Terminate", 0) => Terminated,
        ("fmi2DoStep", 0) => StepComplete,
        ("fmi2DoStep", 2) => StepFailed,
        ("fmi2EnterEventMode", 0) => EventMode,
        ("fmi2EnterContinuousTimeMode", 0) => ContinuousTimeMode,
        ("fmi2SetTime", 3) => Terminated,
        _ => s,
    }
}

/// FMI 3.0 (§2.3, §3.2, §4.2; Co-Simulation without event mode): fmi3Error, refused or not,
/// leaves the instance in Terminated (§2.2.4).
fn fmi3_next(me: bool, f: &str, status: c_int, _allowed: bool, s: S3) -> S3 {
    use common::fmi3_states::*;
    match (f, status) {
        (_, 3) => Terminated,
        ("fmi3Reset", 0) => Instantiated,
        ("fmi3EnterInitializationMode", 0) => InitializationMode,
        ("fmi3ExitInitializationMode", 0) if me => EventMode,
        ("fmi3ExitInitializationMode", 0) => StepMode,
        ("fmi3Terminate", 0) => Terminated,
        ("fmi3EnterEventMode", 0) => EventMode,
        ("fmi3EnterContinuousTimeMode", 0) => ContinuousTimeMode,
        _ => s,
    }
}

fn fmi2_expect(me: bool, f: &str, s: S2) -> Expect {
    common::states::expect(if me { common::states::ME } else { common::states::CS }, f, s)
}

/// Co-Simulation without event mode refuses fmi3EnterEventMode (tests/fmi3_state_machine.rs).
fn fmi3_expect(me: bool, f: &str, s: S3) -> Expect {
    match common::fmi3_states::expect(me, false, f, s) {
        Expect::Works if f == "fmi3EnterEventMode" && !me => Expect::WrongState,
        e => e,
    }
}

/// `steps` calls (and now and then a free and a new instance), each held against the shadow of
/// the state machine: a call the standard forbids in the shadow's state must fail with fmiError
/// and a message naming it; an allowed one must not be refused for its state, and may otherwise
/// work (OK, Warning, Discard) or fail with fmiError and a message. The instance is freed at the
/// end, whatever state the sequence left it in. Half the calls follow `script`, a lifecycle that
/// is started again where a call of it fails, so that the sequences reach the states deep in it;
/// the other half are drawn from all `calls`.
#[allow(clippy::too_many_arguments)]
fn random_sequence<C: Copy, S: Copy + std::fmt::Debug>(name: &str, seed: u64, steps: usize, calls: &[(&'static str, &dyn Fn(C) -> c_int)], script: &[&str], machine: &Machine<S>, instantiate: &dyn Fn(usize) -> C, free: &dyn Fn(C), seen: &mut Seen, findings: &mut Findings) {
    let index = |name: &str| calls.iter().position(|c| c.0 == name).unwrap_or_else(|| panic!("{name} is not a call"));
    let script: Vec<usize> = script.iter().map(|s| index(s)).collect();
    let mut at = 0;
    let mut rng = Lcg(seed);
    let mut env = next_env();
    let mut c = instantiate(env);
    let mut state = machine.states[0];
    let mut trail: Vec<&str> = Vec::new();
    for _ in 0..steps {
        if rng.below(40) == 0 {
            free(c);
            env = next_env();
            c = instantiate(env);
            state = machine.states[0];
            trail.push("(new instance)");
            continue;
        }
        let scripted = rng.below(2) == 0;
        let (call, f) = calls[if scripted { script[at] } else { rng.below(calls.len()) }];
        trail.push(call);
        seen.states.insert(format!("{} {} {state:?}", machine.me, call.get(..4).unwrap()));
        LOG.lock().unwrap().retain(|e| e.0 != env);
        let status = f(c);
        if scripted {
            at = if matches!(status, 0 | 1) { (at + 1) % script.len() } else { 0 };
        }
        let recent = format!("(seed {seed}), after {:?}", &trail[trail.len().saturating_sub(8)..]);
        state = judge(name, machine, call, state, status, env, &recent, findings);
        *seen.worked.entry(call).or_default() += matches!(status, 0 | 1) as usize;
    }
    free(c);
}

/// Hold what `call` returned (`status`; its messages went to environment `env`) in `state` against
/// the table: a call the standard forbids there must fail with fmiError and a message naming it;
/// an allowed one must not be refused for its state, and may otherwise work (OK, Warning,
/// Discard) or fail with fmiError and a message. Returns the state the call leads to.
#[allow(clippy::too_many_arguments)]
fn judge<S: Copy + std::fmt::Debug>(name: &str, machine: &Machine<S>, call: &str, state: S, status: c_int, env: usize, context: &str, findings: &mut Findings) -> S {
    // The function the table knows the call by (the first, where it makes two).
    let function = call.split(" + ").next().unwrap();
    let said: Vec<String> = common::messages(env).into_iter().map(|m| m.2).filter(|m| m.starts_with(function)).collect();
    let refused_for_state = said.iter().any(|m| m.contains("not allowed in state"));
    let expect = (machine.expect)(machine.me, function, state);
    match expect {
        Expect::Works => {
            findings.check(!refused_for_state, || format!("{name}: {call} in {state:?} refused for its state: {said:?} {context}"));
            findings.check(matches!(status, 0..=2) || (status == 3 && logged(env)), || format!("{name}: {call} returned {status} without a message {context}"));
        }
        Expect::WrongState | Expect::WrongInterface => {
            findings.check(status == 3 && !said.is_empty(), || format!("{name}: {call} in {state:?} must fail with a message ({expect:?}): {status}, {said:?} {context}"));
        }
    }
    (machine.next)(machine.me, function, status, expect == Expect::Works, state)
}

/// Every call in every state: for each state of `paths` (with the calls that lead there from
/// Instantiated, each of which must work), each call on a new instance brought there, judged as
/// in the random sequences. The paths must lead to every state of the machine.
#[allow(clippy::too_many_arguments)]
fn every_call_in_every_state<C: Copy, S: Copy + std::fmt::Debug + PartialEq>(name: &str, calls: &[(&'static str, &dyn Fn(C) -> c_int)], machine: &Machine<S>, paths: &[(S, &[&str])], instantiate: &dyn Fn(usize) -> C, free: &dyn Fn(C), findings: &mut Findings) {
    let find = |n: &str| calls.iter().find(|c| c.0 == n).unwrap_or_else(|| panic!("{n} is not a call")).1;
    for s in machine.states {
        assert!(paths.iter().any(|p| p.0 == *s), "{name}: no path to {s:?}");
    }
    for &(target, path) in paths {
        for &(call, f) in calls {
            let env = next_env();
            let c = instantiate(env);
            let mut state = machine.states[0];
            for step in path {
                let status = find(step)(c);
                assert!(matches!(status, 0 | 1), "{name}: {step} on the way to {target:?} returned {status}: {:?}", common::messages(env));
                state = (machine.next)(machine.me, step, status, true, state);
            }
            assert_eq!(state, target, "{name}: {path:?} does not lead to {target:?}");
            LOG.lock().unwrap().retain(|e| e.0 != env);
            let status = f(c);
            judge(name, machine, call, state, status, env, &format!("(after {path:?})"), findings);
            free(c);
        }
    }
}

/// What the sequences reached, over all FMUs: how often each call worked, and each state the
/// shadow was in when a call was made (by interface and version).
#[derive(Default)]
struct Seen {
    worked: std::collections::BTreeMap<&'static str, usize>,
    states: std::collections::BTreeSet<String>,
}

impl Seen {
    /// Every call worked somewhere, and every state of `machines` was reached.
    fn assert_complete<S: std::fmt::Debug>(&self, version: &str, machines: &[Machine<S>]) {
        let never: Vec<_> = self.worked.iter().filter(|w| *w.1 == 0).map(|w| *w.0).collect();
        assert!(never.is_empty(), "never returned OK: {never:?} ({:?})", self.worked);
        for m in machines {
            for s in m.states {
                let key = format!("{} {version} {s:?}", m.me);
                assert!(self.states.contains(&key), "no call was made in {s:?} (ME {}): {:?}", m.me, self.states);
            }
        }
    }
}

/// The FMI 3.0 functions that take an instance, with arguments that are valid in some state:
/// the FMU's own value references and array sizes.
type Calls<'a, C> = Vec<(&'static str, Box<dyn Fn(C) -> c_int + 'a>)>;

fn fmi3_calls<'a>(m: &'a Fmu3<'a>) -> Calls<'a, fmi3::Instance> {
    let n = m.s.states;
    let z = m.s.event_indicators;
    let float = m.s.variables.iter().find(|v| v.ty == "Float64" && v.causality != "independent").map_or(0, |v| v.value_reference);
    let input = m.s.variables.iter().find(|v| v.ty == "Float64" && v.causality == "input").or_else(|| m.s.variables.iter().find(|v| v.ty == "Float64" && v.has_start()));
    let (input_vr, input_n) = input.map_or((0, 1), |v| (v.value_reference, v.elements));
    let f = &m.f;
    unsafe {
        vec![
            ("fmi3EnterInitializationMode", Box::new(move |c| (f.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0)) as Box<dyn Fn(fmi3::Instance) -> c_int>),
            ("fmi3ExitInitializationMode", Box::new(move |c| (f.exit_initialization_mode)(c))),
            ("fmi3EnterEventMode", Box::new(move |c| (f.enter_event_mode)(c))),
            ("fmi3Terminate", Box::new(move |c| (f.terminate)(c))),
            ("fmi3Reset", Box::new(move |c| (f.reset)(c))),
            ("fmi3GetFloat64", Box::new(move |c| (f.get_float64)(c, &float, 1, [0.0; 1].as_mut_ptr(), 1))),
            ("fmi3SetFloat64", Box::new(move |c| (f.set_float64)(c, &input_vr, 1, vec![0.5; input_n].as_ptr(), input_n))),
            ("fmi3DoStep", Box::new(move |c| {
                let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
                (f.do_step)(c, 0.0, 0.01, false, &mut e, &mut t, &mut r, &mut l)
            })),
            ("fmi3UpdateDiscreteStates", Box::new(move |c| {
                let mut b = [false; 5];
                let mut next = 0.0;
                let [a, b1, c1, d, e] = &mut b;
                (f.update_discrete_states)(c, a, b1, c1, d, e, &mut next)
            })),
            ("fmi3EnterContinuousTimeMode", Box::new(move |c| (f.enter_continuous_time_mode)(c))),
            ("fmi3SetTime", Box::new(move |c| (f.set_time)(c, 0.01))),
            ("fmi3CompletedIntegratorStep", Box::new(move |c| (f.completed_integrator_step)(c, true, &mut false, &mut false))),
            ("fmi3GetContinuousStates", Box::new(move |c| (f.get_continuous_states)(c, vec![0.0; n].as_mut_ptr(), n))),
            ("fmi3SetContinuousStates", Box::new(move |c| (f.set_continuous_states)(c, vec![0.5; n].as_ptr(), n))),
            ("fmi3GetContinuousStateDerivatives", Box::new(move |c| (f.get_continuous_state_derivatives)(c, vec![0.0; n].as_mut_ptr(), n))),
            ("fmi3GetEventIndicators", Box::new(move |c| (f.get_event_indicators)(c, vec![0.0; z].as_mut_ptr(), z))),
            ("fmi3GetNominalsOfContinuousStates", Box::new(move |c| (f.get_nominals_of_continuous_states)(c, vec![0.0; n].as_mut_ptr(), n))),
            ("fmi3GetFMUState + fmi3FreeFMUState", Box::new(move |c| {
                let mut s: fmi3::FmuState = std::ptr::null_mut();
                let status = (f.get_fmu_state)(c, &mut s);
                if !s.is_null() {
                    assert_eq!((f.free_fmu_state)(c, &mut s), fmi3::OK);
                }
                status
            })),
        ]
    }
}

fn fmi2_calls<'a>(m: &'a Fmu2<'a>) -> Calls<'a, fmi2::Component> {
    let n = m.s.states;
    let z = m.s.event_indicators;
    let float = m.s.variables.iter().find(|v| v.ty == "Float64").map_or(0, |v| v.value_reference);
    let input = m.s.variables.iter().find(|v| v.ty == "Float64" && v.causality == "input").or_else(|| m.s.variables.iter().find(|v| v.ty == "Float64" && v.has_start())).map_or(0, |v| v.value_reference);
    let f = &m.f;
    unsafe {
        vec![
            ("fmi2SetupExperiment", Box::new(move |c| (f.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0)) as Box<dyn Fn(fmi2::Component) -> c_int>),
            ("fmi2EnterInitializationMode", Box::new(move |c| (f.enter_initialization_mode)(c))),
            ("fmi2ExitInitializationMode", Box::new(move |c| (f.exit_initialization_mode)(c))),
            ("fmi2Terminate", Box::new(move |c| (f.terminate)(c))),
            ("fmi2Reset", Box::new(move |c| (f.reset)(c))),
            ("fmi2GetReal", Box::new(move |c| (f.get_real)(c, &float, 1, &mut 0.0))),
            ("fmi2SetReal", Box::new(move |c| (f.set_real)(c, &input, 1, &0.5))),
            ("fmi2DoStep", Box::new(move |c| (f.do_step)(c, 0.0, 0.01, 1))),
            ("fmi2EnterEventMode", Box::new(move |c| (f.enter_event_mode)(c))),
            ("fmi2NewDiscreteStates", Box::new(move |c| {
                let mut info = fmi2::EventInfo { new_discrete_states_needed: 0, terminate_simulation: 0, nominals_of_continuous_states_changed: 0, values_of_continuous_states_changed: 0, next_event_time_defined: 0, next_event_time: 0.0 };
                (f.new_discrete_states)(c, &mut info)
            })),
            ("fmi2EnterContinuousTimeMode", Box::new(move |c| (f.enter_continuous_time_mode)(c))),
            ("fmi2SetTime", Box::new(move |c| (f.set_time)(c, 0.01))),
            ("fmi2CompletedIntegratorStep", Box::new(move |c| (f.completed_integrator_step)(c, 1, &mut 0, &mut 0))),
            ("fmi2GetContinuousStates", Box::new(move |c| (f.get_continuous_states)(c, vec![0.0; n].as_mut_ptr(), n))),
            ("fmi2SetContinuousStates", Box::new(move |c| (f.set_continuous_states)(c, vec![0.5; n].as_ptr(), n))),
            ("fmi2GetDerivatives", Box::new(move |c| (f.get_derivatives)(c, vec![0.0; n].as_mut_ptr(), n))),
            ("fmi2GetEventIndicators", Box::new(move |c| (f.get_event_indicators)(c, vec![0.0; z].as_mut_ptr(), z))),
            ("fmi2GetNominalsOfContinuousStates", Box::new(move |c| (f.get_nominals_of_continuous_states)(c, vec![0.0; n].as_mut_ptr(), n))),
            ("fmi2GetFMUstate + fmi2FreeFMUstate", Box::new(move |c| {
                let mut s: fmi2::FmuState = std::ptr::null_mut();
                let status = (f.get_fmu_state)(c, &mut s);
                if !s.is_null() {
                    assert_eq!((f.free_fmu_state)(c, &mut s), fmi2::OK);
                }
                status
            })),
        ]
    }
}

/// The lifecycles the sequences follow half the time.
const CS3: &[&str] = &["fmi3Reset", "fmi3EnterInitializationMode", "fmi3SetFloat64", "fmi3ExitInitializationMode", "fmi3DoStep", "fmi3GetFloat64", "fmi3DoStep", "fmi3GetFMUState + fmi3FreeFMUState", "fmi3Terminate"];
const ME3: &[&str] = &[
    "fmi3Reset",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3GetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3CompletedIntegratorStep",
    "fmi3GetEventIndicators",
    "fmi3EnterEventMode",
    "fmi3UpdateDiscreteStates",
    "fmi3Terminate",
];
const CS2: &[&str] = &["fmi2Reset", "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2SetReal", "fmi2ExitInitializationMode", "fmi2DoStep", "fmi2GetReal", "fmi2Terminate"];
const ME2: &[&str] = &[
    "fmi2Reset",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2GetDerivatives",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2CompletedIntegratorStep",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2Terminate",
];

/// Sequences per FMU and interface (AERO_FMU_RANDOM_CASES, 20 by default; valgrind runs 8).
fn sequences() -> u64 {
    std::env::var("AERO_FMU_RANDOM_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(20)
}

const FMI3_MACHINES: [Machine<S3>; 2] = [
    Machine { me: true, states: &common::fmi3_states::ME_STATES, expect: fmi3_expect, next: fmi3_next },
    Machine { me: false, states: &common::fmi3_states::CS_STATES, expect: fmi3_expect, next: fmi3_next },
];

#[test]
fn fmi3_random_call_sequences_follow_the_state_machine() {
    let mut findings = Findings::default();
    let mut seen = Seen::default();
    each_fmi3(|m, me| {
        let calls = fmi3_calls(m);
        let calls: Vec<(&'static str, &dyn Fn(fmi3::Instance) -> c_int)> = calls.iter().map(|(n, f)| (*n, f.as_ref())).collect();
        let machine = &FMI3_MACHINES[!me as usize];
        for seed in 0..sequences() {
            random_sequence(&format!("{} (ME {me})", m.name), seed, 200, &calls, if me { ME3 } else { CS3 }, machine, &|env| m.instantiate(me, env), &|c| unsafe { (m.f.free_instance)(c) }, &mut seen, &mut findings);
        }
    });
    findings.assert_none();
    seen.assert_complete("fmi3", &FMI3_MACHINES);
}

/// Co-Simulation's StepFailed is left out: only a step the model discards leads there, and
/// these sequences' steps of 0.01 s are never discarded (tests/random_calls.rs reaches it).
const FMI2_MACHINES: [Machine<S2>; 2] = [
    Machine { me: true, states: &common::states::ME_STATES, expect: fmi2_expect, next: fmi2_next },
    Machine { me: false, states: &[S2::Instantiated, S2::InitializationMode, S2::StepComplete, S2::Terminated], expect: fmi2_expect, next: fmi2_next },
];

#[test]
fn fmi2_random_call_sequences_follow_the_state_machine() {
    let mut findings = Findings::default();
    let mut seen = Seen::default();
    each_fmi2(|m, me| {
        let calls = fmi2_calls(m);
        let calls: Vec<(&'static str, &dyn Fn(fmi2::Component) -> c_int)> = calls.iter().map(|(n, f)| (*n, f.as_ref())).collect();
        let machine = &FMI2_MACHINES[!me as usize];
        for seed in 0..sequences() {
            random_sequence(&format!("{} (ME {me})", m.name), seed, 200, &calls, if me { ME2 } else { CS2 }, machine, &|env| m.instantiate(me, env), &|c| unsafe { (m.f.free_instance)(c) }, &mut seen, &mut findings);
        }
    });
    findings.assert_none();
    seen.assert_complete("fmi2", &FMI2_MACHINES);
}

#[test]
fn fmi3_every_call_in_every_state_follows_the_state_machine() {
    use common::fmi3_states::*;
    let mut findings = Findings::default();
    each_fmi3(|m, me| {
        let calls = fmi3_calls(m);
        let calls: Vec<(&'static str, &dyn Fn(fmi3::Instance) -> c_int)> = calls.iter().map(|(n, f)| (*n, f.as_ref())).collect();
        const INIT: &str = "fmi3EnterInitializationMode";
        const EXIT: &str = "fmi3ExitInitializationMode";
        let paths: &[(S3, &[&str])] = if me {
            &[(Instantiated, &[]), (InitializationMode, &[INIT]), (EventMode, &[INIT, EXIT]),
              (ContinuousTimeMode, &[INIT, EXIT, "fmi3UpdateDiscreteStates", "fmi3EnterContinuousTimeMode"]), (Terminated, &[INIT, EXIT, "fmi3Terminate"])]
        } else {
            &[(Instantiated, &[]), (InitializationMode, &[INIT]), (StepMode, &[INIT, EXIT]), (Terminated, &[INIT, EXIT, "fmi3Terminate"])]
        };
        every_call_in_every_state(&format!("{} (ME {me})", m.name), &calls, &FMI3_MACHINES[!me as usize], paths, &|env| m.instantiate(me, env), &|c| unsafe { (m.f.free_instance)(c) }, &mut findings);
    });
    findings.assert_none();
}

#[test]
fn fmi2_every_call_in_every_state_follows_the_state_machine() {
    use common::states::*;
    let mut findings = Findings::default();
    each_fmi2(|m, me| {
        let calls = fmi2_calls(m);
        let calls: Vec<(&'static str, &dyn Fn(fmi2::Component) -> c_int)> = calls.iter().map(|(n, f)| (*n, f.as_ref())).collect();
        const SETUP: &str = "fmi2SetupExperiment";
        const INIT: &str = "fmi2EnterInitializationMode";
        const EXIT: &str = "fmi2ExitInitializationMode";
        let paths: &[(S2, &[&str])] = if me {
            &[(Instantiated, &[]), (InitializationMode, &[SETUP, INIT]), (EventMode, &[SETUP, INIT, EXIT]),
              (ContinuousTimeMode, &[SETUP, INIT, EXIT, "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode"]), (Terminated, &[SETUP, INIT, EXIT, "fmi2Terminate"])]
        } else {
            &[(Instantiated, &[]), (InitializationMode, &[SETUP, INIT]), (StepComplete, &[SETUP, INIT, EXIT]), (Terminated, &[SETUP, INIT, EXIT, "fmi2Terminate"])]
        };
        every_call_in_every_state(&format!("{} (ME {me})", m.name), &calls, &FMI2_MACHINES[!me as usize], paths, &|env| m.instantiate(me, env), &|c| unsafe { (m.f.free_instance)(c) }, &mut findings);
    });
    findings.assert_none();
}
