"""The val success of a learned policy file under each of several deployments (the
settings between its actors and the world: its guard and, for a hierarchy, its goal
and opening snaps) on every column of the resilience grid:

    python scripts/pick_deployment.py [POLICY] --vary high.goal_snap_distance=2,5,6,7,7.5,8
    python scripts/pick_deployment.py --vary guard.orca_safety_margin=0.4,0.6 --vary guard.orca_imminent_horizon=0.5,1
    python scripts/pick_deployment.py --vary high.opening_distance=0,0.5,1 --scene concentric

Each ``--vary NAME=V1,V2,...`` names one setting of ``DEPLOYMENT_SETTINGS`` and its
values; the deployments tried are every combination, one column each (POLICY defaults
to ``policies/mix-hrl.pt``); ``--scene S`` adds a row of scene S's own world. It prints
one row per grid column and the average over all of them, and
names the deployment with the best average (the earlier among ties); ``hrlnav export
--deploy NAME=V`` then ships it (docs/results.md). Val, not test: what picks a setting
is not what reports it.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
from typing import Any

import numpy as np

from hrlnav.evaluation.evaluate import evaluate
from hrlnav.evaluation.tables import RESILIENCE_CROWDS
from hrlnav.policies import SHIPPED
from hrlnav.policies.learned import DEPLOYMENT_SETTINGS, LearnedPolicy, deployment_settings, load_policy_file

#: The deployment settings that are numbers (the others switch a behaviour on or off).
NUMBERS = tuple(s for s in DEPLOYMENT_SETTINGS if s not in ("guard.protect", "guard.orca_margin_scales_with_speed"))


def varied(text: str) -> tuple[str, list[float]]:
    """``NAME=V1,V2,...`` as the setting's full name and its values."""
    name, sep, values = text.partition("=")
    if not sep or not values:
        raise argparse.ArgumentTypeError(f"--vary {text!r}: expected NAME=V1,V2,...")
    try:
        (full,) = deployment_settings({name: None}, f"--vary {text!r}")
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    if full not in NUMBERS:
        raise argparse.ArgumentTypeError(f"--vary {text!r}: {full} is on or off, not a number to vary")
    try:
        numbers = [float(v) for v in values.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--vary {text!r}: the values must be numbers") from None
    if not all(v >= 0 for v in numbers):  # NaN fails too
        raise argparse.ArgumentTypeError(f"--vary {text!r}: the values must be at least 0")
    return full, numbers


def label(settings: dict[str, float]) -> str:
    return ", ".join(f"{v:g}" for v in settings.values())


def deploy(policy: LearnedPolicy, settings: dict[str, float]) -> None:
    """Puts ``settings`` (full names) on ``policy`` in place: the guard's on its guard,
    the high level's on its sub-goal rule."""
    parts: dict[str, dict[str, Any]] = {"guard": {}, "high": {}}
    for name, value in settings.items():
        section, field = name.split(".", 1)
        parts[section][field] = value
    policy.guard = dataclasses.replace(policy.guard, **parts["guard"])
    policy.rule = dataclasses.replace(policy.rule, **parts["high"])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy", nargs="?", default=str(SHIPPED / "mix-hrl.pt"), help="a learned policy file")
    parser.add_argument(
        "--vary",
        type=varied,
        action="append",
        required=True,
        help=f"NAME=V1,V2,... with NAME one of {', '.join(NUMBERS)}",
    )
    parser.add_argument("--episodes", type=int, default=100, help="val episodes per cell")
    parser.add_argument(
        "--scene", action="append", default=[], help="also a column of this scene's own world (repeatable)"
    )
    args = parser.parse_args(argv)
    policy = load_policy_file(args.policy)
    if not isinstance(policy, LearnedPolicy):
        raise SystemExit(f"{args.policy} is not a learned policy: it has no deployment settings")
    names = [name for name, _ in args.vary]
    if len(set(names)) < len(names):
        raise SystemExit(f"--vary names a setting twice: {', '.join(names)}")
    if any(name.startswith("high.") for name in names) and policy.high is None:
        raise SystemExit(f"{args.policy} is not a hierarchy: it has no sub-goals to snap")
    columns = [*RESILIENCE_CROWDS, *((scene, scene, {}) for scene in args.scene)]
    tried = [dict(zip(names, values)) for values in itertools.product(*(values for _, values in args.vary))]
    guard, rule = policy.guard, policy.rule
    own = {f"guard.{k}": v for k, v in guard.sim_settings().items()}
    own.update({f"high.{k}": v for k, v in dataclasses.asdict(rule).items()})
    print(f"({', '.join(names)}); the file deploys {label({n: own[n] for n in names})}")
    print(f"| column | {' | '.join(label(s) for s in tried)} |")
    print("|---|" + "---|" * len(tried))
    rates = np.zeros((len(columns), len(tried)))
    for c, (column, scene, world) in enumerate(columns):
        for k, settings in enumerate(tried):
            policy.guard, policy.rule = guard, rule
            deploy(policy, settings)
            report = evaluate(policy, scene, episodes=args.episodes, stream="val", **world)
            rates[c, k] = report.summary()["success"]["rate"]
        print(f"| {column} | {' | '.join(f'{r:.2f}' for r in rates[c])} |", flush=True)
    average = rates.mean(axis=0)
    print(f"| average | {' | '.join(f'{r:.3f}' for r in average)} |")
    best = max(range(len(tried)), key=lambda k: (average[k], -k))
    print(f"best average: {label(tried[best])}")


if __name__ == "__main__":
    main()
