"""The ``hrlnav`` command line.

``hrlnav demo``: ORCA circle crossing, printed step by step, so a fresh install can be
checked by eye: every agent should arrive and the smallest gap should stay >= 0.
``hrlnav bench ...``: the benchmarks of ``hrlnav.bench``.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from hrlnav.orca import Simulator


def demo(agents: int, radius: float, steps: int) -> int:
    """Circle crossing with a keep-right bias; returns the process exit code."""
    sim = Simulator(0.1)
    angles = 2 * math.pi * np.arange(agents) / agents + 0.02 * np.sin(7 * np.arange(agents))
    starts = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    goals = -starts
    for p in starts:
        sim.add_agent(p)
    c, s = math.cos(0.3), math.sin(0.3)
    keep_right = np.array([[c, -s], [s, c]])
    print(f"ORCA demo: {agents} agents cross a circle of radius {radius} m (dt 0.1 s)")
    print(f"{'time s':>7} {'min gap m':>10} {'mean dist to goal m':>20}")
    min_gap_overall = math.inf
    for k in range(1, steps + 1):
        to_goal = goals - sim.positions()
        dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
        pref = np.where(dist > 1.0, to_goal / np.maximum(dist, 1e-12), to_goal)
        pref = np.where(dist > 1.0, pref @ keep_right.T, pref)
        sim.set_pref_velocities(pref)
        sim.step()
        p = sim.positions()
        d = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(agents) * 1e9
        gap = d.min() - 0.6
        min_gap_overall = min(min_gap_overall, gap)
        if k % 50 == 0 or k == steps:
            mean_goal = np.linalg.norm(goals - p, axis=1).mean()
            print(f"{k * 0.1:>7.1f} {gap:>10.3f} {mean_goal:>20.3f}")
    arrived = int(np.sum(np.linalg.norm(goals - sim.positions(), axis=1) < 0.05))
    ok = arrived == agents and min_gap_overall > -1e-6
    print(f"arrived: {arrived}/{agents}, smallest gap: {min_gap_overall:.3f} m -> {'OK' if ok else 'FAILED'}")
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="hrlnav", description="Robot navigation among moving people.")
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="ORCA circle-crossing demo")
    d.add_argument("--agents", type=int, default=20)
    d.add_argument("--radius", type=float, default=8.0)
    d.add_argument("--steps", type=int, default=1200)
    b = sub.add_parser("bench", help="benchmarks (see python -m hrlnav.bench --help)")
    b.add_argument("rest", nargs=argparse.REMAINDER)
    args = parser.parse_args(argv)
    if args.command == "demo":
        sys.exit(demo(args.agents, args.radius, args.steps))
    if args.command == "bench":
        from hrlnav import bench

        bench.main(args.rest)


if __name__ == "__main__":
    main()
