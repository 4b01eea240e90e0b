//! Plant FMU `Planar3RPR`: the rigid-body dynamics of a 3-RPR planar parallel manipulator
//! (thesis Section 5.2, Figure 5.2): three legs, each a passive base revolute, an actuated
//! prismatic joint and a passive platform revolute, carrying one rigid platform.
//!
//! - [`dynamics`]: kinematics, rigid-body dynamics in the platform pose, passive-joint torques,
//!   the contact wall and the RK4 integrator (safe Rust, no allocation);
//! - [`variables`]: the FMU's variables, the one source of truth of its interface;
//! - [`fmu`]: the model behind the shared FMI glue.

pub mod dynamics;
pub mod fmu;
pub mod variables;

/// The model the exported FMI functions serve.
pub type FmuModel = fmu::Planar3RPR;

#[path = "../../fmi2/src/fmi2_functions.rs"]
mod fmi2_functions;
