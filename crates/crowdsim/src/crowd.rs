//! How each human of an episode differs from the others: its radius, its preferred
//! speed and whether it stands still, drawn from the scenario's generator. At their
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
    ((config.standing_share * config.humans as f64).round() as usize).min(config.humans)
}

/// Which humans stand, by index: the first [`standing_count`] of a partial
/// Fisher-Yates shuffle of `0..humans`. Step `i` swaps slot `i` with slot
/// `i + min(floor(next_f64() * (humans - i)), humans - i - 1)`, one draw per standing
/// human; none when nobody stands, so the default crowd draws nothing here.
pub(crate) fn draw_standing(config: &SceneConfig, rng: &mut SimRng) -> Vec<bool> {
    let n = config.humans;
    let mut standing = vec![false; n];
    let count = standing_count(config);
    if count == 0 {
        return standing;
    }
    let mut order: Vec<usize> = (0..n).collect();
    for i in 0..count {
        let left = n - i;
        let j = i + ((rng.next_f64() * left as f64) as usize).min(left - 1);
        order.swap(i, j);
        standing[order[i]] = true;
    }
    standing
}
