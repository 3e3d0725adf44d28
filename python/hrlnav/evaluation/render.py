"""Rendering: record one episode of a policy and draw it the way the paper's Fig. 5 does.

``record_episode`` plays one scenario (one env, one seed) with the evaluation harness's
loop and keeps everything a picture needs in a ``Trajectory``. ``draw_figure`` draws the
whole episode on one plot (PNG, PDF or SVG): the robot's path in red, the humans' in
shades of blue, start and goal markers, the sub-goals as red stars, time marks along
every path and the agents' discs at their final positions. ``draw_animation`` animates
it (GIF, or MP4 through imageio's ffmpeg plugin) with the envs' frame drawer,
``hrlnav.sim.draw``, so an episode's video and an env's ``rgb_array`` frames look alike.
Labels are kept clear of the goal markers in both.

Matplotlib (Agg, without pyplot), Pillow and imageio are imported only when drawing, so
``import hrlnav.evaluation.render`` costs nothing more than numpy.

Files are written atomically: to a temporary file beside the target, then moved over it
with ``os.replace``, so a reader never sees a half-written picture. The target's folder
must already exist (a ``ValueError`` names the path otherwise): a typo in a path should
fail loudly, not create a folder somewhere unexpected.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np

from hrlnav.atomic import write_atomic
from hrlnav.policies import Policy, replan_mask
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.draw import (
    ROBOT_COLOUR,
    FrameDrawer,
    Stage,
    draw_obstacles,
    human_colours,
    keep_clear,
    window_around,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "FIGURE_FORMATS",
    "ANIMATION_FORMATS",
    "Trajectory",
    "record_episode",
    "check_target",
    "trajectory_figure",
    "draw_figure",
    "animation_stage",
    "animation_frame",
    "draw_animation",
]

#: The still figure's file formats (the file's suffix picks one).
FIGURE_FORMATS = ("png", "pdf", "svg")
#: The animation's file formats (the file's suffix picks one).
ANIMATION_FORMATS = ("gif", "mp4")

# A guard against a policy or config that never ends an episode; a timeout ends every
# real one long before (25 s per 8 m of size is 100 steps per 8 m).
_MAX_STEPS = 1_000_000


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """One recorded episode: the world at every step, from the initial state to the
    step that ended it.

    Arrays are float64 in world coordinates (metres, seconds); T is the number of steps
    the episode took, so every per-step array has T + 1 rows (row 0 the initial state).
    """

    policy: str
    """The policy's ``name``."""
    scene: str
    """The scene (``"circle"``, ...)."""
    seed: int
    """The scenario's seed within ``stream``."""
    size: float
    """The scene size in metres."""
    stream: str
    """The scenario stream (``"train"``, ``"val"``, ``"test"``)."""
    robot_visible: bool
    """Whether the humans saw the robot as an ORCA neighbour."""
    dt: float
    """Time step in seconds."""
    robot_radius: float
    """Robot disc radius in metres."""
    human_radius: np.ndarray
    """(N,) each human's disc radius in metres."""
    times: np.ndarray
    """(T + 1,) simulation time of each row."""
    robot_pos: np.ndarray
    """(T + 1, 2) robot centre."""
    human_pos: np.ndarray
    """(T + 1, N, 2) human centres."""
    subgoal: np.ndarray
    """(T + 1, 2) the sub-goal in force at each row's time (after any replanning at that
    instant; the final goal while the policy sets none)."""
    robot_goal: np.ndarray
    """(2,) the robot's final goal."""
    human_goal: np.ndarray
    """(N, 2) the humans' goals at the start (a human absent then: its first crossing's)."""
    subgoals: np.ndarray
    """(K, 2) each distinct sub-goal the policy set, in the order set. The final goal is
    not counted: a flat policy, whose sub-goal is the final goal throughout, has K = 0."""
    subgoal_times: np.ndarray
    """(K,) the time each of ``subgoals`` was set."""
    outcome: str
    """How the episode ended: ``"success"``, ``"collision"`` or ``"timeout"``."""
    metrics: dict[str, float]
    """The simulator's episode metrics (``time``, ``energy``, ``path_length``,
    ``min_distance``, ``steps``, ``discomfort_steps``)."""
    obstacles: tuple[np.ndarray, ...] = ()
    """Each static obstacle polygon, (K, 2) (none in SPEC's scenes)."""

    @property
    def steps(self) -> int:
        """T, the number of steps the episode took."""
        return len(self.times) - 1

    @property
    def duration(self) -> float:
        """The episode's length in seconds."""
        return float(self.times[-1])

    @property
    def num_humans(self) -> int:
        """N, the number of humans."""
        return self.human_pos.shape[1]


