//! A stateful simulator with RVO2's interface: add agents and obstacles, set preferred
//! velocities, step.

use crate::agent::{check_vector, time};
use crate::velocity::{compute_new_velocities, Workspace};
use crate::{Agent, AgentParams, ObstacleSet, OrcaError, Vec2};

/// Agents and obstacles stepped together with ORCA.
///
/// A step is RVO2's two phases: every agent computes its new velocity from the same
/// snapshot, then every agent moves by `velocity * time_step`.
#[derive(Debug, Clone)]
pub struct Simulator {
    time_step: f64,
    defaults: AgentParams,
    agents: Vec<Agent>,
    obstacles: ObstacleSet,
    workspace: Workspace,
    new_velocities: Vec<Vec2>,
    global_time: f64,
}

impl Simulator {
    /// A simulator with no agents.
    ///
    /// # Arguments
    /// * `time_step` - seconds per step, in `[MIN_TIME, MAX_TIME]` (1e-12 s to 1e4 s).
    /// * `defaults` - the parameters of agents added without their own.
    pub fn new(time_step: f64, defaults: AgentParams) -> Result<Self, OrcaError> {
        time("time_step", time_step)?;
        defaults.validate()?;
        Ok(Simulator {
            time_step,
            defaults,
            agents: Vec::new(),
            obstacles: ObstacleSet::new(),
            workspace: Workspace::new(),
            new_velocities: Vec::new(),
            global_time: 0.0,
        })
    }

    /// Adds an agent with the default parameters.
    ///
    /// # Returns
    /// The new agent's index.
    pub fn add_agent(&mut self, position: Vec2, velocity: Vec2) -> Result<usize, OrcaError> {
        self.add_agent_with(position, velocity, self.defaults)
    }

    /// Adds an agent with its own parameters.
    pub fn add_agent_with(&mut self, position: Vec2, velocity: Vec2, params: AgentParams) -> Result<usize, OrcaError> {
        let agent = Agent { velocity, ..Agent::new(position, params) };
        agent.validate(self.agents.len())?;
        self.agents.push(agent);
        Ok(self.agents.len() - 1)
    }

    /// Adds a polygon obstacle (counter-clockwise vertices) or a 2-vertex segment.
    /// Takes effect at [`Simulator::process_obstacles`].
    pub fn add_obstacle(&mut self, vertices: &[Vec2]) -> Result<usize, OrcaError> {
        self.obstacles.add_polygon(vertices)
    }

    /// Builds the obstacle partition; as in RVO2, obstacles added since are ignored
    /// until this runs again.
    pub fn process_obstacles(&mut self) {
        self.obstacles.process();
    }

    /// Sets one agent's preferred velocity.
    pub fn set_pref_velocity(&mut self, index: usize, pref_velocity: Vec2) -> Result<(), OrcaError> {
        let count = self.agents.len();
        let agent = self.agents.get_mut(index).ok_or(OrcaError::UnknownAgent { index, count })?;
        check_vector("pref_velocity", index, pref_velocity, crate::MAX_SPEED)?;
        agent.pref_velocity = pref_velocity;
        Ok(())
    }

    /// Mutable access to one agent (position, velocity, visibility, parameters). Nothing
    /// checks what is written here: run [`Agent::validate`] on values from outside.
    pub fn agent_mut(&mut self, index: usize) -> Result<&mut Agent, OrcaError> {
        let count = self.agents.len();
        self.agents.get_mut(index).ok_or(OrcaError::UnknownAgent { index, count })
    }

    /// One agent. Panics on an index out of range, like slice indexing.
    pub fn agent(&self, index: usize) -> &Agent {
        &self.agents[index]
    }

    /// All agents, in the order they were added.
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    /// The obstacles, as processed.
    pub fn obstacles(&self) -> &ObstacleSet {
        &self.obstacles
    }

    /// The parameters of agents added without their own.
    pub fn defaults(&self) -> AgentParams {
        self.defaults
    }

    /// Seconds per step.
    pub fn time_step(&self) -> f64 {
        self.time_step
    }

    /// Simulated seconds so far.
    pub fn global_time(&self) -> f64 {
        self.global_time
    }

    /// Computes every agent's new velocity without moving anyone.
    ///
    /// # Returns
    /// One velocity per agent, valid until the next call.
    pub fn compute_new_velocities(&mut self) -> &[Vec2] {
        compute_new_velocities(
            &self.agents,
            &self.obstacles,
            self.time_step,
            &mut self.workspace,
            &mut self.new_velocities,
        );
        &self.new_velocities
    }

    /// One step: compute every new velocity, then move every agent.
    pub fn step(&mut self) {
        let _ = self.compute_new_velocities();
        for (agent, &v) in self.agents.iter_mut().zip(&self.new_velocities) {
            agent.velocity = v;
            agent.position += v * self.time_step;
        }
        self.global_time += self.time_step;
    }
}
