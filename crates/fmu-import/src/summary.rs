//! What a generic conformance test needs of a modelDescription.xml of either version: the
//! identity, the interfaces, every variable with its FMI 3.0 type name, and the sizes of the
//! Model Exchange arrays. Read event by event, so that one reader covers FMI 2.0's
//! `ScalarVariable` + type child and FMI 3.0's typed elements with their `Dimension`s.

use crate::Error;
use quick_xml::events::{BytesStart, Event};

/// One variable. `ty` is the FMI 3.0 type name (FMI 2.0's Real is "Float64", Integer "Int32").
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryVariable {
    pub name: String,
    pub value_reference: u32,
    pub ty: String,
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    /// The start attribute (or FMI 3.0's `<Start value>` of a String or Binary).
    pub start: Option<String>,
    /// Elements: the product of the dimensions, 1 for a scalar.
    pub elements: usize,
    /// A state derivative: the value reference of its state.
    pub derivative_of: Option<u32>,
}

impl SummaryVariable {
    /// Settable before initialization: a start value and not constant (FMI 2.0 §2.2.7, FMI
    /// 3.0 §2.4.7.4), or an input.
    pub fn has_start(&self) -> bool {
        (self.start.is_some() && self.variability != "constant") || self.causality == "input"
    }
}

/// A modelDescription.xml of FMI 2.0 or 3.0, summarised.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// "2.0" or "3.0".
    pub fmi_version: String,
    /// The GUID (2.0) or instantiationToken (3.0).
    pub token: String,
    pub model_identifier: String,
    pub model_exchange: bool,
    pub co_simulation: bool,
    pub variables: Vec<SummaryVariable>,
    /// Continuous states: the derivatives listed in ModelStructure.
    pub states: usize,
    pub event_indicators: usize,
    /// The state derivatives in the order of the continuous states: (its value reference, its
    /// state's).
    pub derivatives: Vec<(u32, u32)>,
    /// Model Exchange declares directional derivatives.
    pub directional_derivatives: bool,
}