def record_episode(
    policy: Policy,
    scene: str,
    *,
    seed: int = 0,
    size: float = 8.0,
    stream: str = "test",
    robot_visible: bool = False,
    **sim_kwargs: Any,
) -> Trajectory:
    """Plays one episode of ``policy`` and records it.

    The loop is the evaluation harness's (``hrlnav.evaluation.evaluate.run_episodes``) for one env:
    ``begin_options`` at the start and whenever an option ends, ``act`` every step,
    actions in the local frame. It stops at the step whose ``terminated`` or
    ``truncated`` is true and never steps past it, so the autoreset never runs and no
    option is planned after the end.

    Args:
        policy: anything with the ``Policy`` interface.
        scene: ``"squeeze"``, ``"circle"``, ``"square"`` or ``"concentric"``.
        seed: the scenario's seed in ``stream``.
        size: scene size in metres.
        stream: ``"train"``, ``"val"`` or ``"test"``.
        robot_visible: whether humans see the robot.
        **sim_kwargs: passed to ``BatchSim`` (``humans``, ``time_limit``, ...); the
            protection is the policy's guard.

    Returns:
        The episode as a ``Trajectory``.
    """
    sim = BatchSim(
        scene,
        1,
        size=size,
        stream=stream,
        seed=seed,
        robot_visible=robot_visible,
        **policy.guard.sim_settings(),
        **sim_kwargs,
    )
    config = sim.config
    everyone = np.ones(1, bool)
    # The observation dict is the same buffer object for the whole run: set_subgoal*
    # re-render it in place, so ``obs`` stays current after begin_options.
    obs = sim.reset()
    policy.begin_options(sim, everyone)
    state = sim.state()
    robot_goal = state["robot_goal"][0].copy()
    human_goal = state["human_goal"][0].copy()
    human_radius = state["human_radius"][0].copy()

    times = [float(state["time"][0])]
    robot_pos = [state["robot_pos"][0].copy()]
    human_pos = [state["human_pos"][0].copy()]
    # A human absent at the start (one entering from the edge) takes the goal of its
    # first crossing.
    absent = np.isnan(human_goal[:, 0])
    subgoal = [state["subgoal"][0].copy()]
    subgoals: list[np.ndarray] = []
    subgoal_times: list[float] = []

    def note_subgoal(point: np.ndarray, time: float) -> None:
        if np.array_equal(point, robot_goal) or any(np.array_equal(point, s) for s in subgoals):
            return
        subgoals.append(point)
        subgoal_times.append(time)

    note_subgoal(subgoal[0], times[0])
    for _ in range(_MAX_STEPS):
        actions = np.asarray(policy.act(sim, obs), np.float32)
        obs, _, terminated, truncated, info = sim.step(actions, local=True)
        finished = bool(terminated[0] or truncated[0])
        if replan_mask(terminated, truncated, info)[0]:
            policy.begin_options(sim, everyone)
        state = sim.state()
        times.append(float(state["time"][0]))
        robot_pos.append(state["robot_pos"][0].copy())
        human_pos.append(state["human_pos"][0].copy())
        arrived = absent & ~np.isnan(state["human_goal"][0, :, 0])
        human_goal[arrived], absent = state["human_goal"][0][arrived], absent & ~arrived
        subgoal.append(state["subgoal"][0].copy())
        note_subgoal(subgoal[-1], times[-1])
        if finished:
            break
    else:
        raise RuntimeError(f"episode did not end within {_MAX_STEPS} steps; is time_limit finite?")

    episode = info["episode"]
    counts = ("steps", "discomfort_steps")
    metrics = {
        name: (int if name in counts else float)(values[0]) for name, values in episode.items() if name != "outcome"
    }
    num_humans = human_goal.shape[0]
    return Trajectory(
        policy=str(getattr(policy, "name", type(policy).__name__)),
        scene=scene,
        seed=int(seed),
        size=float(config["size"]),
        stream=stream,
        robot_visible=bool(config["robot_visible"]),
        dt=float(config["dt"]),
        robot_radius=float(config["robot_radius"]),
        human_radius=human_radius,
        times=np.array(times),
        robot_pos=np.array(robot_pos),
        human_pos=np.array(human_pos).reshape(len(times), num_humans, 2),
        subgoal=np.array(subgoal),
        robot_goal=robot_goal,
        human_goal=human_goal,
        subgoals=np.array(subgoals).reshape(-1, 2),
        subgoal_times=np.array(subgoal_times),
        outcome=str(info["event"][0]),
        metrics=metrics,
        obstacles=tuple(sim.obstacles),
    )


