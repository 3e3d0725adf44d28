"""The high actor's target by search: the best of several sub-goals, as a critic rates them.

DDPG's actor follows its critic's gradient at the sub-goal it already picks, so it only
ever climbs the nearest slope. On concentric a critic that has seen enough routes rates
going round the crowd, on either side, above going straight, and straight lies between
the two: the gradient there is small and noisy and points to whichever side the
critic's errors favour, state by state. Comparing values at sub-goals metres apart
instead lets the actor move to a better route in one step, and picks one side per state
where averaging the two would give the straight route back.
"""

from __future__ import annotations

import torch

from hrlnav.nets import Critic, into_disc


def best_subgoals(critic: Critic, features: torch.Tensor, vector: torch.Tensor, offset: torch.Tensor,
                  jumps: torch.Tensor, radius: float) -> torch.Tensor:
    """Per state, the best by ``critic`` of its ``offset`` (B, 2) and the ``offset + jumps``
    (B, K, 2) projected into the disc of ``radius``: the actor's own sub-goal is always a
    candidate, so the answer is never one the critic rates lower. ``features`` are the
    critic's laser features of the B states (``Critic.features``)."""
    n, k = jumps.shape[:2]
    with torch.no_grad():
        candidates = torch.cat([offset[:, None], into_disc(offset[:, None] + jumps, radius)], dim=1)
        values = critic.value(features.repeat_interleave(k + 1, dim=0), vector.repeat_interleave(k + 1, dim=0),
                              candidates.reshape(n * (k + 1), 2)).reshape(n, k + 1)
        return candidates[torch.arange(n), values.argmax(dim=1)]
