"""A sweep's folder: ``runs/NAME/sweep.json``, the plan (every trial the folder was asked
for, with what decides its result), beside one run folder per trial,
``runs/NAME/SCENE-METHOD-seedK/``.

A sweep run into a folder that holds a plan adds its new trials and refuses one whose
settings changed: a finished trial is never rerun, so its result would silently belong
to other settings than the file says.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from hrlnav.atomic import write_atomic
from hrlnav.sweeps.spec import Sweep

PLAN = "sweep.json"
FORMAT = "hrlnav-sweep-v1"


def write_plan(sweep: Sweep, out: Path) -> str:
    """Writes (or extends) ``out/sweep.json`` with ``sweep``'s trials; returns the file's
    SHA-256, by which a trial on another node checks that it sees the same folder. A
    trial already planned there with other settings is refused before anything is written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out} is a file, not a sweep folder")
    planned = read_plan(out)["trials"] if (out / PLAN).exists() else {}
    for trial in sweep.trials:
        before = planned.get(trial.name)
        if before is not None and before != trial.record():
            raise ValueError(
                f"{out} already holds trial {trial.name} with other settings ({_difference(before, trial.record())}): "
                f"use another --out, or delete {out / trial.name} and its entry to train it again"
            )
    trials = {**planned, **{trial.name: trial.record() for trial in sweep.trials}}
    text = json.dumps({"format": FORMAT, "sweep_file": str(sweep.source), "trials": trials}, indent=2)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / PLAN, lambda tmp: Path(tmp).write_text(text))
    return hashlib.sha256(text.encode()).hexdigest()


def read_plan(out: Path) -> dict[str, Any]:
    """The plan of the sweep folder ``out``; ``ValueError`` when it holds none."""
    path = Path(out) / PLAN
    try:
        plan = json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{out} holds no sweep (no {PLAN}): run hrlnav sweep SWEEP.toml --out {out} first") from None
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path} cannot be read as a sweep plan ({e})") from None
    if not isinstance(plan, dict) or plan.get("format") != FORMAT or not isinstance(plan.get("trials"), dict):
        raise ValueError(f"{path} is not an hrlnav sweep plan (expected format {FORMAT!r})")
    return plan


def _difference(before: dict[str, Any], now: dict[str, Any], prefix: str = "") -> str:
    """The first setting that differs between two trial records, as ``name: old -> new``."""
    for key in sorted(set(before) | set(now)):
        a, b = before.get(key), now.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            if a != b:
                return _difference(a, b, f"{prefix}{key}.")
        elif a != b:
            return f"{prefix}{key}: {a!r} -> {b!r}"
    return "none"
