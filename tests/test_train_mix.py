"""Training on a mix of worlds (``[world] mix``): the config reads, writes and checks a
mix by part, ``MixedBatch`` plays each part as its own ``BatchSim`` would, and the hrl
trainer trains on it, saves it and validates on every part."""

import tomllib

import numpy as np
import pytest
import torch

import hrlnav.hrl.trainer
from hrlnav.baselines.ppo_laser import PPOConfig
from hrlnav.baselines.route import RouteConfig
from hrlnav.baselines.value.config import ValueConfig
from hrlnav.cli import main
from hrlnav.hrl.config import TrainConfig
from hrlnav.hrl.trainer import Trainer, resume, shares
from hrlnav.runs import Outcomes
from hrlnav.sim import BatchSim
from hrlnav.sim.mixture import MixedBatch
from test_training import CONFIGS, TINY, tiny, weights

MIX = [
    {"scene": "circle", "humans": 3, "envs": 1},
    {"scene": "square", "humans": 2, "envs": 3, "settings": {"human_regoal": True}},
]
MIX_TOML = """[world]
settings = {human_v_pref = 0.8}
mix = [
    {scene = "circle", humans = 3, envs = 1},
    {scene = "square", humans = 2, envs = 3, settings = {human_regoal = true}},
]
[run]
num_envs = 4
"""


def test_a_mix_round_trips_through_toml_and_each_part_adds_to_the_worlds_settings():
    c = TrainConfig.from_toml_text(MIX_TOML)
    assert c.world.mix == MIX
    assert TrainConfig.from_toml_text(c.to_toml()) == c
    assert c.world.parts() == [
        ("circle", 1, {"size": 8.0, "robot_visible": False, "human_v_pref": 0.8, "humans": 3}),
        ("square", 3, {"size": 8.0, "robot_visible": False, "human_v_pref": 0.8, "human_regoal": True, "humans": 2}),
    ]
    changed = c.updated({"tau": 0.01}, "flags")
    assert changed.world.mix == MIX, "flags leave the file's mix as it is"
    assert TrainConfig().world.mix == [] and TrainConfig().updated({}, "flags").world.parts() == []


def mixed(mix, num_envs=4, **world):
    return TrainConfig().updated({"world.mix": mix, "num_envs": num_envs, **world}, "test")


def part(**changes):
    return {"scene": "circle", "envs": 2, **changes}


@pytest.mark.parametrize(
    "mix, world, message",
    [
        (
            [part(), part(human=3)],
            {},
            r"world.mix\[1\]: unknown key 'human'; a part takes scene, humans, envs, settings",
        ),
        ([part(), {"envs": 2}], {}, r"world.mix\[1\] has no scene \(every part needs scene and envs\)"),
        ([part(), {"scene": "square"}], {}, r"world.mix\[1\] has no envs"),
        (
            [part(scene="hall"), part()],
            {},
            r"world.mix\[0\].scene must be squeeze or circle or square or concentric or crossing or doorway "
            r"or pillars, got 'hall'",
        ),
        ([part(envs=0), part(envs=4)], {}, r"world.mix\[0\].envs must be >= 1, got 0"),
        ([part(envs=2.5), part()], {}, r"world.mix\[0\].envs must be int, got 2.5"),
        ([part(humans=-1), part()], {}, r"world.mix\[0\].humans must be >= 0, got -1"),
        ([part(), part(envs=3)], {}, "world.mix: the parts' envs sum to 5, but run.num_envs is 4"),
        ([part(), part(humans=100)], {}, r"world.mix\[1\] \(circle\): humans: too dense"),
        (
            [part(), part(settings={"human_vpref": 1.0})],
            {},
            r"world.mix\[1\] \(circle\): unknown scene or world parameter 'human_vpref'; did you mean",
        ),
        (
            [part(settings={"size": 4.0}), part()],
            {},
            r"world.mix\[0\].settings: size has a setting of its own, world.size",
        ),
        (
            [part(settings={"humans": 4}), part()],
            {},
            r"world.mix\[0\].settings: humans has a setting of its own, the part's humans",
        ),
        (
            [part(settings={"orca_safety_margin": 0.1}), part()],
            {},
            r"world.mix\[0\].settings: orca_safety_margin .* guard.orca_safety_margin",
        ),
        ([part(settings={"x": [1]}), part()], {}, r"world.mix\[0\].settings must be a table of settings"),
        (
            [part(), part(scene="square", settings={"laser_range": 3.0})],
            {},
            r"world.mix\[1\]: laser_range is 3.0 but world.mix\[0\]'s is 6.0; every part must agree on laser_range, "
            r"robot_v_pref, robot_radius, option_steps, dt \(one network plays them all\)",
        ),
        ([part(), part(settings={"dt": 0.2})], {}, r"world.mix\[1\]: dt is 0.2 but world.mix\[0\]'s is 0.25"),
        ([part(), part()], {"humans": 5}, "world.humans is 5 beside a world.mix: each part names its own humans"),
        (5, {}, r"world.mix must be an array of tables"),
        ([{"scene": "circle"}, 3], {}, r"world.mix must be an array of tables"),
    ],
)
def test_a_bad_mix_is_refused_naming_the_part_and_the_value(mix, world, message):
    with pytest.raises(ValueError, match=f"^test: {message}"):
        mixed(mix, **world)