# --- writing files ------------------------------------------------------------------


def check_target(path: str | os.PathLike[str], formats: tuple[str, ...]) -> str:
    """``path`` as a string, if it can be written as one of ``formats``: its suffix is one
    of them, its folder exists, and for ``.mp4`` imageio and imageio-ffmpeg are installed.

    Raises:
        ValueError: naming the path and what is wrong with it.
    """
    target = os.fspath(path)
    ext = os.path.splitext(target)[1]
    if ext.lower().lstrip(".") not in formats:
        found = f"extension {ext!r}" if ext else "no extension"
        raise ValueError(f"{target!r} ({found}) is not a {' or '.join('.' + f for f in formats)} file")
    if os.path.isdir(target):
        raise ValueError(f"{target!r} is a directory, not a {ext} file path")
    parent = os.path.dirname(os.path.abspath(target))
    if not os.path.isdir(parent):
        raise ValueError(f"cannot write {target!r}: directory {parent!r} does not exist")
    if ext.lower() == ".mp4" and not all(importlib.util.find_spec(m) for m in ("imageio", "imageio_ffmpeg")):
        raise ValueError(f"writing {target!r} needs imageio and imageio-ffmpeg: pip install 'hrlnav[video]'")
    return target


# --- drawing ------------------------------------------------------------------------


def _window(traj: Trajectory) -> tuple[float, float, float, float]:
    """A square window around everything drawn."""
    points = [traj.robot_pos, traj.human_pos, traj.robot_goal, traj.human_goal, traj.subgoals]
    allp = np.concatenate([np.reshape(p, (-1, 2)) for p in points])
    return window_around(allp, max(traj.robot_radius, float(np.max(traj.human_radius, initial=0.0))) + 0.6)


def _title(traj: Trajectory) -> str:
    seen = "visible to" if traj.robot_visible else "invisible to"
    return (
        f"{traj.policy} on {traj.scene} (seed {traj.seed}, {traj.outcome}, {traj.duration:.2f} s)\n"
        f"size {traj.size:g} m, {traj.stream} stream, robot {seen} humans"
    )


def _mark_indices(traj: Trajectory, every: float) -> np.ndarray:
    """Rows whose time is a positive multiple of ``every`` seconds."""
    if every <= 0:
        return np.zeros(0, np.int64)
    k = traj.times / every
    hit = (np.abs(k - np.round(k)) < 1e-6) & (traj.times > 0)
    return np.flatnonzero(hit)


def _spread(points: np.ndarray, rows: np.ndarray, gap: float) -> np.ndarray:
    """The rows of ``rows`` whose point is at least ``gap`` from the last one kept, so an
    agent standing still (a human at its goal) does not stack its labels."""
    kept: list[int] = []
    for i in rows:
        if not kept or np.linalg.norm(points[i] - points[kept[-1]]) >= gap:
            kept.append(int(i))
    return np.array(kept, np.int64)


