//! Impedance H-infinity law of Theorem 4.2 (gamma_i-level; the measured contact force enters the
//! torque directly), in the working formulation (docs/design.md, "Control"; same conventions as
//! [`super::hinf`] and [`super::hybrid`]); dense, allocating faer code.
//!
//! # The game (one horizon, sample k)
//!
//! Players: the torque tau (ni, minimizer) and the disturbance r on the reference (3li,
//! maximizer), as in Theorem 3.1. The operational force over the horizon f (li) is known (the
//! measured force, held over the horizon when no preview exists), and reaches the joints through
//! M3 = blockdiag(J^T) (4.4) in the torque weight only (4.39):
//!
//! ```text
//! z1 = H1 M2 (r + v - M1 (Lw w_p + Ltau tau)) + Gamma1 x_w1
//! z2 = H2 (tau + M3 f) + Gamma2 x_w2
//! J  = |z1|^2 + |z2|^2 - gamma^2 |r|^2,   min over tau, max over r            (4.38)
//! ```
//!
//! With x = [r; tau; f; w_p; x_w1; x_w2; v] (the order of (4.39) plus v) this is z = E x
//! ([`impedance_game`]); with P = M2^T Q1 M2, B = M1 Ltau the stationarity conditions
//! (4.43) are `L1i [r; tau] = -L2i [f; w_p; x_w1; x_w2; v]`:
//!
//! ```text
//! L1i = [ P - g^2 I   -P B
//!         -B^T P      B^T P B + Q2 ]          = L1 (3.49)                       (4.41)
//! L2i = [ 0        -P M1 Lw      M2^T H1^T Gamma1    0             P
//!         Q2 M3    B^T P M1 Lw   -B^T M2^T H1^T G1   H2^T Gamma2   -B^T P ]     (4.42)
//! ```
//!
//! (4.42) plus the column of v. Both come from `E^T E` in [`impedance_direct_solve`] and are
//! checked against these block formulas in the tests.
//!
//! # Closed form (4.36) / (4.48), extended with the known reference
//!
//! ```text
//! tau_i = -(B^T Q~1 B + Q2)^-1 [ Q2 M3 f + B^T Q~1 M1 Lw w_p - B^T (g^-2 Q~1 + I) M2^T H1^T Gamma1 x_w1
//!          + H2^T Gamma2 x_w2 - B^T Q~1 v ]                                         (4.36)
//!       = tau_opt - (B^T Q~1 B + Q2)^-1 Q2 M3 f                                     (4.48)
//! r     = (g^2 I - P)^-1 (M2^T H1^T Gamma1 x_w1 - P (M1 Lw w_p - v) - P B tau_i)
//! ```
//!
//! with tau_opt the H-infinity law (3.64) of [`super::hinf`] and Q~1 = g^2 (g^2 I - P)^-1 P
//! (no P^-1). The force acts exactly like an extra term of the W2 state: H2^T Gamma2 x_w2 +
//! Q2 M3 f = H2^T (Gamma2 x_w2 + H2 M3 f).
//!
//! # gamma_min_i (4.37) / (4.45)
//!
//! L1i = L1, so the Hessian (4.44) is (3.53) and gamma_min_i = gamma_min of (3.29), computed by
//! [`super::hinf::HinfWorkspace::prepare`] in its Schur form (no P^-1), with the same min-max bound
//! sqrt(lambda_max P). It depends neither on f nor on M3 (tested). [`impedance_gamma`] takes
//! `gamma_factor * max(gamma_min, sqrt(lambda_max P))`.
//!
//! # Scaling (Corollary 4.2)
//!
//! Scaling the force by alpha replaces f by alpha f in (4.36) ((4.75)): the torque is affine in
//! alpha (it does change, unlike the hybrid law of Theorem 4.3, since the force here is known,
//! not a worst-case player), gamma_min_i does not change, and the W2 state is driven by
//! tau + alpha J^T f_k ([`super::hybrid::w2_input`]). Tested.
//!
//! # Departures from the text (and why)
//!
//! - (4.39) orders x_i as [r; tau; f; ..] but (4.40)-(4.43) treat only [r; tau] as players and f
//!   as known (L2i's first column); read so. The working formulation's column v is added, as in
//!   hinf.rs.
//! - (4.48) writes "+ tau_opt" and the text after (4.47) says tau_opt is "defined in (3.28)";
//!   (3.28) has the sign outside, so tau_opt means the torque itself, -(..)^-1 [..] (3.64).
//! - (4.37) has an unbalanced bracket; (4.45) is the same bound, gamma_min of (3.29).
//! - (4.4.4) (the equation after (4.48), misnumbered) repeats (4.36).
//! - Corollary 4.2's (4.75) writes the scaled law with "(alpha Q2 M3)^T" against [f; ..]: the
//!   same as (4.36) at alpha f. (4.74), (4.76) write the update of x_w1 with A_w1, B_w1 for what is
//!   the W2 state driven by tau + alpha J^T f (as in hybrid.rs).
//! - (3.40)-(3.41) give the max-min point only (docs/thesis-errata.md, (3.40)): [`impedance_closed_form`]
//!   refuses a gamma with gamma^2 I - P not positive definite; [`impedance_direct_solve`] returns
//!   the stationary point at any gamma where L1 is invertible (e.g. the thesis rule).
//! - Which force f is: the thesis defines (4.1) f = f_e - f_d for the hybrid law and, for this one,
//!   "the force vector on the end-effector" of "the same system (Figure 4.1)". Both are inputs the
//!   caller forms ([`super::hybrid::force_disturbance`] for (4.1)).
//! - Section 5.1: impedance control cannot be combined with bias removal (the arm would give way
//!   under gravity); the controller must refuse that combination (not enforced here).

