//! Starts and goals of the four scenes (SPEC section 2) and of the three obstacle
//! scenes (docs/worlds.md), drawn from the scenario's generator by bounded rejection
//! sampling, each scene's rule for a human's next goal once it arrives
//! (`human_regoal`), and the obstacle scenes' walls and pillars.

use crate::crowd::{
    draw_count, draw_entering, draw_entry_step, draw_radii, draw_seeing, draw_standing, draw_v_prefs, Presence,
};
use crate::obstacles::{Obstacles, Ring};
use crate::rng::SimRng;
use crate::{SceneConfig, SceneKind, SimError, Vec2};

/// Crossing: the corridors' half-width as a share of `size` (1.5 m at 8 m).
pub const CROSSING_HALF_WIDTH: f64 = 3.0 / 16.0;
/// Doorway: the door's half-width as a share of `size` (1 m at 8 m: a robot and a
/// human pass side by side, two humans hardly).
pub const DOOR_HALF_WIDTH: f64 = 1.0 / 8.0;
/// Doorway: the wall's half-thickness as a share of `size` (0.1 m at 8 m).
pub const WALL_HALF_THICKNESS: f64 = 1.0 / 80.0;
/// Pillars: each pillar's side as a share of `size` (0.6 m at 8 m).
pub const PILLAR_SIDE: f64 = 0.075;
/// Doorway: the smallest `|sin|` of the angle between a start's direction and the wall,
/// so that nobody starts walking along it (30 degrees).
const DOORWAY_MIN_SIN: f64 = 0.5;

/// The scene's own obstacles at `size`, as closed counter-clockwise rings: none in
/// SPEC's four scenes; crossing's four corner blocks reaching `size` out along both
/// axes, leaving corridors of half-width `CROSSING_HALF_WIDTH * size` between them;
/// doorway's wall along the x axis from `-size` to `size` with a door at the centre;
/// pillars' five squares at the centre and at `(±size/4, ±size/4)`.
pub fn scene_obstacles(scene: SceneKind, size: f64) -> Vec<Ring> {
    match scene {
        SceneKind::Squeeze | SceneKind::Circle | SceneKind::Square | SceneKind::Concentric => Vec::new(),
        SceneKind::Crossing => {
            let a = CROSSING_HALF_WIDTH * size;
            [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
                .iter()
                .map(|&(sx, sy): &(f64, f64)| {
                    let (x0, x1) = if sx > 0.0 { (a, size) } else { (-size, -a) };
                    let (y0, y1) = if sy > 0.0 { (a, size) } else { (-size, -a) };
                    rectangle(x0, y0, x1, y1)
                })
                .collect()
        }
        SceneKind::Doorway => {
            let (door, t) = (DOOR_HALF_WIDTH * size, WALL_HALF_THICKNESS * size);
            vec![rectangle(-size, -t, -door, t), rectangle(door, -t, size, t)]
        }
        SceneKind::Pillars => {
            let half = 0.5 * PILLAR_SIDE * size;
            let q = 0.25 * size;
            [(0.0, 0.0), (q, q), (-q, q), (-q, -q), (q, -q)]
                .iter()
                .map(|&(x, y)| rectangle(x - half, y - half, x + half, y + half))
                .collect()
        }
    }
}

/// The closed counter-clockwise ring of the rectangle `[x0, x1] x [y0, y1]`.
fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Ring {
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]
}

/// Where everybody starts and is going, and how each human walks.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Robot start.
    pub robot_start: Vec2,
    /// Robot goal.
    pub robot_goal: Vec2,
    /// Human starts, in world index order.
    pub human_starts: Vec<Vec2>,
    /// Human goals, same order (a standing human's is its start).
    pub human_goals: Vec<Vec2>,
    /// Human radii, same order.
    pub human_radii: Vec<f64>,
    /// Human preferred speeds, same order (0 for a standing human).
    pub human_v_prefs: Vec<f64>,
    /// Whether each human stands still, same order.
    pub human_standing: Vec<bool>,
    /// Whether each human sees the invisible robot (`robot_seen_share`), same order.
    pub human_sees_robot: Vec<bool>,
    /// Whether each human is in the world, same order: an absent or waiting human's
    /// start and goal are NaN (an absent one's radius too).
    pub human_presence: Vec<Presence>,
}

