//! One episode world: a robot and its crowd, stepped, observed and scored.

use orca::{compute_new_velocities, Agent, ObstacleSet, Workspace};

use crate::crowd::{draw_entry_step, Presence};
use crate::frame::LocalFrame;
use crate::metrics::{EpisodeMetrics, Outcome};
use crate::observation::{render, History, ObservationInput, LASER_LEN, VECTOR_LEN};
use crate::obstacles::Obstacles;
use crate::reward::{clamp_offset, low_level_reward, with_norm, OptionEnd, OptionSummary, OptionTracker};
use crate::rng::{Fnv1a64, SimRng};
use crate::scene::{edge_path, generate, next_goal, Layout};
use crate::{Scenario, SceneConfig, SimError, Stream, Vec2};

/// Largest accepted `|x|` or `|y|` (m) of a per-step point: a sub-goal or an
/// observation target. Every point a world produces stays within it (scenes span at
/// most 2e4 m, and the config's ranges let the robot travel at most `1e6` steps of
/// `1e3 m/s * 10 s`, 1e10 m, as far as a sub-goal offset reaches), so a world's own
/// points can always be handed back; past about 1e154 m distances would overflow.
pub const MAX_INPUT_COORDINATE: f64 = 1e12;

/// `point` must be finite and within [`MAX_INPUT_COORDINATE`].
pub(crate) fn check_point(field: &'static str, env: usize, point: Vec2) -> Result<(), SimError> {
    if !(point.x.is_finite() && point.y.is_finite()) {
        return Err(SimError::NonFiniteInput { field, env });
    }
    if !(point.x.abs() <= MAX_INPUT_COORDINATE && point.y.abs() <= MAX_INPUT_COORDINATE) {
        return Err(SimError::InputOutOfRange { field, env, bound: MAX_INPUT_COORDINATE });
    }
    Ok(())
}

/// What one step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// The low-level reward toward the sub-goal that was active during the step.
    pub reward: f64,
    /// The episode's state after the step.
    pub outcome: Outcome,
    /// Smallest robot-human surface distance after the step (infinite without humans).
    pub d_min: f64,
    /// The option that ended with this step, if one did.
    pub option: Option<OptionSummary>,
}

/// A robot and N humans in one episode.
///
/// Index 0 of the ORCA agents is the robot, humans follow in layout order. A step:
/// 1. humans come and go (only with `human_entry_share`): in index order, a waiting
///    human whose entry step has come tries up to `max_tries` paths by [`edge_path`],
///    entering at rest on the first whose start keeps `r_i + r_j + separation_margin`
///    from every agent in the world and whose start and goal keep `r +
///    separation_margin` from every obstacle (else it waits a step more), and a passing
///    human within its radius of its goal leaves, to wait
///    `floor(uniform(0, human_entry_window) / dt)` steps; an absent human's position,
///    velocity and goal read NaN, and nothing sees it;
/// 2. the action (a world-frame velocity) is clipped to `robot_v_pref` and becomes the
///    robot's preferred velocity; each human prefers its own preferred speed toward its
///    goal, or rest once within its own radius of it (a standing human always rests);
///    with `human_regoal`, a walking human within its radius of its goal first takes a
///    new goal ([`next_goal`], drawn from the episode's generator in human index order);
/// 3. ORCA computes every new velocity from the same snapshot, obstacles included (the
///    robot is invisible to the humans unless `robot_visible`, but for the
///    `robot_seen_share` of them); without `orca_protection` the robot's executed
///    velocity is the clipped action itself;
/// 4. everybody moves by `velocity * dt`; the robot's heading becomes its velocity's
///    direction if that is non-zero;
/// 5. the episode ends on the first of collision (centre distance below the radii's
///    sum, or the robot's centre nearer an obstacle than its radius), success (robot
///    centre within `robot_radius` of its goal), timeout (`steps * dt >= time_limit`),
///    checked in that order.
///
/// The sub-goal (initially the final goal) stays fixed in world coordinates until
/// [`World::set_subgoal`]; options run back to back (see [`World::set_subgoal`]).
#[derive(Debug, Clone)]
pub struct World {
    config: SceneConfig,
    scenario: Scenario,
    max_steps: u32,
    agents: Vec<Agent>,
    human_goals: Vec<Vec2>,
    human_v_prefs: Vec<f64>,
    human_standing: Vec<bool>,
    human_presence: Vec<Presence>,
    /// The episode's generator after the layout's draws; only `human_regoal` and the
    /// entering humans draw on.
    rng: SimRng,
    robot_goal: Vec2,
    heading: Vec2,
    subgoal: Vec2,
    option: OptionTracker,
    option_active: bool,
    last_option: Option<OptionSummary>,
    metrics: EpisodeMetrics,
    d_min: f64,
    history: History,
    /// The config's obstacles, for placement, the laser and collisions...
    walls: Obstacles,
    /// ...and the same as ORCA's obstacle lines see them.
    orca_obstacles: ObstacleSet,
    workspace: Workspace,
    new_velocities: Vec<Vec2>,
    /// While some human is absent: the agents in the world, their slots in `agents`,
    /// and ORCA's answer for them.
    present_agents: Vec<Agent>,
    present_slots: Vec<usize>,
    present_velocities: Vec<Vec2>,
}

