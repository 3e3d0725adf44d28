"""Scripted routes round the scene's centre, and ``hrlnav clone-route``: a high actor
that copies one.

The routes are a baseline of their own, hand-made for concentric: sub-goals 5 m at a time
toward a via point ``via`` metres to the left of the start-goal midpoint, until within
``ARRIVE`` of it or as near the goal as it, then at the goal (``Route``); or sub-goals at
a bearing off the goal direction that narrows as the goal nears (``BearingRoute``), which
depend only on what the high level's observation shows. A route goes round the left, or
round the side that ``PredictedSide`` picks at the episode's start from the humans in
view. Why a route at all, and how the copy compares with what DDPG learns:
docs/design.md and docs/experiments.md.

``hrlnav clone-route`` (``clone``) copies a route into the high actor of an existing
hierarchy (``RouteConfig.run.start``) by DAgger (Ross et al.): the first round's
episodes follow the route, each later round's follow the copy so far, and every option
start of every round is labelled with the route's sub-goal from there; the actor
regresses on all labels gathered (on their mean, or with ``route.loss`` ``absolute``
their median). A copy trained on the route's states alone has never seen the states its
own small errors lead to. The episodes run on the train stream from seed ``seed *
1_000_000 + 900_000`` under the run's guard and sub-goal rule, driven by the start's low
actor. Episode starts labelled alone (``route.starts``) take the seeds after the
rounds': a side decided once per episode gives the rounds one example of the decision
per episode, too few to learn it from. Then one validation, and the copy is the run's
``best.pt``.

The command runs no DDPG after the copy. ``hrlnav train --high-demo-via`` (before this
command, tag ``archive/concentric-experiments``) went on with 25,000 DDPG steps of the
high level; they only lowered the validation, so the shipped ``concentric-route.pt`` is
the copy as validated right after cloning, which is what this command writes, bit for bit
on the same machine and torch build.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrlnav.atomic import write_atomic
from hrlnav.hrl import checkpoint
from hrlnav.hrl.config import (
    RANGES,
    SCENES,
    WORLD_RANGES,
    Guard,
    High,
    Range,
    Run,
    Sectioned,
    TrainConfig,
    World,
    is_nested,
)
from hrlnav.hrl.nets import Actor, vector_of
from hrlnav.policies import LearnedPolicy, SubgoalRule
from hrlnav.policies.harness import run_episodes
from hrlnav.policies.learned import actors_payload
from hrlnav.sim.batch import BatchSim

DEMO_SEEDS = 100_000  # train seeds of a run set aside for the route's episodes, after its own 900,000
DEMO_SIDES = ("left", "predicted")  # the values of route.side
DEMO_LOSSES = ("squared", "absolute")  # the values of route.loss
MIN_UPDATES = 200  # per round at least, so that a small demonstration is fitted too
BATCH = 256
STARTS_CHUNK = 1000  # labelled starts reset together
LEARNING_RATE = 3e-4
SEED_OFFSET = 1_000_000 - DEMO_SEEDS  # demonstration episodes start here within the run's train seeds
ARRIVE = 1.5  # m from its via point at which a route stops heading for it


# -- the command's config -----------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Rule:
    """How the copy's offsets become options (``TrainConfig.high``'s fields of that name)."""

    subgoal_pace: bool = False
    """The sub-goal's distance also caps the low level's speed (``policy.option_pace``)."""
    goal_snap_distance: float = 6.0
    """An option starting nearer the goal than this (m) aims at the goal itself (0: never)."""


@dataclasses.dataclass(frozen=True)
class Demo:
    """The route and its DAgger rounds."""

    via: float = 6.0
    """Metres left (or right) of the start-goal midpoint of the route's via point."""
    side: str = "predicted"
    """``left``, always, or ``predicted``: per episode by ``PredictedSide``."""
    starts: int = 80_000
    """Episode starts labelled with the route's first sub-goal alone, before the first fit."""
    switch: float = 2.0
    """M across the start-goal line on the other side at which the route goes that way (inf: never)."""
    bearing: float = 50.0
    """Degrees off the goal direction of a ``BearingRoute`` (0: the via point's ``Route``)."""
    loss: str = "absolute"
    """What the fits minimise: ``squared`` distance or ``absolute`` error per coordinate."""
    rounds: int = 6
    """DAgger rounds: the first follows the route, each later one the copy so far."""
    episodes: int = 2000
    """Train-stream episodes per round."""
    epochs: int = 8
    """Passes over all sub-goals gathered so far in each round's fit."""


