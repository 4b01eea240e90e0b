//! The subspace predictor `[Lw Ltau]` (2.13) and its predictions (2.14).

use faer::Mat;

use super::window::{check_len, DataWindow};
use super::IdentificationError;

/// `[y_k; ...; y_{k+i-1}] ~ Lw w_p + Ltau tau_f` (2.14), acting on raw (unscaled) data.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Predictor {
    /// `Lw` (3in x 4in): columns follow `w_p = [tau_{k-i..k-1}; y_{k-i..k-1}]`.
    #[serde(with = "super::state::mat")]
    pub lw: Mat<f64>,
    /// `Ltau` (3in x in): columns follow `tau_f = [tau_k; ...; tau_{k+i-1}]`.
    #[serde(with = "super::state::mat")]
    pub ltau: Mat<f64>,
    /// Numerical rank of the row-scaled `G = [Tp; Yp; Tf]` it was computed from.
    pub rank: usize,
    joints: usize,
    horizon: usize,
}

impl Predictor {
    /// An all-zero predictor of rank 0 for `n` joints and horizon `i`.
    pub fn zeros(joints: usize, horizon: usize) -> Self {
        let ni = joints * horizon;
        Predictor { lw: Mat::zeros(3 * ni, 4 * ni), ltau: Mat::zeros(3 * ni, ni), rank: 0, joints, horizon }
    }

    /// `n`.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// `i`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Whether it is a predictor for `joints` joints and horizon `horizon`, every matrix of
    /// its size (a restored state is checked with this).
    pub fn fits(&self, joints: usize, horizon: usize) -> bool {
        let ni = joints * horizon;
        self.joints == joints
            && self.horizon == horizon
            && (self.lw.nrows(), self.lw.ncols()) == (3 * ni, 4 * ni)
            && (self.ltau.nrows(), self.ltau.ncols()) == (3 * ni, ni)
    }

    /// `(n i, 3 n i)`: torque and output sizes over the horizon.
    pub fn sizes(&self) -> (usize, usize) {
        (self.ltau.ncols(), self.ltau.nrows())
    }

    /// The i-step prediction (2.14): `out = Lw w_p + Ltau tau_f` (3in values).
    pub fn predict_horizon(&self, w_p: &[f64], tau_f: &[f64], out: &mut [f64]) -> Result<(), IdentificationError> {
        let (ni, p) = self.sizes();
        check_len("w_p", w_p, 4 * ni)?;
        check_len("tau_f", tau_f, ni)?;
        check_len("prediction output", out, p)?;
        out.fill(0.0);
        for (c, &w) in w_p.iter().enumerate() {
            for (o, &l) in out.iter_mut().zip(self.lw.col_as_slice(c)) {
                *o += l * w;
            }
        }
        for (c, &t) in tau_f.iter().enumerate() {
            for (o, &l) in out.iter_mut().zip(self.ltau.col_as_slice(c)) {
                *o += l * t;
            }
        }
        Ok(())
    }

    /// One-step-ahead prediction of `y_k` (3n values): the first block row of (2.14), with
    /// `tau_now = tau_k` and the later torques `tau_{k+1..k+i-1}` held at `tau_now`.
    ///
    /// Why held: the actuator holds each torque over its sample (zero-order hold), the PRBS
    /// excitation holds its level over many samples, and on data from a causal system the
    /// least-squares weights of `y_k` on later torques are zero up to what closed-loop
    /// correlation puts there; holding is the guess that is exact whenever the torque does not
    /// change. For any other choice call [`predict_horizon`](Self::predict_horizon).
    pub fn predict_next(&self, w_p: &[f64], tau_now: &[f64], out: &mut [f64]) -> Result<(), IdentificationError> {
        let (ni, n) = (self.joints * self.horizon, self.joints);
        check_len("w_p", w_p, 4 * ni)?;
        check_len("tau_now", tau_now, n)?;
        check_len("prediction output", out, 3 * n)?;
        out.fill(0.0);
        for (c, &w) in w_p.iter().enumerate() {
            let col = &self.lw.col_as_slice(c)[..3 * n];
            for (o, &l) in out.iter_mut().zip(col) {
                *o += l * w;
            }
        }
        self.add_held_torque(tau_now, out);
        Ok(())
    }

    /// As [`predict_next`](Self::predict_next), reading `w_p` straight from the window's
    /// newest `i` samples.
    pub fn predict_next_from_window(
        &self,
        window: &DataWindow,
        tau_now: &[f64],
        out: &mut [f64],
    ) -> Result<(), IdentificationError> {
        let (n, i) = (self.joints, self.horizon);
        if window.joints() != n || window.horizon() != i {
            return Err(IdentificationError::DimensionMismatch {
                what: "window joints x horizon (vs the predictor's)",
                expected: n * i,
                got: window.joints() * window.horizon(),
            });
        }
        check_len("tau_now", tau_now, n)?;
        check_len("prediction output", out, 3 * n)?;
        if window.len() < i {
            return Err(IdentificationError::NotEnoughSamples { have: window.len(), need: i });
        }
        out.fill(0.0);
        let t0 = window.len() - i;
        for s in 0..i {
            for (a, &w) in window.tau(t0 + s).iter().enumerate() {
                let col = &self.lw.col_as_slice(s * n + a)[..3 * n];
                for (o, &l) in out.iter_mut().zip(col) {
                    *o += l * w;
                }
            }
            for (a, &w) in window.y(t0 + s).iter().enumerate() {
                let col = &self.lw.col_as_slice(n * i + s * 3 * n + a)[..3 * n];
                for (o, &l) in out.iter_mut().zip(col) {
                    *o += l * w;
                }
            }
        }
        self.add_held_torque(tau_now, out);
        Ok(())
    }

    fn add_held_torque(&self, tau_now: &[f64], out: &mut [f64]) {
        let n = tau_now.len();
        for c in 0..self.ltau.ncols() {
            let t = tau_now[c % n];
            let col = &self.ltau.col_as_slice(c)[..out.len()];
            for (o, &l) in out.iter_mut().zip(col) {
                *o += l * t;
            }
        }
    }
}
