//! The operational-space problem of one sample (thesis Figure 6.1, steps "build M1, M2" and
//! "synthesize"): the kinematic maps at y_k, the horizon matrices M1 (3.30) and M2 (3.31), the
//! known reference over the horizon and the column v = r_known - tile(c), then the law.
//!
//! Where the known reference comes from ([`ReferencePreview`]):
//! - `None`: the thesis' information pattern (3.58): the reference enters only through the state
//!   of W1; v = -tile(c) (zero for the thesis N1). Diverges on the 2R arm (issue 4, measured).
//! - `Hold`: the current clamped reference (6.7) held over the horizon.
//! - `Extrapolate` (default): the FMU's reference input is [x_r; xdot_r; xddot_r] at t_k; the
//!   horizon block m (the prediction of y_{k+m}, m = 1..i) gets its second-order Taylor
//!   extrapolation x_r + xdot_r h + xddot_r h^2 / 2, xdot_r + xddot_r h, xddot_r at h = m dt,
//!   each position clamped (6.7) about the current position. This is the preview of the
//!   reading notes (item 2) built from what one FMI input carries; on a smooth reference it
//!   differs from the true preview by |x_r'''| h^3 / 6 (1e-5 m for the 0.1 m, 8 s circle at
//!   h = 0.1 s).

use faer::Mat;
use serde::{Deserialize, Serialize};

use super::hinf::{HinfError, HinfInputs, HinfScalars, HinfWorkspace};
use crate::identification::Predictor;
use crate::kinematics::{clamped_reference, fill_block_diag, tile, Kinematics, KinematicMaps, KinematicsError, N1Form};
use crate::weights::Weights;

/// Where the law's known reference over the horizon comes from (`reference_preview`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReferencePreview {
    /// The thesis (3.58): no known reference; it enters through x_w1 only.
    None = 1,
    /// The current clamped reference held over the horizon.
    Hold = 2,
    /// Second-order Taylor extrapolation of the reference input over the horizon, clamped.
    #[default]
    Extrapolate = 3,
}

impl ReferencePreview {
    /// From the value of the `reference_preview` enumeration.
    pub fn from_value(v: i32) -> Option<Self> {
        [Self::None, Self::Hold, Self::Extrapolate].into_iter().find(|p| *p as i32 == v)
    }
}

/// Which synthesis runs at a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Synthesis {
    /// Theorem 3.1 (closed form 3.64 with the known term).
    Hinf,
    /// Theorem 3.2 with the known reference and the weight states (gamma -> infinity limit).
    H2,
}

/// How gamma is chosen for the H-infinity law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum GammaRule {
    /// gamma = gamma_factor max(gamma_min, sqrt(lambda_max P)): a true min-max saddle (issue 4).
    #[default]
    Saddle,
    /// gamma = gamma_factor gamma_min (3.29), the thesis' choice (the max-min point).
    Thesis,
}

/// The fixed setup of the per-sample problem.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProblemSetup {
    pub synthesis: Synthesis,
    pub n1_form: N1Form,
    pub preview: ReferencePreview,
    pub gamma_rule: GammaRule,
    pub gamma_factor: f64,
    /// Damping lambda of the DLS inverse (3.21).
    pub lambda: f64,
    /// D_max of the clamp (3.12), (6.7).
    pub d_max: f64,
    pub sample_time: f64,
    pub horizon: usize,
}

/// Why a sample could not be synthesized.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    #[error(transparent)]
    Synthesis(#[from] HinfError),
}

/// What the synthesis of one sample reports besides the torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleSynthesis {
    /// gamma used (0 for H2).
    pub gamma: f64,
    pub gamma_min: f64,
}

/// Preallocated workspace of the per-sample problem for a 2-joint, 2-DOF arm; no allocation per sample.
pub struct ProblemWorkspace {
    setup: ProblemSetup,
    maps: KinematicMaps,
    m1: Mat<f64>,
    m2: Mat<f64>,
    /// Operational state N1 y_k + c at the sample (3l).
    x_now: Vec<f64>,
    r_block: Vec<f64>,
    r_known: Vec<f64>,
    c_tiled: Vec<f64>,
    v: Vec<f64>,
    law: HinfWorkspace,
}

impl std::fmt::Debug for ProblemWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ProblemWorkspace").field("setup", &self.setup).finish_non_exhaustive()
    }
}

impl ProblemWorkspace {
    /// Allocate for the arm `kin`, the weights (their states size the law) and the setup.
    pub fn new<K: Kinematics + ?Sized>(kin: &K, weights: &Weights, setup: ProblemSetup) -> Self {
        let (n, l, i) = (kin.joints(), kin.dof(), setup.horizon);
        Self {
            setup,
            maps: KinematicMaps::for_kinematics(kin),
            m1: Mat::zeros(3 * l * i, 3 * n * i),
            m2: Mat::zeros(3 * n * i, 3 * l * i),
            x_now: vec![0.0; 3 * l],
            r_block: vec![0.0; 3 * l],
            r_known: vec![0.0; 3 * l * i],
            c_tiled: vec![0.0; 3 * l * i],
            v: vec![0.0; 3 * l * i],
            law: HinfWorkspace::new(n, l, i, weights.w1.states(), weights.w2.states()),
        }
    }

