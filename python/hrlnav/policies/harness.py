"""The episode harness every consumer of a policy shares: it plays a set of seeds once
each under the policy's guard and returns their metrics, whatever the batch size."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from hrlnav.policies.base import Policy, replan_mask
from hrlnav.sim.batch import BatchSim


@dataclasses.dataclass(frozen=True)
class Episode:
    """One finished episode's metrics (the simulator's, see ``BatchSim.step``)."""

    seed: int
    outcome: str
    time: float
    energy: float
    path_length: float
    min_distance: float
    steps: int
    discomfort_steps: int


def run_episodes(
    policy: Policy,
    sim: BatchSim,
    episodes: int,
    on_step: Callable[[np.ndarray, dict[str, Any]], None] | None = None,
) -> list[Episode]:
    """Plays seeds ``sim.seed .. sim.seed + episodes - 1`` once each; returns them by seed.
    ``on_step(actions, info)``, if given, sees every step's actions and ``info`` before the
    finished episodes are read (a probe's way in without a loop of its own)."""
    obs = sim.reset()
    done: dict[int, Episode] = {}
    policy.begin_options(sim, np.ones(sim.num_envs, bool))
    last = sim.seed + episodes
    while len(done) < episodes:
        actions = policy.act(sim, obs)
        obs, _, terminated, truncated, info = sim.step(actions, local=True)
        if on_step is not None:
            on_step(actions, info)
        finished = terminated | truncated
        if finished.any():
            seeds = sim.state()["seed"]
            ep = info["episode"]
            for i in np.flatnonzero(finished):
                seed = int(seeds[i])
                if seed < last:
                    done[seed] = Episode(
                        seed=seed,
                        outcome=str(ep["outcome"][i]),
                        time=float(ep["time"][i]),
                        energy=float(ep["energy"][i]),
                        path_length=float(ep["path_length"][i]),
                        min_distance=float(ep["min_distance"][i]),
                        steps=int(ep["steps"][i]),
                        discomfort_steps=int(ep["discomfort_steps"][i]),
                    )
        replan = replan_mask(terminated, truncated, info)
        if replan.any():
            policy.begin_options(sim, replan)  # re-renders ``obs`` in place
    return [done[s] for s in sorted(done)]


def play(
    policy: Policy,
    scene: str,
    *,
    episodes: int,
    stream: str,
    size: float = 8.0,
    robot_visible: bool = False,
    num_envs: int = 50,
    **sim_kwargs: Any,
) -> list[Episode]:
    """Seeds ``0 .. episodes - 1`` of ``stream`` played once each by ``policy`` under its
    guard, in ``min(num_envs, episodes)`` worlds."""
    sim = episode_worlds(
        policy,
        scene,
        episodes=episodes,
        stream=stream,
        size=size,
        robot_visible=robot_visible,
        num_envs=num_envs,
        **sim_kwargs,
    )
    return run_episodes(policy, sim, episodes)


def episode_worlds(
    policy: Policy,
    scene: str,
    *,
    episodes: int,
    stream: str,
    size: float = 8.0,
    robot_visible: bool = False,
    num_envs: int = 50,
    **sim_kwargs: Any,
) -> BatchSim:
    """The worlds ``play`` runs seeds ``0 .. episodes - 1`` of ``stream`` in, under ``policy``'s guard."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    return BatchSim(
        scene,
        min(num_envs, episodes),
        size=size,
        stream=stream,
        seed=0,
        robot_visible=robot_visible,
        **policy.guard.sim_settings(),
        **sim_kwargs,
    )


def success_rate(episodes: list[Episode]) -> float:
    """The share of ``episodes`` that reached the goal."""
    return sum(e.outcome == "success" for e in episodes) / max(len(episodes), 1)
