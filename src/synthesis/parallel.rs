//! The parallel manipulator's law of Proposition 5.2 (5.38)-(5.41), on the shared game
//! (docs/parallel.md; conventions of [`super::hinf`] and [`super::impedance`]).
//!
//! # The game (one horizon, sample k)
//!
//! Players as in Theorem 3.1: the actuator forces tau (ni, minimizer) and the reference
//! disturbance r (3li, maximizer). The passive joints' torques tau_p (n_p i, measured, held over
//! the horizon) are known, and reach the actuators through M4 = blockdiag(-B_a^T (B_p^-1)^T)
//! (5.41), the projection (5.37). The proof of Proposition 5.2 takes Theorem 4.1 with M3 = I and
//! M4 tau_p as the known torque, so that tau_p enters the torque weight only:
//!
//! ```text
//! z1 = H1 M2 (r + v - M1 (Lw w_p + Ltau tau)) + Gamma1 x_w1
//! z2 = H2 (tau + M4 tau_p) + Gamma2 x_w2
//! J  = |z1|^2 + |z2|^2 - gamma^2 |r|^2,   min over tau, max over r
//! ```
//!
//! with x = [r; tau; tau_p; w_p; x_w1; x_w2; v] ([`parallel_game`]). The closed form is Theorem
//! 3.1's with the known torque offset d = M4 tau_p ([`HinfWorkspace::set_torque_offset`]), the
//! form the controller runs: (5.38) is (5.5), the bias-removal law, with tau_g - tau replaced by
//! M4 tau_p.
//!
//! # gamma_min_c (5.39)
//!
//! L1 of this game is Theorem 3.1's (3.49): tau_p is known, not a player. So gamma_min_c is
//! gamma_min (3.29) at the same P, B, Q2 and depends neither on M4 nor on tau_p, which is what
//! (5.39) = (5.3) prints (tested, with the literal formula).
//!
//! # Departures from the text
//!
//! - (5.40) and (5.44) write the update of x_w1 with A_w1, B_w1 driven by tau + M4 tau_p: that is
//!   the input of the torque weight W2, whose state is meant (as (5.7) has it for bias removal);
//!   the controller feeds W2 with tau + M4 tau_p.
//! - The text beside (5.36) writes dq_p/dq_a = B_p^+ B_a and then (5.37) with the sign that
//!   dq_p/dq_a = -B_p^+ B_a gives: the minus of (5.28) is meant (src/parallel.rs).
//! - The controller's default (`passive_compensation`) goes further than the proposition: its
//!   predictor learns from tau + M4 tau_p, the force the closed chain's active coordinates feel,
//!   and the actuators are given tau_opt - M4 tau_p (docs/parallel.md, "What tau_p buys").

use super::game::{Game, Law, Layout, Role};
use super::hinf::{HinfInputs, HinfWorkspace};
use super::{col, SynthesisError};
use faer::{Mat, MatRef};

/// Everything Proposition 5.2 needs at one sample: Theorem 3.1's inputs, M4 and the measured tau_p.
#[derive(Clone, Copy, Debug)]
pub struct ParallelInputs<'a> {
    /// M1, M2, Lw, Ltau, W1, W2, w_p, x_w1, x_w2 (x_w2 driven by tau + M4 tau_p), v as for Theorem 3.1.
    pub base: HinfInputs<'a>,
    /// M4 (5.41), ni x n_p i ([`m4_from_block`]).
    pub m4: MatRef<'a, f64>,
    /// The passive joints' torques over the horizon (n_p i).
    pub tau_p: &'a [f64],
}

/// M4 (5.41): `i` copies of the projection block -B_a^T (B_p^-1)^T (n x n_p) on the diagonal.
pub fn m4_from_block(block: MatRef<'_, f64>, i: usize) -> Mat<f64> {
    let (n, np) = block.shape();
    let mut m4 = Mat::zeros(n * i, np * i);
    for k in 0..i {
        m4.as_mut().submatrix_mut(n * k, np * k, n, np).copy_from(block);
    }
    m4
}

