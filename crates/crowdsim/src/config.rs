//! One flat, validated configuration for a world: the scene, the bodies, ORCA, the laser,
//! the episode's end, the rewards and the options. Every default is SPEC's; every field
//! can be overridden, by name through [`SceneConfig::set`] (what a binding's keyword
//! arguments map onto) or by serde (a JSON config file).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::SimError;

/// The four scenes of SPEC section 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SceneKind {
    /// Robot and one human crossing a circle.
    Squeeze,
    /// Robot and five humans crossing a circle.
    Circle,
    /// Robot and five humans with uniform starts and goals in a square.
    Square,
    /// Robot crossing a circle of twice the size; humans crossing an inner and an outer circle.
    Concentric,
}

impl SceneKind {
    /// Every scene, in SPEC's order.
    pub const ALL: [SceneKind; 4] = [SceneKind::Squeeze, SceneKind::Circle, SceneKind::Square, SceneKind::Concentric];

    /// The scene's name, as used in scenario names and configs.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Squeeze => "squeeze",
            SceneKind::Circle => "circle",
            SceneKind::Square => "square",
            SceneKind::Concentric => "concentric",
        }
    }

    /// SPEC's human count for the scene (concentric: 5 inner plus 5 outer).
    pub fn default_humans(self) -> usize {
        match self {
            SceneKind::Squeeze => 1,
            SceneKind::Circle | SceneKind::Square => 5,
            SceneKind::Concentric => 10,
        }
    }
}

impl fmt::Display for SceneKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SceneKind {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, SimError> {
        SceneKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| SimError::UnknownScene { name: s.to_owned() })
    }
}

/// Largest accepted human count: beyond it a scene is not a crowd-navigation task, and
/// allocating for it could exhaust memory before the density check.
pub const MAX_HUMANS: usize = 10_000;

/// Largest accepted episode length in steps (`time_limit / dt`).
pub const MAX_EPISODE_STEPS: f64 = 1e6;

/// A value for [`SceneConfig::set`]: what a dynamic caller (Python keyword arguments,
/// a command line) can hand over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigValue {
    /// A number; integer fields accept only non-negative whole numbers.
    Number(f64),
    /// A flag.
    Bool(bool),
    /// "Use the rule": the derived default of an optional field (e.g. `time_limit`).
    Auto,
}

impl From<f64> for ConfigValue {
    fn from(x: f64) -> Self {
        ConfigValue::Number(x)
    }
}

impl From<usize> for ConfigValue {
    fn from(x: usize) -> Self {
        ConfigValue::Number(x as f64)
    }
}

impl From<bool> for ConfigValue {
    fn from(x: bool) -> Self {
        ConfigValue::Bool(x)
    }
}

