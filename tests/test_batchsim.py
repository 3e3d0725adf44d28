"""``hrlnav.BatchSim``: shapes, frames, autoreset, determinism and errors."""

import subprocess
import sys

import numpy as np
import pytest

from hrlnav import BatchSim


def toward_goal(sim: BatchSim) -> np.ndarray:
    s = sim.state()
    return (s["robot_goal"] - s["robot_pos"]).astype(np.float32)


def run(sim: BatchSim, steps: int) -> list[tuple]:
    """Steps with a deterministic but varied rule; returns every output, copied."""
    sim.reset()
    out = []
    for k in range(steps):
        a = toward_goal(sim)
        a[:, 0] += np.float32(0.3 * np.sin(k))
        obs, r, te, tr, info = sim.step(a)
        out.append(
            (
                obs["laser"].copy(),
                obs["target"].copy(),
                r.copy(),
                te.copy(),
                tr.copy(),
                info["event"].copy(),
                sim.state()["human_pos"],
            )
        )
    return out


def test_observation_and_outputs_have_the_documented_shapes_and_dtypes():
    sim = BatchSim("concentric", 3)
    obs = sim.reset()
    assert obs["laser"].shape == (3, 9, 360) and obs["laser"].dtype == np.float32
    assert obs["target"].shape == (3, 2) and obs["velocity"].shape == (3, 2) and obs["goal_distance"].shape == (3, 1)
    obs, r, te, tr, info = sim.step(np.zeros((3, 2), np.float32))
    assert r.shape == (3,) and r.dtype == np.float32 and te.dtype == bool and tr.dtype == bool
    assert info["event"].tolist() == ["none"] * 3
    assert set(info["option"]) == {"done", "unit_goal", "extra_path", "close_dist", "reward", "length"}
    s = sim.state()
    assert s["human_pos"].shape == (3, 10, 2) and s["robot_pos"].shape == (3, 2) and s["time"].tolist() == [0.25] * 3
    assert sim.num_humans == 10


def test_returned_arrays_are_views_that_the_next_step_overwrites():
    sim = BatchSim("circle", 2)
    obs = sim.reset()
    before = obs["laser"].copy()
    laser_view = obs["laser"]
    sim.step(toward_goal(sim))
    assert laser_view is sim.step(toward_goal(sim))[0]["laser"]
    assert not np.array_equal(before, laser_view), "the view follows the simulation"


def test_the_low_level_frame_points_at_the_subgoal_and_observe_at_the_goal():
    sim = BatchSim("circle", 2)
    sim.reset()
    s = sim.state()
    sub = s["robot_pos"] + np.array([[3.0, 0.0], [0.0, -2.0]])
    obs = sim.set_subgoals(sub)
    np.testing.assert_allclose(obs["target"], [[0.0, 3.0], [0.0, 2.0]], atol=1e-6)
    np.testing.assert_allclose(sim.state()["subgoal"], sub)
    high = sim.observe()
    dist = np.linalg.norm(s["robot_goal"] - s["robot_pos"], axis=1)
    np.testing.assert_allclose(high["target"][:, 1], dist, rtol=1e-6)
    np.testing.assert_allclose(high["target"][:, 0], 0.0, atol=1e-5)
    np.testing.assert_allclose(high["goal_distance"][:, 0], dist, rtol=1e-6)


def test_a_mask_changes_only_the_flagged_envs():
    sim = BatchSim("square", 3)
    sim.reset()
    before = sim.state()["subgoal"]
    sim.set_subgoals(before + 1.0, mask=np.array([False, True, False]))
    after = sim.state()["subgoal"]
    np.testing.assert_array_equal(after[[0, 2]], before[[0, 2]])
    np.testing.assert_array_equal(after[1], before[1] + 1.0)


def test_subgoal_offsets_are_clamped_to_the_five_metre_disc():
    sim = BatchSim("circle", 1)
    sim.reset()
    sim.set_subgoal_offsets(np.array([[0.0, 50.0]], np.float32))
    s = sim.state()
    assert np.linalg.norm(s["subgoal"] - s["robot_pos"]) == pytest.approx(5.0)


