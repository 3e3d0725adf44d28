//! Static polygon obstacles, processed as RVO2 processes them.
//!
//! RVO2 stores each polygon as a ring of vertices (edge `i` runs from vertex `i` to its
//! `next`), marks vertices convex or not, and builds a binary space partition of the
//! edges in which an edge that straddles a split line is cut in two, adding a vertex.
//! The cut edges and the tree's visiting order decide which obstacle ORCA lines an
//! agent gets and in what order, so this module reproduces the partition exactly.

use crate::geometry::{det, left_of};
use crate::{OrcaError, Vec2, EPSILON};

/// One obstacle vertex and the edge that leaves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleVertex {
    /// The vertex.
    pub point: Vec2,
    /// Unit direction of the edge from this vertex to `next`.
    pub direction: Vec2,
    /// Index of the next vertex along the polygon.
    pub next: usize,
    /// Index of the previous vertex along the polygon.
    pub previous: usize,
    /// Whether the polygon is convex at this vertex (always true for a 2-vertex segment
    /// and for vertices added by the partition).
    pub convex: bool,
}

/// A partition node: its splitting edge and children. The edge's end points and squared
/// length are copied in once the tree is built, so a query reads one node instead of
/// chasing two vertices; they are the values it would compute from them, bit for bit.
#[derive(Debug, Clone, Copy)]
struct Node {
    vertex: usize,
    left: Option<usize>,
    right: Option<usize>,
    p1: Vec2,
    p2: Vec2,
    /// `(p2 - p1).norm_squared()`.
    length_sq: f64,
}

/// A processed set of obstacles: vertices (including those added by splitting) and the
/// partition tree used to find an agent's obstacle neighbours.
#[derive(Debug, Clone, Default)]
pub struct ObstacleSet {
    vertices: Vec<ObstacleVertex>,
    nodes: Vec<Node>,
    root: Option<usize>,
    /// Whether polygons were added since the tree was last built.
    pending: bool,
}

