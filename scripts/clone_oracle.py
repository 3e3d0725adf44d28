"""Experiment: a high level that copies the oracle's short sub-goals (DAgger, as
``hrlnav clone-route`` copies a route). ``scripts/oracle_subgoals.py`` found that
``hrl-mix``'s low level reaches 0.93 on circle with 20 humans when its sub-goals come
off the oracle's plan 4 steps at a time; this asks how much of that a high actor that
sees only the observation can learn. Starts from ``hrl-mix``'s high actor, options of
``--ahead`` steps; each round's option starts are labelled with the oracle's sub-goal
from there (planned again from where the robot stands); round 0 follows the oracle,
the later ones the copy. Prints each round and the copy's validation:

    python scripts/clone_oracle.py [--column "circle, 20 humans"] [--rounds 4] [--episodes 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from hrlnav.baselines.oracle import plan_path
from hrlnav.baselines.route import Demonstration, _fit, offset_toward
from hrlnav.evaluation.evaluate import evaluate
from hrlnav.evaluation.tables import RESILIENCE_CROWDS
from hrlnav.policies.base import SubgoalRule
from hrlnav.policies.harness import run_episodes
from hrlnav.policies.learned import LearnedPolicy, shipped_policy
from hrlnav.sim.batch import BatchSim

HORIZON = 80  # steps (20 s) each label's plan looks ahead: longer than an episode takes here


class OracleLabels:
    """The oracle's sub-goal offsets (goal frame), planned afresh from each robot's place."""

    def __init__(self, sim: BatchSim, ahead: int, margin: float):
        self.sim, self.ahead, self.margin = sim, ahead, margin

    def offsets(self, state: dict[str, np.ndarray], goal_distance: np.ndarray, mask: np.ndarray) -> np.ndarray:
        sim = self.sim
        out = np.zeros((len(mask), 2), np.float32)
        horizon = min(HORIZON, sim.max_steps - int(state["steps"][mask].max()))
        futures = sim.human_futures(horizon)
        step_length = float(sim.config["robot_v_pref"]) * float(sim.config["dt"])
        for i in np.flatnonzero(mask):
            pos, goal = state["robot_pos"][i], state["robot_goal"][i]
            points, _ = plan_path(
                pos,
                goal,
                futures[i],
                state["human_radius"][i],
                robot_radius=float(sim.config["robot_radius"]),
                step_length=step_length,
                margin=self.margin,
                walls=sim.obstacles,
            )
            point = points[min(self.ahead, len(points) - 1)]
            if np.linalg.norm(point - pos) < 1e-9:  # no move on the plan: stand
                continue
            out[i] = offset_toward(point, pos, goal, sim.subgoal_radius)
        return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--column", default="circle, 20 humans")
    parser.add_argument("--ahead", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--episodes", type=int, default=200, help="train episodes a round")
    parser.add_argument("--val-episodes", type=int, default=200)
    parser.add_argument("--margin", type=float, default=0.2)
    parser.add_argument("--epochs", type=int, default=8)
    parser.add_argument("--snap", type=float, default=0.5, help="m from the goal where options head for it")
    args = parser.parse_args(argv)
    (scene, world) = next((s, w) for c, s, w in RESILIENCE_CROWDS if c == args.column)
    torch.manual_seed(0)
    torch.set_num_threads(1)
    shipped = shipped_policy("hrl-mix", scene)
    assert isinstance(shipped, LearnedPolicy) and shipped.high is not None
    low, high, guard = shipped.low, shipped.high, shipped.guard
    rule = SubgoalRule(paced=True, goal_snap_distance=args.snap)
    settings = {**world, "option_steps": args.ahead}
    optimizer = torch.optim.Adam(high.parameters(), lr=3e-4)
    laser: list[np.ndarray] = []
    vector: list[np.ndarray] = []
    labels: list[np.ndarray] = []

    def validate(tag: str) -> None:
        copy = LearnedPolicy(low, high, "oracle copy", guard, rule)
        s = evaluate(copy, scene, episodes=args.val_episodes, stream="val", **settings).summary()
        rates = ", ".join(f"{k} {s[k]['rate']:.3f}" for k in ("success", "collision", "timeout"))
        print(f"{tag}: val {rates}", flush=True)

    print(f"{args.column}: copying the oracle's sub-goals {args.ahead} steps on, margin {args.margin} m")
    validate("hrl-mix's high actor, unchanged")
    for r in range(args.rounds):
        start = time.perf_counter()
        sim = BatchSim(scene, 50, stream="train", seed=900_000 + r * args.episodes, **settings, **guard.sim_settings())
        demo = Demonstration(low, high, guard, rule, OracleLabels(sim, args.ahead, args.margin), follow_route=r == 0)
        outcomes = [e.outcome for e in run_episodes(demo, sim, args.episodes)]
        laser += demo.laser
        vector += demo.vector
        labels += demo.labels
        fit = _fit(
            high,
            optimizer,
            np.concatenate(laser),
            np.concatenate(vector),
            np.concatenate(labels),
            args.epochs,
            "squared",
        )
        driver = "oracle" if r == 0 else "copy"
        print(
            f"round {r} ({driver} drove): train success {outcomes.count('success') / len(outcomes):.3f}, "
            f"{sum(map(len, labels))} labels, fit {fit:.3f} m², {time.perf_counter() - start:.0f} s",
            flush=True,
        )
        validate(f"round {r}")


if __name__ == "__main__":
    main()
