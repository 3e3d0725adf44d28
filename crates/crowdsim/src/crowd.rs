//! How each human of an episode differs from the others: its radius, its preferred
//! speed, whether it stands still, whether it sees the invisible robot, and whether it
//! is there at all, drawn from the scenario's generator. At their defaults the fields
//! draw nothing, so SPEC's crowd of equal walkers keeps its bits.

use crate::rng::SimRng;
use crate::SceneConfig;

/// Each human's radius, in index order: `uniform(human_radius, human_radius_max)` per
/// human when `human_radius_max` is set (one draw each), else `human_radius` (no draw).
pub(crate) fn draw_radii(config: &SceneConfig, rng: &mut SimRng) -> Vec<f64> {
    draw_in_range(config.humans, config.human_radius, config.human_radius_max, rng)
}

/// Each human's preferred speed, in index order: `uniform(human_v_pref, human_v_pref_max)`
/// per human when `human_v_pref_max` is set (one draw each), else `human_v_pref` (no draw).
pub(crate) fn draw_v_prefs(config: &SceneConfig, rng: &mut SimRng) -> Vec<f64> {
    draw_in_range(config.humans, config.human_v_pref, config.human_v_pref_max, rng)
}

fn draw_in_range(n: usize, lo: f64, hi: Option<f64>, rng: &mut SimRng) -> Vec<f64> {
    match hi {
        Some(hi) => (0..n).map(|_| rng.uniform(lo, hi)).collect(),
        None => vec![lo; n],
    }
}

/// How many humans stand: `round(standing_share * humans)`, halves away from zero.
pub fn standing_count(config: &SceneConfig) -> usize {
    share_count(config.standing_share, config.humans)
}

/// How many humans see the invisible robot: `round(robot_seen_share * humans)`.
pub fn seeing_count(config: &SceneConfig) -> usize {
    share_count(config.robot_seen_share, config.humans)
}

fn share_count(share: f64, humans: usize) -> usize {
    ((share * humans as f64).round() as usize).min(humans)
}

/// Which humans stand, by index: [`pick`] of [`standing_count`].
pub(crate) fn draw_standing(config: &SceneConfig, rng: &mut SimRng) -> Vec<bool> {
    pick(config.humans, standing_count(config), rng)
}

/// Which humans see the invisible robot, by index: [`pick`] of [`seeing_count`].
pub(crate) fn draw_seeing(config: &SceneConfig, rng: &mut SimRng) -> Vec<bool> {
    pick(config.humans, seeing_count(config), rng)
}

/// `count` of `0..n` flagged: the first `count` of a partial Fisher-Yates shuffle.
/// Step `i` swaps slot `i` with slot `i + min(floor(next_f64() * (n - i)), n - i - 1)`,
/// one draw per flagged human; none when `count` is 0, so a share of 0 draws nothing.
fn pick(n: usize, count: usize, rng: &mut SimRng) -> Vec<bool> {
    let mut flagged = vec![false; n];
    if count == 0 {
        return flagged;
    }
    let mut order: Vec<usize> = (0..n).collect();
    for i in 0..count {
        let left = n - i;
        let j = i + ((rng.next_f64() * left as f64) as usize).min(left - 1);
        order.swap(i, j);
        flagged[order[i]] = true;
    }
    flagged
}

/// Whether a human slot is in the world, and how it comes and goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presence {
    /// In the world all episode (it may stand, walk or take new goals).
    Resident,
    /// Entered from the edge, walking across; it leaves at its goal.
    Passing,
    /// Waiting to enter from the edge: it tries from the step with this index on.
    Waiting {
        /// The first step count at which it tries to enter.
        enters_at: u32,
    },
    /// Not in this episode (past the episode's drawn human count).
    Absent,
}

impl Presence {
    /// Whether the human is in the world now: seen, steered and collided with.
    pub fn is_present(self) -> bool {
        matches!(self, Presence::Resident | Presence::Passing)
    }
}

/// The episode's human count: `uniform` over `humans_min..=humans` (one draw) when
/// `humans_min` is set below `humans`, else `humans` (no draw).
pub(crate) fn draw_count(config: &SceneConfig, rng: &mut SimRng) -> usize {
    match config.humans_min {
        Some(least) if least < config.humans => {
            let choices = config.humans - least + 1;
            least + ((rng.next_f64() * choices as f64) as usize).min(choices - 1)
        }
        _ => config.humans,
    }
}

/// How many of `count` humans enter from the edge: `round(human_entry_share * count)`,
/// at most the `walkers` among them.
pub fn entering_count(config: &SceneConfig, count: usize, walkers: usize) -> usize {
    share_count(config.human_entry_share, count).min(walkers)
}

/// Which of the humans enter from the edge, by index: [`pick`] among the walkers (the
/// humans not `standing`, in index order) of [`entering_count`].
pub(crate) fn draw_entering(config: &SceneConfig, standing: &[bool], rng: &mut SimRng) -> Vec<bool> {
    let walkers: Vec<usize> = (0..standing.len()).filter(|&i| !standing[i]).collect();
    let picked = pick(walkers.len(), entering_count(config, standing.len(), walkers.len()), rng);
    let mut entering = vec![false; standing.len()];
    for (&i, _) in walkers.iter().zip(&picked).filter(|(_, &p)| p) {
        entering[i] = true;
    }
    entering
}

/// The step count from which a human waiting from step `now` tries to enter:
/// `now + floor(uniform(0, human_entry_window) / dt)` (one draw).
pub(crate) fn draw_entry_step(config: &SceneConfig, now: u32, rng: &mut SimRng) -> u32 {
    let wait = rng.uniform(0.0, config.human_entry_window) / config.dt;
    now.saturating_add(wait.floor().min(f64::from(u32::MAX)) as u32)
}
