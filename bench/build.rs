fn main() {
    println!("cargo::rerun-if-changed=c");
    let mut build = cc::Build::new();
    // -O2 whatever the cargo profile: the baselines stand for a C FMU built the usual way.
    build
        .files(["c/plant.c", "c/controller.c"])
        .include("c")
        .std("c99")
        .opt_level(2)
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
