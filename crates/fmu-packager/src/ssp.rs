//! SSP 1.0 archives (`.ssp`) of systems of FMUs: `SystemStructure.ssd` and the FMUs under
//! `resources/`, so that an SSP importer (e.g. libcosim, OMSimulator) runs the system without a
//! hand-written master. Connectors (inputs, outputs and the bound parameters) come from the
//! models' variable tables; parameters are bound inline with an `ssv:ParameterSet`.
//!
//! The co-simulation algorithm is not part of SSP 1.0, so each importer takes it from a vendor
//! annotation of its own, both written from the system's step: libcosim from
//! `osp:FixedStepAlgorithm` in the `ssd:DefaultExperiment`, OMSimulator from
//! `oms:FixedStepMaster` in the system's `ssd:Annotations` (without it OMSimulator cannot tell
//! which kind of system to create and refuses the import).
//!
//! libcosim reads the SSD with boost::property_tree and OMSimulator with pugixml, neither of
//! which resolves namespaces: the element names must carry exactly the prefixes `ssd:`, `ssc:`,
//! `ssv:`, `osp:` and `oms:`, as written here.

use fmu_core::model::ModelInfo;
use fmu_core::model_description::real_text;
use fmu_core::variables::{Causality, Type, Variable};
use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;

/// Namespace of OMSimulator's annotations, as OMSimulator writes it.
pub const OMS_NAMESPACE: &str = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
/// Annotation type OMSimulator looks for; it reads only the first `ssc:Annotation` of the system.
pub const OMS_ANNOTATION_TYPE: &str = "org.openmodelica";
/// OMSimulator's master algorithm for a weakly coupled system with a fixed step.
pub const OMS_MASTER: &str = "oms-ma";
/// OMSimulator's own default tolerances. It hands the relative one to fmi2SetupExperiment, a
/// hint that every aero model ignores (the plant integrates to its parameter
/// `solver_tolerance`), so there they do not change the results.
pub const OMS_TOLERANCE: f64 = 1e-4;

/// A component of a system: its name, its model, the parameters bound to it.
pub type Component = (&'static str, &'static ModelInfo, &'static [(&'static str, f64)]);

/// One SSP system: its name (also the SSD's), its description, the components with their
/// bound parameters, the connections, and the experiment an importer runs.
pub struct System {
    pub name: &'static str,
    pub description: &'static str,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    /// The name of the parameter set that binds each component's parameters.
    pub parameter_set: &'static str,
    pub start_time: f64,
    pub stop_time: f64,
    /// The fixed communication step, given to libcosim and OMSimulator in their annotations.
    pub step_size: f64,
    /// The SSD's `generationTool`.
    pub generation_tool: &'static str,
}

/// Writes the .ssp archive of `system` to `path` with its components' .fmu archives as given
/// (byte for byte), one per model of the system.
pub fn write_ssp(path: &Path, system: &System, fmus: &[(&ModelInfo, Vec<u8>)]) -> Result<(), String> {
    let ssd = system_structure(system)?;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflate = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    // The .fmu files are zip archives already: store them.
    let stored = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let mut entries: Vec<(String, &[u8], SimpleFileOptions)> = vec![("SystemStructure.ssd".into(), ssd.as_bytes(), deflate)];
    for (_, info, _) in &system.components {
        let (_, bytes) = fmus
            .iter()
            .find(|(i, _)| i.model_identifier == info.model_identifier)
            .ok_or(format!("{}: no FMU of {} given", system.name, info.model_identifier))?;
        entries.push((resource(info), bytes, stored));
    }
    for (name, bytes, options) in entries {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}

/// Path of a model's FMU inside the archive.
fn resource(info: &ModelInfo) -> String {
    format!("resources/{}.fmu", info.model_identifier)
}

/// A connection `start_element.start_connector → end_element.end_connector`.
#[derive(Debug, PartialEq)]
pub struct Connection {
    pub start_element: &'static str,
    pub start_connector: &'static str,
    pub end_element: &'static str,
    pub end_connector: &'static str,
}

/// Every output of `from` that `to` has as an input of the same name and type.
pub fn same_name_connections(
    from_name: &'static str,
    from: &ModelInfo,
    to_name: &'static str,
    to: &ModelInfo,
) -> Vec<Connection> {
    from.variables
        .iter()
        .filter(|o| o.causality == Causality::Output)
        .filter(|o| to.variables.iter().any(|i| i.causality == Causality::Input && i.name == o.name && i.ty == o.ty))
        .map(|o| Connection { start_element: from_name, start_connector: o.name, end_element: to_name, end_connector: o.name })
        .collect()
}

fn kind(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "unknown",
    }
}

fn type_element(t: Type) -> &'static str {
    match t {
        Type::Float64 | Type::Float32 => "<ssc:Real/>",
        Type::Int8 | Type::UInt8 | Type::Int16 | Type::UInt16 | Type::Int32 | Type::UInt32 | Type::Int64 | Type::UInt64 => "<ssc:Integer/>",
        Type::Boolean => "<ssc:Boolean/>",
        Type::String => "<ssc:String/>",
        Type::Binary => "<ssc:Binary/>",
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn variable<'a>(info: &'a ModelInfo, name: &str) -> Option<&'a Variable> {
    info.variables.iter().find(|v| v.name == name)
}

