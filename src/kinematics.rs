//! Kinematics framework (thesis 3.1-3.22): forward kinematics, Jacobian and its time derivative,
//! the forward and inverse kinematics matrices N1 (3.6) and N2 (3.22), their horizon versions
//! M1, M2 (3.30), (3.31), the clamp (3.12) and the clamped reference (6.7).
//!
//! Linear algebra is faer throughout the crate: the control laws and the identification work on
//! dense matrices of a few hundred rows (Lw is 3ni x 4ni, M1 Lw, H1 M2, Cholesky, eigenvalues),
//! where faer's blocked kernels are the fast path, and one matrix type end to end avoids
//! conversions in the per-sample loop. The matrices here are small (l x n), so the kinematic
//! routines write entries directly into caller-provided faer views and never allocate; the
//! horizon products use faer's `matmul` block by block.
//!
//! Conventions: `y = [q; qdot; qddot]` (3n), operational state `[x; xdot; xddot]` (3l), a
//! horizon vector stacks i samples of these in time order.

use arrayvec::ArrayVec;
use faer::linalg::matmul::matmul;
use faer::prelude::*;
use faer::{Accum, Mat};
use serde::{Deserialize, Serialize};

/// Errors of the kinematic maps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// `J J^T + lambda^2 I` (3.21) is not positive definite (lambda = 0 at a singularity) or lambda is not finite.
    #[error("damped least-squares inverse undefined: J J^T + lambda^2 I is not positive definite (lambda = {lambda}); use lambda > 0 near singularities")]
    SingularDls {
        /// The damping factor that was used.
        lambda: f64,
    },
    /// A parallel manipulator's pose where B_p is singular (src/parallel.rs): the leg lines meet
    /// at a point and the platform moves with the actuators locked.
    #[error("parallel singularity: B_p of the closure (5.29) is singular (relative |det| = {measure:e}); the platform is not held by its actuators here")]
    ParallelSingularity {
        /// |det B_p| relative to the product of its row norms.
        measure: f64,
    },
    /// A parallel manipulator's leg of zero length: its actuator no longer moves the platform.
    #[error("serial singularity: leg {leg} has length {length} m")]
    SerialSingularity {
        /// The leg (from 1).
        leg: usize,
        /// Its length.
        length: f64,
    },
    /// The closure has no solution near the home pose's assembly mode at these actuator values.
    #[error("forward kinematics: the legs do not close at these actuator values (residual {residual:e} m)")]
    Unassembled {
        /// The leg-length residual Newton's method stopped at.
        residual: f64,
    },
}

/// The most operational-space coordinates l a controller handles (a full pose).
pub const MAX_DOF: usize = 6;
pub use crate::identification::MAX_JOINTS;

/// A joint-space vector (n <= [`MAX_JOINTS`]) held inline: per-sample values without allocation.
pub type JointVector = ArrayVec<f64, MAX_JOINTS>;
/// `y = [q; qdot; qddot]` (3n) held inline.
pub type JointState = ArrayVec<f64, { 3 * MAX_JOINTS }>;
/// An operational-space vector (l <= [`MAX_DOF`]) held inline.
pub type TaskVector = ArrayVec<f64, MAX_DOF>;
/// `[x; xdot; xddot]` (3l) held inline.
pub type TaskState = ArrayVec<f64, { 3 * MAX_DOF }>;

/// `len` zeros in an inline vector (panics if `len` exceeds its capacity: sizes are validated
/// against [`MAX_JOINTS`] and [`MAX_DOF`] when a controller is built).
pub fn zeros<const C: usize>(len: usize) -> ArrayVec<f64, C> {
    (0..len).map(|_| 0.0).collect()
}

/// The sizes of a controller's problem: n joints, l operational coordinates, horizon i.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dims {
    /// Actuated joints n.
    pub n: usize,
    /// Operational-space coordinates l (l <= n).
    pub l: usize,
    /// Prediction horizon i.
    pub i: usize,
}

/// A robot a controller can drive: its kinematics, comparable and serializable (the FMU state
/// holds it and checks it against the parameters).
pub trait Robot: Kinematics + Clone + std::fmt::Debug + PartialEq + Serialize + serde::de::DeserializeOwned {}

impl<T: Kinematics + Clone + std::fmt::Debug + PartialEq + Serialize + serde::de::DeserializeOwned> Robot for T {}

/// Largest `l * n` that [`Kinematics::operational_state`] handles with its stack buffers.
pub const MAX_STACK_JACOBIAN_ENTRIES: usize = 256;

