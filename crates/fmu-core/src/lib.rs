//! An FMI 2.0 and FMI 3.0 exporter for models written in Rust: Co-Simulation and Model
//! Exchange from one shared library, for any number of models.
//!
//! A model implements [`model::Model`] (its equations over a value array) and declares its
//! facts in a [`model::ModelInfo`] (variable table, interfaces, experiment); a `cdylib` crate
//! lists its models in [`export_fmus!`], which expands the C functions of both FMI versions
//! in that crate. The rest is here and names no model:
//! - `fmi2`, `fmi3`: each version's skin, its `extern "C"` argument conversion (`ffi`), its
//!   state machines (`machine`) and the signatures the macro expands (`exports`);
//! - `skin`: what the C boundary of every version shares (panic guard, handles, arrays);
//! - `instance`: the version-neutral core of one instance (values and their refresh, argument
//!   checks, stepping, events, FMU state);
//! - `variables`, `model_description`, `fmi3::description`: the variable table and the
//!   modelDescription.xml of each version generated from it; `token` the GUID and
//!   instantiationToken, computed at compile time from the same facts;
//! - `solver`, `fmu_state`, `logger`, `handle`, `status`.

// Comparisons are written `!(a >= b)` on purpose where a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#![deny(missing_docs)]

// The modules a model and a packager use.
pub mod model;
pub mod model_description;
pub mod solver;
pub mod status;
pub mod token;
pub mod variables;
pub mod fmi2;
pub mod fmi3;

// What the code `export_fmus!` expands in the user's crate calls: public for that, and for
// tests that drive an instance directly, but not an interface of their own.
#[doc(hidden)]
pub mod cosimulation;
mod export;
#[doc(hidden)]
pub mod fmu_state;
#[doc(hidden)]
pub mod handle;
#[doc(hidden)]
pub mod instance;
#[doc(hidden)]
pub mod logger;
#[doc(hidden)]
pub mod skin;
