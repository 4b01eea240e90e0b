//! Optimal damping of the DLS inverse (thesis Section 6.3, Theorem 6.1), in the working
//! formulation (docs/design.md, "Optimal damping").
//!
//! **The game.** Theorem 3.1's ([`super::hinf`]) with a third weighted output on the predicted
//! joint velocity against a disturbance l (n i) (6.24):
//! z3 = H3 (l - S_d yhat_f) + Gamma3 x_w3, yhat_f = Lw w_p + Ltau tau, S_d (6.14) the qdot rows of
//! y over the horizon, and J = |z1|^2 + |z2|^2 + |z3|^2 - gamma^2 (|r|^2 + |l|^2) (6.27), the
//! torque minimizing, r and l maximizing. Its stationarity conditions are
//! L1d [l; r; tau] = -L2d [w_p; x_w1; x_w2; x_w3; v] (6.32) with L1d exactly as printed under
//! (6.16) and L2d as printed there except one sign: the (r, w_p) block is -M2^T Q1 M2 M1 Lw, as
//! in (3.50) (the thesis prints +), plus the known column v of the working formulation.
//!
//! **Closed form.** z3 has the shape of z1 with H3 for H1 M2, S_d for M1 and no known reference:
//! stacking the two disturbance channels, r' = [r; l], M1' = [M1; S_d], M2' = blkdiag(M2, I),
//! H1' = blkdiag(H1, H3), Gamma1' x_w1' = [Gamma1 x_w1; Gamma3 x_w3], v' = [v; 0], turns the game
//! into Theorem 3.1's on the stacked channel. [`DampingWorkspace`] therefore runs the closed form
//! (3.64) of [`HinfWorkspace`] on the stacked inputs: tau_opt_d (6.16) and l_wc (6.21) come out of
//! one solve, and the gamma_min of that solve is the max-min bound of the whole game (both
//! maximizers, after the torque is eliminated).
//!
//! With a static W3 = g I (the controller's), l can also be eliminated on its own: it adds
//! c |t3 + B3 tau|^2 to the torque's cost (c = gamma^2 g^2 / (gamma^2 - g^2), B3 = S_d Ltau,
//! t3 = S_d Lw w_p) and l_wc = -g^2 / (gamma^2 - g^2) (t3 + B3 tau).
//! [`HinfWorkspace::set_velocity_weight`] carries that term at the cost of Theorem 3.1, and a
//! test checks it against the stacked form.
//!
//! **gamma_min_d.** (6.19) is the bound of the r block alone, with the torque's Hessian grown by
//! Ltau^T S_d^T Q3 S_d Ltau; the true max-min bound also asks the l block, and is never smaller
//! ([`gamma_min_d_thesis`] and the tests). Both exceed gamma_min of Theorem 3.1 (6.22).
//!
//! **lambda.** (6.12) writes the damping as l + lambda l = Delta_d + qdot, which would scale the
//! joint velocity by 1/(1 + lambda); (6.13) solves that for lambda element by element, giving a
//! dimensionless number that diverges where an element of l_wc vanishes. The DLS inverse (3.21)
//! does not scale qdot that way: its singular values are sigma / (sigma^2 + lambda^2). What is
//! kept is the idea: the joint velocity the inverse kinematics asks for, S_d M2 x_e with x_e the
//! known reference over the horizon (6.15), may not exceed what the game's worst case permits,
//! |l_wc| + Delta_d. [`LambdaRule`] takes, at every step m of the horizon, the smallest lambda
//! with |J*(lambda) xdot_m| <= |l_wc,m| + sqrt(n) Delta_d (2-norms; sqrt(n) Delta_d is the norm of
//! the thesis' vector Delta_d), which is one root of a decreasing function of lambda, then
//! lambda = 1.1 lambda_min (the thesis' heuristic factor) clamped to [lambda_min_allowed,
//! lambda_max_allowed]. The lambda found at sample k builds M2 at sample k + 1.
//!
//! **W3.** (6.38) feeds W3's state with the constant Delta_d. With a dynamic W3 that state would
//! settle at a constant Gamma3 x_w3, which biases the torque towards a constant joint velocity;
//! the controller uses a static W3 (no state), so (6.38) drops out. The library keeps x_w3 for
//! the general game, and the tests use a dynamic W3.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::linalg::matmul::matmul;
use faer::prelude::*;
use faer::{Accum, Col, Mat, MatRef, Par};

