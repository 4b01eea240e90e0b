//! The FMI 2.0 Co-Simulation glue shared by the mfosc FMUs, in the manner of the Modelica
//! Reference-FMUs: one layer that owns the instance state machine, the argument checks, the
//! value store and logging, so that each model is plain safe Rust.
//!
//! - [`variables`]: the variable declarations, the one source of truth of a model's interface;
//! - [`description`]: `modelDescription.xml` generated from them;
//! - [`instance`]: the [`Model`] trait and the state machine;
//! - [`logger`]: the environment's logger, with log categories;
//! - [`export`]: the C boundary (the only `unsafe`), whose `#[no_mangle]` symbols each FMU
//!   crate includes from `fmi2_functions.rs` with `fmi2_functions_path!`.

pub use fmi_sys::fmi2 as sys;

pub mod description;
pub mod export;
pub mod instance;
pub mod logger;
pub mod variables;

pub use description::{DefaultExperiment, ModelInfo};
pub use instance::{Context, Failure, Model, ModelError, ModelResult, Severity, StepStatus};
pub use variables::{Block, Causality, Declaration, EnumType, TableCell, Type, Values, Variability, VariableTable};
