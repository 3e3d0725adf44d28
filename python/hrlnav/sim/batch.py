"""``BatchSim``: B crowd-navigation worlds stepped together by the Rust simulator.

The world, scenes, observation and rewards are the spec's (``crowdsim`` implements
them); this module only names things the Python way. A step crosses into Rust once for
all B envs, with the GIL released, and renders straight into numpy buffers that are
reused from step to step.
"""

from __future__ import annotations

import difflib
from typing import Any

import numpy as np

from hrlnav import _sim

#: Names of the per-env event codes in ``info["event"]``, as the simulator defines them.
EVENT_NAMES = np.array(_sim.EVENT_NAMES)

#: Columns of ``Batch.metrics()``, the per-episode metrics in ``info["episode"]``.
METRIC_NAMES: tuple[str, ...] = _sim.METRIC_NAMES

#: Every scene and world parameter ``BatchSim`` accepts by keyword (SPEC sections 1-4).
CONFIG_FIELDS: tuple[str, ...] = tuple(_sim.config_fields())

STREAMS = ("train", "val", "test")

#: Every scene, in the simulator's order: SPEC's four, then the obstacle scenes.
SCENES: tuple[str, ...] = _sim.SCENES


def _observation(laser: np.ndarray, vector: np.ndarray) -> dict[str, np.ndarray]:
    """The observation dict: the laser and named views of the (B, 5) vector part."""
    return {"laser": laser, "target": vector[:, 0:2], "velocity": vector[:, 2:4], "goal_distance": vector[:, 4:5]}


