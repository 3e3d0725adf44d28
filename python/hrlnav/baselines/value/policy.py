"""A value network as a policy: each step, every env takes the best of the 81 actions by
the batched one-step lookahead (``lookahead.best_actions``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hrlnav.baselines.common import UNGUARDED
from hrlnav.baselines.value.joint_state import Crowd, holonomic_actions
from hrlnav.baselines.value.lookahead import CrowdNavReward, best_actions
from hrlnav.baselines.value.nets import NETWORKS
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.guard import Guard


def to_local(velocity: np.ndarray, robot_pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """World-frame velocities (B, 2) in each env's observation frame (+y toward ``target``,
    +x that axis turned clockwise by 90 degrees), float32: what ``BatchSim.step(...,
    local=True)`` turns back into the same world velocity."""
    to_target = target - robot_pos
    u = to_target / np.maximum(np.linalg.norm(to_target, axis=1, keepdims=True), 1e-12)
    x = velocity[:, 0] * u[:, 1] - velocity[:, 1] * u[:, 0]
    y = velocity[:, 0] * u[:, 0] + velocity[:, 1] * u[:, 1]
    return np.stack([x, y], axis=1).astype(np.float32)


class ValuePolicy:
    """CADRL, LSTM-RL or SARL (``name``) acting greedily on its value network ``net``:
    ``argmax_a r(s, a) + gamma^(dt v_pref) V(s')``. The humans' states are the world's
    (``BatchSim.state()``), as in CrowdNav. ``guard`` is the protection it runs under
    (by default none, as it trained)."""

    def __init__(
        self,
        net: nn.Module,
        name: str,
        *,
        gamma: float = 0.9,
        reward: CrowdNavReward = CrowdNavReward(),
        guard: Guard = UNGUARDED,
    ):
        if name not in NETWORKS:
            raise ValueError(f"value-based baselines are {', '.join(NETWORKS)}, not {name!r}")
        self.net, self.name, self.gamma, self.reward, self.guard = net.eval(), name, gamma, reward, guard
        self._actions: dict[float, torch.Tensor] = {}

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        pass

    def world_actions(self, sim: BatchSim, state: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """Each env's chosen world-frame velocity (float64 (B, 2))."""
        crowd = Crowd.of_sim(sim, state)
        actions = self._actions.setdefault(crowd.v_pref, holonomic_actions(crowd.v_pref))
        best = best_actions(self.net, crowd, actions, float(sim.config["dt"]), self.gamma, self.reward)
        return actions[best].numpy()

    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        state = sim.state()
        return to_local(self.world_actions(sim, state), state["robot_pos"], state["subgoal"])

    @classmethod
    def load(cls, path: Path) -> ValuePolicy:
        """From a value-based training checkpoint or exported file."""
        from hrlnav.baselines.value.config import ValueConfig
        from hrlnav.hrl import checkpoint

        payload = checkpoint.load(path)
        try:
            config = ValueConfig.of_saved(payload["config"], str(path))
            net = NETWORKS[config.run.policy]()
            net.load_state_dict({k: v.float() for k, v in payload["value_net"].items()})
        except (KeyError, RuntimeError, TypeError, AttributeError) as e:
            raise ValueError(f"{path} does not hold a value-based baseline ({type(e).__name__}: {e})") from None
        return cls(net, config.run.policy, gamma=config.value.gamma, reward=config.reward)


def policy_payload(config: Any, net: nn.Module) -> dict[str, Any]:
    """What a policy file holds: the run's config and the value network."""
    return {"config": config.as_dict(), "value_net": net.state_dict()}


def export(source: Path, destination: Path) -> dict[str, Any]:
    """Writes the inference part of a run's ``best.pt`` or ``checkpoint.pt``: the value
    network in float16 (inference runs it in float32) with the run's config and
    validation score. Returns what was written, less the weights."""
    from hrlnav.hrl import checkpoint

    payload = checkpoint.load(source)
    if "value_net" not in payload:
        raise ValueError(f"{source} holds no value network")
    meta = {k: payload.get(k) for k in ("config", "val_success", "env_steps")}
    weights = {k: v.half() if v.is_floating_point() else v for k, v in payload["value_net"].items()}
    checkpoint.save({**meta, "value_net": weights}, destination)
    ValuePolicy.load(destination)  # refuse to leave a file that does not load
    return meta
