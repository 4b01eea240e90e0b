//! The operational-space problem of one sample (thesis Figure 6.1, steps "build M1, M2" and
//! "synthesize"): the kinematic maps at y_k, the horizon matrices M1 (3.30) and M2 (3.31), the
//! known reference over the horizon and the column v = r_known - tile(c), then the law.
//!
//! Where the known reference comes from ([`ReferencePreview`]):
//! - `None`: the thesis' information pattern (3.58): the reference enters only through the state
//!   of W1; v = -tile(c) (zero for the thesis N1). Diverges on the 2R arm (measured:
//!   docs/results.md).
//! - `Hold`: the current clamped reference (6.7) held over the horizon.
//! - `Extrapolate` (default): the FMU's reference input is [x_r; xdot_r; xddot_r] at t_k; the
//!   horizon block m (the prediction of y_{k+m}, m = 1..i) gets its second-order Taylor
//!   extrapolation x_r + xdot_r h + xddot_r h^2 / 2, xdot_r + xddot_r h, xddot_r at h = m dt,
//!   each position clamped (6.7) about the current position. This is the preview of the
//!   working formulation (docs/design.md, "Control"), built from what one FMI input carries; on a
//!   smooth reference it differs from the true preview by |x_r'''| h^3 / 6 (1e-5 m for the
//!   0.1 m, 8 s circle at h = 0.1 s).

use faer::Mat;
use serde::{Deserialize, Serialize};

use super::damping::{DampingInputs, DampingWorkspace, LambdaRule, LambdaWorkspace};
use super::hinf::{BoundStarts, DiagBlocks, HinfInputs, HinfScalars, HinfWorkspace, Posture};
use super::hybrid::{fill_m3, hybrid_gamma, HybridInputs, HybridWorkspace};
use super::robust::{robust_gamma, RobustInputs, RobustWorkspace};
use super::SynthesisError;
use crate::identification::Predictor;
use crate::kinematics::{
    align_orientation, clamped_reference, fill_block_diag, null_space_projector, tile, KinematicMaps, Kinematics,
    KinematicsError, N1Form,
};
use crate::weights::{torque_weight, ChannelWeight, HorizonWeight, StateSpace, UncertaintyWeights, Weights};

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
    /// The master feeds the reference `horizon` samples ahead; the controller delays it by as
    /// much and has the exact preview over the horizon ([`ProblemWorkspace::set_preview`]).
    Lead = 4,
}

impl ReferencePreview {
    /// From the value of the `reference_preview` enumeration.
    pub fn from_value(v: i32) -> Option<Self> {
        [Self::None, Self::Hold, Self::Extrapolate, Self::Lead].into_iter().find(|p| *p as i32 == v)
    }
}

/// Which synthesis runs at a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Synthesis {
    /// Theorem 3.1 (closed form 3.64 with the known term).
    Hinf,
    /// Theorem 3.2 with the known reference and the weight states (gamma -> infinity limit);
    /// with `ReferencePreview::None` exactly (3.65): Q1, Q2 from the weights' feedthrough
    /// only (3.66)-(3.69), no weight states, no reference.
    H2,
    /// Theorem 3.3 (robust, W3 on the torque, W4 on the uncertainty), closed form; gamma from
    /// gamma_factor max(gamma_min_Delta, min-max bound).
    Robust,
    /// Theorem 4.1 (hybrid force/position: a worst-case force player besides r; the measured
    /// force disturbance (4.1) known over the horizon), closed form (4.2) in [`HybridWorkspace`];
    /// gamma from gamma_factor max(gamma_min_f, min-max bound).
    Hybrid,
}

/// How gamma is chosen for the H-infinity law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum GammaRule {
    /// gamma = gamma_factor max(gamma_min, sqrt(lambda_max P)): a true min-max saddle
    /// (docs/design.md, "Control").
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
    /// Damping lambda of the DLS inverse (3.21): fixed, or the first sample's with optimal damping.
    pub lambda: f64,
    /// Optimal damping (Theorem 6.1, [`super::damping`]), or none: lambda fixed.
    pub damping: Option<DampingSetup>,
    /// D_max of the clamp (3.12), (6.7).
    pub d_max: f64,
    pub sample_time: f64,
    pub horizon: usize,
    /// The posture term of a redundant arm ([`Posture`]); used only where n > l, by the hinf and h2 laws.
    pub posture: PostureGains,
    /// How the hinf-family laws compute their gamma bounds per sample.
    #[serde(default)]
    pub bounds: BoundsSetup,
}

