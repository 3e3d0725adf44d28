//! A 360-beam laser against discs and segments, exact and culled.
//!
//! Beam `k` leaves the origin at `k` degrees counter-clockwise from local `+y`, i.e.
//! along `(-sin k°, cos k°)`. A beam reads the distance to the first disc or segment it
//! meets, or the range when it meets none within the range; from inside a disc every
//! beam reads 0.

use parry2d_f64::math::{Point, Vector, DEFAULT_EPSILON};
use parry2d_f64::query::{Ray, RayCast};
use parry2d_f64::shape::Segment;

use crate::Vec2;

/// Beams per scan, one per degree.
pub const BEAMS: usize = 360;

/// Beam directions in the local frame, `[x, y] = [-sin k°, cos k°]`.
///
/// Computed at compile time from Taylor series on the first octant and exact
/// symmetries, so the table does not depend on the platform's `sin`/`cos`.
pub static BEAM_DIRECTIONS: [[f64; 2]; BEAMS] = beam_table();

/// `sin` and `cos` of `m` degrees for `m` in `0..=45`, by Horner on the Taylor series
/// (truncation error below 1e-19 at 45°).
const fn sin_cos_first_octant(m: usize) -> (f64, f64) {
    let x = m as f64 * (std::f64::consts::PI / 180.0);
    let x2 = x * x;
    let s = x
        * (1.0
            - x2 / 6.0
                * (1.0
                    - x2 / 20.0
                        * (1.0
                            - x2 / 42.0
                                * (1.0
                                    - x2 / 72.0
                                        * (1.0
                                            - x2 / 110.0
                                                * (1.0 - x2 / 156.0 * (1.0 - x2 / 210.0 * (1.0 - x2 / 272.0))))))));
    let c = 1.0
        - x2 / 2.0
            * (1.0
                - x2 / 12.0
                    * (1.0
                        - x2 / 30.0
                            * (1.0
                                - x2 / 56.0
                                    * (1.0
                                        - x2 / 90.0 * (1.0 - x2 / 132.0 * (1.0 - x2 / 182.0 * (1.0 - x2 / 240.0)))))));
    (s, c)
}

const fn beam_table() -> [[f64; 2]; BEAMS] {
    let mut table = [[0.0; 2]; BEAMS];
    let mut k = 0;
    while k < BEAMS {
        let m = k % 90;
        let (s, c) = if m <= 45 {
            sin_cos_first_octant(m)
        } else {
            let (s, c) = sin_cos_first_octant(90 - m);
            (c, s)
        };
        // Rotate by whole quarter turns, which is exact.
        let (s, c) = match k / 90 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        };
        table[k] = [-s, c];
        k += 1;
    }
    table
}

/// The beam angle (degrees, in `(-180, 180]`) of the local point `(x, y)`, accurate to
/// about 1e-4 degree.
///
/// # Performance
/// A rational approximation instead of `atan2`; culling only needs the angle to within
/// a fraction of a beam, since the exact ray test decides every candidate beam.
#[inline]
fn beam_angle_deg(x: f64, y: f64) -> f64 {
    // Angle from +y counter-clockwise: atan2(-x, y).
    let (sy, sx) = (-x, y);
    let ax = sx.abs();
    let ay = sy.abs();
    let (lo, hi) = if ax > ay { (ay, ax) } else { (ax, ay) };
    if hi == 0.0 {
        return 0.0;
    }
    let a = lo / hi;
    // atan(a) on [0, 1], error below 1e-5 rad (Abramowitz & Stegun 4.4.47).
    let s = a * a;
    let mut r = a * (0.999_866 + s * (-0.330_299_5 + s * (0.180_141 + s * (-0.085_133 + s * 0.020_835_1))));
    if ay > ax {
        r = std::f64::consts::FRAC_PI_2 - r;
    }
    if sx < 0.0 {
        r = std::f64::consts::PI - r;
    }
    if sy < 0.0 {
        r = -r;
    }
    r.to_degrees()
}

/// An upper bound (degrees) on `asin(z)`, given `z2 = z^2` in `[0, 1)`, tight for the
/// small `z` of discs a few radii away.
///
/// For `z <= 1/2`: the series `asin z = z + z^3/6 + 3z^5/40 + ...` has every
/// coefficient after the first at most `1/6`, so `asin z <= z + z^3 / (6 (1 - z^2))`
/// (0.25 degree loose at `z = 1/2`, 2e-4 degree at `z = 0.1`). Nearer discs use `asin`.
#[inline]
fn half_width_deg(z2: f64) -> f64 {
    let z = z2.sqrt();
    let rad = if z2 <= 0.25 { z + z * z2 / (6.0 * (1.0 - z2)) } else { z.min(1.0).asin() };
    rad.to_degrees()
}

