//! `avx_where_built`: the machine that builds has AVX. `cargo test` runs the tests where it
//! builds them, and libtest has no skip decided at run time, so the test of the AVX step is
//! marked ignored by this cfg on a machine without AVX: reported as a skip, not as a pass.
fn main() {
    println!("cargo::rustc-check-cfg=cfg(avx_where_built)");
    println!("cargo::rerun-if-changed=build.rs");
    // The build script runs on the host; the cfg is for a target of the host's architecture.
    let target_x86_64 = std::env::var("CARGO_CFG_TARGET_ARCH").as_deref() == Ok("x86_64");
    #[cfg(target_arch = "x86_64")]
    let host_avx = std::arch::is_x86_feature_detected!("avx");
    #[cfg(not(target_arch = "x86_64"))]
    let host_avx = false;
    if target_x86_64 && host_avx {
        println!("cargo::rustc-cfg=avx_where_built");
    }
}