/// Draws the layout of `config`'s scene among `obstacles` (the config's, validated).
///
/// Draw order (part of the determinism contract): each human's radius in index order
/// (only with `human_radius_max`); the standing humans' shuffle (only with some
/// standing, see [`crate::standing_count`]); the robot; each human in index order
/// (concentric: inner humans, then outer); each human's preferred speed in index order
/// (only with `human_v_pref_max`); the shuffle of the humans who see the invisible robot
/// (only with some, see [`crate::seeing_count`]). At their defaults the crowd fields draw nothing,
/// so SPEC's layouts keep their bits. Circle rule for a human on a
/// circle of radius `rho`: a uniform unit vector `u` ([`SimRng::unit_vector`]), noise
/// `nx, ny = uniform(-start_noise, start_noise)`, `start = rho * u + (nx, ny)`,
/// `goal = -start`. Square rule: `start.x, start.y, goal.x, goal.y` each
/// `uniform(-size/2, size/2)`. A standing human's goal is its start (each try still
/// draws what a walker's would), so the checks below keep where it stands clear of
/// every start and every goal, the robot's included. A candidate is rejected while its
/// start is closer than `r_i + r_j + separation_margin` (each agent's own radius) to an
/// earlier start, or its goal to an earlier goal (the robot's square draw is also
/// rejected while start and goal are closer than `min_robot_travel`). After
/// `max_tries` rejections of one agent the layout fails, and so it does once the layout
/// has spent [`MAX_LAYOUT_CHECKS`] separation checks in all (each try checks every agent
/// placed before it), so that no config makes it hang.
///
/// Obstacles: a start or goal is also rejected while its disc, grown by
/// `separation_margin`, reaches an obstacle (the robot too, which without obstacles is
/// never rejected on a circle). Crossing: the robot starts at `(uniform(-a/2, a/2),
/// -size/2)` and ends at `(uniform(-a/2, a/2), size/2)` (`a` the corridor's
/// half-width); a human draws a side `s = ±1` (`next_f64() < 0.5` for `+1`), then starts
/// at `(s * uniform(a, size), uniform(-w, w))` and ends at `(-s * uniform(a, size),
/// uniform(-w, w))`, `w = max(a - r - separation_margin, 0)`. Doorway: circle's rules,
/// a try rejected while its unit vector's `|y| < 0.5` (starts within 30 degrees of the
/// wall). Pillars: square's rules.
///
/// Varied counts and entering humans (only with `humans_min` or `human_entry_share`):
/// first the episode's count `k` (uniform over `humans_min..=humans`, one draw); the
/// layout above is drawn for `k` humans (concentric's `inner_humans` capped at `k`), and
/// slots `k..humans` are absent. Then, after every draw above, the shuffle of the entering humans among
/// the walkers ([`crate::entering_count`]), and each entering human's first entry
/// step in index order (`floor(uniform(0, human_entry_window) / dt)`); their layout
/// start and goal are dropped, since they enter by [`edge_path`].
///
/// # Errors
/// [`SimError::TooDense`] when some agent cannot be placed.
pub fn generate(config: &SceneConfig, obstacles: &Obstacles, rng: &mut SimRng) -> Result<Layout, SimError> {
    let count = draw_count(config, rng);
    let mut layout = if count == config.humans {
        place(config, obstacles, rng)?
    } else {
        let mut fewer = config.clone();
        fewer.humans = count;
        fewer.inner_humans = config.inner_humans.map(|inner| inner.min(count));
        place(&fewer, obstacles, rng)?
    };
    if config.human_entry_share > 0.0 {
        let entering = draw_entering(config, &layout.human_standing, rng);
        for i in (0..count).filter(|&i| entering[i]) {
            layout.human_presence[i] = Presence::Waiting { enters_at: draw_entry_step(config, 0, rng) };
            layout.human_starts[i] = Vec2::repeat(f64::NAN);
            layout.human_goals[i] = Vec2::repeat(f64::NAN);
        }
    }
    let absent = config.humans - count;
    let nan = Vec2::repeat(f64::NAN);
    layout.human_starts.extend(std::iter::repeat_n(nan, absent));
    layout.human_goals.extend(std::iter::repeat_n(nan, absent));
    layout.human_radii.extend(std::iter::repeat_n(f64::NAN, absent));
    layout.human_v_prefs.extend(std::iter::repeat_n(0.0, absent));
    layout.human_standing.extend(std::iter::repeat_n(false, absent));
    layout.human_sees_robot.extend(std::iter::repeat_n(false, absent));
    layout.human_presence.extend(std::iter::repeat_n(Presence::Absent, absent));
    Ok(layout)
}

