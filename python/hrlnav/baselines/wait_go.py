"""``wait-go``, the scripted floor: stand still for ``wait`` seconds, then head straight
for the goal at full speed, under the same guard as the learned policies. Nothing is
learned; the one setting, the wait, is picked per scene on the val stream
(``scripts/pick_wait_go.py`` writes ``policies/wait-go.toml``). A table row of it shows
what learning adds over a rule that lets the crowd cross first."""

from __future__ import annotations

import math
import tomllib

import numpy as np

from hrlnav.baselines.orca import OrcaPolicy
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.guard import Guard

#: The waits (s) tried on the val stream: 0 (the ORCA baseline) to 8 s, a third of an
#: 8 m scene's 25 s time limit.
WAITS = tuple(float(t) for t in range(9))


def stand_until(velocity: np.ndarray, times: np.ndarray, wait: float) -> np.ndarray:
    """``velocity`` (B, 2) with the envs whose episode has run less than ``wait`` seconds
    (``times``, (B,)) held at zero, in place; the guard still moves a standing robot out of
    a human's way."""
    velocity[times < wait] = 0.0
    return velocity


class WaitGoPolicy(OrcaPolicy):
    """The ORCA baseline held at zero preferred velocity until an episode has run
    ``wait`` seconds; the guard still dodges a human that comes close meanwhile."""

    name = "wait-go"

    def __init__(self, wait: float, guard: Guard = Guard()):
        if not (isinstance(wait, (int, float)) and math.isfinite(wait) and wait >= 0):
            raise ValueError(f"wait must be a finite number of seconds >= 0, got {wait!r}")
        super().__init__(guard)
        self.wait = float(wait)

    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        return stand_until(super().act(sim, obs), sim.clock()[0], self.wait)


def read_waits(text: str, source: str) -> dict[str, float]:
    """The ``[wait]`` table of a wait-go file (scene -> seconds), checked."""
    try:
        waits = tomllib.loads(text)["wait"]
    except (tomllib.TOMLDecodeError, KeyError) as e:
        raise ValueError(f"{source} holds no [wait] table of scene = seconds ({e})") from None
    for scene, wait in waits.items():
        try:
            WaitGoPolicy(wait)  # the same check as a policy's
        except ValueError as e:
            raise ValueError(f"{source}: {scene}: {e}") from None
    return {scene: float(wait) for scene, wait in waits.items()}
