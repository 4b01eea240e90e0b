//! Rigid-body dynamics of the planar 2R arm (thesis Section 6.2).
//!
//! Two links in the x-y plane of the base frame, both joints revolute about z, joint angles
//! `q1` (absolute) and `q2` (relative to link 1). Link `i` has length `l_i`, mass `m_i`, centre
//! of mass at distance `c_i` from its joint along the link, and inertia `I_i` about its centre of
//! mass. An optional point payload `m_p` sits at the tip of link 2 (the end-effector).
//!
//! Equation of motion (all generalized forces are forces ON the joints, positive along q):
//!
//! ```text
//! M(q) qdd + C(q, qdot) qdot = tau + tau_grav(q) + tau_fric(qdot) + J(q)^T f_contact(q, qdot)
//! ```
//!
//! with `tau_grav = -dV/dq`. The payload is folded into link 2 exactly: its mass, first moment
//! and second moment about joint 2 become `M2 = m2 + m_p`, `s2 = m2 c2 + m_p l2`,
//! `J2 = I2 + m2 c2^2 + m_p l2^2`, which is the same as adding `m_p J_tip^T J_tip` to M(q) and
//! `J_tip^T (0, -m_p g)` to the gravity torque (both checked in the tests). Written with these
//! moments (`s1 = m1 c1`, `J1 = I1 + m1 c1^2`):
//!
//! ```text
//! M11 = J1 + J2 + M2 l1^2 + 2 l1 s2 cos q2,   M12 = J2 + l1 s2 cos q2,   M22 = J2
//! C qdot = h (-(2 qd1 qd2 + qd2^2), qd1^2),   h = l1 s2 sin q2
//! V = g ((s1 + M2 l1) sin q1 + s2 sin(q1 + q2))          (gravity along -y of the base frame)
//! ```
//!
//! Integration is a hand-written fixed-step classical Runge-Kutta (RK4) with the torque held
//! over the step (zero-order hold, the FMI co-simulation convention). Reasons: it allocates
//! nothing (everything is a stack `Vector2`), it is deterministic (same inputs, same bits, no
//! step-size control that depends on tolerances or history), and its error is known: local
//! error O(h^5), global O(h^4), so the energy drift over a horizon T is bounded by
//! `K T h^4` for smooth dynamics (K depends on the speed of the motion). RK4 is not
//! symplectic, so the drift is secular. Measured relative energy drift over 10 s from
//! q = (0.3, 0.8), qdot = (1, -2) rad/s, no torque (tests `energy_conserved_*`):
//!
//! | max_substep | default arm | gravity 9.81 + payload 0.5 kg | gravity + floor y = -1, k = 1e4 N/m, no damping |
//! |---|---|---|---|
//! | 1e-3 s | 1.5e-12 | 8.6e-8  | 6.5e-3 |
//! | 2e-4 s |         | 1.5e-10 | 2.8e-4 |
//! | 1e-4 s (default) | 4.6e-14 | 9.7e-12 | 3.2e-5 |
//!
//! The contact force is only continuous (its derivative jumps at first contact), so accuracy
//! drops to low order at each contact onset; stiff walls need `max_substep << sqrt(m_eff / k)`.

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Default largest RK4 substep (s): energy drift below 1e-11 relative over 10 s with and
/// without gravity (table in the module doc); 10 substeps per 1 ms communication step.
pub const DEFAULT_MAX_SUBSTEP: f64 = 1e-4;

/// The contact wall ([`urdf_arm::wall::Wall`], shared with the 3-RPR plant) touches the
/// end-effector. [`ArmParameters::normalized`] stores its unit normal.
pub use urdf_arm::wall::Wall;

/// Physical parameters of the arm. [`Default`] is the thesis arm (Section 6.2): uniform rods
/// of 1 m and 1 kg, no payload, gravity, friction or wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmParameters {
    /// m, > 0
    pub link_length: [f64; 2],
    /// kg, > 0
    pub link_mass: [f64; 2],
    /// m, distance from the link's joint to its centre of mass along the link; any finite
    /// value (0 or negative: the centre of mass is on or behind the joint axis).
    pub com_distance: [f64; 2],
    /// kg m^2, about each link's centre of mass (z axis), > 0
    pub link_inertia: [f64; 2],
    /// kg, point mass at the end-effector (tip of link 2), >= 0
    pub payload_mass: f64,
    /// m/s^2 acting along -y of the base frame (vertical plane); 0 = horizontal plane.
    pub gravity: f64,
    /// N m s/rad, >= 0: torque `-b qdot`
    pub viscous_friction: [f64; 2],
    /// N m, >= 0: smoothed Coulomb torque `-Fc tanh(qdot / coulomb_velocity)`
    pub coulomb_friction: [f64; 2],
    /// rad/s, > 0: velocity scale of the tanh smoothing (76 % of Fc at qdot = v, 99.9 % at 4 v)
    pub coulomb_velocity: f64,
    pub wall: Option<Wall>,
}

