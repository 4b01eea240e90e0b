//! Kinematics of non-redundant planar parallel manipulators (thesis Section 5.2, (5.23)-(5.34)),
//! with the 3-RPR of thesis Figure 5.2 as the instance (docs/parallel.md).
//!
//! Each leg k is a serial RPR chain from its base point B_k to the platform: a base revolute
//! (passive, absolute angle theta_k), a prismatic actuator (active, displacement q_a,k; the leg
//! is rho_k = x_k1 + q_a,k + x_k2 long) and a platform revolute (passive, angle psi_k relative to
//! the leg). Its forward kinematics is (5.26):
//!
//! ```text
//! F_k = [B_k + rho_k u(theta_k) + x_k3 u(theta_k + psi_k);  theta_k + psi_k - alpha_k]
//! ```
//!
//! with u(a) = (cos a, sin a): the end-effector E (the platform's reference point) and the
//! platform's orientation phi. `alpha_k` is the direction from the leg's platform joint P_k to E
//! in the platform frame; the thesis' (5.26) has alpha_k = 0 for every leg, which puts the three
//! platform joints at one point (see [`Planar3Rpr::table_5_1`]).
//!
//! The operational space is the platform pose x = (p_x, p_y, phi) (l = 3), the joints of the
//! controller are the three actuators q_a (n = 3), and the six passive joints
//! q_p = (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3) follow from them through the closure
//! (5.18). Every leg's joints in the order (theta_k, q_a,k, psi_k) make the full joint vector q_c
//! (9) of (5.10).
//!
//! - **Forward kinematics** x = F_c(q_a) (5.25): the closure solved for the pose by Newton's
//!   method on the leg lengths, |P_k(x) - B_k| = rho_k, from the home pose (the assembly mode of
//!   the home pose); then every leg's (5.26) at the inverse kinematics' joints gives the same x
//!   (tested). The thesis' F_c is a linearization; see [`Planar3Rpr::table_5_1`] for its figure.
//! - **Inverse kinematics** (closed form): P_k = E + R(phi) a_k, rho_k = |P_k - B_k|,
//!   theta_k = atan2(P_k - B_k), psi_k = phi + alpha_k - theta_k.
//! - **Jacobian** J_c from the velocity closure B qdot_c = 0 (5.27)-(5.29): B = [J_1 -J_2 0;
//!   J_1 0 -J_3] (6 x 9) with J_k the leg Jacobians of (5.26), B_a = B S_a^T, B_p = B S_p^T and
//!   dq_p/dq_a = -B_p^-1 B_a (the sign of (5.28); the thesis drops it beside (5.36), see
//!   docs/thesis-errata.md); J_c = J_1 S_1 [qdot_c^1 qdot_c^2 qdot_c^3].
//! - **Its derivative** Jdot_c = -J_c Jdot_a J_c, with J_a = dq_a/dx = J_c^-1 (the leg lengths'
//!   gradients): the thesis' (5.30)-(5.32) as printed omit the product rule's second term.
//! - **Singular poses** are detected before anything is divided by them: a parallel (type II)
//!   singularity when B_p is singular (the leg lines meet at a point, the platform gains a
//!   freedom), a serial one when B_a loses rank (a leg of zero length).

use crate::kinematics::{Kinematics, KinematicsError};
use faer::MatMut;
use nalgebra::{Matrix3, SMatrix, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Operational-space coordinates of a planar platform (p_x, p_y, phi).
pub const DOF: usize = 3;
/// Legs of a 3-RPR.
pub const LEGS: usize = 3;
/// Passive joints of a 3-RPR (two revolutes per leg).
pub const PASSIVE: usize = 6;

/// Smallest |det| of B_p, relative to the product of its row norms (Hadamard's bound), of a pose
/// that is not singular: below it the pose is a parallel singularity and nothing is divided by it.
/// Near a singularity Newton's method converges to it only linearly (the leg lengths' residual
/// falls as the square of the pose's error), so a pose found to 1e-14 m may sit 1e-7 from the
/// singular one: the tolerance is above that.
pub const SINGULAR_TOLERANCE: f64 = 1e-6;

/// Newton iterations of the forward kinematics.
const FORWARD_ITERATIONS: usize = 50;

/// One leg: base point B_k, the lengths x_k1, x_k2 of (5.26) around the prismatic joint, the
/// platform link x_k3 from P_k to E, and alpha_k, the direction of that link in the platform frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Leg {
    /// Base point B_k (m).
    pub base: [f64; 2],
    /// x_k1 + x_k2 of (5.26): the leg length at q_a,k = 0 (m).
    pub offset: f64,
    /// x_k3 of (5.26): distance from the platform joint P_k to E (m).
    pub platform_link: f64,
    /// alpha_k: the direction from P_k to E in the platform frame (rad).
    pub alpha: f64,
}

