//! Serial arms from their URDF as [`Kinematics`]: the chain of the `urdf-chain` crate (parsed
//! by `urdf-rs`, fixed joints folded, limits read), the tip's position (l = 3, [`SerialChain`])
//! or its pose (l = 6, [`PoseChain`]) as the operational space. Checked against Pinocchio on
//! the UR5 and Panda of `example-robot-data` (tests/test_urdf.py, through
//! `examples/urdf_kinematics.rs`).
//!
//! A controller FMU for such an arm ([`UrdfSpec`], [`urdf_controller!`](crate::urdf_controller))
//! has the URDF compiled in: `fmu-build --urdf` writes a small crate that instantiates the macro
//! (docs/robots.md).

use crate::controller::ConfigError;
use crate::kinematics::{Kinematics, MAX_JOINTS};
use crate::variables::RobotDefaults;
use faer::MatMut;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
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
/// The error weight W1 on the position rows of a URDF arm's controller, [gain, zero (rad/s),
/// pole (rad/s)]: ten times the library's gain. On the UR5 it tracks the circle to a fortieth
/// of the error, through a 2 kg payload the library's gain loses (docs/robots.md).
pub const URDF_W1_POSITION: [f64; 3] = [
    10.0 * crate::weights::DEFAULT_W1_POSITION[0],
    crate::weights::DEFAULT_W1_POSITION[1],
    crate::weights::DEFAULT_W1_POSITION[2],
];
/// Whether a URDF arm's controller refreshes its predictor in control: no. On the UR5 the data
/// of calm tracking lose rank and the refreshed predictor tracks worse than the one identified
/// from the excitation's PRBS data, and loses a payload (docs/robots.md).
pub const URDF_REFRESH_IN_CONTROL: bool = false;
/// `tau_max` of a joint whose URDF gives no effort limit (the 2R's).
pub const URDF_TAU_MAX: f64 = 200.0;

