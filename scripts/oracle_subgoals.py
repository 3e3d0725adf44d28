"""Where ``hrl-mix`` loses its episodes, its high level or its low one: its own low actor
and guard driven to sub-goals read off the oracle's plan (``hrlnav.baselines.oracle``),
``--ahead`` steps on, a new option every ``--ahead`` steps (or on reaching the sub-goal),
on the resilience grid's columns the oracle can plan, robot invisible, test episodes,
as a markdown table (docs/results.md):

    python scripts/oracle_subgoals.py [--ahead 20] [--episodes 500] [--column NAME ...]

With ``--ahead 20``, the shipped option length, the rows say what a high level that
knew the crowd's future would make of the shipped low level; shorter options say what
the option length costs. Each option is paced to the plan's speed over it
(``option_pace``), so the robot keeps to the plan's timing, unless ``--unpaced``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from hrlnav.baselines.oracle import OraclePolicy, unplannable
from hrlnav.evaluation.evaluate import Report
from hrlnav.evaluation.tables import outcome_cells, resilience_crowds
from hrlnav.policies.base import option_pace
from hrlnav.policies.harness import Episode, episode_worlds, run_episodes
from hrlnav.policies.learned import LearnedPolicy, shipped_policy
from hrlnav.sim.batch import BatchSim


class OracleSubgoals(LearnedPolicy):
    """A hierarchy's low actor and guard, each option's sub-goal the point of the oracle's
    plan ``ahead`` steps after the option's start (the goal once the plan has ended)."""

    def __init__(self, policy: LearnedPolicy, ahead: int, margin: float, paced: bool):
        super().__init__(policy.low, policy.high, f"{policy.name} low, oracle sub-goals", policy.guard)
        self.ahead, self.paced = ahead, paced
        self.oracle = OraclePolicy(margin=margin)

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        state = sim.state()
        plans = self.oracle.plans(sim, state)
        targets = state["robot_goal"].copy()
        for i in np.flatnonzero(mask):
            k = int(state["steps"][i]) + self.ahead
            if k < len(plans[i]):
                targets[i] = plans[i][k]
        sim.set_subgoals(targets, mask)
        if self.paced:
            distance = np.linalg.norm(state["robot_goal"] - state["robot_pos"], axis=1)
            pace = option_pace(targets - state["robot_pos"], distance, sim.subgoal_radius)
        else:
            pace = np.ones(sim.num_envs, np.float32)
        self.keep_pace(sim, mask, pace)

    def strays(self, sim: BatchSim) -> list[float]:
        """How far each robot is from where its plan has it at this step (after the
        first step, while the plan lasts)."""
        state = sim.state()
        out = []
        for i, points in enumerate(self.oracle.plans(sim, state)):
            k = int(state["steps"][i])
            if 0 < k < len(points):
                out.append(float(np.linalg.norm(state["robot_pos"][i] - points[k])))
        return out


def play_column(
    policy: OracleSubgoals, scene: str, world: dict[str, Any], episodes: int
) -> tuple[list[Episode], list[float]]:
    """The column's test episodes under ``policy``, and every step's distance from the plan."""
    sim = episode_worlds(policy, scene, episodes=episodes, stream="test", option_steps=policy.ahead, **world)
    strays: list[float] = []
    played = run_episodes(policy, sim, episodes, lambda _actions, _info: strays.extend(policy.strays(sim)))
    return played, strays


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ahead", type=int, default=20, help="steps an option spans, and how far on the plan it aims")
    parser.add_argument("--episodes", type=int, default=500, help="test episodes a column (seeds 0 .. N-1)")
    parser.add_argument("--margin", type=float, default=0.2, help="clearance (m) the plan keeps beyond touching")
    parser.add_argument("--unpaced", action="store_true", help="every option at full speed")
    parser.add_argument("--column", action="append", help="only this column (repeatable)")
    args = parser.parse_args(argv)
    if args.ahead < 1:
        parser.error(f"--ahead must be >= 1, got {args.ahead}")
    try:
        crowds = resilience_crowds(args.column)
    except ValueError as e:
        parser.error(str(e))
    pacing = "unpaced" if args.unpaced else "paced to the plan"
    print(f"hrl-mix's low actor and guard, oracle sub-goals {args.ahead} steps on", end=" ")
    print(f"({pacing}, plan margin {args.margin} m)")
    print(f"{args.episodes} test episodes a column")
    print()
    print("| column | success | collision | timeout | nav time (s) | mean distance from the plan (m) |")
    print("|---|---|---|---|---|---|")
    for column, scene, world in crowds:
        if unplannable(world):
            continue
        shipped = shipped_policy("hrl-mix", scene)
        assert isinstance(shipped, LearnedPolicy)
        policy = OracleSubgoals(shipped, args.ahead, args.margin, paced=not args.unpaced)
        start = time.perf_counter()
        played, strays = play_column(policy, scene, world, args.episodes)
        outcomes = " | ".join(outcome_cells(Report(policy.name, scene, 8.0, "test", False, played).summary()))
        elapsed = time.perf_counter() - start
        print(f"| {column} | {outcomes} | {np.mean(strays):.2f} |  <!-- {elapsed:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()