/// Everything that defines a world apart from the stream and seed.
///
/// Build it with [`SceneConfig::new`] (SPEC's defaults for a scene), change fields,
/// then [`SceneConfig::validate`] (worlds and batches validate again on creation).
///
/// The serde form lists every field (no field defaults to another scene's value by
/// accident); for overrides on top of a scene's defaults use [`SceneConfig::set`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Which scene lays out starts and goals.
    pub scene: SceneKind,
    /// Circle diameter or square side (metres); concentric's robot circle is `2 * size`.
    pub size: f64,
    /// Number of humans (concentric: inner plus outer).
    pub humans: usize,
    /// Concentric only: humans on the inner circle; `None` means `humans - humans / 2`.
    pub inner_humans: Option<usize>,
    /// Circle rule: half-width of the uniform noise added to each axis of a human start (m).
    pub start_noise: f64,
    /// Extra clearance between any two starts and any two goals beyond the radii (m).
    pub separation_margin: f64,
    /// Rejection-sampling tries per agent before [`SimError::TooDense`].
    pub max_tries: usize,
    /// Square only: minimum robot start-goal distance (m); `None` means `size / 4`.
    pub min_robot_travel: Option<f64>,

    /// Seconds per step.
    pub dt: f64,
    /// Robot disc radius (m).
    pub robot_radius: f64,
    /// Robot preferred (and maximum) speed (m/s); actions are clipped to this norm.
    pub robot_v_pref: f64,
    /// Whether humans see the robot as an ORCA neighbour.
    pub robot_visible: bool,
    /// Whether the executed robot velocity is ORCA's answer to the action (else the
    /// clipped action itself).
    pub orca_protection: bool,
    /// The robot's ORCA responsibility; `None` means 1.0 when invisible, 0.5 when visible.
    pub orca_responsibility: Option<f64>,
    /// Clearance (m) the robot's ORCA protection keeps beyond contact. Humans never
    /// see it; 0 is the spec's protection. The humans' velocities change every step,
    /// so a guard planned on this step's velocities needs slack to stay clear.
    pub orca_safety_margin: f64,
    /// Whether that margin against a human grows with the human's speed (full at the
    /// robot's `v_pref`, none for one standing still). A full margin around standing
    /// humans walls off gaps the robot fits through and can keep it from its goal.
    pub orca_margin_scales_with_speed: bool,
    /// Seconds ahead within which the robot's protection rules out contact outright
    /// (`orca::AgentParams::imminent_horizon`); 0 is the spec's protection. Without
    /// it, a robot dodging a human seconds away may step into one it is about to touch.
    pub orca_imminent_horizon: f64,

    /// Human disc radius (m).
    pub human_radius: f64,
    /// Human preferred speed (m/s).
    pub human_v_pref: f64,
    /// ORCA neighbour distance (m), for humans and the robot's protection.
    pub neighbor_dist: f64,
    /// ORCA maximum neighbours considered.
    pub max_neighbors: usize,
    /// ORCA time horizon for agents (s).
    pub time_horizon: f64,
    /// ORCA time horizon for obstacles (s); scenes have none, kept for completeness.
    pub time_horizon_obst: f64,
    /// Human maximum speed (m/s).
    pub human_max_speed: f64,
    /// Humans' ORCA responsibility (RVO2's 0.5).
    pub human_responsibility: f64,

    /// Laser maximum range (m); a beam that hits nothing reads this.
    pub laser_range: f64,
    /// Episode length limit (s); `None` means `25 * size / 8`.
    pub time_limit: Option<f64>,

    /// Low-level reward on collision.
    pub collision_reward: f64,
    /// Surface distance below which a step counts as uncomfortable (m).
    pub discomfort_dist: f64,
    /// Low-level reward offset when uncomfortable: `offset + scale * d_min`.
    pub discomfort_offset: f64,
    /// Low-level reward slope when uncomfortable.
    pub discomfort_scale: f64,
    /// Low-level progress weight `w_g`.
    pub goal_weight: f64,

    /// Low-level steps per option `c`.
    pub option_steps: usize,
    /// CloseDist threshold (m).
    pub close_dist: f64,
    /// High-level weight of UnitGoal.
    pub unit_goal_weight: f64,
    /// High-level weight of ExtraPath (subtracted).
    pub extra_path_weight: f64,
    /// High-level weight of CloseDist.
    pub close_dist_weight: f64,
}

impl Default for SceneConfig {
    fn default() -> Self {
        SceneConfig::for_scene(SceneKind::Circle)
    }
}

impl SceneConfig {
    /// SPEC's defaults for the named scene.
    ///
    /// # Errors
    /// [`SimError::UnknownScene`] for a name other than the four scenes.
    pub fn new(scene: &str) -> Result<Self, SimError> {
        Ok(Self::for_scene(scene.parse()?))
    }

    /// SPEC's defaults for `scene`.
    pub fn for_scene(scene: SceneKind) -> Self {
        SceneConfig {
            scene,
            size: 8.0,
            humans: scene.default_humans(),
            inner_humans: None,
            start_noise: 0.5,
            separation_margin: 0.2,
            max_tries: 1000,
            min_robot_travel: None,
            dt: 0.25,
            robot_radius: 0.3,
            robot_v_pref: 1.0,
            robot_visible: false,
            orca_protection: true,
            orca_responsibility: None,
            orca_safety_margin: 0.0,
            orca_margin_scales_with_speed: false,
            orca_imminent_horizon: 0.0,
            human_radius: 0.3,
            human_v_pref: 1.0,
            neighbor_dist: 10.0,
            max_neighbors: 10,
            time_horizon: 5.0,
            time_horizon_obst: 5.0,
            human_max_speed: 1.0,
            human_responsibility: 0.5,
            laser_range: 6.0,
            time_limit: None,
            collision_reward: -3.0,
            discomfort_dist: 0.2,
            discomfort_offset: -0.6,
            discomfort_scale: 0.5,
            goal_weight: 2.5,
            option_steps: 20,
            close_dist: 0.25,
            unit_goal_weight: 0.8,
            extra_path_weight: 0.5,
            close_dist_weight: 0.4,
        }
    }

