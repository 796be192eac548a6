//! The models this library serves. The shared library is the same in both `.fmu` files;
//! fmi2Instantiate picks the model whose GUID the importer passes.

pub mod controller;
pub mod helicopter;

use crate::model::ModelInfo;

pub static ALL: [&ModelInfo; 2] = [&helicopter::INFO, &controller::INFO];

pub fn by_identifier(id: &str) -> Option<&'static ModelInfo> {
    ALL.iter().copied().find(|m| m.model_identifier == id)
}
