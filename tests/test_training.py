"""Training, checkpoints and the command line, on tiny budgets."""

import csv
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import torch

import hrlnav
from hrlnav.hrl import checkpoint
from hrlnav.hrl.config import TrainConfig
from hrlnav.hrl.trainer import Trainer, resume
from hrlnav.policies import BASELINE_KINDS, HIERARCHICAL_KINDS, LearnedPolicy, export_policy
from hrlnav.sim import Guard

TINY = dict(
    num_envs=4,
    learning_starts=64,
    high_learning_starts=8,
    batch_size=16,
    high_batch_size=8,
    replay_size=2_000,
    high_replay_size=200,
    high_target_every=4,
    val_every=10_000,
    val_episodes=4,
    updates_per_step=0.25,
    high_updates_per_option=2.0,
)


def tiny(**changes) -> TrainConfig:
    return TrainConfig().updated({**TINY, **changes}, "test")


def weights(trainer: Trainer) -> list[torch.Tensor]:
    return [
        p.detach().clone()
        for net in (trainer.actor, trainer.critic, trainer.high_actor, trainer.high_critic)
        for p in net.parameters()
    ]


def test_config_fills_from_defaults_then_toml_then_flags(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text('[world]\nscene = "square"\n[run]\nsteps = 1000\n[low]\ngamma = 0.5\n[high]\ngamma = 0.9\n')
    c = TrainConfig.from_toml(path).updated({"steps": "2000"}, "command line")
    assert (c.world.scene, c.run.steps, c.low.gamma, c.high.gamma, c.low.batch_size) == ("square", 2000, 0.5, 0.9, 128)
    assert TrainConfig.from_toml_text(c.to_toml()) == c
    assert c.to_toml().startswith('[world]\nscene = "square"\n'), "config.toml is written nested"


@pytest.mark.parametrize(
    "values, fragment",
    [
        ({"gama": 0.5}, "unknown setting 'gama'"),
        ({"steps": "many"}, "steps must be int"),
        ({"steps": 0}, "steps must be >= 1"),
        ({"policy": "ppo"}, "policy must be hrl or mono"),
        ({"protect": "maybe"}, "protect must be bool"),
    ],
)
def test_bad_settings_name_themselves(values, fragment):
    with pytest.raises(ValueError, match=fragment):
        TrainConfig().updated(values, "test")


def validated_at(run: pathlib.Path) -> list[int]:
    """The env steps of the validations in a run's progress.csv."""
    with (run / "progress.csv").open() as f:
        return [int(row["env_steps"]) for row in csv.DictReader(f) if row["val_success"]]


def test_same_seed_gives_the_same_run_and_resume_continues_it_exactly(tmp_path):
    config = tiny(steps=240, checkpoint_every=120, val_every=100, seed=3)
    straight = Trainer(config, tmp_path / "a")
    straight.run()
    again = Trainer(config, tmp_path / "b")
    again.run()
    for x, y in zip(weights(straight), weights(again)):
        assert torch.equal(x, y), "same seed, same bits"
    assert straight.updates > 0 and straight.high_updates > 0, "both levels learned something"

    interrupted = Trainer(config, tmp_path / "c")
    interrupted.run(until=120)  # as if killed right after its first checkpoint
    resumed = resume(tmp_path / "c")
    assert resumed.env_steps == straight.env_steps
    for x, y in zip(weights(straight), weights(resumed)):
        assert torch.equal(x, y), "resume continues the same run"
    assert len(validated_at(tmp_path / "a")) == 3
    assert validated_at(tmp_path / "c") == validated_at(tmp_path / "a"), "and validates where it would have"


def test_a_shorter_run_on_a_longer_runs_noise_schedule_learns_what_that_run_had_by_then(tmp_path):
    schedule = dict(checkpoint_every=240, val_every=240)
    longer = Trainer(tiny(steps=480, **schedule), tmp_path / "longer")
    longer.run(until=240)
    shorter = Trainer(tiny(steps=240, noise_steps=480, **schedule), tmp_path / "shorter")
    shorter.run()
    for x, y in zip(weights(longer), weights(shorter)):
        assert torch.equal(x, y), "the same schedule, the same bits"
    own = Trainer(tiny(steps=240, **schedule), tmp_path / "own")
    own.run()
    assert not all(torch.equal(x, y) for x, y in zip(weights(shorter), weights(own))), "noise over its own steps"


def episode_seeds(trainer: Trainer) -> list[int]:
    """Every train-stream seed ``trainer`` starts an episode at while it runs."""
    seeds, reset = [], trainer.sim.reset

    def recording_reset(start):
        seeds.extend(int(s) for s in start)
        return reset(start)

    trainer.sim.reset = recording_reset
    step = trainer.sim.step

    def recording_step(*args, **kwargs):
        before = trainer.sim.next_seed
        out = step(*args, **kwargs)
        seeds.extend(range(before, trainer.sim.next_seed))  # the autoresets of this step
        return out

    trainer.sim.step = recording_step
    trainer.run()
    return seeds


def test_the_worlds_restart_at_unused_seeds_after_a_checkpoint(tmp_path):
    fresh = episode_seeds(Trainer(tiny(scene="square", steps=800, checkpoint_every=200), tmp_path / "fresh"))
    assert len(fresh) > 12, "several episodes and restarts"
    assert len(set(fresh)) == len(fresh), "no seed trains twice"
    old_rule = tiny(scene="square", steps=800, checkpoint_every=200, fresh_seeds_after_checkpoint=False)
    replayed = episode_seeds(Trainer(old_rule, tmp_path / "old"))
    assert len(set(replayed)) < len(replayed), "the old rule replays seeds after each checkpoint"


def test_mono_trains_without_a_high_level(tmp_path):
    t = Trainer(tiny(policy="mono", steps=120, checkpoint_every=1000), tmp_path / "m")
    t.run()
    assert t.high_updates == 0 and t.updates > 0
    policy = LearnedPolicy.load(tmp_path / "m" / "best.pt")
    assert policy.high is None and policy.name == "mono"


def test_a_run_with_wider_encoder_cells_ships_them_in_its_policy_file(tmp_path):
    t = Trainer(tiny(steps=120, checkpoint_every=1000, encoder="24-degree"), tmp_path / "w")
    t.run()
    export_policy(tmp_path / "w" / "best.pt", tmp_path / "w.pt")
    policy = LearnedPolicy.load(tmp_path / "w.pt")
    assert policy.low.kernels == policy.high.kernels == (8, 3) == t.actor.kernels  # type: ignore[union-attr]
    shipped = pathlib.Path(hrlnav.__file__).parent / "policies" / "circle-hrl.pt"
    assert LearnedPolicy.load(shipped).low.kernels == (4, 2), "older files: 8-degree cells"


def test_an_exported_policy_acts_as_the_run_did(tmp_path):
    t = Trainer(tiny(steps=120, checkpoint_every=1000), tmp_path / "h")
    t.run()
    export_policy(tmp_path / "h" / "best.pt", tmp_path / "small.pt")
    full, small = LearnedPolicy.load(tmp_path / "h" / "best.pt"), LearnedPolicy.load(tmp_path / "small.pt")
    assert small.guard == full.guard == Guard(True, 0.4, True, 0.5), "the policy keeps the guard it trained under"
    assert checkpoint.load(tmp_path / "small.pt")["config"] == t.config.as_dict(), "new files store the nested config"
    assert (
        small.high is not None and (tmp_path / "small.pt").stat().st_size < (tmp_path / "h" / "best.pt").stat().st_size
    )
    laser, vector = torch.rand(4, 9, 360) * 6, torch.rand(4, 5)
    with torch.no_grad():
        torch.testing.assert_close(small.low(laser, vector), full.low(laser, vector), atol=2e-2, rtol=0)


def test_a_narrower_network_trains_and_loads_at_its_width(tmp_path):
    """``run.width`` sizes every network of both levels, and the policy file keeps it: a
    file loads at the width it was trained at (files from before keep 128)."""
    t = Trainer(tiny(steps=120, checkpoint_every=1000, width=16), tmp_path / "h")
    t.run()
    for net in (t.actor, t.critic, t.high_actor, t.high_critic):
        assert net.encoder.out.out_features == 16 and net.head[0].out_features == 16
    export_policy(tmp_path / "h" / "best.pt", tmp_path / "small.pt")
    small = LearnedPolicy.load(tmp_path / "small.pt")
    assert small.high is not None and small.low.width == small.high.width == 16
    laser, vector = torch.rand(4, 9, 360) * 6, torch.rand(4, 5)
    with torch.no_grad():
        torch.testing.assert_close(small.low(laser, vector), t.actor(laser, vector), atol=2e-2, rtol=0)
        torch.testing.assert_close(small.high(laser, vector), t.high_actor(laser, vector), atol=2e-2, rtol=0)


def test_an_exported_policy_can_be_deployed_with_another_guard_and_snap(tmp_path):
    t = Trainer(tiny(steps=120, checkpoint_every=1000), tmp_path / "h")
    t.run()
    meta = export_policy(
        tmp_path / "h" / "best.pt",
        tmp_path / "d.pt",
        {
            "orca_safety_margin": "0.3",
            "orca_margin_scales_with_speed": False,
            "orca_imminent_horizon": 1,
            "goal_snap_distance": 1,
        },
    )
    assert meta["deployment"] == {
        "guard.orca_safety_margin": 0.3,
        "guard.orca_margin_scales_with_speed": False,
        "guard.orca_imminent_horizon": 1.0,
        "high.goal_snap_distance": 1.0,
    }
    deployed = LearnedPolicy.load(tmp_path / "d.pt")
    assert deployed.guard == Guard(True, 0.3, False, 1.0) and deployed.rule.goal_snap_distance == 1.0
    assert checkpoint.load(tmp_path / "d.pt")["config"]["guard"]["orca_safety_margin"] == 0.4, (
        "the training record stays"
    )
    again = export_policy(tmp_path / "d.pt", tmp_path / "e.pt", {"high.goal_snap_distance": 0.5})
    assert again["deployment"] == {**meta["deployment"], "high.goal_snap_distance": 0.5}, "a re-export keeps the rest"
    with pytest.raises(ValueError, match="cannot deploy with low.gamma"):
        export_policy(tmp_path / "h" / "best.pt", tmp_path / "x.pt", {"gamma": 0.9})
    with pytest.raises(ValueError, match="guard.orca_safety_margin must be finite and >= 0, got -1"):
        export_policy(tmp_path / "h" / "best.pt", tmp_path / "x.pt", {"orca_safety_margin": -1})
    assert not (tmp_path / "x.pt").exists(), "a refused export leaves no file"


ALL_SHIPPED = sorted((pathlib.Path(hrlnav.__file__).parent / "policies").glob("*.pt"))
#: The hierarchy's and mono's files; the learned baselines' are tests/test_baselines_cli.py's.
SHIPPED = [p for p in ALL_SHIPPED if not p.stem.endswith(tuple("-" + k for k in BASELINE_KINDS))]


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_policies_load_and_run(path):
    from hrlnav.evaluation.evaluate import evaluate

    scene, kind = path.stem.rsplit("-", 1)
    scene = "circle" if scene == "mix" else scene  # the mix's first part: circle, 5 humans
    policy = LearnedPolicy.load(path)
    assert (policy.high is not None) == (kind in HIERARCHICAL_KINDS)
    # Trained weights, not stray ones: the heads moved well away from their near-zero
    # start, and on 50 test episodes the policy scores near the validation success it
    # was exported with (50 episodes: a binomial spread of up to 0.07).
    for actor in (policy.low, policy.high):
        if actor is not None:
            assert actor.head[2].weight.abs().max() > 0.05
    validated = checkpoint.load(path)["val_success"]
    report = evaluate(policy, scene, episodes=50).summary()
    assert report["success"]["rate"] >= validated - 0.2


CONFIGS = pathlib.Path(__file__).resolve().parents[1] / "configs"


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_each_shipped_policy_has_a_recipe_that_is_its_saved_config(path):
    """configs/SCENE-POLICY.toml holds the settings the shipped file's run trained with:
    the recipe read as a config equals the file's saved config read as one (for the
    route copy: ``RouteConfig``, from the saved route run's flat config)."""
    saved = checkpoint.load(path)["config"]
    recipe = CONFIGS / f"{path.stem}.toml"
    assert recipe.exists(), f"no recipe {recipe}"
    if path.stem.endswith("-route"):
        from hrlnav.baselines.route import RouteConfig

        assert RouteConfig.from_toml(recipe) == RouteConfig.of_saved(saved, str(path))
        return
    assert TrainConfig.from_toml(recipe) == TrainConfig.of_saved(saved, str(path), resuming=True)


@pytest.mark.parametrize("path", [p for p in SHIPPED if not p.stem.endswith("-route")], ids=lambda p: p.stem)
def test_each_shipped_policy_is_deployed_as_its_recipes_export_line_says(path):
    """The ``--deploy`` settings of the ``hrlnav export`` line in the recipe's head are
    the file's: it runs as its recipe says it was shipped."""
    from hrlnav.policies.learned import deployed_config

    recipe = CONFIGS / f"{path.stem}.toml"
    (line,) = [line for line in recipe.read_text().splitlines() if line.startswith("#   hrlnav export")]
    words = line.split()
    said = dict(words[k + 1].split("=", 1) for k, word in enumerate(words) if word == "--deploy")
    payload = checkpoint.load(path)
    assert deployed_config({**payload, "deployment": said}, str(recipe)) == deployed_config(payload, str(path))


@pytest.mark.parametrize("scene", ["squeeze", "circle", "square"])
def test_the_fast_recipes_are_the_retrained_ones_with_24_degree_cells_for_half_their_steps(scene):
    retrained = TrainConfig.from_toml(CONFIGS / "retrained" / f"{scene}-hrl.toml")
    fast = TrainConfig.from_toml(CONFIGS / "fast" / f"{scene}-hrl.toml")
    steps = retrained.run.steps
    assert retrained.changes(fast) == {"run.encoder": "24-degree", "run.steps": steps // 2, "low.noise_steps": steps}


#: Recipes whose policy is not trained yet: each leaves this list when its file ships.
AWAITING_THEIR_RUN: tuple[str, ...] = ()


def test_every_recipe_belongs_to_a_shipped_policy():
    shipped = [p.stem for p in ALL_SHIPPED]
    assert not set(AWAITING_THEIR_RUN) & set(shipped), "a recipe awaiting its run has shipped: take it off the list"
    assert sorted(p.stem for p in CONFIGS.glob("*.toml")) == sorted([*shipped, *AWAITING_THEIR_RUN])
    for stem in AWAITING_THEIR_RUN:
        TrainConfig.from_toml(CONFIGS / f"{stem}.toml")  # it reads and checks as a config


def test_a_checkpoint_that_cannot_be_written_in_full_says_so_and_leaves_the_old_one(tmp_path):
    """A file-size limit stands in for a full disk: the write stops short."""
    script = f"""
import resource, signal, sys
import numpy as np
from hrlnav.hrl import checkpoint
path = {str(tmp_path / "run.pt")!r}
checkpoint.save({{"x": np.arange(3)}}, path)
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (1 << 20, 1 << 20))
try:
    checkpoint.save({{"x": np.zeros(1 << 20)}}, path)
except OSError as e:
    print(e)
    sys.exit(3)
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert out.returncode == 3, out.stderr
    assert "could not write checkpoint" in out.stdout and "run.pt" in out.stdout and "disk full" in out.stdout
    assert checkpoint.load(tmp_path / "run.pt")["x"].tolist() == [0, 1, 2], "the old checkpoint stays whole"
    assert [p.name for p in tmp_path.iterdir()] == ["run.pt"], "no temporary file is left behind"


def test_truncated_foreign_and_missing_checkpoints_give_clear_errors(tmp_path):
    good = tmp_path / "good.pt"
    checkpoint.save({"config": {}, "x": np.arange(3)}, good)
    data = good.read_bytes()
    (tmp_path / "cut.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated or corrupt"):
        checkpoint.load(tmp_path / "cut.pt")
    torch.save({"weights": torch.zeros(2)}, tmp_path / "foreign.pt")
    with pytest.raises(ValueError, match="not an hrlnav checkpoint"):
        checkpoint.load(tmp_path / "foreign.pt")
    with pytest.raises(ValueError, match="does not exist"):
        checkpoint.load(tmp_path / "missing.pt")
    with pytest.raises(ValueError, match="does not hold hrlnav actors"):
        LearnedPolicy.load(good)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut.pt", "foreign.pt", "good.pt"], "no temporaries left"


def test_train_then_eval_from_the_command_line(tmp_path):
    run = tmp_path / "run"
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in TINY.items()]
    train = subprocess.run(
        [
            sys.executable,
            "-m",
            "hrlnav.cli",
            "train",
            "--scene",
            "squeeze",
            "--steps",
            "100",
            "--out",
            str(run),
            *flags,
        ],
        capture_output=True,
        text=True,
    )
    assert train.returncode == 0, train.stderr
    assert {"config.toml", "progress.csv", "checkpoint.pt", "best.pt"} <= {p.name for p in run.iterdir()}
    again = subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", "train", "--steps", "100", "--out", str(run)],
        capture_output=True,
        text=True,
    )
    assert again.returncode != 0 and "--resume" in again.stderr
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "hrlnav.cli",
            "eval",
            "--scene",
            "squeeze",
            "--checkpoint",
            str(run / "best.pt"),
            "--episodes",
            "5",
            "--json",
            str(tmp_path / "r.json"),
        ],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert "success rate" in out.stdout and "invisible to humans" in out.stdout
    assert (tmp_path / "r.json").exists()
    bad = subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", "eval", "--checkpoint", str(tmp_path / "r.json")],
        capture_output=True,
        text=True,
    )
    assert bad.returncode != 0 and "truncated or corrupt" in bad.stderr


def test_a_collision_penalty_reaches_the_high_levels_memory_only_for_collided_options(tmp_path):
    runs = {}
    for penalty in (0.0, -100.0):
        t = Trainer(tiny(steps=400, checkpoint_every=1000, high_collision_reward=penalty), tmp_path / str(penalty))
        t.run()
        runs[penalty] = t.high_replay.reward[: len(t.high_replay)].copy()
    plain, penalised = runs[0.0], runs[-100.0]
    assert plain.min() > -50, "the spec's option reward is a few tenths at worst"
    hit = penalised < -50
    assert 0 < hit.sum() < len(penalised), "some options collided, most did not"


def test_a_bootstrapped_high_level_links_each_option_to_the_next_ones_start(tmp_path):
    t = Trainer(tiny(steps=300, checkpoint_every=1000, high_gamma=0.5), tmp_path / "g")
    t.run()
    n = len(t.high_replay)
    end, next_laser = t.high_replay.end[:n], t.high_replay.next_laser[:n]
    goes_on = end == 0
    assert 0 < goes_on.sum() < n, "some options are followed by another, some end their episode"
    assert np.all(next_laser[goes_on].max(axis=(1, 2)) > 0), "an option that goes on knows the next start"
    assert np.all(next_laser[~goes_on] == 0), "an episode's last option has none"
    one_step = Trainer(tiny(steps=300, checkpoint_every=1000), tmp_path / "s")
    one_step.run()
    assert not one_step.high_replay.bootstrapped and "next_laser" not in one_step.high_replay.state_dict(), (
        "the spec's scheme keeps no next starts"
    )
    with pytest.raises(ValueError, match="high.gamma must be in"):
        tiny(high_gamma=1.0)


def test_export_deploy_flags_are_checked_by_name(tmp_path):
    import subprocess
    import sys

    source = SHIPPED[0]
    run = lambda *flags: subprocess.run(
        [
            sys.executable,
            "-m",
            "hrlnav.cli",
            "export",
            "--checkpoint",
            str(source),  # noqa: E731
            "--out",
            str(tmp_path / "p.pt"),
            *flags,
        ],
        capture_output=True,
        text=True,
    )
    for flag, message in (
        ("goal_snap_distance", "--deploy takes NAME=VALUE, got 'goal_snap_distance'"),
        ("gamma=0.9", "cannot deploy with low.gamma"),
        ("orca_margin_scales_with_speed=maybe", "orca_margin_scales_with_speed must be bool"),
    ):
        out = run("--deploy", flag)
        assert out.returncode != 0 and message in out.stderr and "Traceback" not in out.stderr, out.stderr
    assert not (tmp_path / "p.pt").exists()
    out = run("--deploy", "orca_safety_margin=0.35")
    assert out.returncode == 0 and "deployed with" in out.stdout and "orca_safety_margin = 0.35" in out.stdout, (
        out.stderr
    )
    assert LearnedPolicy.load(tmp_path / "p.pt").guard.orca_safety_margin == 0.35


def test_a_memory_saves_its_filled_rows_only_and_restores_to_full_capacity():
    from hrlnav.hrl.replay import TransitionBuffer

    buffer = TransitionBuffer(1_000)
    rows = np.full((3, 9, 360), 2.5, np.float16)
    buffer.add(
        rows, np.ones((3, 5)), np.ones((3, 2)), np.arange(3), rows, np.ones((3, 5)), np.zeros(3), np.full(3, 0.5)
    )
    state = buffer.state_dict()
    assert state["laser"].shape == (3, 9, 360) and state["capacity"] == 1_000
    again = TransitionBuffer(1)
    again.load_state_dict(state)
    assert again.laser.shape == (1_000, 360, 9) and len(again) == 3, "stored beam by beam"
    assert again.reward[:3].tolist() == [0, 1, 2] and again.pace[:4].tolist() == [0.5, 0.5, 0.5, 1.0]
    full = {
        k: (np.concatenate([v, np.zeros((997, *v.shape[1:]), v.dtype)]) if isinstance(v, np.ndarray) else v)
        for k, v in state.items()
    }
    older = TransitionBuffer(1)
    older.load_state_dict(full)  # checkpoints before this kept every row
    np.testing.assert_array_equal(older.laser, again.laser)


def test_a_laser_is_stored_with_the_same_bits_as_an_observation_or_as_a_stored_row():
    from hrlnav.hrl.replay import TransitionBuffer, stored_lasers

    laser = np.random.default_rng(0).uniform(0, 6, (4, 9, 360)).astype(np.float32)
    rows = stored_lasers(laser)
    assert rows.dtype == np.float16 and rows.shape == (4, 360, 9)
    np.testing.assert_array_equal(rows, laser.transpose(0, 2, 1).astype(np.float16))  # numpy's rounding
    as_obs, as_rows = TransitionBuffer(10), TransitionBuffer(10)
    rest = (np.ones((4, 5)), np.ones((4, 2)), np.arange(4), np.ones((4, 5)), np.zeros(4), np.ones(4))
    as_obs.add(laser, *rest[:3], laser, *rest[3:])
    as_rows.add(rows, *rest[:3], rows, *rest[3:])
    np.testing.assert_array_equal(as_obs.laser, as_rows.laser)
    np.testing.assert_array_equal(as_obs.take(np.arange(4))["laser"].numpy(), laser.astype(np.float16))


def test_a_low_level_that_never_learns_keeps_no_memory(tmp_path):
    t = Trainer(tiny(steps=300, checkpoint_every=1000, updates_per_step=0.0), tmp_path / "h")
    t.run()
    assert len(t.replay) == 0 and len(t.high_replay) > 0