    /// The episode's time limit: `time_limit`, or 25 s scaled linearly by `size / 8`.
    pub fn effective_time_limit(&self) -> f64 {
        self.time_limit.unwrap_or(25.0 * self.size / 8.0)
    }

    /// The robot's ORCA responsibility: `orca_responsibility`, or 1.0 when invisible and
    /// 0.5 when visible (an invisible robot must do all of the avoiding).
    pub fn effective_responsibility(&self) -> f64 {
        self.orca_responsibility.unwrap_or(if self.robot_visible { 0.5 } else { 1.0 })
    }

    /// Concentric's inner-circle human count: `inner_humans`, or the larger half.
    pub fn effective_inner_humans(&self) -> usize {
        self.inner_humans.unwrap_or(self.humans - self.humans / 2)
    }

    /// Square's minimum robot travel: `min_robot_travel`, or `size / 4`.
    pub fn effective_min_robot_travel(&self) -> f64 {
        self.min_robot_travel.unwrap_or(self.size / 4.0)
    }

    /// Steps per episode before timeout: the smallest `k` with `k * dt >= time_limit`.
    pub fn max_steps(&self) -> u32 {
        let limit = self.effective_time_limit();
        let mut k = (limit / self.dt).floor().max(0.0) as u32;
        // Settle the rounding of the division by the same test the world applies.
        while (k as f64) * self.dt < limit {
            k += 1;
        }
        while k > 1 && ((k - 1) as f64) * self.dt >= limit {
            k -= 1;
        }
        k.max(1)
    }

    /// The humans' ORCA parameters.
    pub fn human_params(&self) -> orca::AgentParams {
        orca::AgentParams {
            neighbor_dist: self.neighbor_dist,
            max_neighbors: self.max_neighbors,
            time_horizon: self.time_horizon,
            time_horizon_obst: self.time_horizon_obst,
            radius: self.human_radius,
            max_speed: self.human_max_speed,
            responsibility: self.human_responsibility,
            safety_margin: 0.0,
            margin_scales_with_speed: false,
            imminent_horizon: 0.0,
        }
    }

    /// The robot's ORCA parameters for its protection: the humans' horizons and
    /// neighbour rule, its own radius, speed and responsibility.
    pub fn robot_params(&self) -> orca::AgentParams {
        orca::AgentParams {
            radius: self.robot_radius,
            max_speed: self.robot_v_pref,
            responsibility: self.effective_responsibility(),
            safety_margin: self.orca_safety_margin,
            margin_scales_with_speed: self.orca_margin_scales_with_speed,
            imminent_horizon: self.orca_imminent_horizon,
            ..self.human_params()
        }
    }