impl Summary {
    /// Parse `xml`; a document of another version or without identity is an error.
    pub fn parse(xml: &str) -> Result<Summary, Error> {
        let bad = |e: &dyn std::fmt::Display| Error::new(format!("modelDescription.xml: {e}"));
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut s = Summary::default();
        // The open FMI 2.0 ScalarVariable, or FMI 3.0 typed variable, whose children follow.
        let mut open: Option<SummaryVariable> = None;
        let mut in_variables = false;
        let mut in_structure = false;
        let mut in_derivatives = false;
        // FMI 2.0 names the derivatives by index (1-based), FMI 3.0 by value reference.
        let mut listed: Vec<u32> = Vec::new();
        loop {
            let event = reader.read_event().map_err(|e| bad(&e))?;
            let (e, empty) = match &event {
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(e) => {
                    match e.name().into_inner() {
                        "ModelVariables" => in_variables = false,
                        "ModelStructure" => in_structure = false,
                        "Derivatives" => in_derivatives = false,
                        "ScalarVariable" => s.variables.extend(open.take()),
                        // FMI 3.0: the end of a typed variable with children.
                        name if in_variables && s.fmi_version != "2.0" && !matches!(name, "Dimension" | "Start") => s.variables.extend(open.take()),
                        _ => {}
                    }
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let name = e.name().into_inner().to_string();
            let attr = |key: &str| attribute(e, key).map_err(|m| bad(&m));
            match name.as_str() {
                "fmiModelDescription" => {
                    s.fmi_version = attr("fmiVersion")?.unwrap_or_default();
                    s.token = attr(if s.fmi_version == "2.0" { "guid" } else { "instantiationToken" })?.unwrap_or_default();
                    if s.fmi_version == "2.0" {
                        s.event_indicators = attr("numberOfEventIndicators")?.map_or(Ok(0), |n| n.parse().map_err(|e| bad(&e)))?;
                    }
                }
                "ModelExchange" | "CoSimulation" => {
                    if name == "ModelExchange" {
                        s.model_exchange = true;
                        let flag = attr(if s.fmi_version == "2.0" { "providesDirectionalDerivative" } else { "providesDirectionalDerivatives" })?;
                        s.directional_derivatives = flag.as_deref() == Some("true");
                    } else {
                        s.co_simulation = true
                    }
                    s.model_identifier = attr("modelIdentifier")?.unwrap_or_default();
                }
                "ModelVariables" => in_variables = true,
                "ModelStructure" => in_structure = true,
                "Derivatives" if in_structure => in_derivatives = !empty,
                "ContinuousStateDerivative" if in_structure => {
                    s.states += 1;
                    listed.push(attr("valueReference")?.ok_or_else(|| bad(&"a ContinuousStateDerivative without valueReference"))?.parse().map_err(|e| bad(&e))?);
                }
                "Unknown" if in_derivatives => listed.push(attr("index")?.ok_or_else(|| bad(&"an Unknown without index"))?.parse().map_err(|e| bad(&e))?),
                "EventIndicator" if in_structure => s.event_indicators += 1,
                "Unknown" if in_structure && s.fmi_version == "2.0" => {}
                "Dimension" if open.is_some() => {
                    let n: usize = attr("start")?.ok_or_else(|| bad(&"a Dimension without start"))?.parse().map_err(|e| bad(&e))?;
                    open.as_mut().unwrap().elements *= n;
                }
                "Start" if open.is_some() => open.as_mut().unwrap().start = attr("value")?,
                "Real" | "Integer" | "Boolean" | "String" | "Enumeration" if s.fmi_version == "2.0" && open.is_some() => {
                    let v = open.as_mut().unwrap();
                    v.ty = match name.as_str() {
                        "Real" => "Float64".into(),
                        "Integer" => "Int32".into(),
                        other => other.to_string(),
                    };
                    v.start = attr("start")?;
                    if v.ty == "Float64"
                        && let Some(d) = attr("derivative")?
                    {
                        s.states += 1;
                        v.derivative_of = Some(d.parse().map_err(|e| bad(&e))?);
                    }
                }
                _ if in_variables && open.is_none() => {
                    let v = SummaryVariable {
                        name: attr("name")?.unwrap_or_default(),
                        value_reference: attr("valueReference")?.ok_or_else(|| bad(&"a variable without valueReference"))?.parse().map_err(|e| bad(&e))?,
                        ty: name.clone(),
                        causality: attr("causality")?.unwrap_or_else(|| "local".into()),
                        variability: attr("variability")?.unwrap_or_default(),
                        initial: attr("initial")?,
                        start: attr("start")?,
                        elements: 1,
                        derivative_of: attr("derivative")?.map(|d| d.parse()).transpose().map_err(|e| bad(&e))?,
                    };
                    if empty {
                        s.variables.push(v);
                    } else {
                        open = Some(v);
                    }
                }
                _ => {}
            }
        }
        if s.fmi_version != "2.0" && s.fmi_version != "3.0" {
            return Err(bad(&format!("fmiVersion {:?} is neither 2.0 nor 3.0", s.fmi_version)));
        }
        if s.fmi_version == "2.0" {
            // Indices (1-based) into ModelVariables, to value references.
            let vr_at = |k: u32| s.variables.get(k as usize - 1).map(|v| v.value_reference).ok_or_else(|| bad(&format!("index {k} names no variable")));
            let resolved = s.variables.iter().map(|v| v.derivative_of.map(vr_at).transpose()).collect::<Result<Vec<_>, _>>()?;
            let listed_vrs = listed.iter().map(|&k| vr_at(k)).collect::<Result<Vec<_>, _>>()?;
            for (v, r) in s.variables.iter_mut().zip(resolved) {
                v.derivative_of = r;
            }
            listed = listed_vrs;
        }
        for vr in listed {
            let state = s.variables.iter().find(|v| v.value_reference == vr).and_then(|v| v.derivative_of).ok_or_else(|| bad(&format!("derivative {vr} names no state")))?;
            s.derivatives.push((vr, state));
        }
        for v in &mut s.variables {
            if v.variability.is_empty() {
                v.variability = if matches!(v.ty.as_str(), "Float64" | "Float32") { "continuous" } else { "discrete" }.into();
            }
        }
        Ok(s)
    }

    /// The variable named `name`.
    pub fn variable(&self, name: &str) -> Option<&SummaryVariable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

fn attribute(e: &BytesStart, key: &str) -> Result<Option<String>, String> {
    for a in e.attributes() {
        let a = a.map_err(|e| e.to_string())?;
        if a.key.into_inner() == key {
            return Ok(Some(a.normalized_value(quick_xml::XmlVersion::default()).map_err(|e| e.to_string())?.into_owned()));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_versions_are_read() {
        let v2 = r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}" numberOfEventIndicators="1">
            <ModelExchange modelIdentifier="M"/>
            <ModelVariables>
              <ScalarVariable name="x" valueReference="1" causality="output" initial="exact"><Real start="1"/></ScalarVariable>
              <ScalarVariable name="der(x)" valueReference="2"><Real derivative="1"/></ScalarVariable>
              <ScalarVariable name="n" valueReference="3" causality="parameter" variability="fixed"><Integer start="4"/></ScalarVariable>
            </ModelVariables></fmiModelDescription>"#;
        let s = Summary::parse(v2).unwrap();
        assert_eq!((s.token.as_str(), s.model_exchange, s.co_simulation, s.states, s.event_indicators), ("{g}", true, false, 1, 1));
        assert_eq!(s.variables.iter().map(|v| v.ty.as_str()).collect::<Vec<_>>(), ["Float64", "Float64", "Int32"]);
        assert_eq!(s.variable("n").unwrap().start.as_deref(), Some("4"));
        assert_eq!(s.derivatives, []);
        assert_eq!(s.variable("der(x)").unwrap().derivative_of, Some(1));
        let v3 = r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}">
            <CoSimulation modelIdentifier="M"/>
            <ModelVariables>
              <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
              <UInt8 name="u" valueReference="1" causality="input" start="3 3"><Dimension start="2"/></UInt8>
              <String name="s" valueReference="3" causality="input"><Start value="Set me!"/></String>
              <Float32 name="f" valueReference="4" causality="output"/>
            </ModelVariables>
            <ModelStructure><Output valueReference="4"/><EventIndicator valueReference="9"/></ModelStructure></fmiModelDescription>"#;
        let s = Summary::parse(v3).unwrap();
        assert_eq!((s.token.as_str(), s.co_simulation, s.states, s.event_indicators), ("{t}", true, 0, 1));
        let u = s.variable("u").unwrap();
        assert_eq!((u.ty.as_str(), u.elements, u.variability.as_str()), ("UInt8", 2, "discrete"));
        assert_eq!(s.variable("s").unwrap().start.as_deref(), Some("Set me!"));
        assert_eq!(s.variable("f").unwrap().variability, "continuous");
    }
}
