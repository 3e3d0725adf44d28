"""``TrainConfig.validate``: every field has a type and a range, and a value outside
them is refused where it comes in (TOML, flags, a branch, a Trainer), naming the
field (``low.tau``), the value and what it may be. And the config's shape: nested
sections, at most 49 fields (the last three the deployment-only opening snap, wait and time),
one docstring line each, old flat files migrated."""

import dataclasses
import math

import pytest

from hrlnav.hrl.config import CHOICES, RANGES, SEEDS, TrainConfig, field_docs, migrate_flat

TYPES = TrainConfig.field_types()
FREE_TEXT: set[str] = set()
#: Tables of settings and the mix of worlds, which the world checks itself
#: (tests/test_train_world.py, tests/test_train_mix.py).
TABLES = {"world.settings", "world.mix"}


def replaced(config, name, value):
    """``config`` with ``section.field`` set, unchecked."""
    section, leaf = name.split(".")
    return dataclasses.replace(config, **{section: dataclasses.replace(getattr(config, section), **{leaf: value})})


def test_the_config_is_nested_in_five_sections_of_at_most_49_fields_with_one_line_docs():
    assert list(TrainConfig.sections()) == ["world", "guard", "low", "high", "run"]
    assert len(TYPES) <= 49, f"{len(TYPES)} fields"
    for section, kind in TrainConfig.sections().items():
        docs = field_docs(kind)
        for field in dataclasses.fields(kind):
            assert field.name in docs, f"{section}.{field.name} has no docstring"
    import inspect

    source = "".join(inspect.getsource(kind) for kind in TrainConfig.sections().values())
    for line in source.splitlines():
        if line.strip().startswith('"""') and not line.strip().endswith('"""') and line.startswith("    " * 1):
            assert line.startswith("    ") and not line.startswith("     "), "class docstrings only span lines"
    assert not any(
        ch.isdigit() and "README" in doc
        for kind in TrainConfig.sections().values()
        for doc in field_docs(kind).values()
        for ch in doc
    ), "evidence lives in docs/, not docstrings"


def test_a_flat_config_from_before_nesting_is_migrated_and_dropped_experiments_are_checked():
    old = {
        "scene": "square",
        "gamma": 0.5,
        "high_gamma": 0.9,
        "high_actor_lr": 3e-5,
        "goal_snap_distance": 1.0,
        "high_via_spread": 0.0,
        "high_via_share": 0.5,
        "high_mirror": False,
        "humans": None,
        "init_actors": "",
        "high_demo_rounds": 5,
    }  # only meant anything with high_demo_via on
    c = TrainConfig.of_saved(old, "old.pt", resuming=True)
    assert (c.world.scene, c.low.gamma, c.high.gamma, c.high.actor_lr, c.high.goal_snap_distance) == (
        "square",
        0.5,
        0.9,
        3e-5,
        1.0,
    )
    assert c.high.subgoal_pace is False, "a flat file that lacks a setting trained before it existed"
    assert migrate_flat({"high_mirror": True, "init_actors": "x.pt"})[1] == {"high_mirror": True, "init_actors": "x.pt"}
    used = {**old, "high_demo_via": 6.0, "high_self_imitation": 2.0}
    assert TrainConfig.of_saved(used, "old.pt").world.scene == "square", "it still loads for evaluation"
    with pytest.raises(
        ValueError,
        match="old.pt trained with high_demo_rounds = 5, high_demo_via = 6.0, "
        "high_self_imitation = 2.0: settings this version no longer has",
    ):
        TrainConfig.of_saved(used, "old.pt", resuming=True)
    with pytest.raises(ValueError, match="unknown setting 'no_such_thing'"):
        TrainConfig.of_saved({"no_such_thing": 1}, "old.pt")
    assert TrainConfig.of_saved(TrainConfig().as_dict(), "new.pt") == TrainConfig()


def base(kind):
    return next(t for t in (getattr(kind, "__args__", None) or (kind,)) if t is not type(None))


def bad_values(name: str) -> list:
    """Values ``name`` must refuse: of the wrong type, and just outside its range."""
    kind = base(TYPES[name])
    values: list = [[1, 2]]
    if name in TABLES:
        return values + [5, "x", {"a": [1]}, {1: 2.0}]
    if kind is bool:
        return values + ["maybe", 1, 0.0]
    if kind is str:
        return values + [5] + (["no-such-choice"] if name in CHOICES else [])
    values += ["many", True]
    r = RANGES[name]
    if kind is int:
        values.append(1.5)
    else:
        values += [math.nan] + ([math.inf, -math.inf] if r.finite else [-math.inf])
    step = 1 if kind is int else 1e-9
    if r.low is not None:
        values.append(r.low if r.low_open else r.low - step)
    if r.high is not None:
        values.append(r.high if r.high_open else r.high + step)
    return values


def test_every_field_has_a_type_and_a_range_or_choices():
    for name, kind in TYPES.items():
        if name in FREE_TEXT or name in TABLES or base(kind) is bool:
            continue
        assert name in RANGES or name in CHOICES, f"{name} has no range"
    assert set(RANGES) | set(CHOICES) <= set(TYPES)