/// The layout of `config.humans` humans, every one of them resident (see [`generate`]).
fn place(config: &SceneConfig, obstacles: &Obstacles, rng: &mut SimRng) -> Result<Layout, SimError> {
    let radii = draw_radii(config, rng);
    let human_standing = draw_standing(config, rng);
    let mut placer = Placer {
        config,
        obstacles,
        checks: 0,
        starts: Vec::with_capacity(config.humans + 1),
        goals: Vec::with_capacity(config.humans + 1),
        radii: Vec::with_capacity(config.humans + 1),
    };
    let half = 0.5 * config.size;
    match config.scene {
        SceneKind::Squeeze | SceneKind::Circle | SceneKind::Doorway => {
            let min_sin = if config.scene == SceneKind::Doorway { DOORWAY_MIN_SIN } else { 0.0 };
            placer.robot_on_circle(rng, half, min_sin)?;
            for (&radius, &stands) in radii.iter().zip(&human_standing) {
                placer.human_on_circle(rng, half, radius, min_sin, stands)?;
            }
        }
        SceneKind::Square | SceneKind::Pillars => {
            placer.robot_in_square(rng, half)?;
            for (&radius, &stands) in radii.iter().zip(&human_standing) {
                placer.human_in_square(rng, half, radius, stands)?;
            }
        }
        SceneKind::Concentric => {
            // The robot crosses the outer circle (diameter 2 * size).
            placer.robot_on_circle(rng, config.size, 0.0)?;
            let inner = config.effective_inner_humans();
            for (i, (&radius, &stands)) in radii.iter().zip(&human_standing).enumerate() {
                placer.human_on_circle(rng, if i < inner { half } else { config.size }, radius, 0.0, stands)?;
            }
        }
        SceneKind::Crossing => {
            placer.robot_in_crossing(rng, half)?;
            for (&radius, &stands) in radii.iter().zip(&human_standing) {
                placer.human_in_crossing(rng, config.size, radius, stands)?;
            }
        }
    }
    let Placer { mut starts, mut goals, .. } = placer;
    let human_starts = starts.split_off(1);
    let human_goals = goals.split_off(1);
    let mut human_v_prefs = draw_v_prefs(config, rng);
    let human_sees_robot = draw_seeing(config, rng);
    for (v_pref, _) in human_v_prefs.iter_mut().zip(&human_standing).filter(|(_, &s)| s) {
        *v_pref = 0.0;
    }
    Ok(Layout {
        robot_start: starts[0],
        robot_goal: goals[0],
        human_starts,
        human_goals,
        human_radii: radii,
        human_v_prefs,
        human_presence: vec![Presence::Resident; human_standing.len()],
        human_standing,
        human_sees_robot,
    })
}

