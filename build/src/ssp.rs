//! `HelicopterLoop.ssp`: the paper's closed loop as an SSP 1.0 archive, so that an SSP importer
//! (e.g. libcosim) can run it without a hand-written master; and `HelicopterLoopDAQ.ssp`, the
//! same loop with the data acquisition `AeroDAQ` between plant and controller (plant → daq →
//! controller → daq → plant; with the DAQ's defaults it computes what the 2-FMU loop does). The
//! packager writes both per FMI version (`target/fmu/` and `target/fmu/fmi3/`): `write_ssp` takes
//! a `System` and the FMU files, and each SSD is the same for both versions, since the FMUs have the same model identifiers, file names and
//! variables (an FMI 3.0 Float64 is an `ssc:Real` connector, a Boolean an `ssc:Boolean`).
//!
//! Each archive holds `SystemStructure.ssd` and its FMUs under `resources/`. `HelicopterLoop` has
//! two components, `plant` (Helicopter2DOF) and `controller` (QuantizedAdaptiveController); every
//! output of one component is connected to the input of the same name of the other, which gives
//! x = (pitch, yaw, pitch_rate, yaw_rate) plant → controller and q(u) = (u1, u2) controller →
//! plant. Connectors (inputs, outputs and the bound parameters) and connections come from the
//! models' variable tables. The controller's parameters of the paper's Section IV with one
//! quantized scenario (l1 = l2 = 1 V) are bound inline with an `ssv:ParameterSet`; all other
//! values are the FMUs' defaults, which already are the paper's.
//!
//! The archives are written by `fmu_packager::ssp`. The co-simulation algorithm is not part of SSP 1.0, so each importer takes it from a vendor
//! annotation of its own, both written from [`STEP_SIZE`]: libcosim from `osp:FixedStepAlgorithm`
//! in the `ssd:DefaultExperiment`, OMSimulator from `oms:FixedStepMaster` in the system's
//! `ssd:Annotations` (without it OMSimulator cannot tell which kind of system to create and
//! refuses the import).
//!
//! libcosim reads the SSD with boost::property_tree and OMSimulator with pugixml, neither of
//! which resolves namespaces: the element names must carry exactly the prefixes `ssd:`, `ssc:`,
//! `ssv:`, `osp:` and `oms:`, as written here.

use aero_models::{controller, daq, helicopter};
use fmu_packager::ssp::{Connection, System, same_name_connections};

/// Component names in the SSD (= libcosim's slave / instance names).
pub const PLANT: &str = "plant";
pub const CONTROLLER: &str = "controller";
pub const DAQ: &str = "daq";

/// Name of the parameter set bound to the controller.
pub const PARAMETER_SET: &str = "paper_l1";

/// The controller parameters bound in the SSD: Section IV of the paper, l1 = l2 = 1 V, u_k0 = 0.
pub const CONTROLLER_PARAMETERS: &[(&str, f64)] = &[
    ("c1", 6.0),
    ("c2", 6.0),
    ("c3", 3.0),
    ("c4", 3.0),
    ("l1", 1.0),
    ("l2", 1.0),
    ("u10", 0.0),
    ("u20", 0.0),
];

pub const START_TIME: f64 = 0.0;
pub const STOP_TIME: f64 = 50.0;
/// Communication step of the main job; given to libcosim and OMSimulator as their fixed step.
pub const STEP_SIZE: f64 = 1e-3;

/// What both systems share: the main job's experiment and the parameter set's name.
fn experiment() -> System {
    System {
        name: "",
        description: "",
        components: Vec::new(),
        connections: Vec::new(),
        parameter_set: PARAMETER_SET,
        start_time: START_TIME,
        stop_time: STOP_TIME,
        step_size: STEP_SIZE,
        generation_tool: "aero-fmu-package",
    }
}

/// The paper's loop: plant and controller.
pub fn helicopter_loop() -> System {
    System {
        name: "HelicopterLoop",
        description: "Quanser Aero 2-DOF helicopter under adaptive backstepping control with uniformly quantized inputs (l1 = l2 = 1 V)",
        components: vec![(PLANT, &helicopter::INFO, &[]), (CONTROLLER, &controller::INFO, CONTROLLER_PARAMETERS)],
        connections: connections(),
        ..experiment()
    }
}

/// The paper's loop with the data acquisition between plant and controller, at its defaults
/// (every effect off).
pub fn daq_loop() -> System {
    System {
        name: "HelicopterLoopDAQ",
        description: "Quanser Aero 2-DOF helicopter under adaptive backstepping control with uniformly quantized inputs (l1 = l2 = 1 V), through the data acquisition AeroDAQ (all effects off by default)",
        components: vec![
            (PLANT, &helicopter::INFO, &[]),
            (DAQ, &daq::INFO, &[]),
            (CONTROLLER, &controller::INFO, CONTROLLER_PARAMETERS),
        ],
        connections: daq_connections(),
        ..experiment()
    }
}

/// The loop: plant outputs → controller inputs, then controller outputs → plant inputs.
pub fn connections() -> Vec<Connection> {
    let mut c = same_name_connections(PLANT, &helicopter::INFO, CONTROLLER, &controller::INFO);
    c.extend(same_name_connections(CONTROLLER, &controller::INFO, PLANT, &helicopter::INFO));
    c
}

