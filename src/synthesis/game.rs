//! The horizon game every law plays, written once (docs/design.md, "Control").
//!
//! A law's game at one sample is a generalized plant `z = E x`: the stacked weighted outputs z
//! (z1 = weighted tracking error, z2 = weighted torque, ...) as a linear map of
//! `x = [maximizers; minimizer; known]`, where the maximizers are the disturbances (the reference
//! disturbance r, the uncertainty s of the robust law, the force f of the hybrid law), the
//! minimizer is the torque over the horizon and the known blocks are what the sample fixes (the
//! past window w_p, the weight states, the known reference column v, a measured force). The cost
//! is `J = |E x|^2 - gamma^2 |maximizers|^2`; its stationarity conditions are
//! `L1 [players] = -L2 [known]` with `[L1 L2]` the players' block rows of
//! `E^T E - gamma^2 diag(I, 0)`. A law describes its game by filling E block by block
//! ([`Game::put`]); the stationarity system, the direct solve of it, the cost and the inertia
//! checks are here. This is the allocating reference every law's closed form is tested against;
//! the laws' workspaces are the allocation-free per-sample forms.
//!
//! python-control builds its generalized plant the same way (`augw`) and every synthesis
//! consumes it.

use faer::prelude::*;
use faer::Mat;

use super::SynthesisError;
use super::{col, sym_eigs};

/// What a block of x is to the game.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A disturbance: maximizes J, penalized by gamma^2 |.|^2.
    Maximizer,
    /// The torque over the horizon: minimizes J.
    Minimizer,
    /// Fixed at the sample.
    Known,
}

/// One column block of x.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Block {
    /// Its name in the law's documentation (r, tau, w_p, x_w1, ...).
    pub name: &'static str,
    /// Maximizer, minimizer or known.
    pub role: Role,
    /// First column in x.
    pub start: usize,
    /// Length.
    pub len: usize,
}

/// The column blocks of x in order, with their roles: a law's sizes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    blocks: Vec<Block>,
    players: usize,
    maximizers: usize,
}

impl Layout {
    /// The blocks (name, role, length): maximizers first, then the one minimizer, then the known
    /// blocks (the order of L1's block rows).
    pub fn new(blocks: &[(&'static str, Role, usize)]) -> Self {
        let rank = |r: Role| match r {
            Role::Maximizer => 0,
            Role::Minimizer => 1,
            Role::Known => 2,
        };
        assert!(blocks.windows(2).all(|w| rank(w[0].1) <= rank(w[1].1)), "blocks: maximizers, minimizer, known");
        assert_eq!(blocks.iter().filter(|b| b.1 == Role::Minimizer).count(), 1, "one minimizer");
        let mut start = 0;
        let blocks: Vec<Block> = blocks
            .iter()
            .map(|&(name, role, len)| {
                let b = Block { name, role, start, len };
                start += len;
                b
            })
            .collect();
        let sum = |keep: &dyn Fn(Role) -> bool| blocks.iter().filter(|b| keep(b.role)).map(|b| b.len).sum();
        let players = sum(&|r| r != Role::Known);
        let maximizers = sum(&|r| r == Role::Maximizer);
        Layout { blocks, players, maximizers }
    }

    /// The block called `name`.
    pub fn block(&self, name: &str) -> &Block {
        self.blocks.iter().find(|b| b.name == name).unwrap_or_else(|| panic!("no block {name}"))
    }

    /// Whether there is a block called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.blocks.iter().any(|b| b.name == name)
    }

    /// The length of block `name`.
    pub fn len(&self, name: &str) -> usize {
        self.block(name).len
    }

    /// The column blocks in order.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Length of [maximizers; minimizer].
    pub fn players(&self) -> usize {
        self.players
    }

    /// Length of the maximizers.
    pub fn maximizers(&self) -> usize {
        self.maximizers
    }

    /// Length of the known blocks.
    pub fn known(&self) -> usize {
        self.blocks.last().map_or(0, |b| b.start + b.len) - self.players
    }
}

/// The game z = E x of one sample, with the values of its known blocks.
#[derive(Clone, Debug)]
pub struct Game {
    e: Mat<f64>,
    layout: Layout,
    known: Vec<f64>,
}

/// Inertia of the stationarity matrix L1 at a gamma: the saddle conditions of Lemma 3.5, in
/// eigenvalue extremes (L1 = [A1 A2; A2^T A3], A1 the maximizers' block, A3 the minimizer's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GameInertia {
    /// lambda_min(A3): the minimum condition for the torque holds iff > 0.
    pub a3_min: f64,
    /// lambda_max of the maximizers' block after eliminating the torque, A1 - A2 A3^-1 A2^T:
    /// the maximum condition of the max-min point holds iff < 0 (gamma above gamma_min).
    pub schur_max: f64,
    /// lambda_max of the last maximizer block of that Schur complement (-inf with one maximizer block).
    pub last_schur_max: f64,
    /// lambda_max of the first maximizer block after eliminating the torque and the other maximizers
    /// (equals `schur_max` with one maximizer block).
    pub first_schur_max: f64,
    /// lambda_max(A1): the maximizers' block alone is concave iff < 0 (the min-max saddle).
    pub disturbance_max: f64,
    /// lambda_min of the torque block after eliminating the maximizers, A3 - A2^T A1^-1 A2
    /// (meaningful when disturbance_max < 0).
    pub torque_min: f64,
    /// Positive eigenvalues of L1: the minimizer's length at a saddle (Haynsworth).
    pub l1_positive: usize,
    /// Negative eigenvalues of L1: the maximizers' length at a saddle.
    pub l1_negative: usize,
    /// min |lambda(L1)| / max |lambda(L1)|: how clearly the counts are determined.
    pub l1_min_rel: f64,
}

