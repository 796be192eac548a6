fn main() {
    println!("cargo::rerun-if-changed=c");
    let mut build = cc::Build::new();
    // -O2 whatever the cargo profile: the baselines stand for a C FMU built the usual way.
    // Functions start on cache lines so that where the linker happens to put them (it moves
    // whenever either file changes) does not move their figures: an edit of controller.c alone
    // once took the plant's loop from 98 to 104 ns and its fmi2SetReal from 6.2 to 8.0 ns.
    build
        .files(["c/plant.c", "c/controller.c"])
        .include("c")
        .std("c99")
        .opt_level(2)
        .flag("-falign-functions=64")
        .warnings(true)
        .extra_warnings(true)
        .warnings_into_errors(true);
    // The report names the compiler, since the baseline's figures depend on it.
    let compiler = build.get_compiler();
    let version = std::process::Command::new(compiler.path())
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.lines().next().map(str::to_owned))
        .unwrap_or_else(|| compiler.path().display().to_string());
    println!("cargo::rustc-env=BENCH_C_COMPILER={version}");
    build.compile("aero_fmu_c_baselines");
    println!("cargo::rustc-link-lib=m");
}
