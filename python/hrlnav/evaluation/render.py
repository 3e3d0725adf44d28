"""Rendering: record one episode of a policy and draw it the way the paper's Fig. 5 does.

``record_episode`` plays one scenario (one env, one seed) with the evaluation harness's
loop and keeps everything a picture needs in a ``Trajectory``. ``draw_png`` draws the
whole episode on one plot: the robot's path in red, the humans' in shades of blue,
start and goal markers, the sub-goals as red stars, time marks along every path and the
agents' discs at their final positions. ``draw_gif`` animates it.

Matplotlib (Agg, without pyplot) and Pillow are imported only when drawing, so
``import hrlnav.evaluation.render`` costs nothing more than numpy.

Files are written atomically: to a temporary file beside the target, then moved over it
with ``os.replace``, so a reader never sees a half-written picture. The target's folder
must already exist (a ``ValueError`` names the path otherwise): a typo in a path should
fail loudly, not create a folder somewhere unexpected.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

from hrlnav.atomic import write_atomic
from hrlnav.policies import Policy, replan_mask
from hrlnav.sim.batch import BatchSim

__all__ = ["Trajectory", "record_episode", "draw_png", "draw_gif"]

#: Colour of everything that belongs to the robot (path, disc, goal, sub-goals).
ROBOT_COLOUR = "#d62728"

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
    human_radius: float
    """Human disc radius in metres."""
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
    """(N, 2) the humans' goals."""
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

    times = [float(state["time"][0])]
    robot_pos = [state["robot_pos"][0].copy()]
    human_pos = [state["human_pos"][0].copy()]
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
        human_radius=float(config["human_radius"]),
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
    )


# --- writing files ------------------------------------------------------------------


def _check_target(path: str | os.PathLike[str], suffix: str, what: str) -> str:
    target = os.fspath(path)
    ext = os.path.splitext(target)[1]
    if ext.lower() != suffix:
        found = f"extension {ext!r}" if ext else "no extension"
        raise ValueError(f"{what} writes {suffix} files; got {target!r} ({found})")
    if os.path.isdir(target):
        raise ValueError(f"{target!r} is a directory, not a {suffix} file path")
    parent = os.path.dirname(os.path.abspath(target))
    if not os.path.isdir(parent):
        raise ValueError(f"cannot write {target!r}: directory {parent!r} does not exist")
    return target


# --- drawing ------------------------------------------------------------------------


