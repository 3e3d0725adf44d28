"""The Python face of ORCA: shapes, defaults, errors that name the argument."""

import numpy as np
import pytest

from hrlnav.sim.orca import Simulator, compute_velocities


def two_agents() -> Simulator:
    sim = Simulator(0.25)
    sim.add_agent((-2.0, 0.05))
    sim.add_agent((2.0, 0.0))
    return sim


def test_arrays_come_back_as_float64_n_by_2():
    sim = two_agents()
    assert sim.positions().dtype == np.float64 and sim.positions().shape == (2, 2)
    assert sim.velocities().shape == (2, 2) and len(sim) == sim.num_agents == 2


def test_an_agent_alone_walks_at_its_preferred_velocity():
    sim = Simulator(0.25)
    sim.add_agent((0.0, 0.0))
    sim.set_pref_velocities([[0.6, -0.8]])
    sim.step()
    np.testing.assert_allclose(sim.velocities(), [[0.6, -0.8]])
    np.testing.assert_allclose(sim.positions(), [[0.15, -0.2]])
    assert sim.global_time == pytest.approx(0.25)


def test_speed_is_clipped_to_max_speed_per_agent():
    sim = Simulator(0.25, max_speed=2.0)
    sim.add_agent((0.0, 0.0))
    sim.add_agent((50.0, 0.0), max_speed=0.5)
    sim.set_pref_velocities([[3.0, 0.0], [3.0, 0.0]])
    sim.step()
    np.testing.assert_allclose(np.linalg.norm(sim.velocities(), axis=1), [2.0, 0.5])


def test_head_on_agents_pass_without_touching():
    sim = two_agents()
    for _ in range(40):
        p = sim.positions()
        sim.set_pref_velocities([np.sign(2 - p[0, 0]) * np.array([1.0, 0]), np.sign(-2 - p[1, 0]) * np.array([1.0, 0])])
        sim.step()
        p = sim.positions()
        assert np.linalg.norm(p[0] - p[1]) >= 0.6 - 1e-9
    assert sim.positions()[0, 0] > 1.5 and sim.positions()[1, 0] < -1.5


def test_set_positions_and_velocities_round_trip():
    sim = two_agents()
    sim.set_positions([[1.0, 2.0], [3.0, 4.0]])
    sim.set_velocities([[0.1, 0.2], [0.3, 0.4]])
    np.testing.assert_array_equal(sim.positions(), [[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(sim.velocities(), [[0.1, 0.2], [0.3, 0.4]])


def test_compute_velocities_equals_one_simulator_step():
    rng = np.random.default_rng(3)
    pos = rng.uniform(-3, 3, size=(12, 2))
    vel = rng.uniform(-0.5, 0.5, size=(12, 2))
    pref = rng.uniform(-1, 1, size=(12, 2))
    sim = Simulator(0.25)
    for p, v in zip(pos, vel):
        sim.add_agent(p, v)
    sim.set_pref_velocities(pref)
    sim.step()
    out = compute_velocities(pos, vel, pref, np.full(12, 0.3), np.ones(12), time_step=0.25)
    np.testing.assert_array_equal(out, sim.velocities())


def test_full_responsibility_avoids_twice_as_hard_as_half():
    # On a collision course with velocity = preferred velocity, the single ORCA line
    # passes through v + responsibility * u and the answer is that point.
    v = np.array([[0.8, 0.0], [-0.8, 0.0]])
    args = ([[0.0, 0.0], [2.0, 0.1]], v, v, [0.3, 0.3], [1.0, 1.0])
    half = compute_velocities(*args, time_step=0.25, responsibility=0.5)
    full = compute_velocities(*args, time_step=0.25, responsibility=1.0)
    assert np.linalg.norm(half - v) > 0.01
    np.testing.assert_allclose(full - v, 2 * (half - v), atol=1e-12)


def test_obstacles_keep_agents_out():
    sim = Simulator(0.25)
    sim.add_obstacle([[1.0, -1.0], [3.0, -1.0], [3.0, 1.0], [1.0, 1.0]])
    sim.process_obstacles()
    sim.add_agent((-2.0, 0.0))
    for _ in range(40):
        sim.set_pref_velocities([[1.0, 0.0]])
        sim.step()
    assert sim.positions()[0, 0] <= 0.7 + 1e-6


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda s: s.set_pref_velocities([[1.0, 0.0]]), "pref_velocities must have shape (2, 2)"),
        (lambda s: s.set_pref_velocities(np.zeros((2, 3))), "got (2, 3)"),
        (lambda s: s.set_positions([[np.nan, 0.0], [0.0, 0.0]]), "positions must be finite"),
        (lambda s: s.set_velocities([[np.inf, 0.0], [0.0, 0.0]]), "velocities must be finite"),
        (lambda s: s.set_pref_velocities([["a", "b"], ["c", "d"]]), "pref_velocities must be an array of numbers"),
        (lambda s: s.add_agent((0.0, 0.0, 0.0)), "position must have shape (2,)"),
        (lambda s: s.add_agent((0.0, 0.0), radius=-0.1), "radius must be finite and >= 0"),
        (lambda s: s.add_agent((0.0, 0.0), responsibility=0.0), "responsibility must be in (0, 1]"),
        (lambda s: s.add_obstacle([[0.0, 0.0]]), "at least 2 vertices"),
        (lambda s: s.add_obstacle([[0.0, 0.0], [0.0, 0.0]]), "coincide"),
    ],
)
def test_bad_input_raises_value_error_naming_it(call, fragment):
    with pytest.raises(ValueError) as info:
        call(two_agents())
    assert fragment in str(info.value)


