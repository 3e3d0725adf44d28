"""hrlnav: robot navigation among moving people with hierarchical reinforcement learning.

The simulator is Rust (crates ``orca`` and ``crowdsim``) reached through the native
module ``hrlnav._sim``; this package is its Python face.

Submodules:
    orca: ORCA collision avoidance with RVO2's semantics (``Simulator``,
        ``compute_velocities``).
    bench: throughput benchmarks (``python -m hrlnav.bench orca``).
    cli: the ``hrlnav`` command line.
"""

from hrlnav import orca

__all__ = ["orca"]
__version__ = "0.1.0"
