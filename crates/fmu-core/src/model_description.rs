//! modelDescription.xml, generated from a model's variable table (serde + quick-xml). The GUID
//! is the model's `Token`, a hash of the facts this text is made from.
//!
//! This is the FMI 2.0 description, and what the FMI 3.0 one (`crate::fmi3::description`)
//! shares with it: the root element's frame (`Document`, `Header`, `Shared`: units, log
//! categories, default experiment), the leading interface attributes, the variable attributes,
//! which variables ModelStructure lists (`listed`), the dependency lists and number text.

use crate::logger::CATEGORIES;
use crate::model::ModelInfo;
use crate::variables::{self, Causality, Dependencies, Initial, Type, ValueReference, Variability, Variable};
use serde::Serialize;
use crate::token::Token;

/// The `generationTool` attribute of every description.
pub const GENERATION_TOOL: &str = concat!("fmu-core ", env!("CARGO_PKG_VERSION"));

/// The root element of either FMI version: the attributes (`header`), the version's own two
/// interface elements, what both versions write alike (`shared`), and the version's own
/// variables and structure.
#[derive(Serialize)]
pub(crate) struct Document<'a, Id, Me, Cs, V, S> {
    #[serde(flatten)]
    pub header: Header<'a, Id>,
    #[serde(rename = "ModelExchange", skip_serializing_if = "Option::is_none")]
    pub model_exchange: Option<Me>,
    #[serde(rename = "CoSimulation", skip_serializing_if = "Option::is_none")]
    pub co_simulation: Option<Cs>,
    #[serde(flatten)]
    pub shared: Shared,
    #[serde(rename = "ModelVariables")]
    pub variables: V,
    #[serde(rename = "ModelStructure")]
    pub structure: S,
}

/// The attributes of `<fmiModelDescription>`; `id` is the version's identity attribute (FMI 2.0
/// `guid`, FMI 3.0 `instantiationToken`).
#[derive(Serialize)]
pub(crate) struct Header<'a, Id> {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'a str,
    #[serde(flatten)]
    id: Id,
    #[serde(rename = "@description")]
    description: &'a str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    /// FMI 2.0 only: FMI 3.0 counts the `<EventIndicator>` elements instead.
    #[serde(flatten)]
    event_indicators: Option<EventIndicatorCount>,
}

impl<'a, Id> Header<'a, Id> {
    pub(crate) fn new(info: &'a ModelInfo, fmi_version: &'static str, id: Id, event_indicators: Option<usize>) -> Self {
        Header {
            fmi_version,
            model_name: info.model_identifier,
            id,
            description: info.description,
            version: env!("CARGO_PKG_VERSION"),
            generation_tool: GENERATION_TOOL,
            naming: "flat",
            event_indicators: event_indicators.map(|count| EventIndicatorCount { count }),
        }
    }
}

#[derive(Serialize)]
struct Guid<'a> {
    #[serde(rename = "@guid")]
    guid: &'a str,
}

#[derive(Serialize)]
pub(crate) struct EventIndicatorCount {
    #[serde(rename = "@numberOfEventIndicators")]
    count: usize,
}

/// The elements both versions write alike, between the interfaces and the variables.
#[derive(Serialize)]
pub(crate) struct Shared {
    /// Left out without units: the schema requires at least one `Unit` in it.
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Option::is_none")]
    units: Option<UnitDefinitions>,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
}

impl Shared {
    /// The units of the model's variables and `extra_units`, the log categories, the default
    /// experiment.
    /// `fmi` is the prefix of the version's status names ("fmi2", "fmi3") that the log
    /// categories' descriptions name.
    pub(crate) fn new(info: &ModelInfo, extra_units: &[&str], fmi: &str) -> Self {
        let units = Some(unit_definitions(info, extra_units)).filter(|u| !u.units.is_empty());
        Shared { units, log_categories: log_categories(fmi), default_experiment: default_experiment(info) }
    }
}

