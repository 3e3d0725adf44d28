"""Evaluation: run a policy on a fixed test set and report SPEC section 5's metrics.

The test set is episodes with seeds ``0 .. episodes - 1`` of a named stream (``test`` by
default). B envs run them in parallel; with NEXT_STEP autoreset every seed is played
exactly once whatever B is, and episodes with seeds past the set are discarded. The
learned policies run their actors in a fixed layout (``policy.INFERENCE_ROWS`` rows a
pass, one thread), so the report is the same bits whatever B and torch's thread count,
on one machine and torch build; another CPU or torch version may round differently.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hrlnav.policies import Policy
from hrlnav.policies.harness import Episode, episode_worlds, run_episodes
from hrlnav.provenance import provenance


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a rate: unlike the normal approximation it stays in
    [0, 1] and is honest at rates near 0 or 1, which is where navigation results live."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclasses.dataclass
class Report:
    """SPEC section 5's metrics over a set of episodes."""

    policy: str
    scene: str
    size: float
    stream: str
    robot_visible: bool
    episodes: list[Episode]
    protection: str | None = None
    """The guard between policy and world, in words (``Guard.describe``)."""
    world: dict[str, Any] | None = None
    """Every world setting as a number (``BatchSim.config``)."""
    guard: dict[str, Any] | None = None
    """The guard's settings as numbers (``Guard.sim_settings``)."""
    policy_file: dict[str, str] | None = None
    """The policy file's ``path`` and ``sha256``, where the policy came from one."""

    def _rate(self, outcome: str) -> dict[str, Any]:
        k = sum(e.outcome == outcome for e in self.episodes)
        lo, hi = wilson_interval(k, len(self.episodes))
        return {"rate": k / max(len(self.episodes), 1), "ci95": [lo, hi], "count": k}

    def summary(self) -> dict[str, Any]:
        """Rates with 95 % intervals, navigation time and energy of successes, mean
        minimum surface distance and the share of steps closer than 0.2 m."""
        success = [e for e in self.episodes if e.outcome == "success"]
        energy = [e.energy for e in success]
        steps = sum(e.steps for e in self.episodes)
        return {
            "policy": self.policy,
            "scene": self.scene,
            "size": self.size,
            "stream": self.stream,
            "robot_visible": self.robot_visible,
            "protection": self.protection,
            "episodes": len(self.episodes),
            "success": self._rate("success"),
            "collision": self._rate("collision"),
            "timeout": self._rate("timeout"),
            "nav_time": float(np.mean([e.time for e in success])) if success else None,
            "energy": {"min": min(energy), "mean": float(np.mean(energy)), "max": max(energy)} if energy else None,
            "min_distance": float(np.mean([e.min_distance for e in self.episodes])) if self.episodes else None,
            "discomfort_share": sum(e.discomfort_steps for e in self.episodes) / max(steps, 1),
        }

    def table(self) -> str:
        """The summary as the lines ``hrlnav eval`` prints."""
        s = self.summary()
        vis = "visible to humans" if self.robot_visible else "invisible to humans"
        lines = [
            f"policy {s['policy']} on {s['scene']} (size {s['size']:g} m), {s['episodes']} episodes of the "
            f"{s['stream']} stream, robot {vis}" + (f", {s['protection']}" if s["protection"] else ""),
        ]
        for key in ("success", "collision", "timeout"):
            r = s[key]
            lines.append(f"  {key + ' rate':<18} {r['rate']:.3f}  (95% CI {r['ci95'][0]:.3f}-{r['ci95'][1]:.3f})")
        nav = f"{s['nav_time']:.2f} s" if s["nav_time"] is not None else "-"
        lines.append(f"  {'avg nav time':<18} {nav}  (successful episodes)")
        if s["energy"] is not None:
            lo, mean, hi = (s["energy"][k] for k in ("min", "mean", "max"))
            lines.append(f"  {'energy':<18} ({lo:.1f}, {mean:.1f}, {hi:.1f})  (min, mean, max over successes)")
        lines.append(f"  {'mean min distance':<18} {s['min_distance']:.3f} m")
        lines.append(f"  {'steps d_min < 0.2':<18} {s['discomfort_share']:.3%}")
        return "\n".join(lines)

    def record(self) -> dict[str, Any]:
        """What reruns the result: the world and guard as numbers, the seeds and stream, the
        policy file and its digest, the package version, git commit and machine
        (``hrlnav.provenance``), and the units."""
        return {
            "world": self.world,
            "guard": self.guard,
            "seeds": {"stream": self.stream, "first": 0, "last": len(self.episodes) - 1},
            "policy_file": self.policy_file,
            **provenance(),
            "units": UNITS,
        }

    def to_json(self) -> str:
        return json.dumps(
            {
                "summary": self.summary(),
                "record": self.record(),
                "episodes": [dataclasses.asdict(e) for e in self.episodes],
            },
            indent=2,
        )


def evaluate(
    policy: Policy,
    scene: str,
    *,
    size: float = 8.0,
    episodes: int = 500,
    stream: str = "test",
    robot_visible: bool = False,
    num_envs: int = 50,
    **sim_kwargs: Any,
) -> Report:
    """Runs ``policy`` on seeds ``0 .. episodes - 1`` of ``stream`` under its guard and
    reports."""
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
    played = run_episodes(policy, sim, episodes)
    return Report(
        policy.name,
        scene,
        size,
        stream,
        robot_visible,
        played,
        policy.guard.describe(),
        sim.config,
        policy.guard.sim_settings(),
    )


#: The units of a report's numbers.
UNITS = {
    "nav_time": "s",
    "energy": "m^2/s^2 summed over steps (unit mass)",
    "min_distance": "m (surface to surface)",
    "discomfort_share": "share of steps closer than 0.2 m",
    "rates": "share of episodes, with a Wilson 95 % interval",
}


def file_record(path: Path) -> dict[str, str]:
    """A policy file's path and SHA-256."""
    return {"path": str(path), "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest()}
