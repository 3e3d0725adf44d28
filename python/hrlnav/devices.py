"""Where torch runs: ``--device cpu|cuda|auto`` of ``hrlnav train`` and ``eval``.

CPU is the default and the only place results are the same bits on every run (SPEC's
determinism rules); CUDA trades that for speed where a GPU is present."""

from __future__ import annotations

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
