//! `cargo run --release --example package-van-der-pol -- --out DIR`: the FMUs of this library (see
//! `fmu_packager::command` for the options).

fn main() {
    fmu_packager::command::package("van_der_pol", van_der_pol::MODELS);
}