def test_local_actions_walk_toward_the_subgoal():
    sim = BatchSim("circle", 1, humans=0)
    sim.reset()
    start = sim.state()["robot_pos"].copy()
    for _ in range(4):
        sim.step(np.array([[0.0, 1.0]], np.float32), local=True)
    s = sim.state()
    travelled = s["robot_pos"] - start
    goal_dir = (s["robot_goal"] - start) / np.linalg.norm(s["robot_goal"] - start)
    np.testing.assert_allclose(travelled[0] @ goal_dir[0], 1.0, rtol=1e-9)


def test_next_step_autoreset_reports_the_end_then_the_reset():
    sim = BatchSim("squeeze", 1, humans=0)
    sim.reset()
    events = []
    for _ in range(40):
        _, r, te, _, info = sim.step(toward_goal(sim))
        events.append(str(info["event"][0]))
        if te[0]:
            assert info["episode"]["outcome"][0] == "success"
            assert info["episode"]["time"][0] == pytest.approx(0.25 * len(events))
            assert info["_episode"][0]
    end = events.index("success")
    assert events[end + 1] == "reset"
    assert sim.state()["seed"][0] == 1, "the next episode takes the next seed"


def test_the_clock_is_the_states_time_and_steps_and_restarts_with_each_episode():
    sim = BatchSim("squeeze", 2, humans=0)
    sim.reset()
    for step in range(1, 40):
        sim.step(toward_goal(sim))
        time, steps = sim.clock()
        state = sim.state()
        np.testing.assert_array_equal(time, state["time"])
        np.testing.assert_array_equal(steps, state["steps"])
        assert steps.dtype == np.int64 and (steps <= step).all()
    assert (steps < 39).any(), "an episode ended and its env's clock began again"
    np.testing.assert_allclose(time, 0.25 * steps)


def test_option_components_arrive_when_an_option_ends():
    sim = BatchSim("circle", 2, option_steps=5)
    sim.reset()
    for k in range(5):
        _, _, _, _, info = sim.step(toward_goal(sim))
        assert bool(info["option"]["done"].all()) == (k == 4)
    assert info["option"]["length"].tolist() == [5, 5]
    assert np.all(info["option"]["unit_goal"] > 0), "walking to the goal makes progress"


def test_a_batch_of_64_equals_64_batches_of_one_bit_for_bit():
    # Each env's first episode (after it, the batch and the single env draw different
    # next seeds by design; the Rust tests follow envs across resets).
    big = run(BatchSim("circle", 64, seed=100), 60)
    compared = 0
    for env in range(64):
        single = run(BatchSim("circle", 1, seed=100 + env), 60)
        for k, (b, s) in enumerate(zip(big, single)):
            for bi, si in zip(b, s):
                np.testing.assert_array_equal(bi[env], si[0], err_msg=f"env {env} step {k}")
            compared += 1
            if b[3][env] or b[4][env]:
                break
    assert compared > 64 * 10


def test_two_processes_with_the_same_seeds_agree():
    script = (
        "import numpy as np; from hrlnav import BatchSim\n"
        "s = BatchSim('square', 8, seed=3, robot_visible=True); s.reset()\n"
        "for _ in range(50):\n"
        "    st = s.state(); s.step((st['robot_goal'] - st['robot_pos']).astype(np.float32))\n"
        "print(s.state()['human_pos'].tobytes().hex())\n"
    )
    outs = [
        subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
        for _ in range(2)
    ]
    assert outs[0] == outs[1] and len(outs[0]) > 100


def test_reset_with_the_same_seeds_replays_the_same_episodes():
    sim = BatchSim("circle", 4, seed=7)
    first = run(sim, 30)
    second = run(sim, 30)
    for a, b in zip(first, second):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)


def test_config_reports_every_parameter_in_force():
    sim = BatchSim("circle", 1, size=16.0, laser_range=4.0, time_limit=None)
    c = sim.config
    assert c["size"] == 16.0 and c["laser_range"] == 4.0 and c["humans"] == 5 and c["time_limit"] is None
    assert sim.reset()["laser"].max() <= 4.0


