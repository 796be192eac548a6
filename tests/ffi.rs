//! The C ABI as an importer sees it: the real shared library loaded with dlopen.

mod common;
use aero_models::{controller, helicopter};
use common::*;
use std::ffi::{CString, c_char};

/// Every FMI 2.0 function of the common, Co-Simulation and Model Exchange interfaces: the
/// importer's table, which loads each of them by name.
use fmu_import::fmi2::FUNCTIONS;

#[test]
fn every_fmi2_and_fmi3_function_is_exported_and_nothing_else_of_those_names() {
    let lib = Library::open();
    for f in FUNCTIONS.iter().chain(common::fmi3::FUNCTIONS) {
        assert!(!lib.symbol(f).is_null(), "{f} is not exported");
    }
    // The dynamic symbol table holds the 44 + 75 functions and no other fmi2 or fmi3 name.
    #[cfg(unix)]
    {
        let exported = exported_symbols(&library_path());
        for (prefix, n) in [("fmi2", FUNCTIONS.len()), ("fmi3", common::fmi3::FUNCTIONS.len())] {
            let named: Vec<&String> = exported.iter().filter(|s| s.starts_with(prefix)).collect();
            assert_eq!(named.len(), n, "{named:?}");
        }
    }
}

/// The lists of functions are the standard's headers, as fmpy ships them: the test venv of
/// build/setup-venv.sh is part of the test set-up, so a missing header is a failure, not a pass.
#[test]
fn the_function_lists_are_the_headers() {
    let fmi2 = declared(&fmpy_header("fmi2Functions.h"), "FMI2_Export");
    let mut listed2 = FUNCTIONS.to_vec();
    listed2.sort_unstable();
    assert_eq!(sorted(&fmi2), listed2, "fmi2Functions.h");
    // In the header's order, which is the order of the standard's sections.
    assert_eq!(declared(&fmpy_header("fmi3Functions.h"), "FMI3_Export"), common::fmi3::FUNCTIONS, "fmi3Functions.h");
}

/// A header of fmpy's c-code in the venv, whatever Python version made it.
fn fmpy_header(name: &str) -> std::path::PathBuf {
    let lib = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/lib");
    let found = std::fs::read_dir(&lib).into_iter().flatten().flatten().map(|e| e.path().join("site-packages/fmpy/c-code").join(name)).find(|p| p.is_file());
    found.unwrap_or_else(|| panic!("no {name} under {}/*/site-packages/fmpy/c-code: run build/setup-venv.sh", lib.display()))
}

/// The names the header declares with `export` (`FMI3_Export fmi3GetVersionTYPE fmi3GetVersion;`).
fn declared(header: &std::path::Path, export: &str) -> Vec<String> {
    let text = std::fs::read_to_string(header).unwrap_or_else(|e| panic!("{}: {e}", header.display()));
    let names: Vec<String> = text.lines().map(str::trim).filter(|l| l.starts_with(export)).filter_map(|l| l.trim_end_matches(';').split_whitespace().last()).map(str::to_owned).collect();
    assert!(!names.is_empty(), "{} declares nothing with {export}", header.display());
    names
}

fn sorted(names: &[String]) -> Vec<&str> {
    let mut v: Vec<&str> = names.iter().map(String::as_str).collect();
    v.sort_unstable();
    v
}

/// The names in the dynamic symbol table of a shared library, by nm. Linux only: the DLL's
/// export table is checked with objdump by tests/platforms/run.sh.
#[cfg(unix)]
fn exported_symbols(library: &std::path::Path) -> Vec<String> {
    let out = std::process::Command::new("nm").args(["-D", "--defined-only"]).arg(library).output().expect("nm runs");
    assert!(out.status.success(), "nm {}: {}", library.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).lines().filter_map(|l| l.split_whitespace().nth(2)).map(str::to_owned).collect()
}

