//! The one error type of the crate. Every variant names the input that was wrong, so a
//! binding can turn it into a `ValueError` that tells the user what to fix.

use std::fmt;

/// A rejected input: which field, which value, and what would have been accepted.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// A configuration field is out of its domain (NaN, negative, zero, ...).
    InvalidField {
        /// The field's name, as in [`crate::SceneConfig`].
        field: &'static str,
        /// The rejected value, printed.
        value: String,
        /// What would have been accepted.
        expected: &'static str,
    },
    /// A scene name that is none of [`crate::SceneKind::ALL`].
    UnknownScene {
        /// The name given.
        name: String,
    },
    /// A stream name that is none of `train`, `val`, `test`.
    UnknownStream {
        /// The name given.
        name: String,
    },
    /// A configuration field name that does not exist.
    UnknownField {
        /// The name given.
        name: String,
    },
    /// Rejection sampling could not place every agent with the required separation.
    TooDense {
        /// The field to lower (always `humans`) or whose neighbours to change (`size`,
        /// `separation_margin`).
        field: &'static str,
        /// How many agents (robot included) were placed before giving up.
        placed: usize,
        /// How many agents (robot included) were asked for.
        requested: usize,
        /// Tries spent on the agent that could not be placed: `max_tries`, or fewer when
        /// the layout spent its whole work budget (`crowdsim::MAX_LAYOUT_CHECKS`).
        tries: usize,
    },
    /// A per-step input (action, sub-goal, target) has a NaN or infinite component.
    NonFiniteInput {
        /// Which input (`action`, `subgoal`, `target`).
        field: &'static str,
        /// The environment it belongs to (0 for a single world).
        env: usize,
    },
    /// A per-step point (sub-goal, observation target) lies further out than any
    /// world reaches: a coordinate beyond [`crate::MAX_INPUT_COORDINATE`].
    InputOutOfRange {
        /// Which input (`subgoal`, `target`).
        field: &'static str,
        /// The environment it belongs to (0 for a single world).
        env: usize,
        /// The largest accepted `|x|` and `|y|` (m).
        bound: f64,
    },
    /// A flat buffer has the wrong number of elements.
    BufferLength {
        /// Which buffer (`actions`, `laser`, `vector`, ...).
        field: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An environment index past the batch size.
    EnvIndex {
        /// The requested index.
        index: usize,
        /// How many environments there are.
        count: usize,
    },
    /// [`crate::World::step`] was called after the episode ended; reset it first.
    EpisodeOver,
    /// An obstacle polygon that is not a closed, simple ring of finite vertices.
    InvalidObstacle {
        /// Its index in the config's `obstacles`.
        polygon: usize,
        /// What is wrong with it (naming the vertex or edges).
        problem: String,
    },
}

impl SimError {
    /// The name of the offending field or input, where there is one.
    pub fn field(&self) -> Option<&str> {
        match self {
            SimError::InvalidField { field, .. }
            | SimError::TooDense { field, .. }
            | SimError::NonFiniteInput { field, .. }
            | SimError::InputOutOfRange { field, .. }
            | SimError::BufferLength { field, .. } => Some(field),
            SimError::UnknownScene { .. } => Some("scene"),
            SimError::UnknownStream { .. } => Some("stream"),
            SimError::UnknownField { name } => Some(name),
            SimError::EnvIndex { .. } => Some("env"),
            SimError::InvalidObstacle { .. } => Some("obstacles"),
            SimError::EpisodeOver => None,
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::InvalidField { field, value, expected } => {
                write!(f, "{field} must be {expected}, got {value}")
            }
            SimError::UnknownScene { name } => {
                let names: Vec<&str> = crate::SceneKind::ALL.iter().map(|k| k.name()).collect();
                write!(f, "scene: unknown name {name:?}; expected one of {}", names.join(", "))
            }
            SimError::UnknownStream { name } => {
                write!(f, "stream: unknown name {name:?}; expected one of train, val, test")
            }
            SimError::UnknownField { name } => write!(f, "unknown config field {name:?}"),
            SimError::TooDense { field, placed, requested, tries } if *field == "min_robot_travel" => write!(
                f,
                "min_robot_travel: no robot start and goal that far apart in {tries} tries \
                 (placed {placed} of {requested}); lower min_robot_travel or raise size"
            ),
            SimError::TooDense { field, requested, tries, .. } if *field == "obstacles" => write!(
                f,
                "obstacles: no robot start and goal clear of the obstacles in {tries} tries \
                 (placed 0 of {requested}); move the obstacles or change size"
            ),
            SimError::TooDense { field, placed, requested, tries } => write!(
                f,
                "{field}: too dense, placed {placed} of {requested} agents, the next failed {tries} tries; \
                 lower humans, human_radius (or human_radius_max) or robot_radius, or raise size \
                 (or lower separation_margin)"
            ),
            SimError::NonFiniteInput { field, env } => {
                write!(f, "{field} of env {env} must be finite (no NaN or inf)")
            }
            SimError::InputOutOfRange { field, env, bound } => {
                write!(f, "{field} of env {env} must have |x| and |y| at most {bound:e} m")
            }
            SimError::BufferLength { field, expected, got } => {
                write!(f, "{field} must have {expected} elements, got {got}")
            }
            SimError::EnvIndex { index, count } => {
                write!(f, "env index {index} out of range: there are {count} envs")
            }
            SimError::EpisodeOver => write!(f, "the episode has ended: reset the world before stepping"),
            SimError::InvalidObstacle { polygon, problem } => write!(f, "obstacles[{polygon}]: {problem}"),
        }
    }
}

impl std::error::Error for SimError {}
