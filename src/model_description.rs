//! modelDescription.xml, generated from a model's variable table (serde + quick-xml). The GUID
//! is a hash of the description's own content, so it changes exactly when the interface does.

use crate::logger::CATEGORIES;
use crate::model::ModelInfo;
use crate::variables::{self, Causality, Dependencies, Initial, Type, Variability, Variable};
use serde::Serialize;
use std::sync::OnceLock;

pub const GENERATION_TOOL: &str = concat!("aero-fmu ", env!("CARGO_PKG_VERSION"));

#[derive(Serialize)]
struct FmiModelDescription<'a> {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'a str,
    #[serde(rename = "@guid")]
    guid: &'a str,
    #[serde(rename = "@description")]
    description: &'a str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: usize,
    #[serde(rename = "ModelExchange")]
    model_exchange: ModelExchange<'a>,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation<'a>,
    #[serde(rename = "UnitDefinitions")]
    units: UnitDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    variables: ModelVariables<'a>,
    #[serde(rename = "ModelStructure")]
    structure: ModelStructure,
}

/// The capability flags both interfaces declare; each one says what the implementation does.
#[derive(Serialize, Clone, Copy)]
struct Common<'a> {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'a str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
struct ModelExchange<'a> {
    #[serde(flatten)]
    common: Common<'a>,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: bool,
}

#[derive(Serialize)]
struct CoSimulation<'a> {
    #[serde(flatten)]
    common: Common<'a>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: bool,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<UnitElem>,
}

#[derive(Serialize)]
struct UnitElem {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base: BaseUnit,
    #[serde(rename = "DisplayUnit")]
    display: Vec<DisplayUnit>,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i8>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i8>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i8>,
    #[serde(rename = "@A", skip_serializing_if = "Option::is_none")]
    a: Option<i8>,
    #[serde(rename = "@K", skip_serializing_if = "Option::is_none")]
    k: Option<i8>,
    #[serde(rename = "@mol", skip_serializing_if = "Option::is_none")]
    mol: Option<i8>,
    #[serde(rename = "@cd", skip_serializing_if = "Option::is_none")]
    cd: Option<i8>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i8>,
}

#[derive(Serialize)]
struct DisplayUnit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: String,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
struct Category {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start: String,
    #[serde(rename = "@stopTime")]
    stop: String,
    #[serde(rename = "@stepSize")]
    step: String,
}

#[derive(Serialize)]
struct ModelVariables<'a> {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable<'a>>,
}

#[derive(Serialize)]
struct ScalarVariable<'a> {
    #[serde(rename = "@name")]
    name: &'a str,
    #[serde(rename = "@valueReference")]
    vr: u32,
    #[serde(rename = "@description")]
    description: &'a str,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    ty: TypeElem,
}

#[derive(Serialize)]
enum TypeElem {
    Real(RealElem),
    Boolean(BooleanElem),
}

#[derive(Serialize)]
struct RealElem {
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<usize>,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct BooleanElem {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<bool>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none")]
    outputs: Option<Unknowns>,
    #[serde(rename = "Derivatives", skip_serializing_if = "Option::is_none")]
    derivatives: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Option::is_none")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

/// Reals as the shortest text that reads back to the same double (1e-7, not 0.0000001).
pub fn real_text(x: f64) -> String {
    format!("{x:?}")
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

fn scalar<'a>(info: &ModelInfo, v: &'a Variable) -> ScalarVariable<'a> {
    let ty = match v.ty {
        Type::Real => TypeElem::Real(RealElem {
            derivative: v.derivative_of.map(|state| index_of(info, state)),
            unit: v.unit,
            display_unit: v.display_unit,
            start: v.start.map(real_text),
        }),
        Type::Boolean => TypeElem::Boolean(BooleanElem { start: v.start.map(|s| s != 0.0) }),
    };
    ScalarVariable {
        name: v.name,
        vr: v.vr,
        description: v.description,
        causality: causality(v.causality),
        variability: variability(v.variability),
        initial: v.initial.map(initial),
        ty,
    }
}

fn units(info: &ModelInfo) -> Vec<UnitElem> {
    let nz = |e: i8| (e != 0).then_some(e);
    variables::UNITS
        .iter()
        .filter(|u| info.variables.iter().any(|v| v.unit == Some(u.name)))
        .map(|u| UnitElem {
            name: u.name,
            base: BaseUnit {
                kg: nz(u.base[0]),
                m: nz(u.base[1]),
                s: nz(u.base[2]),
                a: nz(u.base[3]),
                k: nz(u.base[4]),
                mol: nz(u.base[5]),
                cd: nz(u.base[6]),
                rad: nz(u.base[7]),
            },
            display: u.display.iter().map(|&(name, f)| DisplayUnit { name, factor: real_text(f) }).collect(),
        })
        .collect()
}

/// ModelStructure indices are 1-based positions in ModelVariables, which is in vr order.
fn index_of(info: &ModelInfo, vr: u32) -> usize {
    info.variables.iter().position(|v| v.vr == vr).expect("dependency on an unknown value reference") + 1
}

fn unknown(info: &ModelInfo, v: &Variable) -> Unknown {
    Unknown {
        index: index_of(info, v.vr),
        dependencies: match v.dependencies {
            Dependencies::All => None,
            Dependencies::On(vrs) => {
                let mut idx: Vec<usize> = vrs.iter().map(|&vr| index_of(info, vr)).collect();
                idx.sort_unstable();
                Some(idx.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" "))
            }
        },
    }
}

