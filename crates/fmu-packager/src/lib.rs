//! Packaging of the models of a shared library built on `fmu-core`: for each model an FMI 2.0
//! `.fmu` and an FMI 3.0 `.fmu`, each with the modelDescription.xml generated from the model's
//! facts, the library of every platform under the version's platform folder, and
//! `documentation/index.html`; and SSP archives of systems of them (`ssp`).
//!
//! The library is the same file in both versions' FMUs: one library exports the functions of
//! both. An FMU is never written with a platform missing or with a file that is not a library
//! of its platform (`Binary::read`).
//!
//! A project's packaging command is a few lines over [`command::run`]:
//!
//! ```ignore
//! fn main() {
//!     fmu_packager::command::main("my_fmus", my_fmus::MODELS, |_version, _out, _fmus| Ok(()));
//! }
//! ```

pub mod command;
pub mod documentation;
pub mod ssp;

use fmu_core::model::ModelInfo;
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

/// A platform the FMUs carry a binary for: its folder in each FMI version, and how its
/// libraries are recognised.
#[derive(Debug, PartialEq, Eq)]
pub struct Platform {
    /// The folder under `binaries/` in FMI 2.0 and in FMI 3.0 (the platform tuple).
    pub folders: [&'static str; 2],
    pub extension: &'static str,
    /// The first bytes of a library of this platform.
    pub magic: &'static [u8],
}

/// x86-64 Linux: `linux64` in FMI 2.0, `x86_64-linux` in FMI 3.0.
pub const LINUX_X86_64: Platform = Platform { folders: ["linux64", "x86_64-linux"], extension: "so", magic: b"\x7fELF" };
/// x86-64 Windows: `win64` in FMI 2.0, `x86_64-windows` in FMI 3.0.
pub const WINDOWS_X86_64: Platform = Platform { folders: ["win64", "x86_64-windows"], extension: "dll", magic: b"MZ" };

/// The FMI version of an FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi {
    V2,
    V3,
}

impl Fmi {
    pub const BOTH: [Fmi; 2] = [Fmi::V2, Fmi::V3];

    fn index(self) -> usize {
        self as usize
    }

    /// The modelDescription.xml of `info` in this version.
    pub fn model_description(self, info: &ModelInfo) -> String {
        match self {
            Fmi::V2 => fmu_core::model_description::model_description(info),
            Fmi::V3 => fmu_core::fmi3::description::model_description(info),
        }
    }

    /// The subfolder of this version's FMUs and committed descriptions ("" for FMI 2.0).
    pub fn folder(self) -> &'static str {
        match self {
            Fmi::V2 => "",
            Fmi::V3 => "fmi3",
        }
    }
}

/// The library built for one platform.
pub struct Binary {
    pub platform: &'static Platform,
    pub bytes: Vec<u8>,
}

impl Binary {
    /// The library at `path`, refused unless it starts as a library of `platform` does;
    /// `how` says how to build it, for the message when it is missing.
    pub fn read(platform: &'static Platform, path: &Path, how: &str) -> Result<Binary, String> {
        let name = platform.folders[1];
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read the {name} library {}: {e} (build it with `{how}`); no FMU is written without it", path.display()))?;
        if !bytes.starts_with(platform.magic) {
            return Err(format!("{} is not a {name} library (it does not start with {:?})", path.display(), platform.magic));
        }
        Ok(Binary { platform, bytes })
    }
}

/// The bytes of the `.fmu` of `info` in version `fmi`: the description, each binary under
/// `binaries/<platform>/<modelIdentifier>.<extension>`, the documentation.
pub fn fmu(info: &ModelInfo, fmi: Fmi, binaries: &[Binary]) -> Result<Vec<u8>, String> {
    let xml = fmi.model_description(info);
    let doc = documentation::index_html(info, fmi);
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let deflate = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let exec = deflate.unix_permissions(0o755);
    let mut entries: Vec<(String, &[u8], SimpleFileOptions)> = vec![("modelDescription.xml".into(), xml.as_bytes(), deflate)];
    for b in binaries {
        let name = format!("binaries/{}/{}.{}", b.platform.folders[fmi.index()], info.model_identifier, b.platform.extension);
        entries.push((name, &b.bytes, exec));
    }
    entries.push(("documentation/index.html".into(), doc.as_bytes(), deflate));
    for (name, bytes, options) in entries {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    Ok(zip.finish().map_err(|e| e.to_string())?.into_inner())
}

/// Where a package goes and what it is made of.
pub struct Package<'a> {
    pub models: &'a [&'static ModelInfo],
    pub binaries: Vec<Binary>,
    /// `<out>/<modelIdentifier>.fmu` (FMI 2.0) and `<out>/fmi3/<modelIdentifier>.fmu`.
    pub out: PathBuf,
    /// Where copies of the descriptions are kept under version control, refreshed when they
    /// differ: `<dir>/<modelIdentifier>.xml` and `<dir>/fmi3/<modelIdentifier>.xml`.
    pub descriptions: Option<PathBuf>,
}

/// The FMUs of one version as written: each model with its archive's bytes.
pub type Written = Vec<(&'static ModelInfo, Vec<u8>)>;

impl Package<'_> {
    /// Write every model's FMU of version `fmi`; returns them, for the SSPs built of them.
    pub fn write(&self, fmi: Fmi) -> Result<Written, String> {
        let out = self.out.join(fmi.folder());
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        let mut written = Vec::new();
        for &info in self.models {
            if let Some(dir) = &self.descriptions {
                let dir = dir.join(fmi.folder());
                std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                let committed = dir.join(format!("{}.xml", info.model_identifier));
                let xml = fmi.model_description(info);
                if std::fs::read_to_string(&committed).ok().as_deref() != Some(xml.as_str()) {
                    std::fs::write(&committed, &xml).map_err(|e| format!("{}: {e}", committed.display()))?;
                    println!("updated {}", committed.display());
                }
            }
            let bytes = fmu(info, fmi, &self.binaries)?;
            let path = out.join(format!("{}.fmu", info.model_identifier));
            std::fs::write(&path, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
            println!("wrote {}", path.display());
            written.push((info, bytes));
        }
        Ok(written)
    }
}
