//! An ORCA agent: its state and its avoidance parameters.

use crate::{OrcaError, Vec2};

/// How one agent avoids others. The defaults are the humans' of the hrlnav spec
/// (RVO2's own example values, but `radius` 0.3 and `max_speed` 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentParams {
    /// Only agents whose centres are closer than this are considered (metres).
    pub neighbor_dist: f64,
    /// At most this many of the closest agents within `neighbor_dist` are considered.
    pub max_neighbors: usize,
    /// How far ahead (seconds) collisions with other agents are avoided.
    pub time_horizon: f64,
    /// How far ahead (seconds) collisions with obstacles are avoided.
    pub time_horizon_obst: f64,
    /// Disc radius (metres).
    pub radius: f64,
    /// Upper bound on the new velocity's norm (metres per second).
    pub max_speed: f64,
    /// Share of a pairwise avoidance this agent takes on: RVO2 hard-codes 0.5 (both
    /// agents meet half-way); 1.0 suits an agent the others do not react to.
    pub responsibility: f64,
    /// Clearance (metres) this agent keeps beyond the discs' contact, on its own side
    /// only: its ORCA lines use `radius + safety_margin` while the others still see its
    /// bare `radius`. RVO2 has no such field (0 gives its behaviour); it buys slack
    /// against neighbours whose velocities change between steps, as CrowdNav's
    /// `safety_space` does for its ORCA robot.
    pub safety_margin: f64,
    /// Whether the margin against another agent grows with that agent's speed:
    /// `safety_margin * min(1, |v| / max_speed)`. The slack is there because a moving
    /// neighbour's velocity changes between steps; a standing one's does not, and a
    /// full margin around it only walls off gaps the disc itself fits through.
    /// Obstacle edges always get the full margin.
    pub margin_scales_with_speed: bool,
    /// Seconds ahead within which contact with a neighbour's bare disc is ruled out
    /// outright; 0 gives RVO2's behaviour. RVO2 weighs all its neighbours' half-planes
    /// alike when they cannot all be met, so an agent that must dodge someone seconds
    /// away may step into someone it is about to touch. With a horizon, those imminent
    /// contacts become hard constraints, like obstacle edges, and only the rest are
    /// traded off. When the hard ones cannot all be met either, the answer is RVO2's.
    pub imminent_horizon: f64,
}

impl Default for AgentParams {
    fn default() -> Self {
        AgentParams {
            neighbor_dist: 10.0,
            max_neighbors: 10,
            time_horizon: 5.0,
            time_horizon_obst: 5.0,
            radius: 0.3,
            max_speed: 1.0,
            responsibility: 0.5,
            safety_margin: 0.0,
            margin_scales_with_speed: false,
            imminent_horizon: 0.0,
        }
    }
}

impl AgentParams {
    /// The radius this agent plans its own avoidance with: its disc plus its margin.
    pub fn planning_radius(&self) -> f64 {
        self.radius + self.safety_margin
    }

    /// The radius this agent plans its avoidance of a neighbour moving at `velocity`
    /// with. The neighbour's speed is only computed when the margin scales with it:
    /// this runs for every agent pair on every step.
    pub fn planning_radius_against(&self, velocity: Vec2) -> f64 {
        if !self.margin_scales_with_speed {
            return self.planning_radius();
        }
        let share = if self.max_speed > 0.0 { (velocity.norm() / self.max_speed).min(1.0) } else { 1.0 };
        self.radius + self.safety_margin * share
    }

    /// Checks every field's domain. The bounds keep every product and square ORCA
    /// forms finite, far from `f64` overflow:
    ///
    /// | field | accepted |
    /// |---|---|
    /// | `neighbor_dist`, `radius`, `safety_margin` | finite, in `[0, MAX_DISTANCE]` (1e6 m) |
    /// | `max_speed` | finite, in `[0, MAX_SPEED]` (1e6 m/s) |
    /// | `time_horizon`, `time_horizon_obst` | in `[MIN_TIME, MAX_TIME]` (1e-12 s to 1e4 s) |
    /// | `imminent_horizon` | 0 (off) or in `[MIN_TIME, MAX_TIME]` |
    /// | `responsibility` | in `(0, 1]` |
    ///
    /// `max_neighbors` enters no arithmetic (at most every agent is a neighbour) and
    /// takes any value.
    ///
    /// # Returns
    /// The first field out of its domain as [`OrcaError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), OrcaError> {
        distance("neighbor_dist", self.neighbor_dist)?;
        time("time_horizon", self.time_horizon)?;
        time("time_horizon_obst", self.time_horizon_obst)?;
        distance("radius", self.radius)?;
        if !(self.max_speed >= 0.0 && self.max_speed <= MAX_SPEED) {
            return Err(OrcaError::InvalidParameter {
                name: "max_speed",
                value: self.max_speed,
                expected: "finite and >= 0, at most 1e6 (MAX_SPEED)",
            });
        }
        distance("safety_margin", self.safety_margin)?;
        if self.imminent_horizon != 0.0 && !(MIN_TIME..=MAX_TIME).contains(&self.imminent_horizon) {
            return Err(OrcaError::InvalidParameter {
                name: "imminent_horizon",
                value: self.imminent_horizon,
                expected: "0 (off) or in [1e-12, 1e4] (MIN_TIME, MAX_TIME)",
            });
        }
        let in_domain = self.responsibility > 0.0 && self.responsibility <= 1.0;
        if !in_domain {
            return Err(OrcaError::InvalidParameter {
                name: "responsibility",
                value: self.responsibility,
                expected: "in (0, 1]",
            });
        }
        Ok(())
    }
}

