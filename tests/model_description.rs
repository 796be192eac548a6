//! The variable tables are the one source of truth; these tests keep them and the committed
//! modelDescription files consistent.

use fmu_core::fmi3::description::{self as fmi3, event_indicator_vr, instantiation_token};
use fmu_core::model_description::{guid, model_description};
use aero_fmu::MODELS as ALL;
use fmu_core::model::{DefaultExperiment, ModelInfo};
use fmu_core::variables::{Causality, Dependencies, Initial, Type, Variability, Variable};
use std::collections::HashSet;
use std::path::Path;

/// Every model's committed copy under `dir` is what `render` writes.
fn assert_committed(dir: &str, render: fn(&fmu_core::model::ModelInfo) -> String) {
    for info in ALL {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir).join(format!("{}.xml", info.model_identifier));
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == render(info),
            "{} is stale: run build/package.sh (or target/release/aero-fmu-package) and commit it",
            path.display()
        );
    }
}

#[test]
fn committed_model_descriptions_are_up_to_date() {
    assert_committed("modelDescription", model_description);
}

#[test]
fn committed_fmi3_model_descriptions_are_up_to_date() {
    assert_committed("modelDescription/fmi3", fmi3::model_description);
}

#[test]
fn tables_are_dense_ordered_and_well_formed() {
    for info in ALL {
        let mut names = HashSet::new();
        for (i, v) in info.variables.iter().enumerate() {
            assert_eq!(v.vr as usize, i, "{}: {} is out of order", info.model_identifier, v.name);
            assert!(names.insert(v.name), "duplicate name {}", v.name);
            assert!(!v.description.is_empty(), "{} has no description", v.name);
            if let Some(u) = v.unit {
                assert!(info.units.iter().any(|d| d.name == u), "unit {u} of {} is not defined", v.name);
            }
            // A start value lies in the declared range, which both descriptions carry.
            if let Some(x) = v.start {
                assert_eq!(v.out_of_range(x), None, "{}: the start value", v.name);
            }
            if let Some(d) = v.display_unit {
                let u = info.units.iter().find(|d| Some(d.name) == v.unit).expect("display unit needs a declared unit");
                assert!(u.display.iter().any(|(n, _)| *n == d), "display unit {d} of {}", v.name);
            }
            // FMI 2.0 §2.2.7: which combinations need or forbid a start value.
            match (v.causality, v.initial) {
                (Causality::Input, _) | (Causality::Parameter, _) | (_, Some(Initial::Exact)) => {
                    assert!(v.start.is_some(), "{} needs a start value", v.name)
                }
                (_, Some(Initial::Calculated)) => assert!(v.start.is_none(), "{} must not have a start value", v.name),
                _ => {}
            }
            if v.causality == Causality::Parameter || v.causality == Causality::CalculatedParameter {
                assert!(matches!(v.variability, Variability::Fixed | Variability::Tunable));
            }
            if v.ty == Type::Boolean {
                assert!(v.unit.is_none() && v.variability != Variability::Continuous, "{}", v.name);
            }
            // Outputs and state derivatives depend on inputs and continuous states only.
            if let Dependencies::On(deps) = v.dependencies
                && (v.causality == Causality::Output || v.derivative_of.is_some())
            {
                for d in deps {
                    let known = &info.variables[*d as usize];
                    assert!(known.causality == Causality::Input || info.states.contains(d), "{} depends on {}", v.name, known.name);
                }
            }
            if let Some(state) = v.derivative_of {
                assert!(info.states.contains(&state), "{} is the derivative of a non-state", v.name);
            }
        }
    }
}

#[test]
fn states_and_derivatives_correspond() {
    for info in ALL {
        assert_eq!(info.states.len(), info.derivatives.len());
        for (s, d) in info.states.iter().zip(info.derivatives) {
            assert_eq!(info.variables[*d as usize].derivative_of, Some(*s), "{}", info.variables[*d as usize].name);
        }
        let declared = info.variables.iter().filter(|v| v.derivative_of.is_some()).count();
        assert_eq!(declared, info.derivatives.len());
    }
}

#[test]
fn names_that_tools_rely_on() {
    let names = |id: &str| -> HashSet<&str> {
        ALL.iter().find(|m| m.model_identifier == id).unwrap().variables.iter().map(|v| v.name).collect()
    };
    let plant = names("Helicopter2DOF");
    for n in ["u1", "u2", "pitch", "yaw", "pitch_rate", "yaw_rate", "m", "l_cm", "I_p", "I_y", "D_Vp", "D_Vy", "K_pp", "K_py", "K_yp", "K_yy", "g"] {
        assert!(plant.contains(n), "plant lacks {n}");
    }
    let ctrl = names("QuantizedAdaptiveController");
    for n in ["pitch", "yaw", "pitch_rate", "yaw_rate", "u1", "u2", "z_norm", "mu", "z_track", "u_total", "c1", "c2", "c3", "c4",
        "l1", "l2", "u10", "u20", "pitch_ref_amplitude", "pitch_ref_frequency", "yaw_ref_amplitude", "yaw_ref_frequency"] {
        assert!(ctrl.contains(n), "controller lacks {n}");
    }
}