/// A URDF arm's controller defaults before those computed from its inertials ([`arm_defaults`],
/// which fmu-build writes in with the joint names): one excitation amplitude, `tau_max` and hold
/// scale for every joint, to be set at run time (the benchmark and the tests do).
pub const URDF_DEFAULTS: RobotDefaults = RobotDefaults {
    joint_names: &[],
    excitation_amplitude: &[1.0],
    tau_max: &[URDF_TAU_MAX],
    hold_gain_scale: &[1.0],
    hold_gains: &URDF_HOLD_GAINS,
    settle_gains: &URDF_SETTLE_GAINS,
    window: &[URDF_WINDOW],
    posture_gains: &URDF_POSTURE,
    w1_position: &URDF_W1_POSITION,
    refresh_in_control: &[URDF_REFRESH_IN_CONTROL],
};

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
/// time) and `FmuModel`, the model the exported FMI functions serve. The operational space is
/// the tip's position (l = 3), or with `pose` its pose (l = 6, [`PoseChain`]).
#[macro_export]
macro_rules! urdf_controller {
    ($robot:ident, $spec:path) => {
        $crate::urdf_controller!(@chain $robot, $spec, $crate::urdf::SerialChain, 3, ::std::convert::identity);
    };
    ($robot:ident, $spec:path, pose) => {
        $crate::urdf_controller!(@chain $robot, $spec, $crate::urdf::PoseChain, 6, $crate::urdf::PoseChain);
    };
    (@chain $robot:ident, $spec:path, $kinematics:ty, $dof:expr, $wrap:expr) => {
        #[derive(Clone, Copy, Debug)]
        pub struct $robot;

        impl $crate::fmu::FmuRobot for $robot {
            type Robot = $kinematics;
            const LAYOUT: $crate::variables::Layout = $crate::variables::Layout::new($spec.chain.joints, $dof, 0);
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
            fn robot(_: &$crate::fmu::Values) -> Result<$kinematics, $crate::controller::ConfigError> {
                $spec.chain().map($wrap)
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

/// A serial arm whose operational space is the tip's pose (l = 6): x = [p; theta], p the tip's
/// position and theta the rotation vector (axis times angle, |theta| <= pi) of its orientation,
/// both in the base frame; J = [J_p; J_w] the geometric Jacobian, so that J qdot = [v; w] with w
/// the angular velocity in the base frame (not d theta / dt), and Jdot qdot + J qddot = [a; alpha].
/// The orientation's error is a rotation, not a difference of rotation vectors
/// ([`Kinematics::rotation_rows`], [`align_orientation`](crate::kinematics::align_orientation)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseChain(pub SerialChain);

impl Kinematics for PoseChain {
    fn joints(&self) -> usize {
        self.0.joints.len()
    }
    fn dof(&self) -> usize {
        6
    }
    fn forward(&self, q: &[f64], x: &mut [f64]) {
        let pose = self.0.tip_pose(q);
        x[..3].copy_from_slice(pose.translation.vector.as_slice());
        x[3..].copy_from_slice(pose.rotation.scaled_axis().as_slice());
    }
    fn jacobian(&self, q: &[f64], mut j: MatMut<'_, f64>) {
        let n = self.0.joints.len();
        let mut c = columns();
        self.0.position_jacobian(q, &mut c);
        write_columns(&c, n, j.as_mut().subrows_mut(0, 3));
        self.0.angular_jacobian(q, &mut c);
        write_columns(&c, n, j.subrows_mut(3, 3));
    }
    fn jacobian_dot(&self, q: &[f64], qdot: &[f64], mut jd: MatMut<'_, f64>) {
        let n = self.0.joints.len();
        let mut c = columns();
        self.0.position_jacobian_dot(q, qdot, &mut c);
        write_columns(&c, n, jd.as_mut().subrows_mut(0, 3));
        self.0.angular_jacobian_dot(q, qdot, &mut c);
        write_columns(&c, n, jd.subrows_mut(3, 3));
    }
    fn rotation_rows(&self) -> Option<usize> {
        Some(3)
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
    fn a_pose_task_measures_the_orientation_error_as_a_rotation() {
        use crate::synthesis::problem::{GammaRule, PostureGains, ProblemSetup, ProblemWorkspace, ReferencePreview, Synthesis};
        use crate::weights::WeightDesign;
        use nalgebra::{UnitQuaternion, Vector3};
        // The UR5's pose at q, and a reference turned about the same axis to an angle of pi +
        // 0.02: one rotation vector of the reference is theta_r, the other theta_r (1 - 2 pi /
        // |theta_r|), almost 2 pi away. The law's error input must be the same for both, and
        // the orientation rows of the aligned reference minus x the turn between the two.
        let arm =
            PoseChain(SerialChain::from_urdf(include_str!("../tests/data/ur5_robot.urdf"), Some("base_link"), "tool0").unwrap());
        let q = [0.3, -1.2, 1.5, -1.9, -1.57, 0.4];
        let mut x = [0.0; 6];
        arm.forward(&q, &mut x);
        let theta = Vector3::new(x[3], x[4], x[5]);
        let turn = UnitQuaternion::from_scaled_axis(theta.normalize() * (std::f64::consts::PI - theta.norm() + 0.02));
        let theta_r = (turn * UnitQuaternion::from_scaled_axis(theta)).scaled_axis();
        let theta_r2 = theta_r * (1.0 - 2.0 * std::f64::consts::PI / theta_r.norm());
        assert!((theta_r - theta_r2).norm() > 6.0, "the two rotation vectors lie far apart");
        let setup = ProblemSetup {
            synthesis: Synthesis::Hinf,
            n1_form: crate::kinematics::N1Form::Affine,
            preview: ReferencePreview::Hold,
            gamma_rule: GammaRule::Saddle,
            gamma_factor: 1.1,
            lambda: 5.0,
            damping: None,
            d_max: 10.0,
            sample_time: 0.01,
            horizon: 2,
            posture: PostureGains::default(),
            bounds: Default::default(),
        };
        let weights = WeightDesign::default().build(6, 0.01, 2).unwrap();
        let mut ws = ProblemWorkspace::new(&arm, &weights, None, setup);
        let y: Vec<f64> = q.iter().copied().chain([0.0; 12]).collect();
        ws.update_maps(&arm, &y).unwrap();
        let error = |ws: &mut ProblemWorkspace, theta_r: Vector3<f64>| {
            let mut r = [0.0; 18];
            r[..3].copy_from_slice(&[x[0] + 0.01, x[1], x[2]]);
            r[3..6].copy_from_slice(theta_r.as_slice());
            let mut e = [0.0; 18];
            ws.error_input(&r, &mut e);
            e
        };
        let (e1, e2) = (error(&mut ws, theta_r), error(&mut ws, theta_r2));
        let diff = e1.iter().zip(&e2).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(diff < 1e-12 * e1.iter().map(|v| v.abs()).fold(0.0, f64::max), "{diff:e}");
        let mut aligned = [0.0; 18];
        aligned[3..6].copy_from_slice(theta_r2.as_slice());
        crate::kinematics::align_orientation(3, &x, &x, &mut aligned);
        let e = Vector3::new(aligned[3] - x[3], aligned[4] - x[4], aligned[5] - x[5]);
        assert!((e - turn.scaled_axis()).norm() < 1e-12, "{e:?} against {:?}", turn.scaled_axis());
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
