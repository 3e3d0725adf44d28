"""Where torch runs: ``--device cpu|cuda|auto`` of ``hrlnav train`` and ``eval``, and on
how many CPU cores (``usable_cores``, what a config's ``torch_threads = 0`` means).

CPU is the default and the only place results are the same bits on every run (SPEC's
determinism rules); CUDA trades that for speed where a GPU is present."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch

DEVICES = ("cpu", "cuda", "auto")


def torch_device(name: str) -> torch.device:
    """``cpu``, ``cuda`` (refused without a usable GPU) or ``auto`` (CUDA when usable)."""
    import torch  # here, so that configs can name devices without importing torch

    if name not in DEVICES:
        raise ValueError(f"device must be one of {', '.join(DEVICES)}, got {name!r}")
    if name == "cpu" or (name == "auto" and not torch.cuda.is_available()):
        return torch.device("cpu")
    if not torch.cuda.is_available():
        raise ValueError("device 'cuda' asked for, but torch sees no CUDA GPU (torch.cuda.is_available() is False)")
    return torch.device("cuda")


def usable_cores() -> int:
    """The CPU cores this process may run on: its affinity mask where the OS keeps one (a
    ``taskset`` or a container's cpuset gives fewer than the machine has), else the count."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1