/// A serial manipulator's kinematics: x = F(q) (3.1), J = dF/dq (3.4), Jdot (3.5).
pub trait Kinematics {
    /// Number of actuated joints n.
    fn joints(&self) -> usize;
    /// Number of operational-space degrees of freedom l (l <= n).
    fn dof(&self) -> usize;
    /// Forward kinematics x = F(q) (3.1); `q` has n entries, `x` l.
    fn forward(&self, q: &[f64], x: &mut [f64]);
    /// Jacobian J(q) (3.4) into `j` (l x n).
    fn jacobian(&self, q: &[f64], j: MatMut<'_, f64>);
    /// Time derivative of the Jacobian Jdot(q, qdot) (3.5) into `jd` (l x n).
    fn jacobian_dot(&self, q: &[f64], qdot: &[f64], jd: MatMut<'_, f64>);
    /// The first of the three rows of x that hold an orientation as a rotation vector (a pose:
    /// row 3), or `None` when x is a vector (the default). An orientation's error is the
    /// rotation from the current orientation to the reference ([`align_orientation`]), not a
    /// difference of rotation vectors, and its rows of J give the angular velocity.
    fn rotation_rows(&self) -> Option<usize> {
        None
    }
    /// Whether the maps are defined at `q`, checked before they are built (the default: always;
    /// a parallel manipulator refuses its singular poses, src/parallel.rs).
    fn check(&self, _q: &[f64]) -> Result<(), KinematicsError> {
        Ok(())
    }
    /// Number of passive joints n_p whose torques the input tau_p carries (0: a serial arm).
    fn passive_joints(&self) -> usize {
        0
    }
    /// The passive joints' torques projected onto the actuators, -B_a^T (B_p^-1)^T (5.37), into
    /// `m4` (n x n_p): one block of M4 (5.41). A serial arm has none.
    fn passive_projection(&self, _q: &[f64], _m4: MatMut<'_, f64>) -> Result<(), KinematicsError> {
        Ok(())
    }

    /// [F(q); J qdot; Jdot qdot + J qddot] (3.1)-(3.3) from `y = [q; qdot; qddot]` (3n) into `x` (3l).
    ///
    /// Allocation-free: J and Jdot go to stack buffers, so `l * n` must not exceed
    /// [`MAX_STACK_JACOBIAN_ENTRIES`] (panics otherwise; a 6-DOF task on 16 joints fits).
    fn operational_state(&self, y: &[f64], x: &mut [f64]) {
        let (n, l) = (self.joints(), self.dof());
        assert_eq!(y.len(), 3 * n, "y must be [q; qdot; qddot] (3n)");
        assert_eq!(x.len(), 3 * l, "x must be [x; xdot; xddot] (3l)");
        assert!(l * n <= MAX_STACK_JACOBIAN_ENTRIES, "l * n exceeds the stack buffers of operational_state");
        let (q, rest) = y.split_at(n);
        let (qd, qdd) = rest.split_at(n);
        let mut jbuf = [0.0; MAX_STACK_JACOBIAN_ENTRIES];
        let mut jdbuf = [0.0; MAX_STACK_JACOBIAN_ENTRIES];
        let mut j = MatMut::from_column_major_slice_mut(&mut jbuf[..l * n], l, n);
        let mut jd = MatMut::from_column_major_slice_mut(&mut jdbuf[..l * n], l, n);
        self.jacobian(q, j.rb_mut());
        self.jacobian_dot(q, qd, jd.rb_mut());
        let (xp, rest) = x.split_at_mut(l);
        let (xv, xa) = rest.split_at_mut(l);
        self.forward(q, xp);
        for r in 0..l {
            let (mut v, mut a) = (0.0, 0.0);
            for c in 0..n {
                v += j[(r, c)] * qd[c];
                a += jd[(r, c)] * qd[c] + j[(r, c)] * qdd[c];
            }
            xv[r] = v;
            xa[r] = a;
        }
    }
}

/// Planar arm with two revolute joints, end-effector position in the plane (6.8)-(6.11).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Planar2R {
    /// Link lengths [x1, x2] in m (the thesis calls them x_1, x_2 in Section 6.2).
    pub link_length: [f64; 2],
}

impl Planar2R {
    /// The arm with the given link lengths (m).
    pub fn new(l1: f64, l2: f64) -> Self {
        Self { link_length: [l1, l2] }
    }
}

impl Kinematics for Planar2R {
    fn joints(&self) -> usize {
        2
    }
    fn dof(&self) -> usize {
        2
    }
    fn forward(&self, q: &[f64], x: &mut [f64]) {
        let [l1, l2] = self.link_length;
        let (q1, q12) = (q[0], q[0] + q[1]);
        x[0] = l1 * q1.cos() + l2 * q12.cos();
        x[1] = l1 * q1.sin() + l2 * q12.sin();
    }
    fn jacobian(&self, q: &[f64], mut j: MatMut<'_, f64>) {
        // (6.8)
        let [l1, l2] = self.link_length;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        j[(0, 0)] = -l1 * s1 - l2 * s12;
        j[(0, 1)] = -l2 * s12;
        j[(1, 0)] = l1 * c1 + l2 * c12;
        j[(1, 1)] = l2 * c12;
    }
    fn jacobian_dot(&self, q: &[f64], qdot: &[f64], mut jd: MatMut<'_, f64>) {
        // (6.9)-(6.11): columns L_j1, L_j2
        let [l1, l2] = self.link_length;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (w1, w12) = (qdot[0], qdot[0] + qdot[1]);
        jd[(0, 0)] = -l1 * c1 * w1 - l2 * c12 * w12;
        jd[(1, 0)] = -l1 * s1 * w1 - l2 * s12 * w12;
        jd[(0, 1)] = -l2 * c12 * w12;
        jd[(1, 1)] = -l2 * s12 * w12;
    }
}

/// Planar serial arm of any number of revolute joints, end-effector position in the plane
/// (l = 2): with n > 2 a redundant arm. x = sum_k L_k [cos a_k; sin a_k], a_k = q_1 + ... + q_k.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanarChain {
    /// Link lengths in m, base first.
    pub link_length: Vec<f64>,
}

impl PlanarChain {
    /// The arm with the given link lengths (m), base first.
    pub fn new(link_length: Vec<f64>) -> Self {
        Self { link_length }
    }
}

impl Kinematics for PlanarChain {
    fn joints(&self) -> usize {
        self.link_length.len()
    }
    fn dof(&self) -> usize {
        2
    }
    fn forward(&self, q: &[f64], x: &mut [f64]) {
        let mut a = 0.0;
        x[0] = 0.0;
        x[1] = 0.0;
        for (qk, lk) in q.iter().zip(&self.link_length) {
            a += qk;
            x[0] += lk * a.cos();
            x[1] += lk * a.sin();
        }
    }
    fn jacobian(&self, q: &[f64], mut j: MatMut<'_, f64>) {
        // column c: the links from c on turn with joint c
        for c in 0..self.joints() {
            let (mut jx, mut jy, mut a) = (0.0, 0.0, 0.0);
            for (k, (qk, lk)) in q.iter().zip(&self.link_length).enumerate() {
                a += qk;
                if k >= c {
                    jx -= lk * a.sin();
                    jy += lk * a.cos();
                }
            }
            j[(0, c)] = jx;
            j[(1, c)] = jy;
        }
    }
    fn jacobian_dot(&self, q: &[f64], qd: &[f64], mut jd: MatMut<'_, f64>) {
        for c in 0..self.joints() {
            let (mut x, mut y, mut a, mut w) = (0.0, 0.0, 0.0, 0.0);
            for (k, lk) in self.link_length.iter().enumerate() {
                a += q[k];
                w += qd[k];
                if k >= c {
                    x -= lk * a.cos() * w;
                    y -= lk * a.sin() * w;
                }
            }
            jd[(0, c)] = x;
            jd[(1, c)] = y;
        }
    }
}

/// Which forward kinematics matrix N1 to build.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum N1Form {
    /// (3.6)/(3.8): F(q)/q_1 in the first column of the position block, q_1 clamped by [`thesis_q1`]; no offset.
    Thesis,
    /// First-order Taylor form: N1 = [J 0 0; 0 J 0; 0 Jdot J], offset c = [F(q_k) - J q_k; 0; 0]
    /// (not in the thesis: docs/design.md, "Control").
    #[default]
    Affine,
}

/// The q_1 floor of Section 6.2 ("for all q_1 < 0.1: q_1 = 0.1").
pub const THESIS_Q1_MIN: f64 = 0.1;

/// The divisor the thesis form uses for F(q)/q_1 (Section 6.2): q_1, or 0.1 whenever q_1 < 0.1.
///
/// The text applies the floor to every q_1 < 0.1, negative angles included (not to |q_1| < 0.1),
/// and so does this function. Cost: for q_1 < 0.1 the thesis N1 gives N1 y = F(q) q_1 / 0.1 instead
/// of F(q): shrunk for 0 < q_1 < 0.1, zero at q_1 = 0 and sign-flipped for every negative q_1, so
/// the thesis form is only usable where q_1 >= 0.1 (the arm's positions with q_1 < 0.1 are mapped
/// to the wrong side of the base).
pub fn thesis_q1(q1: f64) -> f64 {
    if q1 < THESIS_Q1_MIN {
        THESIS_Q1_MIN
    } else {
        q1
    }
}

/// Assemble N1 (3l x 3n) and its offset c (3l) from F(q), J, Jdot at the current sample (3.6)-(3.8).
///
/// `Affine`: N1 y + c equals the operational state exactly at y_k, and the position row is the
/// Taylor increment J (q - q_k). `Thesis`: N1 y = F(q) when q_1 >= 0.1, c = 0. The velocity and
/// acceleration rows are the same in both forms: the maps xdot = J qdot and xddot = Jdot qdot + J
/// qddot with J, Jdot frozen at sample k (exact at y_k, as (3.10)-(3.11) use them).
pub fn assemble_n1(
    form: N1Form,
    q: &[f64],
    fq: &[f64],
    j: MatRef<'_, f64>,
    jd: MatRef<'_, f64>,
    mut n1: MatMut<'_, f64>,
    c: &mut [f64],
) {
    let (l, n) = (j.nrows(), j.ncols());
    assert_eq!((n1.nrows(), n1.ncols()), (3 * l, 3 * n), "N1 is 3l x 3n");
    assert_eq!(c.len(), 3 * l, "offset c is 3l");
    assert_eq!((jd.nrows(), jd.ncols()), (l, n));
    n1.fill(0.0);
    c.fill(0.0);
    for r in 0..l {
        for k in 0..n {
            n1[(l + r, n + k)] = j[(r, k)];
            n1[(2 * l + r, n + k)] = jd[(r, k)];
            n1[(2 * l + r, 2 * n + k)] = j[(r, k)];
        }
    }
    match form {
        N1Form::Thesis => {
            let q1 = thesis_q1(q[0]);
            for r in 0..l {
                n1[(r, 0)] = fq[r] / q1;
            }
        }
        N1Form::Affine => {
            for r in 0..l {
                let mut jq = 0.0;
                for k in 0..n {
                    n1[(r, k)] = j[(r, k)];
                    jq += j[(r, k)] * q[k];
                }
                c[r] = fq[r] - jq;
            }
        }
    }
}

