"""When a shipped policy's collisions happen: the count of test episodes that end in a
collision within each of the first seconds, and in all:

    python scripts/collision_times.py sarl square [--episodes 500] [--guarded]

It tells a policy that walks into humans still starting up (the humans start at rest)
from one that collides mid-crossing.
"""

from __future__ import annotations

import argparse

from hrlnav.policies import shipped_policy
from hrlnav.policies.harness import play
from hrlnav.sim.batch import BatchSim

#: Collision times reported, in seconds from the episode's start.
WITHIN = (1.0, 2.0, 4.0)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy", help="a shipped policy's kind: hrl, mono, cadrl, lstm-rl, sarl, ppo-laser")
    parser.add_argument("scene")
    parser.add_argument("--episodes", type=int, default=500, help="test episodes (seeds 0 .. N-1)")
    parser.add_argument("--guarded", action="store_true", help="a baseline under the shipped hierarchy's guard")
    args = parser.parse_args(argv)
    policy = shipped_policy(args.policy, args.scene)
    if args.guarded:
        policy.guard = shipped_policy("hrl", args.scene).guard
    dt = BatchSim(args.scene, 1).config["dt"]
    episodes = play(policy, args.scene, episodes=args.episodes, stream="test")
    collisions = [e for e in episodes if e.outcome == "collision"]
    within = ", ".join(f"within {t:g} s: {sum(e.steps * dt <= t + 1e-9 for e in collisions)}" for t in WITHIN)
    print(f"{args.policy} on {args.scene}, {args.episodes} test episodes: {len(collisions)} collisions; {within}")


if __name__ == "__main__":
    main()
