"""hrlnav's ORCA against RVO2 itself (the pyrvo wheel) from identical states.

RVO2 rounds every operation to float32 and we compute in float64, so agreement is
close, not bit-exact: one-step velocities must agree to 1e-4 m/s on at least 99.9 % of
agent-steps, and every larger difference must be explained, by one of:

- a near-tie (``is_near_tie``): our own answer jumps under float32-sized nudges of the
  input, so rounding can fall on either side of a branch;
- float32 rounding inside the linear programs (``explained_by_float32_programs``):
  re-solving RVO2's own ORCA lines in float32 gives RVO2's answer, in float64 ours.
"""

import numpy as np
import pytest

import rvo2_oracle as oracle

pytestmark = pytest.mark.skipif(oracle.pyrvo is None, reason="pyrvo==0.4.3 (the RVO2 oracle) is not installed")

TOLERANCE = 1e-4


def one_step_comparison(with_obstacles: bool, scenes: int, seed: int, allow_overlap: bool = False):
    rng = np.random.default_rng(seed)
    diffs, unexplained, ties, rounding = [], [], 0, 0
    for _ in range(scenes):
        scene = oracle.random_scene(rng, with_obstacles=with_obstacles, allow_overlap=allow_overlap)
        sim = oracle.rvo2_simulator(scene)
        oracle.rvo2_step(sim, scene.prefs)
        _, theirs = oracle.rvo2_state(sim)
        ours = oracle.ours_one_step(scene)
        d = np.linalg.norm(ours - theirs, axis=1)
        diffs.append(d)
        for agent in np.flatnonzero(d > TOLERANCE):
            if oracle.explained_by_float32_programs(sim, scene, int(agent), ours[agent], theirs[agent]):
                rounding += 1
            elif oracle.is_near_tie(scene, int(agent)):
                ties += 1
            else:
                unexplained.append((scene, int(agent), float(d[agent])))
    diffs = np.concatenate(diffs)
    return diffs, ties, rounding, unexplained


@pytest.mark.parametrize("with_obstacles", [False, True], ids=["agents", "agents+obstacles"])
def test_one_step_velocities_agree_with_rvo2(with_obstacles):
    diffs, ties, rounding, unexplained = one_step_comparison(with_obstacles, scenes=300, seed=7 + with_obstacles)
    within = np.mean(diffs <= TOLERANCE)
    print(
        f"\n[{'obstacles' if with_obstacles else 'agents'}] agent-steps={diffs.size} "
        f"max|dv|={diffs.max():.3g} median|dv|={np.median(diffs):.3g} "
        f"within 1e-4: {within:.5f}; beyond: float32 programs {rounding}, near-ties {ties}, "
        f"unexplained {len(unexplained)}"
    )
    assert within >= 0.999, f"only {within:.4%} of agent-steps agree to {TOLERANCE}"
    assert not unexplained, f"unexplained differences: {[(a, d) for _, a, d in unexplained[:5]]}"


def test_overlapping_agents_differ_only_by_float32_rounding():
    # Overlap resolution within one step is where RVO2's float32 programs lose the most;
    # no rate is promised here, only that every difference is explained.
    diffs, ties, rounding, unexplained = one_step_comparison(True, scenes=200, seed=21, allow_overlap=True)
    print(
        f"\n[overlapping] agent-steps={diffs.size} max|dv|={diffs.max():.3g} "
        f"within 1e-4: {np.mean(diffs <= TOLERANCE):.5f}; beyond: float32 programs {rounding}, "
        f"near-ties {ties}, unexplained {len(unexplained)}"
    )
    assert rounding + ties > 0, "this scene family is meant to exercise the differences"
    assert not unexplained, f"unexplained differences: {[(a, d) for _, a, d in unexplained[:5]]}"


def test_short_trajectories_stay_together_until_float32_chaos():
    rng = np.random.default_rng(11)
    steps, scenes = 12, 60
    worst = np.zeros(steps)
    together = 0  # scenes whose every position stays within 1e-3 m for all the steps
    for s in range(scenes):
        scene = oracle.random_scene(rng, with_obstacles=s % 2 == 1)
        theirs_sim = oracle.rvo2_simulator(scene)
        ours_sim = oracle.ours_simulator(scene)
        gap = np.zeros(steps)
        for k in range(steps):
            oracle.rvo2_step(theirs_sim, scene.prefs)
            ours_sim.set_pref_velocities(scene.prefs)
            ours_sim.step()
            theirs, _ = oracle.rvo2_state(theirs_sim)
            gap[k] = np.abs(ours_sim.positions() - theirs).max()
        worst = np.maximum(worst, gap)
        together += bool(gap.max() < 1e-3)
    print("\nworst position gap per step:", " ".join(f"{w:.1e}" for w in worst))
    print(f"scenes within 1e-3 m for all {steps} steps: {together}/{scenes}")
    # Chaos amplifies float32 rounding over time; the first steps must agree tightly.
    assert worst[:4].max() < 1e-3, worst
    assert together >= 0.9 * scenes
