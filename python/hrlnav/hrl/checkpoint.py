"""Checkpoints: written atomically, read with a clear error when truncated or foreign.

A checkpoint is a ``torch.save`` of plain containers, tensors and numbers only (numpy
arrays become tensors), so it loads with ``weights_only=True``: opening one never runs
code from the file.
"""

from __future__ import annotations

import contextlib
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrlnav.atomic import write_atomic

FORMAT = "hrlnav-checkpoint-v1"


def to_storable(obj: Any) -> Any:
    """numpy arrays -> tensors, numpy scalars -> Python numbers, recursively."""
    if isinstance(obj, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(obj))
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: to_storable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_storable(v) for v in obj)
    return obj


def from_storable(obj: Any) -> Any:
    """Tensors -> numpy arrays, recursively (the inverse of ``to_storable`` for replay
    state; network state dicts are read from the raw checkpoint instead)."""
    if isinstance(obj, torch.Tensor):
        return obj.numpy()
    if isinstance(obj, dict):
        return {k: from_storable(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [from_storable(v) for v in obj]
    return obj


def save(payload: dict[str, Any], path: Path) -> None:
    """Writes ``payload`` to ``path`` through a temporary file in the same folder and a
    rename, so ``path`` is always either the old checkpoint or the whole new one."""
    payload = {"format": FORMAT, **to_storable(payload)}

    def write(tmp: str) -> None:
        try:
            torch.save(payload, tmp)
        except RuntimeError as e:  # torch's word for a write that stopped short
            raise OSError(f"could not write checkpoint {path}; is the disk full? ({e})") from None

    write_atomic(path, write)


def load(path: Path) -> dict[str, Any]:
    """Reads a checkpoint; ``ValueError`` naming the file when it is missing, truncated,
    corrupt or not an hrlnav checkpoint."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint {path} does not exist")
    damage = zip_damage(path)
    if damage is not None:
        raise ValueError(f"checkpoint {path} is truncated or corrupt ({damage})")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # torch raises many types for a damaged zip or pickle
        raise ValueError(f"checkpoint {path} is truncated or corrupt ({type(e).__name__}: {_reason(e)})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{path} is not an hrlnav checkpoint (expected format {FORMAT!r})")
    return payload


def zip_damage(path: Path) -> str | None:
    """What is wrong with the zip archive that ``torch.save`` wrote to ``path``, or None:
    torch checks no CRC, so without this a flipped byte loads as wrong weights, and its
    own words for a cut file run to paragraphs of advice."""
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except zipfile.BadZipFile:
        return "not a whole zip archive, which torch.save writes"
    except (OSError, EOFError, zipfile.LargeZipFile, NotImplementedError, ValueError) as e:
        return f"{type(e).__name__}: {first_line(e)}"
    return None if bad is None else f"its {bad.split('/', 1)[-1]} fails its CRC check"


def load_run(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """A training checkpoint and the config it saved: ``ValueError`` when the file is
    no checkpoint (``load``) or one without a training config (a policy file has one,
    a foreign file with our format tag may not)."""
    payload = load(path)
    config = payload.get("config")
    if not isinstance(config, dict):
        raise ValueError(f"checkpoint {path} holds no training config: not a run's checkpoint.pt")
    return payload, config


def _reason(error: BaseException) -> str:
    """What went wrong reading a file, without torch's advice: a weights-only refusal
    names its cause after "WeightsUnpickler error:" (a foreign pickle, or bytes that are
    no pickle at all), anything else in its first sentence."""
    text = str(error)
    if "WeightsUnpickler error:" in text:
        cause = " ".join(text.split("WeightsUnpickler error:", 1)[1].split("Check the documentation")[0].split())
        return f"not plain tensors and numbers: {cause}" if cause else "not plain tensors and numbers"
    return first_line(error).split(". ")[0]


def first_line(error: BaseException, limit: int = 200) -> str:
    """An exception's message up to its first line break (torch appends paragraphs of
    advice), at most ``limit`` characters."""
    lines = str(error).strip().splitlines()
    text = lines[0] if lines else ""
    return text if len(text) <= limit else text[: limit - 3] + "..."


@contextlib.contextmanager
def restoring() -> Iterator[None]:
    """Around a trainer's restore from a checkpoint payload: whatever a payload of another
    trainer or version breaks becomes one ``ValueError`` of one line."""
    try:
        yield
    except (AttributeError, IndexError, KeyError, RuntimeError, TypeError, ValueError) as e:
        raise ValueError(f"checkpoint does not match this trainer ({type(e).__name__}: {first_line(e)})") from None