/// Largest accepted `|x|` or `|y|` of a position or obstacle vertex (metres).
pub const MAX_COORDINATE: f64 = 1e6;
/// Largest accepted `|x|` or `|y|` of a velocity or preferred velocity, and largest
/// `max_speed` (metres per second).
pub const MAX_SPEED: f64 = 1e6;
/// Largest accepted `neighbor_dist`, `radius` and `safety_margin` (metres).
pub const MAX_DISTANCE: f64 = 1e6;
/// Smallest accepted time step and time horizon (seconds): ORCA divides by them.
pub const MIN_TIME: f64 = 1e-12;
/// Largest accepted time step and time horizon (seconds).
pub const MAX_TIME: f64 = 1e4;

/// A time step or horizon: in `[MIN_TIME, MAX_TIME]`.
pub(crate) fn time(name: &'static str, value: f64) -> Result<(), OrcaError> {
    if (MIN_TIME..=MAX_TIME).contains(&value) {
        Ok(())
    } else {
        Err(OrcaError::InvalidParameter {
            name,
            value,
            expected: "finite and > 0, in [1e-12, 1e4] (MIN_TIME, MAX_TIME)",
        })
    }
}

fn distance(name: &'static str, value: f64) -> Result<(), OrcaError> {
    if (0.0..=MAX_DISTANCE).contains(&value) {
        Ok(())
    } else {
        Err(OrcaError::InvalidParameter { name, value, expected: "finite and >= 0, at most 1e6 (MAX_DISTANCE)" })
    }
}

/// Whether both components of `v` lie in `[-bound, bound]` (false for NaN and inf).
pub(crate) fn within(v: Vec2, bound: f64) -> bool {
    v.x.abs() <= bound && v.y.abs() <= bound
}

/// One disc-shaped agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent {
    /// Centre (metres).
    pub position: Vec2,
    /// Current velocity (metres per second).
    pub velocity: Vec2,
    /// The velocity it would take with nobody around.
    pub pref_velocity: Vec2,
    /// Whether other agents take this one into account. An invisible agent still avoids
    /// the visible ones: this models a robot that the crowd does not react to.
    pub visible: bool,
    /// Whether this agent takes invisible agents into account too: one of the few in a
    /// crowd who notice the robot the others ignore. Off (RVO2's rule) by default.
    pub sees_invisible: bool,
    /// Avoidance parameters.
    pub params: AgentParams,
}

impl Agent {
    /// A visible agent at rest at `position` with the given parameters.
    pub fn new(position: Vec2, params: AgentParams) -> Self {
        Agent {
            position,
            velocity: Vec2::zeros(),
            pref_velocity: Vec2::zeros(),
            visible: true,
            sees_invisible: false,
            params,
        }
    }

    /// Checks the parameters and that every vector is finite and within its bound:
    /// `|x|, |y| <= MAX_COORDINATE` for the position, `<= MAX_SPEED` for the velocities.
    ///
    /// # Errors
    /// [`OrcaError::InvalidParameter`], [`OrcaError::NonFiniteVector`] or
    /// [`OrcaError::VectorOutOfRange`], naming the field and agent `index`.
    pub fn validate(&self, index: usize) -> Result<(), OrcaError> {
        self.params.validate()?;
        for (name, v, bound) in [
            ("position", self.position, MAX_COORDINATE),
            ("velocity", self.velocity, MAX_SPEED),
            ("pref_velocity", self.pref_velocity, MAX_SPEED),
        ] {
            check_vector(name, index, v, bound)?;
        }
        Ok(())
    }
}

/// `v` must be finite with both components within `bound`.
pub(crate) fn check_vector(name: &'static str, index: usize, v: Vec2, bound: f64) -> Result<(), OrcaError> {
    if !(v.x.is_finite() && v.y.is_finite()) {
        return Err(OrcaError::NonFiniteVector { name, index });
    }
    if !within(v, bound) {
        return Err(OrcaError::VectorOutOfRange { name, index, bound });
    }
    Ok(())
}
