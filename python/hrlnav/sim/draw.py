"""One moment of a world drawn to an RGB array: the robot and the humans as discs, their
goals, the paths so far, the sub-goal in force, axes in metres and a legend.

The project's one frame drawer: ``NavEnv``'s ``rgb_array`` render and the evaluation's
animations (``hrlnav.evaluation.render``) both draw with it, so a video of an env and of a
policy's episode look alike. It lives beside the simulator because the envs may not
import the evaluation.

Matplotlib's Agg canvas, without pyplot: no display, no global figure state, and
matplotlib is imported only when a ``FrameDrawer`` is built.

Labels (``"goal"`` and each human's index) are placed clear of every goal marker: each
is tried at eight offsets around its anchor, farther out when none is clear, and the
first whose text box (the renderer's extent) meets no goal's box is kept.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.backend_bases import RendererBase
    from matplotlib.text import Annotation
    from matplotlib.transforms import Bbox

__all__ = [
    "ROBOT_COLOUR",
    "FRAME_SIZE",
    "Stage",
    "FrameDrawer",
    "human_colours",
    "window_around",
    "place_clear",
    "keep_clear",
]

#: Colour of everything that belongs to the robot (path, disc, goal, sub-goals).
ROBOT_COLOUR = "#d62728"

#: (width, height) of a frame in pixels; multiples of 16, as video encoders want.
FRAME_SIZE = (640, 512)

_DPI = 100
_ROBOT_GOAL_POINTS = 13  # the robot goal star's size

# Offsets tried around a label's anchor, upper right first (where labels sit by default),
# each with the alignment that puts the text on the far side of that offset.
_DIRECTIONS: tuple[tuple[int, int, Literal["left", "center", "right"], Literal["bottom", "center", "top"]], ...] = (
    (1, 1, "left", "bottom"),
    (-1, 1, "right", "bottom"),
    (1, -1, "left", "top"),
    (-1, -1, "right", "top"),
    (1, 0, "left", "center"),
    (-1, 0, "right", "center"),
    (0, 1, "center", "bottom"),
    (0, -1, "center", "top"),
)
_RINGS = 4  # each ring tries the eight directions _RING_STEP points farther out
_RING_STEP = 6.0


def human_colours(n: int) -> list[tuple[float, float, float, float]]:
    """N shades of blue, light to dark, one per human."""
    from matplotlib import colormaps

    blues = colormaps["Blues"]
    if n == 1:
        return [blues(0.75)]
    return [blues(0.5 + 0.45 * k / (n - 1)) for k in range(n)]


def window_around(points: np.ndarray, margin: float) -> tuple[float, float, float, float]:
    """A square window (x0, x1, y0, y1) around ``points`` (any shape ending in 2), with
    ``margin`` metres to spare on every side. NaN rows (a human not in the world) are
    left out."""
    flat = np.asarray(points, np.float64).reshape(-1, 2)
    flat = flat[np.isfinite(flat).all(axis=1)]
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    centre = (lo + hi) / 2
    half = float((hi - lo).max()) / 2 + margin
    return centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half


def _clear(label: Annotation, boxes: Sequence[Bbox], renderer: RendererBase) -> bool:
    extent = label.get_window_extent(renderer)
    return not any(extent.overlaps(box) for box in boxes)


def place_clear(label: Annotation, distance: float, boxes: Sequence[Bbox], renderer: RendererBase) -> bool:
    """Moves ``label`` (an annotation in offset points) to the first offset around its
    anchor, ``distance`` points out and then farther, whose text box overlaps none of
    ``boxes`` (display pixels); returns whether one was found (if not, it stays at the
    last one tried)."""
    for ring in range(_RINGS):
        d = distance + ring * _RING_STEP
        for dx, dy, ha, va in _DIRECTIONS:
            scale = d / math.hypot(dx, dy)
            label.xyann = (dx * scale, dy * scale)
            label.set_horizontalalignment(ha)
            label.set_verticalalignment(va)
            if _clear(label, boxes, renderer):
                return True
    return False


def keep_clear(label: Annotation, distance: float, boxes: Sequence[Bbox], renderer: RendererBase) -> bool:
    """Leaves ``label`` where it is if its text box overlaps none of ``boxes``; moves it
    with ``place_clear`` otherwise."""
    return _clear(label, boxes, renderer) or place_clear(label, distance, boxes, renderer)


def draw_obstacles(ax: Any, polygons: tuple[np.ndarray, ...]) -> None:
    """Fills each obstacle polygon grey beneath everything else (the axes clip walls
    that reach past the window)."""
    from matplotlib.patches import Polygon

    for polygon in polygons:
        ax.add_patch(Polygon(polygon, closed=True, fc=OBSTACLE_COLOUR, ec="black", lw=0.6, zorder=1))


#: Fill of static obstacles.
OBSTACLE_COLOUR = "#9e9e9e"


@dataclasses.dataclass(frozen=True)
class Stage:
    """What stays put through an episode: the goals, the agents' sizes, the window and
    the title. Positions are world metres."""

    robot_goal: np.ndarray
    """(2,) the robot's final goal."""
    human_goal: np.ndarray
    """(N, 2) the humans' goals."""
    robot_radius: float
    """Robot disc radius in metres."""
    human_radius: np.ndarray
    """(N,) each human's disc radius in metres."""
    window: tuple[float, float, float, float]
    """(x0, x1, y0, y1) of the plot in metres."""
    title: str
    """The line above the plot."""
    subgoals: bool = False
    """Whether the legend names a sub-goal (a policy that sets them)."""
    obstacles: tuple[np.ndarray, ...] = ()
    """Each static obstacle polygon, (K, 2)."""

    @property
    def num_humans(self) -> int:
        """N, the number of humans."""
        return len(self.human_goal)


