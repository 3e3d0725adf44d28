//! Static obstacles: simple polygons that the laser sees, that the humans and the robot's
//! guard avoid through ORCA's obstacle lines, and that end the episode when the robot
//! touches one. Validated once per world; shapes and queries come from `parry`.

use orca::ObstacleSet;
use parry2d_f64::math::Point;
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::Segment;

use crate::frame::LocalFrame;
use crate::laser::cast_segment;
use crate::{SimError, Vec2};

/// Most vertices all of a world's polygons may have together: validation compares every
/// pair of a polygon's edges, and every edge costs each step's laser and ORCA.
pub const MAX_OBSTACLE_VERTICES: usize = 10_000;

/// Largest accepted `|x|` or `|y|` of an obstacle vertex (m): the `orca` crate's bound.
pub const MAX_OBSTACLE_COORDINATE: f64 = orca::MAX_COORDINATE;

/// A polygon as a config writes it: a closed ring of `[x, y]` vertices, the last equal
/// to the first (as in GeoJSON), in either orientation.
pub type Ring = Vec<[f64; 2]>;

/// A world's validated obstacles.
#[derive(Debug, Clone, Default)]
pub struct Obstacles {
    /// Each polygon's vertices, counter-clockwise, without the ring's closing vertex.
    polygons: Vec<Vec<Vec2>>,
    /// Every edge, polygon by polygon, from each vertex to the next counter-clockwise.
    edges: Vec<Segment>,
    /// Each polygon's bounding box, to skip polygons a query cannot be decided by.
    boxes: Vec<Aabb>,
}

/// An axis-aligned box `[min.x, max.x] x [min.y, max.y]` and where its polygon's edges
/// sit in `Obstacles::edges`.
#[derive(Debug, Clone, Copy)]
struct Aabb {
    min: Vec2,
    max: Vec2,
    edges: (usize, usize),
}

impl Aabb {
    fn of(polygon: &[Vec2], first_edge: usize) -> Self {
        let (mut min, mut max) = (polygon[0], polygon[0]);
        for v in polygon {
            min = min.inf(v);
            max = max.sup(v);
        }
        Aabb { min, max, edges: (first_edge, first_edge + polygon.len()) }
    }

    /// Whether `p.y` lies in `[min.y, max.y)`: [`inside`]'s crossing rule counts no
    /// edge of the polygon otherwise (each edge's `y` span lies within the box's).
    fn spans_y(&self, p: Vec2) -> bool {
        self.min.y <= p.y && p.y < self.max.y
    }

    /// Whether every edge of the box's polygon is, as `parry` computes it, farther
    /// from `p` than `bound`: the box's distance exceeds `bound` by far more than the
    /// rounding of either (`1e-9` relative to the coordinates, whose `f64` errors are
    /// near `1e-16` relative). False for a NaN `p` or an infinite `bound`; a square
    /// that overflows to infinity means a distance beyond any finite `bound`.
    fn farther_than(&self, p: Vec2, bound: f64) -> bool {
        if p.x.is_nan() || p.y.is_nan() {
            return false;
        }
        let dx = (self.min.x - p.x).max(p.x - self.max.x).max(0.0);
        let dy = (self.min.y - p.y).max(p.y - self.max.y).max(0.0);
        let scale = p.x.abs().max(p.y.abs()).max(self.min.abs().max()).max(self.max.abs().max());
        let limit = bound + 1e-9 * (1.0 + scale + bound);
        dx * dx + dy * dy > limit * limit
    }
}

impl Obstacles {
    /// Checks the rings and stores them counter-clockwise.
    ///
    /// # Errors
    /// [`SimError::InvalidObstacle`] naming the polygon (and vertex) for a ring that is
    /// open (last vertex not the first), has fewer than 3 distinct vertices, a NaN,
    /// infinite or out-of-range vertex, two consecutive equal vertices, no area, or
    /// edges that cross or touch other than at their shared vertex; or for more than
    /// [`MAX_OBSTACLE_VERTICES`] vertices in all.
    pub fn new(rings: &[Ring]) -> Result<Self, SimError> {
        let total: usize = rings.iter().map(|r| r.len().saturating_sub(1)).sum();
        if total > MAX_OBSTACLE_VERTICES {
            return Err(SimError::InvalidObstacle {
                polygon: 0,
                problem: format!("{total} vertices in all, more than the {MAX_OBSTACLE_VERTICES} accepted"),
            });
        }
        let mut polygons = Vec::with_capacity(rings.len());
        for (index, ring) in rings.iter().enumerate() {
            polygons.push(polygon_of(ring).map_err(|problem| SimError::InvalidObstacle { polygon: index, problem })?);
        }
        let edges = polygons
            .iter()
            .flat_map(|p| (0..p.len()).map(|i| Segment::new(point(p[i]), point(p[(i + 1) % p.len()]))))
            .collect();
        let mut first_edge = 0;
        let boxes = polygons
            .iter()
            .map(|p| {
                let b = Aabb::of(p, first_edge);
                first_edge += p.len();
                b
            })
            .collect();
        Ok(Obstacles { polygons, edges, boxes })
    }

