//! The variables of `Planar2RArm`: the one source of truth from which the model description,
//! the value store and the argument checks are derived.

use mfosc_fmi2::variables::{Block, Causality as C, Declaration, Type, Variability as V};
use std::borrow::Cow;
use urdf_arm::{out, par, real};

pub const TAU: Block = Block::array(0, 2);
pub const Y: Block = Block::array(2, 6);
pub const X_EE: Block = Block::array(8, 2);
pub const TAU_G: Block = Block::array(10, 2);
pub const F: Block = Block::array(12, 2);
pub const ENERGY: Block = Block::scalar(14);
pub const LINK_LENGTH: Block = Block::array(15, 2);
pub const LINK_MASS: Block = Block::array(17, 2);
pub const COM_DISTANCE: Block = Block::array(19, 2);
pub const LINK_INERTIA: Block = Block::array(21, 2);
pub const PAYLOAD_MASS: Block = Block::scalar(23);
pub const GRAVITY: Block = Block::scalar(24);
pub const VISCOUS_FRICTION: Block = Block::array(25, 2);
pub const COULOMB_FRICTION: Block = Block::array(27, 2);
pub const COULOMB_VELOCITY: Block = Block::scalar(29);
pub const Q_START: Block = Block::array(30, 2);
pub const QDOT_START: Block = Block::array(32, 2);
pub const MAX_SUBSTEP: Block = Block::scalar(34);
pub const NOISE_STD_Q: Block = Block::scalar(35);
pub const NOISE_STD_QDOT: Block = Block::scalar(36);
pub const NOISE_STD_QDDOT: Block = Block::scalar(37);
pub const NOISE_SEED: Block = Block::scalar(38);
pub const WALL_ENABLED: Block = Block::scalar(39);
pub const WALL_NORMAL: Block = Block::array(40, 2);
pub const WALL_OFFSET: Block = Block::scalar(42);
pub const WALL_STIFFNESS: Block = Block::scalar(43);
pub const WALL_DAMPING: Block = Block::scalar(44);
pub const LOAD_TIME: Block = Block::scalar(45);
pub const LOAD_FACTOR: Block = Block::scalar(46);
pub const WALL_TIME: Block = Block::scalar(47);
pub const ENCODER_RESOLUTION: Block = Block::scalar(48);

pub const DECLARATIONS: &[Declaration] = &[
    Declaration {
        name: "tau",
        block: TAU,
        ty: real(Some(&[0.0]), None, "N.m"),
        causality: C::Input,
        variability: V::Continuous,
        description: Cow::Borrowed("Actuator torque, held over each communication step"),
    },
    out(
        "y",
        Y,
        "",
        "Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)",
    ),
    out("x_ee", X_EE, "m", "End-effector position in the base frame"),
    out(
        "tau_g",
        TAU_G,
        "N.m",
        "Joint-torque sensor: actuator torque plus gravity, friction and contact torque acting on the joint (= M qddot + C qdot)",
    ),
    out("f", F, "N", "Contact force exerted by the wall on the end-effector"),
    out("energy", ENERGY, "J", "Kinetic plus potential energy (gravity, and the wall spring while in contact)"),
    par("link_length", LINK_LENGTH, &[1.0], Some(0.0), "m", "Link lengths"),
    par("link_mass", LINK_MASS, &[1.0], Some(0.0), "kg", "Link masses"),
    par("com_distance", COM_DISTANCE, &[0.5], None, "m", "Distance from each joint to its link's centre of mass"),
    par("link_inertia", LINK_INERTIA, &[1.0 / 12.0], Some(0.0), "kg.m2", "Link inertia about its centre of mass"),
    par("payload_mass", PAYLOAD_MASS, &[0.0], Some(0.0), "kg", "Point mass at the end-effector"),
    par("gravity", GRAVITY, &[0.0], Some(0.0), "m/s2", "Gravity along -y of the base frame (0: off, as in the thesis)"),
    par("viscous_friction", VISCOUS_FRICTION, &[0.0], Some(0.0), "N.m.s/rad", "Viscous joint friction"),
    par(
        "coulomb_friction",
        COULOMB_FRICTION,
        &[0.0],
        Some(0.0),
        "N.m",
        "Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)",
    ),
    par("coulomb_velocity", COULOMB_VELOCITY, &[0.01], Some(0.0), "rad/s", "Smoothing velocity of the Coulomb friction"),
    par("q_start", Q_START, &[0.7, 1.5], None, "rad", "Initial joint angles"),
    par("qdot_start", QDOT_START, &[0.0], None, "rad/s", "Initial joint velocities"),
    par("max_substep", MAX_SUBSTEP, &[1e-4], Some(0.0), "s", "Largest RK4 substep inside a communication step"),
    par("noise_std_q", NOISE_STD_Q, &[0.0], Some(0.0), "rad", "Standard deviation of the Gaussian noise on the measured q"),
    par("noise_std_qdot", NOISE_STD_QDOT, &[0.0], Some(0.0), "rad/s", "Standard deviation of the noise on the measured qdot"),
    par("noise_std_qddot", NOISE_STD_QDDOT, &[0.0], Some(0.0), "rad/s2", "Standard deviation of the noise on the measured qddot"),
    par(
        "encoder_resolution",
        ENCODER_RESOLUTION,
        &[0.0],
        Some(0.0),
        "rad",
        "The measured q is rounded to a multiple of this, after its noise (an encoder; 0: not rounded)",
    ),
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
        description: Cow::Borrowed("Contact wall on/off"),
    },
    par("wall_normal", WALL_NORMAL, &[1.0, 0.0], None, "", "Wall normal, pointing out of the free half-space (normalized)"),
    par("wall_offset", WALL_OFFSET, &[1.0], None, "m", "Wall plane: normal . x = offset"),
    par("wall_stiffness", WALL_STIFFNESS, &[1e4], Some(0.0), "N/m", "Wall stiffness"),
    par("wall_damping", WALL_DAMPING, &[50.0], Some(0.0), "N.s/m", "Wall damping"),
    par(
        "load_time",
        LOAD_TIME,
        &[0.0],
        Some(0.0),
        "s",
        "Time from which link 2 is heavier by load_factor (a load change during the run)",
    ),
    par(
        "load_factor",
        LOAD_FACTOR,
        &[1.0],
        Some(0.0),
        "",
        "From load_time on, link 2's mass and inertia are multiplied by this (1: no change; > 0); its centre of mass stays",
    ),
    par(
        "wall_time",
        WALL_TIME,
        &[0.0],
        Some(0.0),
        "s",
        "Time from which the wall (wall_enabled) is there: a first contact during the run, after an excitation in free space",
    ),
];