impl World {
    /// A world at the start of scenario `(config's scene, size, humans, stream, seed)`.
    ///
    /// # Errors
    /// Any [`SceneConfig::validate`] error, or [`SimError::TooDense`].
    pub fn new(config: SceneConfig, stream: Stream, seed: u64) -> Result<Self, SimError> {
        config.validate()?;
        let walls = Obstacles::new(&config.effective_obstacles())?;
        let scenario = Scenario::new(&config, stream, seed);
        let mut world = World {
            max_steps: config.max_steps(),
            scenario,
            agents: Vec::with_capacity(config.humans + 1),
            human_goals: Vec::with_capacity(config.humans),
            human_v_prefs: Vec::with_capacity(config.humans),
            human_standing: Vec::with_capacity(config.humans),
            human_presence: Vec::with_capacity(config.humans),
            rng: SimRng::new(0, 0),
            robot_goal: Vec2::zeros(),
            heading: Vec2::new(0.0, 1.0),
            subgoal: Vec2::zeros(),
            option: OptionTracker::new(Vec2::zeros(), Vec2::zeros()),
            option_active: false,
            last_option: None,
            metrics: EpisodeMetrics::default(),
            d_min: f64::INFINITY,
            history: History::default(),
            orca_obstacles: walls.orca_set(),
            walls,
            workspace: Workspace::new(),
            new_velocities: Vec::with_capacity(config.humans + 1),
            present_agents: Vec::new(),
            present_slots: Vec::new(),
            present_velocities: Vec::new(),
            config,
        };
        world.reset_scenario(stream, seed)?;
        Ok(world)
    }

    /// Starts the episode of `seed` in the current stream.
    ///
    /// # Errors
    /// [`SimError::TooDense`] (the config was validated already).
    pub fn reset(&mut self, seed: u64) -> Result<(), SimError> {
        self.reset_scenario(self.scenario.stream, seed)
    }

    /// Starts the episode of `(stream, seed)`. The layout's generator is derived from
    /// the scenario name alone ([`Scenario::rng`]), so the world's history never matters.
    ///
    /// # Errors
    /// [`SimError::TooDense`].
    pub fn reset_scenario(&mut self, stream: Stream, seed: u64) -> Result<(), SimError> {
        let (layout, rng) = self.layout_of(stream, seed)?;
        self.start_layout(stream, seed, &layout, rng);
        Ok(())
    }

    /// The layout of `(stream, seed)` under this world's config, without touching the
    /// world: the fallible half of a reset. The generator comes back after the layout's
    /// draws, for the episode's own.
    pub(crate) fn layout_of(&self, stream: Stream, seed: u64) -> Result<(Layout, SimRng), SimError> {
        let mut rng = Scenario::new(&self.config, stream, seed).rng();
        let layout = generate(&self.config, &self.walls, &mut rng)?;
        Ok((layout, rng))
    }

