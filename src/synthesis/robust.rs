//! Robust operational-space H-infinity law of Theorem 3.3 (gamma_Delta-level, additive
//! uncertainty), in the working formulation (docs/design.md, "Control"; same conventions as
//! [`super::hinf`]); dense, allocating faer code.
//!
//! # The game (one horizon, sample k)
//!
//! Players: the torque tau (ni, minimizer); two maximizers, the disturbance r on the reference
//! (3li, as in Theorem 3.1) and the additive uncertainty s (ns = nu4 i, nu4 = inputs of W4).
//! The uncertain predicted output is (3.82)
//! `y = Lw w_p + Ltau tau + H4 s + Gamma4 x_w4`, the error `e = M2 (r + v - M1 y)` with the known
//! column `v = r_known - tile(c)` of hinf.rs, and (3.81)
//! `z1 = H1 e + Gamma1 x_w1`, `z2 = H2 tau + Gamma2 x_w2`, `z3 = H3 tau + Gamma3 x_w3`,
//! `J = |z1|^2 + |z2|^2 + |z3|^2 - gamma^2 (|r|^2 + |s|^2)`, min over tau, max over (r, s).
//! With `x = [r; s; tau; w_p; x_w1; x_w2; x_w3; x_w4; v]` this is `z = E x` ((3.85) plus the v
//! column, [`robust_game`]) and `J = x^T (E^T E - gamma^2 diag(I, I, 0, ..)) x`; the
//! stationarity conditions (half gradient in [r; s; tau]) are
//! `L1D [r; s; tau] = -L2D [w_p; x_w1; x_w2; x_w3; x_w4; v]`, where, with P = M2^T Q1 M2,
//! B = M1 Ltau, G = M1 H4, Q23 = Q2 + Q3, Q3 = H3^T H3:
//!
//! ```text
//! L1D = [ P - g^2 I    -P G               -P B
//!         -G^T P       G^T P G - g^2 I    G^T P B
//!         -B^T P       B^T P G            B^T P B + Q23 ]                       (3.87)
//! L2D = [ -P M1 Lw      M2^T H1^T Gamma1     0              0              -P M1 Gamma4      P
//!         G^T P M1 Lw   -G^T M2^T H1^T G1    0              0              G^T P M1 Gamma4   -G^T P
//!         B^T P M1 Lw   -B^T M2^T H1^T G1    H2^T Gamma2    H3^T Gamma3    B^T P M1 Gamma4   -B^T P ]
//! ```
//!
//! L2D is (3.88) plus the column of v. Both are taken from `E^T E` in [`robust_direct_solve`] and
//! checked against these block formulas in the tests. The torque is the last block of
//! `-L1D^-1 L2D [known]` (3.95); the first n entries are applied.
//!
//! # Closed form (extends (3.59)-(3.64))
//!
//! The disturbances enter only through `W [r; s]` with `W = [I, -G]`, so eliminating them
//! (Lemma 3.2 with the disturbance pair as one block) gives
//! `Q~D = (P^-1 - g^-2 S)^-1`, `S = I + M1 H4 H4^T M1^T` (Q~1 of (3.62) when H4 = 0), and
//!
//! ```text
//! tau = -(B^T Q~D B + Q2 + Q3)^-1 [ B^T Q~D M1 Lw w_p - B^T (g^-2 Q~D S + I) M2^T H1^T Gamma1 x_w1
//!        + H2^T Gamma2 x_w2 + H3^T Gamma3 x_w3 + B^T Q~D M1 Gamma4 x_w4 - B^T Q~D v ]
//! [r; s] = (g^2 I - W^T P W)^-1 W^T (M2^T H1^T Gamma1 x_w1 - P t1 - P B tau),  t1 = M1 Lw w_p + M1 Gamma4 x_w4 - v.
//! ```
//!
//! Q~D is evaluated without P^-1 as `P + P W (g^2 I - W^T P W)^-1 W^T P` (Woodbury), with a
//! Cholesky factor of `g^2 I - W^T P W` that exists iff the disturbance block is concave (the
//! min-max saddle); `g^-2 Q~D S + I` equals `I + P W (g^2 I - W^T P W)^-1 W^T`. With W3 = W4 = 0
//! this is exactly [`super::hinf::closed_form`] (tested).
//!
//! # gamma_min_Delta (3.73)/(3.94)
//!
//! Eliminating tau (A_f = B^T P B + Q23 > 0, (3.78)) leaves the disturbance block
//! `W^T X W - g^2 I`, `X = P - P B (B^T P B + Q23)^-1 B^T P = (P^-1 + B Q23^-1 B^T)^-1` (3.92);
//! (3.79) and (3.80) together say it is negative definite, i.e.
//! `gamma^2 > lambda_max(W^T X W) = lambda_max((I + M1 H4 H4^T M1^T) X) = gamma_min_Delta^2`.
//! Safe form (as hinf.rs for gamma_min): with R = H1 M2, K K^T = R B Q23^-1 B^T R^T and
//! I + K K^T = Lx Lx^T, `X = (Lx^-1 R)^T (Lx^-1 R)`, so
//! `gamma_min_Delta = sigma_max(Lx^-1 H1 M2 [I, -M1 H4])` (no P^-1), and the min-max bound is
//! `sigma_max(H1 M2 [I, -M1 H4]) = sqrt(lambda_max(W^T P W))`.
//!
//! # Departures from the text (and why)
//!
//! - (3.83) has no `-gamma^2 s^T s`, but (3.72)/(3.87)/(3.90) put `-gamma^2 I` in the s block,
//!   which only that term produces; without it the s block is `G^T P G >= 0` and max over s is
//!   unbounded. The cost above includes it.
//! - W3 weighs the torque: (3.81), (3.85), (3.87) (`H3 tau`, `Q2 + Q3`), not the tracking error
//!   of the bullet under (3.73); x_w3 must be driven by the applied torque.
//! - The W4 bullet under (3.73) is garbled ("s_k = C x_w4 + D s_k"); read with (3.82): W4 maps s
//!   to the 3n rows of y, its output `H4 s + Gamma4 x_w4` adds to the prediction.
//! - (3.71), (3.89), (3.95) multiply L2D by [w_p; x_w1; x_w2; x_w3], but (3.88) has a fifth
//!   column for x_w4 (the x_Delta list under (3.85) drops it too): x_w4 is included. (3.71) writes
//!   the whole `-L1D^-1 L2D [..]` as tau: tau is its last block.
//! - (3.73) omits the inverse on M2^T Q1 M2 that (3.94) has; (3.73), (3.92) and the X under
//!   (3.91) write `Ltau M1^T` for `Ltau^T M1^T`, and that X writes `H4^T M1^T P M1 Ltau + Q2 + Q3`
//!   for `Ltau^T M1^T P M1 Ltau + Q2 + Q3`. (3.91) lacks the trailing X of
//!   `X G (G^T X G - g^2 I)^-1 G^T X`. (3.94) is used, with these corrected.
//! - Q4: (3.93)-(3.94) write `M1 Q4 M1^T` with Q4 = H4^T H4, but the Woodbury step of (3.93)
//!   (B := H4^T M1^T, i.e. U = M1 H4) gives `M1 H4 H4^T M1^T`. The two agree only when H4 is
//!   normal (e.g. a static W4 with symmetric D4); for a dynamic W4 the thesis' value is not where
//!   the saddle conditions change (tested). Here "Q4" means H4 H4^T; Q4 appears nowhere else in
//!   the law (L1D and L2D use H4 itself).
//! - (3.78)-(3.80) give the max-min point only (docs/thesis-errata.md, (3.40)): the min-max saddle also
//!   needs `W^T P W - gamma^2 I < 0`; since X <= P, `gamma_min_Delta <= sqrt(lambda_max(W^T P W))`,
//!   and [`robust_gamma`] takes `gamma_factor * max(gamma_min_Delta, sqrt(lambda_max(W^T P W)))`.
//!   [`robust_closed_form`] refuses a gamma below the min-max bound; [`robust_direct_solve`]
//!   returns the stationary point for any gamma where L1D is invertible.
//! - Theorem 3.4: its proof inverts the non-square `Ltau^T M1^T` and orders products of
//!   non-commuting matrices. What holds is `gamma_min_Delta >= gamma_min`:
//!   `lambda_max(W^T X W) >= lambda_max(X)` (W W^T = S >= I) and `X >= X0` (Q23 >= Q2), with
//!   equality when W3 = W4 = 0, and strict generically otherwise (tested, including the limit).
//! - The thesis calls L1D the Hessian (3.90); the Hessian of J is 2 L1D (same inertia).
//!
//! # Per sample
//!
//! [`RobustWorkspace`] is the allocation-free form of [`gamma_min_delta`] + [`robust_closed_form`]
//! (same formulas, tested equal) for the controller's sample loop; [`advance_robust_weight_states`]
//! is how x_w3 (fed the applied torque) and x_w4 (fed zero: s_wc is not fed back) move on after
//! the torque is applied. The functions above it allocate and are the references for the tests.

use super::lanczos::LargestEigen;
use super::{add_identity, chol_solve_ws, chol_ws, col, identity, sigma_max, sym_eigs, to_vec};
use faer::dyn_stack::{MemBuffer, StackReq};
use faer::linalg::cholesky::llt::factor as llt;
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::prelude::*;
use faer::{Accum, Mat, MatRef, Par, Side};

use super::game::{Game, Law, Layout, Role};
use super::hinf::HinfInputs;
use super::SynthesisError;
use crate::weights::{HorizonWeight, StateSpace};

/// Everything the robust law needs at one sample: the H-infinity inputs plus W3, W4 and their states.
#[derive(Clone, Copy, Debug)]
pub struct RobustInputs<'a> {
    /// M1, M2, Lw, Ltau, W1, W2, w_p, x_w1, x_w2, v as for Theorem 3.1.
    pub base: HinfInputs<'a>,
    /// W3 on the torque (3.74), (3.76): H3 (n3 i x ni), Gamma3, Q3 = H3^T H3, H3^T Gamma3.
    pub hw3: &'a HorizonWeight,
    /// W4 from the uncertainty s to the output y (3.75), (3.77): H4 (3ni x ns), Gamma4 (3ni x nw4).
    pub hw4: &'a HorizonWeight,
    /// State of W3 (nw3).
    pub x_w3: &'a [f64],
    /// State of W4 (nw4).
    pub x_w4: &'a [f64],
}