/// Variants of `info` that differ in one fact each that the descriptions show.
fn altered(info: &'static ModelInfo) -> Vec<(&'static str, ModelInfo)> {
    let with_variables = |f: fn(&mut Variable)| {
        let mut vars = info.variables.to_vec();
        f(vars.last_mut().unwrap());
        ModelInfo { variables: Vec::leak(vars), ..*info }
    };
    vec![
        ("description", ModelInfo { description: "another description", ..*info }),
        ("stop time", ModelInfo { experiment: DefaultExperiment { stop_time: info.experiment.stop_time + 1.0, ..info.experiment }, ..*info }),
        ("a start value", with_variables(|v| v.start = Some(v.start.unwrap_or(0.0) + 1.0))),
        ("a unit", with_variables(|v| v.unit = Some("kg"))),
        ("a name", with_variables(|v| v.name = "renamed")),
        ("a causality", with_variables(|v| v.causality = if v.causality == Causality::Local { Causality::Output } else { Causality::Local })),
    ]
}

#[test]
fn guids_differ_and_follow_the_content() {
    let g: Vec<String> = ALL.iter().map(|m| guid(m)).collect();
    for (i, a) in g.iter().enumerate() {
        for b in &g[..i] {
            assert_ne!(a, b, "two models share a GUID");
        }
    }
    for (info, g) in ALL.iter().zip(&g) {
        assert!(model_description(info).contains(&format!("guid=\"{g}\"")));
        assert_eq!(g.len(), 38);
        for (fact, changed) in altered(info) {
            assert_ne!(guid(&changed), *g, "{}: changing {fact} left the GUID as it was", info.model_identifier);
        }
    }
}

#[test]
fn reals_are_written_readably_and_exactly() {
    let xml = model_description(ALL[0]);
    assert!(xml.contains("start=\"1e-10\""), "tolerance written in exponent form");
    // Empty attributes only where they mean something: no direct feedthrough.
    assert!(!xml.replace("dependencies=\"\"", "").contains("=\"\""), "no empty attributes");
    let start = xml.split("name=\"l_cm\"").nth(1).unwrap().split("start=\"").nth(1).unwrap().split('"').next().unwrap();
    assert_eq!(start.parse::<f64>().unwrap(), aero_models::helicopter::defaults::L_CM);
}

#[test]
fn instantiation_tokens_follow_the_content_and_differ_from_the_guids() {
    let tokens: Vec<String> = ALL.iter().map(|m| instantiation_token(m)).collect();
    for (i, a) in tokens.iter().enumerate() {
        for b in &tokens[..i] {
            assert_ne!(a, b, "two models share an instantiationToken");
        }
    }
    for (info, token) in ALL.iter().zip(&tokens) {
        let xml = fmi3::model_description(info);
        assert!(xml.contains(&format!("instantiationToken=\"{token}\"")));
        assert!(!xml.contains("guid="));
        // The GUID format, and another value: an FMI 2.0 FMU state or GUID is refused by FMI 3.0.
        assert_eq!(token.len(), 38);
        assert!(token.starts_with('{') && token.ends_with('}'));
        assert_ne!(*token, guid(info));
        for (fact, changed) in altered(info) {
            assert_ne!(instantiation_token(&changed), *token, "{}: changing {fact} left the token as it was", info.model_identifier);
        }
    }
}