    /// The setup this workspace was built for.
    pub fn setup(&self) -> &ProblemSetup {
        &self.setup
    }

    /// Update the kinematic maps at y_k = [q; qdot; qddot] (3.6), (3.22).
    pub fn update_maps<K: Kinematics + ?Sized>(&mut self, kin: &K, y: &[f64]) -> Result<(), KinematicsError> {
        let n = kin.joints();
        self.maps.update(kin, self.setup.n1_form, self.setup.lambda, &y[..n], &y[n..2 * n])?;
        self.maps.operational(y, &mut self.x_now);
        Ok(())
    }

    /// The operational state N1 y_k + c of the last [`update_maps`](Self::update_maps).
    pub fn x_now(&self) -> &[f64] {
        &self.x_now
    }

    /// The weighted-error input of W1 at this sample (6.1): e = N2 (r_clamped - (N1 y_k + c)),
    /// r clamped (6.7) about the current position; needs `update_maps` first.
    pub fn error_input(&mut self, r: &[f64], e: &mut [f64]) {
        clamped_reference(r, &self.x_now, self.setup.d_max, &mut self.r_block);
        for (d, x) in self.r_block.iter_mut().zip(&self.x_now) {
            *d -= x;
        }
        let n2 = &self.maps.n2;
        for (row, er) in e.iter_mut().enumerate() {
            *er = (0..n2.ncols()).map(|c| n2[(row, c)] * self.r_block[c]).sum();
        }
    }

    /// The known reference over the horizon from the reference input r = [x_r; xdot_r; xddot_r].
    fn known_reference(&mut self, r: &[f64]) {
        let l = r.len() / 3;
        let dt = self.setup.sample_time;
        match self.setup.preview {
            ReferencePreview::None => self.r_known.fill(0.0),
            ReferencePreview::Hold => {
                clamped_reference(r, &self.x_now, self.setup.d_max, &mut self.r_block);
                tile(&self.r_block, &mut self.r_known);
            }
            ReferencePreview::Extrapolate => {
                for (m, block) in self.r_known.chunks_exact_mut(3 * l).enumerate() {
                    let h = (m + 1) as f64 * dt;
                    for a in 0..l {
                        let (x, xd, xdd) = (r[a], r[l + a], r[2 * l + a]);
                        self.r_block[a] = x + xd * h + 0.5 * xdd * h * h;
                        self.r_block[l + a] = xd + xdd * h;
                        self.r_block[2 * l + a] = xdd;
                    }
                    clamped_reference(&self.r_block, &self.x_now, self.setup.d_max, block);
                }
            }
        }
    }

    /// Synthesize tau_opt over the horizon for this sample; needs `update_maps` first.
    ///
    /// `w_p` is the past vector ending with (tau_{k-1}, y_k), `x_w1` already holds e_k.
    pub fn synthesize(
        &mut self,
        predictor: &Predictor,
        weights: &Weights,
        r: &[f64],
        w_p: &[f64],
        x_w1: &[f64],
        x_w2: &[f64],
    ) -> Result<SampleSynthesis, ProblemError> {
        let i = self.setup.horizon;
        fill_block_diag(self.maps.n1.as_ref(), i, self.m1.as_mut());
        fill_block_diag(self.maps.n2.as_ref(), i, self.m2.as_mut());
        self.known_reference(r);
        tile(&self.maps.c, &mut self.c_tiled);
        for ((v, rk), c) in self.v.iter_mut().zip(&self.r_known).zip(&self.c_tiled) {
            *v = rk - c;
        }
        let inputs = HinfInputs {
            m1: self.m1.as_ref(),
            m2: self.m2.as_ref(),
            lw: predictor.lw.as_ref(),
            ltau: predictor.ltau.as_ref(),
            hw1: &weights.hw1,
            hw2: &weights.hw2,
            w_p,
            x_w1,
            x_w2,
            v: &self.v,
        };
        let (gamma_min, sqrt_lmax_p) = self.law.prepare(&inputs)?;
        let gamma = match self.setup.synthesis {
            Synthesis::H2 => {
                self.law.solve_h2(&inputs)?;
                0.0
            }
            Synthesis::Hinf => {
                let s = HinfScalars { gamma: 0.0, gamma_min, sqrt_lambda_max_p: sqrt_lmax_p };
                match self.setup.gamma_rule {
                    GammaRule::Saddle => {
                        let gamma = self.setup.gamma_factor * s.gamma_min.max(s.sqrt_lambda_max_p);
                        self.law.solve_at(&inputs, gamma)?;
                        gamma
                    }
                    GammaRule::Thesis => {
                        // Below sqrt(lambda_max P) the disturbance block is indefinite: the
                        // closed form's Cholesky does not apply, the stationary point (the
                        // max-min point) is solved from the full system (3.58).
                        let gamma = self.setup.gamma_factor * s.gamma_min;
                        self.law.solve_stationary(&inputs, gamma)?;
                        gamma
                    }
                }
            }
        };
        Ok(SampleSynthesis { gamma, gamma_min })
    }

    /// tau_opt over the horizon of the last synthesis (n i); the first n are applied (6.3).
    pub fn tau(&self) -> &[f64] {
        self.law.tau()
    }
}