use super::game::{Game, Law, Layout, Role};
use super::hinf::{HinfInputs, HinfWorkspace};
use super::{sym_eigs, SynthesisError};
use crate::weights::HorizonWeight;

/// The pairs (row of S_d, column of S_d) of (6.14): joint j's qdot at step m of the horizon,
/// row m n + j of the joint velocities, row 3 m n + n + j of y = [q; qdot; qddot] per step.
pub(crate) fn qdot_rows(n: usize, i: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..i).flat_map(move |m| (0..n).map(move |j| (m * n + j, 3 * m * n + n + j)))
}

/// S_d (6.14): the qdot rows of y = [q; qdot; qddot] at every step of the horizon, ni x 3ni.
pub fn selection_sd(n: usize, i: usize) -> Mat<f64> {
    let mut s = Mat::zeros(n * i, 3 * n * i);
    for (row, col) in qdot_rows(n, i) {
        s[(row, col)] = 1.0;
    }
    s
}

/// Everything Theorem 6.1 needs at one sample: Theorem 3.1's inputs, W3 and its state.
#[derive(Clone, Copy, Debug)]
pub struct DampingInputs<'a> {
    /// Theorem 3.1's inputs (the posture term is not part of this game).
    pub base: HinfInputs<'a>,
    /// H3, Gamma3 of W3 over the horizon; W3 acts on joint velocities (n inputs).
    pub hw3: &'a HorizonWeight,
    /// State of W3 (nw3).
    pub x_w3: &'a [f64],
}

impl DampingInputs<'_> {
    fn sizes(&self) -> (usize, usize, usize) {
        let (nr, nt) = self.base.check();
        assert!(self.base.posture.is_none(), "the damping game has no posture term");
        assert_eq!(self.hw3.h.ncols(), nt, "H3 size (W3 on the n joint velocities)");
        assert_eq!(self.hw3.h_t_gamma.shape(), (nt, self.x_w3.len()), "H3^T Gamma3 size");
        (nr, nt, self.hw3.h.nrows())
    }
}

/// The game of Theorem 6.1: x = [l; r; tau; w_p; x_w1; x_w2; v; x_w3], z = [z1; z2; z3].
pub fn game(inp: &DampingInputs<'_>) -> Game {
    let (_, nt, n3) = inp.sizes();
    let mut blocks = inp.base.blocks(true);
    blocks.insert(0, ("l", Role::Maximizer, nt));
    blocks.push(("x_w3", Role::Known, inp.x_w3.len()));
    let row3 = inp.base.shared_rows();
    let mut g = Game::new(row3 + n3, Layout::new(&blocks));
    inp.base.put_tracking_and_torque(&mut g);
    let i = inp.hw3.horizon;
    let sd = selection_sd(nt / i, i);
    let h3 = inp.hw3.h.as_ref();
    g.put(row3, "l", h3);
    g.put(row3, "tau", (-(h3 * &sd * inp.base.ltau)).as_ref());
    g.put(row3, "w_p", (-(h3 * &sd * inp.base.lw)).as_ref());
    g.put(row3, "x_w3", inp.hw3.gamma.as_ref());
    g.know("x_w3", inp.x_w3);
    g
}

/// L1d as the thesis prints it under (6.16), from P = M2^T Q1 M2, B = M1 Ltau, Q3 and S_d Ltau.
pub fn assemble_l1d(inp: &DampingInputs<'_>, gamma: f64) -> Mat<f64> {
    let (nr, nt, _) = inp.sizes();
    let i = inp.hw3.horizon;
    let p = inp.base.m2.transpose() * inp.base.hw1.q.as_ref() * inp.base.m2;
    let b = inp.base.m1 * inp.base.ltau;
    let q3 = inp.hw3.q.as_ref();
    let b3 = selection_sd(nt / i, i) * inp.base.ltau;
    let g2 = gamma * gamma;
    let mut l1 = Mat::zeros(nt + nr + nt, nt + nr + nt);
    let (l0, r0, t0) = (0, nt, nt + nr);
    l1.as_mut().submatrix_mut(l0, l0, nt, nt).copy_from(q3 - g2 * Mat::<f64>::identity(nt, nt));
    l1.as_mut().submatrix_mut(l0, t0, nt, nt).copy_from(-(q3 * &b3));
    l1.as_mut().submatrix_mut(r0, r0, nr, nr).copy_from(&p - g2 * Mat::<f64>::identity(nr, nr));
    l1.as_mut().submatrix_mut(r0, t0, nr, nt).copy_from(-(&p * &b));
    l1.as_mut().submatrix_mut(t0, l0, nt, nt).copy_from(-(b3.transpose() * q3));
    l1.as_mut().submatrix_mut(t0, r0, nt, nr).copy_from(-(b.transpose() * &p));
    l1.as_mut()
        .submatrix_mut(t0, t0, nt, nt)
        .copy_from(b.transpose() * &p * &b + b3.transpose() * q3 * &b3 + inp.base.hw2.q.as_ref());
    l1
}