def test_a_mix_in_a_file_is_refused_by_name_too():
    with pytest.raises(ValueError, match=r"^mix.toml: world.mix\[1\]: unknown key 'envz'"):
        TrainConfig.from_toml_text(MIX_TOML.replace("envs = 3", "envz = 3"), "mix.toml")
    with pytest.raises(ValueError, match="the parts' envs sum to 4, but run.num_envs is 16"):
        TrainConfig.from_toml_text(MIX_TOML.replace("num_envs = 4", ""), "mix.toml")


@pytest.mark.parametrize(
    "kind, method", [(PPOConfig, "ppo-laser"), (ValueConfig, "sarl"), (RouteConfig, "this method")]
)
def test_the_other_trainers_refuse_a_mix(kind, method):
    with pytest.raises(ValueError, match=f"^test: world.mix is for hrl and mono; {method} trains on one world"):
        kind().updated({"world.mix": [part(envs=16)]}, "test")


def separate(mix, seed):
    """Each part of ``mix`` as the ``BatchSim`` a ``MixedBatch`` at ``seed`` holds."""
    sims, start = [], seed
    for scene, envs, keywords in TrainConfig().updated({"world.mix": mix, "num_envs": 4}, "t").world.parts():
        sims.append(BatchSim(scene, envs, **keywords, seed=start))
        start += envs
    return sims


def test_a_mixed_batch_plays_each_part_as_its_own_batchsim_does():
    mix = [{**MIX[0], "settings": {"time_limit": 4.0}}, {**MIX[1], "settings": {"time_limit": 4.0}}]
    keywords = TrainConfig().updated({"world.mix": mix, "num_envs": 4}, "t").world.parts()
    sim, parts = MixedBatch(keywords, seed=100), separate(mix, 100)
    assert (sim.num_envs, sim.seed, sim.subgoal_radius) == (4, 100, parts[0].subgoal_radius)
    assert "humans" not in sim.config and sim.config["laser_range"] == parts[0].config["laser_range"]
    seeds = np.array([7, 3, 9, 20])
    obs = sim.reset(seeds)
    each = [p.reset(seeds[s]) for p, s in zip(parts, sim.slices)]
    rng = np.random.default_rng(0)
    ended = 0
    for step in range(60):
        if step % 5 == 0:  # the obs dict the trainer holds is re-rendered in place
            offsets, mask = rng.normal(0, 3, (4, 2)).astype(np.float32), rng.random(4) < 0.5
            assert sim.set_subgoal_offsets(offsets, mask) is obs
            each = [p.set_subgoal_offsets(offsets[s], mask[s]) for p, s in zip(parts, sim.slices)]
        for key in obs:
            assert np.array_equal(obs[key], np.concatenate([o[key] for o in each])), key
        high, high_each = sim.observe(), [p.observe() for p in parts]
        assert np.array_equal(high["laser"], np.concatenate([o["laser"] for o in high_each]))
        actions = rng.normal(0, 1, (4, 2)).astype(np.float32)
        got = sim.step(actions, local=True)
        want = [p.step(actions[s], local=True) for p, s in zip(parts, sim.slices)]
        assert got[0] is obs
        for k in (1, 2, 3):
            assert np.array_equal(got[k], np.concatenate([w[k] for w in want])), k
        each = [w[0] for w in want]
        info = got[4]
        assert list(info["event"]) == [e for w in want for e in w[4]["event"]]
        for key, value in info["option"].items():
            assert np.array_equal(value, np.concatenate([w[4]["option"][key] for w in want])), key
        if "_episode" in info:
            ended += int(info["_episode"].sum())
            assert list(info["episode"]["outcome"]) == [o for p in parts for o in p.metrics()["outcome"]]
    assert ended >= 4, "every world ended an episode (time_limit 4 s is 16 steps)"
    state = sim.state()
    assert state["human_pos"].shape == (4, 3, 2) and np.isnan(state["human_pos"][1:, 2]).all()
    assert not state["human_present"][1:, 2].any() and state["human_present"][:, :2].all()  # padding is absent
    assert np.array_equal(state["human_pos"][1:, :2], parts[1].state()["human_pos"])
    assert np.array_equal(state["seed"], np.concatenate([p.state()["seed"] for p in parts]))
    assert sim.next_seed == max(p.next_seed for p in parts)
    with pytest.raises(ValueError, match=r"seeds must have shape \(4,\), got \(3,\)"):
        sim.reset([1, 2, 3])
    with pytest.raises(ValueError, match=r"^part 1 \(square\): .*humans"):
        MixedBatch([("circle", 1, {}), ("square", 1, {"humans": 10**6})])
    with pytest.raises(ValueError, match=r"^part 1 \(circle\): dt is 0.2 but part 0 \(circle\)'s is 0.25"):
        MixedBatch([("circle", 1, {}), ("circle", 1, {"dt": 0.2})])


