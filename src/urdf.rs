//! Serial arms from their URDF as [`Kinematics`]: the chain of the `urdf-chain` crate (parsed
//! by `urdf-rs`, fixed joints folded, limits read), the tip's position as the operational space
//! (l = 3). Checked against Pinocchio on the UR5 and Panda of `example-robot-data`
//! (tests/test_urdf.py, through `examples/urdf_kinematics.rs`).
//!
//! A controller FMU for such an arm ([`UrdfSpec`], [`urdf_controller!`](crate::urdf_controller))
//! has the URDF compiled in: `fmu-build --urdf` writes a small crate that instantiates the macro
//! (docs/robots.md).

use crate::controller::ConfigError;
use crate::kinematics::{Kinematics, MAX_JOINTS};
use crate::variables::RobotDefaults;
use faer::MatMut;
use nalgebra::Vector3;
pub use urdf_chain::{ChainJoint, ChainSpec, JointKind, SerialChain, UrdfError};

const _: () = assert!(urdf_chain::MAX_JOINTS == MAX_JOINTS, "a chain fits the controller's inline vectors");

/// A serial arm a controller FMU is built for: the chain and the defaults of its variables.
#[derive(Clone, Copy, Debug)]
pub struct UrdfSpec {
    pub chain: ChainSpec,
    pub defaults: RobotDefaults,
}

impl UrdfSpec {
    /// The chain of the URDF ([`ChainSpec::chain`]).
    pub fn chain(&self) -> Result<SerialChain, ConfigError> {
        Ok(self.chain.chain()?)
    }
}

/// The hold gains of a URDF arm's controller, [kp, kd] per unit of `hold_gain_scale`
/// (the diagonal of M(q0), kg m^2): the UR5's, measured in tests/ur5.rs.
pub const URDF_HOLD_GAINS: [f64; 2] = [25.0, 10.0];
/// The settle gains of a URDF arm's controller, per unit of `hold_gain_scale`.
pub const URDF_SETTLE_GAINS: [f64; 2] = [100.0, 20.0];
/// The identification window of a URDF arm's controller (5 s at 10 ms: the data of a 6-joint
/// arm need more columns than the 2R's 200 to reach the rank gate).
pub const URDF_WINDOW: i32 = 500;
/// The PRBS amplitude per unit of M_jj(q0) (N m per kg m^2: an acceleration of 5 rad/s^2).
pub const URDF_EXCITATION_PER_INERTIA: f64 = 5.0;
/// The posture gains [kq, kqd] of a URDF arm's controller: the library's default (on the UR5,
/// (1e4, 1e3) holds the 2 kg payload better but diverges under gravity: docs/robots.md).
pub const URDF_POSTURE: [f64; 2] = [crate::controller::DEFAULT_POSTURE.kq, crate::controller::DEFAULT_POSTURE.kqd];
/// `tau_max` of a joint whose URDF gives no effort limit (the 2R's).
pub const URDF_TAU_MAX: f64 = 200.0;

/// What a URDF arm's controller FMU starts with where arms differ, from the arm's inertials at
/// the start configuration q0: the wrist of a UR5 is 100 times lighter than its shoulder, and
/// one excitation amplitude or hold gain for all joints either does not move the one or throws
/// the other about (docs/robots.md).
#[derive(Clone, Debug, PartialEq)]
pub struct ArmDefaults {
    pub joint_names: Vec<String>,
    /// M_jj(q0)
    pub hold_gain_scale: Vec<f64>,
    /// URDF_EXCITATION_PER_INERTIA x M_jj(q0)
    pub excitation_amplitude: Vec<f64>,
    /// The URDF's effort limits (URDF_TAU_MAX where it gives none)
    pub tau_max: Vec<f64>,
}

/// The defaults of the chain's controller at q0.
pub fn arm_defaults(chain: &SerialChain, q0: &[f64]) -> ArmDefaults {
    let m = chain.mass_matrix(q0);
    let inertia: Vec<f64> = (0..chain.joints.len()).map(|k| m[(k, k)]).collect();
    ArmDefaults {
        joint_names: chain.joints.iter().map(|j| j.name.clone()).collect(),
        excitation_amplitude: inertia.iter().map(|m| URDF_EXCITATION_PER_INERTIA * m).collect(),
        hold_gain_scale: inertia,
        tau_max: chain.joints.iter().map(|j| if j.effort.is_finite() { j.effort } else { URDF_TAU_MAX }).collect(),
    }
}

