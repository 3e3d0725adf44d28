//! The local frame both levels observe in: origin at the robot, +y toward a target.

use crate::Vec2;

/// Below this distance (m) a target is taken to coincide with the robot, and the frame
/// falls back to the robot's heading (a direction toward a point one is standing on is
/// noise, not information).
pub const COINCIDENT_TARGET: f64 = 1e-9;

/// A right-handed frame: origin at the robot, unit `+y` toward the target, `+x` the
/// `+y` axis turned clockwise by 90 degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    origin: Vec2,
    y_axis: Vec2,
}

impl LocalFrame {
    /// The frame at `origin` with `+y` toward `target`.
    ///
    /// # Arguments
    /// * `heading` - unit vector used for `+y` when `target` is within
    ///   [`COINCIDENT_TARGET`] of `origin`.
    pub fn toward(origin: Vec2, target: Vec2, heading: Vec2) -> Self {
        let d = target - origin;
        let n = d.norm();
        let y_axis = if n > COINCIDENT_TARGET { d / n } else { heading };
        LocalFrame { origin, y_axis }
    }

    /// The frame's origin (world coordinates).
    pub fn origin(&self) -> Vec2 {
        self.origin
    }

    /// The unit `+y` axis (world coordinates).
    pub fn y_axis(&self) -> Vec2 {
        self.y_axis
    }

    /// The unit `+x` axis (world coordinates).
    pub fn x_axis(&self) -> Vec2 {
        Vec2::new(self.y_axis.y, -self.y_axis.x)
    }

    /// A world displacement (or velocity) in local coordinates.
    #[inline]
    pub fn vector_to_local(&self, w: Vec2) -> Vec2 {
        let u = self.y_axis;
        Vec2::new(w.x * u.y - w.y * u.x, w.x * u.x + w.y * u.y)
    }

    /// A world point in local coordinates.
    #[inline]
    pub fn point_to_local(&self, p: Vec2) -> Vec2 {
        self.vector_to_local(p - self.origin)
    }

    /// A local displacement in world coordinates.
    #[inline]
    pub fn vector_to_world(&self, l: Vec2) -> Vec2 {
        self.x_axis() * l.x + self.y_axis * l.y
    }

    /// A local point in world coordinates.
    #[inline]
    pub fn point_to_world(&self, l: Vec2) -> Vec2 {
        self.origin + self.vector_to_world(l)
    }
}