impl Default for ArmParameters {
    fn default() -> Self {
        Self {
            link_length: [1.0, 1.0],
            link_mass: [1.0, 1.0],
            com_distance: [0.5, 0.5],
            link_inertia: [1.0 / 12.0, 1.0 / 12.0],
            payload_mass: 0.0,
            gravity: 0.0,
            viscous_friction: [0.0, 0.0],
            coulomb_friction: [0.0, 0.0],
            coulomb_velocity: 0.01,
            wall: None,
        }
    }
}

/// A rejected parameter; `name` is the FMU variable name (e.g. `link_mass[2]`).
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

impl ArmParameters {
    /// Checks every parameter (finite; lengths, masses, inertias, coulomb_velocity > 0;
    /// payload, friction, wall stiffness and damping >= 0; wall normal nonzero).
    pub fn validate(&self) -> Result<(), ParameterError> {
        use ParameterError::*;
        let finite = |name, value: f64| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(NotFinite { name, value })
            }
        };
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
        pos("link_length[1]", self.link_length[0])?;
        pos("link_length[2]", self.link_length[1])?;
        pos("link_mass[1]", self.link_mass[0])?;
        pos("link_mass[2]", self.link_mass[1])?;
        finite("com_distance[1]", self.com_distance[0])?;
        finite("com_distance[2]", self.com_distance[1])?;
        pos("link_inertia[1]", self.link_inertia[0])?;
        pos("link_inertia[2]", self.link_inertia[1])?;
        nonneg("payload_mass", self.payload_mass)?;
        finite("gravity", self.gravity)?;
        nonneg("viscous_friction[1]", self.viscous_friction[0])?;
        nonneg("viscous_friction[2]", self.viscous_friction[1])?;
        nonneg("coulomb_friction[1]", self.coulomb_friction[0])?;
        nonneg("coulomb_friction[2]", self.coulomb_friction[1])?;
        pos("coulomb_velocity", self.coulomb_velocity)?;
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
}

/// Joint positions (rad) and velocities (rad/s). Serialized as `{q: [..], qdot: [..]}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "StateRepr", into = "StateRepr")]
pub struct ArmState {
    pub q: Vector2<f64>,
    pub qdot: Vector2<f64>,
}

// Serde proxy, so that nalgebra's `serde-serialize` feature is not needed.
#[derive(Serialize, Deserialize)]
struct StateRepr {
    q: [f64; 2],
    qdot: [f64; 2],
}
impl From<StateRepr> for ArmState {
    fn from(s: StateRepr) -> Self {
        Self { q: s.q.into(), qdot: s.qdot.into() }
    }
}
impl From<ArmState> for StateRepr {
    fn from(s: ArmState) -> Self {
        Self { q: s.q.into(), qdot: s.qdot.into() }
    }
}

/// Lumped inertial moments, payload folded into link 2 (see the module doc).
struct Moments {
    l1: f64,
    /// m1 c1
    s1: f64,
    /// I1 + m1 c1^2 (about joint 1)
    j1: f64,
    /// m2 + m_p
    m2: f64,
    /// m2 c2 + m_p l2
    s2: f64,
    /// I2 + m2 c2^2 + m_p l2^2 (about joint 2)
    j2: f64,
}

fn moments(p: &ArmParameters) -> Moments {
    let [l1, l2] = p.link_length;
    let [m1, m2] = p.link_mass;
    let [c1, c2] = p.com_distance;
    let [i1, i2] = p.link_inertia;
    let mp = p.payload_mass;
    Moments { l1, s1: m1 * c1, j1: i1 + m1 * c1 * c1, m2: m2 + mp, s2: m2 * c2 + mp * l2, j2: i2 + m2 * c2 * c2 + mp * l2 * l2 }
}

/// Joint-space inertia matrix M(q), symmetric positive definite.
pub fn mass_matrix(p: &ArmParameters, q: &Vector2<f64>) -> Matrix2<f64> {
    let k = moments(p);
    let b = k.l1 * k.s2 * q[1].cos();
    let m11 = k.j1 + k.j2 + k.m2 * k.l1 * k.l1 + 2.0 * b;
    let m12 = k.j2 + b;
    Matrix2::new(m11, m12, m12, k.j2)
}

