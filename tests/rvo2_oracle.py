"""RVO2 (the C++ library, through the ``pyrvo`` wheel) and hrlnav's ORCA on the same state.

RVO2 computes in float32, so every state handed to both is first rounded to float32:
then both start from exactly the same numbers and differ only in their arithmetic.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hrlnav.sim.orca import Simulator

pyrvo = None
try:  # The oracle is optional for users, required in CI (see .ci/run).
    import pyrvo  # type: ignore[no-redef]
except ImportError:  # pragma: no cover
    pass

DT = 0.25
PARAMS = dict(neighbor_dist=10.0, max_neighbors=10, time_horizon=5.0, time_horizon_obst=5.0, radius=0.3, max_speed=1.0)


@dataclasses.dataclass
class Scene:
    """Agents' state and obstacle polygons (counter-clockwise), all float32-exact."""

    positions: np.ndarray
    velocities: np.ndarray
    prefs: np.ndarray
    obstacles: list[np.ndarray]


def f32(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def random_scene(rng: np.random.Generator, *, with_obstacles: bool, allow_overlap: bool = False) -> Scene:
    """Agents scattered in a box, apart unless ``allow_overlap`` (RVO2 has a branch for
    overlapping agents), random velocities and preferred velocities, optionally a few
    boxes they stand outside."""
    n = int(rng.integers(2, 40))
    half = rng.uniform(2.0, 8.0)
    obstacles = []
    if with_obstacles:
        for _ in range(int(rng.integers(1, 4))):
            c = rng.uniform(-half, half, size=2)
            w, h = rng.uniform(0.3, 2.0, size=2)
            obstacles.append(f32(c + np.array([[-w, -h], [w, -h], [w, h], [-w, h]])))
    positions = []
    for _ in range(50 * n):  # bounded: a crowded box simply holds fewer agents
        if len(positions) == n:
            break
        p = rng.uniform(-half, half, size=2)
        inside = any(np.all(np.abs(p - o.mean(axis=0)) < (o.max(axis=0) - o.min(axis=0)) / 2 + 0.3) for o in obstacles)
        touching = not allow_overlap and any(np.linalg.norm(p - q) < 0.6 for q in positions)
        if not inside and not touching:
            positions.append(p)
    n = len(positions)
    speed = rng.uniform(0, 1.0, size=(n, 1))
    angle = rng.uniform(0, 2 * np.pi, size=(n, 1))
    velocities = speed * np.hstack([np.cos(angle), np.sin(angle)])
    prefs = rng.uniform(-1.2, 1.2, size=(n, 2))
    return Scene(f32(positions), f32(velocities), f32(prefs), obstacles)


def rvo2_simulator(scene: Scene):
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(DT)
    sim.set_agent_defaults(
        PARAMS["neighbor_dist"],
        PARAMS["max_neighbors"],
        PARAMS["time_horizon"],
        PARAMS["time_horizon_obst"],
        PARAMS["radius"],
        PARAMS["max_speed"],
    )
    for p, v in zip(scene.positions, scene.velocities):
        i = sim.add_agent(tuple(p))
        sim.set_agent_velocity(i, tuple(v))
    for o in scene.obstacles:
        sim.add_obstacle([tuple(v) for v in o])
    sim.process_obstacles()
    return sim


def rvo2_state(sim) -> tuple[np.ndarray, np.ndarray]:
    n = sim.get_num_agents()
    pos = np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])
    vel = np.array([sim.get_agent_velocity(i).to_tuple() for i in range(n)])
    return pos, vel


def rvo2_step(sim, prefs: np.ndarray) -> None:
    for i, v in enumerate(prefs):
        sim.set_agent_pref_velocity(i, tuple(v))
    sim.do_step()


def ours_simulator(scene: Scene, positions=None, velocities=None) -> Simulator:
    sim = Simulator(DT, **PARAMS)
    pos = scene.positions if positions is None else positions
    vel = scene.velocities if velocities is None else velocities
    for p, v in zip(pos, vel):
        sim.add_agent(p, v)
    for o in scene.obstacles:
        sim.add_obstacle(o)
    sim.process_obstacles()
    return sim


def ours_one_step(scene: Scene, positions=None, velocities=None, prefs=None) -> np.ndarray:
    sim = ours_simulator(scene, positions, velocities)
    sim.set_pref_velocities(scene.prefs if prefs is None else prefs)
    sim.step()
    return sim.velocities()


def is_near_tie(scene: Scene, agent: int, tolerance: float = 1e-4, eps: float = 2e-6, tries: int = 8) -> bool:
    """Whether agent's answer is discontinuous at this state: nudging the inputs by
    float32-rounding-sized amounts (``eps`` m or m/s) moves our own answer by more than
    ``tolerance``. A neighbour at the edge of ``neighbor_dist``, two neighbours equally far
    at the ``max_neighbors`` cut, or a branch taken on a determinant near zero all show
    this way; RVO2's float32 rounding can fall on the other side of such a tie."""
    base = ours_one_step(scene)[agent]
    rng = np.random.default_rng(agent)
    for _ in range(tries):
        pos = scene.positions + rng.uniform(-eps, eps, size=scene.positions.shape)
        vel = scene.velocities + rng.uniform(-eps, eps, size=scene.velocities.shape)
        pref = scene.prefs + rng.uniform(-eps, eps, size=scene.prefs.shape)
        nudged = ours_one_step(scene, pos, vel, pref)[agent]
        if np.linalg.norm(nudged - base) > tolerance:
            return True
    return False


