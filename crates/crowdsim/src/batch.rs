//! B worlds stepped together through flat, contiguous buffers that a binding can hand
//! to numpy as they are.

use crate::metrics::{EpisodeMetrics, Outcome};
use crate::observation::{LASER_LEN, VECTOR_LEN};
use crate::world::check_point;
use crate::{SceneConfig, SimError, Stream, Vec2, World};

/// Largest accepted batch size: beyond it the observation buffers alone take gigabytes
/// (`B x 9 x 360` `f32`s, 1.3 GB at this bound).
pub const MAX_ENVS: usize = 100_000;

/// Largest accepted `num_envs * (humans + 1)`: the agents a batch steps, each with its
/// own state, history and ORCA workspace (a few hundred bytes apiece).
pub const MAX_BATCH_AGENTS: usize = 10_000_000;

/// A vector of `len` copies of `value`, or [`SimError::InvalidField`] on `num_envs` when
/// the allocator refuses: sizes that come from input must not abort the process.
fn try_filled<T: Clone>(len: usize, value: T, num_envs: usize) -> Result<Vec<T>, SimError> {
    let mut v = Vec::new();
    if v.try_reserve_exact(len).is_err() {
        return Err(too_many_envs(num_envs));
    }
    v.resize(len, value);
    Ok(v)
}

fn too_many_envs(num_envs: usize) -> SimError {
    SimError::InvalidField {
        field: "num_envs",
        value: num_envs.to_string(),
        expected: "small enough that the batch's buffers can be allocated",
    }
}

/// `events` code of a step that reset its env (Gymnasium NEXT_STEP autoreset).
pub const EVENT_RESET: u8 = 4;

/// Name of each `events` code, indexed by code: `"none"` for 0 (the episode goes on),
/// [`Outcome::name`] for the ends 1-3, then `"reset"` ([`EVENT_RESET`]).
pub const EVENT_NAMES: [&str; EVENT_RESET as usize + 1] = {
    let mut names = ["none"; EVENT_RESET as usize + 1];
    let mut k = 1;
    while k < Outcome::ALL.len() {
        assert!(Outcome::ALL[k] as usize == k, "Outcome::ALL is in code order");
        names[k] = Outcome::ALL[k].name();
        k += 1;
    }
    assert!(k == EVENT_RESET as usize, "EVENT_RESET follows the Outcome codes");
    names[k] = "reset";
    names
};

/// `f32`s per env in [`Batch::option_values`]: UnitGoal, ExtraPath, CloseDist, R.
pub const OPTION_VALUES: usize = 4;

/// Names of the [`Batch::option_values`] columns, in order.
pub const OPTION_VALUE_NAMES: [&str; OPTION_VALUES] = ["unit_goal", "extra_path", "close_dist", "reward"];

/// `f64`s per env in [`Batch::write_robot_states`].
pub const ROBOT_STATE_LEN: usize = 9;

/// `f64`s per human in [`Batch::write_human_states`].
pub const HUMAN_STATE_LEN: usize = 6;

/// Which point the `+y` axis of a batch observation aims at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// The final goal: the high level's frame.
    Goal,
    /// The current sub-goal: the low level's frame.
    Subgoal,
}