/// Coriolis matrix C(q, qdot) from the Christoffel symbols of M, so that `Mdot - 2C` is
/// skew-symmetric: `C = h [[-qd2, -(qd1 + qd2)], [qd1, 0]]`, `h = l1 s2 sin q2`.
pub fn coriolis_matrix(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>) -> Matrix2<f64> {
    let k = moments(p);
    let h = k.l1 * k.s2 * q[1].sin();
    Matrix2::new(-h * qdot[1], -h * (qdot[0] + qdot[1]), h * qdot[0], 0.0)
}

/// Coriolis and centrifugal vector C(q, qdot) qdot.
pub fn coriolis(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>) -> Vector2<f64> {
    let k = moments(p);
    let h = k.l1 * k.s2 * q[1].sin();
    Vector2::new(-h * (2.0 * qdot[0] * qdot[1] + qdot[1] * qdot[1]), h * qdot[0] * qdot[0])
}

/// Generalized force of gravity ON the joints, `-dV/dq` (zero when `gravity` = 0).
pub fn gravity_torque(p: &ArmParameters, q: &Vector2<f64>) -> Vector2<f64> {
    let k = moments(p);
    let g = p.gravity;
    let c12 = (q[0] + q[1]).cos();
    let t2 = -g * k.s2 * c12;
    Vector2::new(-g * (k.s1 + k.m2 * k.l1) * q[0].cos() + t2, t2)
}

/// Generalized force of friction ON the joints: `-b qdot - Fc tanh(qdot / v)` per joint
/// (viscous plus Coulomb smoothed by tanh with velocity scale `v = coulomb_velocity`).
pub fn friction_torque(p: &ArmParameters, qdot: &Vector2<f64>) -> Vector2<f64> {
    let f = |i: usize| -p.viscous_friction[i] * qdot[i] - p.coulomb_friction[i] * (qdot[i] / p.coulomb_velocity).tanh();
    Vector2::new(f(0), f(1))
}

/// End-effector position F(q) in the base frame (thesis, equation above (6.8)).
pub fn forward_kinematics(p: &ArmParameters, q: &Vector2<f64>) -> Vector2<f64> {
    let [l1, l2] = p.link_length;
    let q12 = q[0] + q[1];
    Vector2::new(l1 * q[0].cos() + l2 * q12.cos(), l1 * q[0].sin() + l2 * q12.sin())
}

/// End-effector Jacobian J(q) = dF/dq, thesis (6.8).
pub fn jacobian(p: &ArmParameters, q: &Vector2<f64>) -> Matrix2<f64> {
    let [l1, l2] = p.link_length;
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    Matrix2::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)
}

/// Time derivative of the Jacobian, thesis (6.9)-(6.11).
pub fn jacobian_dot(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>) -> Matrix2<f64> {
    let [l1, l2] = p.link_length;
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    let (w1, w12) = (qdot[0], qdot[0] + qdot[1]);
    Matrix2::new(-l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12, -l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12)
}

/// Force the wall exerts ON the end-effector (base frame, N); zero without a wall or out of
/// contact. See [`Wall`] for the law; it is unilateral (`normal . f <= 0` always).
pub fn contact_force(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>) -> Vector2<f64> {
    match &p.wall {
        Some(w) => w.force(&forward_kinematics(p, q), &(jacobian(p, q) * qdot)),
        None => Vector2::zeros(),
    }
}

/// Total generalized force acting on the joints apart from inertia:
/// `tau + tau_grav + tau_fric + J^T f_contact`.
fn applied_torque(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>, tau: &Vector2<f64>) -> Vector2<f64> {
    let mut t = tau + gravity_torque(p, q) + friction_torque(p, qdot);
    if p.wall.is_some() {
        t += jacobian(p, q).transpose() * contact_force(p, q, qdot);
    }
    t
}

/// Joint accelerations from `M qdd + C qdot = tau + tau_grav + tau_fric + J^T f_contact`
/// (M solved in closed form; det M = M11 M22 - M12^2 > 0).
pub fn acceleration(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>, tau: &Vector2<f64>) -> Vector2<f64> {
    let m = mass_matrix(p, q);
    let r = applied_torque(p, q, qdot, tau) - coriolis(p, q, qdot);
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    Vector2::new((m[(1, 1)] * r[0] - m[(0, 1)] * r[1]) / det, (m[(0, 0)] * r[1] - m[(1, 0)] * r[0]) / det)
}

