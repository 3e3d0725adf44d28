//! How each human of an episode differs from the others: its radius, its preferred
//! speed, whether it stands still and whether it sees the invisible robot, drawn from the scenario's generator. At their
//! defaults the fields draw nothing, so SPEC's crowd of equal walkers keeps its bits.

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
