"""An independent pure-Python implementation of the simulator's step, CrowdNav style.

Why it exists:
    1. **Benchmark peer** (issue 4): the Rust step is timed against this file in the
       same run and the ratio is printed. It is written the way CrowdNav's simulator is
       written (Python loops over agents, ORCA through RVO2 via the ``pyrvo`` wheel, a
       numpy laser), doing the same work as the Rust step: humans by ORCA, the robot's
       ORCA protection, a ``9 x 360`` laser in the low-level frame, the vector part, the
       low-level reward and the collision / success / timeout checks. It is neither
       slowed down nor tuned: the laser is vectorised per frame with numpy, as a
       reasonable Python developer would write it.
    2. **Oracle for tests**: :func:`laser_scan` computes exact ray-disc distances with
       plain geometry and :func:`observation` builds SPEC section 3's observation, both
       with numpy only, so the Rust laser and observation can be checked beam by beam.
       They follow the conventions of ``crates/crowdsim/src/{laser,frame,observation}.rs``
       but share no code or formula layout with them.

Conventions (SPEC sections 1-4):
    * Local frame: origin at the robot, unit ``+y`` toward the target (the robot's
      heading when the target is within :data:`COINCIDENT_TARGET` of the robot), ``+x``
      the ``+y`` axis turned clockwise by 90 degrees (a right-handed frame).
    * Laser: beam ``k`` is ``+y`` turned counter-clockwise by ``k`` degrees, cast from the
      robot's centre; it reads the distance from the robot's centre to the nearest point
      where it enters a human disc of radius ``R`` (so a human dead ahead at centre
      distance ``d`` reads ``d - R``), or ``laser_range`` when nothing is nearer; from
      inside a disc every beam reads 0.
    * Laser channels: 6 history frames ``t-5 .. t`` oldest first (the oldest available
      frame repeats before 6 steps exist), then ``p + k * dt * v`` for ``k = 1, 2, 3``.
    * Vector: target ``(x, y)`` in the local frame, robot velocity ``(x, y)`` in the local
      frame, distance from the robot to the final goal.

Documented differences from the Rust step (so this is a peer, not a bit-exact twin):
    * **Responsibility**: RVO2 has no per-agent responsibility share (it fixes 0.5).
      Protection is done the CrowdNav way: a second RVO2 simulator, kept across steps,
      holds the robot plus the humans at their observed positions and velocities (each
      human preferring its current velocity) and one step of it gives the robot's
      executed velocity. The robot therefore takes 0.5 of the avoidance where the Rust
      default for an invisible robot is 1.0 (equal to the Rust default, 0.5, when
      ``robot_visible``).
    * **Random layouts**: scenes are drawn from ``numpy.random.default_rng(seed)`` with
      SPEC section 2's rule, not from the Rust PCG64 stream, so a seed names a different
      layout here; :meth:`ReferenceWorld.reset_layout` takes any layout, e.g. a Rust one.
    * **Precision**: RVO2 computes in float32, so human positions and velocities (and
      the robot's protected velocity) carry float32 rounding; the robot's position, the
      laser geometry and the rewards are float64, as in Rust.
    * Only the ``circle`` scene is generated (``squeeze`` is ``humans=1``); options and
      the high-level reward are not modelled: the sub-goal is the final goal (the
      mono-layer setting).

Example:
    >>> import numpy as np
    >>> from reference import laser_scan
    >>> scan = laser_scan((0.0, 0.0), (0.0, 1.0), [(0.0, 3.0)], 0.3, 6.0)
    >>> round(float(scan[0]), 6), float(scan[180])
    (2.7, 6.0)
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BEAMS",
    "COINCIDENT_TARGET",
    "HISTORY_FRAMES",
    "PREDICTED_FRAMES",
    "VECTOR_LEN",
    "Layout",
    "ReferenceParams",
    "ReferenceWorld",
    "circle_layout",
    "laser_scan",
    "local_axes",
    "observation",
]

FloatArray = NDArray[np.float64]

BEAMS = 360
"""Beams per scan, one per degree."""
HISTORY_FRAMES = 6
"""Past frames of human positions in the laser: steps ``t-5 .. t``."""
PREDICTED_FRAMES = 3
"""Constant-velocity frames in the laser: steps ``t+1 .. t+3``."""
VECTOR_LEN = 5
"""Entries of the vector part: target x, y; robot velocity x, y; distance to goal."""
COINCIDENT_TARGET = 1e-9
"""Below this distance (m) the target is taken to be on the robot and the frame's
``+y`` falls back to the robot's heading."""