def _human_colours(n: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    blues = colormaps["Blues"]
    if n == 1:
        return [blues(0.75)]
    return [blues(0.5 + 0.45 * k / (n - 1)) for k in range(n)]


def _bounds(traj: Trajectory) -> tuple[float, float, float, float]:
    """A square window (x0, x1, y0, y1) around everything drawn."""
    points = [traj.robot_pos, traj.human_pos.reshape(-1, 2), traj.robot_goal[None], traj.human_goal, traj.subgoals]
    allp = np.concatenate([p.reshape(-1, 2) for p in points])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = (lo + hi) / 2
    half = float((hi - lo).max()) / 2 + max(traj.robot_radius, traj.human_radius) + 0.6
    return centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half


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


def draw_png(traj: Trajectory, path: str | os.PathLike[str], *, time_marks: float = 2.0, dpi: int = 150) -> None:
    """Draws the whole episode as a PNG, as in the paper's Fig. 5.

    Paths are lines (robot red, humans in shades of blue) with a dot and a small
    ``"2s"``, ``"4s"``, ... label every ``time_marks`` seconds; starts are hollow
    circles, goals stars in the agent's colour, sub-goals smaller red stars numbered in
    the order set, and the discs (true radius) sit at the final positions. The title
    names the policy, scene, seed, outcome and duration.

    Args:
        traj: a recorded episode.
        path: the ``.png`` file to write (its folder must exist); replaced atomically.
        time_marks: seconds between time marks; 0 for none.
        dpi: resolution (the figure is 7 x 6 inches).

    Raises:
        ValueError: ``path`` does not end in ``.png`` or its folder does not exist.
    """
    target = _check_target(path, ".png", "draw_png")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle
    from matplotlib.patheffects import withStroke

    fig = Figure(figsize=(7.0, 6.0), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    colours = _human_colours(traj.num_humans)
    marks = _mark_indices(traj, time_marks)
    # Labels sit above everything with a white halo, readable over paths and discs.
    label_style: dict[str, Any] = {
        "fontsize": 6,
        "ha": "left",
        "va": "bottom",
        "zorder": 10,
        "path_effects": [withStroke(linewidth=1.8, foreground="white")],
    }

    for j, colour in enumerate(colours):
        p = traj.human_pos[:, j]
        at = _spread(p, marks, 0.4)
        ax.plot(p[:, 0], p[:, 1], "-", color=colour, lw=1.3, zorder=2)
        ax.plot(*p[0], "o", mfc="white", mec=colour, ms=5, mew=1.3, zorder=3)
        ax.plot(*traj.human_goal[j], "*", color=colour, ms=10, mec="black", mew=0.4, zorder=5)
        ax.add_patch(Circle(tuple(p[-1]), traj.human_radius, fc=colour, ec="black", lw=0.6, alpha=0.7, zorder=4))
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
    ax.plot(*traj.robot_goal, "*", color=ROBOT_COLOUR, ms=17, mec="black", mew=0.6, zorder=7)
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

    if traj.outcome == "collision" and traj.num_humans:
        gaps = np.linalg.norm(traj.human_pos[-1] - r[-1], axis=1)
        hit = (r[-1] + traj.human_pos[-1, int(np.argmin(gaps))]) / 2
        ax.plot(*hit, "x", color="black", ms=9, mew=2.0, zorder=9)

    x0, x1, y0, y1 = _bounds(traj)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.4, alpha=0.4)
    ax.set_title(_title(traj), fontsize=9)

    human = _human_colours(1)[0]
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

    def write(tmp: str) -> None:
        fig.savefig(tmp, format="png")

    write_atomic(target, write)


def _frame_rows(steps: int, max_frames: int) -> np.ndarray:
    """Rows 0 .. steps, evenly thinned to at most ``max_frames``; the last always kept."""
    rows = steps + 1
    if rows <= max_frames:
        return np.arange(rows)
    return np.unique(np.round(np.linspace(0, steps, max_frames)).astype(np.int64))


def draw_gif(
    traj: Trajectory,
    path: str | os.PathLike[str],
    fps: int = 8,
    *,
    max_frames: int = 200,
    pixels: int = 400,
) -> None:
    """Animates the episode as a GIF: per frame the discs at that step, the paths so
    far as trails, the goals and the sub-goal in force (a red star), with the time.

    Episodes longer than ``max_frames`` steps are thinned evenly (first and last step
    kept), so playback is faster than real time then. The last frame is held for 1.5 s.

    Args:
        traj: a recorded episode.
        path: the ``.gif`` file to write (its folder must exist); replaced atomically.
        fps: frames per second of playback.
        max_frames: the most frames to draw.
        pixels: width and height of the animation in pixels.

    Raises:
        ValueError: ``path`` does not end in ``.gif``, its folder does not exist, or
            ``fps``, ``max_frames`` or ``pixels`` is not positive.
    """
    target = _check_target(path, ".gif", "draw_gif")
    if fps <= 0 or max_frames < 1 or pixels < 50:
        raise ValueError(f"need fps > 0, max_frames >= 1, pixels >= 50; got {fps}, {max_frames}, {pixels}")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle
    from PIL import Image

    dpi = 100
    fig = Figure(figsize=(pixels / dpi, pixels / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.88))
    x0, x1, y0, y1 = _bounds(traj)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    colours = _human_colours(traj.num_humans)

    trails, discs = [], []  # discs: the Circle patches, moved frame by frame
    for j, colour in enumerate(colours):
        ax.plot(*traj.human_goal[j], "*", color=colour, ms=8, mec="black", mew=0.3)
        ax.plot(*traj.human_pos[0, j], "o", mfc="none", mec=colour, ms=4, mew=1.0)
        trails.append(ax.plot([], [], "-", color=colour, lw=1.0)[0])
        disc = Circle(tuple(traj.human_pos[0, j]), traj.human_radius, fc=colour, ec="black", lw=0.5)
        ax.add_patch(disc)
        discs.append(disc)
    ax.plot(*traj.robot_goal, "*", color=ROBOT_COLOUR, ms=13, mec="black", mew=0.5, zorder=5)
    ax.plot(*traj.robot_pos[0], "o", mfc="none", mec=ROBOT_COLOUR, ms=5, mew=1.2, zorder=5)
    robot_trail = ax.plot([], [], "-", color=ROBOT_COLOUR, lw=1.6, zorder=5)[0]
    robot_disc = Circle(tuple(traj.robot_pos[0]), traj.robot_radius, fc=ROBOT_COLOUR, ec="black", lw=0.6, zorder=6)
    ax.add_patch(robot_disc)
    subgoal_star = ax.plot([], [], "*", color=ROBOT_COLOUR, ms=10, mec="darkred", mew=0.5, zorder=7)[0]
    seen = "visible" if traj.robot_visible else "invisible"
    fig.suptitle(f"{traj.policy} on {traj.scene}, seed {traj.seed} (robot {seen})", fontsize=9, y=0.985)
    clock = fig.text(0.5, 0.91, "", ha="center", va="bottom", fontsize=8)

    rows = _frame_rows(traj.steps, max_frames)
    frames = []
    for i in rows:
        for j in range(traj.num_humans):
            trails[j].set_data(traj.human_pos[: i + 1, j, 0], traj.human_pos[: i + 1, j, 1])
            discs[j].set_center(tuple(traj.human_pos[i, j]))
        robot_trail.set_data(traj.robot_pos[: i + 1, 0], traj.robot_pos[: i + 1, 1])
        robot_disc.set_center(tuple(traj.robot_pos[i]))
        g = traj.subgoal[i]
        if np.array_equal(g, traj.robot_goal):
            subgoal_star.set_data([], [])
        else:
            subgoal_star.set_data([g[0]], [g[1]])
        end = f"  -  {traj.outcome}" if i == traj.steps else ""
        clock.set_text(f"t = {traj.times[i]:.2f} s{end}")
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[:, :, :3].copy()))

    frame_ms = max(int(round(1000 / fps)), 20)
    durations = [frame_ms] * len(frames)
    durations[-1] = max(frame_ms, 1500)

    def write(tmp: str) -> None:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0)

    write_atomic(target, write)
