//! Operational-space H-infinity law of Theorem 3.1, in the working formulation (docs/design.md,
//! "Control").
//!
//! The game (one horizon, sample k): e = M2 (r + v - M1 yhat_f) with yhat_f = Lw w_p + Ltau tau,
//! z1 = H1 e + Gamma1 x_w1, z2 = H2 tau + Gamma2 x_w2, and
//! J = |z1|^2 + |z2|^2 - gamma^2 |r|^2, minimized by tau, maximized by the disturbance r.
//! v = r_known - c (known reference over the horizon minus the tiled offset of the affine N1) is
//! the known column; with v = 0 and the thesis N1 this is exactly (3.49), (3.50), (3.58).
//!
//! With P = M2^T Q1 M2 and B = M1 Ltau the stationarity conditions read
//! L1 [r; tau] = -L2 [w_p; x_w1; x_w2; v] with L1 exactly (3.49) and L2 (3.50) plus the column
//! [P; -(P B)^T] for v.
//!
//! [`HinfWorkspace::solve_at`] is the closed form (3.64) and needs the min-max saddle
//! gamma^2 I - P > 0; [`HinfWorkspace::solve_stationary`] LU-solves (3.58) itself and works at any gamma
//! with L1 nonsingular, e.g. the thesis rule gamma = factor gamma_min (3.29) (then the max-min point).
//!
//! Thesis disagreements (what was chosen):
//! - (3.29)/(3.56) need P^-1; gamma_min^2 is computed as lambda_max(R^T (I + K K^T)^-1 R),
//!   R = H1 M2, K K^T = R B Q2^-1 B^T R^T (docs/thesis-errata.md, (3.29)), in its Woodbury form
//!   lambda_max(P - P B A3^-1 B^T P) with A3 = B^T P B + Q2 (3.54), which needs neither P^-1 nor
//!   H2^-1; equal to (3.29) where P is invertible (tested).
//! - (3.40)-(3.41) only give the max-min point; a min-max saddle also needs P - gamma^2 I < 0, so
//!   gamma = gamma_factor * max(gamma_min, sqrt(lambda_max P)) (docs/design.md, "Control"). Since
//!   gamma_min^2 = lambda_max(P - P B A3^-1 B^T P) <= lambda_max(P), the max is always sqrt(lambda_max P).
//! - Q~1 = ((P)^-1 - gamma^-2 I)^-1 (below (3.61)) is evaluated as gamma^2 (gamma^2 I - P)^-1 P,
//!   the left-hand side of the same identity in the thesis, which needs no P^-1.
//! - (3.64) is extended with the known term: -B^T Q~1 v inside the bracket (docs/design.md,
//!   "Control").
//! - (3.53) calls L1 the Hessian; the Hessian of J is 2 L1 (same inertia, irrelevant here).

use super::lanczos::{LargestEigen, Start};
use super::{add_identity, chol_solve_ws, chol_ws, col, sym_eigs, SynthesisError};
use crate::kinematics::{block_diag_mul, block_diag_transpose_mul, mul_block_diag};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor as llt;
use faer::linalg::lu::partial_pivoting::{factor as plu, solve as plu_solve};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::prelude::*;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use serde::{Deserialize, Serialize};

use super::damping::qdot_rows;
use super::game::{Game, Law, Layout, Role};
use crate::weights::HorizonWeight;

/// Everything the law needs at one sample (sizes: n joints, l DOF, horizon i).
#[derive(Clone, Copy, Debug)]
pub struct HinfInputs<'a> {
    /// M1 (3.30), 3li x 3ni.
    pub m1: MatRef<'a, f64>,
    /// M2 (3.31), 3ni x 3li.
    pub m2: MatRef<'a, f64>,
    /// Lw (2.13), 3ni x 4ni.
    pub lw: MatRef<'a, f64>,
    /// Ltau (2.13), 3ni x ni.
    pub ltau: MatRef<'a, f64>,
    /// H1, Gamma1, Q1 of W1 (3.33)-(3.35).
    pub hw1: &'a HorizonWeight,
    /// H2, Gamma2, Q2 of W2 (3.33)-(3.35).
    pub hw2: &'a HorizonWeight,
    /// w_p (4ni).
    pub w_p: &'a [f64],
    /// State of W1 (nw1).
    pub x_w1: &'a [f64],
    /// State of W2 (nw2).
    pub x_w2: &'a [f64],
    /// Known column v = r_known - tile(c) (3li); zero for the thesis law.
    pub v: &'a [f64],
    /// The posture term of a redundant arm (n > l), or none.
    pub posture: Option<Posture<'a>>,
    /// N1 and N2 where M1 = blockdiag(N1, ..., N1) and M2 = blockdiag(N2, ..., N2) (3.30)-(3.31),
    /// so that the products with them skip the zero blocks; none where they are not (the stacked
    /// channel of the damping game).
    pub blocks: Option<DiagBlocks<'a>>,
}

/// The repeated diagonal blocks of M1 and M2 (3.30)-(3.31).
#[derive(Clone, Copy, Debug)]
pub struct DiagBlocks<'a> {
    /// N1 (3l x 3n).
    pub n1: MatRef<'a, f64>,
    /// N2 (3n x 3l).
    pub n2: MatRef<'a, f64>,
}

/// The posture term of a redundant arm (not in the thesis; docs/design.md, "Redundancy"): the
/// torque player also pays z3 = Kn (y_ref - yhat_f), yhat_f = Lw w_p + Ltau tau, with
/// Kn = I_i (x) blkdiag(kq Pn, kqd Pn, 0) and Pn = I - J^+ J the null-space projector, so that
/// the self-motion the operational error does not see is held near the posture y_ref. The
/// disturbance does not enter z3: the closed form (3.64) keeps its shape with
/// Q2 + (Kn Ltau)^T Kn Ltau for Q2 and (Kn Ltau)^T Kn (Lw w_p - y_ref) beside H2^T Gamma2 x_w2.
#[derive(Clone, Copy, Debug)]
pub struct Posture<'a> {
    /// Kn (3ni x 3ni).
    pub kn: MatRef<'a, f64>,
    /// y_ref = [q_posture; 0; 0] over the horizon (3ni).
    pub y_ref: &'a [f64],
}

/// Scalars of one synthesis; tau_opt and r_wc are read from the workspace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HinfScalars {
    /// gamma used (3.23).
    pub gamma: f64,
    /// gamma_min (3.29), in the Schur form (no P^-1).
    pub gamma_min: f64,
    /// sqrt(lambda_max(P)) = sigma_max(H1 M2): the min-max bound.
    pub sqrt_lambda_max_p: f64,
}

fn scale(mut m: MatMut<'_, f64>, f: f64) {
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            m[(r, c)] *= f;
        }
    }
}

/// m <- (m + m^T) / 2 of the square `m`, so that both triangles hold the same values.
fn symmetrize(mut m: MatMut<'_, f64>) {
    for c in 0..m.ncols() {
        for r in c + 1..m.nrows() {
            let v = 0.5 * (m[(r, c)] + m[(c, r)]);
            m[(r, c)] = v;
            m[(c, r)] = v;
        }
    }
}

/// The Ritz vectors of the two gamma bounds of the last sample, the warm starts of the next
/// (`lanczos_warm_start`; [`super::lanczos::Start::Warm`]). An empty or zero vector: the fixed start.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundStarts {
    /// Of P - P B A3^-1 B^T P (gamma_min^2, (3.29)).
    pub gamma_min: Vec<f64>,
    /// Of P (lambda_max P).
    pub lambda_max_p: Vec<f64>,
}

impl BoundStarts {
    /// self <- other, without allocating when the lengths agree (a derived `clone_from` would).
    pub fn copy_from(&mut self, other: &BoundStarts) {
        self.gamma_min.clone_from(&other.gamma_min);
        self.lambda_max_p.clone_from(&other.lambda_max_p);
    }
}

/// Workspace of the law (3.28)/(3.64) for fixed (n, l, i, nw1, nw2): no allocation per sample.
pub struct HinfWorkspace {
    n: usize,
    i: usize,
    /// Rows of M2 and H1 (3ni; more for a stacked channel, docs of [`super::damping`]).
    ne: usize,
    /// Length of the disturbance r, rows of M1 (3li).
    nr: usize,
    nw1: usize,
    nw2: usize,
    /// R = H1 M2 (ne x x3; only without the diagonal blocks).
    r1: Mat<f64>,
    /// P = M2^T Q1 M2 (3.29).
    p: Mat<f64>,
    b: Mat<f64>,
    pb: Mat<f64>,
    a3: Mat<f64>,
    /// Cholesky factor of A3 = B^T P B + Q2 (3.54) (ni x ni).
    l3: Mat<f64>,
    /// L3^-1 (P B)^T, gamma_min^2 = lambda_max(P - Z^T Z) (3.29) (ni x 3li).
    z: Mat<f64>,
    /// gamma_min and sqrt(lambda_max P) (Lanczos).
    eig: LargestEigen,
    /// gamma_min is computed in `prepare` ([`Self::set_gamma_min_wanted`]).
    gamma_min_wanted: bool,
    /// A3 holds this sample's B^T P B + Q2 (`prepare` forms it only with gamma_min).
    a3_ready: bool,
    /// The Lanczos runs start from these and leave their Ritz vectors in them; None: the fixed start.
    starts: Option<BoundStarts>,
    am: Mat<f64>,
    /// gamma^2 t1 - gxv (x3).
    t1g: Mat<f64>,
    /// Q1 M2 (ne x x3).
    q1m2: Mat<f64>,
    qtb: Mat<f64>,
    sg: Mat<f64>,
    lw_wp: Mat<f64>,
    a: Mat<f64>,
    h1g1x: Mat<f64>,
    gxv: Mat<f64>,
    h2g2x: Mat<f64>,
    /// Known torque offset d over the horizon (ni): z2 = H2 (tau + d) + Gamma2 x_w2; zero unless set.
    offset: Mat<f64>,
    /// The joint-velocity output of optimal damping with a static W3 = g I ([`Self::set_velocity_weight`]):
    /// g, B3 = S_d Ltau (ni x ni), t3 = S_d Lw w_p, B3^T t3, l_wc (ni each).
    vel_gain: Option<f64>,
    b3: Mat<f64>,
    t3: Mat<f64>,
    b3tt3: Mat<f64>,
    l_wc: Mat<f64>,
    /// Q2 plus the posture term's (Kn Ltau)^T Kn Ltau (ni x ni), Kn Ltau (3ni x ni), Kn (Lw w_p - y_ref) (3ni).
    q2e: Mat<f64>,
    kn_ltau: Mat<f64>,
    kn_res: Mat<f64>,
    t1: Mat<f64>,
    u: Mat<f64>,
    tau: Mat<f64>,
    r: Mat<f64>,
    l1: Mat<f64>,
    rhs: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl std::fmt::Debug for HinfWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HinfWorkspace")
            .field("n", &self.n)
            .field("i", &self.i)
            .field("ne", &self.ne)
            .field("nr", &self.nr)
            .field("nw1", &self.nw1)
            .field("nw2", &self.nw2)
            .finish_non_exhaustive()
    }
}

