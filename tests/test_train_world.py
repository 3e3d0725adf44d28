"""Any world from ``hrlnav train``: ``--humans`` and ``--world KEY=VALUE`` (``[world]``'s
``humans`` and ``settings``) reach every trainer's training worlds, its validation and
the run's saved config, checked by the code that checks ``BatchSim``'s keywords."""

import tomllib

import pytest

import hrlnav.hrl.trainer
from hrlnav.baselines.ppo_laser import PPOTrainer
from hrlnav.baselines.value.trainer import ValueTrainer
from hrlnav.cli import main
from hrlnav.hrl.config import TrainConfig, World
from hrlnav.hrl.trainer import Trainer
from test_ppo_laser import tiny as tiny_ppo
from test_training import TINY
from test_training import tiny as tiny_hrl
from test_value_baselines import tiny as tiny_value

WORLD = {"humans": 2, "world.settings": {"human_v_pref": 0.7, "time_limit": 20.0}}


def test_world_settings_round_trip_through_toml_and_add_to_a_files():
    c = TrainConfig.from_toml_text("[world]\nhumans = 3\nsettings = {human_radius = 0.25, goal_weight = 2.0}\n")
    assert (c.world.humans, c.world.settings) == (3, {"human_radius": 0.25, "goal_weight": 2.0})
    assert TrainConfig.from_toml_text(c.to_toml()) == c
    flags = c.updated({"world.settings": {"goal_weight": 1.5, "human_v_pref": 0.8}}, "command line")
    assert flags.world.settings == {"human_radius": 0.25, "goal_weight": 1.5, "human_v_pref": 0.8}
    assert c.world.sim_settings() == {
        "size": 8.0,
        "robot_visible": False,
        "humans": 3,
        "human_radius": 0.25,
        "goal_weight": 2.0,
    }
    assert "humans" not in World().sim_settings(), "none: the scene's own count"


@pytest.mark.parametrize(
    "values, message",
    [
        ({"world.settings": {"size": 4.0}}, "world.settings: size has a setting of its own, world.size"),
        ({"world.settings": {"orca_protection": False}}, "world.settings: orca_protection .* guard.protect"),
        (
            {"world.settings": {"orca_safety_margin": 0.1}},
            "world.settings: orca_safety_margin has a setting of its own, guard.orca_safety_margin",
        ),
        (
            {"world.settings": {"human_vpref": 1.0}},
            "world: unknown scene or world parameter 'human_vpref'; did you mean",
        ),
        ({"world.settings": {"human_v_pref": -1.0}}, "world: human_v_pref must be in"),
        ({"world.settings": {"laser_range": "far"}}, "world: laser_range"),
        ({"world.settings": "human_v_pref=1"}, "world.settings must be a table of settings"),
        ({"world.settings": {"human_v_pref": [1.0]}}, "world.settings must be a table of settings"),
        ({"humans": 100}, "world: humans: too dense"),
        ({"humans": -1}, "world.humans must be >= 0"),
    ],
)
def test_bad_world_settings_are_refused_by_name(values, message):
    with pytest.raises(ValueError, match=f"^flags: {message}"):
        TrainConfig().updated(values, "flags")


def test_train_flags_humans_and_world_reach_the_saved_config(tmp_path):
    run = tmp_path / "run"
    flags = [f"--{name.replace('_', '-')}={value}" for name, value in TINY.items()]
    main(
        ["train", "--out", str(run), *flags, "--steps", "40", "--checkpoint-every", "40", "--scene", "squeeze"]
        + ["--humans", "2", "--world", "human_v_pref=0.7", "--world", "time_limit=20"]
    )
    saved = tomllib.loads((run / "config.toml").read_text())["world"]
    assert (saved["humans"], saved["settings"]) == (2, {"human_v_pref": 0.7, "time_limit": 20})
    for argv, message in (
        (["--world", "size=4"], "--world size=...: use --size"),
        (["--world", "humans=4"], "--world humans=...: use --humans"),
        (["--world", "human_v_pref"], "--world takes KEY=VALUE"),
        (["--world", "lazer_range=3"], "unknown scene or world parameter 'lazer_range'"),
    ):
        with pytest.raises(SystemExit, match=message):
            main(["train", "--out", str(tmp_path / "refused"), *argv])
    assert not (tmp_path / "refused").exists()


@pytest.mark.parametrize(
    "build",
    [
        lambda out: Trainer(tiny_hrl(**WORLD), out),
        lambda out: PPOTrainer(tiny_ppo(**WORLD), out),
        lambda out: ValueTrainer(tiny_value("sarl", **WORLD), out),
    ],
    ids=["hrl", "ppo-laser", "sarl"],
)
def test_each_trainer_trains_and_validates_in_its_world(tmp_path, monkeypatch, build):
    trainer = build(tmp_path / "run")
    assert trainer.sim.num_humans == 2
    assert (trainer.sim.config["human_v_pref"], trainer.sim.config["time_limit"]) == (0.7, 20.0)
    played = []
    real_play = hrlnav.hrl.trainer.play

    def recording_play(policy, scene, **kwargs):
        played.append(kwargs)
        return real_play(policy, scene, **kwargs)

    monkeypatch.setattr(hrlnav.hrl.trainer, "play", recording_play)
    trainer.validate()
    assert played and played[0]["humans"] == 2 and played[0]["human_v_pref"] == 0.7 and played[0]["stream"] == "val"


def test_cadrl_trains_with_one_human_unless_told_and_validates_in_the_world(tmp_path):
    assert ValueTrainer(tiny_value("cadrl", **WORLD), tmp_path / "a").sim.num_humans == 1
    told = tiny_value("cadrl", **WORLD, train_humans=3)
    assert ValueTrainer(told, tmp_path / "b").sim.num_humans == 3
