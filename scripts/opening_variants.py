"""Two ways to end `hrl-mix`'s opening other than `high.opening_time`, on val episodes of
resilience columns: every option after the episode's first aimed at the goal from
``--aim`` metres on the way (the sub-goal disc's 5 m as shipped), or the first option cut
short at ``--cut`` seconds, after which every option aims at the goal (0: not cut):

    python scripts/opening_variants.py --aim 5,3,2,1 --column 'circle, 20 humans'
    python scripts/opening_variants.py --cut 0,1,2,3 --column 'circle, 20 humans'

An experiment (docs/experiments.md), not a shipped setting.
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from hrlnav.evaluation.tables import RESILIENCE_CROWDS
from hrlnav.policies import shipped_policy
from hrlnav.policies.harness import play, success_rate
from hrlnav.policies.learned import LearnedPolicy
from hrlnav.sim.batch import BatchSim


def aim_at_goal(policy: LearnedPolicy, sim: BatchSim, mask: np.ndarray, reach: float) -> None:
    """Points the options of the envs in ``mask`` at their goals, ``reach`` m on the way, at full pace."""
    distance = sim.observe()["goal_distance"][:, 0]
    offsets = np.zeros((sim.num_envs, 2), np.float32)
    offsets[:, 1] = np.minimum(distance, reach)
    sim.set_subgoal_offsets(offsets, mask)
    policy.keep_pace(sim, mask, np.ones(sim.num_envs, np.float32))


class ShortAim(LearnedPolicy):
    """The shipped file, whose options after each episode's first aim ``reach`` m on the way."""

    def __init__(self, reach: float):
        shipped = shipped_policy("hrl-mix", "circle")
        assert isinstance(shipped, LearnedPolicy) and shipped.high is not None
        super().__init__(shipped.low, shipped.high, f"aim {reach:g} m", shipped.guard, shipped.rule)
        self.reach = reach

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        super().begin_options(sim, mask)
        late = mask & (sim.state()["time"] > 0)
        if late.any():
            aim_at_goal(self, sim, late, min(self.reach, sim.subgoal_radius))


class CutOpening(LearnedPolicy):
    """The shipped file, whose first option ends at ``cut`` s: from then on it aims at the goal."""

    def __init__(self, cut: float):
        shipped = shipped_policy("hrl-mix", "circle")
        assert isinstance(shipped, LearnedPolicy) and shipped.high is not None
        super().__init__(shipped.low, shipped.high, f"cut {cut:g} s", shipped.guard, shipped.rule)
        self.cut = cut

    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        if self.cut > 0:
            time = sim.state()["time"]
            cut = (time >= self.cut) & (time < self.cut + sim.config["dt"])
            if cut.any():
                aim_at_goal(self, sim, cut, sim.subgoal_radius)
                obs = sim.observe()
        return super().act(sim, obs)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    values = lambda text: [float(v) for v in text.split(",")]  # noqa: E731
    parser.add_argument("--aim", type=values, default=[], help="reaches to try, m")
    parser.add_argument("--cut", type=values, default=[], help="cut times to try, s")
    parser.add_argument("--column", action="append", required=True, help="a resilience column (repeatable)")
    parser.add_argument("--episodes", type=int, default=500, help="val episodes per cell")
    args = parser.parse_args(argv)
    columns = {name: (scene, world) for name, scene, world in RESILIENCE_CROWDS}
    policies = [ShortAim(r) for r in args.aim] + [CutOpening(c) for c in args.cut]
    print(f"| column | {' | '.join(p.name for p in policies)} |")
    print("|---|" + "---|" * len(policies))
    for name in args.column:
        scene, world = columns[name]
        cells = []
        for policy in policies:
            episodes = play(policy, scene, episodes=args.episodes, stream="val", **world)
            outcomes = Counter(e.outcome for e in episodes)
            collision, timeout = (outcomes[o] / len(episodes) for o in ("collision", "timeout"))
            cells.append(f"{success_rate(episodes):.3f} ({collision:.2f}, {timeout:.2f})")
        print(f"| {name} | {' | '.join(cells)} |", flush=True)


if __name__ == "__main__":
    main()