impl ObstacleSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a polygon (vertices counter-clockwise; agents stay outside) or, with two
    /// vertices, a segment. Call [`ObstacleSet::process`] before use.
    ///
    /// # Returns
    /// The index of the polygon's first vertex.
    pub fn add_polygon(&mut self, vertices: &[Vec2]) -> Result<usize, OrcaError> {
        if vertices.len() < 2 {
            return Err(OrcaError::TooFewVertices { count: vertices.len() });
        }
        for (index, v) in vertices.iter().enumerate() {
            crate::agent::check_vector("obstacle vertex", index, *v, crate::MAX_COORDINATE)?;
        }
        let n = vertices.len();
        for i in 0..n {
            // An edge whose squared length underflows has no computable direction.
            let length_sq = (vertices[(i + 1) % n] - vertices[i]).norm_squared();
            if length_sq.is_nan() || length_sq < f64::MIN_POSITIVE {
                return Err(OrcaError::DegenerateEdge { index: i });
            }
        }
        let first = self.vertices.len();
        for i in 0..n {
            let prev = vertices[(i + n - 1) % n];
            let next = vertices[(i + 1) % n];
            let convex = n == 2 || left_of(prev, vertices[i], next) >= 0.0;
            self.vertices.push(ObstacleVertex {
                point: vertices[i],
                direction: (next - vertices[i]).normalize(),
                next: first + (i + 1) % n,
                previous: first + (i + n - 1) % n,
                convex,
            });
        }
        self.pending = true;
        Ok(first)
    }

    /// Builds the partition tree (splitting straddling edges), as RVO2's
    /// `processObstacles`. Idempotent while no polygon is added.
    pub fn process(&mut self) {
        if !self.pending {
            return;
        }
        // RVO2 rebuilds from every vertex, including those a previous build added.
        self.nodes.clear();
        let all: Vec<usize> = (0..self.vertices.len()).collect();
        self.root = self.build(&all);
        // The vertices change only here: copy each node's final edge in.
        for node in &mut self.nodes {
            let v = self.vertices[node.vertex];
            node.p1 = v.point;
            node.p2 = self.vertices[v.next].point;
            node.length_sq = (node.p2 - node.p1).norm_squared();
        }
        self.pending = false;
    }

    /// Whether polygons were added since the last [`ObstacleSet::process`].
    pub fn needs_processing(&self) -> bool {
        self.pending
    }

    /// All vertices, including those added by splitting.
    pub fn vertices(&self) -> &[ObstacleVertex] {
        &self.vertices
    }

    /// Whether no processed obstacle exists (agents then get no obstacle lines).
    pub fn is_empty(&self) -> bool {
        self.root.is_none()
    }

    fn build(&mut self, edges: &[usize]) -> Option<usize> {
        if edges.is_empty() {
            return None;
        }
        // Pick the edge whose line splits the others most evenly, RVO2's rule with its
        // early exit (which affects the choice only through ties).
        let mut optimal = 0;
        let (mut min_left, mut min_right) = (edges.len(), edges.len());
        for (i, &ei) in edges.iter().enumerate() {
            let (i1, i2) = (self.vertices[ei].point, self.vertices[self.vertices[ei].next].point);
            let (mut left, mut right) = (0usize, 0usize);
            for (j, &ej) in edges.iter().enumerate() {
                if i == j {
                    continue;
                }
                let j1 = self.vertices[ej].point;
                let j2 = self.vertices[self.vertices[ej].next].point;
                let l1 = left_of(i1, i2, j1);
                let l2 = left_of(i1, i2, j2);
                if l1 >= -EPSILON && l2 >= -EPSILON {
                    left += 1;
                } else if l1 <= EPSILON && l2 <= EPSILON {
                    right += 1;
                } else {
                    left += 1;
                    right += 1;
                }
                if (left.max(right), left.min(right)) >= (min_left.max(min_right), min_left.min(min_right)) {
                    break;
                }
            }
            if (left.max(right), left.min(right)) < (min_left.max(min_right), min_left.min(min_right)) {
                min_left = left;
                min_right = right;
                optimal = i;
            }
        }

        let split = edges[optimal];
        let (i1, i2) = (self.vertices[split].point, self.vertices[self.vertices[split].next].point);
        let mut left_edges = Vec::with_capacity(min_left);
        let mut right_edges = Vec::with_capacity(min_right);
        for (j, &ej) in edges.iter().enumerate() {
            if j == optimal {
                continue;
            }
            let j2_index = self.vertices[ej].next;
            let j1 = self.vertices[ej].point;
            let j2 = self.vertices[j2_index].point;
            let l1 = left_of(i1, i2, j1);
            let l2 = left_of(i1, i2, j2);
            if l1 >= -EPSILON && l2 >= -EPSILON {
                left_edges.push(ej);
            } else if l1 <= EPSILON && l2 <= EPSILON {
                right_edges.push(ej);
            } else {
                // Edge j straddles the split line: cut it where it crosses.
                let t = det(i2 - i1, j1 - i1) / det(i2 - i1, j1 - j2);
                let new_index = self.vertices.len();
                self.vertices.push(ObstacleVertex {
                    point: j1 + t * (j2 - j1),
                    direction: self.vertices[ej].direction,
                    next: j2_index,
                    previous: ej,
                    convex: true,
                });
                self.vertices[ej].next = new_index;
                self.vertices[j2_index].previous = new_index;
                if l1 > 0.0 {
                    left_edges.push(ej);
                    right_edges.push(new_index);
                } else {
                    right_edges.push(ej);
                    left_edges.push(new_index);
                }
            }
        }
        let node = self.nodes.len();
        self.nodes.push(Node {
            vertex: split,
            left: None,
            right: None,
            p1: Vec2::zeros(),
            p2: Vec2::zeros(),
            length_sq: 0.0,
        });
        let left = self.build(&left_edges);
        let right = self.build(&right_edges);
        self.nodes[node].left = left;
        self.nodes[node].right = right;
        Some(node)
    }

    /// The obstacle edges (by first vertex) within `sqrt(range_sq)` of `position` whose
    /// outside faces it, closest first, in RVO2's order; written into `out`. As in RVO2,
    /// polygons added since the last [`ObstacleSet::process`] are not seen.
    ///
    /// # Performance
    /// RVO2's recursive walk of the partition, unrolled onto a fixed stack of
    /// `QUERY_STACK` nodes (a subtree deeper than that is walked by recursion): the
    /// same nodes in the same order, so the same list, without a call per node.
    pub fn neighbors(&self, position: Vec2, range_sq: f64, out: &mut Vec<(f64, usize)>) {
        out.clear();
        self.walk(self.root, position, range_sq, out);
    }

    /// RVO2's `queryObstacleTreeRecursive` from `node`: the near side of each node's
    /// line, then the node's own edge and its far side if the line lies within range.
    fn walk(&self, mut node: Option<usize>, position: Vec2, range_sq: f64, out: &mut Vec<(f64, usize)>) {
        // Nodes whose near side is being walked, with the agent's `left_of` their line.
        let mut stack = [(0usize, 0.0f64); QUERY_STACK];
        let mut depth = 0;
        loop {
            while let Some(n) = node {
                if depth == QUERY_STACK {
                    self.walk(node, position, range_sq, out);
                    break;
                }
                let nd = &self.nodes[n];
                let agent_left_of_line = left_of(nd.p1, nd.p2, position);
                stack[depth] = (n, agent_left_of_line);
                depth += 1;
                node = if agent_left_of_line >= 0.0 { nd.left } else { nd.right };
            }
            if depth == 0 {
                return;
            }
            depth -= 1;
            let (n, agent_left_of_line) = stack[depth];
            let nd = &self.nodes[n];
            let dist_sq_line = agent_left_of_line * agent_left_of_line / nd.length_sq;
            node = None;
            if dist_sq_line < range_sq {
                if agent_left_of_line < 0.0 {
                    // The agent is on the edge's outer (right) side.
                    let dist_sq = segment_distance_sq(nd.p1, nd.p2, nd.length_sq, position);
                    if dist_sq < range_sq {
                        insert_sorted(out, (dist_sq, nd.vertex));
                    }
                }
                node = if agent_left_of_line >= 0.0 { nd.right } else { nd.left };
            }
        }
    }

    /// The recursive walk [`ObstacleSet::walk`] unrolls, RVO2's code line for line.
    #[cfg(test)]
    fn query(&self, node: Option<usize>, position: Vec2, range_sq: f64, out: &mut Vec<(f64, usize)>) {
        let Some(node) = node.map(|n| &self.nodes[n]) else { return };
        let (p1, p2) = (node.p1, node.p2);
        let agent_left_of_line = left_of(p1, p2, position);
        let (near, far) = if agent_left_of_line >= 0.0 { (node.left, node.right) } else { (node.right, node.left) };
        self.query(near, position, range_sq, out);
        let dist_sq_line = agent_left_of_line * agent_left_of_line / node.length_sq;
        if dist_sq_line < range_sq {
            if agent_left_of_line < 0.0 {
                // The agent is on the edge's outer (right) side.
                let dist_sq = segment_distance_sq(p1, p2, node.length_sq, position);
                if dist_sq < range_sq {
                    insert_sorted(out, (dist_sq, node.vertex));
                }
            }
            self.query(far, position, range_sq, out);
        }
    }
}

