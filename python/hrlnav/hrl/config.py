"""``TrainConfig``: every knob of ``hrlnav train``, nested by concern: ``world`` (the
scene), ``guard`` (the ORCA protection between policy and world), ``low`` and ``high``
(each level's DDPG) and ``run`` (seeds, budget, schedule). Filled from the defaults, then
a TOML file (sections ``[world]``, ``[guard]``, ``[low]``, ``[high]``, ``[run]``), then
command-line flags, and saved with the run as ``config.toml``.

Why the defaults are what they are: docs/design.md; the experiments that left the
trainer (tag ``archive/concentric-experiments``): docs/experiments.md.

Files saved before the config was nested (the shipped policies, old checkpoints) hold a
flat dict of the old field names; ``TrainConfig.of_saved`` reads them through
``migrate_flat``. Each field's flat name (``flat_name``) is also its command-line flag.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import tomllib
import typing
from pathlib import Path
from types import UnionType
from typing import Any

from hrlnav.sim.batch import SCENES
from hrlnav.sim.guard import Guard

MAX_THREADS = 256  # torch threads a run may ask for
SEEDS = 2**32  # a run's seed is in [0, SEEDS): its train stream starts at seed * 1e6, the world's seeds are u64


#: The keys of one part of ``World.mix``.
MIX_KEYS = ("scene", "humans", "envs", "settings")


@dataclasses.dataclass(frozen=True)
class World:
    """The scene a policy trains and validates on."""

    scene: str = "circle"
    """Training scene."""
    size: float = 8.0
    """Scene size in metres (circle diameter or square side)."""
    robot_visible: bool = False
    """Whether humans see the robot."""
    humans: int | None = None
    """Humans per world (none: the scene's, 1 in squeeze, 5 in circle and square, 10 in concentric)."""
    settings: dict[str, Any] = dataclasses.field(default_factory=dict)
    """Any other BatchSim world setting by name (e.g. human_v_pref = 1.5), checked by BatchSim."""
    mix: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    """Worlds to train and validate on instead of scene (hrl, mono): parts {scene, humans, envs, settings}."""

    def sim_settings(self) -> dict[str, Any]:
        """This world as ``BatchSim`` keywords (the scene aside)."""
        humans = {} if self.humans is None else {"humans": self.humans}
        return {"size": self.size, "robot_visible": self.robot_visible, **humans, **self.settings}

    def parts(self) -> list[tuple[str, int, dict[str, Any]]]:
        """Each part of ``mix`` as (scene, envs, the world's ``BatchSim`` keywords with the part's on top)."""
        out = []
        for part in self.mix:
            humans = {} if part.get("humans") is None else {"humans": part["humans"]}
            out.append((part["scene"], part["envs"], {**self.sim_settings(), **part.get("settings", {}), **humans}))
        return out

    @classmethod
    def _own_settings(cls) -> dict[str, str]:
        """The settings that have a field of their own, each with that field's name."""
        own = {f.name: f"world.{f.name}" for f in dataclasses.fields(cls)}
        own.update({f.name: f"guard.{f.name}" for f in dataclasses.fields(Guard)}, orca_protection="guard.protect")
        return own

    def check(self) -> None:
        """Refuses settings with a field of their own and any that one ``BatchSim`` world refuses."""
        from hrlnav.sim.batch import BatchSim

        own = self._own_settings()
        for key in self.settings:
            if key in own:
                raise ValueError(f"world.settings: {key} has a setting of its own, {own[key]}")
        try:
            BatchSim(self.scene, 1, **self.sim_settings())
        except (TypeError, ValueError) as bad:
            raise ValueError(f"world: {' '.join(str(bad).split())}") from None

    def check_mix(self, num_envs: int) -> None:
        """Refuses bad parts, parts that differ in ``SHARED_FIELDS`` and envs that do not sum to ``num_envs``."""
        from hrlnav.sim.batch import BatchSim
        from hrlnav.sim.mixture import check_shared

        if self.humans is not None:
            raise ValueError(
                f"world.humans is {self.humans} beside a world.mix: each part names its own humans "
                "(leave world.humans out)"
            )
        own = self._own_settings()
        own.update(scene="the part's scene", humans="the part's humans", envs="the part's envs")
        configs, names = [], []
        for k, (part, (scene, _, keywords)) in enumerate(zip(self.mix, self._checked_parts())):
            name = f"world.mix[{k}]"
            for key in part.get("settings", {}):
                if key in own:
                    raise ValueError(f"{name}.settings: {key} has a setting of its own, {own[key]}")
            try:
                configs.append(BatchSim(scene, 1, **keywords).config)
            except (TypeError, ValueError) as bad:
                raise ValueError(f"{name} ({scene}): {' '.join(str(bad).split())}") from None
            names.append(name)
        total = sum(part["envs"] for part in self.mix)
        if total != num_envs:
            raise ValueError(
                f"world.mix: the parts' envs sum to {total}, but run.num_envs is {num_envs} "
                "(each of the run's worlds plays one part)"
            )
        check_shared(configs, names)

    def _checked_parts(self) -> list[tuple[str, int, dict[str, Any]]]:
        """``parts()``, after each part's keys and their types and ranges are checked."""
        for k, part in enumerate(self.mix):
            name = f"world.mix[{k}]"
            unknown = [key for key in part if key not in MIX_KEYS]
            if unknown:
                raise ValueError(f"{name}: unknown key {unknown[0]!r}; a part takes {', '.join(MIX_KEYS)}")
            for key in ("scene", "envs"):
                if key not in part:
                    raise ValueError(f"{name} has no {key} (every part needs scene and envs), got {part!r}")
            if part["scene"] not in SCENES:
                raise ValueError(f"{name}.scene must be {' or '.join(SCENES)}, got {part['scene']!r}")
            for key, what in (("envs", RANGES["run.num_envs"]), ("humans", WORLD_RANGES["world.humans"])):
                if key in part:
                    _check_type(f"{name}.{key}", part[key], int)
                    what.check(f"{name}.{key}", part[key], integer=True)
            if not _is_settings(part.get("settings", {})):
                raise ValueError(
                    f"{name}.settings must be a table of settings (name = number, true/false or text), "
                    f"got {part['settings']!r}"
                )
        return self.parts()


@dataclasses.dataclass(frozen=True)
class Low:
    """The low level's DDPG (velocities toward the sub-goal)."""

    gamma: float = 0.6
    """Discount per step."""
    tau: float = 0.005
    """Soft target-update rate."""
    actor_lr: float = 1e-4
    """Actor learning rate (Adam)."""
    critic_lr: float = 1e-3
    """Critic learning rate (Adam)."""
    batch_size: int = 128
    """Minibatch size."""
    replay_size: int = 60_000
    """Replay capacity in transitions (success and fail memories together)."""
    success_share: float = 0.6
    """Share of each batch drawn from non-collision options."""
    learning_starts: int = 2_000
    """Transitions collected before updates begin."""
    updates_per_step: float = 0.03125
    """Gradient updates per environment step (0: the low level never learns)."""
    noise_start: float = 0.4
    """Std of Gaussian exploration noise on actions (m/s) at the start of training..."""
    noise_end: float = 0.05
    """...decayed linearly to this by the end..."""
    noise_steps: int = 0
    """...over this many environment steps (0: ``run.steps``; more: a shorter run on a longer one's schedule)."""


@dataclasses.dataclass(frozen=True)
class High:
    """The high level's DDPG (sub-goal offsets) and how its offsets become options."""

    actor_lr: float = 1e-4
    """Actor learning rate (Adam)."""
    critic_lr: float = 1e-3
    """Critic learning rate (Adam)."""
    batch_size: int = 64
    """Minibatch size."""
    replay_size: int = 20_000
    """Replay capacity in options."""
    learning_starts: int = 500
    """Options collected before updates begin."""
    updates_per_option: float = 0.25
    """Gradient updates per finished option."""
    target_every: int = 200
    """Updates between copies of the critic into its target."""
    noise: float = 1.0
    """Std of Gaussian noise on sub-goal offsets (m)."""
    prior_weight: float = 0.3
    """Weight of the actor's penalty for leaving straight-at-the-goal (0: plain DDPG)."""
    gamma: float = 0.0
    """Discount per option of a critic that bootstraps from the next option (0: one-step)."""
    collision_reward: float = 0.0
    """Added to the reward of an option that ended in a collision (0: the spec's)."""
    subgoal_pace: bool = True
    """The sub-goal's distance also caps the low level's speed (``policy.option_pace``)."""
    goal_snap_distance: float = 2.0
    """An option starting nearer the goal than this (m) aims at the goal itself (0: never)."""
    opening_distance: float = 0.0
    """Deployment only: an option starting this much (m) nearer the goal than the episode did aims at it (0: never)."""
    opening_wait: float = 0.0
    """Deployment only: the robot stands this many seconds at each episode's start, the guard still on (0: never)."""
    opening_time: float = 0.0
    """Deployment only: an option starting once the episode has run this many seconds aims at the goal (0: never)."""


@dataclasses.dataclass(frozen=True)
class Run:
    """Which policy and how wide, its seed, its budget and its schedule."""

    policy: str = "hrl"
    """``hrl``: two levels; ``mono``: the low level alone, aimed at the final goal."""
    width: int = 128
    """Laser features and hidden units of every actor and critic, both levels."""
    encoder: str = "8-degree"
    """The laser encoder's cells (``ENCODERS``): ``8-degree``, every shipped file's, or ``24-degree``."""
    seed: int = 0
    """Seeds torch, numpy and the train stream (episode seeds from ``seed * 1_000_000``)."""
    steps: int = 300_000
    """Environment steps to train for, summed over all envs."""
    num_envs: int = 16
    """Worlds stepped together."""
    torch_threads: int = 0
    """CPU threads for torch (0: every core this process may use; the run saves the number)."""
    val_every: int = 50_000
    """Environment steps between validations on the val stream."""
    val_episodes: int = 500
    """Episodes per validation (seeds 0.. of the val stream); ``best.pt`` is the best."""
    checkpoint_every: int = 50_000
    """Environment steps between checkpoints."""
    fresh_seeds_after_checkpoint: bool = True
    """After a checkpoint the worlds restart at unused seeds (false: at seeds already trained on)."""

    @property
    def kernels(self) -> tuple[int, int]:
        """The laser encoder's kernels, ``(beams per patch, patches per cell)``."""
        return ENCODERS[self.encoder]


@dataclasses.dataclass(frozen=True)
class Range:
    """Where a number may lie: ``low``/``high`` (None: unbounded), each end closed unless
    ``*_open``; floats must also be finite unless ``finite`` is False (inf allowed, nan
    never)."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    finite: bool = True
    note: str = ""  # after the range in the message: units, or why the bound

    def holds(self, value: float) -> bool:
        if value != value or (self.finite and not math.isfinite(value)):  # nan never
            return False
        if self.low is not None and not (value > self.low if self.low_open else value >= self.low):
            return False
        return self.high is None or (value < self.high if self.high_open else value <= self.high)

    def text(self, integer: bool, note: bool = True) -> str:
        note_text = self.note if note else ""
        number = (lambda x: f"{x:,}") if integer else (lambda x: f"{x:g}")
        if self.low is not None and self.high is not None and not integer:
            return (
                f"in {'(' if self.low_open else '['}{number(self.low)}, {number(self.high)}"
                f"{')' if self.high_open else ']'}{note_text}"
            )
        parts = [] if integer or not self.finite else ["finite"]
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {number(self.low)}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {number(self.high)}")
        return " and ".join(parts) + note_text

    def check(self, name: str, value: float, integer: bool) -> None:
        if self.holds(value):
            return
        if integer and self.low is not None and self.high is not None:  # the bound it broke first
            low = Range(self.low, low_open=self.low_open)
            broke = (low if not low.holds(value) else Range(high=self.high, high_open=self.high_open)).text(True)
            allowed = self.text(True, note=False)
            raise ValueError(f"{name} must be {broke}, got {value!r} (allowed: {allowed}){self.note}")
        raise ValueError(f"{name} must be {self.text(integer)}, got {value!r}")


def _options(kind: Any) -> tuple[Any, ...]:
    """The types a field takes: a union's members, else the type itself (``dict[str, Any]``)."""
    return typing.get_args(kind) if typing.get_origin(kind) in (typing.Union, UnionType) else (kind,)


def _base(kind: Any) -> type:
    """The field's type without its None (``int | None`` -> int, ``dict[str, Any]`` -> dict)."""
    base = next(t for t in _options(kind) if t is not type(None))
    return typing.get_origin(base) or base


def _check_type(name: str, value: Any, kind: Any) -> None:
    """Refuses a value the field's type does not take (bool is no number here)."""
    if value is None and type(None) in _options(kind):
        return
    base = _base(kind)
    ok = {
        bool: lambda v: isinstance(v, bool),
        int: lambda v: isinstance(v, int) and not isinstance(v, bool),
        float: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
        str: lambda v: isinstance(v, str),
        dict: _is_settings,
        list: _is_mix,
    }[base](value)
    if not ok:
        raise ValueError(f"{name} must be {_MIX_TYPE if base is list else base.__name__}, got {value!r}")


def _is_settings(value: Any) -> bool:
    """Whether ``value`` is a table of named scalar settings (what ``World.settings`` holds)."""
    return isinstance(value, dict) and all(
        isinstance(key, str) and isinstance(item, (bool, int, float, str)) for key, item in value.items()
    )


def _is_mix(value: Any) -> bool:
    """Whether ``value`` is a list of tables (what ``World.mix`` holds; ``check_mix`` checks each)."""
    return isinstance(value, list) and all(isinstance(part, dict) for part in value)


_MIX_TYPE = "an array of tables ([{scene = ..., envs = ...}, ...])"
_SHARE, _RATE = Range(0, 1), Range(0, low_open=True)
_COST, _AT_LEAST_0, _AT_LEAST_1 = Range(), Range(0), Range(1)
_MEMORY = " (a transition holds two 9 x 360 float16 lasers, 13 kB: 1,000,000 is 13 GB)"
#: The ranges of ``[world]``, which every method's config shares.
WORLD_RANGES: dict[str, Range] = {"world.size": Range(0, low_open=True), "world.humans": Range(0, 10_000)}
# Every numeric field's range, by ``section.field``. The upper bounds of the fields that
# size allocations (worlds, memories, batches, threads) keep a typo from asking for terabytes.
RANGES: dict[str, Range] = {
    **WORLD_RANGES,
    "guard.orca_safety_margin": _AT_LEAST_0,
    "guard.orca_imminent_horizon": _AT_LEAST_0,
    "low.gamma": Range(0, 1, low_open=True, high_open=True),
    "low.tau": Range(0, 1, low_open=True),
    "low.actor_lr": _RATE,
    "low.critic_lr": _RATE,
    "low.batch_size": Range(1, 8192),
    "low.replay_size": Range(1, 1_000_000, note=_MEMORY),
    "low.success_share": Range(0, 1, low_open=True, high_open=True, note=" (both memories are drawn from)"),
    "low.learning_starts": _AT_LEAST_1,
    "low.updates_per_step": Range(0, 100),
    "low.noise_start": _AT_LEAST_0,
    "low.noise_end": _AT_LEAST_0,
    "low.noise_steps": _AT_LEAST_0,
    "high.actor_lr": _RATE,
    "high.critic_lr": _RATE,
    "high.batch_size": Range(1, 8192),
    "high.replay_size": Range(1, 1_000_000, note=_MEMORY),
    "high.learning_starts": _AT_LEAST_1,
    "high.updates_per_option": Range(0, 100),
    "high.target_every": _AT_LEAST_1,
    "high.noise": _AT_LEAST_0,
    "high.prior_weight": _AT_LEAST_0,
    "high.gamma": Range(0, 1, high_open=True),
    "high.collision_reward": _COST,
    "high.goal_snap_distance": _AT_LEAST_0,
    "high.opening_distance": _AT_LEAST_0,
    "high.opening_wait": _AT_LEAST_0,
    "high.opening_time": _AT_LEAST_0,
    "run.seed": Range(0, SEEDS - 1, note=" (numpy, torch and the world's u64 episode seeds from seed * 1e6)"),
    "run.width": Range(1, 4096),
    "run.steps": Range(1, 10**12),
    "run.num_envs": Range(1, 4096),
    "run.torch_threads": Range(0, MAX_THREADS, note=" (0: every core this process may use)"),
    "run.val_every": _AT_LEAST_1,
    "run.val_episodes": Range(1, 1_000_000),
    "run.checkpoint_every": _AT_LEAST_1,
}
#: The laser encoder's cells by name, as ``(beams per patch, patches per cell)``
#: (``nets.LaserEncoder``): wider cells make an update about 1.5x cheaper (docs/reproduce.md).
ENCODERS: dict[str, tuple[int, int]] = {"8-degree": (4, 2), "24-degree": (8, 3)}

CHOICES: dict[str, tuple[str, ...]] = {
    "world.scene": SCENES,
    "run.policy": ("hrl", "mono"),
    "run.encoder": tuple(ENCODERS),
}


class Sectioned:
    """What ``TrainConfig`` and ``hrlnav.baselines.route.RouteConfig`` share: their fields are
    frozen section dataclasses, checked against ``RANGES`` and ``CHOICES`` (keyed
    ``section.field``), read from and written to TOML with one table per section."""

    RANGES: typing.ClassVar[dict[str, Range]] = {}
    CHOICES: typing.ClassVar[dict[str, tuple[str, ...]]] = {}
    #: Whether the method trains on a ``world.mix`` (``TrainConfig``: hrl and mono).
    MIXES: typing.ClassVar[bool] = False

    @classmethod
    def sections(cls) -> dict[str, type]:
        hints = typing.get_type_hints(cls)
        return {f.name: hints[f.name] for f in dataclasses.fields(cls)}  # type: ignore[arg-type]

    @classmethod
    def field_types(cls) -> dict[str, Any]:
        """Every leaf field's type, by ``section.field``."""
        out = {}
        for section, kind in cls.sections().items():
            hints = typing.get_type_hints(kind)
            out.update({f"{section}.{f.name}": hints[f.name] for f in dataclasses.fields(kind)})
        return out

    @classmethod
    def flat_name(cls, name: str) -> str:
        """The field ``section.field``'s flat name, its command-line flag: the field's own name."""
        return name.split(".")[1]

    @classmethod
    def flat_names(cls) -> dict[str, str]:
        """``section.field`` by flat name."""
        return {cls.flat_name(name): name for name in cls.field_types()}

    def get(self, name: str) -> Any:
        section, leaf = name.split(".")
        return getattr(getattr(self, section), leaf)

    @classmethod
    def dotted(cls, values: dict[str, Any], source: str, sections_only: bool = False) -> dict[str, Any]:
        """``values`` by ``section.field``, from section tables (``{"low": {"tau": 0.1}}``),
        ``section.field`` names or flat names (not with ``sections_only``: a TOML file)."""
        types, flat, sections = cls.field_types(), cls.flat_names(), cls.sections()
        out = {}
        for key, value in values.items():
            if key in sections:
                if not isinstance(value, dict):
                    raise ValueError(f"{source}: {key} is a section ([{key}]), got {value!r}")
                for leaf, item in value.items():
                    if f"{key}.{leaf}" not in types:
                        known = ", ".join(f.name for f in dataclasses.fields(sections[key]))
                        raise ValueError(f"{source}: unknown setting {leaf!r} in [{key}]; known: {known}")
                    out[f"{key}.{leaf}"] = item
            elif sections_only and (key in types or key in flat):
                section, leaf = (key if key in types else flat[key]).split(".")
                raise ValueError(f"{source}: {key!r} belongs in section [{section}] as {leaf!r}")
            elif key in types:
                out[key] = value
            elif key in flat:
                out[flat[key]] = value
            else:
                raise ValueError(
                    f"{source}: unknown setting {key!r}; known: {', '.join(sorted(flat))} "
                    f"(or section.field: {', '.join(sections)})"
                )
        return out

    def updated(self, values: dict[str, Any], source: str, typed: bool = False):
        """A copy with ``values`` applied (``dotted``'s forms); unknown names, wrong types
        and values out of range raise ``ValueError`` naming ``source``, the field and what
        it may be. ``typed``: the values come from a TOML file, where a string is never a
        number and every setting sits in its section."""
        types = self.field_types()
        changes: dict[str, dict[str, Any]] = {}
        for name, value in self.dotted(values, source, sections_only=typed).items():
            section, leaf = name.split(".")
            value = _coerce(name, value, types[name], source, typed)
            if isinstance(value, dict):  # a table of settings: these ones change, the others stay
                value = {**self.get(name), **value}
            changes.setdefault(section, {})[leaf] = value
        out = dataclasses.replace(
            self,  # type: ignore[type-var]  # every Sectioned subclass is a dataclass
            **{section: dataclasses.replace(getattr(self, section), **change) for section, change in changes.items()},
        )
        try:
            out.validate()
        except ValueError as e:
            raise ValueError(f"{source}: {e}") from None
        return out

    def validate(self) -> None:
        """Every field's type and range (``RANGES``, ``CHOICES``), then ``check_rules``;
        ``ValueError`` naming the field (``low.tau``), its value and what it may be."""
        for section, kind in self.sections().items():
            if not isinstance(getattr(self, section), kind):
                raise ValueError(f"{section} must be a {kind.__name__}, got {getattr(self, section)!r}")
        for name, kind in self.field_types().items():
            value = self.get(name)
            _check_type(name, value, kind)
            if name in self.CHOICES and value not in self.CHOICES[name]:
                raise ValueError(f"{name} must be {' or '.join(self.CHOICES[name])}, got {value!r}")
            if name in self.RANGES and value is not None:
                self.RANGES[name].check(name, value, integer=_base(kind) is int)
        world = getattr(self, "world", None)
        if isinstance(world, World) and world.mix and not self.MIXES:
            method = getattr(getattr(self, "run", None), "policy", "this method")  # clone-route has no policy field
            raise ValueError(f"world.mix is for hrl and mono; {method} trains on one world (leave world.mix out)")
        if isinstance(world, World) and (world.humans is not None or world.settings):
            world.check()
        self.check_rules()

    def check_rules(self) -> None:
        """Rules that tie fields together (none here)."""

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """The nested dict a run's files store."""
        return dataclasses.asdict(self)  # type: ignore[call-overload]

    def changes(self, other) -> dict[str, Any]:
        """``other``'s values where they differ from this config's, by ``section.field``."""
        return {name: other.get(name) for name in self.field_types() if other.get(name) != self.get(name)}

    def to_toml(self) -> str:
        return "\n".join(
            f"[{section}]\n" + "".join(toml_line(k, v) for k, v in dataclasses.asdict(getattr(self, section)).items())
            for section in self.sections()
        )

    @classmethod
    def from_toml(cls, path: Path):
        return cls().updated(read_toml(path), str(path), typed=True)

    @classmethod
    def from_toml_text(cls, text: str, source: str = "config"):
        return cls().updated(parse_toml(text, source), source, typed=True)


# Fields of the high level whose flat names have no ``high_`` prefix.
_UNPREFIXED = ("high.subgoal_pace", "high.goal_snap_distance")


@dataclasses.dataclass(frozen=True)
class TrainConfig(Sectioned):
    """Hierarchical (or mono-layer) DDPG on one scene."""

    RANGES = RANGES
    CHOICES = CHOICES
    MIXES = True

    world: World = dataclasses.field(default_factory=World)
    guard: Guard = dataclasses.field(default_factory=Guard)
    low: Low = dataclasses.field(default_factory=Low)
    high: High = dataclasses.field(default_factory=High)
    run: Run = dataclasses.field(default_factory=Run)

    @classmethod
    def flat_name(cls, name: str) -> str:
        """The name the field had before the config was nested, also its flag: the
        field's own name, with ``high_`` before the high level's (``high.gamma`` is
        ``high_gamma``, ``low.gamma`` is ``gamma``), but for ``subgoal_pace`` and
        ``goal_snap_distance``."""
        section, leaf = name.split(".")
        return "high_" + leaf if section == "high" and name not in _UNPREFIXED else leaf

    @classmethod
    def of_saved(cls, values: dict[str, Any], source: str, resuming: bool = False) -> TrainConfig:
        """The config a run saved (checkpoint or policy file): nested, or flat from before
        nesting (``migrate_flat``). A flat one that used a setting this version no longer
        has loads for evaluation (none of them is one evaluation needs) but not for
        ``resuming`` (resume and branch)."""
        if is_nested(values, cls):
            return cls().updated(values, source)
        kept, retired = migrate_flat(values)
        if retired and resuming:
            used = ", ".join(f"{name} = {value!r}" for name, value in retired.items())
            raise ValueError(
                f"{source} trained with {used}: settings this version no longer has (they left with "
                f"the experiments, docs/experiments.md; the code is at git tag "
                f"archive/concentric-experiments). It loads for evaluation, rendering and export, "
                f"but cannot be resumed or branched"
            )
        return cls().updated(kept, source)

    def check_rules(self) -> None:
        """A ``world.mix`` fits the run's worlds (``World.check_mix``)."""
        if self.world.mix:
            self.world.check_mix(self.run.num_envs)


def is_nested(values: dict[str, Any], kind: type[Sectioned] = TrainConfig) -> bool:
    """Whether a saved config is nested (every key a section of ``kind``) rather than flat."""
    return bool(values) and all(key in kind.sections() and isinstance(value, dict) for key, value in values.items())


# What a run saved before each of these settings existed trained with (flat names); a
# flat saved config that lacks one gets this value, not today's default, so old runs
# resume and evaluate as they trained.
SETTINGS_BEFORE_THEY_EXISTED: dict[str, Any] = {
    "orca_safety_margin": 0.0,
    "orca_margin_scales_with_speed": False,
    "orca_imminent_horizon": 0.0,
    "subgoal_pace": False,
    "goal_snap_distance": 0.0,
    "high_collision_reward": 0.0,
    "high_gamma": 0.0,
    "fresh_seeds_after_checkpoint": False,
}

# Flat settings this version no longer has, each with the value that meant "off" (the
# experiments of docs/experiments.md, the route copy's settings, now ``hrlnav
# clone-route``'s, and ``init_actors``).
RETIRED: dict[str, Any] = {
    "init_actors": "",
    "high_prior_toward": "straight",
    "high_via_spread": 0.0,
    "high_via_share": 0.5,
    "high_mirror": False,
    "high_actor_starts": 0,
    "high_actor_search": 0,
    "high_search_spread": 2.5,
    "high_self_imitation": 0.0,
    "high_episode_return": False,
    "high_timeout_reward": 0.0,
    "high_demo_via": 0.0,
    "high_demo_side": "left",
    "high_demo_starts": 0,
    "high_demo_switch": math.inf,
    "high_demo_bearing": 0.0,
    "high_demo_loss": "squared",
    "high_demo_rounds": 3,
    "high_demo_episodes": 2000,
    "high_demo_epochs": 8,
}
# Retired settings that did nothing unless another one was on.
_RETIRED_UNLESS = {
    "high_via_share": "high_via_spread",
    "high_search_spread": "high_actor_search",
    **{name: "high_demo_via" for name in RETIRED if name.startswith("high_demo_") and name != "high_demo_via"},
}


def migrate_flat(values: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """A flat saved config (the field names before nesting) as (settings ``TrainConfig``
    still has, by flat name, with ``SETTINGS_BEFORE_THEY_EXISTED`` for those it lacks;
    the retired settings it used, ``RETIRED`` ones off their "off" value). Retired
    settings at their "off" value are dropped; names neither known nor retired are kept,
    for ``updated`` to refuse."""
    values = {**SETTINGS_BEFORE_THEY_EXISTED, **values}
    kept, retired = {}, {}
    for name, value in values.items():
        if name not in RETIRED:
            kept[name] = value
        else:
            switch = _RETIRED_UNLESS.get(name, name)
            if value != RETIRED[name] and values.get(switch, RETIRED[switch]) != RETIRED[switch]:
                retired[name] = value
    return kept, retired


def field_docs(kind: type) -> dict[str, str]:
    """Each field's docstring (the string after it in the class body), by field name."""
    import ast
    import inspect

    body = ast.parse(inspect.getsource(kind)).body[0].body  # type: ignore[attr-defined]
    return {
        a.target.id: " ".join(str(b.value.value).split())
        for a, b in zip(body, body[1:])
        if isinstance(a, ast.AnnAssign)
        and isinstance(a.target, ast.Name)
        and isinstance(b, ast.Expr)
        and isinstance(b.value, ast.Constant)
    }


def toml_line(name: str, value: Any) -> str:
    """One setting as a TOML line (None, which TOML lacks, as a comment)."""
    if value is None:
        return f"# {name} = (none: the default rule)\n"
    return f"{name} = {toml_value(value)}\n"


def toml_value(value: Any) -> str:
    """A value as TOML writes it; a dict as an inline table."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{key} = {toml_value(item)}" for key, item in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):  # JSON's escapes are TOML's: a path with quotes stays one string
        return json.dumps(value)
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else "-inf"
    return repr(value)


def read_toml(path: Path) -> dict[str, Any]:
    """A TOML file's settings, unchecked (``TrainConfig.updated`` checks them)."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise ValueError(f"cannot read config {path}: {e}") from e
    return parse_toml(text, str(path))


def parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{source} is not valid TOML: {e}") from e


def _coerce(name: str, value: Any, kind: Any, source: str, typed: bool = False) -> Any:
    """Converts a command-line string, or checks a TOML or Python value, to the field's
    type. ``typed``: ``value`` comes from a file that has types of its own (TOML), so a
    string is no number there (``tau = "0.1"`` is a mistake, not a float)."""
    allowed = _options(kind)
    if value is None or (isinstance(value, str) and value.lower() == "none"):
        if type(None) in allowed:
            return None
        raise ValueError(f"{source}: {name} cannot be none")
    base = _base(kind)
    if base is list:
        if not _is_mix(value):
            raise ValueError(f"{source}: {name} must be {_MIX_TYPE}, got {value!r}")
        return [{key: dict(item) if isinstance(item, dict) else item for key, item in part.items()} for part in value]
    if base is dict:
        if not _is_settings(value):
            raise ValueError(
                f"{source}: {name} must be a table of settings (name = number, true/false or text), got {value!r}"
            )
        return dict(value)
    try:
        if isinstance(value, str) and base is not str:
            if typed:
                raise ValueError
            if base is bool:
                if value.lower() not in ("true", "false"):
                    raise ValueError
                return value.lower() == "true"
            if base is int:
                try:
                    return int(value)
                except ValueError:
                    number = float(value)  # 3e5 is an integer too
                    if not number.is_integer():
                        raise
                    return int(number)
            return float(value)
        if base is bool:
            if not isinstance(value, bool):
                raise ValueError
            return value
        if base is int:
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or (isinstance(value, float) and not value.is_integer())
            ):
                raise ValueError
            return int(value)
        if base is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError
            return float(value)
        if isinstance(value, os.PathLike):
            return os.fspath(value)
        if not isinstance(value, str):
            raise ValueError
        return value
    except (ValueError, TypeError, OverflowError):
        kind_of = f" ({_toml_kind(value)})" if not isinstance(value, (int, float)) else ""
        raise ValueError(f"{source}: {name} must be {base.__name__}, got {value!r}{kind_of}") from None


def _toml_kind(value: Any) -> str:
    """What a TOML value is, in TOML's words."""
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, datetime.datetime):
        return "a date-time"
    if isinstance(value, datetime.date):
        return "a date"
    if isinstance(value, datetime.time):
        return "a time"
    return type(value).__name__
