"""The crowd's future (``BatchSim.human_futures``) and the oracle that plans with it: the
future is what the crowd then does, the plan never touches a human, and worlds where
the future depends on the robot are refused."""

import numpy as np
import pytest

from hrlnav import BatchSim
from hrlnav.baselines.common import UNGUARDED
from hrlnav.baselines.oracle import (
    FUTURE_DEPENDS_ON_ROBOT,
    OraclePolicy,
    lattice_moves,
    plan_path,
    unplannable,
    wall_clearance,
)
from hrlnav.evaluation.evaluate import evaluate
from hrlnav.policies import shipped_policy

STEP = 0.25  # m: a full-speed step, v_pref * dt
R = 0.3


def test_the_future_is_what_the_crowd_does_whatever_the_robot_does():
    sim = BatchSim("circle", 3, humans=10, human_regoal=True, seed=4)
    sim.reset()
    future = sim.human_futures(30)
    assert future.shape == (3, 30, 10, 2)
    rng = np.random.default_rng(0)
    for k in range(30):
        sim.step(rng.uniform(-1, 1, (3, 2)).astype(np.float32))
        state = sim.state()
        live = state["steps"] == k + 1  # an env whose episode ended (a collision) stops here
        assert np.array_equal(state["human_pos"][live], future[live, k]), f"step {k}"


#: A value that turns each setting of ``FUTURE_DEPENDS_ON_ROBOT`` on.
TURNED_ON = {"robot_visible": True, "robot_seen_share": 0.5, "human_entry_share": 0.5}


@pytest.mark.parametrize("field", sorted(FUTURE_DEPENDS_ON_ROBOT))
def test_a_future_that_depends_on_the_robot_is_refused_by_name(field):
    sim = BatchSim("circle", 1, humans=10, **{field: TURNED_ON[field]})
    sim.reset()
    with pytest.raises(ValueError, match=f"{field} must be .*depends on the robot"):
        sim.human_futures(5)


def test_a_world_is_unplannable_exactly_where_some_setting_makes_its_future_depend_on_the_robot():
    assert unplannable({"humans": 20, "human_regoal": True}) == []
    assert unplannable({"human_entry_share": 0.0}) == []
    assert unplannable({"human_entry_share": 0.5}) == [FUTURE_DEPENDS_ON_ROBOT["human_entry_share"]]


def test_steps_past_the_episode_or_not_an_int_are_refused():
    sim = BatchSim("circle", 1)
    sim.reset()
    assert sim.max_steps == 100  # 25 s of 0.25 s steps
    assert sim.human_futures(sim.max_steps).shape == (1, 100, 5, 2)
    with pytest.raises(ValueError, match="steps must be at most the episode's max_steps"):
        sim.human_futures(101)
    with pytest.raises(ValueError, match="steps must be >= 0, got -1"):
        sim.human_futures(-1)
    with pytest.raises(TypeError, match="steps must be an int"):
        sim.human_futures(2.5)  # type: ignore[arg-type]


def test_moves_are_every_lattice_step_no_longer_than_full_speed():
    moves = lattice_moves(3)
    assert len(moves) == 29 and [0, 0] in moves.tolist() and [3, 0] in moves.tolist()
    assert (np.hypot(*moves.T) <= 3).all() and [2, 3] not in moves.tolist()


def test_on_an_empty_floor_the_plan_goes_straight_at_full_speed():
    start, goal = np.array([0.0, -4.0]), np.array([0.0, 4.0])
    points, reached = plan_path(start, goal, np.zeros((100, 0, 2)), np.zeros(0), robot_radius=R, step_length=STEP)
    assert reached
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert np.allclose(steps, STEP) and len(steps) == 31  # 8 m less the 0.3 m radius, 0.25 m a step
    assert np.linalg.norm(points[-1] - goal) < R