fn unknowns(list: Vec<Unknown>) -> Option<Unknowns> {
    (!list.is_empty()).then_some(Unknowns { unknowns: list })
}

fn structure(info: &ModelInfo) -> ModelStructure {
    let outputs = info.variables.iter().filter(|v| v.causality == Causality::Output).map(|v| unknown(info, v)).collect();
    let derivatives = info.derivatives.iter().map(|&vr| unknown(info, &info.variables[vr as usize])).collect();
    // Outputs and continuous states with initial approx/calculated, calculated parameters and
    // the state derivatives (FMI 2.0 §2.2.8); their dependencies are left out, which means
    // "all knowns".
    let initial_unknowns = info
        .variables
        .iter()
        .filter(|v| {
            let computed = matches!(v.initial, Some(Initial::Approx | Initial::Calculated));
            (computed && (v.causality == Causality::Output || info.states.contains(&v.vr)))
                || v.causality == Causality::CalculatedParameter
                || v.derivative_of.is_some()
        })
        .map(|v| Unknown { index: index_of(info, v.vr), dependencies: None })
        .collect();
    ModelStructure { outputs: unknowns(outputs), derivatives: unknowns(derivatives), initial_unknowns: unknowns(initial_unknowns) }
}

fn render(info: &ModelInfo, guid: &str) -> String {
    let common = Common {
        model_identifier: info.model_identifier,
        needs_execution_tool: false,
        only_once_per_process: false,
        no_memory_functions: true,
        get_set_state: true,
        serialize_state: true,
        directional_derivative: info.directional_derivatives,
    };
    let md = FmiModelDescription {
        fmi_version: "2.0",
        model_name: info.model_identifier,
        guid,
        description: info.description,
        version: env!("CARGO_PKG_VERSION"),
        generation_tool: GENERATION_TOOL,
        naming: "flat",
        event_indicators: info.event_indicators,
        model_exchange: ModelExchange { common, completed_integrator_step_not_needed: true },
        co_simulation: CoSimulation {
            common,
            variable_step: true,
            interpolate_inputs: false,
            max_output_derivative_order: 0,
            asynchronous: false,
        },
        units: UnitDefinitions { units: units(info) },
        log_categories: LogCategories {
            categories: CATEGORIES.iter().map(|&(name, description)| Category { name, description }).collect(),
        },
        default_experiment: DefaultExperiment { start: real_text(0.0), stop: real_text(50.0), step: real_text(1e-3) },
        variables: ModelVariables { variables: info.variables.iter().map(|v| scalar(info, v)).collect() },
        structure: structure(info),
    };
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::with_root(&mut body, Some("fmiModelDescription"))
        .expect("valid root name");
    ser.indent(' ', 2);
    md.serialize(ser).expect("model description serializes");
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
}

/// FNV-1a, 128-bit: a stable content hash without another dependency.
fn fnv1a_128(bytes: &[u8]) -> u128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    bytes.iter().fold(OFFSET, |h, &b| (h ^ b as u128).wrapping_mul(PRIME))
}

fn guid_of(info: &ModelInfo) -> String {
    let h = fnv1a_128(render(info, "").as_bytes());
    let hex = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The model's GUID, computed once per process.
pub fn guid(info: &ModelInfo) -> &'static str {
    static CACHE: [OnceLock<String>; crate::models::ALL.len()] = [const { OnceLock::new() }; crate::models::ALL.len()];
    let slot = crate::models::ALL
        .iter()
        .position(|m| core::ptr::eq(*m, info))
        .expect("model is registered");
    CACHE[slot].get_or_init(|| guid_of(info))
}

/// The complete modelDescription.xml of a model.
pub fn model_description(info: &ModelInfo) -> String {
    render(info, guid(info))
}
