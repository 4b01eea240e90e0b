//! Serial arms from their URDF: the chain from a base link down to a tip link, its revolute,
//! continuous and prismatic joints (fixed joints folded into the next joint's origin or into the
//! tip's offset), the joint limits; as [`Kinematics`] with the tip's position as the operational
//! space (l = 3). Checked against Pinocchio on the UR5 and Panda of `example-robot-data`
//! (tests/test_urdf_kinematics.py, through `examples/urdf_kinematics.rs`).
//!
//! With p_k and z_k the origin and axis of joint k in the base frame and p the tip:
//! - J column k: z_k x (p - p_k) (revolute), z_k (prismatic);
//! - Jdot column k: zdot_k x (p - p_k) + z_k x (pdot - pdot_k) (revolute), zdot_k (prismatic),
//!   with zdot_k = w_k x z_k, w_k = sum over revolute j < k of qdot_j z_j (the angular velocity
//!   of the link joint k is mounted on), pdot = J qdot and pdot_k = sum over j < k of
//!   J_j(p_k) qdot_j (the velocity of the point p_k).

use crate::kinematics::{Kinematics, MAX_JOINTS};
use faer::MatMut;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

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
}

/// A serial chain from a URDF, the tip's position as operational space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SerialChain {
    pub base: String,
    pub tip: String,
    pub joints: Vec<ChainJoint>,
    /// From the frame after the last moving joint to the tip link's frame.
    pub tip_offset: Isometry3<f64>,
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
            joints.push(ChainJoint { name: j.name.clone(), kind, origin, axis: Unit::new_normalize(a), lower, upper });
            fixed = Isometry3::identity();
        }
        let base = base.map_or_else(|| link.to_string(), str::to_string);
        if !(3..=MAX_JOINTS).contains(&joints.len()) {
            return Err(UrdfError::Size { base, tip: tip.into(), joints: joints.len() });
        }
        Ok(SerialChain { base, tip: tip.into(), joints, tip_offset: fixed })
    }

    /// The joints' origins p_k and axes z_k in the base frame at q, and the tip's position.
    fn frames(&self, q: &[f64], p: &mut [Vector3<f64>; MAX_JOINTS], z: &mut [Vector3<f64>; MAX_JOINTS]) -> Vector3<f64> {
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
        (t * self.tip_offset).translation.vector
    }

    /// Column k of the position Jacobian at the point `at`.
    fn column(&self, k: usize, p: &[Vector3<f64>], z: &[Vector3<f64>], at: &Vector3<f64>) -> Vector3<f64> {
        match self.joints[k].kind {
            JointKind::Revolute => z[k].cross(&(at - p[k])),
            JointKind::Prismatic => z[k],
        }
    }
}

fn buffers() -> ([Vector3<f64>; MAX_JOINTS], [Vector3<f64>; MAX_JOINTS]) {
    ([Vector3::zeros(); MAX_JOINTS], [Vector3::zeros(); MAX_JOINTS])
}