def test_validation_splits_the_episodes_by_envs_and_pools_the_outcomes(tmp_path, monkeypatch):
    assert shares(500, [1, 1, 2, 1, 1, 2]) == [63, 63, 125, 62, 62, 125]
    assert (shares(4, [1, 3]), shares(2, [1, 1, 1]), shares(10, [1, 100])) == ([1, 3], [1, 1, 1], [1, 9])
    assert sum(shares(7, [1, 1, 1, 1, 50])) == 7 and min(shares(7, [1, 1, 1, 1, 50])) == 1
    trainer = Trainer(tiny(**{"world.mix": MIX, "val_episodes": 9}), tmp_path / "run")
    played = []
    real_play = hrlnav.hrl.trainer.play

    def recording_play(policy, scene, **kwargs):
        episodes = real_play(policy, scene, **kwargs)
        played.append((scene, kwargs, [e.outcome for e in episodes]))
        return episodes

    monkeypatch.setattr(hrlnav.hrl.trainer, "play", recording_play)
    result = trainer.validate()
    assert [(scene, kw["episodes"], kw["humans"], kw["stream"]) for scene, kw, _ in played] == [
        ("circle", 2, 3, "val"),
        ("square", 7, 2, "val"),
    ]
    assert played[1][1]["human_regoal"] is True and "human_regoal" not in played[0][1]
    assert result == Outcomes.of(o for *_, outcomes in played for o in outcomes)


def test_hrl_trains_on_a_mix_the_same_bits_each_time_resumes_exactly_and_saves_it(tmp_path):
    config = tiny(**{"world.mix": MIX, "steps": 160, "val_every": 80, "checkpoint_every": 80})
    runs = [Trainer(config, tmp_path / name) for name in ("a", "b", "c")]
    for trainer in runs:
        assert isinstance(trainer.sim, MixedBatch)
        assert [p.num_humans for p in trainer.sim.parts] == [3, 2]
    runs[0].run(), runs[1].run()
    runs[2].run(until=80)  # as if killed right after its first checkpoint
    runs[2] = resume(tmp_path / "c")
    a = runs[0]
    assert a.env_steps >= 160 and a.high_updates > 0 and a.updates > 0
    for other in runs[1:]:
        assert other.env_steps == a.env_steps
        assert all(torch.equal(x, y) for x, y in zip(weights(a), weights(other))), "same config, same bits"
    saved = tomllib.loads((tmp_path / "a" / "config.toml").read_text())["world"]
    assert saved["mix"] == MIX
    assert (tmp_path / "a" / "best.pt").exists()
    mono = Trainer(tiny(**{"world.mix": MIX, "steps": 40, "policy": "mono"}), tmp_path / "mono")
    mono.run()
    assert mono.env_steps >= 40 and mono.high_updates == 0


def test_train_reads_a_mix_from_the_config_file_only(tmp_path, capsys):
    path = tmp_path / "mix.toml"
    path.write_text(MIX_TOML)
    flags = [f"--{name.replace('_', '-')}={value}" for name, value in TINY.items() if name != "num_envs"]
    main(["train", "--config", str(path), "--out", str(tmp_path / "run"), *flags, "--steps", "40"])
    assert tomllib.loads((tmp_path / "run" / "config.toml").read_text())["world"]["mix"] == MIX
    with pytest.raises(SystemExit, match="the parts' envs sum to 4, but run.num_envs is 8"):
        main(["train", "--config", str(path), "--out", str(tmp_path / "refused"), "--num-envs", "8"])
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--mix" not in text and "a mix of worlds is the --config file's [world] mix" in text


def test_the_mix_recipe_branches_the_sweeps_circle_hierarchy_onto_crowds_and_obstacle_scenes():
    recipe = TrainConfig.from_toml(CONFIGS / "mix-hrl.toml")
    parts = {(scene, kw["humans"], kw.get("human_regoal", False)) for scene, _, kw in recipe.world.parts()}
    crowds = {(s, n) for s in ("circle", "square") for n in (5, 10, 20)}
    assert {(s, n) for s, n, _ in parts} == crowds | {("crossing", 10), ("doorway", 5), ("pillars", 10)}
    assert {s for s, _, regoal in parts if regoal} == {"circle", "square", "pillars"}, "never-clearing parts"
    assert (recipe.run.policy, recipe.run.num_envs, recipe.run.seed) == ("hrl", 10, 2)
    # The sweep's circle runs' learning settings (configs/retrained/circle-hrl.toml): a branch keeps them.
    assert (recipe.low.updates_per_step, recipe.high.updates_per_option) == (0.03125, 0.25)