/// The damping of the pseudo-inverse in [`null_space_projector`]: small against the singular
/// values of an arm's Jacobian away from singularities (m), large enough for a Cholesky at them.
pub const NULL_SPACE_DAMPING: f64 = 1e-6;

/// Pn = I - J^+ J (n x n), the projector on the self-motions of a redundant arm (J Pn = 0),
/// with J^+ the pseudo-inverse damped by [`NULL_SPACE_DAMPING`]; `jstar` (n x l) and `g`
/// (l x l) are workspaces. Zero when n = l away from singularities. No allocation.
pub fn null_space_projector(
    j: MatRef<'_, f64>,
    mut pn: MatMut<'_, f64>,
    mut jstar: MatMut<'_, f64>,
    g: MatMut<'_, f64>,
) -> Result<(), KinematicsError> {
    dls_inverse(j, NULL_SPACE_DAMPING, jstar.rb_mut(), g)?;
    matmul(pn.rb_mut(), Accum::Replace, jstar.as_ref(), j, -1.0, Par::Seq);
    for k in 0..pn.nrows() {
        pn[(k, k)] += 1.0;
    }
    Ok(())
}

/// Damped least-squares inverse J* = J^T (J J^T + lambda^2 I)^-1 (3.21) into `jstar` (n x l); `g` is an l x l workspace.
///
/// Solved by an in-place Cholesky of J J^T + lambda^2 I (l x l), no allocation. Its singular
/// values are sigma / (sigma^2 + lambda^2) <= 1 / (2 |lambda|), so it stays bounded at
/// singularities for lambda != 0. lambda = 0 gives the pseudo-inverse J^T (J J^T)^-1 where J has
/// full row rank and an error at a singularity.
pub fn dls_inverse(
    j: MatRef<'_, f64>,
    lambda: f64,
    mut jstar: MatMut<'_, f64>,
    mut g: MatMut<'_, f64>,
) -> Result<(), KinematicsError> {
    let (l, n) = (j.nrows(), j.ncols());
    assert_eq!((jstar.nrows(), jstar.ncols()), (n, l), "J* is n x l");
    assert_eq!((g.nrows(), g.ncols()), (l, l), "workspace g is l x l");
    if !lambda.is_finite() {
        return Err(KinematicsError::SingularDls { lambda });
    }
    // g = J J^T + lambda^2 I (lower triangle suffices)
    let lam2 = lambda * lambda;
    for r in 0..l {
        for s in 0..=r {
            let mut v = 0.0;
            for k in 0..n {
                v += j[(r, k)] * j[(s, k)];
            }
            g[(r, s)] = v + if r == s { lam2 } else { 0.0 };
        }
    }
    // Cholesky g = L L^T in the lower triangle; the pivot test is relative to the diagonal scale
    let scale = (0..l).map(|r| g[(r, r)]).fold(0.0_f64, f64::max);
    let tol = scale * (l as f64) * f64::EPSILON * 4.0;
    for col in 0..l {
        let mut d = g[(col, col)];
        for k in 0..col {
            d -= g[(col, k)] * g[(col, k)];
        }
        if d.is_nan() || d <= tol {
            return Err(KinematicsError::SingularDls { lambda });
        }
        let d = d.sqrt();
        g[(col, col)] = d;
        for r in col + 1..l {
            let mut v = g[(r, col)];
            for k in 0..col {
                v -= g[(r, k)] * g[(col, k)];
            }
            g[(r, col)] = v / d;
        }
    }
    // J*^T = g^-1 J: solve L L^T X = J column by column (X is l x n), store X^T in jstar
    for k in 0..n {
        for r in 0..l {
            let mut v = j[(r, k)];
            for s in 0..r {
                v -= g[(r, s)] * jstar[(k, s)];
            }
            jstar[(k, r)] = v / g[(r, r)];
        }
        for r in (0..l).rev() {
            let mut v = jstar[(k, r)];
            for s in r + 1..l {
                v -= g[(s, r)] * jstar[(k, s)];
            }
            jstar[(k, r)] = v / g[(r, r)];
        }
    }
    Ok(())
}

/// Assemble N2 = [J* 0 0; 0 J* 0; 0 -J* Jdot J* J*] (3.22) (3n x 3l) from J* and Jdot; `tmp` is an l x l workspace.
///
/// The acceleration row follows from (3.11) and (3.15): with J, Jdot frozen at sample k,
/// dxddot = Jdot dqdot + J dqddot, so dqddot = J*(dxddot - Jdot dqdot) with dqdot = J* dxdot.
/// N2 is thus the block-triangular (damped) inverse of the frozen N1 rows: N2 N1 -> I as
/// lambda -> 0 for a square non-singular J (N1 N2 -> I for a redundant arm of full row rank).
/// (3.11) is exact only for that frozen map: the true variation of xddot = J qddot + Jdot qdot
/// in qdot is 2 Jdot dqdot, because Jdot(q, a) b = Jdot(q, b) a (symmetric second derivatives
/// of F), plus terms in dq; we keep the thesis' row, consistent with N1. With the thesis N1
/// the position block of N2 N1 is J* F(q)/q_1 e_1^T, not I: N2 does not invert that form.
pub fn assemble_n2(jstar: MatRef<'_, f64>, jd: MatRef<'_, f64>, mut n2: MatMut<'_, f64>, mut tmp: MatMut<'_, f64>) {
    let (n, l) = (jstar.nrows(), jstar.ncols());
    assert_eq!((n2.nrows(), n2.ncols()), (3 * n, 3 * l), "N2 is 3n x 3l");
    assert_eq!((jd.nrows(), jd.ncols()), (l, n));
    assert_eq!((tmp.nrows(), tmp.ncols()), (l, l), "workspace tmp is l x l");
    n2.fill(0.0);
    // tmp = Jdot J* (l x l)
    for r in 0..l {
        for s in 0..l {
            let mut v = 0.0;
            for k in 0..n {
                v += jd[(r, k)] * jstar[(k, s)];
            }
            tmp[(r, s)] = v;
        }
    }
    for r in 0..n {
        for s in 0..l {
            let js = jstar[(r, s)];
            n2[(r, s)] = js;
            n2[(n + r, l + s)] = js;
            n2[(2 * n + r, 2 * l + s)] = js;
            let mut v = 0.0;
            for k in 0..l {
                v += jstar[(r, k)] * tmp[(k, s)];
            }
            n2[(2 * n + r, l + s)] = -v;
        }
    }
}

