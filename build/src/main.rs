//! Packaging: writes `target/fmu/<modelIdentifier>.fmu` (FMI 2.0) and
//! `target/fmu/fmi3/<modelIdentifier>.fmu` (FMI 3.0) for every model — modelDescription.xml
//! generated from the model's variable table, the release library of each platform under the
//! version's platform folder (FMI 2.0 `binaries/linux64/<modelIdentifier>.so`,
//! `binaries/win64/<modelIdentifier>.dll` and `binaries/aarch64-linux/<modelIdentifier>.so`,
//! FMI 3.0 `binaries/x86_64-linux/`, `binaries/x86_64-windows/` and `binaries/aarch64-linux/`;
//! the same three files in both: one library exports the functions of both versions), and
//! `documentation/index.html` — plus `HelicopterLoop.ssp` (plant and controller) and
//! `HelicopterLoopDAQ.ssp` (plant, AeroDAQ, controller) of each version's FMUs, and refreshes
//! the committed copies under `modelDescription/` and `modelDescription/fmi3/`. Every binary is
//! required: an FMU is never written with a platform missing.
//!
//! Usage: aero-fmu-package [--lib PATH] [--win-lib PATH] [--aarch64-lib PATH] [--out DIR] [--descriptions DIR], run
//! from the repository's root (`build/package.sh`); the packaging itself is `fmu-packager`'s.

mod ssp;

use fmu_packager::command::{self, Project};
use fmu_packager::{Fmi, Written};
use std::path::Path;

fn main() {
    command::main(&Project {
        command: "aero-fmu-package",
        library: "aero_fmu",
        models: aero_fmu::MODELS,
        descriptions: Some("modelDescription"),
        after: systems,
    });
}

/// The SSPs of the closed loop, from the FMUs of each version just written.
fn systems(_: Fmi, out: &Path, fmus: &Written) -> Result<(), String> {
    for system in [ssp::helicopter_loop(), ssp::daq_loop()] {
        let path = out.join(format!("{}.ssp", system.name));
        fmu_packager::ssp::write_ssp(&path, &system, fmus)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
