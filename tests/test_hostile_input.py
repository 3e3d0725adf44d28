"""Hostile input gets a named error or a finite, correct answer: never a panic, never a
scrambled array, never a NaN from a value the API accepted.

Every ``BatchSim`` keyword is pushed through extreme values, and every array argument
through orders, strides, dtypes and extreme finite values; ``hrlnav.sim.orca`` likewise.
A panic would surface as ``pyo3_runtime.PanicException``, which derives from
``BaseException``, so the ``pytest.raises((TypeError, ValueError, IndexError))`` below
does not swallow it.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hrlnav import BatchSim
from hrlnav.sim import CONFIG_FIELDS
from hrlnav.sim.orca import Simulator, compute_velocities

NAMED_ERRORS = (TypeError, ValueError, IndexError)

EXTREMES = [
    0,
    -0.0,
    5e-324,
    1e-300,
    0.5,
    3,
    1e300,
    -1e300,
    sys.float_info.max,
    float("nan"),
    float("inf"),
    -float("inf"),
    2**64,
    -1,
    True,
    "a",
    [1, 2],
]


def assert_finite_world(sim: BatchSim) -> None:
    """Steps ``sim`` with ordinary, huge and tiny actions and a far sub-goal, and checks
    that every number it hands back is finite (a human's only while it is in the world)."""
    obs = sim.reset()
    b = sim.num_envs
    actions = [np.ones((b, 2), np.float32), np.full((b, 2), 3e38, np.float32), np.full((b, 2), 1e-45, np.float32)]
    for a in actions:
        obs, reward, *_ = sim.step(a)
        state = sim.state()
        present = state["human_present"]
        for name, array in [*obs.items(), ("reward", reward), *state.items(), *sim.metrics().items()]:
            if name == "min_distance":  # +inf, the minimum over nothing, until a human is measured
                unmeasured = (sim.num_humans == 0) | (state["steps"] == 0) | ~present.any(axis=1)
                array = array[~unmeasured]
            if name.startswith("human_"):  # an absent human reads NaN
                array = array[present]
            if array.dtype.kind == "f":
                assert np.isfinite(array).all(), name
    try:
        sim.set_subgoals(np.full((b, 2), 1e200))
    except ValueError as e:
        assert "points" in str(e) or "subgoal" in str(e)
    else:
        obs, reward, *_ = sim.step(actions[0])
        assert np.isfinite(reward).all() and np.isfinite(obs["target"]).all()


def named(error: BaseException, name: str) -> bool:
    return name in str(error)


@pytest.mark.parametrize("field", CONFIG_FIELDS)
def test_every_world_field_takes_extremes_with_a_named_error_or_a_finite_world(field):
    for value in EXTREMES:
        try:
            sim = BatchSim("circle", 2, **{field: value})
        except NAMED_ERRORS as e:
            assert named(e, field) or (field == "orca_protection" and named(e, "protect")), (value, e)
            continue
        assert_finite_world(sim)


@pytest.mark.parametrize(
    "keyword", ["num_envs", "seed", "stream", "scene", "size", "humans", "robot_visible", "protect"]
)
def test_every_constructor_argument_takes_extremes_with_a_named_error(keyword):
    for value in [*EXTREMES, None, 10**9, 2**63]:
        args = {"scene": "circle", "num_envs": 2, keyword: value}
        if keyword in ("humans",) and value is None:
            continue  # None selects the scene's own count
        try:
            sim = BatchSim(args.pop("scene"), args.pop("num_envs"), **args)
        except NAMED_ERRORS as e:
            name = "orca_protection" if keyword == "protect" and "orca_protection" in str(e) else keyword
            assert named(e, name), (value, e)
            continue
        assert_finite_world(sim)


def twin_sims(b: int = 3) -> tuple[BatchSim, BatchSim]:
    a, c = BatchSim("circle", b, protect=False), BatchSim("circle", b, protect=False)
    a.reset(), c.reset()
    return a, c


def layouts(array: np.ndarray) -> list[np.ndarray]:
    """``array`` in C order, Fortran order, as a strided view and reversed twice over
    (negative strides): the same logical values in four memory layouts."""
    strided = np.zeros((array.shape[0], 2 * array.shape[1]), array.dtype)[:, ::2]
    strided[...] = array
    reversed_twice = np.ascontiguousarray(array[::-1, ::-1])[::-1, ::-1]
    return [np.ascontiguousarray(array), np.asfortranarray(array), strided, reversed_twice]


@pytest.mark.parametrize("method", ["step", "step_local", "set_subgoal_offsets", "set_subgoals", "observe"])
def test_array_arguments_are_read_by_logical_index_in_any_layout(method):
    values = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]])
    for dtype in (np.float16, np.float32, np.float64):
        for layout in layouts(values.astype(dtype)):
            reference, sim = twin_sims()
            expected_input = np.ascontiguousarray(layout, dtype=np.float64)
            if method == "step":
                reference.step(expected_input.astype(np.float32)), sim.step(layout)
            elif method == "step_local":
                reference.step(expected_input.astype(np.float32), local=True), sim.step(layout, local=True)
            elif method == "set_subgoal_offsets":
                reference.set_subgoal_offsets(expected_input.astype(np.float32)), sim.set_subgoal_offsets(layout)
            elif method == "set_subgoals":
                reference.set_subgoals(expected_input), sim.set_subgoals(layout)
            else:
                want, got = reference.observe(expected_input), sim.observe(layout)
                for key in want:
                    assert np.array_equal(want[key], got[key]), (dtype, key)
                continue
            for key, want in reference.state().items():
                assert np.array_equal(want, sim.state()[key]), (method, dtype, layout.flags, key)
            assert np.array_equal(reference._obs["laser"], sim._obs["laser"])


