//! Small planar helpers shared by the linear programs and the ORCA line construction.

use crate::Vec2;

/// The 2-D cross product (determinant of the matrix with columns `a`, `b`).
#[inline]
pub(crate) fn det(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// How far `c` lies to the left of the directed line from `a` to `b` (twice the signed
/// triangle area), RVO2's `leftOf`.
#[inline]
pub(crate) fn left_of(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    det(a - c, b - a)
}

/// `v / |v|`, or zero for the zero vector, so that degenerate geometry never yields NaN.
#[inline]
pub(crate) fn normalize_or_zero(v: Vec2) -> Vec2 {
    let n = v.norm();
    if n > 0.0 {
        v / n
    } else {
        Vec2::zeros()
    }
}

/// `v` rotated by +90 degrees.
#[inline]
pub(crate) fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}