/// What ideal joint-torque sensors read: the net generalized force on the joints,
/// `tau + tau_grav + tau_fric + J^T f_contact`, which equals `M(q) qdd + C(q, qdot) qdot`.
/// Sign convention: positive along q, forces ON the links; gravity enters as `tau_grav = -dV/dq`
/// (so an arm held still against gravity, `tau = -tau_grav`, reads zero), and a wall pushing
/// the end-effector back enters through `J^T f`. This is the FMU output `tau_g`.
pub fn joint_torque_sensor(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>, tau: &Vector2<f64>) -> Vector2<f64> {
    applied_torque(p, q, qdot, tau)
}

/// Kinetic energy `qdot^T M(q) qdot / 2` (J).
pub fn kinetic_energy(p: &ArmParameters, q: &Vector2<f64>, qdot: &Vector2<f64>) -> f64 {
    0.5 * qdot.dot(&(mass_matrix(p, q) * qdot))
}

/// Potential energy (J): gravity `V(q)` (zero at y = 0 of the base frame for every mass),
/// plus the elastic energy of the wall spring `stiffness d^2 / 2` while in contact (d > 0).
/// With zero wall damping, no friction and no torque, kinetic + potential is conserved.
pub fn potential_energy(p: &ArmParameters, q: &Vector2<f64>) -> f64 {
    let k = moments(p);
    let v_grav = p.gravity * ((k.s1 + k.m2 * k.l1) * q[0].sin() + k.s2 * (q[0] + q[1]).sin());
    let v_wall = p.wall.as_ref().map_or(0.0, |w| w.energy(&forward_kinematics(p, q)));
    v_grav + v_wall
}

/// One classical RK4 step of length `h` with the torque held constant over the step.
pub fn rk4_step(p: &ArmParameters, state: &ArmState, tau: &Vector2<f64>, h: f64) -> ArmState {
    let f = |q: &Vector2<f64>, v: &Vector2<f64>| (*v, acceleration(p, q, v, tau));
    let (q, v) = (state.q, state.qdot);
    let (k1q, k1v) = f(&q, &v);
    let (k2q, k2v) = f(&(q + 0.5 * h * k1q), &(v + 0.5 * h * k1v));
    let (k3q, k3v) = f(&(q + 0.5 * h * k2q), &(v + 0.5 * h * k2v));
    let (k4q, k4v) = f(&(q + h * k3q), &(v + h * k3v));
    ArmState { q: q + h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q), qdot: v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v) }
}

pub use urdf_arm::substeps;