    /// Checks every field's domain.
    ///
    /// # Errors
    /// The first offending field as [`SimError::InvalidField`].
    pub fn validate(&self) -> Result<(), SimError> {
        positive("size", self.size)?;
        if self.humans > MAX_HUMANS {
            return Err(invalid("humans", self.humans, "at most 10000 (a crowd, not a city)"));
        }
        non_negative("start_noise", self.start_noise)?;
        non_negative("separation_margin", self.separation_margin)?;
        if self.max_tries == 0 {
            return Err(invalid("max_tries", self.max_tries, ">= 1"));
        }
        if let Some(t) = self.min_robot_travel {
            non_negative("min_robot_travel", t)?;
            // Two points in a square are at most its diagonal apart.
            if t >= self.size * std::f64::consts::SQRT_2 {
                return Err(invalid("min_robot_travel", t, "< size * sqrt(2) (the square's diagonal)"));
            }
        }
        if let Some(inner) = self.inner_humans {
            if inner > self.humans {
                return Err(invalid("inner_humans", inner, "<= humans"));
            }
        }
        positive("dt", self.dt)?;
        positive("robot_radius", self.robot_radius)?;
        non_negative("robot_v_pref", self.robot_v_pref)?;
        if let Some(r) = self.orca_responsibility {
            if !(r > 0.0 && r <= 1.0) {
                return Err(invalid("orca_responsibility", r, "in (0, 1]"));
            }
        }
        non_negative("orca_safety_margin", self.orca_safety_margin)?;
        non_negative("orca_imminent_horizon", self.orca_imminent_horizon)?;
        positive("human_radius", self.human_radius)?;
        non_negative("human_v_pref", self.human_v_pref)?;
        non_negative("neighbor_dist", self.neighbor_dist)?;
        positive("time_horizon", self.time_horizon)?;
        positive("time_horizon_obst", self.time_horizon_obst)?;
        non_negative("human_max_speed", self.human_max_speed)?;
        if !(self.human_responsibility > 0.0 && self.human_responsibility <= 1.0) {
            return Err(invalid("human_responsibility", self.human_responsibility, "in (0, 1]"));
        }
        positive("laser_range", self.laser_range)?;
        if let Some(t) = self.time_limit {
            positive("time_limit", t)?;
        }
        // Bounds the step counter (and the loop in `max_steps`): a limit of 1e10 s is a
        // typo, not an experiment.
        let steps = self.effective_time_limit() / self.dt;
        if steps.is_nan() || steps > MAX_EPISODE_STEPS {
            return Err(invalid("time_limit", self.effective_time_limit(), "at most 1e6 steps of dt (and finite)"));
        }
        finite("collision_reward", self.collision_reward)?;
        non_negative("discomfort_dist", self.discomfort_dist)?;
        finite("discomfort_offset", self.discomfort_offset)?;
        finite("discomfort_scale", self.discomfort_scale)?;
        finite("goal_weight", self.goal_weight)?;
        if self.option_steps == 0 {
            return Err(invalid("option_steps", self.option_steps, ">= 1"));
        }
        non_negative("close_dist", self.close_dist)?;
        finite("unit_goal_weight", self.unit_goal_weight)?;
        finite("extra_path_weight", self.extra_path_weight)?;
        finite("close_dist_weight", self.close_dist_weight)?;
        Ok(())
    }

    /// The names [`SceneConfig::set`] accepts, in declaration order.
    pub const FIELDS: [&'static str; 37] = [
        "scene",
        "size",
        "humans",
        "inner_humans",
        "start_noise",
        "separation_margin",
        "max_tries",
        "min_robot_travel",
        "dt",
        "robot_radius",
        "robot_v_pref",
        "robot_visible",
        "orca_protection",
        "orca_responsibility",
        "orca_safety_margin",
        "orca_margin_scales_with_speed",
        "orca_imminent_horizon",
        "human_radius",
        "human_v_pref",
        "neighbor_dist",
        "max_neighbors",
        "time_horizon",
        "time_horizon_obst",
        "human_max_speed",
        "human_responsibility",
        "laser_range",
        "time_limit",
        "collision_reward",
        "discomfort_dist",
        "discomfort_offset",
        "discomfort_scale",
        "goal_weight",
        "option_steps",
        "close_dist",
        "unit_goal_weight",
        "extra_path_weight",
        "close_dist_weight",
    ];

