//! The variables of `Planar3RPR`: the one source of truth from which the model description,
//! the value store and the argument checks are derived. Value references are dense from 0 in
//! the order below: the input, the outputs, then the parameters.
//!
//! Orderings: legs k = 1, 2, 3 in every array of three; `x_ee`, `xdot_ee` and `x_start` are
//! the platform pose `(p_x, p_y, phi)` and its rate; `q_p` and `tau_p` are
//! `(theta_1, psi_1, theta_2, psi_2, theta_3, psi_3)`.

use mfosc_fmi2::variables::{Block, Causality as C, Declaration, Type, Variability as V};
use std::borrow::Cow;
use urdf_arm::{out, par, real};

pub const TAU: Block = Block::array(0, 3);
pub const Y: Block = Block::array(3, 9);
pub const X_EE: Block = Block::array(12, 3);
pub const XDOT_EE: Block = Block::array(15, 3);
pub const TAU_G: Block = Block::array(18, 3);
pub const F: Block = Block::array(21, 3);
pub const TAU_P: Block = Block::array(24, 6);
pub const Q_P: Block = Block::array(30, 6);
pub const ENERGY: Block = Block::scalar(36);
pub const BASE_X: Block = Block::array(37, 3);
pub const BASE_Y: Block = Block::array(40, 3);
pub const PLATFORM_RADIUS: Block = Block::scalar(43);
pub const PLATFORM_ANGLES: Block = Block::array(44, 3);
pub const CYLINDER_OFFSET: Block = Block::scalar(47);
pub const ROD_OFFSET: Block = Block::scalar(48);
pub const CYLINDER_MASS: Block = Block::scalar(49);
pub const CYLINDER_COM: Block = Block::scalar(50);
pub const CYLINDER_INERTIA: Block = Block::scalar(51);
pub const ROD_MASS: Block = Block::scalar(52);
pub const ROD_COM: Block = Block::scalar(53);
pub const ROD_INERTIA: Block = Block::scalar(54);
pub const PLATFORM_MASS: Block = Block::scalar(55);
pub const PLATFORM_INERTIA: Block = Block::scalar(56);
pub const PAYLOAD_MASS: Block = Block::scalar(57);
pub const LOAD_TIME: Block = Block::scalar(58);
pub const LOAD_FACTOR: Block = Block::scalar(59);
pub const GRAVITY: Block = Block::array(60, 2);
pub const ACTIVE_DAMPING: Block = Block::scalar(62);
pub const PASSIVE_DAMPING: Block = Block::scalar(63);
pub const PASSIVE_FRICTION: Block = Block::scalar(64);
pub const COULOMB_VELOCITY: Block = Block::scalar(65);
pub const PASSIVE_STIFFNESS: Block = Block::scalar(66);
pub const X_START: Block = Block::array(67, 3);
pub const XDOT_START: Block = Block::array(70, 3);
pub const MAX_SUBSTEP: Block = Block::scalar(73);
pub const NOISE_STD_Q: Block = Block::scalar(74);
pub const NOISE_STD_QDOT: Block = Block::scalar(75);
pub const NOISE_STD_QDDOT: Block = Block::scalar(76);
pub const NOISE_SEED: Block = Block::scalar(77);
pub const WALL_ENABLED: Block = Block::scalar(78);
pub const WALL_NORMAL: Block = Block::array(79, 2);
pub const WALL_OFFSET: Block = Block::scalar(81);
pub const WALL_STIFFNESS: Block = Block::scalar(82);
pub const WALL_DAMPING: Block = Block::scalar(83);

/// sqrt(3): the default base is an equilateral triangle of side 2 m.
const SQRT_3: f64 = 1.732_050_807_568_877_2;