/// The per-sample work of the gamma bounds of the hinf, h2 and parallel laws (their
/// [`HinfWorkspace`]); the defaults are the exact, history-free computation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BoundsSetup {
    /// gamma_min is computed (and output) at every sample; otherwise only where it sets gamma
    /// (`GammaRule::Thesis`), and 0 is output: the torque is the same, since under the saddle
    /// rule gamma_factor max(gamma_min, sqrt(lambda_max P)) is gamma_factor sqrt(lambda_max P).
    pub report_gamma_min: bool,
    /// The Lanczos runs start from the previous sample's Ritz vectors (part of the FMU state).
    pub warm_start: bool,
}

impl Default for BoundsSetup {
    fn default() -> Self {
        BoundsSetup { report_gamma_min: true, warm_start: false }
    }
}

/// Optimal damping: the static weight W3 on the joint velocities and the rule for lambda.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DampingSetup {
    /// The constant gain of W3 (every joint).
    pub w3_gain: f64,
    pub rule: LambdaRule,
}

/// Optimal damping's per-sample data.
struct DampingWork {
    w3_gain: f64,
    rule: LambdaRule,
    /// H3 of the static W3 over the horizon.
    hw3: HorizonWeight,
    /// Theorem 6.1's stacked game, for hinf under `GammaRule::Thesis` only; otherwise the hinf
    /// and h2 laws run it in their own workspace ([`HinfWorkspace::set_velocity_weight`]) and the
    /// robust and hybrid laws keep their own torque.
    game: Option<DampingWorkspace>,
    lambda_ws: LambdaWorkspace,
    /// l_wc where the law has none (zeros, n i).
    no_l: Vec<f64>,
    /// The lambda for the next sample.
    next: f64,
}

/// The gains of the posture term (docs/design.md, "Redundancy"): Kn = I_i (x) blkdiag(kq Pn, kqd Pn, 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PostureGains {
    /// kq, on q - q_posture.
    pub kq: f64,
    /// kqd, on qdot.
    pub kqd: f64,
}

/// The posture term's per-sample matrices (n > l only).
struct PostureWork {
    gains: PostureGains,
    /// Pn (n x n), blkdiag(kq Pn, kqd Pn, 0) (3n x 3n), Kn (3ni x 3ni), y_ref (3ni).
    pn: Mat<f64>,
    nn: Mat<f64>,
    kn: Mat<f64>,
    y_ref: Vec<f64>,
    /// Workspaces of the projector: J^+ (n x l), l x l.
    jplus: Mat<f64>,
    g: Mat<f64>,
}

/// Why a sample could not be synthesized.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    #[error(transparent)]
    Synthesis(#[from] SynthesisError),
}

/// What the synthesis of one sample reports besides the torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleSynthesis {
    /// gamma used (0 for H2).
    pub gamma: f64,
    pub gamma_min: f64,
}

/// Preallocated workspace of the per-sample problem of an arm of n joints and l DOF; no allocation per sample.
pub struct ProblemWorkspace {
    setup: ProblemSetup,
    maps: KinematicMaps,
    m1: Mat<f64>,
    m2: Mat<f64>,
    /// Operational state N1 y_k + c at the sample (3l).
    x_now: Vec<f64>,
    r_block: Vec<f64>,
    r_known: Vec<f64>,
    /// The future reference over the horizon for `ReferencePreview::Lead` (3l i), unclamped.
    preview: Vec<f64>,
    c_tiled: Vec<f64>,
    v: Vec<f64>,
    law: HinfWorkspace,
    /// (3.65): H1 = blkdiag(D_w1), H2 = blkdiag(D_w2), no states; only for H2 as written.
    feedthrough: Option<(HorizonWeight, HorizonWeight)>,
    /// The robust law's workspace, only for `Synthesis::Robust`.
    robust: Option<RobustWorkspace>,
    /// M3 = blockdiag(J^T) (4.4), ni x li, only for `Synthesis::Hybrid` (0 x 0 otherwise).
    m3: Mat<f64>,
    /// The hybrid law's workspace, only for `Synthesis::Hybrid`.
    hybrid: Option<HybridWorkspace>,
    /// The posture term, for a redundant arm under the hinf or h2 law with a gain set.
    posture: Option<PostureWork>,
    /// The y (3n) the maps were last built at, and whether they were.
    maps_y: Vec<f64>,
    maps_valid: bool,
    /// The rows of an orientation in x ([`Kinematics::rotation_rows`]).
    rotation: Option<usize>,
    /// One reference block (3l) with its orientation about the current one.
    r_aligned: Vec<f64>,
    /// The damping the maps are built with ([`ProblemWorkspace::set_lambda`]).
    lambda: f64,
    maps_lambda: f64,
    /// Optimal damping, or none.
    damping: Option<DampingWork>,
}