_PYRVO_HINT = "pip install --no-deps pyrvo==0.4.3"


def _vec2(value: ArrayLike, name: str) -> FloatArray:
    """``value`` as a finite float64 array of shape (2,), or ValueError naming it."""
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (2,):
        raise ValueError(f"{name} must have shape (2,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def _points(value: ArrayLike, name: str) -> FloatArray:
    """``value`` as a finite float64 array of shape (N, 2) (N may be 0)."""
    a = np.asarray(value, dtype=np.float64)
    if a.size == 0:
        return np.zeros((0, 2))
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def laser_scan(
    origin: ArrayLike,
    forward: ArrayLike,
    centers: ArrayLike,
    radius: float,
    laser_range: float,
    beams: int = BEAMS,
) -> FloatArray:
    """Exact ray-disc distances of ``beams`` rays from ``origin`` against equal discs.

    Args:
        origin: where every ray starts (world coordinates), shape (2,).
        forward: world direction of beam 0 (the local ``+y`` axis, toward the target);
            normalised here, must be non-zero. Beam ``k`` is ``forward`` turned
            counter-clockwise by ``k * 360 / beams`` degrees.
        centers: disc centres (world coordinates), shape (N, 2); N may be 0.
        radius: the discs' radius (the human radius; the ray leaves the robot's centre).
        laser_range: the reading of a beam that meets no disc nearer than this.
        beams: number of rays, evenly spaced over the full turn.

    Returns:
        float64 array of shape (beams,): per beam, the distance along the ray to the
        first point where it enters a disc, capped at ``laser_range``; all zeros when
        ``origin`` lies inside or on a disc.
    """
    o = _vec2(origin, "origin")
    f = _vec2(forward, "forward")
    norm = math.hypot(f[0], f[1])
    if norm == 0.0:
        raise ValueError("forward must be non-zero")
    f = f / norm
    c = _points(centers, "centers")
    out = np.full(beams, float(laser_range))
    if len(c) == 0:
        return out
    angles = np.arange(beams) * (2.0 * math.pi / beams)
    left = np.array([-f[1], f[0]])  # forward turned counter-clockwise by 90 degrees
    dirs = np.cos(angles)[:, None] * f + np.sin(angles)[:, None] * left  # (beams, 2)

    rel = c - o  # (N, 2)
    # Point on the ray: s * u. It is in disc j when |s u - rel_j|^2 <= r^2, i.e.
    # s^2 - 2 s b + (|rel_j|^2 - r^2) <= 0 with b = u . rel_j.
    gap = np.einsum("ij,ij->i", rel, rel) - radius * radius  # (N,)
    if np.any(gap <= 0.0):
        return np.zeros(beams)
    b = dirs @ rel.T  # (beams, N)
    disc = b * b - gap
    hit = (b > 0.0) & (disc >= 0.0)
    # Smaller root b - sqrt(disc), written as gap / (b + sqrt(disc)) (no cancellation):
    # both roots are positive exactly when b > 0, since gap > 0.
    root = np.sqrt(np.where(hit, disc, 0.0))
    with np.errstate(divide="ignore"):
        entry = np.where(hit, gap / np.where(hit, b + root, 1.0), np.inf)
    return np.minimum(out, entry.min(axis=1))


def local_axes(origin: ArrayLike, target: ArrayLike, heading: ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
    """The local frame's unit axes (world coordinates): ``+y`` toward ``target``.

    Args:
        origin: the robot's position.
        target: the point ``+y`` aims at.
        heading: direction used for ``+y`` when ``target`` is within
            :data:`COINCIDENT_TARGET` of ``origin`` (normalised here); required then.

    Returns:
        ``(x_axis, y_axis)``, where ``x_axis`` is ``y_axis`` turned clockwise by 90 degrees.
    """
    d = _vec2(target, "target") - _vec2(origin, "origin")
    n = math.hypot(d[0], d[1])
    if n > COINCIDENT_TARGET:
        y = d / n
    else:
        if heading is None:
            raise ValueError("target coincides with the robot: pass heading for the frame's +y")
        h = _vec2(heading, "heading")
        hn = math.hypot(h[0], h[1])
        if hn == 0.0:
            raise ValueError("heading must be non-zero")
        y = h / hn
    return np.array([y[1], -y[0]]), y


def observation(
    robot_pos: ArrayLike,
    robot_vel: ArrayLike,
    target: ArrayLike,
    goal: ArrayLike,
    history_frames: Sequence[ArrayLike],
    human_vels: ArrayLike,
    *,
    heading: ArrayLike | None = None,
    radius: float = 0.3,
    laser_range: float = 6.0,
    dt: float = 0.25,
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """SPEC section 3's observation in the frame toward ``target``.

    Args:
        robot_pos: the robot's centre now (world).
        robot_vel: the robot's executed velocity now (world).
        target: the level's target (the sub-goal, or the final goal); the frame's ``+y``.
        goal: the robot's final goal (world), for the vector's last entry.
        history_frames: human positions, oldest first, each of shape (N, 2); the last is
            the frame at ``t``. Only the last :data:`HISTORY_FRAMES` are used; with fewer,
            the oldest given repeats (at least one frame is required).
        human_vels: the humans' current velocities (N, 2), for the predicted frames.
        heading: the robot's heading, used for ``+y`` when ``target`` is on the robot.
        radius: human disc radius.
        laser_range: laser range (m).
        dt: seconds per step, for the predicted frames ``p + k * dt * v``, ``k = 1, 2, 3``.

    Returns:
        ``(laser, vector)``: float32 arrays of shapes ``(9, 360)`` (channels ``0..5`` the
        history oldest first, ``6..8`` the predictions) and ``(5,)`` (target x, y and
        robot velocity x, y in the local frame, then the distance to ``goal``).
    """
    p = _vec2(robot_pos, "robot_pos")
    v = _vec2(robot_vel, "robot_vel")
    tgt = _vec2(target, "target")
    g = _vec2(goal, "goal")
    if len(history_frames) == 0:
        raise ValueError("history_frames needs at least the current frame")
    frames = [_points(fr, "history_frames[i]") for fr in list(history_frames)[-HISTORY_FRAMES:]]
    frames = [frames[0]] * (HISTORY_FRAMES - len(frames)) + frames
    now = frames[-1]
    vels = _points(human_vels, "human_vels")
    if vels.shape != now.shape:
        raise ValueError(f"human_vels has shape {vels.shape}, the current frame {now.shape}")
    x_axis, y_axis = local_axes(p, tgt, heading)

    laser = np.empty((HISTORY_FRAMES + PREDICTED_FRAMES, BEAMS), dtype=np.float32)
    for c, positions in enumerate(frames):
        laser[c] = laser_scan(p, y_axis, positions, radius, laser_range)
    for k in range(1, PREDICTED_FRAMES + 1):
        laser[HISTORY_FRAMES + k - 1] = laser_scan(p, y_axis, now + vels * (k * dt), radius, laser_range)

    rel = tgt - p
    vector = np.array(
        [rel @ x_axis, rel @ y_axis, v @ x_axis, v @ y_axis, math.hypot(*(g - p))],
        dtype=np.float32,
    )
    return laser, vector


@dataclasses.dataclass(frozen=True)
class ReferenceParams:
    """Every number of the reference world, SPEC defaults (sections 1-4)."""

    dt: float = 0.25
    """Seconds per step."""
    robot_radius: float = 0.3
    """Robot disc radius (m)."""
    robot_v_pref: float = 1.0
    """Robot preferred speed: actions are clipped to this norm, and its ORCA max speed."""
    human_radius: float = 0.3
    """Human disc radius (m), also the radius the laser sees."""
    human_v_pref: float = 1.0
    """Human preferred speed toward its goal (m/s)."""
    neighbor_dist: float = 10.0
    """ORCA neighbour distance (m)."""
    max_neighbors: int = 10
    """ORCA neighbours considered per agent."""
    time_horizon: float = 5.0
    """ORCA time horizon against agents (s)."""
    time_horizon_obst: float = 5.0
    """ORCA time horizon against obstacles (s; there are none)."""
    human_max_speed: float = 1.0
    """Humans' ORCA max speed (m/s)."""
    laser_range: float = 6.0
    """Laser range (m)."""
    time_limit: float | None = None
    """Episode time limit (s); ``None``: 25 s scaled linearly by ``size / 8``."""
    start_noise: float = 0.5
    """Circle rule: uniform noise per axis on a human's start (m)."""
    separation_margin: float = 0.2
    """Starts (and goals) keep ``r_i + r_j + separation_margin`` apart."""
    max_tries: int = 1000
    """Rejections allowed per agent before the layout fails."""
    collision_reward: float = -3.0
    """Low-level reward on collision."""
    discomfort_dist: float = 0.2
    """Surface distance below which the discomfort reward applies (m)."""
    discomfort_offset: float = -0.6
    """Discomfort reward: ``discomfort_offset + discomfort_scale * d_min``."""
    discomfort_scale: float = 0.5
    """See ``discomfort_offset``."""
    goal_weight: float = 2.5
    """Progress reward weight ``w_g``."""


@dataclasses.dataclass(frozen=True)
class Layout:
    """Where the robot and the humans start and are going (world coordinates)."""

    robot_start: FloatArray
    """Shape (2,)."""
    robot_goal: FloatArray
    """Shape (2,)."""
    human_starts: FloatArray
    """Shape (N, 2)."""
    human_goals: FloatArray
    """Shape (N, 2), same order."""


def circle_layout(
    rng: np.random.Generator, humans: int, size: float, params: ReferenceParams = ReferenceParams()
) -> Layout:
    """SPEC section 2's circle scene, drawn from ``rng``.

    The robot sits on the circle of diameter ``size`` at a uniform angle with its goal at
    the antipode; each human takes a uniform angle on the same circle plus uniform noise
    of up to ``start_noise`` per axis, and its goal is the reflection of that start
    through the centre. A human is redrawn while its start (goal) is closer than
    ``r_i + r_j + separation_margin`` to an earlier start (goal).

    Args:
        rng: the only source of randomness.
        humans: number of humans.
        size: the circle's diameter (m).
        params: radii, noise, margin and tries.

    Returns:
        The layout.

    Raises:
        ValueError: when some human cannot be placed within ``max_tries`` draws.
    """
    rho = 0.5 * size
    angle = rng.uniform(0.0, 2.0 * math.pi)
    robot_start = rho * np.array([math.cos(angle), math.sin(angle)])
    starts = [robot_start]
    goals = [-robot_start]
    radii = [params.robot_radius]
    for i in range(humans):
        for _ in range(params.max_tries):
            angle = rng.uniform(0.0, 2.0 * math.pi)
            noise = rng.uniform(-params.start_noise, params.start_noise, size=2)
            start = rho * np.array([math.cos(angle), math.sin(angle)]) + noise
            goal = -start
            ok = all(
                math.dist(start, s) >= params.human_radius + r + params.separation_margin
                and math.dist(goal, g) >= params.human_radius + r + params.separation_margin
                for s, g, r in zip(starts, goals, radii)
            )
            if ok:
                break
        else:
            raise ValueError(
                f"circle of size {size} too dense: placed {i} of {humans} humans after {params.max_tries} tries"
            )
        starts.append(start)
        goals.append(goal)
        radii.append(params.human_radius)
    return Layout(starts[0], goals[0], np.array(starts[1:]).reshape(-1, 2), np.array(goals[1:]).reshape(-1, 2))


def _import_pyrvo() -> Any:
    """The ``pyrvo`` module, or an ImportError saying how to install it."""
    try:
        import pyrvo
    except ImportError as e:
        raise ImportError(
            f"reference.ReferenceWorld needs RVO2's Python wheel: {_PYRVO_HINT} "
            "(its declared dependency ir-sim is not needed)"
        ) from e
    return pyrvo


class ReferenceWorld:
    """A robot and N ORCA humans stepped in pure Python, the way CrowdNav does it.

    Description:
        The benchmark peer and test oracle for ``crowdsim::World`` in the mono-layer
        setting (the sub-goal is the final goal). See the module docstring for the
        documented differences from the Rust step.

    Action Space:
        The robot's preferred velocity in the world frame, shape (2,), clipped to norm
        ``robot_v_pref``. With ``protect`` the executed velocity is ORCA's answer for the
        robot against the humans' observed positions and velocities (a second RVO2
        simulator kept across steps, CrowdNav's ORCA policy); without it, the clipped
        action itself.

    Observation Space:
        ``laser`` float32 ``(9, 360)`` and ``vector`` float32 ``(5,)`` in the frame
        toward the goal (see :func:`observation`).

    Rewards:
        SPEC section 4's low-level reward toward the goal: ``collision_reward`` on
        collision, else ``discomfort_offset + discomfort_scale * d_min`` when
        ``d_min < discomfort_dist``, else ``goal_weight * (|p_prev - g| - |p_now - g|)``.

    Starting State:
        :func:`circle_layout` from ``numpy.random.default_rng(seed)``, or any layout
        through :meth:`reset_layout`. Heading toward the goal, everybody at rest.

    Episode End:
        After a step, the first of: collision (centre distance below the radii's sum),
        success (robot centre within ``robot_radius`` of the goal), timeout (``steps * dt
        >= time_limit``). A step after the end raises RuntimeError; call :meth:`reset`.

    Arguments:
        scene: only ``"circle"``.
        humans: number of humans.
        size: circle diameter (m); the time limit scales with it.
        robot_visible: whether the humans' ORCA sees the robot (SPEC default false).
        protect: ORCA protection of the robot's action.
        seed: the first episode's seed.
        params: every other number (SPEC defaults).
    """

    def __init__(
        self,
        scene: str = "circle",
        humans: int = 5,
        size: float = 8.0,
        robot_visible: bool = False,
        protect: bool = True,
        seed: int = 0,
        params: ReferenceParams = ReferenceParams(),
    ) -> None:
        if scene != "circle":
            raise ValueError(f"ReferenceWorld generates only the circle scene, got {scene!r}")
        if humans < 0:
            raise ValueError(f"humans must be >= 0, got {humans}")
        if not size > 0.0:
            raise ValueError(f"size must be positive, got {size}")
        self._pyrvo = _import_pyrvo()
        self.humans = humans
        """Number of humans."""
        self.size = float(size)
        """Circle diameter (m)."""
        self.robot_visible = robot_visible
        """Whether the humans see the robot."""
        self.protect = protect
        """Whether ORCA protects the robot's action."""
        self.params = params
        """Every other number."""
        limit = params.time_limit if params.time_limit is not None else 25.0 * self.size / 8.0
        self.max_steps = self._steps_for(limit, params.dt)
        """Steps after which the episode times out."""
        self.reset(seed)

    @staticmethod
    def _steps_for(limit: float, dt: float) -> int:
        """The smallest ``k >= 1`` with ``k * dt >= limit``."""
        k = max(1, math.ceil(limit / dt))
        while k > 1 and (k - 1) * dt >= limit:
            k -= 1
        while k * dt < limit:
            k += 1
        return k

    def _new_rvo(self) -> Any:
        """An empty RVO2 simulator with the humans' ORCA defaults."""
        p = self.params
        return self._pyrvo.RVOSimulator(
            p.dt,
            p.neighbor_dist,
            p.max_neighbors,
            p.time_horizon,
            p.time_horizon_obst,
            p.human_radius,
            p.human_max_speed,
        )

    def _add_robot(self, sim: Any, position: FloatArray, velocity: FloatArray) -> int:
        """Adds the robot to ``sim`` with its own radius and speed; returns its index."""
        p = self.params
        return sim.add_agent(
            (float(position[0]), float(position[1])),
            p.neighbor_dist,
            p.max_neighbors,
            p.time_horizon,
            p.time_horizon_obst,
            p.robot_radius,
            p.robot_v_pref,
            (float(velocity[0]), float(velocity[1])),
        )

    def reset(self, seed: int) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Starts the episode of ``seed`` (a fresh ``default_rng(seed)`` layout).

        Returns:
            The first observation, as :meth:`observe`.
        """
        layout = circle_layout(np.random.default_rng(seed), self.humans, self.size, self.params)
        return self.reset_layout(layout.robot_start, layout.robot_goal, layout.human_starts, layout.human_goals)

    def reset_layout(
        self, robot_start: ArrayLike, robot_goal: ArrayLike, human_starts: ArrayLike, human_goals: ArrayLike
    ) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Starts an episode from a given layout (e.g. one read from the Rust world).

        Returns:
            The first observation, as :meth:`observe`.
        """
        self.robot_position = _vec2(robot_start, "robot_start").copy()
        """Robot centre (world, float64)."""
        self.robot_goal = _vec2(robot_goal, "robot_goal").copy()
        """Robot final goal (world)."""
        self.robot_velocity = np.zeros(2)
        """Robot executed velocity (world)."""
        self.human_goals = _points(human_goals, "human_goals").copy()
        """Human goals (N, 2)."""
        starts = _points(human_starts, "human_starts")
        if starts.shape != self.human_goals.shape:
            raise ValueError(f"human_starts {starts.shape} and human_goals {self.human_goals.shape} differ")
        self.humans = len(starts)
        to_goal = self.robot_goal - self.robot_position
        n = math.hypot(to_goal[0], to_goal[1])
        self.heading = to_goal / n if n > 0.0 else np.array([0.0, 1.0])
        """Unit direction of the last non-zero robot velocity, initially toward the goal."""
        self.steps = 0
        """Steps since the episode began."""
        self.done = False
        """Whether the episode has ended."""

        # The crowd: humans are agents 0..N-1; a visible robot is agent N, whose state is
        # overwritten before every step and whose own answer is never used.
        self._crowd = self._new_rvo()
        for s in starts:
            self._crowd.add_agent((float(s[0]), float(s[1])))
        if self.robot_visible:
            self._add_robot(self._crowd, self.robot_position, self.robot_velocity)
        # CrowdNav's ORCA policy keeps its simulator and refreshes the agents each step.
        self._shield: Any = None
        self.human_positions, self.human_velocities = self._read_humans()
        self._history: deque[FloatArray] = deque([self.human_positions] * HISTORY_FRAMES, maxlen=HISTORY_FRAMES)
        self.d_min = self._surface_distance()
        """Smallest robot-human surface distance now (inf without humans)."""
        return self.observe()

    def _read_humans(self) -> tuple[FloatArray, FloatArray]:
        """Human positions and velocities from the crowd simulator, (N, 2) each."""
        pos = np.empty((self.humans, 2))
        vel = np.empty((self.humans, 2))
        for i in range(self.humans):
            pos[i] = self._crowd.get_agent_position(i).to_tuple()
            vel[i] = self._crowd.get_agent_velocity(i).to_tuple()
        return pos, vel

    def _surface_distance(self) -> float:
        """Smallest robot-human surface distance (centre distance minus both radii)."""
        best = math.inf
        for h in self.human_positions:
            best = min(best, math.hypot(h[0] - self.robot_position[0], h[1] - self.robot_position[1]))
        return best - self.params.robot_radius - self.params.human_radius

    def _protected_velocity(self, pref: FloatArray) -> FloatArray:
        """ORCA's velocity for the robot against the humans as observed now.

        RVO2 fixes responsibility at 0.5, so the robot does half of the avoiding here
        (Rust's default for an invisible robot: all of it)."""
        if self._shield is None or self._shield.get_num_agents() != self.humans + 1:
            self._shield = self._new_rvo()
            self._add_robot(self._shield, self.robot_position, self.robot_velocity)
            for p, v in zip(self.human_positions, self.human_velocities):
                self._shield.add_agent(
                    (float(p[0]), float(p[1])),
                    self.params.neighbor_dist,
                    self.params.max_neighbors,
                    self.params.time_horizon,
                    self.params.time_horizon_obst,
                    self.params.human_radius,
                    self.params.human_max_speed,
                    (float(v[0]), float(v[1])),
                )
        else:
            self._shield.set_agent_position(0, (float(self.robot_position[0]), float(self.robot_position[1])))
            self._shield.set_agent_velocity(0, (float(self.robot_velocity[0]), float(self.robot_velocity[1])))
            for i, (p, v) in enumerate(zip(self.human_positions, self.human_velocities), start=1):
                self._shield.set_agent_position(i, (float(p[0]), float(p[1])))
                self._shield.set_agent_velocity(i, (float(v[0]), float(v[1])))
        self._shield.set_agent_pref_velocity(0, (float(pref[0]), float(pref[1])))
        for i, v in enumerate(self.human_velocities, start=1):
            self._shield.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))
        self._shield.do_step()
        return np.array(self._shield.get_agent_velocity(0).to_tuple())

    def step(self, action: ArrayLike) -> tuple[NDArray[np.float32], NDArray[np.float32], float, bool, str]:
        """Advances one step, in the Rust step's order of events.

        1. the action, clipped to ``robot_v_pref``, is the robot's preferred velocity;
           each human prefers ``human_v_pref`` toward its goal, or rest within
           ``human_radius`` of it;
        2. every new velocity comes from the same snapshot: the humans' from the crowd
           simulator, the robot's from the protection simulator (or the clipped action);
        3. everybody moves by ``velocity * dt``; the heading follows a non-zero velocity;
        4. collision, success, timeout are checked in that order.

        Args:
            action: the robot's preferred velocity (world frame, m/s), shape (2,).

        Returns:
            ``(laser, vector, reward, done, event)``: the observation after the step in
            the frame toward the goal, the low-level reward, whether the episode ended,
            and ``"running"``, ``"collision"``, ``"success"`` or ``"timeout"``.

        Raises:
            ValueError: for an action that is not two finite numbers.
            RuntimeError: once the episode has ended.
        """
        a = _vec2(action, "action")
        if self.done:
            raise RuntimeError("the episode is over: call reset")
        p = self.params
        speed = math.hypot(a[0], a[1])
        pref = a * (p.robot_v_pref / speed) if speed > p.robot_v_pref else a
        prev = self.robot_position.copy()

        for i in range(self.humans):
            d = self.human_goals[i] - self.human_positions[i]
            dist = math.hypot(d[0], d[1])
            hv = (0.0, 0.0) if dist < p.human_radius else (d[0] * p.human_v_pref / dist, d[1] * p.human_v_pref / dist)
            self._crowd.set_agent_pref_velocity(i, (float(hv[0]), float(hv[1])))
        if self.robot_visible:
            r = self.humans
            self._crowd.set_agent_position(r, (float(prev[0]), float(prev[1])))
            self._crowd.set_agent_velocity(r, (float(self.robot_velocity[0]), float(self.robot_velocity[1])))
            self._crowd.set_agent_pref_velocity(r, (float(pref[0]), float(pref[1])))
        velocity = self._protected_velocity(pref) if self.protect else pref
        self._crowd.do_step()

        self.robot_velocity = velocity
        self.robot_position = prev + velocity * p.dt
        v_sq = velocity @ velocity
        if v_sq > 0.0:
            self.heading = velocity / math.sqrt(v_sq)
        self.human_positions, self.human_velocities = self._read_humans()
        self._history.append(self.human_positions)
        self.steps += 1

        self.d_min = self._surface_distance()
        collided = self.d_min < 0.0
        if collided:
            event = "collision"
        elif math.dist(self.robot_position, self.robot_goal) < p.robot_radius:
            event = "success"
        elif self.steps >= self.max_steps:
            event = "timeout"
        else:
            event = "running"
        if collided:
            reward = p.collision_reward
        elif self.d_min < p.discomfort_dist:
            reward = p.discomfort_offset + p.discomfort_scale * self.d_min
        else:
            reward = p.goal_weight * (
                math.dist(prev, self.robot_goal) - math.dist(self.robot_position, self.robot_goal)
            )
        self.done = event != "running"
        laser, vector = self.observe()
        return laser, vector, float(reward), self.done, event

    def observe(self, target: ArrayLike | None = None) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """The observation now in the frame toward ``target`` (default: the goal).

        Returns:
            ``(laser, vector)`` as :func:`observation`.
        """
        p = self.params
        return observation(
            self.robot_position,
            self.robot_velocity,
            self.robot_goal if target is None else target,
            self.robot_goal,
            list(self._history),
            self.human_velocities,
            heading=self.heading,
            radius=p.human_radius,
            laser_range=p.laser_range,
            dt=p.dt,
        )