/// The binary of this platform in the packaged .fmu (the release build of build/package.sh)
/// exports the 44 FMI 2.0 and 75 FMI 3.0 functions and nothing else: no test hook, no other
/// symbol an importer could bind to.
#[cfg(unix)]
#[test]
fn the_packaged_library_exports_only_the_fmi_functions() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fmu/Helicopter2DOF.fmu");
    let fmu = fmu_import::archive::AnyFmu::open(&path, "ffi-exports").unwrap_or_else(|e| panic!("{e}; run build/package.sh first"));
    let exported = exported_symbols(&fmu.binary());
    let expected: Vec<&str> = FUNCTIONS.iter().chain(common::fmi3::FUNCTIONS).copied().collect();
    let others: Vec<&String> = exported.iter().filter(|s| !expected.contains(&s.as_str())).collect();
    assert!(others.is_empty(), "exported besides the FMI functions: {others:?}");
    assert_eq!(exported.len(), expected.len(), "{exported:?}");
}

#[test]
fn version_and_platform() {
    let lib = Library::open();
    unsafe {
        let v: extern "C" fn() -> *const c_char = lib.get("fmi2GetVersion");
        let p: extern "C" fn() -> *const c_char = lib.get("fmi2GetTypesPlatform");
        assert_eq!(std::ffi::CStr::from_ptr(v()).to_str().unwrap(), "2.0");
        assert_eq!(std::ffi::CStr::from_ptr(p()).to_str().unwrap(), "default");
        let v3: extern "C" fn() -> *const c_char = lib.get("fmi3GetVersion");
        assert_eq!(std::ffi::CStr::from_ptr(v3()).to_str().unwrap(), "3.0");
    }
}

#[test]
fn instantiate_refuses_bad_arguments_and_logs_why() {
    let fmi = Fmi::load();
    let guid = CString::new(fmu_core::model_description::guid(&helicopter::INFO)).unwrap();
    let cb = Callbacks { logger: Some(record_logger()), allocate_memory: None, free_memory: None, step_finished: None, component_environment: 101 as *mut _ };
    let name = c"plant".as_ptr();
    unsafe {
        assert!((fmi.instantiate)(name, 1, c"{not-a-guid}".as_ptr(), std::ptr::null(), &cb, 0, 0).is_null());
        assert!((fmi.instantiate)(name, 1, std::ptr::null(), std::ptr::null(), &cb, 0, 0).is_null());
        assert!((fmi.instantiate)(name, 7, guid.as_ptr(), std::ptr::null(), &cb, 0, 0).is_null(), "7 is no fmi2Type");
        assert!((fmi.instantiate)(name, -1, guid.as_ptr(), std::ptr::null(), &cb, 0, 0).is_null());
        assert!((fmi.instantiate)(std::ptr::null(), 1, guid.as_ptr(), std::ptr::null(), &cb, 0, 0).is_null());
        // A resource location with %20 is fine: nothing of it is needed (NULL callbacks are
        // refused: tests/hostile_arguments.rs).
        let c = (fmi.instantiate)(name, 1, guid.as_ptr(), c"file:///tmp/a%20b/resources".as_ptr(), &cb, 0, 0);
        assert!(!c.is_null());
        (fmi.free_instance)(c);
    }
    let msgs = messages(101);
    assert!(msgs.len() >= 5, "{msgs:?}");
    assert!(msgs.iter().all(|(s, cat, _)| *s == ERROR && cat == "logStatusError"));
    assert!(msgs[0].2.contains("unknown fmuGUID"));
    assert!(msgs[2].2.contains("fmuType 7 is not a valid fmi2Type"));
}

#[test]
fn a_guid_selects_the_model() {
    let fmi = Fmi::load();
    let p = fmi.instantiate_cs("Helicopter2DOF", 102);
    let c = fmi.instantiate_cs("QuantizedAdaptiveController", 102);
    assert!(!p.is_null() && !c.is_null());
    fmi.initialize(p, 0.0);
    fmi.initialize(c, 0.0);
    // The same value reference means different variables in the two models.
    assert!((fmi.get(p, helicopter::THETA1[2]) - 0.0007).abs() < 1e-18);
    assert_eq!(fmi.get(c, controller::HAT[2]), 0.0007);
    assert_eq!(fmi.get(c, controller::C[0]), 6.0);
    unsafe {
        (fmi.free_instance)(p);
        (fmi.free_instance)(c);
    }
}