def test_the_plan_keeps_clear_of_a_human_on_the_straight_line():
    start, goal = np.array([0.0, -4.0]), np.array([0.0, 4.0])
    futures = np.zeros((100, 1, 2))  # one human standing at the centre
    points, reached = plan_path(start, goal, futures, np.array([0.3]), robot_radius=R, step_length=STEP, margin=0.05)
    assert reached
    assert (np.linalg.norm(points[1:], axis=1) >= 0.65).all(), "every point after the start keeps 0.6 m + margin"


def test_with_no_way_through_it_stands_nearest_the_goal_and_says_so():
    start, goal = np.array([0.0, 0.0]), np.array([0.0, 3.0])
    # A ring of humans that closes round the robot: no point it can reach is clear.
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1) * 0.9
    futures = np.repeat(ring[None], 20, axis=0)
    points, reached = plan_path(start, goal, futures, np.full(24, 0.3), robot_radius=R, step_length=STEP)
    assert not reached
    assert (np.linalg.norm(points, axis=1) < 0.9).all(), "it stays inside the ring"
    assert points[-1][1] >= points[0][1], "at the reachable point nearest the goal"


def test_the_oracle_clears_circle_with_twenty_humans():
    report = evaluate(OraclePolicy(), "circle", humans=20, episodes=12, num_envs=6)
    assert [e.outcome for e in report.episodes] == ["success"] * 12
    assert min(e.min_distance for e in report.episodes) >= 0.01 - 1e-6, "the plan's margin holds"


def test_each_plan_starts_where_its_episode_does_and_ends_at_its_goal():
    sim = BatchSim("circle", 3, humans=10, **UNGUARDED.sim_settings())
    sim.reset()
    state = sim.state()
    policy = OraclePolicy()
    plans = policy.plans(sim, state)
    for i, points in enumerate(plans):
        assert np.array_equal(points[0], state["robot_pos"][i]), "point k is where step k ends: 0, the start"
        assert np.linalg.norm(points[-1] - state["robot_goal"][i]) < R
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        assert steps.max() <= STEP + 1e-9, "no step is faster than v_pref"
    assert all(a is b for a, b in zip(plans, policy.plans(sim, state))), "planned once an episode"


def test_a_fresh_batch_gets_fresh_plans_though_its_seeds_are_the_same():
    policy = OraclePolicy()
    circle = BatchSim("circle", 2, humans=20, **UNGUARDED.sim_settings())
    policy.act(circle, circle.reset())
    square = BatchSim("square", 2, humans=20, **UNGUARDED.sim_settings())
    obs = square.reset()
    assert np.array_equal(policy.act(square, obs), OraclePolicy().act(square, obs))


def test_walls_are_kept_at_the_robots_radius_inside_and_out():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    x, y = np.array([0.5, 0.5, 1.5, 2.0, 0.1]), np.array([0.5, 1.3, 1.0, 2.0, 0.5])
    got = wall_clearance(x, y, [square])
    assert np.allclose(got, [0.0, 0.3, 0.5, np.sqrt(2), 0.0]), "inside reads 0; outside, the nearest edge or corner"


def test_the_oracle_threads_the_doorway_without_touching_the_wall():
    report = evaluate(OraclePolicy(), "doorway", humans=0, episodes=6, num_envs=6)
    assert [e.outcome for e in report.episodes] == ["success"] * 6


def test_worlds_it_cannot_plan_are_refused():
    policy = OraclePolicy()
    guarded = BatchSim("circle", 1)
    with pytest.raises(ValueError, match="without a guard"):
        policy.act(guarded, guarded.reset())
    seen = BatchSim("circle", 1, robot_visible=True, **UNGUARDED.sim_settings())
    with pytest.raises(ValueError, match="robot_visible must be false"):
        policy.act(seen, seen.reset())
    with pytest.raises(ValueError, match="cells_per_step"):
        OraclePolicy(cells_per_step=0)


def test_oracle_is_a_shipped_policy_name():
    assert isinstance(shipped_policy("oracle", "square"), OraclePolicy)
