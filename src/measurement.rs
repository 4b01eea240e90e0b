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
//!
//! `difference_span` m > 1 takes the differences over m samples instead of one,
//! `qdot_k = (q_k - q_k-m) / (m dt)` and `qddot_k = (qdot_k - qdot_k-m) / (m dt)`, which is
//! `(q_k - 2 q_k-m + q_k-2m) / (m dt)^2` when both are differenced: the noise falls by m in qdot
//! and by m^2 in qddot, at the cost of a lag of m / 2 samples in qdot and m in qddot. At 1 ms,
//! m = 10 gives the noise the 10 ms sample gives with m = 1. Until m samples have been taken,
//! the span is the samples there are.

use crate::kinematics::JointState;
use serde::{Deserialize, Serialize};

/// Which derivatives of q are estimated by backward differences instead of measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Differencing {
    /// qdot from q (`differenced_velocity`).
    pub velocity: bool,
    /// qddot from qdot (`differenced_acceleration`).
    pub acceleration: bool,
    /// The samples a difference spans (`difference_span`, at least 1).
    #[serde(default = "one")]
    pub span: u32,
}

fn one() -> u32 {
    1
}

impl Default for Differencing {
    fn default() -> Self {
        Differencing::NONE
    }
}

/// The largest `difference_span`.
pub const MAX_SPAN: u32 = 100;

impl Differencing {
    /// y as measured.
    pub const NONE: Differencing = Differencing { velocity: false, acceleration: false, span: 1 };

    /// Whether any derivative is estimated (then the controller keeps the last y's it took).
    pub fn any(&self) -> bool {
        self.velocity || self.acceleration
    }

    /// The y's the controller keeps (`span` of them while it differences, none otherwise).
    pub fn kept(&self) -> usize {
        if self.any() {
            self.span as usize
        } else {
            0
        }
    }

    /// The y of this sample from the measured `y` ([q; qdot; qddot], 3n), the y's taken at the
    /// last committed samples (`history`, oldest first, at most `span` of them; empty at the
    /// first) and the sample time `dt`: the differences against the oldest.
    pub fn estimate(&self, y: &[f64], history: &[f64], dt: f64, out: &mut JointState) {
        let n = y.len() / 3;
        out.clear();
        out.extend(y.iter().copied());
        let taken = if n == 0 { 0 } else { history.len() / (3 * n) };
        let old = (taken > 0).then(|| &history[..3 * n]);
        let h = taken as f64 * dt;
        if self.velocity {
            for c in 0..n {
                out[n + c] = old.map_or(0.0, |l| (y[c] - l[c]) / h);
            }
        }
        if self.acceleration {
            for c in 0..n {
                out[2 * n + c] = old.map_or(0.0, |l| (out[n + c] - l[n + c]) / h);
            }
        }
    }