/// The blocks of x = [r; tau; tau_p; w_p; x_w1; x_w2; v], every size checked.
pub fn parallel_layout(inp: &ParallelInputs<'_>) -> Layout {
    let (_, nt) = inp.base.check();
    assert_eq!(inp.m4.nrows(), nt, "M4 size (rows: ni)");
    assert_eq!(inp.tau_p.len(), inp.m4.ncols(), "tau_p length (n_p i)");
    let mut blocks = inp.base.blocks(true);
    blocks.insert(2, ("tau_p", Role::Known, inp.m4.ncols()));
    Layout::new(&blocks)
}

/// The game of Proposition 5.2: z = [z1; z2] = E x, the passive torques entering the torque weight as H2 M4 tau_p.
pub fn parallel_game(inp: &ParallelInputs<'_>) -> Game {
    let b = &inp.base;
    let n1 = b.hw1.h.nrows();
    let mut g = Game::new(b.shared_rows(), parallel_layout(inp));
    b.put_tracking_and_torque(&mut g);
    g.put(n1, "tau_p", (b.hw2.h.as_ref() * inp.m4).as_ref());
    g.know("tau_p", inp.tau_p);
    g
}

/// The known torque offset d = M4 tau_p over the horizon (ni).
pub fn passive_offset(inp: &ParallelInputs<'_>) -> Vec<f64> {
    let d = inp.m4 * col(inp.tau_p);
    (0..d.nrows()).map(|k| d[(k, 0)]).collect()
}

/// A workspace for these inputs' sizes.
fn workspace(inp: &ParallelInputs<'_>) -> HinfWorkspace {
    let b = &inp.base;
    let i = b.hw2.horizon;
    HinfWorkspace::new(b.ltau.ncols() / i, b.m1.nrows() / (3 * i), i, b.x_w1.len(), b.x_w2.len())
}

/// (gamma_min_c (5.39), sqrt(lambda_max P)): Theorem 3.1's, in the Schur form (no P^-1).
pub fn parallel_gammas(inp: &ParallelInputs<'_>) -> Result<(f64, f64), SynthesisError> {
    parallel_layout(inp);
    workspace(inp).prepare(&inp.base)
}

/// (5.38) at a given gamma: (r_wc, tau) through Theorem 3.1's workspace with the offset M4 tau_p.
pub fn parallel_closed_form(inp: &ParallelInputs<'_>, gamma: f64) -> Result<(Vec<f64>, Vec<f64>), SynthesisError> {
    parallel_layout(inp);
    let mut ws = workspace(inp);
    ws.set_torque_offset(&passive_offset(inp));
    ws.prepare(&inp.base)?;
    ws.solve_at(&inp.base, gamma)?;
    Ok((ws.r_wc().to_vec(), ws.tau().to_vec()))
}

/// Proposition 5.2 on the shared game.
pub struct Parallel;

