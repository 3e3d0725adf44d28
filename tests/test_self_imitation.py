"""Self-imitation (``high_self_imitation``): the high actor moves toward sub-goals whose
return beat what its critic expected of its own, and is not pushed by those that did
worse."""

import numpy as np
import pytest
import torch

from hrlnav.imitation import self_imitation_loss
from hrlnav.nets import Critic
from hrlnav.train import Trainer

from test_training import tiny

LEFT, RIGHT = np.float32([-3.5, 3.5]), np.float32([3.5, 3.5])


def test_only_options_that_beat_the_expectation_pull_and_by_how_much():
    offset = torch.zeros(3, 2, requires_grad=True)
    taken = torch.tensor([[5.0, 0.0], [0.0, 5.0], [-5.0, 0.0]])
    returns, expected = torch.tensor([1.0, 0.25, -1.0]), torch.zeros(3)
    self_imitation_loss(offset, taken, returns, expected, radius=5.0).backward()
    pull = -offset.grad  # the direction a gradient step moves each sub-goal
    assert pull[0, 0] > 0 and pull[0, 1] == 0, "toward the option that did better"
    assert torch.allclose(pull[0].norm(), 4 * pull[1].norm()), "in proportion to how much better"
    assert torch.equal(pull[2], torch.zeros(2)), "an option that did worse pushes nowhere"


class RatesNothing(Critic):
    """A critic that rates every sub-goal 0: its gradient moves no actor. (The zero times
    the action keeps the actor in the graph, so its loss can still be back-propagated.)"""

    def value(self, features, vector, action):
        return torch.zeros(len(action)) + 0.0 * action.sum(dim=1)


def sub_goals_before_and_after_updates(t: Trainer, offsets: np.ndarray, returns: np.ndarray,
                                       updates: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Sub-goals of ``t``'s high actor before and after ``updates`` updates on a replay of
    16 option starts with the goal 9 m ahead, which took ``offsets`` and returned
    ``returns``, under a critic that rates every sub-goal alike."""
    laser = (np.random.default_rng(0).random((16, 9, 360)) * 6).astype(np.float16)
    vector = np.tile(np.array([0.0, 9.0, 0.0, 0.9, 9.0], np.float32), (16, 1))
    t.high_replay.add(laser, vector, offsets, returns)
    t.high_critic_target = RatesNothing(laser_range=6.0, action_scale=5.0)
    obs = torch.as_tensor(laser, dtype=torch.float32), torch.as_tensor(vector)
    with torch.no_grad():
        before = t.high_actor(*obs)
    for _ in range(updates):
        t.update_high()
    with torch.no_grad():
        return before, t.high_actor(*obs)


def sub_goals_before_and_after(tmp_path, weight: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Before and after 150 updates on a replay where options to the left returned 1 and
    options to the right -1."""
    t = Trainer(tiny(high_self_imitation=weight, high_prior_weight=0.0, high_target_every=1, high_batch_size=16,
                     high_actor_lr=1e-3), tmp_path / str(weight))
    return sub_goals_before_and_after_updates(t, np.stack([LEFT, RIGHT] * 8), np.tile(np.float32([1.0, -1.0]), 8),
                                              150)


def test_a_self_imitating_high_actor_moves_toward_the_sub_goals_that_paid(tmp_path):
    start, plain = sub_goals_before_and_after(tmp_path, 0.0)
    _, imitating = sub_goals_before_and_after(tmp_path, 1.0)
    assert (start - torch.tensor([0.0, 5.0])).norm(dim=1).max() < 0.01, "it starts straight at the goal"
    assert torch.equal(plain, start), "a flat critic moves no actor"
    assert (imitating - torch.as_tensor(LEFT)).norm(dim=1).max() < 1.0, imitating


@pytest.mark.parametrize("changes", [dict(high_self_imitation=-1.0), dict(high_self_imitation=float("nan")),
                                     dict(high_self_imitation=1.0, high_gamma=0.9)])
def test_bad_self_imitation_settings_are_named(changes):
    with pytest.raises(ValueError, match="high_self_imitation"):
        tiny(**changes)