/// A controller FMU model for the serial arm of a `const` [`UrdfSpec`]: defines the
/// [`FmuRobot`](crate::fmu::FmuRobot) `$robot` (its kinematics the URDF's chain, fixed at build
/// time; l = 3, the tip's position) and `FmuModel`, the model the exported FMI functions serve.
#[macro_export]
macro_rules! urdf_controller {
    ($robot:ident, $spec:path) => {
        #[derive(Clone, Copy, Debug)]
        pub struct $robot;

        impl $crate::fmu::FmuRobot for $robot {
            type Robot = $crate::urdf::SerialChain;
            const LAYOUT: $crate::variables::Layout = $crate::variables::Layout::new($spec.chain.joints, 3, 0);
            fn info() -> &'static $crate::fmu::ModelInfo {
                static INFO: $crate::fmu::ModelInfo = $crate::fmu::controller_info($spec.chain.identifier, $spec.chain.summary);
                &INFO
            }
            fn declarations() -> ::std::vec::Vec<$crate::fmu::Declaration> {
                $crate::variables::declarations(&Self::LAYOUT, &$spec.defaults, None)
            }
            fn table_cell() -> &'static $crate::fmu::TableCell {
                static TABLE: $crate::fmu::TableCell = $crate::fmu::TableCell::new();
                &TABLE
            }
            fn robot(_: &$crate::fmu::Values) -> Result<$crate::urdf::SerialChain, $crate::controller::ConfigError> {
                $spec.chain()
            }
        }

        /// The model the exported FMI functions serve.
        pub type FmuModel = $crate::fmu::Mfosc<$robot>;
    };
}

fn columns() -> [Vector3<f64>; MAX_JOINTS] {
    [Vector3::zeros(); MAX_JOINTS]
}

/// The first `n` of the chain's 3-vector columns into the 3 x n matrix `m`.
fn write_columns(c: &[Vector3<f64>], n: usize, mut m: MatMut<'_, f64>) {
    for (k, col) in c.iter().enumerate().take(n) {
        for r in 0..3 {
            m[(r, k)] = col[r];
        }
    }
}

impl Kinematics for SerialChain {
    fn joints(&self) -> usize {
        self.joints.len()
    }
    fn dof(&self) -> usize {
        3
    }
    fn forward(&self, q: &[f64], x: &mut [f64]) {
        x.copy_from_slice(self.tip_position(q).as_slice());
    }
    fn jacobian(&self, q: &[f64], j: MatMut<'_, f64>) {
        let mut c = columns();
        self.position_jacobian(q, &mut c);
        write_columns(&c, self.joints.len(), j);
    }
    fn jacobian_dot(&self, q: &[f64], qdot: &[f64], jd: MatMut<'_, f64>) {
        let mut c = columns();
        self.position_jacobian_dot(q, qdot, &mut c);
        write_columns(&c, self.joints.len(), jd);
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
    fn bad_urdfs_are_refused_with_a_reason() {
        assert!(matches!(SerialChain::from_urdf("<robot", None, "t"), Err(UrdfError::Parse(_))));
        assert_eq!(SerialChain::from_urdf(PLANAR_3R, None, "nowhere"), Err(UrdfError::NoLink("nowhere".into())));
        assert!(matches!(SerialChain::from_urdf(PLANAR_3R, Some("l2"), "l1"), Err(UrdfError::NotBelow { .. })));
        assert!(matches!(SerialChain::from_urdf(PLANAR_3R, Some("l1"), "tool"), Err(UrdfError::Size { joints: 2, .. })));
        // a loop above the tip: l1's parent made l3
        let looped = PLANAR_3R.replace(r#"<parent link="base"/><child link="l1"/>"#, r#"<parent link="l3"/><child link="l1"/>"#);
        assert!(matches!(SerialChain::from_urdf(&looped, None, "tool"), Err(UrdfError::Parse(_))));
        let nan = PLANAR_3R.replace(r#"<origin xyz="0.8 0 0"/>"#, r#"<origin xyz="nan 0 0"/>"#);
        assert!(matches!(SerialChain::from_urdf(&nan, None, "tool"), Err(UrdfError::Parse(_))));
        let negative =
            PLANAR_3R.replace(r#"<link name="l2"/>"#, r#"<link name="l2"><inertial><mass value="-1"/></inertial></link>"#);
        assert!(matches!(SerialChain::from_urdf(&negative, None, "tool"), Err(UrdfError::Parse(_))));
        let floating = PLANAR_3R.replace(r#"type="continuous""#, r#"type="floating""#);
        assert!(matches!(SerialChain::from_urdf(&floating, None, "tool"), Err(UrdfError::Unsupported { .. })));
    }
}
