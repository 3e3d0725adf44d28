"""``oracle``: a planner that knows the crowd's future (``BatchSim.human_futures``) and
searches space and time for the quickest path to the goal that no human touches at any
step. An upper reference of what a world allows, not a method: no robot knows the
future. It fails only where its lattice holds no such path, so its success rate is a
floor under the world's ceiling (a lattice a whole number of times finer finds every path
this one does)."""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np

from hrlnav.baselines.common import UNGUARDED
from hrlnav.baselines.value.policy import to_local
from hrlnav.sim.batch import BatchSim

#: The world settings under which the crowd's future depends on the robot, so that no
#: oracle can plan (``BatchSim.human_futures`` refuses them), and why.
FUTURE_DEPENDS_ON_ROBOT = {
    "robot_visible": "the humans see the robot",
    "robot_seen_share": "some humans see the robot",
    "human_entry_share": "entering humans wait for the robot to clear their entry",
}


def unplannable(world: dict) -> list[str]:
    """Why no oracle can plan in a world of these ``BatchSim`` settings (none: it can)."""
    return [why for key, why in FUTURE_DEPENDS_ON_ROBOT.items() if world.get(key)]


def lattice_moves(cells_per_step: int) -> np.ndarray:
    """The lattice offsets (M, 2) of one step, ``(a, b)`` with ``a² + b² <= k²`` for ``k =
    cells_per_step``: every move no longer than a step at full speed, standing included."""
    k = cells_per_step
    a, b = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
    keep = a**2 + b**2 <= k**2
    return np.stack([a[keep], b[keep]], axis=1)


def wall_clearance(x: np.ndarray, y: np.ndarray, polygons: Sequence[np.ndarray]) -> np.ndarray:
    """Each point's distance to the nearest polygon edge, 0 inside a polygon: the
    world's ``clearance``, which a robot centre must keep above its radius."""
    nearest = np.full(x.shape, np.inf)
    inside = np.zeros(x.shape, bool)
    for ring in polygons:
        for a, b in zip(ring, np.roll(ring, -1, axis=0)):
            ab = b - a
            t = np.clip(((x - a[0]) * ab[0] + (y - a[1]) * ab[1]) / (ab @ ab), 0.0, 1.0)
            nearest = np.minimum(nearest, np.hypot(x - a[0] - t * ab[0], y - a[1] - t * ab[1]))
            # Even-odd rule: a ray toward +x crosses this edge.
            crosses = (a[1] > y) != (b[1] > y)
            with np.errstate(divide="ignore", invalid="ignore"):
                at = a[0] + (y - a[1]) * ab[0] / ab[1]
            inside ^= crosses & (x < at)
    return np.where(inside, 0.0, nearest)


def plan_path(
    start: np.ndarray,
    goal: np.ndarray,
    futures: np.ndarray,
    human_radii: np.ndarray,
    *,
    robot_radius: float,
    step_length: float,
    cells_per_step: int = 3,
    margin: float = 0.01,
    pad: float = 2.0,
    walls: Sequence[np.ndarray] = (),
) -> tuple[np.ndarray, bool]:
    """The quickest path from ``start`` to within ``robot_radius - margin`` of ``goal``.

    Breadth-first over time on a square lattice anchored at ``start``, ``step_length /
    cells_per_step`` apart, within ``pad`` of the box around start and goal: the
    reachable set after step ``t`` is the last one grown by every move, less the points
    that some human (``futures[t - 1]``, (T, N, 2), NaN for one not in the world) would
    touch, or that lie within ``robot_radius`` of a wall (``walls``, polygons (K, 2)),
    with ``margin`` to spare. A move between two clear points cannot cross a wall: it is
    shorter than twice their clearance.

    Returns:
        ``(points, reached)``: the lattice points (K + 1, 2) after steps 0 .. K, the start
        first, and whether the last reaches the goal. When no path reaches it within the
        T steps, the path leads to the reachable point nearest the goal (the earliest
        such), where the robot is to stand.
    """
    h = step_length / cells_per_step
    lo = np.minimum(start, goal) - pad
    hi = np.maximum(start, goal) + pad
    first = np.floor((lo - start) / h).astype(int)  # lattice index of the box's corner
    shape = tuple(np.ceil((hi - start) / h).astype(int) - first + 1)
    axes = [start[d] + h * (first[d] + np.arange(shape[d])) for d in range(2)]
    x, y = np.meshgrid(axes[0], axes[1], indexing="ij")
    to_goal = np.hypot(x - goal[0], y - goal[1])
    at_goal = to_goal < robot_radius - margin
    open_floor = wall_clearance(x, y, walls) >= robot_radius + margin
    moves = lattice_moves(cells_per_step)
    k = cells_per_step

    origin = tuple(-first)
    reach = np.zeros(shape, bool)
    reach[origin] = True
    layers = [reach]
    best = (float(to_goal[origin]), 0, origin)
    for t, humans in enumerate(futures, start=1):
        grown = np.zeros(shape, bool)
        padded = np.pad(layers[-1], k)
        for a, b in moves:
            grown |= padded[k + a : k + a + shape[0], k + b : k + b + shape[1]]
        grown &= open_floor
        here = ~np.isnan(humans[:, 0])
        clear = (human_radii[here] + robot_radius + margin) ** 2
        for (hx, hy), c in zip(humans[here], clear):
            grown &= (x - hx) ** 2 + (y - hy) ** 2 >= c
        layers.append(grown)
        if not grown.any():
            break
        nearest = np.where(grown, to_goal, np.inf)
        cell = np.unravel_index(np.argmin(nearest), shape)
        if nearest[cell] < best[0]:
            best = (float(nearest[cell]), t, cell)
        if (grown & at_goal).any():
            break
    _, last, cell = best
    path = [cell]
    for t in range(last - 1, -1, -1):
        for a, b in moves:
            prev = (cell[0] - a, cell[1] - b)
            if 0 <= prev[0] < shape[0] and 0 <= prev[1] < shape[1] and layers[t][prev]:
                cell = prev
                break
        path.append(cell)
    index = np.array(path[::-1])
    points = np.stack([axes[0][index[:, 0]], axes[1][index[:, 1]]], axis=1)
    return points, bool(at_goal[path[0]])