use super::{col, identity, to_vec};
use faer::prelude::*;
use faer::{Mat, MatRef, Side};

use super::game::{Game, Law, Layout, Role};
use super::hinf::{HinfInputs, HinfWorkspace};
use super::SynthesisError;

/// Everything the impedance law needs at one sample: the H-infinity inputs plus M3 and the known force.
#[derive(Clone, Copy, Debug)]
pub struct ImpedanceInputs<'a> {
    /// M1, M2, Lw, Ltau, W1, W2, w_p, x_w1, x_w2 (x_w2 driven by tau + alpha J^T f), v as for Theorem 3.1.
    pub base: HinfInputs<'a>,
    /// M3 = blockdiag(J^T) (4.4), ni x li ([`super::hybrid::m3_from_jacobian`]).
    pub m3: MatRef<'a, f64>,
    /// The force over the horizon (li), already scaled by alpha (Corollary 4.2).
    pub f: &'a [f64],
}

/// The saddle point: worst-case reference disturbance and optimal torque.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpedanceSolution {
    /// r_wc (3li).
    pub r: Vec<f64>,
    /// tau_opt_i over the horizon (ni); the first n are applied.
    pub tau: Vec<f64>,
}

/// The gamma bounds of the impedance game: those of Theorem 3.1 (4.37).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceGammas {
    /// gamma_min_i = gamma_min (3.29), (4.45), Schur form (no P^-1).
    pub gamma_min: f64,
    /// sqrt(lambda_max P) = sigma_max(H1 M2): the min-max bound.
    pub sqrt_lambda_max_p: f64,
}

/// gamma = gamma_factor * max(gamma_min, sqrt(lambda_max P)): a true min-max saddle.
pub fn impedance_gamma(g: &ImpedanceGammas, gamma_factor: f64) -> f64 {
    gamma_factor * g.gamma_min.max(g.sqrt_lambda_max_p)
}

/// The blocks of x = [r; tau; f; w_p; x_w1; x_w2; v], every size checked.
pub fn impedance_layout(inp: &ImpedanceInputs<'_>) -> Layout {
    let (nr, nt) = inp.base.check();
    let nf = inp.m3.ncols();
    assert_eq!(inp.m3.nrows(), nt, "M3 size (rows: ni)");
    assert_eq!(3 * nf, nr, "M3 size (columns: li)");
    assert_eq!(inp.f.len(), nf, "f length");
    let mut blocks = inp.base.blocks(true);
    blocks.insert(2, ("f", Role::Known, nf));
    Layout::new(&blocks)
}

/// The game of Theorem 4.2: z = [z1; z2] = E x ((4.39) plus the v column), the measured force
/// entering the torque weight as H2 M3 f.
pub fn impedance_game(inp: &ImpedanceInputs<'_>) -> Game {
    let b = &inp.base;
    let n1 = b.hw1.h.nrows();
    let mut g = Game::new(b.shared_rows(), impedance_layout(inp));
    b.put_tracking_and_torque(&mut g);
    g.put(n1, "f", (b.hw2.h.as_ref() * inp.m3).as_ref());
    g.know("f", inp.f);
    g
}