    /// Starts the episode of `(stream, seed)` from its layout (see [`World::layout_of`]):
    /// the infallible half of a reset.
    pub(crate) fn start_layout(&mut self, stream: Stream, seed: u64, layout: &Layout, rng: SimRng) {
        self.scenario = Scenario::new(&self.config, stream, seed);
        let human = self.config.human_params();
        self.agents.clear();
        self.agents.push(Agent {
            visible: self.config.robot_visible,
            ..Agent::new(layout.robot_start, self.config.robot_params())
        });
        self.agents.extend(layout.human_starts.iter().zip(&layout.human_radii).zip(&layout.human_sees_robot).map(
            |((&p, &radius), &sees_invisible)| Agent {
                sees_invisible,
                ..Agent::new(p, orca::AgentParams { radius, ..human })
            },
        ));
        self.human_goals.clear();
        self.human_goals.extend_from_slice(&layout.human_goals);
        self.human_v_prefs.clear();
        self.human_v_prefs.extend_from_slice(&layout.human_v_prefs);
        self.human_standing.clear();
        self.human_standing.extend_from_slice(&layout.human_standing);
        self.human_presence.clear();
        self.human_presence.extend_from_slice(&layout.human_presence);
        for (agent, presence) in self.agents[1..].iter_mut().zip(&self.human_presence) {
            if !presence.is_present() {
                agent.velocity = Vec2::repeat(f64::NAN);
            }
        }
        self.rng = rng;
        self.robot_goal = layout.robot_goal;
        let to_goal = layout.robot_goal - layout.robot_start;
        let n = to_goal.norm();
        self.heading = if n > 0.0 { to_goal / n } else { Vec2::new(0.0, 1.0) };
        self.subgoal = layout.robot_goal;
        self.option = OptionTracker::new(layout.robot_start, self.subgoal);
        self.option_active = false;
        self.last_option = None;
        self.metrics = EpisodeMetrics::default();
        self.history.reset(layout.human_starts.iter().copied());
        self.d_min = self.surface_distance();
    }

    /// Advances one step (see the type's documentation for the order of events).
    ///
    /// # Arguments
    /// * `action` - the robot's preferred velocity (world frame, m/s), clipped to norm
    ///   `robot_v_pref`; any finite value is accepted, however large.
    ///
    /// # Errors
    /// [`SimError::NonFiniteInput`] for a NaN or infinite action,
    /// [`SimError::EpisodeOver`] once the episode has ended.
    ///
    /// # Performance
    /// Allocation-free once warm: ORCA's workspace, the history ring and the velocity
    /// buffer are reused.
    pub fn step(&mut self, action: Vec2) -> Result<StepResult, SimError> {
        if !(action.x.is_finite() && action.y.is_finite()) {
            return Err(SimError::NonFiniteInput { field: "action", env: 0 });
        }
        if self.metrics.outcome.is_done() {
            return Err(SimError::EpisodeOver);
        }
        Ok(self.step_unchecked(action))
    }

    pub(crate) fn step_unchecked(&mut self, action: Vec2) -> StepResult {
        let cfg = &self.config;
        let dt = cfg.dt;
        let prev = self.agents[0].position;
        if !self.option_active {
            self.option = OptionTracker::new(prev, self.subgoal);
            self.option_active = true;
        }

        if self.config.human_entry_share > 0.0 {
            self.come_and_go();
        }
        let cfg = &self.config;
        let pref = clip(action, cfg.robot_v_pref);
        self.agents[0].pref_velocity = pref;
        for (i, agent) in self.agents[1..].iter_mut().enumerate() {
            if !self.human_presence[i].is_present() {
                continue;
            }
            let radius = agent.params.radius;
            let mut d = self.human_goals[i] - agent.position;
            let mut n = d.norm();
            let resident = self.human_presence[i] == Presence::Resident;
            if cfg.human_regoal && n < radius && !self.human_standing[i] && resident {
                self.human_goals[i] = next_goal(cfg, &self.walls, i, agent.position, radius, &mut self.rng);
                d = self.human_goals[i] - agent.position;
                n = d.norm();
            }
            agent.pref_velocity = if n < radius { Vec2::zeros() } else { d * (self.human_v_prefs[i] / n) };
        }
        self.compute_velocities();
        let cfg = &self.config;
        if !cfg.orca_protection {
            self.new_velocities[0] = pref;
        }
        for (agent, &v) in self.agents.iter_mut().zip(&self.new_velocities) {
            agent.velocity = v;
            agent.position += v * dt;
        }
        let robot = self.agents[0];
        let speed_sq = robot.velocity.norm_squared();
        if speed_sq > 0.0 {
            self.heading = robot.velocity / speed_sq.sqrt();
        }
        self.history.push(self.agents[1..].iter().map(|a| a.position));

        self.d_min = self.surface_distance();
        let collided = self.d_min < 0.0 || self.walls.clearance(robot.position) < cfg.robot_radius;
        let steps = self.metrics.steps + 1;
        let outcome = if collided {
            Outcome::Collision
        } else if (robot.position - self.robot_goal).norm() < cfg.robot_radius {
            Outcome::Success
        } else if steps >= self.max_steps {
            Outcome::Timeout
        } else {
            Outcome::Running
        };
        let reward = low_level_reward(cfg, collided, self.d_min, prev, robot.position, self.subgoal);
        let moved = (robot.position - prev).norm();
        self.metrics.record(f64::from(steps) * dt, speed_sq, moved, self.d_min, cfg.discomfort_dist);
        self.metrics.outcome = outcome;

        self.option.record(cfg, prev, robot.position, self.d_min);
        let end = if collided {
            Some(OptionEnd::Collision)
        } else if (robot.position - self.option.subgoal()).norm() < cfg.robot_radius {
            Some(OptionEnd::ReachedSubgoal)
        } else if self.option.steps() as usize >= cfg.option_steps {
            Some(OptionEnd::StepLimit)
        } else if outcome.is_done() {
            Some(OptionEnd::EpisodeEnd)
        } else {
            None
        };
        let option = end.map(|end| self.option.summarize(cfg, robot.position, self.robot_goal, end));
        if option.is_some() {
            self.option_active = false;
            self.last_option = option;
        }
        StepResult { reward, outcome, d_min: self.d_min, option }
    }