/// One `ssd:Component`: connectors for the inputs, the outputs and the bound parameters (in
/// value-reference order), then the parameter binding, if any.
fn component(out: &mut String, name: &str, info: &ModelInfo, parameters: &[(&str, f64)], parameter_set: &str) -> Result<(), String> {
    for (p, _) in parameters {
        let v = variable(info, p).ok_or(format!("{} has no variable {p}", info.model_identifier))?;
        if v.causality != Causality::Parameter || v.ty != Type::Float64 {
            return Err(format!("{}.{p} is not a Real parameter", info.model_identifier));
        }
    }
    out.push_str(&format!(
        "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\" implementation=\"CoSimulation\">\n",
        escape(name),
        escape(&resource(info))
    ));
    out.push_str("        <ssd:Connectors>\n");
    for v in info.variables {
        let bound = parameters.iter().any(|(p, _)| *p == v.name);
        if matches!(v.causality, Causality::Input | Causality::Output) || bound {
            out.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{}\">{}</ssd:Connector>\n",
                escape(v.name),
                kind(v.causality),
                type_element(v.ty)
            ));
        }
    }
    out.push_str("        </ssd:Connectors>\n");
    if !parameters.is_empty() {
        out.push_str("        <ssd:ParameterBindings>\n");
        out.push_str("          <ssd:ParameterBinding>\n");
        out.push_str("            <ssd:ParameterValues>\n");
        out.push_str(&format!("              <ssv:ParameterSet version=\"1.0\" name=\"{}\">\n", escape(parameter_set)));
        out.push_str("                <ssv:Parameters>\n");
        for (p, value) in parameters {
            out.push_str(&format!(
                "                  <ssv:Parameter name=\"{}\"><ssv:Real value=\"{}\"/></ssv:Parameter>\n",
                escape(p),
                real_text(*value)
            ));
        }
        out.push_str("                </ssv:Parameters>\n");
        out.push_str("              </ssv:ParameterSet>\n");
        out.push_str("            </ssd:ParameterValues>\n");
        out.push_str("          </ssd:ParameterBinding>\n");
        out.push_str("        </ssd:ParameterBindings>\n");
    }
    out.push_str("      </ssd:Component>\n");
    Ok(())
}

/// The text of `SystemStructure.ssd` of `system`.
pub fn system_structure(system: &System) -> Result<String, String> {
    let mut s = format!(
        concat!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n",
            "<ssd:SystemStructureDescription version=\"1.0\" name=\"{name}\"",
            " generationTool=\"{tool}\"\n",
            "    xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\"\n",
            "    xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\"\n",
            "    xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"\n",
            "    xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\"\n",
            "    xmlns:oms=\"{oms}\">\n",
            "  <ssd:System name=\"{name}\" description=\"{description}\">\n",
            "    <ssd:Elements>\n",
        ),
        name = escape(system.name),
        tool = escape(system.generation_tool),
        description = escape(system.description),
        oms = OMS_NAMESPACE
    );
    for (name, info, parameters) in &system.components {
        component(&mut s, name, info, parameters, system.parameter_set)?;
    }
    s.push_str("    </ssd:Elements>\n");
    s.push_str("    <ssd:Connections>\n");
    for c in &system.connections {
        s.push_str(&format!(
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
            escape(c.start_element),
            escape(c.start_connector),
            escape(c.end_element),
            escape(c.end_connector)
        ));
    }
    s.push_str("    </ssd:Connections>\n");
    s.push_str("    <ssd:Annotations>\n");
    s.push_str(&format!("      <ssc:Annotation type=\"{OMS_ANNOTATION_TYPE}\">\n"));
    s.push_str("        <oms:Annotations>\n");
    s.push_str("          <oms:SimulationInformation>\n");
    s.push_str(&format!(
        "            <oms:FixedStepMaster description=\"{OMS_MASTER}\" stepSize=\"{}\" absoluteTolerance=\"{}\" relativeTolerance=\"{}\"/>\n",
        real_text(system.step_size),
        real_text(OMS_TOLERANCE),
        real_text(OMS_TOLERANCE)
    ));
    s.push_str("          </oms:SimulationInformation>\n");
    s.push_str("        </oms:Annotations>\n");
    s.push_str("      </ssc:Annotation>\n");
    s.push_str("    </ssd:Annotations>\n");
    s.push_str("  </ssd:System>\n");
    s.push_str(&format!(
        "  <ssd:DefaultExperiment startTime=\"{}\" stopTime=\"{}\">\n",
        real_text(system.start_time),
        real_text(system.stop_time)
    ));
    s.push_str("    <ssd:Annotations>\n");
    s.push_str("      <ssc:Annotation type=\"com.opensimulationplatform\">\n");
    s.push_str(&format!(
        "        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{}\"/></osp:Algorithm>\n",
        real_text(system.step_size)
    ));
    s.push_str("      </ssc:Annotation>\n");
    s.push_str("    </ssd:Annotations>\n");
    s.push_str("  </ssd:DefaultExperiment>\n");
    s.push_str("</ssd:SystemStructureDescription>\n");
    Ok(s)
}

