"""``ppo-laser`` (Long et al.'s PPO on laser scans): its network, reward, advantages,
a tiny run, an exact resume, and its policy files."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import torch

from hrlnav.baselines.common import UNGUARDED
from hrlnav.baselines.ppo_laser import (
    LOG_FIELDS,
    PPO,
    LongActor,
    LongNet,
    PPOConfig,
    PPOLaserPolicy,
    PPOTrainer,
    advantages,
    export,
    goal_polar,
    net_inputs,
    normalise_scans,
    resume,
    reward,
    train,
)
from hrlnav.hrl import checkpoint
from hrlnav.hrl.trainer import WALL_CLOCK_FIELDS
from hrlnav.runs import with_threads_resolved
from hrlnav.sim.batch import BatchSim

# 4 worlds x 32 steps: rollouts of 128 steps (less the autoreset steps), about 127 env steps.
TINY = {"num_envs": 4, "horizon": 32, "minibatch": 64, "epochs": 2, "val_episodes": 4, "scene": "circle", "seed": 0}
RUN = {**TINY, "steps": 384, "checkpoint_every": 128, "val_every": 192}
SHIPPED_HRL = Path(__file__).resolve().parents[1] / "python" / "hrlnav" / "policies" / "circle-hrl.pt"


def tiny(**changes) -> PPOConfig:
    return PPOConfig().updated({**RUN, **changes}, "test")


def rows(run: Path) -> list[dict[str, str]]:
    with (run / "progress.csv").open(newline="") as f:
        return [{k: v for k, v in row.items() if k not in WALL_CLOCK_FIELDS} for row in csv.DictReader(f)]


def assert_same_tensors(a, b, where=""):
    """Every tensor in two nested payloads is equal, bit for bit."""
    if isinstance(a, torch.Tensor):
        assert isinstance(b, torch.Tensor) and a.dtype == b.dtype and torch.equal(a, b), where
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same_tensors(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_tensors(x, y, f"{where}/{i}")
    else:
        assert a == b, where


@pytest.fixture(scope="module")
def straight(tmp_path_factory) -> Path:
    """An uninterrupted tiny run, through ``train``."""
    run = tmp_path_factory.mktemp("ppo") / "a"
    trainer = train(tiny(), run)
    assert trainer.env_steps >= 384 and trainer.episodes > 0, "episodes end, so autoreset steps are masked"
    return run


# -- network and inputs ---------------------------------------------------------------


def test_the_networks_output_a_bounded_mean_a_log_std_and_a_value():
    torch.manual_seed(0)
    net = LongNet(laser_range=6.0, v_pref=1.0, log_std_init=-0.5)
    scans, vector = torch.rand(5, 3, 360) * 6, torch.randn(5, 4)
    mean, log_std, value = net(scans, vector)
    assert mean.shape == (5, 2) and log_std.shape == (2,) and value.shape == (5,)
    assert mean.abs().max() <= 1.0 and torch.equal(log_std.detach(), torch.full((2,), -0.5))
    actor_weights = {id(p) for p in net.actor.parameters()}
    assert not actor_weights & {id(p) for p in net.critic.parameters()}, "the value network has its own weights"
    convs = [m for m in net.actor.tower.conv if isinstance(m, torch.nn.Conv1d)]
    assert [(c.in_channels, c.out_channels, c.kernel_size, c.stride) for c in convs] == [
        (3, 32, (5,), (2,)),
        (32, 32, (3,), (2,)),
    ]
    assert (net.actor.tower.scan_fc.out_features, net.actor.tower.joint_fc.out_features) == (256, 128)


def test_scans_are_normalised_to_minus_a_half_to_a_half():
    scans = torch.tensor([0.0, 3.0, 6.0])
    assert torch.equal(normalise_scans(scans, 6.0), torch.tensor([-0.5, 0.0, 0.5]))


def test_the_inputs_are_the_three_latest_scans_the_goal_in_polar_form_and_the_velocity():
    sim = BatchSim("circle", 3, seed=7, protect=False)
    sim.reset()
    obs, *_ = sim.step(np.full((3, 2), [0.3, 0.8], np.float32), local=True)
    scans, vector = net_inputs(obs)
    assert scans.shape == (3, 3, 360) and vector.shape == (3, 4)
    assert np.array_equal(scans, obs["laser"][:, 3:6]), "history frames t-2, t-1, t"
    np.testing.assert_allclose(vector[:, 0], obs["goal_distance"][:, 0], rtol=1e-5)
    np.testing.assert_allclose(vector[:, 1], 0.0, atol=1e-6, err_msg="+y points at the goal")
    assert np.array_equal(vector[:, 2:], obs["velocity"])
    polar = goal_polar(np.array([[-2.0, 0.0], [1.0, -1.0]], np.float32))
    np.testing.assert_allclose(polar, [[2.0, math.pi / 2], [math.sqrt(2), -3 * math.pi / 4]], rtol=1e-6)


# -- reward and advantages ------------------------------------------------------------


def test_the_reward_is_progress_arrival_or_collision():
    before, after = np.array([3.0, 3.0, 3.0, 3.0, 3.0]), np.array([2.8, 3.1, 0.2, 2.9, 1.0])
    event = np.array(["none", "none", "success", "collision", "reset"])
    r = reward(before, after, event, PPO())
    np.testing.assert_allclose(r, [0.5, -0.25, 15.0, 0.25 - 15.0, 0.0], rtol=1e-6)
    assert r.dtype == np.float32


def test_gae_bootstraps_a_timeout_from_its_last_observation_but_not_a_terminal_step():
    # Columns: a timeout at step 1, a collision at step 1 (both then autoreset at step 2),
    # and an episode that goes on.
    rewards = np.array([[1.0, 1.0, 1.0], [2.0, 2.0, 1.0], [0.0, 0.0, 1.0]], np.float32)
    values = np.repeat(np.array([[0.5], [1.0], [2.0], [3.0]], np.float32), 3, axis=1)
    terminal = np.array([[0, 0, 0], [0, 1, 0], [0, 0, 0]], bool)
    ended = np.array([[0, 0, 0], [1, 1, 0], [0, 0, 0]], bool)
    valid = np.array([[1, 1, 1], [1, 1, 1], [0, 0, 1]], bool)
    adv, returns = advantages(rewards, values, terminal, ended, valid, gamma=0.9, lam=0.8)
    timeout_1 = 2 + 0.9 * 2.0 - 1.0  # bootstraps from V(final observation) = values[2]
    terminal_1 = 2 - 1.0
    going_2 = 1 + 0.9 * 3.0 - 2.0
    going_1 = 1 + 0.9 * 2.0 - 1.0 + 0.72 * going_2
    first = 1 + 0.9 * 1.0 - 0.5
    expected = [
        [first + 0.72 * timeout_1, first + 0.72 * terminal_1, first + 0.72 * going_1],
        [timeout_1, terminal_1, going_1],
        [0.0, 0.0, going_2],
    ]
    np.testing.assert_allclose(adv, expected, rtol=1e-6)
    np.testing.assert_allclose(returns, np.array(expected) + values[:3], rtol=1e-6)


# -- training ---------------------------------------------------------------------------


def test_a_tiny_run_writes_its_files_and_trains_unguarded(straight):
    for name in ("config.toml", "progress.csv", "checkpoint.pt", "best.pt"):
        assert (straight / name).exists(), name
    ran = with_threads_resolved(tiny())  # what the run saves: its threads as a number
    assert PPOConfig.from_toml(straight / "config.toml") == ran
    with (straight / "progress.csv").open(newline="") as f:
        table = list(csv.DictReader(f))
    assert tuple(table[0]) == LOG_FIELDS and len(table) >= 3, "a row per rollout"
    assert table[-1]["val_success"] != "" and int(table[-1]["env_steps"]) >= 384, "validated at the end"
    best = checkpoint.load(straight / "best.pt")
    assert best["config"] == ran.as_dict() and set(best) >= {"actors", "val_success", "env_steps"}
    assert PPOTrainer(tiny(), straight.parent / "probe").sim.config["orca_protection"] is False


def test_a_run_cut_at_a_checkpoint_resumes_to_the_same_weights_and_log(tmp_path, straight):
    run = tmp_path / "b"
    cut = PPOTrainer(tiny(), run)
    cut.run(until=128)  # the second rollout passes 128 steps and checkpoints
    assert cut.last_checkpoint == cut.env_steps and cut.env_steps < 384
    resumed = resume(run)
    assert resumed.env_steps == checkpoint.load(straight / "checkpoint.pt")["counters"]["env_steps"]
    assert rows(run) == rows(straight)
    for name in ("checkpoint.pt", "best.pt"):
        a, b = checkpoint.load(straight / name), checkpoint.load(run / name)
        assert_same_tensors(a["actors"], b["actors"], name)
    a, b = checkpoint.load(straight / "checkpoint.pt"), checkpoint.load(run / "checkpoint.pt")
    assert_same_tensors(a["nets"], b["nets"], "nets")
    assert a["counters"] == b["counters"]


def test_resume_refuses_a_step_total_already_reached(tmp_path, straight):
    with pytest.raises(ValueError, match="not past"):
        resume(straight, steps=100)


# -- policy files -------------------------------------------------------------------------


def test_a_checkpoint_and_its_export_act_alike(tmp_path, straight):
    meta = export(straight / "best.pt", tmp_path / "small.pt")
    assert meta["config"] == with_threads_resolved(tiny()).as_dict() and meta["env_steps"] > 0
    assert (tmp_path / "small.pt").stat().st_size < (straight / "best.pt").stat().st_size * 0.55, "float16 weights"
    full, small = PPOLaserPolicy.load(straight / "best.pt"), PPOLaserPolicy.load(tmp_path / "small.pt")
    assert small.name == "ppo-laser" and small.guard == UNGUARDED
    sim = BatchSim("squeeze", 6, seed=0, protect=False)
    obs = sim.reset()
    np.testing.assert_allclose(small.act(sim, obs), full.act(sim, obs), atol=2e-2, rtol=0)
    PPOLaserPolicy.load(straight / "checkpoint.pt")


def test_a_file_of_another_kind_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="circle-hrl.pt is not a ppo-laser policy file"):
        PPOLaserPolicy.load(SHIPPED_HRL)
    with pytest.raises(ValueError, match="circle-hrl.pt"):
        export(SHIPPED_HRL, tmp_path / "x.pt")
    assert not (tmp_path / "x.pt").exists()


def test_actions_do_not_depend_on_the_batch_size():
    torch.manual_seed(1)
    policy = PPOLaserPolicy(LongActor(6.0, 1.0))
    sim = BatchSim("circle", 70, seed=0, protect=False)
    obs = sim.reset()
    whole = policy.act(sim, obs)
    assert whole.dtype == np.float32 and whole.shape == (70, 2)
    for rows_ in (slice(0, 5), slice(60, 70), slice(3, 4)):
        part = {k: v[rows_] for k, v in obs.items()}
        assert np.array_equal(policy.act(sim, part), whole[rows_]), rows_


# -- config -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "values, fragment",
    [
        ({"clip": 0}, "ppo.clip must be in (0, 1]"),
        ({"gamma": 1.0}, "ppo.gamma must be in (0, 1)"),
        ({"horizon": 0}, "ppo.horizon must be >= 1"),
        ({"lr": -1e-3}, "ppo.lr must be"),
        ({"policy": "sarl"}, "run.policy must be ppo-laser"),
        ({"scene": "maze"}, "world.scene must be"),
        ({"num_envs": 0}, "run.num_envs must be >= 1"),
        ({"horizon": 100_000, "num_envs": 16}, "ppo.horizon x run.num_envs"),
        ({"epochs": 2.5}, "ppo.epochs must be int"),
    ],
)
def test_bad_config_values_are_refused_by_name(values, fragment):
    with pytest.raises(ValueError, match=fragment.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        PPOConfig().updated(values, "test")


def test_the_config_round_trips_through_toml_and_every_field_has_a_range_or_choices():
    config = PPOConfig().updated({"scene": "square", "horizon": 64, "steps": 1000}, "test")
    assert PPOConfig.from_toml_text(config.to_toml()) == config
    assert config.to_toml().startswith('[world]\nscene = "square"\n')
    for name, kind in PPOConfig.field_types().items():
        table = name in ("world.settings", "world.mix")  # the world checks these itself (tests/test_train_world.py)
        assert kind is bool or table or name in PPOConfig.RANGES or name in PPOConfig.CHOICES, name


@pytest.mark.parametrize("scene", ["squeeze", "circle", "square", "concentric"])
def test_each_scene_has_a_recipe_with_long_et_al_s_settings(scene):
    """All but the learning rate, which the recipes raise for their short budget (their comment says why)."""
    path = Path(__file__).resolve().parents[1] / "configs" / f"{scene}-ppo-laser.toml"
    config = PPOConfig.from_toml(path)
    assert config.world.scene == scene and config.run.policy == "ppo-laser"
    assert (config.ppo.gamma, config.ppo.gae_lambda, config.ppo.clip, config.ppo.horizon) == (0.99, 0.95, 0.1, 128)
    assert PPO().lr == 5e-5 and config.ppo.lr == 3e-4
