//! Hybrid force/position H-infinity law of Theorem 4.1 (gamma_f-level, the contact force as a
//! second worst-case disturbance), in the working formulation (docs/design.md, "Control"; same
//! conventions as [`super::hinf`]): dense, allocating reference functions, and [`HybridWorkspace`],
//! their allocation-free form for the sample loop.
//!
//! # The game (one horizon, sample k)
//!
//! Players: the torque tau (ni, minimizer); two maximizers, the disturbance r on the reference
//! (3li, as in Theorem 3.1) and the operational force f (li) (4.7)-(4.9). The force reaches the
//! joints through M3 = blockdiag(J^T, ..., J^T) (4.4), and only through the torque weight (4.10):
//! W2 sees the joint torque tau + M3 f. With the known reference column v = r_known - tile(c) of
//! hinf.rs and a known force over the horizon f_m (the working formulation's analogue of v; zero
//! gives the thesis law), (4.11)-(4.12) become
//!
//! ```text
//! z1 = H1 M2 (r + v - M1 (Lw w_p + Ltau tau)) + Gamma1 x_w1
//! z2 = H2 (tau + M3 (f + f_m)) + Gamma2 x_w2
//! J  = |z1|^2 + |z2|^2 - gamma^2 (|r|^2 + |f|^2),   min over tau, max over (r, f).
//! ```
//!
//! With x = [r; f; tau; w_p; x_w1; x_w2; v; f_m] this is z = E x ((4.14) plus the columns of v
//! and f_m, [`hybrid_game`]). With P = M2^T Q1 M2, B = M1 Ltau the stationarity conditions
//! (half gradient in [r; f; tau], (4.19)) are `L1f [r; f; tau] = -L2f [w_p; x_w1; x_w2; v; f_m]`:
//!
//! ```text
//! L1f = [ P - g^2 I    0                   -P B
//!         0            M3^T Q2 M3 - g^2 I  M3^T Q2
//!         -B^T P       Q2 M3               B^T P B + Q2 ]                       (4.17)
//! L2f = [ -P M1 Lw      M2^T H1^T Gamma1    0                  P       0
//!         0             0                   M3^T H2^T Gamma2   0       M3^T Q2 M3
//!         B^T P M1 Lw   -B^T M2^T H1^T G1   H2^T Gamma2        -B^T P  Q2 M3 ]  (4.18)
//! ```
//!
//! L2f is (4.18) plus the columns of v and f_m. Both are taken from `E^T E` in
//! [`hybrid_direct_solve`] and checked against these block formulas in the tests. The torque is
//! the last block of `-L1f^-1 L2f [known]` (4.25)-(4.26); the first n entries are applied.
//!
//! # Closed form (4.2) / (4.34), extended with the known columns
//!
//! Eliminating r and f (their blocks are decoupled, Lemma 4.2 (4.6)):
//!
//! ```text
//! Q~1  = (P^-1 - g^-2 I)^-1              = g^2 (g^2 I - P)^-1 P                     (4.29)
//! Q~2f = (Q2^-1 - g^-2 M3 M3^T)^-1       = Q2 + Q2 M3 D^-1 M3^T Q2,  D = g^2 I - M3^T Q2 M3   (4.30)
//! I + g^-2 Q~2f M3 M3^T                  = I + Q2 M3 D^-1 M3^T                      (4.32)
//! tau = -(B^T Q~1 B + Q~2f)^-1 [ B^T Q~1 M1 Lw w_p - B^T (g^-2 Q~1 + I) M2^T H1^T Gamma1 x_w1
//!        + (I + g^-2 Q~2f M3 M3^T) H2^T Gamma2 x_w2 - B^T Q~1 v + Q~2f M3 f_m ]      (4.2)
//! r   = (g^2 I - P)^-1 (M2^T H1^T Gamma1 x_w1 - P (M1 Lw w_p - v) - P B tau)
//! f   = D^-1 M3^T (Q2 (tau + M3 f_m) + H2^T Gamma2 x_w2)
//! ```
//!
//! The right-hand forms need neither P^-1 nor Q2^-1; they need the Cholesky factors of
//! g^2 I - P and D, which exist iff the disturbance block is concave (the min-max saddle).
//! With v = 0 and f_m = 0 this is (4.2) term by term (tested against the literal (4.2)).
//!
//! # gamma_min_f (4.3)
//!
//! With R = H1 M2, G_d = [R, 0; 0, H2 M3] (disturbances to z) and G_t = [-R B; H2] (torque to
//! z), G_t^T G_t = B^T P B + Q2 and eliminating tau leaves the disturbance block
//! `G_d^T (I - Pi_t) G_d - g^2 I`, Pi_t the orthogonal projector onto range(G_t). (4.21) together
//! with the f-block condition it presupposes says this is negative definite, i.e.
//! `gamma_f > gamma_min_f = sigma_max((I - Pi_t) G_d)`, computed from a thin QR of G_t
//! ([`hybrid_gammas`]): no P^-1, no Q2^-1. It equals (4.3) where P is invertible (tested), and it
//! equals gamma_min_Delta (3.94) of the robust law with W3 = 0 and H4 = Ltau M3 (tested): the
//! substitution tau' = tau + M3 f turns the hybrid game into the robust one with s = f.
//! The min-max bound is `sigma_max(G_d) = max(sqrt(lambda_max P), sigma_max(H2 M3))`, and
//! [`hybrid_gamma`] takes `gamma_factor * max(gamma_min_f, sigma_max(G_d))`.
//!
//! # Scaling (Theorem 4.3, Corollary 4.1)
//!
//! Scaling the force by alpha (Figure 4.2: alpha is not part of the plant) makes z2 =
//! H2 (tau + alpha M3 f) + .. with the penalty alpha^2 gamma^2 |f|^2 (4.53)-(4.54): with
//! f' = alpha f it is the same game, so gamma_min_f, tau and r_wc do not change and f_wc scales
//! by 1/alpha (tested). What changes is the measured force fed to the law: the W2 state is driven
//! by tau + alpha J^T f_k ([`w2_input`]), and, in the working formulation, the known force
//! column becomes alpha f_m (the torque depends on alpha through it; tested). The same holds for
//! the reference (Corollary 4.1): the r-player part is invariant, the W1 state is driven by
//! N2 (alpha r_k - N1 y_k - c) and the known column becomes v = alpha r_known - tile(c).
//! Without the alpha^2 of (4.53) (penalty gamma^2 |f|^2 on the unscaled force) gamma_min_f does
//! change (it is then gamma_min_f of alpha M3; tested): the claim rests on that alpha^2.
//!
//! # Departures from the text (and why)
//!
//! - Theorem 4.1 lists the force among the measurements, but (4.2) has no f term: the measured
//!   force reaches the thesis law only through the state of W2, driven by tau + M3 f (4.10)
//!   (docs/thesis-errata.md, chapter 4). The known force column f_m is the working formulation's
//!   addition (as v is for the reference); f_m = 0 is the thesis law.
//! - (4.8) "z_{z1}^T z_{w1}" is z_{w1}^T z_{w1}; (4.12) "T^T r" is r^T r; (4.13) "max_{tau, f}"
//!   is max_{r, f}; the objective after (4.12) writes L(gamma_f) for L_f(gamma_f); (4.22) "C = gamma_f^2 - M3^T Q2 M3"
//!   lacks the identity (C = gamma_f^2 I - M3^T Q2 M3, as (4.23) uses it).
//! - (4.21) is only the r-block condition (3.80) after eliminating f and tau; it presupposes the
//!   f-block condition (the analogue of (3.79)). The safe form above is both at once; (4.3) gives
//!   the same number on every problem tested, as it must since it is (3.94) with Q4 = H4 H4^T.
//! - Proposition 4.1's proof sets "Q3 = I and Q4 = Ltau M3 M3^T Ltau^T in (3.73)": Q3 = 0 is
//!   meant (with Q3 = I, (3.73) adds I to Q2), and (3.73) needs the inverse on M2^T Q1 M2 that
//!   (3.94) has (see robust.rs). With those, (4.3) is (3.94) with H4 = Ltau M3 and Theorem 3.4's
//!   conclusion carries over; here it follows directly: (I - Pi_t) [R; 0] is a column block of
//!   (I - Pi_t) G_d, so gamma_min_f >= gamma_min, strict generically (tested).
//! - (3.40)-(3.41) and (4.21) give the max-min point only (docs/thesis-errata.md, (3.40)): the
//!   min-max saddle also needs diag(P, M3^T Q2 M3) - gamma^2 I < 0; [`hybrid_closed_form`] refuses a
//!   gamma below that bound, [`hybrid_direct_solve`] returns the stationary point at any gamma
//!   where L1f is invertible (e.g. the thesis rule gamma_f = factor gamma_min_f).
//! - (4.52), (4.68), (4.74), (4.76) write the update of x_w1 with A_w1, B_w1 and "alpha f + tau":
//!   the state of the torque weight W2 is meant (its input is the joint torque), and the force
//!   reaches the joints as alpha J^T f (sizes: f has l entries, tau n). (4.71) scales the
//!   reference in the update of the error weight W1 although it writes x_w2.
//! - (4.1) is taken component by component: f = f_e - f_d where f_e > f_d, else 0 ([`force_disturbance`]).
//! - The thesis calls L1f the Hessian (4.20); the Hessian of J is 2 L1f (same inertia).
//! - Not in the thesis: the force does not enter the predicted output (the subspace predictor
//!   (2.13) has no force input; the thesis identifies none). A contact force during
//!   identification therefore shows up as unexplained output; that is left as it is.
//!
//! # Per sample
//!
//! [`HybridWorkspace`] is the allocation-free form of [`hybrid_gammas`] + [`hybrid_closed_form`]
//! (same formulas, tested equal to 1e-12 relative on well-conditioned problems) and [`fill_m3`] that
//! of [`m3_from_jacobian`]; [`super::problem::ProblemWorkspace`] runs the law through them. The
//! functions above it allocate and are the references for the tests.

use super::lanczos::LargestEigen;
use super::{add_identity, chol_solve_ws, chol_ws, col, identity, sigma_max, sym_eigs, to_vec};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor as llt;
use faer::linalg::householder;
use faer::linalg::matmul::matmul;
use faer::linalg::qr::no_pivoting::factor as qr;
use faer::prelude::*;
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par, Side};

use super::game::{Game, Law, Layout, Role};
use super::hinf::HinfInputs;
use super::SynthesisError;
use crate::kinematics::fill_block_diag;

/// Everything the hybrid law needs at one sample: the H-infinity inputs plus M3 and the known force.
#[derive(Clone, Copy, Debug)]
pub struct HybridInputs<'a> {
    /// M1, M2, Lw, Ltau, W1, W2, w_p, x_w1, x_w2 (x_w2 driven by tau + alpha J^T f), v as for Theorem 3.1.
    pub base: HinfInputs<'a>,
    /// M3 = blockdiag(J^T) (4.4), ni x li ([`m3_from_jacobian`]).
    pub m3: MatRef<'a, f64>,
    /// Known force over the horizon f_m (li); zeros for (4.2) as written.
    pub f_known: &'a [f64],
}

/// The saddle point: worst-case reference disturbance, worst-case force, optimal torque.
#[derive(Clone, Debug, PartialEq)]
pub struct HybridSolution {
    /// r_wc (3li).
    pub r: Vec<f64>,
    /// f_wc (li).
    pub f: Vec<f64>,
    /// tau_opt_f over the horizon (ni); the first n are applied.
    pub tau: Vec<f64>,
}

/// The gamma bounds of the hybrid game.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridGammas {
    /// gamma_min_f (4.3), safe form: sigma_max((I - Pi_t) G_d).
    pub gamma_min_f: f64,
    /// sqrt(lambda_max P) = sigma_max(H1 M2).
    pub sqrt_lambda_max_p: f64,
    /// sqrt(lambda_max(M3^T Q2 M3)) = sigma_max(H2 M3).
    pub sigma_max_h2m3: f64,
}

impl HybridGammas {
    /// The min-max bound sigma_max(G_d) = max(sqrt(lambda_max P), sigma_max(H2 M3)).
    pub fn min_max_bound(&self) -> f64 {
        self.sqrt_lambda_max_p.max(self.sigma_max_h2m3)
    }
}

/// gamma = gamma_factor * max(gamma_min_f, min-max bound): a true min-max saddle.
pub fn hybrid_gamma(g: &HybridGammas, gamma_factor: f64) -> f64 {
    gamma_factor * g.gamma_min_f.max(g.min_max_bound())
}

impl HybridInputs<'_> {
    /// Check every size (without allocating); returns (3li, ni, li).
    pub fn check(&self) -> (usize, usize, usize) {
        let (nr, nt) = self.base.check();
        let nf = self.m3.ncols();
        assert_eq!(self.m3.nrows(), nt, "M3 size (rows: ni)");
        assert_eq!(3 * nf, nr, "M3 size (columns: li)");
        assert_eq!(self.f_known.len(), nf, "f_known length");
        (nr, nt, nf)
    }
}

/// The blocks of x = [r; f; tau; w_p; x_w1; x_w2; v; f_m], every size checked.
pub fn hybrid_layout(inp: &HybridInputs<'_>) -> Layout {
    assert!(inp.base.posture.is_none(), "no posture term in this law's game");
    let (_, _, nf) = inp.check();
    let mut blocks = inp.base.blocks(true);
    blocks.insert(1, ("f", Role::Maximizer, nf));
    blocks.push(("f_m", Role::Known, nf));
    Layout::new(&blocks)
}

