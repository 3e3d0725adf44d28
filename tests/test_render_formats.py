"""``hrlnav render``'s formats (PNG, PDF, SVG figures; GIF, MP4 animations), the frames'
axes and legend, and labels kept off the goal markers."""

import subprocess
import sys

import numpy as np
import pytest

from hrlnav.baselines.orca import OrcaPolicy
from hrlnav.evaluation.render import (
    Trajectory,
    animation_frame,
    animation_stage,
    draw_animation,
    draw_figure,
    record_episode,
    trajectory_figure,
)
from hrlnav.sim.draw import FRAME_SIZE, FrameDrawer, Stage

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF", "svg": b"<?xml"}


def clashes(labels, markers, renderer) -> list[str]:
    """The labels whose text box overlaps a marker's box, as ``"text on marker k"``."""
    out = []
    for label in labels:
        box = label.get_window_extent(renderer)
        out += [
            f"{label.get_text()!r} on marker {k}"
            for k, m in enumerate(markers)
            if box.overlaps(m.get_window_extent(renderer))
        ]
    return out


@pytest.fixture(scope="module")
def squeeze():
    return record_episode(OrcaPolicy(), "squeeze", seed=0)


@pytest.mark.parametrize("fmt", ["png", "pdf", "svg"])
def test_the_figure_is_written_in_the_format_its_suffix_names(tmp_path, squeeze, fmt):
    draw_figure(squeeze, tmp_path / f"ep.{fmt}")
    assert (tmp_path / f"ep.{fmt}").read_bytes().startswith(MAGIC[fmt])
    assert [p.name for p in tmp_path.iterdir()] == [f"ep.{fmt}"], "no temporaries left"


def test_a_bad_suffix_is_named(tmp_path, squeeze):
    with pytest.raises(ValueError, match=r"ep\.jpg.*\.png or \.pdf or \.svg"):
        draw_figure(squeeze, tmp_path / "ep.jpg")
    with pytest.raises(ValueError, match=r"ep\.webm.*\.gif or \.mp4"):
        draw_animation(squeeze, tmp_path / "ep.webm")
    assert list(tmp_path.iterdir()) == []


def test_the_mp4_holds_every_step_and_then_the_last_for_a_second_and_a_half(tmp_path, squeeze):
    import imageio.v2 as imageio

    draw_animation(squeeze, tmp_path / "ep.mp4", fps=8)
    data = (tmp_path / "ep.mp4").read_bytes()
    assert data[4:8] == b"ftyp"
    with imageio.get_reader(tmp_path / "ep.mp4", format="FFMPEG") as video:
        assert video.get_meta_data()["fps"] == 8 and video.get_meta_data()["size"] == FRAME_SIZE
        assert video.count_frames() == squeeze.steps + 1 + 11  # 1.5 s at 8 fps: the last frame 12 times
    assert [p.name for p in tmp_path.iterdir()] == ["ep.mp4"], "no temporaries left"


def test_frames_have_axes_in_metres_and_a_legend(squeeze):
    drawer = FrameDrawer(animation_stage(squeeze))
    frame = animation_frame(drawer, squeeze, squeeze.steps)
    assert frame.shape == (FRAME_SIZE[1], FRAME_SIZE[0], 3)
    (ax,) = drawer.figure.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")
    assert len(ax.get_xticks()) >= 3
    (legend,) = drawer.figure.legends
    names = [t.get_text() for t in legend.get_texts()]
    assert {"robot", "robot goal", "humans (index)", "human goals", "start"} <= set(names)