    /// ORCA's new velocity for every agent in `new_velocities`: all at once while every
    /// human is in the world, else for the present ones alone (NaN for the absent).
    fn compute_velocities(&mut self) {
        let (dt, obstacles) = (self.config.dt, &self.orca_obstacles);
        if self.human_presence.iter().all(|p| p.is_present()) {
            compute_new_velocities(&self.agents, obstacles, dt, &mut self.workspace, &mut self.new_velocities);
            return;
        }
        self.present_agents.clear();
        self.present_slots.clear();
        for (slot, agent) in self.agents.iter().enumerate() {
            if in_world(&self.human_presence, slot) {
                self.present_agents.push(*agent);
                self.present_slots.push(slot);
            }
        }
        compute_new_velocities(&self.present_agents, obstacles, dt, &mut self.workspace, &mut self.present_velocities);
        self.new_velocities.clear();
        self.new_velocities.resize(self.agents.len(), Vec2::repeat(f64::NAN));
        for (&slot, &v) in self.present_slots.iter().zip(&self.present_velocities) {
            self.new_velocities[slot] = v;
        }
    }

    /// The entering humans' entries and leavings of this step, in index order (see the
    /// type's documentation, event 1).
    fn come_and_go(&mut self) {
        let now = self.metrics.steps;
        for i in 0..self.human_presence.len() {
            match self.human_presence[i] {
                Presence::Waiting { enters_at } if now >= enters_at => self.try_to_enter(i),
                Presence::Passing => {
                    let h = &self.agents[i + 1];
                    if (self.human_goals[i] - h.position).norm() < h.params.radius {
                        let absent = Vec2::repeat(f64::NAN);
                        (self.agents[i + 1].position, self.agents[i + 1].velocity) = (absent, absent);
                        self.human_goals[i] = absent;
                        let enters_at = draw_entry_step(&self.config, now, &mut self.rng);
                        self.human_presence[i] = Presence::Waiting { enters_at };
                    }
                }
                _ => {}
            }
        }
    }

    /// Up to `max_tries` edge paths for waiting human `i`; it enters on the first clear one.
    fn try_to_enter(&mut self, i: usize) {
        let cfg = &self.config;
        let radius = self.agents[i + 1].params.radius;
        let margin = cfg.separation_margin;
        for _ in 0..cfg.max_tries {
            let Some((start, goal)) = edge_path(cfg, radius, &mut self.rng) else { continue };
            let reach = radius + margin;
            if self.walls.clearance(start) < reach || self.walls.clearance(goal) < reach {
                continue;
            }
            let crowded = self.agents.iter().enumerate().any(|(slot, a)| {
                let here = in_world(&self.human_presence, slot);
                let min = radius + a.params.radius + margin;
                here && (a.position - start).norm_squared() < min * min
            });
            if !crowded {
                let h = &mut self.agents[i + 1];
                (h.position, h.velocity, h.pref_velocity) = (start, Vec2::zeros(), Vec2::zeros());
                self.human_goals[i] = goal;
                self.human_presence[i] = Presence::Passing;
                return;
            }
        }
    }

