"""Stable-Baselines3 at the simulator's speed: ``NavSB3VecEnv`` (SB3's ``VecEnv`` over one
``BatchSim``) and ``LaserFeaturesExtractor`` (the project's laser encoder for SB3
policies), checked against ``NavVectorEnv`` and trained through with SB3's PPO."""

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.preprocessing import check_for_nested_spaces
from stable_baselines3.common.vec_env import VecCheckNan, VecEnvWrapper, VecMonitor

from hrlnav.hrl.sb3 import LaserFeaturesExtractor
from hrlnav.sim.envs import NavVectorEnv
from hrlnav.sim.sb3 import NavSB3VecEnv

# Three worlds whose episodes end often, one way each: random walks into humans
# (collision) or out of time (timeout, 3 s), and straight to the goal in an empty square.
ENDINGS = {
    "collision and timeout": dict(scene="circle", humans=5, time_limit=3.0),
    "success": dict(scene="square", humans=0),
}


def random_actions(num_envs: int, steps: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, size=(steps, num_envs, 2)).astype(np.float32)


def same(a: dict, b: dict, i: int | None = None) -> bool:
    """Whether two observation dicts (or env i's row of b) are equal, bit for bit."""
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k] if i is None else b[k][i]) for k in a)


@pytest.mark.parametrize("ending", ENDINGS)
def test_steps_are_nav_vector_envs_bit_for_bit_with_sb3s_autoreset(ending):
    world = dict(ENDINGS[ending])
    scene, num_envs, seed = world.pop("scene"), 4, 7
    ours = NavSB3VecEnv(scene, num_envs, seed=seed, **world)
    gym_env = NavVectorEnv(scene, num_envs, seed=seed, **world)
    obs = ours.reset()
    reference, info = gym_env.reset(seed=seed)
    assert same(obs, reference)
    assert [i["seed"] for i in ours.reset_infos] == info["seed"].tolist() == [7, 8, 9, 10]
    actions = random_actions(num_envs, 80)
    if ending == "success":
        actions[:] = [0.0, 1.0]  # straight at the goal, in the local frame
    starts: dict[int, dict] = {}  # env -> the first observation we handed SB3 with its done
    outcomes = set()
    for a in actions:
        obs, reward, done, infos = ours.step(a)
        reference, ref_reward, terminated, truncated, ref_info = gym_env.step(a)
        assert reward.dtype == np.float32 and np.array_equal(reward.astype(np.float64), ref_reward)
        assert np.array_equal(done, terminated | truncated)
        # NavVectorEnv starts the next episode one step later (NEXT_STEP): with the same
        # first observation that SB3 got with the done, and reward 0.
        for i, first in starts.items():
            assert ref_info["event"][i] == "reset" and ref_reward[i] == 0.0
            assert same(first, reference, i)
        starts = {}
        for i in range(num_envs):
            if done[i]:
                assert infos[i]["TimeLimit.truncated"] == bool(truncated[i] and not terminated[i])
                assert same(infos[i]["terminal_observation"], reference, i)
                assert infos[i]["metrics"]["outcome"] == ref_info["episode"]["outcome"][i]
                assert infos[i]["metrics"]["steps"] == ref_info["episode"]["steps"][i]
                outcomes.add(infos[i]["metrics"]["outcome"])
                starts[i] = {k: v[i].copy() for k, v in obs.items()}
            else:
                assert infos[i] == {}
                assert same({k: v[i] for k, v in obs.items()}, reference, i)
    assert outcomes == ({"success"} if ending == "success" else {"collision", "timeout"})


def test_passes_sb3s_vec_env_checks_and_keeps_what_it_returns():
    env = NavSB3VecEnv("circle", 3, seed=0, humans=5, time_limit=3.0)
    check_for_nested_spaces(env.observation_space)
    assert env.env_is_wrapped(VecMonitor) == [False] * 3
    assert env.get_attr("render_mode") == [None] * 3
    assert env.get_attr("observation_space", indices=[1]) == [env.observation_space]
    checked = VecMonitor(VecCheckNan(env, raise_exception=True))  # raises on NaN or inf
    obs = checked.reset()
    kept = {k: v.copy() for k, v in obs.items()}
    episodes = 0
    for a in random_actions(3, 40):
        new_obs, reward, done, infos = checked.step(a)
        assert new_obs["laser"].shape == (3, 9, 360) and reward.shape == done.shape == (3,)
        for i in range(3):
            assert env.observation_space.contains({k: v[i] for k, v in new_obs.items()})
            if done[i]:
                assert env.observation_space.contains(infos[i]["terminal_observation"])
                assert set(infos[i]["episode"]) == {"r", "l", "t"}  # VecMonitor's, not clobbered
                episodes += 1
    assert episodes > 0
    assert same(kept, obs)  # fresh arrays: the steps since did not overwrite them


def test_seeding_follows_sb3_and_repeats_bit_for_bit():
    env = NavSB3VecEnv("circle", 2, seed=5)
    env.reset()
    assert [i["seed"] for i in env.reset_infos] == [5, 6]
    env.reset()
    assert [i["seed"] for i in env.reset_infos] == [7, 8]  # the next unused seeds
    assert env.seed(100) == [100, 101]
    first = env.reset()
    assert [i["seed"] for i in env.reset_infos] == [100, 101]
    env.seed(100)
    assert same(env.reset(), first)


