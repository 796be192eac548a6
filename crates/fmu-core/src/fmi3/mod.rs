//! The FMI 3.0 skin: its modelDescription.xml (`description`), over the same models and
//! instance core as FMI 2.0.

pub mod description;
pub mod exports;
pub mod ffi;
pub mod machine;
