"""``hrlnav table N``: the paper's tables, rerun on the shipped policies."""

import subprocess
import sys

import pytest

from hrlnav.evaluation.tables import (
    RESILIENCE_CROWDS,
    STAND_IN,
    TABLES,
    format_table,
    grid_average,
    outcome_cells,
    read_results,
    resilience_crowds,
    run_table,
    to_json,
)


def test_every_table_names_its_cells_and_the_papers_figures():
    cells = {n: make() for n, (_, make) in TABLES.items()}
    assert {(c.column, c.method) for c in cells[1]} >= {("circle", "hrl"), ("square", "mono"), ("squeeze", "orca")}
    assert [c.paper.success for c in cells[1] if c.method == "hrl"] == [0.96, 0.96, 1.0]
    sizes = {c.column: c.size for c in cells[2]}
    assert sizes["circle 8 m -> 16 m"] == 16.0 and sizes["squeeze -> square"] == 8.0
    assert all(c.trained_on == "squeeze" for c in cells[2] if c.column.startswith("squeeze ->"))
    paper3 = {c.method: c.paper for c in cells[3]}
    assert (paper3["hrl"].success, paper3["mono"].success, paper3["orca"]) == (0.99, 0.18, None)


def test_table_3_runs_the_shipped_concentric_policies():
    results = run_table(3, episodes=4)
    methods = [c.method for c, _ in results]
    baselines = [row for name in ("cadrl", "lstm-rl", "sarl", "ppo-laser") for row in (name, name + ", guarded")]
    assert methods == ["hrl", "hrl, route demo", "mono", *baselines, "wait-go", "orca", "orca, bare"]
    assert all(s["episodes"] == 4 and s["scene"] == "concentric" for _, s in results)
    guard = dict(zip(methods, (s["protection"] for _, s in results)))
    hierarchy = guard["hrl"]
    assert guard["wait-go"] == guard["orca"] == hierarchy, "wait-go and ORCA run under the hierarchy's guard"
    assert all(guard[name + ", guarded"] == hierarchy for name in ("cadrl", "sarl", "ppo-laser"))
    assert all(guard[name] == "no ORCA protection" for name in ("cadrl", "lstm-rl", "sarl", "ppo-laser"))
    assert guard["orca, bare"] == "plain ORCA protection (the spec's)"
    assert results[1][0].paper is None, "the route demo is not the paper's method"
    text = format_table(3, results, robot_visible=False)
    assert "4 test episodes per cell, robot invisible to humans" in text
    assert "| concentric | hrl |" in text and "| 0.99 | 0.00 | 20.21 |" in text


def test_the_baselines_rows_as_trained_carry_the_papers_figures():
    cells = {(c.column, c.method): c.paper for c in TABLES[1][1]()}
    assert cells["circle", "sarl"].success == 0.93 and cells["circle", "sarl, guarded"] is None
    assert cells["squeeze", "cadrl"].success == 0.95 and cells["circle", "cadrl"] is None  # the paper's dash
    assert cells["square", "ppo-laser"].collision == 0.47 and cells["circle", "lstm-rl"] is None
    table2 = {(c.column, c.method): c.paper for c in TABLES[2][1]()}
    assert table2["circle 8 m -> 16 m", "sarl"].nav_time is None  # a dash in the paper


def test_rows_can_be_picked_and_an_unknown_row_is_refused():
    results = run_table(1, episodes=2, methods=("orca", "orca, bare"))
    assert [(c.column, c.method) for c, _ in results] == [
        (scene, row) for scene in ("squeeze", "circle", "square") for row in ("orca", "orca, bare")
    ]
    with pytest.raises(ValueError, match="no row 'dqn'"):
        run_table(1, episodes=2, methods=("dqn",))


def test_an_unknown_table_is_refused_by_name():
    with pytest.raises(ValueError, match="the paper's 1, 2 and 3 and resilience, not 4"):
        run_table(4)


