//! Rigid-body dynamics of the 3-RPR planar parallel manipulator (thesis Section 5.2, Figure 5.2).
//!
//! Three legs k = 1, 2, 3 in the x-y plane of the base frame, angles about z. Leg k is a
//! passive revolute at the base point `B_k` (absolute leg angle `theta_k`), an actuated
//! prismatic joint along the leg (`q_a,k`) and a passive revolute at `P_k` on the platform
//! (`psi_k`, the platform link's angle relative to the leg). The leg is
//! `rho_k = cylinder_offset + q_a,k + rod_offset` long. The platform pose is
//! `X = (p_x, p_y, phi)`: `E = (p_x, p_y)` its centroid (the end-effector) and `phi` its
//! orientation; `P_k = E + R(phi) a_k`, `a_k = r (cos delta_k, sin delta_k)` with `r` the
//! platform radius. Each leg's forward kinematics is thesis (5.26),
//!
//! ```text
//! E = B_k + rho_k u(theta_k) + r u(theta_k + psi_k),   phi = theta_k + psi_k - alpha_k,
//! u(a) = (cos a, sin a),   alpha_k = delta_k + pi   (the direction from P_k to E),
//! ```
//!
//! and its inverse is closed-form ([`pose`]): `d_k = P_k - B_k`, `rho_k = |d_k|`,
//! `theta_k = atan2(d_k)`, `psi_k = wrap(phi + alpha_k - theta_k)` into (-pi, pi].
//! `q_p = (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3)`.
//!
//! **Minimal coordinates.** The state is `(X, Xdot)`; the legs follow from X, so the loop
//! closure holds exactly and nothing drifts. With `b_k = R(phi) a_k`, `u_k = d_k / rho_k`,
//! `n_k` = `u_k` turned by +pi/2 and `b_perp` = `b_k` turned by +pi/2, `d_k' = Edot + phidot b_perp`
//! gives the rows
//!
//! ```text
//! d rho_k / dX   = (u_k, u_k . b_perp)              (row k of J_a = d q_a / dX, 3x3)
//! d theta_k / dX = (n_k, n_k . b_perp) / rho_k,     d psi_k / dX = (0, 0, 1) - d theta_k / dX
//!                                                   (the rows of G_p = d q_p / dX, 6x3)
//! rho_k''   = J_rho Xddot   - phidot^2 u_k . b_k + rho_k thetadot_k^2
//! theta_k'' = J_theta Xddot - (phidot^2 n_k . b_k + 2 rhodot_k thetadot_k) / rho_k
//! ```
//!
//! **Bodies.** Per leg a cylinder turning with `theta_k` (mass `m_c`, centre of mass at
//! `B_k + c_c u_k`, inertia `I_c` about it) and a rod turning with `theta_k` and sliding with
//! `rho_k` (`m_r`, centre of mass at `B_k + (rho_k - c_r) u_k`, `I_r`); the platform (`m_P` plus
//! the payload, a point mass, at E; `I_P` about E). Each body b has the planar velocity
//! `v_b = (vx_com, vy_com, omega) = J_b(X) Xdot`; with `D_b = diag(m_b, m_b, I_b)`,
//!
//! ```text
//! M(X) Xddot + h(X, Xdot) = Q,   M = sum_b J_b^T D_b J_b,   h = sum_b J_b^T D_b Jdot_b Xdot
//! Q = J_a^T (tau - c_a qdot_a) + G_p^T tau_p + sum_b J_b,trans^T m_b g + (f_x, f_y, 0)
//! tau_p = -c_p qdot_p - F_p tanh(qdot_p / v_c) - k_p wrap(q_p - q_p(start pose))
//! ```
//!
//! (no gyroscopic term in the plane). `tau` are the actuator forces (positive lengthens the
//! leg), `c_a` the prismatic joints' viscous friction, `tau_p` the passive joints' torques
//! (damping, smoothed Coulomb friction, a torsion spring at rest at the start pose), g the
//! gravity in the plane, f the wall's force on E ([`Wall`]). Gravity enters as `-dV_g/dX`,
//! the springs as `-dV_s/dq_p` through `G_p^T`. M is positive definite at every pose (the
//! platform's `diag(m_P, m_P, I_P)` alone is), and it equals the legs' form
//! `sum_k (I_theta,k J_theta^T J_theta + m_r J_rho^T J_rho) + diag(m_P, m_P, I_P)`,
//! `I_theta,k = I_c + m_c c_c^2 + I_r + m_r (rho_k - c_r)^2` (checked in the tests).
//!
//! **Sensors.** `q_a = rho - (cylinder_offset + rod_offset)`, `qdot_a = J_a Xdot`,
//! `qddot_a = J_a Xddot + Jdot_a Xdot`. The active-joint force sensor `tau_g` is `tau_c` of
//! thesis (5.36), the net generalized force on the active coordinates: the closed chain's
//! rigid-body dynamics written in them (the serial plant's `M qddot + C qdot`),
//!
//! ```text
//! tau_g = tau_c = J_a^-T (M Xddot + h).
//! ```
//!
//! `tau_p` is what a torque sensor in each passive revolute reads, positive along q_p.
//!
//! **tau_c from virtual work, (5.36)-(5.37).** Written in the joints of all legs,
//! `q_c = (theta_1, q_a,1, psi_1; theta_2, ...; theta_3, ...)`, the three legs reach the same
//! platform: `J_1 qdot_1 = J_2 qdot_2 = J_3 qdot_3 = Xdot` with `J_k` the Jacobian of (5.26)
//! with respect to `(theta_k, q_a,k, psi_k)`, i.e. the velocity closure `B qdot_c = 0` with
//! `B = [[J_1, -J_2, 0], [J_1, 0, -J_3]]` (6x9, (5.29)). Splitting its columns into the
//! active `B_a` (6x3) and the passive `B_p` (6x6, in the order of q_p),
//! `B_a qdot_a + B_p qdot_p = 0`, so away from singularities
//! `dq_p/dq_a = -B_p^-1 B_a` (and `= G_p J_a^-1`, the same map through X). A virtual
//! displacement `delta q_a` of the active joints moves the passive ones by
//! `delta q_p = -B_p^-1 B_a delta q_a`, so the passive torques do the virtual work
//! `tau_p^T delta q_p = (-B_a^T B_p^-T tau_p)^T delta q_a`: on the active coordinates they are the
//! generalized force `-B_a^T B_p^-T tau_p`. For the bodies, d'Alembert's virtual work in X,
//! `(M Xddot + h - Q)^T delta X = 0` for every `delta X`, with `delta X = J_a^-1 delta q_a`
//! reads `J_a^-T (M Xddot + h) = J_a^-T Q`: the inertial force on the active coordinates is
//! the net force all the others apply to them, and `J_a^-T G_p^T = (dq_p/dq_a)^T`. With no
//! gravity, wall or active friction `Q = J_a^T tau + G_p^T tau_p`, so
//!
//! ```text
//! tau_c = tau + (dq_p/dq_a)^T tau_p = tau - B_a^T B_p^-T tau_p      (5.36)-(5.37);
//! ```
//!
//! in general `tau_c = tau - c_a qdot_a + (dq_p/dq_a)^T tau_p + J_a^-T (Q_g + f)`. The tests
//! check the identity along a trajectory with B built from the legs' Jacobians.
//!
//! **Singular poses.** A pose is refused ([`PoseError`]) where a leg has length 0 (its angle
//! is undefined) or where `|det J_a| < 1e-9`, J_a's rotation column divided by the platform
//! radius and each row scaled to unit length (a type II singularity: the leg lines are
//! concurrent or parallel and the actuators do not hold the platform; about 1.0 at the
//! default robot's home pose). M stays regular there; `tau_g` does not. A pose is checked
//! at every evaluation, so a run that meets one fails instead of producing NaN. A singularity
//! crossed between two evaluations (the determinant changing sign) is not detected.
//!
//! **Integration** is the serial plant's: fixed-step classical RK4 with the forces held over
//! the step (zero-order hold), on stack nalgebra types (no allocation), deterministic, local
//! error O(h^5). Measured relative energy drift (kinetic + gravity + passive springs) over
//! 20 s from the home pose moving at Xdot = (0.3 m/s, -0.2 m/s, 1 rad/s), no actuator force,
//! no damping, friction or wall (tests `energy_conserved_without_dissipation`, and the
//! ignored `energy_table` for the coarser substeps); the motion spans up to 16 cm and 0.16 rad:
//!
//! | max_substep | springs 5 N m/rad | gravity 9.81 + springs 200 N m/rad + payload 1 kg |
//! |---|---|---|
//! | 1e-3 s | 2.5e-11 | 1.1e-8 |
//! | 2e-4 s | 6.9e-14 | 3.6e-12 |
//! | 1e-4 s (default) | 7.7e-14 | 1.2e-13 |
//!
//! The springs' angle differences are wrapped into (-pi, pi] (a passive joint turned by more
//! than half a turn from its start would see its spring jump); the wall force is only
//! continuous, so accuracy drops to low order at each contact onset, as on the serial plant.

