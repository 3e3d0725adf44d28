"""The simulator's Python face: ``BatchSim`` (B worlds behind numpy buffers), ``orca``
(ORCA with RVO2's semantics), the Gymnasium ``envs`` and the robot's ``Guard``."""

from hrlnav.sim.batch import CONFIG_FIELDS, EVENT_NAMES, METRIC_NAMES, STREAMS, BatchSim
from hrlnav.sim.guard import Guard

__all__ = ["CONFIG_FIELDS", "EVENT_NAMES", "METRIC_NAMES", "STREAMS", "BatchSim", "Guard"]
