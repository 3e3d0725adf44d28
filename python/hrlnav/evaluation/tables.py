"""The paper's Tables 1-3, rerun on the shipped policies: ``hrlnav table N``; and the
resilience grid beyond the paper, ``hrlnav table resilience``.

Each table is a list of cells, one per (column, method); a cell names the shipped
policy (``policies/SCENE-KIND.pt``, trained at size 8), the scene and size it is tested
on, and the paper's figures for "Our model" (or the mono-layer ablation) where the
paper has them. Two ORCA baseline rows: ``orca`` under the shipped hierarchy's guard
(the same margin and imminent horizon), and ``orca, bare`` under the spec's bare
protection (``Guard.bare``). Neither has paper figures: the paper's tables do not list
plain ORCA. Table 3 adds ``hrl, route demo`` (``policies/concentric-route.pt``), the
concentric hierarchy whose high actor began as a copy of a scripted route; it has no
paper figures either, as it is not the paper's method. ``wait-go`` is the scripted
floor (``baselines.wait_go``): it waits the training scene's wait, picked on the val
stream, then heads straight for the goal under the hierarchy's guard.

The learned baselines (CADRL, LSTM-RL, SARL, Long et al.'s ``ppo-laser``, SPEC 7) have
two rows each: ``NAME`` as they trained and as their authors ran them, with no ORCA
protection (the paper's figures sit beside these), and ``NAME, guarded`` under the
shipped hierarchy's guard, so that a row pair compares policies under the same guard.

The resilience grid tests every row, each policy trained on its scene's own crowd, in
denser, varied and never-clearing crowds of circle and square and in the obstacle scenes
(``RESILIENCE_CROWDS``, docs/worlds.md), plus the hierarchy trained on a mix of them
(``hrl-mix``); its columns have no paper figures, and its text ends with each row's
average over the grid.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hrlnav.baselines.orca import OrcaPolicy
from hrlnav.baselines.wait_go import WaitGoPolicy
from hrlnav.evaluation.evaluate import evaluate
from hrlnav.methods import BASELINES
from hrlnav.policies import Policy, shipped_policy
from hrlnav.sim.guard import Guard

#: Suffix of a learned baseline's row under the hierarchy's guard.
GUARDED = ", guarded"
#: The rows of every column: the shipped hierarchical and mono policies, each learned
#: baseline as trained and guarded, the wait-go floor, then ORCA.
METHODS = (
    "hrl",
    "mono",
    *(row for name in BASELINES for row in (name, name + GUARDED)),
    "wait-go",
    "orca",
    "orca, bare",
)
#: The resilience grid adds the hierarchy trained on a mix of scenes and crowds.
MIX = "hrl-mix"
#: Table 3 adds the concentric hierarchy that began from a scripted route (not the paper's method).
ROUTE = "hrl, route demo"


@dataclasses.dataclass(frozen=True)
class PaperFigures:
    success: float
    collision: float
    nav_time: float | None
    energy: tuple[float, float, float] | None = None


@dataclasses.dataclass(frozen=True)
class Cell:
    column: str
    method: str  # one of METHODS, or ROUTE (Table 3)
    trained_on: str
    scene: str
    size: float
    paper: PaperFigures | None = None
    world: dict[str, Any] = dataclasses.field(default_factory=dict)
    """``BatchSim`` settings of the cell's world beyond the scene's (``humans``, ...)."""


def _table1() -> list[Cell]:
    paper = {
        ("squeeze", "hrl"): PaperFigures(0.96, 0.04, 8.5, (29.5, 32.5, 41.0)),
        ("circle", "hrl"): PaperFigures(0.96, 0.04, 9.66, (23.3, 28.8, 38.0)),
        ("square", "hrl"): PaperFigures(1.0, 0.0, 6.76, (2.8, 22.4, 41.0)),
        ("squeeze", "cadrl"): PaperFigures(0.95, 0.05, 9.96, (31.2, 36.8, 51.6)),
        ("squeeze", "sarl"): PaperFigures(0.93, 0.07, 9.77, (32.5, 38.0, 49.0)),
        ("circle", "sarl"): PaperFigures(0.93, 0.01, 10.93, (32.7, 37.9, 46.4)),
        ("square", "sarl"): PaperFigures(0.96, 0.0, 8.23, (6.0, 29.6, 68.3)),
        ("squeeze", "ppo-laser"): PaperFigures(0.76, 0.24, 10.25, (37.3, 37.3, 37.3)),
        ("circle", "ppo-laser"): PaperFigures(0.7, 0.3, 8.8, (30.6, 30.6, 30.6)),
        ("square", "ppo-laser"): PaperFigures(0.53, 0.47, 5.61, (4.9, 16.3, 43.0)),
    }
    return [
        Cell(scene, method, scene, scene, 8.0, paper.get((scene, method)))
        for scene in ("squeeze", "circle", "square")
        for method in METHODS
    ]


def _table2() -> list[Cell]:
    columns = [
        ("squeeze 8 m -> 16 m", "squeeze", "squeeze", 16.0),
        ("circle 8 m -> 16 m", "circle", "circle", 16.0),
        ("square 8 m -> 16 m", "square", "square", 16.0),
        ("squeeze -> circle", "squeeze", "circle", 8.0),
        ("squeeze -> square", "squeeze", "square", 8.0),
    ]
    # By column, the paper's figures for its method, CADRL (squeeze only: it trains with
    # one human), SARL and Long et al.; None where the paper prints a dash.
    paper: dict[str, dict[str, PaperFigures]] = {
        "squeeze 8 m -> 16 m": {
            "hrl": PaperFigures(0.96, 0.04, 18.07, (66.3, 70.5, 74.9)),
            "cadrl": PaperFigures(0.03, 0.02, 20.08, (79.3, 82.9, 86.3)),
            "sarl": PaperFigures(0.0, 0.05, None),
            "ppo-laser": PaperFigures(0.88, 0.12, 21.50, (82.4, 82.4, 82.4)),
        },
        "circle 8 m -> 16 m": {
            "hrl": PaperFigures(0.95, 0.0, 18.07, (48.7, 64.2, 70.8)),
            "sarl": PaperFigures(0.0, 0.05, None),
            "ppo-laser": PaperFigures(0.71, 0.29, 17.00, (64.6, 64.6, 64.6)),
        },
        "square 8 m -> 16 m": {
            "hrl": PaperFigures(0.92, 0.0, 12.62, (11.1, 49.6, 76.2)),
            "sarl": PaperFigures(0.49, 0.0, 10.73, (9.0, 57.2, 77.0)),
            "ppo-laser": PaperFigures(0.54, 0.31, 11.88, (2.9, 43.2, 76.0)),
        },
        "squeeze -> circle": {
            "hrl": PaperFigures(0.99, 0.0, 9.54, (25.3, 29.7, 39.3)),
            "cadrl": PaperFigures(0.65, 0.03, 12.94, (25.7, 103.4, 165.9)),
            "sarl": PaperFigures(0.83, 0.17, 8.48, (31.5, 33.4, 43.5)),
            "ppo-laser": PaperFigures(0.82, 0.18, 8.25, (30.4, 30.4, 30.4)),
        },
        "squeeze -> square": {
            "hrl": PaperFigures(0.92, 0.0, 8.92, (1.1, 23.8, 57.1)),
            "cadrl": PaperFigures(0.67, 0.03, 7.40, (6.0, 25.2, 61.5)),
            "sarl": PaperFigures(0.89, 0.11, 6.60, (6.0, 24.8, 47.6)),
            "ppo-laser": PaperFigures(0.79, 0.21, 6.40, (3.0, 21.0, 41.6)),
        },
    }
    return [
        Cell(column, method, trained, scene, size, paper[column].get(method))
        for column, trained, scene, size in columns
        for method in METHODS
    ]


def _table3() -> list[Cell]:
    paper = {"hrl": PaperFigures(0.99, 0.0, 20.21), "mono": PaperFigures(0.18, 0.82, 19.05)}
    return [
        Cell("concentric", method, "concentric", "concentric", 8.0, paper.get(method))
        for method in (METHODS[0], ROUTE, *METHODS[1:])
    ]


#: Humans that differ: speeds 1-1.5 m/s, radii 0.3-0.4 m, a fifth of them standing.
VARIED = {"human_v_pref_max": 1.5, "human_max_speed": 1.5, "human_radius_max": 0.4, "standing_share": 0.2}
#: Humans that take a new goal at each goal reached, so the crowd never clears.
NEVER_CLEARING = {"human_regoal": True}
#: Each episode's crowd drawn from 5 to 20 humans.
FIVE_TO_TWENTY = {"humans": 20, "humans_min": 5}
#: The resilience grid's columns: (column, scene, world settings), each scene's own crowd first.
RESILIENCE_CROWDS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    *((f"{scene}, {n} humans", scene, {"humans": n}) for scene in ("circle", "square") for n in (5, 10, 15, 20)),
    *((f"{scene}, 10 varied humans", scene, {"humans": 10, **VARIED}) for scene in ("circle", "square")),
    *(
        (f"{scene}, {n} humans, never clearing", scene, {"humans": n, **NEVER_CLEARING})
        for scene in ("circle", "square")
        for n in (10, 20)
    ),
    ("circle, 10 humans, half see the robot", "circle", {"humans": 10, "robot_seen_share": 0.5}),
    ("circle, 5-20 humans", "circle", FIVE_TO_TWENTY),
    ("circle, 10 humans, half entering, never clearing", "circle", {"humans": 10, "human_entry_share": 0.5}),
    ("square, 5-20 humans, all entering, never clearing", "square", {**FIVE_TO_TWENTY, "human_entry_share": 1.0}),
    ("crossing, 10 humans", "crossing", {"humans": 10}),
    ("doorway, 5 humans", "doorway", {"humans": 5}),
    ("pillars, 10 humans, never clearing", "pillars", {"humans": 10, **NEVER_CLEARING}),
)
#: No per-scene policy ships for the obstacle scenes: their cells run the policies (and
#: wait-go's wait) of the SPEC scene whose starts and goals they share.
STAND_IN = {"crossing": "square", "doorway": "circle", "pillars": "square"}


def resilience_crowds(columns: list[str] | None = None) -> list[tuple[str, str, dict[str, Any]]]:
    """The entries of ``RESILIENCE_CROWDS`` named in ``columns`` (None: all), in the grid's
    order; a ``ValueError`` names any column not in the grid."""
    known = [c for c, _, _ in RESILIENCE_CROWDS]
    unknown = [c for c in columns or [] if c not in known]
    if unknown:
        raise ValueError(f"no column {', '.join(map(repr, unknown))}; the columns: {', '.join(known)}")
    return [crowd for crowd in RESILIENCE_CROWDS if columns is None or crowd[0] in columns]


def _resilience() -> list[Cell]:
    return [
        Cell(column, method, STAND_IN.get(scene, scene), scene, 8.0, None, world)
        for column, scene, world in RESILIENCE_CROWDS
        for method in (MIX, *METHODS)
    ]


TABLES: dict[int | str, tuple[str, Any]] = {
    1: ("Table 1: train and test on the same scene (size 8 m)", _table1),
    2: ("Table 2: train on size 8 m, test on another size or scene", _table2),
    3: ("Table 3: concentric, mono-layer vs hierarchical", _table3),
    "resilience": (
        "Resilience: each scene's policies in denser, varied and never-clearing crowds (size 8 m)",
        _resilience,
    ),
}


def table_cells(number: int | str) -> list[Cell]:
    """Table ``number``'s cells, in its order; a ``ValueError`` names an unknown table."""
    if number not in TABLES:
        raise ValueError(f"the tables are the paper's 1, 2 and 3 and resilience, not {number!r}")
    return TABLES[number][1]()