/// The saddle point: worst-case reference disturbance, worst-case uncertainty, optimal torque.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustSolution {
    /// r_wc (3li).
    pub r: Vec<f64>,
    /// s_wc (ns).
    pub s: Vec<f64>,
    /// tau_opt_Delta over the horizon (ni); the first n are applied.
    pub tau: Vec<f64>,
}

/// The two gamma bounds of the robust game.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustGammas {
    /// gamma_min_Delta (3.94), safe form: where (3.79)-(3.80) change sign.
    pub gamma_min_delta: f64,
    /// sqrt(lambda_max(W^T P W)) = sigma_max(H1 M2 [I, -M1 H4]): the min-max bound.
    pub sqrt_lambda_max_pw: f64,
}

/// The blocks of x = [r; s; tau; w_p; x_w1; x_w2; x_w3; x_w4; v], every size checked.
pub fn robust_layout(inp: &RobustInputs<'_>) -> Layout {
    assert!(inp.base.posture.is_none(), "no posture term in this law's game");
    let b = &inp.base;
    let (_, nt) = b.check();
    let ny = b.ltau.nrows(); // 3ni
    assert_eq!(inp.hw3.h.ncols(), nt, "H3 size");
    assert_eq!(inp.hw3.q.shape(), (nt, nt), "Q3 size");
    assert_eq!(inp.hw3.gamma.shape(), (inp.hw3.h.nrows(), inp.x_w3.len()), "Gamma3 size");
    assert_eq!(inp.hw3.h_t_gamma.shape(), (nt, inp.x_w3.len()), "H3^T Gamma3 size");
    assert_eq!(inp.hw4.h.nrows(), ny, "H4 size (rows: 3ni, the output space)");
    assert_eq!(inp.hw4.gamma.shape(), (ny, inp.x_w4.len()), "Gamma4 size");
    let mut blocks = b.blocks(true);
    blocks.insert(1, ("s", Role::Maximizer, inp.hw4.h.ncols()));
    let v = blocks.len() - 1;
    blocks.insert(v, ("x_w4", Role::Known, inp.x_w4.len()));
    blocks.insert(v, ("x_w3", Role::Known, inp.x_w3.len()));
    Layout::new(&blocks)
}

/// The game of Theorem 3.3: z = [z1; z2; z3] = E x ((3.85) plus the v column), z3 = H3 tau + Gamma3 x_w3,
/// the uncertainty entering the prediction as H4 s + Gamma4 x_w4.
pub fn robust_game(inp: &RobustInputs<'_>) -> Game {
    let b = &inp.base;
    let (n1, n2) = (b.hw1.h.nrows(), b.hw2.h.nrows());
    let mut g = Game::new(n1 + n2 + inp.hw3.h.nrows(), robust_layout(inp));
    let r1m1 = b.put_tracking_and_torque(&mut g);
    g.put(0, "s", (-(&r1m1 * inp.hw4.h.as_ref())).as_ref());
    g.put(0, "x_w4", (-(&r1m1 * inp.hw4.gamma.as_ref())).as_ref());
    g.put(n1 + n2, "tau", inp.hw3.h.as_ref());
    g.put(n1 + n2, "x_w3", inp.hw3.gamma.as_ref());
    g.know("x_w3", inp.x_w3);
    g.know("x_w4", inp.x_w4);
    g
}

/// Direct solve of the saddle system from the cost: `[r; s; tau] = -L1D^-1 L2D [known]` (dense LU).
pub fn robust_direct_solve(inp: &RobustInputs<'_>, gamma: f64) -> Result<RobustSolution, SynthesisError> {
    let g = robust_game(inp);
    let x = g.direct_solve(gamma, "robust stationarity matrix L1D (3.87)")?;
    Ok(RobustSolution { r: g.part(&x, "r").to_vec(), s: g.part(&x, "s").to_vec(), tau: g.part(&x, "tau").to_vec() })
}

/// Theorem 3.3 on the shared game.
pub struct Robust;

impl Law for Robust {
    const NAME: &'static str = "robust";
    type Inputs<'a> = RobustInputs<'a>;
    fn game(inp: &RobustInputs<'_>) -> Game {
        robust_game(inp)
    }
    fn gamma(inp: &RobustInputs<'_>, gamma_factor: f64) -> Result<f64, SynthesisError> {
        Ok(robust_gamma(&gamma_min_delta(inp)?, gamma_factor))
    }
    fn closed_form(inp: &RobustInputs<'_>, gamma: f64) -> Result<Vec<f64>, SynthesisError> {
        let s = robust_closed_form(inp, gamma)?;
        Ok(s.r.into_iter().chain(s.s).chain(s.tau).collect())
    }
}

/// P = M2^T Q1 M2, B = M1 Ltau, G = M1 H4, Q23 = Q2 + Q3, formed directly.
pub fn p_b_g_q23(inp: &RobustInputs<'_>) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let b = &inp.base;
    let p = b.m2.transpose() * b.hw1.q.as_ref() * b.m2;
    (p, b.m1 * b.ltau, b.m1 * inp.hw4.h.as_ref(), b.hw2.q.as_ref() + inp.hw3.q.as_ref())
}

/// L1D (3.87) from its block formula.
pub fn assemble_l1_delta(
    p: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    q23: MatRef<'_, f64>,
    gamma: f64,
) -> Mat<f64> {
    let (nr, ns, nt) = (p.nrows(), g.ncols(), b.ncols());
    let (pb, pg) = (p * b, p * g);
    let mut l1 = Mat::zeros(nr + ns + nt, nr + ns + nt);
    let mut put = |r0: usize, c0: usize, m: Mat<f64>| {
        let (nrow, ncol) = m.shape();
        l1.as_mut().submatrix_mut(r0, c0, nrow, ncol).copy_from(&m);
    };
    put(0, 0, p - gamma * gamma * identity(nr));
    put(0, nr, -&pg);
    put(0, nr + ns, -&pb);
    put(nr, 0, -pg.transpose());
    put(nr, nr, g.transpose() * &pg - gamma * gamma * identity(ns));
    put(nr, nr + ns, g.transpose() * &pb);
    put(nr + ns, 0, -pb.transpose());
    put(nr + ns, nr, b.transpose() * &pg);
    put(nr + ns, nr + ns, b.transpose() * &pb + q23);
    l1
}

/// L2D (3.88) with the column of v: columns [w_p | x_w1 | x_w2 | x_w3 | x_w4 | v].
pub fn assemble_l2_delta(inp: &RobustInputs<'_>, p: MatRef<'_, f64>, b: MatRef<'_, f64>, g: MatRef<'_, f64>) -> Mat<f64> {
    let lay = robust_layout(inp);
    let bi = &inp.base;
    let (nr, ns, nt, nwp) = (lay.len("r"), lay.len("s"), lay.len("tau"), lay.len("w_p"));
    let [nw1, nw2, nw3] = [lay.len("x_w1"), lay.len("x_w2"), lay.len("x_w3")];
    let nw4 = lay.len("x_w4");
    let pm1lw = p * (bi.m1 * bi.lw);
    let g1 = bi.m2.transpose() * bi.hw1.h_t_gamma.as_ref();
    let pm1g4 = p * (bi.m1 * inp.hw4.gamma.as_ref());
    let cols = [0, nwp, nwp + nw1, nwp + nw1 + nw2, nwp + nw1 + nw2 + nw3, nwp + nw1 + nw2 + nw3 + nw4];
    let mut l2 = Mat::zeros(nr + ns + nt, lay.known());
    let mut put = |r0: usize, c: usize, m: Mat<f64>| {
        let (nrow, ncol) = m.shape();
        l2.as_mut().submatrix_mut(r0, cols[c], nrow, ncol).copy_from(&m);
    };
    // r rows
    put(0, 0, -&pm1lw);
    put(0, 1, g1.clone());
    put(0, 4, -&pm1g4);
    put(0, 5, p.to_owned());
    // s rows
    put(nr, 0, g.transpose() * &pm1lw);
    put(nr, 1, -(g.transpose() * &g1));
    put(nr, 4, g.transpose() * &pm1g4);
    put(nr, 5, -(g.transpose() * p));
    // tau rows
    put(nr + ns, 0, b.transpose() * &pm1lw);
    put(nr + ns, 1, -(b.transpose() * &g1));
    put(nr + ns, 2, bi.hw2.h_t_gamma.to_owned());
    put(nr + ns, 3, inp.hw3.h_t_gamma.to_owned());
    put(nr + ns, 4, b.transpose() * &pm1g4);
    put(nr + ns, 5, -(b.transpose() * p));
    l2
}