/// One reference block `r` (3l) into `out` with an orientation's rows about the current
/// orientation ([`align_orientation`]; `fq` = F(q_k), `x_now` = N1 y_k + c); a vector task's
/// block is copied as it is.
fn task_reference(rotation: Option<usize>, fq: &[f64], x_now: &[f64], r: &[f64], out: &mut [f64]) {
    out.copy_from_slice(r);
    if let Some(o) = rotation {
        align_orientation(o, fq, x_now, out);
    }
}

/// The weight with its dynamics dropped: z = D u (what (3.66)-(3.69) keep of W1, W2).
fn feedthrough_only(w: &StateSpace) -> StateSpace {
    StateSpace::new(Mat::zeros(0, 0), Mat::zeros(0, w.inputs()), Mat::zeros(w.outputs(), 0), w.d.clone(), w.dt)
        .expect("a static gain is a valid system")
}

impl std::fmt::Debug for ProblemWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ProblemWorkspace").field("setup", &self.setup).finish_non_exhaustive()
    }
}

impl ProblemWorkspace {
    /// Allocate for the arm `kin`, the weights (their states size the law) and the setup;
    /// `uncertainty` sizes the robust law (needed for `Synthesis::Robust`).
    pub fn new<K: Kinematics + ?Sized>(
        kin: &K,
        weights: &Weights,
        uncertainty: Option<&UncertaintyWeights>,
        setup: ProblemSetup,
    ) -> Self {
        let (n, l, i) = (kin.joints(), kin.dof(), setup.horizon);
        let as_written = setup.synthesis == Synthesis::H2 && setup.preview == ReferencePreview::None;
        let feedthrough = as_written.then(|| {
            (HorizonWeight::new(&feedthrough_only(&weights.w1), i), HorizonWeight::new(&feedthrough_only(&weights.w2), i))
        });
        let (nw1, nw2) = if as_written { (0, 0) } else { (weights.w1.states(), weights.w2.states()) };
        let robust = match (setup.synthesis, uncertainty) {
            (Synthesis::Robust, Some(u)) => {
                Some(RobustWorkspace::new(n, l, i, [nw1, nw2, u.w3.states(), u.w4.states()], u.w4.inputs()))
            }
            (Synthesis::Robust, None) => panic!("the robust law needs its uncertainty weights"),
            _ => None,
        };
        let hybrid =
            (setup.synthesis == Synthesis::Hybrid).then(|| HybridWorkspace::new(n, l, i, [nw1, nw2], weights.w2.outputs()));
        let m3 = if hybrid.is_some() { Mat::zeros(n * i, l * i) } else { Mat::zeros(0, 0) };
        let gains = setup.posture;
        let posture = (n > l
            && matches!(setup.synthesis, Synthesis::Hinf | Synthesis::H2)
            && (gains.kq > 0.0 || gains.kqd > 0.0))
            .then(|| PostureWork {
                gains,
                pn: Mat::zeros(n, n),
                nn: Mat::zeros(3 * n, 3 * n),
                kn: Mat::zeros(3 * n * i, 3 * n * i),
                y_ref: vec![0.0; 3 * n * i],
                jplus: Mat::zeros(n, l),
                g: Mat::zeros(l, l),
            });
        let damping = setup.damping.map(|d| {
            let w3 = torque_weight(n, ChannelWeight::Constant { gain: d.w3_gain }, setup.sample_time)
                .expect("a constant gain is a valid weight");
            let hw3 = HorizonWeight::new(&w3, i);
            // the stacked game for hinf under the thesis' gamma rule (a stationary point, not a
            // saddle: l cannot be eliminated by itself); W1 as the law uses it
            let hw1 = feedthrough.as_ref().map_or(&weights.hw1, |(h1, _)| h1);
            let game = (setup.synthesis == Synthesis::Hinf && setup.gamma_rule == GammaRule::Thesis)
                .then(|| DampingWorkspace::new(n, l, i, hw1, &hw3, nw2));
            DampingWork {
                w3_gain: d.w3_gain,
                rule: d.rule,
                hw3,
                game,
                lambda_ws: LambdaWorkspace::new(n, l),
                no_l: vec![0.0; n * i],
                next: setup.lambda,
            }
        });
        assert!(damping.is_none() || posture.is_none(), "optimal damping has no posture term");
        let mut law = HinfWorkspace::new(n, l, i, nw1, nw2);
        law.set_gamma_min_wanted(setup.bounds.report_gamma_min || setup.gamma_rule == GammaRule::Thesis);
        law.set_warm_start(setup.bounds.warm_start);
        if let Some(d) = &damping {
            if d.game.is_none() && matches!(setup.synthesis, Synthesis::Hinf | Synthesis::H2) {
                law.set_velocity_weight(Some(d.w3_gain));
            }
        }
        Self {
            setup,
            maps: KinematicMaps::for_kinematics(kin),
            m1: Mat::zeros(3 * l * i, 3 * n * i),
            m2: Mat::zeros(3 * n * i, 3 * l * i),
            x_now: vec![0.0; 3 * l],
            r_block: vec![0.0; 3 * l],
            r_known: vec![0.0; 3 * l * i],
            preview: vec![0.0; 3 * l * i],
            c_tiled: vec![0.0; 3 * l * i],
            v: vec![0.0; 3 * l * i],
            law,
            feedthrough,
            robust,
            m3,
            hybrid,
            posture,
            maps_y: vec![0.0; 3 * n],
            maps_valid: false,
            rotation: kin.rotation_rows(),
            r_aligned: vec![0.0; 3 * l],
            lambda: setup.lambda,
            maps_lambda: setup.lambda,
            damping,
        }
    }

