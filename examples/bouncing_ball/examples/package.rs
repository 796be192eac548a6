//! `cargo run --release --example package-bouncing-ball -- --out DIR`: the FMUs of this library (see
//! `fmu_packager::command` for the options).

fn main() {
    fmu_packager::command::package("bouncing_ball", bouncing_ball::MODELS);
}
