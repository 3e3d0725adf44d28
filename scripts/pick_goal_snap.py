"""The val success of a hierarchy's policy file under each goal snap (the distance to the
goal within which its options head straight for the goal, ``high.goal_snap_distance``)
on every column of the resilience grid:

    python scripts/pick_goal_snap.py [python/hrlnav/policies/mix-hrl.pt] [--episodes 100]

It prints one row per column and the grid's average, and names the snap with the best
average (the shorter among ties); ``hrlnav export --deploy high.goal_snap_distance=D``
then ships it (docs/results.md).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from hrlnav.evaluation.evaluate import evaluate
from hrlnav.evaluation.tables import RESILIENCE_CROWDS
from hrlnav.policies import SHIPPED
from hrlnav.policies.learned import LearnedPolicy, load_policy_file

SNAPS = (2.0, 5.0, 6.0, 7.0, 7.5, 8.0)  # metres; the circle's robot starts 8 m from its goal


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy", nargs="?", default=str(SHIPPED / "mix-hrl.pt"), help="a hierarchy's policy file")
    parser.add_argument("--episodes", type=int, default=100, help="val episodes per cell")
    args = parser.parse_args(argv)
    policy = load_policy_file(args.policy)
    if not isinstance(policy, LearnedPolicy) or policy.high is None:
        raise SystemExit(f"{args.policy} is not a hierarchy: it has no sub-goals to snap")
    rule = policy.rule
    print(f"| column | {' | '.join(f'{s:g} m' for s in SNAPS)} |")
    print("|---|" + "---|" * len(SNAPS))
    rates = np.zeros((len(RESILIENCE_CROWDS), len(SNAPS)))
    for c, (column, scene, world) in enumerate(RESILIENCE_CROWDS):
        for k, snap in enumerate(SNAPS):
            policy.rule = dataclasses.replace(rule, goal_snap_distance=snap)
            report = evaluate(policy, scene, episodes=args.episodes, stream="val", **world)
            rates[c, k] = report.summary()["success"]["rate"]
        print(f"| {column} | {' | '.join(f'{r:.2f}' for r in rates[c])} |", flush=True)
    average = rates.mean(axis=0)
    print(f"| average | {' | '.join(f'{r:.3f}' for r in average)} |")
    best = max(range(len(SNAPS)), key=lambda k: (average[k], -k))
    print(f"best average: {SNAPS[best]:g} m (the file deploys {rule.goal_snap_distance:g} m)")


if __name__ == "__main__":
    main()
