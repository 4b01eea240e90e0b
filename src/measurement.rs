//! The y the controller works with: the measured [q; qdot; qddot], or qdot and qddot estimated
//! from q by backward differences (docs/design.md, "Measured and differenced y").
//!
//! Not in the thesis, whose y is measured whole (Section 2.2). An arm's drives report q from
//! their encoders; qdot is often a difference of q, and qddot is rarely measured at all. With
//! `differenced_velocity` the controller takes
//! `qdot_k = (q_k - q_k-1) / dt`, the mean velocity over the sample that ends at t_k; with
//! `differenced_acceleration`, `qddot_k = (qdot_k - qdot_k-1) / dt` of the qdot it takes (the
//! measured one, or the differenced one). The inputs the differences replace are ignored (they
//! must still be finite). At the first sample, with nothing to difference against, the
//! estimates are zero: the arm starts at rest. The identification, the law, the excitation's
//! joint hold and the diagnostics all see the same y, so the predictor learns the arm as the
//! differences describe it.
//!
//! The noise of an estimate follows from the sample time: an encoder of resolution `delta`
//! rounds q with an error of standard deviation `delta / sqrt 12`; the difference multiplies it
//! by `sqrt 2 / dt` in qdot and by `sqrt 6 / dt^2` in qddot (docs/results.md, "Sensor noise").

use crate::kinematics::JointState;
use serde::{Deserialize, Serialize};

/// Which derivatives of q are estimated by backward differences instead of measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Differencing {
    /// qdot from q (`differenced_velocity`).
    pub velocity: bool,
    /// qddot from qdot (`differenced_acceleration`).
    pub acceleration: bool,
}

impl Differencing {
    /// y as measured.
    pub const NONE: Differencing = Differencing { velocity: false, acceleration: false };

    /// Whether any derivative is estimated (then the controller keeps the last y it took).
    pub fn any(&self) -> bool {
        self.velocity || self.acceleration
    }

    /// The y of this sample from the measured `y` ([q; qdot; qddot], 3n), the y taken at the
    /// last committed sample (`last`, None at the first) and the sample time `dt`.
    pub fn estimate(&self, y: &[f64], last: Option<&[f64]>, dt: f64, out: &mut JointState) {
        let n = y.len() / 3;
        out.clear();
        out.extend(y.iter().copied());
        if self.velocity {
            for c in 0..n {
                out[n + c] = last.map_or(0.0, |l| (y[c] - l[c]) / dt);
            }
        }
        if self.acceleration {
            for c in 0..n {
                out[2 * n + c] = last.map_or(0.0, |l| (out[n + c] - l[n + c]) / dt);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(d: Differencing, y: &[f64], last: Option<&[f64]>) -> Vec<f64> {
        let mut out = JointState::new();
        d.estimate(y, last, 0.01, &mut out);
        out.to_vec()
    }

    const Y: [f64; 6] = [0.5, -0.2, 1.0, 2.0, 30.0, 40.0];
    const LAST: [f64; 6] = [0.49, -0.21, 0.9, 1.5, 0.0, 0.0];

    #[test]
    fn measured_y_passes_through() {
        assert_eq!(estimate(Differencing::NONE, &Y, Some(&LAST)), Y.to_vec());
        assert!(!Differencing::NONE.any());
    }

    #[test]
    fn acceleration_is_the_difference_of_the_measured_velocity() {
        let d = Differencing { velocity: false, acceleration: true };
        let y = estimate(d, &Y, Some(&LAST));
        assert_eq!(&y[..4], &Y[..4]);
        assert!((y[4] - (1.0 - 0.9) / 0.01).abs() < 1e-12 && (y[5] - (2.0 - 1.5) / 0.01).abs() < 1e-12, "{y:?}");
    }

    #[test]
    fn both_from_q_difference_the_differenced_velocity() {
        let d = Differencing { velocity: true, acceleration: true };
        let y = estimate(d, &Y, Some(&LAST));
        assert_eq!(&y[..2], &Y[..2]);
        let v = [(0.5 - 0.49) / 0.01, (-0.2 + 0.21) / 0.01];
        assert!((y[2] - v[0]).abs() < 1e-12 && (y[3] - v[1]).abs() < 1e-12, "{y:?}");
        assert!((y[4] - (v[0] - 0.9) / 0.01).abs() < 1e-9 && (y[5] - (v[1] - 1.5) / 0.01).abs() < 1e-9, "{y:?}");
    }

    #[test]
    fn the_first_sample_starts_at_rest() {
        let d = Differencing { velocity: true, acceleration: true };
        assert_eq!(estimate(d, &Y, None), vec![0.5, -0.2, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn differences_of_a_parabola_are_its_mean_derivatives() {
        // q = a t^2 / 2 sampled at dt: the backward difference of q is the velocity at the
        // middle of the sample, a (t - dt / 2), and the difference of that is a
        let (a, dt) = (3.0, 0.01);
        let d = Differencing { velocity: true, acceleration: true };
        let mut last: Option<JointState> = None;
        let mut out = JointState::new();
        for k in 0..5 {
            let t = k as f64 * dt;
            let q = 0.5 * a * t * t;
            d.estimate(&[q, q, 0.0, 0.0, 0.0, 0.0], last.as_deref(), dt, &mut out);
            if k >= 1 {
                assert!((out[2] - a * (t - dt / 2.0)).abs() < 1e-9, "k {k}: {out:?}");
            }
            if k >= 2 {
                assert!((out[4] - a).abs() < 1e-6, "k {k}: {out:?}");
            }
            last = Some(out.clone());
        }
    }
}