def test_bad_arguments_get_errors_that_name_them():
    env = NavSB3VecEnv("circle", 2)
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros((2, 2), np.float32))
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 2\), got \(3, 2\)"):
        env.step(np.zeros((3, 2), np.float32))
    with pytest.raises(ValueError, match="env 1 must be finite"):
        env.step(np.array([[0, 0], [np.nan, 0]], np.float32))
    with pytest.raises(ValueError, match="step_async"):
        env.step_wait()
    with pytest.raises(IndexError, match="env index 2 out of range for 2 envs"):
        env.get_attr("render_mode", indices=[2])
    with pytest.raises(AttributeError, match="'humans'"):
        env.set_attr("humans", 3)
    with pytest.raises(AttributeError, match="'render'"):
        env.env_method("render")
    env.set_options({"difficulty": 2})
    with pytest.raises(ValueError, match="no options"):
        env.reset()
    env.close()
    with pytest.raises(ValueError, match="closed"):
        env.reset()
    with pytest.raises(TypeError, match="did you mean humans"):
        NavSB3VecEnv("circle", 2, humanz=3)
    with pytest.raises(ValueError, match="num_envs"):
        NavSB3VecEnv("circle", 0)
    with pytest.raises(ValueError, match="'laser'"):
        LaserFeaturesExtractor(spaces.Dict({"target": spaces.Box(-1, 1, (2,))}))
    with pytest.raises(TypeError, match="Dict"):
        LaserFeaturesExtractor(spaces.Box(-1, 1, (3245,)))


def test_orca_protection_is_on_by_default_and_the_docstring_says_so():
    assert NavSB3VecEnv("circle", 1).sim.config["orca_protection"] is True
    assert "ORCA protection is on by default" in " ".join(NavSB3VecEnv.__doc__.split())


class StepCounter(VecEnvWrapper):
    """Counts the env-steps that pass through."""

    def __init__(self, venv):
        super().__init__(venv)
        self.env_steps = 0
        self.episodes = 0

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, reward, done, infos = self.venv.step_wait()
        self.env_steps += len(reward)
        self.episodes += int(done.sum())
        return obs, reward, done, infos


def test_sb3_ppo_learns_through_it_with_the_laser_extractor():
    torch.set_num_threads(1)
    env = StepCounter(NavSB3VecEnv("circle", 8, humans=5, time_limit=5.0))
    model = PPO(
        "MultiInputPolicy",
        env,
        n_steps=32,
        batch_size=64,
        n_epochs=2,
        policy_kwargs={"features_extractor_class": LaserFeaturesExtractor},
        seed=0,
        device="cpu",
    )
    extractor = model.policy.features_extractor
    assert isinstance(extractor, LaserFeaturesExtractor)
    assert model.policy.mlp_extractor.policy_net[0].in_features == 128 + 5  # not 3,245
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    model.learn(total_timesteps=2048)
    assert model.num_timesteps == env.env_steps == 2048  # 8 rollouts of 8 envs x 32 steps
    assert env.episodes > 0  # terminal_observation and timeout bootstrapping were used
    after = model.policy.state_dict()
    encoder = [k for k in before if k.startswith("features_extractor.encoder.")]
    assert encoder and all(not torch.equal(before[k], after[k]) for k in encoder)
    assert not torch.equal(before["action_net.weight"], after["action_net.weight"])


def test_importing_hrlnav_does_not_need_sb3():
    script = textwrap.dedent(
        """
        import sys
        sys.modules["stable_baselines3"] = None  # as if not installed
        import hrlnav, hrlnav.sim, hrlnav.sim.envs, hrlnav.hrl.nets, hrlnav.hrl.trainer
        for name in ("hrlnav.sim.sb3", "hrlnav.hrl.sb3"):
            try:
                __import__(name)
            except ImportError as error:
                print(error)
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == [
        "hrlnav.sim.sb3 needs Stable-Baselines3: pip install 'hrlnav[sb3]'",
        "hrlnav.hrl.sb3 needs Stable-Baselines3: pip install 'hrlnav[sb3]'",
    ]


def test_the_sb3_benchmark_prints_the_vec_env_beside_batchsim(capsys):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from bench import main

    main(["sb3", "--envs", "4", "--seconds", "0.01", "--rounds", "1"])
    table = capsys.readouterr().out.splitlines()
    assert "4 envs" in table[0]
    rows = {line[:34].strip(): line[34:].split() for line in table[2:]}
    assert list(rows) == [
        "BatchSim.step (raw)",
        "NavSB3VecEnv.step (SB3 VecEnv)",
        "gymnasium make_vec (NavVectorEnv)",
        "gymnasium SyncVectorEnv of NavEnv",
        "SB3 DummyVecEnv of NavEnv",
    ]
    assert rows["BatchSim.step (raw)"][1] == "100%"
    assert all(float(rate.replace(",", "")) > 0 for rate, _ in rows.values())
