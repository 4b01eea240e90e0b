//! Serial chains from a URDF, parsed by `urdf-rs`: the chain from a base link down to a tip
//! link, its revolute, continuous and prismatic joints (fixed joints folded into the next
//! joint's origin or into the tip's offset), the joint limits, and the links' inertials.
//!
//! Kinematics of the tip, with p_k and z_k the origin and axis of joint k in the base frame and
//! p the tip:
//! - position Jacobian column k: z_k x (p - p_k) (revolute), z_k (prismatic);
//! - its derivative, column k: zdot_k x (p - p_k) + z_k x (pdot - pdot_k) (revolute), zdot_k
//!   (prismatic), with zdot_k = w_k x z_k, w_k = sum over revolute j < k of qdot_j z_j (the
//!   angular velocity of the link joint k is mounted on), pdot = J qdot and pdot_k = sum over
//!   j < k of J_j(p_k) qdot_j (the velocity of the point p_k);
//! - angular Jacobian column k (the tip's angular velocity w = sum of its columns times qdot,
//!   in the base frame): z_k (revolute), 0 (prismatic); its derivative zdot_k (revolute), 0.
//!
//! Dynamics ([`SerialChain::rnea`], [`SerialChain::mass_matrix`],
//! [`SerialChain::forward_dynamics`]): body k is the child link of moving joint k with every
//! link hanging from it through fixed joints, or through joints off the chain held at zero (a
//! gripper's fingers); links before the first moving joint are the ground's. The recursive
//! Newton-Euler algorithm in the base frame, the mass matrix by its columns, and qddot from
//! its Cholesky factor. (The controller uses the kinematics only; the dynamics are the plant's.)

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// The most moving joints a chain may have.
pub const MAX_JOINTS: usize = 16;

/// A URDF a serial chain cannot be built from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    #[error("URDF: {0}")]
    Parse(String),
    #[error("URDF: no link named {0:?}")]
    NoLink(String),
    #[error("URDF: link {tip:?} is not below link {base:?}")]
    NotBelow { base: String, tip: String },
    #[error("URDF: joint {name:?} is {kind}; a serial chain holds revolute, continuous, prismatic and fixed joints")]
    Unsupported { name: String, kind: String },
    #[error("URDF: the chain from {base:?} to {tip:?} has {joints} moving joints; it needs 3 to {MAX_JOINTS} (l = 3)")]
    Size { base: String, tip: String, joints: usize },
    #[error("URDF: joint {0:?} has a zero or non-finite axis")]
    Axis(String),
}

/// How a chain joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation about the axis (URDF revolute or continuous), q in rad.
    Revolute,
    /// Translation along the axis, q in m.
    Prismatic,
}

/// One moving joint of the chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainJoint {
    pub name: String,
    pub kind: JointKind,
    /// From the frame after the previous moving joint (or the base) to this joint's frame,
    /// fixed joints in between folded in.
    pub origin: Isometry3<f64>,
    /// The axis in this joint's frame, unit length.
    pub axis: Unit<Vector3<f64>>,
    /// Limits (rad or m; infinite for a continuous joint).
    pub lower: f64,
    pub upper: f64,
    /// The actuator's limit (N m or N; infinite when the URDF gives none, or 0).
    #[serde(default = "unlimited")]
    pub effort: f64,
}

fn unlimited() -> f64 {
    f64::INFINITY
}

/// The rigid body moved by one joint: mass, centre of mass and rotational inertia about it,
/// in the frame after the joint's motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Matrix3<f64>,
}

/// A serial chain from a URDF, the tip's position as operational space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SerialChain {
    pub base: String,
    pub tip: String,
    pub joints: Vec<ChainJoint>,
    /// From the frame after the last moving joint to the tip link's frame.
    pub tip_offset: Isometry3<f64>,
    /// Body k is moved by joint k.
    pub bodies: Vec<Body>,
}

/// The arm an FMU is built for: its model identifier and summary, the URDF's text and the
/// chain's ends, and the number of its joints (checked when the chain is read).
#[derive(Clone, Copy, Debug)]
pub struct ChainSpec {
    pub identifier: &'static str,
    pub summary: &'static str,
    pub urdf: &'static str,
    pub base: Option<&'static str>,
    pub tip: &'static str,
    pub joints: usize,
}

