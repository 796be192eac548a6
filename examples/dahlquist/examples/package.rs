//! `cargo run --release --example package-dahlquist -- --out DIR`: the FMUs of this library (see
//! `fmu_packager::command` for the options).

fn main() {
    fmu_packager::command::package("dahlquist", dahlquist::MODELS);
}
