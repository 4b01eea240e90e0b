//! Plant FMU models of serial arms from their URDF: the rigid-body dynamics of `urdf-chain`
//! (RNEA, M(q) and Cholesky; the URDF's inertials), gravity, joint friction, sensor noise, a
//! payload at the tip and a load added at a time, the torque held over each communication step
//! and integrated by RK4 in fixed substeps.
//!
//! The crate has no exported FMI functions: `fmu-build --urdf PATH --plant` writes a small crate
//! for the arm that instantiates [`urdf_plant!`] and exports them (docs/robots.md).
//!
//! Sampling convention (as the 2R plant's): the outputs at t + h are the state at the end of
//! the step, with qddot and tau_g under the torque held during it; no output depends directly on
//! the input set at the same communication point, except in initialization mode.

pub mod model;
pub mod variables;
pub mod wall;

pub use model::{ArmSpec, UrdfArm};
pub use urdf_chain::ChainSpec;
pub use variables::{declarations, out, par, real, Layout};

use mfosc_fmi2::instance::MAX_INTERNAL_STEPS;
use mfosc_fmi2::{Context, ModelError};

/// Counter-based Gaussian noise: a pure function of (seed, step, channel), so that outputs are
/// reproducible, restored FMU states continue identically, and there is no RNG state to save.
/// The workspace's one PRNG, ChaCha8, seeded with `seed`, on stream `channel`, at the words of
/// `step` (16 per step), drawn through `rand_distr::StandardNormal`.
pub fn gaussian(seed: u64, step: u64, channel: u64) -> f64 {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(channel);
    rng.set_word_pos(u128::from(step) * 16);
    rng.sample(rand_distr::StandardNormal)
}

/// The sensors' reading of y = [q; qdot; qddot] (n joints each), in place of the exact one:
/// Gaussian noise of standard deviation `std[0]`, `std[1]`, `std[2]` on q, qdot and qddot
/// ([`gaussian`], channel the index in y), then q rounded to the nearest multiple of
/// `encoder_resolution` (an encoder's quantization; 0: not rounded).
pub fn sense_y(y: &mut [f64], std: [f64; 3], encoder_resolution: f64, seed: u64, step: u64) {
    let n = y.len() / 3;
    for (k, y) in y.iter_mut().enumerate() {
        let s = std[k / n];
        if s > 0.0 {
            *y += s * gaussian(seed, step, k as u64);
        }
        if k < n && encoder_resolution > 0.0 {
            *y = (*y / encoder_resolution).round() * encoder_resolution;
        }
    }
}

/// The number of RK4 substeps of a step `dt` with substeps of at most `max_substep`, tolerating
/// `dt` being a multiple of `max_substep` up to rounding (1 ms / 0.1 ms -> 10); at least 1.
pub fn substeps(dt: f64, max_substep: f64) -> f64 {
    if max_substep > 0.0 && max_substep.is_finite() {
        ((dt / max_substep) * (1.0 - 1e-12)).ceil().max(1.0)
    } else {
        1.0
    }
}

/// The RK4 substeps of a communication step of `step` s with substeps of at most
/// `max_substep` ([`substeps`]), or the refusal of a step that needs more than one step may
/// run; logged under `logStep`.
pub fn plan_substeps(step: f64, max_substep: f64, time: f64, ctx: &Context) -> Result<f64, ModelError> {
    let count = substeps(step, max_substep);
    if count > MAX_INTERNAL_STEPS as f64 {
        return Err(ModelError::refused(format!(
            "fmi2DoStep: a step of {step} s needs {count:e} substeps of max_substep = {max_substep} s, \
             more than the {MAX_INTERNAL_STEPS} one step may run (use shorter communication steps)"
        )));
    }
    if ctx.is_enabled("logStep") {
        ctx.debug("logStep", &format!("t = {time}: {count} RK4 substeps of {} s", step / count));
    }
    Ok(count)
}

/// A plant FMU model for the serial arm of a `const` [`ArmSpec`] (its URDF compiled in):
/// defines the marker type `$arm` and `FmuModel`, the model the exported FMI functions serve.
#[macro_export]
macro_rules! urdf_plant {
    ($arm:ident, $spec:path) => {
        #[derive(Clone, Copy, Debug)]
        pub struct $arm;

        impl $crate::model::Plant for $arm {
            const SPEC: $crate::ArmSpec = $spec;
            const LAYOUT: $crate::Layout = $crate::Layout::new($spec.chain.joints);
            fn info() -> &'static $crate::model::ModelInfo {
                static INFO: $crate::model::ModelInfo = $crate::model::plant_info($spec.chain.identifier, $spec.chain.summary);
                &INFO
            }
            fn table_cell() -> &'static $crate::model::TableCell {
                static TABLE: $crate::model::TableCell = $crate::model::TableCell::new();
                &TABLE
            }
        }

        /// The model the exported FMI functions serve.
        pub type FmuModel = $crate::UrdfArm<$arm>;
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoders_round_q_only() {
        let clean = [0.123456, -0.5, 1.0, 2.0, 3.0, 4.0];
        let mut y = clean;
        sense_y(&mut y, [0.0; 3], 1e-3, 1, 0);
        assert_eq!(y, [0.123, -0.5, 1.0, 2.0, 3.0, 4.0]);
        let mut y = clean;
        sense_y(&mut y, [0.0; 3], 0.0, 1, 0);
        assert_eq!(y, clean);
        // noise first, then the encoder's rounding: q stays on the grid
        let mut y = clean;
        sense_y(&mut y, [1e-2, 0.0, 0.0], 1e-3, 1, 7);
        for (q, c) in y[..2].iter().zip(&clean) {
            assert!(((q / 1e-3).round() * 1e-3 - q).abs() < 1e-15 && (q - c).abs() < 0.1, "{y:?}");
        }
        assert_eq!(&y[2..], &clean[2..]);
    }

    #[test]
    fn noise_is_standard_normal_and_reproducible() {
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|k| gaussian(7, k, 3)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        assert_eq!(gaussian(7, 5, 3).to_bits(), gaussian(7, 5, 3).to_bits());
        assert_ne!(gaussian(7, 5, 3), gaussian(8, 5, 3));
    }
}