    /// The gamma_factor of the next syntheses (the controller raises it while a detected change
    /// holds the predictor: src/change.rs).
    pub fn set_gamma_factor(&mut self, gamma_factor: f64) {
        self.setup.gamma_factor = gamma_factor;
    }

    /// The damping lambda of the DLS inverse the next [`update_maps`](Self::update_maps) builds N2 with.
    pub fn set_lambda(&mut self, lambda: f64) {
        self.lambda = lambda;
    }

    /// With optimal damping, the lambda the last synthesis chose for the next sample
    /// ([`LambdaRule::lambda`]); without, the fixed lambda.
    pub fn next_lambda(&self) -> f64 {
        self.damping.as_ref().map_or(self.setup.lambda, |d| d.next)
    }

    /// Whether the posture term is in the game (a redundant arm under hinf or h2 with a gain).
    pub fn has_posture(&self) -> bool {
        self.posture.is_some()
    }

    /// The posture q_posture (n) of the posture term: y_ref = [q_posture; 0; 0] at every step of
    /// the horizon. Ignored without the term.
    pub fn set_posture(&mut self, q: &[f64]) {
        if let Some(p) = &mut self.posture {
            let n = q.len();
            for block in p.y_ref.chunks_exact_mut(3 * n) {
                block[..n].copy_from_slice(q);
                block[n..].fill(0.0);
            }
        }
    }

    /// The warm starts of the gamma bounds' Lanczos runs, after `synthesize` the Ritz vectors
    /// of its sample (None unless `bounds.warm_start`).
    pub fn bound_starts(&self) -> Option<&BoundStarts> {
        self.law.starts()
    }

    /// Start the next `synthesize`'s Lanczos runs from `from` (ignored unless `bounds.warm_start`).
    pub fn set_bound_starts(&mut self, from: &BoundStarts) {
        self.law.set_starts(from);
    }

    /// The setup this workspace was built for.
    pub fn setup(&self) -> &ProblemSetup {
        &self.setup
    }