use nalgebra::{Cholesky, Matrix2x3, Matrix3, Matrix6x3, RowVector3, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use thiserror::Error;

/// Default largest RK4 substep (s): 10 substeps per 1 ms communication step; energy drift
/// below 1e-12 relative over 20 s (table in the module doc).
pub const DEFAULT_MAX_SUBSTEP: f64 = 1e-4;

/// The smallest `|det J_a|` (rows scaled, see [`Pose::det`]) of a pose the plant accepts:
/// below it the pose is taken as a type II singularity.
pub const SINGULARITY_THRESHOLD: f64 = 1e-9;

/// The contact wall ([`urdf_arm::wall::Wall`], shared with the 2R plant) touches the
/// platform's point E. [`RprParameters::normalized`] stores its unit normal.
pub use urdf_arm::wall::Wall;

/// Geometry, bodies and forces of the manipulator. [`Default`] is the default robot: an
/// equilateral base of side 2 m, a platform of radius 0.4 m, legs 0.5 m long at `q_a = 0`, no
/// payload, gravity, friction, springs or wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RprParameters {
    /// m: the base revolutes `B_k = (base_x[k], base_y[k])`
    pub base_x: [f64; 3],
    pub base_y: [f64; 3],
    /// m, > 0: |P_k - E|
    pub platform_radius: f64,
    /// rad: delta_k, the direction of P_k from E in the platform frame
    pub platform_angles: [f64; 3],
    /// m: rho = cylinder_offset + q_a + rod_offset
    pub cylinder_offset: f64,
    pub rod_offset: f64,
    /// kg, >= 0
    pub cylinder_mass: f64,
    /// m: centre of mass of the cylinder on the leg axis, from B_k
    pub cylinder_com: f64,
    /// kg m^2, >= 0, about the cylinder's centre of mass
    pub cylinder_inertia: f64,
    /// kg, >= 0
    pub rod_mass: f64,
    /// m: centre of mass of the rod on the leg axis, behind P_k (at rho - rod_com from B_k)
    pub rod_com: f64,
    /// kg m^2, >= 0, about the rod's centre of mass
    pub rod_inertia: f64,
    /// kg, > 0: centre of mass at E
    pub platform_mass: f64,
    /// kg m^2, > 0, about E
    pub platform_inertia: f64,
    /// kg, >= 0: a point mass at E
    pub payload_mass: f64,
    /// m/s^2, in the plane
    pub gravity: [f64; 2],
    /// N s/m, >= 0: force `-active_damping qdot_a` on each prismatic joint
    pub active_damping: f64,
    /// N m s/rad, >= 0
    pub passive_damping: f64,
    /// N m, >= 0: `-passive_friction tanh(qdot_p / coulomb_velocity)`
    pub passive_friction: f64,
    /// rad/s, > 0
    pub coulomb_velocity: f64,
    /// N m/rad, >= 0: `-passive_stiffness wrap(q_p - passive_rest)`
    pub passive_stiffness: f64,
    /// rad: the passive joint angles at which the springs are at rest (those of the start pose)
    pub passive_rest: [f64; 6],
    pub wall: Option<Wall>,
}

/// The home pose of the default robot: the centre of its base, (1, 1/sqrt 3, 0).
pub const HOME: [f64; 3] = [1.0, 0.577_350_269_189_625_8, 0.0];

impl Default for RprParameters {
    fn default() -> Self {
        let p = Self {
            base_x: [0.0, 2.0, 1.0],
            base_y: [0.0, 0.0, 3f64.sqrt()],
            platform_radius: 0.4,
            platform_angles: [4.0 * PI / 3.0, 0.0, 2.0 * PI / 3.0],
            cylinder_offset: 0.3,
            rod_offset: 0.2,
            cylinder_mass: 2.0,
            cylinder_com: 0.15,
            cylinder_inertia: 0.02,
            rod_mass: 1.0,
            rod_com: 0.15,
            rod_inertia: 0.01,
            platform_mass: 3.0,
            platform_inertia: 0.08,
            payload_mass: 0.0,
            gravity: [0.0, 0.0],
            active_damping: 0.0,
            passive_damping: 0.0,
            passive_friction: 0.0,
            coulomb_velocity: 0.01,
            passive_stiffness: 0.0,
            passive_rest: [0.0; 6],
            wall: None,
        };
        // the home pose is regular: the springs rest there
        match p.clone().with_rest_at(&Vector3::from(HOME)) {
            Ok(rested) => rested,
            Err(_) => p,
        }
    }
}

/// A rejected parameter; `name` is the FMU variable name (e.g. `base_x[2]`).
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ParameterError {
    #[error("parameter {name} must be finite, got {value}")]
    NotFinite { name: &'static str, value: f64 },
    #[error("parameter {name} must be > 0, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error("parameter {name} must be >= 0, got {value}")]
    Negative { name: &'static str, value: f64 },
    #[error("parameter wall_normal must be a nonzero vector, got [{0}, {1}]")]
    ZeroWallNormal(f64, f64),
}

/// Why the plant cannot be evaluated at a pose. Leg numbers are 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
pub enum PoseError {
    #[error("the platform pose {pose:?} or its velocity is not finite")]
    NotFinite { pose: [f64; 3] },
    #[error("leg {leg} has length {length} m at the platform pose {pose:?} (P_{leg} on B_{leg}); a leg must be longer than 0")]
    LegLength { leg: usize, length: f64, pose: [f64; 3] },
    #[error(
        "the platform pose {pose:?} is a type II singularity: |det J_a| = {det:e} (rows scaled) < {SINGULARITY_THRESHOLD:e}, \
         the leg lines are (nearly) concurrent or parallel and the actuators do not hold the platform"
    )]
    Singular { det: f64, pose: [f64; 3] },
    #[error("the mass matrix is not positive definite at the platform pose {pose:?}")]
    MassMatrix { pose: [f64; 3] },
}

impl RprParameters {
    /// Checks every parameter: finite; platform_radius, platform_mass, platform_inertia and
    /// coulomb_velocity > 0; the leg masses and inertias, payload, friction, damping,
    /// stiffness and the wall's stiffness and damping >= 0; the wall normal nonzero.
    pub fn validate(&self) -> Result<(), ParameterError> {
        use ParameterError::*;
        let finite = |name, value: f64| if value.is_finite() { Ok(()) } else { Err(NotFinite { name, value }) };
        let pos = |name, value: f64| {
            finite(name, value)?;
            if value > 0.0 {
                Ok(())
            } else {
                Err(NotPositive { name, value })
            }
        };
        let nonneg = |name, value: f64| {
            finite(name, value)?;
            if value >= 0.0 {
                Ok(())
            } else {
                Err(Negative { name, value })
            }
        };
        const BASE_X: [&str; 3] = ["base_x[1]", "base_x[2]", "base_x[3]"];
        const BASE_Y: [&str; 3] = ["base_y[1]", "base_y[2]", "base_y[3]"];
        const ANGLES: [&str; 3] = ["platform_angles[1]", "platform_angles[2]", "platform_angles[3]"];
        for k in 0..3 {
            finite(BASE_X[k], self.base_x[k])?;
            finite(BASE_Y[k], self.base_y[k])?;
            finite(ANGLES[k], self.platform_angles[k])?;
        }
        pos("platform_radius", self.platform_radius)?;
        finite("cylinder_offset", self.cylinder_offset)?;
        finite("rod_offset", self.rod_offset)?;
        nonneg("cylinder_mass", self.cylinder_mass)?;
        finite("cylinder_com", self.cylinder_com)?;
        nonneg("cylinder_inertia", self.cylinder_inertia)?;
        nonneg("rod_mass", self.rod_mass)?;
        finite("rod_com", self.rod_com)?;
        nonneg("rod_inertia", self.rod_inertia)?;
        pos("platform_mass", self.platform_mass)?;
        pos("platform_inertia", self.platform_inertia)?;
        nonneg("payload_mass", self.payload_mass)?;
        finite("gravity[1]", self.gravity[0])?;
        finite("gravity[2]", self.gravity[1])?;
        nonneg("active_damping", self.active_damping)?;
        nonneg("passive_damping", self.passive_damping)?;
        nonneg("passive_friction", self.passive_friction)?;
        pos("coulomb_velocity", self.coulomb_velocity)?;
        nonneg("passive_stiffness", self.passive_stiffness)?;
        for &rest in &self.passive_rest {
            finite("x_start (the passive joints' rest angles)", rest)?;
        }
        if let Some(w) = &self.wall {
            finite("wall_normal[1]", w.normal[0])?;
            finite("wall_normal[2]", w.normal[1])?;
            if w.normal[0] == 0.0 && w.normal[1] == 0.0 {
                return Err(ZeroWallNormal(w.normal[0], w.normal[1]));
            }
            finite("wall_offset", w.offset)?;
            nonneg("wall_stiffness", w.stiffness)?;
            nonneg("wall_damping", w.damping)?;
        }
        Ok(())
    }

    /// A copy with the wall normal scaled to unit length (call after [`Self::validate`]).
    pub fn normalized(&self) -> Self {
        let mut p = self.clone();
        if let Some(w) = &mut p.wall {
            let n = w.unit_normal();
            w.normal = [n.x, n.y];
        }
        p
    }

    /// These parameters with the passive springs at rest at the pose `x` (its `q_p`).
    pub fn with_rest_at(mut self, x: &Vector3<f64>) -> Result<Self, PoseError> {
        self.passive_rest = pose(&self, x)?.q_p().into();
        Ok(self)
    }

    /// The platform, payload included, `factor` times heavier: its mass, the payload and its
    /// inertia about E multiplied by `factor` (the load change of `load_time`, `load_factor`).
    pub fn scale_platform(&mut self, factor: f64) {
        self.platform_mass *= factor;
        self.payload_mass *= factor;
        self.platform_inertia *= factor;
    }