def test_a_fortran_ordered_action_moves_each_robot_by_its_own_row():
    actions = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]], np.float32).T  # (3, 2), Fortran order
    sim = BatchSim("circle", 3, protect=False)
    sim.reset()
    sim.step(actions)
    assert np.allclose(sim.state()["robot_vel"], [[0.1, 0.4], [0.2, 0.5], [0.3, 0.6]], atol=1e-7)


def test_masks_and_seeds_are_read_by_logical_index():
    mask = np.array([[True, False], [False, True], [True, True]])[:, 0]  # strided: True, False, True
    reference, sim = twin_sims()
    points = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    reference.set_subgoals(points, np.ascontiguousarray(mask)), sim.set_subgoals(points, mask)
    assert np.array_equal(reference.state()["subgoal"], sim.state()["subgoal"])
    seeds = np.array([[5, 0], [6, 0], [7, 0]], np.int64)[:, 0]
    sim.reset(seeds)
    assert sim.state()["seed"].tolist() == [5, 6, 7]


@pytest.mark.parametrize(
    "dtype_value, error",
    [
        (np.zeros((3, 2), np.int32), TypeError),
        (np.zeros((3, 2), bool), TypeError),
        (np.zeros((3, 2), object), TypeError),
        (np.zeros((3, 2), np.complex64), TypeError),
        (np.zeros((2, 3), np.float32), ValueError),
        (np.zeros((3, 2, 1), np.float32), ValueError),
        (np.zeros((0, 2), np.float32), ValueError),
    ],
)
def test_actions_of_the_wrong_kind_are_refused_naming_actions(dtype_value, error):
    sim = BatchSim("circle", 3)
    sim.reset()
    with pytest.raises(error, match="actions"):
        sim.step(dtype_value)


@pytest.mark.parametrize("value", [1e6, 1e30, 3e38, -3e38, 1e-45])
def test_extreme_finite_actions_keep_the_world_finite(value):
    sim = BatchSim("circle", 2)
    sim.reset()
    for _ in range(3):
        obs, reward, *_ = sim.step(np.full((2, 2), value, np.float32))
        assert np.isfinite(obs["laser"]).all() and np.isfinite(reward).all()
        assert (np.linalg.norm(sim.state()["robot_vel"], axis=1) <= 1.0 + 1e-9).all()


