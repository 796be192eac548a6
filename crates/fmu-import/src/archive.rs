//! An .fmu as an importer receives it: the zip archive unpacked into a private directory and
//! its FMI 2.0 modelDescription.xml read for what a Co-Simulation master needs (identity, the
//! binary's name, the variables). The binary itself is opened with [`crate::Library`].

use crate::Error;
use serde::Deserialize;
use std::collections::HashMap;
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The `binaries/` folder of this platform, and the file name ending of its binaries.
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
pub const PLATFORM: (&str, &str) = ("linux64", ".so");
#[cfg(all(windows, target_arch = "x86_64"))]
pub const PLATFORM: (&str, &str) = ("win64", ".dll");
#[cfg(all(target_os = "macos", target_arch = "x86_64"))]
pub const PLATFORM: (&str, &str) = ("darwin64", ".dylib");
/// FMI 2.0.4 §2.3: the FMI 2.0 folders are for x86; other platforms use FMI 3.0's tuples.
#[cfg(all(target_os = "linux", target_arch = "aarch64"))]
pub const PLATFORM: (&str, &str) = ("aarch64-linux", ".so");

/// The FMI 3.0 platform tuple of this platform (`binaries/<tuple>/`).
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
pub const PLATFORM_TUPLE: &str = "x86_64-linux";
#[cfg(all(windows, target_arch = "x86_64"))]
pub const PLATFORM_TUPLE: &str = "x86_64-windows";
#[cfg(all(target_os = "macos", target_arch = "x86_64"))]
pub const PLATFORM_TUPLE: &str = "x86_64-darwin";
#[cfg(all(target_os = "linux", target_arch = "aarch64"))]
pub const PLATFORM_TUPLE: &str = "aarch64-linux";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

/// A `ScalarVariable` of modelDescription.xml; attributes the standard lets be omitted carry
/// their default.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub kind: Type,
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    pub start: Option<String>,
}

impl Variable {
    /// Whether fmi2Set* may be called on it between instantiation and initialization: the
    /// standard allows exactly the non-constant variables that carry a start value (parameters,
    /// inputs, and outputs or states with initial = exact/approx such as the plant's x(0)).
    pub fn settable_before_initialization(&self) -> bool {
        self.start.is_some() && self.variability != "constant"
    }
}

/// What a Co-Simulation master needs of an FMI 2.0 modelDescription.xml.
#[derive(Debug)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    /// `modelIdentifier` of the `CoSimulation` element: names the binary.
    pub model_identifier: String,
    pub variables: Vec<Variable>,
    by_name: HashMap<String, usize>,
}

#[derive(Deserialize)]
struct XmlDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<XmlCoSimulation>,
    #[serde(rename = "ModelVariables", default)]
    model_variables: XmlModelVariables,
}

#[derive(Deserialize)]
struct XmlCoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
}

#[derive(Deserialize, Default)]
struct XmlModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<XmlScalarVariable>,
}

#[derive(Deserialize)]
struct XmlScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@variability")]
    variability: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real")]
    real: Option<XmlStart>,
    #[serde(rename = "Integer")]
    integer: Option<XmlStart>,
    #[serde(rename = "Boolean")]
    boolean: Option<XmlStart>,
    #[serde(rename = "String")]
    string: Option<XmlStart>,
    #[serde(rename = "Enumeration")]
    enumeration: Option<XmlStart>,
}

#[derive(Deserialize)]
struct XmlStart {
    #[serde(rename = "@start")]
    start: Option<String>,
}