/// The loop through the DAQ: plant outputs → DAQ inputs of the same names, the DAQ's
/// measurements `<x>_meas` → controller inputs `<x>`, the controller's q(u) `u<k>` → DAQ inputs
/// `u<k>_cmd`, the DAQ's applied voltages → plant inputs of the same names.
pub fn daq_connections() -> Vec<Connection> {
    let mut c = same_name_connections(PLANT, &helicopter::INFO, DAQ, &daq::INFO);
    let name = |vr: u32| daq::VARIABLES[vr as usize].name;
    for (meas, x) in daq::MEAS.into_iter().zip(daq::TRUE) {
        c.push(Connection { start_element: DAQ, start_connector: name(meas), end_element: CONTROLLER, end_connector: name(x) });
    }
    for (u, cmd) in controller::U.into_iter().zip(daq::U_CMD) {
        c.push(Connection { start_element: CONTROLLER, start_connector: controller::VARIABLES[u as usize].name, end_element: DAQ, end_connector: name(cmd) });
    }
    c.extend(same_name_connections(DAQ, &daq::INFO, PLANT, &helicopter::INFO));
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_core::model_description::real_text;
    use fmu_packager::ssp::system_structure;

    #[test]
    fn the_loop_is_the_six_connections_of_the_paper() {
        let got: Vec<_> = connections()
            .into_iter()
            .map(|c| format!("{}.{}->{}.{}", c.start_element, c.start_connector, c.end_element, c.end_connector))
            .collect();
        assert_eq!(
            got,
            [
                "plant.pitch->controller.pitch",
                "plant.yaw->controller.yaw",
                "plant.pitch_rate->controller.pitch_rate",
                "plant.yaw_rate->controller.yaw_rate",
                "controller.u1->plant.u1",
                "controller.u2->plant.u2",
            ]
        );
    }

    #[test]
    fn every_connection_has_its_connectors_declared() {
        for system in [helicopter_loop(), daq_loop()] {
            let ssd = system_structure(&system).unwrap();
            every_connector_declared(&ssd, &system.connections);
        }
    }

    fn every_connector_declared(ssd: &str, connections: &[Connection]) {
        for c in connections {
            for (element, connector, kind) in
                [(c.start_element, c.start_connector, "output"), (c.end_element, c.end_connector, "input")]
            {
                let component = ssd.split("<ssd:Component ").find(|s| s.starts_with(&format!("name=\"{element}\""))).unwrap();
                let component = &component[..component.find("</ssd:Component>").unwrap()];
                let decl = format!("<ssd:Connector name=\"{connector}\" kind=\"{kind}\"><ssc:Real/></ssd:Connector>");
                assert!(component.contains(&decl), "{element} lacks {decl}");
            }
        }
    }

    #[test]
    fn bound_parameters_are_the_papers_and_exist() {
        let ssd = system_structure(&helicopter_loop()).unwrap();
        for (p, v) in CONTROLLER_PARAMETERS {
            assert!(ssd.contains(&format!("<ssv:Parameter name=\"{p}\"><ssv:Real value=\"{}\"/></ssv:Parameter>", real_text(*v))));
        }
        assert!(ssd.contains("<ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"50.0\">"));
    }

    /// plant → daq → controller → daq → plant, each signal once, by the fixed names.
    #[test]
    fn the_daq_loop_puts_the_daq_on_both_paths() {
        let got: Vec<_> = daq_connections()
            .into_iter()
            .map(|c| format!("{}.{}->{}.{}", c.start_element, c.start_connector, c.end_element, c.end_connector))
            .collect();
        assert_eq!(
            got,
            [
                "plant.pitch->daq.pitch",
                "plant.yaw->daq.yaw",
                "plant.pitch_rate->daq.pitch_rate",
                "plant.yaw_rate->daq.yaw_rate",
                "daq.pitch_meas->controller.pitch",
                "daq.yaw_meas->controller.yaw",
                "daq.pitch_rate_meas->controller.pitch_rate",
                "daq.yaw_rate_meas->controller.yaw_rate",
                "controller.u1->daq.u1_cmd",
                "controller.u2->daq.u2_cmd",
                "daq.u1->plant.u1",
                "daq.u2->plant.u2",
            ]
        );
        let ssd = system_structure(&daq_loop()).unwrap();
        assert!(ssd.contains("<ssd:System name=\"HelicopterLoopDAQ\""));
        assert!(ssd.contains("source=\"resources/AeroDAQ.fmu\""));
    }

    /// The 2-FMU loop's SSD, byte for byte, so that any change to it is deliberate: the
    /// importers' tests and any user's tooling rely on it.
    #[test]
    fn the_two_fmu_ssd_is_unchanged() {
        let ssd = system_structure(&helicopter_loop()).unwrap();
        assert_eq!(ssd.len(), 8290);
        // FNV-1a, 64 bits.
        let hash = ssd.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3));
        assert_eq!(hash, 0x9fa7_e898_5b27_41b7);
    }

    #[test]
    fn an_unknown_parameter_is_an_error() {
        for parameters in [&[("no_such", 1.0)][..], &[("u1", 1.0)]] {
            let system = System { components: vec![(CONTROLLER, &controller::INFO, parameters)], ..helicopter_loop() };
            assert!(system_structure(&system).is_err());
        }
    }
}
