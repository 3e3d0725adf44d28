"""What every trainer's run folder shares: the rule for taking one, its progress log
(``progress.csv``, TensorBoard scalars and hparams, the progress line) with the one
vocabulary every trainer logs in, the step a resume starts from, the threads a run
trains on, and the policy file a folder stands for (``checkpoint_file``). The
hierarchy's trainer and the learned baselines' use the same ones."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import signal
import sys
import threading
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrlnav.atomic import remove_orphans, write_atomic
from hrlnav.devices import usable_cores
from hrlnav.provenance import provenance

# What a run folder holds. A run folder is a folder holding any of these; its run reached
# a checkpoint when it holds checkpoint.pt (config.toml alone: killed before its first).
RUN_FILES = ("config.toml", "progress.csv", "checkpoint.pt", "best.pt", "branched_from.toml", "provenance.json")


def write_run_config(out: Path, config_toml: str, env_steps: int) -> None:
    """Writes a run's ``config.toml`` as it starts or resumes, and adds this start to its
    ``provenance.json`` (a list: the env-steps it started at, the code and the machine,
    ``hrlnav.provenance``), since a run's bits depend on every machine it ran on."""
    write_atomic(out / "config.toml", lambda tmp: Path(tmp).write_text(config_toml))
    path = out / "provenance.json"
    try:
        starts = json.loads(path.read_text()) if path.exists() else []
    except json.JSONDecodeError as e:
        raise ValueError(f"{path} is not the JSON list a run's starts are recorded in ({e})") from None
    starts.append({"env_steps": env_steps, **provenance()})
    write_atomic(path, lambda tmp: Path(tmp).write_text(json.dumps(starts, indent=2) + "\n"))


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


# -- the logging vocabulary ----------------------------------------------------------------
# Every trainer writes the same progress.csv columns where it measures the same thing, and
# TensorBoard gets each column under one tag: ``train/`` (the training episodes and the
# throughput), ``val/`` (the validations), and each method's own learning: ``low/`` and
# ``high/`` (the hierarchy's levels; mono's one level is ``low/``), ``value/`` (cadrl,
# lstm-rl, sarl) and ``ppo/`` (ppo-laser). docs/monitoring.md lists them.

#: Training episodes the ``train/`` rates and means are taken over (the last ones).
RECENT_EPISODES = 100
#: The columns every trainer's progress.csv starts with: the counts, then the last
#: ``RECENT_EPISODES`` training episodes' outcome shares, mean return and mean length.
TRAIN_FIELDS = ("env_steps", "episodes", "success", "collision", "timeout", "episode_return", "episode_length")
#: The columns of a validation's outcome shares (empty in rows without one).
VAL_FIELDS = ("val_success", "val_collision", "val_timeout")
#: The columns every trainer's progress.csv ends with: the wall clock since the (re)start.
CLOCK_FIELDS = ("steps_per_s", "seconds")

#: The TensorBoard tag of each column every trainer writes.
RUN_TAGS: dict[str, str] = {
    "episodes": "train/episodes",
    "success": "train/success_rate",
    "collision": "train/collision_rate",
    "timeout": "train/timeout_rate",
    "episode_return": "train/episode_return",
    "episode_length": "train/episode_length",
    "val_success": "val/success",
    "val_collision": "val/collision",
    "val_timeout": "val/timeout",
    "steps_per_s": "train/env_steps_per_s",
}
#: The best validation success so far, beside ``val/success`` (TensorBoard only).
BEST_VAL_TAG = "val/best_success"
#: The hierarchy's and mono's own columns: each level's losses and mean Q on its batches.
HRL_TAGS: dict[str, str] = {
    "low_critic": "low/critic_loss",
    "low_actor": "low/actor_loss",
    "low_q": "low/q",
    "high_critic": "high/critic_loss",
    "high_actor": "high/actor_loss",
    "high_q": "high/q",
}
#: The value baselines' own columns: exploration, regression loss, mean V on the batches.
VALUE_TAGS: dict[str, str] = {"epsilon": "value/epsilon", "loss": "value/loss", "v": "value/v"}
#: ppo-laser's own columns: the surrogate's and the value network's losses, the policy's
#: entropy, the mean V over the rollout.
PPO_TAGS: dict[str, str] = {
    "policy_loss": "ppo/policy_loss",
    "value_loss": "ppo/value_loss",
    "entropy": "ppo/entropy",
    "v": "ppo/v",
}
#: The columns TensorBoard does not get: its step axis, and a wall clock it keeps itself.
UNTAGGED = ("env_steps", "seconds")
#: The metrics the HParams dashboard shows beside a run's config (their latest values).
HPARAM_METRICS = ("val/success", BEST_VAL_TAG)


