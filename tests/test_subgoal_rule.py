"""``SubgoalRule``: how a hierarchy turns its high actor's offsets into options, the same
in training and at evaluation. Near the goal (``goal_snap_distance``), or, at evaluation,
once the robot is on its way (``opening_distance``) or the episode has run a while
(``opening_time``), the option aims at the goal itself at full pace; elsewhere the
offsets stand, paced or not. At evaluation the robot may also stand for the first
seconds of each episode (``opening_wait``)."""

import numpy as np
import pytest

from hrlnav.hrl.config import TrainConfig
from hrlnav.policies import SubgoalRule


def test_an_option_that_begins_near_the_goal_aims_at_it_at_full_pace():
    offsets = np.array([[1.0, 0.5], [-2.0, 3.0], [0.5, 0.5]], np.float32)  # goal frame: the goal is on +y
    goal_distance = np.array([1.5, 6.0, 2.0], np.float32)
    snapped, pace = SubgoalRule(paced=True, goal_snap_distance=2.0).options(offsets, goal_distance, 5.0)
    np.testing.assert_array_equal(snapped[0], [0.0, 1.5])
    np.testing.assert_array_equal(snapped[2], [0.0, 2.0])  # the threshold itself snaps
    np.testing.assert_array_equal(snapped[1], offsets[1])  # far from the goal the high level decides
    assert pace[0] == pace[2] == 1.0 and pace[1] < 1.0
    np.testing.assert_array_equal(offsets[0], [1.0, 0.5])  # the caller's array is left alone


def test_without_pace_every_option_runs_at_full_speed_and_zero_never_snaps():
    offsets = np.array([[0.0, 0.5], [1.0, 1.0]], np.float32)
    goal_distance = np.array([0.5, 9.0], np.float32)
    snapped, pace = SubgoalRule(paced=False, goal_snap_distance=0.0).options(offsets, goal_distance, 5.0)
    np.testing.assert_array_equal(snapped, offsets)
    np.testing.assert_array_equal(pace, [1.0, 1.0])


def test_a_snapped_subgoal_stays_inside_the_disc():
    snapped, _ = SubgoalRule(paced=True, goal_snap_distance=8.0).options(
        np.zeros((1, 2), np.float32), np.array([7.0], np.float32), 5.0
    )
    np.testing.assert_array_equal(snapped[0], [0.0, 5.0])


def test_an_opening_distance_snaps_once_the_robot_is_that_much_nearer_than_it_started():
    offsets = np.array([[1.0, 0.5], [1.0, 0.5], [1.0, 0.5]], np.float32)
    goal_distance = np.array([15.6, 15.4, 12.0], np.float32)
    start = np.array([16.0, 16.0, 16.0], np.float32)
    rule = SubgoalRule(paced=True, goal_snap_distance=7.5, opening_distance=0.5)
    snapped, pace = rule.options(offsets, goal_distance, 5.0, start)
    np.testing.assert_array_equal(snapped[0], offsets[0])  # 0.4 m on its way: still the opening
    np.testing.assert_array_equal(snapped[1:], [[0.0, 5.0], [0.0, 5.0]])
    assert pace[0] < 1.0 and pace[1] == pace[2] == 1.0
    with pytest.raises(ValueError, match="start_distance"):
        rule.options(offsets, goal_distance, 5.0)


def test_an_opening_time_snaps_every_option_that_begins_that_late_in_its_episode():
    offsets = np.array([[1.0, 0.5], [1.0, 0.5], [1.0, 0.5]], np.float32)
    goal_distance = np.array([7.8, 7.8, 7.8], np.float32)
    time = np.array([0.0, 2.75, 3.0], np.float32)
    rule = SubgoalRule(paced=True, goal_snap_distance=7.5, opening_time=3.0)
    snapped, pace = rule.options(offsets, goal_distance, 5.0, time=time)
    np.testing.assert_array_equal(snapped[:2], offsets[:2])  # the episode's first option, and one begun early
    np.testing.assert_array_equal(snapped[2], [0.0, 5.0])  # the threshold itself snaps
    assert pace[0] == pace[1] < 1.0 and pace[2] == 1.0
    with pytest.raises(ValueError, match="opening_time needs each episode's time"):
        rule.options(offsets, goal_distance, 5.0)


