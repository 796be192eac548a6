//! The FMI 3.0 modelDescription.xml, generated from the same variable tables as the FMI 2.0 one
//! (`crate::model_description`), with serde + quick-xml. What the two versions write alike
//! (units, log categories, the default experiment, number text, the content hash) comes from
//! there; what differs is here: typed variable elements (`Float64`, `UInt8`, `String`, `Clock`, ...), the
//! independent variable `time`, a ModelStructure by value reference, and the FMI 3.0
//! capability flags.

use crate::model::{CoSimulation as Advance, ModelInfo, SampleClock};
use crate::model_description::{self as md, Document, Header, InterfaceBase, Range, Shared, VariableAttributes, real_text};
use crate::variables::{Type, ValueReference, Variable};
use serde::Serialize;

const TIME_UNIT: &str = "s";

/// The value reference of event indicator `k` (0-based, in the order of
/// `Model::event_indicators`): `ModelInfo::first_event_indicator + k`. Ours are computed by
/// `Model::event_indicators` and have no slot in the value array, as `time` has none: the
/// independent variable (FMI 3.0 §2.4.7.4: exactly one variable has causality `independent`)
/// is the instance's time, not a model value.
pub fn event_indicator_vr(info: &ModelInfo, k: usize) -> ValueReference {
    info.first_event_indicator + k as ValueReference
}

#[derive(Serialize)]
struct Token<'a> {
    #[serde(rename = "@instantiationToken")]
    instantiation_token: &'a str,
}

/// The capability flags of both interfaces (fmi3InterfaceType); each says what the
/// implementation does.
#[derive(Serialize, Clone, Copy)]
struct Common<'a> {
    #[serde(flatten)]
    base: InterfaceBase<'a>,
    #[serde(rename = "@canGetAndSetFMUState")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives")]
    directional_derivatives: bool,
    /// fmi3GetAdjointDerivative: the transposed directional derivative, from the same
    /// `Model::partial`.
    #[serde(rename = "@providesAdjointDerivatives")]
    adjoint_derivatives: bool,
    #[serde(rename = "@providesPerElementDependencies")]
    per_element_dependencies: bool,
}

#[derive(Serialize)]
struct ModelExchange<'a> {
    #[serde(flatten)]
    common: Common<'a>,
    #[serde(rename = "@needsCompletedIntegratorStep")]
    needs_completed_integrator_step: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    evaluate_discrete_states: bool,
}

#[derive(Serialize)]
struct CoSimulation<'a> {
    #[serde(flatten)]
    common: Common<'a>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@fixedInternalStepSize", skip_serializing_if = "Option::is_none")]
    fixed_internal_step: Option<String>,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@providesIntermediateUpdate")]
    intermediate_update: bool,
    #[serde(rename = "@mightReturnEarlyFromDoStep")]
    might_return_early: bool,
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate")]
    return_early_after_intermediate_update: bool,
    #[serde(rename = "@hasEventMode")]
    has_event_mode: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    evaluate_discrete_states: bool,
}

#[derive(Serialize)]
struct ModelVariables<'a> {
    #[serde(rename = "$value")]
    variables: Vec<VariableElem<'a>>,
}

