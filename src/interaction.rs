//! The force loop of the interaction laws: an admittance that moves the operational-space
//! reference the law tracks by the measured contact force.
//!
//! Departure from the thesis (chapter 4; docs/design.md, "The force loop"): in Theorems 4.1 and 4.2 the
//! force enters only the torque weight (z_w2 = W2 (tau + M3 f)) and, for impedance, the torque
//! directly (4.36). The predictor knows nothing of the contact and the position weight is
//! about 1e4 times the torque weight, so those laws are position control: measured on the plant
//! FMU, the contact force is the wall spring's whatever f_d, and impedance does not yield. The
//! loop here gives the laws what their names promise, with the torque laws unchanged:
//!
//! - hybrid (4.1): in each component with f_d != 0 the reference retreats while the end-effector
//!   pushes harder than f_d and returns while it pushes less, B dp/dt = -(f_e - f_d), never past
//!   the reference (sign(f_d) p <= 0); the contact force settles at f_d when the reference lies
//!   far enough behind the surface, and the components with f_d = 0 are position controlled
//!   (the selection of hybrid control);
//! - impedance: the reference yields to the environment's force as a spring-damper,
//!   B dp/dt + K p = f_env, so that the end-effector's apparent stiffness is K in series with
//!   the law's own.
//!
//! p is discretized implicitly in K (stable for every K dt / B) and explicitly in the force,
//! so the loop with a wall of stiffness k_w needs k_w dt / B < 1 (and a law fast enough to
//! track the moved reference: at 10 ms the laws hold contact with a 1e3 N/m wall and lose it
//! with a 1e4 N/m one, docs/results.md).

use crate::kinematics::{zeros, TaskVector};
use serde::{Deserialize, Serialize};

/// Which force loop runs, with its gains.
#[derive(Clone, Debug, PartialEq)]
pub enum ForceLoop {
    /// The thesis' laws as written: no reference offset.
    Off,
    /// Force regulation in the components with f_d != 0 (N); `damping` B (N s/m).
    Hybrid { f_desired: TaskVector, damping: f64 },
    /// Compliance: `stiffness` K (N/m) and `damping` B (N s/m) of the reference.
    Impedance { stiffness: f64, damping: f64 },
}

/// The offset the force loop adds to the reference position (m) and velocity (m/s), l each
/// (empty: no offset).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReferenceOffset {
    pub position: TaskVector,
    pub velocity: TaskVector,
}

impl ReferenceOffset {
    /// No offset, in l coordinates.
    pub fn zero(l: usize) -> Self {
        ReferenceOffset { position: zeros(l), velocity: zeros(l) }
    }

    /// The offset `dt` later, moving on at its velocity.
    pub fn moved(&self, dt: f64) -> Self {
        let position = self.position.iter().zip(&self.velocity).map(|(p, v)| p + dt * v).collect();
        ReferenceOffset { position, velocity: self.velocity.clone() }
    }

    /// The offset at this sample from the one of the last sample and the force the
    /// end-effector exerts now, f_e (N, l; the environment's force on it is -f_e). An empty
    /// offset is the zero one.
    pub fn next(&self, law: &ForceLoop, f_e: &[f64], dt: f64) -> ReferenceOffset {
        let last = if self.position.is_empty() { zeros(f_e.len()) } else { self.position.clone() };
        let mut position = last.clone();
        match law {
            ForceLoop::Off => position.iter_mut().for_each(|p| *p = 0.0),
            ForceLoop::Hybrid { f_desired, damping } => {
                for (c, p) in position.iter_mut().enumerate() {
                    let fd = f_desired[c];
                    *p = if fd == 0.0 {
                        0.0
                    } else {
                        let moved = *p - dt * (f_e[c] - fd) / damping;
                        // never past the reference: only a retreat against the direction of f_d
                        if fd > 0.0 {
                            moved.min(0.0)
                        } else {
                            moved.max(0.0)
                        }
                    };
                }
            }
            &ForceLoop::Impedance { stiffness, damping } => {
                for (c, p) in position.iter_mut().enumerate() {
                    *p = (*p - dt * f_e[c] / damping) / (1.0 + dt * stiffness / damping);
                }
            }
        }
        let velocity = position.iter().zip(&last).map(|(p, l)| (p - l) / dt).collect();
        ReferenceOffset { position, velocity }
    }

    /// Add the offset to a reference [x; xdot; xddot] (3l values).
    pub fn apply(&self, r: &mut [f64]) {
        let l = r.len() / 3;
        for (c, (p, v)) in self.position.iter().zip(&self.velocity).enumerate() {
            r[c] += p;
            r[l + c] += v;
        }
    }

