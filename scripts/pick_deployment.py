"""The val success of a learned policy file under each of several deployments (the
settings between its actors and the world: its guard and, for a hierarchy, its goal
and opening snaps, its opening wait and its opening time) on every column of the
resilience grid:

    python scripts/pick_deployment.py [POLICY] --vary high.goal_snap_distance=2,5,6,7,7.5,8
    python scripts/pick_deployment.py --vary guard.orca_safety_margin=0.4,0.6 --vary guard.orca_imminent_horizon=0.5,1
    python scripts/pick_deployment.py --vary high.opening_distance=0,0.5,1 --scene concentric
    python scripts/pick_deployment.py --vary high.opening_wait=0,0.5,1 --episodes 500
    python scripts/pick_deployment.py --vary high.opening_time=0,0.1,5,10 --episodes 500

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
import itertools
from typing import Any

import numpy as np

from hrlnav.evaluation.evaluate import evaluate
from hrlnav.evaluation.tables import RESILIENCE_CROWDS
from hrlnav.hrl import checkpoint
from hrlnav.hrl.config import TrainConfig
from hrlnav.policies import SHIPPED, SubgoalRule
from hrlnav.policies.learned import (
    DEPLOYMENT_SETTINGS,
    LearnedPolicy,
    deployed_config,
    deployment_settings,
    load_policy_file,
)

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
        return full, [float(v) for v in values.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--vary {text!r}: the values must be numbers") from None


def label(settings: dict[str, float]) -> str:
    return ", ".join(f"{v:g}" for v in settings.values())


def deployed(payload: dict[str, Any], settings: dict[str, float], source: str) -> TrainConfig:
    """The config the file runs with under ``settings`` on top of its own deployment, as
    ``hrlnav export --deploy`` would ship it (checked against the config's ranges)."""
    return deployed_config({**payload, "deployment": {**payload.get("deployment", {}), **settings}}, source)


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
    payload = checkpoint.load(args.policy)
    try:
        configs = [deployed(payload, settings, f"--vary {label(settings)}") for settings in tried]
    except ValueError as error:
        raise SystemExit(f"error: {error}") from None
    own = deployed(payload, {}, args.policy)
    print(f"({', '.join(names)}); the file deploys {label({n: own.get(n) for n in names})}")
    print(f"| column | {' | '.join(label(s) for s in tried)} |")
    print("|---|" + "---|" * len(tried))
    rates = np.zeros((len(columns), len(tried)))
    for c, (column, scene, world) in enumerate(columns):
        for k, config in enumerate(configs):
            policy.guard, policy.rule = config.guard, SubgoalRule.of_config(config)
            report = evaluate(policy, scene, episodes=args.episodes, stream="val", **world)
            rates[c, k] = report.summary()["success"]["rate"]
        print(f"| {column} | {' | '.join(f'{r:.2f}' for r in rates[c])} |", flush=True)
    average = rates.mean(axis=0)
    print(f"| average | {' | '.join(f'{r:.3f}' for r in average)} |")
    best = max(range(len(tried)), key=lambda k: (average[k], -k))
    print(f"best average: {label(tried[best])}")


if __name__ == "__main__":
    main()