#[derive(Serialize)]
enum VariableElem<'a> {
    Float32(Float64Elem<'a>),
    Float64(Float64Elem<'a>),
    Int8(Int32Elem<'a>),
    UInt8(Int32Elem<'a>),
    Int16(Int32Elem<'a>),
    UInt16(Int32Elem<'a>),
    Int32(Int32Elem<'a>),
    UInt32(Int32Elem<'a>),
    Int64(Int32Elem<'a>),
    UInt64(Int32Elem<'a>),
    Boolean(BooleanElem<'a>),
    String(BytesElem<'a>),
    Binary(BytesElem<'a>),
    Clock(ClockElem<'a>),
}

/// String and Binary: the start value is a child element (FMI 3.0 §2.4.7.6).
#[derive(Serialize)]
struct BytesElem<'a> {
    #[serde(flatten)]
    attributes: VariableAttributes<'a>,
    #[serde(rename = "Start", skip_serializing_if = "Option::is_none")]
    start: Option<StartElem>,
}

#[derive(Serialize)]
struct StartElem {
    #[serde(rename = "@value")]
    value: String,
}

#[derive(Serialize)]
struct Float64Elem<'a> {
    #[serde(flatten)]
    attributes: VariableAttributes<'a>,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
    #[serde(flatten)]
    range: Range,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
    /// The value reference of the state this is the derivative of.
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<ValueReference>,
    #[serde(rename = "Dimension", skip_serializing_if = "Vec::is_empty")]
    dimensions: Vec<Dimension>,
}

/// A fixed dimension of an array (FMI 3.0 §2.4.7.3: `start`, its number of elements).
#[derive(Serialize)]
struct Dimension {
    #[serde(rename = "@start")]
    start: usize,
}

fn dimensions(v: &Variable) -> Vec<Dimension> {
    v.dimensions.iter().map(|&start| Dimension { start }).collect()
}

/// The start attribute: an array lists every element (all the same start value).
fn start(v: &Variable, text: impl Fn(f64) -> String) -> Option<String> {
    v.start.map(|x| vec![text(x); v.elements()].join(" "))
}

#[derive(Serialize)]
struct Int32Elem<'a> {
    #[serde(flatten)]
    attributes: VariableAttributes<'a>,
    #[serde(flatten)]
    range: Range,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
    #[serde(rename = "Dimension", skip_serializing_if = "Vec::is_empty")]
    dimensions: Vec<Dimension>,
}

#[derive(Serialize)]
struct BooleanElem<'a> {
    #[serde(flatten)]
    attributes: VariableAttributes<'a>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
    #[serde(rename = "Dimension", skip_serializing_if = "Vec::is_empty")]
    dimensions: Vec<Dimension>,
}

#[derive(Serialize)]
struct ClockElem<'a> {
    #[serde(flatten)]
    attributes: VariableAttributes<'a>,
    #[serde(rename = "@intervalVariability")]
    interval_variability: &'static str,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Output")]
    outputs: Vec<Unknown>,
    #[serde(rename = "ContinuousStateDerivative")]
    derivatives: Vec<Unknown>,
    #[serde(rename = "InitialUnknown")]
    initial_unknowns: Vec<Unknown>,
    #[serde(rename = "EventIndicator")]
    event_indicators: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@valueReference")]
    vr: ValueReference,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

fn variable(v: &Variable) -> VariableElem<'_> {
    let float = || Float64Elem {
        attributes: VariableAttributes::of(v),
        unit: v.unit,
        display_unit: v.display_unit,
        range: Range::of(v),
        start: start(v, |x| md::number_text(v.ty, x)),
        derivative: v.derivative_of,
        dimensions: dimensions(v),
    };
    let integer = || Int32Elem { attributes: VariableAttributes::of(v), range: Range::of(v), start: start(v, |x| md::number_text(v.ty, x)), dimensions: dimensions(v) };
    let bytes = || BytesElem { attributes: VariableAttributes::of(v), start: md::start_text(v).map(|value| StartElem { value }) };
    match v.ty {
        Type::Float32 => VariableElem::Float32(float()),
        Type::Float64 => VariableElem::Float64(float()),
        Type::Int8 => VariableElem::Int8(integer()),
        Type::UInt8 => VariableElem::UInt8(integer()),
        Type::Int16 => VariableElem::Int16(integer()),
        Type::UInt16 => VariableElem::UInt16(integer()),
        Type::Int32 => VariableElem::Int32(integer()),
        Type::UInt32 => VariableElem::UInt32(integer()),
        Type::Int64 => VariableElem::Int64(integer()),
        Type::UInt64 => VariableElem::UInt64(integer()),
        Type::Boolean => VariableElem::Boolean(BooleanElem { attributes: VariableAttributes::of(v), start: start(v, |s| (s != 0.0).to_string()), dimensions: dimensions(v) }),
        Type::String => VariableElem::String(bytes()),
        Type::Binary => VariableElem::Binary(bytes()),
    }
}

fn time(info: &ModelInfo) -> VariableElem<'static> {
    VariableElem::Float64(Float64Elem {
        attributes: VariableAttributes {
            name: "time",
            vr: info.time,
            description: "Simulation time",
            causality: "independent",
            variability: "continuous",
            initial: None,
        },
        unit: Some(TIME_UNIT),
        display_unit: None,
        range: Range::NONE,
        start: None,
        derivative: None,
        dimensions: Vec::new(),
    })
}

/// A sample clock is a time-based periodic input Clock (FMI 3.0 §2.2.8.2): an importer that
/// knows clocks activates it with fmi3SetClock in Event Mode at each tick; the model also
/// announces each tick as a time event (nextEventTime) and samples there either way
/// (`model::SampleSchedule`), so an importer without clocks gets the same samples. Its interval is the parameter
/// `c.period`, which the importer may set before initialization ends and which is fixed after
/// it, so the clock is `intervalVariability="fixed"` without `intervalDecimal`: "the importer
/// must use fmi3GetInterval and fmi3GetShift to retrieve the Clock interval and shift in
/// Initialization Mode because they depend on fixed parameters". Not `constant`: a constant
/// clock declares its interval in the XML and no importer could change it, while
/// sample_period is a parameter. Not `tunable`: sample_period cannot change after
/// initialization.
///
/// Its variables (`c.clocked`, u1 and u2) are not declared with `clocks`: a clocked variable
/// "can acquire new values and can be queried only when its Clock is active, except during
/// Initialization Mode" (§2.2.8.3). In Co-Simulation without Event Mode, and in Model Exchange
/// with sample_period = 0 (the continuous-time controller with quantizer state events), the
/// clock never ticks, yet u1 and u2 change and are read at every step or event; and with l = 0
/// they are continuous-time, not discrete, variables.
fn clock(c: &SampleClock) -> VariableElem<'_> {
    VariableElem::Clock(ClockElem {
        attributes: VariableAttributes {
            name: c.name,
            vr: c.vr,
            description: c.description,
            causality: "input",
            variability: "discrete",
            initial: None,
        },
        interval_variability: "fixed",
    })
}

fn event_indicator<'a>(info: &ModelInfo, k: usize, name: &'a str) -> VariableElem<'a> {
    VariableElem::Float64(Float64Elem {
        attributes: VariableAttributes {
            name,
            vr: event_indicator_vr(info, k),
            description: "State event indicator (fmi3GetEventIndicators): an event occurs where it changes sign",
            causality: "local",
            variability: "continuous",
            initial: None,
        },
        unit: None,
        display_unit: None,
        range: Range::NONE,
        start: None,
        derivative: None,
        dimensions: Vec::new(),
    })
}

/// The `dependencies` of `v` by value reference, with `time` (value reference `time`) where
/// it depends on time (the independent variable is a known, §2.4.8; it is listed last).
fn dependencies(v: &Variable, time: ValueReference) -> Option<String> {
    let list = md::dependency_list(v, |vr| Some(vr as usize))?;
    Some(match (v.depends_on_time, list.is_empty()) {
        (false, _) => list,
        (true, true) => time.to_string(),
        (true, false) => format!("{list} {time}"),
    })
}

fn unknowns(info: &ModelInfo, list: &[&Variable], with_dependencies: bool) -> Vec<Unknown> {
    let unknown = |v: &&Variable| Unknown { vr: v.vr, dependencies: if with_dependencies { dependencies(v, info.time) } else { None } };
    list.iter().map(unknown).collect()
}

fn structure(info: &ModelInfo) -> ModelStructure {
    let listed = md::listed(info);
    ModelStructure {
        outputs: unknowns(info, &listed.outputs, true),
        derivatives: unknowns(info, &listed.derivatives, true),
        initial_unknowns: unknowns(info, &listed.initial_unknowns, false),
        // Their dependencies would be for debugging only (§2.4.8); left out.
        event_indicators: (0..info.event_indicators).map(|k| Unknown { vr: event_indicator_vr(info, k), dependencies: None }).collect(),
    }
}

fn render(info: &ModelInfo, token: &str) -> String {
    let common = Common {
        base: InterfaceBase::of(info),
        get_set_state: true,
        serialize_state: true,
        directional_derivatives: info.directional_derivatives,
        adjoint_derivatives: info.directional_derivatives,
        per_element_dependencies: false,
    };
    let mut variables = vec![time(info)];
    variables.extend(info.variables.iter().map(variable));
    variables.extend(info.clock.as_ref().map(clock));
    let indicator_names: Vec<String> = (1..=info.event_indicators).map(|k| format!("event_indicator_{k}")).collect();
    variables.extend(indicator_names.iter().enumerate().map(|(k, name)| event_indicator(info, k, name)));
    let description = Document {
        header: Header::new(info, "3.0", Token { instantiation_token: token }, None),
        model_exchange: info.interfaces.model_exchange.then_some(ModelExchange {
            common,
            needs_completed_integrator_step: false,
            evaluate_discrete_states: false,
        }),
        co_simulation: info.interfaces.co_simulation.then_some(CoSimulation {
            common,
            variable_step: true,
            fixed_internal_step: match info.co_simulation {
                Advance::Own => None,
                Advance::FromModelExchange { step } => Some(real_text(step)),
            },
            max_output_derivative_order: 0,
            intermediate_update: false,
            might_return_early: false,
            return_early_after_intermediate_update: false,
            has_event_mode: true,
            evaluate_discrete_states: false,
        }),
        shared: Shared::new(info, &[TIME_UNIT], "fmi3"),
        variables: ModelVariables { variables },
        structure: structure(info),
    };
    md::xml_document(&description)
}

/// The model's `instantiationToken` (`Token::of`); fmi3Instantiate* refuses any other token.
pub fn instantiation_token(info: &ModelInfo) -> String {
    crate::token::Token::of(info, 3).as_str().to_owned()
}

/// The complete FMI 3.0 modelDescription.xml of a model.
pub fn model_description(info: &ModelInfo) -> String {
    render(info, &instantiation_token(info))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_is_listed_last_among_the_dependencies() {
        let y = Variable::output(3, "y", "an output");
        assert_eq!(dependencies(&y.depends_on(&[2, 0]), 7), Some("0 2".into()));
        assert_eq!(dependencies(&y.depends_on(&[2, 0]).and_time(), 7), Some("0 2 7".into()));
        assert_eq!(dependencies(&y.and_time(), 7), Some("7".into()));
        assert_eq!(dependencies(&y, 7), Some(String::new()));
    }
}
