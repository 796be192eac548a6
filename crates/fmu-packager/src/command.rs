//! The packaging command of a project: its arguments, the libraries it reads, the FMUs it
//! writes. A project's `main` names its library and its models, and may add archives of its own
//! made from the FMUs (SSP systems).

use crate::{Binary, Fmi, LINUX_AARCH64, LINUX_X86_64, Package, WINDOWS_X86_64, Written};
use fmu_core::model::ModelInfo;
use std::path::{Path, PathBuf};

/// What a project tells the command.
pub struct Project {
    /// The command's name, for its messages.
    pub command: &'static str,
    /// The cdylib's crate name as a file name (`libNAME.so`, `NAME.dll`).
    pub library: &'static str,
    pub models: &'static [&'static ModelInfo],
    /// The default of `--descriptions`, relative to the working directory.
    pub descriptions: Option<&'static str>,
    /// Run after the FMUs of each version are written, with their directory and bytes.
    pub after: fn(Fmi, &Path, &Written) -> Result<(), String>,
}

const USAGE: &str = "[--lib PATH] [--win-lib PATH | --no-win] [--aarch64-lib PATH | --no-aarch64] [--out DIR] [--descriptions DIR]";

/// The command of a library that needs nothing beyond its FMUs: `main` with the defaults
/// (no committed descriptions, no other archives).
pub fn package(library: &'static str, models: &'static [&'static ModelInfo]) {
    main(&Project { command: "package", library, models, descriptions: None, after: |_, _, _| Ok(()) });
}

/// Parse the arguments, write every FMU of both versions and the project's own archives; on a
/// failure print it and exit with status 1.
pub fn main(project: &Project) {
    if let Err(e) = run(project, std::env::args().skip(1)) {
        eprintln!("{}: {e}", project.command);
        std::process::exit(1);
    }
}

/// `main` without the exit: the arguments are those after the command's name.
///
/// `--no-win` and `--no-aarch64` leave that platform's binary out. Defaults, relative to the
/// working directory: `--lib target/release/lib<library>.so`,
/// `--win-lib target/win64/x86_64-pc-windows-gnu/release/<library>.dll` (where a
/// `--target-dir target/win64` build for `x86_64-pc-windows-gnu` puts it),
/// `--aarch64-lib target/aarch64/aarch64-unknown-linux-gnu/release/lib<library>.so` (the same
/// for `--target-dir target/aarch64`), `--out target/fmu`.
pub fn run(project: &Project, args: impl IntoIterator<Item = String>) -> Result<(), String> {
    let mut lib = PathBuf::from(format!("target/release/lib{}.so", project.library));
    let mut win_lib = PathBuf::from(format!("target/win64/x86_64-pc-windows-gnu/release/{}.dll", project.library));
    let mut aarch64_lib = PathBuf::from(format!("target/aarch64/aarch64-unknown-linux-gnu/release/lib{}.so", project.library));
    let mut out = PathBuf::from("target/fmu");
    let mut descriptions = project.descriptions.map(PathBuf::from);
    let (mut windows, mut aarch64) = (true, true);
    let mut args = args.into_iter();
    while let Some(a) = args.next() {
        let mut value = || args.next().map(PathBuf::from).ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--lib" => lib = value()?,
            "--win-lib" => win_lib = value()?,
            "--aarch64-lib" => aarch64_lib = value()?,
            "--out" => out = value()?,
            "--descriptions" => descriptions = Some(value()?),
            // For a first FMU before the cross toolchains are set up.
            "--no-win" => windows = false,
            "--no-aarch64" => aarch64 = false,
            _ => return Err(format!("unknown argument {a}; usage: {} {USAGE}", project.command)),
        }
    }
    let mut binaries = vec![Binary::read(&LINUX_X86_64, &lib, "cargo build --release")?];
    if windows {
        binaries.push(Binary::read(&WINDOWS_X86_64, &win_lib, "cargo build --release --target x86_64-pc-windows-gnu")?);
    }
    if aarch64 {
        binaries.push(Binary::read(&LINUX_AARCH64, &aarch64_lib, "cargo build --release --target aarch64-unknown-linux-gnu")?);
    }
    let package = Package { models: project.models, binaries, out, descriptions };
    for fmi in Fmi::BOTH {
        let written = package.write(fmi)?;
        (project.after)(fmi, &package.out.join(fmi.folder()), &written)?;
    }
    Ok(())
}
