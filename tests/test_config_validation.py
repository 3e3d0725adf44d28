"""``TrainConfig.validate``: every field has a type and a range, and a value outside
them is refused where it comes in (TOML, flags, a branch, a Trainer), naming the
field, the value and what it may be."""

import dataclasses
import math

import pytest

from hrlnav.config import CHOICES, RANGES, SEEDS, TrainConfig

TYPES = TrainConfig.field_types()
FREE_TEXT = {"init_actors"}  # any path (checked when the run starts)


def base(kind):
    return next(t for t in (getattr(kind, "__args__", None) or (kind,)) if t is not type(None))


def bad_values(name: str) -> list:
    """Values ``name`` must refuse: of the wrong type, and just outside its range."""
    kind = base(TYPES[name])
    values: list = [[1, 2]]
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
        if name in FREE_TEXT or base(kind) is bool:
            continue
        assert name in RANGES or name in CHOICES, f"{name} has no range"
    assert set(RANGES) | set(CHOICES) <= set(TYPES)


@pytest.mark.parametrize("name", sorted(TYPES))
def test_every_field_refuses_bad_values_by_name(name):
    for value in bad_values(name):
        with pytest.raises(ValueError, match=rf"^test: {name} (must|cannot)"):
            TrainConfig().updated({name: value}, "test")
        direct = dataclasses.replace(TrainConfig(), **{name: value})
        with pytest.raises(ValueError, match=rf"^{name} must"):
            direct.validate()


@pytest.mark.parametrize("name", sorted(RANGES))
def test_the_ends_of_each_range_are_accepted(name):
    r, kind = RANGES[name], base(TYPES[name])
    for end, is_open, inward in ((r.low, r.low_open, 1), (r.high, r.high_open, -1)):
        if end is None:
            continue
        value = end + inward * (1 if kind is int else 1e-6) if is_open else end
        assert getattr(TrainConfig().updated({name: value}, "test"), name) == value


def test_the_messages_give_the_value_and_the_range():
    cases = {"tau": (math.nan, "tau must be in (0, 1], got nan"),
             "val_episodes": (0, "val_episodes must be >= 1, got 0 (allowed: >= 1 and <= 1,000,000)"),
             "num_envs": (10**9, "num_envs must be <= 4,096, got 1000000000 (allowed: >= 1 and <= 4,096)"),
             "seed": (SEEDS, "seed must be <= 4,294,967,295, got 4294967296 (allowed: >= 0 and <= 4,294,967,295)"),
             "actor_lr": (0.0, "actor_lr must be finite and > 0, got 0.0"),
             "high_collision_reward": (math.inf, "high_collision_reward must be finite, got inf"),
             "success_share": (1.0, "success_share must be in (0, 1)"),
             "humans": (10_001, "humans must be <= 10,000, got 10001 (allowed: >= 0 and <= 10,000)")}
    for name, (value, message) in cases.items():
        with pytest.raises(ValueError) as e:
            TrainConfig().updated({name: value}, "flags")
        assert str(e.value).startswith(f"flags: {message}"), str(e.value)
        assert "\n" not in str(e.value)
    assert TrainConfig().updated({"seed": SEEDS - 1}, "test").seed == SEEDS - 1


def test_toml_is_typed_and_flags_are_text():
    for text, message in (("steps = [1, 2]", "steps must be int, got [1, 2] (an array)"),
                          ("steps = 1979-05-27", "steps must be int, got datetime.date(1979, 5, 27) (a date)"),
                          ('tau = "0.1"', "tau must be float, got '0.1' (a string)"),
                          ("protect = 1", "protect must be bool, got 1"),
                          ('scene = 5', "scene must be str, got 5"),
                          ("init_actors = 07:32:00", "init_actors must be str"),
                          ("[steps]\nx = 1", "steps must be int, got {'x': 1} (a table)")):
        with pytest.raises(ValueError, match="^run.toml: " + message.replace("(", r"\(").replace(")", r"\)")
                           .replace("[", r"\[").replace("]", r"\]").replace("{", r"\{").replace("}", r"\}")):
            TrainConfig.from_toml_text(text, "run.toml")
    c = TrainConfig().updated({"tau": "0.1", "steps": "3e5", "humans": "none", "protect": "false"}, "command line")
    assert (c.tau, c.steps, c.humans, c.protect) == (0.1, 300_000, None, False)
    assert TrainConfig.from_toml_text("steps = 3e5\nhigh_demo_switch = inf\n").steps == 300_000
    assert TrainConfig.from_toml_text(TrainConfig().to_toml()) == TrainConfig()


def test_the_demonstration_s_seeds_are_bounded_together():
    with pytest.raises(ValueError, match="high_demo_rounds . high_demo_episodes . high_demo_starts must be <= 100,000"):
        TrainConfig().updated({"high_demo_episodes": 10**12}, "test")


def test_a_trainer_checks_a_config_made_directly(tmp_path):
    from hrlnav.train import Trainer

    with pytest.raises(ValueError, match="tau must be in"):
        Trainer(TrainConfig(tau=math.nan), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_a_branch_checks_its_changes(tmp_path):
    from hrlnav.train import Trainer, branch

    from test_training import tiny

    parent = tmp_path / "parent"
    Trainer(tiny(scene="squeeze", steps=80, checkpoint_every=40, val_every=1000), parent).run(until=40)
    for changes, message in (({"tau": "nan"}, "command line: tau must be in"),
                             ({"val_episodes": "0"}, "command line: val_episodes must be >= 1")):
        with pytest.raises(ValueError, match=message):
            branch(parent, tmp_path / "child", changes)
    (tmp_path / "b.toml").write_text('critic_lr = "fast"\n')
    with pytest.raises(ValueError, match="b.toml: critic_lr must be float, got 'fast'"):
        branch(parent, tmp_path / "child", {}, tmp_path / "b.toml")
    assert not (tmp_path / "child").exists()