def test_frame_labels_keep_off_the_goal_even_with_humans_standing_on_it():
    goal = np.zeros(2)
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    around = 0.45 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    humans = np.concatenate([[goal + 0.05], around])  # human 0 right on the robot's goal
    stage = Stage(
        robot_goal=goal,
        human_goal=np.full((len(humans), 2), 4.0),
        robot_radius=0.3,
        human_radius=np.full(len(humans), 0.3),
        window=(-5.0, 5.0, -5.0, 5.0),
        title="humans on the goal",
    )
    drawer = FrameDrawer(stage)
    drawer.draw(np.array([[-3.0, -3.0]]), humans[None])
    renderer = drawer.figure.canvas.get_renderer()
    assert clashes(drawer.labels, drawer.goal_markers, renderer) == []

    # The test can fail: at a fixed small offset, human 0's label would cover the goal.
    label = drawer.labels[1]
    assert label.get_text() == "0"
    label.xyann = (2.0, 2.0)
    label.set_horizontalalignment("left")
    label.set_verticalalignment("bottom")
    assert clashes([label], drawer.goal_markers[:1], renderer) == ["'0' on marker 0"]


def test_labels_keep_off_the_goals_through_a_whole_episode():
    traj = record_episode(OrcaPolicy(), "circle", seed=3)
    drawer = FrameDrawer(animation_stage(traj))
    renderer = drawer.figure.canvas.get_renderer()
    for row in range(0, traj.steps + 1, 3):
        animation_frame(drawer, traj, row)
        assert clashes(drawer.labels, drawer.goal_markers, renderer) == [], f"row {row}"


def walk_over_the_goal() -> Trajectory:
    """A robot whose 2 s mark is just up-left of its goal and a human that stands right
    beside it from 2 s on: both time labels, where they sit by default, cover the goal."""
    times = np.arange(13) * 0.25
    robot = np.stack([np.linspace(-2.0, 1.0, 13), np.zeros(13)], axis=1)
    robot[8] = (-0.12, 0.12)
    human = np.stack([np.linspace(2.0, 0.1, 13), np.full(13, -0.1)], axis=1)
    human[8:] = (0.1, -0.1)
    goal = np.zeros(2)
    return Trajectory(
        policy="scripted",
        scene="circle",
        seed=0,
        size=8.0,
        stream="test",
        robot_visible=False,
        dt=0.25,
        robot_radius=0.3,
        human_radius=np.full(1, 0.3),
        times=times,
        robot_pos=robot,
        human_pos=human[:, None],
        subgoal=np.tile(goal, (13, 1)),
        robot_goal=goal,
        human_goal=np.array([[3.0, 3.0]]),
        subgoals=np.zeros((0, 2)),
        subgoal_times=np.zeros(0),
        outcome="timeout",
        metrics={},
    )


def test_figure_labels_keep_off_the_goal_stars():
    traj = walk_over_the_goal()
    fig = trajectory_figure(traj)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    (ax,) = fig.axes
    stars = [line for line in ax.lines if line.get_marker() == "*"]
    assert len(stars) == 2
    labels = [t for t in ax.texts if t.get_text() == "2s"]
    assert len(labels) == 2
    assert clashes(ax.texts, stars, renderer) == []

    # Where the robot's label sits by default, it would cover the goal.
    robot_label = next(t for t in labels if tuple(t.xy) == (-0.12, 0.12))
    robot_label.xyann = (3.0, -3.0)
    robot_label.set_horizontalalignment("left")
    robot_label.set_verticalalignment("top")
    assert clashes([robot_label], stars, renderer) != []


def run_render(*flags: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", "render", "--policy", "orca", "--scene", "squeeze", *flags],
        capture_output=True,
        text=True,
    )


def test_render_writes_the_chosen_formats(tmp_path):
    out = run_render("--format", "svg", "--animation", "mp4", "--out", str(tmp_path / "ep"))
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.mp4", "ep.svg"]
    assert (tmp_path / "ep.svg").read_bytes().startswith(MAGIC["svg"])


def test_an_out_path_with_a_suffix_is_one_line(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", "render", "--policy", "orca", "--out", "ep.gif"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode != 0, out.stderr
    assert "--out takes a path without extension, got 'ep.gif'" in out.stderr and "--animation" in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("flag, value", [("--format", "jpg"), ("--animation", "webm")])
def test_an_unknown_format_is_named(capsys, flag, value):
    from hrlnav.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["render", "--policy", "orca", flag, value])
    assert stop.value.code == 2
    assert f"argument {flag}: invalid choice: '{value}'" in capsys.readouterr().err
