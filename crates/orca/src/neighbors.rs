//! Which agents an agent considers: RVO2's rule, with ties broken by index.
//!
//! An agent considers the `max_neighbors` visible agents (every agent, for one that
//! [`Agent::sees_invisible`]) closest to it whose centres lie strictly within
//! `neighbor_dist`, ordered by increasing distance. RVO2 orders equal
//! distances by its tree's visiting order; here the order is `(distance², index)`, a
//! total order, so the result does not depend on how the search visits candidates and
//! the kd-tree gives exactly what brute force gives.

use crate::{Agent, Vec2};

/// The chosen neighbours of one agent: `(distance², index)` pairs, closest first.
#[derive(Debug, Clone, Default)]
pub struct AgentNeighbors {
    items: Vec<(f64, usize)>,
    capacity: usize,
    range_sq: f64,
}

impl AgentNeighbors {
    fn reset(&mut self, capacity: usize, range_sq: f64) {
        self.items.clear();
        self.capacity = capacity;
        self.range_sq = range_sq;
    }

    /// The chosen neighbours, closest first.
    pub fn as_slice(&self) -> &[(f64, usize)] {
        &self.items
    }

    fn is_full(&self) -> bool {
        self.items.len() >= self.capacity
    }

    /// Whether anything at squared distance `dist_sq` or more, with index `min_index`
    /// or more, could still be taken. Once full, a tie in distance passes only if it
    /// may still win on index.
    fn may_take(&self, dist_sq: f64, min_index: usize) -> bool {
        match self.items.last() {
            Some(&worst) if self.is_full() => (dist_sq, min_index) < worst,
            _ => self.capacity > 0 && dist_sq < self.range_sq,
        }
    }

    #[inline]
    fn offer(&mut self, dist_sq: f64, index: usize) {
        if dist_sq >= self.range_sq {
            return;
        }
        let key = (dist_sq, index);
        let len = self.items.len();
        if len >= self.capacity {
            match self.items.last_mut() {
                // Replace the worst, then sift the newcomer down into place.
                Some(worst) if key < *worst => *worst = key,
                _ => return,
            }
        } else {
            self.items.push(key);
        }
        let mut i = self.items.len() - 1;
        while i > 0 && key < self.items[i - 1] {
            self.items[i] = self.items[i - 1];
            i -= 1;
        }
        self.items[i] = key;
    }

    /// [`AgentNeighbors::offer`] for an `index` above every index held, as when
    /// candidates come in index order. The newcomer then loses every distance tie, so
    /// the `(distance², index)` comparisons reduce to `distance² <` (NaN included:
    /// the tuple's `<` is false wherever the first components do not order): one float
    /// comparison each instead of a tuple's.
    #[inline]
    fn offer_ascending(&mut self, dist_sq: f64, index: usize) {
        if dist_sq >= self.range_sq {
            return;
        }
        let len = self.items.len();
        let mut i = if len >= self.capacity {
            match self.items.last() {
                Some(worst) if dist_sq < worst.0 => len - 1,
                _ => return,
            }
        } else {
            self.items.push((dist_sq, index));
            len
        };
        while i > 0 && dist_sq < self.items[i - 1].0 {
            self.items[i] = self.items[i - 1];
            i -= 1;
        }
        self.items[i] = (dist_sq, index);
    }
}

/// Fills `out` with agent `me`'s neighbours by checking every agent.
pub fn brute_force_neighbors(agents: &[Agent], me: usize, out: &mut AgentNeighbors) {
    let agent = &agents[me];
    out.reset(agent.params.max_neighbors, agent.params.neighbor_dist * agent.params.neighbor_dist);
    for (j, other) in agents.iter().enumerate() {
        if j != me && (other.visible || agent.sees_invisible) {
            out.offer_ascending((agent.position - other.position).norm_squared(), j);
        }
    }
}

/// Maximum agents in a leaf, as RVO2.
const MAX_LEAF_SIZE: usize = 10;

#[derive(Debug, Clone, Copy, Default)]
struct TreeNode {
    begin: usize,
    end: usize,
    left: usize,
    right: usize,
    /// The smallest agent index in the node, to prune ties (coincident agents).
    min_index: usize,
    min: [f64; 2],
    max: [f64; 2],
}

/// A kd-tree over the visible agents' positions, rebuilt every step.
///
/// # Performance
/// Building is `O(N log N)`, coincident agents included; a query visits `O(log N + max_neighbors)` nodes for
/// spread-out crowds, which keeps N = 2000 fast where brute force is quadratic.
#[derive(Debug, Clone, Default)]
pub struct KdTree {
    order: Vec<usize>,
    points: Vec<Vec2>,
    /// `(position, index)` in tree order, so a leaf's agents sit side by side in memory.
    leaves: Vec<(Vec2, usize)>,
    nodes: Vec<TreeNode>,
    /// The invisible agents, which only observers that see them offer themselves.
    hidden: Vec<usize>,
}