def trajectory_figure(traj: Trajectory, *, time_marks: float = 2.0, dpi: int = 150) -> Figure:
    """The whole episode on one plot, as in the paper's Fig. 5 (what ``draw_figure``
    writes).

    Paths are lines (robot red, humans in shades of blue) with a dot and a small
    ``"2s"``, ``"4s"``, ... label every ``time_marks`` seconds; starts are hollow
    circles, goals stars in the agent's colour, sub-goals smaller red stars numbered in
    the order set, and the discs (true radius) sit at the final positions. The title
    names the policy, scene, seed, outcome and duration. A label that would cover a
    goal's star is moved clear of every goal.

    Args:
        traj: a recorded episode.
        time_marks: seconds between time marks; 0 for none.
        dpi: resolution (the figure is 7 x 6 inches).

    Returns:
        A matplotlib ``Figure`` on an Agg canvas.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle
    from matplotlib.patheffects import withStroke
    from matplotlib.text import Annotation

    fig = Figure(figsize=(7.0, 6.0), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    colours = human_colours(traj.num_humans)
    marks = _mark_indices(traj, time_marks)
    # Labels sit above everything with a white halo, readable over paths and discs.
    label_style: dict[str, Any] = {
        "fontsize": 6,
        "ha": "left",
        "va": "bottom",
        "zorder": 10,
        "path_effects": [withStroke(linewidth=1.8, foreground="white")],
    }
    goals = []  # the goal stars, which no label may cover
    draw_obstacles(ax, traj.obstacles)

    for j, colour in enumerate(colours):
        p = traj.human_pos[:, j]
        # Rows where the human is in the world; its path has gaps where it is not.
        here = np.isfinite(p).all(axis=1)
        if not here.any():
            continue
        at = _spread(p, marks[here[marks]], 0.4)
        ax.plot(p[:, 0], p[:, 1], "-", color=colour, lw=1.3, zorder=2)
        ax.plot(*p[here][0], "o", mfc="white", mec=colour, ms=5, mew=1.3, zorder=3)
        goals.append(ax.plot(*traj.human_goal[j], "*", color=colour, ms=10, mec="black", mew=0.4, zorder=5)[0])
        if here[-1]:
            disc = Circle(tuple(p[-1]), traj.human_radius[j], fc=colour, ec="black", lw=0.6, alpha=0.7, zorder=4)
            ax.add_patch(disc)
        ax.plot(p[at, 0], p[at, 1], ".", color=colour, ms=3, zorder=3)
        for i in at:
            ax.annotate(
                f"{traj.times[i]:g}s",
                tuple(p[i]),
                xytext=(2, 2),
                textcoords="offset points",
                color=colour,
                **label_style,
            )

    r = traj.robot_pos
    ax.plot(r[:, 0], r[:, 1], "-", color=ROBOT_COLOUR, lw=2.0, zorder=5)
    ax.plot(*r[0], "o", mfc="white", mec=ROBOT_COLOUR, ms=7, mew=1.8, zorder=5)
    ax.add_patch(Circle(tuple(r[-1]), traj.robot_radius, fc=ROBOT_COLOUR, ec="black", lw=0.8, alpha=0.7, zorder=6))
    goals.insert(0, ax.plot(*traj.robot_goal, "*", color=ROBOT_COLOUR, ms=17, mec="black", mew=0.6, zorder=7)[0])
    at = _spread(r, marks, 0.4)
    ax.plot(r[at, 0], r[at, 1], ".", color=ROBOT_COLOUR, ms=4, zorder=6)
    for i in at:
        ax.annotate(
            f"{traj.times[i]:g}s",
            tuple(r[i]),
            xytext=(3, -3),
            textcoords="offset points",
            color=ROBOT_COLOUR,
            fontweight="bold",
            **{**label_style, "va": "top", "fontsize": 6.5},
        )

    # Sub-goals: a star where each one was, tied by a faint line to where the robot
    # stood when it was set, numbered in the order set.
    for k, (g, t) in enumerate(zip(traj.subgoals, traj.subgoal_times), start=1):
        at = r[int(np.searchsorted(traj.times, t - 1e-9))]
        ax.plot([at[0], g[0]], [at[1], g[1]], ":", color=ROBOT_COLOUR, lw=0.8, alpha=0.6, zorder=4)
        ax.plot(*g, "*", color=ROBOT_COLOUR, ms=11, mec="darkred", mew=0.5, zorder=7)
        ax.plot(*g, ".", color="white", ms=2.5, zorder=8)
        ax.annotate(
            str(k),
            tuple(g),
            xytext=(4, 3),
            textcoords="offset points",
            color="darkred",
            **{**label_style, "fontsize": 6.5},
        )

    gaps = np.linalg.norm(traj.human_pos[-1] - r[-1], axis=1)
    if traj.outcome == "collision" and np.isfinite(gaps).any():
        hit = (r[-1] + traj.human_pos[-1, int(np.nanargmin(gaps))]) / 2
        ax.plot(*hit, "x", color="black", ms=9, mew=2.0, zorder=9)

    x0, x1, y0, y1 = _window(traj)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.4, alpha=0.4)
    ax.set_title(_title(traj), fontsize=9)

    human = human_colours(1)[0]
    handles = [
        Line2D([], [], color=ROBOT_COLOUR, lw=2.0, label="robot"),
        Line2D([], [], ls="", marker="o", mfc="white", mec="gray", mew=1.3, label="start"),
        Line2D([], [], ls="", marker="*", color=ROBOT_COLOUR, mec="black", mew=0.6, ms=12, label="robot goal"),
        Line2D([], [], color=human, lw=1.3, label="humans"),
        Line2D([], [], ls="", marker="*", color=human, mec="black", mew=0.4, ms=9, label="human goals"),
        Line2D([], [], ls="", marker="o", color="gray", ms=8, alpha=0.8, label="final position"),
    ]
    if len(traj.subgoals):
        handles.insert(
            3, Line2D([], [], ls="", marker="*", color=ROBOT_COLOUR, mec="darkred", mew=0.5, ms=10, label="sub-goals")
        )
    if marks.size:
        handles.append(Line2D([], [], ls="", marker=".", color="gray", label=f"every {time_marks:g} s"))
    if traj.outcome == "collision":
        handles.append(Line2D([], [], ls="", marker="x", color="black", mew=2.0, label="collision"))
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7.5, frameon=False, borderaxespad=0.0
    )
    fig.tight_layout()

    # With the layout final, data maps to pixels: move the labels that cover a goal.
    ax.apply_aspect()
    renderer = canvas.get_renderer()
    keep_out = [g.get_window_extent(renderer) for g in goals]
    for label in ax.texts:
        if isinstance(label, Annotation):
            keep_clear(label, math.hypot(*label.xyann), keep_out, renderer)
    return fig


def draw_figure(traj: Trajectory, path: str | os.PathLike[str], *, time_marks: float = 2.0, dpi: int = 150) -> None:
    """Writes ``trajectory_figure`` as a PNG, PDF or SVG, as ``path``'s suffix says.

    Args:
        traj: a recorded episode.
        path: the ``.png``, ``.pdf`` or ``.svg`` file to write (its folder must exist);
            replaced atomically.
        time_marks: seconds between time marks; 0 for none.
        dpi: resolution (the figure is 7 x 6 inches; PDF and SVG are vector drawings).

    Raises:
        ValueError: ``path``'s suffix is none of those, or its folder does not exist.
    """
    target = check_target(path, FIGURE_FORMATS)
    fig = trajectory_figure(traj, time_marks=time_marks, dpi=dpi)
    file_format = os.path.splitext(target)[1].lower().lstrip(".")

    def write(tmp: str) -> None:
        fig.savefig(tmp, format=file_format)

    write_atomic(target, write)


def _frame_rows(steps: int, max_frames: int) -> np.ndarray:
    """Rows 0 .. steps, evenly thinned to at most ``max_frames``; the last always kept."""
    rows = steps + 1
    if rows <= max_frames:
        return np.arange(rows)
    return np.unique(np.round(np.linspace(0, steps, max_frames)).astype(np.int64))


def animation_stage(traj: Trajectory) -> Stage:
    """What stays put in the episode's animation: its goals, sizes, window and title."""
    seen = "visible" if traj.robot_visible else "invisible"
    return Stage(
        robot_goal=traj.robot_goal,
        human_goal=traj.human_goal,
        robot_radius=traj.robot_radius,
        human_radius=traj.human_radius,
        window=_window(traj),
        title=f"{traj.policy} on {traj.scene}, {traj.stream} seed {traj.seed} (robot {seen})",
        subgoals=len(traj.subgoals) > 0,
        obstacles=traj.obstacles,
    )