impl HinfWorkspace {
    /// Allocate for n joints, l DOF, horizon i, W1 with nw1 states, W2 with nw2 states.
    pub fn new(n: usize, l: usize, i: usize, nw1: usize, nw2: usize) -> Self {
        Self::sized(n, i, 3 * n * i, 3 * l * i, nw1, nw2)
    }

    /// Allocate for n joints, horizon i, `ne` rows of M2 and H1 (error rows), a disturbance of
    /// length `nr` (rows of M1, columns of M2), W1 with nw1 states, W2 with nw2 states: [`new`](Self::new)
    /// has ne = 3ni, nr = 3li; a stacked channel has more ([`super::damping`]).
    pub fn sized(n: usize, i: usize, ne: usize, nr: usize, nw1: usize, nw2: usize) -> Self {
        let ni = n * i;
        let (y3, x3) = (3 * ni, nr);
        let nl1 = x3 + ni;
        let req = StackReq::any_of(&[
            llt::cholesky_in_place_scratch::<f64>(y3.max(x3).max(ni).max(ne), Par::Seq, Default::default()),
            plu::lu_in_place_scratch::<usize, f64>(nl1, nl1, Par::Seq, Default::default()),
            plu_solve::solve_in_place_scratch::<usize, f64>(nl1, 1, Par::Seq),
        ]);
        Self {
            n,
            i,
            ne,
            nr,
            nw1,
            nw2,
            r1: Mat::zeros(ne, x3),
            p: Mat::zeros(x3, x3),
            b: Mat::zeros(x3, ni),
            pb: Mat::zeros(x3, ni),
            a3: Mat::zeros(ni, ni),
            l3: Mat::zeros(ni, ni),
            z: Mat::zeros(ni, x3),
            eig: LargestEigen::new(ne.max(x3)),
            gamma_min_wanted: true,
            a3_ready: false,
            starts: None,
            am: Mat::zeros(x3, x3),
            t1g: Mat::zeros(x3, 1),
            q1m2: Mat::zeros(ne, x3),
            qtb: Mat::zeros(x3, ni),
            sg: Mat::zeros(ni, ni),
            lw_wp: Mat::zeros(y3, 1),
            a: Mat::zeros(x3, 1),
            h1g1x: Mat::zeros(ne, 1),
            gxv: Mat::zeros(x3, 1),
            h2g2x: Mat::zeros(ni, 1),
            offset: Mat::zeros(ni, 1),
            vel_gain: None,
            b3: Mat::zeros(ni, ni),
            t3: Mat::zeros(ni, 1),
            b3tt3: Mat::zeros(ni, 1),
            l_wc: Mat::zeros(ni, 1),
            q2e: Mat::zeros(ni, ni),
            kn_ltau: Mat::zeros(y3, ni),
            kn_res: Mat::zeros(y3, 1),
            t1: Mat::zeros(x3, 1),
            u: Mat::zeros(x3, 1),
            tau: Mat::zeros(ni, 1),
            r: Mat::zeros(x3, 1),
            l1: Mat::zeros(nl1, nl1),
            rhs: Mat::zeros(nl1, 1),
            perm: vec![0; nl1],
            perm_inv: vec![0; nl1],
            mem: MemBuffer::new(req),
        }
    }

    fn check(&self, inp: &HinfInputs<'_>) {
        let (ni, ne, nr) = (self.n * self.i, self.ne, self.nr);
        assert_eq!(inp.m1.shape(), (nr, 3 * ni), "M1 size");
        assert_eq!(inp.m2.shape(), (ne, nr), "M2 size");
        assert_eq!(inp.lw.shape(), (3 * ni, 4 * ni), "Lw size");
        assert_eq!(inp.ltau.shape(), (3 * ni, ni), "Ltau size");
        assert_eq!(inp.hw1.h.shape(), (ne, ne), "H1 size");
        assert_eq!(inp.hw1.h_t_gamma.shape(), (ne, self.nw1), "H1^T Gamma1 size");
        assert_eq!(inp.hw2.q.shape(), (ni, ni), "Q2 size");
        assert_eq!(inp.hw2.h_t_gamma.shape(), (ni, self.nw2), "H2^T Gamma2 size");
        assert_eq!(inp.w_p.len(), 4 * ni, "w_p length");
        assert_eq!(inp.x_w1.len(), self.nw1, "x_w1 length");
        assert_eq!(inp.x_w2.len(), self.nw2, "x_w2 length");
        assert_eq!(inp.v.len(), nr, "v length");
        if let Some(p) = &inp.posture {
            assert_eq!(p.kn.shape(), (3 * ni, 3 * ni), "Kn size");
            assert_eq!(p.y_ref.len(), 3 * ni, "y_ref length");
        }
        if let Some(b) = &inp.blocks {
            assert_eq!(b.n1.shape(), (nr / self.i, 3 * self.n), "N1 size");
            assert_eq!(b.n2.shape(), (ne / self.i, nr / self.i), "N2 size");
        }
    }

    /// Whether `prepare` computes gamma_min (default): without it, it returns 0 for gamma_min and
    /// skips A3, its Cholesky factor and the Schur-complement Lanczos run. For gamma rules where
    /// gamma_min does not set gamma (gamma_factor max(gamma_min, sqrt(lambda_max P)) is
    /// gamma_factor sqrt(lambda_max P), since gamma_min^2 <= lambda_max P) and the H2 law.
    pub fn set_gamma_min_wanted(&mut self, wanted: bool) {
        self.gamma_min_wanted = wanted;
    }

    /// Start the gamma bounds' Lanczos runs from the previous sample's Ritz vectors (`Some`,
    /// preallocated here) or from the fixed vector (`None`, default).
    pub fn set_warm_start(&mut self, warm: bool) {
        self.starts = warm.then(|| BoundStarts { gamma_min: vec![0.0; self.nr], lambda_max_p: vec![0.0; self.nr] });
    }

    /// The warm starts `prepare` reads and overwrites (None without [`Self::set_warm_start`]).
    pub fn starts(&self) -> Option<&BoundStarts> {
        self.starts.as_ref()
    }

    /// Set the warm starts of the next `prepare` from `from` (no allocation when the lengths agree;
    /// a vector of another length starts that run from the fixed vector).
    pub fn set_starts(&mut self, from: &BoundStarts) {
        if let Some(s) = &mut self.starts {
            s.copy_from(from);
        }
    }

    /// P, B, A3 and gamma_min (3.29) in the Schur form (no P^-1), sqrt(lambda_max P); independent of gamma.
    pub fn prepare(&mut self, inp: &HinfInputs<'_>) -> Result<(f64, f64), SynthesisError> {
        self.check(inp);
        self.a3_ready = false;
        // Q2, plus (Kn Ltau)^T Kn Ltau with the posture term.
        self.q2e.copy_from(inp.hw2.q.as_ref());
        if let Some(posture) = &inp.posture {
            matmul(self.kn_ltau.as_mut(), Accum::Replace, posture.kn, inp.ltau, 1.0, Par::Seq);
            matmul(self.q2e.as_mut(), Accum::Add, self.kn_ltau.transpose(), self.kn_ltau.as_ref(), 1.0, Par::Seq);
        }
        if let Some(g) = self.vel_gain {
            // B3 = S_d Ltau: the qdot rows of each step; Q2 + g^2 B3^T B3 is C of (6.19)
            for (row, src) in qdot_rows(self.n, self.i) {
                self.b3.row_mut(row).copy_from(inp.ltau.row(src));
            }
            matmul(self.q2e.as_mut(), Accum::Add, self.b3.transpose(), self.b3.as_ref(), g * g, Par::Seq);
        }
        // R = H1 M2, P = R^T R = M2^T Q1 M2, B = M1 Ltau
        match inp.blocks {
            Some(blocks) => {
                mul_block_diag(inp.hw1.q.as_ref(), blocks.n2, self.q1m2.as_mut());
                block_diag_transpose_mul(blocks.n2, self.q1m2.as_ref(), self.p.as_mut());
                symmetrize(self.p.as_mut());
                block_diag_mul(blocks.n1, inp.ltau, self.b.as_mut());
            }
            None => {
                matmul(self.r1.as_mut(), Accum::Replace, inp.hw1.h.as_ref(), inp.m2, 1.0, Par::Seq);
                matmul(self.p.as_mut(), Accum::Replace, self.r1.transpose(), self.r1.as_ref(), 1.0, Par::Seq);
                matmul(self.b.as_mut(), Accum::Replace, inp.m1, inp.ltau, 1.0, Par::Seq);
            }
        }
        matmul(self.pb.as_mut(), Accum::Replace, self.p.as_ref(), self.b.as_ref(), 1.0, Par::Seq);
        let mut gamma_min = 0.0;
        if self.gamma_min_wanted {
            self.form_a3();
            // gamma_min^2 = lambda_max(R^T (I + K K^T)^-1 R) with K K^T = R B Q2^-1 B^T R^T, which is
            // (Woodbury) lambda_max(P - P B A3^-1 B^T P): with A3 = L3 L3^T and Z = L3^-1 (P B)^T,
            // the largest eigenvalue of P - Z^T Z, applied without forming it.
            self.l3.copy_from(self.a3.as_ref());
            chol_ws(self.l3.as_mut(), &mut self.mem, "B^T P B + Q2")?;
            self.z.copy_from(self.pb.transpose());
            solve_lower_triangular_in_place(self.l3.as_ref(), self.z.as_mut(), Par::Seq);
            let start = self.starts.as_ref().map_or(Start::Fixed, |s| Start::Warm(&s.gamma_min));
            let schur = self.eig.lambda_max_minus_gram_from(self.p.as_ref(), self.z.as_ref(), start, "P - P B A3^-1 B^T P")?;
            gamma_min = schur.max(0.0).sqrt();
            if let Some(s) = &mut self.starts {
                s.gamma_min.resize(self.nr, 0.0);
                self.eig.ritz_vector(&mut s.gamma_min);
            }
        }
        let start = self.starts.as_ref().map_or(Start::Fixed, |s| Start::Warm(&s.lambda_max_p));
        let sqrt_lmax_p = self.eig.lambda_max_from(self.p.as_ref(), start, "P = (H1 M2)^T H1 M2")?.max(0.0).sqrt();
        if let Some(s) = &mut self.starts {
            s.lambda_max_p.resize(self.nr, 0.0);
            self.eig.ritz_vector(&mut s.lambda_max_p);
        }
        Ok((gamma_min, sqrt_lmax_p))
    }