/// The game of Theorem 4.1: z = [z1; z2] = E x ((4.14) plus the v and f_m columns), the force
/// entering the torque weight as H2 M3 (f + f_m).
pub fn hybrid_game(inp: &HybridInputs<'_>) -> Game {
    let b = &inp.base;
    let n1 = b.hw1.h.nrows();
    let mut g = Game::new(n1 + b.hw2.h.nrows(), hybrid_layout(inp));
    b.put_tracking_and_torque(&mut g);
    let h2m3 = b.hw2.h.as_ref() * inp.m3;
    g.put(n1, "f", h2m3.as_ref());
    g.put(n1, "f_m", h2m3.as_ref());
    g.know("f_m", inp.f_known);
    g
}

/// Direct solve of the saddle system from the cost: `[r; f; tau] = -L1f^-1 L2f [known]` (4.25), dense LU.
///
/// Any gamma with L1f invertible: above the min-max bound the min-max saddle, between
/// gamma_min_f and that bound the max-min point of (4.21) (the thesis rule). Fails with
/// [`SynthesisError::Singular`] when the solution is not finite.
pub fn hybrid_direct_solve(inp: &HybridInputs<'_>, gamma: f64) -> Result<HybridSolution, SynthesisError> {
    let g = hybrid_game(inp);
    let x = g.direct_solve(gamma, "hybrid stationarity matrix L1f (4.17)")?;
    Ok(HybridSolution { r: g.part(&x, "r").to_vec(), f: g.part(&x, "f").to_vec(), tau: g.part(&x, "tau").to_vec() })
}

/// Theorem 4.1 on the shared game.
pub struct Hybrid;

impl Law for Hybrid {
    const NAME: &'static str = "hybrid";
    type Inputs<'a> = HybridInputs<'a>;
    fn game(inp: &HybridInputs<'_>) -> Game {
        hybrid_game(inp)
    }
    fn gamma(inp: &HybridInputs<'_>, gamma_factor: f64) -> Result<f64, SynthesisError> {
        Ok(hybrid_gamma(&hybrid_gammas(inp)?, gamma_factor))
    }
    fn closed_form(inp: &HybridInputs<'_>, gamma: f64) -> Result<Vec<f64>, SynthesisError> {
        let s = hybrid_closed_form(inp, gamma)?;
        Ok(s.r.into_iter().chain(s.f).chain(s.tau).collect())
    }
}

/// L1f (4.17) from its block formula.
pub fn assemble_l1_f(p: MatRef<'_, f64>, b: MatRef<'_, f64>, m3: MatRef<'_, f64>, q2: MatRef<'_, f64>, gamma: f64) -> Mat<f64> {
    let (nr, nf, nt) = (p.nrows(), m3.ncols(), b.ncols());
    let g2 = gamma * gamma;
    let pb = p * b;
    let q2m3 = q2 * m3;
    let mut l1 = Mat::zeros(nr + nf + nt, nr + nf + nt);
    let mut put = |r0: usize, c0: usize, m: Mat<f64>| {
        let (nrow, ncol) = m.shape();
        l1.as_mut().submatrix_mut(r0, c0, nrow, ncol).copy_from(&m);
    };
    put(0, 0, p - g2 * identity(nr));
    put(0, nr + nf, -&pb);
    put(nr, nr, m3.transpose() * &q2m3 - g2 * identity(nf));
    put(nr, nr + nf, q2m3.transpose().to_owned());
    put(nr + nf, 0, -pb.transpose());
    put(nr + nf, nr, q2m3.clone());
    put(nr + nf, nr + nf, b.transpose() * &pb + q2);
    l1
}

/// L2f (4.18) with the columns of v and f_m: columns [w_p | x_w1 | x_w2 | v | f_m].
pub fn assemble_l2_f(inp: &HybridInputs<'_>, p: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let lay = hybrid_layout(inp);
    let bi = &inp.base;
    let (nr, nf, nt, nwp) = (lay.len("r"), lay.len("f"), lay.len("tau"), lay.len("w_p"));
    let [nw1, nw2] = [lay.len("x_w1"), lay.len("x_w2")];
    let pm1lw = p * (bi.m1 * bi.lw);
    let g1 = bi.m2.transpose() * bi.hw1.h_t_gamma.as_ref();
    let q2m3 = bi.hw2.q.as_ref() * inp.m3;
    let cols = [0, nwp, nwp + nw1, nwp + nw1 + nw2, nwp + nw1 + nw2 + nr];
    let mut l2 = Mat::zeros(nr + nf + nt, lay.known());
    let mut put = |r0: usize, c: usize, m: Mat<f64>| {
        let (nrow, ncol) = m.shape();
        l2.as_mut().submatrix_mut(r0, cols[c], nrow, ncol).copy_from(&m);
    };
    // r rows
    put(0, 0, -&pm1lw);
    put(0, 1, g1.clone());
    put(0, 3, p.to_owned());
    // f rows
    put(nr, 2, inp.m3.transpose() * bi.hw2.h_t_gamma.as_ref());
    put(nr, 4, inp.m3.transpose() * &q2m3);
    // tau rows
    put(nr + nf, 0, b.transpose() * &pm1lw);
    put(nr + nf, 1, -(b.transpose() * &g1));
    put(nr + nf, 2, bi.hw2.h_t_gamma.to_owned());
    put(nr + nf, 3, -(b.transpose() * p));
    put(nr + nf, 4, q2m3);
    l2
}

/// The closed form (4.2) with the known terms of v and f_m at a given gamma (module doc).
///
/// Fails unless gamma^2 I - P > 0 and gamma^2 I - M3^T Q2 M3 > 0 (min-max saddle), and
/// B^T Q~1 B + Q~2f > 0.
pub fn hybrid_closed_form(inp: &HybridInputs<'_>, gamma: f64) -> Result<HybridSolution, SynthesisError> {
    let lay = hybrid_layout(inp);
    let bi = &inp.base;
    let (nr, nf, nt) = (lay.len("r"), lay.len("f"), lay.len("tau"));
    let g2 = gamma * gamma;
    let q2 = bi.hw2.q.as_ref();
    let m3 = inp.m3;
    let p = bi.m2.transpose() * bi.hw1.q.as_ref() * bi.m2;
    let b = bi.m1 * bi.ltau;
    // Q~1 = g^2 (g^2 I - P)^-1 P (4.29); X = g^-2 Q~1.
    let am =
        (g2 * identity(nr) - &p).llt(Side::Lower).map_err(|_| SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - P" })?;
    let x = am.solve(&p);
    let qt1 = g2 * &x;
    // D = g^2 I - M3^T Q2 M3; Q~2f = Q2 + Q2 M3 D^-1 M3^T Q2 (4.30); F2 = I + Q2 M3 D^-1 M3^T (4.32).
    let m3tq2 = m3.transpose() * q2; // nf x nt
    let d = (g2 * identity(nf) - &m3tq2 * m3)
        .llt(Side::Lower)
        .map_err(|_| SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - M3^T Q2 M3" })?;
    let dinv_m3tq2 = d.solve(&m3tq2);
    let qt2f = q2 + m3tq2.transpose() * &dinv_m3tq2;
    let f2 = identity(nt) + m3tq2.transpose() * d.solve(m3.transpose());
    let sg = (b.transpose() * &qt1 * &b + &qt2f)
        .llt(Side::Lower)
        .map_err(|_| SynthesisError::NotPositiveDefinite { stage: "B^T Q~1 B + Q~2f" })?;
    // Known vectors: t1 = M1 Lw w_p - v, gxv = M2^T H1^T Gamma1 x_w1, h2g2x = H2^T Gamma2 x_w2.
    let t1 = bi.m1 * (bi.lw * col(bi.w_p)) - col(bi.v);
    let gxv = bi.m2.transpose() * (bi.hw1.h_t_gamma.as_ref() * col(bi.x_w1));
    let h2g2x = bi.hw2.h_t_gamma.as_ref() * col(bi.x_w2);
    let m3fm = m3 * col(inp.f_known);
    // u = Q~1 t1 - (I + g^-2 Q~1) gxv (3.63).
    let u = &qt1 * &t1 - &x * &gxv - &gxv;
    let tau = -sg.solve(b.transpose() * &u + &f2 * &h2g2x + &qt2f * &m3fm);
    let r = am.solve(&gxv - &p * &t1 - &p * (&b * &tau));
    let f = d.solve(m3.transpose() * (q2 * (&tau + &m3fm) + &h2g2x));
    debug_assert_eq!((r.nrows(), f.nrows(), tau.nrows()), (nr, nf, nt));
    Ok(HybridSolution { r: to_vec(r.as_ref()), f: to_vec(f.as_ref()), tau: to_vec(tau.as_ref()) })
}

/// gamma_min_f (4.3) without P^-1 or Q2^-1, and the two parts of the min-max bound.
pub fn hybrid_gammas(inp: &HybridInputs<'_>) -> Result<HybridGammas, SynthesisError> {
    let lay = hybrid_layout(inp);
    let bi = &inp.base;
    let (nr, nf, nt) = (lay.len("r"), lay.len("f"), lay.len("tau"));
    let (n1, n2) = (bi.hw1.h.nrows(), bi.hw2.h.nrows());
    let r1 = bi.hw1.h.as_ref() * bi.m2; // R = H1 M2
    let h2m3 = bi.hw2.h.as_ref() * inp.m3;
    let mut gd = Mat::zeros(n1 + n2, nr + nf);
    gd.as_mut().submatrix_mut(0, 0, n1, nr).copy_from(&r1);
    gd.as_mut().submatrix_mut(n1, nr, n2, nf).copy_from(&h2m3);
    let mut gt = Mat::zeros(n1 + n2, nt);
    gt.as_mut().submatrix_mut(0, 0, n1, nt).copy_from(-(&r1 * (bi.m1 * bi.ltau)));
    gt.as_mut().submatrix_mut(n1, 0, n2, nt).copy_from(bi.hw2.h.as_ref());
    // (I - Pi_t) G_d with Pi_t = U U^T, U the thin Q of G_t (full column rank: G_t^T G_t = A3 > 0).
    let u = gt.qr().compute_thin_Q();
    let proj = &gd - &u * (u.transpose() * &gd);
    Ok(HybridGammas {
        gamma_min_f: sigma_max(proj.as_ref(), "(I - Pi_t) [H1 M2, 0; 0, H2 M3]")?,
        sqrt_lambda_max_p: sigma_max(r1.as_ref(), "H1 M2")?,
        sigma_max_h2m3: sigma_max(h2m3.as_ref(), "H2 M3")?,
    })
}

/// (4.3) literally: sqrt(lambda_max[(I + B M3 M3^T B^T) (P^-1 + B Q2^-1 B^T)^-1]); needs P invertible.
///
/// Evaluated as lambda_max(C^T X C) with I + B M3 M3^T B^T = C C^T (same eigenvalues, symmetric).
pub fn gamma_min_f_literal(p: MatRef<'_, f64>, b: MatRef<'_, f64>, m3: MatRef<'_, f64>, q2: MatRef<'_, f64>) -> f64 {
    let ip = identity(p.nrows());
    let pinv = p.partial_piv_lu().solve(&ip);
    let inner = &pinv + b * q2.partial_piv_lu().solve(b.transpose().to_owned());
    let x = inner.partial_piv_lu().solve(&ip);
    let bm3 = b * m3;
    let s = &ip + &bm3 * bm3.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let c = s.llt(Side::Lower).expect("I + B M3 M3^T B^T > 0");
    let cl = c.L();
    sym_eigs((cl.transpose() * &x * cl).as_ref()).last().copied().unwrap_or(0.0).sqrt()
}

/// M3 = blockdiag(J^T, ..., J^T) (4.4), ni x li, from J (l x n) at the sample (the same q_k as M1, M2).
pub fn m3_from_jacobian(j: MatRef<'_, f64>, horizon: usize) -> Mat<f64> {
    let (l, n) = j.shape();
    let mut m3 = Mat::zeros(n * horizon, l * horizon);
    fill_m3(j, horizon, m3.as_mut());
    m3
}

/// M3 = blockdiag(J^T) (4.4) written into `out` (ni x li, all of it); no allocation.
pub fn fill_m3(j: MatRef<'_, f64>, horizon: usize, out: MatMut<'_, f64>) {
    fill_block_diag(j.transpose(), horizon, out);
}

/// The force disturbance (4.1), component by component: f = f_e - f_d where f_e > f_d, else 0.
pub fn force_disturbance(f_e: &[f64], f_d: &[f64], f: &mut [f64]) {
    assert!(f_e.len() == f_d.len() && f.len() == f_e.len(), "force lengths");
    for ((o, e), d) in f.iter_mut().zip(f_e).zip(f_d) {
        *o = if e > d { e - d } else { 0.0 };
    }
}

/// The input of the torque weight W2 at sample k: tau_k + alpha J^T f_k ((4.10), (4.52) read as the
/// W2 update; see the module doc). `tau` is the applied (saturated) torque (n), `j` is J(q_k)
/// (l x n), `f` the force of sample k (l). No allocation.
pub fn w2_input(tau: &[f64], j: MatRef<'_, f64>, f: &[f64], alpha: f64, out: &mut [f64]) {
    let (l, n) = j.shape();
    assert!(tau.len() == n && out.len() == n && f.len() == l, "w2_input sizes");
    for (c, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (r, fr) in f.iter().enumerate() {
            s += j[(r, c)] * fr;
        }
        *o = tau[c] + alpha * s;
    }
}

/// Tiled copy of the force f_k over the horizon (li): the known force when no preview exists.
pub fn hold_force(f_k: &[f64], horizon: usize) -> Vec<f64> {
    (0..horizon).flat_map(|_| f_k.iter().copied()).collect()
}

// ---------------------------------------------------------------------------------------------
// Per-sample workspace (allocation-free after construction).
// ---------------------------------------------------------------------------------------------

/// Workspace of the hybrid law for fixed sizes: [`prepare`](Self::prepare) ([`hybrid_gammas`]) and
/// [`solve_at`](Self::solve_at) ([`hybrid_closed_form`]) do not allocate after faer's per-thread
/// matmul scratch exists (the first call on a thread).
///
/// The same formulas in the same operation order as the dense functions (module doc), with
/// preallocated matrices and one `MemBuffer` for the scratch of every Cholesky factorization and
/// the QR of G_t. Departures in the evaluation: P is R^T R with R = H1 M2 (the dense functions form
/// M2^T Q1 M2), formed once in `prepare`; gamma_min_f is sigma_max of the last rows of Q^T G_d
/// (G_t = Q [R_t; 0]), which has the singular values of (I - Pi_t) G_d = Q [0; I] [0, I] Q^T G_d
/// without forming the thin Q; and every sigma_max is the square root of the largest eigenvalue of
/// the smaller Gram operator, applied by Lanczos iteration without forming it ([`LargestEigen`],
/// as hinf.rs and robust.rs), instead of an SVD (cheaper, and faer's SVD does not converge on
/// some ordinary matrices: H1 M2 at one sample of the hybrid circle scenario, where the dense
/// functions fall back to the Gram eigenvalues).
pub struct HybridWorkspace {
    n: usize,
    l: usize,
    i: usize,
    nw: [usize; 2],
    nz2: usize,
    prepared: bool,
    // prepare
    r1: Mat<f64>,
    b: Mat<f64>,
    h2m3: Mat<f64>,
    gt: Mat<f64>,
    q_coeff: Mat<f64>,
    gd: Mat<f64>,
    /// The three gamma bounds (Lanczos).
    eig: LargestEigen,
    // solve_at
    p: Mat<f64>,
    am: Mat<f64>,
    x: Mat<f64>,
    qt1: Mat<f64>,
    m3tq2: Mat<f64>,
    d: Mat<f64>,
    dinv_m3tq2: Mat<f64>,
    dinv_m3t: Mat<f64>,
    qt2f: Mat<f64>,
    f2: Mat<f64>,
    btqt1: Mat<f64>,
    sg: Mat<f64>,
    lw_wp: Mat<f64>,
    t1: Mat<f64>,
    h1g1x: Mat<f64>,
    gxv: Mat<f64>,
    h2g2x: Mat<f64>,
    m3fm: Mat<f64>,
    u: Mat<f64>,
    tau_new: Mat<f64>,
    bt: Mat<f64>,
    c: Mat<f64>,
    tq: Mat<f64>,
    q2t: Mat<f64>,
    fc: Mat<f64>,
    tau: Mat<f64>,
    r: Mat<f64>,
    f: Mat<f64>,
    mem: MemBuffer,
}

impl std::fmt::Debug for HybridWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HybridWorkspace")
            .field("n", &self.n)
            .field("l", &self.l)
            .field("i", &self.i)
            .field("nw", &self.nw)
            .field("nz2", &self.nz2)
            .finish_non_exhaustive()
    }
}