    /// The base revolute B_k (k = 0, 1, 2).
    pub fn base(&self, k: usize) -> Vector2<f64> {
        Vector2::new(self.base_x[k], self.base_y[k])
    }

    /// a_k: P_k - E in the platform frame.
    pub fn attachment(&self, k: usize) -> Vector2<f64> {
        let (s, c) = self.platform_angles[k].sin_cos();
        self.platform_radius * Vector2::new(c, s)
    }

    /// alpha_k = delta_k + pi: the direction from P_k to E in the platform frame.
    pub fn alpha(&self, k: usize) -> f64 {
        self.platform_angles[k] + PI
    }

    /// rho - q_a: the leg length at q_a = 0.
    pub fn leg_offset(&self) -> f64 {
        self.cylinder_offset + self.rod_offset
    }

    /// The mass at E: the platform and the payload.
    pub fn platform_total_mass(&self) -> f64 {
        self.platform_mass + self.payload_mass
    }
}

/// The angle `a` wrapped into (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// The platform pose X = (p_x, p_y, phi) and its velocity. Serialized as `{x: [..], xdot: [..]}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "StateRepr", into = "StateRepr")]
pub struct RprState {
    pub x: Vector3<f64>,
    pub xdot: Vector3<f64>,
}

// Serde proxy, so that the serialized state does not depend on nalgebra's format.
#[derive(Serialize, Deserialize)]
struct StateRepr {
    x: [f64; 3],
    xdot: [f64; 3],
}
impl From<StateRepr> for RprState {
    fn from(s: StateRepr) -> Self {
        Self { x: s.x.into(), xdot: s.xdot.into() }
    }
}
impl From<RprState> for StateRepr {
    fn from(s: RprState) -> Self {
        Self { x: s.x.into(), xdot: s.xdot.into() }
    }
}

/// One leg at a pose: its joint values and first-order kinematics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// rho_k = |P_k - B_k| (m)
    pub rho: f64,
    /// theta_k: the leg's absolute angle (rad, atan2)
    pub theta: f64,
    /// psi_k: the platform link's angle relative to the leg (rad, in (-pi, pi])
    pub psi: f64,
    /// u(theta_k): the unit vector from B_k to P_k
    pub u: Vector2<f64>,
    /// u rotated by +pi/2
    pub n: Vector2<f64>,
    /// b_k = R(phi) a_k = P_k - E
    pub b: Vector2<f64>,
    /// d rho / d X = (u, u . b_perp): the leg's row of J_a
    pub j_rho: RowVector3<f64>,
    /// d theta / d X = (n, n . b_perp) / rho
    pub j_theta: RowVector3<f64>,
}

/// The three legs at a regular pose (the closed-form inverse kinematics and its Jacobians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub x: Vector3<f64>,
    pub legs: [Leg; 3],
    /// det J_a with the rotation scaled by the platform radius (the third column divided by
    /// it) and each row scaled to unit length: dimensionless, |det| <= 1, about 1.0 at the
    /// default robot's home pose, 0 at a type II singularity.
    pub det: f64,
}

/// The closed-form inverse kinematics at the pose `x`: `d_k = P_k - B_k`, `rho_k = |d_k|`,
/// `theta_k = atan2(d_k)`, `psi_k = wrap(phi + alpha_k - theta_k)`, with `J_a` and the
/// derivative of `theta_k`; refused at a non-finite pose, a leg of length 0, or a type II
/// singularity (`|det| <` [`SINGULARITY_THRESHOLD`]).
pub fn pose(p: &RprParameters, x: &Vector3<f64>) -> Result<Pose, PoseError> {
    let at = [x[0], x[1], x[2]];
    if !x.iter().all(|v| v.is_finite()) {
        return Err(PoseError::NotFinite { pose: at });
    }
    let e = Vector2::new(x[0], x[1]);
    let phi = x[2];
    let (s, c) = phi.sin_cos();
    let leg = |k: usize| -> Result<Leg, PoseError> {
        let a = p.attachment(k);
        let b = Vector2::new(c * a.x - s * a.y, s * a.x + c * a.y);
        let d = e + b - p.base(k);
        let rho = d.norm();
        if !(rho > 0.0 && rho.is_finite()) {
            return Err(PoseError::LegLength { leg: k + 1, length: rho, pose: at });
        }
        let u = d / rho;
        let n = Vector2::new(-u.y, u.x);
        let b_perp = Vector2::new(-b.y, b.x);
        let theta = d.y.atan2(d.x);
        Ok(Leg {
            rho,
            theta,
            psi: wrap_angle(phi + p.alpha(k) - theta),
            u,
            n,
            b,
            j_rho: RowVector3::new(u.x, u.y, u.dot(&b_perp)),
            j_theta: RowVector3::new(n.x, n.y, n.dot(&b_perp)) / rho,
        })
    };
    let legs = [leg(0)?, leg(1)?, leg(2)?];
    let row = |l: &Leg| {
        let r = RowVector3::new(l.j_rho[0], l.j_rho[1], l.j_rho[2] / p.platform_radius);
        r / r.norm()
    };
    let det = Matrix3::from_rows(&[row(&legs[0]), row(&legs[1]), row(&legs[2])]).determinant();
    if det.is_nan() || det.abs() < SINGULARITY_THRESHOLD {
        return Err(PoseError::Singular { det, pose: at });
    }
    Ok(Pose { x: *x, legs, det })
}

impl Pose {
    /// J_a = d q_a / d X (3x3): row k is (u_k, u_k . b_k_perp).
    pub fn active_jacobian(&self) -> Matrix3<f64> {
        Matrix3::from_rows(&[self.legs[0].j_rho, self.legs[1].j_rho, self.legs[2].j_rho])
    }

    /// G_p = d q_p / d X (6x3): rows d theta_k / d X and d psi_k / d X = (0, 0, 1) - d theta_k / d X.
    pub fn passive_jacobian(&self) -> Matrix6x3<f64> {
        let mut g = Matrix6x3::zeros();
        for (k, l) in self.legs.iter().enumerate() {
            g.set_row(2 * k, &l.j_theta);
            g.set_row(2 * k + 1, &(RowVector3::new(0.0, 0.0, 1.0) - l.j_theta));
        }
        g
    }

    /// q_a = rho - (cylinder_offset + rod_offset).
    pub fn q_a(&self, p: &RprParameters) -> Vector3<f64> {
        Vector3::from_fn(|k, _| self.legs[k].rho - p.leg_offset())
    }

    /// q_p = (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3).
    pub fn q_p(&self) -> Vector6<f64> {
        Vector6::from_fn(|i, _| if i % 2 == 0 { self.legs[i / 2].theta } else { self.legs[i / 2].psi })
    }
}

/// Leg k's forward kinematics, thesis (5.26): the platform pose from the leg's joints,
/// `E = B_k + rho_k u(theta_k) + platform_radius u(theta_k + psi_k)`,
/// `phi = theta_k + psi_k - alpha_k` (phi wrapped into (-pi, pi]).
pub fn leg_forward_kinematics(p: &RprParameters, k: usize, theta: f64, q_a: f64, psi: f64) -> Vector3<f64> {
    let rho = p.leg_offset() + q_a;
    let (s1, c1) = theta.sin_cos();
    let (s12, c12) = (theta + psi).sin_cos();
    let e = p.base(k) + rho * Vector2::new(c1, s1) + p.platform_radius * Vector2::new(c12, s12);
    Vector3::new(e.x, e.y, wrap_angle(theta + psi - p.alpha(k)))
}

/// One rigid body: mass, inertia about its centre of mass, the centre of mass, and its planar
/// velocity `(v, omega) = (J_v, J_w) Xdot` with the velocity-product part of its acceleration
/// `(Jdot_v Xdot, Jdot_w Xdot)`.
#[derive(Clone, Copy, Debug)]
struct Body {
    mass: f64,
    inertia: f64,
    com: Vector2<f64>,
    jv: Matrix2x3<f64>,
    jw: RowVector3<f64>,
    bias_v: Vector2<f64>,
    bias_w: f64,
}

/// The seven bodies at (pose, Xdot): per leg the cylinder and the rod, then the platform (with
/// the payload).
fn bodies(p: &RprParameters, pose: &Pose, xdot: &Vector3<f64>) -> [Body; 7] {
    let phi_dot = xdot[2];
    let leg_bodies = |k: usize| -> [Body; 2] {
        let l = &pose.legs[k];
        let (theta_dot, rho_dot) = (l.j_theta.dot(&xdot.transpose()), l.j_rho.dot(&xdot.transpose()));
        // velocity-product parts of rho_ddot and theta_ddot (d_ddot = Eddot + phi_ddot b_perp - phi_dot^2 b)
        let rho_bias = -phi_dot * phi_dot * l.u.dot(&l.b) + l.rho * theta_dot * theta_dot;
        let theta_bias = (-phi_dot * phi_dot * l.n.dot(&l.b) - 2.0 * rho_dot * theta_dot) / l.rho;
        let base = p.base(k);
        let cc = p.cylinder_com;
        let cylinder = Body {
            mass: p.cylinder_mass,
            inertia: p.cylinder_inertia,
            com: base + cc * l.u,
            jv: cc * l.n * l.j_theta,
            jw: l.j_theta,
            bias_v: cc * (theta_bias * l.n - theta_dot * theta_dot * l.u),
            bias_w: theta_bias,
        };
        let s = l.rho - p.rod_com;
        let rod = Body {
            mass: p.rod_mass,
            inertia: p.rod_inertia,
            com: base + s * l.u,
            jv: l.u * l.j_rho + s * l.n * l.j_theta,
            jw: l.j_theta,
            bias_v: (rho_bias - s * theta_dot * theta_dot) * l.u + (2.0 * rho_dot * theta_dot + s * theta_bias) * l.n,
            bias_w: theta_bias,
        };
        [cylinder, rod]
    };
    let [c1, r1] = leg_bodies(0);
    let [c2, r2] = leg_bodies(1);
    let [c3, r3] = leg_bodies(2);
    let platform = Body {
        mass: p.platform_total_mass(),
        inertia: p.platform_inertia,
        com: Vector2::new(pose.x[0], pose.x[1]),
        jv: Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0),
        jw: RowVector3::new(0.0, 0.0, 1.0),
        bias_v: Vector2::zeros(),
        bias_w: 0.0,
    };
    [c1, r1, c2, r2, c3, r3, platform]
}