impl ModelDescription {
    pub fn parse(xml: &str) -> Result<ModelDescription, Error> {
        let md: XmlDescription = quick_xml::de::from_str(xml).map_err(|e| Error::new(format!("modelDescription.xml: {e}")))?;
        if md.fmi_version != "2.0" {
            return Err(Error::new(format!("{}: fmiVersion is {:?}; this importer reads FMI 2.0 only", md.model_name, md.fmi_version)));
        }
        let Some(cs) = md.co_simulation else {
            return Err(Error::new(format!("{} is not a Co-Simulation FMU (no CoSimulation element)", md.model_name)));
        };
        let mut variables = Vec::with_capacity(md.model_variables.variables.len());
        for v in md.model_variables.variables {
            let typed = [(Type::Real, v.real), (Type::Integer, v.integer), (Type::Boolean, v.boolean), (Type::String, v.string), (Type::Enumeration, v.enumeration)];
            let mut found = typed.into_iter().filter_map(|(kind, e)| e.map(|e| (kind, e.start)));
            let Some((kind, start)) = found.next() else {
                return Err(Error::new(format!("{}: variable {} has no type element", md.model_name, v.name)));
            };
            variables.push(Variable {
                name: v.name,
                value_reference: v.value_reference,
                kind,
                causality: v.causality.unwrap_or_else(|| "local".into()),
                variability: v.variability.unwrap_or_else(|| "continuous".into()),
                initial: v.initial,
                start,
            });
        }
        let by_name = variables.iter().enumerate().map(|(i, v)| (v.name.clone(), i)).collect();
        Ok(ModelDescription { fmi_version: md.fmi_version, model_name: md.model_name, guid: md.guid, model_identifier: cs.model_identifier, variables, by_name })
    }

    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.by_name.get(name).map(|&i| &self.variables[i])
    }

    /// The variable, or an error naming the model.
    pub fn require(&self, name: &str) -> Result<&Variable, Error> {
        self.variable(name).ok_or_else(|| Error::new(format!("{} has no variable {name:?}", self.model_name)))
    }
}

/// An .fmu unpacked for this platform into a directory of its own, removed when dropped.
/// Whoever opens [`Unpacked::binary`] must close it before dropping this.
pub struct Unpacked {
    pub description: ModelDescription,
    directory: PrivateDir,
}

/// Removed with everything in it when dropped.
struct PrivateDir(PathBuf);

impl Drop for PrivateDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

impl Unpacked {
    /// Unzip `path` and read its model description; every error names the archive. `tag`
    /// names the directory (`<tmp>/<tag>-<stem>-<pid>-<n>`).
    pub fn open(path: &Path, tag: &str) -> Result<Unpacked, Error> {
        let ctx = |e: &dyn Display| Error::new(format!("{}: {e}", path.display()));
        let (directory, xml) = unpack(path, tag)?;
        let unpacked = Unpacked { description: ModelDescription::parse(&xml).map_err(|e| ctx(&e))?, directory };
        let (platform, suffix) = PLATFORM;
        if !unpacked.binary().is_file() {
            return Err(ctx(&format!("no binary binaries/{platform}/{}{suffix}", unpacked.description.model_identifier)));
        }
        Ok(unpacked)
    }

    pub fn directory(&self) -> &Path {
        &self.directory.0
    }

    /// `binaries/<platform>/<modelIdentifier><suffix>`.
    pub fn binary(&self) -> PathBuf {
        let (platform, suffix) = PLATFORM;
        self.directory.0.join("binaries").join(platform).join(format!("{}{suffix}", self.description.model_identifier))
    }

    /// The `fmuResourceLocation` to pass to fmi2Instantiate: the `resources` folder as a URI.
    pub fn resource_location(&self) -> String {
        file_uri(&self.directory.0.join("resources"))
    }
}

/// An .fmu of either version unpacked for this platform, with its description summarised
/// (`crate::summary`), for tests that take any FMU.
pub struct AnyFmu {
    pub summary: crate::summary::Summary,
    directory: PrivateDir,
}

impl AnyFmu {
    /// Unzip `path` and summarise its model description; errors name the archive.
    pub fn open(path: &Path, tag: &str) -> Result<AnyFmu, Error> {
        let ctx = |e: &dyn Display| Error::new(format!("{}: {e}", path.display()));
        let (directory, xml) = unpack(path, tag)?;
        let fmu = AnyFmu { summary: crate::summary::Summary::parse(&xml).map_err(|e| ctx(&e))?, directory };
        if !fmu.binary().is_file() {
            return Err(ctx(&format!("no binary {}", fmu.binary().display())));
        }
        Ok(fmu)
    }

