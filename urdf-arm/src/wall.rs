//! The contact wall of the planar plants (`Planar2RArm`, `Planar3RPR`): one law for both.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A wall: the plane `{x : normal . x = offset}` of the base frame, touching one point of the
/// robot (the 2R's end-effector, the 3-RPR platform's centre). `normal` points out of the free
/// half-space `normal . x < offset`, i.e. into the wall. With penetration
/// `d = normal . x - offset > 0` the wall pushes the point with
/// `f = -normal * max(0, stiffness d + damping normal . xdot)` (unilateral: it never pulls).
/// `normal` is only a direction: the methods divide it by its norm, and `offset` is the signed
/// distance of the plane from the base origin along the unit normal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub normal: [f64; 2],
    pub offset: f64,
    /// N/m
    pub stiffness: f64,
    /// N s/m
    pub damping: f64,
}

impl Wall {
    /// The unit normal.
    pub fn unit_normal(&self) -> Vector2<f64> {
        let n = Vector2::new(self.normal[0], self.normal[1]);
        n / n.norm()
    }

    /// The penetration `d` of the point `x` (negative out of contact).
    pub fn penetration(&self, x: &Vector2<f64>) -> f64 {
        self.unit_normal().dot(x) - self.offset
    }

    /// The force the wall exerts on the point `x` moving with `xdot` (N); zero out of contact.
    pub fn force(&self, x: &Vector2<f64>, xdot: &Vector2<f64>) -> Vector2<f64> {
        let d = self.penetration(x);
        if d > 0.0 {
            let n = self.unit_normal();
            -n * (self.stiffness * d + self.damping * n.dot(xdot)).max(0.0)
        } else {
            Vector2::zeros()
        }
    }

    /// The elastic energy of the wall spring, `stiffness d^2 / 2` in contact (J).
    pub fn energy(&self, x: &Vector2<f64>) -> f64 {
        let d = self.penetration(x);
        if d > 0.0 {
            0.5 * self.stiffness * d * d
        } else {
            0.0
        }
    }
}
