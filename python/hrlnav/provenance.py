"""What produced a result: the code (package version, git commit) and the machine (CPU,
the kernels torch picked for it, library versions).

A run is the same bits only on one machine and torch build: the same recipe and seed
on another CPU drift apart within the first validations (docs/reproduce.md, "Bits
across machines"), so run folders and reports record both.
"""

from __future__ import annotations

import functools
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any


@functools.cache
def git_commit() -> str | None:
    """The checkout's commit when hrlnav runs from a git checkout (an editable install),
    else None: an installed copy cannot tell which commit it was built from."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        done = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def cpu_model() -> str:
    """The CPU's model name as Linux reports it, else ``platform.processor()`` (often
    empty), else "unknown"."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                return value.strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


@functools.cache
def machine() -> dict[str, Any]:
    """The machine and libraries: the CPU model, torch's kernel level for it
    (``torch.backends.cpu.get_cpu_capability()``, e.g. AVX2 or AVX512), the host, the
    operating system and the versions of Python, torch and numpy."""
    import numpy as np
    import torch

    return {
        "cpu": cpu_model(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "node": platform.node(),
        "system": platform.platform(),
        "python": sys.version.split()[0],
        "torch": torch.__version__,
        "numpy": np.__version__,
    }


def provenance() -> dict[str, Any]:
    """The package version, the git commit and the machine, for a run folder or a report."""
    import hrlnav

    return {"hrlnav_version": hrlnav.__version__, "git_commit": git_commit(), "machine": machine()}