@dataclasses.dataclass(frozen=True)
class Start:
    """Where the copy starts and how it is seeded and validated."""

    start: str = "python/hrlnav/policies/concentric-hrl.pt"
    """Policy file or checkpoint whose actors the copy starts from (its low actor drives)."""
    seed: int = 0
    """Seeds torch (minibatch order) and the train-stream seeds of the route's episodes."""
    torch_threads: int = 0
    """CPU threads for torch (0: every core this process may use; the run saves the number)."""
    val_episodes: int = 500
    """Episodes of the val stream that validate the copy."""


ROUTE_RANGES: dict[str, Range] = {
    **{
        name: RANGES[name]
        for name in (
            *WORLD_RANGES,
            "guard.orca_safety_margin",
            "guard.orca_imminent_horizon",
            "high.goal_snap_distance",
        )
    },
    "route.via": Range(0, low_open=True),
    "route.starts": Range(0),
    "route.switch": Range(0, finite=False, note=" (inf: never)"),
    "route.bearing": Range(0, 90, high_open=True, note=" degrees"),
    "route.rounds": Range(1),
    "route.episodes": Range(1),  # with starts, bounded by DEMO_SEEDS: check_rules
    "route.epochs": Range(1, 1000),
    **{"run." + name: RANGES["run." + name] for name in ("seed", "torch_threads", "val_episodes")},
}
ROUTE_CHOICES = {"world.scene": SCENES, "route.side": DEMO_SIDES, "route.loss": DEMO_LOSSES}


@dataclasses.dataclass(frozen=True)
class RouteConfig(Sectioned):
    """``hrlnav clone-route``'s settings, sections ``[world]``, ``[guard]``, ``[high]``,
    ``[route]``, ``[run]``; each field's flag is its own name (``--rounds``)."""

    RANGES = ROUTE_RANGES
    CHOICES = ROUTE_CHOICES

    world: World = dataclasses.field(default_factory=lambda: World(scene="concentric"))
    guard: Guard = dataclasses.field(default_factory=Guard)
    high: Rule = dataclasses.field(default_factory=Rule)
    route: Demo = dataclasses.field(default_factory=Demo)
    run: Start = dataclasses.field(default_factory=Start)

    def check_rules(self) -> None:
        r = self.route
        seeds = r.rounds * r.episodes + r.starts
        if seeds > DEMO_SEEDS:
            raise ValueError(
                f"route.rounds * route.episodes + route.starts must be <= {DEMO_SEEDS:,} (the "
                f"demonstration's share of the run's train seeds), got {seeds:,}"
            )

    def train_config(self) -> TrainConfig:
        """The ``TrainConfig`` the copy's policy file carries: what evaluation reads of it
        (world, guard, sub-goal rule, policy ``hrl``) and the seed; the rest default."""
        return TrainConfig(
            world=self.world,
            guard=self.guard,
            high=High(subgoal_pace=self.high.subgoal_pace, goal_snap_distance=self.high.goal_snap_distance),
            run=Run(
                policy="hrl",
                seed=self.run.seed,
                torch_threads=self.run.torch_threads,
                val_episodes=self.run.val_episodes,
            ),
        )

    @classmethod
    def of_saved(cls, values: dict[str, Any], source: str) -> RouteConfig:
        """A copy's saved settings: nested, or the flat ``TrainConfig`` of a run of
        ``hrlnav train --high-demo-via`` (``LEGACY_NAMES``; its other settings ignored)."""
        if is_nested(values, cls):
            return cls().updated(values, source)
        return cls().updated({LEGACY_NAMES[k]: v for k, v in values.items() if k in LEGACY_NAMES}, source)


#: ``section.field`` by the flat ``TrainConfig`` name a route run of ``hrlnav train`` saved it under.
LEGACY_NAMES = {
    **{"high_demo_" + f.name: "route." + f.name for f in dataclasses.fields(Demo)},
    "init_actors": "run.start",
    "scene": "world.scene",
    "size": "world.size",
    "robot_visible": "world.robot_visible",
    **{f.name: "guard." + f.name for f in dataclasses.fields(Guard)},
    "subgoal_pace": "high.subgoal_pace",
    "goal_snap_distance": "high.goal_snap_distance",
    "seed": "run.seed",
    "torch_threads": "run.torch_threads",
    "val_episodes": "run.val_episodes",
}

# What a clone-route run folder holds.
RUN_FILES = ("config.toml", "demo.csv", "best.pt", "provenance.json")


