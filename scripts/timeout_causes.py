"""Whether a policy's episodes run out of time by its own choice or by its guard's: each
step of each test episode is one of "asks to stand" (the policy's preferred speed below
0.1 m/s), "held by the guard" (it asks for at least 0.5 m/s and the guard executes below
0.1 m/s) or "moves" (the rest); the shares are summed over the episodes of each outcome,
beside the mean speeds asked and executed and the distance left to the goal at the end:

    python scripts/timeout_causes.py hrl-mix circle --humans 20 [--episodes 500] [--checkpoint FILE]

A policy that times out mostly asking to stand needs a better high level; one that is
mostly held needs a guard that lets it through (docs/results.md).
"""

from __future__ import annotations

import argparse

import numpy as np

from hrlnav.hrl.trainer import EPISODE_ENDS
from hrlnav.policies import shipped_policy
from hrlnav.policies.harness import episode_worlds, run_episodes
from hrlnav.policies.learned import load_policy_file

STAND = 0.1  # m/s: asked or executed speeds below this count as standing
ASK = 0.5  # m/s: a preferred speed at least this is asking to move
KINDS = ("asks to stand", "held by the guard", "moves")


def step_kinds(preferred: np.ndarray, executed: np.ndarray) -> np.ndarray:
    """Each world's step as an index into ``KINDS``."""
    held = (preferred >= ASK) & (executed < STAND)
    return np.where(preferred < STAND, 0, np.where(held, 1, 2))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy", help="hrl, hrl-mix, mono, a learned baseline's kind, wait-go or orca")
    parser.add_argument("scene")
    parser.add_argument("--humans", type=int, help="humans in the world (default: the scene's)")
    parser.add_argument("--episodes", type=int, default=500, help="test episodes (seeds 0 .. N-1)")
    parser.add_argument("--checkpoint", help="a policy file to play instead of the shipped one")
    args = parser.parse_args(argv)
    policy = load_policy_file(args.checkpoint) if args.checkpoint else shipped_policy(args.policy, args.scene)
    extra = {} if args.humans is None else {"humans": args.humans}
    sim = episode_worlds(policy, args.scene, episodes=args.episodes, stream="test", **extra)
    counts = np.zeros((sim.num_envs, len(KINDS)), np.int64)
    speeds = np.zeros((sim.num_envs, 2))  # summed asked and executed speeds
    rows: dict[int, np.ndarray] = {}  # by seed: counts, summed speeds, distance left

    def tally(actions: np.ndarray, info: dict) -> None:
        stepped = info["event"] != "reset"  # an autoreset step ignores its action
        state = sim.state()
        asked, executed = np.linalg.norm(actions, axis=1), np.linalg.norm(state["robot_vel"], axis=1)
        counts[np.flatnonzero(stepped), step_kinds(asked, executed)[stepped]] += 1
        speeds[stepped] += np.stack([asked, executed], axis=1)[stepped]
        left = np.linalg.norm(state["robot_goal"] - state["robot_pos"], axis=1)
        for i in np.flatnonzero(np.isin(info["event"], EPISODE_ENDS)):
            rows.setdefault(int(state["seed"][i]), np.concatenate([counts[i], speeds[i], [left[i]]]))
            counts[i], speeds[i] = 0, 0.0

    by_outcome: dict[str, list[np.ndarray]] = {}
    for episode in run_episodes(policy, sim, args.episodes, on_step=tally):
        by_outcome.setdefault(episode.outcome, []).append(rows[episode.seed])
    humans = f", {args.humans} humans" if args.humans is not None else ""
    print(f"{args.policy} on {args.scene}{humans}, {args.episodes} test episodes: share of each outcome's steps")
    print(f"| outcome | episodes | {' | '.join(KINDS)} | speed asked | executed | metres left |")
    print("|---|---|" + "---|" * (len(KINDS) + 3))
    for outcome, tallies in sorted(by_outcome.items()):
        total = np.sum(tallies, axis=0)
        steps = total[: len(KINDS)].sum()
        shares = " | ".join(f"{s:.2f}" for s in total[: len(KINDS)] / max(steps, 1))
        asked, executed = total[len(KINDS) :][:2] / max(steps, 1)
        left = total[-1] / len(tallies)
        print(f"| {outcome} | {len(tallies)} | {shares} | {asked:.2f} | {executed:.2f} | {left:.2f} |")


if __name__ == "__main__":
    main()
