"""Exploring whole routes at the high level: via points.

Gaussian noise on each sub-goal averages out over an episode, so the high level never
tries a route that keeps to one side of a crowd for the whole crossing, and a critic
cannot rate what it has never seen. With via points, a share of the episodes picks, at
its start, a point beside the midpoint of the robot's start and goal (its sideways
distance drawn from a normal distribution); their sub-goals head for it, 5 m at a time,
until the robot is within ``arrive`` of it, and the high actor decides from there on.
The exploring sub-goals go into the high level's memory like any other, so its critic
learns what such a route is worth from its first option to its last.
"""

from __future__ import annotations

import numpy as np

ARRIVE = 1.5  # m from its via point at which a route stops heading for it


class ViaPoints:
    """Per-world via points, in world coordinates (NaN: none, the actor decides)."""

    def __init__(self, num_envs: int, spread: float, share: float, subgoal_radius: float, arrive: float = ARRIVE):
        if not (spread >= 0 and np.isfinite(spread)):
            raise ValueError(f"via point spread must be finite and >= 0, got {spread}")
        if not 0 <= share <= 1:
            raise ValueError(f"via point share must be in [0, 1], got {share}")
        self.spread, self.share, self.subgoal_radius, self.arrive = spread, share, subgoal_radius, arrive
        self.points = np.full((num_envs, 2), np.nan)

    @property
    def active(self) -> bool:
        return self.spread > 0 and self.share > 0

    def steer(self, offsets: np.ndarray, mask: np.ndarray, state: dict[str, np.ndarray],
              rng: np.random.Generator) -> np.ndarray:
        """``offsets`` (B, 2, the high actor's, goal frame) with those of ``mask``'s worlds
        that follow a via point replaced by 5 m (or less) toward it. A world at its
        episode's first step draws whether it follows one, and where. The trainer calls
        it only when ``active``, so runs without via points draw the same random numbers
        as before they existed."""
        out = offsets.copy()
        for i in np.flatnonzero(mask):
            pos, goal = state["robot_pos"][i], state["robot_goal"][i]
            right = sideways(pos, goal)
            if state["steps"][i] == 0:
                follows = rng.random() < self.share
                self.points[i] = (pos + goal) / 2 + rng.normal(0, self.spread) * right if follows else np.nan
            if np.isfinite(self.points[i, 0]) and np.linalg.norm(self.points[i] - pos) < self.arrive:
                self.points[i] = np.nan
            if np.isfinite(self.points[i, 0]):
                out[i] = offset_toward(self.points[i], pos, goal, self.subgoal_radius)
        return out


def sideways(pos: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The unit vector to the robot's right of its line to the goal: the goal frame's +x."""
    ahead = (goal - pos) / np.linalg.norm(goal - pos)
    return np.array([ahead[1], -ahead[0]])


def offset_toward(point: np.ndarray, pos: np.ndarray, goal: np.ndarray, radius: float) -> np.ndarray:
    """The sub-goal offset (goal frame) ``radius`` or less from ``pos`` toward ``point``."""
    right = sideways(pos, goal)
    ahead = np.array([-right[1], right[0]])
    toward = point - pos
    toward = toward * min(1.0, radius / np.linalg.norm(toward))
    return np.array([toward @ right, toward @ ahead])