/// Direct solve of the saddle system from the cost: `[r; tau] = -L1i^-1 L2i [f; w_p; x_w1; x_w2; v]` (4.43), dense LU.
///
/// Any gamma with L1i invertible (above gamma_min: the max-min point; above sqrt(lambda_max P):
/// the min-max saddle). Fails with [`SynthesisError::Singular`] when the solution is not finite.
pub fn impedance_direct_solve(inp: &ImpedanceInputs<'_>, gamma: f64) -> Result<ImpedanceSolution, SynthesisError> {
    let g = impedance_game(inp);
    let x = g.direct_solve(gamma, "impedance stationarity matrix L1i (4.41)")?;
    Ok(ImpedanceSolution { r: g.part(&x, "r").to_vec(), tau: g.part(&x, "tau").to_vec() })
}

/// Theorem 4.2 on the shared game.
pub struct Impedance;

impl Law for Impedance {
    const NAME: &'static str = "impedance";
    type Inputs<'a> = ImpedanceInputs<'a>;
    fn game(inp: &ImpedanceInputs<'_>) -> Game {
        impedance_game(inp)
    }
    fn gamma(inp: &ImpedanceInputs<'_>, gamma_factor: f64) -> Result<f64, SynthesisError> {
        Ok(impedance_gamma(&impedance_gammas(inp)?, gamma_factor))
    }
    fn closed_form(inp: &ImpedanceInputs<'_>, gamma: f64) -> Result<Vec<f64>, SynthesisError> {
        let s = impedance_closed_form(inp, gamma)?;
        Ok(s.r.into_iter().chain(s.tau).collect())
    }
}

/// L2i (4.42) with the column of v: columns [f | w_p | x_w1 | x_w2 | v] (L1i is [`super::hinf::assemble_l1`]).
pub fn assemble_l2_i(inp: &ImpedanceInputs<'_>, p: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let lay = impedance_layout(inp);
    let bi = &inp.base;
    let (nr, nt, nf, nwp) = (lay.len("r"), lay.len("tau"), lay.len("f"), lay.len("w_p"));
    let [nw1, nw2] = [lay.len("x_w1"), lay.len("x_w2")];
    let pm1lw = p * (bi.m1 * bi.lw);
    let g1 = bi.m2.transpose() * bi.hw1.h_t_gamma.as_ref();
    let cols = [0, nf, nf + nwp, nf + nwp + nw1, nf + nwp + nw1 + nw2];
    let mut l2 = Mat::zeros(nr + nt, lay.known());
    let mut put = |r0: usize, c: usize, m: Mat<f64>| {
        let (nrow, ncol) = m.shape();
        l2.as_mut().submatrix_mut(r0, cols[c], nrow, ncol).copy_from(&m);
    };
    put(0, 1, -&pm1lw);
    put(0, 2, g1.clone());
    put(0, 4, p.to_owned());
    put(nr, 0, bi.hw2.q.as_ref() * inp.m3);
    put(nr, 1, b.transpose() * &pm1lw);
    put(nr, 2, -(b.transpose() * &g1));
    put(nr, 3, bi.hw2.h_t_gamma.to_owned());
    put(nr, 4, -(b.transpose() * p));
    l2
}

/// The closed form (4.36) with the known reference at a given gamma (module doc).
///
/// Fails unless gamma^2 I - P > 0 (min-max saddle) and B^T Q~1 B + Q2 > 0.
pub fn impedance_closed_form(inp: &ImpedanceInputs<'_>, gamma: f64) -> Result<ImpedanceSolution, SynthesisError> {
    let lay = impedance_layout(inp);
    let bi = &inp.base;
    let g2 = gamma * gamma;
    let q2 = bi.hw2.q.as_ref();
    let p = bi.m2.transpose() * bi.hw1.q.as_ref() * bi.m2;
    let b = bi.m1 * bi.ltau;
    let am = (g2 * identity(lay.len("r")) - &p)
        .llt(Side::Lower)
        .map_err(|_| SynthesisError::NotPositiveDefinite { stage: "gamma^2 I - P" })?;
    let x = am.solve(&p); // g^-2 Q~1
    let qt1 = g2 * &x; // Q~1 (3.62)
    let sg = (b.transpose() * &qt1 * &b + q2)
        .llt(Side::Lower)
        .map_err(|_| SynthesisError::NotPositiveDefinite { stage: "B^T Q~1 B + Q2" })?;
    let t1 = bi.m1 * (bi.lw * col(bi.w_p)) - col(bi.v);
    let gxv = bi.m2.transpose() * (bi.hw1.h_t_gamma.as_ref() * col(bi.x_w1));
    let h2g2x = bi.hw2.h_t_gamma.as_ref() * col(bi.x_w2);
    let q2m3f = q2 * (inp.m3 * col(inp.f));
    let u = &qt1 * &t1 - &x * &gxv - &gxv;
    let tau = -sg.solve(&q2m3f + b.transpose() * &u + &h2g2x);
    let r = am.solve(&gxv - &p * &t1 - &p * (&b * &tau));
    Ok(ImpedanceSolution { r: to_vec(r.as_ref()), tau: to_vec(tau.as_ref()) })
}