/// The first attributes of every interface element in both versions: the library's name, and
/// that it needs no tool and can be instantiated any number of times.
#[derive(Serialize, Clone, Copy)]
pub(crate) struct InterfaceBase<'a> {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'a str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    only_once_per_process: bool,
}

impl<'a> InterfaceBase<'a> {
    pub(crate) fn of(info: &'a ModelInfo) -> Self {
        InterfaceBase { model_identifier: info.model_identifier, needs_execution_tool: false, only_once_per_process: false }
    }
}

/// The capability flags both interfaces declare; each one says what the implementation does.
#[derive(Serialize, Clone, Copy)]
struct Common<'a> {
    #[serde(flatten)]
    base: InterfaceBase<'a>,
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
    description: String,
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
    #[serde(flatten)]
    attributes: VariableAttributes<'a>,
    #[serde(rename = "$value")]
    ty: TypeElem,
}

/// The attributes every variable has in both versions (FMI 2.0 on `<ScalarVariable>`, FMI 3.0
/// on the typed element).
#[derive(Serialize)]
pub(crate) struct VariableAttributes<'a> {
    #[serde(rename = "@name")]
    pub name: &'a str,
    #[serde(rename = "@valueReference")]
    pub vr: u32,
    #[serde(rename = "@description", skip_serializing_if = "str::is_empty")]
    pub description: &'a str,
    #[serde(rename = "@causality")]
    pub causality: &'static str,
    #[serde(rename = "@variability")]
    pub variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    pub initial: Option<&'static str>,
}

impl<'a> VariableAttributes<'a> {
    /// The attributes of a variable of the table.
    pub(crate) fn of(v: &'a Variable) -> Self {
        VariableAttributes {
            name: v.name,
            vr: v.vr,
            description: v.description,
            causality: causality(v.causality),
            variability: variability(v.variability),
            initial: v.initial.map(initial),
        }
    }
}

#[derive(Serialize)]
enum TypeElem {
    Real(RealElem),
    Integer(IntegerElem),
    Boolean(BooleanElem),
    String(StringElem),
}

#[derive(Serialize)]
struct StringElem {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct RealElem {
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<usize>,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
    #[serde(flatten)]
    range: Range,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

/// `min`, `max` and (Float64 only) `nominal`, as both versions write them.
#[derive(Serialize)]
pub(crate) struct Range {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@nominal", skip_serializing_if = "Option::is_none")]
    nominal: Option<String>,
}

impl Range {
    pub(crate) const NONE: Range = Range { min: None, max: None, nominal: None };