@pytest.mark.parametrize(
    "make, error, fragment",
    [
        (lambda: BatchSim("corridor", 1), ValueError, "corridor"),
        (lambda: BatchSim("circle", 0), ValueError, "num_envs"),
        (lambda: BatchSim("circle", 1, size=0.0), ValueError, "size"),
        (lambda: BatchSim("circle", 1, size=-8.0), ValueError, "size"),
        (lambda: BatchSim("circle", 1, humans=400), ValueError, "humans"),
        (lambda: BatchSim("circle", 1, lazer_range=3.0), TypeError, "laser_range"),
        (lambda: BatchSim("circle", 1, stream="prod"), ValueError, "stream"),
        (lambda: BatchSim("circle", 1, seed=-1), ValueError, "seed"),
        (lambda: BatchSim("circle", 1, dt=float("nan")), ValueError, "dt"),
        (lambda: BatchSim("circle", 1, humans=2.5), ValueError, "humans"),
        (lambda: BatchSim("circle", 1, robot_visible=3.0), ValueError, "robot_visible"),
        (lambda: BatchSim("circle", 1, laser_range="far"), TypeError, "laser_range"),
        (lambda: BatchSim("circle", 1, orca_protection=False), TypeError, "protect"),
    ],
)
def test_bad_configuration_is_refused_with_the_name_of_the_culprit(make, error, fragment):
    with pytest.raises(error) as info:
        make()
    assert fragment in str(info.value)


@pytest.mark.parametrize(
    "actions, error, fragment",
    [
        (np.zeros((2, 2), np.int64), TypeError, "actions must be a float32 array"),
        (np.zeros((3, 2), np.float32), ValueError, "actions must have shape (2, 2)"),
        (np.zeros((2,), np.float32), ValueError, "actions must have shape (2, 2)"),
        (np.array([[0.0, np.nan], [0.0, 0.0]], np.float32), ValueError, "action"),
        (np.array([[0.0, 0.0], [np.inf, 0.0]], np.float32), ValueError, "env 1"),
        ("fast", TypeError, "actions"),
    ],
)
def test_bad_actions_are_refused_with_the_expected_form(actions, error, fragment):
    sim = BatchSim("circle", 2)
    sim.reset()
    with pytest.raises(error) as info:
        sim.step(actions)
    assert fragment in str(info.value)


def test_step_before_reset_is_refused():
    with pytest.raises(ValueError, match="reset"):
        BatchSim("circle", 1).step(np.zeros((1, 2), np.float32))


def test_bad_subgoals_seeds_and_masks_are_refused():
    sim = BatchSim("circle", 2)
    sim.reset()
    with pytest.raises(ValueError, match="points must have shape"):
        sim.set_subgoals(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="points must be finite"):
        sim.set_subgoals(np.array([[np.nan, 0.0], [0.0, 0.0]]))
    with pytest.raises(TypeError, match="mask must be a bool array"):
        sim.set_subgoals(np.zeros((2, 2)), mask=np.array([1, 0]))
    with pytest.raises(ValueError, match="seeds must have shape"):
        sim.reset([1, 2, 3])
    with pytest.raises(TypeError, match="seeds must be integers"):
        sim.reset([1.5, 2.0])
    with pytest.raises(ValueError, match="targets must have shape"):
        sim.observe(np.zeros((1, 2)))


def test_float64_actions_are_accepted_as_float32():
    a, b = BatchSim("circle", 2), BatchSim("circle", 2)
    a.reset(), b.reset()
    act = toward_goal(a)
    a.step(act)
    b.step(act.astype(np.float64))
    np.testing.assert_array_equal(a.state()["robot_pos"], b.state()["robot_pos"])


def test_the_subgoal_disc_is_what_an_option_covers_at_full_speed():
    assert BatchSim("circle", 1).subgoal_radius == 5.0
    assert BatchSim("circle", 1, option_steps=10, robot_v_pref=0.5).subgoal_radius == 1.25
