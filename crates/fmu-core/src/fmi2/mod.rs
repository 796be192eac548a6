//! FMI 2.0: the `extern "C"` functions (`ffi`) and the state machines they run through
//! (`machine`), over the version-neutral instance core.

pub mod exports;
pub mod ffi;
pub mod machine;
