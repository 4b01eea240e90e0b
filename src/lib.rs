//! mfosc: model-free operational-space control of robot manipulators (Saleem 2009),
//! shipped as the FMI 2.0 Co-Simulation FMU `MfoscPlanar2R`.
//!
//! One module per concept: [`variables`] (the FMU interface), [`fmu`] (the model behind the
//! shared FMI glue), [`controller`] (the sequence of a sample), [`excitation`],
//! [`identification`], [`change`] (sudden changes of the arm), [`measurement`] (the y taken: measured or differenced), [`kinematics`] (with [`urdf`]: serial arms from their URDF, and [`parallel`]: the 3-RPR), [`weights`], [`synthesis`], [`interaction`] (the force loop), [`rng`] (the seeded PRNG of the tests).

pub mod change;
pub mod controller;
pub mod excitation;
pub mod fmu;
pub mod identification;
pub mod interaction;
pub mod kinematics;
pub mod measurement;
pub mod parallel;
pub mod rng;
pub mod synthesis;
pub mod urdf;
pub mod variables;
pub mod weights;

/// The model the exported FMI functions serve.
#[cfg(feature = "planar2r-fmu")]
pub type FmuModel = fmu::MfoscPlanar2R;

/// The exported FMI functions of `MfoscPlanar2R` (off in the crates of other robots' FMUs,
/// which export their own: `fmu-build --urdf`).
#[cfg(feature = "planar2r-fmu")]
#[path = "../fmi2/src/fmi2_functions.rs"]
mod fmi2_functions;
