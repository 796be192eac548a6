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
    /// The file format and the processor its libraries are built for.
    pub machine: Machine,
}

/// A library's file format and the processor it runs on, as its header says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Machine {
    /// ELF, little-endian, 64-bit, with this `e_machine`.
    Elf(u16),
    /// PE (a DLL), 64-bit, with this COFF `Machine`.
    Pe(u16),
}

impl Machine {
    /// What the first bytes of a library say it is; None for neither format.
    pub fn of(bytes: &[u8]) -> Option<Machine> {
        let u16_at = |i: usize| bytes.get(i..i + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
        if bytes.starts_with(b"\x7fELF") {
            // EI_CLASS 2 (64-bit), EI_DATA 1 (little-endian); e_machine at 18.
            return (bytes.get(4..6) == Some(&[2, 1][..])).then(|| u16_at(18)).flatten().map(Machine::Elf);
        }
        if bytes.starts_with(b"MZ") {
            // The PE header's offset at 0x3c; "PE\0\0", then the COFF header's Machine.
            let pe = bytes.get(0x3c..0x40).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)?;
            return (bytes.get(pe..pe + 4) == Some(&b"PE\0\0"[..])).then(|| u16_at(pe + 4)).flatten().map(Machine::Pe);
        }
        None
    }
}

/// x86-64 Linux: `linux64` in FMI 2.0, `x86_64-linux` in FMI 3.0.
pub const LINUX_X86_64: Platform = Platform { folders: ["linux64", "x86_64-linux"], extension: "so", machine: Machine::Elf(62) };
/// x86-64 Windows: `win64` in FMI 2.0, `x86_64-windows` in FMI 3.0.
pub const WINDOWS_X86_64: Platform = Platform { folders: ["win64", "x86_64-windows"], extension: "dll", machine: Machine::Pe(0x8664) };
/// 64-bit ARM Linux: `aarch64-linux` in both versions. FMI 2.0.4 §2.3 names folders for x86
/// only (`linux64` is 64-bit x86) and has other platforms use the FMI 3.0 platform tuples.
pub const LINUX_AARCH64: Platform = Platform { folders: ["aarch64-linux", "aarch64-linux"], extension: "so", machine: Machine::Elf(183) };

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
        let found = Machine::of(&bytes);
        if found != Some(platform.machine) {
            let found = found.map_or("neither an ELF nor a PE library".to_string(), |m| format!("{m:?}"));
            return Err(format!("{} is not a library for {name} ({:?}): its header says {found}", path.display(), platform.machine));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The first bytes of a 64-bit little-endian ELF for `machine`, as a linker writes them.
    fn elf(machine: u16) -> Vec<u8> {
        let mut b = vec![0u8; 64];
        b[..4].copy_from_slice(b"\x7fELF");
        (b[4], b[5], b[6]) = (2, 1, 1); // ELFCLASS64, ELFDATA2LSB, EV_CURRENT
        b[16] = 3; // ET_DYN
        b[18..20].copy_from_slice(&machine.to_le_bytes());
        b
    }

    /// A DLL's DOS stub pointing at a PE header for `machine`.
    fn pe(machine: u16) -> Vec<u8> {
        let mut b = vec![0u8; 0x100];
        b[..2].copy_from_slice(b"MZ");
        b[0x3c..0x40].copy_from_slice(&0x80u32.to_le_bytes());
        b[0x80..0x84].copy_from_slice(b"PE\0\0");
        b[0x84..0x86].copy_from_slice(&machine.to_le_bytes());
        b
    }

    fn read(platform: &'static Platform, bytes: &[u8], name: &str) -> Result<Binary, String> {
        let path = std::env::temp_dir().join(format!("fmu-packager-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let r = Binary::read(platform, &path, "cargo build");
        std::fs::remove_file(&path).unwrap();
        r
    }

    #[test]
    fn a_library_is_taken_only_for_the_processor_of_its_platform() {
        assert_eq!(Machine::of(&elf(183)), Some(Machine::Elf(183)));
        assert_eq!(Machine::of(&pe(0x8664)), Some(Machine::Pe(0x8664)));
        assert!(read(&LINUX_AARCH64, &elf(183), "arm").is_ok());
        assert!(read(&LINUX_X86_64, &elf(62), "x86").is_ok());
        assert!(read(&WINDOWS_X86_64, &pe(0x8664), "win").is_ok());
        // The x86-64 library where the aarch64 one belongs, and the reverse.
        let e = read(&LINUX_AARCH64, &elf(62), "x86-as-arm").err().unwrap();
        assert!(e.contains("is not a library for aarch64-linux") && e.contains("Elf(62)"), "{e}");
        assert!(read(&LINUX_X86_64, &elf(183), "arm-as-x86").is_err());
        // A 32-bit ELF, a big-endian one, a 32-bit ARM DLL, a DLL for Linux, a text file.
        let mut elf32 = elf(183);
        elf32[4] = 1;
        assert!(read(&LINUX_AARCH64, &elf32, "elf32").is_err());
        let mut big = elf(183);
        big[5] = 2;
        assert!(read(&LINUX_AARCH64, &big, "big").is_err());
        assert!(read(&WINDOWS_X86_64, &pe(0x1c4), "arm-dll").is_err());
        assert!(read(&LINUX_AARCH64, &pe(0x8664), "dll").is_err());
        let e = read(&LINUX_AARCH64, b"not a library", "text").err().unwrap();
        assert!(e.contains("neither an ELF nor a PE"), "{e}");
        // Truncated headers are refused, not read past their end.
        assert_eq!(Machine::of(&elf(183)[..10]), None);
        assert_eq!(Machine::of(&pe(0x8664)[..0x82]), None);
    }

    #[test]
    fn a_missing_library_says_how_to_build_it() {
        let e = Binary::read(&LINUX_AARCH64, Path::new("/nonexistent/libx.so"), "cargo build --target aarch64-unknown-linux-gnu").err().unwrap();
        assert!(e.contains("aarch64-linux library /nonexistent/libx.so") && e.contains("cargo build --target aarch64-unknown-linux-gnu") && e.contains("no FMU is written"), "{e}");
    }
}
