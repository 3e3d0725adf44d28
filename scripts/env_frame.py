"""One ``rgb_array`` frame of a Gymnasium env, written as a PNG, and how long frames take:

    python scripts/env_frame.py --scene circle --seed 3 --steps 12 --out docs/img/env-frame.png

The robot walks straight at its goal (action (0, 1) in its frame, ORCA-protected), and
every step is rendered, as ``RecordVideo`` would; the frame after ``--steps`` steps (or
at the episode's end) is written. It prints the render time per frame: wall clock (mean
and slowest) and this process's CPU time, which a busy machine inflates less.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import hrlnav  # noqa: F401  (registers the ids)
from hrlnav.atomic import write_atomic


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default="Circle", type=str.capitalize, help="squeeze, circle, square, concentric")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--steps", type=int, default=12, help="steps before the frame that is written")
    parser.add_argument("--out", type=Path, required=True, help="the .png to write")
    args = parser.parse_args(argv)
    if args.steps < 1:
        raise SystemExit(f"error: --steps must be at least 1, got {args.steps}")
    if args.out.suffix.lower() != ".png":
        raise SystemExit(f"error: --out must be a .png file, got {str(args.out)!r}")
    if not args.out.parent.is_dir():
        raise SystemExit(f"error: directory {str(args.out.parent)!r} does not exist")

    env = gym.make(f"hrlnav/{args.scene}-v0", render_mode="rgb_array")
    env.reset(seed=args.seed)
    times = []
    frame = None
    for _ in range(args.steps):
        _, _, terminated, truncated, _ = env.step(np.array([0.0, 1.0], np.float32))
        start, cpu = time.perf_counter(), time.process_time()
        frame = env.render()
        times.append((time.perf_counter() - start, time.process_time() - cpu))
        if terminated or truncated:
            break
    env.close()

    from PIL import Image

    image = Image.fromarray(frame)
    write_atomic(args.out, lambda tmp: image.save(tmp, format="PNG", optimize=True))
    wall, cpu = 1000 * np.array(times).T
    print(
        f"wrote {args.out} ({frame.shape[1]} x {frame.shape[0]} px, after {len(times)} steps); "
        f"render over {len(times)} frames: wall mean {wall.mean():.1f} ms (slowest {wall.max():.1f}), "
        f"CPU mean {cpu.mean():.1f} ms"
    )


if __name__ == "__main__":
    main()