    /// A3 = B^T P B + Q2 (3.54), from this sample's B and P B.
    fn form_a3(&mut self) {
        self.a3.copy_from(self.q2e.as_ref());
        matmul(self.a3.as_mut(), Accum::Add, self.b.transpose(), self.pb.as_ref(), 1.0, Par::Seq);
        self.a3_ready = true;
    }

    /// Closed form (3.64) extended with the known term, at a given gamma; needs `prepare` first.
    ///
    /// Fails unless gamma^2 I - P > 0 (the disturbance block is concave): the min-max saddle.
    pub fn solve_at(&mut self, inp: &HinfInputs<'_>, gamma: f64) -> Result<(), SynthesisError> {
        self.check(inp);
        let g2 = gamma * gamma;
        // am = gamma^2 I - P = -A1 (3.54), Cholesky.
        self.am.copy_from(self.p.as_ref());
        scale(self.am.as_mut(), -1.0);
        add_identity(self.am.as_mut(), g2);
        chol_ws(self.am.as_mut(), &mut self.mem, "gamma^2 I - P")?;
        // Q~1 = gamma^2 (gamma^2 I - P)^-1 P (3.62), applied, never formed: Q~1 B from P B.
        self.qtb.copy_from(self.pb.as_ref());
        chol_solve_ws(self.am.as_ref(), self.qtb.as_mut());
        scale(self.qtb.as_mut(), g2);
        // Sg = B^T Q~1 B + Q2 (3.64).
        self.sg.copy_from(self.q2e.as_ref());
        matmul(self.sg.as_mut(), Accum::Add, self.b.transpose(), self.qtb.as_ref(), 1.0, Par::Seq);
        // with the joint-velocity output: l eliminated, c |t3 + B3 tau|^2 with c = gamma^2 g^2 / (gamma^2 - g^2)
        let mut c = 0.0;
        if let Some(g) = self.vel_gain {
            if g2 <= g * g {
                return Err(SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - Q3 (joint-velocity output)" });
            }
            c = g2 * g * g / (g2 - g * g);
            // q2e holds g^2 B3^T B3 already
            matmul(self.sg.as_mut(), Accum::Add, self.b3.transpose(), self.b3.as_ref(), c - g * g, Par::Seq);
        }
        chol_ws(self.sg.as_mut(), &mut self.mem, "B^T Q~1 B + Q2")?;
        // Known vectors a = M1 Lw w_p, gxv, h2g2x and t1 = a - v; u = Q~1 t1 - (I + gamma^-2 Q~1) gxv.
        self.known_vectors(inp);
        self.add_velocity_gradient(c);
        // with X = (gamma^2 I - P)^-1 P and Q~1 = gamma^2 X (3.62)-(3.63): u = X (gamma^2 t1 - gxv) - gxv
        for k in 0..self.u.nrows() {
            self.t1g[(k, 0)] = g2 * self.t1[(k, 0)] - self.gxv[(k, 0)];
        }
        matmul(self.u.as_mut(), Accum::Replace, self.p.as_ref(), self.t1g.as_ref(), 1.0, Par::Seq);
        chol_solve_ws(self.am.as_ref(), self.u.as_mut());
        for k in 0..self.u.nrows() {
            self.u[(k, 0)] -= self.gxv[(k, 0)];
        }
        // tau = -Sg^-1 (B^T u + H2^T Gamma2 x_w2) (3.64 + known term).
        self.torque_from_u();
        // r row of (3.58): r = (gamma^2 I - P)^-1 (gxv - P t1 - P B tau).
        self.r.copy_from(self.gxv.as_ref());
        matmul(self.r.as_mut(), Accum::Add, self.p.as_ref(), self.t1.as_ref(), -1.0, Par::Seq);
        matmul(self.r.as_mut(), Accum::Add, self.pb.as_ref(), self.tau.as_ref(), -1.0, Par::Seq);
        chol_solve_ws(self.am.as_ref(), self.r.as_mut());
        // l row of (6.32): l_wc = -g^2 / (gamma^2 - g^2) (t3 + B3 tau)
        if let Some(g) = self.vel_gain {
            self.velocity_worst_case(-g * g / (g2 - g * g));
        }
        Ok(())
    }

    /// The joint-velocity output z3 = g (l - S_d yhat_f) of optimal damping with a static W3 = g I
    /// (Theorem 6.1; [`super::damping`]), or none. With it, the disturbance l is eliminated in closed
    /// form: [`solve_at`](Self::solve_at) is tau_opt_d (6.16) and [`l_wc`](Self::l_wc) is (6.21), and `prepare`'s
    /// gamma_min is (6.19). [`solve_stationary`](Self::solve_stationary) does not take it.
    pub fn set_velocity_weight(&mut self, gain: Option<f64>) {
        self.vel_gain = gain;
    }

    /// t3 = S_d Lw w_p and B3^T t3 (after `known_vectors`); h2g2x gains c B3^T t3.
    fn add_velocity_gradient(&mut self, c: f64) {
        if self.vel_gain.is_none() {
            return;
        }
        for (row, src) in qdot_rows(self.n, self.i) {
            self.t3[(row, 0)] = self.lw_wp[(src, 0)];
        }
        matmul(self.b3tt3.as_mut(), Accum::Replace, self.b3.transpose(), self.t3.as_ref(), 1.0, Par::Seq);
        for k in 0..self.h2g2x.nrows() {
            self.h2g2x[(k, 0)] += c * self.b3tt3[(k, 0)];
        }
    }

    /// l_wc = kappa (t3 + B3 tau).
    fn velocity_worst_case(&mut self, kappa: f64) {
        self.l_wc.copy_from(self.t3.as_ref());
        matmul(self.l_wc.as_mut(), Accum::Add, self.b3.as_ref(), self.tau.as_ref(), 1.0, Par::Seq);
        scale(self.l_wc.as_mut(), kappa);
    }

    /// The worst-case joint-velocity disturbance l_wc (ni) of the last solve with the joint-velocity
    /// output (zeros after `solve_h2`, its gamma -> infinity limit).
    pub fn l_wc(&self) -> &[f64] {
        self.l_wc.col_as_slice(0)
    }

    /// The stationary point of J at a given gamma: LU solve of the full system (3.58)
    /// L1 [r; tau] = -L2 [w_p; x_w1; x_w2; v]; needs `prepare` first. Allocation-free.
    ///
    /// Unlike [`solve_at`](Self::solve_at) it needs no sign condition, only L1 nonsingular (A3 > 0, so
    /// gamma^2 not an eigenvalue of P - P B A3^-1 B^T P): for gamma^2 I - P > 0 it is the min-max saddle
    /// of `solve_at`; for gamma_min < gamma < sqrt(lambda_max P), e.g. the thesis rule
    /// gamma = factor gamma_min (3.29), it is the max-min point of (3.40)-(3.41). On
    /// [`SynthesisError::Singular`] (zero/non-finite pivot or non-finite solution) `tau()` and `r_wc()`
    /// keep their previous values.
    pub fn solve_stationary(&mut self, inp: &HinfInputs<'_>, gamma: f64) -> Result<(), SynthesisError> {
        const STAGE: &str = "stationarity matrix L1 (3.49)";
        self.check(inp);
        assert!(self.vel_gain.is_none(), "the joint-velocity output is solved by solve_at and solve_h2 only");
        assert!(self.a3_ready, "solve_stationary needs gamma_min (set_gamma_min_wanted) and prepare first");
        let (nr, nt) = (self.p.nrows(), self.b.ncols());
        // L1 = [P - gamma^2 I, -P B; -(P B)^T, A3] (3.49), from the blocks of `prepare`.
        let g2 = gamma * gamma;
        {
            let (l1_top, l1_bot) = self.l1.as_mut().split_at_row_mut(nr);
            let (mut a1, mut a2) = l1_top.split_at_col_mut(nr);
            let (mut a2t, mut a3) = l1_bot.split_at_col_mut(nr);
            a1.copy_from(self.p.as_ref());
            for k in 0..nr {
                a1[(k, k)] -= g2;
            }
            a2.copy_from(self.pb.as_ref());
            scale(a2.rb_mut(), -1.0);
            a2t.copy_from(self.pb.transpose());
            scale(a2t.rb_mut(), -1.0);
            a3.copy_from(self.a3.as_ref());
        }
        // -L2 [w_p; x_w1; x_w2; v] = [P t1 - gxv; -(P B)^T t1 + B^T gxv - H2^T Gamma2 x_w2] (assemble_l2).
        self.known_vectors(inp);
        {
            let (mut top, mut bot) = self.rhs.as_mut().split_at_row_mut(nr);
            matmul(top.rb_mut(), Accum::Replace, self.p.as_ref(), self.t1.as_ref(), 1.0, Par::Seq);
            matmul(bot.rb_mut(), Accum::Replace, self.pb.transpose(), self.t1.as_ref(), -1.0, Par::Seq);
            matmul(bot.rb_mut(), Accum::Add, self.b.transpose(), self.gxv.as_ref(), 1.0, Par::Seq);
            for k in 0..nr {
                top[(k, 0)] -= self.gxv[(k, 0)];
            }
            for k in 0..nt {
                bot[(k, 0)] -= self.h2g2x[(k, 0)];
            }
        }
        let singular = SynthesisError::Singular { stage: STAGE, gamma };
        let (_, perm) = plu::lu_in_place(
            self.l1.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        // Exact singularity shows as a zero pivot (faer does not stop on it); NaN/inf as non-finite ones.
        if (0..nr + nt).any(|k| {
            let u = self.l1[(k, k)];
            u == 0.0 || !u.is_finite()
        }) {
            return Err(singular);
        }
        // L is the unit lower triangle, U the upper triangle of the same in-place factor.
        plu_solve::solve_in_place(
            self.l1.as_ref(),
            self.l1.as_ref(),
            perm,
            self.rhs.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
        if !self.rhs.col_as_slice(0).iter().all(|x| x.is_finite()) {
            return Err(singular);
        }
        self.r.copy_from(self.rhs.as_ref().subrows(0, nr));
        self.tau.copy_from(self.rhs.as_ref().subrows(nr, nt));
        Ok(())
    }

    /// One sample of the law: gamma = gamma_factor max(gamma_min, sqrt(lambda_max P)), then (3.64).
    pub fn solve(&mut self, inp: &HinfInputs<'_>, gamma_factor: f64) -> Result<HinfScalars, SynthesisError> {
        let (gamma_min, sqrt_lambda_max_p) = self.prepare(inp)?;
        let gamma = gamma_factor * gamma_min.max(sqrt_lambda_max_p);
        self.solve_at(inp, gamma)?;
        Ok(HinfScalars { gamma, gamma_min, sqrt_lambda_max_p })
    }

    /// The H2 law with the known reference (the gamma -> infinity limit of [`solve_at`](Self::solve_at)):
    /// tau = -(B^T P B + Q2)^-1 [B^T (P (M1 Lw w_p - v) - M2^T H1^T Gamma1 x_w1) + H2^T Gamma2 x_w2]
    /// (Theorem 3.2 extended as in [`super::h2::h2_closed_form`]); needs `prepare` first. r_wc is zero.
    pub fn solve_h2(&mut self, inp: &HinfInputs<'_>) -> Result<(), SynthesisError> {
        self.check(inp);
        if !self.a3_ready {
            self.form_a3();
        }
        self.sg.copy_from(self.a3.as_ref());
        chol_ws(self.sg.as_mut(), &mut self.mem, "B^T P B + Q2")?;
        self.known_vectors(inp);
        // the gamma -> infinity limit of c is g^2 (A3 holds g^2 B3^T B3 already)
        self.add_velocity_gradient(self.vel_gain.map_or(0.0, |g| g * g));
        self.l_wc.fill(0.0);
        // u = P t1 - gxv
        matmul(self.u.as_mut(), Accum::Replace, self.p.as_ref(), self.t1.as_ref(), 1.0, Par::Seq);
        for k in 0..self.u.nrows() {
            self.u[(k, 0)] -= self.gxv[(k, 0)];
        }
        self.torque_from_u();
        self.r.fill(0.0);
        Ok(())
    }

    /// tau = -Sg^-1 (B^T u + H2^T Gamma2 x_w2 + Q2 d) with Sg's Cholesky factor in `sg`: the
    /// torque row shared by the closed form (3.64) and the H2 law.
    fn torque_from_u(&mut self) {
        self.tau.copy_from(self.h2g2x.as_ref());
        matmul(self.tau.as_mut(), Accum::Add, self.b.transpose(), self.u.as_ref(), 1.0, Par::Seq);
        chol_solve_ws(self.sg.as_ref(), self.tau.as_mut());
        scale(self.tau.as_mut(), -1.0);
    }

    /// A known torque offset d over the horizon (ni) inside the torque weight,
    /// z2 = H2 (tau + d) + Gamma2 x_w2: the measured force of the impedance law (4.48), d = M3 f, and of bias
    /// removal (Proposition 5.1), d = tau_g - tau. Its gradient adds Q2 d to H2^T Gamma2 x_w2 in
    /// every solve; it stays until set again (zeros: the law of Theorem 3.1).
    pub fn set_torque_offset(&mut self, d: &[f64]) {
        assert_eq!(d.len(), self.offset.nrows(), "torque offset length (n i)");
        self.offset.col_as_slice_mut(0).copy_from_slice(d);
    }

    /// a = M1 Lw w_p, gxv = M2^T H1^T Gamma1 x_w1, h2g2x = H2^T Gamma2 x_w2 + Q2 d (+ the
    /// posture term's (Kn Ltau)^T Kn (Lw w_p - y_ref)), t1 = a - v.
    fn known_vectors(&mut self, inp: &HinfInputs<'_>) {
        matmul(self.lw_wp.as_mut(), Accum::Replace, inp.lw, col(inp.w_p), 1.0, Par::Seq);
        matmul(self.a.as_mut(), Accum::Replace, inp.m1, self.lw_wp.as_ref(), 1.0, Par::Seq);
        matmul(self.h1g1x.as_mut(), Accum::Replace, inp.hw1.h_t_gamma.as_ref(), col(inp.x_w1), 1.0, Par::Seq);
        matmul(self.gxv.as_mut(), Accum::Replace, inp.m2.transpose(), self.h1g1x.as_ref(), 1.0, Par::Seq);
        matmul(self.h2g2x.as_mut(), Accum::Replace, inp.hw2.h_t_gamma.as_ref(), col(inp.x_w2), 1.0, Par::Seq);
        matmul(self.h2g2x.as_mut(), Accum::Add, inp.hw2.q.as_ref(), self.offset.as_ref(), 1.0, Par::Seq);
        if let Some(posture) = &inp.posture {
            // the posture term's gradient in tau: (Kn Ltau)^T Kn (Lw w_p - y_ref)
            matmul(self.kn_res.as_mut(), Accum::Replace, posture.kn, self.lw_wp.as_ref(), 1.0, Par::Seq);
            matmul(self.kn_res.as_mut(), Accum::Add, posture.kn, col(posture.y_ref), -1.0, Par::Seq);
            matmul(self.h2g2x.as_mut(), Accum::Add, self.kn_ltau.transpose(), self.kn_res.as_ref(), 1.0, Par::Seq);
        }
        for k in 0..self.t1.nrows() {
            self.t1[(k, 0)] = self.a[(k, 0)] - inp.v[k];
        }
    }

    /// tau_opt over the horizon (ni); the torque applied is its first n entries (6.3).
    pub fn tau(&self) -> &[f64] {
        self.tau.col_as_slice(0)
    }

    /// The worst-case disturbance r (3li).
    pub fn r_wc(&self) -> &[f64] {
        self.r.col_as_slice(0)
    }

    /// P = M2^T Q1 M2 of the last `prepare`.
    pub fn p(&self) -> MatRef<'_, f64> {
        self.p.as_ref()
    }

    /// B = M1 Ltau of the last `prepare`.
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }
}

/// P = M2^T Q1 M2 and B = M1 Ltau, formed directly (allocating).
pub fn p_and_b(inp: &HinfInputs<'_>) -> (Mat<f64>, Mat<f64>) {
    let p = inp.m2.transpose() * inp.hw1.q.as_ref() * inp.m2;
    let b = inp.m1 * inp.ltau;
    (p, b)
}

/// L1 (3.49): [P - gamma^2 I, -P B; -(P B)^T, B^T P B + Q2].
pub fn assemble_l1(p: MatRef<'_, f64>, b: MatRef<'_, f64>, q2: MatRef<'_, f64>, gamma: f64) -> Mat<f64> {
    let (nr, nt) = (p.nrows(), b.ncols());
    let pb = p * b;
    let a3 = b.transpose() * &pb + q2;
    let mut l1 = Mat::zeros(nr + nt, nr + nt);
    l1.as_mut().submatrix_mut(0, 0, nr, nr).copy_from(p);
    for k in 0..nr {
        l1[(k, k)] -= gamma * gamma;
    }
    l1.as_mut().submatrix_mut(0, nr, nr, nt).copy_from(-&pb);
    l1.as_mut().submatrix_mut(nr, 0, nt, nr).copy_from((-&pb).transpose());
    l1.as_mut().submatrix_mut(nr, nr, nt, nt).copy_from(&a3);
    l1
}

/// L2 (3.50) with the known column: columns [w_p | x_w1 | x_w2 | v].
pub fn assemble_l2(inp: &HinfInputs<'_>, p: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let (nr, nt) = (p.nrows(), b.ncols());
    let (nwp, nw1, nw2) = (inp.lw.ncols(), inp.hw1.h_t_gamma.ncols(), inp.hw2.h_t_gamma.ncols());
    let pb = p * b;
    let m1lw = inp.m1 * inp.lw;
    let g1 = inp.m2.transpose() * inp.hw1.h_t_gamma.as_ref();
    let mut l2 = Mat::zeros(nr + nt, nwp + nw1 + nw2 + nr);
    l2.as_mut().submatrix_mut(0, 0, nr, nwp).copy_from(-(p * &m1lw));
    l2.as_mut().submatrix_mut(0, nwp, nr, nw1).copy_from(&g1);
    l2.as_mut().submatrix_mut(0, nwp + nw1 + nw2, nr, nr).copy_from(p);
    l2.as_mut().submatrix_mut(nr, 0, nt, nwp).copy_from(pb.transpose() * &m1lw);
    l2.as_mut().submatrix_mut(nr, nwp, nt, nw1).copy_from(-(b.transpose() * &g1));
    l2.as_mut().submatrix_mut(nr, nwp + nw1, nt, nw2).copy_from(inp.hw2.h_t_gamma.as_ref());
    l2.as_mut().submatrix_mut(nr, nwp + nw1 + nw2, nt, nr).copy_from(-pb.transpose());
    l2
}

impl HinfInputs<'_> {
    /// Check every size against (ni, 3ni, 3li) from Ltau and M1; returns (3li, ni).
    pub fn check(&self) -> (usize, usize) {
        let nt = self.ltau.ncols();
        let ny = self.ltau.nrows(); // 3ni
        let nr = self.m1.nrows(); // 3li
        let ne = self.m2.nrows(); // 3ni (more for a stacked channel)
        assert_eq!(self.m1.shape(), (nr, ny), "M1 size");
        assert_eq!(self.m2.shape(), (ne, nr), "M2 size");
        assert_eq!(self.lw.shape(), (ny, 4 * nt), "Lw size");
        assert_eq!(self.hw1.h.shape(), (ne, ne), "H1 size");
        assert_eq!(self.hw1.gamma.shape(), (ne, self.x_w1.len()), "Gamma1 size");
        assert_eq!(self.hw1.h_t_gamma.shape(), (ne, self.x_w1.len()), "H1^T Gamma1 size");
        assert_eq!(self.hw2.h.ncols(), nt, "H2 size");
        assert_eq!(self.hw2.q.shape(), (nt, nt), "Q2 size");
        assert_eq!(self.hw2.gamma.shape(), (self.hw2.h.nrows(), self.x_w2.len()), "Gamma2 size");
        assert_eq!(self.hw2.h_t_gamma.shape(), (nt, self.x_w2.len()), "H2^T Gamma2 size");
        assert_eq!(self.w_p.len(), 4 * nt, "w_p length");
        assert_eq!(self.v.len(), nr, "v length");
        if let Some(p) = &self.posture {
            assert_eq!(p.kn.shape(), (ny, ny), "Kn size");
            assert_eq!(p.y_ref.len(), ny, "y_ref length");
        }
        (nr, nt)
    }