def test_with_an_opening_time_only_the_high_levels_early_options_are_its_own():
    """In play, a hierarchy under a 0.1 s opening time keeps the sub-goal of each
    episode's first option and aims every later one at the goal."""
    import dataclasses

    from hrlnav.policies import shipped_policy
    from hrlnav.policies.base import replan_mask
    from hrlnav.sim.batch import BatchSim

    policy = shipped_policy("hrl-mix", "circle")
    policy.rule = dataclasses.replace(policy.rule, opening_time=0.1, goal_snap_distance=0.0, opening_distance=0.0)
    sim = BatchSim("circle", 4, stream="val", humans=10, **policy.guard.sim_settings())

    def off_the_way(mask: np.ndarray) -> np.ndarray:
        """How far each env's sub-goal in ``mask`` lies from the point straight at its goal."""
        state = sim.state()
        robot, goal = state["robot_pos"][mask], state["robot_goal"][mask]
        distance = np.linalg.norm(goal - robot, axis=1, keepdims=True)
        on_the_way = robot + (goal - robot) / distance * np.minimum(distance, sim.subgoal_radius)
        return np.linalg.norm(state["subgoal"][mask] - on_the_way, axis=1)

    obs = sim.reset()
    policy.begin_options(sim, np.ones(4, bool))
    assert (off_the_way(np.ones(4, bool)) > 0.1).all(), "the first options are the high actor's"
    later = 0
    for _ in range(60):
        obs, _, terminated, truncated, info = sim.step(policy.act(sim, obs), local=True)
        replan = replan_mask(terminated, truncated, info)
        if replan.any():
            policy.begin_options(sim, replan)
            later_option = replan & (info["event"] != "reset")  # not an episode's first
            np.testing.assert_array_less(off_the_way(later_option), 1e-4)
            later += int(later_option.sum())
    assert later >= 4


@pytest.mark.parametrize("name", ["opening_distance", "opening_wait", "opening_time"])
def test_training_refuses_an_opening_setting_by_name(tmp_path, name):
    from hrlnav.hrl.trainer import Trainer

    with pytest.raises(ValueError, match=rf"high.{name} = 0.5: a deployment setting"):
        Trainer(TrainConfig().updated({"high": {name: 0.5}}, "test"), tmp_path)


def test_an_opening_wait_holds_every_episode_still_for_that_long_then_lets_it_go():
    """A 1 s wait at 0.25 s a step: the first four steps stand, then the robot drives, and
    every episode of a batch that resets arrives about four steps later than without it."""
    import dataclasses

    from hrlnav.policies import shipped_policy
    from hrlnav.policies.harness import play
    from hrlnav.sim.batch import BatchSim

    def waiting(seconds: float):
        policy = shipped_policy("hrl-mix", "squeeze")
        policy.rule = dataclasses.replace(policy.rule, opening_wait=seconds)
        return policy

    policy = waiting(1.0)
    sim = BatchSim("squeeze", 3, stream="test", humans=0)
    obs = sim.reset()
    standing = []
    for _ in range(8):
        policy.begin_options(sim, np.ones(3, bool))
        velocity = policy.act(sim, obs)
        standing.append(bool((velocity == 0).all()))
        obs, *_ = sim.step(velocity)
    assert standing == [True] * 4 + [False] * 4
    waited = play(policy, "squeeze", episodes=4, stream="test", num_envs=2, humans=0)
    plain = play(waiting(0.0), "squeeze", episodes=4, stream="test", num_envs=2, humans=0)
    # Every episode, the second of each env's too, arrives about the four steps later
    # (its options then fall differently, so within a step).
    assert all(3 <= w.steps - p.steps <= 5 for w, p in zip(waited, plain)), (waited, plain)
    with pytest.raises(ValueError, match="high.opening_wait must be finite and >= 0"):
        TrainConfig().updated({"high": {"opening_wait": -1.0}}, "test")


def test_a_runs_rule_comes_from_its_saved_config_and_old_runs_keep_theirs():
    of_run = lambda saved: SubgoalRule.of_config(TrainConfig.of_saved(saved, "test"))  # noqa: E731
    assert of_run({"subgoal_pace": True, "goal_snap_distance": 1.0}) == SubgoalRule(True, 1.0)
    assert of_run({}) == SubgoalRule(False, 0.0), "runs from before either setting had neither"
    assert SubgoalRule() == SubgoalRule.of_config(TrainConfig())


def test_a_negative_snap_distance_is_refused_by_name():
    with pytest.raises(ValueError, match="goal_snap_distance"):
        TrainConfig().updated({"goal_snap_distance": -1.0}, "test")
    with pytest.raises(ValueError, match="high.goal_snap_distance must be finite and >= 0"):
        TrainConfig().updated({"high": {"goal_snap_distance": -1.0}}, "test")
