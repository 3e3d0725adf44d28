//! One flat, validated configuration for a world: the scene, the bodies, ORCA, the laser,
//! the episode's end, the rewards and the options. Every default is SPEC's; every field
//! can be overridden, by name through [`SceneConfig::set`] (what a binding's keyword
//! arguments map onto) or by serde (a JSON config file).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::SimError;

/// The four scenes of SPEC section 2, and three with static obstacles beyond it
/// (docs/worlds.md).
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
    /// Robot walking up a corridor while humans cross it along another, between four blocks.
    Crossing,
    /// Robot and humans crossing a circle split by a wall with one door.
    Doorway,
    /// Square's starts and goals among five square pillars.
    Pillars,
}

impl SceneKind {
    /// Every scene, in SPEC's order.
    pub const ALL: [SceneKind; 7] = [
        SceneKind::Squeeze,
        SceneKind::Circle,
        SceneKind::Square,
        SceneKind::Concentric,
        SceneKind::Crossing,
        SceneKind::Doorway,
        SceneKind::Pillars,
    ];

    /// The scene's name, as used in scenario names and configs.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Squeeze => "squeeze",
            SceneKind::Circle => "circle",
            SceneKind::Square => "square",
            SceneKind::Concentric => "concentric",
            SceneKind::Crossing => "crossing",
            SceneKind::Doorway => "doorway",
            SceneKind::Pillars => "pillars",
        }
    }

    /// SPEC's human count for the scene (concentric: 5 inner plus 5 outer; the obstacle
    /// scenes take circle's and square's 5).
    pub fn default_humans(self) -> usize {
        match self {
            SceneKind::Squeeze => 1,
            SceneKind::Circle | SceneKind::Square | SceneKind::Crossing | SceneKind::Doorway | SceneKind::Pillars => 5,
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
        SceneKind::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| SimError::UnknownScene { name: s.to_owned() })
    }
}

/// Largest accepted human count: beyond it a scene is not a crowd-navigation task, and
/// allocating for it could exhaust memory before the density check. The `humans` row
/// of the field table states the same bound (checked at compile time).
pub const MAX_HUMANS: usize = 10_000;

/// Largest accepted episode length in steps (`time_limit / dt`).
pub const MAX_EPISODE_STEPS: f64 = 1e6;

/// A value for [`SceneConfig::set`]: what a dynamic caller (Python keyword arguments,
/// a command line) can hand over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigValue {
    /// A number; integer fields accept only whole numbers within their range.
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

