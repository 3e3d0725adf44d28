"""One low-level update eager and under ``torch.compile``, on the trainer of a recipe:

    python scripts/compiled_update.py [--config configs/fast/circle-hrl.toml] [--what modules|update]

``modules`` compiles the four low-level networks, ``update`` the whole
``Trainer.update_low``. Prints the eager update's mean time, the first compiled call
(compilation included) and the compiled update's mean time. The trainer does not
compile: on this CPU the compiled update was the slower (docs/reproduce.md).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch

from hrlnav.hrl.config import TrainConfig
from hrlnav.hrl.trainer import Trainer


def mean_ms(fn, calls: int = 50) -> float:
    for _ in range(5):
        fn()
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=Path("configs/fast/circle-hrl.toml"))
    parser.add_argument("--what", choices=["modules", "update"], default="modules")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    config = TrainConfig.from_toml(args.config).updated({"run.torch_threads": args.threads}, "--threads")
    trainer = Trainer(config, Path(tempfile.mkdtemp()))
    while len(trainer.replay) < config.low.learning_starts:
        trainer.collect_step()
    print(f"eager update: {mean_ms(trainer.update_low):.1f} ms")
    update = trainer.update_low
    if args.what == "modules":
        for name in ("actor", "critic", "actor_target", "critic_target"):
            getattr(trainer, name).compile()
    else:
        update = torch.compile(trainer.update_low)
    start = time.perf_counter()
    update()
    print(f"first compiled call: {time.perf_counter() - start:.1f} s")
    print(f"compiled update ({args.what}): {mean_ms(update):.1f} ms")


if __name__ == "__main__":
    main()