def test_resilience_columns_are_picked_by_name_in_the_grids_order():
    assert resilience_crowds() == list(RESILIENCE_CROWDS)
    picked = resilience_crowds(["doorway, 5 humans", "circle, 20 humans"])
    assert [c for c, _, _ in picked] == ["circle, 20 humans", "doorway, 5 humans"]
    with pytest.raises(ValueError, match="no column 'circle, 99 humans'; the columns: circle, 5 humans"):
        resilience_crowds(["circle, 20 humans", "circle, 99 humans"])


def test_the_resilience_grid_runs_every_row_in_denser_crowds_and_averages_each_row():
    cells = TABLES["resilience"][1]()
    columns = {c.column: (c.scene, c.world) for c in cells}
    assert columns["circle, 20 humans"] == ("circle", {"humans": 20})
    assert columns["square, 5 humans"] == ("square", {"humans": 5})
    assert {c.method for c in cells} >= {"hrl", "mono", "sarl", "ppo-laser, guarded", "wait-go", "orca"}
    assert all(c.trained_on == STAND_IN.get(c.scene, c.scene) and c.paper is None for c in cells)
    assert {c.method for c in cells if c.column == "doorway, 5 humans"} >= {"hrl-mix", "hrl", "wait-go"}
    assert columns["circle, 10 varied humans"][1]["standing_share"] == 0.2
    assert columns["square, 20 humans, never clearing"] == ("square", {"humans": 20, "human_regoal": True})
    heard = []
    results = run_table(
        "resilience",
        episodes=3,
        methods=("orca", "wait-go"),
        columns=tuple(list(columns)[:8]),
        on_cell=lambda done, total, cell, s: heard.append((done, total, cell.column)),
    )
    assert len(results) == 2 * 8
    assert heard[0] == (1, 16, "circle, 5 humans") and heard[-1][:2] == (16, 16), "each cell is heard as it ends"
    for cell, summary in results:
        assert summary["record"]["world"]["humans"] == cell.world["humans"], cell.column
    averages = grid_average(results)
    orca = [s for c, s in results if c.method == "orca"]
    assert averages["orca"]["success"] == pytest.approx(sum(s["success"]["rate"] for s in orca) / 8)
    text = format_table("resilience", results, robot_visible=False)
    assert "| circle, 15 humans | wait-go |" in text and "Average over the grid's columns" in text
    assert f"| orca | {averages['orca']['success']:.3f} |" in text
    wait_go = next(s for c, s in results if c.column == "square, 20 humans" and c.method == "wait-go")
    shares = f"{wait_go['success']['rate']:.2f} ({wait_go['collision']['rate']:.2f}, {wait_go['timeout']['rate']:.2f})"
    assert "| column | wait-go | orca |" in text and "| square, 20 humans | " in text and shares in text
    with pytest.raises(ValueError, match="no column 'circle, 50 humans'"):
        run_table("resilience", episodes=3, columns=("circle, 50 humans",))


def test_the_obstacle_columns_run_the_stand_in_scenes_policies_among_walls():
    results = run_table("resilience", episodes=2, methods=("wait-go",), columns=("doorway, 5 humans",))
    ((cell, summary),) = results
    assert (cell.scene, cell.trained_on) == ("doorway", "circle")
    assert summary["scene"] == "doorway"


def test_a_visible_robot_leaves_out_the_column_where_only_half_see_it():
    seen = "circle, 10 humans, half see the robot"
    results = run_table("resilience", episodes=2, robot_visible=True, methods=("orca",))
    assert seen not in {c.column for c, _ in results}
    assert len(results) == len(RESILIENCE_CROWDS) - 1
    with pytest.raises(ValueError, match="no column 'circle, 10 humans, half see the robot'"):
        run_table("resilience", episodes=2, robot_visible=True, columns=(seen,))


def test_the_varied_and_never_clearing_columns_build_their_worlds():
    results = run_table(
        "resilience",
        episodes=2,
        methods=("orca",),
        columns=("square, 10 varied humans", "circle, 20 humans, never clearing"),
    )
    worlds = [s["record"]["world"] for _, s in results]
    assert worlds[0]["standing_share"] == 0.2 and worlds[0]["human_radius_max"] == 0.4
    assert worlds[1]["human_regoal"] is True and worlds[1]["humans"] == 20
    out = subprocess.run([sys.executable, "-m", "hrlnav.cli", "table", "4"], capture_output=True, text=True)
    assert out.returncode != 0 and "invalid choice: 4" in out.stderr