/// gamma_min_d as (6.19) writes it: sqrt(lambda_max[((M2^T Q1 M2)^-1 + B C^-1 B^T)^-1]),
/// C = Ltau^T S_d^T Q3 S_d Ltau + Q2; needs P invertible (the tests' random problems).
pub fn gamma_min_d_thesis(inp: &DampingInputs<'_>) -> f64 {
    let (nr, nt, _) = inp.sizes();
    let i = inp.hw3.horizon;
    let p = inp.base.m2.transpose() * inp.base.hw1.q.as_ref() * inp.base.m2;
    let b = inp.base.m1 * inp.base.ltau;
    let b3 = selection_sd(nt / i, i) * inp.base.ltau;
    let c = b3.transpose() * inp.hw3.q.as_ref() * &b3 + inp.base.hw2.q.as_ref();
    let ip = Mat::<f64>::identity(nr, nr);
    let inner = p.partial_piv_lu().solve(&ip) + &b * c.partial_piv_lu().solve(b.transpose().to_owned());
    let outer = inner.partial_piv_lu().solve(&ip);
    sym_eigs(outer.as_ref()).last().copied().unwrap_or(0.0).sqrt()
}

/// Workspace of Theorem 6.1 for fixed (n, l, i) and weight orders: Theorem 3.1's closed form on
/// the stacked channel (module doc); no allocation per sample.
pub struct DampingWorkspace {
    /// n i, 3 l i.
    nt: usize,
    nr: usize,
    /// M1' = [M1; S_d] ((3li + ni) x 3ni), M2' = blkdiag(M2, I) ((3ni + n3) x (3li + ni)).
    m1s: Mat<f64>,
    m2s: Mat<f64>,
    /// H1' = blkdiag(H1, H3) with its Gamma, Q and H^T Gamma.
    hw1s: HorizonWeight,
    /// [x_w1; x_w3], [v; 0].
    x_w1s: Vec<f64>,
    vs: Vec<f64>,
    law: HinfWorkspace,
}

impl std::fmt::Debug for DampingWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DampingWorkspace").field("nt", &self.nt).field("nr", &self.nr).finish_non_exhaustive()
    }
}

/// blkdiag(a, b).
fn blkdiag(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut m = Mat::zeros(a.nrows() + b.nrows(), a.ncols() + b.ncols());
    m.as_mut().submatrix_mut(0, 0, a.nrows(), a.ncols()).copy_from(a);
    m.as_mut().submatrix_mut(a.nrows(), a.ncols(), b.nrows(), b.ncols()).copy_from(b);
    m
}

impl DampingWorkspace {
    /// Allocate for n joints, l DOF, horizon i, the weights W1 (hw1) and W3 (hw3) over the
    /// horizon and W2 with nw2 states.
    pub fn new(n: usize, l: usize, i: usize, hw1: &HorizonWeight, hw3: &HorizonWeight, nw2: usize) -> Self {
        let (nt, nr, ny) = (n * i, 3 * l * i, 3 * n * i);
        let n3 = hw3.h.nrows();
        assert_eq!(hw3.h.ncols(), nt, "W3 acts on the n joint velocities");
        let mut m1s = Mat::zeros(nr + nt, ny);
        m1s.as_mut().submatrix_mut(nr, 0, nt, ny).copy_from(selection_sd(n, i));
        let mut m2s = Mat::zeros(ny + n3, nr + nt);
        m2s.as_mut().submatrix_mut(ny, nr, n3, nt).copy_from(Mat::<f64>::identity(n3, nt));
        let hw1s = HorizonWeight {
            horizon: i,
            h: blkdiag(hw1.h.as_ref(), hw3.h.as_ref()),
            gamma: blkdiag(hw1.gamma.as_ref(), hw3.gamma.as_ref()),
            q: blkdiag(hw1.q.as_ref(), hw3.q.as_ref()),
            h_t_gamma: blkdiag(hw1.h_t_gamma.as_ref(), hw3.h_t_gamma.as_ref()),
        };
        let nws = hw1s.h_t_gamma.ncols();
        Self {
            nt,
            nr,
            m1s,
            m2s,
            x_w1s: vec![0.0; nws],
            vs: vec![0.0; nr + nt],
            law: HinfWorkspace::sized(n, i, ny + n3, nr + nt, nws, nw2),
            hw1s,
        }
    }

