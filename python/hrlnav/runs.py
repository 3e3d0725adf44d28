"""What every trainer's run folder shares: the rule for taking one, its progress log
(``progress.csv``, TensorBoard scalars, the progress line), the step a resume starts
from, the threads a run trains on, and the policy file a folder stands for
(``checkpoint_file``). The hierarchy's trainer and the learned baselines' use the same ones."""

from __future__ import annotations

import csv
import math
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

from hrlnav.atomic import remove_orphans, write_atomic
from hrlnav.devices import usable_cores

# What a run folder holds. A run folder is a folder holding any of these; its run reached
# a checkpoint when it holds checkpoint.pt (config.toml alone: killed before its first).
RUN_FILES = ("config.toml", "progress.csv", "checkpoint.pt", "best.pt", "branched_from.toml")


def claim_run_folder(out: Path, purpose: str, run_files: tuple[str, ...] = RUN_FILES) -> None:
    """The one rule for a run folder, for each way into one (``purpose``): ``new`` (train,
    and a branch's ``--out``) takes a folder that does not exist or holds no run files;
    ``resume`` takes a folder whose run reached a checkpoint. Refusals (``ValueError``
    saying how to go on) touch nothing; an accepted folder loses the temporary files a
    kill during a write left of its run files."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out} is a file, not a run folder")
    held = [name for name in run_files if (out / name).exists()]
    if purpose == "new":
        if "checkpoint.pt" in held:
            raise ValueError(
                f"{out} already holds a run: use --resume {out} to continue it, or another --out "
                f"(or delete the folder to start again)"
            )
        if held:
            raise ValueError(
                f"{out} already holds a run that never reached its first checkpoint "
                f"({', '.join(held)}): delete the folder to start it again, or use another --out"
            )
    elif purpose == "resume":
        if not held:
            raise ValueError(f"{out} holds no run to resume (no {' or '.join(run_files[:3])})")
        if "checkpoint.pt" not in held:
            raise ValueError(
                f"{out} holds a run that never reached its first checkpoint, so it cannot resume: "
                f"delete the folder and train it again"
            )
    else:
        raise ValueError(f"purpose must be new or resume, got {purpose!r}")
    remove_orphans(out, run_files)


def checkpoint_file(source: Path) -> Path:
    """The file that ``--checkpoint SOURCE`` (eval, render, export) names: SOURCE itself,
    or, for a run folder, its ``best.pt``: the best validation, which is what ships. A
    folder without one is refused, saying what to pass instead."""
    source = Path(source)
    if not source.is_dir():
        return source
    if (source / "best.pt").is_file():
        return source / "best.pt"
    latest = source / "checkpoint.pt"
    if latest.is_file():
        raise ValueError(f"{source} holds no best.pt yet (no validation): pass {latest} for its latest weights")
    raise ValueError(f"{source} is a folder without best.pt or checkpoint.pt: not a run folder")


def print_progress(done: int, total: int, success: float, collision: float, rate: float, val: float | None) -> None:
    width = 30
    filled = int(width * done / total)
    bar = "#" * filled + "." * (width - filled)
    eta = (total - done) / rate if rate > 0 else math.inf
    extra = f" val success {val:.2f}" if val is not None else ""
    print(
        f"\r[{bar}] {done}/{total} steps  success {success:.2f}  collision {collision:.2f}  "
        f"{rate:.0f} steps/s  eta {eta / 60:.1f} min{extra}   ",
        end="",
        file=sys.stderr,
        flush=True,
    )


def log_up_to(path: Path, env_steps: int, fields: tuple[str, ...]) -> None:
    """Rewrites progress.csv (atomically, header first) with its rows up to ``env_steps``,
    the step the run (re)starts from: a resumed run drops the rows its killed self wrote
    after the checkpoint and writes them again; a fresh run gets the header alone. Rows
    a kill cut short are dropped too."""
    rows = []
    if path.exists():
        with path.open(newline="") as f:
            for row in csv.DictReader(f):
                try:
                    if None in row.values() or None in row or int(row["env_steps"]) > env_steps:
                        continue
                except (KeyError, ValueError):
                    continue
                rows.append(row)

    def write(tmp: str) -> None:
        with open(tmp, "w", newline="") as f:
            log = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
            log.writeheader()
            log.writerows(rows)

    write_atomic(path, write)


def tensorboard_writer(out: Path, env_steps: int = 0):
    """A TensorBoard writer when the tensorboard package is installed; the CSV always. A
    resumed run hides the events its killed self logged after the checkpoint."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(str(out / "tensorboard"), purge_step=env_steps + 1 if env_steps else None)


