//! RVO2's three linear programs over half-planes bounded by a speed disc.
//!
//! Each ORCA constraint is a directed [`Line`]; the permitted half-plane is to its
//! left. The programs are incremental (Seidel-style, in line order), so the order of
//! the lines matters exactly as in RVO2: obstacle lines first, then agent lines by
//! increasing distance.

use std::cmp::Ordering;

use crate::geometry::{det, normalize_or_zero, perp};
use crate::{Vec2, EPSILON};

/// A directed line; velocities to its left satisfy the constraint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// A point on the line.
    pub point: Vec2,
    /// Unit direction of the line.
    pub direction: Vec2,
}

/// Optimises on line `line_no` subject to lines `0..line_no` and the disc of `radius`.
///
/// # Arguments
/// * `direction_opt` - when true, `opt_velocity` is a unit direction to go furthest in;
///   otherwise the point on the line closest to `opt_velocity` is sought.
///
/// # Returns
/// The optimum, or `None` when the constraints leave nothing of the line.
pub fn linear_program1(
    lines: &[Line],
    line_no: usize,
    radius: f64,
    opt_velocity: Vec2,
    direction_opt: bool,
) -> Option<Vec2> {
    let line = lines[line_no];
    let dot = line.point.dot(&line.direction);
    let discriminant = dot * dot + radius * radius - line.point.norm_squared();
    // NaN (a line so far out that its squares overflowed) counts as a disc that does
    // not reach the line, rather than bounds that compare with nothing.
    if discriminant.is_nan() || discriminant < 0.0 {
        // The disc does not reach the line.
        return None;
    }
    let sqrt_discriminant = discriminant.sqrt();
    let mut t_left = -dot - sqrt_discriminant;
    let mut t_right = -dot + sqrt_discriminant;

    for other in &lines[..line_no] {
        let denominator = det(line.direction, other.direction);
        let numerator = det(other.direction, line.point - other.point);
        if denominator.abs() <= EPSILON {
            // Parallel lines: either this one is wholly forbidden or `other` is moot.
            if numerator < 0.0 {
                return None;
            }
            continue;
        }
        let t = numerator / denominator;
        if denominator >= 0.0 {
            t_right = t_right.min(t);
        } else {
            t_left = t_left.max(t);
        }
        if t_left > t_right {
            return None;
        }
    }

    let t = if direction_opt {
        if opt_velocity.dot(&line.direction) > 0.0 {
            t_right
        } else {
            t_left
        }
    } else {
        // `f64::clamp`, spelled out: it panics on NaN or inverted bounds, and a NaN
        // projection (overflowed input) takes the left end here instead. For any other
        // value this is exactly `clamp(t_left, t_right)`.
        let t = line.direction.dot(&(opt_velocity - line.point));
        if t.partial_cmp(&t_left).is_none_or(Ordering::is_lt) {
            t_left
        } else if t > t_right {
            t_right
        } else {
            t
        }
    };
    Some(line.point + t * line.direction)
}

/// Finds the velocity closest to `opt_velocity` (or furthest along it, with
/// `direction_opt`) inside the disc of `radius` and left of every line.
///
/// # Returns
/// `(fail, result)`: `fail == lines.len()` on success; otherwise the index of the first
/// line that could not be satisfied, with `result` the optimum of the lines before it.
pub fn linear_program2(lines: &[Line], radius: f64, opt_velocity: Vec2, direction_opt: bool) -> (usize, Vec2) {
    let mut result = if direction_opt {
        opt_velocity * radius
    } else if opt_velocity.norm_squared() > radius * radius {
        normalize_or_zero(opt_velocity) * radius
    } else {
        opt_velocity
    };
    for (i, line) in lines.iter().enumerate() {
        if det(line.direction, line.point - result) > 0.0 {
            // The current result violates line i: re-optimise on it.
            match linear_program1(lines, i, radius, opt_velocity, direction_opt) {
                Some(r) => result = r,
                None => return (i, result),
            }
        }
    }
    (lines.len(), result)
}

/// When [`linear_program2`] fails at `begin_line`, finds the velocity that minimises the
/// largest violation of the agent lines, keeping the first `num_obst_lines` (obstacle)
/// lines hard.
///
/// # Arguments
/// * `result` - in: the partial result of [`linear_program2`]; out: the answer.
/// * `scratch` - a reusable buffer for the projected lines, to avoid allocation.
pub fn linear_program3(
    lines: &[Line],
    num_obst_lines: usize,
    begin_line: usize,
    radius: f64,
    result: &mut Vec2,
    scratch: &mut Vec<Line>,
) {
    let mut distance = 0.0;
    for i in begin_line..lines.len() {
        let line_i = lines[i];
        if det(line_i.direction, line_i.point - *result) <= distance {
            continue;
        }
        // The result violates line i more than any before it: project the earlier agent
        // lines onto it.
        scratch.clear();
        scratch.extend_from_slice(&lines[..num_obst_lines]);
        // Empty when the failing line is itself an obstacle line (i < num_obst_lines).
        for line_j in lines.get(num_obst_lines..i).unwrap_or(&[]) {
            let determinant = det(line_i.direction, line_j.direction);
            let point = if determinant.abs() <= EPSILON {
                if line_i.direction.dot(&line_j.direction) > 0.0 {
                    // Same direction: line j adds nothing.
                    continue;
                }
                0.5 * (line_i.point + line_j.point)
            } else {
                line_i.point + (det(line_j.direction, line_i.point - line_j.point) / determinant) * line_i.direction
            };
            let direction = normalize_or_zero(line_j.direction - line_i.direction);
            scratch.push(Line { point, direction });
        }
        let (fail, candidate) = linear_program2(scratch, radius, perp(line_i.direction), true);
        // A failure here can only come from rounding; RVO2 then keeps the old result.
        if fail >= scratch.len() {
            *result = candidate;
        }
        distance = det(line_i.direction, line_i.point - *result);
    }
}