    /// Copy this sample's M1, M2, x_w1, x_w3 and v into the stacked inputs.
    fn stack(&mut self, inp: &DampingInputs<'_>) {
        let (nr, nt, _) = inp.sizes();
        assert_eq!((nr, nt), (self.nr, self.nt), "sizes of the damping workspace");
        let b = &inp.base;
        self.m1s.as_mut().submatrix_mut(0, 0, nr, b.m1.ncols()).copy_from(b.m1);
        self.m2s.as_mut().submatrix_mut(0, 0, b.m2.nrows(), nr).copy_from(b.m2);
        let nw1 = b.x_w1.len();
        self.x_w1s[..nw1].copy_from_slice(b.x_w1);
        self.x_w1s[nw1..].copy_from_slice(inp.x_w3);
        self.vs[..nr].copy_from_slice(b.v);
        self.vs[nr..].fill(0.0);
    }

    /// The stacked channel's gamma_min (the max-min bound of the whole game) and
    /// sqrt(lambda_max blkdiag(P, Q3)), the min-max bound.
    pub fn prepare(&mut self, inp: &DampingInputs<'_>) -> Result<(f64, f64), SynthesisError> {
        self.stack(inp);
        let s = stacked(&self.m1s, &self.m2s, &self.hw1s, &self.x_w1s, &self.vs, &inp.base);
        self.law.prepare(&s)
    }

    /// tau_opt_d (6.16) and l_wc (6.21) at gamma (the closed form; needs the min-max saddle
    /// gamma^2 > lambda_max blkdiag(P, Q3)); needs `prepare` first.
    pub fn solve_at(&mut self, inp: &DampingInputs<'_>, gamma: f64) -> Result<(), SynthesisError> {
        let s = stacked(&self.m1s, &self.m2s, &self.hw1s, &self.x_w1s, &self.vs, &inp.base);
        self.law.solve_at(&s, gamma)
    }

    /// The stationary point at any gamma with L1d nonsingular (the thesis' gamma rule); needs `prepare`.
    pub fn solve_stationary(&mut self, inp: &DampingInputs<'_>, gamma: f64) -> Result<(), SynthesisError> {
        let s = stacked(&self.m1s, &self.m2s, &self.hw1s, &self.x_w1s, &self.vs, &inp.base);
        self.law.solve_stationary(&s, gamma)
    }

    /// The gamma -> infinity limit (H2 with the joint-velocity output); l_wc is zero. Needs `prepare`.
    pub fn solve_h2(&mut self, inp: &DampingInputs<'_>) -> Result<(), SynthesisError> {
        let s = stacked(&self.m1s, &self.m2s, &self.hw1s, &self.x_w1s, &self.vs, &inp.base);
        self.law.solve_h2(&s)
    }

    /// A known torque offset in the torque weight ([`HinfWorkspace::set_torque_offset`]).
    pub fn set_torque_offset(&mut self, d: &[f64]) {
        self.law.set_torque_offset(d);
    }

    /// tau_opt_d over the horizon (ni) (6.16).
    pub fn tau(&self) -> &[f64] {
        self.law.tau()
    }

    /// The worst-case reference disturbance r (3li).
    pub fn r_wc(&self) -> &[f64] {
        &self.law.r_wc()[..self.nr]
    }

    /// The worst-case joint-velocity disturbance l_wc (ni) (6.21).
    pub fn l_wc(&self) -> &[f64] {
        &self.law.r_wc()[self.nr..]
    }
}

/// Theorem 3.1's inputs on the stacked channel.
fn stacked<'a>(
    m1s: &'a Mat<f64>,
    m2s: &'a Mat<f64>,
    hw1s: &'a HorizonWeight,
    x_w1s: &'a [f64],
    vs: &'a [f64],
    base: &HinfInputs<'a>,
) -> HinfInputs<'a> {
    HinfInputs { m1: m1s.as_ref(), m2: m2s.as_ref(), hw1: hw1s, x_w1: x_w1s, v: vs, posture: None, blocks: None, ..*base }
}