@dataclasses.dataclass(frozen=True)
class Outcomes:
    """The outcome shares of a set of episodes (a validation's, the recent training ones)."""

    success: float
    collision: float
    timeout: float

    @classmethod
    def of(cls, outcomes: Iterable[str]) -> Outcomes:
        seen = list(outcomes)
        n = max(len(seen), 1)
        return cls(seen.count("success") / n, seen.count("collision") / n, seen.count("timeout") / n)


class RecentEpisodes:
    """The last ``RECENT_EPISODES`` training episodes' outcomes, returns (the sum of the
    reward the method trains on) and lengths (env steps), and each world's running return.
    A checkpoint keeps the finished ones (``state_dict``); the running ones restart with
    the worlds (``restart``)."""

    def __init__(self, num_envs: int):
        self.outcomes: list[str] = []
        self.returns: list[float] = []
        self.lengths: list[int] = []
        self.running = np.zeros(num_envs)

    def restart(self) -> None:
        """Every world starts a fresh episode."""
        self.running[:] = 0.0

    def step(self, reward: np.ndarray, event: np.ndarray, ended: np.ndarray, info: dict[str, Any]) -> None:
        """One step of every world (``BatchSim.step``'s ``info``): ``reward`` (B,) joins
        the running returns but on the autoreset step, whose action was ignored; the
        episodes ``ended`` (B,) are recorded with the length the world measured."""
        self.running += np.where(event == "reset", 0.0, reward)
        for i in np.flatnonzero(ended):
            self.outcomes.append(str(event[i]))
            self.returns.append(float(self.running[i]))
            self.lengths.append(int(info["episode"]["steps"][i]))
            self.running[i] = 0.0
        del self.outcomes[:-RECENT_EPISODES], self.returns[:-RECENT_EPISODES], self.lengths[:-RECENT_EPISODES]

    def rates(self) -> Outcomes:
        """The outcome shares (all 0 before the first episode ends)."""
        return Outcomes.of(self.outcomes)

    def mean_return(self) -> float | None:
        return math.fsum(self.returns) / len(self.returns) if self.returns else None

    def mean_length(self) -> float | None:
        return sum(self.lengths) / len(self.lengths) if self.lengths else None

    def state_dict(self) -> dict[str, list]:
        return {"outcomes": list(self.outcomes), "returns": list(self.returns), "lengths": list(self.lengths)}

    def load_state_dict(self, state: dict[str, list] | list[str]) -> None:
        """A ``state_dict``, or what older checkpoints kept: the outcomes alone."""
        if isinstance(state, dict):
            self.outcomes = [str(o) for o in state["outcomes"]]
            self.returns = [float(r) for r in state["returns"]]
            self.lengths = [int(n) for n in state["lengths"]]
        else:
            self.outcomes, self.returns, self.lengths = [str(o) for o in state], [], []


class IntervalMeans:
    """Means over one logging interval of values the updates computed anyway (losses, Q).
    An update adds its scalar tensors: a GPU's are kept as they are, so it is never
    waited for, and a row reads them all in one transfer (``take``); a CPU's are read at
    once, which costs less than gathering them later. The means are exact sums
    (``math.fsum``), so a resumed run, which restores the interval's values
    (``state_dict``), logs the uninterrupted run's means."""

    def __init__(self) -> None:
        self.values: dict[str, list[torch.Tensor | float]] = {}

    def add(self, **values: torch.Tensor) -> None:
        for name, value in values.items():
            value = value.detach()
            self.values.setdefault(name, []).append(value.item() if value.device.type == "cpu" else value)

    def _floats(self) -> dict[str, list[float]]:
        tensors = [v for vs in self.values.values() for v in vs if isinstance(v, torch.Tensor)]
        read = iter(torch.stack(tensors).tolist() if tensors else [])
        return {
            name: [next(read) if isinstance(v, torch.Tensor) else v for v in vs] for name, vs in self.values.items()
        }

    def take(self) -> dict[str, float]:
        """Each value's mean since the last ``take``; starts the next interval."""
        floats, self.values = self._floats(), {}
        return {name: math.fsum(vs) / len(vs) for name, vs in floats.items() if vs}

    def state_dict(self) -> dict[str, list[float]]:
        return self._floats()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """A ``state_dict``; what older checkpoints kept (each loss's last value) starts
        the interval afresh."""
        self.values = {str(k): [float(x) for x in v] for k, v in state.items() if isinstance(v, list)}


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


def log_up_to(path: Path, env_steps: int, fields: tuple[str, ...]) -> list[dict[str, str]]:
    """Rewrites progress.csv (atomically, header first) with its rows up to ``env_steps``,
    the step the run (re)starts from, and returns them: a resumed run drops the rows its
    killed self wrote after the checkpoint and writes them again; a fresh run gets the
    header alone. Rows a kill cut short are dropped too."""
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
    return rows


