"""Humans that are not always there (``humans_min``, ``human_entry_share``): what
``BatchSim.state()`` reports of them, the value baselines leaving them out, and the
renderer drawing their comings and goings. The world's own rules are pinned in
``crates/crowdsim/tests/humans_come_and_go.rs`` and the golden files."""

import numpy as np
import pytest
import torch

from hrlnav import BatchSim
from hrlnav.baselines.value.config import ValueConfig
from hrlnav.baselines.value.joint_state import Crowd, holonomic_actions
from hrlnav.baselines.value.lookahead import CrowdNavReward, best_actions
from hrlnav.baselines.value.nets import NETWORKS
from hrlnav.baselines.value.trainer import ValueTrainer
from hrlnav.sim.draw import window_around

COMING_AND_GOING = {"humans": 10, "humans_min": 3, "human_entry_share": 0.5, "human_entry_window": 3.0}


def test_an_absent_human_reads_nan_everywhere_but_its_presence():
    sim = BatchSim("circle", 16, seed=3, **COMING_AND_GOING)
    sim.reset()
    for _ in range(30):
        state = sim.state()
        present = state["human_present"]
        assert present.shape == (16, 10) and present.dtype == bool
        for key in ("human_pos", "human_vel", "human_goal"):
            assert np.array_equal(np.isnan(state[key]).any(axis=-1), ~present), key
        assert np.isfinite(sim.observe()["laser"]).all()
        sim.step(np.zeros((16, 2), np.float32))
    counts = state["human_present"].sum(axis=1)
    assert counts.min() < counts.max(), "episodes differ in who is there"


def test_every_field_is_refused_by_name():
    with pytest.raises(ValueError, match="humans_min must be <= humans, got 6"):
        BatchSim("circle", 1, humans=5, humans_min=6)
    with pytest.raises(ValueError, match="human_entry_share must be <= 1 - standing_share"):
        BatchSim("circle", 1, standing_share=0.5, human_entry_share=0.6)
    with pytest.raises(ValueError, match="human_entry_window"):
        BatchSim("circle", 1, human_entry_window=0.0)


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_value_networks_leave_absent_humans_out_exactly_as_a_smaller_crowd(name):
    torch.manual_seed(1)
    net = NETWORKS[name]()
    joint = torch.randn(6, 5, 13)
    joint[..., 11] = torch.rand(6, 5) * 5
    joint[..., :6] = joint[:, :1, :6]
    present = torch.rand(6, 5) < 0.6
    present[:, 2] = True  # somebody in every row
    masked = net(joint, present)
    for row in range(6):
        alone = net(joint[row : row + 1, present[row]])
        assert torch.allclose(masked[row : row + 1], alone, atol=1e-6), row
    everybody = torch.ones(6, 5, dtype=torch.bool)
    assert torch.allclose(net(joint, everybody), net(joint), atol=1e-6)


def test_the_lookahead_ignores_absent_humans_and_heads_for_the_goal_in_an_empty_world():
    net = NETWORKS["sarl"]()
    actions = holonomic_actions(1.0)
    t = lambda x: torch.tensor(x, dtype=torch.float64)  # noqa: E731
    # A human in the way, absent; then the same world with nobody at all.
    crowd = Crowd(
        t([[0.0, 0.0]]),
        t([[0.0, 0.0]]),
        t([[4.0, 0.0]]),
        t([[[0.6, 0.0]]]),
        t([[[0.0, 0.0]]]),
        1.0,
        0.3,
        t([[0.3]]),
        present=torch.tensor([[False]]),
    )
    best = best_actions(net, crowd, actions, 0.25, 0.9, CrowdNavReward())
    assert actions[best[0]].tolist() == [1.0, 0.0]  # straight at the goal, full speed


def test_value_training_needs_every_human_there(tmp_path):
    config = ValueConfig().updated({"run.policy": "sarl", "world.settings": {"humans_min": 2}}, "test")
    with pytest.raises(ValueError, match="value baselines train with every human present; humans_min is 2"):
        ValueTrainer(config, tmp_path)


def test_windows_leave_out_the_absent():
    points = np.array([[0.0, 0.0], [np.nan, np.nan], [2.0, 2.0]])
    assert window_around(points, 1.0) == (-1.0, 3.0, -1.0, 3.0)


def test_the_renderer_draws_humans_entering_leaving_and_never_there(tmp_path):
    from PIL import Image

    from hrlnav.baselines.orca import OrcaPolicy
    from hrlnav.evaluation.render import draw_animation, draw_figure, record_episode

    traj = record_episode(OrcaPolicy(), "square", seed=2, **COMING_AND_GOING)
    present = ~np.isnan(traj.human_pos[..., 0])
    assert (~present.any(axis=0)).any(), "some slot is never filled"
    assert (present[0] != present[-1]).any() or (present[1:] != present[:-1]).any(), "somebody comes or goes"
    # A human first seen after the start takes the goal of its first crossing.
    seen = present.any(axis=0)
    assert np.isfinite(traj.human_goal[seen]).all() and np.isnan(traj.human_goal[~seen]).all()
    draw_figure(traj, tmp_path / "ep.png")
    draw_animation(traj, tmp_path / "ep.gif")
    with Image.open(tmp_path / "ep.gif") as gif:
        assert gif.n_frames == traj.steps + 1


def test_gym_frames_draw_a_scene_that_starts_empty_and_fills():
    import gymnasium as gym

    import hrlnav  # noqa: F401  (registers the ids)

    env = gym.make("hrlnav/Square-v0", render_mode="rgb_array", humans=6, human_entry_share=1.0, human_entry_window=1.0)
    env.reset(seed=1)
    present = lambda: env.unwrapped._sim.state()["human_present"][0]  # noqa: E731
    assert not present().any()
    frames = [env.render()]
    for _ in range(12):
        env.step(np.zeros(2, np.float32))
        frames.append(env.render())
    assert present().any() and all(f.shape == frames[0].shape for f in frames)
    env.close()
