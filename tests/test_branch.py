"""``hrlnav train --branch``: a new run that continues another's checkpoint with other
settings (a fine-tune, a change of learning rate, another scene)."""

import csv
import tomllib

import pytest
import torch

from hrlnav.cli import main
from hrlnav.hrl import checkpoint
from hrlnav.hrl.trainer import WALL_CLOCK_FIELDS, Trainer, branch
from test_training import tiny, validated_at, weights


@pytest.fixture
def parent(tmp_path):
    """A run cut right after its first checkpoint (step 120 of 240)."""
    run = tmp_path / "parent"
    Trainer(tiny(steps=240, checkpoint_every=120, val_every=100, seed=3), run).run(until=120)
    return run


def test_a_branch_with_no_changes_continues_the_run_as_a_resume_would(tmp_path, parent):
    straight = Trainer(tiny(steps=240, checkpoint_every=120, val_every=100, seed=3), tmp_path / "straight")
    straight.run()
    child = branch(parent, tmp_path / "child", {})
    assert child.env_steps == straight.env_steps
    for x, y in zip(weights(straight), weights(child)):
        assert torch.equal(x, y)
    assert validated_at(tmp_path / "child") == validated_at(tmp_path / "straight")[1:], "the parent's are its own"
    logged = lambda run: [
        {k: v for k, v in row.items() if k not in WALL_CLOCK_FIELDS}  # noqa: E731
        for row in csv.DictReader((run / "progress.csv").open())
    ]
    assert logged(tmp_path / "child") == [r for r in logged(tmp_path / "straight") if int(r["env_steps"]) > 120], (
        "its rows are the uninterrupted run's after the branch point, losses and rates too"
    )
    record = tomllib.loads((tmp_path / "child" / "branched_from.toml").read_text())
    assert record == {"checkpoint": str((parent / "checkpoint.pt").resolve()), "env_steps": 120, "changed": {}}


def test_a_branch_learns_at_its_own_rates_and_keeps_its_own_best(tmp_path, parent):
    saved = checkpoint.load(parent / "checkpoint.pt")
    child = branch(
        parent / "checkpoint.pt", tmp_path / "child", {"high_actor_lr": "0.003", "scene": "square", "steps": "360"}
    )
    assert [g["lr"] for g in child.high_actor_opt.param_groups] == [0.003]
    assert child.actor_opt.param_groups[0]["lr"] == saved["nets"]["actor_opt"]["param_groups"][0]["lr"]
    assert (child.config.world.scene, child.env_steps) == ("square", 360)
    assert 'scene = "square"' in (tmp_path / "child" / "config.toml").read_text()
    changed = tomllib.loads((tmp_path / "child" / "branched_from.toml").read_text())["changed"]
    assert changed == {"high": {"actor_lr": 0.003}, "world": {"scene": "square"}, "run": {"steps": 360}}
    best = checkpoint.load(tmp_path / "child" / "best.pt")
    assert best["env_steps"] > 120, "best.pt is one of the branch's own validations, whatever the parent scored"


def test_a_branch_keeps_what_its_memories_and_random_streams_depend_on(tmp_path, parent):
    for changes, name in (
        ({"replay_size": "3000"}, "low.replay_size"),
        ({"seed": "4"}, "run.seed"),
        ({"high_collision_reward": "-5"}, "high.collision_reward"),
        ({"high.gamma": "0.5"}, "high.gamma"),
        ({"encoder": "24-degree"}, "run.encoder"),
        ({"width": "64"}, "run.width"),
        ({"steps": "120"}, "parent's steps too"),
    ):
        with pytest.raises(ValueError, match=name):
            branch(parent, tmp_path / name, changes)
        assert not (tmp_path / name).exists(), "nothing written"


def test_the_command_line_branches_and_names_its_mistakes(tmp_path, parent):
    main(
        [
            "train",
            "--branch",
            str(parent),
            "--out",
            str(tmp_path / "child"),
            "--steps",
            "200",
            "--high-actor-lr",
            "0.002",
        ]
    )
    assert tomllib.loads((tmp_path / "child" / "config.toml").read_text())["high"]["actor_lr"] == 0.002
    for argv, message in (
        (["--branch", str(parent)], "--out"),
        (["--branch", str(parent), "--resume", str(parent), "--out", "x"], "pick one"),
        (["--branch", str(tmp_path / "child"), "--out", str(tmp_path / "child")], "already holds"),
        (["--branch", str(tmp_path / "none"), "--out", str(tmp_path / "c2")], "does not exist"),
    ):
        with pytest.raises(SystemExit, match=message):
            main(["train", *argv])