impl Game {
    /// A zero E with `rows` outputs over the columns of `layout`.
    pub fn new(rows: usize, layout: Layout) -> Self {
        Game { e: Mat::zeros(rows, layout.players() + layout.known()), known: vec![0.0; layout.known()], layout }
    }

    /// The blocks of x.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// E[row0.., block's columns] = m.
    pub fn put(&mut self, row0: usize, name: &str, m: MatRef<'_, f64>) {
        let b = self.layout.block(name);
        assert_eq!(m.ncols(), b.len, "columns of the {name} entry");
        let (start, len) = (b.start, b.len);
        self.e.as_mut().submatrix_mut(row0, start, m.nrows(), len).copy_from(m);
    }

    /// The value of the known block `name`.
    pub fn know(&mut self, name: &str, value: &[f64]) {
        let b = self.layout.block(name);
        assert_eq!(b.role, Role::Known, "{name} is a player");
        assert_eq!(value.len(), b.len, "length of {name}");
        let start = b.start - self.layout.players();
        self.known[start..start + value.len()].copy_from_slice(value);
    }

    /// E.
    pub fn e(&self) -> MatRef<'_, f64> {
        self.e.as_ref()
    }

    /// Length of [maximizers; minimizer].
    pub fn players(&self) -> usize {
        self.layout.players()
    }

    /// Length of the maximizers.
    pub fn maximizers(&self) -> usize {
        self.layout.maximizers()
    }

    /// The known vector.
    pub fn known(&self) -> &[f64] {
        &self.known
    }

    /// The block `name` of a players' vector.
    pub fn part<'x>(&self, x: &'x [f64], name: &str) -> &'x [f64] {
        let b = self.layout.block(name);
        &x[b.start..b.start + b.len]
    }

    /// (L1, L2): the players' block rows of E^T E - gamma^2 diag(I_maximizers, 0).
    pub fn stationarity(&self, gamma: f64) -> (Mat<f64>, Mat<f64>) {
        let mut m = self.e.transpose() * &self.e;
        for k in 0..self.maximizers() {
            m[(k, k)] -= gamma * gamma;
        }
        let np = self.players();
        let l1 = m.as_ref().submatrix(0, 0, np, np).to_owned();
        let l2 = m.as_ref().submatrix(0, np, np, m.ncols() - np).to_owned();
        (l1, l2)
    }

    /// The stationary point `-L1^-1 L2 [known]` (dense LU): for any gamma with L1 invertible (the
    /// min-max saddle above the min-max bound, the max-min point between gamma_min and it).
    pub fn direct_solve(&self, gamma: f64, stage: &'static str) -> Result<Vec<f64>, SynthesisError> {
        let (l1, l2) = self.stationarity(gamma);
        let sol = l1.partial_piv_lu().solve(-(&l2 * col(&self.known)));
        let x: Vec<f64> = (0..sol.nrows()).map(|k| sol[(k, 0)]).collect();
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(SynthesisError::Singular { stage, gamma })
        }
    }

    /// J = |E [players; known]|^2 - gamma^2 |maximizers|^2.
    pub fn cost(&self, players: &[f64], gamma: f64) -> f64 {
        assert_eq!(players.len(), self.players(), "players' length");
        let x: Vec<f64> = players.iter().chain(&self.known).copied().collect();
        let z = &self.e * col(&x);
        let zz: f64 = (0..z.nrows()).map(|k| z[(k, 0)] * z[(k, 0)]).sum();
        let dd: f64 = players[..self.maximizers()].iter().map(|x| x * x).sum();
        zz - gamma * gamma * dd
    }

    /// The saddle conditions of L1 at gamma (allocating, for checks).
    pub fn inertia(&self, gamma: f64) -> GameInertia {
        let (l1, _) = self.stationarity(gamma);
        let (nd, nt) = (self.maximizers(), self.players() - self.maximizers());
        let blk = |r0, c0, nrow, ncol| l1.as_ref().submatrix(r0, c0, nrow, ncol).to_owned();
        let (a1, a2, a3) = (blk(0, 0, nd, nd), blk(0, nd, nd, nt), blk(nd, nd, nt, nt));
        let schur = &a1 - &a2 * a3.partial_piv_lu().solve(a2.transpose().to_owned());
        let torque = &a3 - a2.transpose() * a1.partial_piv_lu().solve(&a2);
        let lmax = |m: MatRef<'_, f64>| sym_eigs(m).last().copied().unwrap_or(f64::NEG_INFINITY);
        let first = self.layout.blocks.iter().find(|b| b.role == Role::Maximizer).map_or(0, |b| b.len);
        let (first_schur_max, last_schur_max) = if first == nd {
            (lmax(schur.as_ref()), f64::NEG_INFINITY)
        } else {
            let rest = nd - first;
            let s11 = schur.as_ref().submatrix(0, 0, first, first);
            let s12 = schur.as_ref().submatrix(0, first, first, rest);
            let s22 = schur.as_ref().submatrix(first, first, rest, rest);
            let nested = s11 - s12 * s22.partial_piv_lu().solve(s12.transpose().to_owned());
            (lmax(nested.as_ref()), lmax(s22))
        };
        let e_l1 = sym_eigs(l1.as_ref());
        let amax = e_l1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let amin = e_l1.iter().fold(f64::INFINITY, |m, x| m.min(x.abs()));
        GameInertia {
            a3_min: sym_eigs(a3.as_ref())[0],
            schur_max: lmax(schur.as_ref()),
            last_schur_max,
            first_schur_max,
            disturbance_max: lmax(a1.as_ref()),
            torque_min: sym_eigs(torque.as_ref())[0],
            l1_positive: e_l1.iter().filter(|&&x| x > 0.0).count(),
            l1_negative: e_l1.iter().filter(|&&x| x < 0.0).count(),
            l1_min_rel: amin / amax,
        }
    }
}