/// The rigid-body terms at (X, Xdot): `M(X)`, `h(X, Xdot)` and the generalized force of
/// gravity, with the pose they were evaluated at.
#[derive(Clone, Copy, Debug)]
pub struct RigidBody {
    pub pose: Pose,
    /// M(X) = sum_b J_b^T diag(m_b, m_b, I_b) J_b
    pub mass_matrix: Matrix3<f64>,
    /// h(X, Xdot) = sum_b J_b^T diag(m_b, m_b, I_b) Jdot_b Xdot
    pub h: Vector3<f64>,
    /// sum_b J_b,trans^T m_b g = -dV_g/dX
    pub gravity: Vector3<f64>,
    /// V_g = -sum_b m_b g . c_b (J; zero at the base origin)
    pub gravity_potential: f64,
}

/// M, h and the gravity force at (X, Xdot).
pub fn rigid_body(p: &RprParameters, x: &Vector3<f64>, xdot: &Vector3<f64>) -> Result<RigidBody, PoseError> {
    if !xdot.iter().all(|v| v.is_finite()) {
        return Err(PoseError::NotFinite { pose: [x[0], x[1], x[2]] });
    }
    let pose = pose(p, x)?;
    let g = Vector2::new(p.gravity[0], p.gravity[1]);
    let mut m = Matrix3::zeros();
    let mut h = Vector3::zeros();
    let mut q_g = Vector3::zeros();
    let mut v_g = 0.0;
    for b in bodies(p, &pose, xdot) {
        m += b.mass * b.jv.transpose() * b.jv + b.inertia * b.jw.transpose() * b.jw;
        h += b.mass * b.jv.transpose() * b.bias_v + b.inertia * b.bias_w * b.jw.transpose();
        q_g += b.mass * b.jv.transpose() * g;
        v_g -= b.mass * g.dot(&b.com);
    }
    // symmetric to the last bit (the products above round differently above and below the diagonal)
    let m = 0.5 * (m + m.transpose());
    Ok(RigidBody { pose, mass_matrix: m, h, gravity: q_g, gravity_potential: v_g })
}

/// The passive joint torques (what a torque sensor in each passive revolute reads, positive
/// along q_p): `-passive_damping qdot_p - passive_friction tanh(qdot_p / coulomb_velocity)
/// - passive_stiffness wrap(q_p - passive_rest)`.
pub fn passive_torque(p: &RprParameters, pose: &Pose, xdot: &Vector3<f64>) -> Vector6<f64> {
    let q_p = pose.q_p();
    let qdot_p = pose.passive_jacobian() * xdot;
    Vector6::from_fn(|i, _| {
        -p.passive_damping * qdot_p[i]
            - p.passive_friction * (qdot_p[i] / p.coulomb_velocity).tanh()
            - p.passive_stiffness * wrap_angle(q_p[i] - p.passive_rest[i])
    })
}

/// Penetration `d = n . E - offset` and unit normal of the wall (None without a wall).
/// The contact wrench of the wall on the platform at E, `(f_x, f_y, 0)` (N, N, N m); zero
/// without a wall or out of contact. See [`Wall`] for the law.
pub fn contact_force(p: &RprParameters, x: &Vector3<f64>, xdot: &Vector3<f64>) -> Vector3<f64> {
    match &p.wall {
        Some(w) => {
            let f = w.force(&Vector2::new(x[0], x[1]), &Vector2::new(xdot[0], xdot[1]));
            Vector3::new(f.x, f.y, 0.0)
        }
        None => Vector3::zeros(),
    }
}

/// Everything one evaluation of the equations of motion gives.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation {
    pub rigid: RigidBody,
    /// Q = J_a^T (tau - active_damping qdot_a) + G_p^T tau_p + Q_g + (f_x, f_y, 0)
    pub force: Vector3<f64>,
    pub tau_p: Vector6<f64>,
    /// the wall's wrench on the platform
    pub contact: Vector3<f64>,
    /// Xddot = M^-1 (Q - h)
    pub xddot: Vector3<f64>,
}

/// The equations of motion `M Xddot + h = Q` at (X, Xdot) under the actuator forces `tau`.
pub fn evaluate(p: &RprParameters, x: &Vector3<f64>, xdot: &Vector3<f64>, tau: &Vector3<f64>) -> Result<Evaluation, PoseError> {
    let rigid = rigid_body(p, x, xdot)?;
    let ja = rigid.pose.active_jacobian();
    let qdot_a = ja * xdot;
    let tau_p = passive_torque(p, &rigid.pose, xdot);
    let contact = contact_force(p, x, xdot);
    let force = ja.transpose() * (tau - p.active_damping * qdot_a)
        + rigid.pose.passive_jacobian().transpose() * tau_p
        + rigid.gravity
        + contact;
    let xddot =
        Cholesky::new(rigid.mass_matrix).ok_or(PoseError::MassMatrix { pose: [x[0], x[1], x[2]] })?.solve(&(force - rigid.h));
    Ok(Evaluation { rigid, force, tau_p, contact, xddot })
}

/// The platform's acceleration Xddot at (X, Xdot) under the actuator forces `tau`.
pub fn acceleration(
    p: &RprParameters,
    x: &Vector3<f64>,
    xdot: &Vector3<f64>,
    tau: &Vector3<f64>,
) -> Result<Vector3<f64>, PoseError> {
    evaluate(p, x, xdot, tau).map(|e| e.xddot)
}

/// What the plant's sensors read at a state under the actuator forces `tau`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// m, m/s, m/s^2: q_a, qdot_a = J_a Xdot, qddot_a = J_a Xddot + Jdot_a Xdot
    pub q_a: Vector3<f64>,
    pub qdot_a: Vector3<f64>,
    pub qddot_a: Vector3<f64>,
    /// the platform's acceleration
    pub xddot: Vector3<f64>,
    /// tau_c = J_a^-T (M Xddot + h) (N)
    pub tau_g: Vector3<f64>,
    /// the wall's wrench on the platform (N, N, N m)
    pub f: Vector3<f64>,
    pub tau_p: Vector6<f64>,
    pub q_p: Vector6<f64>,
    /// kinetic + gravity + passive springs + wall spring (J)
    pub energy: f64,
}

/// The sensors at `state` under `tau`.
pub fn measure(p: &RprParameters, state: &RprState, tau: &Vector3<f64>) -> Result<Measurement, PoseError> {
    let (x, xdot) = (&state.x, &state.xdot);
    let e = evaluate(p, x, xdot, tau)?;
    let pose = &e.rigid.pose;
    let ja = pose.active_jacobian();
    let ja_t_inv = ja.transpose().try_inverse().ok_or(PoseError::Singular { det: pose.det, pose: [x[0], x[1], x[2]] })?;
    // Jdot_a Xdot: the velocity-product part of rho_ddot
    let phi_dot = xdot[2];
    let bias = Vector3::from_fn(|k, _| {
        let l = &pose.legs[k];
        let theta_dot = l.j_theta.dot(&xdot.transpose());
        -phi_dot * phi_dot * l.u.dot(&l.b) + l.rho * theta_dot * theta_dot
    });
    Ok(Measurement {
        q_a: pose.q_a(p),
        qdot_a: ja * xdot,
        qddot_a: ja * e.xddot + bias,
        xddot: e.xddot,
        tau_g: ja_t_inv * (e.rigid.mass_matrix * e.xddot + e.rigid.h),
        f: e.contact,
        tau_p: e.tau_p,
        q_p: pose.q_p(),
        energy: kinetic(&e.rigid, xdot) + e.rigid.gravity_potential + elastic_energy(p, pose),
    })
}

fn kinetic(r: &RigidBody, xdot: &Vector3<f64>) -> f64 {
    0.5 * xdot.dot(&(r.mass_matrix * xdot))
}

/// The passive springs' and the wall spring's energy at a pose.
fn elastic_energy(p: &RprParameters, pose: &Pose) -> f64 {
    let q_p = pose.q_p();
    let springs: f64 = (0..6).map(|i| wrap_angle(q_p[i] - p.passive_rest[i]).powi(2)).sum::<f64>() * 0.5 * p.passive_stiffness;
    let wall = p.wall.as_ref().map_or(0.0, |w| w.energy(&Vector2::new(pose.x[0], pose.x[1])));
    springs + wall
}

/// Kinetic energy `Xdot^T M(X) Xdot / 2` (J).
pub fn kinetic_energy(p: &RprParameters, x: &Vector3<f64>, xdot: &Vector3<f64>) -> Result<f64, PoseError> {
    rigid_body(p, x, xdot).map(|r| kinetic(&r, xdot))
}