/// Casts all [`BEAMS`] beams from the origin against equal discs and writes the ranges:
/// [`scan_discs`] with every disc of `radius`.
///
/// # Arguments
/// * `centres` - disc centres in the local frame.
/// * `radius` - the discs' radius.
/// * `range` - the laser's maximum range; a beam that meets nothing reads this.
/// * `out` - [`BEAMS`] readings, overwritten.
pub fn scan(centres: impl IntoIterator<Item = Vec2>, radius: f64, range: f64, out: &mut [f32]) {
    scan_discs(centres.into_iter().map(|c| (c, radius)), range, out);
}

/// Casts all [`BEAMS`] beams from the origin against discs of their own radii and
/// writes the ranges.
///
/// # Arguments
/// * `discs` - `(centre in the local frame, radius)` per disc.
/// * `range` - the laser's maximum range; a beam that meets nothing reads this.
/// * `out` - [`BEAMS`] readings, overwritten.
///
/// # Performance
/// Each disc tests only the beams within its angular half-width `asin(r / d)` of its
/// bearing (plus 1e-3 degree of slack), so the cost follows the number of beams
/// the discs cover, not `BEAMS * discs`. Discs beyond the range cost one square root.
/// The hit distance is `b - sqrt(b² - d² + r²)` with `b` the centre's projection on
/// the beam, computed in `f64` and rounded once to `f32`.
pub fn scan_discs(discs: impl IntoIterator<Item = (Vec2, f64)>, range: f64, out: &mut [f32]) {
    let out = &mut out[..BEAMS];
    out.fill(range as f32);
    lower_by_discs(discs, range, out);
}

/// Lowers each of the [`BEAMS`] readings in `out` to its beam's first disc hit where
/// that is nearer (`t as f32 < reading`), or fills `out` with 0 if the origin lies
/// inside a disc. With `out` filled with the range first this is [`scan_discs`]; every
/// reading must be at most the range (as `f32`), since discs beyond it are skipped.
pub(crate) fn lower_by_discs(discs: impl IntoIterator<Item = (Vec2, f64)>, range: f64, out: &mut [f32]) {
    let out = &mut out[..BEAMS];
    for (c, radius) in discs {
        let r2 = radius * radius;
        // A disc whose nearest point is at or beyond the range cannot lower a reading.
        let reach_sq = (range + radius) * (range + radius);
        let (x, y) = (c.x, c.y);
        let d2 = x * x + y * y;
        if d2 <= r2 {
            // The origin is inside this disc: every beam starts in it.
            out.fill(0.0);
            return;
        }
        if d2 >= reach_sq {
            continue;
        }
        let bearing = beam_angle_deg(x, y);
        let half = half_width_deg(r2 / d2);
        // Beams strictly outside the cone miss; `half_width_deg` bounds from above and
        // the slack covers the bearing's error, so no covered beam is skipped (and an
        // extra beam tested only costs time: its exact test misses).
        let lo = ceil_i64(bearing - half - ANGLE_SLACK_DEG);
        let hi = floor_i64(bearing + half + ANGLE_SLACK_DEG);
        if hi < lo {
            continue;
        }
        let gap = d2 - r2;
        let first = lo.rem_euclid(BEAMS as i64) as usize;
        let count = (hi - lo + 1) as usize;
        let end = first + count;
        if end <= BEAMS {
            cast_run(x, y, gap, first, end, out);
        } else {
            cast_run(x, y, gap, first, BEAMS, out);
            cast_run(x, y, gap, 0, end - BEAMS, out);
        }
    }
}

/// Lowers the readings of the beams that meet the segment from local `a` to local `b`
/// within `range` to their hit distance (`parry`'s ray cast, endpoints included, a ray
/// along the segment hitting its nearer end), rounded once to `f32`.
///
/// # Performance
/// Only the beams between the endpoints' bearings (plus [`ANGLE_SLACK_DEG`] each side)
/// are cast; a segment through or nearly through the origin, whose bearings are half a
/// turn apart, gets every beam.
pub(crate) fn cast_segment(a: Vec2, b: Vec2, range: f64, out: &mut [f32]) {
    let rays = SegmentRays::new(a, b);
    let mut cast = |k: usize| {
        if let Some(t) = rays.time_of_impact(k, range) {
            if (t as f32) < out[k] {
                out[k] = t as f32;
            }
        }
    };
    let from = beam_angle_deg(a.x, a.y);
    let turn = (beam_angle_deg(b.x, b.y) - from + 540.0).rem_euclid(360.0) - 180.0;
    if turn.abs() > 179.0 {
        (0..BEAMS).for_each(cast);
        return;
    }
    let lo = ceil_i64(from.min(from + turn) - ANGLE_SLACK_DEG);
    let hi = floor_i64(from.max(from + turn) + ANGLE_SLACK_DEG);
    (lo..=hi).for_each(|k| cast(k.rem_euclid(BEAMS as i64) as usize));
}

