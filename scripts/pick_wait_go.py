"""Picks the wait-go floor's wait per scene on the val stream and writes it to
``python/hrlnav/policies/wait-go.toml``, printing every wait's val success:

    python scripts/pick_wait_go.py [--episodes 500]

For each scene, every wait of ``WAITS`` runs on the same val episodes under the shipped
guard; the best success wins, the shorter wait among ties.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hrlnav.atomic import write_atomic
from hrlnav.baselines.wait_go import WAITS, WaitGoPolicy, read_waits
from hrlnav.evaluation.evaluate import evaluate
from hrlnav.policies import SHIPPED

SCENES = ("squeeze", "circle", "square", "concentric")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=500, help="val episodes per wait")
    parser.add_argument("--out", default=str(SHIPPED / "wait-go.toml"))
    args = parser.parse_args(argv)
    print("| scene | " + " | ".join(f"{w:g} s" for w in WAITS) + " | picked |")
    print("|---|" + "---|" * (len(WAITS) + 1))
    picked = {}
    for scene in SCENES:
        rates = [
            evaluate(WaitGoPolicy(w), scene, episodes=args.episodes, stream="val").summary()["success"]["rate"]
            for w in WAITS
        ]
        best = max(range(len(WAITS)), key=lambda k: (rates[k], -k))
        picked[scene] = WAITS[best]
        print(f"| {scene} | " + " | ".join(f"{r:.3f}" for r in rates) + f" | {WAITS[best]:g} s |", flush=True)
    text = (
        "# The wait-go floor's wait (s) per scene, picked on "
        f"{args.episodes} val episodes by scripts/pick_wait_go.py.\n\n[wait]\n"
        + "".join(f"{scene} = {wait}\n" for scene, wait in picked.items())
    )
    read_waits(text, args.out)
    write_atomic(Path(args.out), lambda tmp: Path(tmp).write_text(text))


if __name__ == "__main__":
    main()