def _write(path, number, results):
    path.write_text(to_json(number, results))
    return str(path)


def test_a_table_run_in_parts_prints_from_its_saved_cells_as_one_run(tmp_path):
    columns = ("circle, 5 humans", "square, 5 humans")
    whole = run_table("resilience", episodes=3, methods=("wait-go", "orca"), columns=columns)
    parts = [
        _write(tmp_path / f"{m}.json", "resilience", run_table("resilience", episodes=3, methods=(m,), columns=columns))
        for m in ("orca", "wait-go")
    ]
    results, robot_visible, world = read_results("resilience", parts)
    assert [(c.column, c.method) for c, _ in results] == [(c.column, c.method) for c, _ in whole]
    assert (robot_visible, world) == (False, {})
    assert format_table("resilience", results, robot_visible, world) == format_table("resilience", whole, False)


def test_saved_cells_that_did_not_run_alike_are_refused_by_file_and_cell(tmp_path):
    columns = ("circle, 5 humans",)
    plain = _write(
        tmp_path / "a.json", "resilience", run_table("resilience", episodes=2, methods=("orca",), columns=columns)
    )
    slow = run_table("resilience", episodes=2, methods=("wait-go",), columns=columns, world={"human_v_pref": 0.8})
    slow_path = _write(tmp_path / "b.json", "resilience", slow)
    with pytest.raises(
        ValueError,
        match=r"a\.json \(circle, 5 humans, orca\) ran with world changes \{\}, "
        r".*b\.json \(circle, 5 humans, wait-go\) with \{'human_v_pref': 0\.8\}",
    ):
        read_results("resilience", [plain, slow_path])
    assert read_results("resilience", [slow_path])[2] == {"human_v_pref": 0.8}, "a part alone keeps its changes"
    with pytest.raises(ValueError, match="both hold the circle, 5 humans, orca cell"):
        read_results("resilience", [plain, plain])
    with pytest.raises(ValueError, match="holds Table 'resilience', not 1"):
        read_results(1, [plain])
    broken = tmp_path / "d.json"
    broken.write_text('{"table": "resilience", "rows": [{"cell": {"column": "circle, 5 humans"}}]}')
    with pytest.raises(ValueError, match=r"d\.json cannot be read as a table's cells \(KeyError"):
        read_results("resilience", [str(broken)])
    longer = _write(
        tmp_path / "c.json", "resilience", run_table("resilience", episodes=3, methods=("wait-go",), columns=columns)
    )
    with pytest.raises(
        ValueError, match=r"a\.json \(circle, 5 humans, orca\) ran with episodes 2, .*c\.json .* with 3"
    ):
        read_results("resilience", [plain, longer])


def test_the_command_line_prints_saved_cells_and_refuses_the_flags_of_a_run(tmp_path):
    saved = _write(
        tmp_path / "a.json",
        "resilience",
        run_table("resilience", episodes=2, methods=("orca",), columns=("circle, 5 humans",)),
    )
    base = [sys.executable, "-m", "hrlnav.cli", "table", "resilience", "--from", saved]
    done = subprocess.run(base, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "2 test episodes per cell" in done.stdout and "| circle, 5 humans | orca |" in done.stdout
    refused = subprocess.run([*base, "--episodes", "5", "--robot-visible"], capture_output=True, text=True)
    assert refused.returncode != 0
    assert "--from prints saved cells as they ran; --episodes, --robot-visible would run new ones" in refused.stderr


def test_outcome_cells_are_three_rates_and_the_nav_time_or_a_dash():
    summary = {"success": {"rate": 0.9}, "collision": {"rate": 0.0621}, "timeout": {"rate": 0.0379}, "nav_time": 9.876}
    assert outcome_cells(summary) == ["0.900", "0.062", "0.038", "9.88"]
    assert outcome_cells({**summary, "nav_time": None})[-1] == "-"