/// Declares [`SceneConfig`] from one table: each row gives a field's doc, name, type,
/// default (an expression in the scene, `|scene|`) and range, and the struct,
/// `for_scene`, `FIELDS`, `set` and `validate`'s per-field checks all come from it.
///
/// Ranges (the text of each becomes the error's `expected`):
/// `closed lo, hi` is `[lo, hi]`; `above lo, hi` is `(lo, hi]`; `zero_or lo, hi` is
/// `0 or [lo, hi]`; `count lo, hi` is the whole numbers in `[lo, hi]`; `flag` is either
/// boolean. An `Option` field's range applies to its `Some` value; `None` is the rule.
macro_rules! scene_config {
    (
        $(#[$meta:meta])*
        pub struct SceneConfig with |$scene:ident| {
            $(
                $(#[doc = $doc:literal])*
                $name:ident: $ty:ty = $default:expr, [$kind:ident $(, $lo:literal, $hi:literal)?];
            )*
        }
    ) => {
        $(#[$meta])*
        pub struct SceneConfig {
            /// Which scene lays out starts and goals.
            pub scene: SceneKind,
            /// Static obstacles, each a closed ring (see [`crate::Ring`]); `None` means
            /// the scene's own ([`crate::scene_obstacles`]: none in SPEC's four scenes).
            /// Checked by [`SceneConfig::validate`].
            #[serde(default)]
            pub obstacles: Option<Vec<crate::Ring>>,
            $(
                $(#[doc = $doc])*
                #[doc = ""]
                #[doc = concat!("Range: ", range_text!($kind $(, $lo, $hi)?), ".")]
                pub $name: $ty,
            )*
        }

        impl SceneConfig {
            /// SPEC's defaults for `scene`.
            pub fn for_scene($scene: SceneKind) -> Self {
                SceneConfig { scene: $scene, obstacles: None, $($name: $default,)* }
            }

            /// The names [`SceneConfig::set`] accepts (and `scene`), in declaration order.
            pub const FIELDS: &'static [&'static str] = &["scene", $(stringify!($name)),*];

            /// Each field's range, as its errors state it, in [`SceneConfig::FIELDS`]
            /// order after `scene` (`"true or false"` for flags).
            pub const RANGES: &'static [(&'static str, &'static str)] =
                &[$((stringify!($name), range_text!($kind $(, $lo, $hi)?))),*];

            /// Sets one field by name. Numbers are range-checked by [`SceneConfig::validate`]
            /// (fields depend on each other); counts must already be whole numbers in their
            /// range. `scene` cannot be set here (it changes the defaults): use
            /// [`SceneConfig::new`].
            ///
            /// # Errors
            /// [`SimError::UnknownField`] for a name not in [`SceneConfig::FIELDS`] (or `scene`),
            /// [`SimError::InvalidField`] for a value of the wrong kind (a flag for a number,
            /// a fraction or out-of-range number for a count, `Auto` for a field without a rule).
            pub fn set(&mut self, field: &str, value: impl Into<ConfigValue>) -> Result<(), SimError> {
                let value = value.into();
                match field {
                    $(stringify!($name) => {
                        self.$name = FieldValue::from_config(stringify!($name), value, &range!($kind $(, $lo, $hi)?))?;
                        Ok(())
                    })*
                    _ => Err(SimError::UnknownField { name: field.to_owned() }),
                }
            }

            /// Each field against its own range, in declaration order.
            fn check_ranges(&self) -> Result<(), SimError> {
                $(FieldValue::check(&self.$name, stringify!($name), &range!($kind $(, $lo, $hi)?))?;)*
                Ok(())
            }

            /// The table's range of `field`, for the compile-time check of [`MAX_HUMANS`].
            const fn table_max(field: &str) -> f64 {
                $(if const_str_eq(field, stringify!($name)) {
                    return range!($kind $(, $lo, $hi)?).hi;
                })*
                f64::NAN
            }
        }
    };
}

macro_rules! range_text {
    (closed, $lo:literal, $hi:literal) => {
        concat!("in [", stringify!($lo), ", ", stringify!($hi), "]")
    };
    (above, $lo:literal, $hi:literal) => {
        concat!("in (", stringify!($lo), ", ", stringify!($hi), "]")
    };
    (zero_or, $lo:literal, $hi:literal) => {
        concat!("0 or in [", stringify!($lo), ", ", stringify!($hi), "]")
    };
    (count, $lo:literal, $hi:literal) => {
        concat!("a whole number in [", stringify!($lo), ", ", stringify!($hi), "]")
    };
    (flag) => {
        "true or false"
    };
}

macro_rules! range {
    ($kind:ident, $lo:literal, $hi:literal) => {
        Range { kind: Kind::$kind, lo: $lo as f64, hi: $hi as f64, expected: range_text!($kind, $lo, $hi) }
    };
    (flag) => {
        Range { kind: Kind::flag, lo: 0.0, hi: 0.0, expected: range_text!(flag) }
    };
}

scene_config! {
    /// Everything that defines a world apart from the stream and seed.
    ///
    /// Build it with [`SceneConfig::new`] (SPEC's defaults for a scene), change fields,
    /// then [`SceneConfig::validate`] (worlds and batches validate again on creation).
    /// Every field has a range (stated in its doc and in [`SceneConfig::RANGES`]) that
    /// keeps the world's arithmetic finite; lengths are bounded by 1e4 m, speeds by
    /// 1e3 m/s, times by 1e3 s (`time_limit` 1e7 s), weights and rewards by 1e6.
    ///
    /// The serde form lists every field (no field defaults to another scene's value by
    /// accident); for overrides on top of a scene's defaults use [`SceneConfig::set`].
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct SceneConfig with |scene| {
        /// Circle diameter or square side (metres); concentric's robot circle is `2 * size`.
        size: f64 = 8.0, [above, 0.0, 1e4];
        /// Number of humans (concentric: inner plus outer).
        humans: usize = scene.default_humans(), [count, 0, 10000];
        /// Concentric only: humans on the inner circle; `None` means `humans - humans / 2`.
        /// At most `humans`.
        inner_humans: Option<usize> = None, [count, 0, 10000];
        /// Circle rule: half-width of the uniform noise added to each axis of a human start (m).
        start_noise: f64 = 0.5, [closed, 0.0, 1e4];
        /// Extra clearance between any two starts and any two goals beyond the radii (m).
        separation_margin: f64 = 0.2, [closed, 0.0, 1e4];
        /// Rejection-sampling tries per agent before [`SimError::TooDense`].
        max_tries: usize = 1000, [count, 1, 1000000];
        /// Square only: minimum robot start-goal distance (m); `None` means `size / 4`.
        /// Below `size * sqrt(2)` (the square's diagonal).
        min_robot_travel: Option<f64> = None, [closed, 0.0, 1.5e4];

        /// Seconds per step.
        dt: f64 = 0.25, [closed, 1e-12, 10.0];
        /// Robot disc radius (m).
        robot_radius: f64 = 0.3, [above, 0.0, 1e4];
        /// Robot preferred (and maximum) speed (m/s); actions are clipped to this norm.
        robot_v_pref: f64 = 1.0, [closed, 0.0, 1e3];
        /// Whether humans see the robot as an ORCA neighbour.
        robot_visible: bool = false, [flag];
        /// Whether the executed robot velocity is ORCA's answer to the action (else the
        /// clipped action itself).
        orca_protection: bool = true, [flag];
        /// The robot's ORCA responsibility; `None` means 1.0 when invisible, 0.5 when visible.
        orca_responsibility: Option<f64> = None, [above, 0.0, 1.0];
        /// Clearance (m) the robot's ORCA protection keeps beyond contact. Humans never
        /// see it; 0 is the spec's protection. The humans' velocities change every step,
        /// so a guard planned on this step's velocities needs slack to stay clear.
        orca_safety_margin: f64 = 0.0, [closed, 0.0, 1e4];
        /// Whether that margin against a human grows with the human's speed (full at the
        /// robot's `v_pref`, none for one standing still). A full margin around standing
        /// humans walls off gaps the robot fits through and can keep it from its goal.
        orca_margin_scales_with_speed: bool = false, [flag];
        /// Seconds ahead within which the robot's protection rules out contact outright
        /// (`orca::AgentParams::imminent_horizon`); 0 is the spec's protection. Without
        /// it, a robot dodging a human seconds away may step into one it is about to touch.
        orca_imminent_horizon: f64 = 0.0, [zero_or, 1e-3, 1e3];

        /// Human disc radius (m).
        human_radius: f64 = 0.3, [above, 0.0, 1e4];
        /// Human preferred speed (m/s).
        human_v_pref: f64 = 1.0, [closed, 0.0, 1e3];
        /// ORCA neighbour distance (m), for humans and the robot's protection.
        neighbor_dist: f64 = 10.0, [closed, 0.0, 1e5];
        /// ORCA maximum neighbours considered.
        max_neighbors: usize = 10, [count, 0, 1000];
        /// ORCA time horizon for agents (s).
        time_horizon: f64 = 5.0, [closed, 1e-3, 1e3];
        /// ORCA time horizon for obstacles (s): how far ahead humans and the guard avoid walls.
        time_horizon_obst: f64 = 5.0, [closed, 1e-3, 1e3];
        /// Human maximum speed (m/s).
        human_max_speed: f64 = 1.0, [closed, 0.0, 1e3];
        /// Humans' ORCA responsibility (RVO2's 0.5).
        human_responsibility: f64 = 0.5, [above, 0.0, 1.0];

        /// Top of the range each human's preferred speed is drawn from, uniformly in
        /// `[human_v_pref, human_v_pref_max)` per episode; `None`: every human walks at
        /// `human_v_pref`. At least `human_v_pref` and at most `human_max_speed` (ORCA
        /// must let every human reach its own preferred speed).
        human_v_pref_max: Option<f64> = None, [closed, 0.0, 1e3];
        /// Top of the range each human's radius is drawn from, uniformly in
        /// `[human_radius, human_radius_max)` per episode; `None`: every human has
        /// `human_radius`. At least `human_radius`. Placement, ORCA, collisions and the
        /// laser all use each human's own radius.
        human_radius_max: Option<f64> = None, [above, 0.0, 1e4];
        /// Share of the humans that stand still: `round(standing_share * humans)` of them,
        /// picked by a seeded partial shuffle. A standing human's goal is its start and
        /// its preferred velocity zero, and it is placed clear of every start and goal;
        /// ORCA still moves it aside when pushed.
        standing_share: f64 = 0.0, [closed, 0.0, 1.0];
        /// Whether a walking human that reaches its goal (within its radius) takes a new
        /// one by its scene's goal rule, so that the crowd never clears.
        human_regoal: bool = false, [flag];
        /// Share of the humans that see the robot while it is invisible (`robot_visible`
        /// off): `round(share * humans)` of them, picked by a seeded partial shuffle, take
        /// it into account as an ORCA neighbour, the rest ignore it. The robot's guard
        /// still takes all the avoiding on itself (its invisible responsibility).
        robot_seen_share: f64 = 0.0, [closed, 0.0, 1.0];
        /// Smallest human count of an episode: each episode draws its count uniformly
        /// from `humans_min..=humans`, and the slots past it stay absent all episode
        /// (an absent human's position, velocity, goal and radius read NaN); `None`:
        /// every episode has `humans`. At most `humans`.
        humans_min: Option<usize> = None, [count, 0, 10000];
        /// Share of an episode's walking humans that enter from the scene's edge:
        /// `round(share * count)` of them, picked by a seeded partial shuffle among the
        /// humans that do not stand, are absent at the start, enter after a random wait,
        /// walk across and leave at their goal, to enter again after another wait, so
        /// that the crowd never clears. At most `1 - standing_share`.
        human_entry_share: f64 = 0.0, [closed, 0.0, 1.0];
        /// Longest wait (s) before an entering human (re-)enters: each wait is drawn
        /// uniformly from `[0, human_entry_window)`.
        human_entry_window: f64 = 10.0, [above, 0.0, 1e3];

        /// Laser maximum range (m); a beam that hits nothing reads this.
        laser_range: f64 = 6.0, [above, 0.0, 1e4];
        /// Episode length limit (s); `None` means `25 * size / 8`. At most 1e6 steps of `dt`.
        time_limit: Option<f64> = None, [above, 0.0, 1e7];

        /// Low-level reward on collision.
        collision_reward: f64 = -3.0, [closed, -1e6, 1e6];
        /// Surface distance below which a step counts as uncomfortable (m).
        discomfort_dist: f64 = 0.2, [closed, 0.0, 1e4];
        /// Low-level reward offset when uncomfortable: `offset + scale * d_min`.
        discomfort_offset: f64 = -0.6, [closed, -1e6, 1e6];
        /// Low-level reward slope when uncomfortable.
        discomfort_scale: f64 = 0.5, [closed, -1e6, 1e6];
        /// Low-level progress weight `w_g`.
        goal_weight: f64 = 2.5, [closed, -1e6, 1e6];

        /// Low-level steps per option `c`.
        option_steps: usize = 20, [count, 1, 1000000];
        /// CloseDist threshold (m).
        close_dist: f64 = 0.25, [closed, 0.0, 1e4];
        /// High-level weight of UnitGoal.
        unit_goal_weight: f64 = 0.8, [closed, -1e6, 1e6];
        /// High-level weight of ExtraPath (subtracted).
        extra_path_weight: f64 = 0.5, [closed, -1e6, 1e6];
        /// High-level weight of CloseDist.
        close_dist_weight: f64 = 0.4, [closed, -1e6, 1e6];
    }
}

// The public constant and the table state the same bound.
const _: () = assert!(SceneConfig::table_max("humans") == MAX_HUMANS as f64);
const _: () = assert!(SceneConfig::table_max("inner_humans") == MAX_HUMANS as f64);
const _: () = assert!(SceneConfig::table_max("humans_min") == MAX_HUMANS as f64);

const fn const_str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// How a field's range reads its bounds (lowercase: the table's words).
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    closed,
    above,
    zero_or,
    count,
    flag,
}

/// One field's accepted values.
#[derive(Debug, Clone, Copy)]
struct Range {
    kind: Kind,
    lo: f64,
    hi: f64,
    expected: &'static str,
}

impl Range {
    /// Whether `x` is accepted (never NaN).
    fn contains(&self, x: f64) -> bool {
        let (lo, hi) = (self.lo, self.hi);
        match self.kind {
            Kind::closed => lo <= x && x <= hi,
            Kind::above => lo < x && x <= hi,
            Kind::zero_or => x == 0.0 || (lo <= x && x <= hi),
            Kind::count => lo <= x && x <= hi && x.fract() == 0.0,
            Kind::flag => true,
        }
    }
}

/// The field types the table may use, with their conversion from [`ConfigValue`] and
/// their range check.
trait FieldValue: Sized {
    fn from_config(field: &'static str, value: ConfigValue, range: &Range) -> Result<Self, SimError>;
    fn check(&self, field: &'static str, range: &Range) -> Result<(), SimError>;
}

impl FieldValue for f64 {
    fn from_config(field: &'static str, value: ConfigValue, _: &Range) -> Result<Self, SimError> {
        number(field, value)
    }

    fn check(&self, field: &'static str, range: &Range) -> Result<(), SimError> {
        if range.contains(*self) {
            Ok(())
        } else {
            Err(invalid(field, Compact(*self), range.expected))
        }
    }
}

impl FieldValue for usize {
    fn from_config(field: &'static str, value: ConfigValue, range: &Range) -> Result<Self, SimError> {
        let x = number(field, value)?;
        if range.contains(x) {
            Ok(x as usize)
        } else {
            Err(invalid(field, Compact(x), range.expected))
        }
    }

    fn check(&self, field: &'static str, range: &Range) -> Result<(), SimError> {
        // Exact for every count in range: the bounds are far below 2^53.
        if range.contains(*self as f64) {
            Ok(())
        } else {
            Err(invalid(field, self, range.expected))
        }
    }
}

impl FieldValue for bool {
    fn from_config(field: &'static str, value: ConfigValue, range: &Range) -> Result<Self, SimError> {
        match value {
            ConfigValue::Bool(b) => Ok(b),
            ConfigValue::Number(x) => Err(invalid(field, Compact(x), range.expected)),
            ConfigValue::Auto => Err(invalid(field, "auto", range.expected)),
        }
    }

    fn check(&self, _: &'static str, _: &Range) -> Result<(), SimError> {
        Ok(())
    }
}

impl<T: FieldValue> FieldValue for Option<T> {
    fn from_config(field: &'static str, value: ConfigValue, range: &Range) -> Result<Self, SimError> {
        match value {
            ConfigValue::Auto => Ok(None),
            v => T::from_config(field, v, range).map(Some),
        }
    }

    fn check(&self, field: &'static str, range: &Range) -> Result<(), SimError> {
        self.as_ref().map_or(Ok(()), |x| x.check(field, range))
    }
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

    /// The world's obstacle rings: `obstacles`, or the scene's own.
    pub fn effective_obstacles(&self) -> Vec<crate::Ring> {
        self.obstacles.clone().unwrap_or_else(|| crate::scene_obstacles(self.scene, self.size))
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

    /// Checks every field against its range (see [`SceneConfig::RANGES`]), then the
    /// rules between fields: `inner_humans <= humans`, `humans_min <= humans`,
    /// `human_entry_share + standing_share <= 1`, `human_v_pref <=
    /// human_v_pref_max <= human_max_speed`, `human_radius <= human_radius_max`,
    /// `min_robot_travel < size * sqrt(2)`, and at most [`MAX_EPISODE_STEPS`] steps of
    /// `dt` in the time limit; then the obstacles ([`crate::Obstacles::new`]).
    ///
    /// # Errors
    /// The first offending field as [`SimError::InvalidField`], a bad polygon as
    /// [`SimError::InvalidObstacle`].
    pub fn validate(&self) -> Result<(), SimError> {
        self.check_ranges()?;
        self.check_rules()?;
        if let Some(rings) = &self.obstacles {
            let _ = crate::Obstacles::new(rings)?;
        }
        Ok(())
    }

    /// The rules between scalar fields (see [`SceneConfig::validate`]).
    fn check_rules(&self) -> Result<(), SimError> {
        if let Some(inner) = self.inner_humans {
            if inner > self.humans {
                return Err(invalid("inner_humans", inner, "<= humans"));
            }
        }
        if let Some(top) = self.human_v_pref_max {
            if top < self.human_v_pref {
                return Err(invalid("human_v_pref_max", Compact(top), ">= human_v_pref"));
            }
            if top > self.human_max_speed {
                let expected = "<= human_max_speed (ORCA caps every human at that speed)";
                return Err(invalid("human_v_pref_max", Compact(top), expected));
            }
        }
        if let Some(least) = self.humans_min {
            if least > self.humans {
                return Err(invalid("humans_min", least, "<= humans"));
            }
        }
        if self.human_entry_share + self.standing_share > 1.0 {
            let expected = "<= 1 - standing_share (an entering human walks)";
            return Err(invalid("human_entry_share", Compact(self.human_entry_share), expected));
        }
        if self.robot_visible && self.robot_seen_share > 0.0 {
            let expected = "0 with robot_visible (every human sees a visible robot)";
            return Err(invalid("robot_seen_share", Compact(self.robot_seen_share), expected));
        }
        if let Some(top) = self.human_radius_max {
            if top < self.human_radius {
                return Err(invalid("human_radius_max", Compact(top), ">= human_radius"));
            }
        }
        if let Some(t) = self.min_robot_travel {
            // Two points in a square are at most its diagonal apart.
            if t >= self.size * std::f64::consts::SQRT_2 {
                return Err(invalid("min_robot_travel", Compact(t), "< size * sqrt(2) (the square's diagonal)"));
            }
        }
        // Bounds the step counter (and the loop in `max_steps`): a limit of 1e10 s is a
        // typo, not an experiment.
        let steps = self.effective_time_limit() / self.dt;
        if steps.is_nan() || steps > MAX_EPISODE_STEPS {
            let limit = Compact(self.effective_time_limit());
            return Err(invalid("time_limit", limit, "at most 1e6 steps of dt (and finite)"));
        }
        Ok(())
    }
}

fn invalid(field: &'static str, value: impl fmt::Display, expected: &'static str) -> SimError {
    SimError::InvalidField { field, value: value.to_string(), expected }
}

/// `x` as an error prints it: in exponent form when plain digits would run long (1e300
/// has 301 of them).
struct Compact(f64);

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && a != 0.0 && !(1e-6..1e16).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

fn number(field: &'static str, value: ConfigValue) -> Result<f64, SimError> {
    match value {
        ConfigValue::Number(x) => Ok(x),
        ConfigValue::Bool(b) => Err(invalid(field, b, "a number")),
        ConfigValue::Auto => Err(invalid(field, "auto", "a number (this field has no automatic rule)")),
    }
}
