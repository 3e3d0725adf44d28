"""``ValueConfig``: the settings of ``hrlnav train --policy cadrl|lstm-rl|sarl``, CrowdNav's
by default (SPEC 7). Sections ``[world]``, ``[value]``, ``[reward]`` and ``[run]``."""

from __future__ import annotations

import dataclasses
from typing import Any

from hrlnav.baselines.common import RUN_RANGES, BaselineRun
from hrlnav.baselines.value.lookahead import CrowdNavReward
from hrlnav.baselines.value.nets import NETWORKS
from hrlnav.hrl.config import SCENES, WORLD_RANGES, Range, Sectioned, World


@dataclasses.dataclass(frozen=True)
class Value:
    """CrowdNav's training: imitation of ORCA, then epsilon-greedy RL on value targets."""

    gamma: float = 0.9
    """Discount per second at v_pref: a step is discounted by ``gamma^(dt v_pref)``."""
    train_humans: int | None = None
    """Humans per training world (none: 1 for cadrl, the world's for the others; validation: the world's)."""
    demo_episodes: int = 3_000
    """ORCA demonstrations imitated before RL (0: none)."""
    demo_safety_space: float = 0.15
    """The demonstrating ORCA's clearance (m) beyond contact."""
    il_epochs: int = 50
    """Passes over the demonstrations' value targets."""
    il_lr: float = 0.01
    """Imitation learning rate (SGD with momentum)."""
    rl_lr: float = 0.001
    """RL learning rate (SGD with momentum)."""
    momentum: float = 0.9
    """SGD momentum, both phases."""
    batch_size: int = 100
    """Minibatch size, both phases."""
    updates_per_episode: float = 100.0
    """RL minibatches per finished training episode."""
    target_every: int = 50
    """Training episodes between copies of the value network into its target."""
    replay_size: int = 100_000
    """States kept with their value targets (demonstrations first)."""
    epsilon_start: float = 0.5
    """Share of random actions at the start of RL..."""
    epsilon_end: float = 0.1
    """...decayed linearly to this..."""
    epsilon_episodes: int = 4_000
    """...over this many training episodes."""
    store_timeouts: bool = False
    """Also learn from episodes that timed out, their last state bootstrapped from the state it reached."""

    def train_world(self, world: World, policy: str) -> dict[str, Any]:
        """``policy``'s training worlds as ``BatchSim`` keywords: ``world``'s, with
        ``train_humans`` (cadrl's default: 1) in place of its human count."""
        humans = self.train_humans if self.train_humans is not None else 1 if policy == "cadrl" else None
        return {**world.sim_settings(), **({} if humans is None else {"humans": humans})}


_SHARE, _RATE = Range(0, 1), Range(0, low_open=True)
RANGES: dict[str, Range] = {
    **WORLD_RANGES,
    "value.gamma": Range(0, 1, low_open=True, high_open=True),
    "value.train_humans": Range(1, 10_000),
    "value.demo_episodes": Range(0, 1_000_000),
    "value.demo_safety_space": Range(0),
    "value.il_epochs": Range(0, 10_000),
    "value.il_lr": _RATE,
    "value.rl_lr": _RATE,
    "value.momentum": Range(0, 1, high_open=True),
    "value.batch_size": Range(1, 100_000),
    "value.updates_per_episode": Range(0, 10_000),
    "value.target_every": Range(1),
    "value.replay_size": Range(1, 10_000_000, note=" (a state is N x 13 float32)"),
    "value.epsilon_start": _SHARE,
    "value.epsilon_end": _SHARE,
    "value.epsilon_episodes": Range(1),
    "reward.success": Range(),
    "reward.collision": Range(),
    "reward.discomfort_dist": Range(0),
    "reward.discomfort_scale": Range(0),
    **RUN_RANGES,
}


@dataclasses.dataclass(frozen=True)
class ValueConfig(Sectioned):
    """CADRL, LSTM-RL or SARL (``run.policy``) on one scene."""

    RANGES = RANGES
    CHOICES = {"world.scene": SCENES, "run.policy": tuple(NETWORKS)}

    world: World = dataclasses.field(default_factory=World)
    value: Value = dataclasses.field(default_factory=Value)
    reward: CrowdNavReward = dataclasses.field(default_factory=CrowdNavReward)
    run: BaselineRun = dataclasses.field(default_factory=lambda: BaselineRun(policy="sarl"))

    @classmethod
    def of_saved(cls, values: dict[str, Any], source: str) -> ValueConfig:
        return cls().updated(values, source)
