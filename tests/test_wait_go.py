"""The wait-go floor: stand still for its wait, then straight for the goal under the guard."""

import numpy as np
import pytest

from hrlnav import BatchSim
from hrlnav.baselines.wait_go import WAITS, WaitGoPolicy, read_waits
from hrlnav.policies import shipped_policy
from hrlnav.sim import Guard


def test_it_stands_still_for_its_wait_then_walks_at_full_speed():
    sim = BatchSim("squeeze", 2, humans=0)
    obs = sim.reset()
    policy = WaitGoPolicy(2.0)
    start = sim.state()["robot_pos"].copy()
    for _ in range(8):  # 2 s of 0.25 s steps
        obs, *_ = sim.step(policy.act(sim, obs), local=True)
    assert np.array_equal(sim.state()["robot_pos"], start), "no step before the wait is over"
    obs, *_ = sim.step(policy.act(sim, obs), local=True)
    moved = np.linalg.norm(sim.state()["robot_pos"] - start, axis=1)
    assert np.allclose(moved, 0.25), "then v_pref toward the goal"


def test_a_wait_of_zero_is_the_orca_baseline():
    from hrlnav.baselines.orca import OrcaPolicy
    from hrlnav.evaluation.evaluate import evaluate

    rule = evaluate(WaitGoPolicy(0.0), "circle", episodes=12)
    orca = evaluate(OrcaPolicy(), "circle", episodes=12)
    assert rule.episodes == orca.episodes


@pytest.mark.parametrize("wait", [-1.0, float("nan"), float("inf"), "2"])
def test_a_bad_wait_is_refused_by_name(wait):
    with pytest.raises(ValueError, match="wait must be"):
        WaitGoPolicy(wait)


def test_the_shipped_waits_are_one_per_scene_from_the_tried_set():
    for scene in ("squeeze", "circle", "square", "concentric"):
        policy = shipped_policy("wait-go", scene)
        assert isinstance(policy, WaitGoPolicy) and policy.wait in WAITS
        assert policy.guard == Guard(), "under the learned policies' guard"


def test_a_wait_file_without_its_table_is_a_named_error():
    with pytest.raises(ValueError, match="odd.toml holds no \\[wait\\] table"):
        read_waits("circle = 1.0\n", "odd.toml")
    with pytest.raises(ValueError, match="wait must be"):
        read_waits("[wait]\ncircle = -3.0\n", "odd.toml")