def tensorboard_writer(out: Path, env_steps: int = 0):
    """A TensorBoard writer when the tensorboard package is installed; the CSV always. A
    resumed run hides the events its killed self logged after the checkpoint."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(str(out / "tensorboard"), purge_step=env_steps + 1 if env_steps else None)


def hparams_of(config: dict[str, Any]) -> dict[str, float | str]:
    """A run's nested config (``as_dict``) as the HParams dashboard's values, by
    ``section.field``: numbers and text as they are, flags as ``true``/``false``, a
    non-finite number as text; unset fields (None) are left out."""
    flat: dict[str, float | str] = {}
    for section, fields in config.items():
        for name, value in fields.items():
            if value is None:
                continue
            if isinstance(value, bool):
                value = str(value).lower()
            elif isinstance(value, (int, float)) and not math.isfinite(value):
                value = str(value)
            elif not isinstance(value, (int, float, str)):
                value = str(value)
            flat[f"{section}.{name}"] = value
    return flat


def write_hparams(writer: Any, config: dict[str, Any]) -> None:
    """The run's config as hparams, with ``HPARAM_METRICS`` as its metrics: the dashboard
    reads their latest scalars, so a run shows its final and best validation success as
    it goes. A resumed run writes the same again, which the dashboard reads as one."""
    from torch.utils.tensorboard.summary import hparams

    experiment, start, _ = hparams(hparams_of(config), dict.fromkeys(HPARAM_METRICS, 0.0))
    writer.file_writer.add_summary(experiment)
    writer.file_writer.add_summary(start)


class ProgressLog:
    """A run's ``progress.csv`` (columns ``fields``: ``TRAIN_FIELDS``, the method's own,
    ``VAL_FIELDS``, ``CLOCK_FIELDS``), its TensorBoard scalars (each column under its tag in
    ``RUN_TAGS`` or the method's ``tags``) and hparams (``config``, the run's nested config),
    and the progress line, from the step ``env_steps`` it (re)starts at: rows a killed run
    wrote after its checkpoint are dropped and written again."""

    def __init__(
        self,
        out: Path,
        env_steps: int,
        fields: tuple[str, ...],
        total: int,
        tags: dict[str, str],
        config: dict[str, Any],
    ):
        self.tags = {**RUN_TAGS, **tags}
        untagged = [f for f in fields if f not in self.tags and f not in UNTAGGED]
        if untagged:
            raise ValueError(f"progress.csv columns without a TensorBoard tag: {', '.join(untagged)}")
        path = Path(out) / "progress.csv"
        kept = log_up_to(path, env_steps, fields)
        self.best_val = max((float(row["val_success"]) for row in kept if row.get("val_success")), default=None)
        self.file = path.open("a", newline="")
        self.csv = csv.DictWriter(self.file, fieldnames=fields)
        self.writer = tensorboard_writer(Path(out), env_steps)
        if self.writer is not None:
            write_hparams(self.writer, config)
        self.start, self.steps_at_start = time.perf_counter(), env_steps
        self.total = total

    def write(
        self, env_steps: int, episodes: int, recent: RecentEpisodes, val: Outcomes | None, **values: float
    ) -> None:
        """One row: the counts, the ``recent`` training episodes' outcome shares, mean
        return and length, the method's own ``values``, a validation (or None), and the
        wall clock since the (re)start."""
        elapsed = time.perf_counter() - self.start
        rate = round((env_steps - self.steps_at_start) / max(elapsed, 1e-9), 1)
        rates, mean_return, mean_length = recent.rates(), recent.mean_return(), recent.mean_length()
        row = dict(
            env_steps=env_steps,
            episodes=episodes,
            success=round(rates.success, 4),
            collision=round(rates.collision, 4),
            timeout=round(rates.timeout, 4),
            episode_return=None if mean_return is None else round(mean_return, 4),
            episode_length=None if mean_length is None else round(mean_length, 2),
            **values,
            val_success=None if val is None else val.success,
            val_collision=None if val is None else val.collision,
            val_timeout=None if val is None else val.timeout,
            steps_per_s=rate,
            seconds=round(elapsed, 1),
        )
        self.csv.writerow(row)
        self.file.flush()
        if val is not None:
            self.best_val = val.success if self.best_val is None else max(self.best_val, val.success)
        if self.writer is not None:
            for k, v in row.items():
                if isinstance(v, (int, float)) and k in self.tags:
                    self.writer.add_scalar(self.tags[k], v, env_steps)
            if val is not None:
                self.writer.add_scalar(BEST_VAL_TAG, self.best_val, env_steps)
        print_progress(
            min(env_steps, self.total),
            self.total,
            rates.success,
            rates.collision,
            rate,
            None if val is None else val.success,
        )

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