impl HybridWorkspace {
    /// Allocate for n joints, l operational DOF, horizon i, the states `nw = [nw1, nw2]` of W1, W2
    /// and `nz2` outputs of W2 per sample (H2 has nz2 i rows); sizes r 3li, f li, tau ni, y 3ni.
    pub fn new(n: usize, l: usize, i: usize, nw: [usize; 2], nz2: usize) -> Self {
        let (nt, ny, nr, nf, n2) = (n * i, 3 * n * i, 3 * l * i, l * i, nz2 * i);
        let (nz, nd) = (ny + n2, nr + nf);
        let bs = qr::recommended_block_size::<f64>(nz, nt).max(1);
        // The largest dimension of P and of the two matrices whose sigma_max is taken.
        let neig = nz.saturating_sub(nt).max(nd).max(nr).max(n2).max(nf);
        let req = StackReq::any_of(&[
            llt::cholesky_in_place_scratch::<f64>(nr.max(nf).max(nt), Par::Seq, Default::default()),
            qr::qr_in_place_scratch::<f64>(nz, nt, bs, Par::Seq, Default::default()),
            householder::apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<f64>(nz, bs, nd),
        ]);
        Self {
            n,
            l,
            i,
            nw,
            nz2,
            prepared: false,
            r1: Mat::zeros(ny, nr),
            b: Mat::zeros(nr, nt),
            h2m3: Mat::zeros(n2, nf),
            gt: Mat::zeros(nz, nt),
            q_coeff: Mat::zeros(bs, nz.min(nt)),
            gd: Mat::zeros(nz, nd),
            eig: LargestEigen::new(neig),
            p: Mat::zeros(nr, nr),
            am: Mat::zeros(nr, nr),
            x: Mat::zeros(nr, nr),
            qt1: Mat::zeros(nr, nr),
            m3tq2: Mat::zeros(nf, nt),
            d: Mat::zeros(nf, nf),
            dinv_m3tq2: Mat::zeros(nf, nt),
            dinv_m3t: Mat::zeros(nf, nt),
            qt2f: Mat::zeros(nt, nt),
            f2: Mat::zeros(nt, nt),
            btqt1: Mat::zeros(nt, nr),
            sg: Mat::zeros(nt, nt),
            lw_wp: Mat::zeros(ny, 1),
            t1: Mat::zeros(nr, 1),
            h1g1x: Mat::zeros(ny, 1),
            gxv: Mat::zeros(nr, 1),
            h2g2x: Mat::zeros(nt, 1),
            m3fm: Mat::zeros(nt, 1),
            u: Mat::zeros(nr, 1),
            tau_new: Mat::zeros(nt, 1),
            bt: Mat::zeros(nr, 1),
            c: Mat::zeros(nr, 1),
            tq: Mat::zeros(nt, 1),
            q2t: Mat::zeros(nt, 1),
            fc: Mat::zeros(nf, 1),
            tau: Mat::zeros(nt, 1),
            r: Mat::zeros(nr, 1),
            f: Mat::zeros(nf, 1),
            mem: MemBuffer::new(req),
        }
    }

    /// A workspace sized for `inp` (allocating; checks the sizes as [`hybrid_layout`] does); the
    /// horizon is W2's.
    pub fn for_inputs(inp: &HybridInputs<'_>) -> Self {
        let lay = hybrid_layout(inp);
        let i = inp.base.hw2.horizon;
        let n2 = inp.base.hw2.h.nrows();
        assert!(
            i > 0 && lay.len("tau").is_multiple_of(i) && lay.len("f").is_multiple_of(i) && n2.is_multiple_of(i),
            "sizes not multiples of the horizon {i}"
        );
        Self::new(lay.len("tau") / i, lay.len("f") / i, i, [lay.len("x_w1"), lay.len("x_w2")], n2 / i)
    }

    fn check(&self, inp: &HybridInputs<'_>) {
        let (nr, nt, nf) = inp.check();
        assert_eq!((nt, nf, nr), (self.n * self.i, self.l * self.i, 3 * self.l * self.i), "hybrid sizes (ni, li, 3li)");
        assert_eq!([inp.base.x_w1.len(), inp.base.x_w2.len()], self.nw, "weight state sizes");
        assert_eq!(inp.base.hw2.h.nrows(), self.nz2 * self.i, "H2 rows");
    }

    /// B = M1 Ltau and the gamma bounds of [`hybrid_gammas`] (4.3): gamma_min_f =
    /// sigma_max((I - Pi_t) G_d) from a QR of G_t, sqrt(lambda_max P) = sigma_max(H1 M2) and
    /// sigma_max(H2 M3). Independent of gamma and of the known vectors.
    pub fn prepare(&mut self, inp: &HybridInputs<'_>) -> Result<HybridGammas, SynthesisError> {
        self.check(inp);
        self.prepared = false;
        let bi = &inp.base;
        let (nr, nf, nt) = (self.b.nrows(), self.h2m3.ncols(), self.b.ncols());
        let (ny, n2) = (self.r1.nrows(), self.h2m3.nrows());
        matmul(self.r1.as_mut(), Accum::Replace, bi.hw1.h.as_ref(), bi.m2, 1.0, Par::Seq); // R = H1 M2
        matmul(self.h2m3.as_mut(), Accum::Replace, bi.hw2.h.as_ref(), inp.m3, 1.0, Par::Seq);
        matmul(self.b.as_mut(), Accum::Replace, bi.m1, bi.ltau, 1.0, Par::Seq); // B = M1 Ltau
                                                                                // G_d = [R, 0; 0, H2 M3], G_t = [-R B; H2].
        self.gd.fill(0.0);
        self.gd.as_mut().submatrix_mut(0, 0, ny, nr).copy_from(self.r1.as_ref());
        self.gd.as_mut().submatrix_mut(ny, nr, n2, nf).copy_from(self.h2m3.as_ref());
        matmul(self.gt.as_mut().subrows_mut(0, ny), Accum::Replace, self.r1.as_ref(), self.b.as_ref(), -1.0, Par::Seq);
        self.gt.as_mut().subrows_mut(ny, n2).copy_from(bi.hw2.h.as_ref());
        // G_t = Q [R_t; 0] (Householder, in place); G_d <- Q^T G_d; (I - Pi_t) G_d has the singular
        // values of its last nz - nt rows (G_t has full column rank: G_t^T G_t = B^T P B + Q2 > 0).
        qr::qr_in_place(self.gt.as_mut(), self.q_coeff.as_mut(), Par::Seq, MemStack::new(&mut self.mem), Default::default());
        householder::apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
            self.gt.as_ref(),
            self.q_coeff.as_ref(),
            Conj::Yes,
            self.gd.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
        let nz = self.gd.nrows();
        let gamma_min_f = self.eig.sigma_max(self.gd.as_ref().subrows(nt, nz - nt), "(I - Pi_t) [H1 M2, 0; 0, H2 M3]")?;
        // P = R^T R = M2^T Q1 M2 (independent of gamma, used by solve_at); sqrt(lambda_max P) = sigma_max(H1 M2).
        matmul(self.p.as_mut(), Accum::Replace, self.r1.transpose(), self.r1.as_ref(), 1.0, Par::Seq);
        let sqrt_lambda_max_p = self.eig.lambda_max(self.p.as_ref(), "P = (H1 M2)^T H1 M2")?.max(0.0).sqrt();
        let sigma_max_h2m3 = self.eig.sigma_max(self.h2m3.as_ref(), "H2 M3")?;
        self.prepared = true;
        Ok(HybridGammas { gamma_min_f, sqrt_lambda_max_p, sigma_max_h2m3 })
    }

