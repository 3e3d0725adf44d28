"""Starting the high actor from a demonstrated route: a scripted detour, cloned.

On concentric every learned high level stays within a few points of straight through
the centre, where all ten humans cross (README: 0.92-0.95 on test, however it learns),
while a scripted route round the centre does what none of them learns. So a run may
start its high actor as a copy of that route (``TrainConfig.high_demo_via``): sub-goals
5 m at a time toward a via point ``via`` metres to the left of the start-goal midpoint,
until within 1.5 m of it or as near the goal as it, then at the goal.

Cloning is DAgger (Ross et al.): the first round's episodes follow the route, each later
round's follow the clone so far, and every option start of every round is labelled with
the route's sub-goal from there; the actor regresses on all labels gathered. A clone
trained on the route's states alone has never seen the states its own small errors lead
to. The episodes run on the train stream from seed ``seed * 1_000_000 + 900_000``, after
any the run itself plays, under the run's guard and sub-goal rule, driven by its low
actor.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import torch

from hrlnav.evaluate import run_episodes
from hrlnav.explore import ARRIVE, offset_toward, sideways
from hrlnav.nets import Actor, vector_of
from hrlnav.policy import Guard, LearnedPolicy, SubgoalRule
from hrlnav.sim import BatchSim

EPOCHS = 8  # passes over all labels gathered so far, per round...
MIN_UPDATES = 200  # ...or more, so that a small demonstration is fitted too
BATCH = 256
LEARNING_RATE = 3e-4
SEED_OFFSET = 900_000  # demonstration episodes start here within the run's train seeds


class Route:
    """The demonstrated route's sub-goals, per world: toward the via point chosen at the
    episode's first step, then (NaN) straight at the goal."""

    def __init__(self, num_envs: int, via: float, subgoal_radius: float):
        self.via, self.subgoal_radius = via, subgoal_radius
        self.points = np.full((num_envs, 2), np.nan)

    def offsets(self, state: dict[str, np.ndarray], goal_distance: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """The route's sub-goal offsets (B, 2, goal frame) for the worlds in ``mask``
        (zeros elsewhere)."""
        out = np.zeros((len(mask), 2), np.float32)
        for i in np.flatnonzero(mask):
            pos, goal = state["robot_pos"][i], state["robot_goal"][i]
            if state["steps"][i] == 0:
                self.points[i] = (pos + goal) / 2 - self.via * sideways(pos, goal)
            point = self.points[i]  # a view: clearing it clears the world's via point
            if np.isfinite(point[0]) and (np.linalg.norm(point - pos) < ARRIVE
                                          or np.linalg.norm(goal - pos) <= np.linalg.norm(goal - point)):
                point[:] = np.nan
            if np.isfinite(point[0]):
                out[i] = offset_toward(point, pos, goal, self.subgoal_radius)
            else:
                out[i] = (0.0, min(float(goal_distance[i]), self.subgoal_radius))
        return out


class Demonstration(LearnedPolicy):
    """A hierarchy whose options follow the route (``follow_route``) or its own high actor,
    recording each option start's observation and the route's sub-goal from there."""

    def __init__(self, low: Actor, high: Actor, guard: Guard, rule: SubgoalRule, route: Route, follow_route: bool):
        super().__init__(low, high, "demo", guard, rule)
        self.route, self.follow_route = route, follow_route
        self.laser: list[np.ndarray] = []
        self.vector: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []

    def offsets(self, sim: BatchSim, obs: dict[str, np.ndarray], mask: np.ndarray) -> np.ndarray:
        labels = self.route.offsets(sim.state(), obs["goal_distance"][:, 0], mask)
        self.laser.append(obs["laser"][mask].copy())
        self.vector.append(vector_of(obs).numpy()[mask])
        self.labels.append(labels[mask])
        return labels if self.follow_route else super().offsets(sim, obs, mask)


@dataclasses.dataclass(frozen=True)
class Round:
    """One round of cloning: who drove its episodes, how they ended, and the fit after it."""

    number: int
    driver: str  # "route" or "clone"
    episodes: int
    success: float
    collision: float
    timeout: float
    labels: int  # gathered so far
    fit_loss: float  # mean squared sub-goal error (m^2) over them, last epoch


def clone_route(high: Actor, low: Actor, guard: Guard, rule: SubgoalRule, *, scene: str, sim_kwargs: dict,
                via: float, rounds: int, episodes: int, seed: int) -> list[Round]:
    """Trains ``high`` in place to follow the route; returns each round's record. Uses the
    global torch generator for minibatch order (the trainer has seeded it)."""
    laser: list[np.ndarray] = []
    vector: list[np.ndarray] = []
    labels: list[np.ndarray] = []
    optimizer = torch.optim.Adam(high.parameters(), lr=LEARNING_RATE)
    history = []
    for r in range(rounds):
        sim = BatchSim(scene, min(50, episodes), stream="train", seed=seed * 1_000_000 + SEED_OFFSET + r * episodes,
                       **sim_kwargs, **guard.sim_settings())
        demo = Demonstration(low, high, guard, rule, Route(sim.num_envs, via, sim.subgoal_radius),
                             follow_route=r == 0)
        outcomes = [e.outcome for e in run_episodes(demo, sim, episodes)]
        laser += demo.laser
        vector += demo.vector
        labels += demo.labels
        loss = _fit(high, optimizer, np.concatenate(laser), np.concatenate(vector), np.concatenate(labels))
        history.append(Round(r, "route" if r == 0 else "clone", episodes,
                             *(outcomes.count(o) / episodes for o in ("success", "collision", "timeout")),
                             sum(len(x) for x in labels), loss))
    low.train()
    high.train()
    return history


def _fit(high: Actor, optimizer: torch.optim.Optimizer, laser: np.ndarray, vector: np.ndarray,
         labels: np.ndarray) -> float:
    high.train()
    laser_t, vector_t, labels_t = torch.as_tensor(laser), torch.as_tensor(vector), torch.as_tensor(labels)
    n = len(labels_t)
    for _ in range(max(EPOCHS, math.ceil(MIN_UPDATES / math.ceil(n / BATCH)))):
        total = 0.0
        for batch in torch.randperm(n).split(BATCH):
            loss = ((high(laser_t[batch], vector_t[batch]) - labels_t[batch]) ** 2).sum(1).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(batch)
    high.eval()
    return total / n