/// N1, its offset c and N2 at one sample, with the workspace to rebuild them without allocating.
#[derive(Debug, Clone)]
pub struct KinematicMaps {
    n: usize,
    l: usize,
    /// Forward kinematics matrix N1 (3.6), 3l x 3n.
    pub n1: Mat<f64>,
    /// Offset c of the affine form (zero for the thesis form), 3l.
    pub c: Vec<f64>,
    /// Inverse kinematics matrix N2 (3.22), 3n x 3l.
    pub n2: Mat<f64>,
    /// J(q_k) (3.4), l x n.
    pub j: Mat<f64>,
    /// Jdot(q_k, qdot_k) (3.5), l x n.
    pub jd: Mat<f64>,
    /// J*(q_k) (3.21), n x l.
    pub jstar: Mat<f64>,
    /// F(q_k) (3.1), l.
    pub fq: Vec<f64>,
    g: Mat<f64>,
}

impl KinematicMaps {
    /// Zeroed maps for n joints and l operational DOF.
    pub fn new(n: usize, l: usize) -> Self {
        Self {
            n,
            l,
            n1: Mat::zeros(3 * l, 3 * n),
            c: vec![0.0; 3 * l],
            n2: Mat::zeros(3 * n, 3 * l),
            j: Mat::zeros(l, n),
            jd: Mat::zeros(l, n),
            jstar: Mat::zeros(n, l),
            fq: vec![0.0; l],
            g: Mat::zeros(l, l),
        }
    }

    /// Zeroed maps sized for `kin`.
    pub fn for_kinematics<K: Kinematics + ?Sized>(kin: &K) -> Self {
        Self::new(kin.joints(), kin.dof())
    }

    /// Recompute F, J, Jdot, J*, N1, c and N2 at (q, qdot) without allocating (3.6), (3.21), (3.22).
    pub fn update<K: Kinematics + ?Sized>(
        &mut self,
        kin: &K,
        form: N1Form,
        lambda: f64,
        q: &[f64],
        qdot: &[f64],
    ) -> Result<(), KinematicsError> {
        assert_eq!((kin.joints(), kin.dof()), (self.n, self.l), "maps sized for another arm");
        assert_eq!(q.len(), self.n);
        assert_eq!(qdot.len(), self.n);
        kin.check(q)?;
        kin.forward(q, &mut self.fq);
        kin.jacobian(q, self.j.as_mut());
        kin.jacobian_dot(q, qdot, self.jd.as_mut());
        assemble_n1(form, q, &self.fq, self.j.as_ref(), self.jd.as_ref(), self.n1.as_mut(), &mut self.c);
        dls_inverse(self.j.as_ref(), lambda, self.jstar.as_mut(), self.g.as_mut())?;
        assemble_n2(self.jstar.as_ref(), self.jd.as_ref(), self.n2.as_mut(), self.g.as_mut());
        Ok(())
    }

    /// N1 y + c: the operational state the controller sees for a joint vector y (3.7).
    pub fn operational(&self, y: &[f64], x: &mut [f64]) {
        assert_eq!(y.len(), 3 * self.n);
        assert_eq!(x.len(), 3 * self.l);
        for (r, xr) in x.iter_mut().enumerate() {
            let mut v = self.c[r];
            for (k, yk) in y.iter().enumerate() {
                v += self.n1[(r, k)] * yk;
            }
            *xr = v;
        }
    }
}

/// Block diagonal of `copies` copies of `block` into `out`: M1 (3.30) from N1, M2 (3.31) from N2.
pub fn fill_block_diag(block: MatRef<'_, f64>, copies: usize, mut out: MatMut<'_, f64>) {
    let (br, bc) = (block.nrows(), block.ncols());
    assert_eq!((out.nrows(), out.ncols()), (copies * br, copies * bc), "block diagonal size");
    out.fill(0.0);
    for b in 0..copies {
        out.rb_mut().submatrix_mut(b * br, b * bc, br, bc).copy_from(block);
    }
}

/// out = blkdiag(block, ..., block) rhs without forming the block diagonal (e.g. M1 Lw, M2 e).
///
/// faer's sequential matmul packs into a per-thread scratch allocated on first use, so repeated
/// calls do not allocate.
/// The number of copies is `rhs.nrows() / block.ncols()`; `out` has `copies * block.nrows()` rows.
pub fn block_diag_mul(block: MatRef<'_, f64>, rhs: MatRef<'_, f64>, mut out: MatMut<'_, f64>) {
    let (br, bc) = (block.nrows(), block.ncols());
    assert!(bc > 0 && rhs.nrows() % bc == 0, "rhs rows must be a multiple of the block's columns");
    let copies = rhs.nrows() / bc;
    assert_eq!((out.nrows(), out.ncols()), (copies * br, rhs.ncols()));
    for b in 0..copies {
        matmul(
            out.rb_mut().submatrix_mut(b * br, 0, br, rhs.ncols()),
            Accum::Replace,
            block,
            rhs.submatrix(b * bc, 0, bc, rhs.ncols()),
            1.0,
            Par::Seq,
        );
    }
}

/// out = blkdiag(block, ...)^T rhs without forming the block diagonal (e.g. M2^T H1^T Gamma1).
pub fn block_diag_transpose_mul(block: MatRef<'_, f64>, rhs: MatRef<'_, f64>, out: MatMut<'_, f64>) {
    block_diag_mul(block.transpose(), rhs, out);
}

/// out = lhs blkdiag(block, ...) without forming the block diagonal (e.g. H1 M2).
///
/// The number of copies is `lhs.ncols() / block.nrows()`.
pub fn mul_block_diag(lhs: MatRef<'_, f64>, block: MatRef<'_, f64>, mut out: MatMut<'_, f64>) {
    let (br, bc) = (block.nrows(), block.ncols());
    assert!(br > 0 && lhs.ncols() % br == 0, "lhs columns must be a multiple of the block's rows");
    let copies = lhs.ncols() / br;
    assert_eq!((out.nrows(), out.ncols()), (lhs.nrows(), copies * bc));
    for b in 0..copies {
        matmul(
            out.rb_mut().submatrix_mut(0, b * bc, lhs.nrows(), bc),
            Accum::Replace,
            lhs.submatrix(0, b * br, lhs.nrows(), br),
            block,
            1.0,
            Par::Seq,
        );
    }
}

/// The per-sample offset c tiled over the horizon: [c; c; ...; c] (`out.len()` = copies * c.len()).
pub fn tile(c: &[f64], out: &mut [f64]) {
    assert!(!c.is_empty() && out.len().is_multiple_of(c.len()), "out must hold whole copies of c");
    for chunk in out.chunks_exact_mut(c.len()) {
        chunk.copy_from_slice(c);
    }
}

/// clamp(dx, D_max) (3.12) in place: dx if ||dx|| <= D_max, else D_max dx / ||dx|| (Euclidean norm).
///
/// (3.12) writes "< D_max"; at equality both branches give the same vector. D_max = infinity
/// disables the clamp; D_max must be >= 0.
pub fn clamp(dx: &mut [f64], d_max: f64) {
    debug_assert!(d_max >= 0.0, "D_max must be non-negative");
    let norm = dx.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm > d_max {
        let s = d_max / norm;
        dx.iter_mut().for_each(|v| *v *= s);
    }
}