    /// The rows of the shared game: z1, z2 and, with the posture term, z3.
    pub(crate) fn shared_rows(&self) -> usize {
        self.hw1.h.nrows() + self.hw2.h.nrows() + self.posture.map_or(0, |p| p.kn.nrows())
    }

    /// The blocks every law's game shares: the maximizer r (unless `with_r` is false: the H2
    /// law), the torque, and the known w_p, x_w1, x_w2, v; the caller inserts its own.
    pub(crate) fn blocks(&self, with_r: bool) -> Vec<(&'static str, Role, usize)> {
        let (nr, nt) = self.check();
        let mut b = vec![
            ("r", Role::Maximizer, nr),
            ("tau", Role::Minimizer, nt),
            ("w_p", Role::Known, 4 * nt),
            ("x_w1", Role::Known, self.x_w1.len()),
            ("x_w2", Role::Known, self.x_w2.len()),
            ("v", Role::Known, nr),
        ];
        if let Some(p) = &self.posture {
            b.push(("y_ref", Role::Known, p.y_ref.len()));
        }
        if !with_r {
            b.remove(0);
        }
        b
    }

    /// Rows of z1 = H1 M2 (r + v - M1 (Lw w_p + Ltau tau)) + Gamma1 x_w1 (from row 0) and
    /// z2 = H2 tau + Gamma2 x_w2 (from row n1), with the posture term z3 = Kn (y_ref - Lw w_p -
    /// Ltau tau) (from row n1 + n2), and the known values: the part of the game every law
    /// shares ([`Self::shared_rows`] rows). Returns R M1 = H1 M2 M1 for the caller's further columns of z1.
    pub(crate) fn put_tracking_and_torque(&self, g: &mut Game) -> Mat<f64> {
        let r1 = self.hw1.h.as_ref() * self.m2; // R = H1 M2
        let r1m1 = &r1 * self.m1;
        let n1 = self.hw1.h.nrows();
        if g.layout().has("r") {
            g.put(0, "r", r1.as_ref());
        }
        g.put(0, "tau", (-(&r1m1 * self.ltau)).as_ref());
        g.put(0, "w_p", (-(&r1m1 * self.lw)).as_ref());
        g.put(0, "x_w1", self.hw1.gamma.as_ref());
        g.put(0, "v", r1.as_ref());
        g.put(n1, "tau", self.hw2.h.as_ref());
        g.put(n1, "x_w2", self.hw2.gamma.as_ref());
        for (name, value) in [("w_p", self.w_p), ("x_w1", self.x_w1), ("x_w2", self.x_w2), ("v", self.v)] {
            g.know(name, value);
        }
        if let Some(p) = &self.posture {
            let n3 = n1 + self.hw2.h.nrows();
            g.put(n3, "tau", (-(p.kn * self.ltau)).as_ref());
            g.put(n3, "w_p", (-(p.kn * self.lw)).as_ref());
            g.put(n3, "y_ref", p.kn);
            g.know("y_ref", p.y_ref);
        }
        r1m1
    }
}

