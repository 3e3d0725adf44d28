"""``hrlnav sweep-report``: a sweep folder's results per cell (scene, method, robot
visibility): the mean over seeds of the success, collision and timeout rates and the
navigation time, each with its spread (``stats.spread``) and per-seed values, beside the
paper's figure where its Table 1 or 3 has one. Markdown and JSON.

It reads the plan (``sweep.json``, for the seeds each cell should have) and each finished
trial's evaluation reports; a cell lists the seeds it still lacks. With ``shipped`` it
also evaluates, on the same test episodes, the policy shipped for the cell
(``policies/SCENE-METHOD.pt``, one seed, its own recipe) to set beside the seeds' spread.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from hrlnav.sweeps.plan import read_plan
from hrlnav.sweeps.stats import Spread, spread
from hrlnav.sweeps.trial import EVALUATIONS, is_finished

#: The metrics of a cell, each read from an evaluation's summary.
METRICS = ("success", "collision", "timeout", "nav_time")
#: Where the paper's figures for a trained scene are: its same-scene tables.
PAPER_TABLES = (1, 3)


@dataclasses.dataclass(frozen=True)
class Cell:
    """One (scene, method, visibility) over the seeds that finished (``per_seed``: by seed,
    None where a seed's policy never succeeded, so it has no navigation time)."""

    scene: str
    method: str
    robot_visible: bool
    seeds: tuple[int, ...]
    missing: tuple[int, ...]
    per_seed: dict[str, dict[int, float | None]]
    paper: dict[str, float | None] | None
    shipped: dict[str, float | None] | None = None
    """The shipped policy's metrics on the same episodes (``collect`` with ``shipped``)."""

    def spread(self, metric: str) -> Spread:
        """``metric`` over the seeds; a rate's interval within [0, 1]."""
        within = None if metric == "nav_time" else (0.0, 1.0)
        return spread([v for v in self.per_seed[metric].values() if v is not None], within)


def metric(summary: dict[str, Any], name: str) -> float | None:
    """A metric of ``Report.summary()``: a rate's share, or the navigation time."""
    value = summary[name]
    return value["rate"] if isinstance(value, dict) else value


def paper_figures(scene: str, method: str, size: float) -> dict[str, float | None] | None:
    """The paper's figures for ``method`` trained and tested on ``scene`` at ``size`` m
    (``hrlnav.evaluation.tables``' Tables 1 and 3), or None where it has none."""
    from hrlnav.evaluation.tables import TABLES

    for number in PAPER_TABLES:
        for cell in TABLES[number][1]():
            same = cell.trained_on == cell.scene == scene and cell.size == size
            if same and cell.method == method and cell.paper is not None:
                return {"table": number, **{k: getattr(cell.paper, k) for k in ("success", "collision", "nav_time")}}
    return None


def shipped_figures(scene: str, method: str, size: float, episodes: int, robot_visible: bool) -> dict | None:
    """The metrics of the policy shipped for ``method`` on ``scene``, under its own guard, on
    the cell's test episodes; None where none ships."""
    from hrlnav.evaluation.evaluate import evaluate
    from hrlnav.policies import shipped_policy
    from hrlnav.policies.learned import shipped_file

    if not shipped_file(method, scene).exists():
        return None
    policy = shipped_policy(method, scene)
    summary = evaluate(policy, scene, size=size, episodes=episodes, robot_visible=robot_visible).summary()
    return {m: metric(summary, m) for m in METRICS}


def collect(out: Path, shipped: bool = False) -> list[Cell]:
    """Every cell of the sweep folder ``out``, in its plan's order (with ``shipped``, the
    shipped policies' figures beside them)."""
    out = Path(out)
    trials = read_plan(out)["trials"]
    groups: dict[tuple[str, str], list[tuple[str, dict[str, Any]]]] = {}
    for name, record in trials.items():
        groups.setdefault((record["scene"], record["method"]), []).append((name, record))
    cells = []
    for (scene, method), members in groups.items():
        size = float(members[0][1]["config"]["world"]["size"])
        for visibility, file in EVALUATIONS.items():
            per_seed: dict[str, dict[int, float | None]] = {m: {} for m in METRICS}
            missing = []
            for name, record in members:
                if not is_finished(out / name):
                    missing.append(record["seed"])
                    continue
                summary = read_summary(out / name / file)
                for m in METRICS:
                    per_seed[m][record["seed"]] = metric(summary, m)
            seeds = tuple(per_seed["success"])
            visible = visibility == "visible"
            paper = paper_figures(scene, method, size)
            ours = shipped_figures(scene, method, size, members[0][1]["episodes"], visible) if shipped else None
            cells.append(Cell(scene, method, visible, seeds, tuple(missing), per_seed, paper, ours))
    return cells


def read_summary(path: Path) -> dict[str, Any]:
    """The summary of an evaluation report (``hrlnav eval --json``'s file)."""
    try:
        return json.loads(Path(path).read_text())["summary"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"{path} cannot be read as an evaluation report ({e})") from None


def _number(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _spread_text(s: Spread, digits: int) -> str:
    """``mean ± std [lo, hi]``: as much of it as the seeds allow."""
    if s.mean is None:
        return "-"
    if s.std is None or s.ci95 is None:
        return _number(s.mean, digits)
    return f"{s.mean:.{digits}f} ± {s.std:.{digits}f} [{s.ci95[0]:.{digits}f}, {s.ci95[1]:.{digits}f}]"


def format_markdown(out: Path, cells: list[Cell]) -> str:
    """The report as Markdown: a title line, then one row per cell (the shipped policy's
    columns where ``collect`` evaluated them)."""
    shipped = any(c.shipped is not None for c in cells)
    lines = [
        f"Sweep {Path(out).name}: mean ± standard deviation [95 % t-interval of the mean, rates' cut to "
        "[0, 1]] over seeds; "
        "nav time over the seeds whose policy succeeded at least once",
        "",
        "| scene | method | robot | seeds | success | collision | timeout | nav time s | success per seed "
        + ("| shipped success | shipped collision | shipped nav time s " if shipped else "")
        + "| paper success | paper collision | paper nav time s |",
        "|---|---|---|---|---|---|---|---|---|" + ("---|---|---|" if shipped else "") + "---|---|---|",
    ]
    for c in cells:
        seeds = f"{len(c.seeds)}" + (f" (missing {', '.join(map(str, c.missing))})" if c.missing else "")
        per_seed = ", ".join(f"{seed}: {_number(v, 3)}" for seed, v in c.per_seed["success"].items()) or "-"
        p = c.paper
        paper = (
            ["-"] * 3
            if p is None
            else [_number(p["success"], 2), _number(p["collision"], 2), _number(p["nav_time"], 2)]
        )
        lines.append(
            f"| {c.scene} | {c.method} | {'visible' if c.robot_visible else 'invisible'} | {seeds} | "
            + " | ".join(_spread_text(c.spread(m), 2 if m == "nav_time" else 3) for m in METRICS)
            + f" | {per_seed} | "
            + (
                "".join(f"{_number(q, 2 if m == 'nav_time' else 3)} | " for m, q in _shipped(c).items())
                if shipped
                else ""
            )
            + " | ".join(paper)
            + " |"
        )
    return "\n".join(lines)


def _shipped(cell: Cell) -> dict[str, float | None]:
    """The shipped policy's success, collision and nav time (None where none ships)."""
    return {m: (cell.shipped or {}).get(m) for m in ("success", "collision", "nav_time")}


def to_json(out: Path, cells: list[Cell]) -> str:
    """The report as JSON: per cell, each metric's spread and per-seed values."""
    rows = []
    for c in cells:
        metrics = {}
        for m in METRICS:
            s = c.spread(m)
            metrics[m] = {
                "n": s.n,
                "mean": s.mean,
                "std": s.std,
                "ci95": list(s.ci95) if s.ci95 is not None else None,
                "per_seed": {str(seed): v for seed, v in c.per_seed[m].items()},
            }
        rows.append(
            {
                "scene": c.scene,
                "method": c.method,
                "robot_visible": c.robot_visible,
                "seeds": list(c.seeds),
                "missing_seeds": list(c.missing),
                "metrics": metrics,
                "paper": c.paper,
                "shipped": c.shipped,
            }
        )
    return json.dumps(
        {"sweep": str(Path(out)), "interval": "95 % Student t of the mean, a rate's cut to [0, 1]", "cells": rows},
        indent=2,
    )
