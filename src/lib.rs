//! The shared library of the helicopter FMUs: the three models of `aero-models`, exported
//! by `fmu-core` as FMI 2.0 and FMI 3.0, Co-Simulation and Model Exchange.

fmu_core::export_fmus!(aero_models::Helicopter, aero_models::Controller, aero_models::Daq);

/// The facts of the exported model `id` (its modelIdentifier).
pub fn by_identifier(id: &str) -> Option<&'static fmu_core::model::ModelInfo> {
    MODELS.iter().copied().find(|m| m.model_identifier == id)
}
