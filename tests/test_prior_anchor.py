"""``high_prior_toward start``: the high actor's prior pulls toward the high actor the run
began with, not toward straight at the goal, and that anchor survives a resume."""

import numpy as np
import pytest
import torch

from hrlnav import checkpoint
from hrlnav.train import Trainer, branch

from test_self_imitation import sub_goals_before_and_after_updates
from test_training import tiny

LEAN = -0.3  # the leaning actor's head bias: its sub-goals point well to the left of straight


def leaning_run(tmp_path) -> str:
    """A checkpoint whose high actor leans left of straight."""
    parent = Trainer(tiny(), tmp_path / "leaning")
    with torch.no_grad():
        parent.high_actor.head[2].bias.fill_(LEAN)
    parent.save_checkpoint()
    return str(tmp_path / "leaning" / "checkpoint.pt")


def starts_and_ends(tmp_path, toward: str) -> tuple[torch.Tensor, torch.Tensor]:
    """Sub-goals of a high actor begun from the leaning one, before and after 100 updates
    under a critic that rates every sub-goal alike, so only the prior moves it."""
    t = Trainer(tiny(init_actors=leaning_run(tmp_path), high_prior_toward=toward, high_prior_weight=1.0,
                     high_target_every=1, high_batch_size=16, high_actor_lr=1e-3), tmp_path / toward)
    return sub_goals_before_and_after_updates(t, np.zeros((16, 2), np.float32), np.zeros(16, np.float32), 100)


def test_the_prior_holds_the_actor_where_it_began_where_straight_pulls_it_back(tmp_path):
    start, anchored = starts_and_ends(tmp_path / "a", "start")
    _, straightened = starts_and_ends(tmp_path / "b", "straight")
    assert (start[:, 0] < -1.0).all(), f"the run begins leaning left ({start[0].tolist()})"
    assert torch.equal(anchored, start), "at its anchor the prior's pull is zero"
    assert (straightened[:, 0] > start[:, 0] + 0.5).all(), "toward straight, the same prior pulls it right"


def test_the_anchor_is_saved_and_a_resumed_run_keeps_it(tmp_path):
    run = tmp_path / "run"
    config = tiny(init_actors=leaning_run(tmp_path), high_prior_toward="start", steps=800, checkpoint_every=400,
                  high_actor_lr=1e-2)
    first = Trainer(config, run)
    anchor = {k: v.clone() for k, v in first.high_anchor.state_dict().items()}
    first.run(until=400)
    saved = checkpoint.load(run / "checkpoint.pt")["nets"]
    assert any(not torch.equal(v, saved["high_actor"][k]) for k, v in anchor.items()), "the actor has learned"
    for k, v in anchor.items():
        assert torch.equal(v, saved["high_anchor"][k]), f"{k}: the anchor does not learn"
    continued = Trainer(config, run, resume=checkpoint.load(run / "checkpoint.pt"))
    for k, v in anchor.items():
        assert torch.equal(v, continued.high_anchor.state_dict()[k]), \
            "the resumed run pulls toward the same anchor, not toward its resumed actor"


def test_a_branch_anchors_at_its_parent_and_may_drop_the_anchor(tmp_path):
    plain = tmp_path / "plain"
    Trainer(tiny(steps=800, checkpoint_every=400, high_actor_lr=1e-2), plain).run(until=400)
    anchored = branch(plain, tmp_path / "anchored", {"high_prior_toward": "start", "steps": 420})
    parent_actor = checkpoint.load(plain / "checkpoint.pt")["nets"]["high_actor"]
    saved = checkpoint.load(tmp_path / "anchored" / "checkpoint.pt")["nets"]["high_anchor"]
    for k, v in parent_actor.items():
        assert torch.equal(v, saved[k]), f"{k}: a branch's start is its parent's high actor"
    dropped = branch(tmp_path / "anchored", tmp_path / "dropped", {"high_prior_toward": "straight", "steps": 440})
    assert anchored.high_anchor is not None and dropped.high_anchor is None


def test_an_unknown_prior_target_is_named():
    with pytest.raises(ValueError, match="high_prior_toward must be straight or start, got 'goal'"):
        tiny(high_prior_toward="goal")