    /// Whether the offset is finite (a deserialized state).
    pub fn is_finite(&self) -> bool {
        self.position.iter().chain(&self.velocity).all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn tv(v: &[f64]) -> TaskVector {
        v.iter().copied().collect()
    }

    /// The loop closed on a wall of stiffness k along x, the law tracking the moved reference
    /// exactly: x = x_r + p, f_e = k (x - x_wall) in contact.
    fn settle(law: ForceLoop, k: f64, x_r: f64, x_wall: f64, steps: usize) -> (ReferenceOffset, f64) {
        let mut off = ReferenceOffset::default();
        let mut f_e = 0.0;
        for _ in 0..steps {
            off = off.next(&law, &[f_e, 0.0], DT);
            let x = x_r + off.position[0];
            f_e = (k * (x - x_wall)).max(0.0);
        }
        (off, f_e)
    }

    #[test]
    fn off_never_moves_the_reference() {
        let off = ReferenceOffset { position: tv(&[0.1, -0.2]), velocity: tv(&[1.0, 2.0]) };
        let next = off.next(&ForceLoop::Off, &[50.0, -3.0], DT);
        assert_eq!(next.position.as_slice(), &[0.0; 2]);
        let mut r = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        ReferenceOffset::default().apply(&mut r);
        assert_eq!(r, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn hybrid_settles_the_contact_force_at_f_desired() {
        // reference 3 cm behind a 1e3 N/m wall: 30 N without the loop; B = 500: time constant
        // B / k = 0.5 s, so 10 s leave exp(-20) of the initial error
        let law = ForceLoop::Hybrid { f_desired: tv(&[10.0, 0.0]), damping: 500.0 };
        let (off, f_e) = settle(law, 1e3, 0.03, 0.0, 1000);
        assert!((f_e - 10.0).abs() < 1e-6, "{f_e}");
        assert!((off.position[0] + 0.02).abs() < 1e-9, "{off:?}");
        assert_eq!(off.position[1], 0.0, "f_d = 0: position controlled");
    }

    #[test]
    fn hybrid_never_pushes_past_the_reference() {
        // the reference 1 mm behind the surface: 1 N < f_d, the loop must not advance it
        let law = ForceLoop::Hybrid { f_desired: tv(&[10.0, 0.0]), damping: 500.0 };
        let (off, f_e) = settle(law.clone(), 1e3, 0.001, 0.0, 500);
        assert_eq!(off.position[0], 0.0);
        assert!((f_e - 1.0).abs() < 1e-12);
        // free space after a retreat: the offset returns to the reference at rate f_d / B
        let retreated = ReferenceOffset { position: tv(&[-0.01, 0.0]), velocity: tv(&[0.0; 2]) };
        let next = retreated.next(&law, &[0.0, 0.0], DT);
        assert!((next.position[0] - (-0.01 + DT * 10.0 / 500.0)).abs() < 1e-15);
        assert!((next.velocity[0] - 10.0 / 500.0).abs() < 1e-12);
        // a negative f_d retreats the other way
        let neg = ForceLoop::Hybrid { f_desired: tv(&[-10.0, 0.0]), damping: 500.0 };
        let next = ReferenceOffset::default().next(&neg, &[-30.0, 0.0], DT);
        assert!(next.position[0] > 0.0);
        assert_eq!(ReferenceOffset::default().next(&neg, &[0.0, 0.0], DT).position[0], 0.0);
    }

    #[test]
    fn impedance_is_the_stiffness_in_series_with_the_wall() {
        // static: K p = f_env = -f_e and f_e = k (x_r + p): f_e = k K / (k + K) x_r
        let (k_wall, k) = (1e3, 300.0);
        let law = ForceLoop::Impedance { stiffness: k, damping: 500.0 };
        let (off, f_e) = settle(law, k_wall, 0.03, 0.0, 2000);
        let expected = k_wall * k / (k_wall + k) * 0.03;
        assert!((f_e - expected).abs() < 1e-9 * expected, "{f_e} vs {expected}");
        assert!((k * off.position[0] + f_e).abs() < 1e-9, "K p = -f_e");
        // the end-effector's apparent stiffness, force over the deviation from the reference
        assert!((f_e / -off.position[0] - k).abs() < 1e-6);
    }

    #[test]
    fn impedance_is_stable_for_any_stiffness_step() {
        // implicit in K: a huge K dt / B still decays without sign flips
        let law = ForceLoop::Impedance { stiffness: 1e6, damping: 1.0 };
        let mut off = ReferenceOffset { position: tv(&[0.1, -0.1]), velocity: tv(&[0.0; 2]) };
        for _ in 0..10 {
            let next = off.next(&law, &[0.0, 0.0], DT);
            assert!(next.position[0] >= 0.0 && next.position[0] < off.position[0]);
            assert!(next.position[1] <= 0.0 && next.position[1] > off.position[1]);
            off = next;
        }
    }

    #[test]
    fn apply_adds_position_and_velocity_rows() {
        let off = ReferenceOffset { position: tv(&[0.1, 0.2]), velocity: tv(&[0.3, 0.4]) };
        let mut r = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        off.apply(&mut r);
        assert_eq!(r, [1.1, 1.2, 1.3, 1.4, 1.0, 1.0]);
    }
}