/// The `valueReference` attributes of the elements named `element` in `xml`.
fn value_references(xml: &str, element: &str) -> Vec<u32> {
    xml.split(&format!("<{element} "))
        .skip(1)
        .map(|e| e.split("valueReference=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn fmi3_variables_and_structure_refer_to_each_other() {
    for info in ALL {
        let xml = fmi3::model_description(info);
        let (variables, structure) = xml.split_once("<ModelStructure>").unwrap();
        let declared: Vec<u32> = ["Float64", "Boolean", "Clock"].iter().flat_map(|e| value_references(variables, e)).collect();
        let unique: HashSet<u32> = declared.iter().copied().collect();
        assert_eq!(unique.len(), declared.len(), "{}: a value reference is declared twice", info.model_identifier);
        // The table, time, the clock and the event indicators, nothing else.
        let clock = info.clock.as_ref().map(|c| c.vr);
        assert_eq!(declared.len(), info.variables.len() + 1 + clock.iter().count() + info.event_indicators);
        let indicator = |k| event_indicator_vr(info, k);
        for reserved in [info.time].into_iter().chain(clock).chain((0..info.event_indicators).map(indicator)) {
            assert!(reserved as usize >= info.variables.len() && info.variable(reserved).is_none(), "{reserved} collides with the table");
            assert!(unique.contains(&reserved));
        }
        for element in ["Output", "ContinuousStateDerivative", "InitialUnknown", "EventIndicator"] {
            for vr in value_references(structure, element) {
                assert!(unique.contains(&vr), "{}: {element} {vr} is not a variable", info.model_identifier);
            }
        }
        assert_eq!(value_references(structure, "EventIndicator"), (0..info.event_indicators).map(indicator).collect::<Vec<_>>());
        assert_eq!(value_references(structure, "ContinuousStateDerivative"), info.derivatives);
        let outputs: Vec<u32> = info.variables.iter().filter(|v| v.causality == Causality::Output).map(|v| v.vr).collect();
        assert_eq!(value_references(structure, "Output"), outputs);
        // Exactly one independent variable: time.
        assert_eq!(xml.matches("causality=\"independent\"").count(), 1);
        assert!(xml.contains(&format!("<Float64 name=\"time\" valueReference=\"{}\"", info.time)));
    }
    // The three models share the reserved references, which tests/fmi3_random_calls.rs relies on.
    assert!(ALL.iter().all(|m| m.time == ALL[0].time && m.first_event_indicator == ALL[0].first_event_indicator));
}

#[test]
fn fmi3_dependencies_are_value_references() {
    // der(pitch_rate) of the plant depends on u1, u2, pitch, pitch_rate, yaw_rate and the two
    // motor lags' voltages: value references 0, 1, 2, 4, 5, 32, 33 (FMI 2.0 writes their
    // 1-based indices 1 2 3 5 6 33 34).
    let xml = fmi3::model_description(&aero_models::helicopter::INFO);
    let der = aero_models::helicopter::DER[2];
    assert!(xml.contains(&format!("<ContinuousStateDerivative valueReference=\"{der}\" dependencies=\"0 1 2 4 5 32 33\"/>")), "{xml}");
    assert!(model_description(&aero_models::helicopter::INFO).contains("dependencies=\"1 2 3 5 6 33 34\""));
}

#[test]
fn fmi3_sample_clock_is_a_fixed_periodic_input_clock() {
    let info = &aero_models::controller::INFO;
    let clock = info.clock.as_ref().unwrap();
    let xml = fmi3::model_description(info);
    let element = xml.split("<Clock ").nth(1).unwrap().split("/>").next().unwrap();
    assert!(element.contains(&format!("valueReference=\"{}\"", clock.vr)));
    assert!(element.contains("causality=\"input\"") && element.contains("variability=\"discrete\""));
    // The interval is the fixed parameter sample_period: the importer asks for it with
    // fmi3GetIntervalDecimal, so the XML does not state it.
    assert!(element.contains("intervalVariability=\"fixed\"") && !element.contains("intervalDecimal"));
    assert_eq!(info.variables[clock.period as usize].variability, Variability::Fixed);
    // No clocked variables: u1 and u2 are read at every step in Co-Simulation without Event Mode.
    assert!(!xml.contains("clocks="));
    assert!(!fmi3::model_description(&aero_models::helicopter::INFO).contains("<Clock "));
}

#[test]
fn time_dependence_is_declared_where_the_reference_enters() {
    use aero_models::controller::{REF, REF_EXT};
    for info in ALL {
        for v in info.variables {
            if v.depends_on_time {
                assert!(v.causality == Causality::Output || v.derivative_of.is_some(), "{}", v.name);
            }
        }
    }
    // The plant is autonomous; in the controller the reference is the *_ref_ext inputs or the
    // internal sine generator, so exactly what depends on those inputs depends on time.
    assert!(aero_models::helicopter::INFO.variables.iter().all(|v| !v.depends_on_time));
    for v in aero_models::controller::INFO.variables {
        let on_reference = matches!(v.dependencies, Dependencies::On(d) if d.iter().any(|k| REF_EXT.contains(k)));
        assert_eq!(v.depends_on_time, on_reference, "{}", v.name);
    }
    let xml = fmi3::model_description(&aero_models::controller::INFO);
    assert!(xml.contains(&format!("<Output valueReference=\"{}\" dependencies=\"4 {}\"/>", REF[0], aero_models::controller::INFO.time)), "pitch_ref depends on time");
    // FMI 2.0 has no variable for time: its list stays the inputs'.
    assert!(!model_description(&aero_models::controller::INFO).contains("1001"));
}

/// Every declared min and max is in both descriptions, on its own variable's element.
#[test]
fn declared_ranges_are_in_both_descriptions() {
    let mut ranged = 0;
    for info in ALL {
        let (v2, v3) = (model_description(info), fmi3::model_description(info));
        for v in info.variables.iter().filter(|v| v.min.is_some() || v.max.is_some()) {
            ranged += 1;
            let element2 = v2.split(&format!("<ScalarVariable name=\"{}\"", v.name)).nth(1).unwrap().split("</ScalarVariable>").next().unwrap();
            let element3 = v3.split(&format!(" name=\"{}\" valueReference=", v.name)).nth(1).unwrap().split("/>").next().unwrap();
            for (attribute, bound) in [("min", v.min), ("max", v.max)] {
                if let Some(x) = bound {
                    let text = format!("{attribute}=\"{}\"", fmu_core::model_description::real_text(x));
                    assert!(element2.contains(&text), "{}: FMI 2.0 {} lacks {text}", info.model_identifier, v.name);
                    assert!(element3.contains(&text), "{}: FMI 3.0 {} lacks {text}", info.model_identifier, v.name);
                }
            }
        }
    }
    assert!(ranged >= 30, "only {ranged} ranged variables");
}