/// The closed form (module doc) at a given gamma: (3.64) with Q~1 -> Q~D, Q2 -> Q2 + Q3, and the
/// known terms of x_w3, x_w4, v. Fails unless gamma^2 I - W^T P W > 0 (min-max saddle) and
/// B^T Q~D B + Q2 + Q3 > 0.
pub fn robust_closed_form(inp: &RobustInputs<'_>, gamma: f64) -> Result<RobustSolution, SynthesisError> {
    let lay = robust_layout(inp);
    let bi = &inp.base;
    let (nr, ns) = (lay.len("r"), lay.len("s"));
    let g2 = gamma * gamma;
    let (p, b, g, q23) = p_b_g_q23(inp);
    // W = [I, -G]; Aw = g^2 I - W^T P W.
    let mut w = Mat::zeros(nr, nr + ns);
    w.as_mut().submatrix_mut(0, 0, nr, nr).copy_from(identity(nr));
    w.as_mut().submatrix_mut(0, nr, nr, ns).copy_from(-&g);
    let pw = &p * &w;
    let aw = g2 * identity(nr + ns) - w.transpose() * &pw;
    let aw = aw.llt(Side::Lower).map_err(|_| SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - W^T P W" })?;
    // Q~D = P + P W Aw^-1 W^T P = (P^-1 - g^-2 S)^-1; F = g^-2 Q~D S + I = I + P W Aw^-1 W^T.
    let aw_wt = aw.solve(w.transpose()); // Aw^-1 W^T
    let pz = &pw * &aw_wt; // P W Aw^-1 W^T
    let qt = &p + &pz * &p;
    let s = identity(nr) + &g * g.transpose();
    let f = (1.0 / g2) * (&qt * &s) + identity(nr);
    let sg = b.transpose() * &qt * &b + &q23;
    let sg = sg.llt(Side::Lower).map_err(|_| SynthesisError::NotPositiveDefinite { stage: "B^T Q~D B + Q2 + Q3" })?;
    // Known vectors.
    let t1 = bi.m1 * (bi.lw * col(bi.w_p)) + bi.m1 * (inp.hw4.gamma.as_ref() * col(inp.x_w4)) - col(bi.v);
    let gxv = bi.m2.transpose() * (bi.hw1.h_t_gamma.as_ref() * col(bi.x_w1));
    let h23 = bi.hw2.h_t_gamma.as_ref() * col(bi.x_w2) + inp.hw3.h_t_gamma.as_ref() * col(inp.x_w3);
    let u = &qt * &t1 - &f * &gxv;
    let tau = -sg.solve(b.transpose() * &u + &h23);
    let wd = aw.solve(w.transpose() * (&gxv - &p * &t1 - &p * (&b * &tau)));
    Ok(RobustSolution {
        r: to_vec(wd.as_ref().subrows(0, nr)),
        s: to_vec(wd.as_ref().subrows(nr, ns)),
        tau: to_vec(tau.as_ref()),
    })
}

/// gamma_min_Delta (3.94) without P^-1, and the min-max bound sqrt(lambda_max(W^T P W)).
pub fn gamma_min_delta(inp: &RobustInputs<'_>) -> Result<RobustGammas, SynthesisError> {
    let lay = robust_layout(inp);
    let bi = &inp.base;
    let (nr, ns) = (lay.len("r"), lay.len("s"));
    let r1 = bi.hw1.h.as_ref() * bi.m2; // R = H1 M2
    let b = bi.m1 * bi.ltau;
    let g = bi.m1 * inp.hw4.h.as_ref();
    let mut rw = Mat::zeros(r1.nrows(), nr + ns); // R W = [R, -R G]
    rw.as_mut().submatrix_mut(0, 0, r1.nrows(), nr).copy_from(&r1);
    rw.as_mut().submatrix_mut(0, nr, r1.nrows(), ns).copy_from(-(&r1 * &g));
    let q23 = bi.hw2.q.as_ref() + inp.hw3.q.as_ref();
    let l23 = q23.llt(Side::Lower).map_err(|_| SynthesisError::NotPositiveDefinite { stage: "Q2 + Q3" })?;
    // K^T = L23^-1 (R B)^T, K K^T = R B Q23^-1 B^T R^T.
    let mut kt = (&r1 * &b).transpose().to_owned();
    solve_lower_triangular_in_place(l23.L(), kt.as_mut(), Par::Seq);
    let gx = identity(r1.nrows()) + kt.transpose() * &kt;
    let lx = gx.llt(Side::Lower).map_err(|_| SynthesisError::NotPositiveDefinite { stage: "I + K K^T" })?;
    let mut y = rw.clone();
    solve_lower_triangular_in_place(lx.L(), y.as_mut(), Par::Seq);
    Ok(RobustGammas {
        gamma_min_delta: sigma_max(y.as_ref(), "chol(I + K K^T)^-1 H1 M2 [I, -M1 H4]")?,
        sqrt_lambda_max_pw: sigma_max(rw.as_ref(), "H1 M2 [I, -M1 H4]")?,
    })
}

/// gamma = gamma_factor * max(gamma_min_Delta, sqrt(lambda_max(W^T P W))): a true min-max saddle.
pub fn robust_gamma(g: &RobustGammas, gamma_factor: f64) -> f64 {
    gamma_factor * g.gamma_min_delta.max(g.sqrt_lambda_max_pw)
}

// ---------------------------------------------------------------------------------------------
// Per-sample workspace (allocation-free after construction).
// ---------------------------------------------------------------------------------------------

/// Workspace of the robust law for fixed sizes: [`prepare`](Self::prepare) and
/// [`solve_at`](Self::solve_at) do not allocate (after faer's per-thread matmul scratch exists,
/// i.e. after the first call on a thread), in the style of [`super::hinf::HinfWorkspace`].
///
/// It computes exactly what [`gamma_min_delta`] and [`robust_closed_form`] compute (same formulas,
/// module doc), with preallocated matrices and one `MemBuffer` holding the scratch of every
/// Cholesky factorization; its gamma bounds come from Lanczos iteration ([`super::lanczos`]). Only Q3 = H3^T H3 and H3^T Gamma3 of W3 enter the law, so the
/// number of W3 outputs is not a size of the workspace (H3 and Gamma3 are not read).
pub struct RobustWorkspace {
    n: usize,
    l: usize,
    i: usize,
    nw: [usize; 4],
    nu4: usize,
    prepared: bool,
    // prepare
    r1: Mat<f64>,
    p: Mat<f64>,
    b: Mat<f64>,
    g: Mat<f64>,
    pb: Mat<f64>,
    pg: Mat<f64>,
    q23: Mat<f64>,
    l23: Mat<f64>,
    rb: Mat<f64>,
    kt: Mat<f64>,
    gx: Mat<f64>,
    rw: Mat<f64>,
    y: Mat<f64>,
    /// sigma_max of y and of R W (Lanczos).
    eig: LargestEigen,
    // solve_at
    aw: Mat<f64>,
    awwt: Mat<f64>,
    pz: Mat<f64>,
    qt: Mat<f64>,
    qtb: Mat<f64>,
    sg: Mat<f64>,
    yk: Mat<f64>,
    t1: Mat<f64>,
    h1g1x: Mat<f64>,
    gxv: Mat<f64>,
    h23: Mat<f64>,
    u: Mat<f64>,
    c: Mat<f64>,
    wtc: Mat<f64>,
    tau_new: Mat<f64>,
    tau: Mat<f64>,
    wd: Mat<f64>,
    mem: MemBuffer,
}

impl std::fmt::Debug for RobustWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobustWorkspace")
            .field("n", &self.n)
            .field("l", &self.l)
            .field("i", &self.i)
            .field("nw", &self.nw)
            .field("nu4", &self.nu4)
            .finish_non_exhaustive()
    }
}

impl RobustWorkspace {
    /// Allocate for n joints, l operational DOF, horizon i, the state dimensions
    /// `nw = [nw1, nw2, nw3, nw4]` of W1..W4, and `nu4` = inputs of W4 per sample (so s has nu4 i
    /// entries; W4 has 3n outputs per sample, the rows of y).
    ///
    /// Sizes: r 3li, s nu4 i, tau ni, y 3ni. The outputs of W3 per sample are not needed (see the
    /// type's doc); W3 must have n inputs (Q3 is ni x ni).
    pub fn new(n: usize, l: usize, i: usize, nw: [usize; 4], nu4: usize) -> Self {
        let (nt, ny, nr, ns) = (n * i, 3 * n * i, 3 * l * i, nu4 * i);
        let nd = nr + ns;
        let req = StackReq::any_of(&[llt::cholesky_in_place_scratch::<f64>(ny.max(nd).max(nt), Par::Seq, Default::default())]);
        Self {
            n,
            l,
            i,
            nw,
            nu4,
            prepared: false,
            r1: Mat::zeros(ny, nr),
            p: Mat::zeros(nr, nr),
            b: Mat::zeros(nr, nt),
            g: Mat::zeros(nr, ns),
            pb: Mat::zeros(nr, nt),
            pg: Mat::zeros(nr, ns),
            q23: Mat::zeros(nt, nt),
            l23: Mat::zeros(nt, nt),
            rb: Mat::zeros(ny, nt),
            kt: Mat::zeros(nt, ny),
            gx: Mat::zeros(ny, ny),
            rw: Mat::zeros(ny, nd),
            y: Mat::zeros(ny, nd),
            eig: LargestEigen::new(ny.max(nd)),
            aw: Mat::zeros(nd, nd),
            awwt: Mat::zeros(nd, nr),
            pz: Mat::zeros(nr, nr),
            qt: Mat::zeros(nr, nr),
            qtb: Mat::zeros(nr, nt),
            sg: Mat::zeros(nt, nt),
            yk: Mat::zeros(ny, 1),
            t1: Mat::zeros(nr, 1),
            h1g1x: Mat::zeros(ny, 1),
            gxv: Mat::zeros(nr, 1),
            h23: Mat::zeros(nt, 1),
            u: Mat::zeros(nr, 1),
            c: Mat::zeros(nr, 1),
            wtc: Mat::zeros(nd, 1),
            tau_new: Mat::zeros(nt, 1),
            tau: Mat::zeros(nt, 1),
            wd: Mat::zeros(nd, 1),
            mem: MemBuffer::new(req),
        }
    }

    /// A workspace sized for `inp` (allocating; checks the sizes as [`robust_layout`] does). The horizon
    /// is taken from W2's horizon matrices.
    pub fn for_inputs(inp: &RobustInputs<'_>) -> Self {
        let lay = robust_layout(inp);
        let i = inp.base.hw2.horizon;
        let (nr, ns, nt) = (lay.len("r"), lay.len("s"), lay.len("tau"));
        assert!(
            i > 0 && nt.is_multiple_of(i) && nr.is_multiple_of(3 * i) && ns.is_multiple_of(i),
            "sizes not multiples of the horizon {i}"
        );
        let nw = [lay.len("x_w1"), lay.len("x_w2"), lay.len("x_w3"), lay.len("x_w4")];
        Self::new(nt / i, nr / (3 * i), i, nw, ns / i)
    }