impl ChainSpec {
    /// The chain of the URDF from `base` to `tip`; refused if it has not `joints` joints.
    pub fn chain(&self) -> Result<SerialChain, UrdfError> {
        let chain = SerialChain::from_urdf(self.urdf, self.base, self.tip)?;
        if chain.joints.len() != self.joints {
            return Err(UrdfError::Parse(format!(
                "the chain to {} has {} joints; the FMU was built for {}",
                self.tip,
                chain.joints.len(),
                self.joints
            )));
        }
        Ok(chain)
    }

    /// The base link's name, for descriptions.
    pub fn base_name(&self) -> &'static str {
        self.base.unwrap_or("the URDF's root link")
    }
}

fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let (t, r) = (pose.xyz.0, pose.rpy.0);
    // URDF: R = Rz(yaw) Ry(pitch) Rx(roll), nalgebra's Euler convention.
    Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), UnitQuaternion::from_euler_angles(r[0], r[1], r[2]))
}

impl SerialChain {
    /// The chain from `base` (the URDF's root link when `None`) down to `tip`.
    pub fn from_urdf(xml: &str, base: Option<&str>, tip: &str) -> Result<Self, UrdfError> {
        let robot = urdf_rs::read_from_string(xml).map_err(|e| UrdfError::Parse(e.to_string()))?;
        if !robot.links.iter().any(|l| l.name == tip) {
            return Err(UrdfError::NoLink(tip.into()));
        }
        if let Some(b) = base {
            if !robot.links.iter().any(|l| l.name == b) {
                return Err(UrdfError::NoLink(b.into()));
            }
        }
        let parent_joint: HashMap<&str, &urdf_rs::Joint> = robot.joints.iter().map(|j| (j.child.link.as_str(), j)).collect();
        // up from the tip to the base (or the root)
        let mut path = Vec::new();
        let mut link = tip;
        while Some(link) != base {
            if path.len() > robot.joints.len() {
                return Err(UrdfError::Parse(format!("the links above {tip:?} form a loop, not a tree")));
            }
            match parent_joint.get(link) {
                Some(j) => {
                    path.push(*j);
                    link = j.parent.link.as_str();
                }
                None if base.is_none() => break,
                None => return Err(UrdfError::NotBelow { base: base.unwrap_or_default().into(), tip: tip.into() }),
            }
        }
        path.reverse();
        let mut joints = Vec::new();
        let mut fixed = Isometry3::identity();
        for j in path {
            if !j.origin.xyz.0.iter().chain(&j.origin.rpy.0).all(|v| v.is_finite()) {
                return Err(UrdfError::Parse(format!("joint {:?} has a non-finite origin", j.name)));
            }
            let origin = fixed * isometry(&j.origin);
            let (kind, lower, upper) = match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    fixed = origin;
                    continue;
                }
                urdf_rs::JointType::Revolute => (JointKind::Revolute, j.limit.lower, j.limit.upper),
                urdf_rs::JointType::Continuous => (JointKind::Revolute, f64::NEG_INFINITY, f64::INFINITY),
                urdf_rs::JointType::Prismatic => (JointKind::Prismatic, j.limit.lower, j.limit.upper),
                ref other => return Err(UrdfError::Unsupported { name: j.name.clone(), kind: format!("{other:?}") }),
            };
            let a = Vector3::from(j.axis.xyz.0);
            if !(a.norm() > 0.0 && a.iter().all(|v| v.is_finite())) {
                return Err(UrdfError::Axis(j.name.clone()));
            }
            let effort = if j.limit.effort > 0.0 && j.limit.effort.is_finite() { j.limit.effort } else { f64::INFINITY };
            joints.push(ChainJoint { name: j.name.clone(), kind, origin, axis: Unit::new_normalize(a), lower, upper, effort });
            fixed = Isometry3::identity();
        }
        let base = base.map_or_else(|| link.to_string(), str::to_string);
        if !(3..=MAX_JOINTS).contains(&joints.len()) {
            return Err(UrdfError::Size { base, tip: tip.into(), joints: joints.len() });
        }
        for l in &robot.links {
            let i = &l.inertial;
            let numbers =
                [i.mass.value, i.inertia.ixx, i.inertia.ixy, i.inertia.ixz, i.inertia.iyy, i.inertia.iyz, i.inertia.izz];
            if !(numbers.iter().chain(&i.origin.xyz.0).chain(&i.origin.rpy.0).all(|v| v.is_finite()) && i.mass.value >= 0.0) {
                return Err(UrdfError::Parse(format!("link {:?} has a negative mass or a non-finite inertial", l.name)));
            }
        }
        let bodies = bodies(&robot, &joints);
        Ok(SerialChain { base, tip: tip.into(), joints, tip_offset: fixed, bodies })
    }

    /// The joints' origins p_k and axes z_k in the base frame at q, and the tip's pose.
    pub fn frames(&self, q: &[f64], p: &mut [Vector3<f64>; MAX_JOINTS], z: &mut [Vector3<f64>; MAX_JOINTS]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (k, j) in self.joints.iter().enumerate() {
            t *= j.origin;
            p[k] = t.translation.vector;
            z[k] = t.rotation * j.axis.into_inner();
            match j.kind {
                JointKind::Revolute => t *= UnitQuaternion::from_axis_angle(&j.axis, q[k]),
                JointKind::Prismatic => t *= Translation3::from(j.axis.into_inner() * q[k]),
            }
        }
        t * self.tip_offset
    }

    /// Column k of the position Jacobian at the point `at`.
    pub fn column(&self, k: usize, p: &[Vector3<f64>], z: &[Vector3<f64>], at: &Vector3<f64>) -> Vector3<f64> {
        match self.joints[k].kind {
            JointKind::Revolute => z[k].cross(&(at - p[k])),
            JointKind::Prismatic => z[k],
        }
    }

    /// The tip's pose at q (in the base frame).
    pub fn tip_pose(&self, q: &[f64]) -> Isometry3<f64> {
        let (mut p, mut z) = buffers();
        self.frames(q, &mut p, &mut z)
    }

    /// The tip's position at q.
    pub fn tip_position(&self, q: &[f64]) -> Vector3<f64> {
        self.tip_pose(q).translation.vector
    }

    /// The position Jacobian at q, column by column (n).
    pub fn position_jacobian(&self, q: &[f64], columns: &mut [Vector3<f64>]) {
        let (mut p, mut z) = buffers();
        let tip = self.frames(q, &mut p, &mut z).translation.vector;
        for (k, c) in columns.iter_mut().enumerate().take(self.joints.len()) {
            *c = self.column(k, &p, &z, &tip);
        }
    }

    /// Its time derivative along qdot, column by column (n).
    pub fn position_jacobian_dot(&self, q: &[f64], qdot: &[f64], columns: &mut [Vector3<f64>]) {
        let n = self.joints.len();
        let (mut p, mut z) = buffers();
        let tip = self.frames(q, &mut p, &mut z).translation.vector;
        let pdot: Vector3<f64> = (0..n).map(|k| self.column(k, &p, &z, &tip) * qdot[k]).sum();
        let mut w = Vector3::zeros(); // angular velocity of the link joint k is mounted on
        for k in 0..n {
            let zdot = w.cross(&z[k]);
            columns[k] = match self.joints[k].kind {
                JointKind::Revolute => {
                    let pdot_k: Vector3<f64> = (0..k).map(|j| self.column(j, &p, &z, &p[k]) * qdot[j]).sum();
                    zdot.cross(&(tip - p[k])) + z[k].cross(&(pdot - pdot_k))
                }
                JointKind::Prismatic => zdot,
            };
            if self.joints[k].kind == JointKind::Revolute {
                w += z[k] * qdot[k];
            }
        }
    }

    /// The angular Jacobian at q, column by column (n): z_k for a revolute joint, 0 for a
    /// prismatic one.
    pub fn angular_jacobian(&self, q: &[f64], columns: &mut [Vector3<f64>]) {
        let (mut p, mut z) = buffers();
        self.frames(q, &mut p, &mut z);
        for (k, c) in columns.iter_mut().enumerate().take(self.joints.len()) {
            *c = match self.joints[k].kind {
                JointKind::Revolute => z[k],
                JointKind::Prismatic => Vector3::zeros(),
            };
        }
    }

    /// Its time derivative along qdot, column by column (n): zdot_k = w_k x z_k for a revolute
    /// joint (w_k the angular velocity of the link it is mounted on), 0 for a prismatic one.
    pub fn angular_jacobian_dot(&self, q: &[f64], qdot: &[f64], columns: &mut [Vector3<f64>]) {
        let (mut p, mut z) = buffers();
        self.frames(q, &mut p, &mut z);
        let mut w = Vector3::zeros();
        for (k, c) in columns.iter_mut().enumerate().take(self.joints.len()) {
            *c = match self.joints[k].kind {
                JointKind::Revolute => {
                    let zdot = w.cross(&z[k]);
                    w += z[k] * qdot[k];
                    zdot
                }
                JointKind::Prismatic => Vector3::zeros(),
            };
        }
    }

    /// The pose of every body (after its joint's motion) in the base frame at q.
    fn poses(&self, q: &[f64], out: &mut [Isometry3<f64>; MAX_JOINTS]) {
        let mut t = Isometry3::identity();
        for (k, j) in self.joints.iter().enumerate() {
            t *= j.origin;
            match j.kind {
                JointKind::Revolute => t *= UnitQuaternion::from_axis_angle(&j.axis, q[k]),
                JointKind::Prismatic => t *= Translation3::from(j.axis.into_inner() * q[k]),
            }
            out[k] = t;
        }
    }

    /// Inverse dynamics, the recursive Newton-Euler algorithm in the base frame: the joint
    /// torques (forces for prismatic joints) that give qddot at (q, qdot) under `gravity` (m/s^2,
    /// in the base frame, e.g. (0, 0, -9.81)).
    pub fn rnea(&self, q: &[f64], qdot: &[f64], qddot: &[f64], gravity: Vector3<f64>) -> DVector<f64> {
        let n = self.joints.len();
        let mut pose = [Isometry3::identity(); MAX_JOINTS];
        self.poses(q, &mut pose);
        let zero = Vector3::zeros();
        let (mut w, mut dw) = ([zero; MAX_JOINTS], [zero; MAX_JOINTS]);
        let (mut c, mut ac) = ([zero; MAX_JOINTS], [zero; MAX_JOINTS]);
        // forward: angular velocity and acceleration of body k, acceleration of its origin o_k
        // and of its centre of mass; the base accelerates at -gravity.
        let (mut w_prev, mut dw_prev, mut a_prev, mut o_prev) = (zero, zero, -gravity, zero);
        for k in 0..n {
            let o = pose[k].translation.vector;
            let z = pose[k].rotation * self.joints[k].axis.into_inner();
            let r = o - o_prev;
            // o_k as a point of body k - 1, then the joint's own motion
            let mut a_o = a_prev + dw_prev.cross(&r) + w_prev.cross(&w_prev.cross(&r));
            match self.joints[k].kind {
                JointKind::Revolute => {
                    w[k] = w_prev + z * qdot[k];
                    dw[k] = dw_prev + z * qddot[k] + w_prev.cross(&(z * qdot[k]));
                }
                JointKind::Prismatic => {
                    w[k] = w_prev;
                    dw[k] = dw_prev;
                    a_o += z * qddot[k] + 2.0 * w_prev.cross(&(z * qdot[k]));
                }
            }
            c[k] = pose[k] * nalgebra::Point3::from(self.bodies[k].com) - nalgebra::Point3::origin();
            let d = c[k] - o;
            ac[k] = a_o + dw[k].cross(&d) + w[k].cross(&w[k].cross(&d));
            (w_prev, dw_prev, a_prev, o_prev) = (w[k], dw[k], a_o, o);
        }
        // backward: force and moment (about o_k) that body k - 1 exerts on body k
        let mut tau = DVector::zeros(n);
        let (mut f_next, mut n_next, mut o_next) = (zero, zero, zero);
        for k in (0..n).rev() {
            let b = &self.bodies[k];
            let o = pose[k].translation.vector;
            let rot = pose[k].rotation.to_rotation_matrix();
            let inertia = rot.matrix() * b.inertia * rot.matrix().transpose();
            let f = b.mass * ac[k] + f_next;
            let m = inertia * dw[k]
                + w[k].cross(&(inertia * w[k]))
                + (c[k] - o).cross(&(b.mass * ac[k]))
                + n_next
                + (o_next - o).cross(&f_next);
            let z = pose[k].rotation * self.joints[k].axis.into_inner();
            tau[k] = match self.joints[k].kind {
                JointKind::Revolute => z.dot(&m),
                JointKind::Prismatic => z.dot(&f),
            };
            (f_next, n_next, o_next) = (f, m, o);
        }
        tau
    }

    /// The joint-space mass matrix M(q), column j = rnea(q, 0, e_j) without gravity.
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.joints.len();
        let (zeros, mut e) = (vec![0.0; n], vec![0.0; n]);
        let mut m = DMatrix::zeros(n, n);
        for j in 0..n {
            e[j] = 1.0;
            m.set_column(j, &self.rnea(q, &zeros, &e, Vector3::zeros()));
            e[j] = 0.0;
        }
        m
    }

    /// Kinetic energy qdot^T M(q) qdot / 2.
    pub fn kinetic_energy(&self, q: &[f64], qdot: &[f64]) -> f64 {
        let v = DVector::from_column_slice(qdot);
        0.5 * (v.transpose() * self.mass_matrix(q) * &v)[(0, 0)]
    }

    /// Potential energy of the bodies under `gravity` (base frame), zero at the base's origin.
    pub fn potential_energy(&self, q: &[f64], gravity: Vector3<f64>) -> f64 {
        let mut pose = [Isometry3::identity(); MAX_JOINTS];
        self.poses(q, &mut pose);
        self.bodies.iter().zip(&pose).map(|(b, p)| -b.mass * gravity.dot(&(p * nalgebra::Point3::from(b.com)).coords)).sum()
    }

    /// The chain carrying a point mass `mass` (kg) at the tip link's origin, merged into the
    /// last body (mass, centre of mass and inertia about it, by the parallel-axis theorem).
    pub fn with_tip_mass(&self, mass: f64) -> SerialChain {
        let mut chain = self.clone();
        if mass == 0.0 {
            return chain;
        }
        let b = chain.bodies.last_mut().expect("a chain has at least one body");
        let at = self.tip_offset.translation.vector;
        let total = b.mass + mass;
        let com = (b.com * b.mass + at * mass) / total;
        // inertia about the new centre of mass: each part's about its own, shifted
        let shift = |m: f64, d: Vector3<f64>| m * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
        b.inertia = b.inertia + shift(b.mass, b.com - com) + shift(mass, at - com);
        (b.mass, b.com) = (total, com);
        chain
    }

    /// One classical RK4 step of `h` of the motion under the joint torque `applied(qdot)` (the
    /// actuator's held torque plus friction, say) and `gravity`: (q, qdot) after it, or None
    /// where M(q) is not positive definite.
    pub fn rk4_step(
        &self,
        q: &[f64],
        qdot: &[f64],
        applied: impl Fn(&[f64]) -> Vec<f64>,
        gravity: Vector3<f64>,
        h: f64,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let acc = |q: &[f64], v: &[f64]| self.forward_dynamics(q, v, &applied(v), gravity).map(|a| a.as_slice().to_vec());
        let add = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> { x.iter().zip(d).map(|(a, b)| a + s * b).collect() };
        let a1 = acc(q, qdot)?;
        let (q2, v2) = (add(q, qdot, h / 2.0), add(qdot, &a1, h / 2.0));
        let a2 = acc(&q2, &v2)?;
        let (q3, v3) = (add(q, &v2, h / 2.0), add(qdot, &a2, h / 2.0));
        let a3 = acc(&q3, &v3)?;
        let (q4, v4) = (add(q, &v3, h), add(qdot, &a3, h));
        let a4 = acc(&q4, &v4)?;
        let n = q.len();
        let q_next = (0..n).map(|k| q[k] + h / 6.0 * (qdot[k] + 2.0 * v2[k] + 2.0 * v3[k] + v4[k])).collect();
        let v_next = (0..n).map(|k| qdot[k] + h / 6.0 * (a1[k] + 2.0 * a2[k] + 2.0 * a3[k] + a4[k])).collect();
        Some((q_next, v_next))
    }

    /// Forward dynamics qddot = M(q)^-1 (tau - rnea(q, qdot, 0, gravity)), by Cholesky; None if
    /// M(q) is not positive definite (a chain without mass on some joint).
    pub fn forward_dynamics(&self, q: &[f64], qdot: &[f64], tau: &[f64], gravity: Vector3<f64>) -> Option<DVector<f64>> {
        let n = self.joints.len();
        let bias = self.rnea(q, qdot, &vec![0.0; n], gravity);
        let rhs = DVector::from_column_slice(tau) - bias;
        Some(self.mass_matrix(q).cholesky()?.solve(&rhs))
    }
}