/// The players of Theorem 6.1's game: (l_wc, r_wc, tau_opt_d).
pub type DampingPlayers = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Closed form at gamma (allocates a workspace): (l_wc, r_wc, tau_opt_d).
pub fn closed_form(inp: &DampingInputs<'_>, gamma: f64) -> Result<DampingPlayers, SynthesisError> {
    let mut ws = workspace_for(inp);
    ws.prepare(inp)?;
    ws.solve_at(inp, gamma)?;
    Ok((ws.l_wc().to_vec(), ws.r_wc().to_vec(), ws.tau().to_vec()))
}

fn workspace_for(inp: &DampingInputs<'_>) -> DampingWorkspace {
    let i = inp.hw3.horizon;
    let (nr, nt, _) = inp.sizes();
    DampingWorkspace::new(nt / i, nr / (3 * i), i, inp.base.hw1, inp.hw3, inp.base.hw2.h_t_gamma.ncols())
}

/// Theorem 6.1 on the shared game.
pub struct Damping;

impl Law for Damping {
    const NAME: &'static str = "optimal damping";
    type Inputs<'a> = DampingInputs<'a>;
    fn game(inp: &DampingInputs<'_>) -> Game {
        game(inp)
    }
    fn gamma(inp: &DampingInputs<'_>, gamma_factor: f64) -> Result<f64, SynthesisError> {
        let (gamma_min, sqrt_lmax) = workspace_for(inp).prepare(inp)?;
        Ok(gamma_factor * gamma_min.max(sqrt_lmax))
    }
    fn closed_form(inp: &DampingInputs<'_>, gamma: f64) -> Result<Vec<f64>, SynthesisError> {
        let (l, r, tau) = closed_form(inp, gamma)?;
        Ok(l.into_iter().chain(r).chain(tau).collect())
    }
}

/// The damping rule's parameters (module doc, "lambda").
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LambdaRule {
    /// Delta_d (6.12), rad/s per joint.
    pub delta_d: f64,
    /// The factor on lambda_min (the thesis: 1.1).
    pub factor: f64,
    /// lambda_min_allowed, lambda_max_allowed.
    pub lambda_min_allowed: f64,
    pub lambda_max_allowed: f64,
}

/// The thesis' factor on lambda_min (below (6.37): "lambda was heuristically found to be 1.1 lambda_min").
pub const LAMBDA_FACTOR: f64 = 1.1;

/// Bisection steps on lambda in [0, lambda_max_allowed]: 2^-60 of the interval.
const BISECTION_STEPS: usize = 60;

/// Workspace of [`LambdaRule::lambda`] for an arm of n joints and l DOF: the eigenvectors of J J^T.
pub struct LambdaWorkspace {
    n: usize,
    g: Mat<f64>,
    u: Mat<f64>,
    s: Col<f64>,
    c: Vec<f64>,
    mem: MemBuffer,
}

impl std::fmt::Debug for LambdaWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LambdaWorkspace").field("l", &self.g.nrows()).finish_non_exhaustive()
    }
}

impl LambdaWorkspace {
    /// Allocate for n joints and l DOF.
    pub fn new(n: usize, l: usize) -> Self {
        let req =
            StackReq::any_of(&[evd::self_adjoint_evd_scratch::<f64>(l, ComputeEigenvectors::Yes, Par::Seq, Default::default())]);
        Self { n, g: Mat::zeros(l, l), u: Mat::zeros(l, l), s: Col::zeros(l), c: vec![0.0; l], mem: MemBuffer::new(req) }
    }
}

impl LambdaRule {
    /// |J*(lambda) xdot|^2 = sum_k s_k c_k^2 / (s_k + lambda^2)^2, with s_k, u_k the eigenpairs
    /// of J J^T and c_k = u_k^T xdot (0 for a zero s_k at lambda = 0: the pseudo-inverse).
    fn velocity_sq(s: &Col<f64>, c: &[f64], lambda: f64) -> f64 {
        let mu = lambda * lambda;
        s.iter().zip(c).map(|(&s, &c)| if s + mu > 0.0 { s.max(0.0) * c * c / ((s + mu) * (s + mu)) } else { 0.0 }).sum()
    }