/// The game of Theorem 3.1 with the known column: x = [r; tau; w_p; x_w1; x_w2; v], z = [z1; z2].
pub fn game(inp: &HinfInputs<'_>) -> Game {
    let mut g = Game::new(inp.shared_rows(), Layout::new(&inp.blocks(true)));
    inp.put_tracking_and_torque(&mut g);
    g
}

/// Direct solve of the saddle system (3.58) with the known column: [r; tau] = -L1^-1 L2 [w_p; x_w1; x_w2; v] (dense LU).
pub fn direct_solve(inp: &HinfInputs<'_>, gamma: f64) -> (Vec<f64>, Vec<f64>) {
    let g = game(inp);
    // An LU of a singular L1 yields non-finite entries, which the callers' comparisons report.
    let x = g.direct_solve(gamma, "stationarity matrix L1 (3.49)").unwrap_or_else(|_| vec![f64::NAN; g.players()]);
    (g.part(&x, "r").to_vec(), g.part(&x, "tau").to_vec())
}

/// Theorem 3.1 on the shared game.
pub struct Hinf;

impl Law for Hinf {
    const NAME: &'static str = "hinf";
    type Inputs<'a> = HinfInputs<'a>;
    fn game(inp: &HinfInputs<'_>) -> Game {
        game(inp)
    }
    fn gamma(inp: &HinfInputs<'_>, gamma_factor: f64) -> Result<f64, SynthesisError> {
        let (n, l, i) = dims_of(inp);
        let mut ws = HinfWorkspace::new(n, l, i, inp.hw1.h_t_gamma.ncols(), inp.hw2.h_t_gamma.ncols());
        let (gamma_min, sqrt_lambda_max_p) = ws.prepare(inp)?;
        Ok(gamma_factor * gamma_min.max(sqrt_lambda_max_p))
    }
    fn closed_form(inp: &HinfInputs<'_>, gamma: f64) -> Result<Vec<f64>, SynthesisError> {
        let (r, tau) = closed_form(inp, gamma)?;
        Ok(r.into_iter().chain(tau).collect())
    }
}

/// (n, l, i) of the inputs: the horizon from W2, n and l from the sizes of H2 and M1.
fn dims_of(inp: &HinfInputs<'_>) -> (usize, usize, usize) {
    let i = inp.hw2.horizon;
    (inp.hw2.h.ncols() / i, inp.m1.nrows() / (3 * i), i)
}

/// Closed form (3.64) with the known term at a given gamma (allocates a workspace): (r_wc, tau_opt).
pub fn closed_form(inp: &HinfInputs<'_>, gamma: f64) -> Result<(Vec<f64>, Vec<f64>), SynthesisError> {
    let (n, l, i) = dims_of(inp);
    let mut ws = HinfWorkspace::new(n, l, i, inp.hw1.h_t_gamma.ncols(), inp.hw2.h_t_gamma.ncols());
    ws.prepare(inp)?;
    ws.solve_at(inp, gamma)?;
    Ok((ws.r_wc().to_vec(), ws.tau().to_vec()))
}

