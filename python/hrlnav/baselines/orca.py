"""The paper's ORCA baseline: straight at the goal, the guard does the avoiding."""

from __future__ import annotations

import numpy as np

from hrlnav.sim.batch import BatchSim
from hrlnav.sim.guard import Guard


class OrcaPolicy:
    """The paper's ORCA baseline: full speed straight at the goal; the simulator's ORCA
    protection does the avoiding. Nothing is learned. Its default guard is the learned
    policies' default, so the comparison is between policies, not guards."""

    name = "orca"

    def __init__(self, guard: Guard = Guard()):
        self.guard = guard

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        pass

    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        forward = np.zeros((sim.num_envs, 2), np.float32)
        forward[:, 1] = sim.config["robot_v_pref"]
        return forward