/// B worlds of one config, stepped in lock step.
///
/// # Buffers (row-major, env-major, all owned by the batch)
/// * actions in: `B x 2` `f32`, world-frame preferred velocities (`f32` because that is
///   what networks emit; each is widened exactly to `f64`);
/// * [`Batch::laser`]: `B x 9 x 360` `f32`, channels as [`crate::render`];
/// * [`Batch::vector`]: `B x 5` `f32`;
/// * [`Batch::rewards`]: `B` `f32`, the low-level reward;
/// * [`Batch::terminated`], [`Batch::truncated`]: `B` `bool`;
/// * [`Batch::events`]: `B` `u8`: 0 running, 1 success, 2 collision, 3 timeout
///   ([`Outcome`] codes), 4 reset ([`EVENT_RESET`]);
/// * [`Batch::option_done`]: `B` `bool`; [`Batch::option_values`]: `B x 4` `f32`
///   (UnitGoal, ExtraPath, CloseDist, R) and [`Batch::option_lengths`]: `B` `u32`,
///   valid where `option_done`.
///
/// Observations after [`Batch::step`] are in the low-level frame (`+y` toward each
/// env's sub-goal).
///
/// # Autoreset: Gymnasium `NEXT_STEP`
/// The step that ends an episode returns its true last observation, reward and flags,
/// and leaves the world as it ended (so its metrics and state can be read). The next
/// [`Batch::step`] ignores that env's action, resets it to the next seed, and returns
/// the new episode's first observation with reward 0, both flags false and event
/// [`EVENT_RESET`]. A new episode's sub-goal is its final goal (the mono-layer setting);
/// a hierarchical caller sets one where `events == EVENT_RESET` or `option_done`. A
/// sub-goal set on an env whose episode has ended is dropped by its reset.
///
/// # For a binding
/// Every buffer is one contiguous `Vec`, so a binding can expose it as a numpy array of
/// the documented shape (a view or one `memcpy`) and take actions as a flat `f32`
/// array: no per-env calls cross the language boundary.
///
/// # Seeds
/// Env `i` starts at seed `first_seed + i`; every reset takes the next unused seed
/// (`first_seed + B`, `+ B + 1`, ...) in env order within a step. Episode `(stream,
/// seed)` is bit-identical to `World::new(config, stream, seed)` under the same actions,
/// whatever B and position: worlds share nothing.
#[derive(Debug, Clone)]
pub struct Batch {
    worlds: Vec<World>,
    stream: Stream,
    next_seed: u64,
    seeds: Vec<u64>,
    needs_reset: Vec<bool>,
    laser: Vec<f32>,
    vector: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    events: Vec<u8>,
    option_done: Vec<bool>,
    option_values: Vec<f32>,
    option_lengths: Vec<u32>,
}

impl Batch {
    /// `num_envs` worlds at seeds `first_seed..first_seed + num_envs` of `stream`, with
    /// their first observations written.
    ///
    /// # Errors
    /// Config errors, [`SimError::TooDense`], or [`SimError::InvalidField`] (`num_envs`)
    /// for an empty batch, one of more than [`MAX_ENVS`] envs, more than
    /// [`MAX_BATCH_AGENTS`] agents in all, or buffers the allocator refuses.
    pub fn new(config: SceneConfig, stream: Stream, first_seed: u64, num_envs: usize) -> Result<Self, SimError> {
        if !(1..=MAX_ENVS).contains(&num_envs) {
            return Err(SimError::InvalidField {
                field: "num_envs",
                value: num_envs.to_string(),
                expected: "a whole number in [1, 100000] (MAX_ENVS)",
            });
        }
        config.validate()?;
        let agents = num_envs.checked_mul(config.humans + 1);
        if agents.is_none_or(|a| a > MAX_BATCH_AGENTS) {
            return Err(SimError::InvalidField {
                field: "num_envs",
                value: num_envs.to_string(),
                expected: "at most 1e7 agents in all: num_envs * (humans + 1) <= MAX_BATCH_AGENTS",
            });
        }
        let Some(end_seed) = first_seed.checked_add(num_envs as u64) else {
            return Err(SimError::InvalidField {
                field: "seed",
                value: first_seed.to_string(),
                expected: "small enough that seed + num_envs fits in 64 bits",
            });
        };
        let mut worlds = Vec::new();
        if worlds.try_reserve_exact(num_envs).is_err() {
            return Err(too_many_envs(num_envs));
        }
        for i in 0..num_envs {
            worlds.push(World::new(config.clone(), stream, first_seed + i as u64)?);
        }
        let mut batch = Batch {
            seeds: (0..num_envs as u64).map(|i| first_seed + i).collect(),
            next_seed: end_seed,
            worlds,
            stream,
            needs_reset: try_filled(num_envs, false, num_envs)?,
            // No overflow: num_envs <= MAX_ENVS.
            laser: try_filled(num_envs * LASER_LEN, 0.0, num_envs)?,
            vector: try_filled(num_envs * VECTOR_LEN, 0.0, num_envs)?,
            rewards: try_filled(num_envs, 0.0, num_envs)?,
            terminated: try_filled(num_envs, false, num_envs)?,
            truncated: try_filled(num_envs, false, num_envs)?,
            events: try_filled(num_envs, 0, num_envs)?,
            option_done: try_filled(num_envs, false, num_envs)?,
            option_values: try_filled(num_envs * OPTION_VALUES, 0.0, num_envs)?,
            option_lengths: try_filled(num_envs, 0, num_envs)?,
        };
        for i in 0..num_envs {
            batch.write_observation(i);
        }
        Ok(batch)
    }

