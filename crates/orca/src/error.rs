//! The one error type of the crate: which input was bad and why.

use std::fmt;

/// A rejected input, naming the offending field and value.
#[derive(Debug, Clone, PartialEq)]
pub enum OrcaError {
    /// A parameter is out of its domain (negative, zero where positive is required, NaN).
    InvalidParameter {
        /// The parameter's name, as in [`crate::AgentParams`] or the simulator.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What would have been accepted.
        expected: &'static str,
    },
    /// A position or velocity has a NaN or infinite component.
    NonFiniteVector {
        /// What the vector is (`position`, `velocity`, `pref_velocity`, ...).
        name: &'static str,
        /// The agent or vertex it belongs to.
        index: usize,
    },
    /// A position or velocity component beyond its documented bound.
    VectorOutOfRange {
        /// What the vector is (`position`, `velocity`, `pref_velocity`, ...).
        name: &'static str,
        /// The agent or vertex it belongs to.
        index: usize,
        /// The largest accepted `|x|` and `|y|`.
        bound: f64,
    },
    /// An agent index past the number of agents.
    UnknownAgent {
        /// The requested index.
        index: usize,
        /// How many agents there are.
        count: usize,
    },
    /// Two consecutive obstacle vertices coincide (or are so close that the edge's
    /// squared length underflows), so their edge has no direction.
    DegenerateEdge {
        /// The first of the two vertices, counted within the polygon.
        index: usize,
    },
    /// An obstacle needs at least two vertices.
    TooFewVertices {
        /// How many vertices were given.
        count: usize,
    },
}

impl fmt::Display for OrcaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OrcaError::InvalidParameter { name, value, expected } => {
                write!(f, "{name} must be {expected}, got {value}")
            }
            OrcaError::NonFiniteVector { name, index } => {
                write!(f, "{name} of agent {index} must be finite (no NaN or inf)")
            }
            OrcaError::VectorOutOfRange { name, index, bound } => {
                write!(f, "{name} of agent {index} must have |x| and |y| at most {bound:e}")
            }
            OrcaError::UnknownAgent { index, count } => {
                write!(f, "agent index {index} out of range: there are {count} agents")
            }
            OrcaError::DegenerateEdge { index } => {
                write!(f, "obstacle vertices {index} and the next one coincide (or nearly): edges need a length")
            }
            OrcaError::TooFewVertices { count } => {
                write!(f, "an obstacle needs at least 2 vertices, got {count}")
            }
        }
    }
}

impl std::error::Error for OrcaError {}