/// Depth of [`ObstacleSet::walk`]'s fixed stack; RVO2's balanced splits keep a
/// partition of thousands of edges well within it.
const QUERY_STACK: usize = 48;

/// Squared distance from `p` to the segment `a`-`b` (`length_sq = |b - a|²`),
/// computed as RVO2 does.
fn segment_distance_sq(a: Vec2, b: Vec2, length_sq: f64, p: Vec2) -> f64 {
    let ab = b - a;
    let r = (p - a).dot(&ab) / length_sq;
    if r < 0.0 {
        (p - a).norm_squared()
    } else if r > 1.0 {
        (p - b).norm_squared()
    } else {
        (p - (a + r * ab)).norm_squared()
    }
}

/// Inserts after every entry with a distance not greater, as RVO2's insertion sort.
///
/// # Performance
/// Walks down from the end instead of `Vec::insert`'s `memmove`, which costs more than
/// the few entries it moves (the list holds no NaN: only distances below the range
/// enter).
fn insert_sorted(out: &mut Vec<(f64, usize)>, item: (f64, usize)) {
    let mut at = out.len();
    out.push(item);
    while at > 0 && out[at - 1].0 > item.0 {
        out[at] = out[at - 1];
        at -= 1;
    }
    out[at] = item;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small xorshift generator: the test counts what it lists over all its cases (a
    /// too-small count fails), which proptest's independent cases would not allow.
    struct Xorshift(u64);

    impl Xorshift {
        fn unit(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The recursive walk's list, for comparison.
    fn recursive(set: &ObstacleSet, position: Vec2, range_sq: f64) -> Vec<(f64, usize)> {
        let mut out = Vec::new();
        set.query(set.root, position, range_sq, &mut out);
        out
    }

    #[test]
    fn unrolled_walk_lists_what_rvo2s_recursion_lists() {
        let mut rng = Xorshift(0x9e37_79b9_7f4a_7c15);
        let mut out = Vec::new();
        let mut listed = 0;
        for case in 0..200 {
            let mut set = ObstacleSet::new();
            // Squares and triangles at random, overlapping ones included (RVO2 cuts the
            // edges that straddle a split line), and a segment now and then.
            for _ in 0..1 + case % 12 {
                let (cx, cy, s) = (rng.unit() * 20.0 - 10.0, rng.unit() * 20.0 - 10.0, 0.2 + rng.unit() * 3.0);
                let polygon = match case % 3 {
                    0 => {
                        vec![Vec2::new(cx, cy), Vec2::new(cx + s, cy), Vec2::new(cx + s, cy + s), Vec2::new(cx, cy + s)]
                    }
                    1 => vec![Vec2::new(cx, cy), Vec2::new(cx + s, cy + 0.3 * s), Vec2::new(cx + 0.2 * s, cy + s)],
                    _ => vec![Vec2::new(cx, cy), Vec2::new(cx + s, cy - s)],
                };
                let _ = set.add_polygon(&polygon).unwrap();
            }
            set.process();
            for _ in 0..50 {
                let p = Vec2::new(rng.unit() * 30.0 - 15.0, rng.unit() * 30.0 - 15.0);
                let range_sq = (rng.unit() * 8.0).powi(2);
                set.neighbors(p, range_sq, &mut out);
                let expected = recursive(&set, p, range_sq);
                assert_eq!(out.len(), expected.len(), "case {case} at {p:?}");
                for (a, b) in out.iter().zip(&expected) {
                    assert_eq!((a.0.to_bits(), a.1), (b.0.to_bits(), b.1), "case {case} at {p:?}");
                }
                listed += out.len();
            }
        }
        assert!(listed > 5_000, "the cases list too few edges to test anything: {listed}");
    }

    #[test]
    fn a_partition_deeper_than_the_stack_is_walked_in_the_same_order() {
        // A convex polygon: every edge's line has all the others on one side, so the
        // partition is a path as deep as the polygon has edges.
        let mut set = ObstacleSet::new();
        let ring: Vec<Vec2> = (0..200)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 200.0;
                Vec2::new(5.0 * a.cos(), 5.0 * a.sin())
            })
            .collect();
        let _ = set.add_polygon(&ring).unwrap();
        set.process();
        fn depth(set: &ObstacleSet, node: Option<usize>) -> usize {
            node.map_or(0, |n| 1 + depth(set, set.nodes[n].left).max(depth(set, set.nodes[n].right)))
        }
        assert!(depth(&set, set.root) > 2 * QUERY_STACK, "depth {}", depth(&set, set.root));
        let (mut out, mut listed) = (Vec::new(), 0);
        for i in 0..100 {
            let p = Vec2::new(i as f64 * 0.3 - 15.0, (i % 7) as f64 * 2.0 - 6.0);
            set.neighbors(p, 100.0, &mut out);
            assert_eq!(out, recursive(&set, p, 100.0), "at {p:?}");
            listed += out.len();
        }
        assert!(listed > 1000, "too few edges listed to test anything: {listed}");
    }
}