# -- the routes ----------------------------------------------------------------------------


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


HORIZON = 22.0  # s of walking that PredictedSide compares (the route takes about 20)
TICK = 0.25  # s between the instants it compares


@dataclasses.dataclass(frozen=True)
class PredictedSide:
    """Which way round the centre: the side whose route keeps farther from the humans in
    view at the episode's start, each predicted to walk straight through the scene's
    centre (the world origin) to its antipode, as the circle scenes place them; left
    unless right keeps farther. Humans beyond the laser's reach are ignored, so the
    choice depends only on what the high actor's first observation shows (how it compares
    with always left: docs/experiments.md)."""

    reach: float  # m from the robot within which a human's centre is in view
    contact: float  # robot radius plus human radius
    robot_speed: float
    human_speed: float

    @classmethod
    def of_world(cls, config: dict) -> PredictedSide:
        return cls(
            float(config["laser_range"]) + float(config["human_radius"]),
            float(config["robot_radius"]) + float(config["human_radius"]),
            float(config["robot_v_pref"]),
            float(config["human_v_pref"]),
        )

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
    world (B, 2). Batched, unlike ``sideways``, whose norm of one vector rounds
    differently from a batched norm: changing either would change the bits of every
    route label, and so the shipped route file's reproduction."""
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

    def __init__(
        self,
        num_envs: int,
        via: float,
        subgoal_radius: float,
        chooser: PredictedSide | None = None,
        switch: float = math.inf,
    ):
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
            if np.isfinite(point[0]) and (
                np.linalg.norm(point - pos) < ARRIVE or np.linalg.norm(goal - pos) <= np.linalg.norm(goal - point)
            ):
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

    def __init__(
        self,
        num_envs: int,
        bearing: float,
        via: float,
        subgoal_radius: float,
        chooser: PredictedSide | None = None,
        switch: float = math.inf,
    ):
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

    def __init__(
        self, low: Actor, high: Actor, guard: Guard, rule: SubgoalRule, route: Route | BearingRoute, follow_route: bool
    ):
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


def clone_route(
    high: Actor,
    low: Actor,
    guard: Guard,
    rule: SubgoalRule,
    *,
    scene: str,
    sim_kwargs: dict,
    via: float,
    rounds: int,
    episodes: int,
    seed: int,
    side: str = "left",
    starts: int = 0,
    switch: float = math.inf,
    epochs: int = 8,
    bearing: float = 0.0,
    loss: str = "squared",
) -> list[Round]:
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

    laser, vector, labels = labelled_starts(
        scene, {**sim_kwargs, **guard.sim_settings()}, route, first_seed + rounds * episodes, starts
    )
    optimizer = torch.optim.Adam(high.parameters(), lr=LEARNING_RATE)
    history = []
    for r in range(rounds):
        sim = BatchSim(
            scene,
            min(50, episodes),
            stream="train",
            seed=first_seed + r * episodes,
            **sim_kwargs,
            **guard.sim_settings(),
        )
        demo = Demonstration(low, high, guard, rule, route(sim), follow_route=r == 0)
        outcomes = [e.outcome for e in run_episodes(demo, sim, episodes)]
        laser += demo.laser
        vector += demo.vector
        labels += demo.labels
        fit = _fit(high, optimizer, np.concatenate(laser), np.concatenate(vector), np.concatenate(labels), epochs, loss)
        history.append(
            Round(
                r,
                "route" if r == 0 else "clone",
                episodes,
                outcomes.count("success") / episodes,
                outcomes.count("collision") / episodes,
                outcomes.count("timeout") / episodes,
                sum(len(x) for x in labels),
                fit,
            )
        )
    low.train()
    high.train()
    return history


def labelled_starts(
    scene: str, sim_kwargs: dict, route: Callable[[BatchSim], Route | BearingRoute], first_seed: int, count: int
) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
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


def _fit(
    high: Actor,
    optimizer: torch.optim.Optimizer,
    laser: np.ndarray,
    vector: np.ndarray,
    labels: np.ndarray,
    epochs: int,
    loss: str,
) -> float:
    """Fits ``high`` to the labels, minimising ``loss``; returns the last epoch's mean
    squared sub-goal error (m^2), whichever the loss, so that fits compare."""
    high.train()
    laser_t, vector_t, labels_t = torch.as_tensor(laser), torch.as_tensor(vector), torch.as_tensor(labels)
    n = len(labels_t)
    for _ in range(max(epochs, math.ceil(MIN_UPDATES / math.ceil(n / BATCH)))):
        total = 0.0
        for batch in torch.randperm(n).split(BATCH):
            error = high(laser_t[batch], vector_t[batch]) - labels_t[batch]
            squared = (error**2).sum(1).mean()
            objective = squared if loss == "squared" else error.abs().sum(1).mean()
            optimizer.zero_grad()
            objective.backward()
            optimizer.step()
            total += squared.item() * len(batch)
    high.eval()
    return total / n


