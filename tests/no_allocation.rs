//! The doStep / get / set path must not touch the heap: an importer may call it millions of
//! times, from a real-time context. The FFI functions are called through the rlib here, so the
//! counting allocator of this test binary sees every allocation they make. Only allocations on
//! the thread that makes the calls are counted: the test harness's own threads allocate when
//! they please (a loaded machine once gave 4 such allocations during the loop), and the step
//! path runs on the caller's thread, which is what an importer's real-time context is.

use fmu_core::fmi2::ffi::{Boolean, CallbackFunctions, Component, Real};
use fmu_core::variables::ValueReference;
use fmu_core::model_description::guid;
use aero_models::{controller, daq, helicopter};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CString, c_char, c_int};
use std::sync::atomic::{AtomicUsize, Ordering};

// The library's own exports, linked from its rlib into this test binary, so that the counting
// allocator below is the one they allocate with.
use aero_fmu as _;
unsafe extern "C" {
    fn fmi2Instantiate(name: *const c_char, kind: c_int, guid: *const c_char, resources: *const c_char, functions: *const CallbackFunctions, visible: Boolean, logging_on: Boolean) -> Component;
    fn fmi2FreeInstance(c: Component);
    fn fmi2SetupExperiment(c: Component, tolerance_defined: Boolean, tolerance: Real, start: Real, stop_defined: Boolean, stop: Real) -> c_int;
    fn fmi2EnterInitializationMode(c: Component) -> c_int;
    fn fmi2ExitInitializationMode(c: Component) -> c_int;
    fn fmi2DoStep(c: Component, t: Real, h: Real, no_set_prior: Boolean) -> c_int;
    fn fmi2GetReal(c: Component, vr: *const ValueReference, n: usize, values: *mut Real) -> c_int;
    fn fmi2SetReal(c: Component, vr: *const ValueReference, n: usize, values: *const Real) -> c_int;
    fn fmi2GetBoolean(c: Component, vr: *const ValueReference, n: usize, values: *mut Boolean) -> c_int;
}

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // const-initialized and without a destructor: reading it never allocates.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

