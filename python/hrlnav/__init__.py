"""hrlnav: robot navigation among moving people with hierarchical reinforcement learning.

The simulator is Rust (crates ``orca`` and ``crowdsim``) reached through the native
module ``hrlnav._sim``; this package is its Python face and the methods around it.

Subpackages, imports running one way (sim <- policies, hrl, baselines <- evaluation <- cli):
    sim: ``BatchSim``, ``orca``, the Gymnasium ``envs`` (``hrlnav/Circle-v0`` and the
        like) and the robot's ``Guard``.
    policies: the policy interface, trained actors, policy files and the shipped weights,
        and the episode harness.
    hrl: the paper's learning (config, networks, replay, trainer, checkpoints).
    baselines: ORCA and the scripted routes (``hrlnav clone-route``).
    evaluation: ``evaluate``, the paper's ``tables``, ``render``.
    cli: the ``hrlnav`` command line.
"""

from hrlnav.sim import envs, orca
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.envs import NavEnv, NavVectorEnv

__all__ = ["BatchSim", "NavEnv", "NavVectorEnv", "envs", "orca"]
__version__ = "0.1.0"
