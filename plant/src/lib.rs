//! Plant FMU `Planar2RArm`: the rigid two-link planar arm of the thesis, Section 6.2.
//!
//! - [`dynamics`]: rigid-body dynamics, contact, friction and the RK4 integrator (safe Rust);
//! - [`variables`]: the FMU's variables, the one source of truth of its interface;
//! - [`fmu`]: the model behind the shared FMI glue.

pub mod dynamics;
pub mod fmu;
pub mod variables;

/// The model the exported FMI functions serve.
pub type FmuModel = fmu::Planar2RArm;

#[path = "../../fmi2/src/fmi2_functions.rs"]
mod fmi2_functions;
