"""Starting the high actor from a demonstrated route: a scripted detour, cloned.

On concentric every learned high level stays within a few points of straight through
the centre, where all ten humans cross (README: 0.92-0.95 on test, however it learns),
while a scripted route round the centre does what none of them learns. So a run may
start its high actor as a copy of that route (``TrainConfig.high_demo_via``): sub-goals
5 m at a time toward a via point ``via`` metres to the left of the start-goal midpoint,
until within 1.5 m of it or as near the goal as it, then at the goal; or
(``TrainConfig.high_demo_bearing``, ``BearingRoute``) sub-goals at a bearing off the goal
direction that narrows as the goal nears, which the high level's observation shows all
it depends on. The route goes round the left, or (``TrainConfig.high_demo_side``
``predicted``) round the side that ``PredictedSide`` picks at the episode's start from
the humans in view.

Cloning is DAgger (Ross et al.): the first round's episodes follow the route, each later
round's follow the clone so far, and every option start of every round is labelled with
the route's sub-goal from there; the actor regresses on all labels gathered (on their
mean, or with ``high_demo_loss`` ``absolute`` their median). A clone
trained on the route's states alone has never seen the states its own small errors lead
to. The episodes run on the train stream from seed ``seed * 1_000_000 + 900_000``, after
any the run itself plays, under the run's guard and sub-goal rule, driven by its low
actor. Episode starts labelled alone (``high_demo_starts``) take the seeds after the
rounds': a side decided once per episode gives the rounds one example of the decision
per episode, too few to learn it from.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import torch

from hrlnav.config import DEMO_LOSSES, DEMO_SEEDS, DEMO_SIDES
from hrlnav.evaluate import run_episodes
from hrlnav.explore import ARRIVE, offset_toward
from hrlnav.nets import Actor, vector_of
from hrlnav.policy import Guard, LearnedPolicy, SubgoalRule
from hrlnav.sim import BatchSim

MIN_UPDATES = 200  # per round at least, so that a small demonstration is fitted too
BATCH = 256
STARTS_CHUNK = 1000  # labelled starts reset together
LEARNING_RATE = 3e-4
SEED_OFFSET = 1_000_000 - DEMO_SEEDS  # demonstration episodes start here within the run's train seeds


HORIZON = 22.0  # s of walking that PredictedSide compares (the route takes about 20)
TICK = 0.25  # s between the instants it compares


@dataclasses.dataclass(frozen=True)
class PredictedSide:
    """Which way round the centre: the side whose route keeps farther from the humans in
    view at the episode's start, each predicted to walk straight through the scene's
    centre (the world origin) to its antipode, as the circle scenes place them; left
    unless right keeps farther. Humans beyond the laser's reach are ignored, so the
    choice depends only on what the high actor's first observation shows.

    On concentric's 1,000 val episodes the left route succeeds 0.990, the right 0.981,
    and this choice 0.997; on test 0.986 / 0.988 / 0.994 (README)."""

    reach: float  # m from the robot within which a human's centre is in view
    contact: float  # robot radius plus human radius
    robot_speed: float
    human_speed: float

    @classmethod
    def of_world(cls, config: dict) -> "PredictedSide":
        return cls(float(config["laser_range"]) + float(config["human_radius"]),
                   float(config["robot_radius"]) + float(config["human_radius"]),
                   float(config["robot_v_pref"]), float(config["human_v_pref"]))

    def signs(self, pos: np.ndarray, goal: np.ndarray, humans: np.ndarray, via: float) -> np.ndarray:
        """+1 (left) or -1 (right) per world, from robot positions and goals (B, 2) and
        human positions (B, N, 2)."""
        times = np.arange(0.0, HORIZON, TICK)
        dist = np.linalg.norm(humans, axis=-1, keepdims=True)
        walked = np.minimum(times * self.human_speed, 2 * dist)  # (B, N, T): to the antipode, then still
        walking = humans[:, :, None] - walked[..., None] * (humans / np.maximum(dist, 1e-9))[:, :, None]
        in_view = np.linalg.norm(humans - pos[:, None], axis=-1) < self.reach
        clearance = []
        for sign in (1.0, -1.0):
            robot = _walk_route(pos, goal, via_point(pos, goal, sign * via), times * self.robot_speed)
            gaps = np.linalg.norm(walking - robot[:, None], axis=-1) - self.contact
            clearance.append(np.where(in_view[..., None], gaps, np.inf).min(axis=(1, 2)))
        return np.where(clearance[1] > clearance[0], -1.0, 1.0)


def via_point(pos: np.ndarray, goal: np.ndarray, via: np.ndarray | float) -> np.ndarray:
    """The point ``via`` metres left (negative: right) of the start-goal midpoint, per
    world (B, 2). Batched, unlike ``hrlnav.explore.sideways``, whose norm of one vector
    rounds differently from a batched norm: changing it would change the bits of every
    route label and via point, and so the shipped route file's reproduction."""
    return (pos + goal) / 2 + np.asarray(via)[..., None] * left_of(pos, goal)