impl Leg {
    /// (5.26): the pose [E; phi] of leg k at its joints (theta, q_a, psi).
    pub fn forward(&self, q: [f64; 3]) -> Vector3<f64> {
        let [theta, qa, psi] = q;
        let rho = self.offset + qa;
        Vector3::new(
            self.base[0] + rho * theta.cos() + self.platform_link * (theta + psi).cos(),
            self.base[1] + rho * theta.sin() + self.platform_link * (theta + psi).sin(),
            theta + psi - self.alpha,
        )
    }

    /// J_k = dF_k / d(theta, q_a, psi) of (5.26) (3 x 3), the leg's block of B (5.29).
    pub fn jacobian(&self, q: [f64; 3]) -> Matrix3<f64> {
        let [theta, qa, psi] = q;
        let rho = self.offset + qa;
        let (s1, c1) = theta.sin_cos();
        let (s13, c13) = (theta + psi).sin_cos();
        let x3 = self.platform_link;
        Matrix3::new(-rho * s1 - x3 * s13, c1, -x3 * s13, rho * c1 + x3 * c13, s1, x3 * c13, 1.0, 0.0, 1.0)
    }

    /// The platform joint P_k in the platform frame: a_k = -x_k3 u(alpha_k).
    fn attachment(&self) -> Vector2<f64> {
        -self.platform_link * Vector2::new(self.alpha.cos(), self.alpha.sin())
    }
}

/// What makes a pose singular.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Singularity {
    /// B_p singular (relative |det| `measure`): the leg lines meet at one point and the platform
    /// can move with the actuators locked (a parallel, type II, singularity).
    Parallel { measure: f64 },
    /// B_a loses rank (leg `leg` of length `length`): an actuator no longer moves the platform.
    Serial { leg: usize, length: f64 },
}

/// A 3-RPR planar parallel manipulator (thesis Figure 5.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Planar3Rpr {
    /// The legs.
    pub legs: [Leg; LEGS],
    /// The pose the forward kinematics starts from (its assembly mode).
    pub home: [f64; DOF],
}

impl Planar3Rpr {
    /// The default robot of the plant FMU `Planar3RPR` (docs/parallel.md): an equilateral base of
    /// side 2 m, B = (0, 0), (2, 0), (1, sqrt 3); an equilateral platform of circumradius 0.4 m
    /// with its joints at 240, 0 and 120 degrees in the platform frame; legs 0.5 m + q_a long;
    /// home pose (1, 1 / sqrt 3, 0), where the legs are 0.833 m long.
    pub fn default_robot() -> Self {
        let s3 = 3f64.sqrt();
        Self::new([[0.0, 0.0], [2.0, 0.0], [1.0, s3]], 0.5, 0.4, [4.0 * PI / 3.0, 0.0, 2.0 * PI / 3.0], [1.0, 1.0 / s3, 0.0])
    }

    /// A 3-RPR from its base points, the leg length at q_a = 0, the platform's circumradius and
    /// its joints' angles delta_k in the platform frame (alpha_k = delta_k + pi), and the home pose.
    pub fn new(base: [[f64; 2]; LEGS], offset: f64, radius: f64, delta: [f64; LEGS], home: [f64; DOF]) -> Self {
        let legs = std::array::from_fn(|k| Leg { base: base[k], offset, platform_link: radius, alpha: delta[k] + PI });
        Planar3Rpr { legs, home }
    }