fn buffers() -> ([Vector3<f64>; MAX_JOINTS], [Vector3<f64>; MAX_JOINTS]) {
    ([Vector3::zeros(); MAX_JOINTS], [Vector3::zeros(); MAX_JOINTS])
}

/// A link's inertial in a frame `t` from the link's frame: (mass, centre of mass, inertia about
/// it), all in that frame.
fn inertial_in(link: &urdf_rs::Link, t: &Isometry3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let i = &link.inertial;
    let com_frame = t * isometry(&i.origin);
    let r = com_frame.rotation.to_rotation_matrix();
    let j = &i.inertia;
    let local = Matrix3::new(j.ixx, j.ixy, j.ixz, j.ixy, j.iyy, j.iyz, j.ixz, j.iyz, j.izz);
    (i.mass.value, com_frame.translation.vector, r.matrix() * local * r.matrix().transpose())
}

/// Body k: the child link of chain joint k and everything hanging from it through joints off
/// the chain (fixed, or moving ones held at zero), merged by the parallel-axis theorem.
fn bodies(robot: &urdf_rs::Robot, chain: &[ChainJoint]) -> Vec<Body> {
    let links: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let in_chain = |name: &str| chain.iter().any(|c| c.name == name);
    chain
        .iter()
        .map(|cj| {
            let joint = robot.joints.iter().find(|j| j.name == cj.name).expect("chain joints come from the URDF");
            let mut parts = Vec::new();
            let mut stack = vec![(joint.child.link.as_str(), Isometry3::identity())];
            while let Some((name, t)) = stack.pop() {
                if let Some(link) = links.get(name) {
                    parts.push(inertial_in(link, &t));
                }
                for j in robot.joints.iter().filter(|j| j.parent.link == name && !in_chain(&j.name)) {
                    stack.push((j.child.link.as_str(), t * isometry(&j.origin)));
                }
            }
            let mass: f64 = parts.iter().map(|p| p.0).sum();
            let com = if mass > 0.0 { parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass } else { Vector3::zeros() };
            let inertia = parts
                .iter()
                .map(|(m, c, i)| {
                    let d = c - com;
                    i + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m
                })
                .sum();
            Body { mass, com, inertia }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spatial arm: tilted axes, a prismatic joint, a fixed tool with its own mass, and a
    /// branch off the chain (a finger on a prismatic joint) that rides on the last body.
    const ARM: &str = r#"<robot name="s">
      <link name="b"/>
      <link name="a"><inertial><mass value="2"/><origin xyz="0.1 0 0.05" rpy="0.2 0 0"/>
        <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.01"/></inertial></link>
      <link name="c"><inertial><mass value="1.5"/><origin xyz="0.2 0.01 0"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
      <link name="d"><inertial><mass value="0.8"/><origin xyz="0 0.1 0" rpy="0 0.3 0.1"/>
        <inertia ixx="0.004" ixy="0" ixz="0.0005" iyy="0.003" iyz="0" izz="0.005"/></inertial></link>
      <link name="tool"><inertial><mass value="0.3"/><origin xyz="0 0 0.05"/>
        <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/></inertial></link>
      <link name="finger"><inertial><mass value="0.1"/><origin xyz="0.02 0 0"/>
        <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
      <joint name="r1" type="revolute"><parent link="b"/><child link="a"/><origin xyz="0 0 0.3" rpy="0.1 0 0.2"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="p2" type="prismatic"><parent link="a"/><child link="c"/><origin xyz="0.2 0 0" rpy="0 0.4 0"/>
        <axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
      <joint name="r3" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0 0.3 0.1" rpy="0.3 -0.2 0.5"/>
        <axis xyz="0 1 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="f" type="fixed"><parent link="d"/><child link="tool"/><origin xyz="0.1 0.2 0.3" rpy="0 0 1"/></joint>
      <joint name="finger_joint" type="prismatic"><parent link="tool"/><child link="finger"/><origin xyz="0 0.05 0.1"/>
        <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
    </robot>"#;

    fn kinetic_energy(chain: &SerialChain, q: &[f64], qd: &[f64]) -> f64 {
        chain.kinetic_energy(q, qd)
    }

    #[test]
    fn a_tip_mass_adds_m_jt_j_to_the_mass_matrix() {
        // a point mass m at the tip: M grows by m Jp^T Jp (Jp the tip's position Jacobian)
        let chain = SerialChain::from_urdf(ARM, None, "tool").unwrap();
        let (q, m) = ([0.4, 0.3, -0.8], 1.7);
        let mut j = [Vector3::zeros(); 3];
        chain.position_jacobian(&q, &mut j);
        let jp = nalgebra::Matrix3::from_columns(&j);
        let expected = chain.mass_matrix(&q) + m * jp.transpose() * jp;
        let loaded = chain.with_tip_mass(m);
        let err = (loaded.mass_matrix(&q) - DMatrix::from_column_slice(3, 3, expected.as_slice())).amax();
        assert!(err < 1e-13, "{err:e}");
        assert_eq!(chain.with_tip_mass(0.0), chain);
    }

    #[test]
    fn jdot_is_the_derivative_of_j_along_the_motion() {
        // tilted axes and a prismatic joint: J qdot = dx/dt and Jdot = dJ/dt along qdot, by
        // central differences (truncation ~ h^2 |x'''| ~ 1e-12, rounding ~ eps / h ~ 1e-10)
        let chain = SerialChain::from_urdf(ARM, None, "tool").unwrap();
        assert_eq!(chain.joints[1].kind, JointKind::Prismatic);
        let (q, qd, h) = ([0.4, 0.3, -0.8], [0.9, -0.5, 1.3], 1e-6);
        let at = |s: f64| {
            let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
            let mut j = [Vector3::zeros(); 3];
            chain.position_jacobian(&qs, &mut j);
            (j, chain.tip_position(&qs))
        };
        let ((jp, xp), (jm, xm)) = (at(h), at(-h));
        let (mut j, mut jd) = ([Vector3::zeros(); 3], [Vector3::zeros(); 3]);
        chain.position_jacobian(&q, &mut j);
        chain.position_jacobian_dot(&q, &qd, &mut jd);
        let v: Vector3<f64> = (0..3).map(|c| j[c] * qd[c]).sum();
        let ej = (v - (xp - xm) / (2.0 * h)).amax();
        let ejd = (0..3).map(|c| (jd[c] - (jp[c] - jm[c]) / (2.0 * h)).amax()).fold(0.0, f64::max);
        assert!(ej < 1e-8 && ejd < 1e-8, "J qdot {ej:e}, Jdot {ejd:e}");
    }

    #[test]
    fn the_angular_jacobian_gives_the_tips_angular_velocity() {
        // the rotation between q -+ h qdot is exp(2 h w): its rotation vector / 2h = Jw qdot, and
        // Jwdot = dJw/dt along qdot, by central differences (truncation ~ h^2, rounding ~ eps / h)
        let chain = SerialChain::from_urdf(ARM, None, "tool").unwrap();
        let (q, qd, h) = ([0.4, 0.3, -0.8], [0.9, -0.5, 1.3], 1e-6);
        let at = |s: f64| {
            let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
            let mut j = [Vector3::zeros(); 3];
            chain.angular_jacobian(&qs, &mut j);
            (j, chain.tip_pose(&qs).rotation)
        };
        let ((jp, rp), (jm, rm)) = (at(h), at(-h));
        let (mut j, mut jd) = ([Vector3::zeros(); 3], [Vector3::zeros(); 3]);
        chain.angular_jacobian(&q, &mut j);
        chain.angular_jacobian_dot(&q, &qd, &mut jd);
        assert_eq!(j[1], Vector3::zeros(), "a prismatic joint turns nothing");
        let w: Vector3<f64> = (0..3).map(|c| j[c] * qd[c]).sum();
        let ew = (w - (rp * rm.inverse()).scaled_axis() / (2.0 * h)).amax();
        let ejd = (0..3).map(|c| (jd[c] - (jp[c] - jm[c]) / (2.0 * h)).amax()).fold(0.0, f64::max);
        assert!(ew < 1e-8 && ejd < 1e-8, "Jw qdot {ew:e}, Jwdot {ejd:e}");
    }

    #[test]
    fn bodies_merge_the_fixed_and_the_held_links() {
        let chain = SerialChain::from_urdf(ARM, None, "tool").unwrap();
        let masses: Vec<f64> = chain.bodies.iter().map(|b| b.mass).collect();
        assert_eq!(masses, vec![2.0, 1.5, 0.8 + 0.3 + 0.1]);
        let m = chain.mass_matrix(&[0.3, 0.2, -0.7]);
        assert!((&m - m.transpose()).abs().max() < 1e-15, "M is symmetric");
        assert!(m.clone().cholesky().is_some(), "M is positive definite");
    }

    #[test]
    fn without_gravity_and_torque_the_kinetic_energy_is_conserved() {
        // RK4 at 1 ms over 2 s of free motion: energy drift ~ dt^4, far below 1e-6 relative
        let chain = SerialChain::from_urdf(ARM, None, "tool").unwrap();
        let (mut q, mut qd) = (vec![0.3, 0.2, -0.7], vec![1.5, -0.4, 2.0]);
        let e0 = kinetic_energy(&chain, &q, &qd);
        for _ in 0..2000 {
            (q, qd) = chain.rk4_step(&q, &qd, |_| vec![0.0; 3], Vector3::zeros(), 1e-3).unwrap();
        }
        let e1 = kinetic_energy(&chain, &q, &qd);
        assert!(((e1 - e0) / e0).abs() < 1e-6, "energy {e0} -> {e1}");
    }

    #[test]
    fn power_balance_holds_with_gravity() {
        // d/dt (T + V) = qdot^T tau: with V the potential of gravity, checked by central
        // differences of the energy along the motion under a constant torque
        let chain = SerialChain::from_urdf(ARM, None, "tool").unwrap();
        let g = Vector3::new(0.0, 0.0, -9.81);
        let potential = |q: &[f64]| chain.potential_energy(q, g);
        let (q, qd, tau) = ([0.3, 0.2, -0.7], [1.5, -0.4, 2.0], [0.7, -2.0, 0.3]);
        let qdd = chain.forward_dynamics(&q, &qd, &tau, g).unwrap();
        let h = 1e-6;
        let state = |s: f64| -> (Vec<f64>, Vec<f64>) {
            let q: Vec<f64> = (0..3).map(|i| q[i] + s * qd[i] + 0.5 * s * s * qdd[i]).collect();
            let v: Vec<f64> = (0..3).map(|i| qd[i] + s * qdd[i]).collect();
            (q, v)
        };
        let energy = |s: f64| {
            let (q, v) = state(s);
            kinetic_energy(&chain, &q, &v) + potential(&q)
        };
        let de = (energy(h) - energy(-h)) / (2.0 * h);
        let power: f64 = (0..3).map(|i| qd[i] * tau[i]).sum();
        assert!((de - power).abs() < 1e-6 * power.abs().max(1.0), "dE/dt {de} vs qdot^T tau {power}");
    }
}