pub const DECLARATIONS: &[Declaration] = &[
    Declaration {
        name: "tau",
        block: TAU,
        ty: real(Some(&[0.0]), None, "N"),
        causality: C::Input,
        variability: V::Continuous,
        description: Cow::Borrowed("Actuator forces along the prismatic joints (positive lengthens the leg), held over each communication step"),
    },
    out(
        "y",
        Y,
        "",
        "Measurement [q_a; qdot_a; qddot_a] of the prismatic joints at the end of the last step; qddot_a under the forces held during it (m, m/s, m/s2)",
    ),
    out("x_ee", X_EE, "", "Platform pose (p_x, p_y, phi) in the base frame: its centroid E (m) and orientation (rad)"),
    out("xdot_ee", XDOT_EE, "", "Platform velocity (m/s, m/s, rad/s)"),
    out(
        "tau_g",
        TAU_G,
        "N",
        "Active-joint force sensor: the net generalized force on the prismatic joints, tau_c = J_a^-T (M Xddot + h) (thesis (5.36))",
    ),
    out("f", F, "", "Contact wrench of the wall on the platform at E: (f_x, f_y) (N) and the moment about E, 0 (N.m)"),
    out(
        "tau_p",
        TAU_P,
        "N.m",
        "Passive-joint torque sensors (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3): damping, friction and spring torques, positive along q_p",
    ),
    out("q_p", Q_P, "rad", "Passive joint angles (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3); psi in (-pi, pi]"),
    out("energy", ENERGY, "J", "Kinetic plus potential energy (gravity, passive-joint springs, and the wall spring while in contact)"),
    par("base_x", BASE_X, &[0.0, 2.0, 1.0], None, "m", "x of the base revolutes B_k"),
    par("base_y", BASE_Y, &[0.0, 0.0, SQRT_3], None, "m", "y of the base revolutes B_k"),
    par("platform_radius", PLATFORM_RADIUS, &[0.4], Some(0.0), "m", "Distance from E to each platform revolute P_k (> 0)"),
    par(
        "platform_angles",
        PLATFORM_ANGLES,
        &[4.188_790_204_786_390_5, 0.0, 2.094_395_102_393_195_3],
        None,
        "rad",
        "Directions delta_k of the platform revolutes from E in the platform frame: P_k = E + R(phi) platform_radius (cos delta_k, sin delta_k)",
    ),
    par("cylinder_offset", CYLINDER_OFFSET, &[0.3], None, "m", "Leg length at q_a = 0 from B_k to the slider (rho = cylinder_offset + q_a + rod_offset)"),
    par("rod_offset", ROD_OFFSET, &[0.2], None, "m", "Leg length at q_a = 0 from the slider to P_k"),
    par("cylinder_mass", CYLINDER_MASS, &[2.0], Some(0.0), "kg", "Mass of each cylinder (turns with the base revolute)"),
    par("cylinder_com", CYLINDER_COM, &[0.15], None, "m", "Distance from B_k to the cylinder's centre of mass along the leg"),
    par("cylinder_inertia", CYLINDER_INERTIA, &[0.02], Some(0.0), "kg.m2", "Cylinder inertia about its centre of mass"),
    par("rod_mass", ROD_MASS, &[1.0], Some(0.0), "kg", "Mass of each rod (turns with the leg, slides with the prismatic joint)"),
    par("rod_com", ROD_COM, &[0.15], None, "m", "Distance of the rod's centre of mass behind P_k along the leg"),
    par("rod_inertia", ROD_INERTIA, &[0.01], Some(0.0), "kg.m2", "Rod inertia about its centre of mass"),
    par("platform_mass", PLATFORM_MASS, &[3.0], Some(0.0), "kg", "Platform mass, centre of mass at E (> 0)"),
    par("platform_inertia", PLATFORM_INERTIA, &[0.08], Some(0.0), "kg.m2", "Platform inertia about E (> 0)"),
    par("payload_mass", PAYLOAD_MASS, &[0.0], Some(0.0), "kg", "Point mass at E"),
    par(
        "load_time",
        LOAD_TIME,
        &[0.0],
        Some(0.0),
        "s",
        "Time from which the platform, payload included, is heavier by load_factor (a load change during the run)",
    ),
    par(
        "load_factor",
        LOAD_FACTOR,
        &[1.0],
        Some(0.0),
        "",
        "From load_time on, the platform's mass and inertia, payload included, are multiplied by this (1: no change; > 0)",
    ),
    par("gravity", GRAVITY, &[0.0, 0.0], None, "m/s2", "Gravity in the plane of the base frame ((0, 0): a horizontal machine)"),
    par("active_damping", ACTIVE_DAMPING, &[0.0], Some(0.0), "N.s/m", "Viscous friction of the prismatic joints: force -active_damping qdot_a"),
    par("passive_damping", PASSIVE_DAMPING, &[0.0], Some(0.0), "N.m.s/rad", "Viscous friction of the passive revolutes"),
    par(
        "passive_friction",
        PASSIVE_FRICTION,
        &[0.0],
        Some(0.0),
        "N.m",
        "Coulomb friction of the passive revolutes, smoothed by tanh(qdot_p / coulomb_velocity)",
    ),
    par("coulomb_velocity", COULOMB_VELOCITY, &[0.01], Some(0.0), "rad/s", "Smoothing velocity of the Coulomb friction (> 0)"),
    par(
        "passive_stiffness",
        PASSIVE_STIFFNESS,
        &[0.0],
        Some(0.0),
        "",
        "Torsion spring of each passive revolute (N.m/rad), at rest at the start pose",
    ),
    par("x_start", X_START, &[1.0, 0.577_350_269_189_625_8, 0.0], None, "", "Initial platform pose (m, m, rad); default the home pose, the centre of the base"),
    par("xdot_start", XDOT_START, &[0.0], None, "", "Initial platform velocity (m/s, m/s, rad/s)"),
    par("max_substep", MAX_SUBSTEP, &[1e-4], Some(0.0), "s", "Largest RK4 substep inside a communication step"),
    par("noise_std_q", NOISE_STD_Q, &[0.0], Some(0.0), "m", "Standard deviation of the Gaussian noise on the measured q_a"),
    par("noise_std_qdot", NOISE_STD_QDOT, &[0.0], Some(0.0), "m/s", "Standard deviation of the noise on the measured qdot_a"),
    par("noise_std_qddot", NOISE_STD_QDDOT, &[0.0], Some(0.0), "m/s2", "Standard deviation of the noise on the measured qddot_a"),
    Declaration {
        name: "noise_seed",
        block: NOISE_SEED,
        ty: Type::Integer { start: Some(Cow::Borrowed(&[1])), min: Some(0), max: None },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Seed of the measurement noise"),
    },
    Declaration {
        name: "wall_enabled",
        block: WALL_ENABLED,
        ty: Type::Boolean { start: Some(Cow::Borrowed(&[false])) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Contact wall on/off (it touches the point E)"),
    },
    par("wall_normal", WALL_NORMAL, &[1.0, 0.0], None, "", "Wall normal, pointing out of the free half-space (normalized)"),
    par("wall_offset", WALL_OFFSET, &[1.0], None, "m", "Wall plane: normal . E = offset"),
    par("wall_stiffness", WALL_STIFFNESS, &[1e4], Some(0.0), "N/m", "Wall stiffness"),
    par("wall_damping", WALL_DAMPING, &[50.0], Some(0.0), "N.s/m", "Wall damping"),
];