#[test]
fn illegal_calls_return_error_with_a_message_and_leave_the_instance_usable() {
    let fmi = Fmi::load();
    let env = 103;
    let c = fmi.instantiate_cs("Helicopter2DOF", env);
    unsafe {
        // NULL component
        assert_eq!((fmi.do_step)(std::ptr::null_mut(), 0.0, 1e-3, 1), ERROR);
        assert_eq!((fmi.get_real)(std::ptr::null_mut(), std::ptr::null(), 0, std::ptr::null_mut()), ERROR);
        // wrong state: doStep before initialization, getReal in Instantiated
        assert_eq!((fmi.do_step)(c, 0.0, 1e-3, 1), ERROR);
        let mut x = 0.0;
        assert_eq!((fmi.get_real)(c, &helicopter::PITCH, 1, &mut x), ERROR);
        fmi.initialize(c, 0.0);
        // unknown vr, wrong type, NULL arrays, nvr = 0
        assert_eq!((fmi.get_real)(c, &9999, 1, &mut x), ERROR);
        assert_eq!((fmi.get_real)(c, &helicopter::PHI2_PRINTED, 1, &mut x), ERROR);
        assert_eq!((fmi.get_real)(c, std::ptr::null(), 1, &mut x), ERROR);
        assert_eq!((fmi.get_real)(c, &helicopter::PITCH, 1, std::ptr::null_mut()), ERROR);
        assert_eq!((fmi.get_real)(c, std::ptr::null(), 0, std::ptr::null_mut()), OK);
        // setting an output, a calculated parameter, a fixed parameter after initialization, NaN
        assert_eq!(fmi.set(c, helicopter::PITCH, 1.0), ERROR);
        assert_eq!(fmi.set(c, helicopter::BETA11, 1.0), ERROR);
        assert_eq!(fmi.set(c, helicopter::M, 2.0), ERROR);
        assert_eq!(fmi.set(c, helicopter::U1, f64::NAN), ERROR);
        assert_eq!(fmi.set(c, helicopter::U1, f64::INFINITY), ERROR);
        // a refused multi-value set changes nothing
        let vrs = [helicopter::U1, helicopter::PITCH];
        assert_eq!((fmi.set_real)(c, vrs.as_ptr(), 2, [5.0, 1.0].as_ptr()), ERROR);
        assert_eq!(fmi.get(c, helicopter::U1), 0.0);
        // ... however long the call: 99 valid writes before the refused one change nothing.
        let mut many = vec![helicopter::U1; 99];
        many.push(helicopter::PITCH);
        assert_eq!((fmi.set_real)(c, many.as_ptr(), many.len(), vec![7.0; 100].as_ptr()), ERROR);
        assert_eq!(fmi.get(c, helicopter::U1), 0.0);
        // bad steps
        assert_eq!((fmi.do_step)(c, 0.0, 0.0, 1), ERROR);
        assert_eq!((fmi.do_step)(c, 0.0, -1.0, 1), ERROR);
        assert_eq!((fmi.do_step)(c, 0.0, f64::NAN, 1), ERROR);
        assert_eq!((fmi.do_step)(c, 0.5, 1e-3, 1), ERROR, "communication point does not match");
        // still usable
        assert_eq!(fmi.set(c, helicopter::U1, 2.0), OK);
        assert_eq!((fmi.do_step)(c, 0.0, 0.1, 1), OK);
        assert!(fmi.get(c, helicopter::PITCH_RATE) > 0.0);
        let mut t = 0.0;
        assert_eq!((fmi.get_real_status)(c, 2, &mut t), OK);
        assert_eq!(t, 0.1);
        (fmi.free_instance)(c);
    }
    let msgs = messages(env);
    let errors: Vec<_> = msgs.iter().filter(|m| m.0 == ERROR).collect();
    assert_eq!(errors.len(), 17, "{errors:#?}");
    assert!(errors.iter().all(|m| m.2.starts_with("fmi2")), "messages name the function");
    assert!(errors.iter().any(|m| m.2.contains("not allowed in state Instantiated")));
}

#[test]
fn stop_time_is_enforced() {
    let fmi = Fmi::load();
    let c = fmi.instantiate_cs("Helicopter2DOF", 104);
    unsafe {
        assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 1, 1.0), OK);
        assert_eq!((fmi.enter_initialization_mode)(c), OK);
        assert_eq!((fmi.exit_initialization_mode)(c), OK);
        assert_eq!((fmi.do_step)(c, 0.0, 1.0, 1), OK);
        assert_eq!((fmi.do_step)(c, 1.0, 0.5, 1), ERROR);
        (fmi.free_instance)(c);
    }
}

