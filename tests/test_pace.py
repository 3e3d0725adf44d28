"""``subgoal_pace``: the sub-goal is where the robot should be when its option runs out,
so a nearer sub-goal means a slower robot; the straight-at-the-goal start is full speed."""

import numpy as np
import torch

from hrlnav.evaluation.evaluate import evaluate
from hrlnav.hrl.nets import Actor
from hrlnav.hrl.trainer import Trainer
from hrlnav.policies import LearnedPolicy, SubgoalRule, option_pace
from hrlnav.sim import Guard
from test_training import tiny


def test_the_pace_is_the_subgoals_share_of_what_the_option_could_cover():
    offsets = np.array([[0.0, 5.0], [0.0, 2.5], [3.0, 4.0], [0.0, 2.0], [0.0, 1.0], [0.0, 0.0]], np.float32)
    goal_distance = np.array([9.0, 9.0, 9.0, 2.0, 2.0, 9.0], np.float32)
    np.testing.assert_allclose(option_pace(offsets, goal_distance, 5.0), [1.0, 0.5, 1.0, 1.0, 0.5, 0.0])
    assert option_pace(np.array([[0.0, 0.2]]), np.array([0.0]), 5.0)[0] == 1.0, "at the goal: no division by 0"


class ShortSubgoals(torch.nn.Module):
    """A high level that always picks a sub-goal ``share`` of the way to where the
    straight-at-the-goal start would put it."""

    def __init__(self, share: float):
        super().__init__()
        self.share = share

    def forward(self, laser, vector):
        target = vector[:, :2]
        reach = target.norm(dim=1, keepdim=True).clamp(max=5.0)
        return target / target.norm(dim=1, keepdim=True).clamp(min=1e-6) * reach * self.share


def paced_policy(share: float, paced: bool) -> LearnedPolicy:
    torch.manual_seed(0)
    return LearnedPolicy(
        Actor(6.0, 1.0), ShortSubgoals(share), "hrl", Guard(), SubgoalRule(paced, goal_snap_distance=0.0)
    )


def test_a_paced_policy_drives_no_faster_than_its_subgoal_allows():
    from hrlnav.sim import BatchSim

    sim = BatchSim("circle", 4, seed=0, orca_safety_margin=0.2)
    obs = sim.reset()
    for share, paced, top in ((0.4, True, 0.4), (0.4, False, 1.0)):
        policy = paced_policy(share, paced)
        policy.begin_options(sim, np.ones(4, bool))
        speed = np.linalg.norm(policy.act(sim, obs), axis=1)
        assert np.all(speed <= top + 1e-5) and np.all(speed > top - 0.05), (share, paced, speed)


def test_slow_subgoals_take_longer_only_when_paced():
    empty = dict(humans=0)
    paced = evaluate(paced_policy(0.5, True), "squeeze", episodes=5, **empty).summary()["nav_time"]
    unpaced = evaluate(paced_policy(0.5, False), "squeeze", episodes=5, **empty).summary()["nav_time"]
    # 8 m: at full speed about 8 s; at half pace until the goal is within 5 m, then
    # half of what remains each option.
    assert unpaced < 8.5 < 12.0 < paced


def test_training_with_the_pace_stores_and_obeys_each_options_cap(tmp_path):
    t = Trainer(tiny(steps=200, checkpoint_every=1000, subgoal_pace=True, high_noise=2.0), tmp_path / "p")
    t.run()
    stored = [t.replay.success, t.replay.fail]
    pace = np.concatenate([b.pace[: len(b)] for b in stored])
    speed = np.concatenate([np.linalg.norm(b.action[: len(b)], axis=1) for b in stored])
    assert pace.min() < 0.9, "noisy sub-goals give slower options"
    assert np.all(speed <= pace * 1.0 + 1e-5), "no action beats its option's cap"
    assert LearnedPolicy.load(tmp_path / "p" / "best.pt").rule.paced


def test_with_an_opening_distance_the_high_level_plays_each_episodes_opening_only():
    """Slow sub-goals until the robot is 0.5 m on its way, then the goal at full speed:
    in every episode of a batch that resets, not only in its first."""
    from hrlnav.policies.harness import play

    def nav_steps(opening: float) -> list[int]:
        policy = paced_policy(0.4, True)
        policy.rule = SubgoalRule(True, goal_snap_distance=0.0, opening_distance=opening)
        episodes = play(policy, "squeeze", episodes=6, stream="test", num_envs=2, humans=0)
        assert all(e.outcome == "success" for e in episodes)
        return [e.steps for e in episodes]

    slow, opened = nav_steps(0.0), nav_steps(0.5)
    # 8 m: an opening option of 5 s at 0.4 m/s, then about 6 m at full speed (4 steps a second).
    assert all(4 * 8.5 < steps < 4 * 12.0 for steps in opened), opened
    assert all(steps > 4 * 12.0 for steps in slow), slow