def animation_frame(drawer: FrameDrawer, traj: Trajectory, row: int) -> np.ndarray:
    """The episode at ``row`` (0 .. steps) on ``drawer`` (built on ``animation_stage``):
    the discs then, the paths so far, the sub-goal in force and the time."""
    g = traj.subgoal[row]
    end = f"  -  {traj.outcome}" if row == traj.steps else ""
    return drawer.draw(
        traj.robot_pos[: row + 1],
        traj.human_pos[: row + 1],
        subgoal=None if np.array_equal(g, traj.robot_goal) else g,
        caption=f"t = {traj.times[row]:.2f} s{end}",
    )


def draw_animation(
    traj: Trajectory,
    path: str | os.PathLike[str],
    fps: float = 8.0,
    *,
    max_frames: int = 200,
) -> None:
    """Animates the episode as a GIF or an MP4 (H.264), as ``path``'s suffix says: per
    frame the discs at that step, the paths so far, the goals and the sub-goal in force
    (a red star), the time, axes in metres and a legend (``animation_frame``).

    Episodes longer than ``max_frames`` steps are thinned evenly (first and last step
    kept), so playback is faster than real time then. The last frame is held for 1.5 s.
    MP4 goes through imageio's ffmpeg plugin (``imageio-ffmpeg`` ships the ffmpeg binary;
    no system ffmpeg is needed).

    Args:
        traj: a recorded episode.
        path: the ``.gif`` or ``.mp4`` file to write (its folder must exist); replaced
            atomically.
        fps: frames per second of playback.
        max_frames: the most frames to draw.

    Raises:
        ValueError: ``path``'s suffix is neither, its folder does not exist, ``.mp4``
            without imageio-ffmpeg installed, or ``fps`` or ``max_frames`` is not positive.
    """
    target = check_target(path, ANIMATION_FORMATS)
    if not fps > 0 or max_frames < 1:
        raise ValueError(f"need fps > 0 and max_frames >= 1; got {fps} and {max_frames}")
    drawer = FrameDrawer(animation_stage(traj))
    frames = [animation_frame(drawer, traj, int(i)) for i in _frame_rows(traj.steps, max_frames)]
    hold_s = 1.5

    if target.lower().endswith(".gif"):
        from PIL import Image

        frame_ms = max(int(round(1000 / fps)), 20)
        durations = [frame_ms] * len(frames)
        durations[-1] = max(frame_ms, int(hold_s * 1000))
        images = [Image.fromarray(f) for f in frames]

        def write(tmp: str) -> None:
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0)

    else:
        import imageio.v3 as iio

        # A video has one rate, so the hold is the last frame repeated.
        held = frames + [frames[-1]] * max(math.ceil(hold_s * fps) - 1, 0)

        def write(tmp: str) -> None:
            # The temporary's name ends in .tmp: the plugin and ffmpeg are told the format.
            iio.imwrite(
                tmp,
                np.stack(held),
                plugin="FFMPEG",
                extension=".mp4",
                fps=fps,
                codec="libx264",
                pixelformat="yuv420p",
                macro_block_size=16,
                output_params=["-f", "mp4"],
                ffmpeg_log_level="error",
            )

    write_atomic(target, write)