class ProgressLog:
    """A run's ``progress.csv`` (columns ``fields``), TensorBoard scalars and progress
    line, from the step ``env_steps`` it (re)starts at: rows a killed run wrote after its
    checkpoint are dropped and written again. ``namespace`` prefixes the scalars' names
    (``sarl/loss``), so runs of several methods can share one TensorBoard."""

    def __init__(self, out: Path, env_steps: int, fields: tuple[str, ...], total: int, namespace: str = ""):
        path = Path(out) / "progress.csv"
        log_up_to(path, env_steps, fields)
        self.file = path.open("a", newline="")
        self.csv = csv.DictWriter(self.file, fieldnames=fields)
        self.writer = tensorboard_writer(Path(out), env_steps)
        self.start, self.steps_at_start = time.perf_counter(), env_steps
        self.total, self.namespace = total, namespace

    def write(
        self, env_steps: int, episodes: int, success: float, collision: float, val: float | None, **values: Any
    ) -> None:
        """One row: the counts, the last 100 training episodes' rates, a validation (or
        None), the method's own ``values``, and the wall clock since the (re)start."""
        elapsed = time.perf_counter() - self.start
        rate = round((env_steps - self.steps_at_start) / max(elapsed, 1e-9), 1)
        row = dict(
            env_steps=env_steps,
            episodes=episodes,
            success=round(success, 4),
            collision=round(collision, 4),
            val_success=val,
            steps_per_s=rate,
            seconds=round(elapsed, 1),
            **values,
        )
        self.csv.writerow(row)
        self.file.flush()
        if self.writer is not None:
            for k, v in row.items():
                if isinstance(v, (int, float)) and k != "env_steps":
                    self.writer.add_scalar(self.namespace + k, v, env_steps)
        print_progress(min(env_steps, self.total), self.total, success, collision, rate, val)

    def close(self) -> None:
        self.file.close()
        if self.writer is not None:
            self.writer.close()
        print(file=sys.stderr)


def steps_of(payload: dict[str, Any], path: Path) -> int:
    """The env steps a checkpoint was saved at."""
    counters = payload.get("counters", {})
    try:
        return int(counters.get("env_steps", 0))
    except (AttributeError, TypeError, ValueError):
        raise ValueError(f"checkpoint {path} has no readable env_steps: not a run's checkpoint.pt") from None


def resume_point(out: Path, steps: int | None, config_of) -> tuple[Any, dict[str, Any]]:
    """(config, checkpoint) a resume of the run in ``out`` continues from: the saved config
    read by ``config_of(saved, source)``, with ``steps`` as its new total when given
    (which must lie past the checkpoint's)."""
    from hrlnav.hrl import checkpoint

    claim_run_folder(out, "resume")
    path = Path(out) / "checkpoint.pt"
    payload, saved = checkpoint.load_run(path)
    config = config_of(saved, str(path))
    if steps is not None:
        config = config.updated({"run.steps": steps}, "--steps")
        done = steps_of(payload, path)
        if config.run.steps <= done:
            raise ValueError(
                f"--steps {config.run.steps} is not past the checkpoint's {done} steps: a resume "
                f"continues from there (steps counts them too)"
            )
    return config, payload


def with_threads_resolved(config: Any) -> Any:
    """``config`` (any trainer's) with ``run.torch_threads`` 0 made the cores this process
    may use (``usable_cores``, at most the field's bound), so that the config a run saves,
    which its resume and its branches read, names the threads it ran on."""
    if config.run.torch_threads != 0:
        return config
    bound = config.RANGES["run.torch_threads"].high
    return config.updated({"run.torch_threads": min(usable_cores(), int(bound))}, "run.torch_threads = 0")


def outcome_rates(recent: list[str]) -> tuple[float, float]:
    """The success and collision shares of the recent training episodes' outcomes."""
    n = max(len(recent), 1)
    return recent.count("success") / n, recent.count("collision") / n


class Interrupted(Exception):
    """A run that stopped on SIGINT or SIGTERM (``signum``) after writing its checkpoint at
    ``steps`` env steps into ``out``; ``hrlnav train`` exits with 128 + ``signum``."""

    def __init__(self, signum: int, out: Path, steps: int):
        super().__init__(f"stopped by {signal.Signals(signum).name} at {steps} env steps; checkpoint saved")
        self.signum, self.out, self.steps = signum, out, steps


class StopSignals:
    """While a run trains: the first SIGINT (Ctrl-C) or SIGTERM asks it to stop once its
    current step is done (``received`` is set; the run checkpoints and raises
    ``Interrupted``); a second exits at once, which can leave no more than a temporary
    file, as every write is atomic and the next start removes those. Outside the main
    thread (where signals cannot be caught) it does nothing."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.received: int | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in self.SIGNALS}
        return self

    def __exit__(self, *exc: object) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)

    def checkpoint_if_stopped(self, trainer: Any, stop: int) -> None:
        """After the training loop: a run a signal stopped short of ``stop`` env steps
        writes its checkpoint (``trainer.save_checkpoint``) and raises ``Interrupted``."""
        if self.received is not None and trainer.env_steps < stop:
            trainer.save_checkpoint()
            raise Interrupted(self.received, trainer.out, trainer.env_steps)

    def _handle(self, signum: int, frame: object) -> None:
        if self.received is not None:
            raise SystemExit(128 + signum)
        self.received = signum
        print(f"\n{signal.Signals(signum).name}: stopping after this step (once more to stop at once)", file=sys.stderr)