    /// Number of envs, B.
    pub fn len(&self) -> usize {
        self.worlds.len()
    }

    /// Always false: a batch has at least one env.
    pub fn is_empty(&self) -> bool {
        self.worlds.is_empty()
    }

    /// Steps every env once (resetting the ones that ended last step, see the type).
    ///
    /// # Arguments
    /// * `actions` - `B x 2` world-frame preferred velocities.
    ///
    /// # Errors
    /// [`SimError::BufferLength`] or [`SimError::NonFiniteInput`] (naming the env),
    /// checked for all envs before any moves; [`SimError::TooDense`] from a reset.
    ///
    /// # Performance
    /// Allocation-free once warm; one world at a time, single-threaded.
    pub fn step(&mut self, actions: &[f32]) -> Result<(), SimError> {
        let (mut laser, mut vector) = (std::mem::take(&mut self.laser), std::mem::take(&mut self.vector));
        let result = self.step_into(actions, &mut laser, &mut vector);
        (self.laser, self.vector) = (laser, vector);
        result
    }

    /// As [`Batch::step`], but the observations go to the caller's buffers (`B x 9 x 360`
    /// and `B x 5`) and the batch's own [`Batch::laser`] and [`Batch::vector`] are left
    /// alone: a binding renders straight into the arrays it hands out, with no copy.
    ///
    /// # Errors
    /// As [`Batch::step`], and [`SimError::BufferLength`] for a buffer of the wrong size.
    pub fn step_into(&mut self, actions: &[f32], laser: &mut [f32], vector: &mut [f32]) -> Result<(), SimError> {
        let b = self.len();
        if actions.len() != 2 * b {
            return Err(SimError::BufferLength { field: "actions", expected: 2 * b, got: actions.len() });
        }
        self.check_obs_buffers(laser, vector, None)?;
        if let Some(env) = actions.chunks_exact(2).position(|a| !(a[0].is_finite() && a[1].is_finite())) {
            return Err(SimError::NonFiniteInput { field: "action", env });
        }
        // The fallible half of every autoreset first, so an impossible layout leaves the
        // whole batch as it was: no env stepped, no seed consumed.
        let mut fresh = Vec::new();
        let mut seed = self.next_seed;
        for (i, _) in self.needs_reset.iter().enumerate().filter(|(_, &r)| r) {
            fresh.push((seed, self.worlds[i].layout_of(self.stream, seed)?));
            seed = seed.checked_add(1).ok_or(SimError::InvalidField {
                field: "seed",
                value: seed.to_string(),
                expected: "below 2^64 - 1: the seed schedule is exhausted",
            })?;
        }
        self.next_seed = seed;
        let mut fresh = fresh.into_iter();
        for i in 0..b {
            self.option_done[i] = false;
            if self.needs_reset[i] {
                let (seed, (layout, rng)) = fresh.next().expect("one layout per env that needs a reset");
                self.worlds[i].start_layout(self.stream, seed, &layout, rng);
                self.clear_outputs(i, seed);
            } else {
                let action = Vec2::new(f64::from(actions[2 * i]), f64::from(actions[2 * i + 1]));
                let r = self.worlds[i].step_unchecked(action);
                self.rewards[i] = r.reward as f32;
                self.terminated[i] = r.outcome.terminated();
                self.truncated[i] = r.outcome.truncated();
                self.events[i] = r.outcome as u8;
                self.needs_reset[i] = r.outcome.is_done();
                if let Some(o) = r.option {
                    self.option_done[i] = true;
                    self.option_values[i * OPTION_VALUES..(i + 1) * OPTION_VALUES].copy_from_slice(&[
                        o.unit_goal as f32,
                        o.extra_path as f32,
                        o.close_dist as f32,
                        o.reward as f32,
                    ]);
                    self.option_lengths[i] = o.steps;
                }
            }
            let w = &self.worlds[i];
            w.observe_unchecked(
                w.subgoal(),
                &mut laser[i * LASER_LEN..(i + 1) * LASER_LEN],
                &mut vector[i * VECTOR_LEN..(i + 1) * VECTOR_LEN],
            );
        }
        Ok(())
    }