impl KdTree {
    /// An empty tree.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuilds the tree over `agents` (only the visible ones are indexed).
    pub fn build(&mut self, agents: &[Agent]) {
        self.order.clear();
        self.order.extend(agents.iter().enumerate().filter(|(_, a)| a.visible).map(|(i, _)| i));
        self.points.clear();
        self.points.extend(agents.iter().map(|a| a.position));
        self.nodes.clear();
        if !self.order.is_empty() {
            self.nodes.resize(2 * self.order.len() - 1, TreeNode::default());
            self.build_node(0, self.order.len(), 0);
        }
        self.leaves.clear();
        self.leaves.extend(self.order.iter().map(|&i| (self.points[i], i)));
        self.hidden.clear();
        self.hidden.extend(agents.iter().enumerate().filter(|(_, a)| !a.visible).map(|(i, _)| i));
    }

    fn build_node(&mut self, begin: usize, end: usize, node: usize) {
        let mut min = [f64::INFINITY; 2];
        let mut max = [f64::NEG_INFINITY; 2];
        let mut min_index = usize::MAX;
        for &i in &self.order[begin..end] {
            min_index = min_index.min(i);
            let p = self.points[i];
            for axis in 0..2 {
                min[axis] = min[axis].min(p[axis]);
                max[axis] = max[axis].max(p[axis]);
            }
        }
        self.nodes[node] = TreeNode { begin, end, left: 0, right: 0, min_index, min, max };
        if end - begin <= MAX_LEAF_SIZE {
            return;
        }
        let axis = if max[0] - min[0] > max[1] - min[1] { 0 } else { 1 };
        let split = 0.5 * (max[axis] + min[axis]);
        // Hoare-style partition: [begin, mid) below the split value, [mid, end) at or above.
        let (mut lo, mut hi) = (begin, end);
        while lo < hi {
            if self.points[self.order[lo]][axis] < split {
                lo += 1;
            } else {
                hi -= 1;
                self.order.swap(lo, hi);
            }
        }
        // No agent below the split value (or all of them, when coordinates near f64::MAX
        // overflow the midpoint): the box is a point (all agents coincide), or too thin
        // for the midpoint to fall strictly inside it. Split by count instead,
        // lower indices left, so the depth stays `O(log N)` and the build `O(N log N)`
        // however many agents coincide. Which agents share a leaf never changes the
        // answer: neighbours are ordered by `(distance², index)` alone.
        let mid = if lo == begin || lo == end {
            let half = (end - begin) / 2;
            let _ = self.order[begin..end].select_nth_unstable(half);
            begin + half
        } else {
            lo
        };
        let left = node + 1;
        let right = node + 2 * (mid - begin);
        self.nodes[node].left = left;
        self.nodes[node].right = right;
        self.build_node(begin, mid, left);
        self.build_node(mid, end, right);
    }

    /// Fills `out` with agent `me`'s neighbours; equal to [`brute_force_neighbors`].
    pub fn neighbors(&self, agents: &[Agent], me: usize, out: &mut AgentNeighbors) {
        let agent = &agents[me];
        out.reset(agent.params.max_neighbors, agent.params.neighbor_dist * agent.params.neighbor_dist);
        if !self.nodes.is_empty() && out.capacity > 0 {
            self.query(0, me, agent.position, out);
        }
        if agent.sees_invisible {
            // The order is total, so offering these after the search gives brute force's set.
            for &j in self.hidden.iter().filter(|&&j| j != me) {
                out.offer((agent.position - self.points[j]).norm_squared(), j);
            }
        }
    }

    fn box_distance_sq(&self, node: usize, p: Vec2) -> f64 {
        let n = &self.nodes[node];
        let mut d = 0.0;
        for axis in 0..2 {
            let below = (n.min[axis] - p[axis]).max(0.0);
            let above = (p[axis] - n.max[axis]).max(0.0);
            d += below * below + above * above;
        }
        d
    }

    fn query(&self, node: usize, me: usize, p: Vec2, out: &mut AgentNeighbors) {
        let n = self.nodes[node];
        if n.end - n.begin <= MAX_LEAF_SIZE {
            for &(q, j) in &self.leaves[n.begin..n.end] {
                if j != me {
                    out.offer((p - q).norm_squared(), j);
                }
            }
            return;
        }
        let dl = (self.box_distance_sq(n.left, p), self.nodes[n.left].min_index);
        let dr = (self.box_distance_sq(n.right, p), self.nodes[n.right].min_index);
        let (near, d_near, far, d_far) = if dl < dr { (n.left, dl, n.right, dr) } else { (n.right, dr, n.left, dl) };
        if out.may_take(d_near.0, d_near.1) {
            self.query(near, me, p, out);
            if out.may_take(d_far.0, d_far.1) {
                self.query(far, me, p, out);
            }
        }
    }
}
