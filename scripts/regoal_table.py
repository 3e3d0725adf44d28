"""Prints docs/worlds.md's table: the shipped hierarchy, ORCA and wait-go on circle with
10 humans, with and without ``human_regoal`` (robot invisible), as ``hrlnav eval``
would run each cell (``--scene circle --humans 10 --episodes N --policy P
[--world human_regoal=true]``):

    python scripts/regoal_table.py [--episodes 200]
"""

from __future__ import annotations

import argparse

from hrlnav.cli import load_policy
from hrlnav.evaluation.evaluate import evaluate

POLICIES = ("hrl", "orca", "wait-go")
WORLDS = {"default": {}, "human_regoal=true": {"human_regoal": True}}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=200, help="test episodes per cell (seeds 0..)")
    args = parser.parse_args(argv)
    print(f"circle, 10 humans, robot invisible, {args.episodes} test episodes per row")
    print()
    print("| policy | world | success | collision | timeout |")
    print("|---|---|---|---|---|")
    for kind in POLICIES:
        for label, world in WORLDS.items():
            policy = load_policy(kind, None, "circle")
            s = evaluate(policy, "circle", episodes=args.episodes, humans=10, **world).summary()
            rates = " | ".join(f"{s[k]['rate']:.3f}" for k in ("success", "collision", "timeout"))
            print(f"| {kind} | {label} | {rates} |", flush=True)


if __name__ == "__main__":
    main()