    /// Update the kinematic maps at y_k = [q; qdot; qddot] (3.6), (3.22).
    ///
    /// A workspace serves one robot: the maps of the last update are kept when `y` is, bit for
    /// bit, the y they were built at (a sample and its commit see the same y with direct
    /// feedthrough).
    pub fn update_maps<K: Kinematics + ?Sized>(&mut self, kin: &K, y: &[f64]) -> Result<(), KinematicsError> {
        let same = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(a, b)| a.to_bits() == b.to_bits());
        if self.maps_valid && same(&self.maps_y, y) && self.maps_lambda.to_bits() == self.lambda.to_bits() {
            return Ok(());
        }
        self.maps_valid = false;
        let n = kin.joints();
        self.maps.update(kin, self.setup.n1_form, self.lambda, &y[..n], &y[n..2 * n])?;
        self.maps_lambda = self.lambda;
        self.maps.operational(y, &mut self.x_now);
        self.maps_y.copy_from_slice(y);
        self.maps_valid = true;
        Ok(())
    }

    /// J(q_k) of the last [`update_maps`](Self::update_maps) (l x n).
    pub fn jacobian(&self) -> faer::MatRef<'_, f64> {
        self.maps.j.as_ref()
    }

    /// The known torque offset d over the horizon in the torque weight, z2 = H2 (tau + d) +
    /// Gamma2 x_w2 (impedance (4.48): d = M3 f; bias removal (5.1): d = tau_g - tau). Read by
    /// the H-infinity and H2 syntheses only: the robust and hybrid workspaces have no offset (the
    /// controller refuses bias removal with them).
    pub fn set_torque_offset(&mut self, d: &[f64]) {
        self.law.set_torque_offset(d);
        if let Some(g) = self.damping.as_mut().and_then(|d| d.game.as_mut()) {
            g.set_torque_offset(d);
        }
    }

    /// The reference at t_k+1 .. t_k+i (3l i) for `ReferencePreview::Lead`, before the clamp.
    pub fn set_preview(&mut self, blocks: &[f64]) {
        self.preview.copy_from_slice(blocks);
    }

    /// The operational state N1 y_k + c of the last [`update_maps`](Self::update_maps).
    pub fn x_now(&self) -> &[f64] {
        &self.x_now
    }

    /// The weighted-error input of W1 at this sample (6.1): e = N2 (r_clamped - (N1 y_k + c)),
    /// r clamped (6.7) about the current position; needs `update_maps` first.
    pub fn error_input(&mut self, r: &[f64], e: &mut [f64]) {
        task_reference(self.rotation, &self.maps.fq, &self.x_now, r, &mut self.r_aligned);
        clamped_reference(&self.r_aligned, &self.x_now, self.setup.d_max, &mut self.r_block);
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
            ReferencePreview::Lead => {
                for (p, block) in self.preview.chunks_exact(3 * l).zip(self.r_known.chunks_exact_mut(3 * l)) {
                    task_reference(self.rotation, &self.maps.fq, &self.x_now, p, &mut self.r_aligned);
                    clamped_reference(&self.r_aligned, &self.x_now, self.setup.d_max, block);
                }
            }
            ReferencePreview::Hold => {
                task_reference(self.rotation, &self.maps.fq, &self.x_now, r, &mut self.r_aligned);
                clamped_reference(&self.r_aligned, &self.x_now, self.setup.d_max, &mut self.r_block);
                tile(&self.r_block, &mut self.r_known);
            }
            ReferencePreview::Extrapolate => {
                task_reference(self.rotation, &self.maps.fq, &self.x_now, r, &mut self.r_aligned);
                let r = &self.r_aligned;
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
    /// `w_p` is the past vector ending with (tau_{k-1}, y_k), `x_w1` already holds e_k;
    /// `robust` the robust law's weights and the states of W3, W4.
    #[allow(clippy::too_many_arguments)]
    pub fn synthesize(
        &mut self,
        predictor: &Predictor,
        weights: &Weights,
        r: &[f64],
        w_p: &[f64],
        x_w1: &[f64],
        x_w2: &[f64],
        robust: Option<(&UncertaintyWeights, &[f64], &[f64])>,
        force: Option<&[f64]>,
    ) -> Result<SampleSynthesis, ProblemError> {
        let i = self.setup.horizon;
        fill_block_diag(self.maps.n1.as_ref(), i, self.m1.as_mut());
        fill_block_diag(self.maps.n2.as_ref(), i, self.m2.as_mut());
        self.known_reference(r);
        tile(&self.maps.c, &mut self.c_tiled);
        for ((v, rk), c) in self.v.iter_mut().zip(&self.r_known).zip(&self.c_tiled) {
            *v = rk - c;
        }
        let (hw1, hw2, x_w1, x_w2) = match &self.feedthrough {
            Some((h1, h2)) => (h1, h2, &[][..], &[][..]),
            None => (&weights.hw1, &weights.hw2, x_w1, x_w2),
        };
        if let Some(p) = &mut self.posture {
            // Kn = I_i (x) blkdiag(kq Pn, kqd Pn, 0) at J(q_k)
            let n = p.pn.nrows();
            null_space_projector(self.maps.j.as_ref(), p.pn.as_mut(), p.jplus.as_mut(), p.g.as_mut())?;
            for c in 0..n {
                for r in 0..n {
                    p.nn[(r, c)] = p.gains.kq * p.pn[(r, c)];
                    p.nn[(n + r, n + c)] = p.gains.kqd * p.pn[(r, c)];
                }
            }
            fill_block_diag(p.nn.as_ref(), i, p.kn.as_mut());
        }
        let inputs = HinfInputs {
            m1: self.m1.as_ref(),
            m2: self.m2.as_ref(),
            lw: predictor.lw.as_ref(),
            ltau: predictor.ltau.as_ref(),
            hw1,
            hw2,
            w_p,
            x_w1,
            x_w2,
            v: &self.v,
            posture: self.posture.as_ref().map(|p| Posture { kn: p.kn.as_ref(), y_ref: &p.y_ref }),
            blocks: Some(DiagBlocks { n1: self.maps.n1.as_ref(), n2: self.maps.n2.as_ref() }),
        };
        if let Some(d) = &mut self.damping {
            if let Some(game) = &mut d.game {
                // Theorem 6.1 under the thesis' gamma rule (the max-min point): the stacked game's stationary point
                let din = DampingInputs { base: inputs, hw3: &d.hw3, x_w3: &[] };
                let (gamma_min, _) = game.prepare(&din)?;
                let gamma = self.setup.gamma_factor * gamma_min;
                game.solve_stationary(&din, gamma)?;
                d.next = d.rule.lambda(&mut d.lambda_ws, self.maps.j.as_ref(), &self.r_known, game.l_wc())?;
                return Ok(SampleSynthesis { gamma, gamma_min });
            }
            if matches!(self.setup.synthesis, Synthesis::Hinf | Synthesis::H2) {
                // Theorem 6.1 with l eliminated in closed form (static W3): tau_opt_d (6.16) and
                // l_wc (6.21) in one solve; h2 is its gamma -> infinity limit (l_wc = 0)
                let (gamma_min, sqrt_lmax_p) = self.law.prepare(&inputs)?;
                let gamma = if self.setup.synthesis == Synthesis::H2 {
                    self.law.solve_h2(&inputs)?;
                    0.0
                } else {
                    let gamma = self.setup.gamma_factor * gamma_min.max(sqrt_lmax_p).max(d.w3_gain);
                    self.law.solve_at(&inputs, gamma)?;
                    gamma
                };
                d.next = d.rule.lambda(&mut d.lambda_ws, self.maps.j.as_ref(), &self.r_known, self.law.l_wc())?;
                return Ok(SampleSynthesis { gamma, gamma_min });
            }
            // the robust and hybrid laws have no joint-velocity output: the budget is Delta_d alone
            d.next = d.rule.lambda(&mut d.lambda_ws, self.maps.j.as_ref(), &self.r_known, &d.no_l)?;
        }
        if self.setup.synthesis == Synthesis::Robust {
            let (u, x_w3, x_w4) = robust.expect("the robust law needs W3, W4 and their states");
            let ws = self.robust.as_mut().expect("built for Synthesis::Robust");
            let rin = RobustInputs { base: inputs, hw3: &u.hw3, hw4: &u.hw4, x_w3, x_w4 };
            let g = ws.prepare(&rin)?;
            let gamma = robust_gamma(&g, self.setup.gamma_factor);
            ws.solve_at(&rin, gamma)?;
            return Ok(SampleSynthesis { gamma, gamma_min: g.gamma_min_delta });
        }
        if self.setup.synthesis == Synthesis::Hybrid {
            let f_known = force.expect("the hybrid law needs the force over the horizon");
            let ws = self.hybrid.as_mut().expect("built for Synthesis::Hybrid");
            fill_m3(self.maps.j.as_ref(), i, self.m3.as_mut());
            let hin = HybridInputs { base: inputs, m3: self.m3.as_ref(), f_known };
            let g = ws.prepare(&hin)?;
            let gamma = hybrid_gamma(&g, self.setup.gamma_factor);
            ws.solve_at(&hin, gamma)?;
            return Ok(SampleSynthesis { gamma, gamma_min: g.gamma_min_f });
        }
        let (gamma_min, sqrt_lmax_p) = self.law.prepare(&inputs)?;
        let gamma = match self.setup.synthesis {
            Synthesis::Robust | Synthesis::Hybrid => unreachable!("handled above"),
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
        if let Some(game) = self.damping.as_ref().and_then(|d| d.game.as_ref()) {
            return game.tau();
        }
        match (&self.robust, &self.hybrid) {
            (Some(ws), _) => ws.tau(),
            (None, Some(ws)) => ws.tau(),
            (None, None) => self.law.tau(),
        }
    }
}

/// Test helpers: M1, M2 and v of the last synthesis (the inputs the laws' dense references need), and N1, N2.
#[cfg(test)]
impl ProblemWorkspace {
    pub(crate) fn last_horizon_inputs(&self) -> (faer::MatRef<'_, f64>, faer::MatRef<'_, f64>, &[f64]) {
        (self.m1.as_ref(), self.m2.as_ref(), &self.v)
    }

    /// N1 and N2 of the last synthesis, the blocks of M1 and M2.
    pub(crate) fn blocks(&self) -> DiagBlocks<'_> {
        DiagBlocks { n1: self.maps.n1.as_ref(), n2: self.maps.n2.as_ref() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Planar2R;
    use crate::synthesis::h2::h2_as_written;
    use crate::synthesis::hinf::closed_form;
    use crate::weights::WeightDesign;
    use faer::Mat;

    fn setup(synthesis: Synthesis, n1_form: N1Form, preview: ReferencePreview) -> ProblemSetup {
        ProblemSetup {
            synthesis,
            n1_form,
            preview,
            gamma_rule: GammaRule::Saddle,
            gamma_factor: 1.1,
            lambda: 5.0,
            damping: None,
            d_max: 0.05,
            sample_time: 0.01,
            horizon: 4,
            posture: PostureGains::default(),
            bounds: BoundsSetup::default(),
        }
    }

    /// Pseudo-random numbers in [-1, 1) from the crate's PRNG.
    fn numbers(len: usize, seed: u64) -> Vec<f64> {
        crate::rng::Rng::new(seed).vec(len)
    }

    fn predictor(i: usize) -> Predictor {
        let mut p = Predictor::zeros(2, i);
        let ni = 2 * i;
        let a = numbers(3 * ni * 5 * ni, 7);
        p.lw = Mat::from_fn(3 * ni, 4 * ni, |r, c| a[r * 4 * ni + c]);
        p.ltau = Mat::from_fn(3 * ni, ni, |r, c| a[3 * ni * 4 * ni + r * ni + c]);
        p
    }

    const Y: [f64; 6] = [0.7, 1.5, 0.1, -0.2, 0.3, 0.05];

    fn rel_err(a: &[f64], b: &[f64]) -> f64 {
        let d = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
        d / b.iter().map(|y| y * y).sum::<f64>().sqrt()
    }

    #[test]
    fn h2_without_preview_is_equation_3_65() {
        let arm = Planar2R::new(1.0, 1.0);
        let weights = WeightDesign::default().build(2, 0.01, 4).unwrap();
        let mut ws = ProblemWorkspace::new(&arm, &weights, None, setup(Synthesis::H2, N1Form::Thesis, ReferencePreview::None));
        let p = predictor(4);
        let w_p = numbers(32, 3);
        ws.update_maps(&arm, &Y).unwrap();
        let r = [0.3, 1.2, 0.0, 0.1, 0.0, 0.0];
        let x_w1 = vec![1.0; weights.w1.states()];
        let x_w2 = vec![1.0; weights.w2.states()];
        ws.synthesize(&p, &weights, &r, &w_p, &x_w1, &x_w2, None, None).unwrap();
        // (3.65) with Q1 = blkdiag(D1^T D1), Q2 = blkdiag(D2^T D2) (3.66)-(3.69): no reference, no states.
        let (q1, q2) = {
            let (h1, h2) = ws.feedthrough.as_ref().unwrap();
            (h1.q.clone(), h2.q.clone())
        };
        let expect =
            h2_as_written(ws.m1.as_ref(), ws.m2.as_ref(), p.lw.as_ref(), p.ltau.as_ref(), q1.as_ref(), q2.as_ref(), &w_p);
        // Same formula in another operation order; the system is small and well scaled: 1e-10.
        let e = rel_err(ws.tau(), &expect);
        assert!(e < 1e-10, "{e:e}");
        assert_eq!(q1.nrows(), 24);
        assert!((q1[(0, 0)] - weights.w1.d[(0, 0)].powi(2)).abs() < 1e-9 * q1[(0, 0)]);
    }

    #[test]
    fn hinf_sample_is_the_closed_form_with_the_known_column() {
        let arm = Planar2R::new(1.0, 1.0);
        let weights = WeightDesign::default().build(2, 0.01, 4).unwrap();
        let mut ws = ProblemWorkspace::new(&arm, &weights, None, setup(Synthesis::Hinf, N1Form::Affine, ReferencePreview::Hold));
        let p = predictor(4);
        let w_p = numbers(32, 5);
        let x_w1 = numbers(weights.w1.states(), 9);
        let x_w2 = numbers(weights.w2.states(), 11);
        ws.update_maps(&arm, &Y).unwrap();
        let r = [0.3, 1.2, 0.0, 0.1, 0.0, 0.0];
        let s = ws.synthesize(&p, &weights, &r, &w_p, &x_w1, &x_w2, None, None).unwrap();
        let tau = ws.tau().to_vec();
        // v = tile(clamped r) - tile(c), formed here independently.
        let mut rc = [0.0; 6];
        clamped_reference(&r, &ws.x_now, 0.05, &mut rc);
        let v: Vec<f64> = (0..24).map(|k| rc[k % 6] - ws.maps.c[k % 6]).collect();
        let inputs = HinfInputs {
            m1: ws.m1.as_ref(),
            m2: ws.m2.as_ref(),
            lw: p.lw.as_ref(),
            ltau: p.ltau.as_ref(),
            hw1: &weights.hw1,
            hw2: &weights.hw2,
            w_p: &w_p,
            x_w1: &x_w1,
            x_w2: &x_w2,
            v: &v,
            posture: None,
            blocks: None,
        };
        let (_, expect) = closed_form(&inputs, s.gamma).unwrap();
        let e = rel_err(&tau, &expect);
        assert!(e < 1e-9, "{e:e}");
    }

    #[test]
    fn optimal_damping_runs_with_every_law_and_preview_and_keeps_lambda_in_range() {
        use crate::synthesis::damping::LambdaRule;
        let arm = Planar2R::new(1.0, 1.0);
        let weights = WeightDesign::default().build(2, 0.01, 4).unwrap();
        let uncertainty = crate::weights::UncertaintyDesign::default().build(2, 0.01, 4).unwrap();
        let rule = LambdaRule { delta_d: 1e-3, factor: 1.1, lambda_min_allowed: 0.5, lambda_max_allowed: 10.0 };
        let p = predictor(4);
        let w_p = numbers(32, 5);
        // near the stretched arm, the reference moving along the singular direction at 0.5 m/s
        let y = [0.3, 0.02, 0.0, 0.0, 0.0, 0.0];
        for synthesis in [Synthesis::Hinf, Synthesis::H2, Synthesis::Robust, Synthesis::Hybrid] {
            for preview in [ReferencePreview::None, ReferencePreview::Hold, ReferencePreview::Extrapolate] {
                let damping = Some(DampingSetup { w3_gain: 1.0, rule });
                let s = ProblemSetup { damping, ..setup(synthesis, N1Form::Affine, preview) };
                let mut ws = ProblemWorkspace::new(&arm, &weights, Some(&uncertainty), s);
                ws.set_lambda(0.5);
                ws.update_maps(&arm, &y).unwrap();
                let x = ws.x_now.clone();
                let r = [x[0], x[1], 0.5 * 0.3f64.cos(), 0.5 * 0.3f64.sin(), 0.0, 0.0];
                let x_w1 = vec![0.0; weights.w1.states()];
                let x_w2 = vec![0.0; weights.w2.states()];
                let (x_w3, x_w4) = (vec![0.0; uncertainty.w3.states()], vec![0.0; uncertainty.w4.states()]);
                let force = vec![0.0; 8];
                ws.synthesize(&p, &weights, &r, &w_p, &x_w1, &x_w2, Some((&uncertainty, &x_w3, &x_w4)), Some(&force))
                    .unwrap_or_else(|e| panic!("{synthesis:?} {preview:?}: {e}"));
                assert!(ws.tau().iter().all(|t| t.is_finite()), "{synthesis:?} {preview:?}");
                let next = ws.next_lambda();
                assert!((0.5..=10.0).contains(&next), "{synthesis:?} {preview:?}: {next}");
                // a reference moving along the singular direction needs damping; without a known reference none is seen
                if preview == ReferencePreview::None {
                    assert_eq!(next, 0.5, "{synthesis:?}");
                } else {
                    assert!(next > 0.5, "{synthesis:?} {preview:?}: {next}");
                }
            }
        }
    }

    #[test]
    fn extrapolated_preview_is_the_clamped_taylor_series() {
        let arm = Planar2R::new(1.0, 1.0);
        let weights = WeightDesign::default().build(2, 0.01, 4).unwrap();
        let mut ws =
            ProblemWorkspace::new(&arm, &weights, None, setup(Synthesis::Hinf, N1Form::Affine, ReferencePreview::Extrapolate));
        ws.update_maps(&arm, &Y).unwrap();
        let x = ws.x_now.clone();
        // 1 cm away, 2 m/s along x, 10 m/s^2 along y: block m at h = m dt.
        let r = [x[0] + 0.01, x[1], 2.0, 0.0, 0.0, 10.0];
        ws.known_reference(&r);
        for m in 0..4 {
            let h = (m + 1) as f64 * 0.01;
            let raw = [r[0] + 2.0 * h, r[1] + 5.0 * h * h, 2.0, 10.0 * h, 0.0, 10.0];
            let d = ((raw[0] - x[0]).powi(2) + (raw[1] - x[1]).powi(2)).sqrt();
            let s = if d > 0.05 { 0.05 / d } else { 1.0 };
            let block = &ws.r_known[6 * m..6 * m + 6];
            assert!((block[0] - (x[0] + s * (raw[0] - x[0]))).abs() < 1e-15, "m = {m}");
            assert!((block[1] - (x[1] + s * (raw[1] - x[1]))).abs() < 1e-15, "m = {m}");
            assert_eq!(&block[2..], &raw[2..], "velocity and acceleration rows are not clamped");
        }
        // The clamp did act on the far blocks: 1 cm + 2 m/s x 40 ms = 9 cm > d_max.
        let far = ((ws.r_known[18] - x[0]).powi(2) + (ws.r_known[19] - x[1]).powi(2)).sqrt();
        assert!((far - 0.05).abs() < 1e-12, "{far}");
    }
}