/// `parry`'s ray cast against one segment from the origin (`Segment::cast_local_ray`,
/// 2-D: the closest points of the ray's and the segment's lines, Ericson's method),
/// with what every beam shares computed once: the same operations in the same order,
/// so the same bits.
///
/// # Performance
/// `parry` itself decides the cases its tolerances decide: a segment of squared length
/// at most `f64::EPSILON`, and a beam whose line is parallel to the segment's or
/// nearly (`a e - b²` within `1e-12` of their size of each other, which includes
/// every case `parry`'s four-ulp test calls parallel).
#[derive(Debug, Clone, Copy)]
struct SegmentRays {
    segment: Segment,
    /// Origin minus the segment's first end, `parry`'s `r`.
    r: Vector<f64>,
    /// End minus start, `parry`'s `dir2`.
    along: Vector<f64>,
    /// `along`'s squared norm, `parry`'s `e`.
    e: f64,
    /// `along . r`, `parry`'s `f`.
    f: f64,
    /// The segment's unit normal (zero when `parry`'s `normal()` is `None`).
    normal: Vector<f64>,
}

impl SegmentRays {
    fn new(a: Vec2, b: Vec2) -> Self {
        let segment = Segment::new(Point::new(a.x, a.y), Point::new(b.x, b.y));
        let r = Point::origin() - segment.a;
        let along = segment.scaled_direction();
        let e = along.norm_squared();
        let normal = segment.normal().map(|n| *n).unwrap_or_else(Vector::zeros);
        SegmentRays { segment, r, along, e, f: along.dot(&r), normal }
    }

    /// `segment.cast_local_ray(&Ray::new(origin, beam k's direction), range, true)`.
    #[inline]
    fn time_of_impact(&self, k: usize, range: f64) -> Option<f64> {
        let dir = Vector::new(BEAM_X[k], BEAM_Y[k]);
        let a = dir.norm_squared();
        let (c, b) = (dir.dot(&self.r), dir.dot(&self.along));
        let (ae, bb) = (a * self.e, b * b);
        let denom = ae - bb;
        // Both products are squares' sums, never negative.
        let maybe_parallel = denom <= DEFAULT_EPSILON.max(1e-12 * ae.max(bb));
        if self.e <= DEFAULT_EPSILON || a <= DEFAULT_EPSILON || maybe_parallel {
            return self.segment.cast_local_ray(&Ray::new(Point::origin(), dir), range, true);
        }
        let s = (b * self.f - c * self.e) / denom;
        let t = (b * s + self.f) / self.e;
        if (0.0..=range).contains(&s) && (0.0..=1.0).contains(&t) {
            let dot = self.normal.dot(&dir);
            // Zero only for a zero normal here (the lines are not parallel); `parry`
            // asks `dot > 0` and `dot < 0`, so a NaN misses too (`dot != 0` would hit).
            let side = dot.partial_cmp(&0.0);
            matches!(side, Some(std::cmp::Ordering::Greater | std::cmp::Ordering::Less)).then_some(s)
        } else {
            None
        }
    }
}

/// Extra angle (degrees) added to each side of a disc's cone, beyond the approximation
/// error bounds, so rounding in the bearing never drops a beam.
const ANGLE_SLACK_DEG: f64 = 1e-3;

/// Beam `k`'s direction's x component, structure-of-arrays for the vectorised run.
static BEAM_X: [f64; BEAMS] = column(0);
/// Beam `k`'s direction's y component.
static BEAM_Y: [f64; BEAMS] = column(1);

const fn column(c: usize) -> [f64; BEAMS] {
    let mut out = [0.0; BEAMS];
    let mut k = 0;
    while k < BEAMS {
        out[k] = BEAM_DIRECTIONS[k][c];
        k += 1;
    }
    out
}

/// `floor` for the small finite values of bearings, without a libm call (baseline
/// x86-64 has no rounding instruction).
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t - 1
    } else {
        t
    }
}

/// `ceil`, as [`floor_i64`].
#[inline]
fn ceil_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) < v {
        t + 1
    } else {
        t
    }
}

