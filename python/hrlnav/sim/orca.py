"""ORCA (Optimal Reciprocal Collision Avoidance) with RVO2's semantics, in float64.

``Simulator`` is stateful, like RVO2's ``RVOSimulator``: add agents and obstacles, set
preferred velocities, ``step()``. ``compute_velocities`` is one stateless step for agents
without obstacles. Arrays are numpy float64 of shape (N, 2); anything numpy can convert
is accepted, and a wrong shape or a NaN raises ``ValueError`` naming the argument.

Unlike RVO2, each agent has a ``responsibility`` share (RVO2 fixes 0.5) and a
``safety_margin`` it keeps beyond contact that the others do not see (RVO2 has none: 0),
and nothing is random: equidistant neighbours are ordered by index.

Example:
    >>> from hrlnav.sim.orca import Simulator
    >>> sim = Simulator(0.25)
    >>> sim.add_agent((0.0, 0.0))
    0
    >>> sim.set_pref_velocities([[1.0, 0.0]])
    >>> sim.step()
    >>> sim.positions().tolist()
    [[0.25, 0.0]]
"""

from hrlnav._sim import Simulator, compute_velocities

__all__ = ["Simulator", "compute_velocities"]