    /// Whether there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.polygons.is_empty()
    }

    /// The polygons, counter-clockwise, without closing vertices.
    pub fn polygons(&self) -> &[Vec<Vec2>] {
        &self.polygons
    }

    /// How many edges the polygons have together.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The polygons as ORCA obstacles, processed (RVO2 wants them counter-clockwise).
    pub fn orca_set(&self) -> ObstacleSet {
        let mut set = ObstacleSet::new();
        for polygon in &self.polygons {
            // Validation already rejected what ORCA would refuse.
            let _ = set.add_polygon(polygon).expect("a validated polygon is a valid ORCA obstacle");
        }
        set.process();
        set
    }

    /// Whether `p` lies strictly inside some polygon (even-odd rule; a point on an edge
    /// is at distance 0 from it, which [`Obstacles::clearance`] reports).
    pub fn contains(&self, p: Vec2) -> bool {
        self.polygons.iter().zip(&self.boxes).any(|(polygon, b)| b.spans_y(p) && inside(polygon, p))
    }

    /// Distance from `p` to the nearest obstacle edge, negated when `p` is inside a
    /// polygon; infinite without obstacles. A disc of radius `r` at `p` touches an
    /// obstacle exactly when this is below `r`.
    ///
    /// # Performance
    /// A polygon whose bounding box lies clearly beyond the nearest edge found so far
    /// cannot lower the minimum and is skipped; the minimum is the same.
    pub fn clearance(&self, p: Vec2) -> f64 {
        let mut nearest = f64::INFINITY;
        for b in &self.boxes {
            if b.farther_than(p, nearest) {
                continue;
            }
            for e in &self.edges[b.edges.0..b.edges.1] {
                nearest = nearest.min(e.distance_to_local_point(&point(p), true));
            }
        }
        if self.contains(p) {
            -nearest
        } else {
            nearest
        }
    }

    /// Lowers the [`crate::BEAMS`] readings in `out` (local frame `frame`, laser at its
    /// origin) to the first obstacle hit within `range`; every beam reads 0 from inside
    /// a polygon. Back faces are skipped: from outside a polygon, a ray meets one of
    /// its edges facing the origin first (grazing hits included), so they never decide.
    pub fn scan(&self, frame: &LocalFrame, range: f64, out: &mut [f32]) {
        let origin = frame.origin();
        if self.contains(origin) {
            out.fill(0.0);
            return;
        }
        // A polygon clearly beyond the range has every edge beyond it: skipped below too.
        let near = self.boxes.iter().filter(|b| !b.farther_than(origin, range));
        for edge in near.flat_map(|b| &self.edges[b.edges.0..b.edges.1]) {
            let (a, b) = (vec(edge.a), vec(edge.b));
            let along = b - a;
            // The origin lies left of (inside) the edge's line by more than rounding.
            if along.perp(&(origin - a)) > BACK_FACE_TOLERANCE * along.norm() {
                continue;
            }
            if edge.distance_to_local_point(&point(origin), true) >= range {
                continue;
            }
            cast_segment(frame.point_to_local(a), frame.point_to_local(b), range, out);
        }
    }
}

/// How far (m) inside an edge's line the origin must be for the edge to count as a back
/// face: a tolerance far above rounding, far below any geometry a test could tell.
const BACK_FACE_TOLERANCE: f64 = 1e-9;

fn point(v: Vec2) -> Point<f64> {
    Point::new(v.x, v.y)
}

fn vec(p: Point<f64>) -> Vec2 {
    Vec2::new(p.x, p.y)
}

/// Even-odd test of `p` against one polygon (crossings of a ray toward `+x`).
fn inside(polygon: &[Vec2], p: Vec2) -> bool {
    let mut odd = false;
    let n = polygon.len();
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                odd = !odd;
            }
        }
    }
    odd
}

