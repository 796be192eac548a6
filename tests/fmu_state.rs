//! FMU state through the C ABI: saved and restored in the same process and in a fresh one, the
//! continuation is bit-identical; bad bytes and foreign states are refused.

mod common;
use common::*;
use std::ffi::c_void;

const H: f64 = 1e-3;

fn save(fmi: &Fmi, c: Component) -> *mut c_void {
    let mut s = std::ptr::null_mut();
    assert_eq!(unsafe { (fmi.get_fmu_state)(c, &mut s) }, OK);
    assert!(!s.is_null());
    s
}

fn bytes(fmi: &Fmi, c: Component, s: *mut c_void) -> Vec<u8> {
    let mut n = 0;
    unsafe {
        assert_eq!((fmi.serialized_fmu_state_size)(c, s, &mut n), OK);
        let mut b = vec![0u8; n];
        assert_eq!((fmi.serialize_fmu_state)(c, s, b.as_mut_ptr() as *mut _, n), OK);
        b
    }
}

fn run(lp: &mut Loop, steps: usize) {
    for _ in 0..steps {
        lp.step(H);
    }
}

#[test]
fn save_restore_continues_bit_identically() {
    let fmi = Fmi::load();
    let mut lp = Loop::new(&fmi, 201, 1.0);
    run(&mut lp, 2000);
    let (sp, sc) = (save(&fmi, lp.plant), save(&fmi, lp.ctrl));
    let t_saved = lp.t;
    run(&mut lp, 1500);
    let first = lp.snapshot();
    unsafe {
        assert_eq!((fmi.set_fmu_state)(lp.plant, sp), OK);
        assert_eq!((fmi.set_fmu_state)(lp.ctrl, sc), OK);
    }
    lp.t = t_saved;
    run(&mut lp, 1500);
    assert_eq!(lp.snapshot(), first, "continuation after fmi2SetFMUstate differs");

    // Serialized into a fresh pair of instances of this process.
    let (bp, bc) = (bytes(&fmi, lp.plant, sp), bytes(&fmi, lp.ctrl, sc));
    let mut other = Loop::new(&fmi, 202, 1.0);
    for (c, b) in [(other.plant, &bp), (other.ctrl, &bc)] {
        let mut s = std::ptr::null_mut();
        unsafe {
            assert_eq!((fmi.deserialize_fmu_state)(c, b.as_ptr() as *const _, b.len(), &mut s), OK);
            assert_eq!((fmi.set_fmu_state)(c, s), OK);
            assert_eq!((fmi.free_fmu_state)(c, &mut s), OK);
            assert!(s.is_null(), "fmi2FreeFMUstate clears the pointer");
        }
    }
    other.t = t_saved;
    run(&mut other, 1500);
    assert_eq!(other.snapshot(), first, "continuation after deserialization differs");

    // In a fresh process: this test binary, run again for the child test below.
    let dir = std::env::temp_dir().join(format!("aero-fmu-state-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("plant.bin"), &bp).unwrap();
    std::fs::write(dir.join("ctrl.bin"), &bc).unwrap();
    std::fs::write(dir.join("t"), t_saved.to_bits().to_string()).unwrap();
    let status = common::this_test_again()
        .args(["--exact", "child_continues_from_serialized_state", "--include-ignored", "--nocapture"])
        .env("AERO_FMU_STATE_DIR", &dir)
        .status()
        .unwrap();
    assert!(status.success());
    let child: Vec<u64> = std::fs::read_to_string(dir.join("result")).unwrap().split_whitespace().map(|s| s.parse().unwrap()).collect();
    assert_eq!(child, first, "continuation in a fresh process differs");
    std::fs::remove_dir_all(&dir).ok();

    unsafe {
        let (mut sp, mut sc) = (sp, sc);
        assert_eq!((fmi.free_fmu_state)(lp.plant, &mut sp), OK);
        assert_eq!((fmi.free_fmu_state)(lp.ctrl, &mut sc), OK);
    }
    lp.free();
    other.free();
}

#[test]
#[ignore = "run by save_restore_continues_bit_identically in a child process"]
fn child_continues_from_serialized_state() {
    let Ok(dir) = std::env::var("AERO_FMU_STATE_DIR") else { return };
    let dir = std::path::PathBuf::from(dir);
    let fmi = Fmi::load();
    let mut lp = Loop::new(&fmi, 203, 1.0);
    for (c, f) in [(lp.plant, "plant.bin"), (lp.ctrl, "ctrl.bin")] {
        let b = std::fs::read(dir.join(f)).unwrap();
        let mut s = std::ptr::null_mut();
        unsafe {
            assert_eq!((fmi.deserialize_fmu_state)(c, b.as_ptr() as *const _, b.len(), &mut s), OK);
            assert_eq!((fmi.set_fmu_state)(c, s), OK);
            assert_eq!((fmi.free_fmu_state)(c, &mut s), OK);
        }
    }
    lp.t = f64::from_bits(std::fs::read_to_string(dir.join("t")).unwrap().parse().unwrap());
    run(&mut lp, 1500);
    let text: Vec<String> = lp.snapshot().iter().map(|x| x.to_string()).collect();
    std::fs::write(dir.join("result"), text.join(" ")).unwrap();
    lp.free();
}

#[test]
fn get_state_reuses_the_state_it_is_handed() {
    let fmi = Fmi::load();
    let mut lp = Loop::new(&fmi, 204, 0.0);
    let s = save(&fmi, lp.ctrl);
    run(&mut lp, 10);
    let mut again = s;
    unsafe { assert_eq!((fmi.get_fmu_state)(lp.ctrl, &mut again), OK) };
    assert_eq!(again, s, "the same object is refilled");
    let mut s = s;
    unsafe {
        assert_eq!((fmi.free_fmu_state)(lp.ctrl, &mut s), OK);
        let mut null: *mut c_void = std::ptr::null_mut();
        assert_eq!((fmi.free_fmu_state)(lp.ctrl, &mut null), OK, "freeing NULL is a no-op");
        assert_eq!((fmi.free_fmu_state)(lp.ctrl, std::ptr::null_mut()), OK);
        assert_eq!((fmi.set_fmu_state)(lp.ctrl, std::ptr::null_mut()), ERROR);
    }
    lp.free();
}

#[test]
fn every_truncation_and_corruption_of_the_bytes_is_refused() {
    let fmi = Fmi::load();
    let mut lp = Loop::new(&fmi, 205, 1.0);
    run(&mut lp, 100);
    let sc = save(&fmi, lp.ctrl);
    let good = bytes(&fmi, lp.ctrl, sc);
    let before = lp.snapshot();
    let try_bytes = |b: &[u8], c: Component| {
        let mut s = std::ptr::null_mut();
        let r = unsafe { (fmi.deserialize_fmu_state)(c, b.as_ptr() as *const _, b.len(), &mut s) };
        (r, s)
    };
    for n in 0..good.len() {
        let (r, s) = try_bytes(&good[..n], lp.ctrl);
        assert_eq!(r, ERROR, "truncated to {n} bytes");
        assert!(s.is_null());
    }
    for i in 0..good.len() {
        let mut b = good.clone();
        b[i] = b[i].wrapping_add(1);
        assert_eq!(try_bytes(&b, lp.ctrl).0, ERROR, "byte {i} changed");
    }
    // A state of the plant is refused by the controller, as bytes and as an object.
    let sp = save(&fmi, lp.plant);
    let plant_bytes = bytes(&fmi, lp.plant, sp);
    assert_eq!(try_bytes(&plant_bytes, lp.ctrl).0, ERROR);
    unsafe { assert_eq!((fmi.set_fmu_state)(lp.ctrl, sp), ERROR) };
    assert_eq!(lp.snapshot(), before, "refused states change nothing");
    assert!(messages(205).iter().any(|m| m.2.contains("another model")));
    let (mut sp, mut sc) = (sp, sc);
    unsafe {
        (fmi.free_fmu_state)(lp.plant, &mut sp);
        (fmi.free_fmu_state)(lp.ctrl, &mut sc);
    }
    lp.free();
}