/// Exact hits of the disc at local `(x, y)` (with `gap = d² - r²`) on beams
/// `first..end`, kept where nearer than the reading. Branch-free so it vectorises.
#[inline]
fn cast_run(x: f64, y: f64, gap: f64, first: usize, end: usize, out: &mut [f32]) {
    let dirs = BEAM_X[first..end].iter().zip(&BEAM_Y[first..end]);
    for ((dx, dy), o) in dirs.zip(&mut out[first..end]) {
        let b = x * dx + y * dy;
        let disc = b * b - gap;
        // A miss (disc < 0) gives NaN, which every comparison rejects; a disc behind
        // (b <= 0) gives t <= 0, rejected too. `b - sqrt` cancels only when t itself is
        // tiny: its absolute error stays near ulp(b), far below f32's resolution.
        let t = b - disc.sqrt();
        let hit = t > 0.0 && (t as f32) < *o;
        *o = if hit { t as f32 } else { *o };
    }
}

/// The same readings as [`scan`] by testing every beam against every disc: the
/// reference that culling must match bit for bit.
pub fn scan_unculled(centres: impl IntoIterator<Item = Vec2>, radius: f64, range: f64, out: &mut [f32]) {
    let out = &mut out[..BEAMS];
    out.fill(range as f32);
    let r2 = radius * radius;
    for c in centres {
        let (x, y) = (c.x, c.y);
        let d2 = x * x + y * y;
        if d2 <= r2 {
            out.fill(0.0);
            return;
        }
        cast_run(x, y, d2 - r2, 0, BEAMS, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beam_table_matches_libm_closely() {
        for (k, [x, y]) in BEAM_DIRECTIONS.iter().enumerate() {
            let a = (k as f64).to_radians();
            assert!((x + a.sin()).abs() < 1e-15, "beam {k}");
            assert!((y - a.cos()).abs() < 1e-15, "beam {k}");
        }
    }

    #[test]
    fn segment_rays_equal_parrys_ray_cast_bit_for_bit() {
        let mut rng = crate::SimRng::new(0x0bad_5eed, 7);
        let mut unit = move || rng.next_f64();
        let (mut hits, mut cases) = (0, 0);
        for case in 0..3000 {
            let a = Vec2::new(unit() * 16.0 - 8.0, unit() * 16.0 - 8.0);
            let b = match case % 6 {
                // Along a beam (parallel to it), through the origin, tiny, an end on a
                // beam, or anywhere.
                0 => {
                    let k = case % BEAMS;
                    a + Vec2::new(BEAM_X[k], BEAM_Y[k]) * (unit() * 4.0 - 2.0)
                }
                1 => a * -(unit() * 2.0),
                2 => a + Vec2::new(unit() - 0.5, unit() - 0.5) * 1e-8,
                3 => Vec2::new(BEAM_X[case % BEAMS], BEAM_Y[case % BEAMS]) * (unit() * 7.0),
                _ => Vec2::new(unit() * 16.0 - 8.0, unit() * 16.0 - 8.0),
            };
            let segment = Segment::new(Point::new(a.x, a.y), Point::new(b.x, b.y));
            let rays = SegmentRays::new(a, b);
            let range = 0.5 + unit() * 9.0;
            for k in 0..BEAMS {
                let ray = Ray::new(Point::origin(), Vector::new(BEAM_X[k], BEAM_Y[k]));
                let expected = segment.cast_local_ray(&ray, range, true);
                let got = rays.time_of_impact(k, range);
                assert_eq!(got.map(f64::to_bits), expected.map(f64::to_bits), "case {case} beam {k}: {a:?} {b:?}");
                hits += usize::from(got.is_some());
                cases += 1;
            }
        }
        assert!(hits > cases / 50, "too few hits to test anything: {hits} of {cases}");
    }

    #[test]
    fn approximate_angles_are_within_a_hundredth_of_a_degree() {
        for i in 0..10_000 {
            let t = i as f64 * 0.000_628_3;
            let (x, y) = (-(t.sin()) * 2.0, t.cos() * 2.0);
            let exact = (-x).atan2(y).to_degrees();
            let approx = beam_angle_deg(x, y);
            let diff = (exact - approx + 540.0).rem_euclid(360.0) - 180.0;
            assert!(diff.abs() < 1e-2, "{t}: {exact} vs {approx}");
        }
        for i in 0..1000 {
            let z = i as f64 / 1000.0;
            let h = half_width_deg(z * z);
            let exact = z.asin().to_degrees();
            assert!(h >= exact - 1e-12 && h < exact + 0.3, "{z}: {h} vs {exact}");
        }
    }
}