/// Count the allocations of this thread while `f` runs.
fn counting<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTED.with(|c| c.set(true));
    let r = f();
    COUNTED.with(|c| c.set(false));
    (r, ALLOCATIONS.load(Ordering::SeqCst) - before)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTED.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn instantiate(info: &fmu_core::model::ModelInfo, parameters: &[(u32, f64)]) -> Component {
    let g = CString::new(guid(info)).unwrap();
    // No logger: the struct is required, its logger is not.
    let functions = CallbackFunctions { logger: None, allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() };
    unsafe {
        let c = fmi2Instantiate(c"x".as_ptr(), 1, g.as_ptr(), std::ptr::null(), &functions, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        for (vr, x) in parameters {
            assert_eq!(fmi2SetReal(c, vr, 1, x), 0);
        }
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        c
    }
}

#[test]
fn closed_loop_steps_do_not_allocate() {
    let pitch = closed_loop_without_allocation(&[]);
    // The loop really ran: at t = 12 s the pitch follows 40° sin(2π·0.05·t).
    let reference = 40f64.to_radians() * (2.0 * std::f64::consts::PI * 0.05 * 11.999).sin();
    assert!((pitch - reference).abs() < 2e-4, "pitch {pitch} vs reference {reference}");
}

/// The plant's six-state path with every hardware-like effect on allocates no more.
#[test]
fn closed_loop_steps_with_plant_effects_do_not_allocate() {
    let effects = [
        (helicopter::MOTOR_TIME_CONSTANT[0], 0.03),
        (helicopter::MOTOR_TIME_CONSTANT[1], 0.03),
        (helicopter::THRUST_NONLINEARITY, 0.3),
        (helicopter::COULOMB_PITCH, 0.1),
        (helicopter::COULOMB_YAW, 0.1),
    ];
    let pitch = closed_loop_without_allocation(&effects);
    // The loop still tracks, less closely with the lags and the friction.
    let reference = 40f64.to_radians() * (2.0 * std::f64::consts::PI * 0.05 * 11.999).sin();
    assert!((pitch - reference).abs() < 2e-2, "pitch {pitch} vs reference {reference}");
}

/// 12 s of the paper's closed loop at 1 ms with the plant's `parameters`, counting heap
/// allocations on the step path (none allowed); the pitch at the end.
fn closed_loop_without_allocation(parameters: &[(u32, f64)]) -> f64 {
    let plant = instantiate(&helicopter::INFO, parameters);
    let ctrl = instantiate(&controller::INFO, &[]);
    let plant_out = [helicopter::PITCH, helicopter::YAW, helicopter::PITCH_RATE, helicopter::YAW_RATE];
    let ctrl_in = [controller::PITCH, controller::YAW, controller::PITCH_RATE, controller::YAW_RATE];
    let (plant_in, ctrl_out) = ([helicopter::U1, helicopter::U2], controller::U);
    let mut x = [0.0; 4];
    let mut u = [0.0; 2];
    let mut flag = [0];
    let h = 1e-3;
    let ((), during) = counting(|| for k in 0..12_000 {
        let t = k as f64 * h;
        unsafe {
            assert_eq!(fmi2GetReal(plant, plant_out.as_ptr(), 4, x.as_mut_ptr()), 0);
            assert_eq!(fmi2SetReal(ctrl, ctrl_in.as_ptr(), 4, x.as_ptr()), 0);
            assert_eq!(fmi2GetReal(ctrl, ctrl_out.as_ptr(), 2, u.as_mut_ptr()), 0);
            assert_eq!(fmi2SetReal(plant, plant_in.as_ptr(), 2, u.as_ptr()), 0);
            assert_eq!(fmi2GetBoolean(ctrl, &controller::EXTERNAL_REFERENCE, 1, flag.as_mut_ptr()), 0);
            assert_eq!(fmi2DoStep(plant, t, h, 1), 0);
            assert_eq!(fmi2DoStep(ctrl, t, h, 1), 0);
        }
    });
    assert_eq!(during, 0, "{during} heap allocations on the step path");
    unsafe {
        fmi2FreeInstance(plant);
        fmi2FreeInstance(ctrl);
    }
    x[0]
}

/// The 3-FMU loop with every effect of AeroDAQ on: the noise generator, the filter and the
/// 100-sample delay line are fixed arrays, so its steps allocate nothing either.
#[test]
fn the_loop_through_the_daq_with_every_effect_on_does_not_allocate() {
    let plant = instantiate(&helicopter::INFO, &[]);
    let ctrl = instantiate(&controller::INFO, &[]);
    let acq = instantiate(&daq::INFO, &[
        (daq::VOLTAGE_LIMIT, 24.0), (daq::ENCODER_COUNTS, 2048.0), (daq::YAW_ENCODER_COUNTS, 4096.0),
        (daq::RATE_FILTER_CUTOFF, 50.0), (daq::NOISE_ANGLE_STD, 1e-4), (daq::NOISE_RATE_STD, 1e-3),
        (daq::NOISE_SEED, 3.0), (daq::DELAY_SAMPLES, daq::MAX_DELAY as f64),
    ]);
    let plant_out = [helicopter::PITCH, helicopter::YAW, helicopter::PITCH_RATE, helicopter::YAW_RATE];
    let ctrl_in = [controller::PITCH, controller::YAW, controller::PITCH_RATE, controller::YAW_RATE];
    let (mut x, mut m, mut q, mut u) = ([0.0; 4], [0.0; 4], [0.0; 2], [0.0; 2]);
    let h = 1e-3;
    let ((), during) = counting(|| for k in 0..3_000 {
        let t = k as f64 * h;
        unsafe {
            assert_eq!(fmi2GetReal(plant, plant_out.as_ptr(), 4, x.as_mut_ptr()), 0);
            assert_eq!(fmi2SetReal(acq, daq::TRUE.as_ptr(), 4, x.as_ptr()), 0);
            assert_eq!(fmi2GetReal(acq, daq::MEAS.as_ptr(), 4, m.as_mut_ptr()), 0);
            assert_eq!(fmi2SetReal(ctrl, ctrl_in.as_ptr(), 4, m.as_ptr()), 0);
            assert_eq!(fmi2GetReal(ctrl, controller::U.as_ptr(), 2, q.as_mut_ptr()), 0);
            assert_eq!(fmi2SetReal(acq, daq::U_CMD.as_ptr(), 2, q.as_ptr()), 0);
            assert_eq!(fmi2GetReal(acq, daq::U.as_ptr(), 2, u.as_mut_ptr()), 0);
            assert_eq!(fmi2SetReal(plant, [helicopter::U1, helicopter::U2].as_ptr(), 2, u.as_ptr()), 0);
            assert_eq!(fmi2DoStep(ctrl, t, h, 1), 0);
            assert_eq!(fmi2DoStep(acq, t, h, 1), 0);
            assert_eq!(fmi2DoStep(plant, t, h, 1), 0);
        }
    });
    assert_eq!(during, 0, "{during} heap allocations on the step path");
    assert!(m[0] != x[0], "the measurement is delayed and quantized");
    unsafe {
        fmi2FreeInstance(plant);
        fmi2FreeInstance(ctrl);
        fmi2FreeInstance(acq);
    }
}
