"""What the high level can do beyond the spec's one-step scheme, each off by default:
explore whole routes through via points, learn from each option's mirror image, regress
on the episode's return, and let the critic learn alone before the actor follows it."""

import numpy as np
import pytest
import torch

from hrlnav import reference
from hrlnav.explore import ViaPoints
from hrlnav.symmetry import mirror_laser, mirror_offset, mirror_vector, with_mirror_images
from hrlnav.train import Trainer

from test_training import tiny


def reflect(point, anchor, along):
    """``point`` reflected across the line through ``anchor`` along unit ``along``."""
    rel = np.asarray(point, float) - anchor
    return anchor + 2 * (rel @ along)[..., None] * along - rel


def test_a_mirrored_observation_is_the_observation_of_the_mirrored_world():
    rng = np.random.default_rng(3)
    robot, goal = np.array([0.3, -1.2]), np.array([2.0, 5.0])
    along = (goal - robot) / np.linalg.norm(goal - robot)
    frames = [robot + rng.uniform(-4, 4, (6, 2)) for _ in range(6)]
    human_vels, robot_vel = rng.uniform(-1, 1, (6, 2)), np.array([0.4, 0.7])

    def observe(flip):
        place = (lambda p: reflect(p, robot, along)) if flip else (lambda p: np.asarray(p, float))
        turn = (lambda v: reflect(v, 0.0, along)) if flip else (lambda v: np.asarray(v, float))
        return reference.observation(robot, turn(robot_vel), goal, goal, [place(f) for f in frames],
                                     turn(human_vels))

    laser, vector = observe(flip=False)
    assert laser.min() < 5, "some humans are in range, so the check means something"
    laser_m, vector_m = observe(flip=True)
    np.testing.assert_allclose(mirror_laser(torch.as_tensor(laser)), laser_m, atol=1e-4)
    np.testing.assert_allclose(mirror_vector(torch.as_tensor(vector)), vector_m, atol=1e-5)
    # A sub-goal offset is a local-frame point like the target: x changes sign.
    np.testing.assert_allclose(mirror_offset(torch.tensor([-3.0, 4.0])), [3.0, 4.0])


def test_a_batch_with_mirror_images_holds_each_option_twice_with_the_same_reward():
    batch = {"laser": torch.rand(4, 9, 360), "vector": torch.rand(4, 5), "offset": torch.rand(4, 2),
             "reward": torch.rand(4)}
    both = with_mirror_images(batch)
    assert all(len(v) == 8 for v in both.values())
    torch.testing.assert_close(both["reward"][4:], batch["reward"])
    torch.testing.assert_close(both["offset"][4:, 0], -batch["offset"][:, 0])
    torch.testing.assert_close(both["laser"][4:, :, 1], batch["laser"][:, :, 359])
    torch.testing.assert_close(mirror_laser(mirror_laser(batch["laser"])), batch["laser"])


def test_via_points_send_a_share_of_episodes_beside_the_midpoint_until_the_robot_gets_there():
    n = 400
    via = ViaPoints(n, spread=3.0, share=0.25, subgoal_radius=5.0)
    state = {"robot_pos": np.zeros((n, 2)), "robot_goal": np.tile([0.0, 16.0], (n, 1)), "steps": np.zeros(n)}
    actor = np.tile([0.0, 5.0], (n, 1))
    first = via.steer(actor, np.ones(n, bool), state, np.random.default_rng(0))
    follows = np.isfinite(via.points[:, 0])
    assert 0.18 < follows.mean() < 0.32, "about the share"
    np.testing.assert_array_equal(first[~follows], actor[~follows])
    np.testing.assert_allclose(via.points[follows, 1], 8.0)  # beside the midpoint (0, 8)
    assert 2.0 < np.std(via.points[follows, 0]) < 4.0
    np.testing.assert_allclose(np.linalg.norm(first[follows], axis=1), 5.0, rtol=1e-6)  # 5 m toward it
    np.testing.assert_allclose(first[follows, 0] / first[follows, 1], via.points[follows, 0] / 8.0, rtol=1e-6)

    # Later options: mid-episode, nothing is drawn; a robot at its via point lets the actor decide.
    state = {**state, "robot_pos": via.points.copy(), "steps": np.full(n, 40)}
    state["robot_pos"][~follows] = 0.0
    later = via.steer(actor, np.ones(n, bool), state, np.random.default_rng(1))
    np.testing.assert_array_equal(later, actor)
    assert not np.isfinite(via.points[:, 0]).any()
    with pytest.raises(ValueError, match="share"):
        ViaPoints(2, spread=1.0, share=1.5, subgoal_radius=5.0)


