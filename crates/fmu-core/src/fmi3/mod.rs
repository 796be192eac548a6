//! The FMI 3.0 skin: its modelDescription.xml (`description`), over the same models and
//! instance core as FMI 2.0.

pub mod description;
#[doc(hidden)]
pub mod exports;
#[doc(hidden)]
pub mod ffi;
#[doc(hidden)]
pub mod machine;