    /// The binary of this platform: `binaries/linux64/` (2.0) or `binaries/x86_64-linux/`
    /// (3.0), and so on.
    pub fn binary(&self) -> PathBuf {
        let (platform, suffix) = PLATFORM;
        let folder = if self.summary.fmi_version == "2.0" { platform } else { PLATFORM_TUPLE };
        self.directory.0.join("binaries").join(folder).join(format!("{}{suffix}", self.summary.model_identifier))
    }

    /// The unpacked FMU's root.
    pub fn directory(&self) -> &Path {
        &self.directory.0
    }
}

/// Unzip `path` for this platform into a new private directory (`<tmp>/<tag>-<stem>-<pid>-<n>`)
/// and read its modelDescription.xml; errors name the archive.
fn unpack(path: &Path, tag: &str) -> Result<(PrivateDir, String), Error> {
    let ctx = |e: &dyn Display| Error::new(format!("{}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| ctx(&e))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| ctx(&e))?;
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let directory = create_private_dir(&format!("{tag}-{stem}"))?;
    extract_for_this_platform(&mut archive, &directory.0).map_err(|e| ctx(&e))?;
    let xml = std::fs::read_to_string(directory.0.join("modelDescription.xml")).map_err(|e| ctx(&e))?;
    Ok((directory, xml))
}

/// A directory of our own (mode 0700 on Unix, created, never reused) so nobody can swap the
/// binary between extraction and loading; a leftover of an earlier process with the same pid is
/// stepped over.
fn create_private_dir(stem: &str) -> Result<PrivateDir, Error> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("{stem}-{}-{n}", std::process::id()));
        // Mutable for the Unix mode only.
        #[cfg_attr(not(unix), allow(unused_mut))]
        let mut builder = std::fs::DirBuilder::new();
        #[cfg(unix)]
        std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
        match builder.create(&dir) {
            Ok(()) => return Ok(PrivateDir(dir)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(Error::new(format!("creating {}: {e}", dir.display()))),
        }
    }
}

/// Unzip `archive` into `dir` as an importer on this platform needs it: everything but the
/// binaries of other platforms (the Windows DLL doubled the time to load the two FMUs on Linux).
/// Entry names are taken through `enclosed_name`, so an archive cannot write outside the
/// directory.
fn extract_for_this_platform(archive: &mut zip::ZipArchive<std::fs::File>, dir: &Path) -> Result<(), String> {
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).map_err(|e| e.to_string())?;
        let Some(name) = entry.enclosed_name() else {
            return Err(format!("entry {} would be written outside the FMU's directory", String::from_utf8_lossy(entry.name_raw())));
        };
        let mut parts = name.components();
        if parts.next().is_some_and(|c| c.as_os_str() == "binaries") && parts.next().is_some_and(|c| c.as_os_str() != PLATFORM.0 && c.as_os_str() != PLATFORM_TUPLE) {
            continue;
        }
        let target = dir.join(&name);
        if entry.is_dir() {
            std::fs::create_dir_all(&target).map_err(|e| format!("{}: {e}", target.display()))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
        let mut out = std::fs::File::create(&target).map_err(|e| format!("{}: {e}", target.display()))?;
        std::io::copy(&mut entry, &mut out).map_err(|e| format!("{}: {e}", target.display()))?;
    }
    Ok(())
}

/// `file://` URI of an absolute path, every byte outside RFC 3986's unreserved set and '/'
/// percent-encoded.
pub fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for &b in path.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn an_entry_outside_the_directory_is_refused_by_its_name() {
        let dir = create_private_dir("fmu-import-test").unwrap();
        let path = dir.0.join("evil.fmu");
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        zip.start_file("../../x", zip::write::SimpleFileOptions::default()).unwrap();
        zip.write_all(b"x").unwrap();
        zip.finish().unwrap();
        let err = AnyFmu::open(&path, "fmu-import-test").err().expect("refused").to_string();
        assert!(err.ends_with("entry ../../x would be written outside the FMU's directory"), "{err}");
    }
}