def run_table(
    number: int | str,
    *,
    episodes: int = 500,
    robot_visible: bool = False,
    methods: tuple[str, ...] | None = None,
    world: dict[str, Any] | None = None,
    columns: tuple[str, ...] | None = None,
    on_cell: Callable[[int, int, Cell, dict], None] | None = None,
) -> list[tuple[Cell, dict]]:
    """Evaluates every cell of Table ``number`` (of its rows in ``methods`` and its
    columns in ``columns`` only, when given) on ``episodes`` test episodes, in worlds
    changed by ``world`` (``BatchSim`` keywords); returns each cell with its
    ``Report.summary()`` and ``record()``; ``on_cell(done, total, cell, summary)`` hears of
    each as it ends. With ``robot_visible`` the columns where only a share of the humans
    sees the robot are left out. A missing shipped policy raises ``ValueError``."""
    cells = table_cells(number)
    if robot_visible:
        # Every human sees a visible robot: a column where only some do has no visible twin.
        cells = [c for c in cells if not c.world.get("robot_seen_share")]
    cells = [cell for cell, _ in select_cells(number, [(c, {}) for c in cells], methods, columns)]
    policies = {(c.method, c.trained_on): _policy(c.method, c.trained_on) for c in cells}
    results = []
    for c in cells:
        report = evaluate(
            policies[c.method, c.trained_on],
            c.scene,
            size=c.size,
            episodes=episodes,
            robot_visible=robot_visible,
            **{**c.world, **(world or {})},
        )
        results.append((c, {**report.summary(), "record": report.record()}))
        if on_cell is not None:
            on_cell(len(results), len(cells), c, results[-1][1])
    return results