impl Kinematics for SerialChain {
    fn joints(&self) -> usize {
        self.joints.len()
    }
    fn dof(&self) -> usize {
        3
    }
    fn forward(&self, q: &[f64], x: &mut [f64]) {
        let (mut p, mut z) = buffers();
        x.copy_from_slice(self.frames(q, &mut p, &mut z).as_slice());
    }
    fn jacobian(&self, q: &[f64], mut j: MatMut<'_, f64>) {
        let (mut p, mut z) = buffers();
        let tip = self.frames(q, &mut p, &mut z);
        for k in 0..self.joints.len() {
            let c = self.column(k, &p, &z, &tip);
            for r in 0..3 {
                j[(r, k)] = c[r];
            }
        }
    }
    fn jacobian_dot(&self, q: &[f64], qdot: &[f64], mut jd: MatMut<'_, f64>) {
        let n = self.joints.len();
        let (mut p, mut z) = buffers();
        let tip = self.frames(q, &mut p, &mut z);
        let pdot: Vector3<f64> = (0..n).map(|k| self.column(k, &p, &z, &tip) * qdot[k]).sum();
        let mut w = Vector3::zeros(); // angular velocity of the link joint k is mounted on
        for k in 0..n {
            let zdot = w.cross(&z[k]);
            let c = match self.joints[k].kind {
                JointKind::Revolute => {
                    let pdot_k: Vector3<f64> = (0..k).map(|j| self.column(j, &p, &z, &p[k]) * qdot[j]).sum();
                    zdot.cross(&(tip - p[k])) + z[k].cross(&(pdot - pdot_k))
                }
                JointKind::Prismatic => zdot,
            };
            for r in 0..3 {
                jd[(r, k)] = c[r];
            }
            if self.joints[k].kind == JointKind::Revolute {
                w += z[k] * qdot[k];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// A planar 3R arm as a URDF (z axes, links along x): its chain is the PlanarChain.
    const PLANAR_3R: &str = r#"<robot name="p3">
      <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tool"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="1.0 0 0"/><axis xyz="0 0 1"/></joint>
      <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.8 0 0"/><axis xyz="0 0 2"/>
        <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
      <joint name="tool" type="fixed"><parent link="l3"/><child link="tool"/><origin xyz="0.5 0 0"/></joint>
    </robot>"#;

    #[test]
    fn a_planar_urdf_is_the_planar_chain() {
        let chain = SerialChain::from_urdf(PLANAR_3R, None, "tool").unwrap();
        assert_eq!((chain.base.as_str(), chain.joints.len(), chain.dof()), ("base", 3, 3));
        assert_eq!(chain.joints[1].lower, f64::NEG_INFINITY);
        let planar = crate::kinematics::PlanarChain::new(vec![1.0, 0.8, 0.5]);
        let (q, qd) = ([0.3, -0.9, 1.4], [0.7, 0.2, -1.1]);
        let mut x = [0.0; 3];
        chain.forward(&q, &mut x);
        let mut xp = [0.0; 2];
        planar.forward(&q, &mut xp);
        let (mut j, mut jp) = (Mat::zeros(3, 3), Mat::zeros(2, 3));
        let (mut jd, mut jdp) = (Mat::zeros(3, 3), Mat::zeros(2, 3));
        chain.jacobian(&q, j.as_mut());
        planar.jacobian(&q, jp.as_mut());
        chain.jacobian_dot(&q, &qd, jd.as_mut());
        planar.jacobian_dot(&q, &qd, jdp.as_mut());
        let mut err = x[2].abs();
        for r in 0..2 {
            err = err.max((x[r] - xp[r]).abs());
            for c in 0..3 {
                err = err.max((j[(r, c)] - jp[(r, c)]).abs()).max((jd[(r, c)] - jdp[(r, c)]).abs());
            }
        }
        for c in 0..3 {
            err = err.max(j[(2, c)].abs()).max(jd[(2, c)].abs());
        }
        assert!(err < 1e-14, "{err:e}");
    }

    #[test]
    fn jdot_is_the_derivative_of_j_along_the_motion() {
        // a spatial arm with a prismatic joint and tilted axes: (J(q + h qd) - J(q - h qd)) / 2h
        let xml = r#"<robot name="s"><link name="b"/><link name="a"/><link name="c"/><link name="d"/><link name="t"/>
          <joint name="r1" type="revolute"><parent link="b"/><child link="a"/><origin xyz="0 0 0.3" rpy="0.1 0 0.2"/>
            <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <joint name="p2" type="prismatic"><parent link="a"/><child link="c"/><origin xyz="0.2 0 0" rpy="0 0.4 0"/>
            <axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
          <joint name="r3" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0 0.3 0.1" rpy="0.3 -0.2 0.5"/>
            <axis xyz="0 1 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <joint name="f" type="fixed"><parent link="d"/><child link="t"/><origin xyz="0.1 0.2 0.3" rpy="0 0 1"/></joint>
        </robot>"#;
        let chain = SerialChain::from_urdf(xml, Some("b"), "t").unwrap();
        assert_eq!(chain.joints[1].kind, JointKind::Prismatic);
        let (q, qd, h) = ([0.4, 0.3, -0.8], [0.9, -0.5, 1.3], 1e-6);
        let at = |s: f64| {
            let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
            let mut j = Mat::zeros(3, 3);
            chain.jacobian(&qs, j.as_mut());
            let mut x = [0.0; 3];
            chain.forward(&qs, &mut x);
            (j, x)
        };
        let ((jp, xp), (jm, xm)) = (at(h), at(-h));
        let (mut j, mut jd) = (Mat::zeros(3, 3), Mat::zeros(3, 3));
        chain.jacobian(&q, j.as_mut());
        chain.jacobian_dot(&q, &qd, jd.as_mut());
        let (mut ej, mut ejd) = (0.0f64, 0.0f64);
        for r in 0..3 {
            let v: f64 = (0..3).map(|c| j[(r, c)] * qd[c]).sum();
            ej = ej.max((v - (xp[r] - xm[r]) / (2.0 * h)).abs());
            for c in 0..3 {
                ejd = ejd.max((jd[(r, c)] - (jp[(r, c)] - jm[(r, c)]) / (2.0 * h)).abs());
            }
        }
        // central differences: truncation ~ h^2 |x'''| ~ 1e-12, rounding ~ eps / h ~ 1e-10
        assert!(ej < 1e-8 && ejd < 1e-8, "J qdot {ej:e}, Jdot {ejd:e}");
    }

    #[test]
    fn bad_urdfs_are_refused_with_a_reason() {
        assert!(matches!(SerialChain::from_urdf("<robot", None, "t"), Err(UrdfError::Parse(_))));
        assert_eq!(SerialChain::from_urdf(PLANAR_3R, None, "nowhere"), Err(UrdfError::NoLink("nowhere".into())));
        assert!(matches!(SerialChain::from_urdf(PLANAR_3R, Some("l2"), "l1"), Err(UrdfError::NotBelow { .. })));
        assert!(matches!(SerialChain::from_urdf(PLANAR_3R, Some("l1"), "tool"), Err(UrdfError::Size { joints: 2, .. })));
        let floating = PLANAR_3R.replace(r#"type="continuous""#, r#"type="floating""#);
        assert!(matches!(SerialChain::from_urdf(&floating, None, "tool"), Err(UrdfError::Unsupported { .. })));
    }
}
