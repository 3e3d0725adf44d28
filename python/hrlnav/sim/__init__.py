"""The simulator's Python face: ``BatchSim`` (B worlds behind numpy buffers), ``orca``
(ORCA with RVO2's semantics), the Gymnasium ``envs``, the robot's ``Guard``, and
``sb3``, the Stable-Baselines3 ``VecEnv`` (the ``hrlnav[sb3]`` extra; not imported here)."""

from hrlnav.sim.batch import CONFIG_FIELDS, EVENT_NAMES, METRIC_NAMES, STREAMS, BatchSim
from hrlnav.sim.guard import Guard

__all__ = ["CONFIG_FIELDS", "EVENT_NAMES", "METRIC_NAMES", "STREAMS", "BatchSim", "Guard"]