class FrameDrawer:
    """Draws frames of one episode on one figure, kept between frames: the goals, axes
    and legend are laid out once, and each ``draw`` moves the discs, paths and labels.

    Args:
        stage: the episode's goals, sizes, window and title.
    """

    def __init__(self, stage: Stage) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle
        from matplotlib.patheffects import withStroke

        self.stage = stage
        width, height = FRAME_SIZE
        fig = Figure(figsize=(width / _DPI, height / _DPI), dpi=_DPI)
        self._canvas = FigureCanvasAgg(fig)
        self.figure = fig
        ax = fig.add_axes((0.1, 0.1, 0.6, 0.76))
        x0, x1, y0, y1 = stage.window
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, lw=0.4, alpha=0.4)
        self._ax = ax
        draw_obstacles(ax, stage.obstacles)
        colours = human_colours(stage.num_humans)
        halo = [withStroke(linewidth=2.0, foreground="white")]

        robot_goal = ax.plot(
            *stage.robot_goal, "*", color=ROBOT_COLOUR, ms=_ROBOT_GOAL_POINTS, mec="black", mew=0.5, zorder=5
        )
        human_goals = [
            ax.plot(*g, "*", color=c, ms=8, mec="black", mew=0.3, zorder=3)[0]
            for g, c in zip(stage.human_goal, colours)
        ]
        self._goal_markers = [robot_goal[0], *human_goals]
        self._human_starts = [ax.plot([], [], "o", mfc="none", mec=c, ms=4, mew=1.0, zorder=2)[0] for c in colours]
        self._human_trails = [ax.plot([], [], "-", color=c, lw=1.0, zorder=2)[0] for c in colours]
        self._human_discs = []
        for colour, radius in zip(colours, stage.human_radius):
            disc = Circle((0.0, 0.0), float(radius), fc=colour, ec="black", lw=0.5, zorder=4)
            ax.add_patch(disc)
            self._human_discs.append(disc)
        self._robot_start = ax.plot([], [], "o", mfc="none", mec=ROBOT_COLOUR, ms=5, mew=1.2, zorder=5)[0]
        self._robot_trail = ax.plot([], [], "-", color=ROBOT_COLOUR, lw=1.6, zorder=5)[0]
        self._robot_disc = Circle((0.0, 0.0), stage.robot_radius, fc=ROBOT_COLOUR, ec="black", lw=0.6, zorder=6)
        ax.add_patch(self._robot_disc)
        self._subgoal = ax.plot([], [], "*", color=ROBOT_COLOUR, ms=10, mec="darkred", mew=0.5, zorder=7)[0]

        label_style: dict[str, Any] = {
            "xytext": (0.0, 0.0),
            "textcoords": "offset points",
            "zorder": 10,
            "path_effects": halo,
        }
        self._goal_label = ax.annotate(
            "goal", tuple(stage.robot_goal), color=ROBOT_COLOUR, fontsize=8, fontweight="bold", **label_style
        )
        self._human_labels = [
            ax.annotate(str(j), (0.0, 0.0), color="navy", fontsize=7, **label_style) for j in range(stage.num_humans)
        ]

        fig.text(0.5, 0.975, stage.title, ha="center", va="top", fontsize=9)
        self._caption = fig.text(0.5, 0.925, "", ha="center", va="top", fontsize=8)
        human = colours[-1] if colours else human_colours(1)[0]
        handles = [
            Line2D([], [], color=ROBOT_COLOUR, lw=1.6, marker="o", ms=7, label="robot"),
            Line2D([], [], ls="", marker="*", color=ROBOT_COLOUR, mec="black", mew=0.5, ms=11, label="robot goal"),
        ]
        if stage.subgoals:
            handles.append(
                Line2D([], [], ls="", marker="*", color=ROBOT_COLOUR, mec="darkred", mew=0.5, ms=9, label="sub-goal")
            )
        if stage.num_humans:
            handles += [
                Line2D([], [], color=human, lw=1.0, marker="o", ms=7, label="humans (index)"),
                Line2D([], [], ls="", marker="*", color=human, mec="black", mew=0.3, ms=8, label="human goals"),
            ]
        handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec="gray", ms=5, mew=1.0, label="start"))
        fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.73, 0.86), fontsize=8, frameon=False)

        # What moves is drawn per frame over a saved background (axes, legend, title):
        # redrawing ticks and legend every frame would cost ten times as much. The goal
        # markers and their label are drawn again in their place among the moving
        # artists, so trails, discs and labels stack as their z-orders say.
        self._moving: list[Artist] = sorted(
            [
                *self._goal_markers,
                *self._human_starts,
                *self._human_trails,
                *self._human_discs,
                self._robot_start,
                self._robot_trail,
                self._robot_disc,
                self._subgoal,
                self._goal_label,
                *self._human_labels,
            ],
            key=lambda a: a.get_zorder(),
        )
        for artist in [*self._moving, self._caption]:
            artist.set_animated(True)
        # The axes' box settles (equal aspect) before anything is measured in pixels; then
        # the "goal" label is placed (once: the goal stays put), and one draw leaves the
        # background to restore.
        ax.apply_aspect()
        self._renderer = self._canvas.get_renderer()
        points_per_metre = float(np.diff(ax.transData.transform([(0.0, 0.0), (1.0, 0.0)]), axis=0)[0, 0]) * 72 / _DPI
        self._human_label_distance = float(np.max(stage.human_radius, initial=0.0)) * points_per_metre + 1.5
        self._keep_out = [m.get_window_extent(self._renderer) for m in self._goal_markers]
        place_clear(self._goal_label, _ROBOT_GOAL_POINTS / 2 + 1.5, self._keep_out, self._renderer)
        self._keep_out.append(self._goal_label.get_window_extent(self._renderer))
        self._canvas.draw()
        self._background = self._canvas.copy_from_bbox(fig.bbox)

    @property
    def labels(self) -> list[Annotation]:
        """The labels drawn: ``"goal"`` first, then the humans' indices."""
        return [self._goal_label, *self._human_labels]

    @property
    def goal_markers(self) -> list[Artist]:
        """The goals' star markers: the robot's first, then the humans'."""
        return list(self._goal_markers)

    def draw(
        self,
        robot_path: np.ndarray,
        human_path: np.ndarray,
        *,
        subgoal: np.ndarray | None = None,
        caption: str = "",
    ) -> np.ndarray:
        """Draws the moment at the end of the given paths.

        Args:
            robot_path: (k, 2) the robot's centre from the episode's start to now
                (k >= 1; the last row is now).
            human_path: (k, N, 2) the humans' centres over the same rows.
            subgoal: (2,) the sub-goal in force, or None for none.
            caption: the line under the title (the time, the outcome).

        Returns:
            A fresh (height, width, 3) uint8 array, ``FRAME_SIZE`` pixels.
        """
        robot_path = np.asarray(robot_path, np.float64).reshape(-1, 2)
        if len(robot_path) == 0:
            raise ValueError("draw() needs at least one row of positions")
        human_path = np.asarray(human_path, np.float64).reshape(len(robot_path), self.stage.num_humans, 2)
        self._robot_start.set_data([robot_path[0, 0]], [robot_path[0, 1]])
        self._robot_trail.set_data(robot_path[:, 0], robot_path[:, 1])
        self._robot_disc.set_center(tuple(robot_path[-1]))
        for j, label in enumerate(self._human_labels):
            p = human_path[:, j]
            # A human not in the world (NaN) has no disc or label, its trail a gap.
            seen = p[np.isfinite(p).all(axis=1)]
            here = len(seen) > 0 and bool(np.isfinite(p[-1]).all())
            self._human_starts[j].set_data(seen[:1, 0], seen[:1, 1])
            self._human_trails[j].set_data(p[:, 0], p[:, 1])
            self._human_discs[j].set_visible(here)
            label.set_visible(here)
            if here:
                self._human_discs[j].set_center(tuple(p[-1]))
                label.xy = tuple(p[-1])
                place_clear(label, self._human_label_distance, self._keep_out, self._renderer)
        if subgoal is None:
            self._subgoal.set_data([], [])
        else:
            self._subgoal.set_data([subgoal[0]], [subgoal[1]])
        self._caption.set_text(caption)
        self._canvas.restore_region(self._background)
        for artist in self._moving:
            artist.draw(self._renderer)
        self._caption.draw(self._renderer)
        return np.asarray(self._canvas.buffer_rgba())[:, :, :3].copy()
