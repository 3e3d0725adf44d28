"""Whether two sweep folders of the same sweep file trained the same policies: for each
trial both finished, whether its exported weights are equal bit for bit and whether its
evaluations agree, episode for episode:

    python scripts/compare_sweeps.py runs/A runs/B

It checks that where a trial ran (a local Ray, another node of a cluster) does not change
what it trained. The policy files themselves differ byte for byte even then: torch names
the archive inside after the temporary file each was written to.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from hrlnav.hrl import checkpoint
from hrlnav.sweeps.trial import EVALUATIONS, POLICY, is_finished


def same_weights(a: Path, b: Path) -> bool:
    """Whether two policy files hold the same tensors (names, dtypes and values)."""

    def tensors(payload, prefix=""):
        if isinstance(payload, torch.Tensor):
            yield prefix, payload
        elif isinstance(payload, dict):
            for k in sorted(payload):
                yield from tensors(payload[k], f"{prefix}/{k}")

    x, y = dict(tensors(checkpoint.load(a))), dict(tensors(checkpoint.load(b)))
    return x.keys() == y.keys() and all(x[k].dtype == y[k].dtype and torch.equal(x[k], y[k]) for k in x)


def same_episodes(a: Path, b: Path) -> bool:
    """Whether two evaluation reports played the same episodes to the same ends."""
    return json.loads(a.read_text())["episodes"] == json.loads(b.read_text())["episodes"]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first", type=Path, help="a sweep folder")
    parser.add_argument("second", type=Path, help="another folder of the same sweep file")
    args = parser.parse_args(argv)
    names = sorted(p.name for p in args.first.iterdir() if is_finished(p) and is_finished(args.second / p.name))
    for name in names:
        a, b = args.first / name, args.second / name
        weights = "same weights" if same_weights(a / POLICY, b / POLICY) else "OTHER WEIGHTS"
        episodes = [v for v, f in EVALUATIONS.items() if not same_episodes(a / f, b / f)]
        played = f"other episodes robot {', '.join(episodes)}" if episodes else "same episodes"
        print(f"{name}: {weights}, {played}")
    print(f"{len(names)} trials finished in both")


if __name__ == "__main__":
    main()
