//! The rewards of SPEC section 4: the low level's per-step reward and the high level's
//! per-option components. Each formula lives here once; the world only feeds it.

use crate::{SceneConfig, Vec2};

/// The low-level reward of one step toward sub-goal `subgoal`.
///
/// `collision_reward` (-3) on collision; else `discomfort_offset + discomfort_scale *
/// d_min` (`-0.6 + d_min / 2`) when `d_min < discomfort_dist` (0.2); else
/// `goal_weight * (|p_prev - g| - |p_now - g|)` (`w_g = 2.5`), positive for progress.
///
/// # Arguments
/// * `d_min` - the smallest robot-human surface distance after the step (infinite
///   without humans).
pub fn low_level_reward(config: &SceneConfig, collided: bool, d_min: f64, prev: Vec2, now: Vec2, subgoal: Vec2) -> f64 {
    if collided {
        config.collision_reward
    } else if d_min < config.discomfort_dist {
        config.discomfort_offset + config.discomfort_scale * d_min
    } else {
        config.goal_weight * ((prev - subgoal).norm() - (now - subgoal).norm())
    }
}

/// Why an option ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum OptionEnd {
    /// The robot came within its radius of the sub-goal.
    ReachedSubgoal = 1,
    /// The robot collided.
    Collision = 2,
    /// `option_steps` low-level steps ran.
    StepLimit = 3,
    /// The episode ended otherwise (success or timeout).
    EpisodeEnd = 4,
}

/// A finished option's high-level reward and its parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptionSummary {
    /// `((p_end - p_start) . (G - p_start) / |G - p_start|) / c_L` (0 when the option
    /// started on the goal).
    pub unit_goal: f64,
    /// Path walked minus the straight start-end distance (>= 0 up to rounding).
    pub extra_path: f64,
    /// `sum_k [d_k < close_dist] * (d_k - close_dist)` (<= 0).
    pub close_dist: f64,
    /// `unit_goal_weight * unit_goal - extra_path_weight * extra_path + close_dist_weight * close_dist`.
    pub reward: f64,
    /// Low-level steps in the option, `c_L`.
    pub steps: u32,
    /// Why it ended.
    pub end: OptionEnd,
    /// The sub-goal it pursued (world).
    pub subgoal: Vec2,
}

/// The running sums of the current option.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptionTracker {
    start: Vec2,
    subgoal: Vec2,
    steps: u32,
    path: f64,
    close: f64,
}

impl OptionTracker {
    /// An option that starts at `start` toward `subgoal`.
    pub fn new(start: Vec2, subgoal: Vec2) -> Self {
        OptionTracker { start, subgoal, steps: 0, path: 0.0, close: 0.0 }
    }

    /// The sub-goal (world).
    pub fn subgoal(&self) -> Vec2 {
        self.subgoal
    }

    /// Where the option started (world).
    pub fn start(&self) -> Vec2 {
        self.start
    }

    /// Steps so far.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Accounts for one step from `prev` to `now` with surface distance `d_min`.
    pub fn record(&mut self, config: &SceneConfig, prev: Vec2, now: Vec2, d_min: f64) {
        self.steps += 1;
        self.path += (now - prev).norm();
        if d_min < config.close_dist {
            self.close += d_min - config.close_dist;
        }
    }

    /// The summary if the option ended at `now`, toward final goal `goal`.
    pub fn summarize(&self, config: &SceneConfig, now: Vec2, goal: Vec2, end: OptionEnd) -> OptionSummary {
        let c = f64::from(self.steps.max(1));
        let to_goal = goal - self.start;
        let dist = to_goal.norm();
        let moved = now - self.start;
        let unit_goal = if dist > 0.0 { moved.dot(&to_goal) / dist / c } else { 0.0 };
        let extra_path = self.path - moved.norm();
        let close_dist = self.close;
        let reward = config.unit_goal_weight * unit_goal - config.extra_path_weight * extra_path
            + config.close_dist_weight * close_dist;
        OptionSummary { unit_goal, extra_path, close_dist, reward, steps: self.steps, end, subgoal: self.subgoal }
    }
}

/// Clamps a sub-goal offset to the disc of radius `max_radius` (SPEC: `c * dt * v_pref`,
/// 5 m), scaling it back along its own direction. Non-finite offsets give zero; finite
/// ones too long for their norm to be computed (`|v|^2` overflows) are clamped too.
pub fn clamp_offset(offset: Vec2, max_radius: f64) -> Vec2 {
    if !(offset.x.is_finite() && offset.y.is_finite()) {
        return Vec2::zeros();
    }
    let n = offset.norm();
    if n > max_radius {
        if n.is_finite() {
            offset * (max_radius / n)
        } else {
            with_norm(offset, max_radius)
        }
    } else {
        offset
    }
}

/// Finite, non-zero `v` scaled to norm `norm`, without forming `|v|^2` (which overflows
/// for components beyond about 1e154): divide by the larger component first.
pub(crate) fn with_norm(v: Vec2, norm: f64) -> Vec2 {
    let unit_box = v / v.x.abs().max(v.y.abs());
    unit_box * (norm / unit_box.norm())
}