    /// Table 5.1 on the base points B1 = (0, 0), B2 = (2, 0), B3 = (2, 2 sqrt 3), where the thesis'
    /// three legs meet, and its joint values q_c (theta_k, q_k2, psi_k per leg).
    ///
    /// With alpha_k = 0 for every leg, as (5.26) has it, the three platform links are the same
    /// vector, so the three platform joints coincide (at the circumcentre (1, sqrt 3) of the base
    /// triangle): the table's pose is a parallel singularity. The actuators fix that point, not
    /// the orientation: the forward kinematics of [1, 1, 1] is a one-parameter family of poses
    /// E = (1, sqrt 3) + u(phi), and B_p is singular there. The thesis' (1.498, 2.597, 1.048)
    /// for its F_c at [1, 1, 1] is not a pose the actuators allow: it lies 1.9e-3 m inside that
    /// family (|E - (1, sqrt 3)| = 0.998), beyond its printed digits. (5.25) builds F_c as a
    /// linear map of q_a from a pseudo-inverse of the singular A_p of (5.21); a linear map cannot
    /// follow the closure exactly, and at a singular pose the pseudo-inverse picks one member of
    /// the family, which is where the thesis' 2e-3 differences from the table's (1.5, 2.5981,
    /// 1.0472) come from as far as the text lets one tell (its code is not given).
    pub fn table_5_1() -> (Self, [f64; 9]) {
        let s3 = 3f64.sqrt();
        let legs =
            [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0 * s3]].map(|base| Leg { base, offset: 1.0, platform_link: 1.0, alpha: 0.0 });
        let q = [PI / 3.0, 1.0, 0.0, 2.0 * PI / 3.0, 1.0, -PI / 3.0, 4.0 * PI / 3.0, 1.0, -PI];
        (Planar3Rpr { legs, home: [1.5, 1.5 * s3, PI / 3.0] }, q)
    }

    /// The platform joint P_k at pose x.
    fn platform_joint(&self, k: usize, x: &[f64; DOF]) -> Vector2<f64> {
        let (s, c) = x[2].sin_cos();
        let a = self.legs[k].attachment();
        Vector2::new(x[0] + c * a[0] - s * a[1], x[1] + s * a[0] + c * a[1])
    }

    /// The inverse kinematics (closed form): q_c = (theta_k, q_a,k, psi_k) per leg at pose x.
    /// psi_k is wrapped into (-pi, pi].
    pub fn inverse(&self, x: &[f64; DOF]) -> [f64; 9] {
        let mut q = [0.0; 9];
        for (k, leg) in self.legs.iter().enumerate() {
            let d = self.platform_joint(k, x) - Vector2::from(leg.base);
            let theta = d[1].atan2(d[0]);
            q[3 * k] = theta;
            q[3 * k + 1] = d.norm() - leg.offset;
            q[3 * k + 2] = wrap(x[2] + leg.alpha - theta);
        }
        q
    }

    /// The actuators q_a at pose x.
    pub fn actuators(&self, x: &[f64; DOF]) -> [f64; LEGS] {
        let q = self.inverse(x);
        [q[1], q[4], q[7]]
    }

    /// J_a = dq_a/dx (3 x 3): row k is the gradient of leg k's length, [u_k^T, u_k^T S R(phi) a_k].
    pub fn inverse_jacobian(&self, x: &[f64; DOF]) -> Matrix3<f64> {
        let (s, c) = x[2].sin_cos();
        let mut ja = Matrix3::zeros();
        for (k, leg) in self.legs.iter().enumerate() {
            let d = self.platform_joint(k, x) - Vector2::from(leg.base);
            let u = d / d.norm();
            let a = leg.attachment();
            // S R a: R a rotated by +90 degrees
            let sra = Vector2::new(-(s * a[0] + c * a[1]), c * a[0] - s * a[1]);
            ja[(k, 0)] = u[0];
            ja[(k, 1)] = u[1];
            ja[(k, 2)] = u.dot(&sra);
        }
        ja
    }

    /// dJ_a/dt at pose x moving with xdot.
    pub fn inverse_jacobian_dot(&self, x: &[f64; DOF], xdot: &Vector3<f64>) -> Matrix3<f64> {
        let (s, c) = x[2].sin_cos();
        let mut jad = Matrix3::zeros();
        for (k, leg) in self.legs.iter().enumerate() {
            let d = self.platform_joint(k, x) - Vector2::from(leg.base);
            let rho = d.norm();
            let u = d / rho;
            let a = leg.attachment();
            let ra = Vector2::new(c * a[0] - s * a[1], s * a[0] + c * a[1]);
            let sra = Vector2::new(-ra[1], ra[0]);
            // ddot = pdot + phidot S R a; udot = (I - u u^T) ddot / rho
            let ddot = Vector2::new(xdot[0], xdot[1]) + xdot[2] * sra;
            let udot = (ddot - u * u.dot(&ddot)) / rho;
            // d/dt (S R a) = phidot S S R a = -phidot R a
            jad[(k, 0)] = udot[0];
            jad[(k, 1)] = udot[1];
            jad[(k, 2)] = udot.dot(&sra) - xdot[2] * u.dot(&ra);
        }
        jad
    }

    /// The pose at actuators q_a (5.25): Newton's method on the leg lengths from the home pose,
    /// or why it is not defined there.
    pub fn solve_forward(&self, qa: &[f64]) -> Result<[f64; DOF], KinematicsError> {
        let (x, residual) = self.newton(qa);
        let scale = self.legs.iter().map(|l| l.offset.abs() + l.platform_link.abs()).fold(1.0, f64::max);
        if residual <= 1e-10 * scale {
            Ok(x)
        } else {
            Err(KinematicsError::Unassembled { residual })
        }
    }

    /// Newton's method on the leg lengths from the home pose: the pose it stops at and the norm
    /// of the leg lengths' residual there.
    fn newton(&self, qa: &[f64]) -> ([f64; DOF], f64) {
        let mut x = self.home;
        let target = Vector3::from_fn(|k, _| qa[k]);
        let residual = |x: &[f64; DOF]| Vector3::from(self.actuators(x)) - target;
        let mut r = residual(&x);
        let scale = self.legs.iter().map(|l| l.offset.abs() + l.platform_link.abs()).fold(1.0, f64::max);
        for _ in 0..FORWARD_ITERATIONS {
            if r.norm() <= 1e-14 * scale {
                return (x, r.norm());
            }
            let ja = self.inverse_jacobian(&x);
            let Some(step) = ja.lu().solve(&r) else { break };
            // halve the step until the residual falls (the leg lengths are not linear in x)
            let mut t = 1.0;
            loop {
                let trial = [x[0] - t * step[0], x[1] - t * step[1], x[2] - t * step[2]];
                let rt = residual(&trial);
                if rt.norm() < r.norm() || t < 1e-6 {
                    x = trial;
                    r = rt;
                    break;
                }
                t *= 0.5;
            }
        }
        (x, r.norm())
    }

    /// The full joint vector q_c at actuators q_a (the forward kinematics, then the inverse).
    pub fn joints_at(&self, qa: &[f64]) -> Result<[f64; 9], KinematicsError> {
        Ok(self.inverse(&self.solve_forward(qa)?))
    }

    /// B of (5.29) (6 x 9) at q_c.
    pub fn closure_matrix(&self, qc: &[f64; 9]) -> SMatrix<f64, 6, 9> {
        let mut b = SMatrix::<f64, 6, 9>::zeros();
        let jk = |k: usize| self.legs[k].jacobian([qc[3 * k], qc[3 * k + 1], qc[3 * k + 2]]);
        let j1 = jk(0);
        for m in 0..2 {
            let other = jk(m + 1);
            b.fixed_view_mut::<3, 3>(3 * m, 0).copy_from(&j1);
            b.fixed_view_mut::<3, 3>(3 * m, 3 * (m + 1)).copy_from(&(-other));
        }
        b
    }

    /// B_a = B S_a^T (6 x 3) and B_p = B S_p^T (6 x 6) at q_c: the actuator columns (q_a,k) and the
    /// passive ones in the order of q_p.
    pub fn closure_split(&self, qc: &[f64; 9]) -> (SMatrix<f64, 6, 3>, SMatrix<f64, 6, 6>) {
        let b = self.closure_matrix(qc);
        let mut ba = SMatrix::<f64, 6, 3>::zeros();
        let mut bp = SMatrix::<f64, 6, 6>::zeros();
        for k in 0..LEGS {
            ba.set_column(k, &b.column(3 * k + 1));
            bp.set_column(2 * k, &b.column(3 * k));
            bp.set_column(2 * k + 1, &b.column(3 * k + 2));
        }
        (ba, bp)
    }

    /// Whether q_c is singular: B_p's relative determinant below [`SINGULAR_TOLERANCE`], or a leg
    /// of (nearly) zero length.
    pub fn singularity(&self, qc: &[f64; 9]) -> Option<Singularity> {
        for (k, leg) in self.legs.iter().enumerate() {
            let length = leg.offset + qc[3 * k + 1];
            if length <= 1e-9 * leg.offset.abs().max(leg.platform_link.abs()).max(1.0) {
                return Some(Singularity::Serial { leg: k + 1, length });
            }
        }
        let (_, bp) = self.closure_split(qc);
        let hadamard: f64 = bp.row_iter().map(|r| r.norm()).product();
        let measure = if hadamard > 0.0 { bp.determinant().abs() / hadamard } else { 0.0 };
        (measure.is_nan() || measure < SINGULAR_TOLERANCE).then_some(Singularity::Parallel { measure })
    }

    /// dq_p/dq_a = -B_p^-1 B_a (6 x 3) at q_c (5.28), or the singularity that leaves it undefined.
    pub fn passive_rates(&self, qc: &[f64; 9]) -> Result<SMatrix<f64, 6, 3>, Singularity> {
        if let Some(s) = self.singularity(qc) {
            return Err(s);
        }
        let (ba, bp) = self.closure_split(qc);
        let lu = bp.lu();
        let mut out = SMatrix::<f64, 6, 3>::zeros();
        for c in 0..3 {
            let col = lu.solve(&ba.column(c).into_owned()).ok_or(Singularity::Parallel { measure: 0.0 })?;
            out.set_column(c, &(-col));
        }
        Ok(out)
    }

    /// J_c (5.27) at q_c: leg 1's Jacobian times its joints' rates per unit actuator rate (3 x 3).
    pub fn closure_jacobian(&self, qc: &[f64; 9]) -> Result<Matrix3<f64>, Singularity> {
        let rates = self.passive_rates(qc)?;
        // leg 1's joints (theta_1, q_a1, psi_1) per unit qdot_a: S_1 [qdot_c^1 qdot_c^2 qdot_c^3]
        let mut s1 = Matrix3::zeros();
        for c in 0..3 {
            s1[(0, c)] = rates[(0, c)];
            s1[(1, c)] = if c == 0 { 1.0 } else { 0.0 };
            s1[(2, c)] = rates[(1, c)];
        }
        Ok(self.legs[0].jacobian([qc[0], qc[1], qc[2]]) * s1)
    }

    /// The known torque M4's block -B_a^T (B_p^-1)^T = (dq_p/dq_a)^T (3 x 6) of (5.37), (5.41):
    /// the passive joints' torques projected onto the actuators.
    pub fn passive_projection_at(&self, qc: &[f64; 9]) -> Result<SMatrix<f64, 3, 6>, Singularity> {
        Ok(self.passive_rates(qc)?.transpose())
    }

    /// J_c at q_a: (5.27) at a regular pose; where the maps are refused ([`Kinematics::check`]),
    /// J_a^-1 at the pose Newton's method stopped at (for the diagnostics of a lost arm), or
    /// none where that is singular too.
    fn operational_jacobian(&self, qa: &[f64]) -> Option<Matrix3<f64>> {
        match self.regular_joints(qa) {
            Ok(qc) => self.closure_jacobian(&qc).ok(),
            Err(_) => {
                let ja = self.inverse_jacobian(&self.newton(qa).0);
                let hadamard: f64 = ja.row_iter().map(|r| r.norm()).product();
                (ja.determinant().abs() > SINGULAR_TOLERANCE * hadamard).then(|| ja.try_inverse()).flatten()
            }
        }
    }

    /// The joints at q_a with their singularity check, as the kinematics' error.
    fn regular_joints(&self, qa: &[f64]) -> Result<[f64; 9], KinematicsError> {
        let qc = self.joints_at(qa)?;
        match self.singularity(&qc) {
            Some(s) => Err(KinematicsError::from(s)),
            None => Ok(qc),
        }
    }
}

