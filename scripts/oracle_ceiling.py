"""What the resilience grid's worlds allow: the oracle (``hrlnav.baselines.oracle``, a
planner that knows the crowd's future) on each column it can plan, robot invisible, on
the test episodes the table uses, as a markdown table (docs/results.md):

    python scripts/oracle_ceiling.py [--episodes 500] [--margin 0.01] [--column NAME ...]

Columns it cannot plan are listed with the reason: a human that sees the robot or
enters from the edge makes the future depend on the robot. ``--margin`` is the
clearance (m) the plan keeps beyond touching; 0.2 keeps out of SPEC's discomfort
distance.
"""

from __future__ import annotations

import argparse
import time

from hrlnav.baselines.oracle import OraclePolicy, unplannable
from hrlnav.evaluation.evaluate import evaluate
from hrlnav.evaluation.tables import outcome_cells, resilience_crowds


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=500, help="test episodes a column (seeds 0 .. N-1)")
    parser.add_argument("--margin", type=float, default=0.01, help="clearance (m) kept beyond touching")
    parser.add_argument("--cells-per-step", type=int, default=3, help="lattice points per full-speed step")
    parser.add_argument("--column", action="append", help="only this column (repeatable)")
    args = parser.parse_args(argv)
    try:
        crowds = resilience_crowds(args.column)
    except ValueError as e:
        parser.error(str(e))
    policy = OraclePolicy(cells_per_step=args.cells_per_step, margin=args.margin)
    print(f"oracle, margin {args.margin} m, {args.cells_per_step} lattice points a step, {args.episodes} test episodes")
    print()
    print("| column | success | collision | timeout | nav time (s) | mean min distance (m) |")
    print("|---|---|---|---|---|---|")
    skipped = []
    for column, scene, world in crowds:
        reasons = unplannable(world)
        if reasons:
            skipped.append(f"{column}: {', '.join(reasons)}")
            continue
        start = time.perf_counter()
        s = evaluate(policy, scene, episodes=args.episodes, **world).summary()
        outcomes = " | ".join(outcome_cells(s))
        print(f"| {column} | {outcomes} | {s['min_distance']:.3f} |  <!-- {time.perf_counter() - start:.0f} s -->")
    if skipped:
        print()
        print("Not planned: " + "; ".join(skipped) + ".")


if __name__ == "__main__":
    main()