#[test]
fn invalid_parameters_are_refused_at_initialization() {
    let fmi = Fmi::load();
    let env = 105;
    let c = fmi.instantiate_cs("QuantizedAdaptiveController", env);
    unsafe {
        assert_eq!((fmi.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((fmi.enter_initialization_mode)(c), OK);
        // Outside its declared range [0, 1]: not set (fmi2Discard).
        assert_eq!(fmi.set(c, controller::LAMBDA, 1.5), DISCARD);
        assert!(messages(env).iter().any(|m| m.2.contains("lambda must lie in [0.0, 1.0], is 1.5: not set")));
        // In the range, but 0 < lambda < 1 is the model's own check, when initialization ends.
        assert_eq!(fmi.set(c, controller::LAMBDA, 1.0), OK);
        assert_eq!((fmi.exit_initialization_mode)(c), ERROR);
        assert!(messages(env).iter().any(|m| m.2.contains("lambda must lie in (0, 1), is 1")));
        assert_eq!(fmi.set(c, controller::LAMBDA, 0.9), OK);
        assert_eq!((fmi.exit_initialization_mode)(c), OK);
        (fmi.free_instance)(c);
    }
}

#[test]
fn a_percent_in_a_message_is_not_a_format() {
    let fmi = Fmi::load();
    let env = 106;
    let c = fmi.instantiate_cs("Helicopter2DOF", env);
    let cats = [c"%s%n%d".as_ptr()];
    unsafe {
        assert_eq!((fmi.set_debug_logging)(c, 1, 1, cats.as_ptr()), ERROR);
        let good = [c"logEvents".as_ptr()];
        assert_eq!((fmi.set_debug_logging)(c, 1, 1, good.as_ptr()), OK);
        (fmi.free_instance)(c);
    }
    assert!(messages(env).iter().any(|m| m.2.contains("'%s%n%d'")));
}

#[test]
fn reset_returns_to_a_fresh_instance() {
    let fmi = Fmi::load();
    let c = fmi.instantiate_cs("QuantizedAdaptiveController", 107);
    fmi.initialize(c, 0.0);
    unsafe {
        assert_eq!(fmi.set(c, controller::PITCH, 0.1), OK);
        assert_eq!((fmi.do_step)(c, 0.0, 0.01, 1), OK);
        assert_ne!(fmi.get(c, controller::Z_TRACK), 0.0);
        assert_eq!((fmi.reset)(c), OK);
    }
    fmi.initialize(c, 0.0);
    assert_eq!(fmi.get(c, controller::Z_TRACK), 0.0);
    assert_eq!(fmi.get(c, controller::PITCH), 0.0);
    assert_eq!(fmi.get(c, controller::HAT[0]), 0.322);
    unsafe { (fmi.free_instance)(c) };
}

#[test]
fn debug_logging_honours_categories() {
    let fmi = Fmi::load();
    let env = 108;
    let c = fmi.instantiate_cs("Helicopter2DOF", env);
    unsafe {
        // logEvents is off by default (loggingOn = false): initialization is silent.
        fmi.initialize(c, 0.0);
        assert!(messages(env).is_empty(), "{:?}", messages(env));
        // Errors are on by default and can be switched off by name.
        assert_eq!(fmi.set(c, 9999, 0.0), ERROR);
        assert_eq!(messages(env).len(), 1);
        let off = [c"logStatusError".as_ptr()];
        assert_eq!((fmi.set_debug_logging)(c, 0, 1, off.as_ptr()), OK);
        assert_eq!(fmi.set(c, 9999, 0.0), ERROR);
        assert_eq!(messages(env).len(), 1, "logStatusError is off");
        // loggingOn with no categories turns on the debug messages too.
        assert_eq!((fmi.set_debug_logging)(c, 1, 0, std::ptr::null()), OK);
        assert_eq!((fmi.terminate)(c), OK);
        let msgs = messages(env);
        assert!(msgs.iter().any(|m| m.1 == "logEvents" && m.2.contains("terminated")), "{msgs:?}");
        (fmi.free_instance)(c);
    }
    // The environment handed back is the importer's.
    assert!(LOG.lock().unwrap().iter().filter(|m| m.0 == env).count() >= 3);
}