impl From<Singularity> for KinematicsError {
    fn from(s: Singularity) -> Self {
        match s {
            Singularity::Parallel { measure } => KinematicsError::ParallelSingularity { measure },
            Singularity::Serial { leg, length } => KinematicsError::SerialSingularity { leg, length },
        }
    }
}

/// `a` wrapped into (-pi, pi].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

fn write3(m: &Matrix3<f64>, mut out: MatMut<'_, f64>) {
    for r in 0..3 {
        for c in 0..3 {
            out[(r, c)] = m[(r, c)];
        }
    }
}

/// The controller's view: n = 3 actuators, l = 3 platform coordinates. The maps need a regular
/// pose ([`Kinematics::check`]); at a singular one the Jacobians are NaN, never a quotient by zero.
impl Kinematics for Planar3Rpr {
    fn joints(&self) -> usize {
        LEGS
    }
    fn dof(&self) -> usize {
        DOF
    }
    /// The pose of the actuators; where the legs do not close near the home pose's assembly
    /// mode (the arm lost), the pose Newton's method stopped at, which [`Kinematics::check`]
    /// refuses for the maps.
    fn forward(&self, q: &[f64], x: &mut [f64]) {
        x.copy_from_slice(&self.newton(q).0);
    }
    fn jacobian(&self, q: &[f64], j: MatMut<'_, f64>) {
        write3(&self.operational_jacobian(q).unwrap_or(Matrix3::from_element(f64::NAN)), j);
    }
    fn jacobian_dot(&self, q: &[f64], qdot: &[f64], jd: MatMut<'_, f64>) {
        let value = self.operational_jacobian(q).map(|jc| {
            let x = self.newton(q).0;
            let xdot = jc * Vector3::from_fn(|k, _| qdot[k]);
            -jc * self.inverse_jacobian_dot(&x, &xdot) * jc
        });
        write3(&value.unwrap_or(Matrix3::from_element(f64::NAN)), jd);
    }
    fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        self.regular_joints(q).map(|_| ())
    }
    fn passive_joints(&self) -> usize {
        PASSIVE
    }
    fn passive_projection(&self, q: &[f64], mut m4: MatMut<'_, f64>) -> Result<(), KinematicsError> {
        let qc = self.regular_joints(q)?;
        let p = self.passive_projection_at(&qc)?;
        for r in 0..3 {
            for c in 0..PASSIVE {
                m4[(r, c)] = p[(r, c)];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn rng() -> rand_chacha::ChaCha8Rng {
        rand_chacha::ChaCha8Rng::seed_from_u64(35)
    }

    /// A random regular pose near the default robot's home.
    fn random_pose(r: &mut rand_chacha::ChaCha8Rng) -> [f64; 3] {
        let h = Planar3Rpr::default_robot().home;
        [h[0] + r.random_range(-0.2..0.2), h[1] + r.random_range(-0.2..0.2), h[2] + r.random_range(-0.4..0.4)]
    }

    #[test]
    #[allow(clippy::approx_constant)] // the table's printed digits, compared as printed
    fn table_5_1_legs_meet_at_the_printed_pose() {
        let (robot, q) = Planar3Rpr::table_5_1();
        let want = Vector3::new(1.5, 2.5981, 1.0472);
        for (k, leg) in robot.legs.iter().enumerate() {
            let x = leg.forward([q[3 * k], q[3 * k + 1], q[3 * k + 2]]);
            // the table prints 4 decimals: (1.5, 1.5 sqrt 3, pi / 3) exactly
            assert!((x - Vector3::new(1.5, 1.5 * 3f64.sqrt(), PI / 3.0)).norm() < 1e-12, "leg {k}: {x}");
            assert!((x - want).amax() < 5e-5, "leg {k}: {x}");
        }
        // the closure holds at the table's joints: B qdot_c = 0 has the table's q_c on its manifold
        // (A q_c = 0 of (5.18)): every leg gives the same pose
        let x1 = robot.legs[0].forward([q[0], q[1], q[2]]);
        for k in 1..3 {
            assert!((robot.legs[k].forward([q[3 * k], q[3 * k + 1], q[3 * k + 2]]) - x1).norm() < 1e-12);
        }
    }

    #[test]
    #[allow(clippy::approx_constant)] // the thesis' printed digits
    fn table_5_1_pose_is_a_parallel_singularity_reported() {
        let (robot, q) = Planar3Rpr::table_5_1();
        assert!(matches!(robot.singularity(&q), Some(Singularity::Parallel { .. })), "{:?}", robot.singularity(&q));
        assert!(robot.passive_rates(&q).is_err());
        // the actuators [1, 1, 1] fix the common platform joint, not phi: the forward kinematics from
        // the table's pose stays on the family E = (1, sqrt 3) + u(phi) and is reported singular
        let err = robot.check(&[1.0, 1.0, 1.0]).unwrap_err();
        assert!(matches!(err, KinematicsError::ParallelSingularity { .. }), "{err}");
        let x = robot.solve_forward(&[1.0, 1.0, 1.0]).unwrap();
        let e = Vector2::new(x[0] - 1.0, x[1] - 3f64.sqrt());
        assert!((e.norm() - 1.0).abs() < 1e-12 && (e[1].atan2(e[0]) - x[2]).abs() < 1e-12, "{x:?}");
        // from the table's pose Newton has nothing to do: the pose is the table's to 1e-9
        assert!((Vector3::from(x) - Vector3::new(1.5, 2.598076211353316, 1.0471975511965976)).norm() < 1e-9);
        // the thesis' own figure is not on that family: 1.9e-3 m from it, more than its printed
        // digits' rounding (|d| moves by at most 7e-4 within them); its orientation agrees with
        // the direction of d to 1e-3
        let thesis = [1.498, 2.597, 1.048];
        let d = Vector2::new(thesis[0] - 1.0, thesis[1] - 3f64.sqrt());
        assert!((d.norm() - 1.0).abs() > 1.9e-3 - 7e-4 && (d.norm() - 1.0).abs() < 1.9e-3 + 7e-4, "{}", d.norm());
        assert!((d[1].atan2(d[0]) - thesis[2]).abs() < 1e-3);
        // every other kinematic map is refused there, not divided by zero
        let mut j = faer::Mat::<f64>::zeros(3, 3);
        robot.jacobian(&[1.0, 1.0, 1.0], j.as_mut());
        assert!(j[(0, 0)].is_nan());
    }

    #[test]
    fn forward_and_inverse_round_trip() {
        let robot = Planar3Rpr::default_robot();
        let mut r = rng();
        for _ in 0..200 {
            let x = random_pose(&mut r);
            let qa = robot.actuators(&x);
            let back = robot.solve_forward(&qa).unwrap();
            for c in 0..3 {
                assert!((back[c] - x[c]).abs() < 1e-12, "{x:?} -> {back:?}");
            }
            // every leg's (5.26) at the inverse kinematics' joints gives the pose
            let qc = robot.inverse(&x);
            for (k, leg) in robot.legs.iter().enumerate() {
                let f = leg.forward([qc[3 * k], qc[3 * k + 1], qc[3 * k + 2]]);
                assert!((f[0] - x[0]).abs() < 1e-12 && (f[1] - x[1]).abs() < 1e-12 && (wrap(f[2] - x[2])).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_and_closes_the_velocity_loop() {
        let robot = Planar3Rpr::default_robot();
        let mut r = rng();
        for _ in 0..50 {
            let x = random_pose(&mut r);
            let qa = robot.actuators(&x);
            let qc = robot.inverse(&x);
            let jc = robot.closure_jacobian(&qc).unwrap();
            // central differences of the forward kinematics, step 1e-6: error O(h^2 |F'''|) ~ 1e-12,
            // rounding 1e-16 / 1e-6 = 1e-10
            let h = 1e-6;
            for c in 0..3 {
                let (mut p, mut m) = (qa, qa);
                p[c] += h;
                m[c] -= h;
                let (fp, fm) = (robot.solve_forward(&p).unwrap(), robot.solve_forward(&m).unwrap());
                for row in 0..3 {
                    let fd = (fp[row] - fm[row]) / (2.0 * h);
                    assert!((fd - jc[(row, c)]).abs() < 1e-7, "J[{row},{c}] {} vs {fd}", jc[(row, c)]);
                }
            }
            // J_c is the inverse of the leg lengths' gradients
            assert!((jc * robot.inverse_jacobian(&x) - Matrix3::identity()).amax() < 1e-12);
            // B qdot_c = 0 for qdot_c from any actuator rates, and J qdot = xdot
            let qad = Vector3::new(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0), r.random_range(-1.0..1.0));
            let rates = robot.passive_rates(&qc).unwrap() * qad;
            let mut qcd = SMatrix::<f64, 9, 1>::zeros();
            for k in 0..3 {
                qcd[3 * k] = rates[2 * k];
                qcd[3 * k + 1] = qad[k];
                qcd[3 * k + 2] = rates[2 * k + 1];
            }
            assert!((robot.closure_matrix(&qc) * qcd).amax() < 1e-12);
            let xdot = jc * qad;
            for k in 0..3 {
                let leg = &robot.legs[k];
                let vk = leg.jacobian([qc[3 * k], qc[3 * k + 1], qc[3 * k + 2]])
                    * Vector3::new(qcd[3 * k], qcd[3 * k + 1], qcd[3 * k + 2]);
                assert!((vk - xdot).amax() < 1e-12, "leg {k}");
            }
        }
    }

    #[test]
    fn jacobian_dot_matches_finite_differences() {
        let robot = Planar3Rpr::default_robot();
        let mut r = rng();
        let (mut j, mut jd) = (faer::Mat::<f64>::zeros(3, 3), faer::Mat::<f64>::zeros(3, 3));
        for _ in 0..30 {
            let qa = robot.actuators(&random_pose(&mut r));
            let qad = [r.random_range(-1.0..1.0), r.random_range(-1.0..1.0), r.random_range(-1.0..1.0)];
            robot.jacobian_dot(&qa, &qad, jd.as_mut());
            let h = 1e-6;
            let at = |t: f64, j: &mut faer::Mat<f64>| {
                let q: Vec<f64> = (0..3).map(|c| qa[c] + t * qad[c]).collect();
                robot.jacobian(&q, j.as_mut());
                j.clone()
            };
            let (p, m) = (at(h, &mut j), at(-h, &mut j));
            for a in 0..3 {
                for b in 0..3 {
                    let fd = (p[(a, b)] - m[(a, b)]) / (2.0 * h);
                    assert!((fd - jd[(a, b)]).abs() < 1e-7, "Jdot[{a},{b}] {} vs {fd}", jd[(a, b)]);
                }
            }
        }
    }

    #[test]
    fn passive_projection_is_the_virtual_work_of_the_passive_joints() {
        // (5.36): a torque tau_p at the passive joints does the work tau_p . qdot_p =
        // (M4 tau_p) . qdot_a for every actuator rate
        let robot = Planar3Rpr::default_robot();
        let mut r = rng();
        let mut m4 = faer::Mat::<f64>::zeros(3, 6);
        for _ in 0..20 {
            let x = random_pose(&mut r);
            let qa = robot.actuators(&x);
            robot.passive_projection(&qa, m4.as_mut()).unwrap();
            let tp: Vec<f64> = (0..6).map(|_| r.random_range(-1.0..1.0)).collect();
            let qad = Vector3::new(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0), r.random_range(-1.0..1.0));
            let qpd = robot.passive_rates(&robot.inverse(&x)).unwrap() * qad;
            let work_p: f64 = (0..6).map(|c| tp[c] * qpd[c]).sum();
            let work_a: f64 = (0..3).map(|a| (0..6).map(|c| m4[(a, c)] * tp[c]).sum::<f64>() * qad[a]).sum();
            assert!((work_p - work_a).abs() < 1e-12 * (1.0 + work_p.abs()));
        }
    }

    #[test]
    fn singular_poses_are_detected() {
        let robot = Planar3Rpr::default_robot();
        // the platform turned so that the leg lines meet: at phi = -pi/6 from the home the
        // platform triangle is the base's, scaled, and every leg is radial
        let h = robot.home;
        let x = [h[0], h[1], -PI / 6.0];
        assert!(matches!(robot.singularity(&robot.inverse(&x)), Some(Singularity::Parallel { .. })));
        assert!(robot.check(&robot.actuators(&x)).is_err());
        // a leg of zero length
        let mut qc = robot.inverse(&h);
        qc[4] = -robot.legs[1].offset;
        assert!(matches!(robot.singularity(&qc), Some(Singularity::Serial { leg: 2, .. })));
        // the home pose is regular
        assert!(robot.check(&robot.actuators(&h)).is_ok());
    }
}
