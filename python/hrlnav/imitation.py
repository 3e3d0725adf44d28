"""Self-imitation for the high actor: it moves toward sub-goals that did better than its
critic expected of its own.

The actor that follows its critic, by the gradient or by search, inherits the critic's
errors, and on concentric those errors are largest where they matter: at routes round the
crowd, which the exploration tries in few episodes. An option's return in the replay is
what the episode actually earned. Self-imitation (after Oh et al., 2018, "Self-Imitation
Learning") pulls the actor toward the sub-goal an option took, in proportion to how far
its return beat the critic's value of the actor's own sub-goal in that state, and
ignores the options that did worse: the detours that paid teach the actor directly, and
the ones that did not push it nowhere.
"""

from __future__ import annotations

import torch


def self_imitation_loss(offset: torch.Tensor, taken: torch.Tensor, returns: torch.Tensor,
                        expected: torch.Tensor, radius: float) -> torch.Tensor:
    """Mean over the batch of ``max(returns - expected, 0)`` times the squared distance,
    in ``radius`` units, from the actor's ``offset`` (B, 2) to the ``taken`` one (B, 2).
    ``expected`` (B,) is the critic's value of ``offset``; only ``offset`` gets a gradient."""
    better_by = (returns - expected).clamp_min(0.0).detach()
    return (better_by * ((offset - taken.detach()) / radius).square().sum(dim=1)).mean()