/// A control law as a game and its closed form: what the generic tests check for every law.
pub trait Law {
    /// The law's name in test messages.
    const NAME: &'static str;
    /// Everything the law needs at one sample.
    type Inputs<'a>;
    /// The game at these inputs.
    fn game(inp: &Self::Inputs<'_>) -> Game;
    /// The gamma the controller uses at `gamma_factor` (a min-max saddle; unused by a law without maximizers).
    fn gamma(inp: &Self::Inputs<'_>, gamma_factor: f64) -> Result<f64, SynthesisError>;
    /// The closed form at gamma: the players stacked as in the game.
    fn closed_form(inp: &Self::Inputs<'_>, gamma: f64) -> Result<Vec<f64>, SynthesisError>;
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::synthesis::hinf::tests::{cond, rel_err, Rng};

    /// The generic checks of one law on one problem at gamma_factor 1.1: the closed form equals
    /// the direct solve of the game's stationarity system; the point is a min-max saddle of the
    /// cost (random perturbations of the maximizers lower J, of the torque raise it); L1 has the
    /// saddle's inertia. Returns (relative error, cond(L1)).
    pub(crate) fn check_law<L: Law>(inp: &L::Inputs<'_>, rng: &mut Rng) -> (f64, f64) {
        let game = L::game(inp);
        let gamma = L::gamma(inp, 1.1).unwrap();
        let cf = L::closed_form(inp, gamma).unwrap();
        let ds = game.direct_solve(gamma, "stationarity").unwrap();
        let (l1, _) = game.stationarity(gamma);
        let c1 = cond(l1.as_ref());
        // Both solves are backward stable: forward error <= c size eps cond(L1), c = 10 for the
        // max norm; floored at 1e-12 (the closed forms' own rounding on cond ~ 1).
        let bound = (10.0 * l1.nrows() as f64 * f64::EPSILON * c1).max(1e-12);
        let err = rel_err(&cf, &ds);
        assert!(err < bound, "{}: closed form vs direct solve {err:e} > {bound:e} (cond(L1) {c1:e})", L::NAME);
        let j0 = game.cost(&ds, gamma);
        let nd = game.maximizers();
        for _ in 0..3 {
            let mut xd = ds.clone();
            for (x, d) in xd[..nd].iter_mut().zip(rng.vec(nd)) {
                *x += d;
            }
            assert!(nd == 0 || game.cost(&xd, gamma) < j0, "{}: not a maximum in the disturbances", L::NAME);
            let mut xt = ds.clone();
            for (x, d) in xt[nd..].iter_mut().zip(rng.vec(game.players() - nd)) {
                *x += d;
            }
            assert!(game.cost(&xt, gamma) > j0, "{}: not a minimum in the torque", L::NAME);
        }
        let inertia = game.inertia(gamma);
        assert_eq!(
            (inertia.l1_negative, inertia.l1_positive),
            (nd, game.players() - nd),
            "{}: inertia of L1 {inertia:?}",
            L::NAME
        );
        assert!(inertia.disturbance_max < 0.0 && inertia.torque_min > 0.0, "{}: not a min-max saddle {inertia:?}", L::NAME);
        (err, c1)
    }

    #[test]
    fn every_law_is_the_direct_solve_of_its_game_at_a_min_max_saddle() {
        use crate::synthesis::h2::H2;
        use crate::synthesis::hinf::tests::Problem;
        use crate::synthesis::hinf::Hinf;
        use crate::synthesis::hybrid::tests::HybridProblem;
        use crate::synthesis::hybrid::Hybrid;
        use crate::synthesis::impedance::{Impedance, ImpedanceInputs};
        use crate::synthesis::robust::tests::RobustProblem;
        use crate::synthesis::robust::Robust;
        let mut rng = Rng::new(0x9E37_79B9_7F4A_7C15);
        let mut worst: Vec<(&str, f64, f64)> = Vec::new();
        let mut note = |name, (e, c): (f64, f64)| match worst.iter_mut().find(|w| w.0 == name) {
            Some(w) => *w = (name, w.1.max(e), w.2.max(c)),
            None => worst.push((name, e, c)),
        };
        for i in 3..=6 {
            for _ in 0..3 {
                let hp = Problem::random(&mut rng, i);
                note(Hinf::NAME, check_law::<Hinf>(&hp.inputs(), &mut rng));
                note(H2::NAME, check_law::<H2>(&hp.inputs(), &mut rng));
                let rp = RobustProblem::random(&mut rng, i);
                note(Robust::NAME, check_law::<Robust>(&rp.inputs(), &mut rng));
                let yp = HybridProblem::random(&mut rng, i);
                note(Hybrid::NAME, check_law::<Hybrid>(&yp.inputs(), &mut rng));
                let ip = ImpedanceInputs { base: yp.base.inputs(), m3: yp.m3.as_ref(), f: &yp.f_known };
                note(Impedance::NAME, check_law::<Impedance>(&ip, &mut rng));
            }
        }
        // A redundant arm with the posture term (hinf and h2 hold it; impedance is hinf's game).
        for i in [3, 5] {
            for (kq, kqd) in [(1e-2, 1e-2), (30.0, 3.0)] {
                let hp = Problem::redundant(&mut rng, i, kq, kqd);
                note("hinf + posture", check_law::<Hinf>(&hp.inputs(), &mut rng));
                note("h2 + posture", check_law::<H2>(&hp.inputs(), &mut rng));
            }
        }
        // The default (prototype) weights, 1e4 on the position rows: P ill-conditioned.
        let prototype = |p: &mut Problem, rng: &mut Rng, i: usize| {
            p.w = crate::weights::WeightDesign::default().build(2, 0.01, i).unwrap();
            p.x_w1 = rng.vec(p.w.w1.states());
            p.x_w2 = rng.vec(p.w.w2.states());
        };
        for i in [5, 10] {
            let mut hp = Problem::random(&mut rng, i);
            prototype(&mut hp, &mut rng, i);
            note(Hinf::NAME, check_law::<Hinf>(&hp.inputs(), &mut rng));
            note(H2::NAME, check_law::<H2>(&hp.inputs(), &mut rng));
            let mut rp = RobustProblem::random(&mut rng, i);
            prototype(&mut rp.base, &mut rng, i);
            note(Robust::NAME, check_law::<Robust>(&rp.inputs(), &mut rng));
            let yp = HybridProblem::prototype(&mut rng, i);
            note(Hybrid::NAME, check_law::<Hybrid>(&yp.inputs(), &mut rng));
            let ip = ImpedanceInputs { base: yp.base.inputs(), m3: yp.m3.as_ref(), f: &yp.f_known };
            note(Impedance::NAME, check_law::<Impedance>(&ip, &mut rng));
        }
        for (name, e, c) in worst {
            println!("{name}: closed form vs direct solve of the game: worst rel err {e:.2e}, worst cond(L1) {c:.2e}");
        }
    }
}
