//! Starts and goals of the four scenes (SPEC section 2), drawn from the scenario's
//! generator by bounded rejection sampling, and each scene's rule for a human's next
//! goal once it arrives (`human_regoal`).

use crate::crowd::{draw_radii, draw_standing, draw_v_prefs};
use crate::rng::SimRng;
use crate::{SceneConfig, SceneKind, SimError, Vec2};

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
}

/// Draws the layout of `config`'s scene.
///
/// Draw order (part of the determinism contract): each human's radius in index order
/// (only with `human_radius_max`); the robot; each human in index order (concentric:
/// inner humans, then outer); each human's preferred speed in index order (only with
/// `human_v_pref_max`); the standing humans' shuffle (only with some standing, see
/// [`crate::standing_count`]). At their defaults the crowd fields draw nothing,
/// so SPEC's layouts keep their bits. Circle rule for a human on a
/// circle of radius `rho`: a uniform unit vector `u` ([`SimRng::unit_vector`]), noise
/// `nx, ny = uniform(-start_noise, start_noise)`, `start = rho * u + (nx, ny)`,
/// `goal = -start`. Square rule: `start.x, start.y, goal.x, goal.y` each
/// `uniform(-size/2, size/2)`. A candidate is rejected while its start is closer than
/// `r_i + r_j + separation_margin` (each agent's own radius) to an earlier start, or its goal to an earlier goal
/// (the robot's square draw is also rejected while start and goal are closer than
/// `min_robot_travel`). After `max_tries` rejections of one agent the layout fails, and
/// so it does once the layout has spent [`MAX_LAYOUT_CHECKS`] separation checks in all
/// (each try checks every agent placed before it), so that no config makes it hang.
///
/// # Errors
/// [`SimError::TooDense`] when some agent cannot be placed.
pub fn generate(config: &SceneConfig, rng: &mut SimRng) -> Result<Layout, SimError> {
    let radii = draw_radii(config, rng);
    let mut placer = Placer {
        config,
        checks: 0,
        starts: Vec::with_capacity(config.humans + 1),
        goals: Vec::with_capacity(config.humans + 1),
        radii: Vec::with_capacity(config.humans + 1),
    };
    let half = 0.5 * config.size;
    match config.scene {
        SceneKind::Squeeze | SceneKind::Circle => {
            placer.robot_on_circle(rng, half);
            for &radius in &radii {
                placer.human_on_circle(rng, half, radius)?;
            }
        }
        SceneKind::Square => {
            placer.robot_in_square(rng, half)?;
            for &radius in &radii {
                placer.human_in_square(rng, half, radius)?;
            }
        }
        SceneKind::Concentric => {
            // The robot crosses the outer circle (diameter 2 * size).
            placer.robot_on_circle(rng, config.size);
            let inner = config.effective_inner_humans();
            for (i, &radius) in radii.iter().enumerate() {
                placer.human_on_circle(rng, if i < inner { half } else { config.size }, radius)?;
            }
        }
    }
    let Placer { mut starts, mut goals, .. } = placer;
    let human_starts = starts.split_off(1);
    let mut human_goals = goals.split_off(1);
    let mut human_v_prefs = draw_v_prefs(config, rng);
    let human_standing = draw_standing(config, rng);
    for (i, _) in human_standing.iter().enumerate().filter(|(_, &s)| s) {
        human_goals[i] = human_starts[i];
        human_v_prefs[i] = 0.0;
    }
    Ok(Layout {
        robot_start: starts[0],
        robot_goal: goals[0],
        human_starts,
        human_goals,
        human_radii: radii,
        human_v_prefs,
        human_standing,
    })
}

/// Human `index`'s next goal once it has reached its current one (`human_regoal`): its
/// scene's goal rule without the layout's separation checks, since goals only steer
/// and ORCA keeps the walkers apart. Squeeze and circle: a uniform point on the circle,
/// `(size / 2) * unit_vector()` (2 draws per try, see [`SimRng::unit_vector`]);
/// concentric: the same on the human's own circle (inner: diameter `size`, outer:
/// `2 * size`); square: `x, y` each `uniform(-size/2, size/2)` (2 draws).
pub fn next_goal(config: &SceneConfig, index: usize, rng: &mut SimRng) -> Vec2 {
    let half = 0.5 * config.size;
    match config.scene {
        SceneKind::Squeeze | SceneKind::Circle => half * rng.unit_vector(),
        SceneKind::Concentric => {
            let rho = if index < config.effective_inner_humans() { half } else { config.size };
            rho * rng.unit_vector()
        }
        SceneKind::Square => Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half)),
    }
}

/// Most start/goal separation checks one layout may spend (a few seconds): bounds the
/// work of `max_tries` tries per agent for up to `MAX_HUMANS` agents, which would
/// otherwise be `1e6 * 1e4 * 1e4`. SPEC's scenes spend under a thousand.
pub const MAX_LAYOUT_CHECKS: u64 = 1_000_000_000;

struct Placer<'a> {
    config: &'a SceneConfig,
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

    fn fits(&mut self, start: Vec2, goal: Vec2, radius: f64) -> bool {
        self.checks += self.starts.len() as u64;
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

    /// The robot is first, so nothing can reject it: exactly on the circle, goal at the antipode.
    fn robot_on_circle(&mut self, rng: &mut SimRng, rho: f64) {
        let start = rho * rng.unit_vector();
        self.accept(start, -start, self.config.robot_radius);
    }

    fn robot_in_square(&mut self, rng: &mut SimRng, half: f64) -> Result<(), SimError> {
        let min_travel = self.config.effective_min_robot_travel();
        for _ in 0..self.config.max_tries {
            let start = Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half));
            let goal = Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half));
            if (goal - start).norm() >= min_travel {
                self.accept(start, goal, self.config.robot_radius);
                return Ok(());
            }
        }
        Err(SimError::TooDense { field: "min_robot_travel", placed: 0, requested: 1, tries: self.config.max_tries })
    }

    fn human_on_circle(&mut self, rng: &mut SimRng, rho: f64, radius: f64) -> Result<(), SimError> {
        let noise = self.config.start_noise;
        for tries in 0..self.config.max_tries {
            if self.exhausted() {
                return Err(self.too_dense(tries));
            }
            let u = rng.unit_vector();
            let nx = rng.uniform(-noise, noise);
            let ny = rng.uniform(-noise, noise);
            let start = rho * u + Vec2::new(nx, ny);
            let goal = -start;
            if self.fits(start, goal, radius) {
                self.accept(start, goal, radius);
                return Ok(());
            }
        }
        Err(self.too_dense(self.config.max_tries))
    }

    fn human_in_square(&mut self, rng: &mut SimRng, half: f64, radius: f64) -> Result<(), SimError> {
        for tries in 0..self.config.max_tries {
            if self.exhausted() {
                return Err(self.too_dense(tries));
            }
            let start = Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half));
            let goal = Vec2::new(rng.uniform(-half, half), rng.uniform(-half, half));
            if self.fits(start, goal, radius) {
                self.accept(start, goal, radius);
                return Ok(());
            }
        }
        Err(self.too_dense(self.config.max_tries))
    }
}