    /// Resets env `i` to `seed` and clears its step outputs (event [`EVENT_RESET`]);
    /// the observation is the caller's to write.
    fn restart_env(&mut self, i: usize, seed: u64) -> Result<(), SimError> {
        self.worlds[i].reset(seed)?;
        self.clear_outputs(i, seed);
        Ok(())
    }

    /// Env `i` has just started episode `seed`: its step outputs say so.
    fn clear_outputs(&mut self, i: usize, seed: u64) {
        self.seeds[i] = seed;
        self.needs_reset[i] = false;
        self.rewards[i] = 0.0;
        self.terminated[i] = false;
        self.truncated[i] = false;
        self.events[i] = EVENT_RESET;
        self.option_done[i] = false;
    }

    /// Restarts every env: env `i` at `seeds[i]`, and the autoreset schedule continues
    /// after the largest of them. With `seeds` `first..first + B`, the batch is as new.
    ///
    /// # Errors
    /// [`SimError::BufferLength`] (`seeds`), [`SimError::TooDense`]; on error some envs
    /// may have been reset: reset again.
    pub fn reset(&mut self, seeds: &[u64]) -> Result<(), SimError> {
        let b = self.len();
        if seeds.len() != b {
            return Err(SimError::BufferLength { field: "seeds", expected: b, got: seeds.len() });
        }
        if let Some(&too_big) = seeds.iter().find(|&&s| s == u64::MAX) {
            return Err(SimError::InvalidField {
                field: "seeds",
                value: too_big.to_string(),
                expected: "below 2^64 - 1 (the schedule continues after the largest)",
            });
        }
        for (i, &seed) in seeds.iter().enumerate() {
            self.restart_env(i, seed)?;
            self.write_observation(i);
        }
        self.next_seed = seeds.iter().max().map_or(0, |&m| m + 1);
        Ok(())
    }

    fn write_observation(&mut self, i: usize) {
        let w = &self.worlds[i];
        w.observe_unchecked(
            w.subgoal(),
            &mut self.laser[i * LASER_LEN..(i + 1) * LASER_LEN],
            &mut self.vector[i * VECTOR_LEN..(i + 1) * VECTOR_LEN],
        );
    }

    /// Sets sub-goals in world coordinates and re-renders those envs' observations in
    /// the new low-level frame.
    ///
    /// # Arguments
    /// * `points` - `B x 2` world points (`f64`: sub-goals are positions, kept exact).
    /// * `mask` - if given, `B` flags; only flagged envs change (e.g. [`Batch::option_done`]).
    ///
    /// # Errors
    /// [`SimError::BufferLength`], [`SimError::NonFiniteInput`],
    /// [`SimError::InputOutOfRange`] (a coordinate beyond [`crate::MAX_INPUT_COORDINATE`]);
    /// nothing changes on error.
    pub fn set_subgoals(&mut self, points: &[f64], mask: Option<&[bool]>) -> Result<(), SimError> {
        self.check_pairs("subgoals", points.len(), mask)?;
        self.check_points("subgoal", points, mask)?;
        for i in 0..self.len() {
            if mask.is_none_or(|m| m[i]) {
                self.worlds[i].set_subgoal(Vec2::new(points[2 * i], points[2 * i + 1]))?;
                self.write_observation(i);
            }
        }
        Ok(())
    }

    /// Sets sub-goals from high-level offsets (`B x 2`, in each env's high-level frame,
    /// clamped to the 5 m disc, see [`World::set_subgoal_offset`]) and re-renders those
    /// envs' observations.
    ///
    /// # Errors
    /// [`SimError::BufferLength`], [`SimError::NonFiniteInput`] (any finite offset is
    /// clamped); nothing changes on error.
    pub fn set_subgoal_offsets(&mut self, offsets: &[f32], mask: Option<&[bool]>) -> Result<(), SimError> {
        self.check_pairs("offsets", offsets.len(), mask)?;
        let wide: Option<usize> = offsets
            .chunks_exact(2)
            .enumerate()
            .position(|(i, o)| mask.is_none_or(|m| m[i]) && !(o[0].is_finite() && o[1].is_finite()));
        if let Some(env) = wide {
            return Err(SimError::NonFiniteInput { field: "subgoal", env });
        }
        for i in 0..self.len() {
            if mask.is_none_or(|m| m[i]) {
                let o = Vec2::new(f64::from(offsets[2 * i]), f64::from(offsets[2 * i + 1]));
                let _ = self.worlds[i].set_subgoal_offset(o)?;
                self.write_observation(i);
            }
        }
        Ok(())
    }