# -- the command ---------------------------------------------------------------------------


def clone(config: RouteConfig, out: Path) -> list[Round]:
    """``hrlnav clone-route``: copies the route into the high actor of ``config.run.start``
    (its low actor kept), validates the copy and writes the run folder ``out``:
    ``config.toml``, ``demo.csv`` (each round, the validation on the last) and ``best.pt``
    (the actors, a ``TrainConfig`` for evaluation, ``RouteConfig.train_config``, and these
    settings under ``route``), ready for ``hrlnav export`` and ``hrlnav eval --checkpoint``.
    Torch is seeded and the trainer's networks made (``hrlnav.hrl.trainer.make_networks``,
    as wide as the start's) with the generator untouched by loading the start, as
    ``hrlnav train`` did, so it draws the minibatches that run drew."""
    from hrlnav.hrl.trainer import make_networks, validate
    from hrlnav.runs import claim_run_folder, with_threads_resolved, write_run_config

    config.validate()
    config = with_threads_resolved(config)
    out = Path(out)
    claim_run_folder(out, "new", RUN_FILES)
    out.mkdir(parents=True, exist_ok=True)
    write_run_config(out, config.to_toml(), 0)
    c, w = config, config.world
    torch.set_num_threads(c.run.torch_threads)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(c.run.seed)
    sim = BatchSim(w.scene, 1, **w.sim_settings(), **c.guard.sim_settings())
    v_pref, laser_range, subgoal_radius = (
        float(sim.config["robot_v_pref"]),
        float(sim.config["laser_range"]),
        sim.subgoal_radius,
    )
    with torch.random.fork_rng(devices=[]):  # loading builds actors; the copy's own must draw as before
        start = LearnedPolicy.load(Path(c.run.start))
    nets = make_networks(laser_range, v_pref, subgoal_radius, start.low.width, start.low.kernels)
    low, high = nets["actor"], nets["high_actor"]
    assert isinstance(low, Actor) and isinstance(high, Actor)
    low.load_state_dict(start.low.state_dict())
    if start.high is not None:  # a mono start: the high actor starts fresh
        high.load_state_dict(start.high.state_dict())
    rule = SubgoalRule(c.high.subgoal_pace, c.high.goal_snap_distance)
    r = c.route
    rounds = clone_route(
        high,
        low,
        c.guard,
        rule,
        scene=w.scene,
        sim_kwargs=w.sim_settings(),
        via=r.via,
        rounds=r.rounds,
        episodes=r.episodes,
        seed=c.run.seed,
        side=r.side,
        starts=r.starts,
        switch=r.switch,
        epochs=r.epochs,
        bearing=r.bearing,
        loss=r.loss,
    )
    val = validate(LearnedPolicy(low, high, "hrl", c.guard, rule), w, c.run.val_episodes).success
    actors = actors_payload(low, high, laser_range, v_pref, subgoal_radius)
    checkpoint.save(
        {
            "config": c.train_config().as_dict(),
            "route": c.as_dict(),
            "actors": actors,
            "val_success": val,
            "env_steps": 0,
        },
        out / "best.pt",
    )

    def write(tmp: str) -> None:
        with open(tmp, "w", newline="") as f:
            log = csv.DictWriter(f, fieldnames=[f.name for f in dataclasses.fields(Round)] + ["val_success"])
            log.writeheader()
            for one in rounds:
                log.writerow({**dataclasses.asdict(one), "val_success": val if one is rounds[-1] else None})

    write_atomic(out / "demo.csv", write)
    for one in rounds:
        print(
            f"route demo round {one.number} ({one.driver} drove {one.episodes} episodes): success "
            f"{one.success:.3f}  collision {one.collision:.3f}  timeout {one.timeout:.3f}  fit "
            f"{one.fit_loss:.4f} m^2 over {one.labels} sub-goals",
            file=sys.stderr,
        )
    print(f"route copied: val success {val:.3f}", file=sys.stderr)
    return rounds
