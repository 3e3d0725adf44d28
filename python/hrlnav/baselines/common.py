"""What the learned baselines' runs share: the ``[run]`` section of their configs and the
guard they train under.

The baselines train as their authors did, with no ORCA protection between their actions
and the world (``UNGUARDED``); the tables also run them under the hierarchy's guard, so
that rows compare policies, not guards.
"""

from __future__ import annotations

import dataclasses

from hrlnav.hrl.config import RANGES, SEEDS, Range
from hrlnav.sim.guard import Guard

#: The learned baselines act on the world directly, as published.
UNGUARDED = Guard(protect=False, orca_safety_margin=0.0, orca_margin_scales_with_speed=False, orca_imminent_horizon=0.0)


@dataclasses.dataclass(frozen=True)
class BaselineRun:
    """Which baseline, its seed, its budget and its schedule (env steps summed over envs)."""

    policy: str = ""
    """The baseline's name (``cadrl``, ``lstm-rl``, ``sarl``, ``ppo-laser``)."""
    seed: int = 0
    """Seeds torch, numpy and the train stream (episode seeds from ``seed * 1_000_000``)."""
    steps: int = 200_000
    """Environment steps of reinforcement learning, summed over all envs."""
    num_envs: int = 16
    """Worlds stepped together."""
    torch_threads: int = 0
    """CPU threads for torch (0: every core this process may use; the run saves the number)."""
    val_every: int = 50_000
    """Environment steps between validations on the val stream."""
    val_episodes: int = 500
    """Episodes per validation (seeds 0.. of the val stream); ``best.pt`` is the best."""
    checkpoint_every: int = 50_000
    """Environment steps between checkpoints (the worlds restart after each)."""


#: The ranges of ``BaselineRun``'s numbers, by ``run.field``.
RUN_RANGES: dict[str, Range] = {
    "run.seed": Range(0, SEEDS - 1, note=" (numpy, torch and the world's u64 episode seeds from seed * 1e6)"),
    "run.steps": Range(1, 10**12),
    "run.num_envs": Range(1, 4096),
    "run.torch_threads": RANGES["run.torch_threads"],
    "run.val_every": Range(1),
    "run.val_episodes": Range(1, 1_000_000),
    "run.checkpoint_every": Range(1),
}
