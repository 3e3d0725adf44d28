"""Experiment: hrl-mix's low actor and guard driven to sub-goals planned, at every
option's start, through a constant-velocity guess of the crowd (each human's position
and velocity read from the world, as the value baselines read them), not its future:
the oracle's lattice search (``plan_path``) on predicted positions, ``--ahead`` steps
on. Does a planner that knows only the present give the low level what the oracle's
sub-goals gave it (0.934 on circle with 20 humans at 4 steps)?

    python scripts/cv_subgoals.py [--ahead 4] [--episodes 200] [--stream val] [--column NAME]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hrlnav.baselines.oracle import plan_path
from hrlnav.evaluation.evaluate import evaluate
from hrlnav.evaluation.tables import RESILIENCE_CROWDS
from hrlnav.policies.base import option_pace
from hrlnav.policies.learned import LearnedPolicy, shipped_policy
from hrlnav.sim.batch import BatchSim


class PredictedSubgoals(LearnedPolicy):
    """Each option's sub-goal: the point ``ahead`` steps on along the quickest path
    through the humans extrapolated at their present velocities for ``horizon`` steps."""

    def __init__(self, policy: LearnedPolicy, ahead: int, horizon: int, margin: float, growth: float):
        super().__init__(policy.low, policy.high, "cv planner", policy.guard)
        self.ahead, self.horizon, self.margin, self.growth = ahead, horizon, margin, growth

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        state = sim.state()
        dt = float(sim.config["dt"])
        step_length = float(sim.config["robot_v_pref"]) * dt
        targets = state["robot_goal"].copy()
        t = np.arange(1, self.horizon + 1)[:, None, None] * dt
        for i in np.flatnonzero(mask):
            pos, goal = state["robot_pos"][i], state["robot_goal"][i]
            futures = state["human_pos"][i][None] + t * state["human_vel"][i][None]
            radii = state["human_radius"][i] + self.growth
            points, _ = plan_path(
                pos,
                goal,
                futures,
                radii,
                robot_radius=float(sim.config["robot_radius"]),
                step_length=step_length,
                margin=self.margin,
                walls=sim.obstacles,
            )
            targets[i] = points[min(self.ahead, len(points) - 1)]
        sim.set_subgoals(targets, mask)
        if self.pace is None or len(self.pace) != sim.num_envs:
            self.pace = np.ones(sim.num_envs, np.float32)
        offsets = targets - state["robot_pos"]
        distance = np.linalg.norm(state["robot_goal"] - state["robot_pos"], axis=1)
        self.pace[mask] = option_pace(offsets, distance, sim.subgoal_radius)[mask]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ahead", type=int, default=4)
    parser.add_argument("--horizon", type=int, default=24, help="steps the guess extends")
    parser.add_argument("--margin", type=float, default=0.2)
    parser.add_argument("--growth", type=float, default=0.0, help="m added to every human's radius")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--stream", default="val")
    parser.add_argument("--column", action="append")
    args = parser.parse_args(argv)
    for column, scene, world in RESILIENCE_CROWDS:
        if column not in (args.column or ["circle, 20 humans"]):
            continue
        shipped = shipped_policy("hrl-mix", scene)
        assert isinstance(shipped, LearnedPolicy)
        policy = PredictedSubgoals(shipped, args.ahead, args.horizon, args.margin, args.growth)
        start = time.perf_counter()
        s = evaluate(
            policy, scene, episodes=args.episodes, stream=args.stream, option_steps=args.ahead, **world
        ).summary()
        rates = ", ".join(f"{k} {s[k]['rate']:.3f}" for k in ("success", "collision", "timeout"))
        print(f"{column} ({args.stream}, {args.episodes}): {rates}  [{time.perf_counter() - start:.0f} s]", flush=True)


if __name__ == "__main__":
    main()