    /// Smallest robot-human surface distance now, each human with its own radius
    /// (infinite without humans in the world). With equal radii this is the nearest
    /// centre's distance minus both radii, to the bit: `sqrt` and subtraction are monotone.
    fn surface_distance(&self) -> f64 {
        let robot = &self.agents[0];
        let mut best = f64::INFINITY;
        for (h, presence) in self.agents[1..].iter().zip(&self.human_presence) {
            if !presence.is_present() {
                continue;
            }
            let gap = (h.position - robot.position).norm_squared().sqrt() - self.config.robot_radius - h.params.radius;
            best = best.min(gap);
        }
        best
    }

    /// Fixes the sub-goal (world coordinates) and starts a new option from the current
    /// position; a running option is abandoned without a summary.
    ///
    /// Options run back to back: when one ends (sub-goal reached, collision,
    /// `option_steps` steps, episode end), its summary is returned by that step and kept
    /// in [`World::last_option`]; the next step starts a new option toward whatever
    /// sub-goal is set by then, the old one if the caller set none.
    ///
    /// # Errors
    /// [`SimError::NonFiniteInput`] for a NaN or infinite point,
    /// [`SimError::InputOutOfRange`] for a coordinate beyond [`MAX_INPUT_COORDINATE`].
    pub fn set_subgoal(&mut self, point: Vec2) -> Result<(), SimError> {
        check_point("subgoal", 0, point)?;
        self.start_option_toward(point);
        Ok(())
    }

    /// Fixes the sub-goal `point` (finite) and starts a new option toward it.
    fn start_option_toward(&mut self, point: Vec2) {
        self.subgoal = point;
        self.option = OptionTracker::new(self.agents[0].position, point);
        self.option_active = true;
    }

    /// Sets the sub-goal from the high level's output: an offset in the high-level frame
    /// (`+y` toward the final goal), clamped to the disc of radius
    /// `option_steps * dt * robot_v_pref` (5 m).
    ///
    /// # Returns
    /// The sub-goal in world coordinates.
    ///
    /// # Errors
    /// [`SimError::NonFiniteInput`] for a NaN or infinite offset (any finite one is
    /// clamped, however large).
    pub fn set_subgoal_offset(&mut self, offset: Vec2) -> Result<Vec2, SimError> {
        if !(offset.x.is_finite() && offset.y.is_finite()) {
            return Err(SimError::NonFiniteInput { field: "subgoal", env: 0 });
        }
        let point = self.high_level_frame().point_to_world(clamp_offset(offset, self.subgoal_radius()));
        // Within the sub-goal radius of the robot: finite, and not held to the bound on
        // caller-given points.
        self.start_option_toward(point);
        Ok(point)
    }

    /// Radius of the disc sub-goal offsets are clamped to: `option_steps * dt * robot_v_pref`.
    pub fn subgoal_radius(&self) -> f64 {
        self.config.option_steps as f64 * self.config.dt * self.config.robot_v_pref
    }

    /// The frame at the robot with `+y` toward `target` (the heading if they coincide).
    pub fn frame_toward(&self, target: Vec2) -> LocalFrame {
        LocalFrame::toward(self.agents[0].position, target, self.heading)
    }

    /// The high level's frame: `+y` toward the final goal.
    pub fn high_level_frame(&self) -> LocalFrame {
        self.frame_toward(self.robot_goal)
    }

    /// The low level's frame: `+y` toward the sub-goal.
    pub fn low_level_frame(&self) -> LocalFrame {
        self.frame_toward(self.subgoal)
    }

