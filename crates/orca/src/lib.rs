//! ORCA (Optimal Reciprocal Collision Avoidance) with the semantics of RVO2 2.0.
//!
//! This crate knows agents, static polygon obstacles and velocities, nothing of scenes,
//! robots or lasers. It follows RVO2's algorithm step for step (neighbour rule, obstacle
//! ORCA lines, linear programs 1-3, the branch for overlapping agents, the two-phase
//! update) but computes in `f64` and adds three things RVO2 lacks:
//!
//! - a per-agent share of responsibility ([`AgentParams::responsibility`], RVO2's fixed
//!   0.5 by default), so a robot can take all of the avoidance on itself;
//! - per-agent visibility ([`Agent::visible`]): an invisible agent avoids others while
//!   nobody avoids it;
//! - no randomness and no NaN: ties between equidistant neighbours are broken by index,
//!   coincident agents separate along a fixed axis, and degenerate inputs (zero speed,
//!   zero preferred velocity, an agent inside an obstacle) give finite velocities.
//!
//! # Examples
//! ```
//! use nalgebra::Vector2;
//! use orca::{AgentParams, Simulator};
//!
//! let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
//! // Slightly off-axis: perfectly mirrored agents deadlock, in RVO2 as here.
//! let a = sim.add_agent(Vector2::new(-2.0, 0.05), Vector2::zeros()).unwrap();
//! let b = sim.add_agent(Vector2::new(2.0, 0.0), Vector2::zeros()).unwrap();
//! for _ in 0..60 {
//!     sim.set_pref_velocity(a, Vector2::new(1.0, 0.0)).unwrap();
//!     sim.set_pref_velocity(b, Vector2::new(-1.0, 0.0)).unwrap();
//!     sim.step();
//!     let gap = (sim.agent(a).position - sim.agent(b).position).norm();
//!     assert!(gap >= 0.6 - 1e-9, "agents touched: {gap}");
//! }
//! assert!(sim.agent(a).position.x > 1.0 && sim.agent(b).position.x < -1.0);
//! ```
#![warn(missing_docs)]
#![deny(unused_results)]

mod agent;
mod error;
mod geometry;
mod linear_program;
mod neighbors;
mod obstacle;
mod simulator;
mod velocity;

pub use agent::{Agent, AgentParams, MAX_COORDINATE, MAX_DISTANCE, MAX_SPEED, MAX_TIME, MIN_TIME};
pub use error::OrcaError;
pub use linear_program::{linear_program1, linear_program2, linear_program3, Line};
pub use neighbors::{brute_force_neighbors, AgentNeighbors, KdTree};
pub use obstacle::{ObstacleSet, ObstacleVertex};
pub use simulator::Simulator;
pub use velocity::{compute_new_velocities, new_velocity, Workspace};

/// The 2-D vector type used throughout.
pub type Vec2 = nalgebra::Vector2<f64>;

/// RVO2's tolerance for parallel lines and points on a line.
pub const EPSILON: f64 = 1e-5;
