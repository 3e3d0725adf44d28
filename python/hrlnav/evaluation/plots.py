"""Training curves of run folders (``hrlnav plot RUN [RUN ...]``): validation success,
validation collision and the training episodes' return against env steps, one panel
each, every run a line in each panel, read from the runs' ``progress.csv``.

Every trainer writes these columns (``hrlnav.runs``: ``VAL_FIELDS``, ``TRAIN_FIELDS``),
so runs of any method share a figure; a return is the sum of the reward its method
trains on, so returns compare runs of one method. A run that is still training plots
as far as it got.

The figure is written as PNG and PDF together (``hrlnav.atomic.write_atomic_together``):
both files are new, or both as they were. Matplotlib (Agg, without pyplot) is imported
only when drawing.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hrlnav.atomic import write_atomic_together

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["PANELS", "Curves", "read_run", "figure", "write_figure", "plot"]


@dataclasses.dataclass(frozen=True)
class Panel:
    """One panel: a progress.csv column against env steps."""

    column: str
    title: str
    rate: bool
    """A share in [0, 1] (the axis shows all of it)."""


PANELS = (
    Panel("val_success", "validation success", True),
    Panel("val_collision", "validation collision", True),
    Panel("episode_return", "training return (mean of the last 100 episodes)", False),
)
#: The columns a run's progress.csv must have.
COLUMNS = ("env_steps", *(p.column for p in PANELS))


@dataclasses.dataclass(frozen=True)
class Curves:
    """One run's curves: ``name`` for the legend; per panel column, the env steps of
    the rows that hold a value and the values (float64 (N,) each)."""

    name: str
    series: dict[str, tuple[np.ndarray, np.ndarray]]


def read_run(run: str | os.PathLike[str]) -> Curves:
    """The curves of the run folder ``run`` (named as given); ``ValueError`` naming the
    folder or file when it is missing, holds no progress.csv, lacks a column, holds a
    value that is not a number, or has no rows yet. A row still being written (cut
    short) is left out."""
    folder = Path(run)
    if not folder.exists():
        raise ValueError(f"run folder {run} does not exist")
    if not folder.is_dir():
        raise ValueError(f"{run} is a file, not a run folder")
    path = folder / "progress.csv"
    if not path.is_file():
        raise ValueError(f"{run} holds no progress.csv: not a training run folder")
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(
                f"{path} has no {', '.join(missing)} column{'s' if len(missing) > 1 else ''} "
                f"(written before hrlnav logged {'them' if len(missing) > 1 else 'it'}?)"
            )
        points: dict[str, list[tuple[float, float]]] = {p.column: [] for p in PANELS}
        rows = 0
        for row in reader:
            if None in row.values() or None in row:
                continue  # a row cut short
            rows += 1
            steps = _number(row, "env_steps", path, reader.line_num)
            for column, kept in points.items():
                if row[column] != "":
                    kept.append((steps, _number(row, column, path, reader.line_num)))
    if rows == 0:
        raise ValueError(f"{path} has no rows yet")
    series = {c: (np.array([s for s, _ in p], float), np.array([v for _, v in p], float)) for c, p in points.items()}
    return Curves(os.fspath(run), series)


def _number(row: dict[str, str], column: str, path: Path, line: int) -> float:
    try:
        value = float(row[column])
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise ValueError(f"{path} line {line}: {column} {row[column]!r} is not a number")
    return value


def figure(runs: list[Curves]) -> Figure:
    """One panel per ``PANELS`` entry side by side, one line per run in each (the same
    colour in every panel), the legend naming the runs in the first."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import EngFormatter

    fig = Figure(figsize=(4.6 * len(PANELS), 3.8), dpi=120)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(PANELS), sharex=True)
    for ax, panel in zip(axes, PANELS):
        for k, run in enumerate(runs):
            steps, values = run.series[panel.column]
            marker = "o" if panel.rate else None  # validations are sparse: show each
            ax.plot(steps, values, color=f"C{k % 10}", marker=marker, ms=3, lw=1.4, label=run.name)
        ax.set_title(panel.title, fontsize=10)
        ax.set_xlabel("env steps")
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))
        if panel.rate:
            ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


#: The files a figure is written as, by extension.
FORMATS = ("png", "pdf")


def targets(stem: str | os.PathLike[str]) -> tuple[Path, Path]:
    """The PNG and PDF files of ``stem``, a path without extension (as ``hrlnav render
    --out``); ``ValueError`` when it has one of theirs, is a folder, or its folder does
    not exist."""
    base = Path(stem)
    if base.suffix.lower().lstrip(".") in FORMATS:
        raise ValueError(f"--out takes a path without extension, got {os.fspath(stem)!r}: it writes .png and .pdf")
    if base.is_dir():
        raise ValueError(f"--out {os.fspath(stem)} is a folder: give a path without extension, e.g. {base / 'curves'}")
    if not base.parent.is_dir():
        raise ValueError(f"cannot write {base}.png: folder {base.parent} does not exist")
    png, pdf = (base.with_name(f"{base.name}.{ext}") for ext in FORMATS)
    return png, pdf


def write_figure(fig: Figure, stem: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Writes ``fig`` as ``stem``.png and ``stem``.pdf, together: both new, or (on any
    error) both as they were."""
    files = targets(stem)
    write_atomic_together({path: _saver(fig, path.suffix[1:]) for path in files})
    return files


def _saver(fig: Figure, fmt: str) -> Callable[[str], object]:
    return lambda tmp: fig.savefig(tmp, format=fmt)


def plot(runs: list[str | os.PathLike[str]], stem: str | os.PathLike[str]) -> tuple[Path, Path]:
    """``hrlnav plot``: the curves of ``runs`` on one figure, written as ``stem``.png and
    ``stem``.pdf; returns the two files. Every run is read (and refused, naming it)
    before anything is drawn."""
    targets(stem)
    curves = [read_run(run) for run in runs]
    return write_figure(figure(curves), stem)
