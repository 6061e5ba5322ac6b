//! The world-space ray every query takes.

use glam::Vec3;

/// A world-space ray `origin + t·direction`. The direction need not be
/// unit: `t` is in units of it, in world and in model space alike.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ray {
    /// Origin.
    pub origin: Vec3,
    /// Direction (non-zero, finite; not re-normalised anywhere).
    pub direction: Vec3,
}

impl Ray {
    /// A ray from `origin` along `direction`.
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        Self { origin, direction }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }

    /// `true` for a finite origin and a finite, non-zero direction. Queries
    /// return no hit for any other ray.
    pub fn is_valid(&self) -> bool {
        self.origin.is_finite() && self.direction.is_finite() && self.direction != Vec3::ZERO
    }
}
