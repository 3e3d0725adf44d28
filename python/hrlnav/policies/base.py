"""The policy interface that every harness drives, and how a hierarchy's sub-goals
become options.

A policy acts on all B envs at once. The harness (evaluation, rendering) calls
``begin_options`` for the envs whose option must be (re)planned: at an episode's start
and after an option ends. Hierarchical policies set sub-goals there; flat ones do
nothing, so their sub-goal stays the final goal. Then ``act`` returns each env's
preferred velocity in its observation frame (+y toward its sub-goal).

The ORCA protection between a policy and the world is part of the robot, so each policy
carries its ``Guard`` and every harness runs it under that guard: a policy trained with
a 0.2 m safety margin is evaluated with it, and one trained without protection (the
ablation) is evaluated without.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Protocol

import numpy as np

from hrlnav.sim.batch import BatchSim
from hrlnav.sim.guard import Guard

if TYPE_CHECKING:
    from hrlnav.hrl.config import TrainConfig


@dataclasses.dataclass(frozen=True)
class SubgoalRule:
    """How a hierarchical policy turns its high actor's offsets into options, the same
    in training and at evaluation: ``paced`` (``TrainConfig.high.subgoal_pace``),
    ``goal_snap_distance`` (``TrainConfig.high.goal_snap_distance``) and, at evaluation
    only, ``opening_distance``, ``opening_wait`` and ``opening_time`` (``TrainConfig.high``'s)."""

    paced: bool = True
    goal_snap_distance: float = 2.0
    opening_distance: float = 0.0
    opening_wait: float = 0.0
    opening_time: float = 0.0

    @classmethod
    def of_config(cls, config: TrainConfig) -> SubgoalRule:
        high = config.high
        return cls(
            paced=high.subgoal_pace,
            goal_snap_distance=high.goal_snap_distance,
            opening_distance=high.opening_distance,
            opening_wait=high.opening_wait,
            opening_time=high.opening_time,
        )

    def options(
        self,
        offsets: np.ndarray,
        goal_distance: np.ndarray,
        subgoal_radius: float,
        start_distance: np.ndarray | None = None,
        time: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(sub-goal offsets in the goal frame, speed caps as shares of ``v_pref``) for
        new options from the high actor's ``offsets``: the goal itself, at full pace,
        where it is within ``goal_snap_distance``, or, with an ``opening_distance``,
        where it is that much nearer than at the episode's start (``start_distance``), or,
        with an ``opening_time``, where the episode has run that long (``time``, s)."""
        offsets = offsets.copy()
        near = goal_distance <= self.goal_snap_distance
        if self.opening_distance > 0:
            if start_distance is None:
                raise ValueError("an opening_distance needs each episode's start_distance to the goal")
            near |= start_distance - goal_distance >= self.opening_distance
        if self.opening_time > 0:
            if time is None:
                raise ValueError("an opening_time needs each episode's time")
            near |= time >= self.opening_time
        offsets[near, 0] = 0.0
        offsets[near, 1] = np.minimum(goal_distance[near], subgoal_radius)
        if not self.paced:
            return offsets, np.ones(len(offsets), np.float32)
        return offsets, option_pace(offsets, goal_distance, subgoal_radius)


def option_pace(offsets: np.ndarray, goal_distance: np.ndarray, subgoal_radius: float) -> np.ndarray:
    """Each new option's speed cap as a share of ``v_pref`` (``TrainConfig.high.subgoal_pace``):
    the sub-goal's distance over the distance the option could usefully cover, the
    sub-goal disc's radius or the goal's distance when that is nearer. The high actor's
    straight-at-the-goal start gives 1, full speed."""
    reachable = np.maximum(np.minimum(subgoal_radius, goal_distance), 1e-6)
    return np.minimum(np.linalg.norm(offsets, axis=1) / reachable, 1.0).astype(np.float32)


class Policy(Protocol):
    """What the evaluation harness drives."""

    name: str
    guard: Guard

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        """Plans new options for the envs in ``mask`` (bool (B,))."""

    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Preferred velocities, float32 (B, 2), in each env's observation frame."""


def replan_mask(terminated: np.ndarray, truncated: np.ndarray, info: dict) -> np.ndarray:
    """The envs whose next option must be planned after a step: those that began a new
    episode (NEXT_STEP autoreset) and those whose option ended mid-episode. An option
    that ended with its episode is not replanned: the autoreset comes first."""
    return (info["event"] == "reset") | (info["option"]["done"] & ~(terminated | truncated))