/// gamma_min exactly as (3.29) writes it: sqrt(lambda_max[(P^-1 + B Q2^-1 B^T)^-1]); needs P invertible.
pub fn gamma_min_literal(p: MatRef<'_, f64>, b: MatRef<'_, f64>, q2: MatRef<'_, f64>) -> f64 {
    let ip = Mat::<f64>::identity(p.nrows(), p.ncols());
    let pinv = p.partial_piv_lu().solve(&ip);
    let q2inv_bt = q2.partial_piv_lu().solve(b.transpose().to_owned());
    let inner = &pinv + b * &q2inv_bt;
    let outer = inner.partial_piv_lu().solve(&ip);
    sym_eigs(outer.as_ref()).last().copied().unwrap_or(0.0).sqrt()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::kinematics::{fill_block_diag, KinematicMaps, Kinematics, N1Form, Planar2R};
    use crate::weights::{ChannelWeight, WeightDesign, Weights};

    pub(crate) use crate::rng::Rng;

    /// The random matrices and weights of the test problems, drawn from the crate's PRNG.
    pub(crate) trait Draws {
        fn mat(&mut self, r: usize, c: usize) -> Mat<f64>;
        fn first_order(&mut self) -> ChannelWeight;
    }

    impl Draws for Rng {
        /// Entries uniform in [-1, 1).
        fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
            Mat::from_fn(r, c, |_, _| self.uniform(-1.0, 1.0))
        }
        /// A stable first-order weight with gain, zero and pole in fixed ranges.
        fn first_order(&mut self) -> ChannelWeight {
            ChannelWeight::FirstOrder {
                gain: self.uniform(0.5, 2.0),
                zero: Some(self.uniform(1.0, 10.0)),
                pole: self.uniform(0.5, 20.0),
            }
        }
    }

    /// One random, well-conditioned problem: 2R arm at random q, random stable weights and predictor.
    #[derive(Clone)]
    pub(crate) struct Problem {
        pub(crate) m1: Mat<f64>,
        pub(crate) m2: Mat<f64>,
        pub(crate) lw: Mat<f64>,
        pub(crate) ltau: Mat<f64>,
        pub(crate) w: Weights,
        pub(crate) w_p: Vec<f64>,
        pub(crate) x_w1: Vec<f64>,
        pub(crate) x_w2: Vec<f64>,
        pub(crate) v: Vec<f64>,
        /// The posture term's Kn and y_ref, or none.
        pub(crate) posture: Option<(Mat<f64>, Vec<f64>)>,
        /// N1 and N2, the blocks of m1 and m2 (none: the dense products).
        pub(crate) blocks: Option<(Mat<f64>, Mat<f64>)>,
    }

    impl Problem {
        /// A random sample on the 2R arm (1, 0.8).
        pub(crate) fn random(rng: &mut Rng, i: usize) -> Self {
            Self::on_arm(rng, i, &Planar2R::new(1.0, 0.8), None)
        }

        /// A random sample on the redundant 3R arm (1, 0.8, 0.5) with the posture term of gains (kq, kqd).
        pub(crate) fn redundant(rng: &mut Rng, i: usize, kq: f64, kqd: f64) -> Self {
            Self::on_arm(rng, i, &crate::kinematics::PlanarChain::new(vec![1.0, 0.8, 0.5]), Some((kq, kqd)))
        }

        fn on_arm<K: Kinematics>(rng: &mut Rng, i: usize, arm: &K, posture: Option<(f64, f64)>) -> Self {
            let n = arm.joints();
            // the outer joints away from the singularities 0, pi so that M2 has full column rank.
            let q: Vec<f64> = (0..n).map(|k| if k == 0 { rng.uniform(-3.0, 3.0) } else { rng.uniform(0.4, 2.6) }).collect();
            Self::on_arm_at(rng, i, arm, &q, posture)
        }

        /// A random sample on `arm` at the joints `q` (random joint rates, weights and predictor).
        pub(crate) fn on_arm_at<K: Kinematics>(rng: &mut Rng, i: usize, arm: &K, q: &[f64], posture: Option<(f64, f64)>) -> Self {
            let (n, l) = (arm.joints(), arm.dof());
            let mut maps = KinematicMaps::for_kinematics(arm);
            let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            maps.update(arm, N1Form::Affine, 0.1, q, &qd).unwrap();
            let mut m1 = Mat::zeros(3 * l * i, 3 * n * i);
            let mut m2 = Mat::zeros(3 * n * i, 3 * l * i);
            fill_block_diag(maps.n1.as_ref(), i, m1.as_mut());
            fill_block_diag(maps.n2.as_ref(), i, m2.as_mut());
            let design = WeightDesign {
                w1_position: rng.first_order(),
                w1_velocity: rng.first_order(),
                w1_acceleration: ChannelWeight::Constant { gain: rng.uniform(0.5, 2.0) },
                w2: rng.first_order(),
            };
            let w = design.build(n, 0.01, i).unwrap();
            let ni = n * i;
            let (nw1, nw2) = (w.w1.states(), w.w2.states());
            Problem {
                m1,
                m2,
                lw: rng.mat(3 * ni, 4 * ni),
                ltau: rng.mat(3 * ni, ni),
                w_p: rng.vec(4 * ni),
                x_w1: rng.vec(nw1),
                x_w2: rng.vec(nw2),
                v: rng.vec(3 * l * i),
                w,
                blocks: Some((maps.n1.clone(), maps.n2.clone())),
                posture: posture.map(|(kq, kqd)| {
                    let (mut pn, mut jplus, mut g) = (Mat::zeros(n, n), Mat::zeros(n, l), Mat::zeros(l, l));
                    crate::kinematics::null_space_projector(maps.j.as_ref(), pn.as_mut(), jplus.as_mut(), g.as_mut()).unwrap();
                    let mut nn = Mat::zeros(3 * n, 3 * n);
                    nn.as_mut().submatrix_mut(0, 0, n, n).copy_from(&pn * kq);
                    nn.as_mut().submatrix_mut(n, n, n, n).copy_from(&pn * kqd);
                    let mut kn = Mat::zeros(3 * ni, 3 * ni);
                    fill_block_diag(nn.as_ref(), i, kn.as_mut());
                    (kn, rng.vec(3 * ni))
                }),
            }
        }

        pub(crate) fn inputs(&self) -> HinfInputs<'_> {
            HinfInputs {
                m1: self.m1.as_ref(),
                m2: self.m2.as_ref(),
                lw: self.lw.as_ref(),
                ltau: self.ltau.as_ref(),
                hw1: &self.w.hw1,
                hw2: &self.w.hw2,
                w_p: &self.w_p,
                x_w1: &self.x_w1,
                x_w2: &self.x_w2,
                v: &self.v,
                posture: self.posture.as_ref().map(|(kn, y_ref)| Posture { kn: kn.as_ref(), y_ref }),
                blocks: self.blocks.as_ref().map(|(n1, n2)| DiagBlocks { n1: n1.as_ref(), n2: n2.as_ref() }),
            }
        }

        fn workspace(&self, i: usize) -> HinfWorkspace {
            let n = self.ltau.ncols() / i;
            HinfWorkspace::new(n, self.m1.nrows() / (3 * i), i, self.w.w1.states(), self.w.w2.states())
        }
    }

    pub(crate) fn cond(m: MatRef<'_, f64>) -> f64 {
        let s = m.singular_values().unwrap();
        let mx = s.iter().fold(0.0f64, |a, b| a.max(*b));
        let mn = s.iter().fold(f64::INFINITY, |a, b| a.min(*b));
        mx / mn
    }

    pub(crate) fn rel_err(a: &[f64], b: &[f64]) -> f64 {
        let d = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let s = b.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        d / s
    }

    #[test]
    fn closed_form_equals_direct_solve() {
        let mut rng = Rng::new(0x9E37_79B9_7F4A_7C15);
        let mut worst = 0.0f64;
        let mut worst_cond = 0.0f64;
        for i in 3..=5 {
            for _ in 0..4 {
                let pr = Problem::random(&mut rng, i);
                let inp = pr.inputs();
                let mut ws = pr.workspace(i);
                let sc = ws.solve(&inp, 1.1).unwrap();
                assert!(sc.gamma >= 1.1 * sc.gamma_min && sc.gamma >= 1.1 * sc.sqrt_lambda_max_p * (1.0 - 1e-15));
                let (r_d, tau_d) = direct_solve(&inp, sc.gamma);
                let (p, b) = p_and_b(&inp);
                let c1 = cond(assemble_l1(p.as_ref(), b.as_ref(), inp.hw2.q.as_ref(), sc.gamma).as_ref());
                // "Well-conditioned": both solves are backward stable, so their forward errors are
                // about size * cond(L1) * eps; cond(L1) < 1e5 bounds that by ~1e-10 < 1e-9.
                assert!(c1 < 1e5, "cond(L1) = {c1:e}: problem not well-conditioned");
                let e_tau = rel_err(ws.tau(), &tau_d);
                let e_r = rel_err(ws.r_wc(), &r_d);
                assert!(e_tau < 1e-9 && e_r < 1e-9, "i = {i}: tau rel err {e_tau:e}, r rel err {e_r:e}");
                // The allocating wrapper is the same computation.
                let (r_c, tau_c) = closed_form(&inp, sc.gamma).unwrap();
                assert_eq!((r_c.as_slice(), tau_c.as_slice()), (ws.r_wc(), ws.tau()));
                // Reuse of the workspace gives the same numbers (no stale state).
                ws.solve(&inp, 1.1).unwrap();
                assert_eq!(ws.tau(), tau_c.as_slice());
                worst = worst.max(e_tau).max(e_r);
                worst_cond = worst_cond.max(c1);
            }
        }
        println!("closed form vs direct solve: worst rel err {worst:.2e}, worst cond(L1) {worst_cond:.2e}");
    }

    /// Counts heap allocations made by the current thread (test binary only).
    struct CountingAlloc;
    std::thread_local! {
        pub(crate) static ALLOCS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }
    // SAFETY: forwards to the system allocator; the counter is a const-initialized thread-local Cell.
    unsafe impl std::alloc::GlobalAlloc for CountingAlloc {
        unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
            let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
            unsafe { std::alloc::System.alloc(l) }
        }
        unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
            unsafe { std::alloc::System.dealloc(p, l) }
        }
        unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, n: usize) -> *mut u8 {
            let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
            unsafe { std::alloc::System.realloc(p, l, n) }
        }
    }
    #[global_allocator]
    static GLOBAL: CountingAlloc = CountingAlloc;

    #[test]
    fn workspace_solve_does_not_allocate() {
        let mut rng = Rng::new(0x3C6E_F372_FE94_F82B);
        let plain = Problem::random(&mut rng, 10);
        let redundant = Problem::redundant(&mut rng, 10, 100.0, 10.0);
        for pr in [plain, redundant] {
            solve_without_allocating(&pr);
        }
    }

    /// The workspace's solves, after their first call, allocate nothing (with or without the posture term).
    fn solve_without_allocating(pr: &Problem) {
        let inp = pr.inputs();
        let mut ws = pr.workspace(10);
        // First calls: faer's per-thread matmul scratch (the LU's updates are matmuls too).
        ws.solve(&inp, 1.1).unwrap();
        let (gmin, smax) = ws.prepare(&inp).unwrap();
        // Strictly between gamma_min and sqrt(lambda_max P): gamma^2 I - P indefinite, L1 nonsingular.
        let g_mid = 0.5 * (gmin + smax);
        assert!(gmin < g_mid && g_mid < smax, "gamma_min {gmin}, sqrt(lmax P) {smax}");
        ws.solve_stationary(&inp, g_mid).unwrap();
        let before = ALLOCS.with(|c| c.get());
        for _ in 0..3 {
            ws.solve(&inp, 1.1).unwrap();
        }
        let after_solve = ALLOCS.with(|c| c.get());
        for _ in 0..3 {
            ws.prepare(&inp).unwrap();
            ws.solve_stationary(&inp, g_mid).unwrap();
            // Above the saddle bound too (same code path, different pivots).
            ws.solve_stationary(&inp, 1.1 * smax).unwrap();
        }
        let after = ALLOCS.with(|c| c.get());
        // The counter is live: one Vec is one allocation.
        let probe = std::hint::black_box(vec![0u8; 16]);
        assert_eq!(ALLOCS.with(|c| c.get()), after + 1);
        drop(probe);
        assert_eq!(after_solve - before, 0, "HinfWorkspace::solve allocated {} times", after_solve - before);
        assert_eq!(after - after_solve, 0, "prepare + solve_stationary allocated {} times", after - after_solve);
    }

    /// Normwise (max-norm) relative error of the stacked [r; tau] against [r_ref; tau_ref].
    fn stacked_rel_err(r: &[f64], tau: &[f64], r_ref: &[f64], tau_ref: &[f64]) -> f64 {
        let a: Vec<f64> = r.iter().chain(tau).copied().collect();
        let b: Vec<f64> = r_ref.iter().chain(tau_ref).copied().collect();
        rel_err(&a, &b)
    }

    /// Random problems for i = 3..=5 plus one with the (ill-conditioned) prototype weights at i = 10.
    fn stationary_problems(seed: u64) -> Vec<(usize, Problem)> {
        let mut rng = Rng::new(seed);
        let mut out = Vec::new();
        for i in 3..=5 {
            for _ in 0..4 {
                out.push((i, Problem::random(&mut rng, i)));
            }
        }
        let mut pr = Problem::random(&mut rng, 10);
        pr.w = WeightDesign::default().build(2, 0.01, 10).unwrap();
        pr.x_w1 = rng.vec(pr.w.w1.states());
        pr.x_w2 = rng.vec(pr.w.w2.states());
        out.push((10, pr));
        out
    }

    // Error bounds below: an LU solve with partial pivoting (and, as the two closed-form tests above
    // assert, the closed form) has normwise forward error <= c * size * eps * cond(L1) with c = 10 as
    // there; two such solutions differ by at most twice that. The bound is on the stacked [r; tau]
    // (the quantity it is a theorem about); the per-block errors are printed.

    #[test]
    fn stationary_equals_solve_at_above_saddle_bound() {
        let mut worst = (0.0f64, 0.0f64, 0.0f64); // (stacked err, tau err, r err)
        let mut worst_ratio = 0.0f64; // err / (size eps cond)
        for (i, pr) in stationary_problems(0xA076_1D64_78BD_642F) {
            let inp = pr.inputs();
            let mut ws = pr.workspace(i);
            let sc = ws.solve(&inp, 1.1).unwrap();
            assert!(sc.gamma * sc.gamma > sc.sqrt_lambda_max_p * sc.sqrt_lambda_max_p, "not above the saddle bound");
            let (tau_c, r_c) = (ws.tau().to_vec(), ws.r_wc().to_vec());
            ws.solve_stationary(&inp, sc.gamma).unwrap();
            let (p, b) = p_and_b(&inp);
            let l1 = assemble_l1(p.as_ref(), b.as_ref(), inp.hw2.q.as_ref(), sc.gamma);
            let c1 = cond(l1.as_ref());
            let unit = l1.nrows() as f64 * f64::EPSILON * c1;
            let e = stacked_rel_err(ws.r_wc(), ws.tau(), &r_c, &tau_c);
            let (e_tau, e_r) = (rel_err(ws.tau(), &tau_c), rel_err(ws.r_wc(), &r_c));
            println!(
                "above: i = {i}: cond(L1) {c1:.2e}, [r; tau] rel err {e:.2e} (tau {e_tau:.2e}, r {e_r:.2e}), bound {:.2e}",
                20.0 * unit
            );
            assert!(e < 20.0 * unit, "i = {i}: solve_stationary vs solve_at rel err {e:e}, cond(L1) {c1:e}");
            worst = (worst.0.max(e), worst.1.max(e_tau), worst.2.max(e_r));
            worst_ratio = worst_ratio.max(e / unit);
        }
        println!(
            "solve_stationary vs solve_at above the saddle bound: worst [r; tau] rel err {:.2e} (tau {:.2e}, r {:.2e}), \
             worst err / (size eps cond) {worst_ratio:.2e}",
            worst.0, worst.1, worst.2
        );
    }

    /// Problems on which the thesis rule gamma = 1.1 gamma_min lies below sqrt(lambda_max P):
    /// random ones (with random weights gamma_min / sqrt(lambda_max P) is mostly 0.94-0.99, so they
    /// are drawn until 6 qualify) and the prototype weights at i = 3, 5, 10 (ratio ~ 0.3).
    fn indefinite_problems(seed: u64) -> Vec<(usize, Problem)> {
        let mut rng = Rng::new(seed);
        let below = |pr: &Problem, i: usize| {
            let (gmin, smax) = pr.workspace(i).prepare(&pr.inputs()).unwrap();
            1.1 * gmin < smax * (1.0 - 1e-9)
        };
        let mut out = Vec::new();
        let mut draws = 0;
        while out.len() < 6 {
            let i = 3 + draws % 3;
            draws += 1;
            assert!(draws <= 2000, "only {} of {draws} random problems have 1.1 gamma_min < sqrt(lmax P)", out.len());
            let pr = Problem::random(&mut rng, i);
            if below(&pr, i) {
                out.push((i, pr));
            }
        }
        println!("indefinite regime: 6 of {draws} random problems");
        for i in [3, 5, 10] {
            let mut pr = Problem::random(&mut rng, i);
            pr.w = WeightDesign::default().build(2, 0.01, i).unwrap();
            pr.x_w1 = rng.vec(pr.w.w1.states());
            pr.x_w2 = rng.vec(pr.w.w2.states());
            assert!(below(&pr, i), "prototype weights, i = {i}: 1.1 gamma_min not below sqrt(lmax P)");
            out.push((i, pr));
        }
        out
    }

    #[test]
    fn stationary_equals_direct_solve_at_thesis_gamma() {
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        let mut worst_ratio = 0.0f64;
        let mut worst_cond = 0.0f64;
        for (i, pr) in indefinite_problems(0xE703_7ED1_A0B4_28DB) {
            let inp = pr.inputs();
            let mut ws = pr.workspace(i);
            let (gmin, smax) = ws.prepare(&inp).unwrap();
            let gamma = 1.1 * gmin;
            // The thesis rule (3.29), below sqrt(lambda_max P): gamma^2 I - P is indefinite and the
            // closed form refuses it, but (3.40)-(3.41) hold and L1 is nonsingular.
            assert!(gamma < smax * (1.0 - 1e-9));
            assert!(matches!(ws.solve_at(&inp, gamma), Err(SynthesisError::NotPositiveDefinite { .. })));
            let (p, b) = p_and_b(&inp);
            let mm = game(&inp).inertia(gamma);
            assert!(mm.disturbance_max > 0.0 && mm.schur_max < 0.0 && mm.a3_min > 0.0, "{mm:?}");
            ws.solve_stationary(&inp, gamma).unwrap();
            let (r_d, tau_d) = direct_solve(&inp, gamma);
            let l1 = assemble_l1(p.as_ref(), b.as_ref(), inp.hw2.q.as_ref(), gamma);
            let c1 = cond(l1.as_ref());
            let unit = l1.nrows() as f64 * f64::EPSILON * c1;
            let e = stacked_rel_err(ws.r_wc(), ws.tau(), &r_d, &tau_d);
            let (e_tau, e_r) = (rel_err(ws.tau(), &tau_d), rel_err(ws.r_wc(), &r_d));
            println!(
                "thesis gamma: i = {i}: gamma^2 / lmax P = {:.3}, cond(L1) {c1:.2e}, [r; tau] rel err {e:.2e} \
                 (tau {e_tau:.2e}, r {e_r:.2e}), bound {:.2e}",
                (gamma / smax).powi(2),
                20.0 * unit
            );
            assert!(e < 20.0 * unit, "i = {i}: solve_stationary vs direct_solve rel err {e:e}, cond(L1) {c1:e}");
            // Reuse gives the same numbers (no stale state from the failed solve_at or the previous call).
            let (tau_s, r_s) = (ws.tau().to_vec(), ws.r_wc().to_vec());
            ws.prepare(&inp).unwrap();
            ws.solve_stationary(&inp, gamma).unwrap();
            assert_eq!((ws.tau(), ws.r_wc()), (tau_s.as_slice(), r_s.as_slice()));
            worst = (worst.0.max(e), worst.1.max(e_tau), worst.2.max(e_r));
            worst_ratio = worst_ratio.max(e / unit);
            worst_cond = worst_cond.max(c1);
        }
        println!(
            "solve_stationary vs direct_solve at 1.1 gamma_min: worst [r; tau] rel err {:.2e} (tau {:.2e}, r {:.2e}), \
             worst err / (size eps cond) {worst_ratio:.2e}, worst cond(L1) {worst_cond:.2e}",
            worst.0, worst.1, worst.2
        );
    }

    #[test]
    fn the_block_diagonal_products_equal_the_dense_ones() {
        // M1 and M2 by their blocks N1, N2 against the dense block diagonals: gamma bounds,
        // torque and worst-case disturbance to rounding, on the 2R and the redundant 3R arm
        let mut rng = Rng::new(0x94D0_49BB_1331_11EB);
        for (pr, horizon) in [(Problem::random(&mut rng, 10), 10), (Problem::redundant(&mut rng, 6, 2.0, 0.5), 6)] {
            let dense = Problem { blocks: None, ..pr.clone() };
            let (mut a, mut b) = (pr.workspace(horizon), dense.workspace(horizon));
            let (ga, la) = a.prepare(&pr.inputs()).unwrap();
            let (gb, lb) = b.prepare(&dense.inputs()).unwrap();
            assert!((ga - gb).abs() <= 1e-12 * gb && (la - lb).abs() <= 1e-12 * lb, "{ga} {gb} {la} {lb}");
            a.solve_at(&pr.inputs(), 1.5 * ga).unwrap();
            b.solve_at(&dense.inputs(), 1.5 * ga).unwrap();
            assert!(rel_err(a.tau(), b.tau()) <= 1e-11, "tau {:e}", rel_err(a.tau(), b.tau()));
            assert!(rel_err(a.r_wc(), b.r_wc()) <= 1e-11, "r {:e}", rel_err(a.r_wc(), b.r_wc()));
        }
    }

    #[test]
    fn without_gamma_min_the_torque_is_the_same() {
        // set_gamma_min_wanted(false): gamma_min 0, the same sqrt(lambda_max P) and, at the saddle
        // rule's gamma, the same hinf and h2 torques to the bit (A3 formed by solve_h2 itself)
        let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
        for (pr, horizon) in [(Problem::random(&mut rng, 10), 10), (Problem::redundant(&mut rng, 6, 2.0, 0.5), 6)] {
            let (mut full, mut lean) = (pr.workspace(horizon), pr.workspace(horizon));
            lean.set_gamma_min_wanted(false);
            let (gamma_min, s_full) = full.prepare(&pr.inputs()).unwrap();
            let (zero, s_lean) = lean.prepare(&pr.inputs()).unwrap();
            assert!(gamma_min > 0.0 && gamma_min <= s_full);
            assert_eq!((zero, s_lean.to_bits()), (0.0, s_full.to_bits()));
            let gamma = 1.1 * gamma_min.max(s_full);
            full.solve_at(&pr.inputs(), gamma).unwrap();
            lean.solve_at(&pr.inputs(), 1.1 * zero.max(s_lean)).unwrap();
            assert_eq!(full.tau(), lean.tau());
            assert_eq!(full.r_wc(), lean.r_wc());
            full.solve_h2(&pr.inputs()).unwrap();
            lean.solve_h2(&pr.inputs()).unwrap();
            assert_eq!(full.tau(), lean.tau());
        }
    }

    #[test]
    fn warm_started_bounds_equal_the_fixed_start_ones() {
        // a sample, then the next one a little way along (the same problem with M2's blocks, the
        // arm's N2, moved by 1e-4): the warm-started bounds equal the fixed-start ones to the
        // Lanczos tolerance, as does the torque at the gamma they give, against the dense
        // eigenvalue decomposition too
        let mut rng = Rng::new(0x6A09_E667_F3BC_C908);
        let pr = Problem::random(&mut rng, 10);
        let mut moved = pr.clone();
        let (_, n2) = moved.blocks.as_mut().unwrap();
        *n2 = &*n2 + rng.mat(n2.nrows(), n2.ncols()) * 1e-4;
        fill_block_diag(n2.as_ref(), 10, moved.m2.as_mut());
        let (mut fixed, mut warm) = (pr.workspace(10), pr.workspace(10));
        warm.set_warm_start(true);
        warm.prepare(&pr.inputs()).unwrap();
        let (g0, s0) = fixed.prepare(&moved.inputs()).unwrap();
        let (g1, s1) = warm.prepare(&moved.inputs()).unwrap();
        assert!((g1 - g0).abs() <= 1e-13 * g0 && (s1 - s0).abs() <= 1e-13 * s0, "{g1} {g0} {s1} {s0}");
        let (p, _) = p_and_b(&moved.inputs());
        let dense = sym_eigs(p.as_ref()).last().unwrap().sqrt();
        assert!((s1 - dense).abs() <= 1e-12 * dense, "{s1} against the dense {dense}");
        fixed.solve_at(&moved.inputs(), 1.1 * s0).unwrap();
        warm.solve_at(&moved.inputs(), 1.1 * s1).unwrap();
        assert!(rel_err(warm.tau(), fixed.tau()) <= 1e-11, "tau {:e}", rel_err(warm.tau(), fixed.tau()));
        // the starts now hold this sample's unit Ritz vectors
        let starts = warm.starts().unwrap();
        for v in [&starts.gamma_min, &starts.lambda_max_p] {
            assert!((v.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() <= 1e-12);
        }
    }

    #[test]
    fn stationary_reports_singular_l1() {
        // M2 = 0: P = 0, gamma_min = 0 and L1 = diag(-gamma^2 I, Q2), exactly singular at gamma = 0.
        let mut rng = Rng::new(0xBF58_476D_1CE4_E5B9);
        let mut pr = Problem::random(&mut rng, 3);
        pr.m2.fill(0.0);
        pr.blocks = None;
        let inp = pr.inputs();
        let mut ws = pr.workspace(3);
        let (gmin, _) = ws.prepare(&inp).unwrap();
        assert_eq!(gmin, 0.0);
        ws.solve_stationary(&inp, 1.0).unwrap(); // nonsingular: r = 0 (P = 0), tau = -Q2^-1 H2^T Gamma2 x_w2
        assert!(ws.r_wc().iter().all(|x| *x == 0.0));
        let (tau_ok, r_ok) = (ws.tau().to_vec(), ws.r_wc().to_vec());
        for gamma in [0.0, f64::NAN, f64::INFINITY] {
            let err = ws.solve_stationary(&inp, gamma).unwrap_err();
            assert!(matches!(err, SynthesisError::Singular { .. }), "gamma = {gamma}: {err:?}");
            let msg = err.to_string();
            assert!(msg.contains("L1") && msg.contains("singular"), "{msg}");
            // A failed call leaves the previous solution in place.
            assert_eq!((ws.tau(), ws.r_wc()), (tau_ok.as_slice(), r_ok.as_slice()));
        }
        println!("{}", ws.solve_stationary(&inp, 0.0).unwrap_err());
    }

    #[test]
    fn saddle_inertia_around_gamma_min() {
        let mut rng = Rng::new(0xD1B5_4A32_D192_ED03);
        for i in 3..=5 {
            for _ in 0..3 {
                let pr = Problem::random(&mut rng, i);
                let inp = pr.inputs();
                let mut ws = pr.workspace(i);
                let (gmin, smax) = ws.prepare(&inp).unwrap();
                // gamma_min^2 = lambda_max(P - P B A3^-1 B^T P) <= lambda_max(P): 1e-12 covers rounding of both SVDs.
                assert!(gmin <= smax * (1.0 + 1e-12), "gamma_min {gmin} > sqrt(lambda_max P) {smax}");
                let g2 = gmin * gmin;
                // At gamma = (1 +- 0.01) gamma_min the largest eigenvalue of the Schur complement is exactly
                // gamma_min^2 - gamma^2 = -0.0201 / +0.0199 gamma_min^2; eigenvalue rounding
                // (~ eps ||P|| cond(A3)) is far below the 0.01 gamma_min^2 margin asserted.
                let above = game(&inp).inertia(1.01 * gmin);
                assert!(above.schur_max < -0.01 * g2, "(3.40) fails above gamma_min: {above:?}");
                assert!(above.a3_min > 0.0, "(3.41) fails: {above:?}");
                assert!(((above.schur_max / g2) + 0.0201).abs() < 1e-6, "Schur max {above:?}");
                let below = game(&inp).inertia(0.99 * gmin);
                assert!(below.schur_max > 0.01 * g2, "(3.40) holds below gamma_min: {below:?}");
                // gamma^2 > lambda_max(P): the disturbance block alone is concave and the torque
                // Hessian after eliminating r is positive definite (true min-max saddle).
                let gamma = 1.1 * gmin.max(smax);
                let mm = game(&inp).inertia(gamma);
                assert!(mm.disturbance_max < 0.0 && mm.schur_max < 0.0 && mm.a3_min > 0.0, "{mm:?}");
                assert!(mm.torque_min > 0.0, "{mm:?}");
                // Just above gamma_min but below sqrt(lambda_max P): only the max-min point, so the
                // workspace refuses it (gamma^2 I - P not positive definite).
                if 1.01 * gmin < smax * (1.0 - 1e-9) {
                    assert!(above.disturbance_max > 0.0);
                    assert!(matches!(ws.solve_at(&inp, 1.01 * gmin), Err(SynthesisError::NotPositiveDefinite { .. })));
                }
                println!(
                    "i = {i}: gamma_min = {gmin:.4e}, sqrt(lmax P) = {smax:.4e}, schur@1.01 = {:.3e} gmin^2, \
                     schur@0.99 = {:.3e} gmin^2, torque Hessian min eig @1.01 gmin = {:.3e}",
                    above.schur_max / g2,
                    below.schur_max / g2,
                    above.torque_min
                );
            }
        }
    }

    #[test]
    fn gamma_min_schur_form_equals_3_29() {
        let mut rng = Rng::new(0x0123_4567_89AB_CDEF);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            for _ in 0..4 {
                let pr = Problem::random(&mut rng, i);
                let inp = pr.inputs();
                let mut ws = pr.workspace(i);
                let (gmin, smax) = ws.prepare(&inp).unwrap();
                let (p, b) = p_and_b(&inp);
                let cp = cond(p.as_ref());
                // (3.29) inverts P: its rounding error is ~ cond(P) eps; with cond(P) < 1e6 (asserted)
                // that is < 1e-9, so 1e-8 relative is a safe bound that still catches a wrong formula.
                assert!(cp < 1e6, "cond(P) = {cp:e}");
                let lit = gamma_min_literal(p.as_ref(), b.as_ref(), inp.hw2.q.as_ref());
                let e = (gmin - lit).abs() / lit;
                assert!(e < 1e-8, "gamma_min Schur form {gmin} vs (3.29) {lit}: rel {e:e}");
                // sqrt(lambda_max P) of the workspace against the dense eigenvalues of P.
                let lmax = *sym_eigs(p.as_ref()).last().unwrap();
                assert!((smax * smax - lmax).abs() / lmax < 1e-10, "{smax} vs {lmax}");
                worst = worst.max(e);
            }
        }
        println!("gamma_min Schur form vs (3.29): worst rel diff {worst:.2e}");
    }

    #[test]
    fn gamma_min_equals_the_product_form() {
        // prepare's Schur form lambda_max(P - P B A3^-1 B^T P), applied by Lanczos, against
        // - the Schur complement formed densely (LU) and its dense eigenvalues: 1e-12;
        // - the product form sigma_max(chol(I + K K^T)^-1 R), K = R B L2^-T, Q2 = L2 L2^T, by an
        //   SVD, to 10 cond(P) eps (at least 1e-12): on the defaults (cond(P) ~ 1e8 to 1e9, their 1e4
        //   position gain) the product form loses that much (in 60-digit arithmetic, on case 1:
        //   the Schur form is off by 2.6e-14, the product form by 2.6e-9).
        let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
        let (mut worst_dense, mut worst_product) = (0.0f64, [0.0f64; 2]);
        for case in 0..12 {
            let i = 3 + case % 8;
            let mut pr = Problem::random(&mut rng, i);
            let defaults = case % 2 == 1;
            if defaults {
                pr.w = WeightDesign::default().build(2, 0.01, i).unwrap();
                pr.x_w1 = rng.vec(pr.w.w1.states());
                pr.x_w2 = rng.vec(pr.w.w2.states());
            }
            let inp = pr.inputs();
            let (gmin, _) = pr.workspace(i).prepare(&inp).unwrap();
            let (p, b) = p_and_b(&inp);
            let a3 = b.transpose() * &p * &b + inp.hw2.q.as_ref();
            let pb = &p * &b;
            let schur = &p - &pb * a3.partial_piv_lu().solve(pb.transpose().to_owned());
            let dense = sym_eigs(schur.as_ref()).last().unwrap().sqrt();
            let e = (gmin - dense).abs() / dense;
            assert!(e < 1e-12, "case {case}: {gmin} vs the dense Schur complement {dense}: {e:e}");
            worst_dense = worst_dense.max(e);
            let r = inp.hw1.h.as_ref() * inp.m2;
            let l2 = inp.hw2.q.llt(faer::Side::Lower).unwrap().L().to_owned();
            let kt = l2.partial_piv_lu().solve((&r * &b).transpose().to_owned());
            let gx = Mat::<f64>::identity(r.nrows(), r.nrows()) + kt.transpose() * &kt;
            let lx = gx.llt(faer::Side::Lower).unwrap().L().to_owned();
            let product = lx.partial_piv_lu().solve(&r).singular_values().unwrap()[0];
            let e = (gmin - product).abs() / product;
            let bound = (10.0 * cond(p.as_ref()) * f64::EPSILON).max(1e-12);
            assert!(e < bound, "case {case}: {gmin} vs the product form {product}: {e:e} (bound {bound:e})");
            worst_product[defaults as usize] = worst_product[defaults as usize].max(e);
        }
        println!(
            "gamma_min: worst rel diff {worst_dense:.2e} to the dense Schur complement, {:.2e} / {:.2e} to the product form (random / default weights)",
            worst_product[0], worst_product[1]
        );
    }
}
