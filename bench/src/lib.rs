//! The per-step cost of the two FMUs measured three ways — through the real shared library
//! (dlopen, C ABI), by calling `fmu_core::instance::Instance` directly, and for plain C
//! baselines of both models compiled into this crate — plus the checks that the baselines
//! compute what the Rust models compute.

pub mod abi;
pub mod agreement;
pub mod fmu;