/// Potential energy (J): gravity (zero at the base origin for every mass), the passive
/// springs `passive_stiffness wrap(q_p - passive_rest)^2 / 2`, and the wall spring
/// `stiffness d^2 / 2` while in contact. Without damping, friction, wall damping and actuator
/// forces, kinetic + potential is conserved.
pub fn potential_energy(p: &RprParameters, x: &Vector3<f64>) -> Result<f64, PoseError> {
    let r = rigid_body(p, x, &Vector3::zeros())?;
    Ok(r.gravity_potential + elastic_energy(p, &r.pose))
}

/// One classical RK4 step of length `h` with the actuator forces held over it.
pub fn rk4_step(p: &RprParameters, state: &RprState, tau: &Vector3<f64>, h: f64) -> Result<RprState, PoseError> {
    let f = |x: &Vector3<f64>, v: &Vector3<f64>| acceleration(p, x, v, tau).map(|a| (*v, a));
    let (x, v) = (state.x, state.xdot);
    let (k1x, k1v) = f(&x, &v)?;
    let (k2x, k2v) = f(&(x + 0.5 * h * k1x), &(v + 0.5 * h * k1v))?;
    let (k3x, k3v) = f(&(x + 0.5 * h * k2x), &(v + 0.5 * h * k2v))?;
    let (k4x, k4v) = f(&(x + h * k3x), &(v + h * k3v))?;
    Ok(RprState { x: x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), xdot: v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v) })
}

pub use urdf_arm::substeps;