    /// The range of `v` in the text of its type (the bounds are numbers, not slots).
    pub(crate) fn of(v: &Variable) -> Range {
        let text = |x: f64| if v.ty.is_float() { real_text(x) } else { format!("{}", x as i64) };
        Range { min: v.min.map(text), max: v.max.map(text), nominal: v.nominal.filter(|_| v.ty.is_float()).map(real_text) }
    }
}

/// The value a slot of type `ty` holds, as the text of its type: floats as the shortest text
/// that reads back to the same value (of a Float32, as a Float32), integers as integers.
pub fn number_text(ty: Type, slot: f64) -> String {
    match ty {
        Type::Float64 => real_text(slot),
        Type::Float32 => format!("{:?}", slot as f32),
        Type::Int64 => variables::slot::int64(slot).to_string(),
        Type::UInt64 => variables::slot::uint64(slot).to_string(),
        _ => format!("{}", slot as i64),
    }
}

#[derive(Serialize)]
struct IntegerElem {
    #[serde(flatten)]
    range: Range,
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

/// The start value of `v` as the descriptions write it: numbers by `number_text`, Booleans
/// as `true` / `false`, Strings as their text, Binaries in hexadecimal.
pub fn start_text(v: &Variable) -> Option<String> {
    match v.ty {
        Type::String => v.start_bytes.map(|b| String::from_utf8_lossy(b).into_owned()),
        Type::Binary => v.start_bytes.map(hex_text),
        Type::Boolean => v.start.map(|s| (s != 0.0).to_string()),
        ty => v.start.map(|s| number_text(ty, s)),
    }
}

/// xs:hexBinary, as FMI 3.0 writes a Binary's start value.
pub fn hex_text(bytes: &[u8]) -> String {
    bytes.iter().map(|x| format!("{x:02x}")).collect()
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
        Variability::Constant => "constant",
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
        Type::Float64 => TypeElem::Real(RealElem {
            derivative: v.derivative_of.map(|state| index_of(info, state)),
            unit: v.unit,
            display_unit: v.display_unit,
            range: Range::of(v),
            start: v.start.map(real_text),
        }),
        Type::Int32 => TypeElem::Integer(IntegerElem { range: Range::of(v), start: v.start.map(|x| number_text(v.ty, x)) }),
        Type::Boolean => TypeElem::Boolean(BooleanElem { start: v.start.map(|s| s != 0.0) }),
        Type::String => TypeElem::String(StringElem { start: start_text(v) }),
        _ => unreachable!("FMI 2.0 lists the variables of its types only"),
    };
    ScalarVariable { attributes: VariableAttributes::of(v), ty }
}

/// The units a model's variables refer to, and `extra` ones, with their display units (the
/// same element in FMI 2.0 and 3.0).
fn unit_definitions(info: &ModelInfo, extra: &[&str]) -> UnitDefinitions {
    let nz = |e: i8| (e != 0).then_some(e);
    let declared = info.units.iter().filter(|u| extra.contains(&u.name) || info.variables.iter().any(|v| v.unit == Some(u.name)));
    // The extra units (FMI 3.0's `s` of `time`) the model does not declare itself.
    let own = variables::CORE_UNITS.iter().filter(|u| extra.contains(&u.name) && !info.units.iter().any(|d| d.name == u.name));
    let units = declared
        .chain(own)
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
        .collect();
    UnitDefinitions { units }
}

fn log_categories(fmi: &str) -> LogCategories {
    let categories = CATEGORIES.iter().map(|&(name, description)| Category { name, description: description.replace("fmi2", fmi) });
    LogCategories { categories: categories.collect() }
}

fn default_experiment(info: &ModelInfo) -> DefaultExperiment {
    let e = &info.experiment;
    DefaultExperiment { start: real_text(e.start_time), stop: real_text(e.stop_time), step: real_text(e.step_size) }
}

/// The variables of the FMI 2.0 description: those of its types.
fn fmi2_variables(info: &ModelInfo) -> impl Iterator<Item = &'static Variable> + Clone {
    let variables: &'static [Variable] = info.variables;
    variables.iter().filter(|v| v.in_fmi2())
}

/// ModelStructure indices are 1-based positions in ModelVariables, which is in vr order.
fn index_of(info: &ModelInfo, vr: u32) -> usize {
    fmi2_variables(info).position(|v| v.vr == vr).expect("dependency on a variable of the FMI 2.0 description") + 1
}

/// What ModelStructure lists in both versions, as variables of the table.
pub(crate) struct Listed {
    pub outputs: Vec<&'static Variable>,
    /// The state derivatives, in the order of the continuous states.
    pub derivatives: Vec<&'static Variable>,
    /// Outputs and continuous states with initial approx or calculated, calculated parameters
    /// and the state derivatives (FMI 2.0 §2.2.8; FMI 3.0 §2.4.8 lists the derivatives with
    /// initial approx or calculated, which is every derivative of the tables: they have no
    /// `initial`, and a local continuous variable defaults to calculated). They are listed
    /// without dependencies, which means "all knowns".
    pub initial_unknowns: Vec<&'static Variable>,
}

pub(crate) fn listed(info: &ModelInfo) -> Listed {
    let table = info.variables.iter();
    Listed {
        outputs: table.clone().filter(|v| v.causality == Causality::Output).collect(),
        derivatives: info.derivatives.iter().map(|&vr| info.variable(vr).expect("a derivative is a variable")).collect(),
        initial_unknowns: table
            .filter(|v| {
                let computed = matches!(v.initial, Some(Initial::Approx | Initial::Calculated));
                (computed && (v.causality == Causality::Output || info.states.contains(&v.vr)))
                    || v.causality == Causality::CalculatedParameter
                    || v.derivative_of.is_some()
            })
            .collect(),
    }
}

/// The `dependencies` attribute of `v`: its knowns under `key` (FMI 2.0 indices, FMI 3.0 value
/// references), in increasing order, leaving out the knowns `key` does not name (FMI 2.0 has
/// no variables of FMI 3.0's other types); `None` (left out) for "all knowns".
pub(crate) fn dependency_list(v: &Variable, key: impl Fn(ValueReference) -> Option<usize>) -> Option<String> {
    match v.dependencies {
        Dependencies::All => None,
        Dependencies::On(vrs) => {
            let mut keys: Vec<usize> = vrs.iter().filter_map(|&vr| key(vr)).collect();
            keys.sort_unstable();
            Some(keys.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(" "))
        }
    }
}

fn unknowns(info: &ModelInfo, list: &[&Variable], with_dependencies: bool) -> Option<Unknowns> {
    let in_fmi2 = |vr| info.variable(vr).is_some_and(|v| v.in_fmi2()).then(|| index_of(info, vr));
    let unknown = |v: &&&Variable| Unknown {
        index: index_of(info, v.vr),
        dependencies: if with_dependencies { dependency_list(v, in_fmi2) } else { None },
    };
    let list: Vec<_> = list.iter().filter(|v| v.in_fmi2()).collect();
    (!list.is_empty()).then(|| Unknowns { unknowns: list.iter().map(unknown).collect() })
}

fn structure(info: &ModelInfo) -> ModelStructure {
    let listed = listed(info);
    ModelStructure {
        outputs: unknowns(info, &listed.outputs, true),
        derivatives: unknowns(info, &listed.derivatives, true),
        initial_unknowns: unknowns(info, &listed.initial_unknowns, false),
    }
}

fn render(info: &ModelInfo, guid: &str) -> String {
    let common = Common {
        base: InterfaceBase::of(info),
        no_memory_functions: true,
        get_set_state: true,
        serialize_state: true,
        directional_derivative: info.directional_derivatives,
    };
    let md = Document {
        header: Header::new(info, "2.0", Guid { guid }, Some(info.event_indicators)),
        model_exchange: info.interfaces.model_exchange.then_some(ModelExchange { common, completed_integrator_step_not_needed: true }),
        co_simulation: info.interfaces.co_simulation.then_some(CoSimulation {
            common,
            variable_step: true,
            interpolate_inputs: false,
            max_output_derivative_order: 0,
            asynchronous: false,
        }),
        shared: Shared::new(info, &[], "fmi2"),
        variables: ModelVariables { variables: fmi2_variables(info).map(|v| scalar(info, v)).collect() },
        structure: structure(info),
    };
    xml_document(&md)
}

/// `md` as a modelDescription.xml document: the declaration and the indented root element.
pub(crate) fn xml_document(md: &impl Serialize) -> String {
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::with_root(&mut body, Some("fmiModelDescription"))
        .expect("valid root name");
    ser.indent(' ', 2);
    md.serialize(ser).expect("model description serializes");
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
}

/// The model's FMI 2.0 GUID (`Token::of`, computed from its facts, not from this text).
pub fn guid(info: &ModelInfo) -> String {
    Token::of(info, 2).as_str().to_owned()
}

/// The complete modelDescription.xml of a model.
pub fn model_description(info: &ModelInfo) -> String {
    render(info, &guid(info))
}