/// The ring as a counter-clockwise polygon without its closing vertex, or what is wrong.
fn polygon_of(ring: &Ring) -> Result<Vec<Vec2>, String> {
    for (i, &[x, y]) in ring.iter().enumerate() {
        if !(x.is_finite() && y.is_finite()) {
            return Err(format!("vertex {i} must be finite, got [{x}, {y}]"));
        }
        if x.abs() > MAX_OBSTACLE_COORDINATE || y.abs() > MAX_OBSTACLE_COORDINATE {
            return Err(format!(
                "vertex {i} must have |x| and |y| at most {MAX_OBSTACLE_COORDINATE:e} m, got [{x}, {y}]"
            ));
        }
    }
    let (Some(first), Some(last)) = (ring.first(), ring.last()) else {
        return Err("has no vertices; a polygon is a closed ring [[x, y], ..., first vertex again]".into());
    };
    if ring.len() < 2 || first != last {
        return Err(format!(
            "is open: its last vertex {last:?} is not its first {first:?} (write the ring closed, the first vertex again at the end)"
        ));
    }
    let mut polygon: Vec<Vec2> = ring[..ring.len() - 1].iter().map(|&[x, y]| Vec2::new(x, y)).collect();
    let n = polygon.len();
    if n < 3 {
        return Err(format!("needs at least 3 distinct vertices, got {n}"));
    }
    for i in 0..n {
        let j = (i + 1) % n;
        // ORCA needs each edge's direction; a length that underflows has none.
        if (polygon[j] - polygon[i]).norm_squared() < f64::MIN_POSITIVE {
            return Err(format!("vertices {i} and {j} coincide: every edge needs a length"));
        }
    }
    let area: f64 = (0..n).map(|i| polygon[i].perp(&polygon[(i + 1) % n])).sum::<f64>() * 0.5;
    for i in 0..n {
        for j in i + 1..n {
            if let Some(problem) = edges_meet(&polygon, i, j) {
                return Err(problem);
            }
        }
    }
    if area == 0.0 {
        return Err("has no area (its vertices lie on one line)".into());
    }
    if area < 0.0 {
        polygon.reverse();
    }
    Ok(polygon)
}

/// Whether edges `i` and `j > i` of the ring meet anywhere but at a vertex they share,
/// said as the error; collinear overlaps of neighbours count, touching corners do not.
fn edges_meet(polygon: &[Vec2], i: usize, j: usize) -> Option<String> {
    let n = polygon.len();
    let (a, b) = (polygon[i], polygon[(i + 1) % n]);
    let (c, d) = (polygon[j], polygon[(j + 1) % n]);
    let neighbours = j == i + 1 || (i == 0 && j == n - 1);
    if neighbours {
        // They share one vertex; they meet elsewhere only by doubling back along a line.
        let (shared, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
        let (u, v) = (p - shared, q - shared);
        if u.perp(&v) == 0.0 && u.dot(&v) > 0.0 {
            return Some(format!("edges {i} and {j} fold back onto each other"));
        }
        return None;
    }
    let seg = |p: Vec2, q: Vec2| Segment::new(point(p), point(q));
    let (s, t) = (seg(a, b), seg(c, d));
    let dist = parry2d_f64::query::distance(
        &parry2d_f64::math::Isometry::identity(),
        &s,
        &parry2d_f64::math::Isometry::identity(),
        &t,
    )
    .unwrap_or(f64::INFINITY);
    (dist == 0.0).then(|| format!("is self-intersecting: edges {i} and {j} cross or touch"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, side: f64) -> Ring {
        vec![[x0, y0], [x0 + side, y0], [x0 + side, y0 + side], [x0, y0 + side], [x0, y0]]
    }

    #[test]
    fn clockwise_rings_are_stored_counter_clockwise() {
        let mut ring = square(0.0, 0.0, 1.0);
        ring.reverse();
        let o = Obstacles::new(&[ring]).unwrap();
        let p = &o.polygons()[0];
        let area: f64 = (0..4).map(|i| p[i].perp(&p[(i + 1) % 4])).sum();
        assert!(area > 0.0);
    }

    #[test]
    fn clearance_is_signed_distance_to_the_boundary() {
        let o = Obstacles::new(&[square(0.0, 0.0, 2.0)]).unwrap();
        assert_eq!(o.clearance(Vec2::new(1.0, 1.0)), -1.0);
        assert_eq!(o.clearance(Vec2::new(3.0, 1.0)), 1.0);
        assert_eq!(o.clearance(Vec2::new(2.0, 1.0)), 0.0);
        assert_eq!(Obstacles::default().clearance(Vec2::zeros()), f64::INFINITY);
    }

    #[test]
    fn bad_rings_are_named() {
        let err = |ring: Ring| Obstacles::new(&[square(5.0, 5.0, 1.0), ring]).unwrap_err().to_string();
        assert!(err(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]).starts_with("obstacles[1]: is open"));
        assert!(err(vec![[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]).contains("at least 3 distinct"));
        assert!(err(vec![[0.0, 0.0], [f64::NAN, 0.0], [1.0, 1.0], [0.0, 0.0]]).contains("vertex 1 must be finite"));
        let bowtie = vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
        assert!(err(bowtie).contains("self-intersecting: edges 0 and 2"));
        let flat = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 0.0]];
        assert!(err(flat).contains("fold back"));
        let repeated = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]];
        assert!(err(repeated).contains("vertices 1 and 2 coincide"));
        assert!(err(vec![[0.0, 0.0], [1e7, 0.0], [1.0, 1.0], [0.0, 0.0]]).contains("vertex 1 must have |x|"));
    }
}
