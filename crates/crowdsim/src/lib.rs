//! Deterministic crowd simulation for robot navigation among moving people.
//!
//! One robot and N ORCA-driven humans ([`World`]) in the four scenes of the hrlnav
//! spec and three with static obstacles ([`SceneKind`], [`Obstacles`]), observed through a 9 x 360 laser and a 5-number vector in a
//! local frame ([`render`]), scored by the hierarchy's rewards ([`low_level_reward`],
//! [`OptionSummary`]) and per-episode metrics ([`EpisodeMetrics`]), and stepped B at a
//! time through flat buffers ([`Batch`]). Every random draw comes from one PCG64
//! generator seeded from the scenario's name ([`Scenario::rng`]), so a name gives
//! bit-identical episodes everywhere. Knows nothing of Python or of learning.
//!
//! # Examples
//! ```
//! use crowdsim::{Outcome, SceneConfig, Stream, Vec2, World, LASER_LEN, VECTOR_LEN};
//!
//! let mut world = World::new(SceneConfig::new("circle")?, Stream::Test, 7)?;
//! let (mut laser, mut vector) = (vec![0.0f32; LASER_LEN], [0.0f32; VECTOR_LEN]);
//! while world.outcome() == Outcome::Running {
//!     // Head straight for the goal; ORCA protection steers around the humans.
//!     let to_goal = world.robot_goal() - world.robot_position();
//!     let _ = world.step(to_goal)?;
//!     world.observe(world.subgoal(), &mut laser, &mut vector)?;
//! }
//! assert!(world.metrics().steps <= world.max_steps());
//! assert!(laser.iter().all(|&r| (0.0..=6.0).contains(&r)));
//! # Ok::<(), crowdsim::SimError>(())
//! ```
#![warn(missing_docs)]
#![deny(unused_results)]

mod batch;
mod config;
mod crowd;
mod error;
mod frame;
mod laser;
mod metrics;
mod observation;
mod obstacles;
mod reward;
mod rng;
mod scenario;
mod scene;
mod world;

pub use batch::{
    Batch, Target, EVENT_NAMES, EVENT_RESET, HUMAN_STATE_LEN, MAX_BATCH_AGENTS, MAX_ENVS, OPTION_VALUES,
    OPTION_VALUE_NAMES, ROBOT_STATE_LEN,
};
pub use config::{ConfigValue, SceneConfig, SceneKind, MAX_EPISODE_STEPS, MAX_HUMANS};
pub use crowd::{entering_count, seeing_count, standing_count, Presence};
pub use error::SimError;
pub use frame::{LocalFrame, COINCIDENT_TARGET};
pub use laser::{scan, scan_discs, scan_unculled, BEAMS, BEAM_DIRECTIONS};
pub use metrics::{EpisodeMetrics, Outcome};
pub use observation::{
    render, History, ObservationInput, CHANNELS, HISTORY_FRAMES, LASER_LEN, PREDICTED_FRAMES, VECTOR_LEN,
};
pub use obstacles::{Obstacles, Ring, MAX_OBSTACLE_COORDINATE, MAX_OBSTACLE_VERTICES};
pub use reward::{clamp_offset, low_level_reward, OptionEnd, OptionSummary, OptionTracker};
pub use rng::{Fnv1a64, SimRng};
pub use scenario::{Scenario, Stream};
pub use scene::{
    edge_path, generate, next_goal, scene_obstacles, Layout, CROSSING_HALF_WIDTH, DOOR_HALF_WIDTH, MAX_LAYOUT_CHECKS,
    PILLAR_SIDE, WALL_HALF_THICKNESS,
};
pub use world::{StepResult, World, MAX_INPUT_COORDINATE};

/// The 2-D vector type used throughout (the `orca` crate's).
pub use orca::Vec2;
