"""``MixedBatch``: worlds of several kinds (scene, humans, settings) stepped as one batch.

Training on a mix of worlds (``[world] mix``, docs/worlds.md) plays each part in a
``BatchSim`` of its own and shows the trainer one batch of ``sum(envs)`` worlds, the
parts in order along the env axis. It answers the calls a ``BatchSim`` answers, with the
same buffer rules: what ``reset``, ``step`` and ``set_subgoal_offsets`` return are views
of the mixture's own buffers, which the next of these calls overwrites in place.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from hrlnav.sim.batch import BatchSim, _observation

#: World fields every part must agree on: one network reads every part's laser and
#: drives every part's robot, and one sub-goal disc (``option_steps * dt * robot_v_pref``)
#: bounds every part's options.
SHARED_FIELDS = ("laser_range", "robot_v_pref", "robot_radius", "option_steps", "dt")


def check_shared(configs: Sequence[dict[str, Any]], names: Sequence[str]) -> None:
    """Refuses parts (their ``BatchSim.config``, named by ``names``) that differ from the
    first part in a ``SHARED_FIELDS`` field, naming the part, the field and both values."""
    for config, name in zip(configs[1:], names[1:]):
        for field in SHARED_FIELDS:
            if config[field] != configs[0][field]:
                raise ValueError(
                    f"{name}: {field} is {config[field]!r} but {names[0]}'s is {configs[0][field]!r}; every "
                    f"part must agree on {', '.join(SHARED_FIELDS)} (one network plays them all)"
                )


class MixedBatch:
    """Several ``BatchSim`` parts stepped together as one batch.

    Args:
        parts: ``(scene, num_envs, keywords)`` per part: its scene, how many of the
            batch's worlds play it, and its ``BatchSim`` keywords (size, humans, ...).
        stream: the parts' scenario family (``"train"``, ``"val"``, ``"test"``).
        seed: env i's first episode is seed ``seed + i``, whichever part it is in; a
            part's autoresets continue after its own largest seed, so two parts may
            play the same seed number, each in its own world.
        **common: keywords every part takes (the guard's, e.g. ``protect``).

    ``state()`` pads the human arrays of parts with fewer humans with NaN up to the
    most of any part; ``config`` holds the fields every part has the same value for.
    """

    metadata = {"autoreset_mode": "NextStep"}

    def __init__(
        self, parts: Sequence[tuple[str, int, dict[str, Any]]], *, stream: str = "train", seed: int = 0, **common: Any
    ) -> None:
        if not parts:
            raise ValueError("MixedBatch needs at least one part, got none")
        self.parts: list[BatchSim] = []
        self.slices: list[slice] = []
        start = 0
        for k, (scene, envs, keywords) in enumerate(parts):
            try:
                sim = BatchSim(scene, envs, **{**keywords, **common}, stream=stream, seed=seed + start)
            except (TypeError, ValueError) as bad:
                raise type(bad)(f"part {k} ({scene}): {bad}") from None
            self.parts.append(sim)
            self.slices.append(slice(start, start + sim.num_envs))
            start += sim.num_envs
        configs = [p.config for p in self.parts]
        check_shared(configs, [f"part {k} ({p.scene})" for k, p in enumerate(self.parts)])
        self._config = {key: v for key, v in configs[0].items() if all(c[key] == v for c in configs[1:])}
        self.num_envs = start
        self.seed = seed
        self.stream = stream
        self._buffers: dict[str, np.ndarray] = {}
        self._obs: dict[str, np.ndarray] | None = None

    @property
    def subgoal_radius(self) -> float:
        """Radius of the sub-goal disc, the same in every part (``SHARED_FIELDS``)."""
        return self.parts[0].subgoal_radius

    @property
    def next_seed(self) -> int:
        """A seed past every seed any part has taken: fresh episodes from here repeat none."""
        return max(p.next_seed for p in self.parts)

    @property
    def config(self) -> dict[str, Any]:
        """The scene and world parameters every part has the same value for; a fresh dict."""
        return dict(self._config)

    def _split(self, values: Any, name: str) -> list[Any]:
        """``values`` (one row per env) cut into the parts' rows; None stays None for each."""
        if values is None:
            return [None] * len(self.parts)
        array = np.asarray(values)
        if array.shape[:1] != (self.num_envs,):
            raise ValueError(f"{name} must have {self.num_envs} rows (one per env), got shape {array.shape}")
        return [array[s] for s in self.slices]

    def _into(self, name: str, arrays: list[np.ndarray]) -> np.ndarray:
        """The parts' ``arrays`` copied into the buffer ``name`` (made on first use)."""
        buffer = self._buffers.get(name)
        if buffer is None:
            buffer = self._buffers[name] = np.concatenate(arrays)
        else:
            for s, array in zip(self.slices, arrays):
                buffer[s] = array
        return buffer

    def _gather(self, observations: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
        """The parts' observations in the mixture's observation buffers (kept in place)."""
        laser = self._into("laser", [o["laser"] for o in observations])
        vector = self._into(
            "vector", [np.concatenate([o["target"], o["velocity"], o["goal_distance"]], axis=1) for o in observations]
        )
        if self._obs is None:
            self._obs = _observation(laser, vector)
        return self._obs

    def reset(self, seeds: Any = None) -> dict[str, np.ndarray]:
        """Starts every env's episode over: env i at ``seeds[i]``, or at ``seed + i`` when
        None; each part takes its own rows of ``seeds``."""
        if seeds is not None and np.asarray(seeds).shape != (self.num_envs,):
            raise ValueError(f"seeds must have shape ({self.num_envs},), got {np.asarray(seeds).shape}")
        return self._gather([p.reset(s) for p, s in zip(self.parts, self._split(seeds, "seeds"))])

    def step(self, actions: Any, *, local: bool = False):
        """Steps every env (``BatchSim.step``): ``actions`` float32 (B, 2), each part its rows."""
        results = [p.step(a, local=local) for p, a in zip(self.parts, self._split(actions, "actions"))]
        obs = self._gather([r[0] for r in results])
        reward, terminated, truncated = (
            self._into(name, [r[k] for r in results])
            for k, name in enumerate(("reward", "terminated", "truncated"), start=1)
        )
        infos = [r[4] for r in results]
        option = {key: self._into("option." + key, [i["option"][key] for i in infos]) for key in infos[0]["option"]}
        info: dict[str, Any] = {"event": np.concatenate([i["event"] for i in infos]), "option": option}
        finished = terminated | truncated
        if finished.any():
            info["episode"] = self.metrics()
            info["_episode"] = finished.copy()
        return obs, reward, terminated, truncated, info

    def set_subgoals(self, points: Any, mask: Any = None) -> dict[str, np.ndarray]:
        """``BatchSim.set_subgoals`` on each part's rows of ``points`` and ``mask``."""
        pairs = zip(self.parts, self._split(points, "points"), self._split(mask, "mask"))
        return self._gather([p.set_subgoals(x, m) for p, x, m in pairs])

    def set_subgoal_offsets(self, offsets: Any, mask: Any = None) -> dict[str, np.ndarray]:
        """``BatchSim.set_subgoal_offsets`` on each part's rows of ``offsets`` and ``mask``."""
        pairs = zip(self.parts, self._split(offsets, "offsets"), self._split(mask, "mask"))
        return self._gather([p.set_subgoal_offsets(x, m) for p, x, m in pairs])

    def observe(self, targets: Any = None) -> dict[str, np.ndarray]:
        """Fresh observations toward ``targets`` (``BatchSim.observe``), parts in order."""
        seen = [p.observe(t) for p, t in zip(self.parts, self._split(targets, "targets"))]
        return {key: np.concatenate([o[key] for o in seen]) for key in seen[0]}

    def metrics(self) -> dict[str, np.ndarray]:
        """Each env's episode metrics so far (``BatchSim.metrics``), parts in order."""
        each = [p.metrics() for p in self.parts]
        return {key: np.concatenate([m[key] for m in each]) for key in each[0]}

    def state(self) -> dict[str, np.ndarray]:
        """The world state (``BatchSim.state``), parts in order; the human arrays padded
        to the most humans of any part as absent humans (NaN, ``human_present`` False)."""
        each = [p.state() for p in self.parts]
        most = max(s["human_pos"].shape[1] for s in each)
        out = {}
        for key in each[0]:
            arrays = [s[key] for s in each]
            if key.startswith("human_"):
                arrays = [
                    np.pad(
                        a,
                        [(0, 0), (0, most - a.shape[1])] + [(0, 0)] * (a.ndim - 2),
                        constant_values=False if a.dtype == bool else np.nan,
                    )
                    for a in arrays
                ]
            out[key] = np.concatenate(arrays)
        return out

    def __repr__(self) -> str:
        parts = ", ".join(f"{p.scene} x {p.num_envs}" for p in self.parts)
        return f"MixedBatch([{parts}], stream={self.stream!r}, seed={self.seed})"