    /// Writes the observation in the frame toward `target` (SPEC section 3).
    ///
    /// # Arguments
    /// * `laser` - at least [`LASER_LEN`] floats (channel-major `9 x 360`).
    /// * `vector` - at least [`VECTOR_LEN`] floats.
    ///
    /// # Errors
    /// [`SimError::BufferLength`] for short buffers, [`SimError::NonFiniteInput`] for a
    /// NaN target, [`SimError::InputOutOfRange`] for one beyond [`MAX_INPUT_COORDINATE`].
    pub fn observe(&self, target: Vec2, laser: &mut [f32], vector: &mut [f32]) -> Result<(), SimError> {
        if laser.len() < LASER_LEN {
            return Err(SimError::BufferLength { field: "laser", expected: LASER_LEN, got: laser.len() });
        }
        if vector.len() < VECTOR_LEN {
            return Err(SimError::BufferLength { field: "vector", expected: VECTOR_LEN, got: vector.len() });
        }
        check_point("target", 0, target)?;
        self.observe_unchecked(target, laser, vector);
        Ok(())
    }

    pub(crate) fn observe_unchecked(&self, target: Vec2, laser: &mut [f32], vector: &mut [f32]) {
        let input = ObservationInput {
            frame: self.frame_toward(target),
            target,
            robot_velocity: self.agents[0].velocity,
            goal: self.robot_goal,
            history: &self.history,
            humans: &self.agents[1..],
            obstacles: &self.walls,
            dt: self.config.dt,
            laser_range: self.config.laser_range,
        };
        render(&input, laser, vector);
    }

    /// FNV-1a 64 ([`Fnv1a64`]) over, in order: `steps` as `u64`, then the `f64` bit
    /// patterns of robot position x, y, velocity x, y, then of each human's position
    /// x, y, velocity x, y. Goals are not included: the layout fixes them (and, with
    /// `human_regoal`, the episode's generator and the trajectory).
    pub fn state_digest(&self) -> u64 {
        let mut h = Fnv1a64::new();
        h.write_u64(u64::from(self.metrics.steps));
        for a in &self.agents {
            h.write_f64(a.position.x);
            h.write_f64(a.position.y);
            h.write_f64(a.velocity.x);
            h.write_f64(a.velocity.y);
        }
        h.finish()
    }