    /// tau, r, f of the closed form (4.2) with the known terms ([`hybrid_closed_form`]) at gamma,
    /// with the inputs of the last successful [`prepare`](Self::prepare) (panics if there was none).
    ///
    /// Fails unless gamma^2 I - P > 0, gamma^2 I - M3^T Q2 M3 > 0 (min-max saddle) and
    /// B^T Q~1 B + Q~2f > 0; on failure the previous tau, r, f are kept.
    pub fn solve_at(&mut self, inp: &HybridInputs<'_>, gamma: f64) -> Result<(), SynthesisError> {
        self.check(inp);
        assert!(self.prepared, "HybridWorkspace::solve_at needs a successful prepare first");
        let bi = &inp.base;
        let g2 = gamma * gamma;
        let q2 = bi.hw2.q.as_ref();
        let m3 = inp.m3;
        // P from prepare; Q~1 = g^2 (g^2 I - P)^-1 P (4.29), X = g^-2 Q~1.
        self.am.copy_from(self.p.as_ref());
        self.am *= faer::Scale(-1.0);
        add_identity(self.am.as_mut(), g2);
        chol_ws(self.am.as_mut(), &mut self.mem, "gamma^2 I - P")?;
        self.x.copy_from(self.p.as_ref());
        chol_solve_ws(self.am.as_ref(), self.x.as_mut());
        self.qt1.copy_from(self.x.as_ref());
        self.qt1 *= faer::Scale(g2);
        // D = g^2 I - M3^T Q2 M3; Q~2f = Q2 + Q2 M3 D^-1 M3^T Q2 (4.30); F2 = I + Q2 M3 D^-1 M3^T (4.32).
        matmul(self.m3tq2.as_mut(), Accum::Replace, m3.transpose(), q2, 1.0, Par::Seq);
        matmul(self.d.as_mut(), Accum::Replace, self.m3tq2.as_ref(), m3, -1.0, Par::Seq);
        add_identity(self.d.as_mut(), g2);
        chol_ws(self.d.as_mut(), &mut self.mem, "gamma^2 I - M3^T Q2 M3")?;
        self.dinv_m3tq2.copy_from(self.m3tq2.as_ref());
        chol_solve_ws(self.d.as_ref(), self.dinv_m3tq2.as_mut());
        self.qt2f.copy_from(q2);
        matmul(self.qt2f.as_mut(), Accum::Add, self.m3tq2.transpose(), self.dinv_m3tq2.as_ref(), 1.0, Par::Seq);
        self.dinv_m3t.copy_from(m3.transpose());
        chol_solve_ws(self.d.as_ref(), self.dinv_m3t.as_mut());
        self.f2.fill(0.0);
        add_identity(self.f2.as_mut(), 1.0);
        matmul(self.f2.as_mut(), Accum::Add, self.m3tq2.transpose(), self.dinv_m3t.as_ref(), 1.0, Par::Seq);
        // Sg = B^T Q~1 B + Q~2f (4.2), Cholesky.
        matmul(self.btqt1.as_mut(), Accum::Replace, self.b.transpose(), self.qt1.as_ref(), 1.0, Par::Seq);
        self.sg.copy_from(self.qt2f.as_ref());
        matmul(self.sg.as_mut(), Accum::Add, self.btqt1.as_ref(), self.b.as_ref(), 1.0, Par::Seq);
        chol_ws(self.sg.as_mut(), &mut self.mem, "B^T Q~1 B + Q~2f")?;
        // Known vectors: t1 = M1 Lw w_p - v, gxv = M2^T H1^T Gamma1 x_w1, h2g2x = H2^T Gamma2 x_w2, M3 f_m.
        matmul(self.lw_wp.as_mut(), Accum::Replace, bi.lw, col(bi.w_p), 1.0, Par::Seq);
        matmul(self.t1.as_mut(), Accum::Replace, bi.m1, self.lw_wp.as_ref(), 1.0, Par::Seq);
        for (k, v) in bi.v.iter().enumerate() {
            self.t1[(k, 0)] -= v;
        }
        matmul(self.h1g1x.as_mut(), Accum::Replace, bi.hw1.h_t_gamma.as_ref(), col(bi.x_w1), 1.0, Par::Seq);
        matmul(self.gxv.as_mut(), Accum::Replace, bi.m2.transpose(), self.h1g1x.as_ref(), 1.0, Par::Seq);
        matmul(self.h2g2x.as_mut(), Accum::Replace, bi.hw2.h_t_gamma.as_ref(), col(bi.x_w2), 1.0, Par::Seq);
        matmul(self.m3fm.as_mut(), Accum::Replace, m3, col(inp.f_known), 1.0, Par::Seq);
        // u = Q~1 t1 - X gxv - gxv (3.63).
        matmul(self.u.as_mut(), Accum::Replace, self.qt1.as_ref(), self.t1.as_ref(), 1.0, Par::Seq);
        matmul(self.u.as_mut(), Accum::Add, self.x.as_ref(), self.gxv.as_ref(), -1.0, Par::Seq);
        self.u -= self.gxv.as_ref();
        // tau = -Sg^-1 (B^T u + F2 H2^T Gamma2 x_w2 + Q~2f M3 f_m) (4.2).
        matmul(self.tau_new.as_mut(), Accum::Replace, self.b.transpose(), self.u.as_ref(), 1.0, Par::Seq);
        matmul(self.tau_new.as_mut(), Accum::Add, self.f2.as_ref(), self.h2g2x.as_ref(), 1.0, Par::Seq);
        matmul(self.tau_new.as_mut(), Accum::Add, self.qt2f.as_ref(), self.m3fm.as_ref(), 1.0, Par::Seq);
        chol_solve_ws(self.sg.as_ref(), self.tau_new.as_mut());
        self.tau_new *= faer::Scale(-1.0);
        // r = (g^2 I - P)^-1 (gxv - P t1 - P B tau).
        matmul(self.bt.as_mut(), Accum::Replace, self.b.as_ref(), self.tau_new.as_ref(), 1.0, Par::Seq);
        self.c.copy_from(self.gxv.as_ref());
        matmul(self.c.as_mut(), Accum::Add, self.p.as_ref(), self.t1.as_ref(), -1.0, Par::Seq);
        matmul(self.c.as_mut(), Accum::Add, self.p.as_ref(), self.bt.as_ref(), -1.0, Par::Seq);
        // f = D^-1 M3^T (Q2 (tau + M3 f_m) + H2^T Gamma2 x_w2).
        self.tq.copy_from(self.tau_new.as_ref());
        self.tq += self.m3fm.as_ref();
        self.q2t.copy_from(self.h2g2x.as_ref());
        matmul(self.q2t.as_mut(), Accum::Add, q2, self.tq.as_ref(), 1.0, Par::Seq);
        matmul(self.fc.as_mut(), Accum::Replace, m3.transpose(), self.q2t.as_ref(), 1.0, Par::Seq);
        chol_solve_ws(self.d.as_ref(), self.fc.as_mut());
        chol_solve_ws(self.am.as_ref(), self.c.as_mut());
        self.tau.copy_from(self.tau_new.as_ref());
        self.r.copy_from(self.c.as_ref());
        self.f.copy_from(self.fc.as_ref());
        Ok(())
    }

    /// tau_opt_f over the horizon (ni); the torque applied is its first n entries.
    pub fn tau(&self) -> &[f64] {
        self.tau.col_as_slice(0)
    }

    /// The worst-case reference disturbance r_wc (3li).
    pub fn r_wc(&self) -> &[f64] {
        self.r.col_as_slice(0)
    }

    /// The worst-case operational force f_wc (li).
    pub fn f_wc(&self) -> &[f64] {
        self.f.col_as_slice(0)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::identification::Predictor;
    use crate::synthesis::hinf::tests::{cond, rel_err, Problem, Rng};
    use crate::synthesis::hinf::{self, HinfWorkspace};
    use crate::synthesis::impedance::{impedance_closed_form, ImpedanceInputs};
    use crate::synthesis::max_abs;
    use crate::synthesis::problem::{GammaRule, ProblemSetup, ProblemWorkspace, ReferencePreview, Synthesis};
    use crate::synthesis::robust::{self, zero_horizon_weight, RobustInputs};
    use crate::weights::{HorizonWeight, WeightDesign};

    /// A random hinf problem (2R arm) plus M3 from the same arm's J and a random known force.
    pub(crate) struct HybridProblem {
        pub(crate) base: Problem,
        pub(crate) m3: Mat<f64>,
        pub(crate) f_known: Vec<f64>,
        pub(crate) i: usize,
    }

    /// J (l x n) from M1: the affine N1 = [J 0 0; 0 J 0; Jdot J] has J in its top-left block.
    pub(crate) fn jacobian_of(pr: &Problem) -> Mat<f64> {
        pr.m1.as_ref().submatrix(0, 0, 2, 2).to_owned()
    }

    impl HybridProblem {
        pub(crate) fn random(rng: &mut Rng, i: usize) -> Self {
            let base = Problem::random(rng, i);
            Self::from_base(rng, base, i)
        }

        pub(crate) fn from_base(rng: &mut Rng, base: Problem, i: usize) -> Self {
            let m3 = m3_from_jacobian(jacobian_of(&base).as_ref(), i);
            let f_known = rng.vec(2 * i);
            Self { base, m3, f_known, i }
        }

        /// With the prototype (default) weights: 1e4 on the position rows, P ill-conditioned.
        pub(crate) fn prototype(rng: &mut Rng, i: usize) -> Self {
            let mut pr = Self::random(rng, i);
            pr.base.w = WeightDesign::default().build(2, 0.01, i).unwrap();
            pr.base.x_w1 = rng.vec(pr.base.w.w1.states());
            pr.base.x_w2 = rng.vec(pr.base.w.w2.states());
            pr
        }

        pub(crate) fn inputs(&self) -> HybridInputs<'_> {
            HybridInputs { base: self.base.inputs(), m3: self.m3.as_ref(), f_known: &self.f_known }
        }

        /// The same problem with M3 scaled by eps.
        fn with_m3_scaled(&self, eps: f64) -> Self {
            Self { base: self.base.clone(), m3: &self.m3 * eps, f_known: self.f_known.clone(), i: self.i }
        }
    }

    fn all(s: &HybridSolution) -> Vec<f64> {
        s.r.iter().chain(&s.f).chain(&s.tau).copied().collect()
    }

    fn p_b(inp: &HybridInputs<'_>) -> (Mat<f64>, Mat<f64>) {
        hinf::p_and_b(&inp.base)
    }

    fn hinf_gammas(pr: &HybridProblem) -> (f64, f64) {
        let mut ws = HinfWorkspace::new(2, 2, pr.i, pr.base.w.w1.states(), pr.base.w.w2.states());
        ws.prepare(&pr.base.inputs()).unwrap()
    }