def _check_overrides(overrides: dict[str, Any]) -> None:
    for name in overrides:
        if name not in CONFIG_FIELDS:
            close = difflib.get_close_matches(name, CONFIG_FIELDS, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else f"; known: {', '.join(CONFIG_FIELDS)}"
            raise TypeError(f"unknown scene or world parameter {name!r}{hint}")


class BatchSim:
    """B worlds of one scene, stepped in lock step.

    Args:
        scene: one of ``SCENES``: SPEC's ``"squeeze"``, ``"circle"``, ``"square"``,
            ``"concentric"``, or the obstacle scenes ``"crossing"``, ``"doorway"``,
            ``"pillars"`` (docs/worlds.md).
        num_envs: B, at least 1.
        size: circle diameter or square side in metres (concentric's robot circle is
            twice this).
        humans: number of humans; None takes the scene's (1, 5, 5, 10).
        robot_visible: whether humans see the robot as an ORCA neighbour.
        protect: whether the robot's executed velocity is ORCA's answer to the action.
        stream: ``"train"``, ``"val"`` or ``"test"``: disjoint scenario families.
        seed: env i's first episode is seed ``seed + i``; autoresets take the next
            unused seeds in env order.
        **overrides: any other field of ``CONFIG_FIELDS`` by name (``laser_range``,
            ``time_limit``, ``orca_responsibility``, ``goal_weight``, ...); None selects
            a field's rule where it has one (``time_limit``: 25 s per 8 m of size).
            ``obstacles`` takes a list of polygons, each a closed ring of ``[x, y]``
            vertices (the first again at the end); None keeps the scene's own.

    Observations are dicts of float32 arrays: ``laser`` (B, 9, 360) (6 history frames
    oldest first, then 3 predicted; beam 0 along +y, counter-clockwise), ``target``
    (B, 2) the frame's target in local coordinates, ``velocity`` (B, 2) the robot's
    velocity in local coordinates, ``goal_distance`` (B, 1). After ``step``, +y points
    at each env's sub-goal (the final goal until ``set_subgoals``): the low level's
    frame. ``observe`` renders other frames.

    Buffers: the arrays returned by ``reset``, ``step`` and ``set_subgoals`` (observation,
    reward, flags, info arrays) are views of buffers that the next of these calls
    overwrites; ``.copy()`` what you keep. ``observe`` and ``state`` return fresh arrays.

    Autoreset (``metadata["autoreset_mode"] == "NextStep"``, Gymnasium's NEXT_STEP):
    the step that ends an episode returns its last observation and flags; the next
    step ignores that env's action, starts its next episode and reports event
    ``"reset"`` with reward 0.
    """

    metadata = {"autoreset_mode": "NextStep"}

    def __init__(
        self,
        scene: str,
        num_envs: int,
        *,
        size: float = 8.0,
        humans: int | None = None,
        robot_visible: bool = False,
        protect: bool = True,
        stream: str = "train",
        seed: int = 0,
        **overrides: Any,
    ) -> None:
        _check_overrides(overrides)
        if "orca_protection" in overrides:
            raise TypeError("pass protect= instead of orca_protection=")
        # The binding checks every argument's type and range and names it in the error.
        fields: dict[str, Any] = {"size": size, "robot_visible": robot_visible, "orca_protection": protect}
        if humans is not None:
            fields["humans"] = humans
        fields.update(overrides)
        self._batch = _sim.Batch(scene, num_envs, stream=stream, seed=seed, overrides=fields)
        # Fixed for the batch's life; policies read it every step, so it crosses once.
        self._config: dict[str, Any] = self._batch.config()
        self.scene = scene
        self.num_envs = self._batch.num_envs
        self.seed = int(self._batch.seeds()[0])
        self.stream = stream
        self._started = False
        self._obs = _observation(self._batch.laser, self._batch.vector)
        option_values = self._batch.option_values
        self._option = {
            "done": self._batch.option_done,
            **{name: option_values[:, k] for k, name in enumerate(_sim.OPTION_VALUE_NAMES)},
            "length": self._batch.option_length,
        }

    @property
    def num_humans(self) -> int:
        """Humans per env."""
        return self._batch.num_humans

    @property
    def obstacles(self) -> list[np.ndarray]:
        """The worlds' obstacle polygons, each (K, 2) float64, counter-clockwise, without
        the closing vertex: the config's, or the scene's own (none in SPEC's scenes)."""
        return self._batch.obstacles()

    @property
    def max_steps(self) -> int:
        """Steps after which an episode times out: ``time_limit / dt``, as the world settles
        the division's rounding."""
        return self._batch.max_steps

    @property
    def subgoal_radius(self) -> float:
        """Radius of the disc sub-goal offsets are clamped to: ``option_steps * dt *
        robot_v_pref``, 5 m by default."""
        return self._batch.subgoal_radius

    @property
    def next_seed(self) -> int:
        """The seed the next autoreset will take."""
        return self._batch.next_seed

    def metrics(self) -> dict[str, np.ndarray]:
        """Each env's current episode metrics so far (final ones right after the step that
        ended it): fresh (B,) arrays named as ``info["episode"]``. ``min_distance`` is
        +inf while no human has been measured (a world without humans, or an episode
        before its first step): the minimum over nothing."""
        m = self._batch.metrics()
        out = {name: m[:, k] for k, name in enumerate(METRIC_NAMES)}
        out["outcome"] = EVENT_NAMES[m[:, 0].astype(np.int64)]
        return out

    @property
    def config(self) -> dict[str, Any]:
        """Every scene and world parameter in force (None: the field's rule applies); a
        fresh dict."""
        return dict(self._config)

    def reset(self, seeds: Any = None) -> dict[str, np.ndarray]:
        """Starts every env's episode over: env i at ``seeds[i]`` (ints >= 0, shape (B,)),
        or at ``seed + i`` when None. Autoresets continue after the largest seed."""
        if seeds is None:
            seeds = np.arange(self.seed, self.seed + self.num_envs, dtype=np.uint64)
        else:
            raw = np.asarray(seeds)
            if raw.dtype.kind not in "iu":
                raise TypeError(f"seeds must be integers, got dtype {raw.dtype}")
            if raw.shape != (self.num_envs,):
                raise ValueError(f"seeds must have shape ({self.num_envs},), got {raw.shape}")
            if (raw < 0).any():
                raise ValueError(f"seeds must be >= 0, got {raw.min()}")
            seeds = raw.astype(np.uint64)
        self._batch.reset([int(s) for s in seeds])
        self._started = True
        return self._obs

    def step(self, actions: Any, *, local: bool = False):
        """Steps every env.

        Args:
            actions: float32 (B, 2): the robot's preferred velocity in the world frame
                (clipped to ``robot_v_pref``); with ``local=True``, in each env's
                observation frame (+y toward its sub-goal).

        Returns:
            ``(obs, reward, terminated, truncated, info)``: reward is the low-level
            reward for the current sub-goal; terminated means success or collision,
            truncated a timeout. ``info["event"]`` names each env's event;
            ``info["option"]`` holds the high-level reward components of options that
            ended this step (valid where ``info["option"]["done"]``);
            ``info["episode"]`` the metrics of episodes that ended this step (valid where
            ``info["_episode"]``).
        """
        if not self._started:
            raise ValueError("step() called before reset(): call reset() first")
        self._batch.step(actions, local=local)
        return self._obs, self._batch.reward, self._batch.terminated, self._batch.truncated, self._info()

    def _info(self) -> dict[str, Any]:
        terminated, truncated = self._batch.terminated, self._batch.truncated
        info: dict[str, Any] = {"event": EVENT_NAMES[self._batch.event], "option": self._option}
        finished = terminated | truncated
        if finished.any():
            info["episode"] = self.metrics()
            info["_episode"] = finished.copy()
        return info

    def set_subgoals(self, points: Any, mask: Any = None) -> dict[str, np.ndarray]:
        """Sets the sub-goals (world points, float64 (B, 2)) of the envs in ``mask``
        (bool (B,); all when None), fixed in world coordinates until the next, and
        re-renders those envs' observations in the new low-level frame."""
        self._batch.set_subgoals(points, mask)
        return self._obs

    def set_subgoal_offsets(self, offsets: Any, mask: Any = None) -> dict[str, np.ndarray]:
        """As ``set_subgoals``, from high-level actions: offsets (float32 (B, 2)) in each
        env's goal frame (+y toward the final goal), clamped to the disc of radius
        ``option_steps * dt * robot_v_pref`` (5 m) around the robot."""
        self._batch.set_subgoal_offsets(offsets, mask)
        return self._obs

    def observe(self, targets: Any = None) -> dict[str, np.ndarray]:
        """Fresh observations in the frame whose +y points at ``targets`` (world points,
        float64 (B, 2)); at each env's final goal when None (the high level's frame)."""
        return _observation(*self._batch.observe(targets))

    def clock(self) -> tuple[np.ndarray, np.ndarray]:
        """Each env's episode time in s and steps taken, ``state()``'s ``time`` and
        ``steps``, without reading the rest of the world (policies ask every step)."""
        times = self._batch.times()
        return times[:, 0], times[:, 1].astype(np.int64)

    def state(self) -> dict[str, np.ndarray]:
        """The world state, fresh float64 arrays: ``robot_pos``, ``robot_vel``,
        ``robot_goal``, ``subgoal`` (B, 2), ``theta`` (B,), ``human_pos``, ``human_vel``,
        ``human_goal`` (B, N, 2), ``human_radius`` (B, N; each human's own, see
        ``human_radius_max``), ``human_present`` (B, N bool), ``time`` (B,), ``steps``
        (B,) and ``seed`` (B,). A human not in the world (past the episode's drawn count,
        ``humans_min``, or waiting to enter, ``human_entry_share``) reads NaN in every
        human array but ``human_present``; a waiting one keeps its radius."""
        robot = self._batch.robot_states()
        humans = self._batch.human_states()
        time, steps = self.clock()
        return {
            "robot_pos": robot[:, 0:2],
            "robot_vel": robot[:, 2:4],
            "robot_goal": robot[:, 4:6],
            "subgoal": robot[:, 6:8],
            "theta": robot[:, 8],
            "human_pos": humans[:, :, 0:2],
            "human_vel": humans[:, :, 2:4],
            "human_goal": humans[:, :, 4:6],
            "human_radius": self._batch.human_radii(),
            "human_present": ~np.isnan(humans[:, :, 0]),
            "time": time,
            "steps": steps,
            "seed": self._batch.seeds(),
        }

    def human_futures(self, steps: int) -> np.ndarray:
        """The humans' positions after each of the next ``steps`` steps, float64 (B, steps,
        N, 2), NaN for a human not in the world: what the crowd will do whatever the
        robot does, read without stepping (for planners that know the future, such as
        ``hrlnav.baselines.oracle``). Refused, naming the field, where a human reacts to
        the robot (``robot_visible``, ``robot_seen_share``, ``human_entry_share``) and
        past the episode's ``time_limit / dt`` steps."""
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)):
            raise TypeError(f"steps must be an int, got {type(steps).__name__}")
        return self._batch.human_futures(int(steps))

    def __repr__(self) -> str:
        return f"BatchSim({self.scene!r}, num_envs={self.num_envs}, stream={self.stream!r}, seed={self.seed})"