    /// The configuration.
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }
    /// The current episode's scenario name.
    pub fn scenario(&self) -> Scenario {
        self.scenario
    }
    /// The robot's ORCA agent (position, executed velocity, last preferred velocity).
    pub fn robot(&self) -> &Agent {
        &self.agents[0]
    }
    /// Robot centre (world).
    pub fn robot_position(&self) -> Vec2 {
        self.agents[0].position
    }
    /// Robot executed velocity (world).
    pub fn robot_velocity(&self) -> Vec2 {
        self.agents[0].velocity
    }
    /// Robot final goal (world).
    pub fn robot_goal(&self) -> Vec2 {
        self.robot_goal
    }
    /// Unit heading: direction of the last non-zero velocity, initially toward the goal.
    pub fn heading(&self) -> Vec2 {
        self.heading
    }
    /// The heading as an angle `theta` (radians, `atan2(y, x)`); for display, not dynamics.
    pub fn theta(&self) -> f64 {
        self.heading.y.atan2(self.heading.x)
    }
    /// The current sub-goal (world).
    pub fn subgoal(&self) -> Vec2 {
        self.subgoal
    }
    /// The humans' ORCA agents, in index order (an absent one's position and velocity
    /// are NaN; see [`World::human_presence`]).
    pub fn humans(&self) -> &[Agent] {
        &self.agents[1..]
    }
    /// The humans' current goals, same order.
    pub fn human_goals(&self) -> &[Vec2] {
        &self.human_goals
    }
    /// The humans' preferred speeds, same order (0 for a standing human); their radii
    /// are their agents' `params.radius`.
    pub fn human_v_prefs(&self) -> &[f64] {
        &self.human_v_prefs
    }
    /// Whether each human stands still, same order.
    pub fn human_standing(&self) -> &[bool] {
        &self.human_standing
    }
    /// Whether each human is in the world and how it comes and goes, same order.
    pub fn human_presence(&self) -> &[Presence] {
        &self.human_presence
    }
    /// Simulated seconds since the episode began.
    pub fn time(&self) -> f64 {
        self.metrics.time
    }
    /// The world's obstacles (the config's, or its scene's own).
    pub fn obstacles(&self) -> &Obstacles {
        &self.walls
    }
    /// Steps since the episode began.
    pub fn steps(&self) -> u32 {
        self.metrics.steps
    }
    /// Steps after which the episode times out.
    pub fn max_steps(&self) -> u32 {
        self.max_steps
    }
    /// The episode's state.
    pub fn outcome(&self) -> Outcome {
        self.metrics.outcome
    }
    /// The episode's metrics so far.
    pub fn metrics(&self) -> &EpisodeMetrics {
        &self.metrics
    }
    /// Current smallest robot-human surface distance.
    pub fn d_min(&self) -> f64 {
        self.d_min
    }
    /// The running option's steps so far, if one runs.
    pub fn option_steps(&self) -> Option<u32> {
        self.option_active.then(|| self.option.steps())
    }
    /// The last option to end in this episode.
    pub fn last_option(&self) -> Option<&OptionSummary> {
        self.last_option.as_ref()
    }

    /// The length of [`World::write_human_futures`]'s buffer for `steps` steps, once
    /// the world and `steps` are accepted (the same errors, buffer aside).
    pub fn human_futures_len(&self, steps: usize) -> Result<usize, SimError> {
        let cfg = &self.config;
        if cfg.robot_visible {
            let expected =
                "false: a human that sees the robot moves with it, so the crowd's future depends on the robot";
            return Err(SimError::InvalidField { field: "robot_visible", value: "true".into(), expected });
        }
        if cfg.robot_seen_share > 0.0 {
            let value = cfg.robot_seen_share.to_string();
            let expected = "0: a human that sees the robot moves with it, so the crowd's future depends on the robot";
            return Err(SimError::InvalidField { field: "robot_seen_share", value, expected });
        }
        if cfg.human_entry_share > 0.0 {
            let value = cfg.human_entry_share.to_string();
            let expected = "0: an entering human waits for the robot to clear its entry point, so the crowd's \
                            future depends on the robot";
            return Err(SimError::InvalidField { field: "human_entry_share", value, expected });
        }
        if steps > self.max_steps as usize {
            return Err(SimError::InvalidField {
                field: "steps",
                value: steps.to_string(),
                expected: "at most the episode's max_steps (time_limit / dt)",
            });
        }
        Ok(steps * self.humans().len() * 2)
    }

    /// Writes the humans' positions after each of the next `steps` steps, `steps x N x 2`
    /// `f64` (NaN for a human not in the world): the crowd's future, whatever the robot
    /// does. A planner that knows the future (an upper reference, not a method) reads it.
    ///
    /// It holds only while no human reacts to the robot, so worlds where one does are
    /// refused: `robot_visible`, `robot_seen_share > 0`, and `human_entry_share > 0`
    /// (an entering human waits for the robot to clear its entry point). Elsewhere
    /// the robot is invisible to ORCA's neighbour search and no draw depends on it, so a
    /// copy of the world stepped with the robot at rest gives the humans' bits exactly.
    ///
    /// # Errors
    /// [`SimError::InvalidField`] for the worlds above or `steps` past
    /// [`World::max_steps`]; [`SimError::BufferLength`].
    pub fn write_human_futures(&self, steps: usize, out: &mut [f64]) -> Result<(), SimError> {
        let expected = self.human_futures_len(steps)?;
        if out.len() != expected {
            return Err(SimError::BufferLength { field: "human_futures", expected, got: out.len() });
        }
        let n = self.humans().len();
        if n == 0 {
            return Ok(());
        }
        let mut ghost = self.clone();
        for frame in out.chunks_exact_mut(n * 2) {
            let _ = ghost.step_unchecked(Vec2::zeros());
            for (h, xy) in ghost.humans().iter().zip(frame.chunks_exact_mut(2)) {
                xy.copy_from_slice(&[h.position.x, h.position.y]);
            }
        }
        Ok(())
    }
}

/// Whether ORCA agent `slot` (0 the robot, always there; `i + 1` human `i`) is in the world.
#[inline]
fn in_world(presence: &[Presence], slot: usize) -> bool {
    slot == 0 || presence[slot - 1].is_present()
}

/// `v`, scaled down to norm `max` if longer (finite `v` of any size: past about 1e154
/// `|v|^2` overflows, and the scaling then divides by the larger component first).
#[inline]
fn clip(v: Vec2, max: f64) -> Vec2 {
    let n_sq = v.norm_squared();
    if n_sq > max * max {
        if n_sq.is_finite() {
            v * (max / n_sq.sqrt())
        } else {
            with_norm(v, max)
        }
    } else {
        v
    }
}