/// Clamped reference (6.7) for one sample: position rows x_k + clamp(r_x - x_k, D_max), velocity and acceleration rows unchanged.
///
/// `r_original` and `out` are [x; xdot; xddot] (3l); `x_now` holds the controller's current
/// position estimate M1 y_k (+ c) in its first l entries (a full 3l operational state is fine).
/// Only the position block is clamped: (3.12) is stated for the position error dx, and D_max is a
/// length ("less than half the length of a typical link"), so applying it to the stacked
/// [m; m/s; m/s^2] vector of (6.7) would mix units; the velocity and acceleration references are
/// passed through, as in the prototype. For a pose the position block is [p (m); theta (rad)]:
/// the clamp then takes the norm of the two together (1 rad counts as 1 m).
pub fn clamped_reference(r_original: &[f64], x_now: &[f64], d_max: f64, out: &mut [f64]) {
    assert!(r_original.len().is_multiple_of(3), "reference is [x; xdot; xddot] (3l)");
    let l = r_original.len() / 3;
    assert!(x_now.len() >= l, "x_now needs at least the l position entries");
    assert_eq!(out.len(), r_original.len());
    out.copy_from_slice(r_original);
    let mut norm2 = 0.0;
    for k in 0..l {
        let d = r_original[k] - x_now[k];
        norm2 += d * d;
    }
    let norm = norm2.sqrt();
    let s = if norm > d_max { d_max / norm } else { 1.0 };
    for k in 0..l {
        out[k] = x_now[k] + s * (r_original[k] - x_now[k]);
    }
}

/// The reference's orientation about the current one: rows o..o+3 of the reference position
/// `r` (a rotation vector theta_r, base frame) become x_o + log(R(theta_r) R(f_o)^T), with `f`
/// = F(q_k) the arm's orientation and `x` the controller's current position estimate (N1 y_k + c,
/// equal to F(q_k) in the affine form).
///
/// The law subtracts x from r, a vector difference; after this, the orientation rows of r - x
/// are the rotation vector that turns the arm's orientation into the reference's (in the base
/// frame, as the angular velocity J qdot is), however far the two rotation vectors lie apart
/// (a difference theta_r - f_o is that rotation only when both are small or share an axis).
/// The horizon's prediction of an orientation, x_o + J_w (q - q_k), is first order about the
/// current orientation, which is what this error is measured from.
pub fn align_orientation(o: usize, f: &[f64], x: &[f64], r: &mut [f64]) {
    use nalgebra::{UnitQuaternion, Vector3};
    let rotation = |v: &[f64]| UnitQuaternion::from_scaled_axis(Vector3::new(v[o], v[o + 1], v[o + 2]));
    let error = (rotation(r) * rotation(f).inverse()).scaled_axis();
    for k in 0..3 {
        r[o + k] = x[o + k] + error[k];
    }
}

/// A pose reference [x; xdot; xddot] (3l) moved on by `dt` at constant angular acceleration:
/// rows o..o+3 of the position block (a rotation vector theta) become the rotation vector of
/// exp(dt w + dt^2 alpha / 2) R(theta), w and alpha the angular velocity and acceleration rows
/// (base frame, as J qdot gives them). `theta + dt w` is that rotation only for a small theta
/// or a w along theta; near an angle of pi it turns the reference about another axis.
pub fn shift_orientation(o: usize, r: &[f64], dt: f64, out: &mut [f64]) {
    use nalgebra::{UnitQuaternion, Vector3};
    let l = r.len() / 3;
    let v = |k: usize| Vector3::new(r[k], r[k + 1], r[k + 2]);
    let turn = v(l + o) * dt + v(2 * l + o) * (0.5 * dt * dt);
    let theta = (UnitQuaternion::from_scaled_axis(turn) * UnitQuaternion::from_scaled_axis(v(o))).scaled_axis();
    out[o..o + 3].copy_from_slice(theta.as_slice());
}