/// One try at an entering human's path across the scene, from its edge to the far
/// side (the caller checks that it is clear). Squeeze, circle and doorway: `start =
/// (size / 2) * unit_vector()`, `goal = -start` (doorway: a try with the unit vector's
/// `|y| < 0.5` comes back `None`); concentric: the same on the outer circle (`size`);
/// square and pillars: a side drawn by `floor(4 * next_f64())` (bottom, right, top,
/// left), the start uniform along it and the goal uniform along the opposite side;
/// crossing: a side `s = ±1` (`next_f64() < 0.5` for `+1`), start `(s * size,
/// uniform(-w, w))`, goal `(-s * size, uniform(-w, w))`, the corridor's mouths.
pub fn edge_path(config: &SceneConfig, radius: f64, rng: &mut SimRng) -> Option<(Vec2, Vec2)> {
    let half = 0.5 * config.size;
    let on_circle = |rho: f64, u: Vec2| Some((rho * u, -rho * u));
    match config.scene {
        SceneKind::Squeeze | SceneKind::Circle => on_circle(half, rng.unit_vector()),
        SceneKind::Concentric => on_circle(config.size, rng.unit_vector()),
        SceneKind::Doorway => {
            let u = rng.unit_vector();
            if u.y.abs() < DOORWAY_MIN_SIN {
                None
            } else {
                on_circle(half, u)
            }
        }
        SceneKind::Square | SceneKind::Pillars => {
            let side = ((4.0 * rng.next_f64()) as usize).min(3);
            let along = rng.uniform(-half, half);
            let across = rng.uniform(-half, half);
            // Side k's point at `t` along it, the sides counter-clockwise from the bottom.
            let point = |k: usize, t: f64| match k {
                0 => Vec2::new(t, -half),
                1 => Vec2::new(half, t),
                2 => Vec2::new(t, half),
                _ => Vec2::new(-half, t),
            };
            Some((point(side, along), point((side + 2) % 4, across)))
        }
        SceneKind::Crossing => {
            let (_, w) = crossing_bounds(config, radius);
            let side = if rng.next_f64() < 0.5 { 1.0 } else { -1.0 };
            let start = Vec2::new(side * config.size, rng.uniform(-w, w));
            Some((start, Vec2::new(-side * config.size, rng.uniform(-w, w))))
        }
    }
}

/// Human `index`'s next goal once it has reached its current one (`human_regoal`) at
/// `position` with its `radius`: its scene's goal rule without the layout's separation
/// checks, since goals only steer and ORCA keeps the walkers apart. Squeeze and circle:
/// a uniform point on the circle, `(size / 2) * unit_vector()` (2 draws per try, see
/// [`SimRng::unit_vector`]); concentric: the same on the human's own circle (inner:
/// diameter `size`, outer: `2 * size`); square and pillars: `x, y` each
/// `uniform(-size/2, size/2)` (2 draws); crossing: the layout's goal rule toward the
/// side away from `position.x`; doorway: circle's, on the wall's other side from
/// `position.y`, tries with `|y| < 0.5` redrawn. Among obstacles a goal whose disc
/// (grown by `separation_margin`) reaches one is redrawn, up to `max_tries` tries, the
/// last try kept.
pub fn next_goal(
    config: &SceneConfig,
    obstacles: &Obstacles,
    index: usize,
    position: Vec2,
    radius: f64,
    rng: &mut SimRng,
) -> Vec2 {
    let half = 0.5 * config.size;
    // Without obstacles the clearance is infinite: the first try is kept.
    let clear = |goal: Vec2| obstacles.clearance(goal) >= radius + config.separation_margin;
    let mut goal = Vec2::zeros();
    for _ in 0..config.max_tries {
        goal = match config.scene {
            SceneKind::Squeeze | SceneKind::Circle => half * rng.unit_vector(),
            SceneKind::Concentric => {
                let rho = if index < config.effective_inner_humans() { half } else { config.size };
                rho * rng.unit_vector()
            }
            SceneKind::Square | SceneKind::Pillars => Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half)),
            SceneKind::Crossing => {
                let (a, w) = crossing_bounds(config, radius);
                let side = if position.x > 0.0 { -1.0 } else { 1.0 };
                Vec2::new(side * rng.uniform(a, config.size), rng.uniform(-w, w))
            }
            SceneKind::Doorway => {
                let u = rng.unit_vector();
                if u.y.abs() < DOORWAY_MIN_SIN {
                    continue;
                }
                let side = if position.y > 0.0 { -1.0 } else { 1.0 };
                half * Vec2::new(u.x, side * u.y.abs())
            }
        };
        if clear(goal) {
            break;
        }
    }
    goal
}