@pytest.mark.parametrize("value", [1e6, 1e30, 1e200, sys.float_info.max, -1e300])
@pytest.mark.parametrize("method", ["set_subgoals", "observe", "set_subgoal_offsets"])
def test_extreme_finite_points_get_a_named_error_or_a_finite_answer(method, value):
    sim = BatchSim("circle", 2)
    sim.reset()
    points = np.full((2, 2), value)
    try:
        if method == "set_subgoal_offsets":
            obs = sim.set_subgoal_offsets(np.clip(points, -3e38, 3e38).astype(np.float32))
        else:
            obs = getattr(sim, method)(points)
    except ValueError as e:
        assert {"points", "targets", "offsets", "subgoal", "target"} & set(str(e).replace(",", " ").split()), e
        return
    assert all(np.isfinite(a).all() for a in obs.values())
    _, reward, *_ = sim.step(np.zeros((2, 2), np.float32))
    assert np.isfinite(reward).all()


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(allow_nan=False, allow_infinity=False, width=32), min_size=4, max_size=4),
    st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=4, max_size=4),
)
def test_any_finite_actions_and_subgoals_give_finite_steps(actions, subgoals):
    sim = BatchSim("circle", 2)
    sim.reset()
    try:
        sim.set_subgoals(np.array(subgoals).reshape(2, 2))
    except ValueError as e:
        assert "points" in str(e) or "subgoal" in str(e)
    obs, reward, *_ = sim.step(np.array(actions, np.float32).reshape(2, 2))
    assert np.isfinite(obs["laser"]).all() and np.isfinite(obs["target"]).all() and np.isfinite(reward).all()


ORCA_KEYWORDS = [
    "neighbor_dist",
    "max_neighbors",
    "time_horizon",
    "time_horizon_obst",
    "radius",
    "max_speed",
    "responsibility",
    "safety_margin",
    "margin_scales_with_speed",
    "imminent_horizon",
]


@pytest.mark.parametrize("keyword", ["time_step", *ORCA_KEYWORDS])
def test_orca_simulator_keywords_take_extremes_with_a_named_error_or_a_finite_step(keyword):
    for value in EXTREMES:
        args = {"time_step": 0.25, keyword: value}
        try:
            sim = Simulator(args.pop("time_step"), **args)
            sim.add_agent((0.0, 0.0), (0.5, 0.0))
            sim.add_agent((1.0, 0.0), (-0.5, 0.0))
        except NAMED_ERRORS as e:
            assert named(e, keyword), (value, e)
            continue
        sim.set_pref_velocities([[1.0, 0.0], [-1.0, 0.0]])
        sim.step()
        assert np.isfinite(sim.positions()).all() and np.isfinite(sim.velocities()).all()


@pytest.mark.parametrize("scale", [1.0, 1e6, 1e160, 1e300])
def test_orca_velocities_and_positions_of_any_finite_size_get_a_named_error_or_a_finite_answer(scale):
    positions = np.array([[0.0, 0.0], [1.0, 0.0]]) * scale
    velocities = np.array([[1.0, 0.0], [-1.0, 0.0]]) * scale
    try:
        out = compute_velocities(positions, velocities, velocities, [0.3, 0.3], [1.0, 1.0], time_step=0.25)
    except ValueError as e:
        assert "position" in str(e) or "velocit" in str(e), e
    else:
        assert np.isfinite(out).all()
    sim = Simulator(0.25)
    sim.add_agent((0.0, 0.0)), sim.add_agent((1.0, 0.0))
    try:
        sim.set_positions(positions)
        sim.set_velocities(velocities)
        sim.set_pref_velocities(velocities)
    except ValueError as e:
        assert "position" in str(e) or "velocit" in str(e), e
    else:
        sim.step()
        assert np.isfinite(sim.positions()).all()


def test_orca_arrays_are_read_by_logical_index():
    positions = np.asfortranarray([[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]])
    velocities = np.zeros((3, 2))
    prefs = np.asfortranarray([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    want = compute_velocities(
        np.ascontiguousarray(positions), velocities, np.ascontiguousarray(prefs), [0.3] * 3, [1.0] * 3, time_step=0.25
    )
    got = compute_velocities(positions, velocities, prefs, np.array([0.3] * 6)[::2], [1.0] * 3, time_step=0.25)
    assert np.array_equal(want, got)


def test_the_vector_env_reads_fortran_ordered_actions_by_row():
    from hrlnav.sim.envs import NavVectorEnv

    envs = [NavVectorEnv("circle", 3, protect=False) for _ in range(2)]
    for env in envs:
        env.reset(seed=0)
    actions = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]], np.float32).T
    want = envs[0].step(np.ascontiguousarray(actions))[0]
    got = envs[1].step(actions)[0]
    for key in want:
        assert np.array_equal(want[key], got[key]), key