    fn check(&self, inp: &RobustInputs<'_>) {
        let (nt, ny, nr, ns) = (self.n * self.i, 3 * self.n * self.i, 3 * self.l * self.i, self.nu4 * self.i);
        let [nw1, nw2, nw3, nw4] = self.nw;
        let b = &inp.base;
        assert_eq!(b.m1.shape(), (nr, ny), "M1 size");
        assert_eq!(b.m2.shape(), (ny, nr), "M2 size");
        assert_eq!(b.lw.shape(), (ny, 4 * nt), "Lw size");
        assert_eq!(b.ltau.shape(), (ny, nt), "Ltau size");
        assert_eq!(b.hw1.h.shape(), (ny, ny), "H1 size");
        assert_eq!(b.hw1.h_t_gamma.shape(), (ny, nw1), "H1^T Gamma1 size");
        assert_eq!(b.hw2.q.shape(), (nt, nt), "Q2 size");
        assert_eq!(b.hw2.h_t_gamma.shape(), (nt, nw2), "H2^T Gamma2 size");
        assert_eq!(inp.hw3.q.shape(), (nt, nt), "Q3 size");
        assert_eq!(inp.hw3.h_t_gamma.shape(), (nt, nw3), "H3^T Gamma3 size");
        assert_eq!(inp.hw4.h.shape(), (ny, ns), "H4 size");
        assert_eq!(inp.hw4.gamma.shape(), (ny, nw4), "Gamma4 size");
        assert_eq!(b.w_p.len(), 4 * nt, "w_p length");
        assert_eq!(b.x_w1.len(), nw1, "x_w1 length");
        assert_eq!(b.x_w2.len(), nw2, "x_w2 length");
        assert_eq!(inp.x_w3.len(), nw3, "x_w3 length");
        assert_eq!(inp.x_w4.len(), nw4, "x_w4 length");
        assert_eq!(b.v.len(), nr, "v length");
    }

    /// P = M2^T Q1 M2 (as R^T R, R = H1 M2), B = M1 Ltau, G = M1 H4, Q2 + Q3, and the two gamma
    /// bounds of [`gamma_min_delta`]: gamma_min_Delta in the safe form
    /// sigma_max(chol(I + K K^T)^-1 H1 M2 [I, -M1 H4]) and the min-max bound
    /// sigma_max(H1 M2 [I, -M1 H4]). Independent of gamma and of the known vectors.
    pub fn prepare(&mut self, inp: &RobustInputs<'_>) -> Result<RobustGammas, SynthesisError> {
        self.check(inp);
        self.prepared = false;
        let bi = &inp.base;
        let (nr, ny) = (self.p.nrows(), self.r1.nrows());
        let ns = self.g.ncols();
        matmul(self.r1.as_mut(), Accum::Replace, bi.hw1.h.as_ref(), bi.m2, 1.0, Par::Seq); // R = H1 M2
        matmul(self.p.as_mut(), Accum::Replace, self.r1.transpose(), self.r1.as_ref(), 1.0, Par::Seq); // P = R^T R
        matmul(self.b.as_mut(), Accum::Replace, bi.m1, bi.ltau, 1.0, Par::Seq); // B = M1 Ltau
        matmul(self.g.as_mut(), Accum::Replace, bi.m1, inp.hw4.h.as_ref(), 1.0, Par::Seq); // G = M1 H4
        matmul(self.pb.as_mut(), Accum::Replace, self.p.as_ref(), self.b.as_ref(), 1.0, Par::Seq);
        matmul(self.pg.as_mut(), Accum::Replace, self.p.as_ref(), self.g.as_ref(), 1.0, Par::Seq);
        // R W = [R, -R G].
        self.rw.as_mut().submatrix_mut(0, 0, ny, nr).copy_from(self.r1.as_ref());
        matmul(self.rw.as_mut().submatrix_mut(0, nr, ny, ns), Accum::Replace, self.r1.as_ref(), self.g.as_ref(), -1.0, Par::Seq);
        // Q23 = Q2 + Q3 = L23 L23^T; K^T = L23^-1 (R B)^T.
        self.q23.copy_from(bi.hw2.q.as_ref());
        self.q23 += inp.hw3.q.as_ref();
        self.l23.copy_from(self.q23.as_ref());
        chol_ws(self.l23.as_mut(), &mut self.mem, "Q2 + Q3")?;
        matmul(self.rb.as_mut(), Accum::Replace, self.r1.as_ref(), self.b.as_ref(), 1.0, Par::Seq);
        self.kt.copy_from(self.rb.transpose());
        solve_lower_triangular_in_place(self.l23.as_ref(), self.kt.as_mut(), Par::Seq);
        // I + K K^T = Lx Lx^T; gamma_min_Delta = sigma_max(Lx^-1 R W).
        self.gx.fill(0.0);
        add_identity(self.gx.as_mut(), 1.0);
        matmul(self.gx.as_mut(), Accum::Add, self.kt.transpose(), self.kt.as_ref(), 1.0, Par::Seq);
        chol_ws(self.gx.as_mut(), &mut self.mem, "I + K K^T")?;
        self.y.copy_from(self.rw.as_ref());
        solve_lower_triangular_in_place(self.gx.as_ref(), self.y.as_mut(), Par::Seq);
        let gamma_min_delta = self.eig.sigma_max(self.y.as_ref(), "chol(I + K K^T)^-1 H1 M2 [I, -M1 H4]")?;
        let sqrt_lambda_max_pw = self.eig.sigma_max(self.rw.as_ref(), "H1 M2 [I, -M1 H4]")?;
        self.prepared = true;
        Ok(RobustGammas { gamma_min_delta, sqrt_lambda_max_pw })
    }

    /// tau, r, s of the closed form (module doc; [`robust_closed_form`]) at a given gamma, with the
    /// inputs given to the last successful [`prepare`](Self::prepare) (panics if there was none).
    ///
    /// Fails unless gamma^2 I - W^T P W > 0 (gamma above the min-max bound, Cholesky) and
    /// B^T Q~D B + Q2 + Q3 > 0; on failure the previous tau, r, s are kept.
    pub fn solve_at(&mut self, inp: &RobustInputs<'_>, gamma: f64) -> Result<(), SynthesisError> {
        self.check(inp);
        assert!(self.prepared, "RobustWorkspace::solve_at needs a successful prepare first");
        let bi = &inp.base;
        let (nr, ns) = (self.p.nrows(), self.g.ncols());
        let g2 = gamma * gamma;
        // Aw = g^2 I - W^T P W = g^2 I - (R W)^T (R W), Cholesky.
        matmul(self.aw.as_mut(), Accum::Replace, self.rw.transpose(), self.rw.as_ref(), -1.0, Par::Seq);
        add_identity(self.aw.as_mut(), g2);
        chol_ws(self.aw.as_mut(), &mut self.mem, "gamma^2 I - W^T P W")?;
        // Aw^-1 W^T, W^T = [I; -G^T].
        self.awwt.fill(0.0);
        add_identity(self.awwt.as_mut().submatrix_mut(0, 0, nr, nr), 1.0);
        {
            let mut bot = self.awwt.as_mut().submatrix_mut(nr, 0, ns, nr);
            bot.copy_from(self.g.transpose());
            bot *= faer::Scale(-1.0);
        }
        chol_solve_ws(self.aw.as_ref(), self.awwt.as_mut());
        // pz = P W Aw^-1 W^T = P [Aw^-1 W^T]_r - P G [Aw^-1 W^T]_s; Q~D = P + pz P; F = I + pz.
        matmul(self.pz.as_mut(), Accum::Replace, self.p.as_ref(), self.awwt.as_ref().subrows(0, nr), 1.0, Par::Seq);
        matmul(self.pz.as_mut(), Accum::Add, self.pg.as_ref(), self.awwt.as_ref().subrows(nr, ns), -1.0, Par::Seq);
        self.qt.copy_from(self.p.as_ref());
        matmul(self.qt.as_mut(), Accum::Add, self.pz.as_ref(), self.p.as_ref(), 1.0, Par::Seq);
        // Sg = B^T Q~D B + Q2 + Q3, Cholesky.
        matmul(self.qtb.as_mut(), Accum::Replace, self.qt.as_ref(), self.b.as_ref(), 1.0, Par::Seq);
        self.sg.copy_from(self.q23.as_ref());
        matmul(self.sg.as_mut(), Accum::Add, self.b.transpose(), self.qtb.as_ref(), 1.0, Par::Seq);
        chol_ws(self.sg.as_mut(), &mut self.mem, "B^T Q~D B + Q2 + Q3")?;
        // Known vectors: t1 = M1 (Lw w_p + Gamma4 x_w4) - v, gxv = M2^T H1^T Gamma1 x_w1,
        // h23 = H2^T Gamma2 x_w2 + H3^T Gamma3 x_w3.
        matmul(self.yk.as_mut(), Accum::Replace, bi.lw, col(bi.w_p), 1.0, Par::Seq);
        matmul(self.yk.as_mut(), Accum::Add, inp.hw4.gamma.as_ref(), col(inp.x_w4), 1.0, Par::Seq);
        matmul(self.t1.as_mut(), Accum::Replace, bi.m1, self.yk.as_ref(), 1.0, Par::Seq);
        for k in 0..nr {
            self.t1[(k, 0)] -= bi.v[k];
        }
        matmul(self.h1g1x.as_mut(), Accum::Replace, bi.hw1.h_t_gamma.as_ref(), col(bi.x_w1), 1.0, Par::Seq);
        matmul(self.gxv.as_mut(), Accum::Replace, bi.m2.transpose(), self.h1g1x.as_ref(), 1.0, Par::Seq);
        matmul(self.h23.as_mut(), Accum::Replace, bi.hw2.h_t_gamma.as_ref(), col(bi.x_w2), 1.0, Par::Seq);
        matmul(self.h23.as_mut(), Accum::Add, inp.hw3.h_t_gamma.as_ref(), col(inp.x_w3), 1.0, Par::Seq);
        // u = Q~D t1 - F gxv = Q~D t1 - gxv - pz gxv.
        matmul(self.u.as_mut(), Accum::Replace, self.qt.as_ref(), self.t1.as_ref(), 1.0, Par::Seq);
        matmul(self.u.as_mut(), Accum::Add, self.pz.as_ref(), self.gxv.as_ref(), -1.0, Par::Seq);
        self.u -= self.gxv.as_ref();
        // tau = -Sg^-1 (B^T u + h23).
        self.tau_new.copy_from(self.h23.as_ref());
        matmul(self.tau_new.as_mut(), Accum::Add, self.b.transpose(), self.u.as_ref(), 1.0, Par::Seq);
        chol_solve_ws(self.sg.as_ref(), self.tau_new.as_mut());
        self.tau_new *= faer::Scale(-1.0);
        // [r; s] = Aw^-1 W^T c, c = gxv - P t1 - P B tau; W^T c = [c; -G^T c].
        self.c.copy_from(self.gxv.as_ref());
        matmul(self.c.as_mut(), Accum::Add, self.p.as_ref(), self.t1.as_ref(), -1.0, Par::Seq);
        matmul(self.c.as_mut(), Accum::Add, self.pb.as_ref(), self.tau_new.as_ref(), -1.0, Par::Seq);
        self.wtc.as_mut().subrows_mut(0, nr).copy_from(self.c.as_ref());
        matmul(self.wtc.as_mut().subrows_mut(nr, ns), Accum::Replace, self.g.transpose(), self.c.as_ref(), -1.0, Par::Seq);
        chol_solve_ws(self.aw.as_ref(), self.wtc.as_mut());
        self.tau.copy_from(self.tau_new.as_ref());
        self.wd.copy_from(self.wtc.as_ref());
        Ok(())
    }