def select_cells(
    number: int | str,
    results: list[tuple[Cell, dict]],
    methods: tuple[str, ...] | None,
    columns: tuple[str, ...] | None,
) -> list[tuple[Cell, dict]]:
    """The entries of ``results`` in rows ``methods`` and columns ``columns`` (None: all);
    a ``ValueError`` names any row or column not among them."""
    if methods is not None:
        rows = list(dict.fromkeys(c.method for c, _ in results))
        unknown = [m for m in methods if m not in rows]
        if unknown:
            raise ValueError(f"Table {number} has no row {', '.join(map(repr, unknown))}; its rows: {', '.join(rows)}")
        results = [(c, s) for c, s in results if c.method in methods]
    if columns is not None:
        known = list(dict.fromkeys(c.column for c, _ in results))
        unknown = [c for c in columns if c not in known]
        if unknown:
            raise ValueError(
                f"Table {number} has no column {', '.join(map(repr, unknown))}; its columns: {', '.join(known)}"
            )
        results = [(c, s) for c, s in results if c.column in columns]
    return results


def _policy(method: str, trained_on: str) -> Policy:
    if method == "orca, bare":
        return OrcaPolicy(Guard.bare())
    if method == "orca":
        return OrcaPolicy(shipped_policy("hrl", trained_on).guard)
    if method == "wait-go":
        wait_go = shipped_policy("wait-go", trained_on)
        assert isinstance(wait_go, WaitGoPolicy)
        return WaitGoPolicy(wait_go.wait, shipped_policy("hrl", trained_on).guard)
    if method == ROUTE:
        return shipped_policy("route", trained_on)
    if method.endswith(GUARDED):
        policy = shipped_policy(method.removesuffix(GUARDED), trained_on)
        policy.guard = shipped_policy("hrl", trained_on).guard
        return policy
    return shipped_policy(method, trained_on)