    /// Sets one field by name. Does not validate the whole config (fields depend on each
    /// other); [`SceneConfig::validate`] does. `scene` cannot be set here (it changes the
    /// defaults): use [`SceneConfig::new`].
    ///
    /// # Errors
    /// [`SimError::UnknownField`] for a name not in [`SceneConfig::FIELDS`] (or `scene`),
    /// [`SimError::InvalidField`] for a value of the wrong kind (a flag for a number,
    /// a fraction for a count, `Auto` for a field without a rule).
    pub fn set(&mut self, field: &str, value: impl Into<ConfigValue>) -> Result<(), SimError> {
        let value = value.into();
        macro_rules! num {
            ($name:literal, $slot:expr) => {{
                $slot = number($name, value)?;
                Ok(())
            }};
        }
        macro_rules! opt_num {
            ($name:literal, $slot:expr) => {{
                $slot = match value {
                    ConfigValue::Auto => None,
                    v => Some(number($name, v)?),
                };
                Ok(())
            }};
        }
        match field {
            "size" => num!("size", self.size),
            "humans" => {
                self.humans = count("humans", value)?;
                Ok(())
            }
            "inner_humans" => {
                self.inner_humans = match value {
                    ConfigValue::Auto => None,
                    v => Some(count("inner_humans", v)?),
                };
                Ok(())
            }
            "start_noise" => num!("start_noise", self.start_noise),
            "separation_margin" => num!("separation_margin", self.separation_margin),
            "max_tries" => {
                self.max_tries = count("max_tries", value)?;
                Ok(())
            }
            "min_robot_travel" => opt_num!("min_robot_travel", self.min_robot_travel),
            "dt" => num!("dt", self.dt),
            "robot_radius" => num!("robot_radius", self.robot_radius),
            "robot_v_pref" => num!("robot_v_pref", self.robot_v_pref),
            "robot_visible" => {
                self.robot_visible = flag("robot_visible", value)?;
                Ok(())
            }
            "orca_protection" => {
                self.orca_protection = flag("orca_protection", value)?;
                Ok(())
            }
            "orca_responsibility" => opt_num!("orca_responsibility", self.orca_responsibility),
            "orca_safety_margin" => num!("orca_safety_margin", self.orca_safety_margin),
            "orca_margin_scales_with_speed" => {
                self.orca_margin_scales_with_speed = flag("orca_margin_scales_with_speed", value)?;
                Ok(())
            }
            "orca_imminent_horizon" => num!("orca_imminent_horizon", self.orca_imminent_horizon),
            "human_radius" => num!("human_radius", self.human_radius),
            "human_v_pref" => num!("human_v_pref", self.human_v_pref),
            "neighbor_dist" => num!("neighbor_dist", self.neighbor_dist),
            "max_neighbors" => {
                self.max_neighbors = count("max_neighbors", value)?;
                Ok(())
            }
            "time_horizon" => num!("time_horizon", self.time_horizon),
            "time_horizon_obst" => num!("time_horizon_obst", self.time_horizon_obst),
            "human_max_speed" => num!("human_max_speed", self.human_max_speed),
            "human_responsibility" => num!("human_responsibility", self.human_responsibility),
            "laser_range" => num!("laser_range", self.laser_range),
            "time_limit" => opt_num!("time_limit", self.time_limit),
            "collision_reward" => num!("collision_reward", self.collision_reward),
            "discomfort_dist" => num!("discomfort_dist", self.discomfort_dist),
            "discomfort_offset" => num!("discomfort_offset", self.discomfort_offset),
            "discomfort_scale" => num!("discomfort_scale", self.discomfort_scale),
            "goal_weight" => num!("goal_weight", self.goal_weight),
            "option_steps" => {
                self.option_steps = count("option_steps", value)?;
                Ok(())
            }
            "close_dist" => num!("close_dist", self.close_dist),
            "unit_goal_weight" => num!("unit_goal_weight", self.unit_goal_weight),
            "extra_path_weight" => num!("extra_path_weight", self.extra_path_weight),
            "close_dist_weight" => num!("close_dist_weight", self.close_dist_weight),
            _ => Err(SimError::UnknownField { name: field.to_owned() }),
        }
    }
}

fn invalid(field: &'static str, value: impl fmt::Display, expected: &'static str) -> SimError {
    SimError::InvalidField { field, value: value.to_string(), expected }
}

fn finite(field: &'static str, x: f64) -> Result<(), SimError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, x, "finite"))
    }
}

fn positive(field: &'static str, x: f64) -> Result<(), SimError> {
    if x > 0.0 && x.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, x, "finite and > 0"))
    }
}

fn non_negative(field: &'static str, x: f64) -> Result<(), SimError> {
    if x >= 0.0 && x.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, x, "finite and >= 0"))
    }
}

fn number(field: &'static str, value: ConfigValue) -> Result<f64, SimError> {
    match value {
        ConfigValue::Number(x) => Ok(x),
        ConfigValue::Bool(b) => Err(invalid(field, b, "a number")),
        ConfigValue::Auto => Err(invalid(field, "auto", "a number (this field has no automatic rule)")),
    }
}

fn count(field: &'static str, value: ConfigValue) -> Result<usize, SimError> {
    let x = number(field, value)?;
    if x >= 0.0 && x.fract() == 0.0 && x <= u32::MAX as f64 {
        Ok(x as usize)
    } else {
        Err(invalid(field, x, "a whole number >= 0"))
    }
}

fn flag(field: &'static str, value: ConfigValue) -> Result<bool, SimError> {
    match value {
        ConfigValue::Bool(b) => Ok(b),
        ConfigValue::Number(x) => Err(invalid(field, x, "true or false")),
        ConfigValue::Auto => Err(invalid(field, "auto", "true or false")),
    }
}
