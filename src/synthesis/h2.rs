//! Operational-space H2 law of Theorem 3.2: as written (3.65), and with the reference preview.
//!
//! The preview form is the gamma -> infinity limit of the working H-infinity law
//! ([`super::hinf`]): the disturbance r is zero, the known column v = r_known - c, and the weight
//! states stay in the cost, so
//! tau = -(B^T P B + Q2)^-1 [B^T P (M1 Lw w_p - v) - B^T M2^T H1^T Gamma1 x_w1 + H2^T Gamma2 x_w2].
//! Thesis disagreement: (3.65) drops the weight states and the reference
//! (the text says so); kept as written in [`h2_as_written`], extended in [`h2_closed_form`].

use super::{col, to_vec};
use faer::prelude::*;
use faer::MatRef;

use super::game::{Game, Law, Layout};
use super::hinf::{p_and_b, HinfInputs, HinfWorkspace};
use super::SynthesisError;

/// (3.65) exactly: tau = -(B^T P B + Q2)^-1 B^T P M1 Lw w_p with P = M2^T Q1 M2, B = M1 Ltau.
pub fn h2_as_written(
    m1: MatRef<'_, f64>,
    m2: MatRef<'_, f64>,
    lw: MatRef<'_, f64>,
    ltau: MatRef<'_, f64>,
    q1: MatRef<'_, f64>,
    q2: MatRef<'_, f64>,
    w_p: &[f64],
) -> Vec<f64> {
    let p = m2.transpose() * q1 * m2;
    let b = m1 * ltau;
    let pb = &p * &b;
    let a3 = b.transpose() * &pb + q2;
    let rhs = -(pb.transpose() * (m1 * (lw * col(w_p))));
    to_vec(a3.llt(faer::Side::Lower).expect("B^T P B + Q2 > 0").solve(&rhs).as_ref())
}

/// H2 with the reference preview and the weight states: closed form (3.65 extended), Cholesky of
/// B^T P B + Q2 (+ (Kn Ltau)^T Kn Ltau with the posture term), dense.
pub fn h2_closed_form(inp: &HinfInputs<'_>) -> Vec<f64> {
    let (p, b) = p_and_b(inp);
    let mut a3 = b.transpose() * &p * &b + inp.hw2.q.as_ref();
    let lw_wp = inp.lw * col(inp.w_p);
    let a = inp.m1 * &lw_wp;
    let gxv = inp.m2.transpose() * (inp.hw1.h_t_gamma.as_ref() * col(inp.x_w1));
    let u = &p * (&a - col(inp.v)) - &gxv;
    let mut rhs = -(b.transpose() * &u + inp.hw2.h_t_gamma.as_ref() * col(inp.x_w2));
    if let Some(posture) = &inp.posture {
        let kl = posture.kn * inp.ltau;
        a3 += kl.transpose() * &kl;
        rhs -= kl.transpose() * (posture.kn * (&lw_wp - col(posture.y_ref)));
    }
    to_vec(a3.llt(faer::Side::Lower).expect("B^T P B + Q2 > 0").solve(&rhs).as_ref())
}

/// The game of the H2 law: that of Theorem 3.1 without the disturbance r (gamma -> infinity),
/// x = [tau; w_p; x_w1; x_w2; v].
pub fn h2_game(inp: &HinfInputs<'_>) -> Game {
    let mut g = Game::new(inp.shared_rows(), Layout::new(&inp.blocks(false)));
    inp.put_tracking_and_torque(&mut g);
    g
}

/// Direct solve of the H2 stationarity condition: the tau block row of L1 [0; tau] = -L2 `[known]` (3.49), (3.50), dense LU.
pub fn h2_direct_solve(inp: &HinfInputs<'_>) -> Vec<f64> {
    h2_game(inp).direct_solve(0.0, "B^T P B + Q2").unwrap_or_else(|_| vec![f64::NAN; inp.ltau.ncols()])
}

/// Theorem 3.2 with the preview on the shared game (no maximizer: gamma is unused).
pub struct H2;