/// Clamped reference (6.7) over the horizon: each 3l block of `r_original` clamped about the same current position `x_now`.
pub fn clamped_reference_horizon(r_original: &[f64], x_now: &[f64], l: usize, d_max: f64, out: &mut [f64]) {
    assert!(l > 0 && r_original.len().is_multiple_of(3 * l), "horizon reference is i blocks of 3l");
    assert_eq!(out.len(), r_original.len());
    for (r, o) in r_original.chunks_exact(3 * l).zip(out.chunks_exact_mut(3 * l)) {
        clamped_reference(r, x_now, d_max, o);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn jac_of<K: Kinematics>(k: &K, q: &[f64]) -> Mat<f64> {
        let mut j = Mat::zeros(k.dof(), k.joints());
        k.jacobian(q, j.as_mut());
        j
    }

    fn jd_of<K: Kinematics>(k: &K, q: &[f64], qd: &[f64]) -> Mat<f64> {
        let mut j = Mat::zeros(k.dof(), k.joints());
        k.jacobian_dot(q, qd, j.as_mut());
        j
    }

    fn max_abs(m: MatRef<'_, f64>) -> f64 {
        let mut v = 0.0_f64;
        for c in 0..m.ncols() {
            for r in 0..m.nrows() {
                v = v.max(m[(r, c)].abs());
            }
        }
        v
    }

    /// Central differences of F (for J) and of J along qdot (for Jdot), max error against the analytic ones.
    fn fd_errors<K: Kinematics>(k: &K, q: &[f64], qd: &[f64], h: f64) -> (f64, f64) {
        let (n, l) = (k.joints(), k.dof());
        let j = jac_of(k, q);
        let mut ej = 0.0_f64;
        let (mut xp, mut xm) = (vec![0.0; l], vec![0.0; l]);
        for c in 0..n {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[c] += h;
            qm[c] -= h;
            k.forward(&qp, &mut xp);
            k.forward(&qm, &mut xm);
            for r in 0..l {
                ej = ej.max(((xp[r] - xm[r]) / (2.0 * h) - j[(r, c)]).abs());
            }
        }
        // Jdot = d/dt J(q + t qdot) at t = 0
        let qp: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - h * b).collect();
        let (jp, jm, jd) = (jac_of(k, &qp), jac_of(k, &qm), jd_of(k, q, qd));
        let mut ejd = 0.0_f64;
        for c in 0..n {
            for r in 0..l {
                ejd = ejd.max(((jp[(r, c)] - jm[(r, c)]) / (2.0 * h) - jd[(r, c)]).abs());
            }
        }
        (ej, ejd)
    }

    proptest! {
        // Every entry of F, J is a sum of l_k * sin/cos(linear combination of q with 0/1 coefficients),
        // so a third derivative along a coordinate is bounded by L = l1 + l2, and along qdot by
        // L |qdot|_1^3. Central differences: truncation <= h^2/6 * bound, rounding <= 2 eps L / h.
        // h = 1e-5, L <= 4, |qdot|_1 <= 10: J error <= 7e-11 + 2e-10, Jdot error <= 7e-8 + 2e-10.
        #[test]
        fn planar2r_jacobian_and_derivative_match_central_differences(
            l1 in 0.2f64..2.0, l2 in 0.2f64..2.0,
            q1 in -3.2f64..3.2, q2 in -3.2f64..3.2,
            w1 in -5.0f64..5.0, w2 in -5.0f64..5.0,
        ) {
            let arm = Planar2R::new(l1, l2);
            let h = 1e-5;
            let big_l = l1 + l2;
            let w = w1.abs() + w2.abs();
            let (ej, ejd) = fd_errors(&arm, &[q1, q2], &[w1, w2], h);
            let tol_j = h * h / 6.0 * big_l + 4.0 * f64::EPSILON * big_l / h;
            // Rounding of Jdot's difference quotient: each J entry is computed to ~eps L whatever
            // the step h |qdot| in q, and the quotient divides by 2h, so eps L / h, not times |qdot|
            // (the earlier `* w` failed for small |qdot|: proptest case in proptest-regressions/).
            let tol_jd = h * h / 6.0 * big_l * w.powi(3) + 4.0 * f64::EPSILON * big_l / h + 1e-14;
            prop_assert!(ej <= 2.0 * tol_j, "J error {ej} > {}", 2.0 * tol_j);
            prop_assert!(ejd <= 2.0 * tol_jd, "Jdot error {ejd} > {}", 2.0 * tol_jd);
        }
    }

    #[test]
    fn jdot_is_symmetric_in_its_velocity_arguments() {
        // Jdot(q, a) b = sum_ij d2F/dqi dqj a_j b_i = Jdot(q, b) a; hence d(Jdot qdot)/dqdot = 2 Jdot,
        // the factor (3.11) leaves out (see assemble_n2). Same products reordered: rounding only.
        let arm = Planar2R::new(1.0, 0.7);
        let q = [0.4, -1.1];
        let (a, b) = ([0.9, -0.3], [-0.5, 1.7]);
        let (ja, jb) = (jd_of(&arm, &q, &a), jd_of(&arm, &q, &b));
        for r in 0..2 {
            let ab = ja[(r, 0)] * b[0] + ja[(r, 1)] * b[1];
            let ba = jb[(r, 0)] * a[0] + jb[(r, 1)] * a[1];
            assert!((ab - ba).abs() < 1e-14, "{ab} vs {ba}");
        }
    }

    #[test]
    fn planar_chain_matches_differences_and_the_2r_arm() {
        // the redundant arm (same bound as above, L = 2.3 m)
        let arm = PlanarChain::new(vec![1.0, 0.8, 0.5]);
        let (ej, ejd) = fd_errors(&arm, &[0.3, 0.9, -0.4], &[0.7, -1.1, 0.5], 1e-5);
        assert!(ej < 1e-9, "{ej}");
        assert!(ejd < 1e-8, "{ejd}");
        // two links: the 2R arm's closed forms, to rounding
        let (chain, arm2) = (PlanarChain::new(vec![0.9, 0.6]), Planar2R::new(0.9, 0.6));
        let (q, qd) = ([0.4, -1.2], [0.8, 0.3]);
        let (mut x, mut x2) = ([0.0; 2], [0.0; 2]);
        chain.forward(&q, &mut x);
        arm2.forward(&q, &mut x2);
        let dj = max_abs((jac_of(&chain, &q) - jac_of(&arm2, &q)).as_ref());
        let djd = max_abs((jd_of(&chain, &q, &qd) - jd_of(&arm2, &q, &qd)).as_ref());
        assert!((x[0] - x2[0]).abs().max((x[1] - x2[1]).abs()).max(dj).max(djd) < 1e-15);
    }

    /// q(t) = q0 + a sin(w t) + b t^2 and its analytic derivatives.
    fn traj(t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let (q0, a, w, b) = ([0.7, 1.5], [0.4, -0.3], [1.3, 2.1], [0.05, -0.02]);
        let mut q = [0.0; 2];
        let mut qd = [0.0; 2];
        let mut qdd = [0.0; 2];
        for k in 0..2 {
            q[k] = q0[k] + a[k] * (w[k] * t).sin() + b[k] * t * t;
            qd[k] = a[k] * w[k] * (w[k] * t).cos() + 2.0 * b[k] * t;
            qdd[k] = -a[k] * w[k] * w[k] * (w[k] * t).sin() + 2.0 * b[k];
        }
        (q, qd, qdd)
    }

    #[test]
    fn operational_state_matches_differentiated_forward_kinematics() {
        // x(t) = F(q(t)); xdot, xddot by central differences with h = 1e-3. Here |qdot| <= 1.2,
        // |qddot| <= 1.6 rad/s^2 and links of 1 m, so |x'''|, |x''''| stay below ~50 m/s^k:
        // truncation h^2/6 * 50 < 1e-5 (first derivative), h^2/12 * 50 < 5e-6 (second);
        // rounding 2 eps / h^2 < 1e-9. Tolerance 2e-5 on both.
        let arm = Planar2R::new(1.0, 1.0);
        let h = 1e-3;
        let mut x = [0.0; 6];
        let (mut xp, mut x0, mut xm) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for s in 0..50 {
            let t = 0.1 * s as f64;
            let (q, qd, qdd) = traj(t);
            let y = [q[0], q[1], qd[0], qd[1], qdd[0], qdd[1]];
            arm.operational_state(&y, &mut x);
            arm.forward(&traj(t + h).0, &mut xp);
            arm.forward(&q, &mut x0);
            arm.forward(&traj(t - h).0, &mut xm);
            for r in 0..2 {
                assert_eq!(x[r], x0[r]);
                let v = (xp[r] - xm[r]) / (2.0 * h);
                let a = (xp[r] - 2.0 * x0[r] + xm[r]) / (h * h);
                assert!((x[2 + r] - v).abs() < 2e-5, "xdot t={t} {} vs {v}", x[2 + r]);
                assert!((x[4 + r] - a).abs() < 2e-5, "xddot t={t} {} vs {a}", x[4 + r]);
            }
        }
    }

    #[test]
    fn affine_n1_reproduces_operational_state_at_the_sample() {
        // N1 y_k + c = [F(q_k); J qdot_k; Jdot qdot_k + J qddot_k]: same products, rounding only.
        let arm = Planar2R::new(1.0, 0.8);
        let mut maps = KinematicMaps::for_kinematics(&arm);
        let (mut xa, mut xb) = ([0.0; 6], [0.0; 6]);
        for s in 0..40 {
            let (q, qd, qdd) = traj(0.37 * s as f64 - 5.0);
            let q = [q[0] - 1.2, q[1]]; // include negative q1 (the affine form has no clamp)
            let y = [q[0], q[1], qd[0], qd[1], qdd[0], qdd[1]];
            maps.update(&arm, N1Form::Affine, 0.5, &q, &qd).unwrap();
            maps.operational(&y, &mut xa);
            arm.operational_state(&y, &mut xb);
            for r in 0..6 {
                assert!((xa[r] - xb[r]).abs() <= 1e-13 * (1.0 + xb[r].abs()), "row {r}: {} vs {}", xa[r], xb[r]);
            }
            // and the position row is the Taylor form: increments are J dq
            let dq = [1e-4, -2e-4];
            let y2 = [q[0] + dq[0], q[1] + dq[1], qd[0], qd[1], qdd[0], qdd[1]];
            let mut x2 = [0.0; 6];
            maps.operational(&y2, &mut x2);
            for r in 0..2 {
                let lin = maps.j[(r, 0)] * dq[0] + maps.j[(r, 1)] * dq[1];
                assert!((x2[r] - xa[r] - lin).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn thesis_n1_reproduces_forward_kinematics_when_q1_is_at_least_the_floor() {
        let arm = Planar2R::new(1.0, 1.0);
        let mut maps = KinematicMaps::for_kinematics(&arm);
        let mut x = [0.0; 6];
        let mut xs = [0.0; 6];
        for &(q1, q2) in &[(0.1, 0.3), (0.7, 1.5), (2.5, -1.0), (0.1000001, 0.0)] {
            let y = [q1, q2, 0.3, -0.2, 1.0, 0.5];
            maps.update(&arm, N1Form::Thesis, 5.0, &[q1, q2], &[0.3, -0.2]).unwrap();
            assert!(maps.c.iter().all(|&v| v == 0.0));
            maps.operational(&y, &mut x);
            arm.operational_state(&y, &mut xs);
            for r in 0..6 {
                assert!((x[r] - xs[r]).abs() <= 1e-14 * (1.0 + xs[r].abs()), "q=({q1},{q2}) row {r}");
            }
        }
        // below the floor (negative q1 included, as the text applies it): F(q) q1 / 0.1
        for &q1 in &[0.05, 0.0, -0.05, -1.0] {
            let y = [q1, 0.4, 0.0, 0.0, 0.0, 0.0];
            maps.update(&arm, N1Form::Thesis, 5.0, &[q1, 0.4], &[0.0, 0.0]).unwrap();
            maps.operational(&y, &mut x);
            arm.operational_state(&y, &mut xs);
            for r in 0..2 {
                assert!((x[r] - xs[r] * q1 / THESIS_Q1_MIN).abs() < 1e-14, "q1={q1}");
            }
        }
        assert_eq!(thesis_q1(-3.0), 0.1);
        assert_eq!(thesis_q1(0.2), 0.2);
    }

    fn product(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
        let mut out = Mat::zeros(a.nrows(), b.ncols());
        matmul(out.as_mut(), Accum::Replace, a, b, 1.0, Par::Seq);
        out
    }

    fn dist_to_identity(m: MatRef<'_, f64>) -> f64 {
        let mut e = 0.0_f64;
        for c in 0..m.ncols() {
            for r in 0..m.nrows() {
                e = e.max((m[(r, c)] - if r == c { 1.0 } else { 0.0 }).abs());
            }
        }
        e
    }

    #[test]
    fn n2_inverts_n1_as_lambda_vanishes() {
        // J* J - I = -lambda^2 (J^T J + lambda^2 I)^-1, so ||N2 N1 - I|| = O(lambda^2 / sigma_min^2)
        // (times |Jdot| ||J*||^2 in the acceleration row). At q = (0.7, 1.5) sigma_min ~ 0.7:
        // lambda = 1e-6 gives ~2e-12, rounding ~1e-15 * cond(J)^2 ~ 1e-14; tolerance 1e-10.
        let arm = Planar2R::new(1.0, 1.0);
        let mut maps = KinematicMaps::for_kinematics(&arm);
        let (q, qd) = ([0.7, 1.5], [0.8, -1.3]);
        let mut prev = f64::INFINITY;
        for &lam in &[1e-1, 1e-2, 1e-3, 1e-6] {
            maps.update(&arm, N1Form::Affine, lam, &q, &qd).unwrap();
            let e = dist_to_identity(product(maps.n2.as_ref(), maps.n1.as_ref()).as_ref());
            assert!(e < prev, "error must shrink with lambda");
            if lam <= 1e-3 {
                // quadratic in lambda: e / lambda^2 bounded by ~ (1 + |Jdot| ||J*||) / sigma_min^2 < 20
                assert!(e < 20.0 * lam * lam + 1e-12, "lambda {lam}: {e}");
            }
            prev = e;
        }
        assert!(prev < 1e-10);
        // the acceleration row really needs the -J* Jdot J* block: without it N2 N1 is off by J* Jdot
        maps.update(&arm, N1Form::Affine, 1e-6, &q, &qd).unwrap();
        let mut n2 = maps.n2.clone();
        n2.as_mut().submatrix_mut(4, 2, 2, 2).fill(0.0);
        assert!(dist_to_identity(product(n2.as_ref(), maps.n1.as_ref()).as_ref()) > 0.1);
    }

    #[test]
    fn n2_for_a_redundant_arm_is_a_right_inverse_and_a_projector() {
        // l = 2 < n = 3: N1 N2 -> I (3l) on the reachable operational rows; N2 N1 -> the projector
        // diag(J+J, J+J, J+J) plus J+ Jdot (I - J+J) in the acceleration row, idempotent.
        let arm = PlanarChain::new(vec![1.0, 0.8, 0.5]);
        let mut maps = KinematicMaps::for_kinematics(&arm);
        maps.update(&arm, N1Form::Affine, 1e-7, &[0.3, 0.9, -0.4], &[0.7, -1.1, 0.5]).unwrap();
        let right = product(maps.n1.as_ref(), maps.n2.as_ref());
        assert!(dist_to_identity(right.as_ref()) < 1e-10, "{}", dist_to_identity(right.as_ref()));
        let p = product(maps.n2.as_ref(), maps.n1.as_ref());
        let p2 = product(p.as_ref(), p.as_ref());
        assert!(max_abs((&p2 - &p).as_ref()) < 1e-10);
        assert!(dist_to_identity(p.as_ref()) > 0.1, "a 3x3 projector of rank 2 is not the identity");
    }

    #[test]
    fn dls_forms_agree_and_stay_bounded_at_a_singularity() {
        let arm = Planar2R::new(1.0, 1.0);
        let mut js = Mat::zeros(2, 2);
        let mut g = Mat::zeros(2, 2);
        // (3.21) equals (3.20) = (J^T J + lambda^2 I)^-1 J^T
        let j = jac_of(&arm, &[0.7, 1.5]);
        dls_inverse(j.as_ref(), 0.3, js.as_mut(), g.as_mut()).unwrap();
        let jtj = product(j.transpose(), j.as_ref()) + Mat::<f64>::identity(2, 2) * 0.09;
        let alt = jtj.partial_piv_lu().solve(j.transpose().to_owned());
        assert!(max_abs((&alt - &js).as_ref()) < 1e-14);
        // singular (stretched arm, q2 = 0) and near-singular: ||J*||_2 <= 1/(2 lambda) for every
        // lambda; the Frobenius norm of the rank-1 (or nearly) J* is within sqrt(2) of it.
        for &q2 in &[0.0, 1e-9, 1e-4] {
            let j = jac_of(&arm, &[0.4, q2]);
            for &lam in &[5.0, 0.5, 0.05, 1e-3] {
                dls_inverse(j.as_ref(), lam, js.as_mut(), g.as_mut()).unwrap();
                let fro = js.norm_l2();
                assert!(fro.is_finite() && fro <= 2f64.sqrt() / (2.0 * lam) * (1.0 + 1e-9), "q2={q2} lambda={lam}: {fro}");
            }
        }
        // lambda = 0 is the pseudo-inverse: fine off the singularity, an error on it
        let j = jac_of(&arm, &[0.4, 0.0]);
        assert_eq!(dls_inverse(j.as_ref(), 0.0, js.as_mut(), g.as_mut()), Err(KinematicsError::SingularDls { lambda: 0.0 }));
        let j = jac_of(&arm, &[0.4, 1.0]);
        dls_inverse(j.as_ref(), 0.0, js.as_mut(), g.as_mut()).unwrap();
        assert!(dist_to_identity(product(js.as_ref(), j.as_ref()).as_ref()) < 1e-13);
        assert!(dls_inverse(j.as_ref(), f64::NAN, js.as_mut(), g.as_mut()).is_err());
    }

    #[test]
    fn horizon_matrices_and_blockwise_products_agree() {
        let arm = Planar2R::new(1.0, 1.0);
        let mut maps = KinematicMaps::for_kinematics(&arm);
        maps.update(&arm, N1Form::Affine, 0.5, &[0.7, 1.5], &[0.3, -0.6]).unwrap();
        let i = 4;
        let mut m1 = Mat::zeros(6 * i, 6 * i);
        let mut m2 = Mat::zeros(6 * i, 6 * i);
        fill_block_diag(maps.n1.as_ref(), i, m1.as_mut());
        fill_block_diag(maps.n2.as_ref(), i, m2.as_mut());
        assert_eq!(m1.submatrix(6, 6, 6, 6), maps.n1.as_ref());
        assert_eq!(m1.submatrix(0, 6, 6, 6), Mat::<f64>::zeros(6, 6).as_ref());
        let rhs = Mat::from_fn(6 * i, 5, |r, c| ((r * 7 + c * 3) % 11) as f64 - 5.0);
        let lhs = Mat::from_fn(3, 6 * i, |r, c| ((r * 5 + c * 2) % 13) as f64 - 6.0);
        let mut out = Mat::zeros(6 * i, 5);
        block_diag_mul(maps.n1.as_ref(), rhs.as_ref(), out.as_mut());
        assert!(max_abs((&out - &m1 * &rhs).as_ref()) < 1e-12);
        block_diag_transpose_mul(maps.n2.as_ref(), rhs.as_ref(), out.as_mut());
        assert!(max_abs((&out - m2.transpose() * &rhs).as_ref()) < 1e-12);
        let mut out2 = Mat::zeros(3, 6 * i);
        mul_block_diag(lhs.as_ref(), maps.n2.as_ref(), out2.as_mut());
        assert!(max_abs((&out2 - &lhs * &m2).as_ref()) < 1e-12);
        // M1 Y + tiled c reproduces the operational state of every sample of a stacked y at q_k
        let y = [0.7, 1.5, 0.3, -0.6, 0.2, 0.1];
        let ys: Vec<f64> = y.iter().cycle().take(6 * i).copied().collect();
        let mut ct = vec![0.0; 6 * i];
        tile(&maps.c, &mut ct);
        let mut xs = Mat::zeros(6 * i, 1);
        block_diag_mul(maps.n1.as_ref(), MatRef::from_column_major_slice(&ys, 6 * i, 1), xs.as_mut());
        let mut x = [0.0; 6];
        arm.operational_state(&y, &mut x);
        for r in 0..6 * i {
            assert!((xs[(r, 0)] + ct[r] - x[r % 6]).abs() < 1e-13);
        }
    }

    #[test]
    fn an_orientation_error_is_the_rotation_between_the_orientations() {
        use nalgebra::{UnitQuaternion, Vector3};
        // the arm near an angle of pi about z, the reference a little past it: the rotation
        // vectors lie almost 2 pi apart, the orientations 0.02 rad
        let (a, b) = (std::f64::consts::PI - 0.01, -std::f64::consts::PI + 0.01);
        let f = [0.1, 0.2, 0.3, 0.0, 0.0, a];
        let x = [0.1, 0.2, 0.3, 0.5, -0.5, 0.25]; // an estimate elsewhere (the thesis form of N1)
        let mut r = [0.4, 0.5, 0.6, 0.0, 0.0, b];
        align_orientation(3, &f, &x, &mut r);
        assert_eq!(r[..3], [0.4, 0.5, 0.6], "position rows untouched");
        let e = Vector3::new(r[3] - x[3], r[4] - x[4], r[5] - x[5]);
        assert!((e - Vector3::new(0.0, 0.0, 0.02)).amax() < 1e-12, "{e:?}");
        // a general case: exp(e) exp(f_o) = exp(theta_r)
        let (fo, ro) = (Vector3::new(0.3, -1.2, 0.7), Vector3::new(-2.0, 0.4, 1.1));
        let mut r = [0.0, 0.0, 0.0, ro[0], ro[1], ro[2]];
        let f = [0.0, 0.0, 0.0, fo[0], fo[1], fo[2]];
        align_orientation(3, &f, &f, &mut r);
        let e = Vector3::new(r[3] - fo[0], r[4] - fo[1], r[5] - fo[2]);
        let back = UnitQuaternion::from_scaled_axis(e) * UnitQuaternion::from_scaled_axis(fo);
        assert!(back.angle_to(&UnitQuaternion::from_scaled_axis(ro)) < 1e-12);
    }

    #[test]
    fn an_orientation_moves_on_by_its_angular_velocity() {
        use nalgebra::{UnitQuaternion, Vector3};
        // near an angle of pi, about an axis across theta: the shifted orientation is the
        // rotation w dt (+ alpha dt^2 / 2) applied to the reference's, not theta + w dt
        let theta = Vector3::new(0.0, 0.0, 3.1);
        let (w, alpha, dt) = (Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.2, 0.0), 0.01);
        let mut r = [0.0; 18];
        r[3..6].copy_from_slice(theta.as_slice());
        r[9..12].copy_from_slice(w.as_slice());
        r[15..18].copy_from_slice(alpha.as_slice());
        let mut out = r;
        shift_orientation(3, &r, dt, &mut out);
        let moved = UnitQuaternion::from_scaled_axis(Vector3::new(out[3], out[4], out[5]));
        let expect = UnitQuaternion::from_scaled_axis(w * dt + alpha * (0.5 * dt * dt)) * UnitQuaternion::from_scaled_axis(theta);
        assert!(moved.angle_to(&expect) < 1e-14);
        // the vector sum lands 0.6 mrad off: more than the sample's 1 mrad turn would allow
        let sum = UnitQuaternion::from_scaled_axis(theta + w * dt + alpha * (0.5 * dt * dt));
        assert!(sum.angle_to(&expect) > 5e-4, "{}", sum.angle_to(&expect));
        assert_eq!(out[..3], r[..3]);
        assert_eq!(out[6..], r[6..], "only the orientation rows move");
    }

    #[test]
    fn clamp_and_clamped_reference() {
        let mut d = [0.03, 0.04];
        clamp(&mut d, 0.1);
        assert_eq!(d, [0.03, 0.04]);
        let mut d = [0.3, 0.4];
        clamp(&mut d, 0.05);
        assert!((d[0] - 0.03).abs() < 1e-15 && (d[1] - 0.04).abs() < 1e-15);
        let mut d = [0.3, 0.4];
        clamp(&mut d, f64::INFINITY);
        assert_eq!(d, [0.3, 0.4]);
        let mut z = [0.0, 0.0];
        clamp(&mut z, 0.0);
        assert_eq!(z, [0.0, 0.0]);
        // (6.7) on the position block only
        let x_now = [1.0, 2.0, 9.0, 9.0, 9.0, 9.0];
        let r = [1.3, 2.4, 5.0, -6.0, 70.0, 80.0];
        let mut out = [0.0; 6];
        clamped_reference(&r, &x_now, 0.05, &mut out);
        assert!((out[0] - 1.03).abs() < 1e-15 && (out[1] - 2.04).abs() < 1e-15);
        assert_eq!(&out[2..], &r[2..]);
        clamped_reference(&r, &x_now[..2], 10.0, &mut out);
        assert_eq!(out, r);
        // horizon: every block about the same current position
        let rh: Vec<f64> = r.iter().chain([1.0, 2.1, 0.0, 0.0, 0.0, 0.0].iter()).copied().collect();
        let mut oh = vec![0.0; 12];
        clamped_reference_horizon(&rh, &x_now, 2, 0.05, &mut oh);
        assert_eq!(&oh[..6], &out_with(&r, &x_now, 0.05));
        assert!((oh[6] - 1.0).abs() < 1e-15 && (oh[7] - 2.05).abs() < 1e-15);
    }

    fn out_with(r: &[f64], x: &[f64], d: f64) -> [f64; 6] {
        let mut o = [0.0; 6];
        clamped_reference(r, x, d, &mut o);
        o
    }
}
