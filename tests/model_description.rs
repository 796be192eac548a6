//! The variable tables are the one source of truth; these tests keep them and the committed
//! modelDescription files consistent.

use aero_fmu::model_description::{guid, model_description};
use aero_fmu::models::ALL;
use aero_fmu::variables::{Causality, Dependencies, Initial, Type, Variability, unit};
use std::collections::HashSet;
use std::path::Path;

#[test]
fn committed_model_descriptions_are_up_to_date() {
    for info in ALL {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription").join(format!("{}.xml", info.model_identifier));
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == model_description(info),
            "{} is stale: run build/package.sh (or target/release/aero-fmu-package) and commit it",
            path.display()
        );
    }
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
                assert!(unit(u).is_some(), "unit {u} of {} is not defined", v.name);
            }
            if let Some(d) = v.display_unit {
                let u = unit(v.unit.expect("display unit needs a unit")).unwrap();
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

#[test]
fn guids_differ_and_follow_the_content() {
    let g: Vec<&str> = ALL.iter().map(|m| guid(m)).collect();
    assert_ne!(g[0], g[1]);
    for (info, g) in ALL.iter().zip(&g) {
        assert!(model_description(info).contains(&format!("guid=\"{g}\"")));
        assert_eq!(g.len(), 38);
    }
}

#[test]
fn reals_are_written_readably_and_exactly() {
    let xml = model_description(ALL[0]);
    assert!(xml.contains("start=\"1e-10\""), "tolerance written in exponent form");
    // Empty attributes only where they mean something: no direct feedthrough.
    assert!(!xml.replace("dependencies=\"\"", "").contains("=\"\""), "no empty attributes");
    let start = xml.split("name=\"l_cm\"").nth(1).unwrap().split("start=\"").nth(1).unwrap().split('"').next().unwrap();
    assert_eq!(start.parse::<f64>().unwrap(), aero_fmu::models::helicopter::defaults::L_CM);
}