/// Crossing's corridor half-width `a` and the half-width `w` of the band a disc of
/// `radius` starts and ends in (at least 0).
fn crossing_bounds(config: &SceneConfig, radius: f64) -> (f64, f64) {
    let a = CROSSING_HALF_WIDTH * config.size;
    (a, (a - radius - config.separation_margin).max(0.0))
}

/// Most start/goal separation checks one layout may spend (a few seconds): bounds the
/// work of `max_tries` tries per agent for up to `MAX_HUMANS` agents, which would
/// otherwise be `1e6 * 1e4 * 1e4`. SPEC's scenes spend under a thousand.
pub const MAX_LAYOUT_CHECKS: u64 = 1_000_000_000;

/// A human's layout goal: its start if it stands (so the separation checks keep where it
/// stands clear of every start and every goal), else the drawn `goal`.
fn standing_or(stands: bool, start: Vec2, goal: Vec2) -> Vec2 {
    if stands {
        start
    } else {
        goal
    }
}

struct Placer<'a> {
    config: &'a SceneConfig,
    obstacles: &'a Obstacles,
    /// Separation checks spent so far (see [`MAX_LAYOUT_CHECKS`]).
    checks: u64,
    starts: Vec<Vec2>,
    goals: Vec<Vec2>,
    radii: Vec<f64>,
}