class OraclePolicy:
    """Follows each episode's ``plan_path``, planned at its first step from the world's
    own future of the crowd, without a guard (the plan already keeps clear). Only for
    worlds where no human reacts to the robot (``BatchSim.human_futures`` refuses the
    others)."""

    name = "oracle"

    def __init__(self, cells_per_step: int = 3, margin: float = 0.01):
        if not (isinstance(cells_per_step, int) and cells_per_step >= 1):
            raise ValueError(f"cells_per_step must be an int >= 1, got {cells_per_step!r}")
        if not (isinstance(margin, (int, float)) and 0 <= margin < 0.3):
            raise ValueError(f"margin must be in [0, 0.3) m, got {margin!r}")
        self.cells_per_step, self.margin = cells_per_step, float(margin)
        self.guard = UNGUARDED
        # Each env's plan: (its episode's seed, the step it was planned at, the points).
        # A seed names an episode only within one batch, so another batch starts afresh.
        self._plans: dict[int, tuple[int, int, np.ndarray]] = {}
        self._sim: weakref.ref[BatchSim] | None = None

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        pass

    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        if sim.config["orca_protection"]:
            raise ValueError("the oracle's plan keeps its own distance: run it without a guard (protect=False)")
        state = sim.state()
        plans = self.plans(sim, state)
        dt, v_pref = float(sim.config["dt"]), float(sim.config["robot_v_pref"])
        velocity = np.zeros((sim.num_envs, 2))
        for i, points in enumerate(plans):
            k = int(state["steps"][i]) + 1
            if k < len(points):
                # Aim at the next lattice point from where the robot is, which takes up the
                # float32 rounding of the actions.
                v = (points[k] - state["robot_pos"][i]) / dt
                velocity[i] = v * min(1.0, v_pref / max(float(np.linalg.norm(v)), 1e-12))
        return to_local(velocity, state["robot_pos"], state["subgoal"])

    def plans(self, sim: BatchSim, state: dict[str, np.ndarray]) -> list[np.ndarray]:
        """Each env's plan for its episode (``state`` is ``sim.state()``), indexed by the
        episode's steps (point k is where step k ends), planned where an episode has none."""
        if self._sim is None or self._sim() is not sim:
            self._plans, self._sim = {}, weakref.ref(sim)
        stale = [i for i in range(sim.num_envs) if not self._holds_plan(i, state)]
        if stale:
            self._plan(sim, state, stale)
        return [self._plans[i][2] for i in range(sim.num_envs)]

    def _holds_plan(self, env: int, state: dict[str, np.ndarray]) -> bool:
        seed, planned_at, _ = self._plans.get(env, (-1, 0, None))
        return seed == state["seed"][env] and planned_at <= state["steps"][env]

    def _plan(self, sim: BatchSim, state: dict[str, np.ndarray], envs: list[int]) -> None:
        remaining = sim.max_steps - int(min(state["steps"][i] for i in envs))
        futures = sim.human_futures(remaining)
        step_length = float(sim.config["robot_v_pref"]) * float(sim.config["dt"])
        for i in envs:
            ahead = sim.max_steps - int(state["steps"][i])
            points, _ = plan_path(
                state["robot_pos"][i],
                state["robot_goal"][i],
                futures[i, :ahead],
                state["human_radius"][i],
                robot_radius=float(sim.config["robot_radius"]),
                step_length=step_length,
                cells_per_step=self.cells_per_step,
                margin=self.margin,
                walls=sim.obstacles,
            )
            # Indexed by the episode's steps: point k is where step k ends.
            offset = int(state["steps"][i])
            points = np.concatenate([np.repeat(points[:1], offset, 0), points])
            self._plans[i] = (int(state["seed"][i]), offset, points)