def test_a_run_with_via_points_explores_routes_beside_the_straight_one(tmp_path):
    def first_sideways(**changes):
        t = Trainer(tiny(steps=10_000, scene="concentric", high_noise=0.0, goal_snap_distance=0.0,
                         high_learning_starts=10**6, **changes), tmp_path / str(changes))
        return np.array([abs(pending[2][0]) for pending in t.pending_high])

    assert first_sideways().max() < 0.1, "untrained and noiseless: straight at the goal"
    with_via = first_sideways(high_via_spread=4.0, high_via_share=1.0)
    assert with_via.min() > 0.01 and with_via.max() > 1.0


def test_an_episode_return_high_level_learns_each_option_s_discounted_return_to_the_episode_s_end(tmp_path):
    t = Trainer(tiny(steps=400, checkpoint_every=1000, high_gamma=0.5, high_episode_return=True), tmp_path / "r")
    start = (np.zeros((9, 360), np.float32), np.zeros(5, np.float32), np.zeros(2, np.float32))
    for event, reward in (("none", 1.0), ("none", 2.0)):
        t.pending_high[0] = start
        t._finish_option(0, event, option_reward=reward)
    assert len(t.high_replay) == 0, "the return is not known before the episode ends"
    t.pending_high[0] = start
    t._finish_option(0, "collision", option_reward=4.0)
    assert sorted(t.high_replay.reward[:3].tolist()) == [3.0, 4.0, 4.0]  # 1 + 0.5 * 4, 2 + 0.5 * 4, 4
    assert not t.high_replay.bootstrapped, "no next starts kept: nothing bootstraps"
    t.run()
    assert t.high_updates > 0
    with pytest.raises(ValueError, match="high_episode_return needs high_gamma"):
        tiny(high_episode_return=True)


def test_a_mirroring_critic_learns_each_option_s_mirror_image_too(tmp_path):
    """Two options that are each other's mirror image with opposite rewards: a mirroring
    critic must rate both at their mean, a plain one learns each as given."""
    torch.manual_seed(0)
    laser, vector, offset = torch.rand(1, 9, 360) * 6, torch.tensor([[0.5, 5.0, 0.1, 0.9, 9.0]]), torch.tensor([[-3.0, 4.0]])
    mirrored = (mirror_laser(laser), mirror_vector(vector), mirror_offset(offset))

    def values(mirror: bool) -> list[float]:
        t = Trainer(tiny(high_mirror=mirror, high_batch_size=16), tmp_path / str(mirror))
        for (l, v, o), reward in (((laser, vector, offset), 1.0), (mirrored, -1.0)):
            t.high_replay.add(l.numpy().astype(np.float16), v.numpy(), o.numpy(), np.array([reward], np.float32))
        for _ in range(300):
            t.update_high()
        with torch.no_grad():
            return [float(t.high_critic(laser, vector, offset)), float(t.high_critic(*mirrored))]

    plain, mirroring = values(False), values(True)
    assert plain[0] > 0.7 and plain[1] < -0.7, plain
    assert abs(mirroring[0]) < 0.2 and abs(mirroring[1]) < 0.2, mirroring


def test_the_high_actor_waits_for_its_critic_when_told_to(tmp_path):
    def high_actor_moved(**changes) -> bool:
        t = Trainer(tiny(steps=400, checkpoint_every=1000, **changes), tmp_path / str(changes))
        before = [p.detach().clone() for p in t.high_actor.parameters()]
        t.run()
        assert t.high_updates > 8, "the critic learned"
        return any(not torch.equal(a, b) for a, b in zip(before, t.high_actor.parameters()))

    assert high_actor_moved()
    assert not high_actor_moved(high_actor_starts=10**6)
