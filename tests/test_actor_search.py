"""The high actor's search (``high_actor_search``): it regresses on the best of several
sub-goals by its critic, so it can reach a better route that the critic's gradient at
its own sub-goal does not point to."""

import numpy as np
import pytest
import torch

from hrlnav.nets import Critic
from hrlnav.search import best_subgoals
from hrlnav.train import Trainer

from test_training import tiny

AIM = torch.tensor([-3.5, 3.5])  # a sub-goal well left of straight ahead, (0, 5)


class RatesOneSubgoal(Critic):
    """A critic whose values peak sharply at ``AIM`` and are flat, to float precision,
    around straight ahead: there its gradient is zero."""

    def value(self, features, vector, action):
        return torch.exp(-(action - AIM).square().sum(dim=1) / 0.5)


def critic() -> RatesOneSubgoal:
    return RatesOneSubgoal(laser_range=6.0, action_scale=5.0)  # neither matters to its values


def test_the_search_returns_the_best_rated_candidate_inside_the_disc():
    features, vector = torch.zeros(3, 128), torch.zeros(3, 5)
    own = torch.tensor([[0.0, 5.0], [-3.4, 3.4], [0.0, 5.0]])
    jumps = torch.tensor([[[-3.5, -1.5], [0.0, -5.0]],          # the first lands on AIM
                          [[3.0, 0.0], [0.0, 3.0]],             # both worse than its own
                          [[-20.0, 0.0], [1.0, 0.0]]])          # the first lands outside the disc
    best = best_subgoals(critic(), features, vector, own, jumps, radius=5.0)
    assert torch.allclose(best[0], AIM)
    assert torch.equal(best[1], own[1]), "a sub-goal the critic rates lower never replaces the actor's own"
    assert best[2].norm() <= 5.0 + 1e-6
    assert best[2][0] < -3.0, "the jump is projected onto the disc, where it is nearest AIM"


def test_the_search_never_picks_a_candidate_rated_below_the_actor_s_own():
    gen = torch.Generator().manual_seed(0)
    own = torch.rand(64, 2, generator=gen) * 6 - 3
    jumps = torch.randn(64, 8, 2, generator=gen) * 2.5
    c = critic()
    features, vector = torch.zeros(64, 128), torch.zeros(64, 5)
    best = best_subgoals(c, features, vector, own, jumps, radius=5.0)
    assert torch.all(c.value(features, vector, best) >= c.value(features, vector, own))
    assert torch.all(best.norm(dim=1) <= 5.0 + 1e-5)


def trained_high_actor(tmp_path, search: int) -> torch.Tensor:
    """Sub-goals of a high actor after 150 updates against ``RatesOneSubgoal``, at 16
    starts with the goal 9 m straight ahead."""
    t = Trainer(tiny(high_actor_search=search, high_search_spread=2.5, high_prior_weight=0.0, high_target_every=1,
                     high_batch_size=16, high_actor_lr=1e-3), tmp_path / str(search))
    laser = (np.random.default_rng(0).random((16, 9, 360)) * 6).astype(np.float16)
    vector = np.tile(np.array([0.0, 9.0, 0.0, 0.9, 9.0], np.float32), (16, 1))
    t.high_replay.add(laser, vector, np.tile(np.float32([0.0, 5.0]), (16, 1)), np.zeros(16, np.float32))
    t.high_critic_target = critic()
    for _ in range(150):
        t.update_high()
    with torch.no_grad():
        return t.high_actor(torch.as_tensor(laser, dtype=torch.float32), torch.as_tensor(vector))


def test_a_searching_high_actor_reaches_a_sub_goal_its_critic_s_gradient_does_not_point_to(tmp_path):
    gradient, search = trained_high_actor(tmp_path, 0), trained_high_actor(tmp_path, 16)
    straight = torch.tensor([0.0, 5.0])
    assert (gradient - straight).norm(dim=1).max() < 0.1, "the gradient is flat at straight ahead"
    assert (search - AIM).norm(dim=1).max() < 1.0, search


@pytest.mark.parametrize("changes", [dict(high_actor_search=-1), dict(high_search_spread=0.0),
                                     dict(high_search_spread=float("nan"))])
def test_bad_search_settings_are_named(changes):
    name = next(iter(changes))
    with pytest.raises(ValueError, match=name):
        tiny(**changes)