    /// The damping for the next sample: at every step m of the horizon the smallest lambda with
    /// |J*(lambda) xdot_m| <= |l_wc,m| + sqrt(n) Delta_d, the largest of those times `factor`,
    /// clamped to [lambda_min_allowed, lambda_max_allowed]. `j` is J(q_k) (l x n), `x_e` the known
    /// reference over the horizon (3l i: [x; xdot; xddot] per step), `l_wc` the worst-case joint
    /// velocity (n i; zeros where the law has none).
    pub fn lambda(&self, ws: &mut LambdaWorkspace, j: MatRef<'_, f64>, x_e: &[f64], l_wc: &[f64]) -> Result<f64, SynthesisError> {
        let (l, n) = (j.nrows(), ws.n);
        matmul(ws.g.as_mut(), Accum::Replace, j, j.transpose(), 1.0, Par::Seq);
        evd::self_adjoint_evd(
            ws.g.as_ref(),
            ws.s.as_mut().as_diagonal_mut(),
            Some(ws.u.as_mut()),
            Par::Seq,
            MemStack::new(&mut ws.mem),
            Default::default(),
        )
        .map_err(|_| SynthesisError::Eigen { stage: "J J^T (optimal damping)" })?;
        let hi = self.lambda_max_allowed;
        let mut needed = 0.0f64;
        for (block, lw) in x_e.chunks_exact(3 * l).zip(l_wc.chunks_exact(n)) {
            let xdot = &block[l..2 * l];
            for (k, ck) in ws.c.iter_mut().enumerate() {
                *ck = (0..l).map(|r| ws.u[(r, k)] * xdot[r]).sum();
            }
            let budget = lw.iter().map(|x| x * x).sum::<f64>().sqrt() + (n as f64).sqrt() * self.delta_d;
            let b2 = budget * budget;
            if Self::velocity_sq(&ws.s, &ws.c, needed) <= b2 {
                continue; // this step needs no more damping than an earlier one
            }
            if Self::velocity_sq(&ws.s, &ws.c, hi) > b2 {
                needed = hi;
                break;
            }
            let (mut a, mut b) = (needed, hi);
            for _ in 0..BISECTION_STEPS {
                let mid = 0.5 * (a + b);
                if Self::velocity_sq(&ws.s, &ws.c, mid) > b2 {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            needed = b;
        }
        Ok((self.factor * needed).clamp(self.lambda_min_allowed, hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthesis::game::tests::check_law;
    use crate::synthesis::hinf::tests::{Problem, Rng};
    use crate::synthesis::max_abs;
    use crate::weights::{torque_weight, ChannelWeight};

    /// A random Theorem 3.1 problem with a dynamic W3 of random gain, zero and pole and a random state.
    struct DampingProblem {
        base: Problem,
        hw3: HorizonWeight,
        x_w3: Vec<f64>,
    }

    impl DampingProblem {
        fn random(rng: &mut Rng, i: usize) -> Self {
            let base = Problem::random(rng, i);
            let n = base.ltau.ncols() / i;
            let w3 = ChannelWeight::FirstOrder {
                gain: rng.uniform(0.5, 3.0),
                zero: Some(rng.uniform(1.0, 10.0)),
                pole: rng.uniform(0.5, 20.0),
            };
            let w3 = torque_weight(n, w3, 0.01).unwrap();
            let x_w3 = rng.vec(w3.states());
            Self { base, hw3: HorizonWeight::new(&w3, i), x_w3 }
        }

        fn inputs(&self) -> DampingInputs<'_> {
            DampingInputs { base: self.base.inputs(), hw3: &self.hw3, x_w3: &self.x_w3 }
        }
    }

    #[test]
    fn selection_picks_the_joint_velocities() {
        let (n, i) = (3, 4);
        let s = selection_sd(n, i);
        let y: Vec<f64> = (0..3 * n * i).map(|k| k as f64).collect();
        for m in 0..i {
            for j in 0..n {
                let picked: f64 = (0..3 * n * i).map(|c| s[(m * n + j, c)] * y[c]).sum();
                assert_eq!(picked, (3 * m * n + n + j) as f64);
            }
        }
    }

    #[test]
    fn closed_form_is_the_direct_solve_of_the_game_at_a_min_max_saddle() {
        let mut rng = Rng::new(0x5EED_6001);
        for i in 3..=6 {
            for _ in 0..3 {
                let p = DampingProblem::random(&mut rng, i);
                check_law::<Damping>(&p.inputs(), &mut rng);
            }
        }
    }

    #[test]
    fn with_a_static_w3_the_hinf_workspace_eliminates_l_in_closed_form() {
        // The controller's path (W3 = g I): Theorem 3.1's workspace with l eliminated against
        // the stacked closed form (itself the direct solve of the game, tested above); and its
        // gamma_min is (6.19). Both solves are backward stable on systems with cond(L1) below
        // 1e7 here: 1e-8 relative.
        use crate::synthesis::hinf::tests::rel_err;
        let mut rng = Rng::new(0x5EED_6004);
        for i in 3..=6 {
            for _ in 0..3 {
                let base = Problem::random(&mut rng, i);
                let n = base.ltau.ncols() / i;
                let g = rng.uniform(0.5, 3.0);
                let w3 = torque_weight(n, ChannelWeight::Constant { gain: g }, 0.01).unwrap();
                let p = DampingProblem { base, hw3: HorizonWeight::new(&w3, i), x_w3: vec![] };
                let inp = p.inputs();
                let gamma = Damping::gamma(&inp, 1.1).unwrap();
                let (l_wc, _, tau) = closed_form(&inp, gamma).unwrap();
                let l = p.base.m1.nrows() / (3 * i);
                let mut ws = HinfWorkspace::new(n, l, i, p.base.x_w1.len(), p.base.x_w2.len());
                ws.set_velocity_weight(Some(g));
                let (gamma_min, sqrt_lmax) = ws.prepare(&inp.base).unwrap();
                let fast_gamma = 1.1 * gamma_min.max(sqrt_lmax).max(g);
                assert!((fast_gamma / gamma - 1.0).abs() < 1e-12, "{fast_gamma} vs {gamma}");
                let thesis = gamma_min_d_thesis(&inp);
                assert!((gamma_min / thesis - 1.0).abs() < 1e-8, "(6.19): {gamma_min} vs {thesis}");
                ws.solve_at(&inp.base, gamma).unwrap();
                assert!(rel_err(ws.tau(), &tau) < 1e-8, "tau {:e}", rel_err(ws.tau(), &tau));
                assert!(rel_err(ws.l_wc(), &l_wc) < 1e-8, "l_wc {:e}", rel_err(ws.l_wc(), &l_wc));
                // the h2 limit, against the stacked workspace's
                let mut stacked = workspace_for(&inp);
                stacked.prepare(&inp).unwrap();
                stacked.solve_h2(&inp).unwrap();
                ws.solve_h2(&inp.base).unwrap();
                assert!(rel_err(ws.tau(), stacked.tau()) < 1e-8, "h2 {:e}", rel_err(ws.tau(), stacked.tau()));
            }
        }
    }

    #[test]
    fn the_printed_l1d_is_the_games_stationarity_matrix() {
        // L1d under (6.16), block order [l; r; tau], against the players' rows of E^T E - gamma^2 diag(I, 0).
        let mut rng = Rng::new(0x5EED_6002);
        for i in [3, 5] {
            let p = DampingProblem::random(&mut rng, i);
            let inp = p.inputs();
            let gamma = Damping::gamma(&inp, 1.1).unwrap();
            let (l1, _) = game(&inp).stationarity(gamma);
            let printed = assemble_l1d(&inp, gamma);
            let d = max_abs((&l1 - &printed).as_ref());
            assert!(d < 1e-9 * max_abs(l1.as_ref()), "{d:e}");
        }
    }

    #[test]
    fn gamma_min_d_exceeds_gamma_min_and_the_thesis_bound_is_the_r_block() {
        // (6.22) on random data; the whole game's max-min bound (the stacked channel's gamma_min)
        // is at least (6.19), the bound of its r block; both agree with the game's inertia.
        let mut rng = Rng::new(0x5EED_6003);
        for i in 3..=6 {
            for _ in 0..4 {
                let p = DampingProblem::random(&mut rng, i);
                let inp = p.inputs();
                let (gamma_min, _) =
                    HinfWorkspace::new(2, 2, i, p.base.x_w1.len(), p.base.x_w2.len()).prepare(&inp.base).unwrap();
                let thesis = gamma_min_d_thesis(&inp);
                let (whole, _) = workspace_for(&inp).prepare(&inp).unwrap();
                assert!(thesis > gamma_min, "(6.22): {thesis} <= {gamma_min}");
                assert!(whole >= thesis * (1.0 - 1e-9), "{whole} < {thesis}");
                // just above the whole bound the maximizers' Schur complement is negative definite, just below it is not
                let g = game(&inp);
                assert!(g.inertia(whole * 1.001).schur_max < 0.0);
                assert!(g.inertia(whole * 0.999).schur_max > 0.0);
            }
        }
    }

    #[test]
    fn lambda_rule_bounds_the_inverse_kinematics_joint_velocity() {
        use crate::kinematics::{dls_inverse, Kinematics, Planar2R};
        let arm = Planar2R::new(1.0, 1.0);
        let rule = LambdaRule { delta_d: 0.5, factor: 1.0, lambda_min_allowed: 0.0, lambda_max_allowed: 10.0 };
        let mut ws = LambdaWorkspace::new(2, 2);
        let (mut jstar, mut g) = (Mat::zeros(2, 2), Mat::zeros(2, 2));
        let mut jac = Mat::zeros(2, 2);
        for (q2, xdot) in [(1.5, [0.3, -0.2]), (0.05, [0.0, 0.4]), (0.01, [0.4, 0.4]), (0.8, [0.0, 0.0])] {
            arm.jacobian(&[0.3, q2], jac.as_mut());
            let i = 3;
            let x_e: Vec<f64> = (0..i).flat_map(|_| [0.0, 0.0, xdot[0], xdot[1], 0.0, 0.0]).collect();
            let l_wc = vec![0.1; 2 * i];
            let lam = rule.lambda(&mut ws, jac.as_ref(), &x_e, &l_wc).unwrap();
            let budget = (0.1f64 * 0.1 * 2.0).sqrt() + 2f64.sqrt() * 0.5;
            let speed = |lam: f64, jstar: &mut Mat<f64>, g: &mut Mat<f64>| {
                dls_inverse(jac.as_ref(), lam, jstar.as_mut(), g.as_mut()).unwrap();
                ((jstar[(0, 0)] * xdot[0] + jstar[(0, 1)] * xdot[1]).powi(2)
                    + (jstar[(1, 0)] * xdot[0] + jstar[(1, 1)] * xdot[1]).powi(2))
                .sqrt()
            };
            if lam > 0.0 {
                // the root: at lambda the speed meets the budget, a little less damping exceeds it
                assert!((speed(lam, &mut jstar, &mut g) - budget).abs() < 1e-9 * budget, "q2 {q2}");
                assert!(speed(lam * 0.99, &mut jstar, &mut g) > budget, "q2 {q2}");
            } else {
                assert!(speed(1e-9, &mut jstar, &mut g) <= budget * (1.0 + 1e-9), "q2 {q2}");
            }
        }
        // far from the singularity slow references need none; next to it the same speed needs damping
        arm.jacobian(&[0.3, 1.5], jac.as_mut());
        let slow: Vec<f64> = [0.0, 0.0, 0.1, 0.1, 0.0, 0.0].repeat(3);
        assert_eq!(rule.lambda(&mut ws, jac.as_ref(), &slow, &[0.0; 6]).unwrap(), 0.0);
        // next to it (sigma_min = 5e-4, radial component c = 0.125 of xdot) lambda ~ sqrt(sigma_min c / budget)
        arm.jacobian(&[0.3, 0.001], jac.as_mut());
        let near = rule.lambda(&mut ws, jac.as_ref(), &slow, &[0.0; 6]).unwrap();
        let estimate = (5e-4 * 0.125 / 2f64.sqrt() / 0.5).sqrt();
        assert!((near / estimate - 1.0).abs() < 0.1, "{near} vs {estimate}");
        // the bounds hold
        let bounded = LambdaRule { lambda_min_allowed: 0.2, lambda_max_allowed: 0.3, ..rule };
        let fast: Vec<f64> = [0.0, 0.0, 50.0, 50.0, 0.0, 0.0].repeat(3);
        assert_eq!(bounded.lambda(&mut ws, jac.as_ref(), &fast, &[0.0; 6]).unwrap(), 0.3);
        arm.jacobian(&[0.3, 1.5], jac.as_mut());
        assert_eq!(bounded.lambda(&mut ws, jac.as_ref(), &slow, &[0.0; 6]).unwrap(), 0.2);
    }
}