impl Placer<'_> {
    /// Whether the work budget is spent: the layout gives up as too dense.
    fn exhausted(&self) -> bool {
        self.checks > MAX_LAYOUT_CHECKS
    }

    /// Whether a disc of `radius` at both `start` and `goal`, grown by the margin, keeps
    /// clear of every obstacle (always true without any: the clearance is infinite).
    fn clear_of_obstacles(&self, start: Vec2, goal: Vec2, radius: f64) -> bool {
        let reach = radius + self.config.separation_margin;
        self.obstacles.clearance(start) >= reach && self.obstacles.clearance(goal) >= reach
    }

    fn fits(&mut self, start: Vec2, goal: Vec2, radius: f64) -> bool {
        self.checks += self.starts.len() as u64;
        if !self.clear_of_obstacles(start, goal, radius) {
            return false;
        }
        let margin = self.config.separation_margin;
        self.starts.iter().zip(&self.goals).zip(&self.radii).all(|((s, g), r)| {
            let min = radius + r + margin;
            let min_sq = min * min;
            (start - s).norm_squared() >= min_sq && (goal - g).norm_squared() >= min_sq
        })
    }

    fn accept(&mut self, start: Vec2, goal: Vec2, radius: f64) {
        self.starts.push(start);
        self.goals.push(goal);
        self.radii.push(radius);
    }

    fn too_dense(&self, tries: usize) -> SimError {
        SimError::TooDense { field: "humans", placed: self.starts.len(), requested: self.config.humans + 1, tries }
    }

    fn no_clear_robot(&self) -> SimError {
        let (requested, tries) = (self.config.humans + 1, self.config.max_tries);
        SimError::TooDense { field: "obstacles", placed: 0, requested, tries }
    }

    /// Exactly on the circle, goal at the antipode. The robot is first, so only
    /// obstacles and `min_sin` (the smallest `|y|` of its unit vector) can reject it.
    fn robot_on_circle(&mut self, rng: &mut SimRng, rho: f64, min_sin: f64) -> Result<(), SimError> {
        let radius = self.config.robot_radius;
        for _ in 0..self.config.max_tries {
            let u = rng.unit_vector();
            let start = rho * u;
            if u.y.abs() >= min_sin && self.clear_of_obstacles(start, -start, radius) {
                self.accept(start, -start, radius);
                return Ok(());
            }
        }
        Err(self.no_clear_robot())
    }

    fn robot_in_crossing(&mut self, rng: &mut SimRng, half: f64) -> Result<(), SimError> {
        let a = CROSSING_HALF_WIDTH * self.config.size;
        let radius = self.config.robot_radius;
        for _ in 0..self.config.max_tries {
            let start = Vec2::new(rng.uniform(-0.5 * a, 0.5 * a), -half);
            let goal = Vec2::new(rng.uniform(-0.5 * a, 0.5 * a), half);
            if self.clear_of_obstacles(start, goal, radius) {
                self.accept(start, goal, radius);
                return Ok(());
            }
        }
        Err(self.no_clear_robot())
    }

    /// Starts and goals `a..reach` out along the crossing corridor, on opposite sides.
    fn human_in_crossing(&mut self, rng: &mut SimRng, reach: f64, radius: f64, stands: bool) -> Result<(), SimError> {
        let (a, w) = crossing_bounds(self.config, radius);
        for tries in 0..self.config.max_tries {
            if self.exhausted() {
                return Err(self.too_dense(tries));
            }
            let side = if rng.next_f64() < 0.5 { 1.0 } else { -1.0 };
            let start = Vec2::new(side * rng.uniform(a, reach), rng.uniform(-w, w));
            let goal = standing_or(stands, start, Vec2::new(-side * rng.uniform(a, reach), rng.uniform(-w, w)));
            if self.fits(start, goal, radius) {
                self.accept(start, goal, radius);
                return Ok(());
            }
        }
        Err(self.too_dense(self.config.max_tries))
    }

    fn robot_in_square(&mut self, rng: &mut SimRng, half: f64) -> Result<(), SimError> {
        let min_travel = self.config.effective_min_robot_travel();
        let radius = self.config.robot_radius;
        for _ in 0..self.config.max_tries {
            let start = Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half));
            let goal = Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half));
            if (goal - start).norm() >= min_travel && self.clear_of_obstacles(start, goal, radius) {
                self.accept(start, goal, self.config.robot_radius);
                return Ok(());
            }
        }
        Err(SimError::TooDense { field: "min_robot_travel", placed: 0, requested: 1, tries: self.config.max_tries })
    }

    fn human_on_circle(
        &mut self,
        rng: &mut SimRng,
        rho: f64,
        radius: f64,
        min_sin: f64,
        stands: bool,
    ) -> Result<(), SimError> {
        let noise = self.config.start_noise;
        for tries in 0..self.config.max_tries {
            if self.exhausted() {
                return Err(self.too_dense(tries));
            }
            let u = rng.unit_vector();
            let nx = rng.uniform(-noise, noise);
            let ny = rng.uniform(-noise, noise);
            let start = rho * u + Vec2::new(nx, ny);
            let goal = standing_or(stands, start, -start);
            if u.y.abs() >= min_sin && self.fits(start, goal, radius) {
                self.accept(start, goal, radius);
                return Ok(());
            }
        }
        Err(self.too_dense(self.config.max_tries))
    }

    fn human_in_square(&mut self, rng: &mut SimRng, half: f64, radius: f64, stands: bool) -> Result<(), SimError> {
        for tries in 0..self.config.max_tries {
            if self.exhausted() {
                return Err(self.too_dense(tries));
            }
            let start = Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half));
            let goal = standing_or(stands, start, Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half)));
            if self.fits(start, goal, radius) {
                self.accept(start, goal, radius);
                return Ok(());
            }
        }
        Err(self.too_dense(self.config.max_tries))
    }
}
