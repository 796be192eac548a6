//! Numerical faults, many instances, many threads — through the real shared library.

mod common;
use aero_models::{controller, helicopter};
use common::*;

#[test]
fn a_step_that_cannot_be_completed_is_discarded_with_the_last_good_values() {
    let fmi = Fmi::load();
    let env = 301;
    let c = fmi.instantiate_cs("Helicopter2DOF", env);
    fmi.initialize(c, 0.0);
    unsafe {
        assert_eq!(fmi.set(c, helicopter::U1, 2.0), OK);
        assert_eq!((fmi.do_step)(c, 0.0, 0.5, 1), OK);
        let good = [helicopter::PITCH, helicopter::YAW, helicopter::PITCH_RATE, helicopter::YAW_RATE].map(|vr| fmi.get(c, vr));
        // A voltage this large makes the state overflow within the step.
        assert_eq!(fmi.set(c, helicopter::U1, 1e300), OK);
        assert_eq!((fmi.do_step)(c, 0.5, 0.5, 1), DISCARD);
        let after = [helicopter::PITCH, helicopter::YAW, helicopter::PITCH_RATE, helicopter::YAW_RATE].map(|vr| fmi.get(c, vr));
        assert_eq!(after, good, "values stay those of the last good point");
        let mut t = f64::NAN;
        assert_eq!((fmi.get_real_status)(c, 2, &mut t), OK);
        assert_eq!(t, 0.5, "fmi2LastSuccessfulTime");
        // StepFailed: no further step, but terminate and reset are allowed.
        assert_eq!((fmi.do_step)(c, 0.5, 0.5, 1), ERROR);
        assert_eq!((fmi.terminate)(c), OK);
        assert_eq!((fmi.reset)(c), OK);
        (fmi.free_instance)(c);
    }
    let msgs = messages(env);
    assert!(msgs.iter().any(|m| m.0 == DISCARD && m.1 == "logStatusDiscard" && m.2.contains("t = 0.5")), "{msgs:#?}");
}

#[test]
fn det_b_hat_below_its_minimum_is_discarded() {
    let fmi = Fmi::load();
    let c = fmi.instantiate_cs("QuantizedAdaptiveController", 302);
    // Let det B̂ shrink freely: wide box, fast adaptation, and the minimum at det B̂(0).
    let det0 = 0.0506 * 0.081 + 0.0506 * 0.0645;
    fmi.initialize_with(c, 0.0, &[(controller::DET_B_MIN, det0 * 0.999), (controller::HAT_MIN[5], 1e-6), (controller::GAMMA[5], 100.0), (controller::GAMMA[6], 100.0)]);
    unsafe {
        // A large pitch error: z3 > 0 and u1 < 0 drive β̂11 down (eq. 26).
        assert_eq!(fmi.set(c, controller::PITCH, 0.5), OK);
        let mut t = 0.0;
        let mut last = OK;
        while t < 1.0 && last == OK {
            last = (fmi.do_step)(c, t, 1e-3, 1);
            if last == OK {
                t += 1e-3;
            }
        }
        assert_eq!(last, DISCARD);
        assert!(fmi.get(c, controller::DET_B_HAT) >= det0 * 0.999);
        let mut lt = f64::NAN;
        assert_eq!((fmi.get_real_status)(c, 2, &mut lt), OK);
        assert_eq!(lt, t);
        (fmi.free_instance)(c);
    }
}

/// The memory the process holds for its objects, in KiB. Linux (glibc): what malloc has handed
/// out and not had back (mallinfo2: in-use chunks plus mmapped blocks), which counts the
/// library's allocations and nothing of the machine around the process -- under qemu-user the
/// resident set is mostly the emulator's translation cache, which grows as it runs. Elsewhere
/// (Windows, where tests/platforms/rust-tests.sh runs this under wine, whose /proc the path
/// reaches): the resident set.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn memory_kib() -> usize {
    // SAFETY: mallinfo2 only reads the allocator's statistics.
    let m = unsafe { libc::mallinfo2() };
    (m.uordblks + m.hblkhd) / 1024
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn memory_kib() -> usize {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: usize = s.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4
}

#[test]
fn ten_thousand_instantiate_free_cycles_leave_the_memory_in_use_flat() {
    let fmi = Fmi::load();
    let cycle = |k: usize| {
        let id = ["Helicopter2DOF", "QuantizedAdaptiveController", "AeroDAQ"][k % 3];
        let c = fmi.instantiate_cs(id, 0);
        assert!(!c.is_null());
        fmi.initialize(c, 0.0);
        unsafe {
            assert_eq!((fmi.do_step)(c, 0.0, 1e-3, 1), OK);
            let mut s = std::ptr::null_mut();
            assert_eq!((fmi.get_fmu_state)(c, &mut s), OK);
            assert_eq!((fmi.free_fmu_state)(c, &mut s), OK);
            (fmi.free_instance)(c);
        }
    };
    for k in 0..1000 {
        cycle(k);
    }
    let warm = memory_kib();
    for k in 0..10_000 {
        cycle(k);
    }
    let grown = memory_kib().saturating_sub(warm);
    eprintln!("memory in use: {warm} KiB after warm-up, grew by {grown} KiB over 10 000 cycles");
    // A leak of one instance (1 to 4 KiB) per cycle would add 10 MiB or more.
    assert!(grown < 512, "memory in use grew by {grown} KiB over 10 000 cycles");
}

#[test]
fn sixteen_instances_on_eight_threads_match_sequential_runs() {
    let fmi = Fmi::load();
    let run = |l: f64| -> Vec<u64> {
        let mut lp = Loop::new(&fmi, 0, l);
        for _ in 0..3000 {
            lp.step(1e-3);
        }
        let s = lp.snapshot();
        lp.free();
        s
    };
    let ls: Vec<f64> = (0..8).map(|k| k as f64 * 0.25).collect();
    let sequential: Vec<Vec<u64>> = ls.iter().map(|&l| run(l)).collect();
    // Eight threads, each driving one plant and one controller: 16 instances at once.
    let parallel: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = ls.iter().map(|&l| s.spawn(move || run(l))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(parallel, sequential);
}