/// gamma_min_i (4.37) = gamma_min (3.29) in the Schur form of hinf.rs, and sqrt(lambda_max P).
pub fn impedance_gammas(inp: &ImpedanceInputs<'_>) -> Result<ImpedanceGammas, SynthesisError> {
    impedance_layout(inp);
    let bi = &inp.base;
    let horizon = bi.hw2.horizon;
    let (n, l) = (bi.ltau.ncols() / horizon, bi.m1.nrows() / (3 * horizon));
    let mut ws = HinfWorkspace::new(n, l, horizon, bi.x_w1.len(), bi.x_w2.len());
    let (gamma_min, sqrt_lambda_max_p) = ws.prepare(&inp.base)?;
    Ok(ImpedanceGammas { gamma_min, sqrt_lambda_max_p })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthesis::hinf::tests::{cond, rel_err, Rng};
    use crate::synthesis::hinf::{self};
    use crate::synthesis::hybrid::tests::{jacobian_of, HybridProblem};
    use crate::synthesis::hybrid::w2_input;
    use crate::synthesis::max_abs;
    use crate::synthesis::sym_eigs;

    /// A hybrid test problem read as an impedance one: its f_known is the measured force f.
    fn inputs(pr: &HybridProblem) -> ImpedanceInputs<'_> {
        ImpedanceInputs { base: pr.base.inputs(), m3: pr.m3.as_ref(), f: &pr.f_known }
    }

    fn with_force(pr: &HybridProblem, f: Vec<f64>) -> HybridProblem {
        HybridProblem { base: pr.base.clone(), m3: pr.m3.clone(), f_known: f, i: pr.i }
    }

    #[test]
    fn hinf_workspace_with_the_torque_offset_is_the_impedance_law() {
        // The FMU runs (4.48) through HinfWorkspace::set_torque_offset(M3 f): same law, no allocation.
        let mut rng = Rng::new(0x5851_F42D_4C95_7F2D);
        for i in 3..=5 {
            let pr = HybridProblem::random(&mut rng, i);
            let inp = inputs(&pr);
            let mut ws = hinf::HinfWorkspace::new(2, 2, i, inp.base.x_w1.len(), inp.base.x_w2.len());
            let d = inp.m3 * col(inp.f);
            ws.set_torque_offset(d.col_as_slice(0));
            let s = ws.solve(&inp.base, 1.1).unwrap();
            let expect = impedance_closed_form(&inp, s.gamma).unwrap();
            // Same closed form, Cholesky in both: rounding times cond (< 1e3 here), 1e-10.
            let e = rel_err(ws.tau(), &expect.tau);
            assert!(e < 1e-10, "i = {i}: {e:e}");
            ws.solve_stationary(&inp.base, s.gamma).unwrap();
            let e = rel_err(ws.tau(), &impedance_direct_solve(&inp, s.gamma).unwrap().tau);
            assert!(e < 1e-10, "i = {i}, stationary: {e:e}");
        }
    }

    #[test]
    fn stationarity_system_from_the_cost_equals_4_41_and_4_42() {
        let mut rng = Rng::new(0xA076_1D64_78BD_642F);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            let pr = HybridProblem::random(&mut rng, i);
            let inp = inputs(&pr);
            let gamma = 1.7;
            let (l1, l2) = impedance_game(&inp).stationarity(gamma);
            let (p, b) = hinf::p_and_b(&inp.base);
            let l1b = hinf::assemble_l1(p.as_ref(), b.as_ref(), inp.base.hw2.q.as_ref(), gamma);
            let l2b = assemble_l2_i(&inp, p.as_ref(), b.as_ref());
            // Same products in another order: rounding far below 1e-12 of the largest entry.
            let e1 = max_abs((&l1 - &l1b).as_ref()) / max_abs(l1.as_ref());
            let e2 = max_abs((&l2 - &l2b).as_ref()) / max_abs(l2.as_ref());
            assert!(e1 < 1e-12 && e2 < 1e-12, "i = {i}: L1i {e1:e}, L2i {e2:e}");
            worst = worst.max(e1).max(e2);
        }
        println!("impedance: E^T E blocks vs (4.41) = (3.49) and (4.42): worst rel diff {worst:.2e}");
    }

    #[test]
    fn force_term_is_4_48_and_the_law_is_4_36_as_printed() {
        let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
        let (mut worst_48, mut worst_36) = (0.0f64, 0.0f64);
        for i in 3..=5 {
            for _ in 0..3 {
                let pr = HybridProblem::random(&mut rng, i);
                let inp = inputs(&pr);
                let gamma = impedance_gamma(&impedance_gammas(&inp).unwrap(), 1.1);
                let cf = impedance_closed_form(&inp, gamma).unwrap();
                // (4.48): tau_i = tau_opt - (B^T Q~1 B + Q2)^-1 Q2 M3 f, tau_opt the hinf law.
                let (_, tau_h) = hinf::closed_form(&inp.base, gamma).unwrap();
                let (p, b) = hinf::p_and_b(&inp.base);
                let nr = p.nrows();
                let g2 = gamma * gamma;
                let qt1 = g2 * (g2 * identity(nr) - &p).partial_piv_lu().solve(&p);
                let sg = b.transpose() * &qt1 * &b + inp.base.hw2.q.as_ref();
                let term = sg.partial_piv_lu().solve(inp.base.hw2.q.as_ref() * (inp.m3 * col(inp.f)));
                let tau_48: Vec<f64> = tau_h.iter().enumerate().map(|(k, t)| t - term[(k, 0)]).collect();
                let e48 = rel_err(&cf.tau, &tau_48);
                // Same quantities through other factorizations: ~ cond eps; cond(L1) < 1e5 here, 1e-9.
                assert!(e48 < 1e-9, "i = {i}: (4.48) {e48:e}");
                worst_48 = worst_48.max(e48);
                // (4.36) literally (v = 0): Q~1 = (P^-1 - g^-2 I)^-1; cond(P) < 1e4 keeps it < 1e-7.
                let mut pv = with_force(&pr, pr.f_known.clone());
                pv.base.v.fill(0.0);
                let inp0 = inputs(&pv);
                let cp = cond(p.as_ref());
                assert!(cp < 1e4, "cond(P) = {cp:e}");
                let ir = identity(nr);
                let qt1_lit = (p.partial_piv_lu().solve(&ir) - (1.0 / g2) * &ir).partial_piv_lu().solve(&ir);
                let bi = &inp0.base;
                let rhs = bi.hw2.q.as_ref() * (inp0.m3 * col(inp0.f)) + b.transpose() * &qt1_lit * bi.m1 * (bi.lw * col(bi.w_p))
                    - b.transpose()
                        * ((1.0 / g2) * &qt1_lit + &ir)
                        * bi.m2.transpose()
                        * (bi.hw1.h_t_gamma.as_ref() * col(bi.x_w1))
                    + bi.hw2.h_t_gamma.as_ref() * col(bi.x_w2);
                let lhs = b.transpose() * &qt1_lit * &b + bi.hw2.q.as_ref();
                let lit = to_vec((-lhs.partial_piv_lu().solve(&rhs)).as_ref());
                let e36 = rel_err(&impedance_closed_form(&inp0, gamma).unwrap().tau, &lit);
                assert!(e36 < 1e-7, "i = {i}: (4.36) literal {e36:e}");
                worst_36 = worst_36.max(e36);
            }
        }
        println!(
            "impedance: closed form vs (4.48) decomposition worst {worst_48:.2e}, vs (4.36) as printed worst {worst_36:.2e}"
        );
    }

    #[test]
    fn saddle_inertia_around_gamma_min_which_ignores_the_force() {
        let mut rng = Rng::new(0xD1B5_4A32_D192_ED03);
        for i in 3..=5 {
            for _ in 0..3 {
                let pr = HybridProblem::random(&mut rng, i);
                let inp = inputs(&pr);
                let gs = impedance_gammas(&inp).unwrap();
                // gamma_min_i = gamma_min (4.37): the same computation, whatever f and M3 are.
                let zero = with_force(&pr, vec![0.0; 2 * i]);
                let mut no_m3 = with_force(&pr, pr.f_known.clone());
                no_m3.m3.fill(0.0);
                assert_eq!(impedance_gammas(&inputs(&zero)).unwrap(), gs);
                assert_eq!(impedance_gammas(&inputs(&no_m3)).unwrap(), gs);
                let (gmin, smax) = (gs.gamma_min, gs.sqrt_lambda_max_p);
                let g2 = gmin * gmin;
                let (p, b) = hinf::p_and_b(&inp.base);
                let (nr, nt) = (p.nrows(), b.ncols());
                // The Hessian from the cost (E^T E) has the inertia of (3.53): nt positive, nr negative
                // above gamma_min, one more positive below.
                for (factor, above) in [(1.01, true), (0.99, false)] {
                    let (l1, _) = impedance_game(&inp).stationarity(factor * gmin);
                    let e = sym_eigs(l1.as_ref());
                    let pos = e.iter().filter(|&&x| x > 0.0).count();
                    let amin = e.iter().fold(f64::INFINITY, |m, x| m.min(x.abs()));
                    let amax = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    assert!(amin / amax > 1e-12, "inertia decided by rounding: {:e}", amin / amax);
                    if above {
                        assert_eq!((pos, e.len() - pos), (nt, nr), "gamma = 1.01 gamma_min");
                    } else {
                        assert!(pos > nt, "gamma = 0.99 gamma_min: {pos} positive");
                    }
                    let si = hinf::game(&inp.base).inertia(factor * gmin);
                    let expect = 1.0 - factor * factor; // schur_max / gamma_min^2
                    assert!((si.schur_max / g2 - expect).abs() < 1e-6, "{si:?}");
                    assert!(si.a3_min > 0.0);
                }
                // The thesis rule 1.1 gamma_min below the min-max bound: the closed form refuses it, the
                // direct solve gives the max-min point.
                if 1.1 * gmin < smax * (1.0 - 1e-9) {
                    assert!(matches!(impedance_closed_form(&inp, 1.1 * gmin), Err(SynthesisError::NotPositiveDefinite { .. })));
                    impedance_direct_solve(&inp, 1.1 * gmin).unwrap();
                }
                let mm = hinf::game(&inp.base).inertia(impedance_gamma(&gs, 1.1));
                assert!(mm.disturbance_max < 0.0 && mm.schur_max < 0.0 && mm.torque_min > 0.0, "{mm:?}");
                println!("i = {i}: gamma_min_i = gamma_min = {gmin:.5e}, sqrt(lmax P) = {smax:.5e}");
            }
        }
    }

    #[test]
    fn without_the_force_the_impedance_law_is_the_hinf_law() {
        let mut rng = Rng::new(0x3C6E_F372_FE94_F82B);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            for _ in 0..3 {
                let full = HybridProblem::random(&mut rng, i);
                let f0 = with_force(&full, vec![0.0; 2 * i]);
                let mut m0 = with_force(&full, full.f_known.clone());
                m0.m3.fill(0.0);
                for pr in [&f0, &m0] {
                    let inp = inputs(pr);
                    let gamma = impedance_gamma(&impedance_gammas(&inp).unwrap(), 1.1);
                    let (r_h, tau_h) = hinf::closed_form(&inp.base, gamma).unwrap();
                    let (r_hd, tau_hd) = hinf::direct_solve(&inp.base, gamma);
                    let cf = impedance_closed_form(&inp, gamma).unwrap();
                    let ds = impedance_direct_solve(&inp, gamma).unwrap();
                    // Same mathematics, other operation order: size cond(L1) eps < 1e-9 (cond < 1e5).
                    let errs = [rel_err(&cf.tau, &tau_h), rel_err(&cf.r, &r_h), rel_err(&ds.tau, &tau_hd), rel_err(&ds.r, &r_hd)];
                    assert!(errs.iter().all(|&e| e < 1e-9), "i = {i}: {errs:?}");
                    worst = errs.iter().fold(worst, |m, &e| m.max(e));
                }
            }
        }
        println!("impedance with f = 0 or M3 = 0 vs hinf: worst rel err {worst:.2e}");
    }

    #[test]
    fn corollary_4_2_scaled_force() {
        let mut rng = Rng::new(0x6C62_272E_07BB_0142);
        let mut worst = 0.0f64;
        for i in [3, 4, 5] {
            let pr = HybridProblem::random(&mut rng, i);
            let inp = inputs(&pr);
            let gs = impedance_gammas(&inp).unwrap();
            let gamma = impedance_gamma(&gs, 1.1);
            let (_, tau_h) = hinf::closed_form(&inp.base, gamma).unwrap();
            let tau_1 = impedance_closed_form(&inp, gamma).unwrap().tau;
            for alpha in [0.1, 0.5, 2.0, 10.0] {
                let scaled = with_force(&pr, pr.f_known.iter().map(|f| alpha * f).collect());
                let sin = inputs(&scaled);
                // gamma_min_i is unchanged ((4.75)'s proviso) ...
                assert_eq!(impedance_gammas(&sin).unwrap(), gs);
                // ... the torque is affine in alpha: tau_opt + alpha (tau_i(f) - tau_opt) ((4.75) = (4.36) at alpha f).
                let t = impedance_closed_form(&sin, gamma).unwrap().tau;
                let pred: Vec<f64> = tau_h.iter().zip(&tau_1).map(|(h, t1)| h + alpha * (t1 - h)).collect();
                let e = rel_err(&t, &pred);
                assert!(e < 1e-9, "alpha = {alpha}: {e:e}");
                // The alpha-game from the cost, z2 = H2 (tau + alpha M3 f): the same (direct solve, M3 scaled).
                let mut am3 = with_force(&pr, pr.f_known.clone());
                am3.m3 = &pr.m3 * alpha;
                let ds = impedance_direct_solve(&inputs(&am3), gamma).unwrap();
                let e2 = rel_err(&ds.tau, &t);
                assert!(e2 < 1e-9, "alpha = {alpha}: alpha-game {e2:e}");
                // And it does move the torque (unlike Theorem 4.3 for the hybrid law's worst-case force).
                assert!(rel_err(&t, &tau_1) > 1e-6);
                worst = worst.max(e).max(e2);
            }
        }
        println!(
            "Corollary 4.2: tau(alpha f) affine in alpha and equal to the alpha-game: worst {worst:.2e}; gamma_min unchanged"
        );
    }

    #[test]
    fn corollary_4_2_weight_state_update() {
        // Closed run with a constant measured force held over the horizon: (alpha, f) is the same as
        // (1, alpha f) in both the known force and the W2 update, and differs from (1, f) from the first sample.
        let mut rng = Rng::new(0x1405_7B7E_F767_814F);
        let i = 4;
        let pr = HybridProblem::random(&mut rng, i);
        let j = jacobian_of(&pr.base);
        let w2 = pr.base.w.w2.clone();
        let gamma = impedance_gamma(&impedance_gammas(&inputs(&pr)).unwrap(), 1.1);
        let run = |alpha: f64, f: [f64; 2]| -> Vec<Vec<f64>> {
            let mut x_w2 = pr.base.x_w2.clone();
            let mut taus = Vec::new();
            for _ in 0..5 {
                let held = crate::synthesis::hybrid::hold_force(&[alpha * f[0], alpha * f[1]], i);
                let mut h = with_force(&pr, held);
                h.base.x_w2 = x_w2.clone();
                let tau = impedance_closed_form(&inputs(&h), gamma).unwrap().tau[..2].to_vec();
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
        let alpha = 0.4;
        let f = [3.0, -1.5];
        let a = run(alpha, f);
        let b = run(1.0, [alpha * f[0], alpha * f[1]]);
        let c = run(1.0, f);
        let d_ab = a.iter().zip(&b).map(|(x, y)| rel_err(x, y)).fold(0.0f64, f64::max);
        assert!(d_ab < 1e-12, "{d_ab:e}");
        assert!(rel_err(&a[0], &c[0]) > 1e-6, "the force enters the torque directly (4.48)");
        println!(
            "impedance, alpha = {alpha}: (alpha, f) vs (1, alpha f) {d_ab:.1e}; vs (1, f) at the first sample {:.2e}",
            rel_err(&a[0], &c[0])
        );
    }
}