@pytest.mark.parametrize("time_step", [0.0, -0.25, float("nan")])
def test_bad_time_step_is_refused(time_step):
    with pytest.raises(ValueError, match="time_step"):
        Simulator(time_step)
    with pytest.raises(ValueError, match="time_step"):
        compute_velocities([[0, 0]], [[0, 0]], [[0, 0]], [0.3], [1.0], time_step=time_step)


def test_compute_velocities_checks_every_array_against_the_first():
    with pytest.raises(ValueError, match=r"radii must have shape \(2,\)"):
        compute_velocities([[0, 0], [1, 0]], [[0, 0], [0, 0]], [[0, 0], [0, 0]], [0.3], [1.0, 1.0], time_step=0.25)


def test_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="colour"):
        Simulator(0.25).add_agent((0.0, 0.0), colour="red")


def test_a_safety_margin_is_kept_by_its_agent_alone():
    def closest(margin):
        sim = Simulator(0.25)
        mover = sim.add_agent((-3.0, 0.0), responsibility=1.0, safety_margin=margin)
        sim.add_agent((0.0, 0.1))
        gaps = []
        for _ in range(40):
            sim.set_pref_velocities([[1.0, 0.0], [0.0, 0.0]])
            sim.step()
            gaps.append(np.linalg.norm(sim.positions()[mover] - sim.positions()[1]))
        return min(gaps)

    assert closest(0.0) < 0.7 <= 0.85 - 1e-9 <= closest(0.25)
    with pytest.raises(ValueError, match="safety_margin"):
        Simulator(0.25, safety_margin=-0.1)


def test_a_margin_scaled_by_speed_leaves_a_gap_between_standing_agents_open():
    def progress(scaled):
        sim = Simulator(0.25)
        sim.add_agent((-3.0, 0.0), responsibility=1.0, safety_margin=0.4, margin_scales_with_speed=scaled)
        sim.add_agent((0.0, -0.7))
        sim.add_agent((0.0, 0.7))
        for _ in range(60):
            sim.set_pref_velocities([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
            sim.step()
        return sim.positions()[0, 0]

    assert progress(False) < 0.0 < 2.0 < progress(True)


def test_an_imminent_horizon_keeps_a_chased_agent_off_a_standing_one():
    # A chaser at full speed 2 m behind pushes the mover on, a walker beside it blocks
    # the dodge, and an agent stands 0.1 m ahead: plain ORCA trades them off alike.
    def clearance_after_one_step(imminent_horizon):
        sim = Simulator(0.25)
        sim.add_agent(
            (0.0, 0.0),
            (1.0, 0.0),
            responsibility=1.0,
            safety_margin=0.4,
            margin_scales_with_speed=True,
            imminent_horizon=imminent_horizon,
        )
        sim.add_agent((0.7, 0.0))
        sim.add_agent((-2.0, -0.2), (1.0, 0.0))
        sim.add_agent((0.1, 0.9), (1.0, 0.0))
        sim.set_pref_velocities([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
        sim.step()
        return np.linalg.norm(sim.positions()[0] - [0.7, 0.0]) - 0.6

    assert clearance_after_one_step(0.0) < 0.0 < clearance_after_one_step(0.5)
    with pytest.raises(ValueError, match="imminent_horizon"):
        Simulator(0.25, imminent_horizon=-1.0)