/// Advances the state by `dt` with [`substeps`] equal RK4 substeps, the actuator forces held.
/// No allocation. `dt <= 0` (or NaN) returns the state unchanged; a `max_substep` that is not
/// positive and finite means a single step of `dt`. The caller (FMU) must validate
/// `max_substep` and bound the step count. Fails at the first stage that meets a pose the
/// plant cannot evaluate ([`pose`]).
pub fn integrate(
    p: &RprParameters,
    state: &RprState,
    tau: &Vector3<f64>,
    dt: f64,
    max_substep: f64,
) -> Result<RprState, PoseError> {
    if dt.is_nan() || dt <= 0.0 {
        return Ok(*state);
    }
    let n = substeps(dt, max_substep) as u64;
    let h = dt / n as f64;
    let mut s = *state;
    for _ in 0..n {
        s = rk4_step(p, &s, tau, h)?;
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, SMatrix};

    /// The test draws, from the workspace's one PRNG (ChaCha8).
    struct Rng(rand_chacha::ChaCha8Rng);
    impl Rng {
        fn new(seed: u64) -> Self {
            use rand::SeedableRng;
            Rng(rand_chacha::ChaCha8Rng::seed_from_u64(seed))
        }
        /// uniform in [a, b)
        fn uniform(&mut self, a: f64, b: f64) -> f64 {
            use rand::RngExt;
            a + (b - a) * self.0.random::<f64>()
        }
        fn vec3(&mut self, a: f64, b: f64) -> Vector3<f64> {
            Vector3::new(self.uniform(a, b), self.uniform(a, b), self.uniform(a, b))
        }
        /// The default robot with its geometry and bodies perturbed.
        fn params(&mut self) -> RprParameters {
            let d = RprParameters::default();
            let mut p = RprParameters {
                base_x: d.base_x.map(|x| x + self.uniform(-0.1, 0.1)),
                base_y: d.base_y.map(|y| y + self.uniform(-0.1, 0.1)),
                platform_radius: self.uniform(0.3, 0.5),
                platform_angles: d.platform_angles.map(|a| a + self.uniform(-0.2, 0.2)),
                cylinder_offset: self.uniform(0.2, 0.4),
                rod_offset: self.uniform(0.1, 0.3),
                cylinder_mass: self.uniform(0.5, 3.0),
                cylinder_com: self.uniform(0.05, 0.3),
                cylinder_inertia: self.uniform(0.005, 0.05),
                rod_mass: self.uniform(0.5, 2.0),
                rod_com: self.uniform(0.05, 0.3),
                rod_inertia: self.uniform(0.005, 0.05),
                platform_mass: self.uniform(1.0, 5.0),
                platform_inertia: self.uniform(0.02, 0.2),
                payload_mass: if self.uniform(0.0, 1.0) < 0.5 { 0.0 } else { self.uniform(0.0, 2.0) },
                gravity: if self.uniform(0.0, 1.0) < 0.5 { [0.0, 0.0] } else { [self.uniform(-3.0, 3.0), -9.81] },
                ..d
            };
            p.passive_rest = self.q_p_near_home();
            p
        }
        fn q_p_near_home(&mut self) -> [f64; 6] {
            let home = pose(&RprParameters::default(), &Vector3::from(HOME)).unwrap().q_p();
            std::array::from_fn(|i| home[i] + self.uniform(-0.1, 0.1))
        }
        /// A regular pose near the home pose (|det| > 0.2), and a velocity.
        fn state(&mut self, p: &RprParameters) -> (Pose, Vector3<f64>) {
            loop {
                let x = Vector3::new(HOME[0], HOME[1], HOME[2])
                    + Vector3::new(self.uniform(-0.25, 0.25), self.uniform(-0.25, 0.25), self.uniform(-0.5, 0.5));
                if let Ok(q) = pose(p, &x) {
                    if q.det.abs() > 0.2 {
                        return (q, Vector3::new(self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0), self.uniform(-3.0, 3.0)));
                    }
                }
            }
        }
    }

    fn scale(a: &[f64], b: &[f64]) -> f64 {
        a.iter().chain(b).fold(1f64, |m, x| m.max(x.abs()))
    }
    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * scale(a, b))
    }

    fn home() -> Vector3<f64> {
        Vector3::from(HOME)
    }

    /// The default robot's numbers: legs 0.8327 m at home (q_a = 0.3327 m), J_a with the
    /// rotation scaled by the platform radius of condition 1.02, the scaled determinant 1.0.
    #[test]
    fn default_robot_at_home() {
        let p = RprParameters::default();
        let q = pose(&p, &home()).unwrap();
        for l in &q.legs {
            assert!((l.rho - 0.8327).abs() < 5e-5, "{}", l.rho);
        }
        assert!((q.q_a(&p) - Vector3::repeat(0.3327)).amax() < 5e-5);
        let scaled = q.active_jacobian() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / p.platform_radius));
        let sv = scaled.singular_values();
        let cond = sv.max() / sv.min();
        assert!((cond - 1.02).abs() < 0.005, "cond {cond}");
        assert!((q.det.abs() - 1.0).abs() < 0.01, "det {}", q.det);
        // the springs rest at the home pose; symmetric legs: psi the same on every leg
        assert_eq!(p.passive_rest, <[f64; 6]>::from(q.q_p()));
        assert!((q.legs[0].psi - q.legs[1].psi).abs() < 1e-12 && (q.legs[0].psi - q.legs[2].psi).abs() < 1e-12);
        // at rest without forces, tau_g reads the actuator forces
        let tau = Vector3::new(3.0, -2.0, 1.0);
        let m = measure(&p, &RprState { x: home(), xdot: Vector3::zeros() }, &tau).unwrap();
        assert!(close(m.tau_g.as_slice(), tau.as_slice(), 1e-13), "{}", m.tau_g);
    }

    /// (1) M(X) symmetric positive definite, and equal to its form in the legs' coordinates:
    /// per leg T = (I_theta(rho) theta_dot^2 + m_r rho_dot^2) / 2 with
    /// I_theta = I_c + m_c c_c^2 + I_r + m_r (rho - c_r)^2, plus the platform's diag(m, m, I).
    #[test]
    fn mass_matrix_symmetric_positive_definite() {
        let mut r = Rng::new(1);
        for _ in 0..1000 {
            let p = r.params();
            let (q, xd) = r.state(&p);
            let m = rigid_body(&p, &q.x, &xd).unwrap().mass_matrix;
            assert_eq!(m, m.transpose());
            assert!(Cholesky::new(m).is_some());
            let eig = m.symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "{eig}");
            let mp = p.platform_total_mass();
            let mut legs = Matrix3::from_diagonal(&Vector3::new(mp, mp, p.platform_inertia));
            for l in &q.legs {
                let s = l.rho - p.rod_com;
                let i_theta = p.cylinder_inertia + p.cylinder_mass * p.cylinder_com.powi(2) + p.rod_inertia + p.rod_mass * s * s;
                legs += i_theta * l.j_theta.transpose() * l.j_theta + p.rod_mass * l.j_rho.transpose() * l.j_rho;
            }
            assert!(close(m.as_slice(), legs.as_slice(), 1e-13), "{m} {legs}");
        }
    }

    /// (2) The velocity-product term against the Lagrangian by differences of M alone:
    /// `h = Mdot Xdot - 1/2 d/dX (Xdot^T M Xdot)`, Mdot along Xdot, each derivative by the
    /// fourth-order central stencil `(-f(2e) + 8 f(e) - 8 f(-e) + f(-2e)) / 12e` with
    /// e = 1e-4 (in X, and in time along Xdot). Its truncation error is e^4/30 |f^(5)|, about
    /// 1e-17 |M| |Xdot|^2 times the fifth derivative's growth (rho^-5 ~ 10^2 here), and the
    /// rounding eps |M| / e ~ 2e-12 of |M| |Xdot|^2; the worst error measured is 5e-12 of
    /// |M| |Xdot|^2 (printed), the bound 1e-9 leaves a margin of about 200.
    #[test]
    fn velocity_product_matches_the_lagrangian() {
        let mut r = Rng::new(2);
        let e = 1e-4;
        let d = |f: &dyn Fn(f64) -> Matrix3<f64>| (-f(2.0 * e) + 8.0 * f(e) - 8.0 * f(-e) + f(-2.0 * e)) / (12.0 * e);
        let mut worst = 0f64;
        for _ in 0..500 {
            let p = r.params();
            let (q, xd) = r.state(&p);
            let x = q.x;
            let m_at = |x: &Vector3<f64>| rigid_body(&p, x, &Vector3::zeros()).unwrap().mass_matrix;
            let mdot = d(&|t| m_at(&(x + t * xd)));
            let grad = Vector3::from_fn(|i, _| {
                let dm = d(&|t| m_at(&(x + Vector3::from_fn(|j, _| if i == j { t } else { 0.0 }))));
                xd.dot(&(dm * xd))
            });
            let reference = mdot * xd - 0.5 * grad;
            let rb = rigid_body(&p, &x, &xd).unwrap();
            let size = rb.mass_matrix.amax() * xd.norm_squared();
            let err = (rb.h - reference).amax() / size;
            worst = worst.max(err);
            assert!(err < 1e-9, "{} {reference} {err}", rb.h);
        }
        println!("h against the finite-difference Lagrangian: worst error {worst:e} of |M| |Xdot|^2");
    }

    /// Gravity's generalized force is -dV/dX.
    #[test]
    fn gravity_force_is_minus_potential_gradient() {
        let mut r = Rng::new(3);
        let e = 1e-6;
        for _ in 0..300 {
            let mut p = r.params();
            p.gravity = [r.uniform(-10.0, 10.0), r.uniform(-10.0, 10.0)];
            p.passive_stiffness = r.uniform(0.0, 20.0);
            let (q, _) = r.state(&p);
            let x = q.x;
            let v = |x: &Vector3<f64>| rigid_body(&p, x, &Vector3::zeros()).unwrap().gravity_potential;
            let grad = Vector3::from_fn(|i, _| {
                let dx = Vector3::from_fn(|j, _| if i == j { e } else { 0.0 });
                (v(&(x + dx)) - v(&(x - dx))) / (2.0 * e)
            });
            let q_g = rigid_body(&p, &x, &Vector3::zeros()).unwrap().gravity;
            assert!(close(q_g.as_slice(), (-grad).as_slice(), 1e-8), "{q_g} {grad}");
            // and the springs' torque is -dV_springs/dq_p: tau_p at rest, through G_p
            let pe = |x: &Vector3<f64>| potential_energy(&p, x).unwrap() - v(x);
            let grad_s = Vector3::from_fn(|i, _| {
                let dx = Vector3::from_fn(|j, _| if i == j { e } else { 0.0 });
                (pe(&(x + dx)) - pe(&(x - dx))) / (2.0 * e)
            });
            let q_s = q.passive_jacobian().transpose() * passive_torque(&p, &q, &Vector3::zeros());
            assert!(close(q_s.as_slice(), (-grad_s).as_slice(), 1e-7), "{q_s} {grad_s}");
        }
    }

    /// The conservative robot of the energy tests: gravity, the passive springs at rest at
    /// the home pose, no damping, friction or wall.
    fn conservative() -> RprParameters {
        RprParameters { gravity: [0.0, -9.81], passive_stiffness: 200.0, ..Default::default() }
    }

    /// Relative drift of kinetic + gravity + spring energy over `t_end` at `max_substep` from
    /// the home pose moving at `xdot0`, no actuator force, sampled every 10 ms; and the
    /// smallest |det| met.
    fn energy_drift(p: &RprParameters, xdot0: Vector3<f64>, t_end: f64, max_substep: f64) -> (f64, f64) {
        let energy = |s: &RprState| measure(p, s, &Vector3::zeros()).unwrap().energy;
        let mut s = RprState { x: home(), xdot: xdot0 };
        let e0 = energy(&s);
        let (mut worst, mut det_min) = (0f64, 1f64);
        let dt = 0.01;
        for _ in 0..(t_end / dt).round() as usize {
            s = integrate(p, &s, &Vector3::zeros(), dt, max_substep).unwrap();
            worst = worst.max((energy(&s) - e0).abs() / e0.abs());
            det_min = det_min.min(pose(p, &s.x).unwrap().det.abs());
        }
        (worst, det_min)
    }

    /// (3) Energy is conserved without damping, friction or wall: 20 s from a moving start.
    #[test]
    fn energy_conserved_without_dissipation() {
        let xdot0 = Vector3::new(0.3, -0.2, 1.0);
        for (name, p) in [
            ("springs", RprParameters { passive_stiffness: 5.0, ..Default::default() }),
            ("gravity + springs + payload", RprParameters { payload_mass: 1.0, ..conservative() }),
        ] {
            let (drift, det_min) = energy_drift(&p, xdot0, 20.0, DEFAULT_MAX_SUBSTEP);
            println!("{name}, 20 s, h = {DEFAULT_MAX_SUBSTEP}: relative energy drift {drift:e} (|det| >= {det_min:.3})");
            assert!(drift < 1e-8, "{name}: {drift}");
            assert!(det_min > 0.1, "{name}: the run went near a singularity ({det_min})");
        }
    }

    /// The drift at coarser substeps, for the table of the module doc (not run by default:
    /// `cargo test --release -p planar3rpr-plant -- --ignored --nocapture energy_table`).
    #[test]
    #[ignore]
    fn energy_table() {
        let xdot0 = Vector3::new(0.3, -0.2, 1.0);
        for h in [1e-3, 2e-4, 1e-4] {
            let springs = RprParameters { passive_stiffness: 5.0, ..Default::default() };
            let (a, _) = energy_drift(&springs, xdot0, 20.0, h);
            let (b, _) = energy_drift(&RprParameters { payload_mass: 1.0, ..conservative() }, xdot0, 20.0, h);
            println!("| {h:e} s | {a:.1e} | {b:.1e} |");
        }
    }

    /// Passive damping, friction and active damping only take energy out.
    #[test]
    fn friction_and_damping_dissipate_monotonically() {
        let cases = [
            RprParameters { passive_damping: 0.2, ..conservative() },
            RprParameters { passive_friction: 0.3, coulomb_velocity: 0.05, ..conservative() },
            RprParameters { active_damping: 5.0, ..conservative() },
        ];
        for p in cases {
            let energy = |s: &RprState| measure(&p, s, &Vector3::zeros()).unwrap().energy;
            let mut s = RprState { x: home(), xdot: Vector3::new(0.3, -0.2, 1.0) };
            let e0 = energy(&s);
            let mut e_prev = e0;
            for _ in 0..2000 {
                s = integrate(&p, &s, &Vector3::zeros(), 1e-3, 1e-4).unwrap();
                let e = energy(&s);
                assert!(e <= e_prev + 1e-12 * e0.abs(), "{e} > {e_prev}");
                e_prev = e;
            }
            assert!(e_prev < e0 - 1e-3 * e0.abs(), "no dissipation");
        }
    }

    /// Leg k's Jacobian of thesis (5.26), d(E, phi) / d(theta_k, q_a,k, psi_k), by hand.
    fn leg_jacobian(p: &RprParameters, theta: f64, q_a: f64, psi: f64) -> Matrix3<f64> {
        let rho = p.leg_offset() + q_a;
        let r = p.platform_radius;
        let (s1, c1) = theta.sin_cos();
        let (s12, c12) = (theta + psi).sin_cos();
        Matrix3::new(
            -rho * s1 - r * s12,
            c1,
            -r * s12, //
            rho * c1 + r * c12,
            s1,
            r * c12, //
            1.0,
            0.0,
            1.0,
        )
    }

    /// B = [[J_1, -J_2, 0], [J_1, 0, -J_3]] (6x9), thesis (5.29), in q_c = (leg 1; leg 2; leg 3)
    /// with each leg (theta_k, q_a,k, psi_k); split into B_a (the q_a columns) and B_p (the
    /// q_p columns in the order of q_p).
    fn closure_matrices(p: &RprParameters, q: &Pose) -> (SMatrix<f64, 6, 3>, Matrix6<f64>) {
        let qa = q.q_a(p);
        let j: [Matrix3<f64>; 3] = std::array::from_fn(|k| leg_jacobian(p, q.legs[k].theta, qa[k], q.legs[k].psi));
        let mut b = SMatrix::<f64, 6, 9>::zeros();
        b.fixed_view_mut::<3, 3>(0, 0).copy_from(&j[0]);
        b.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-j[1]));
        b.fixed_view_mut::<3, 3>(3, 0).copy_from(&j[0]);
        b.fixed_view_mut::<3, 3>(3, 6).copy_from(&(-j[2]));
        let b_a = SMatrix::<f64, 6, 3>::from_fn(|i, j| b[(i, [1, 4, 7][j])]);
        let b_p = Matrix6::from_fn(|i, j| b[(i, [0, 2, 3, 5, 6, 8][j])]);
        (b_a, b_p)
    }

    /// (4) tau_c identity (5.36)-(5.37): with passive damping, friction and stiffness and no
    /// gravity, wall or active friction, the plant's tau_g = J_a^-T (M Xddot + h) equals
    /// tau - B_a^T B_p^-T tau_p along a trajectory, with B from the legs' Jacobians (5.26).
    /// The velocity closure B qdot_c = 0 holds along it too.
    #[test]
    fn active_force_sensor_is_the_closed_chain_force() {
        let p = RprParameters {
            passive_damping: 0.5,
            passive_friction: 0.3,
            coulomb_velocity: 0.05,
            passive_stiffness: 20.0,
            ..Default::default()
        };
        let mut s = RprState { x: home(), xdot: Vector3::new(0.2, -0.1, 0.8) };
        let q_a0 = pose(&p, &home()).unwrap().q_a(&p);
        let mut worst = 0f64;
        let dt = 1e-3;
        let mut tau = Vector3::zeros();
        for k in 0..3000 {
            let t = k as f64 * dt;
            let m = measure(&p, &s, &tau).unwrap();
            let q = pose(&p, &s.x).unwrap();
            let (b_a, b_p) = closure_matrices(&p, &q);
            let lu = b_p.transpose().lu();
            let y = lu.solve(&m.tau_p).expect("B_p regular near home");
            let reference = tau - b_a.transpose() * y;
            let size = scale(m.tau_g.as_slice(), reference.as_slice()).max(m.tau_p.amax());
            let err = (m.tau_g - reference).amax() / size;
            worst = worst.max(err);
            assert!(err < 1e-9, "t = {t}: {} {reference} ({err:e})", m.tau_g);
            // the closure: B_a qdot_a + B_p qdot_p = 0
            let closure = b_a * m.qdot_a + b_p * (q.passive_jacobian() * s.xdot);
            assert!(closure.amax() < 1e-12 * (1.0 + s.xdot.amax()), "{closure}");
            // a PD about the home pose, with a multisine on top: the forces of the next step
            let wave = Vector3::new(20.0 * (3.0 * t).sin(), -15.0 * (2.0 * t).cos(), 10.0 * (5.0 * t).sin());
            tau = 400.0 * (q_a0 - m.q_a) - 20.0 * m.qdot_a + wave;
            s = integrate(&p, &s, &tau, dt, DEFAULT_MAX_SUBSTEP).unwrap();
        }
        assert!(s.xdot.amax() > 0.01, "the platform moved");
        println!("tau_c against tau - B_a^T B_p^-T tau_p: worst relative error {worst:e}");
    }

    /// tau_g's sign convention: a platform held still against gravity and the springs reads 0.
    #[test]
    fn platform_held_against_gravity_reads_zero() {
        let mut r = Rng::new(4);
        for _ in 0..200 {
            let mut p = r.params();
            p.gravity = [r.uniform(-3.0, 3.0), -9.81];
            p.passive_stiffness = r.uniform(0.0, 20.0);
            let (q, _) = r.state(&p);
            let ja_t = q.active_jacobian().transpose();
            let q_rest = rigid_body(&p, &q.x, &Vector3::zeros()).unwrap().gravity
                + q.passive_jacobian().transpose() * passive_torque(&p, &q, &Vector3::zeros());
            let hold = -ja_t.try_inverse().unwrap() * q_rest;
            let m = measure(&p, &RprState { x: q.x, xdot: Vector3::zeros() }, &hold).unwrap();
            assert!(m.xddot.amax() < 1e-10 * (1.0 + hold.amax()), "{}", m.xddot);
            assert!(m.tau_g.amax() < 1e-10 * (1.0 + hold.amax()), "{}", m.tau_g);
        }
    }

    /// (5) The closed-form inverse kinematics round trip through each leg's (5.26), and J_a,
    /// G_p and Jdot_a Xdot against central differences.
    #[test]
    fn inverse_kinematics_round_trip_and_jacobians() {
        let mut r = Rng::new(5);
        let e = 1e-6;
        for _ in 0..500 {
            let p = r.params();
            let (q, xd) = r.state(&p);
            let x = q.x;
            let qa = q.q_a(&p);
            for (k, l) in q.legs.iter().enumerate() {
                assert!(l.psi > -PI && l.psi <= PI);
                let back = leg_forward_kinematics(&p, k, l.theta, qa[k], l.psi);
                assert!((back.xy() - x.xy()).amax() < 1e-12, "leg {k}: {back} {x}");
                assert!(wrap_angle(back[2] - x[2]).abs() < 1e-12, "leg {k}: {back} {x}");
            }
            let mut ja = Matrix3::zeros();
            let mut gp = Matrix6x3::zeros();
            for i in 0..3 {
                let dx = Vector3::from_fn(|j, _| if i == j { e } else { 0.0 });
                let (plus, minus) = (pose(&p, &(x + dx)).unwrap(), pose(&p, &(x - dx)).unwrap());
                ja.set_column(i, &((plus.q_a(&p) - minus.q_a(&p)) / (2.0 * e)));
                let dq = (plus.q_p() - minus.q_p()).map(wrap_angle);
                gp.set_column(i, &(dq / (2.0 * e)));
            }
            assert!(close(q.active_jacobian().as_slice(), ja.as_slice(), 1e-8), "{} {ja}", q.active_jacobian());
            assert!(close(q.passive_jacobian().as_slice(), gp.as_slice(), 1e-8), "{} {gp}", q.passive_jacobian());
            // qddot_a - J_a Xddot = Jdot_a Xdot
            let m = measure(&p, &RprState { x, xdot: xd }, &Vector3::zeros()).unwrap();
            let jdot = (pose(&p, &(x + e * xd)).unwrap().active_jacobian() - pose(&p, &(x - e * xd)).unwrap().active_jacobian())
                / (2.0 * e);
            let bias = m.qddot_a - q.active_jacobian() * m.xddot;
            assert!(close(bias.as_slice(), (jdot * xd).as_slice(), 1e-7), "{bias} {}", jdot * xd);
            assert!(close(m.qdot_a.as_slice(), (ja * xd).as_slice(), 1e-8));
        }
    }

    /// (6) The payload is a point mass at E: M gains diag(m, m, 0), gravity m g; a heavier
    /// platform accelerates less under the same actuator forces (the work rate Q . Xddot =
    /// Q^T M^-1 Q falls, and from rest the platform travels less); the load change scales the
    /// platform with the payload.
    #[test]
    fn payload_and_load_make_the_platform_heavier() {
        let mut r = Rng::new(6);
        for _ in 0..300 {
            let mut p = r.params();
            p.payload_mass = 0.0;
            let m = r.uniform(0.1, 3.0);
            let loaded = RprParameters { payload_mass: m, ..p.clone() };
            let (q, xd) = r.state(&p);
            let (bare, heavy) = (rigid_body(&p, &q.x, &xd).unwrap(), rigid_body(&loaded, &q.x, &xd).unwrap());
            let diff = heavy.mass_matrix - bare.mass_matrix;
            assert!(close(diff.as_slice(), Matrix3::from_diagonal(&Vector3::new(m, m, 0.0)).as_slice(), 1e-12), "{diff}");
            let g = Vector3::new(m * p.gravity[0], m * p.gravity[1], 0.0);
            assert!(close((heavy.gravity - bare.gravity).as_slice(), g.as_slice(), 1e-12));
            assert_eq!(heavy.h, bare.h, "a point mass at E adds no velocity product");
            // as a heavier platform
            let same = RprParameters { platform_mass: p.platform_mass + m, ..p.clone() };
            assert!(close(rigid_body(&same, &q.x, &xd).unwrap().mass_matrix.as_slice(), heavy.mass_matrix.as_slice(), 1e-14));
            // under the same forces, at rest without gravity: less work rate
            let p0 = RprParameters { gravity: [0.0, 0.0], ..p.clone() };
            let l0 = RprParameters { gravity: [0.0, 0.0], ..loaded.clone() };
            let tau = r.vec3(-20.0, 20.0);
            let (a, b) =
                (evaluate(&p0, &q.x, &Vector3::zeros(), &tau).unwrap(), evaluate(&l0, &q.x, &Vector3::zeros(), &tau).unwrap());
            assert_eq!(a.force, b.force);
            assert!(b.force.dot(&b.xddot) < a.force.dot(&a.xddot), "{} {}", a.xddot, b.xddot);
            // the load change
            let mut scaled = loaded.clone();
            scaled.scale_platform(2.5);
            assert_eq!(scaled.platform_total_mass(), 2.5 * p.platform_mass + 2.5 * m);
            assert_eq!(scaled.platform_inertia, 2.5 * p.platform_inertia);
        }
        // from rest under the same constant forces, a 2 kg payload makes the platform go less far
        let p = RprParameters::default();
        let travel = |p: &RprParameters| {
            let mut s = RprState { x: home(), xdot: Vector3::zeros() };
            for _ in 0..200 {
                s = integrate(p, &s, &Vector3::new(20.0, -10.0, 0.0), 1e-3, 1e-4).unwrap();
            }
            (s.x.xy() - home().xy()).norm()
        };
        let (light, heavy) = (travel(&p), travel(&RprParameters { payload_mass: 2.0, ..p.clone() }));
        assert!(heavy < 0.75 * light && heavy > 0.0, "{light} {heavy}");
    }

    /// (7) The wall's law (pushes out along its normal, never pulls), and a platform driven
    /// into the wall by a joint-space PD stops at it, the wall pushing back with the force
    /// the actuators push with.
    #[test]
    fn wall_pushes_back() {
        let mut r = Rng::new(7);
        let mut inside = 0;
        for _ in 0..2000 {
            let p0 = r.params();
            let (q, xd) = r.state(&p0);
            let a = r.uniform(0.0, TAU);
            let n = Vector2::new(a.cos(), a.sin());
            let d = r.uniform(-0.1, 0.1);
            let (k, c) = (r.uniform(0.0, 1e4), r.uniform(0.0, 100.0));
            let wall = Wall { normal: [2.0 * n.x, 2.0 * n.y], offset: n.dot(&q.x.xy()) - d, stiffness: k, damping: c };
            let p = RprParameters { wall: Some(wall), ..p0.clone() }.normalized();
            let f = contact_force(&p, &q.x, &xd);
            assert_eq!(contact_force(&p0, &q.x, &xd), Vector3::zeros(), "no wall, no force");
            assert_eq!(f[2], 0.0, "no moment about E");
            let f2 = f.xy();
            if d <= 0.0 {
                assert_eq!(f, Vector3::zeros(), "outside the wall");
            } else {
                inside += 1;
                assert!(n.dot(&f2) <= 0.0, "pulls: {f}");
                assert!((f2 - n * n.dot(&f2)).amax() < 1e-12, "not along the normal");
                let rate = n.dot(&xd.xy());
                let expected = (k * d + c * rate).max(0.0);
                assert!((-n.dot(&f2) - expected).abs() <= 1e-10 * expected.max(1.0));
            }
        }
        assert!(inside > 500);

        // a PD in the legs toward a pose 5 cm beyond the wall x = 1.02
        let p = RprParameters {
            wall: Some(Wall { normal: [1.0, 0.0], offset: 1.02, stiffness: 1e4, damping: 50.0 }),
            passive_damping: 0.5,
            ..Default::default()
        };
        let target = pose(&p, &Vector3::new(1.07, HOME[1], 0.0)).unwrap().q_a(&p);
        let (kp, kd) = (2000.0, 100.0);
        let drive = |p: &RprParameters| {
            let mut s = RprState { x: home(), xdot: Vector3::zeros() };
            let mut tau = Vector3::zeros();
            let mut max_x = 0f64;
            for _ in 0..3000 {
                let m = measure(p, &s, &tau).unwrap();
                tau = kp * (target - m.q_a) - kd * m.qdot_a;
                s = integrate(p, &s, &tau, 1e-3, 1e-4).unwrap();
                max_x = max_x.max(s.x[0]);
            }
            (s, tau, max_x)
        };
        let (free, _, _) = drive(&RprParameters { wall: None, ..p.clone() });
        assert!((free.x[0] - 1.07).abs() < 1e-3, "without the wall the PD reaches its target: {}", free.x);
        let (s, tau, max_x) = drive(&p);
        let m = measure(&p, &s, &tau).unwrap();
        assert!(m.f[0] < -10.0, "the wall pushes back: {}", m.f);
        // at rest in the wall, its spring alone: d = -f_x / k; short of the target by far
        assert!(((s.x[0] - 1.02) - (-m.f[0] / 1e4)).abs() < 1e-6, "x = {}, f = {}", s.x, m.f);
        assert!(s.x[0] < 1.035 && max_x < 1.045, "the wall stops the platform: x = {}, at most {max_x}", s.x[0]);
        // at rest: the wall's force balances the actuators' (J_a^T tau + G_p^T tau_p + f = 0)
        let q = pose(&p, &s.x).unwrap();
        let balance = q.active_jacobian().transpose() * tau + m.f + q.passive_jacobian().transpose() * m.tau_p;
        assert!(balance.amax() < 1e-3 * m.f.amax(), "{balance} (f = {})", m.f);
    }

    /// (8) A type II singularity, a leg of length 0 and a non-finite pose are refused with a
    /// message, and a run started there fails instead of producing NaN.
    #[test]
    fn singular_pose_and_zero_leg_refused() {
        let p = RprParameters::default();
        // every leg line through E: B_k, P_k and E aligned at phi = -pi/6 (and 5 pi/6)
        for phi in [-PI / 6.0, 5.0 * PI / 6.0] {
            let x = Vector3::new(HOME[0], HOME[1], phi);
            let err = pose(&p, &x).unwrap_err();
            assert!(matches!(err, PoseError::Singular { .. }), "{err}");
            let msg = err.to_string();
            assert!(msg.contains("type II singularity") && msg.contains("det J_a"), "{msg}");
            let s = RprState { x, xdot: Vector3::zeros() };
            assert!(integrate(&p, &s, &Vector3::zeros(), 1e-3, 1e-4).is_err());
            assert!(measure(&p, &s, &Vector3::zeros()).is_err());
            // next to it, the determinant is small but the pose is evaluated
            let near = pose(&p, &Vector3::new(HOME[0], HOME[1], phi + 1e-3)).unwrap();
            assert!(near.det.abs() < 1e-2);
        }
        // P_1 on B_1
        let b1 = p.attachment(0);
        let x = Vector3::new(p.base_x[0] - b1.x, p.base_y[0] - b1.y, 0.0);
        let err = pose(&p, &x).unwrap_err();
        assert!(matches!(err, PoseError::LegLength { leg: 1, .. }), "{err}");
        assert!(err.to_string().contains("leg 1 has length 0"), "{err}");
        assert!(matches!(pose(&p, &Vector3::new(f64::NAN, 0.0, 0.0)), Err(PoseError::NotFinite { .. })));
        let s = RprState { x: home(), xdot: Vector3::new(0.0, f64::INFINITY, 0.0) };
        assert!(matches!(measure(&p, &s, &Vector3::zeros()), Err(PoseError::NotFinite { .. })));
    }

    #[test]
    fn integrate_substeps() {
        let p = RprParameters { passive_stiffness: 20.0, gravity: [0.0, -9.81], ..Default::default() };
        let s0 = RprState { x: home(), xdot: Vector3::new(0.3, -0.2, 1.0) };
        let tau = Vector3::new(5.0, -3.0, 2.0);
        // 1 ms in 0.1 ms substeps is exactly 10 RK4 steps of 0.1 ms
        let mut s = s0;
        for _ in 0..10 {
            s = rk4_step(&p, &s, &tau, 1e-4).unwrap();
        }
        assert_eq!(integrate(&p, &s0, &tau, 1e-3, 1e-4).unwrap(), s);
        assert_eq!(integrate(&p, &s0, &tau, 0.0, 1e-4).unwrap(), s0);
        assert_eq!(integrate(&p, &s0, &tau, 1e-3, 0.0).unwrap(), rk4_step(&p, &s0, &tau, 1e-3).unwrap());
        // fourth order: halving the substep cuts the error ~16x (measured 20, 18.5 and 17.3 from
        // 5 ms down to 0.625 ms)
        let reference = integrate(&p, &s0, &tau, 0.5, 1e-5).unwrap();
        let err = |h| (integrate(&p, &s0, &tau, 0.5, h).unwrap().x - reference.x).amax();
        let ratio = err(0.0025) / err(0.00125);
        assert!((12.0..20.0).contains(&ratio), "{ratio}");
    }

    #[test]
    fn validate_rejects_bad_values() {
        assert_eq!(RprParameters::default().validate(), Ok(()));
        let wall = Wall { normal: [0.0, 2.0], offset: 1.0, stiffness: 1.0, damping: 1.0 };
        let ok = RprParameters { wall: Some(wall), ..Default::default() };
        assert_eq!(ok.validate(), Ok(()));
        assert_eq!(ok.normalized().wall.unwrap().normal, [0.0, 1.0]);
        type Edit = fn(&mut RprParameters);
        let bad: [(&str, Edit); 24] = [
            ("base_x[2]", |p| p.base_x[1] = f64::NAN),
            ("base_y[3]", |p| p.base_y[2] = f64::INFINITY),
            ("platform_radius", |p| p.platform_radius = 0.0),
            ("platform_angles[1]", |p| p.platform_angles[0] = f64::NAN),
            ("cylinder_offset", |p| p.cylinder_offset = f64::NAN),
            ("rod_offset", |p| p.rod_offset = f64::INFINITY),
            ("cylinder_mass", |p| p.cylinder_mass = -1.0),
            ("cylinder_com", |p| p.cylinder_com = f64::NAN),
            ("cylinder_inertia", |p| p.cylinder_inertia = -0.1),
            ("rod_mass", |p| p.rod_mass = -1.0),
            ("rod_com", |p| p.rod_com = f64::NAN),
            ("rod_inertia", |p| p.rod_inertia = -1.0),
            ("platform_mass", |p| p.platform_mass = 0.0),
            ("platform_inertia", |p| p.platform_inertia = -1.0),
            ("payload_mass", |p| p.payload_mass = -1e-3),
            ("gravity[2]", |p| p.gravity[1] = f64::NAN),
            ("active_damping", |p| p.active_damping = -1.0),
            ("passive_damping", |p| p.passive_damping = -1.0),
            ("passive_friction", |p| p.passive_friction = -1.0),
            ("coulomb_velocity", |p| p.coulomb_velocity = 0.0),
            ("passive_stiffness", |p| p.passive_stiffness = -1.0),
            ("wall_normal", |p| p.wall.as_mut().unwrap().normal = [0.0, 0.0]),
            ("wall_stiffness", |p| p.wall.as_mut().unwrap().stiffness = -1.0),
            ("wall_damping", |p| p.wall.as_mut().unwrap().damping = -1.0),
        ];
        for (name, edit) in bad {
            let mut p = ok.clone();
            edit(&mut p);
            let msg = p.validate().expect_err(name).to_string();
            assert!(msg.contains(name), "{name}: {msg}");
        }
        // massless legs and centres of mass behind the joints are fine
        let p = RprParameters { cylinder_mass: 0.0, rod_mass: 0.0, rod_inertia: 0.0, rod_com: -0.1, ..Default::default() };
        assert_eq!(p.validate(), Ok(()));
    }
}