    /// tau_opt_Delta over the horizon (ni); the torque applied is its first n entries.
    pub fn tau(&self) -> &[f64] {
        self.tau.col_as_slice(0)
    }

    /// The worst-case reference disturbance r_wc (3li).
    pub fn r_wc(&self) -> &[f64] {
        &self.wd.col_as_slice(0)[..self.p.nrows()]
    }

    /// The worst-case additive uncertainty s_wc (nu4 i); not fed back (see [`advance_robust_weight_states`]).
    pub fn s_wc(&self) -> &[f64] {
        &self.wd.col_as_slice(0)[self.p.nrows()..]
    }

    /// P = M2^T Q1 M2 of the last `prepare`.
    pub fn p(&self) -> MatRef<'_, f64> {
        self.p.as_ref()
    }

    /// B = M1 Ltau of the last `prepare`.
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }

    /// G = M1 H4 of the last `prepare`.
    pub fn g(&self) -> MatRef<'_, f64> {
        self.g.as_ref()
    }
}

/// One sample of the robust law's weight states, after the torque has been applied (allocation-free):
///
/// - `x_w3_next = A3 x_w3 + B3 tau_applied` (W3 fed the applied torque, exactly like W2 in (6.2));
/// - `x_w4_next = A4 x_w4` (W4 fed zero: the worst-case s is not fed back).
///
/// `tau_applied` is the torque actually applied at sample k (n entries, after saturation).
///
/// **W3.** The bullet under (3.73) drives x_w3 with the tracking error M2 (r_k - M1 y_k), but in
/// the game itself W3 weighs the torque: z_w3 = H3 tau + Gamma3 x_w3 (3.81), (3.82), (3.85), and
/// Q2 + Q3 sits in the torque block of (3.72)/(3.87). H3 and Gamma3 predict W3's output over the
/// horizon from its state only if that state has been driven by the same signal, the torque; as
/// for W2 in (6.2) that is the torque actually applied (docs/design.md, "Control": the weight
/// states see the applied torque).
///
/// **W4 (zero input; the choice and why).** The bullet under (3.73) writes
/// `(x_w4)_{k+1} = A_w4 (x_w4)_k + B_w4 s_k`, without saying which s. In the game s is a
/// maximizing player of the same kind as r: "min over tau, max over r, s" of (3.83)-(3.84), and
/// (3.82) adds W4's output H4 s + Gamma4 x_w4 to the predicted output as a hypothetical additive
/// uncertainty. Section 6.1, which the Chapter 6 introduction says carries over to the robust law
/// ("implementation details for the robust control ... are similar"), drives every weight state
/// with a signal that actually occurred at sample k: x_w1 with the measured error
/// N2 (r_k - N1 y_k) (6.1), built from the actual reference r_k and never from the worst-case r
/// the same game computes at every sample (that one is discarded), and x_w2 with the applied
/// torque tau_k (6.2). By the same rule s_wc, the adversary's hypothesis, is discarded too; the
/// uncertainty that actually entered is not measured, and under the nominal (least-squares)
/// predictor its expected value is zero, so W4 is fed zero. Section 6.1's "if previous states of
/// W1 and W2 are unknown then x_w1 and x_w2 can initially be assigned the value of 0" gives the
/// initial value; from x_w4 = 0 the state stays 0 and the Gamma4 x_w4 terms of the law vanish,
/// while W4's dynamics still shape the uncertainty within the horizon through H4 (and so enter
/// gamma_min_Delta and tau). A nonzero initial x_w4 decays with A4 (W4 stable).
///
/// Feeding the first block of s_wc instead (receding horizon, like tau) would put an uncertainty
/// the plant never produced into later predictions, y = yhat + Gamma4 x_w4: for a slowly varying
/// s_wc, x_w4 tends to (I - A4)^-1 B4 s_wc and the controller compensates a phantom output offset;
/// and it closes a loop x_w4 -> s_wc -> x_w4 inside the controller that nothing in Theorem 3.3
/// keeps stable. (An estimate of the realized s from the one-step prediction error through
/// D4^-1 would follow (6.1) more closely still; it is not done here.)
pub fn advance_robust_weight_states(
    w3: &StateSpace,
    w4: &StateSpace,
    tau_applied: &[f64],
    x_w3: &[f64],
    x_w4: &[f64],
    x_w3_next: &mut [f64],
    x_w4_next: &mut [f64],
) {
    assert_eq!(tau_applied.len(), w3.inputs(), "W3 inputs: the n applied torques");
    assert_eq!((x_w3.len(), x_w3_next.len()), (w3.states(), w3.states()), "x_w3 length");
    assert_eq!((x_w4.len(), x_w4_next.len()), (w4.states(), w4.states()), "x_w4 length");
    for (r, nx) in x_w3_next.iter_mut().enumerate() {
        let ax: f64 = x_w3.iter().enumerate().map(|(c, x)| w3.a[(r, c)] * x).sum();
        let bu: f64 = tau_applied.iter().enumerate().map(|(c, u)| w3.b[(r, c)] * u).sum();
        *nx = ax + bu;
    }
    for (r, nx) in x_w4_next.iter_mut().enumerate() {
        *nx = x_w4.iter().enumerate().map(|(c, x)| w4.a[(r, c)] * x).sum();
    }
}

/// (3.94) literally (with Ltau^T): sqrt(lambda_max[(I + N4) (P^-1 + B Q23^-1 B^T)^-1]),
/// N4 = M1 Q4 M1^T supplied by the caller (the thesis' Q4 = H4^T H4, or H4 H4^T); needs P
/// invertible and I + N4 positive definite (then the product has real eigenvalues, those of
/// C^T X C with I + N4 = C C^T).
pub fn gamma_min_delta_literal(p: MatRef<'_, f64>, b: MatRef<'_, f64>, q23: MatRef<'_, f64>, n4: MatRef<'_, f64>) -> f64 {
    let ip = identity(p.nrows());
    let pinv = p.partial_piv_lu().solve(&ip);
    let inner = &pinv + b * q23.partial_piv_lu().solve(b.transpose().to_owned());
    let x = inner.partial_piv_lu().solve(&ip);
    let s = (&ip + n4 + (&ip + n4).transpose()) * 0.5;
    let c = s.llt(Side::Lower).expect("I + M1 Q4 M1^T > 0");
    let cl = c.L();
    sym_eigs((cl.transpose() * &x * cl).as_ref()).last().copied().unwrap_or(0.0).sqrt()
}

