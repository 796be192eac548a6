//! FMI 2.0: the `extern "C"` functions (`ffi`) and the state machines they run through
//! (`machine`), over the version-neutral instance core.

#[doc(hidden)]
pub mod exports;
#[doc(hidden)]
pub mod ffi;
#[doc(hidden)]
pub mod machine;