    /// Writes every env's observation in the frame toward `target` into caller buffers
    /// (e.g. the high level's, `Target::Goal`), leaving the batch's own buffers alone.
    ///
    /// # Arguments
    /// * `laser` - `B x 9 x 360`; `vector` - `B x 5`.
    /// * `mask` - if given, only flagged envs are written.
    ///
    /// # Errors
    /// [`SimError::BufferLength`].
    pub fn observe(
        &self,
        target: Target,
        laser: &mut [f32],
        vector: &mut [f32],
        mask: Option<&[bool]>,
    ) -> Result<(), SimError> {
        self.check_obs_buffers(laser, vector, mask)?;
        for (i, w) in self.worlds.iter().enumerate() {
            if mask.is_none_or(|m| m[i]) {
                let t = match target {
                    Target::Goal => w.robot_goal(),
                    Target::Subgoal => w.subgoal(),
                };
                w.observe_unchecked(
                    t,
                    &mut laser[i * LASER_LEN..(i + 1) * LASER_LEN],
                    &mut vector[i * VECTOR_LEN..(i + 1) * VECTOR_LEN],
                );
            }
        }
        Ok(())
    }

    /// As [`Batch::observe`], with `+y` toward arbitrary world points (`B x 2`).
    ///
    /// # Errors
    /// [`SimError::BufferLength`], [`SimError::NonFiniteInput`], [`SimError::InputOutOfRange`].
    pub fn observe_toward(
        &self,
        targets: &[f64],
        laser: &mut [f32],
        vector: &mut [f32],
        mask: Option<&[bool]>,
    ) -> Result<(), SimError> {
        self.check_pairs("targets", targets.len(), mask)?;
        self.check_obs_buffers(laser, vector, mask)?;
        self.check_points("target", targets, mask)?;
        for (i, w) in self.worlds.iter().enumerate() {
            if mask.is_none_or(|m| m[i]) {
                w.observe_unchecked(
                    Vec2::new(targets[2 * i], targets[2 * i + 1]),
                    &mut laser[i * LASER_LEN..(i + 1) * LASER_LEN],
                    &mut vector[i * VECTOR_LEN..(i + 1) * VECTOR_LEN],
                );
            }
        }
        Ok(())
    }

    /// Turns `B x 2` velocities given in each env's low-level frame (the frame its
    /// observation is in) into world-frame actions for [`Batch::step`], in place. For
    /// policies that see only local observations: the world orientation is not in them.
    /// A rotated velocity too long for `f32` (components near `f32::MAX`) is quartered,
    /// which keeps its direction; [`Batch::step`] clips it to `robot_v_pref` anyway.
    ///
    /// # Errors
    /// [`SimError::BufferLength`].
    pub fn local_to_world(&self, actions: &mut [f32]) -> Result<(), SimError> {
        self.check_pairs("actions", actions.len(), None)?;
        for (w, a) in self.worlds.iter().zip(actions.chunks_exact_mut(2)) {
            let mut v = w.low_level_frame().vector_to_world(Vec2::new(f64::from(a[0]), f64::from(a[1])));
            if !((v.x as f32).is_finite() && (v.y as f32).is_finite()) {
                v *= 0.25;
            }
            a.copy_from_slice(&[v.x as f32, v.y as f32]);
        }
        Ok(())
    }

    fn check_pairs(&self, field: &'static str, len: usize, mask: Option<&[bool]>) -> Result<(), SimError> {
        let b = self.len();
        if len != 2 * b {
            return Err(SimError::BufferLength { field, expected: 2 * b, got: len });
        }
        match mask {
            Some(m) if m.len() != b => Err(SimError::BufferLength { field: "mask", expected: b, got: m.len() }),
            _ => Ok(()),
        }
    }