/// A weight that is identically zero (H = 0, Gamma = 0) with ny outputs, nu inputs and nx states over horizon i:
/// "no W3" or "no W4".
pub fn zero_horizon_weight(ny: usize, nu: usize, nx: usize, horizon: usize) -> HorizonWeight {
    HorizonWeight {
        horizon,
        h: Mat::zeros(ny * horizon, nu * horizon),
        gamma: Mat::zeros(ny * horizon, nx),
        q: Mat::zeros(nu * horizon, nu * horizon),
        h_t_gamma: Mat::zeros(nu * horizon, nx),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::synthesis::hinf::tests::{cond, rel_err, Problem, Rng};
    use crate::synthesis::hinf::{self, HinfWorkspace};
    use crate::synthesis::max_abs;
    use crate::weights::{diagonal_weight, torque_weight, ChannelWeight, WeightDesign};

    fn uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * 0.5 * (rng.vec(1)[0] + 1.0)
    }

    fn first_order(rng: &mut Rng) -> ChannelWeight {
        ChannelWeight::FirstOrder {
            gain: uniform(rng, 0.5, 2.0),
            zero: Some(uniform(rng, 1.0, 10.0)),
            pole: uniform(rng, 0.5, 20.0),
        }
    }

    /// H, Gamma scaled by eps (Q and H^T Gamma by eps^2).
    fn scaled(hw: &HorizonWeight, eps: f64) -> HorizonWeight {
        HorizonWeight {
            horizon: hw.horizon,
            h: &hw.h * eps,
            gamma: &hw.gamma * eps,
            q: &hw.q * (eps * eps),
            h_t_gamma: &hw.h_t_gamma * (eps * eps),
        }
    }

    /// A random hinf problem (2R arm) plus random W3 (n -> n on tau) and W4 (3n -> 3n, s to y).
    pub(crate) struct RobustProblem {
        pub(crate) base: Problem,
        hw3: HorizonWeight,
        hw4: HorizonWeight,
        x_w3: Vec<f64>,
        x_w4: Vec<f64>,
    }

    impl RobustProblem {
        pub(crate) fn random(rng: &mut Rng, i: usize) -> Self {
            let n = 2;
            let base = Problem::random(rng, i);
            let w3 = torque_weight(n, first_order(rng), 0.01).unwrap();
            let ch4: Vec<ChannelWeight> = (0..3 * n).map(|_| first_order(rng)).collect();
            let w4 = diagonal_weight(&ch4, 0.01).unwrap();
            let hw3 = HorizonWeight::new(&w3, i);
            let hw4 = HorizonWeight::new(&w4, i);
            let x_w3 = rng.vec(w3.states());
            let x_w4 = rng.vec(w4.states());
            Self { base, hw3, hw4, x_w3, x_w4 }
        }

        pub(crate) fn inputs(&self) -> RobustInputs<'_> {
            RobustInputs { base: self.base.inputs(), hw3: &self.hw3, hw4: &self.hw4, x_w3: &self.x_w3, x_w4: &self.x_w4 }
        }

        fn with_scaled_w3_w4(&self, e3: f64, e4: f64) -> Self {
            Self {
                base: self.base.clone(),
                hw3: scaled(&self.hw3, e3),
                hw4: scaled(&self.hw4, e4),
                x_w3: self.x_w3.clone(),
                x_w4: self.x_w4.clone(),
            }
        }
    }

    /// cond(A_f), A_f = B^T P B + Q2 + Q3: what the Schur complements' rounding scales with.
    fn cond_af(inp: &RobustInputs<'_>) -> f64 {
        let (p, b, _, q23) = p_b_g_q23(inp);
        cond((b.transpose() * &p * &b + &q23).as_ref())
    }

    fn all(sol: &RobustSolution) -> Vec<f64> {
        sol.r.iter().chain(&sol.s).chain(&sol.tau).copied().collect()
    }

    #[test]
    fn stationarity_system_from_the_cost_equals_3_87_and_3_88() {
        let mut rng = Rng::new(0xA076_1D64_78BD_642F);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            let pr = RobustProblem::random(&mut rng, i);
            let inp = pr.inputs();
            let gamma = 1.7;
            let (l1, l2) = robust_game(&inp).stationarity(gamma);
            let (p, b, g, q23) = p_b_g_q23(&inp);
            let l1b = assemble_l1_delta(p.as_ref(), b.as_ref(), g.as_ref(), q23.as_ref(), gamma);
            let l2b = assemble_l2_delta(&inp, p.as_ref(), b.as_ref(), g.as_ref());
            // The same products summed in another order: entrywise rounding <= (inner size) eps
            // |A||B|, far below 1e-12 of the largest entry for these sizes (< 200 terms).
            let e1 = max_abs((&l1 - &l1b).as_ref()) / max_abs(l1.as_ref());
            let e2 = max_abs((&l2 - &l2b).as_ref()) / max_abs(l2.as_ref());
            assert!(e1 < 1e-12 && e2 < 1e-12, "i = {i}: L1D {e1:e}, L2D {e2:e}");
            worst = worst.max(e1).max(e2);
        }
        println!("E^T E blocks vs (3.87)/(3.88): worst rel diff {worst:.2e}");
    }

    #[test]
    fn saddle_inertia_around_gamma_min_delta() {
        let mut rng = Rng::new(0xD1B5_4A32_D192_ED03);
        for i in 3..=5 {
            for _ in 0..3 {
                let pr = RobustProblem::random(&mut rng, i);
                let inp = pr.inputs();
                let gs = gamma_min_delta(&inp).unwrap();
                let (gmin, smax) = (gs.gamma_min_delta, gs.sqrt_lambda_max_pw);
                let lay = robust_layout(&inp);
                let (nd, nt) = (lay.len("r") + lay.len("s"), lay.len("tau"));
                // X <= P, so gamma_min_Delta <= the min-max bound; 1e-12 covers both SVDs' rounding.
                assert!(gmin <= smax * (1.0 + 1e-12), "{gmin} > {smax}");
                let g2 = gmin * gmin;
                let caf = cond_af(&inp);
                assert!(caf < 1e4, "cond(A_f) = {caf:e}");
                let above = robust_game(&inp).inertia(1.01 * gmin);
                let below = robust_game(&inp).inertia(0.99 * gmin);
                // schur_max = gamma_min_Delta^2 - gamma^2 exactly: -0.0201 / +0.0199 gamma_min_Delta^2.
                // Its rounding (~ eps ||P|| cond(A_f), cond(A_f) < 1e4 here) is below 1e-6 of g2.
                assert!(((above.schur_max / g2) + 0.0201).abs() < 1e-6, "{above:?}");
                assert!(((below.schur_max / g2) - 0.0199).abs() < 1e-6, "{below:?}");
                assert!(above.a3_min > 0.0 && below.a3_min > 0.0);
                // Lemma 3.5 one block at a time: (3.79) and (3.80) both hold above.
                assert!(above.last_schur_max < 0.0 && above.first_schur_max < 0.0, "{above:?}");
                // Below, (3.79)-(3.80) fail: the Schur complement has a positive eigenvalue.
                assert!(below.last_schur_max > 0.0 || below.first_schur_max > 0.0, "{below:?}");
                // Inertia of L1D (Haynsworth): exactly nt positive, nd negative above; one more
                // positive below. l1_min_rel > 1e-10 means no count is decided by rounding (~1e-14).
                assert_eq!((above.l1_positive, above.l1_negative), (nt, nd), "{above:?}");
                assert!(below.l1_positive > nt, "{below:?}");
                assert!(above.l1_min_rel > 1e-10 && below.l1_min_rel > 1e-10, "{above:?} {below:?}");
                // The true min-max saddle at robust_gamma: every condition.
                let gamma = robust_gamma(&gs, 1.1);
                let mm = robust_game(&inp).inertia(gamma);
                assert!(mm.disturbance_max < 0.0 && mm.schur_max < 0.0 && mm.a3_min > 0.0 && mm.torque_min > 0.0, "{mm:?}");
                assert_eq!((mm.l1_positive, mm.l1_negative), (nt, nd));
                // Between gamma_min_Delta and the min-max bound: only the max-min point; the closed
                // form refuses it.
                if 1.01 * gmin < smax * (1.0 - 1e-9) {
                    assert!(above.disturbance_max > 0.0);
                    assert!(matches!(robust_closed_form(&inp, 1.01 * gmin), Err(SynthesisError::NotPositiveDefinite { .. })));
                }
                println!(
                    "i = {i}: gamma_min_D {gmin:.4e}, min-max bound {smax:.4e}, schur@1.01 {:.4e} g2, schur@0.99 {:.4e} g2, \
                     L1D inertia above ({}, {}), below ({}, {}), min |eig|/max {:.1e}/{:.1e}",
                    above.schur_max / g2,
                    below.schur_max / g2,
                    above.l1_positive,
                    above.l1_negative,
                    below.l1_positive,
                    below.l1_negative,
                    above.l1_min_rel,
                    below.l1_min_rel
                );
            }
        }
    }

    /// gamma_min (3.29) and sqrt(lambda_max P) of the hinf law on the same problem.
    fn hinf_gammas(pr: &RobustProblem, i: usize) -> (f64, f64) {
        let mut ws = HinfWorkspace::new(2, 2, i, pr.base.w.w1.states(), pr.base.w.w2.states());
        ws.prepare(&pr.base.inputs()).unwrap()
    }

    #[test]
    fn theorem_3_4_gamma_min_delta_exceeds_gamma_min_and_meets_it_in_the_limit() {
        let mut rng = Rng::new(0x0123_4567_89AB_CDEF);
        let mut min_gap = f64::INFINITY;
        for i in 3..=5 {
            for _ in 0..4 {
                let pr = RobustProblem::random(&mut rng, i);
                let (gmin, smax_p) = hinf_gammas(&pr, i);
                let gs = gamma_min_delta(&pr.inputs()).unwrap();
                // Theorem 3.4 on random problems, and the same for the min-max bounds (S >= I).
                let gap = gs.gamma_min_delta / gmin - 1.0;
                assert!(gap > 1e-6, "i = {i}: gamma_min_D {} vs gamma_min {gmin}", gs.gamma_min_delta);
                assert!(gs.sqrt_lambda_max_pw > smax_p);
                min_gap = min_gap.min(gap);
                // Each term alone raises it (strict generically): W3 only, W4 only.
                let w3 = gamma_min_delta(&pr.with_scaled_w3_w4(1.0, 0.0).inputs()).unwrap().gamma_min_delta;
                let w4 = gamma_min_delta(&pr.with_scaled_w3_w4(0.0, 1.0).inputs()).unwrap().gamma_min_delta;
                assert!(w3 > gmin * (1.0 + 1e-9) && w4 > gmin * (1.0 + 1e-9), "{gmin} {w3} {w4}");
                // The limit: W3 = W4 = 0 gives gamma_min exactly (same factorizations up to a zero
                // block; SVD rounding is eps-relative for sigma_max, Cholesky solves ~ cond(Lx) eps).
                let g0 = gamma_min_delta(&pr.with_scaled_w3_w4(0.0, 0.0).inputs()).unwrap();
                assert!((g0.gamma_min_delta - gmin).abs() < 1e-12 * gmin, "{} vs {gmin}", g0.gamma_min_delta);
                assert!((g0.sqrt_lambda_max_pw - smax_p).abs() < 1e-12 * smax_p);
                // ... approached quadratically: Q3 and G G^T scale with eps^2.
                let gaps: Vec<f64> = [1e-1, 1e-2, 1e-3]
                    .iter()
                    .map(|&eps| {
                        let g = gamma_min_delta(&pr.with_scaled_w3_w4(eps, eps).inputs()).unwrap().gamma_min_delta;
                        g / gmin - 1.0
                    })
                    .collect();
                let (q1, q2) = (gaps[0] / gaps[1], gaps[1] / gaps[2]);
                // At eps = 1e-3 the gap is ~1e-7 relative, 1e8 times the rounding: ratios are
                // 100 (1 + O(eps^2)); 1e-1 still carries an O(1e-2) correction.
                assert!((q2 - 100.0).abs() < 1.0 && (q1 - 100.0).abs() < 20.0, "gaps {gaps:?}");
                println!("i = {i}: gamma_min {gmin:.5e}, gamma_min_D {:.5e} (+{:.2}%), W3 only {w3:.5e}, W4 only {w4:.5e}, gap at eps = 1e-1/-2/-3: {gaps:?}", gs.gamma_min_delta, 100.0 * gap);
            }
        }
        println!("smallest relative gap gamma_min_D / gamma_min - 1 over the problems: {min_gap:.3e}");
    }

    #[test]
    fn gamma_min_delta_safe_form_equals_3_94_with_h4_h4t_not_the_thesis_q4() {
        let mut rng = Rng::new(0x6C62_272E_07BB_0142);
        let (mut worst, mut min_thesis_off, mut worst_at_safe) = (0.0f64, f64::INFINITY, 0.0f64);
        for i in 3..=5 {
            for _ in 0..3 {
                let pr = RobustProblem::random(&mut rng, i);
                let inp = pr.inputs();
                let gs = gamma_min_delta(&inp).unwrap();
                let (p, b, g, q23) = p_b_g_q23(&inp);
                let cp = cond(p.as_ref());
                // (3.94) inverts P: rounding ~ cond(P) eps < 1e-10 with cond(P) < 1e6 (asserted); 1e-8.
                assert!(cp < 1e6, "cond(P) = {cp:e}");
                let h4 = pr.hw4.h.as_ref();
                let m1 = inp.base.m1;
                let n4_right = &g * g.transpose(); // M1 H4 H4^T M1^T
                let n4_thesis = m1 * (h4.transpose() * h4) * m1.transpose(); // M1 Q4 M1^T, Q4 = H4^T H4
                let lit = gamma_min_delta_literal(p.as_ref(), b.as_ref(), q23.as_ref(), n4_right.as_ref());
                let e = (gs.gamma_min_delta - lit).abs() / lit;
                assert!(e < 1e-8, "safe {} vs (3.94) {lit}: {e:e}", gs.gamma_min_delta);
                worst = worst.max(e);
                // The thesis' Q4 = H4^T H4 for a dynamic W4 (H4 lower-triangular Toeplitz, not normal):
                // its value is not where the saddle conditions change (schur_max != 0 there), while
                // at the safe value schur_max = 0 to rounding.
                let th = gamma_min_delta_literal(p.as_ref(), b.as_ref(), q23.as_ref(), n4_thesis.as_ref());
                let off = (th - gs.gamma_min_delta).abs() / gs.gamma_min_delta;
                let caf = cond_af(&inp);
                assert!(caf < 1e4, "cond(A_f) = {caf:e}");
                let at_safe = robust_game(&inp).inertia(gs.gamma_min_delta).schur_max / gs.gamma_min_delta.powi(2);
                let at_thesis = robust_game(&inp).inertia(th).schur_max / (th * th);
                // at_safe is rounding: eigenvalues of a Schur complement formed with an LU of A_f,
                // ~ eps cond(A_f) (cond(A_f) < 1e4 here), so < 1e-11 (measured below 1e-14); the
                // thesis' point must be 100 times further from the crossing than that bound.
                assert!(at_safe.abs() < 1e-11, "{at_safe:e}");
                assert!(off > 1e-9 && at_thesis.abs() > 1e-9, "thesis Q4: off {off:e}, schur {at_thesis:e}");
                worst_at_safe = worst_at_safe.max(at_safe.abs());
                min_thesis_off = min_thesis_off.min(off);
                // A W4 dominated by its dynamics (strictly proper low pass, feedthrough ~ dt/2): the
                // thesis' Q4 is far off.
                let ch: Vec<ChannelWeight> = (0..6)
                    .map(|_| ChannelWeight::FirstOrder {
                        gain: uniform(&mut rng, 10.0, 100.0),
                        zero: None,
                        pole: uniform(&mut rng, 5.0, 50.0),
                    })
                    .collect();
                let mut lp = pr.with_scaled_w3_w4(1.0, 1.0);
                let w4 = diagonal_weight(&ch, 0.01).unwrap();
                lp.hw4 = HorizonWeight::new(&w4, i);
                lp.x_w4 = rng.vec(w4.states());
                let lpi = lp.inputs();
                let gl = gamma_min_delta(&lpi).unwrap().gamma_min_delta;
                let (p, b, g, q23) = p_b_g_q23(&lpi);
                let h4 = lp.hw4.h.as_ref();
                let n4r = &g * g.transpose();
                let n4t = m1 * (h4.transpose() * h4) * m1.transpose();
                let lr = gamma_min_delta_literal(p.as_ref(), b.as_ref(), q23.as_ref(), n4r.as_ref());
                let lt = gamma_min_delta_literal(p.as_ref(), b.as_ref(), q23.as_ref(), n4t.as_ref());
                let sch = robust_game(&lpi).inertia(lt).schur_max / (lt * lt);
                assert!((gl - lr).abs() < 1e-8 * lr, "low-pass W4: safe {gl} vs (3.94) {lr}");
                assert!(sch.abs() > 1e-9, "{sch:e}");
                println!("i = {i}: low-pass W4: safe {gl:.6e} = (3.94) H4 H4^T {lr:.6e}; thesis Q4 {lt:.6e} ({:+.2e} rel, schur there {sch:+.2e} g^2)", (lt - gl) / gl);
                // (3.73) as printed, without the inverse on P: another number again.
                let ip = Mat::<f64>::identity(p.nrows(), p.nrows());
                let x73 = (&p + &b * q23.partial_piv_lu().solve(b.transpose().to_owned())).partial_piv_lu().solve(&ip);
                let g73 = sym_eigs((((&ip + &n4_thesis) * &x73 + ((&ip + &n4_thesis) * &x73).transpose()) * 0.5).as_ref());
                println!(
                    "i = {i}: safe {:.6e}, (3.94) H4 H4^T {lit:.6e}, (3.94) thesis Q4 {th:.6e} ({:+.2e} rel, schur there {at_thesis:+.2e} g^2), \
                     (3.73) as printed ~{:.3e} (symmetrized)",
                    gs.gamma_min_delta,
                    (th - gs.gamma_min_delta) / gs.gamma_min_delta,
                    g73.last().unwrap().max(0.0).sqrt()
                );
            }
        }
        println!(
            "safe vs (3.94): worst rel diff {worst:.2e}; schur at the safe value <= {worst_at_safe:.2e} g^2; \
             thesis Q4 (random W4) off by at least {min_thesis_off:.2e}"
        );
    }

    #[test]
    fn static_symmetric_w4_makes_the_thesis_q4_right() {
        // W4 = diag(constant gains): H4 = I (x) D4 is symmetric block diagonal, H4 H4^T = H4^T H4.
        let mut rng = Rng::new(0x1405_7B7E_F767_814F);
        let i = 4;
        let mut pr = RobustProblem::random(&mut rng, i);
        let ch: Vec<ChannelWeight> = (0..6).map(|_| ChannelWeight::Constant { gain: uniform(&mut rng, 0.5, 2.0) }).collect();
        pr.hw4 = HorizonWeight::new(&diagonal_weight(&ch, 0.01).unwrap(), i);
        pr.x_w4 = vec![];
        let inp = pr.inputs();
        let gs = gamma_min_delta(&inp).unwrap();
        let (p, b, _, q23) = p_b_g_q23(&inp);
        let h4 = pr.hw4.h.as_ref();
        let n4_thesis = inp.base.m1 * (h4.transpose() * h4) * inp.base.m1.transpose();
        let th = gamma_min_delta_literal(p.as_ref(), b.as_ref(), q23.as_ref(), n4_thesis.as_ref());
        // As above: cond(P) eps rounding of (3.94), 1e-8.
        assert!((th - gs.gamma_min_delta).abs() < 1e-8 * th, "{th} vs {}", gs.gamma_min_delta);
    }

    #[test]
    fn without_w3_and_w4_the_robust_law_is_the_hinf_law() {
        let mut rng = Rng::new(0x3C6E_F372_FE94_F82B);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            for _ in 0..3 {
                let full = RobustProblem::random(&mut rng, i);
                // W3 = W4 = 0 with their states kept (and nonzero): they must drop out.
                let pr = full.with_scaled_w3_w4(0.0, 0.0);
                let inp = pr.inputs();
                let gs = gamma_min_delta(&inp).unwrap();
                let gamma = robust_gamma(&gs, 1.1);
                let (r_h, tau_h) = hinf::closed_form(&inp.base, gamma).unwrap();
                let (r_hd, tau_hd) = hinf::direct_solve(&inp.base, gamma);
                let cf = robust_closed_form(&inp, gamma).unwrap();
                let ds = robust_direct_solve(&inp, gamma).unwrap();
                let (p, b) = hinf::p_and_b(&inp.base);
                let c1 = cond(hinf::assemble_l1(p.as_ref(), b.as_ref(), inp.base.hw2.q.as_ref(), gamma).as_ref());
                // Same mathematics, different operation order: size cond(L1) eps < 1e-9 for cond < 1e5.
                assert!(c1 < 1e5, "cond(L1) = {c1:e}");
                let errs = [rel_err(&cf.tau, &tau_h), rel_err(&cf.r, &r_h), rel_err(&ds.tau, &tau_hd), rel_err(&ds.r, &r_hd)];
                assert!(errs.iter().all(|&e| e < 1e-9), "i = {i}: {errs:?}");
                // s is decoupled (its block is -gamma^2 I, its right-hand side G^T (..) = 0): exactly zero
                // in the closed form, rounding-level in the LU solve.
                assert!(cf.s.iter().all(|&x| x == 0.0), "{:?}", cf.s);
                let smax = ds.s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let tmax = ds.tau.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(smax <= 1e-12 * tmax, "s = {smax:e}");
                worst = errs.iter().fold(worst, |m, &e| m.max(e));
            }
        }
        println!("robust with W3 = W4 = 0 vs hinf: worst rel err {worst:.2e}");
    }

    /// Problems for the workspace tests: random ones for i = 3..=6 and the prototype W1, W2 at i = 10.
    fn workspace_problems(seed: u64) -> Vec<(usize, RobustProblem)> {
        let mut rng = Rng::new(seed);
        let mut out = Vec::new();
        for i in 3..=6 {
            for _ in 0..3 {
                out.push((i, RobustProblem::random(&mut rng, i)));
            }
        }
        let mut pr = RobustProblem::random(&mut rng, 10);
        pr.base.w = WeightDesign::default().build(2, 0.01, 10).unwrap();
        pr.base.x_w1 = rng.vec(pr.base.w.w1.states());
        pr.base.x_w2 = rng.vec(pr.base.w.w2.states());
        out.push((10, pr));
        out
    }

    fn ws_all(ws: &RobustWorkspace) -> Vec<f64> {
        ws.r_wc().iter().chain(ws.s_wc()).chain(ws.tau()).copied().collect()
    }

    #[test]
    fn workspace_equals_closed_form_and_direct_solve() {
        // Tolerances: the workspace and robust_closed_form evaluate the same formulas in another
        // operation order (and F as I + P W Aw^-1 W^T instead of g^-2 Q~D S + I), robust_direct_solve
        // is an LU of L1D; all are backward stable, so the normwise forward errors are
        // <= c size eps cond(L1D), c = 10 for the max norm (as the prototype test above). For the
        // random problems cond(L1D) < 1e5 (asserted) also gives the fixed 1e-9 of the tests above.
        let mut worst = [0.0f64; 3]; // vs closed form, vs direct solve, gammas
        let mut worst_ratio = 0.0f64;
        for (i, pr) in workspace_problems(0x2545_F491_4F6C_DD1D) {
            let inp = pr.inputs();
            let mut ws = RobustWorkspace::for_inputs(&inp);
            let gs = ws.prepare(&inp).unwrap();
            // gamma bounds: the same matrices through matmul instead of the operators; sigma_max is
            // eps-relative, the triangular solve with Lx adds ~ cond(Lx) eps (cond(Lx) = sqrt(cond(I + K K^T))).
            let gr = gamma_min_delta(&inp).unwrap();
            let eg = ((gs.gamma_min_delta - gr.gamma_min_delta) / gr.gamma_min_delta)
                .abs()
                .max(((gs.sqrt_lambda_max_pw - gr.sqrt_lambda_max_pw) / gr.sqrt_lambda_max_pw).abs());
            assert!(eg < 1e-12, "i = {i}: gammas {gs:?} vs {gr:?}");
            let gamma = robust_gamma(&gs, 1.1);
            ws.solve_at(&inp, gamma).unwrap();
            let cf = robust_closed_form(&inp, gamma).unwrap();
            let ds = robust_direct_solve(&inp, gamma).unwrap();
            let (l1, _) = robust_game(&inp).stationarity(gamma);
            let c1 = cond(l1.as_ref());
            let unit = l1.nrows() as f64 * f64::EPSILON * c1;
            let bound = 10.0 * unit;
            if i < 10 {
                assert!(c1 < 1e5, "i = {i}: cond(L1D) = {c1:e}");
            }
            let got = ws_all(&ws);
            let e_cf = rel_err(&got, &all(&cf));
            let e_ds = rel_err(&got, &all(&ds));
            let blocks =
                [rel_err(ws.tau(), &ds.tau), rel_err(ws.r_wc(), &ds.r), rel_err(ws.s_wc(), &ds.s), rel_err(ws.tau(), &cf.tau)];
            println!(
                "i = {i}: cond(L1D) {c1:.2e}, [r; s; tau] vs closed form {e_cf:.2e}, vs direct {e_ds:.2e} \
                 (tau {:.2e}, r {:.2e}, s {:.2e}), bound {bound:.2e}; gammas {eg:.1e}",
                blocks[0], blocks[1], blocks[2]
            );
            assert!(e_cf < bound && e_ds < bound, "i = {i}: {e_cf:e} {e_ds:e}, bound {bound:e}");
            assert!(blocks[0] < bound && blocks[3] < bound, "i = {i}: tau {blocks:?}");
            // Reuse gives the same numbers (no stale state).
            ws.prepare(&inp).unwrap();
            ws.solve_at(&inp, gamma).unwrap();
            assert_eq!(ws_all(&ws), got);
            worst = [worst[0].max(e_cf), worst[1].max(e_ds), worst[2].max(eg)];
            worst_ratio = worst_ratio.max(e_cf / unit).max(e_ds / unit);
        }
        println!(
            "RobustWorkspace: worst rel err vs closed form {:.2e}, vs direct solve {:.2e}, gammas {:.2e}; \
             worst err / (size eps cond(L1D)) {worst_ratio:.2e}",
            worst[0], worst[1], worst[2]
        );
    }

    #[test]
    fn workspace_refuses_gamma_below_the_min_max_bound_and_keeps_its_solution() {
        let mut rng = Rng::new(0x9FB2_1C65_1E98_DF25);
        let pr = RobustProblem::random(&mut rng, 4);
        let inp = pr.inputs();
        let mut ws = RobustWorkspace::for_inputs(&inp);
        let gs = ws.prepare(&inp).unwrap();
        ws.solve_at(&inp, robust_gamma(&gs, 1.1)).unwrap();
        let good = ws_all(&ws);
        // Just below the min-max bound gamma^2 I - W^T P W is indefinite; so is it at NaN.
        for gamma in [0.999 * gs.sqrt_lambda_max_pw, 0.0, f64::NAN] {
            let err = ws.solve_at(&inp, gamma).unwrap_err();
            assert!(matches!(err, SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - W^T P W" }), "{gamma}: {err:?}");
            assert!(matches!(robust_closed_form(&inp, gamma), Err(SynthesisError::NotPositiveDefinite { .. })));
            assert_eq!(ws_all(&ws), good);
        }
    }

    #[test]
    #[should_panic(expected = "needs a successful prepare first")]
    fn workspace_solve_at_before_prepare_panics() {
        let mut rng = Rng::new(0x94D0_49BB_1331_11EB);
        let pr = RobustProblem::random(&mut rng, 3);
        let inp = pr.inputs();
        let _ = RobustWorkspace::for_inputs(&inp).solve_at(&inp, 1e3);
    }

    /// Allocations counted by `count` (the current thread's allocation counter of the test binary's
    /// global allocator) during three rounds of `prepare` + `solve_at` (plus a refused `solve_at`),
    /// after one warm-up round (faer's per-thread matmul scratch), on the prototype weights at
    /// i = 10; the probe Vec shows that the counter is live.
    /// The counter is `hinf::tests::ALLOCS`, of the lib test binary's only `#[global_allocator]`
    /// (measured 0; 3 with one deliberate `to_owned()` in `solve_at`).
    pub(crate) fn workspace_allocations(count: &dyn Fn() -> usize) -> usize {
        let (_, pr) = workspace_problems(0x3C6E_F372_FE94_F82B).pop().unwrap();
        let inp = pr.inputs();
        let mut ws = RobustWorkspace::for_inputs(&inp);
        let gs = ws.prepare(&inp).unwrap();
        let gamma = robust_gamma(&gs, 1.1);
        ws.solve_at(&inp, gamma).unwrap();
        let before = count();
        for _ in 0..3 {
            let gs = ws.prepare(&inp).unwrap();
            ws.solve_at(&inp, robust_gamma(&gs, 1.1)).unwrap();
            // The failing path too (Cholesky refusal).
            assert!(ws.solve_at(&inp, 0.5 * gs.sqrt_lambda_max_pw).is_err());
        }
        let after = count();
        let probe = std::hint::black_box(vec![0u8; 16]);
        assert_eq!(count(), after + 1, "the allocation counter is not live");
        drop(probe);
        after - before
    }

    #[test]
    fn workspace_prepare_and_solve_at_do_not_allocate() {
        assert_eq!(workspace_allocations(&|| crate::synthesis::hinf::tests::ALLOCS.with(|c| c.get())), 0);
    }

    #[test]
    fn advance_feeds_w3_the_applied_torque_and_w4_zero() {
        let mut rng = Rng::new(0xBF58_476D_1CE4_E5B9);
        let w3 = torque_weight(2, first_order(&mut rng), 0.01).unwrap();
        let ch4: Vec<ChannelWeight> = (0..6).map(|_| first_order(&mut rng)).collect();
        let w4 = diagonal_weight(&ch4, 0.01).unwrap();
        let (x3, x4, tau) = (rng.vec(w3.states()), rng.vec(w4.states()), rng.vec(2));
        let (mut n3, mut n4) = (vec![0.0; x3.len()], vec![0.0; x4.len()]);
        advance_robust_weight_states(&w3, &w4, &tau, &x3, &x4, &mut n3, &mut n4);
        // The same as one step of each weight, W3 with input tau, W4 with input 0 (same sums, same order).
        let mut s3 = w3.zero_state();
        s3.x.copy_from_slice(&x3);
        w3.step(&mut s3, &tau, &mut vec![0.0; w3.outputs()]);
        let mut s4 = w4.zero_state();
        s4.x.copy_from_slice(&x4);
        w4.step(&mut s4, &[0.0; 6], &mut vec![0.0; w4.outputs()]);
        assert!(rel_err(&n3, &s3.x) < 1e-15 && rel_err(&n4, &s4.x) < 1e-15, "{n3:?} {:?} / {n4:?} {:?}", s3.x, s4.x);
        // From zero, x_w4 stays zero whatever the torque.
        let z4 = vec![0.0; x4.len()];
        advance_robust_weight_states(&w3, &w4, &tau, &x3, &z4, &mut n3, &mut n4);
        assert!(n4.iter().all(|&x| x == 0.0));
    }
}