impl Law for Parallel {
    const NAME: &'static str = "parallel";
    type Inputs<'a> = ParallelInputs<'a>;
    fn game(inp: &ParallelInputs<'_>) -> Game {
        parallel_game(inp)
    }
    fn gamma(inp: &ParallelInputs<'_>, gamma_factor: f64) -> Result<f64, SynthesisError> {
        let (gamma_min, sqrt_lambda_max_p) = parallel_gammas(inp)?;
        Ok(gamma_factor * gamma_min.max(sqrt_lambda_max_p))
    }
    fn closed_form(inp: &ParallelInputs<'_>, gamma: f64) -> Result<Vec<f64>, SynthesisError> {
        let (r, tau) = parallel_closed_form(inp, gamma)?;
        Ok(r.into_iter().chain(tau).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Kinematics;
    use crate::parallel::Planar3Rpr;
    use crate::synthesis::game::tests::check_law;
    use crate::synthesis::hinf::tests::{Problem, Rng};
    use crate::synthesis::hinf::{self, gamma_min_literal};

    /// A sample on the 3-RPR at a random regular pose near its home, with its M4 and random tau_p.
    fn problem(rng: &mut Rng, i: usize) -> (Problem, Mat<f64>, Vec<f64>) {
        let robot = Planar3Rpr::default_robot();
        let h = robot.home;
        let x = [h[0] + rng.uniform(-0.15, 0.15), h[1] + rng.uniform(-0.15, 0.15), rng.uniform(-0.3, 0.3)];
        let qa = robot.actuators(&x);
        let pr = Problem::on_arm_at(rng, i, &robot, &qa, None);
        let mut block = Mat::zeros(3, 6);
        robot.passive_projection(&qa, block.as_mut()).unwrap();
        let tau_p = rng.vec(6 * i);
        (pr, m4_from_block(block.as_ref(), i), tau_p)
    }

    #[test]
    fn the_parallel_law_is_the_direct_solve_of_its_game_at_a_min_max_saddle() {
        let mut rng = Rng::new(0x5DEE_CE66_D1CE_4E5B);
        let mut worst = (0.0f64, 0.0f64);
        for i in 3..=6 {
            for _ in 0..3 {
                let (pr, m4, tau_p) = problem(&mut rng, i);
                let inp = ParallelInputs { base: pr.inputs(), m4: m4.as_ref(), tau_p: &tau_p };
                let (e, c) = check_law::<Parallel>(&inp, &mut rng);
                worst = (worst.0.max(e), worst.1.max(c));
            }
        }
        println!("parallel (5.38): closed form vs direct solve worst rel err {:.2e}, cond(L1) {:.2e}", worst.0, worst.1);
    }

    #[test]
    fn gamma_min_c_is_5_39_and_does_not_depend_on_the_passive_torques() {
        let mut rng = Rng::new(0x1405_7B7E_F767_814F);
        for i in 3..=5 {
            let (pr, m4, tau_p) = problem(&mut rng, i);
            let inp = ParallelInputs { base: pr.inputs(), m4: m4.as_ref(), tau_p: &tau_p };
            let (gmin, _) = parallel_gammas(&inp).unwrap();
            // (5.39) literally: sqrt(lambda_max[(I + B B^T)((M2^T Q1 M2)^-1 + B Q2^-1 B^T)^-1]), B = M1 Ltau
            let (p, b) = hinf::p_and_b(&inp.base);
            let literal = gamma_min_literal(p.as_ref(), b.as_ref(), inp.base.hw2.q.as_ref());
            // two factorizations of the same quantity: cond(P) eps, P well conditioned here
            assert!((gmin - literal).abs() < 1e-8 * literal, "i = {i}: safe {gmin} vs (5.39) {literal}");
            // the same with other passive torques and another projection
            let (tau_p2, m4b) = (rng.vec(6 * i), 3.0 * &m4);
            let other = ParallelInputs { base: pr.inputs(), m4: m4b.as_ref(), tau_p: &tau_p2 };
            assert_eq!(parallel_gammas(&other).unwrap().0, gmin);
        }
    }

    #[test]
    fn the_passive_torques_move_the_torque_as_the_offset_of_the_torque_weight() {
        // tau_p = 0 is Theorem 3.1; with tau_p the torque changes by -(B^T Q~1 B + Q2)^-1 Q2 M4 tau_p
        // (the known-offset term of (4.48) with M3 f -> M4 tau_p): linear in tau_p
        let mut rng = Rng::new(0xD1B5_4A32_D192_ED03);
        let (pr, m4, tau_p) = problem(&mut rng, 4);
        let zero = vec![0.0; tau_p.len()];
        let at = |t: &[f64]| {
            let inp = ParallelInputs { base: pr.inputs(), m4: m4.as_ref(), tau_p: t };
            parallel_closed_form(&inp, 1.1 * parallel_gammas(&inp).unwrap().1).unwrap().1
        };
        let gamma = 1.1 * parallel_gammas(&ParallelInputs { base: pr.inputs(), m4: m4.as_ref(), tau_p: &zero }).unwrap().1;
        let (_, tau_h) = hinf::closed_form(&pr.inputs(), gamma).unwrap();
        let t0 = at(&zero);
        assert!(hinf::tests::rel_err(&t0, &tau_h) < 1e-10);
        let double: Vec<f64> = tau_p.iter().map(|t| 2.0 * t).collect();
        let (t1, t2) = (at(&tau_p), at(&double));
        let lin: Vec<f64> = t0.iter().zip(&t1).map(|(a, b)| 2.0 * b - a).collect();
        assert!(hinf::tests::rel_err(&t2, &lin) < 1e-9);
        assert!(hinf::tests::rel_err(&t1, &t0) > 1e-6, "tau_p moved nothing");
    }
}
