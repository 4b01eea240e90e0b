//! mfosc: model-free operational-space control of robot manipulators (Saleem 2009),
//! shipped as the FMI 2.0 Co-Simulation FMU `MfoscPlanar2R`.

pub mod identification;
pub mod kinematics;
pub mod weights;
