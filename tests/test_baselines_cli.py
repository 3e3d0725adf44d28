"""The learned baselines through the command line: ``hrlnav train --policy NAME`` and
``hrlnav eval --policy NAME``, in a subprocess as a user runs them, and the shipped
baseline files."""

import pathlib
import subprocess
import sys

import pytest

from hrlnav.policies import BASELINE_KINDS, SHIPPED, shipped_policy
from hrlnav.policies.harness import play

TINY = {
    "cadrl": ["--demo-episodes", "4", "--il-epochs", "1", "--steps", "200"],
    "lstm-rl": ["--demo-episodes", "4", "--il-epochs", "1", "--steps", "200"],
    "sarl": ["--demo-episodes", "4", "--il-epochs", "1", "--steps", "200"],
    "ppo-laser": ["--horizon", "32", "--minibatch", "32", "--epochs", "1", "--steps", "128"],
}


def hrlnav(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hrlnav.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("name", BASELINE_KINDS)
def test_train_then_eval_each_baseline_from_the_command_line(tmp_path, name):
    out = tmp_path / name
    common = ["--num-envs", "2", "--val-every", "100", "--val-episodes", "2", "--checkpoint-every", "100"]
    trained = hrlnav("train", "--policy", name, "--scene", "squeeze", "--out", str(out), *common, *TINY[name])
    assert trained.returncode == 0, trained.stderr
    assert (out / "config.toml").read_text().count(f'policy = "{name}"') == 1
    evaluated = hrlnav(
        "eval", "--policy", name, "--checkpoint", str(out / "best.pt"), "--scene", "squeeze", "--episodes", "2"
    )
    assert evaluated.returncode == 0, evaluated.stderr
    assert "success" in evaluated.stdout
    wrong = "sarl" if name != "sarl" else "cadrl"
    refused = hrlnav("eval", "--policy", wrong, "--checkpoint", str(out / "best.pt"), "--episodes", "2")
    assert refused.returncode != 0 and f"holds a {name} policy, not {wrong}" in refused.stderr


def test_train_help_lists_the_chosen_methods_settings():
    value = hrlnav("train", "--policy", "sarl", "--help").stdout
    ppo = hrlnav("train", "--policy", "ppo-laser", "--help").stdout
    assert "--demo-episodes" in value and "--gae-lambda" not in value
    assert "--gae-lambda" in ppo and "--demo-episodes" not in ppo


SHIPPED_BASELINES = sorted(p for kind in BASELINE_KINDS for p in SHIPPED.glob(f"*-{kind}.pt"))


@pytest.mark.parametrize("path", SHIPPED_BASELINES, ids=lambda p: p.stem)
def test_each_shipped_baseline_loads_and_plays(path):
    kind = next(k for k in BASELINE_KINDS if path.stem.endswith("-" + k))
    scene = path.stem.removesuffix("-" + kind)
    policy = shipped_policy(kind, scene)
    assert policy.name == kind and not policy.guard.protect
    episodes = play(policy, scene, episodes=2, stream="test")
    assert len(episodes) == 2 and all(e.outcome in ("success", "collision", "timeout") for e in episodes)


def test_every_baseline_ships_for_every_scene():
    assert [p.stem for p in SHIPPED_BASELINES] == sorted(
        f"{scene}-{kind}" for scene in ("squeeze", "circle", "square", "concentric") for kind in BASELINE_KINDS
    )


@pytest.mark.parametrize("path", SHIPPED_BASELINES, ids=lambda p: p.stem)
def test_each_shipped_baseline_was_trained_by_its_recipe(path):
    """configs/SCENE-NAME.toml holds the settings the shipped file's run trained with."""
    from hrlnav.hrl import checkpoint
    from hrlnav.methods import method, saved_policy

    saved = checkpoint.load(path)["config"]
    config_class = method(saved_policy(saved)).config_class()
    recipe = pathlib.Path(__file__).resolve().parents[1] / "configs" / f"{path.stem}.toml"
    assert config_class.from_toml(recipe) == config_class().updated(saved, str(path))