    #[test]
    fn stationarity_system_from_the_cost_equals_4_17_and_4_18() {
        let mut rng = Rng::new(0xA076_1D64_78BD_642F);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            let pr = HybridProblem::random(&mut rng, i);
            let inp = pr.inputs();
            let gamma = 1.7;
            let (l1, l2) = hybrid_game(&inp).stationarity(gamma);
            let (p, b) = p_b(&inp);
            let l1b = assemble_l1_f(p.as_ref(), b.as_ref(), inp.m3, inp.base.hw2.q.as_ref(), gamma);
            let l2b = assemble_l2_f(&inp, p.as_ref(), b.as_ref());
            // The same products summed in another order: entrywise rounding <= (inner size) eps |A||B|,
            // far below 1e-12 of the largest entry for these sizes.
            let e1 = max_abs((&l1 - &l1b).as_ref()) / max_abs(l1.as_ref());
            let e2 = max_abs((&l2 - &l2b).as_ref()) / max_abs(l2.as_ref());
            assert!(e1 < 1e-12 && e2 < 1e-12, "i = {i}: L1f {e1:e}, L2f {e2:e}");
            worst = worst.max(e1).max(e2);
        }
        println!("hybrid: E^T E blocks vs (4.17)/(4.18): worst rel diff {worst:.2e}");
    }

    #[test]
    fn closed_form_equals_direct_solve_with_prototype_weights() {
        let mut rng = Rng::new(0x5851_F42D_4C95_7F2D);
        for i in [5, 10] {
            let pr = HybridProblem::prototype(&mut rng, i);
            let inp = pr.inputs();
            let gs = hybrid_gammas(&inp).unwrap();
            let gamma = hybrid_gamma(&gs, 1.1);
            let cf = hybrid_closed_form(&inp, gamma).unwrap();
            let ds = hybrid_direct_solve(&inp, gamma).unwrap();
            let (l1, _) = hybrid_game(&inp).stationarity(gamma);
            let c1 = cond(l1.as_ref());
            let e = rel_err(&all(&cf), &all(&ds));
            let e_tau = rel_err(&cf.tau, &ds.tau);
            // Normwise forward error of a backward-stable solve <= c size eps cond(L1f), c = 10 for the max norm.
            let bound = 10.0 * l1.nrows() as f64 * f64::EPSILON * c1;
            println!(
                "hybrid, prototype weights, i = {i}: gamma_min_f {:.4e}, sqrt(lmax P) {:.4e}, sigma(H2 M3) {:.4e}, \
                 cond(L1f) {c1:.2e}, rel err all {e:.2e}, tau {e_tau:.2e}, bound {bound:.2e}",
                gs.gamma_min_f, gs.sqrt_lambda_max_p, gs.sigma_max_h2m3
            );
            assert!(e < bound && e_tau < bound);
            // How much the worst-case force changes the law with these weights: sigma_max(H2 M3) is
            // ~1e-4 of gamma, so Q~2f = Q2 (1 + O(sigma^2 / gamma^2)). Against the impedance law with
            // the same known force (no force player) and against hinf with no force at all.
            let imp = ImpedanceInputs { base: inp.base, m3: inp.m3, f: inp.f_known };
            let t_imp = impedance_closed_form(&imp, gamma).unwrap().tau;
            let d_imp = rel_err(&cf.tau, &t_imp);
            let mut th = HybridProblem { base: pr.base.clone(), m3: pr.m3.clone(), f_known: vec![0.0; 2 * i], i };
            th.base.v = pr.base.v.clone();
            let t0 = hybrid_closed_form(&th.inputs(), gamma).unwrap().tau;
            let (_, t_h) = hinf::closed_form(&th.inputs().base, gamma).unwrap();
            let d_h = rel_err(&t0, &t_h);
            let ratio = (gs.sigma_max_h2m3 / gamma).powi(2);
            println!(
                "  hybrid vs impedance (same f_known): {d_imp:.2e}; hybrid (f_known = 0) vs hinf: {d_h:.2e}; (sigma(H2 M3)/gamma)^2 = {ratio:.2e}"
            );
            assert!(d_imp < 1e3 * ratio && d_h < 1e3 * ratio);
        }
    }

    /// (4.2) exactly as printed (v = 0, f_m = 0), with P^-1 and Q2^-1: needs well-conditioned P.
    fn tau_4_2_literal(inp: &HybridInputs<'_>, gamma: f64) -> Vec<f64> {
        let bi = &inp.base;
        let (p, b) = p_b(inp);
        let g2 = gamma * gamma;
        let (nr, nt) = (p.nrows(), b.ncols());
        let ir = identity(nr);
        let it = identity(nt);
        let q2 = bi.hw2.q.as_ref();
        let m3 = inp.m3;
        let pinv = p.partial_piv_lu().solve(&ir);
        let qt1 = (&pinv - (1.0 / g2) * &ir).partial_piv_lu().solve(&ir);
        let q2inv = q2.partial_piv_lu().solve(&it);
        let qt2f = (&q2inv - (1.0 / g2) * (m3 * m3.transpose())).partial_piv_lu().solve(&it);
        let lhs = b.transpose() * &qt1 * &b + &qt2f;
        let k_wp = b.transpose() * &qt1 * bi.m1 * bi.lw;
        let k_x1 = -(b.transpose() * ((1.0 / g2) * &qt1 + &ir) * bi.m2.transpose() * bi.hw1.h_t_gamma.as_ref());
        let k_x2 = (&it + (1.0 / g2) * &qt2f * m3 * m3.transpose()) * bi.hw2.h_t_gamma.as_ref();
        let rhs = &k_wp * col(bi.w_p) + &k_x1 * col(bi.x_w1) + &k_x2 * col(bi.x_w2);
        to_vec((-lhs.partial_piv_lu().solve(&rhs)).as_ref())
    }

    #[test]
    fn closed_form_is_4_2_as_printed_without_the_known_columns() {
        let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            for _ in 0..3 {
                let mut pr = HybridProblem::random(&mut rng, i);
                pr.base.v.fill(0.0);
                pr.f_known.fill(0.0);
                let inp = pr.inputs();
                let gamma = hybrid_gamma(&hybrid_gammas(&inp).unwrap(), 1.1);
                let (p, _) = p_b(&inp);
                let cp = cond(p.as_ref());
                // (4.2) inverts P, Q2 and (P^-1 - g^-2 I): rounding ~ cond(P)^2 eps at worst;
                // cond(P) < 1e4 (asserted) keeps that below 2e-8; 1e-7.
                assert!(cp < 1e4, "cond(P) = {cp:e}");
                let lit = tau_4_2_literal(&inp, gamma);
                let cf = hybrid_closed_form(&inp, gamma).unwrap();
                let e = rel_err(&cf.tau, &lit);
                assert!(e < 1e-7, "i = {i}: (4.2) literal vs closed form {e:e}");
                worst = worst.max(e);
            }
        }
        println!("hybrid closed form vs (4.2) as printed: worst rel diff {worst:.2e}");
    }

    #[test]
    fn saddle_inertia_around_gamma_min_f() {
        let mut rng = Rng::new(0xD1B5_4A32_D192_ED03);
        let mut proto = Vec::new();
        for i in [3, 5] {
            proto.push((i, HybridProblem::prototype(&mut rng, i)));
        }
        let mut problems: Vec<(usize, HybridProblem)> = Vec::new();
        for i in 3..=5 {
            for _ in 0..3 {
                problems.push((i, HybridProblem::random(&mut rng, i)));
            }
        }
        problems.extend(proto);
        for (i, pr) in problems {
            let inp = pr.inputs();
            let gs = hybrid_gammas(&inp).unwrap();
            let (gmin, bound) = (gs.gamma_min_f, gs.min_max_bound());
            let lay = hybrid_layout(&inp);
            let (nd, nt) = (lay.len("r") + lay.len("f"), lay.len("tau"));
            // (I - Pi_t) is a projector: gamma_min_f <= sigma_max(G_d); 1e-12 covers both SVDs.
            assert!(gmin <= bound * (1.0 + 1e-12), "{gmin} > {bound}");
            let g2 = gmin * gmin;
            let above = hybrid_game(&inp).inertia(1.01 * gmin);
            let below = hybrid_game(&inp).inertia(0.99 * gmin);
            // schur_max = gamma_min_f^2 - gamma^2 exactly: -0.0201 / +0.0199 gamma_min_f^2. Its rounding
            // is ~ eps ||P|| cond(A3) relative to g2; 1e-6 with cond(A3) printed (< 1e8 here).
            let (p, b) = p_b(&inp);
            let ca3 = cond((b.transpose() * &p * &b + inp.base.hw2.q.as_ref()).as_ref());
            let tol = (1e-6f64).max(1e2 * f64::EPSILON * ca3);
            assert!(((above.schur_max / g2) + 0.0201).abs() < tol, "i = {i}: {above:?}, cond(A3) {ca3:e}");
            assert!(((below.schur_max / g2) - 0.0199).abs() < tol, "i = {i}: {below:?}, cond(A3) {ca3:e}");
            assert!(above.a3_min > 0.0 && below.a3_min > 0.0);
            // Lemma 3.5 one block at a time: the f-block condition and (4.21) hold above ...
            assert!(above.last_schur_max < 0.0 && above.first_schur_max < 0.0, "{above:?}");
            // ... and one of them fails below.
            assert!(below.last_schur_max > 0.0 || below.first_schur_max > 0.0, "{below:?}");
            // Inertia of L1f (Haynsworth): nt positive, nd negative above; one more positive below.
            assert_eq!((above.l1_positive, above.l1_negative), (nt, nd), "{above:?}");
            assert!(below.l1_positive > nt, "{below:?}");
            assert!(above.l1_min_rel > 1e-14 && below.l1_min_rel > 1e-14, "{above:?} {below:?}");
            // The true min-max saddle at hybrid_gamma: every condition.
            let gamma = hybrid_gamma(&gs, 1.1);
            let mm = hybrid_game(&inp).inertia(gamma);
            assert!(mm.disturbance_max < 0.0 && mm.schur_max < 0.0 && mm.a3_min > 0.0 && mm.torque_min > 0.0, "{mm:?}");
            assert_eq!((mm.l1_positive, mm.l1_negative), (nt, nd));
            // Between gamma_min_f and the min-max bound only the max-min point: the closed form refuses it,
            // the direct solve returns it.
            if 1.01 * gmin < bound * (1.0 - 1e-9) {
                assert!(above.disturbance_max > 0.0);
                assert!(matches!(hybrid_closed_form(&inp, 1.01 * gmin), Err(SynthesisError::NotPositiveDefinite { .. })));
                hybrid_direct_solve(&inp, 1.01 * gmin).unwrap();
            }
            // The hinf bound gamma_min is not enough for the hybrid game: just above it, below gamma_min_f,
            // the [r; f] block after eliminating tau is indefinite.
            let (gmin_h, _) = hinf_gammas(&pr);
            if gmin > gmin_h * (1.0 + 1e-6) {
                let mid = (gmin * gmin_h).sqrt();
                let at = hybrid_game(&inp).inertia(mid);
                assert!(at.schur_max > 0.0 && at.l1_positive > nt, "{at:?}");
            }
            println!(
                "i = {i}: gamma_min {gmin_h:.5e}, gamma_min_f {gmin:.5e}, min-max bound {bound:.4e}, schur@1.01 {:.4e} g2, \
                 schur@0.99 {:.4e} g2, L1f inertia above ({}, {}), below ({}, {}), cond(A3) {ca3:.1e}",
                above.schur_max / g2,
                below.schur_max / g2,
                above.l1_positive,
                above.l1_negative,
                below.l1_positive,
                below.l1_negative
            );
        }
    }

    /// The robust problem with W3 = 0 and W4 with H4 = Ltau M3, Gamma4 = 0 (tau' = tau + M3 f).
    fn as_robust(pr: &HybridProblem) -> (HorizonWeight, HorizonWeight) {
        let nt = pr.base.ltau.ncols();
        let hw3 = zero_horizon_weight(2, 2, 0, pr.i);
        let h4 = &pr.base.ltau * &pr.m3;
        let hw4 = HorizonWeight {
            horizon: pr.i,
            q: h4.transpose() * &h4,
            h: h4,
            gamma: Mat::zeros(3 * nt, 0),
            h_t_gamma: Mat::zeros(pr.m3.ncols(), 0),
        };
        (hw3, hw4)
    }

    #[test]
    fn proposition_4_1_gamma_min_f_exceeds_gamma_min_and_equals_4_3() {
        let mut rng = Rng::new(0x0123_4567_89AB_CDEF);
        let (mut min_gap, mut worst_lit, mut worst_rob) = (f64::INFINITY, 0.0f64, 0.0f64);
        for i in 3..=5 {
            for _ in 0..4 {
                let pr = HybridProblem::random(&mut rng, i);
                let inp = pr.inputs();
                let gs = hybrid_gammas(&inp).unwrap();
                let (gmin, smax_p) = hinf_gammas(&pr);
                // Proposition 4.1 (4.35), strictly.
                let gap = gs.gamma_min_f / gmin - 1.0;
                assert!(gap > 1e-6, "i = {i}: gamma_min_f {} vs gamma_min {gmin}", gs.gamma_min_f);
                min_gap = min_gap.min(gap);
                // The same sqrt(lambda_max P) as hinf.rs (both sigma_max(H1 M2)).
                assert!((gs.sqrt_lambda_max_p - smax_p).abs() < 1e-13 * smax_p);
                // (4.3) as printed (with P^-1): rounding ~ cond(P) eps; cond(P) < 1e6 asserted, 1e-8.
                let (p, b) = p_b(&inp);
                let cp = cond(p.as_ref());
                assert!(cp < 1e6, "cond(P) = {cp:e}");
                let lit = gamma_min_f_literal(p.as_ref(), b.as_ref(), inp.m3, inp.base.hw2.q.as_ref());
                let el = (lit - gs.gamma_min_f).abs() / lit;
                assert!(el < 1e-8, "i = {i}: safe {} vs (4.3) {lit}: {el:e}", gs.gamma_min_f);
                worst_lit = worst_lit.max(el);
                // = gamma_min_Delta (3.94) of the robust law with W3 = 0, H4 = Ltau M3 (another factorization:
                // Cholesky of I + K K^T instead of QR; both ~ cond eps, 1e-9).
                let (hw3, hw4) = as_robust(&pr);
                let rin = RobustInputs { base: pr.base.inputs(), hw3: &hw3, hw4: &hw4, x_w3: &[], x_w4: &[] };
                let gd = robust::gamma_min_delta(&rin).unwrap();
                let er = (gd.gamma_min_delta - gs.gamma_min_f).abs() / gs.gamma_min_f;
                assert!(er < 1e-9, "i = {i}: robust {} vs hybrid {}: {er:e}", gd.gamma_min_delta, gs.gamma_min_f);
                worst_rob = worst_rob.max(er);
                // The limit: M3 -> 0 gives gamma_min, approached quadratically (M3 M3^T ~ eps^2).
                let g0 = hybrid_gammas(&pr.with_m3_scaled(0.0).inputs()).unwrap();
                assert!((g0.gamma_min_f - gmin).abs() < 1e-10 * gmin, "{} vs {gmin}", g0.gamma_min_f);
                assert_eq!(g0.sigma_max_h2m3, 0.0);
                let gaps: Vec<f64> = [1e-1, 1e-2]
                    .iter()
                    .map(|&eps| hybrid_gammas(&pr.with_m3_scaled(eps).inputs()).unwrap().gamma_min_f / gmin - 1.0)
                    .collect();
                let q = gaps[0] / gaps[1];
                assert!(gaps[1] > 0.0 && (q - 100.0).abs() < 20.0, "gaps {gaps:?}");
                println!(
                    "i = {i}: gamma_min {gmin:.6e}, gamma_min_f {:.6e} (+{:.3}%), (4.3) rel diff {el:.1e}, robust (3.94) rel diff {er:.1e}, \
                     gap at eps = 1e-1/1e-2: {gaps:?}",
                    gs.gamma_min_f,
                    100.0 * gap
                );
            }
        }
        for i in [5, 10] {
            let pr = HybridProblem::prototype(&mut rng, i);
            let gs = hybrid_gammas(&pr.inputs()).unwrap();
            let (gmin, _) = hinf_gammas(&pr);
            // gamma_min (3.29) is sqrt(lambda_max(R^T (I + K K^T)^-1 R)), R = H1 M2: on these
            // weights (position gain 1e4) K is large and both computations are accurate to about
            // size eps cond(I + K K^T) = size eps (1 + sigma_max(K)^2), the floor of the
            // comparison. The true gap here is ~1e-8 (measured), below that floor: the random
            // problems above check the proposition tightly.
            let inp = pr.base.inputs();
            let (p, b) = hinf::p_and_b(&inp);
            let pb = &p * &b;
            let kkt = b.transpose() * &pb;
            let q2inv_kkt = inp.hw2.q.as_ref().partial_piv_lu().solve(&kkt);
            let smax_k2 = crate::synthesis::sym_eigs(q2inv_kkt.as_ref()).last().copied().unwrap_or(0.0).max(0.0);
            let tol = (10.0 * p.nrows() as f64 * f64::EPSILON * (1.0 + smax_k2)).max(1e-12);
            assert!(
                gs.gamma_min_f >= gmin * (1.0 - tol),
                "i = {i}: gamma_min_f {:.10e} < gamma_min {gmin:.10e} (tolerance {tol:.1e})",
                gs.gamma_min_f
            );
            println!(
                "prototype weights, i = {i}: gamma_min {gmin:.8e}, gamma_min_f {:.8e} (rel gap {:.2e})",
                gs.gamma_min_f,
                gs.gamma_min_f / gmin - 1.0
            );
        }
        println!(
            "Proposition 4.1: smallest relative gap {min_gap:.3e}; safe vs (4.3) worst {worst_lit:.2e}; vs robust (3.94) worst {worst_rob:.2e}"
        );
    }

    #[test]
    fn without_force_terms_the_hybrid_law_is_the_hinf_law() {
        let mut rng = Rng::new(0x3C6E_F372_FE94_F82B);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            for _ in 0..3 {
                // M3 = 0 (f_known kept nonzero: it must drop out too).
                let pr = HybridProblem::random(&mut rng, i).with_m3_scaled(0.0);
                let inp = pr.inputs();
                let gs = hybrid_gammas(&inp).unwrap();
                let gamma = hybrid_gamma(&gs, 1.1);
                let (r_h, tau_h) = hinf::closed_form(&inp.base, gamma).unwrap();
                let (r_hd, tau_hd) = hinf::direct_solve(&inp.base, gamma);
                let cf = hybrid_closed_form(&inp, gamma).unwrap();
                let ds = hybrid_direct_solve(&inp, gamma).unwrap();
                let (p, b) = p_b(&inp);
                let c1 = cond(hinf::assemble_l1(p.as_ref(), b.as_ref(), inp.base.hw2.q.as_ref(), gamma).as_ref());
                assert!(c1 < 1e5, "cond(L1) = {c1:e}");
                let errs = [rel_err(&cf.tau, &tau_h), rel_err(&cf.r, &r_h), rel_err(&ds.tau, &tau_hd), rel_err(&ds.r, &r_hd)];
                assert!(errs.iter().all(|&e| e < 1e-9), "i = {i}: {errs:?}");
                // f decouples: its block is -gamma^2 I with a zero right-hand side.
                assert!(cf.f.iter().all(|&x| x == 0.0), "{:?}", cf.f);
                let fmax = ds.f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(fmax == 0.0, "f = {fmax:e}");
                worst = errs.iter().fold(worst, |m, &e| m.max(e));
            }
        }
        println!("hybrid with M3 = 0 vs hinf: worst rel err {worst:.2e}");
    }

    /// E of the alpha-scaled game (4.53)-(4.54): z2 = H2 (tau + alpha M3 (f + f_m)) + Gamma2 x_w2, z1 with
    /// the reference scaled by beta (Corollary 4.1): R (beta r + v_beta - M1 yhat); the penalty is
    /// gamma^2 (beta^2 |r|^2 + alpha^2 |f|^2) when `penalize_scaled`, else gamma^2 (|r|^2 + |f|^2).
    fn scaled_direct_solve(inp: &HybridInputs<'_>, alpha: f64, beta: f64, gamma: f64, penalize_scaled: bool) -> HybridSolution {
        let game = hybrid_game(inp);
        let (mut e, lay) = (game.e().to_owned(), game.layout());
        let (nr, nf) = (lay.len("r"), lay.len("f"));
        let c_fm = lay.players() + lay.known() - nf;
        for c in (nr..nr + nf).chain(c_fm..c_fm + nf) {
            for rr in 0..e.nrows() {
                e[(rr, c)] *= alpha;
            }
        }
        for c in 0..nr {
            for rr in 0..e.nrows() {
                e[(rr, c)] *= beta;
            }
        }
        let mut m = e.transpose() * &e;
        let (wr, wf) = if penalize_scaled { (beta * beta, alpha * alpha) } else { (1.0, 1.0) };
        for k in 0..nr {
            m[(k, k)] -= gamma * gamma * wr;
        }
        for k in nr..nr + nf {
            m[(k, k)] -= gamma * gamma * wf;
        }
        let np = lay.players();
        let l1 = m.as_ref().submatrix(0, 0, np, np).to_owned();
        let l2 = m.as_ref().submatrix(0, np, np, lay.known()).to_owned();
        let sol = l1.partial_piv_lu().solve(-(&l2 * col(game.known())));
        HybridSolution {
            r: to_vec(sol.as_ref().subrows(0, nr)),
            f: to_vec(sol.as_ref().subrows(nr, nf)),
            tau: to_vec(sol.as_ref().subrows(nr + nf, lay.len("tau"))),
        }
    }

    /// gamma_min of the scaled game from its Hessian: the largest gamma where the [r; f] block after
    /// eliminating tau is singular, i.e. sqrt(lambda_max(W^-1 S W^-1)), S that block at gamma = 0 and
    /// W = diag(beta I, alpha I) the penalty scaling (the generalized eigenproblem S x = g^2 W^2 x).
    fn scaled_gamma_min(inp: &HybridInputs<'_>, alpha: f64, beta: f64, penalize_scaled: bool) -> f64 {
        let (p, b) = p_b(inp);
        let m3 = inp.m3 * alpha;
        let l1 = assemble_l1_f(p.as_ref(), b.as_ref(), m3.as_ref(), inp.base.hw2.q.as_ref(), 0.0);
        let (nr, nf) = (p.nrows(), inp.m3.ncols());
        let nd = nr + nf;
        let mut l1 = l1;
        // Scale the r rows and columns by beta (the P blocks carry beta^2, the cross blocks beta).
        for k in 0..nr {
            for c in 0..l1.ncols() {
                l1[(k, c)] *= beta;
            }
            for rr in 0..l1.nrows() {
                l1[(rr, k)] *= beta;
            }
        }
        let add = l1.as_ref().submatrix(0, 0, nd, nd).to_owned();
        let a2 = l1.as_ref().submatrix(0, nd, nd, b.ncols()).to_owned();
        let af = l1.as_ref().submatrix(nd, nd, b.ncols(), b.ncols()).to_owned();
        let mut s = &add - &a2 * af.partial_piv_lu().solve(a2.transpose().to_owned());
        if penalize_scaled {
            for k in 0..nd {
                let wk = if k < nr { beta } else { alpha };
                for c in 0..nd {
                    s[(k, c)] /= wk;
                    s[(c, k)] /= wk;
                }
            }
        }
        sym_eigs(s.as_ref()).last().unwrap().sqrt()
    }

    #[test]
    fn theorem_4_3_and_corollary_4_1_scaling() {
        let mut rng = Rng::new(0x6C62_272E_07BB_0142);
        let (mut worst_inv, mut worst_known, mut worst_g) = (0.0f64, 0.0f64, 0.0f64);
        for i in [3, 4, 5] {
            let pr = HybridProblem::random(&mut rng, i);
            let gs = hybrid_gammas(&pr.inputs()).unwrap();
            let gamma = hybrid_gamma(&gs, 1.1);
            // The thesis' information pattern: no known force, and the reference only through x_w1
            // (v = 0: thesis N1, no preview).
            let mut th = HybridProblem { base: pr.base.clone(), m3: pr.m3.clone(), f_known: vec![0.0; 2 * i], i };
            th.base.v.fill(0.0);
            let inp = th.inputs();
            let base = hybrid_direct_solve(&inp, gamma).unwrap();
            let g_base = scaled_gamma_min(&inp, 1.0, 1.0, true);
            // The Hessian-based gamma_min of the unscaled game is gamma_min_f (sanity of the helper).
            assert!((g_base - gs.gamma_min_f).abs() < 1e-8 * gs.gamma_min_f, "{g_base} vs {}", gs.gamma_min_f);
            for alpha in [0.1, 0.5, 2.0, 10.0] {
                for beta in [1.0, 0.5, 3.0] {
                    // Theorem 4.3 (beta = 1) and Corollary 4.1 (beta != 1): with the penalty of (4.53) on the
                    // scaled signals, gamma_min, tau and r_wc are unchanged, the worst-case signals scale by
                    // 1/alpha, 1/beta.
                    let s = scaled_direct_solve(&inp, alpha, beta, gamma, true);
                    let g_s = scaled_gamma_min(&inp, alpha, beta, true);
                    let e_t = rel_err(&s.tau, &base.tau);
                    let r_scaled: Vec<f64> = s.r.iter().map(|x| x * beta).collect();
                    let f_scaled: Vec<f64> = s.f.iter().map(|x| x * alpha).collect();
                    let e_r = rel_err(&r_scaled, &base.r);
                    let e_f = rel_err(&f_scaled, &base.f);
                    let e_g = (g_s - g_base).abs() / g_base;
                    // Same linear system up to a diagonal scaling of rows and columns: ~ cond eps (cond < 1e5).
                    assert!(e_t < 1e-9 && e_r < 1e-9 && e_f < 1e-9, "alpha {alpha} beta {beta}: tau {e_t:e} r {e_r:e} f {e_f:e}");
                    assert!(e_g < 1e-8, "alpha {alpha} beta {beta}: gamma_min {g_s} vs {g_base}");
                    worst_inv = worst_inv.max(e_t).max(e_r).max(e_f);
                    worst_g = worst_g.max(e_g);
                }
                // Without the alpha^2 of (4.53) (penalty on the unscaled force) gamma_min_f does change:
                // it is gamma_min_f of alpha M3.
                let g_u = scaled_gamma_min(&inp, alpha, 1.0, false);
                let g_alpha_m3 = hybrid_gammas(&th.with_m3_scaled(alpha).inputs()).unwrap().gamma_min_f;
                assert!((g_u - g_alpha_m3).abs() < 1e-8 * g_alpha_m3, "{g_u} vs {g_alpha_m3}");
                assert!((g_u - g_base).abs() > 1e-6 * g_base, "alpha = {alpha}: unscaled penalty left gamma_min_f at {g_u}");
                println!(
                    "i = {i}, alpha = {alpha}: gamma_min_f {g_base:.6e} unchanged with the (4.53) penalty; with gamma^2 |f|^2 instead: {g_u:.6e}"
                );
            }
            // The working formulation: the known columns carry the scale. The alpha-game with known force
            // f_m (entering as alpha f_m) and reference beta r_known has the law's torque at
            // f_known = alpha f_m and v = beta r_known - c.
            let (alpha, beta) = (2.5, 0.7);
            let r_known = rng.vec(6 * i);
            let c = rng.vec(6);
            let c_t = hold_force(&c, i); // tile(c)
            let mut wf = HybridProblem { base: pr.base.clone(), m3: pr.m3.clone(), f_known: pr.f_known.clone(), i };
            // Scaled game: z1 = R(beta (r + r_known) - c - ..): its known column is beta r_known - c, entered unscaled.
            wf.base.v = r_known.iter().zip(&c_t).map(|(r, c)| beta * r - c).collect();
            let s = scaled_direct_solve(&wf.inputs(), alpha, beta, gamma, true);
            let mut law = HybridProblem {
                base: wf.base.clone(),
                m3: pr.m3.clone(),
                f_known: pr.f_known.iter().map(|f| alpha * f).collect(),
                i,
            };
            law.base.v = wf.base.v.clone();
            // scaled_direct_solve multiplies the f_m column by alpha; the law gets alpha f_m as its input.
            let l = hybrid_closed_form(&law.inputs(), gamma).unwrap();
            let e_k = rel_err(&s.tau, &l.tau);
            assert!(e_k < 1e-9, "known columns: {e_k:e}");
            // ... and that torque differs from the alpha = 1 one: the torque depends on alpha through f_m.
            let one = hybrid_closed_form(
                &HybridProblem { base: wf.base.clone(), m3: pr.m3.clone(), f_known: pr.f_known.clone(), i }.inputs(),
                gamma,
            )
            .unwrap();
            let moved = rel_err(&l.tau, &one.tau);
            assert!(moved > 1e-6, "alpha had no effect on the torque through f_m: {moved:e}");
            worst_known = worst_known.max(e_k);
            println!("i = {i}: working formulation, alpha = {alpha}: tau(alpha game) vs law(f_known = alpha f_m) {e_k:.2e}; vs law(f_m) {moved:.2e}");
        }
        println!(
            "Theorem 4.3 / Corollary 4.1: worst rel diff of tau, beta r_wc, alpha f_wc {worst_inv:.2e}, of gamma_min {worst_g:.2e}; \
             known columns carry the scale: worst {worst_known:.2e}"
        );
    }

    #[test]
    fn theorem_4_3_alpha_acts_only_through_the_weight_state_update() {
        // A closed run of the law for a few samples with a constant measured force, thesis information
        // pattern (f_known = 0): the W2 state is driven by tau + alpha J^T f (w2_input). Scaling by alpha
        // is the same as feeding the force alpha f with alpha = 1 (identical torques), and differs from
        // alpha = 1 with f (the weight-state update is what alpha changes).
        let mut rng = Rng::new(0x1405_7B7E_F767_814F);
        let i = 4;
        let mut pr = HybridProblem::random(&mut rng, i);
        pr.f_known.fill(0.0);
        let j = jacobian_of(&pr.base);
        let f = [3.0, -1.5];
        let alpha = 0.4;
        let w2 = pr.base.w.w2.clone();
        let gamma = hybrid_gamma(&hybrid_gammas(&pr.inputs()).unwrap(), 1.1);
        let run = |alpha: f64, f: [f64; 2]| -> Vec<Vec<f64>> {
            let mut x_w2 = pr.base.x_w2.clone();
            let mut taus = Vec::new();
            for _ in 0..5 {
                let mut base = pr.base.clone();
                base.x_w2 = x_w2.clone();
                let h = HybridProblem { base, m3: pr.m3.clone(), f_known: vec![0.0; 2 * i], i };
                let sol = hybrid_closed_form(&h.inputs(), gamma).unwrap();
                let tau = sol.tau[..2].to_vec();
                let mut u = [0.0; 2];
                w2_input(&tau, j.as_ref(), &f, alpha, &mut u);
                let mut st = w2.zero_state();
                st.x.copy_from_slice(&x_w2);
                let mut z = [0.0; 2];
                w2.step(&mut st, &u, &mut z);
                x_w2 = st.x.clone();
                taus.push(tau);
            }
            taus
        };
        let a = run(alpha, f);
        let b = run(1.0, [alpha * f[0], alpha * f[1]]);
        let c = run(1.0, f);
        // Same floating-point operations up to alpha * (J^T f) vs J^T (alpha f): rounding only.
        let d_ab = a.iter().zip(&b).map(|(x, y)| rel_err(x, y)).fold(0.0f64, f64::max);
        let d_ac = a.iter().zip(&c).map(|(x, y)| rel_err(x, y)).fold(0.0f64, f64::max);
        assert!(d_ab < 1e-12, "{d_ab:e}");
        // The first sample is the same (x_w2 not yet affected), later ones differ.
        assert_eq!(a[0], c[0]);
        assert!(d_ac > 1e-6, "{d_ac:e}");
        println!("alpha = {alpha}: torques of (alpha, f) vs (1, alpha f): {d_ab:.1e}; vs (1, f): {d_ac:.2e} (from sample 2 on)");
    }

    #[test]
    fn force_helpers() {
        let mut f = [0.0; 3];
        force_disturbance(&[5.0, 1.0, -2.0], &[3.0, 2.0, -3.0], &mut f);
        assert_eq!(f, [2.0, 0.0, 1.0]);
        let j = Mat::from_fn(2, 3, |r, c| (r * 3 + c) as f64 + 1.0); // [1 2 3; 4 5 6]
        let mut u = [0.0; 3];
        w2_input(&[1.0, 1.0, 1.0], j.as_ref(), &[1.0, -1.0], 2.0, &mut u);
        assert_eq!(u, [1.0 - 6.0, 1.0 - 6.0, 1.0 - 6.0]);
        let m3 = m3_from_jacobian(j.as_ref(), 2);
        assert_eq!(m3.shape(), (6, 4));
        assert_eq!(m3[(1, 0)], 2.0);
        assert_eq!(m3[(3 + 2, 2 + 1)], 6.0);
        assert_eq!(m3[(0, 2)], 0.0);
        assert_eq!(hold_force(&[1.0, 2.0], 3), vec![1.0, 2.0, 1.0, 2.0, 1.0, 2.0]);
    }

    /// Problems for the workspace tests: random ones for i = 3..=6 and the prototype W1, W2 at i = 5, 10
    /// (all with a nonzero random known force); the flag marks the prototype weights.
    fn workspace_problems(seed: u64) -> Vec<(usize, bool, HybridProblem)> {
        let mut rng = Rng::new(seed);
        let mut out = Vec::new();
        for i in 3..=6 {
            for _ in 0..3 {
                out.push((i, false, HybridProblem::random(&mut rng, i)));
            }
        }
        for i in [5, 10] {
            out.push((i, true, HybridProblem::prototype(&mut rng, i)));
        }
        out
    }

    fn ws_all(ws: &HybridWorkspace) -> Vec<f64> {
        ws.r_wc().iter().chain(ws.f_wc()).chain(ws.tau()).copied().collect()
    }

    fn rel(a: f64, b: f64) -> f64 {
        if a == b {
            0.0
        } else {
            (a - b).abs() / b.abs()
        }
    }

    #[test]
    fn workspace_equals_hybrid_gammas_and_closed_form() {
        // The workspace evaluates the dense functions' formulas in their order, sequentially and
        // without the operators' temporaries: rounding differs only where faer's kernels sum in
        // another order, and in the gamma bounds (sigma_max from the Gram eigenvalues instead of an SVD,
        // of the last rows of Q^T G_d instead of G_d - U U^T G_d for gamma_min_f; lambda_max of a Gram
        // matrix is perfectly conditioned relative to its norm: ~ size eps). Two backward-stable evaluations of the same formula differ by
        // ~ size eps cond(L1f): the random problems have cond(L1f) < 1e5 (asserted; ~1e1 here,
        // printed), 1e-12. The prototype weights (1e4 on the position rows) have cond(L1f) ~ 1e3..1e4:
        // 10 size eps cond(L1f), as in closed_form_equals_direct_solve_with_prototype_weights
        // (measured below 1e-12 there too). The gamma bounds are singular values: 1e-12 for all.
        let mut worst = [0.0f64; 3]; // gammas, [r; f; tau], tau
        let mut worst_proto = [0.0f64; 3];
        for (i, proto, pr) in workspace_problems(0x8CB9_2BA7_2F3D_8DD7) {
            let inp = pr.inputs();
            assert!(inp.f_known.iter().any(|&f| f != 0.0));
            let mut ws = HybridWorkspace::for_inputs(&inp);
            let gs = ws.prepare(&inp).unwrap();
            let gd = hybrid_gammas(&inp).unwrap();
            let eg = rel(gs.gamma_min_f, gd.gamma_min_f)
                .max(rel(gs.sqrt_lambda_max_p, gd.sqrt_lambda_max_p))
                .max(rel(gs.sigma_max_h2m3, gd.sigma_max_h2m3));
            let gamma = hybrid_gamma(&gs, 1.1);
            let gamma_d = hybrid_gamma(&gd, 1.1);
            let eg = eg.max(rel(gamma, gamma_d));
            ws.solve_at(&inp, gamma).unwrap();
            let cf = hybrid_closed_form(&inp, gamma_d).unwrap();
            let (l1, _) = hybrid_game(&inp).stationarity(gamma_d);
            let c1 = cond(l1.as_ref());
            let bound = if proto { 10.0 * l1.nrows() as f64 * f64::EPSILON * c1 } else { 1e-12 };
            if !proto {
                assert!(c1 < 1e5, "i = {i}: cond(L1f) = {c1:e}");
            }
            let e_all = rel_err(&ws_all(&ws), &all(&cf));
            let e_tau = rel_err(ws.tau(), &cf.tau);
            println!(
                "i = {i}{}: cond(L1f) {c1:.2e}, gammas {eg:.2e}, [r; f; tau] {e_all:.2e}, tau {e_tau:.2e}, bound {bound:.1e}",
                if proto { " (prototype)" } else { "" }
            );
            assert!(eg < 1e-12, "i = {i}: gammas {gs:?} vs {gd:?}");
            assert!(e_all < bound && e_tau < bound, "i = {i}: [r; f; tau] {e_all:e}, tau {e_tau:e}, bound {bound:e}");
            // Reuse gives the same numbers (no stale state).
            let got = ws_all(&ws);
            ws.prepare(&inp).unwrap();
            ws.solve_at(&inp, gamma).unwrap();
            assert_eq!(ws_all(&ws), got);
            let w = if proto { &mut worst_proto } else { &mut worst };
            *w = [w[0].max(eg), w[1].max(e_all), w[2].max(e_tau)];
        }
        println!(
            "HybridWorkspace vs hybrid_gammas / hybrid_closed_form: random problems: gammas {:.2e}, [r; f; tau] {:.2e}, tau {:.2e}; \
             prototype weights: gammas {:.2e}, [r; f; tau] {:.2e}, tau {:.2e}",
            worst[0], worst[1], worst[2], worst_proto[0], worst_proto[1], worst_proto[2]
        );
    }

    #[test]
    fn workspace_refuses_gamma_below_the_min_max_bound_and_keeps_its_solution() {
        let mut rng = Rng::new(0x4F1B_BCDC_BFA5_3E0A);
        let pr = HybridProblem::random(&mut rng, 4);
        let inp = pr.inputs();
        let mut ws = HybridWorkspace::for_inputs(&inp);
        let gs = ws.prepare(&inp).unwrap();
        ws.solve_at(&inp, hybrid_gamma(&gs, 1.1)).unwrap();
        let good = ws_all(&ws);
        for gamma in [0.999 * gs.sqrt_lambda_max_p, 0.0, f64::NAN] {
            let err = ws.solve_at(&inp, gamma).unwrap_err();
            assert!(matches!(err, SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - P" }), "{gamma}: {err:?}");
            assert!(matches!(hybrid_closed_form(&inp, gamma), Err(SynthesisError::NotPositiveDefinite { .. })));
            assert_eq!(ws_all(&ws), good);
        }
        // The force block alone: a larger M3 puts sigma_max(H2 M3) above sqrt(lambda_max P); between
        // the two gamma^2 I - P > 0 but gamma^2 I - M3^T Q2 M3 is indefinite.
        let big = pr.with_m3_scaled(1e3);
        let inp = big.inputs();
        let gs = ws.prepare(&inp).unwrap();
        assert!(gs.sigma_max_h2m3 > gs.sqrt_lambda_max_p, "{gs:?}");
        let gamma = 0.5 * (gs.sigma_max_h2m3 + gs.sqrt_lambda_max_p);
        let err = ws.solve_at(&inp, gamma).unwrap_err();
        assert!(matches!(err, SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - M3^T Q2 M3" }), "{err:?}");
        assert!(matches!(hybrid_closed_form(&inp, gamma), Err(SynthesisError::NotPositiveDefinite { .. })));
        assert_eq!(ws_all(&ws), good);
    }

    #[test]
    #[should_panic(expected = "needs a successful prepare first")]
    fn workspace_solve_at_before_prepare_panics() {
        let mut rng = Rng::new(0x94D0_49BB_1331_11EB);
        let pr = HybridProblem::random(&mut rng, 3);
        let inp = pr.inputs();
        let _ = HybridWorkspace::for_inputs(&inp).solve_at(&inp, 1e3);
    }

    /// A ProblemWorkspace for the hybrid law on the arm of `Problem::random` (Planar2R(1, 0.8), affine N1,
    /// lambda 0.1), with the extrapolated preview.
    fn hybrid_problem_workspace(w: &crate::weights::Weights, i: usize) -> (crate::kinematics::Planar2R, ProblemWorkspace) {
        use crate::kinematics::{N1Form, Planar2R};
        let arm = Planar2R::new(1.0, 0.8);
        let setup = ProblemSetup {
            synthesis: Synthesis::Hybrid,
            n1_form: N1Form::Affine,
            preview: ReferencePreview::Extrapolate,
            gamma_rule: GammaRule::Saddle,
            gamma_factor: 1.1,
            lambda: 0.1,
            damping: None,
            d_max: 0.05,
            sample_time: 0.01,
            horizon: i,
            posture: Default::default(),
            bounds: Default::default(),
        };
        let ws = ProblemWorkspace::new(&arm, w, None, setup);
        (arm, ws)
    }

    /// One sample's random measurements: y = [q; qdot; qddot] away from the singularity, r = [x_r; xdot_r; xddot_r]
    /// near the arm's reach, and the force over the horizon (l i, nonzero).
    fn random_sample(rng: &mut Rng, i: usize) -> ([f64; 6], [f64; 6], Vec<f64>) {
        let u = rng.vec(12);
        let y = [3.0 * u[0], 1.5 + 1.1 * u[1], u[2], u[3], u[4], u[5]];
        let r = [0.8 + 0.3 * u[6], 0.6 + 0.3 * u[7], 0.2 * u[8], 0.2 * u[9], u[10], u[11]];
        (y, r, rng.vec(2 * i))
    }

    /// The H-infinity inputs of the last `ProblemWorkspace::synthesize` (its M1, M2 and v) with the
    /// predictor, weights, w_p and weight states it was given: what the dense references are fed.
    fn last_base_inputs<'a>(
        ws: &'a ProblemWorkspace,
        pred: &'a Predictor,
        w: &'a crate::weights::Weights,
        w_p: &'a [f64],
        x_w1: &'a [f64],
        x_w2: &'a [f64],
    ) -> HinfInputs<'a> {
        let (m1, m2, v) = ws.last_horizon_inputs();
        HinfInputs {
            m1,
            m2,
            lw: pred.lw.as_ref(),
            ltau: pred.ltau.as_ref(),
            hw1: &w.hw1,
            hw2: &w.hw2,
            w_p,
            x_w1,
            x_w2,
            v,
            posture: None,
            blocks: Some(ws.blocks()),
        }
    }

    fn predictor_of(pr: &Problem, i: usize) -> Predictor {
        let mut p = Predictor::zeros(2, i);
        p.lw = pr.lw.clone();
        p.ltau = pr.ltau.clone();
        p
    }

    #[test]
    fn problem_workspace_hybrid_equals_the_dense_path() {
        // What ProblemWorkspace::synthesize computed before the workspace: m3_from_jacobian, hybrid_gammas,
        // hybrid_gamma, hybrid_closed_form on the same M1, M2, v, predictor, weights, states and force.
        // Several samples on one workspace (no stale state between them); random weights (cond(L1f) < 1e5:
        // 1e-12) and the prototype weights (10 size eps cond(L1f), as above).
        let mut rng = Rng::new(0xE703_7ED1_A0B4_28DB);
        let mut worst = [0.0f64; 2]; // (gamma, gamma_min_f), tau
        let mut worst_proto = [0.0f64; 2];
        for (i, proto) in [(3, false), (4, false), (6, false), (5, true), (10, true)] {
            let mut pr = Problem::random(&mut rng, i);
            if proto {
                pr.w = WeightDesign::default().build(2, 0.01, i).unwrap();
            }
            let pred = predictor_of(&pr, i);
            let (arm, mut ws) = hybrid_problem_workspace(&pr.w, i);
            for _ in 0..4 {
                let (y, r, f_known) = random_sample(&mut rng, i);
                let (x_w1, x_w2, w_p) = (rng.vec(pr.w.w1.states()), rng.vec(pr.w.w2.states()), rng.vec(8 * i));
                ws.update_maps(&arm, &y).unwrap();
                let s = ws.synthesize(&pred, &pr.w, &r, &w_p, &x_w1, &x_w2, None, Some(&f_known)).unwrap();
                // The dense path.
                let m3 = m3_from_jacobian(ws.jacobian(), i);
                let base = last_base_inputs(&ws, &pred, &pr.w, &w_p, &x_w1, &x_w2);
                let hin = HybridInputs { base, m3: m3.as_ref(), f_known: &f_known };
                let g = hybrid_gammas(&hin).unwrap();
                let gamma = hybrid_gamma(&g, 1.1);
                let sol = hybrid_closed_form(&hin, gamma).unwrap();
                let (l1, _) = hybrid_game(&hin).stationarity(gamma);
                let c1 = cond(l1.as_ref());
                let bound = if proto { 10.0 * l1.nrows() as f64 * f64::EPSILON * c1 } else { 1e-12 };
                if !proto {
                    assert!(c1 < 1e5, "i = {i}: cond(L1f) = {c1:e}");
                }
                let eg = rel(s.gamma, gamma).max(rel(s.gamma_min, g.gamma_min_f));
                let et = rel_err(ws.tau(), &sol.tau);
                println!(
                    "i = {i}{}: gamma {:.6e}, gamma_min_f {:.6e}: rel diff {eg:.2e}; tau {et:.2e} (|tau| {:.2e}), cond(L1f) {c1:.2e}, bound {bound:.1e}",
                    if proto { " (prototype)" } else { "" },
                    s.gamma,
                    s.gamma_min,
                    max_abs(col(&sol.tau))
                );
                assert!(eg < 1e-12, "i = {i}: gamma {} vs {gamma}, gamma_min {} vs {}", s.gamma, s.gamma_min, g.gamma_min_f);
                assert!(et < bound, "i = {i}: tau {et:e}, bound {bound:e}");
                let w = if proto { &mut worst_proto } else { &mut worst };
                *w = [w[0].max(eg), w[1].max(et)];
            }
        }
        println!(
            "ProblemWorkspace (Hybrid) vs the dense path: random weights: gamma/gamma_min_f {:.2e}, tau {:.2e}; prototype: {:.2e}, {:.2e}",
            worst[0], worst[1], worst_proto[0], worst_proto[1]
        );
    }

    #[test]
    fn svd_non_convergence_falls_back_to_the_gram_eigenvalues() {
        // y at t = 21.48 s of the hybrid circle scenario (scripts/scenarios.py, FMU defaults: links 1 m,
        // lambda 5, affine N1, prototype weights at 10 ms, i = 10): faer's SVD of H1 M2 stops without
        // converging there (its bidiagonal QR iteration); a first version of the workspace took sigma_max
        // from that SVD and put the sample in mode 2. The workspace applies the Gram operator by
        // Lanczos iteration, the dense reference falls back to the Gram eigenvalues.
        let y = [
            0.8581403622286188,
            1.3741714875653344,
            0.022479823156092763,
            0.048511879056201745,
            -0.05507243280327903,
            0.0828603333707888,
        ];
        let i = 10;
        let mut rng = Rng::new(0x2D35_8DCC_AA6C_78A5);
        let mut pr = Problem::random(&mut rng, i);
        pr.w = WeightDesign::default().build(2, 0.01, i).unwrap();
        let pred = predictor_of(&pr, i);
        let arm = crate::kinematics::Planar2R::new(1.0, 1.0);
        let setup = ProblemSetup { lambda: 5.0, ..*hybrid_problem_workspace(&pr.w, i).1.setup() };
        let mut ws = ProblemWorkspace::new(&arm, &pr.w, None, setup);
        ws.update_maps(&arm, &y).unwrap();
        let (r, f) = ([0.8, 0.9, 0.0, 0.1, 0.0, 0.0], rng.vec(2 * i));
        let (x_w1, x_w2, w_p) = (rng.vec(pr.w.w1.states()), rng.vec(pr.w.w2.states()), rng.vec(8 * i));
        let s = ws.synthesize(&pred, &pr.w, &r, &w_p, &x_w1, &x_w2, None, Some(&f)).unwrap();
        let r1 = pr.w.hw1.h.as_ref() * ws.last_horizon_inputs().1;
        let plain = r1.singular_values().map(|s| s[0]);
        // The converging routes agree: SVD of the transpose, and the dense reference (same fallback).
        let via_t = r1.transpose().to_owned().singular_values().unwrap()[0];
        let m3 = m3_from_jacobian(ws.jacobian(), i);
        let base = last_base_inputs(&ws, &pred, &pr.w, &w_p, &x_w1, &x_w2);
        let hin = HybridInputs { base, m3: m3.as_ref(), f_known: &f };
        let g = hybrid_gammas(&hin).unwrap();
        let mut hw = HybridWorkspace::for_inputs(&hin);
        let gw = hw.prepare(&hin).unwrap();
        // sigma_max from lambda_max of the Gram matrix: relative error ~ size eps (lambda_max is
        // perfectly conditioned relative to |A|^2); 1e-13.
        let e = [rel(gw.sqrt_lambda_max_p, via_t), rel(g.sqrt_lambda_max_p, via_t), rel(s.gamma, hybrid_gamma(&g, 1.1))];
        println!(
            "plain SVD of H1 M2: {plain:?}; sigma_max via the transpose {via_t:.15e}; workspace, dense, gamma rel diffs {e:?}"
        );
        assert!(e.iter().all(|&x| x < 1e-13), "{e:?}");
        let sol = hybrid_closed_form(&hin, hybrid_gamma(&g, 1.1)).unwrap();
        assert!(rel_err(ws.tau(), &sol.tau) < 1e-12, "{:e}", rel_err(ws.tau(), &sol.tau));
        // The fallback does not allocate either (the workspace is warm from the prepare above).
        let count = || crate::synthesis::hinf::tests::ALLOCS.with(|c| c.get());
        let before = count();
        hw.prepare(&hin).unwrap();
        ws.synthesize(&pred, &pr.w, &r, &w_p, &x_w1, &x_w2, None, Some(&f)).unwrap();
        assert_eq!(count() - before, 0, "the Gram fallback allocated");
    }

    /// Allocations counted by `count` (the lib test binary's thread-local counter) during three rounds
    /// of `prepare` + `solve_at` (plus a refused `solve_at`) on the prototype weights at i = 10, after
    /// one warm-up round (faer's per-thread matmul scratch); the probe Vec shows that the counter is live.
    fn workspace_allocations(count: &dyn Fn() -> usize) -> usize {
        let (_, _, pr) = workspace_problems(0x3C6E_F372_FE94_F82B).pop().unwrap();
        let inp = pr.inputs();
        let mut ws = HybridWorkspace::for_inputs(&inp);
        let gs = ws.prepare(&inp).unwrap();
        ws.solve_at(&inp, hybrid_gamma(&gs, 1.1)).unwrap();
        let before = count();
        for _ in 0..3 {
            let gs = ws.prepare(&inp).unwrap();
            ws.solve_at(&inp, hybrid_gamma(&gs, 1.1)).unwrap();
            assert!(ws.solve_at(&inp, 0.5 * gs.sqrt_lambda_max_p).is_err());
        }
        let after = count();
        let probe = std::hint::black_box(vec![0u8; 16]);
        assert_eq!(count(), after + 1, "the allocation counter is not live");
        drop(probe);
        after - before
    }

    /// Allocations of `ProblemWorkspace::synthesize` (Synthesis::Hybrid, prototype weights, i = 10) over
    /// five samples after one warm-up sample; `update_maps` runs outside the counted window.
    fn problem_workspace_allocations(count: &dyn Fn() -> usize) -> usize {
        let mut rng = Rng::new(0x1B87_3593_CC9E_2D51);
        let i = 10;
        let mut pr = Problem::random(&mut rng, i);
        pr.w = WeightDesign::default().build(2, 0.01, i).unwrap();
        let pred = predictor_of(&pr, i);
        let (arm, mut ws) = hybrid_problem_workspace(&pr.w, i);
        let samples: Vec<_> = (0..6).map(|_| random_sample(&mut rng, i)).collect();
        let (x_w1, x_w2, w_p) = (rng.vec(pr.w.w1.states()), rng.vec(pr.w.w2.states()), rng.vec(8 * i));
        let mut counted = 0;
        for (k, (y, r, f)) in samples.iter().enumerate() {
            ws.update_maps(&arm, y).unwrap();
            let before = count();
            ws.synthesize(&pred, &pr.w, r, &w_p, &x_w1, &x_w2, None, Some(f)).unwrap();
            if k > 0 {
                counted += count() - before;
            }
        }
        let after = count();
        let probe = std::hint::black_box(vec![0u8; 16]);
        assert_eq!(count(), after + 1, "the allocation counter is not live");
        drop(probe);
        counted
    }

    #[test]
    fn workspace_and_problem_synthesize_do_not_allocate() {
        let count = || crate::synthesis::hinf::tests::ALLOCS.with(|c| c.get());
        let a_ws = workspace_allocations(&count);
        let a_pw = problem_workspace_allocations(&count);
        println!("allocations after the first call: HybridWorkspace prepare + solve_at {a_ws}, ProblemWorkspace::synthesize (Hybrid) {a_pw}");
        assert_eq!(a_ws, 0, "HybridWorkspace::prepare + solve_at allocated {a_ws} times");
        assert_eq!(a_pw, 0, "ProblemWorkspace::synthesize (Hybrid) allocated {a_pw} times");
    }

    /// Rough per-sample time of the hybrid synthesis, dense path (as `synthesize` was) vs the workspace
    /// and vs `ProblemWorkspace::synthesize`; run with `--ignored --nocapture`, no assertion on time.
    #[test]
    #[ignore]
    fn hybrid_per_sample_time() {
        use std::time::Instant;
        let mut rng = Rng::new(0x1B87_3593_CC9E_2D51);
        for i in [5, 10] {
            let mut pr = Problem::random(&mut rng, i);
            pr.w = WeightDesign::default().build(2, 0.01, i).unwrap();
            let pred = predictor_of(&pr, i);
            let (arm, mut ws) = hybrid_problem_workspace(&pr.w, i);
            let (y, r, f) = random_sample(&mut rng, i);
            let (x_w1, x_w2, w_p) = (rng.vec(pr.w.w1.states()), rng.vec(pr.w.w2.states()), rng.vec(8 * i));
            ws.update_maps(&arm, &y).unwrap();
            ws.synthesize(&pred, &pr.w, &r, &w_p, &x_w1, &x_w2, None, Some(&f)).unwrap();
            let reps = 2000;
            let t0 = Instant::now();
            for _ in 0..reps {
                ws.synthesize(&pred, &pr.w, &r, &w_p, &x_w1, &x_w2, None, Some(&f)).unwrap();
            }
            let t_pw = t0.elapsed().as_secs_f64() / reps as f64;
            let (m1, m2, v) = ws.last_horizon_inputs();
            let (m1, m2, v) = (m1.to_owned(), m2.to_owned(), v.to_vec());
            let j = ws.jacobian().to_owned();
            let base = HinfInputs {
                m1: m1.as_ref(),
                m2: m2.as_ref(),
                lw: pred.lw.as_ref(),
                ltau: pred.ltau.as_ref(),
                hw1: &pr.w.hw1,
                hw2: &pr.w.hw2,
                w_p: &w_p,
                x_w1: &x_w1,
                x_w2: &x_w2,
                v: &v,
                posture: None,
                blocks: None,
            };
            let dense = || {
                let m3 = m3_from_jacobian(j.as_ref(), i);
                let hin = HybridInputs { base, m3: m3.as_ref(), f_known: &f };
                let g = hybrid_gammas(&hin).unwrap();
                hybrid_closed_form(&hin, hybrid_gamma(&g, 1.1)).unwrap().tau
            };
            dense();
            let t0 = Instant::now();
            for _ in 0..reps {
                std::hint::black_box(dense());
            }
            let t_dense = t0.elapsed().as_secs_f64() / reps as f64;
            let m3 = m3_from_jacobian(j.as_ref(), i);
            let hin = HybridInputs { base, m3: m3.as_ref(), f_known: &f };
            let mut hw = HybridWorkspace::for_inputs(&hin);
            let t0 = Instant::now();
            for _ in 0..reps {
                let g = hw.prepare(&hin).unwrap();
                hw.solve_at(&hin, hybrid_gamma(&g, 1.1)).unwrap();
            }
            let t_ws = t0.elapsed().as_secs_f64() / reps as f64;
            println!(
                "i = {i}: dense m3 + gammas + closed form {:.1} us, HybridWorkspace prepare + solve_at {:.1} us, \
                 ProblemWorkspace::synthesize (Hybrid) {:.1} us",
                1e6 * t_dense,
                1e6 * t_ws,
                1e6 * t_pw
            );
        }
    }
}
