//! One agent's new velocity: its ORCA lines from obstacles and neighbours, then the
//! linear programs. Mirrors RVO2's `Agent::computeNewVelocity` branch for branch; the
//! imminent horizon (`AgentParams::imminent_horizon`, off by default) is ours.

use crate::geometry::{det, normalize_or_zero, perp};
use crate::linear_program::{linear_program2, linear_program3, Line};
use crate::neighbors::{brute_force_neighbors, AgentNeighbors, KdTree};
use crate::{Agent, ObstacleSet, Vec2, EPSILON};

/// Below this many agents brute force beats building a tree; the answer is the same.
const KD_TREE_MIN_AGENTS: usize = 48;

/// Reusable buffers for computing velocities, so that a step allocates nothing once
/// warm. Holds no state that affects results.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    tree: KdTree,
    agent_neighbors: AgentNeighbors,
    obstacle_neighbors: Vec<(f64, usize)>,
    lines: Vec<Line>,
    projected: Vec<Line>,
}

impl Workspace {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Computes every agent's new velocity (nothing moves), RVO2's first phase of a step.
///
/// # Arguments
/// * `obstacles` - must be processed ([`ObstacleSet::process`]).
/// * `out` - cleared and filled with one velocity per agent.
///
/// # Robustness
/// Never panics. For agents that pass [`Agent::validate`] (and a time step in
/// `[MIN_TIME, MAX_TIME]`) every velocity is finite; an agent whose state lies outside
/// those ranges and whose arithmetic overflows gets the zero velocity.
///
/// # Performance
/// Neighbours come from a kd-tree from 48 agents on (`KD_TREE_MIN_AGENTS`), by brute force
/// below; both give the same neighbours.
pub fn compute_new_velocities(
    agents: &[Agent],
    obstacles: &ObstacleSet,
    time_step: f64,
    ws: &mut Workspace,
    out: &mut Vec<Vec2>,
) {
    out.clear();
    let use_tree = agents.len() >= KD_TREE_MIN_AGENTS;
    if use_tree {
        ws.tree.build(agents);
    }
    for me in 0..agents.len() {
        if use_tree {
            ws.tree.neighbors(agents, me, &mut ws.agent_neighbors);
        } else {
            brute_force_neighbors(agents, me, &mut ws.agent_neighbors);
        }
        let agent = &agents[me];
        if obstacles.is_empty() {
            ws.obstacle_neighbors.clear();
        } else {
            let range = agent.params.time_horizon_obst * agent.params.max_speed + agent.params.planning_radius();
            obstacles.neighbors(agent.position, range * range, &mut ws.obstacle_neighbors);
        }
        let Workspace { agent_neighbors, obstacle_neighbors, lines, projected, .. } = ws;
        out.push(new_velocity(
            agents,
            me,
            agent_neighbors.as_slice(),
            obstacle_neighbors,
            obstacles,
            time_step,
            lines,
            projected,
        ));
    }
}

/// Agent `me`'s new velocity given its already chosen neighbours.
///
/// # Arguments
/// * `agent_neighbors`, `obstacle_neighbors` - `(distance², index)`, closest first.
/// * `lines`, `projected` - scratch buffers.
#[allow(clippy::too_many_arguments)]
pub fn new_velocity(
    agents: &[Agent],
    me: usize,
    agent_neighbors: &[(f64, usize)],
    obstacle_neighbors: &[(f64, usize)],
    obstacles: &ObstacleSet,
    time_step: f64,
    lines: &mut Vec<Line>,
    projected: &mut Vec<Line>,
) -> Vec2 {
    let agent = &agents[me];
    lines.clear();
    obstacle_lines(agent, obstacle_neighbors, obstacles, lines);
    // Obstacle edges are hard constraints; so is imminent contact, where it can be avoided.
    let num_obst_lines = lines.len();
    push_imminent_lines(agents, me, agent_neighbors, time_step, lines);
    let mut num_hard_lines = lines.len();
    let inv_time_horizon = 1.0 / agent.params.time_horizon;
    for &(_, j) in agent_neighbors {
        let other = &agents[j];
        let combined_radius = agent.params.planning_radius_against(other.velocity) + other.params.radius;
        lines.push(agent_line(agent, me, other, j, time_step, combined_radius, inv_time_horizon));
    }
    let max_speed = agent.params.max_speed;
    let (mut fail, mut result) = linear_program2(lines, max_speed, agent.pref_velocity, false);
    if fail < num_hard_lines && num_hard_lines > num_obst_lines {
        // The imminent contacts cannot all be avoided: RVO2's answer without them.
        let _ = lines.drain(num_obst_lines..num_hard_lines);
        num_hard_lines = num_obst_lines;
        (fail, result) = linear_program2(lines, max_speed, agent.pref_velocity, false);
    }
    if fail < lines.len() {
        linear_program3(lines, num_hard_lines, fail, max_speed, &mut result, projected);
    }
    // Within the validated ranges ([`Agent::validate`]) every step above is finite;
    // state written past them unchecked (`Simulator::agent_mut`) may overflow, and the
    // agent then stands still rather than handing NaN to everyone downstream.
    if result.x.is_finite() && result.y.is_finite() {
        result
    } else {
        Vec2::zeros()
    }
}

/// With `AgentParams::imminent_horizon` set, appends one line per neighbour against
/// contact with its bare disc within that horizon.
fn push_imminent_lines(
    agents: &[Agent],
    me: usize,
    agent_neighbors: &[(f64, usize)],
    time_step: f64,
    lines: &mut Vec<Line>,
) {
    let agent = &agents[me];
    if agent.params.imminent_horizon <= 0.0 {
        return;
    }
    let inv_imminent_horizon = 1.0 / agent.params.imminent_horizon;
    for &(_, j) in agent_neighbors {
        let other = &agents[j];
        let contact = agent.params.radius + other.params.radius;
        lines.push(agent_line(agent, me, other, j, time_step, contact, inv_imminent_horizon));
    }
}

/// The ORCA half-plane that agent `me` gets from agent `j`: no contact between discs
/// `combined_radius` apart (centre to centre) within `1 / inv_time_horizon` seconds.
fn agent_line(
    agent: &Agent,
    me: usize,
    other: &Agent,
    j: usize,
    time_step: f64,
    combined_radius: f64,
    inv_time_horizon: f64,
) -> Line {
    let relative_position = other.position - agent.position;
    let relative_velocity = agent.velocity - other.velocity;
    let dist_sq = relative_position.norm_squared();
    let combined_radius_sq = combined_radius * combined_radius;

    let (direction, u);
    if dist_sq > combined_radius_sq {
        // No collision yet. w: from the cut-off circle's centre to the relative velocity.
        let w = relative_velocity - inv_time_horizon * relative_position;
        let w_length_sq = w.norm_squared();
        let dot = w.dot(&relative_position);
        if dot < 0.0 && dot * dot > combined_radius_sq * w_length_sq {
            // Project on the cut-off circle.
            let w_length = w_length_sq.sqrt();
            let unit_w = w / w_length;
            direction = Vec2::new(unit_w.y, -unit_w.x);
            u = (combined_radius * inv_time_horizon - w_length) * unit_w;
        } else {
            // Project on the legs.
            let leg = (dist_sq - combined_radius_sq).sqrt();
            let (x, y) = (relative_position.x, relative_position.y);
            direction = if det(relative_position, w) > 0.0 {
                Vec2::new(x * leg - y * combined_radius, x * combined_radius + y * leg) / dist_sq
            } else {
                -Vec2::new(x * leg + y * combined_radius, -x * combined_radius + y * leg) / dist_sq
            };
            u = relative_velocity.dot(&direction) * direction - relative_velocity;
        }
    } else {
        // Already overlapping: resolve within one time step.
        let inv_time_step = 1.0 / time_step;
        let w = relative_velocity - inv_time_step * relative_position;
        let w_length = w.norm();
        let unit_w = if w_length > 0.0 {
            w / w_length
        } else {
            // Coincident with equal velocities: no direction to push along. Separate
            // along x, each agent the opposite way, decided by index (no randomness).
            Vec2::new(if me < j { -1.0 } else { 1.0 }, 0.0)
        };
        direction = Vec2::new(unit_w.y, -unit_w.x);
        u = (combined_radius * inv_time_step - w_length) * unit_w;
    }
    Line { point: agent.velocity + agent.params.responsibility * u, direction }
}

/// Appends the ORCA lines from the obstacle edges near `agent`, RVO2's construction.
fn obstacle_lines(agent: &Agent, neighbors: &[(f64, usize)], obstacles: &ObstacleSet, lines: &mut Vec<Line>) {
    let vertices = obstacles.vertices();
    let radius = agent.params.planning_radius();
    let radius_sq = radius * radius;
    let inv_time_horizon_obst = 1.0 / agent.params.time_horizon_obst;
    let position = agent.position;
    let velocity = agent.velocity;

    for &(_, first) in neighbors {
        let mut o1 = first;
        let mut o2 = vertices[o1].next;
        let relative_position1 = vertices[o1].point - position;
        let relative_position2 = vertices[o2].point - position;

        // Skip the edge if an earlier line already covers its velocity obstacle.
        let covered = lines.iter().any(|line| {
            det(inv_time_horizon_obst * relative_position1 - line.point, line.direction)
                - inv_time_horizon_obst * radius
                >= -EPSILON
                && det(inv_time_horizon_obst * relative_position2 - line.point, line.direction)
                    - inv_time_horizon_obst * radius
                    >= -EPSILON
        });
        if covered {
            continue;
        }

        let dist_sq1 = relative_position1.norm_squared();
        let dist_sq2 = relative_position2.norm_squared();
        let obstacle_vector = vertices[o2].point - vertices[o1].point;
        let s = (-relative_position1).dot(&obstacle_vector) / obstacle_vector.norm_squared();
        let dist_sq_line = (-relative_position1 - s * obstacle_vector).norm_squared();

        // Already colliding with the left vertex, the right vertex, or the edge.
        if s < 0.0 && dist_sq1 <= radius_sq {
            if vertices[o1].convex {
                lines.push(Line {
                    point: Vec2::zeros(),
                    direction: normalize_or_zero(Vec2::new(-relative_position1.y, relative_position1.x)),
                });
            }
            continue;
        }
        if s > 1.0 && dist_sq2 <= radius_sq {
            if vertices[o2].convex && det(relative_position2, vertices[o2].direction) >= 0.0 {
                lines.push(Line {
                    point: Vec2::zeros(),
                    direction: normalize_or_zero(Vec2::new(-relative_position2.y, relative_position2.x)),
                });
            }
            continue;
        }
        if (0.0..=1.0).contains(&s) && dist_sq_line <= radius_sq {
            lines.push(Line { point: Vec2::zeros(), direction: -vertices[o1].direction });
            continue;
        }

        // No collision: the legs of the truncated cone, seen obliquely when the agent is
        // beyond an end of the edge.
        let tangent_left = |rel: Vec2, dist_sq: f64| {
            let leg = (dist_sq - radius_sq).max(0.0).sqrt();
            Vec2::new(rel.x * leg - rel.y * radius, rel.x * radius + rel.y * leg) / dist_sq
        };
        let tangent_right = |rel: Vec2, dist_sq: f64| {
            let leg = (dist_sq - radius_sq).max(0.0).sqrt();
            Vec2::new(rel.x * leg + rel.y * radius, -rel.x * radius + rel.y * leg) / dist_sq
        };
        let mut left_leg;
        let mut right_leg;
        if s < 0.0 && dist_sq_line <= radius_sq {
            if !vertices[o1].convex {
                continue;
            }
            o2 = o1;
            left_leg = tangent_left(relative_position1, dist_sq1);
            right_leg = tangent_right(relative_position1, dist_sq1);
        } else if s > 1.0 && dist_sq_line <= radius_sq {
            if !vertices[o2].convex {
                continue;
            }
            o1 = o2;
            left_leg = tangent_left(relative_position2, dist_sq2);
            right_leg = tangent_right(relative_position2, dist_sq2);
        } else {
            left_leg =
                if vertices[o1].convex { tangent_left(relative_position1, dist_sq1) } else { -vertices[o1].direction };
            right_leg =
                if vertices[o2].convex { tangent_right(relative_position2, dist_sq2) } else { vertices[o1].direction };
        }

        // A leg pointing into a neighbouring edge is replaced by that edge ("foreign").
        let left_neighbor = vertices[o1].previous;
        let mut left_foreign = false;
        let mut right_foreign = false;
        if vertices[o1].convex && det(left_leg, -vertices[left_neighbor].direction) >= 0.0 {
            left_leg = -vertices[left_neighbor].direction;
            left_foreign = true;
        }
        if vertices[o2].convex && det(right_leg, vertices[o2].direction) <= 0.0 {
            right_leg = vertices[o2].direction;
            right_foreign = true;
        }

        let left_cutoff = inv_time_horizon_obst * (vertices[o1].point - position);
        let right_cutoff = inv_time_horizon_obst * (vertices[o2].point - position);
        let cutoff_vector = right_cutoff - left_cutoff;
        let same_vertex = o1 == o2;
        let t = if same_vertex || cutoff_vector.norm_squared() == 0.0 {
            0.5
        } else {
            (velocity - left_cutoff).dot(&cutoff_vector) / cutoff_vector.norm_squared()
        };
        let t_left = (velocity - left_cutoff).dot(&left_leg);
        let t_right = (velocity - right_cutoff).dot(&right_leg);

        // Project the current velocity on the cut-off circle of the left or right end.
        if (t < 0.0 && t_left < 0.0) || (same_vertex && t_left < 0.0 && t_right < 0.0) {
            let unit_w = normalize_or_zero(velocity - left_cutoff);
            lines.push(Line {
                direction: Vec2::new(unit_w.y, -unit_w.x),
                point: left_cutoff + radius * inv_time_horizon_obst * unit_w,
            });
            continue;
        }
        if t > 1.0 && t_right < 0.0 {
            let unit_w = normalize_or_zero(velocity - right_cutoff);
            lines.push(Line {
                direction: Vec2::new(unit_w.y, -unit_w.x),
                point: right_cutoff + radius * inv_time_horizon_obst * unit_w,
            });
            continue;
        }

        // Otherwise project on the cut-off segment, the left leg or the right leg,
        // whichever is closest to the velocity.
        let dist_sq_cutoff = if !(0.0..=1.0).contains(&t) || same_vertex {
            f64::INFINITY
        } else {
            (velocity - (left_cutoff + t * cutoff_vector)).norm_squared()
        };
        let dist_sq_left =
            if t_left < 0.0 { f64::INFINITY } else { (velocity - (left_cutoff + t_left * left_leg)).norm_squared() };
        let dist_sq_right = if t_right < 0.0 {
            f64::INFINITY
        } else {
            (velocity - (right_cutoff + t_right * right_leg)).norm_squared()
        };

        if dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right {
            let direction = -vertices[o1].direction;
            lines.push(Line { direction, point: left_cutoff + radius * inv_time_horizon_obst * perp(direction) });
            continue;
        }
        if dist_sq_left <= dist_sq_right {
            if left_foreign {
                continue;
            }
            lines.push(Line {
                direction: left_leg,
                point: left_cutoff + radius * inv_time_horizon_obst * perp(left_leg),
            });
            continue;
        }
        if right_foreign {
            continue;
        }
        let direction = -right_leg;
        lines.push(Line { direction, point: right_cutoff + radius * inv_time_horizon_obst * perp(direction) });
    }
}