    /// history <- the last `span` taken y's after `y` was taken (oldest first), without
    /// allocating once the history is full.
    pub fn remember(&self, y: &[f64], history: &mut Vec<f64>) {
        let m = y.len() * self.kept();
        if m == 0 {
            return;
        }
        if history.len() >= m {
            let drop = history.len() + y.len() - m;
            history.copy_within(drop.., 0);
            history.truncate(m - y.len());
        }
        history.extend_from_slice(y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(d: Differencing, y: &[f64], last: Option<&[f64]>) -> Vec<f64> {
        let mut out = JointState::new();
        d.estimate(y, last.unwrap_or(&[]), 0.01, &mut out);
        out.to_vec()
    }

    const BOTH: Differencing = Differencing { velocity: true, acceleration: true, span: 1 };

    const Y: [f64; 6] = [0.5, -0.2, 1.0, 2.0, 30.0, 40.0];
    const LAST: [f64; 6] = [0.49, -0.21, 0.9, 1.5, 0.0, 0.0];

    #[test]
    fn measured_y_passes_through() {
        assert_eq!(estimate(Differencing::NONE, &Y, Some(&LAST)), Y.to_vec());
        assert!(!Differencing::NONE.any());
    }

    #[test]
    fn acceleration_is_the_difference_of_the_measured_velocity() {
        let d = Differencing { velocity: false, acceleration: true, span: 1 };
        let y = estimate(d, &Y, Some(&LAST));
        assert_eq!(&y[..4], &Y[..4]);
        assert!((y[4] - (1.0 - 0.9) / 0.01).abs() < 1e-12 && (y[5] - (2.0 - 1.5) / 0.01).abs() < 1e-12, "{y:?}");
    }

    #[test]
    fn both_from_q_difference_the_differenced_velocity() {
        let d = BOTH;
        let y = estimate(d, &Y, Some(&LAST));
        assert_eq!(&y[..2], &Y[..2]);
        let v = [(0.5 - 0.49) / 0.01, (-0.2 + 0.21) / 0.01];
        assert!((y[2] - v[0]).abs() < 1e-12 && (y[3] - v[1]).abs() < 1e-12, "{y:?}");
        assert!((y[4] - (v[0] - 0.9) / 0.01).abs() < 1e-9 && (y[5] - (v[1] - 1.5) / 0.01).abs() < 1e-9, "{y:?}");
    }

    #[test]
    fn the_first_sample_starts_at_rest() {
        let d = BOTH;
        assert_eq!(estimate(d, &Y, None), vec![0.5, -0.2, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn differences_of_a_parabola_are_its_mean_derivatives() {
        // q = a t^2 / 2 sampled at dt: the backward difference of q is the velocity at the
        // middle of the sample, a (t - dt / 2), and the difference of that is a
        let (a, dt) = (3.0, 0.01);
        let d = BOTH;
        let mut history = Vec::new();
        let mut out = JointState::new();
        for k in 0..5 {
            let t = k as f64 * dt;
            let q = 0.5 * a * t * t;
            d.estimate(&[q, q, 0.0, 0.0, 0.0, 0.0], &history, dt, &mut out);
            if k >= 1 {
                assert!((out[2] - a * (t - dt / 2.0)).abs() < 1e-9, "k {k}: {out:?}");
            }
            if k >= 2 {
                assert!((out[4] - a).abs() < 1e-6, "k {k}: {out:?}");
            }
            d.remember(&out, &mut history);
        }
    }

    #[test]
    fn a_span_of_m_differences_over_m_samples() {
        // q = a t^2 / 2 + b t: with span m the velocity is the mean over the last m samples,
        // a (t - m dt / 2) + b, and the acceleration a (once 2 m samples are taken); before m
        // samples the span is the samples taken; the history keeps m y's, oldest first
        let (a, b, dt, m) = (3.0, 0.7, 0.001, 10u32);
        let d = Differencing { velocity: true, acceleration: true, span: m };
        let mut history = Vec::with_capacity(6 * m as usize);
        let mut out = JointState::new();
        for k in 0..40usize {
            let t = k as f64 * dt;
            let q = 0.5 * a * t * t + b * t;
            d.estimate(&[q, -q, 0.0, 0.0, 0.0, 0.0], &history, dt, &mut out);
            let span = k.min(m as usize) as f64 * dt;
            if k >= 1 {
                let want = a * (t - span / 2.0) + b;
                assert!((out[2] - want).abs() < 1e-9 && (out[3] + want).abs() < 1e-9, "k {k}: {out:?}");
            }
            if k >= 2 * m as usize {
                assert!((out[4] - a).abs() < 1e-6 && (out[5] + a).abs() < 1e-6, "k {k}: {out:?}");
            }
            let before = history.capacity();
            d.remember(&out, &mut history);
            assert_eq!(history.len(), 6 * (k + 1).min(m as usize));
            assert_eq!(&history[history.len() - 6..], &out[..]);
            assert_eq!(history.capacity(), before, "no allocation");
        }
    }

    #[test]
    fn a_span_of_one_is_the_difference_with_the_last_sample() {
        // the history of span 1 is the last y: the same bits as a difference with it
        let mut history = Vec::new();
        BOTH.remember(&LAST, &mut history);
        assert_eq!(history, LAST.to_vec());
        let y = estimate(BOTH, &Y, Some(&LAST));
        let mut out = JointState::new();
        BOTH.estimate(&Y, &history, 0.01, &mut out);
        assert_eq!(out.to_vec(), y);
        BOTH.remember(&Y, &mut history);
        assert_eq!(history, Y.to_vec());
        assert!(Differencing::NONE.kept() == 0 && BOTH.kept() == 1);
    }
}