@pytest.mark.parametrize("name", sorted(TYPES))
def test_every_field_refuses_bad_values_by_name(name):
    for value in bad_values(name):
        with pytest.raises(ValueError, match=rf"^test: {name} (must|cannot)"):
            TrainConfig().updated({name: value}, "test")
        direct = replaced(TrainConfig(), name, value)
        with pytest.raises(ValueError, match=rf"^{name} must"):
            direct.validate()


@pytest.mark.parametrize("name", sorted(RANGES))
def test_the_ends_of_each_range_are_accepted(name):
    r, kind = RANGES[name], base(TYPES[name])
    if name == "world.humans":  # the simulator's own bound; 10,000 humans need a larger world
        assert TrainConfig().updated({name: 10_000, "scene": "square", "size": 400.0}, "test").get(name) == 10_000
        assert TrainConfig().updated({name: 0}, "test").get(name) == 0
        return
    for end, is_open, inward in ((r.low, r.low_open, 1), (r.high, r.high_open, -1)):
        if end is None:
            continue
        value = end + inward * (1 if kind is int else 1e-6) if is_open else end
        assert TrainConfig().updated({name: value}, "test").get(name) == value


def test_the_messages_give_the_value_and_the_range():
    cases = {
        "tau": (math.nan, "low.tau must be in (0, 1], got nan"),
        "val_episodes": (0, "run.val_episodes must be >= 1, got 0 (allowed: >= 1 and <= 1,000,000)"),
        "num_envs": (10**9, "run.num_envs must be <= 4,096, got 1000000000 (allowed: >= 1 and <= 4,096)"),
        "seed": (SEEDS, "run.seed must be <= 4,294,967,295, got 4294967296 (allowed: >= 0 and <= 4,294,967,295)"),
        "actor_lr": (0.0, "low.actor_lr must be finite and > 0, got 0.0"),
        "high_actor_lr": (0.0, "high.actor_lr must be finite and > 0, got 0.0"),
        "high_collision_reward": (math.inf, "high.collision_reward must be finite, got inf"),
        "success_share": (1.0, "low.success_share must be in (0, 1)"),
    }
    for name, (value, message) in cases.items():
        with pytest.raises(ValueError) as e:
            TrainConfig().updated({name: value}, "flags")
        assert str(e.value).startswith(f"flags: {message}"), str(e.value)
        assert "\n" not in str(e.value)
    assert TrainConfig().updated({"seed": SEEDS - 1}, "test").run.seed == SEEDS - 1


def test_toml_is_typed_and_flags_are_text():
    for text, message in (
        ("[run]\nsteps = [1, 2]", "run.steps must be int, got [1, 2] (an array)"),
        ("[run]\nsteps = 1979-05-27", "run.steps must be int, got datetime.date(1979, 5, 27) (a date)"),
        ('[low]\ntau = "0.1"', "low.tau must be float, got '0.1' (a string)"),
        ("[guard]\nprotect = 1", "guard.protect must be bool, got 1"),
        ("[world]\nscene = 5", "world.scene must be str, got 5"),
        ("[run]\npolicy = 07:32:00", "run.policy must be str"),
        ("run = 5", "run is a section ([run]), got 5"),
        ("[run.steps]\nx = 1", "run.steps must be int, got {'x': 1} (a table)"),
    ):
        with pytest.raises(
            ValueError,
            match="^run.toml: "
            + message.replace("(", r"\(")
            .replace(")", r"\)")
            .replace("[", r"\[")
            .replace("]", r"\]")
            .replace("{", r"\{")
            .replace("}", r"\}"),
        ):
            TrainConfig.from_toml_text(text, "run.toml")
    c = TrainConfig().updated({"tau": "0.1", "steps": "3e5", "protect": "false"}, "command line")
    assert (c.low.tau, c.run.steps, c.guard.protect) == (0.1, 300_000, False)
    assert TrainConfig.from_toml_text("[run]\nsteps = 3e5\n").run.steps == 300_000
    assert TrainConfig.from_toml_text(TrainConfig().to_toml()) == TrainConfig()


def test_a_trainer_checks_a_config_made_directly(tmp_path):
    from hrlnav.hrl.trainer import Trainer

    with pytest.raises(ValueError, match="tau must be in"):
        Trainer(replaced(TrainConfig(), "low.tau", math.nan), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_a_branch_checks_its_changes(tmp_path):
    from hrlnav.hrl.trainer import Trainer, branch
    from test_training import tiny

    parent = tmp_path / "parent"
    Trainer(tiny(scene="squeeze", steps=80, checkpoint_every=40, val_every=1000), parent).run(until=40)
    for changes, message in (
        ({"tau": "nan"}, "command line: low.tau must be in"),
        ({"val_episodes": "0"}, "command line: run.val_episodes must be >= 1"),
    ):
        with pytest.raises(ValueError, match=message):
            branch(parent, tmp_path / "child", changes)
    (tmp_path / "b.toml").write_text('[low]\ncritic_lr = "fast"\n')
    with pytest.raises(ValueError, match="b.toml: low.critic_lr must be float, got 'fast'"):
        branch(parent, tmp_path / "child", {}, tmp_path / "b.toml")
    assert not (tmp_path / "child").exists()