/// Advances the state by `dt` with [`substeps`] equal RK4 substeps, torque held. No
/// allocation. `dt <= 0` (or NaN) returns the state unchanged; a `max_substep` that is not
/// positive and finite means a single step of `dt`. The caller (FMU) must validate
/// `max_substep` and bound the step count.
pub fn integrate(p: &ArmParameters, state: &ArmState, tau: &Vector2<f64>, dt: f64, max_substep: f64) -> ArmState {
    if dt.is_nan() || dt <= 0.0 {
        return *state;
    }
    let n = substeps(dt, max_substep) as u64;
    let h = dt / n as f64;
    let mut s = *state;
    for _ in 0..n {
        s = rk4_step(p, &s, tau, h);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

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
        fn vec2(&mut self, a: f64, b: f64) -> Vector2<f64> {
            Vector2::new(self.uniform(a, b), self.uniform(a, b))
        }
        fn params(&mut self) -> ArmParameters {
            let l = [self.uniform(0.3, 1.5), self.uniform(0.3, 1.5)];
            let m = [self.uniform(0.5, 3.0), self.uniform(0.5, 3.0)];
            ArmParameters {
                link_length: l,
                link_mass: m,
                com_distance: [self.uniform(0.1, 0.9) * l[0], self.uniform(0.1, 0.9) * l[1]],
                link_inertia: [m[0] * l[0] * l[0] * self.uniform(0.02, 0.2), m[1] * l[1] * l[1] * self.uniform(0.02, 0.2)],
                payload_mass: if self.uniform(0.0, 1.0) < 0.5 { 0.0 } else { self.uniform(0.0, 2.0) },
                gravity: if self.uniform(0.0, 1.0) < 0.5 { 0.0 } else { 9.81 },
                ..Default::default()
            }
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
    }
    fn close_v(a: &Vector2<f64>, b: &Vector2<f64>, tol: f64) -> bool {
        (a - b).amax() <= tol * 1f64.max(a.amax()).max(b.amax())
    }
    fn close_m(a: &Matrix2<f64>, b: &Matrix2<f64>, tol: f64) -> bool {
        (a - b).amax() <= tol * 1f64.max(a.amax()).max(b.amax())
    }

    #[test]
    fn mass_matrix_symmetric_positive_definite() {
        let mut r = Rng::new(1);
        for _ in 0..1000 {
            let p = r.params();
            let m = mass_matrix(&p, &r.vec2(-10.0, 10.0));
            assert_eq!(m[(0, 1)], m[(1, 0)]);
            assert!(m[(0, 0)] > 0.0 && m.determinant() > 0.0, "{m}");
        }
    }

    /// Default arm at q = 0, by hand: J1 = J2 = 1/3, M2 l1^2 = 1, 2 l1 s2 = 1.
    #[test]
    fn default_arm_values() {
        let p = ArmParameters::default();
        let m = mass_matrix(&p, &Vector2::zeros());
        assert!(close_m(&m, &Matrix2::new(8.0 / 3.0, 5.0 / 6.0, 5.0 / 6.0, 1.0 / 3.0), 1e-15));
        assert!(close_v(&forward_kinematics(&p, &Vector2::zeros()), &Vector2::new(2.0, 0.0), 1e-15));
        assert_eq!(gravity_torque(&p, &Vector2::new(0.3, 0.2)), Vector2::zeros());
    }

    /// Mdot - 2C skew-symmetric, Mdot by central differences along qdot; and C qdot equals the
    /// Christoffel form c_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) qd_j qd_k built from M alone.
    #[test]
    fn coriolis_from_mass_matrix() {
        let mut r = Rng::new(2);
        let e = 1e-6;
        for _ in 0..200 {
            let p = r.params();
            let (q, qd) = (r.vec2(-4.0, 4.0), r.vec2(-3.0, 3.0));
            let mdot = (mass_matrix(&p, &(q + e * qd)) - mass_matrix(&p, &(q - e * qd))) / (2.0 * e);
            let c = coriolis_matrix(&p, &q, &qd);
            let s = mdot - 2.0 * c;
            assert!((s + s.transpose()).amax() <= 1e-7 * 1f64.max(mdot.amax()), "{s}");
            assert!(close_v(&(c * qd), &coriolis(&p, &q, &qd), 1e-14));
            let dm = |k: usize| {
                let mut dq = Vector2::zeros();
                dq[k] = e;
                (mass_matrix(&p, &(q + dq)) - mass_matrix(&p, &(q - dq))) / (2.0 * e)
            };
            let d = [dm(0), dm(1)];
            let mut cv = Vector2::zeros();
            for i in 0..2 {
                for j in 0..2 {
                    for k in 0..2 {
                        cv[i] += (d[k][(i, j)] - 0.5 * d[i][(j, k)]) * qd[j] * qd[k];
                    }
                }
            }
            assert!(close_v(&cv, &coriolis(&p, &q, &qd), 1e-7), "{cv} {}", coriolis(&p, &q, &qd));
        }
    }

    /// Payload m_p at the tip = links alone + m_p J^T J (inertia), + J^T (0, -m_p g) (gravity);
    /// and = a heavier link 2 with shifted COM and parallel-axis inertia, no payload.
    #[test]
    fn payload_is_a_tip_point_mass() {
        let mut r = Rng::new(3);
        for _ in 0..200 {
            let mut p = r.params();
            p.payload_mass = r.uniform(0.1, 3.0);
            p.gravity = 9.81;
            let bare = ArmParameters { payload_mass: 0.0, ..p.clone() };
            let (q, qd) = (r.vec2(-4.0, 4.0), r.vec2(-3.0, 3.0));
            let j = jacobian(&p, &q);
            let mp = p.payload_mass;
            let m_ref = mass_matrix(&bare, &q) + mp * j.transpose() * j;
            assert!(close_m(&mass_matrix(&p, &q), &m_ref, 1e-13));
            let g_ref = gravity_torque(&bare, &q) + j.transpose() * Vector2::new(0.0, -mp * p.gravity);
            assert!(close_v(&gravity_torque(&p, &q), &g_ref, 1e-13));
            // Coriolis of the payload: d/dt(m_p J^T J) terms = m_p J^T Jdot qdot
            let c_ref = coriolis(&bare, &q, &qd) + mp * j.transpose() * jacobian_dot(&p, &q, &qd) * qd;
            assert!(close_v(&coriolis(&p, &q, &qd), &c_ref, 1e-12));
            // equivalent link 2
            let (m2, c2, l2) = (p.link_mass[1], p.com_distance[1], p.link_length[1]);
            let m2e = m2 + mp;
            let c2e = (m2 * c2 + mp * l2) / m2e;
            let i2e = p.link_inertia[1] + m2 * (c2 - c2e).powi(2) + mp * (l2 - c2e).powi(2);
            let eq = ArmParameters {
                link_mass: [p.link_mass[0], m2e],
                com_distance: [p.com_distance[0], c2e],
                link_inertia: [p.link_inertia[0], i2e],
                ..bare.clone()
            };
            assert!(close_m(&mass_matrix(&p, &q), &mass_matrix(&eq, &q), 1e-12));
            assert!(close_v(&gravity_torque(&p, &q), &gravity_torque(&eq, &q), 1e-12));
            assert!(close(potential_energy(&p, &q), potential_energy(&eq, &q), 1e-12));
        }
    }

    #[test]
    fn gravity_torque_is_minus_potential_gradient() {
        let mut r = Rng::new(4);
        let e = 1e-6;
        for _ in 0..200 {
            let mut p = r.params();
            p.gravity = r.uniform(-20.0, 20.0);
            let q = r.vec2(-4.0, 4.0);
            let dv = |k: usize| {
                let mut dq = Vector2::zeros();
                dq[k] = e;
                (potential_energy(&p, &(q + dq)) - potential_energy(&p, &(q - dq))) / (2.0 * e)
            };
            assert!(close_v(&gravity_torque(&p, &q), &-Vector2::new(dv(0), dv(1)), 1e-8));
        }
    }

    #[test]
    fn jacobian_and_derivative_match_finite_differences() {
        let mut r = Rng::new(5);
        let e = 1e-6;
        for _ in 0..200 {
            let p = r.params();
            let (q, qd) = (r.vec2(-4.0, 4.0), r.vec2(-3.0, 3.0));
            let mut jfd = Matrix2::zeros();
            for k in 0..2 {
                let mut dq = Vector2::zeros();
                dq[k] = e;
                let col = (forward_kinematics(&p, &(q + dq)) - forward_kinematics(&p, &(q - dq))) / (2.0 * e);
                jfd.set_column(k, &col);
            }
            assert!(close_m(&jacobian(&p, &q), &jfd, 1e-8));
            let jd = (jacobian(&p, &(q + e * qd)) - jacobian(&p, &(q - e * qd))) / (2.0 * e);
            assert!(close_m(&jacobian_dot(&p, &q, &qd), &jd, 1e-8));
        }
    }

    /// Sensor = M qdd + C qdot, with every force on (gravity, payload, friction, wall).
    #[test]
    fn joint_torque_sensor_equals_inertial_torque() {
        let mut r = Rng::new(6);
        for _ in 0..500 {
            let mut p = r.params();
            p.viscous_friction = [r.uniform(0.0, 2.0), r.uniform(0.0, 2.0)];
            p.coulomb_friction = [r.uniform(0.0, 2.0), r.uniform(0.0, 2.0)];
            p.coulomb_velocity = r.uniform(0.01, 1.0);
            let (q, qd, tau) = (r.vec2(-4.0, 4.0), r.vec2(-3.0, 3.0), r.vec2(-10.0, 10.0));
            // wall through a point near the tip so that about half the draws are in contact
            let a = r.uniform(0.0, std::f64::consts::TAU);
            let n = Vector2::new(a.cos(), a.sin());
            p.wall = Some(Wall {
                normal: [3.0 * n.x, 3.0 * n.y], // non-unit on purpose
                offset: n.dot(&forward_kinematics(&p, &q)) + r.uniform(-0.05, 0.05),
                stiffness: r.uniform(0.0, 1e4),
                damping: r.uniform(0.0, 100.0),
            });
            let qdd = acceleration(&p, &q, &qd, &tau);
            let lhs = mass_matrix(&p, &q) * qdd + coriolis(&p, &q, &qd);
            assert!(close_v(&joint_torque_sensor(&p, &q, &qd, &tau), &lhs, 1e-12));
            // the normalized copy gives the same dynamics
            assert!(close_v(&acceleration(&p.normalized(), &q, &qd, &tau), &qdd, 1e-12));
        }
    }

    /// Relative drift of total energy over `t_end` at `max_substep`, sampled every 10 ms.
    fn energy_drift(p: &ArmParameters, qd0: Vector2<f64>, t_end: f64, max_substep: f64) -> f64 {
        let energy = |s: &ArmState| kinetic_energy(p, &s.q, &s.qdot) + potential_energy(p, &s.q);
        let mut s = ArmState { q: Vector2::new(0.3, 0.8), qdot: qd0 };
        let e0 = energy(&s);
        let mut worst = 0f64;
        let dt = 0.01;
        for _ in 0..(t_end / dt).round() as usize {
            s = integrate(p, &s, &Vector2::zeros(), dt, max_substep);
            worst = worst.max((energy(&s) - e0).abs() / e0.abs());
        }
        worst
    }

    #[test]
    fn energy_conserved_without_forces() {
        let p = ArmParameters::default();
        let drift = energy_drift(&p, Vector2::new(1.0, -2.0), 10.0, DEFAULT_MAX_SUBSTEP);
        println!("default arm, 10 s, h = {DEFAULT_MAX_SUBSTEP}: relative energy drift {drift:e}");
        assert!(drift < 1e-8, "{drift}");
    }

    #[test]
    fn energy_conserved_with_gravity_and_payload() {
        let p = ArmParameters { gravity: 9.81, payload_mass: 0.5, ..Default::default() };
        let drift = energy_drift(&p, Vector2::new(1.0, -2.0), 10.0, DEFAULT_MAX_SUBSTEP);
        println!("gravity + payload, 10 s, h = {DEFAULT_MAX_SUBSTEP}: relative energy drift {drift:e}");
        assert!(drift < 1e-8, "{drift}");
    }

    /// A spring-only wall (no damping) conserves kinetic + gravity + spring energy up to the
    /// lower-order error at contact onsets.
    #[test]
    fn elastic_wall_conserves_energy() {
        let p = ArmParameters {
            gravity: 9.81,
            wall: Some(Wall { normal: [0.0, -1.0], offset: 1.0, stiffness: 1e4, damping: 0.0 }),
            ..Default::default()
        };
        // the arm falls onto the floor y = -1 and bounces
        let drift = energy_drift(&p, Vector2::new(1.0, -2.0), 10.0, 1e-4);
        println!("elastic wall (k = 1e4), 10 s, h = 1e-4: relative energy drift {drift:e}");
        assert!(drift < 1e-4, "{drift}");
    }

    #[test]
    fn friction_and_wall_damping_dissipate_monotonically() {
        let cases = [
            ArmParameters { viscous_friction: [0.3, 0.2], ..Default::default() },
            ArmParameters {
                gravity: 9.81,
                viscous_friction: [0.1, 0.0],
                coulomb_friction: [0.2, 0.1],
                coulomb_velocity: 0.05,
                ..Default::default()
            },
            ArmParameters {
                gravity: 9.81,
                wall: Some(Wall { normal: [0.0, -1.0], offset: 1.0, stiffness: 1e4, damping: 50.0 }),
                ..Default::default()
            },
        ];
        for p in cases {
            let energy = |s: &ArmState| kinetic_energy(&p, &s.q, &s.qdot) + potential_energy(&p, &s.q);
            let mut s = ArmState { q: Vector2::new(0.3, 0.8), qdot: Vector2::new(1.0, -2.0) };
            let e0 = energy(&s);
            let mut e_prev = e0;
            for _ in 0..5000 {
                s = integrate(&p, &s, &Vector2::zeros(), 1e-3, 1e-4);
                let e = energy(&s);
                assert!(e <= e_prev + 1e-12 * e0.abs(), "{p:?}: {e} > {e_prev}");
                e_prev = e;
            }
            assert!(e_prev < e0 - 1e-3 * e0.abs(), "{p:?}: no dissipation");
        }
    }

    #[test]
    fn wall_pushes_out_and_never_pulls() {
        let mut r = Rng::new(7);
        let mut inside = 0;
        for _ in 0..2000 {
            let p0 = r.params();
            let (q, qd) = (r.vec2(-4.0, 4.0), r.vec2(-3.0, 3.0));
            let a = r.uniform(0.0, std::f64::consts::TAU);
            let n = Vector2::new(a.cos(), a.sin());
            let d = r.uniform(-0.1, 0.1);
            let (k, c) = (r.uniform(0.0, 1e4), r.uniform(0.0, 100.0));
            let wall = Wall { normal: [n.x, n.y], offset: n.dot(&forward_kinematics(&p0, &q)) - d, stiffness: k, damping: c };
            let p = ArmParameters { wall: Some(wall), ..p0.clone() };
            let f = contact_force(&p, &q, &qd);
            assert_eq!(contact_force(&p0, &q, &qd), Vector2::zeros()); // no wall, no force
            let d = n.dot(&forward_kinematics(&p, &q)) - p.wall.as_ref().unwrap().offset;
            if d <= 0.0 {
                assert_eq!(f, Vector2::zeros(), "outside the wall");
            } else {
                inside += 1;
                assert!(n.dot(&f) <= 0.0, "pulls: {f}");
                assert!((f - n * n.dot(&f)).amax() < 1e-12, "not along the normal");
                let rate = n.dot(&(jacobian(&p, &q) * qd));
                assert!(close(-n.dot(&f), (k * d + c * rate).max(0.0), 1e-10));
                // at rest inside: pure spring pushing out
                assert!(close_v(&contact_force(&p, &q, &Vector2::zeros()), &(-n * k * d), 1e-10));
            }
        }
        assert!(inside > 500);
    }

    #[test]
    fn integrate_substeps() {
        let p = ArmParameters { gravity: 9.81, ..Default::default() };
        let s0 = ArmState { q: Vector2::new(0.1, 0.2), qdot: Vector2::new(1.0, -2.0) };
        let tau = Vector2::new(0.5, -0.3);
        // 1 ms in 0.1 ms substeps is exactly 10 RK4 steps of 0.1 ms
        let mut s = s0;
        for _ in 0..10 {
            s = rk4_step(&p, &s, &tau, 1e-4);
        }
        assert_eq!(integrate(&p, &s0, &tau, 1e-3, 1e-4), s);
        assert_eq!(integrate(&p, &s0, &tau, 0.0, 1e-4), s0);
        assert_eq!(integrate(&p, &s0, &tau, 1e-3, 0.0), rk4_step(&p, &s0, &tau, 1e-3));
        // fourth order: halving the substep cuts the error ~16x
        let reference = integrate(&p, &s0, &tau, 0.5, 1e-5);
        let err = |h| (integrate(&p, &s0, &tau, 0.5, h).q - reference.q).amax();
        let ratio = err(0.02) / err(0.01);
        assert!((12.0..20.0).contains(&ratio), "{ratio}");
    }

    #[test]
    fn validate_rejects_bad_values() {
        assert_eq!(ArmParameters::default().validate(), Ok(()));
        let wall = Wall { normal: [0.0, 2.0], offset: 1.0, stiffness: 1.0, damping: 1.0 };
        let ok = ArmParameters { wall: Some(wall.clone()), ..Default::default() };
        assert_eq!(ok.validate(), Ok(()));
        assert_eq!(ok.normalized().wall.unwrap().normal, [0.0, 1.0]);
        type Edit = fn(&mut ArmParameters);
        let bad: [(&str, Edit); 16] = [
            ("link_length[1]", |p| p.link_length[0] = 0.0),
            ("link_length[2]", |p| p.link_length[1] = f64::NAN),
            ("link_mass[1]", |p| p.link_mass[0] = -1.0),
            ("link_mass[2]", |p| p.link_mass[1] = 0.0),
            ("com_distance[2]", |p| p.com_distance[1] = f64::INFINITY),
            ("link_inertia[1]", |p| p.link_inertia[0] = 0.0),
            ("link_inertia[2]", |p| p.link_inertia[1] = -0.1),
            ("payload_mass", |p| p.payload_mass = -1e-3),
            ("gravity", |p| p.gravity = f64::NAN),
            ("viscous_friction[2]", |p| p.viscous_friction[1] = -1.0),
            ("coulomb_friction[1]", |p| p.coulomb_friction[0] = -1.0),
            ("coulomb_velocity", |p| p.coulomb_velocity = 0.0),
            ("wall_normal", |p| p.wall.as_mut().unwrap().normal = [0.0, 0.0]),
            ("wall_offset", |p| p.wall.as_mut().unwrap().offset = f64::NAN),
            ("wall_stiffness", |p| p.wall.as_mut().unwrap().stiffness = -1.0),
            ("wall_damping", |p| p.wall.as_mut().unwrap().damping = -1.0),
        ];
        for (name, edit) in bad {
            let mut p = ok.clone();
            edit(&mut p);
            let msg = p.validate().expect_err(name).to_string();
            assert!(msg.contains(name), "{name}: {msg}");
        }
        // a zero-mass payload and a negative COM offset are fine
        let p = ArmParameters { payload_mass: 0.0, com_distance: [-0.1, 0.0], ..Default::default() };
        assert_eq!(p.validate(), Ok(()));
    }
}
