"""The Gymnasium face: registered ids, ``check_env``, seeding, vector autoreset."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hrlnav  # noqa: F401  (registers the ids)
from hrlnav.sim.envs import NavEnv, NavVectorEnv

IDS = ["hrlnav/Squeeze-v0", "hrlnav/Circle-v0", "hrlnav/Square-v0", "hrlnav/Concentric-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_registered_envs_pass_gymnasiums_checker(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    env.close()


def test_the_same_seed_gives_the_same_episode_and_none_draws_a_new_one():
    env = NavEnv("circle")
    a, info_a = env.reset(seed=42)
    b, info_b = env.reset(seed=42)
    np.testing.assert_array_equal(a["laser"], b["laser"])
    assert info_a["seed"] == info_b["seed"] == 42
    c, info_c = env.reset()
    assert info_c["seed"] != 42


def test_an_episode_runs_to_its_end_and_reports_its_metrics():
    env = NavEnv("square", humans=0)
    env.reset(seed=3)
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 1.0], np.float32))
        if terminated or truncated:
            break
    assert terminated and info["event"] == "success"
    assert info["episode"]["time"] > 0 and info["episode"]["outcome"] == "success"
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros(2, np.float32))


def test_forward_in_the_local_frame_is_toward_the_goal():
    env = NavEnv("circle", humans=0)
    obs, _ = env.reset(seed=0)
    d0 = obs["goal_distance"][0]
    obs, reward, *_ = env.step(np.array([0.0, 1.0], np.float32))
    assert obs["goal_distance"][0] == pytest.approx(d0 - 0.25, abs=1e-5)
    assert reward == pytest.approx(2.5 * 0.25, abs=1e-5)


def test_vector_env_declares_next_step_autoreset_and_resets_after_an_end():
    env = gym.make_vec("hrlnav/Squeeze-v0", num_envs=3, vectorization_mode="vector_entry_point", humans=0)
    assert isinstance(env, NavVectorEnv)
    assert env.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=10)
    assert info["seed"].tolist() == [10, 11, 12]
    assert env.observation_space.contains(obs)
    forward = np.tile(np.array([0.0, 1.0], np.float32), (3, 1))
    ended = None
    for _ in range(100):
        obs, reward, terminated, truncated, info = env.step(forward)
        if ended is not None:
            assert info["event"][ended] == "reset" and reward[ended] == 0.0
            break
        if terminated.any():
            ended = int(np.flatnonzero(terminated)[0])
            assert info["_episode"][ended] and info["episode"]["outcome"][ended] == "success"
    assert ended is not None
    env.close()


def test_vector_env_outputs_are_copies_safe_to_keep():
    env = NavVectorEnv("circle", num_envs=2)
    first, _ = env.reset(seed=0)
    kept = first["laser"].copy()
    env.step(np.zeros((2, 2), np.float32))
    np.testing.assert_array_equal(first["laser"], kept)


def test_orca_protection_is_on_by_default_and_the_docstring_says_so():
    assert NavEnv("circle")._sim.config["orca_protection"] is True
    assert NavVectorEnv("circle")._sim.config["orca_protection"] is True
    assert "ORCA protection is on by default" in " ".join(NavEnv.__doc__.split())