    fn check_obs_buffers(&self, laser: &[f32], vector: &[f32], mask: Option<&[bool]>) -> Result<(), SimError> {
        let b = self.len();
        if laser.len() != b * LASER_LEN {
            return Err(SimError::BufferLength { field: "laser", expected: b * LASER_LEN, got: laser.len() });
        }
        if vector.len() != b * VECTOR_LEN {
            return Err(SimError::BufferLength { field: "vector", expected: b * VECTOR_LEN, got: vector.len() });
        }
        match mask {
            Some(m) if m.len() != b => Err(SimError::BufferLength { field: "mask", expected: b, got: m.len() }),
            _ => Ok(()),
        }
    }

    /// Every flagged pair must be a finite point within [`crate::MAX_INPUT_COORDINATE`].
    fn check_points(&self, field: &'static str, pairs: &[f64], mask: Option<&[bool]>) -> Result<(), SimError> {
        for (env, p) in pairs.chunks_exact(2).enumerate() {
            if mask.is_none_or(|m| m[env]) {
                check_point(field, env, Vec2::new(p[0], p[1]))?;
            }
        }
        Ok(())
    }

    /// Writes per-env robot state, `B x 9` `f64`: position x, y, velocity x, y, goal x, y,
    /// sub-goal x, y, heading angle `theta`.
    ///
    /// # Errors
    /// [`SimError::BufferLength`].
    pub fn write_robot_states(&self, out: &mut [f64]) -> Result<(), SimError> {
        let expected = self.len() * ROBOT_STATE_LEN;
        if out.len() != expected {
            return Err(SimError::BufferLength { field: "robot_states", expected, got: out.len() });
        }
        for (w, row) in self.worlds.iter().zip(out.chunks_exact_mut(ROBOT_STATE_LEN)) {
            let (p, v, g, s) = (w.robot_position(), w.robot_velocity(), w.robot_goal(), w.subgoal());
            row.copy_from_slice(&[p.x, p.y, v.x, v.y, g.x, g.y, s.x, s.y, w.theta()]);
        }
        Ok(())
    }

    /// Humans per env (the same in every env of a batch).
    pub fn humans(&self) -> usize {
        self.worlds[0].humans().len()
    }

    /// Writes per-env human state, `B x N x 6` `f64`: position x, y, velocity x, y,
    /// goal x, y.
    ///
    /// # Errors
    /// [`SimError::BufferLength`].
    pub fn write_human_states(&self, out: &mut [f64]) -> Result<(), SimError> {
        let n = self.humans();
        let expected = self.len() * n * HUMAN_STATE_LEN;
        if out.len() != expected {
            return Err(SimError::BufferLength { field: "human_states", expected, got: out.len() });
        }
        if n == 0 {
            return Ok(());
        }
        for (w, env) in self.worlds.iter().zip(out.chunks_exact_mut(n * HUMAN_STATE_LEN)) {
            for ((h, g), row) in w.humans().iter().zip(w.human_goals()).zip(env.chunks_exact_mut(HUMAN_STATE_LEN)) {
                row.copy_from_slice(&[h.position.x, h.position.y, h.velocity.x, h.velocity.y, g.x, g.y]);
            }
        }
        Ok(())
    }

    /// Writes per-env human radii, `B x N` `f64`: each human's own (all `human_radius`
    /// unless `human_radius_max` draws them).
    ///
    /// # Errors
    /// [`SimError::BufferLength`].
    pub fn write_human_radii(&self, out: &mut [f64]) -> Result<(), SimError> {
        let n = self.humans();
        let expected = self.len() * n;
        if out.len() != expected {
            return Err(SimError::BufferLength { field: "human_radii", expected, got: out.len() });
        }
        if n == 0 {
            return Ok(());
        }
        for (w, env) in self.worlds.iter().zip(out.chunks_exact_mut(n)) {
            for (h, r) in w.humans().iter().zip(env) {
                *r = h.params.radius;
            }
        }
        Ok(())
    }

    /// Writes per-env human futures, `B x steps x N x 2` `f64`
    /// ([`World::write_human_futures`]).
    ///
    /// # Errors
    /// As [`World::write_human_futures`].
    pub fn write_human_futures(&self, steps: usize, out: &mut [f64]) -> Result<(), SimError> {
        let expected = self.human_futures_len(steps)?;
        if out.len() != expected {
            return Err(SimError::BufferLength { field: "human_futures", expected, got: out.len() });
        }
        if expected == 0 {
            return Ok(());
        }
        for (w, env) in self.worlds.iter().zip(out.chunks_exact_mut(expected / self.len())) {
            w.write_human_futures(steps, env)?;
        }
        Ok(())
    }

