//! The variables of a URDF arm's plant FMU: the one source of truth of its interface, laid
//! out for the arm's n joints.

use crate::model::ArmSpec;
use mfosc_fmi2::variables::{Block, Causality as C, Declaration, Type, Variability as V};
use std::borrow::Cow;

/// Where each variable sits: value references dense from 0, arrays sized by the arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub joints: usize,
    pub tau: Block,
    pub y: Block,
    pub x_ee: Block,
    pub tau_g: Block,
    pub f: Block,
    pub energy: Block,
    pub payload_mass: Block,
    pub gravity: Block,
    pub viscous_friction: Block,
    pub coulomb_friction: Block,
    pub coulomb_velocity: Block,
    pub q_start: Block,
    pub qdot_start: Block,
    pub max_substep: Block,
    pub noise_std_q: Block,
    pub noise_std_qdot: Block,
    pub noise_std_qddot: Block,
    pub noise_seed: Block,
    pub encoder_resolution: Block,
    pub load_time: Block,
    pub load_mass: Block,
}

impl Layout {
    /// The layout of an arm of `joints` joints.
    pub const fn new(joints: usize) -> Layout {
        let mut vr = 0;
        Layout {
            joints,
            tau: Block::next(&mut vr, joints),
            y: Block::next(&mut vr, 3 * joints),
            x_ee: Block::next(&mut vr, 6),
            tau_g: Block::next(&mut vr, joints),
            f: Block::next(&mut vr, 3),
            energy: Block::next(&mut vr, 1),
            payload_mass: Block::next(&mut vr, 1),
            gravity: Block::next(&mut vr, 1),
            viscous_friction: Block::next(&mut vr, joints),
            coulomb_friction: Block::next(&mut vr, joints),
            coulomb_velocity: Block::next(&mut vr, 1),
            q_start: Block::next(&mut vr, joints),
            qdot_start: Block::next(&mut vr, joints),
            max_substep: Block::next(&mut vr, 1),
            noise_std_q: Block::next(&mut vr, 1),
            noise_std_qdot: Block::next(&mut vr, 1),
            noise_std_qddot: Block::next(&mut vr, 1),
            noise_seed: Block::next(&mut vr, 1),
            encoder_resolution: Block::next(&mut vr, 1),
            load_time: Block::next(&mut vr, 1),
            load_mass: Block::next(&mut vr, 1),
        }
    }
}

/// A Real type with an optional start vector, lower bound and unit ("": none).
pub const fn real(start: Option<&'static [f64]>, min: Option<f64>, unit: &'static str) -> Type {
    Type::Real {
        start: match start {
            Some(s) => Some(Cow::Borrowed(s)),
            None => None,
        },
        min,
        max: None,
        unit: if unit.is_empty() { None } else { Some(unit) },
    }
}

/// A continuous Real output of a plant.
pub const fn out(name: &'static str, block: Block, unit: &'static str, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: real(None, None, unit),
        causality: C::Output,
        variability: V::Continuous,
        description: Cow::Borrowed(description),
    }
}

/// A fixed Real parameter of a plant; `min` inclusive.
pub const fn par(
    name: &'static str,
    block: Block,
    start: &'static [f64],
    min: Option<f64>,
    unit: &'static str,
    description: &'static str,
) -> Declaration {
    Declaration {
        name,
        block,
        ty: real(Some(start), min, unit),
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed(description),
    }
}

/// The declarations of the plant FMU of `spec` laid out by `l`.
pub fn declarations(l: &Layout, spec: &ArmSpec) -> Vec<Declaration> {
    let joints = |text: &str| Cow::Owned(format!("{text}; joints: {}", spec.joint_names.join(", ")));
    let named = |d: Declaration| Declaration { description: joints(&d.description), ..d };
    vec![
        Declaration {
            name: "tau",
            block: l.tau,
            ty: real(Some(&[0.0]), None, "N.m"),
            causality: C::Input,
            variability: V::Continuous,
            description: joints("Actuator torque (force for a prismatic joint), held over each communication step"),
        },
        named(out(
            "y",
            l.y,
            "",
            "Measurement [q; qdot; qddot] at the end of the last step; qddot under the torque held during it (rad, rad/s, rad/s2)",
        )),
        Declaration {
            description: Cow::Owned(format!(
                "Pose [p; theta] of the tip link {} in the frame of {}: its position (m), and its orientation as a rotation vector (axis times angle, rad)",
                spec.chain.tip,
                spec.chain.base_name()
            )),
            ..out("x_ee", l.x_ee, "", "")
        },
        named(out(
            "tau_g",
            l.tau_g,
            "N.m",
            "Joint-torque sensor: actuator torque plus gravity and friction torque acting on the joint (= M qddot + C qdot)",
        )),
        out("f", l.f, "N", "Contact force on the tip: 0 (this plant models no environment)"),
        out("energy", l.energy, "J", "Kinetic plus potential energy (gravity)"),
        par("payload_mass", l.payload_mass, &[0.0], Some(0.0), "kg", "Point mass at the tip link's origin"),
        par("gravity", l.gravity, &[0.0], Some(0.0), "m/s2", "Gravity along -z of the base frame (0: off, as in the thesis)"),
        par("viscous_friction", l.viscous_friction, &[0.0], Some(0.0), "N.m.s/rad", "Viscous joint friction"),
        par(
            "coulomb_friction",
            l.coulomb_friction,
            &[0.0],
            Some(0.0),
            "N.m",
            "Coulomb joint friction, smoothed by tanh(qdot / coulomb_velocity)",
        ),
        par("coulomb_velocity", l.coulomb_velocity, &[0.01], Some(0.0), "rad/s", "Smoothing velocity of the Coulomb friction"),
        named(par("q_start", l.q_start, spec.q_start, None, "rad", "Initial joint positions")),
        par("qdot_start", l.qdot_start, &[0.0], None, "rad/s", "Initial joint velocities"),
        par("max_substep", l.max_substep, &[1e-3], Some(0.0), "s", "Largest RK4 substep inside a communication step"),
        par("noise_std_q", l.noise_std_q, &[0.0], Some(0.0), "rad", "Standard deviation of the Gaussian noise on the measured q"),
        par("noise_std_qdot", l.noise_std_qdot, &[0.0], Some(0.0), "rad/s", "Standard deviation of the noise on the measured qdot"),
        par("noise_std_qddot", l.noise_std_qddot, &[0.0], Some(0.0), "rad/s2", "Standard deviation of the noise on the measured qddot"),
        Declaration {
            name: "noise_seed",
            block: l.noise_seed,
            ty: Type::Integer { start: Some(Cow::Borrowed(&[1])), min: Some(0), max: None },
            causality: C::Parameter,
            variability: V::Fixed,
            description: Cow::Borrowed("Seed of the measurement noise"),
        },
        par("encoder_resolution", l.encoder_resolution, &[0.0], Some(0.0), "rad", "The measured q is rounded to a multiple of this, after its noise (an encoder; 0: not rounded)"),
        par("load_time", l.load_time, &[1e9], None, "s", "From this time on, load_mass more sits at the tip (an unannounced payload)"),
        par("load_mass", l.load_mass, &[0.0], Some(0.0), "kg", "The point mass added at the tip at load_time"),
    ]
}