impl Law for H2 {
    const NAME: &'static str = "h2";
    type Inputs<'a> = HinfInputs<'a>;
    fn game(inp: &HinfInputs<'_>) -> Game {
        h2_game(inp)
    }
    fn gamma(_: &HinfInputs<'_>, _: f64) -> Result<f64, SynthesisError> {
        Ok(0.0)
    }
    /// The workspace's allocation-free form, the one the controller runs.
    fn closed_form(inp: &HinfInputs<'_>, _: f64) -> Result<Vec<f64>, SynthesisError> {
        let i = inp.hw2.horizon;
        let (n, l) = (inp.hw2.h.ncols() / i, inp.m1.nrows() / (3 * i));
        let mut ws = HinfWorkspace::new(n, l, i, inp.hw1.h_t_gamma.ncols(), inp.hw2.h_t_gamma.ncols());
        ws.prepare(inp)?;
        ws.solve_h2(inp)?;
        Ok(ws.tau().to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthesis::hinf::closed_form;
    use crate::synthesis::hinf::tests::{cond, rel_err, Problem, Rng};

    #[test]
    fn h2_closed_form_equals_direct_solve_and_hessian_is_positive() {
        let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
        let mut worst = 0.0f64;
        for i in 3..=5 {
            for _ in 0..3 {
                let pr = Problem::random(&mut rng, i);
                let inp = pr.inputs();
                let (p, b) = p_and_b(&inp);
                let a3 = b.transpose() * &p * &b + inp.hw2.q.as_ref();
                let c3 = cond(a3.as_ref());
                // Forward errors ~ size * cond(A3) * eps; cond(A3) < 1e6 keeps them below 1e-9.
                assert!(c3 < 1e6, "cond(A3) = {c3:e}");
                let e = rel_err(&h2_closed_form(&inp), &h2_direct_solve(&inp));
                assert!(e < 1e-9, "H2 closed form vs direct: {e:e}");
                // The only player is tau: its Hessian A3 = B^T P B + Q2 must be positive definite.
                let eig = a3.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
                assert!(eig.iter().all(|&x| x > 0.0));
                worst = worst.max(e);
            }
        }
        println!("H2 closed form vs direct solve: worst rel err {worst:.2e}");
    }

    #[test]
    fn h2_preview_is_the_gamma_to_infinity_limit_of_hinf() {
        let mut rng = Rng::new(0x6C62_272E_07BB_0142);
        for i in 3..=5 {
            let pr = Problem::random(&mut rng, i);
            let inp = pr.inputs();
            let mut ws = HinfWorkspace::new(2, 2, i, pr.w.w1.states(), pr.w.w2.states());
            let (_, smax) = ws.prepare(&inp).unwrap();
            // Q~1 = P + P^2 / gamma^2 + ...: at gamma = 1e5 sqrt(lambda_max P) the law differs from
            // its limit by ~ 1e-10 relative (times cond(B^T P B + Q2)); 1e-7 leaves room for that.
            let (_, tau) = closed_form(&inp, 1e5 * smax).unwrap();
            let e = rel_err(&tau, &h2_closed_form(&inp));
            assert!(e < 1e-7, "i = {i}: {e:e}");
        }
    }

    #[test]
    fn workspace_h2_equals_the_closed_form() {
        let mut rng = Rng::new(0x9E37_79B9_7F4A_7C15);
        for i in 3..=5 {
            // the 2R arm, and the redundant 3R arm with the posture term
            let (pr, n) =
                if i == 5 { (Problem::redundant(&mut rng, i, 100.0, 10.0), 3) } else { (Problem::random(&mut rng, i), 2) };
            let inp = pr.inputs();
            let mut ws = HinfWorkspace::new(n, 2, i, pr.w.w1.states(), pr.w.w2.states());
            ws.prepare(&inp).unwrap();
            ws.solve_h2(&inp).unwrap();
            // Same formula, Cholesky in both: rounding times cond(A3) < 1e6 (checked above), 1e-9.
            let e = rel_err(ws.tau(), &h2_closed_form(&inp));
            assert!(e < 1e-9, "i = {i}: {e:e}");
            assert!(ws.r_wc().iter().all(|&r| r == 0.0));
        }
    }

    #[test]
    fn h2_as_written_is_the_preview_law_without_known_terms() {
        let mut rng = Rng::new(0x1405_7B7E_F767_814F);
        let mut pr = Problem::random(&mut rng, 4);
        pr.x_w1.iter_mut().for_each(|x| *x = 0.0);
        pr.x_w2.iter_mut().for_each(|x| *x = 0.0);
        pr.v.iter_mut().for_each(|x| *x = 0.0);
        let inp = pr.inputs();
        let tw = h2_as_written(inp.m1, inp.m2, inp.lw, inp.ltau, inp.hw1.q.as_ref(), inp.hw2.q.as_ref(), inp.w_p);
        // Same formula, different operation order: rounding only (cond(A3) small here), 1e-12.
        let e = rel_err(&tw, &h2_closed_form(&inp));
        assert!(e < 1e-12, "{e:e}");
    }
}