def left_of(pos: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The unit vector square left of each world's line from ``pos`` to ``goal`` (B, 2)."""
    ahead = (goal - pos) / np.linalg.norm(goal - pos, axis=-1, keepdims=True)
    return np.stack([-ahead[..., 1], ahead[..., 0]], axis=-1)


def _walk_route(pos: np.ndarray, goal: np.ndarray, point: np.ndarray, walked: np.ndarray) -> np.ndarray:
    """Where a robot is (B, T, 2) after walking ``walked`` metres (T,) from ``pos`` to
    ``point``, then to ``goal``, then standing."""
    first = np.linalg.norm(point - pos, axis=-1, keepdims=True)
    second = np.linalg.norm(goal - point, axis=-1, keepdims=True)
    on_first = pos[:, None] + (point - pos)[:, None] * np.clip(walked / first, 0, 1)[..., None]
    on_second = point[:, None] + (goal - point)[:, None] * np.clip((walked - first) / second, 0, 1)[..., None]
    return np.where((walked < first)[..., None], on_first, on_second)


class _Sides:
    """Which side of its start-goal line each world's route goes round (+1 left, -1
    right): the side ``chooser`` picks at the episode's first step (left without one),
    flipped for a robot that is, at a later option's start, more than ``switch`` metres
    across the line on the other side."""

    def __init__(self, num_envs: int, via: float, chooser: PredictedSide | None, switch: float):
        self.via, self.chooser, self.switch = via, chooser, switch
        self.signs = np.ones(num_envs)
        self.midpoints = np.full((num_envs, 2), np.nan)  # of each world's start and goal
        self.lefts = np.full((num_envs, 2), np.nan)  # unit vectors square left of each start-goal line

    def begin(self, state: dict[str, np.ndarray], starting: np.ndarray) -> None:
        """Chooses the side of the worlds ``starting`` their episodes."""
        pos, goal = state["robot_pos"][starting], state["robot_goal"][starting]
        if self.chooser is not None:
            self.signs[starting] = self.chooser.signs(pos, goal, state["human_pos"][starting], self.via)
        else:
            self.signs[starting] = 1.0
        self.midpoints[starting] = (pos + goal) / 2
        self.lefts[starting] = left_of(pos, goal)

    def flip_far_across(self, pos: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Flips the side of the worlds in ``mask`` whose robots (``pos``, B x 2) are
        more than ``switch`` metres across their line on the other side; returns which."""
        if not math.isfinite(self.switch):
            return np.zeros(len(mask), bool)
        across = self.signs * np.einsum("ij,ij->i", pos - self.midpoints, self.lefts)
        flipped = mask & (across < -self.switch)
        self.signs[flipped] *= -1
        return flipped


class Route:
    """The demonstrated route's sub-goals, per world: toward the via point chosen at the
    episode's first step (left, or the side ``chooser`` picks), then (NaN) straight at
    the goal. At a later option's start, a robot more than ``switch`` metres across its
    start-goal line from the via point goes round its own side instead: DAgger labels
    the states the copy reached, and where the copy went the other way round, a route
    still heading for its first via point would label a crossing back through the
    crowded centre, the opposite of the labels of the same states where the route itself
    chose that side."""

    def __init__(self, num_envs: int, via: float, subgoal_radius: float, chooser: PredictedSide | None = None,
                 switch: float = math.inf):
        self.via, self.subgoal_radius = via, subgoal_radius
        self.sides = _Sides(num_envs, via, chooser, switch)
        self.points = np.full((num_envs, 2), np.nan)

    def offsets(self, state: dict[str, np.ndarray], goal_distance: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """The route's sub-goal offsets (B, 2, goal frame) for the worlds in ``mask``
        (zeros elsewhere)."""
        out = np.zeros((len(mask), 2), np.float32)
        starting = mask & (state["steps"] == 0)
        if starting.any():
            self.sides.begin(state, starting)
            pos, goal = state["robot_pos"][starting], state["robot_goal"][starting]
            self.points[starting] = via_point(pos, goal, self.sides.signs[starting] * self.via)
        flipped = self.sides.flip_far_across(state["robot_pos"], mask & np.isfinite(self.points[:, 0]))
        self.points[flipped] = 2 * self.sides.midpoints[flipped] - self.points[flipped]  # mirrored in the line
        for i in np.flatnonzero(mask):
            pos, goal = state["robot_pos"][i], state["robot_goal"][i]
            point = self.points[i]  # a view: clearing it clears the world's via point
            if np.isfinite(point[0]) and (np.linalg.norm(point - pos) < ARRIVE
                                          or np.linalg.norm(goal - pos) <= np.linalg.norm(goal - point)):
                point[:] = np.nan
            if np.isfinite(point[0]):
                out[i] = offset_toward(point, pos, goal, self.subgoal_radius)
            else:
                out[i] = (0.0, min(float(goal_distance[i]), self.subgoal_radius))
        return out


BEARING_FULL_BEYOND = 16.0  # m from the goal (a concentric start) beyond which the whole bearing applies
BEARING_NONE_WITHIN = 6.0  # m from the goal within which it heads straight at it


class BearingRoute:
    """A route round the centre whose sub-goal depends only on the distance to the goal and
    the side: 5 m (or the goal distance) at ``bearing`` radians off the goal direction,
    the bearing shrinking linearly to nothing between ``BEARING_FULL_BEYOND`` and
    ``BEARING_NONE_WITHIN`` metres from the goal. A via point's sub-goals depend on where
    the robot is across its start-goal line, which the high level's observation (the goal
    distance, the velocity in the goal frame and the laser) does not show; a copy of this
    one need only tell the side, which the robot's own sideways velocity shows once it is
    on its way. The side is chosen at the episode's first step as ``Route``'s is, and a
    robot more than ``switch`` metres across its start-goal line on the other side goes
    round that side from then on."""

    def __init__(self, num_envs: int, bearing: float, via: float, subgoal_radius: float,
                 chooser: PredictedSide | None = None, switch: float = math.inf):
        self.bearing, self.subgoal_radius = bearing, subgoal_radius
        self.sides = _Sides(num_envs, via, chooser, switch)

    def offsets(self, state: dict[str, np.ndarray], goal_distance: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """The route's sub-goal offsets (B, 2, goal frame) for the worlds in ``mask``
        (zeros elsewhere)."""
        starting = mask & (state["steps"] == 0)
        if starting.any():
            self.sides.begin(state, starting)
        self.sides.flip_far_across(state["robot_pos"], mask)
        share = np.clip((goal_distance - BEARING_NONE_WITHIN) / (BEARING_FULL_BEYOND - BEARING_NONE_WITHIN), 0, 1)
        angle = self.bearing * share
        length = np.minimum(goal_distance, self.subgoal_radius)
        signs = self.sides.signs
        out = np.stack([-signs * np.sin(angle) * length, np.cos(angle) * length], axis=-1).astype(np.float32)
        out[~mask] = 0
        return out


class Demonstration(LearnedPolicy):
    """A hierarchy whose options follow the route (``follow_route``) or its own high actor,
    recording each option start's observation and the route's sub-goal from there."""

    def __init__(self, low: Actor, high: Actor, guard: Guard, rule: SubgoalRule, route: Route | BearingRoute,
                 follow_route: bool):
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
                via: float, rounds: int, episodes: int, seed: int, side: str = "left", starts: int = 0,
                switch: float = math.inf, epochs: int = 8, bearing: float = 0.0,
                loss: str = "squared") -> list[Round]:
    """Trains ``high`` in place to follow the route round ``side`` (``DEMO_SIDES``); returns
    each round's record. ``starts`` more episode starts, labelled alone, join the data
    before the first fit; ``switch`` is ``Route``'s; each round's fit passes ``epochs``
    times over all labels gathered so far. A ``bearing`` (degrees, > 0) follows a
    ``BearingRoute`` instead of the via point, ``via`` then only the route that
    ``PredictedSide`` compares. ``loss`` (``DEMO_LOSSES``) is what the fits minimise.
    Uses the global torch generator for minibatch order (the trainer has seeded it)."""
    if side not in DEMO_SIDES:
        raise ValueError(f"the route's side must be one of {DEMO_SIDES}, got {side!r}")
    if loss not in DEMO_LOSSES:
        raise ValueError(f"the imitation's loss must be one of {DEMO_LOSSES}, got {loss!r}")
    first_seed = seed * 1_000_000 + SEED_OFFSET

    def route(sim: BatchSim) -> Route | BearingRoute:
        chooser = PredictedSide.of_world(sim.config) if side == "predicted" else None
        if bearing:
            return BearingRoute(sim.num_envs, math.radians(bearing), via, sim.subgoal_radius, chooser, switch)
        return Route(sim.num_envs, via, sim.subgoal_radius, chooser, switch)

    laser, vector, labels = labelled_starts(scene, {**sim_kwargs, **guard.sim_settings()}, route,
                                            first_seed + rounds * episodes, starts)
    optimizer = torch.optim.Adam(high.parameters(), lr=LEARNING_RATE)
    history = []
    for r in range(rounds):
        sim = BatchSim(scene, min(50, episodes), stream="train", seed=first_seed + r * episodes,
                       **sim_kwargs, **guard.sim_settings())
        demo = Demonstration(low, high, guard, rule, route(sim), follow_route=r == 0)
        outcomes = [e.outcome for e in run_episodes(demo, sim, episodes)]
        laser += demo.laser
        vector += demo.vector
        labels += demo.labels
        fit = _fit(high, optimizer, np.concatenate(laser), np.concatenate(vector), np.concatenate(labels), epochs,
                   loss)
        history.append(Round(r, "route" if r == 0 else "clone", episodes,
                             *(outcomes.count(o) / episodes for o in ("success", "collision", "timeout")),
                             sum(len(x) for x in labels), fit))
    low.train()
    high.train()
    return history


def labelled_starts(scene: str, sim_kwargs: dict, route: Callable[[BatchSim], Route | BearingRoute],
                    first_seed: int, count: int) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """The high level's first observations of ``count`` train-stream episodes from
    ``first_seed`` on, each labelled with ``route``'s first sub-goal there: (laser,
    vector, labels) lists of chunks."""
    laser, vector, labels = [], [], []
    for start in range(first_seed, first_seed + count, STARTS_CHUNK):
        n = min(STARTS_CHUNK, first_seed + count - start)
        sim = BatchSim(scene, n, stream="train", seed=start, **sim_kwargs)
        sim.reset()
        obs = sim.observe()
        labels.append(route(sim).offsets(sim.state(), obs["goal_distance"][:, 0], np.ones(n, bool)))
        laser.append(obs["laser"].copy())
        vector.append(vector_of(obs).numpy())
    return laser, vector, labels


def _fit(high: Actor, optimizer: torch.optim.Optimizer, laser: np.ndarray, vector: np.ndarray,
         labels: np.ndarray, epochs: int, loss: str) -> float:
    """Fits ``high`` to the labels, minimising ``loss``; returns the last epoch's mean
    squared sub-goal error (m^2), whichever the loss, so that fits compare."""
    high.train()
    laser_t, vector_t, labels_t = torch.as_tensor(laser), torch.as_tensor(vector), torch.as_tensor(labels)
    n = len(labels_t)
    for _ in range(max(epochs, math.ceil(MIN_UPDATES / math.ceil(n / BATCH)))):
        total = 0.0
        for batch in torch.randperm(n).split(BATCH):
            error = high(laser_t[batch], vector_t[batch]) - labels_t[batch]
            squared = (error ** 2).sum(1).mean()
            objective = squared if loss == "squared" else error.abs().sum(1).mean()
            optimizer.zero_grad()
            objective.backward()
            optimizer.step()
            total += squared.item() * len(batch)
    high.eval()
    return total / n