def _linear_programs(T):
    """RVO2's linear programs 1-3 transcribed to numpy scalars of type ``T``: in float32
    they round as RVO2 does, in float64 as we do. Only used to explain differences."""
    eps = T(1e-5)

    def det(x, y):
        return x[0] * y[1] - x[1] * y[0]

    def dot(x, y):
        return x[0] * y[0] + x[1] * y[1]

    def lp1(lines, no, r, opt, direction_opt):
        p, d = lines[no]
        dp = dot(p, d)
        disc = dp * dp + r * r - dot(p, p)
        if disc < 0:
            return None
        sd = np.sqrt(disc)
        t_left, t_right = -dp - sd, -dp + sd
        for i in range(no):
            pi, di = lines[i]
            den = det(d, di)
            num = det(di, (p[0] - pi[0], p[1] - pi[1]))
            if abs(den) <= eps:
                if num < 0:
                    return None
                continue
            t = num / den
            if den >= 0:
                t_right = min(t_right, t)
            else:
                t_left = max(t_left, t)
            if t_left > t_right:
                return None
        if direction_opt:
            t = t_right if dot(opt, d) > 0 else t_left
        else:
            t = min(max(dot(d, (opt[0] - p[0], opt[1] - p[1])), t_left), t_right)
        return (p[0] + t * d[0], p[1] + t * d[1])

    def lp2(lines, r, opt, direction_opt):
        if direction_opt:
            res = (opt[0] * r, opt[1] * r)
        elif dot(opt, opt) > r * r:
            inv = T(1) / np.sqrt(dot(opt, opt))  # RVO2 divides as v * (1 / s)
            res = (opt[0] * inv * r, opt[1] * inv * r)
        else:
            res = opt
        for i, (p, d) in enumerate(lines):
            if det(d, (p[0] - res[0], p[1] - res[1])) > 0:
                new = lp1(lines, i, r, opt, direction_opt)
                if new is None:
                    return i, res
                res = new
        return len(lines), res

    def lp3(lines, num_obst, begin, r, res):
        distance = T(0)
        for i in range(begin, len(lines)):
            pi, di = lines[i]
            if det(di, (pi[0] - res[0], pi[1] - res[1])) > distance:
                projected = list(lines[:num_obst])
                for j in range(num_obst, i):
                    pj, dj = lines[j]
                    determinant = det(di, dj)
                    if abs(determinant) <= eps:
                        if dot(di, dj) > 0:
                            continue
                        point = (T(0.5) * (pi[0] + pj[0]), T(0.5) * (pi[1] + pj[1]))
                    else:
                        s = det(dj, (pi[0] - pj[0], pi[1] - pj[1])) / determinant
                        point = (pi[0] + s * di[0], pi[1] + s * di[1])
                    dd = (dj[0] - di[0], dj[1] - di[1])
                    inv = T(1) / np.sqrt(dot(dd, dd))
                    projected.append((point, (dd[0] * inv, dd[1] * inv)))
                fail, candidate = lp2(projected, r, (-di[1], di[0]), True)
                if fail >= len(projected):
                    res = candidate
                distance = det(di, (pi[0] - res[0], pi[1] - res[1]))
        return res

    def solve(lines, num_obst, pref, max_speed):
        lines = [((T(p[0]), T(p[1])), (T(d[0]), T(d[1]))) for p, d in lines]
        r = T(max_speed)
        fail, res = lp2(lines, r, (T(pref[0]), T(pref[1])), False)
        if fail < len(lines):
            res = lp3(lines, num_obst, fail, r, res)
        return np.array(res, dtype=np.float64)

    return solve


solve_float32 = _linear_programs(np.float32)
solve_float64 = _linear_programs(np.float64)


def rvo2_lines(sim, agent: int) -> tuple[list, int]:
    """The ORCA lines RVO2 built for ``agent`` in its last step, as (point, direction)
    pairs, and how many of them (the first ones) come from obstacles."""
    count = sim.get_agent_num_orca_lines(agent)
    lines = []
    for k in range(count):
        direction, point = sim.get_agent_orca_line(agent, k)
        lines.append((point, direction))
    return lines, count - sim.get_agent_num_agent_neighbors(agent)


def explained_by_float32_programs(
    sim, scene: Scene, agent: int, ours: np.ndarray, theirs: np.ndarray, tolerance: float = 1e-4
) -> bool:
    """Whether the gap is RVO2's float32 rounding inside the linear programs: on RVO2's
    own lines, the programs solved in float64 give our answer and solved in float32 give
    RVO2's. (Linear program 3 can amplify rounding by orders of magnitude when the lines
    it projects are nearly parallel.)"""
    lines, num_obst = rvo2_lines(sim, agent)
    pref = scene.prefs[agent]
    in64 = solve_float64(lines, num_obst, pref, PARAMS["max_speed"])
    in32 = solve_float32(lines, num_obst, pref, PARAMS["max_speed"])
    return bool(np.linalg.norm(in64 - ours) <= tolerance and np.linalg.norm(in32 - theirs) <= tolerance)
