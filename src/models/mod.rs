//! The models this library serves. The shared library is the same in both `.fmu` files;
//! fmi2Instantiate picks the model whose GUID the importer passes.

pub mod controller;
pub mod daq;
pub mod helicopter;

use crate::model::{Drive, EventUpdate, Model, ModelInfo, SampleSchedule, StepFailure};
use crate::variables::ValueReference;

pub static ALL: [&ModelInfo; 3] = [&helicopter::INFO, &controller::INFO, &daq::INFO];

pub fn by_identifier(id: &str) -> Option<&'static ModelInfo> {
    ALL.iter().copied().find(|m| m.model_identifier == id)
}

/// An instance's model, dispatched by a match rather than through a vtable: the get, set and
/// step paths call into the model several times per call, and a predictable three-way match
/// costs less than an indirect call that also stops inlining.
// One per instance and allocated with it; boxing the larger variant would bring back the
// indirection this enum is there to remove.
#[allow(clippy::large_enum_variant)]
pub enum AnyModel {
    Helicopter(helicopter::Helicopter),
    Controller(controller::Controller),
    Daq(daq::Daq),
}

/// Every method of `Model`, forwarded to the variant.
macro_rules! forward {
    ($(fn $name:ident(&self $(, $arg:ident: $ty:ty)*) $(-> $ret:ty)?;)* mut: $(fn $mname:ident(&mut self $(, $marg:ident: $mty:ty)*) $(-> $mret:ty)?;)*) => {
        impl Model for AnyModel {
            $(#[inline]
            fn $name(&self $(, $arg: $ty)*) $(-> $ret)? {
                match self {
                    AnyModel::Helicopter(m) => m.$name($($arg),*),
                    AnyModel::Controller(m) => m.$name($($arg),*),
                    AnyModel::Daq(m) => m.$name($($arg),*),
                }
            })*
            $(#[inline]
            fn $mname(&mut self $(, $marg: $mty)*) $(-> $mret)? {
                match self {
                    AnyModel::Helicopter(m) => m.$mname($($marg),*),
                    AnyModel::Controller(m) => m.$mname($($marg),*),
                    AnyModel::Daq(m) => m.$mname($($marg),*),
                }
            })*
        }
    };
}

forward! {
    fn info(&self) -> &'static ModelInfo;
    fn values(&self) -> &[f64];
    fn validate(&self) -> Result<(), String>;
    fn save_hidden(&self, out: &mut Vec<f64>);
    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String>;
    fn nominals(&self, out: &mut [f64]);
    fn partial(&self, unknown: ValueReference, known: ValueReference) -> Option<f64>;
    fn schedule(&self) -> Option<&SampleSchedule>;
    mut:
    fn configure(&mut self, drive: Drive);
    fn values_mut(&mut self) -> &mut [f64];
    fn update_parameters(&mut self);
    fn update_outputs(&mut self, t: f64);
    fn update_derivatives(&mut self, t: f64);
    fn exit_initialization(&mut self, t: f64);
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure>;
    fn restore_hidden(&mut self, hidden: &[f64]);
    fn event_indicators(&mut self, t: f64, out: &mut [f64]);
    fn event_update(&mut self, t: f64) -> Result<EventUpdate, StepFailure>;
}