def nav_cell(summary: dict[str, Any]) -> str:
    """A report summary's mean nav time over its successes (s, two decimals), or "-"."""
    return f"{summary['nav_time']:.2f}" if summary["nav_time"] is not None else "-"


def outcome_cells(summary: dict[str, Any]) -> list[str]:
    """A report summary's success, collision and timeout rates (three decimals) and its
    nav time, as markdown table cells."""
    return [f"{summary[k]['rate']:.3f}" for k in ("success", "collision", "timeout")] + [nav_cell(summary)]


def format_table(
    number: int | str, results: list[tuple[Cell, dict]], robot_visible: bool, world: dict[str, Any] | None = None
) -> str:
    """Markdown: our figures with 95 % intervals, the paper's beside them; ``world``, the
    world settings changed from the scenes' (``--humans``, ``--world``), said in the title."""
    episodes = results[0][1]["episodes"] if results else 0
    vis = "visible to humans" if robot_visible else "invisible to humans"
    changed = "".join(f", {k} = {v}" for k, v in (world or {}).items())
    lines = [
        f"{TABLES[number][0]}; {episodes} test episodes per cell, robot {vis}{changed}",
        "",
        "| column | method | success (95% CI) | collision | timeout | nav time s | energy (min, mean, max) "
        "| paper success | paper collision | paper nav time s | paper energy |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cell, s in results:
        ci = s["success"]["ci95"]
        nav = nav_cell(s)
        energy = "({min:.1f}, {mean:.1f}, {max:.1f})".format(**s["energy"]) if s["energy"] is not None else "-"
        p = cell.paper
        paper = (
            ["-"] * 4
            if p is None
            else [
                f"{p.success:.2f}",
                f"{p.collision:.2f}",
                f"{p.nav_time:.2f}" if p.nav_time is not None else "-",
                "({:.1f}, {:.1f}, {:.1f})".format(*p.energy) if p.energy is not None else "-",
            ]
        )
        lines.append(
            f"| {cell.column} | {cell.method} | {s['success']['rate']:.3f} ({ci[0]:.3f}-{ci[1]:.3f}) "
            f"| {s['collision']['rate']:.3f} | {s['timeout']['rate']:.3f} | {nav} | {energy} | "
            + " | ".join(paper)
            + " |"
        )
    if number == "resilience":
        lines += [
            "",
            "Average over the grid's columns:",
            "",
            "| method | success | collision | timeout |",
            "|---|---|---|---|",
        ]
        for method, shares in grid_average(results).items():
            lines.append(f"| {method} | " + " | ".join(f"{shares[o]:.3f}" for o in OUTCOMES) + " |")
        lines += ["", "Success by column (collision, timeout):", "", *success_grid(results)]
    return "\n".join(lines)


def success_grid(results: list[tuple[Cell, dict]]) -> list[str]:
    """Markdown lines: a row per column, a column per method, each cell its success
    (collision, timeout), so that a grid reads at a glance."""
    methods = list(dict.fromkeys(c.method for c, _ in results))
    by_column: dict[str, dict[str, dict]] = {}
    for cell, summary in results:
        by_column.setdefault(cell.column, {})[cell.method] = summary
    lines = ["| column | " + " | ".join(methods) + " |", "|---" * (len(methods) + 1) + "|"]
    for column, row in by_column.items():
        texts = [
            "-"
            if m not in row
            else f"{row[m]['success']['rate']:.2f} ({row[m]['collision']['rate']:.2f}, {row[m]['timeout']['rate']:.2f})"
            for m in methods
        ]
        lines.append(f"| {column} | " + " | ".join(texts) + " |")
    return lines


OUTCOMES = ("success", "collision", "timeout")


def grid_average(results: list[tuple[Cell, dict]]) -> dict[str, dict[str, float]]:
    """Each row's outcome shares averaged over the columns it was run in (each column weighs the same)."""
    by_method: dict[str, list[dict]] = {}
    for cell, summary in results:
        by_method.setdefault(cell.method, []).append(summary)
    return {
        method: {o: sum(s[o]["rate"] for s in summaries) / len(summaries) for o in OUTCOMES}
        for method, summaries in by_method.items()
    }


def _world_changes(cell: Cell, summary: dict, path: str) -> dict[str, Any]:
    """The world settings a saved cell ran with beyond its own (a table's ``--humans`` and
    ``--world``): its recorded world against the world its cell and recorded guard make."""
    from hrlnav.sim.batch import BatchSim

    try:
        ran = summary["record"]["world"]
        guard = Guard(**summary["record"]["guard"])
    except (KeyError, TypeError) as e:
        raise ValueError(f"{path}: the {cell.column}, {cell.method} cell has no world or guard record ({e})") from None
    made = BatchSim(
        cell.scene, 1, size=cell.size, robot_visible=summary["robot_visible"], **cell.world, **guard.sim_settings()
    ).config
    return {k: v for k, v in ran.items() if made.get(k) != v}


def _saved_rows(number: int | str, path: str) -> list[tuple[tuple[str, str], dict, dict]]:
    """``((column, method), cell, summary)`` of each cell that ``to_json`` wrote to
    ``path``, for Table ``number``; a ``ValueError`` names a file that holds no such list."""
    try:
        saved = json.loads(Path(path).read_text())
        table, rows = saved["table"], saved["rows"]
        out = [((row["cell"]["column"], row["cell"]["method"]), row["cell"], row["summary"]) for row in rows]
        for _, _, summary in out:  # read_results compares these outside this refusal
            _ = summary["episodes"], summary["robot_visible"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"{path} cannot be read as a table's cells ({type(e).__name__}: {e})") from None
    if table != number:
        raise ValueError(f"{path} holds Table {table!r}, not {number!r}")
    return out


def read_results(number: int | str, paths: list[str]) -> tuple[list[tuple[Cell, dict]], bool, dict[str, Any]]:
    """The cells that ``hrlnav table --json`` wrote to ``paths``, in the table's own order,
    with the robot's visibility and the world changes they ran with, so that a table run
    in parts (by ``--row`` and ``--column``) prints as one run would.

    Every file must hold cells of Table ``number`` as the table defines them now, each cell
    once, all on the same number of episodes, robot visibility and world changes (read
    from each cell's record); a ``ValueError`` names the file and the cell otherwise."""
    order = {(c.column, c.method): (i, c) for i, c in enumerate(table_cells(number))}
    found: dict[tuple[str, str], tuple[str, dict]] = {}
    for path in paths:
        for key, saved_cell, summary in _saved_rows(number, path):
            if key not in order:
                raise ValueError(f"{path}: {key[0]}, {key[1]} is not a cell of Table {number!r}")
            if json.loads(json.dumps(dataclasses.asdict(order[key][1]))) != saved_cell:
                raise ValueError(f"{path}: the {key[0]}, {key[1]} cell was run as the table no longer defines it")
            if key in found:
                raise ValueError(f"{path} and {found[key][0]} both hold the {key[0]}, {key[1]} cell")
            found[key] = (path, summary)
    if not found:
        raise ValueError(f"{', '.join(paths)} hold no cells")
    results = [(order[key][1], summary) for key, (_, summary) in sorted(found.items(), key=lambda kv: order[kv[0]][0])]
    agreed: dict[str, tuple[Any, str]] = {}
    for cell, summary in results:
        path = found[cell.column, cell.method][0]
        facts = {
            "episodes": summary["episodes"],
            "robot_visible": summary["robot_visible"],
            "world changes": _world_changes(cell, summary, path),
        }
        for name, value in facts.items():
            first = agreed.setdefault(name, (value, f"{path} ({cell.column}, {cell.method})"))
            if value != first[0]:
                raise ValueError(
                    f"{path} ({cell.column}, {cell.method}) ran with {name} {value!r}, {first[1]} with {first[0]!r}"
                )
    return results, agreed["robot_visible"][0], agreed["world changes"][0]


def to_json(number: int | str, results: list[tuple[Cell, dict]]) -> str:
    rows: list[dict[str, Any]] = [{"cell": dataclasses.asdict(c), "summary": s} for c, s in results]
    return json.dumps({"table": number, "rows": rows}, indent=2)
