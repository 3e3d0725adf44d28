"""hrlnav: robot navigation among moving people with hierarchical reinforcement learning.

The simulator is Rust (crates ``orca`` and ``crowdsim``) reached through the native
module ``hrlnav._sim``; this package is its Python face.

Submodules:
    orca: ORCA collision avoidance with RVO2's semantics (``Simulator``,
        ``compute_velocities``).
    sim: ``BatchSim``, B worlds stepped together behind numpy buffers.
    envs: Gymnasium environments ``NavEnv`` and ``NavVectorEnv``, registered as
        ``hrlnav/Circle-v0`` and the like.
    bench: throughput benchmarks (``python -m hrlnav.bench orca``).
    cli: the ``hrlnav`` command line.
"""

from hrlnav import envs, orca
from hrlnav.envs import NavEnv, NavVectorEnv
from hrlnav.sim import BatchSim

__all__ = ["BatchSim", "NavEnv", "NavVectorEnv", "envs", "orca"]
__version__ = "0.1.0"