    /// The length of [`Batch::write_human_futures`]'s buffer, once `steps` and the
    /// config are accepted ([`World::human_futures_len`]).
    pub fn human_futures_len(&self, steps: usize) -> Result<usize, SimError> {
        Ok(self.len() * self.worlds[0].human_futures_len(steps)?)
    }

    /// Writes per-env `[time, steps]` as `B x 2` `f64`.
    ///
    /// # Errors
    /// [`SimError::BufferLength`].
    pub fn write_times(&self, out: &mut [f64]) -> Result<(), SimError> {
        let expected = self.len() * 2;
        if out.len() != expected {
            return Err(SimError::BufferLength { field: "times", expected, got: out.len() });
        }
        for (w, row) in self.worlds.iter().zip(out.chunks_exact_mut(2)) {
            row.copy_from_slice(&[w.time(), f64::from(w.steps())]);
        }
        Ok(())
    }

    /// Writes each env's current episode metrics, `B x 7` `f64` ([`EpisodeMetrics::write`]).
    /// After a step that ended an env's episode, its row is that episode's final metrics.
    ///
    /// # Errors
    /// [`SimError::BufferLength`].
    pub fn write_metrics(&self, out: &mut [f64]) -> Result<(), SimError> {
        let expected = self.len() * EpisodeMetrics::LEN;
        if out.len() != expected {
            return Err(SimError::BufferLength { field: "metrics", expected, got: out.len() });
        }
        for (w, row) in self.worlds.iter().zip(out.chunks_exact_mut(EpisodeMetrics::LEN)) {
            w.metrics().write(row);
        }
        Ok(())
    }

    /// Resets env `env` to `seed` now (outside the autoreset schedule) and rewrites its
    /// observation; its flags and reward are cleared.
    ///
    /// # Errors
    /// [`SimError::EnvIndex`], [`SimError::TooDense`].
    pub fn reset_env(&mut self, env: usize, seed: u64) -> Result<(), SimError> {
        let count = self.len();
        if env >= count {
            return Err(SimError::EnvIndex { index: env, count });
        }
        self.restart_env(env, seed)?;
        self.write_observation(env);
        Ok(())
    }

    /// The worlds, for per-env readout.
    pub fn worlds(&self) -> &[World] {
        &self.worlds
    }
    /// The stream every episode is drawn from.
    pub fn stream(&self) -> Stream {
        self.stream
    }
    /// Each env's current episode seed.
    pub fn seeds(&self) -> &[u64] {
        &self.seeds
    }
    /// The seed the next reset will take.
    pub fn next_seed(&self) -> u64 {
        self.next_seed
    }
    /// Laser part of the observations, `B x 9 x 360`.
    pub fn laser(&self) -> &[f32] {
        &self.laser
    }
    /// Vector part of the observations, `B x 5`.
    pub fn vector(&self) -> &[f32] {
        &self.vector
    }
    /// Low-level rewards of the last step, `B`.
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }
    /// Gymnasium `terminated` flags of the last step (success or collision), `B`.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }
    /// Gymnasium `truncated` flags of the last step (timeout), `B`.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }
    /// Event codes of the last step, `B` ([`Outcome`] codes or [`EVENT_RESET`]).
    pub fn events(&self) -> &[u8] {
        &self.events
    }
    /// Whether an option ended with the last step, `B`.
    pub fn option_done(&self) -> &[bool] {
        &self.option_done
    }
    /// Finished options' `[UnitGoal, ExtraPath, CloseDist, R]`, `B x 4`, valid where
    /// [`Batch::option_done`].
    pub fn option_values(&self) -> &[f32] {
        &self.option_values
    }
    /// Finished options' lengths `c_L`, `B`, valid where [`Batch::option_done`].
    pub fn option_lengths(&self) -> &[u32] {
        &self.option_lengths
    }
    /// Whether env `i`'s next step is a reset.
    pub fn needs_reset(&self) -> &[bool] {
        &self.needs_reset
    }
    /// Outcome of each env's current episode.
    pub fn outcomes(&self) -> impl Iterator<Item = Outcome> + '_ {
        self.worlds.iter().map(World::outcome)
    }
}
