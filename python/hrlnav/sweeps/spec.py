"""A sweep file: which scenes, methods and seeds to train, each method's recipe and
overrides, and how many test episodes each trial's policy plays.

```toml
[sweep]
scenes = ["squeeze", "circle"]
methods = ["hrl"]
seeds = [0, 1, 2]
episodes = 500                                   # test episodes per visibility (default 500)

[hrl]                                            # one table per method, all optional
config = "../configs/retrained/{scene}-hrl.toml" # a recipe, relative to this file
run.steps = 20000                                # overrides: the recipe's sections and keys
[hrl.deploy.squeeze]                             # export settings for one scene
guard.orca_safety_margin = 0.4
```

Every trial's config is its method's defaults, then the recipe, then the overrides, then
the trial's scene, seed and method: checked here, on the machine that reads the file, by
the config classes ``hrlnav train`` uses, so a mistake is one line naming the file, the
table and the key before any trial starts.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from hrlnav.hrl.config import SCENES, SEEDS, Sectioned, TrainConfig, parse_toml, read_toml
from hrlnav.methods import METHODS, method

#: The settings a trial takes from ``[sweep]``, not from a method's table or recipe.
SET_BY_THE_SWEEP = {"world.scene": "scenes", "run.seed": "seeds", "run.policy": "methods"}
#: ``[sweep]``'s keys, each with what it holds.
SWEEP_KEYS = {
    "scenes": f"the scenes to train on ({', '.join(SCENES)})",
    "methods": f"the methods to train ({', '.join(METHODS)})",
    "seeds": "the training seeds, integers",
    "episodes": "test episodes per visibility setting",
}
#: A method table's keys besides its config sections.
METHOD_KEYS = ("config", "deploy")
MAX_EPISODES = 1_000_000


@dataclasses.dataclass(frozen=True)
class Trial:
    """One cell's seed: ``method`` trained on ``scene`` with ``seed`` by ``config``, exported
    with ``deployment`` (``section.field`` -> value; hrl and mono only) and tested on
    ``episodes`` episodes of the test stream with the robot invisible and visible."""

    scene: str
    method: str
    seed: int
    config: Sectioned
    deployment: dict[str, Any]
    episodes: int

    @property
    def name(self) -> str:
        """The trial's folder in the sweep's: ``SCENE-METHOD-seedK``."""
        return f"{self.scene}-{self.method}-seed{self.seed}"

    @property
    def threads(self) -> int:
        """The CPUs the trial uses, which it asks Ray for: its torch threads."""
        return int(self.config.get("run.torch_threads"))

    def record(self) -> dict[str, Any]:
        """What decides the trial's result, as plain values: a sweep resumed into a
        folder refuses a trial whose record there differs."""
        return {
            "scene": self.scene,
            "method": self.method,
            "seed": self.seed,
            "config": self.config.as_dict(),
            "deployment": dict(self.deployment),
            "episodes": self.episodes,
        }


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A parsed sweep file (``source``): its trials, scene by scene, then method, then seed."""

    source: Path
    scenes: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    episodes: int
    trials: tuple[Trial, ...]

    @property
    def name(self) -> str:
        """The file's stem: the sweep's default folder is ``runs/NAME``."""
        return self.source.stem


def load_sweep(path: Path) -> Sweep:
    """Reads and checks the sweep file ``path``; ``ValueError`` naming the file, the table
    and the key of the first mistake."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"cannot read sweep file {path}: {e.strerror}") from None
    return parse_sweep(parse_toml(text, str(path)), path)


def parse_sweep(values: dict[str, Any], source: Path) -> Sweep:
    """A sweep from the TOML tables of the file ``source`` (recipes are found beside it)."""
    where = str(source)
    if "sweep" not in values:
        raise ValueError(f"{where} has no [sweep] table (with {', '.join(SWEEP_KEYS)})")
    table = _table(values["sweep"], f"{where} [sweep]")
    unknown = sorted(set(table) - set(SWEEP_KEYS))
    if unknown:
        known = "; ".join(f"{k}: {v}" for k, v in SWEEP_KEYS.items())
        raise ValueError(f"{where} [sweep]: unknown key {unknown[0]!r}; known: {known}")
    scenes = _names(table, "scenes", SCENES, where)
    methods = _names(table, "methods", tuple(METHODS), where)
    seeds = _seeds(table, where)
    episodes = table.get("episodes", 500)
    if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= MAX_EPISODES:
        raise ValueError(f"{where} [sweep]: episodes must be an integer in [1, {MAX_EPISODES:,}], got {episodes!r}")
    extra = sorted(set(values) - {"sweep", *methods})
    if extra:
        raise ValueError(
            f"{where}: table [{extra[0]}] is no method of [sweep] methods ({', '.join(methods)}); a method's "
            f"table is named after it (methods: {', '.join(METHODS)})"
        )
    tables = {name: _table(values.get(name, {}), f"{where} [{name}]") for name in methods}
    trials = []
    for scene in scenes:
        for name in methods:
            config, deployment = _configured(name, tables[name], scene, source)
            for seed in seeds:
                seeded = config.updated({"run.seed": seed}, f"{where} [sweep] seeds")
                trials.append(Trial(scene, name, seed, seeded, deployment, episodes))
    return Sweep(source, scenes, methods, seeds, episodes, tuple(trials))


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ValueError(f"{where} must be a table, got {value!r}")
    return value


def _names(table: dict[str, Any], key: str, allowed: tuple[str, ...], where: str) -> tuple[str, ...]:
    """A non-empty list of distinct names from ``allowed``."""
    value = table.get(key)
    if not isinstance(value, list) or not value:
        raise ValueError(
            f"{where} [sweep]: {key} must be a non-empty list of names ({', '.join(allowed)}), got {value!r}"
        )
    for name in value:
        if name not in allowed:
            raise ValueError(f"{where} [sweep]: {key} holds {name!r}, which is none of {', '.join(allowed)}")
    if len(set(value)) != len(value):
        raise ValueError(f"{where} [sweep]: {key} names {_repeated(value)!r} twice")
    return tuple(value)


def _seeds(table: dict[str, Any], where: str) -> tuple[int, ...]:
    value = table.get("seeds")
    if not isinstance(value, list) or not value:
        raise ValueError(f"{where} [sweep]: seeds must be a non-empty list of integers, got {value!r}")
    for seed in value:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < SEEDS:
            raise ValueError(f"{where} [sweep]: seeds holds {seed!r}; a seed is an integer in [0, {SEEDS - 1:,}]")
    if len(set(value)) != len(value):
        raise ValueError(f"{where} [sweep]: seeds names {_repeated(value)!r} twice")
    return tuple(value)


def _repeated(values: list[Any]) -> Any:
    return next(v for i, v in enumerate(values) if v in values[:i])


def _configured(name: str, table: dict[str, Any], scene: str, source: Path) -> tuple[Sectioned, dict[str, Any]]:
    """Method ``name``'s config on ``scene`` (its defaults, then the recipe ``config``, then
    the table's sections) and its deployment settings there."""
    where = f"{source} [{name}]"
    kind = method(name).config_class()
    sections = {k: v for k, v in table.items() if k not in METHOD_KEYS}
    config = kind()
    if "config" in table:
        recipe = _recipe(table["config"], name, scene, source)
        saved = read_toml(recipe)
        for setting, wanted in (("world.scene", scene), ("run.policy", name)):
            section, leaf = setting.split(".")
            named = saved[section].get(leaf) if isinstance(saved.get(section), dict) else None
            if named is not None and named != wanted:
                raise ValueError(
                    f"{where}: the recipe {recipe} sets {setting} = {named!r}, but this trial's is {wanted!r} "
                    f"([sweep] {SET_BY_THE_SWEEP[setting]}); name the recipe per scene with {{scene}}, or use "
                    f"the method's own"
                )
        config = config.updated(saved, str(recipe), typed=True)
    for setting, key in SET_BY_THE_SWEEP.items():
        section, leaf = setting.split(".")
        if isinstance(sections.get(section), dict) and leaf in sections[section]:
            raise ValueError(f"{where}: {setting} is set by the sweep ([sweep] {key}), not by a method's table")
    config = config.updated(sections, where, typed=True)
    config = config.updated({"world.scene": scene, "run.policy": name}, f"{source} [sweep]")
    return config, _deployment(name, table.get("deploy", {}), scene, config, where)


def _recipe(value: Any, name: str, scene: str, source: Path) -> Path:
    """The recipe file ``value`` names for ``scene`` (``{scene}`` and ``{method}`` filled in),
    relative to the sweep file's folder."""
    where = f"{source} [{name}] config"
    if not isinstance(value, str):
        raise ValueError(f"{where} must be a path (a string), got {value!r}")
    try:
        named = value.format(scene=scene, method=name)
    except (KeyError, IndexError, ValueError):
        raise ValueError(f"{where}: {value!r} may hold {{scene}} and {{method}}, nothing else in braces") from None
    path = source.parent / named
    if not path.is_file():
        raise ValueError(f"{where}: {path} does not exist (scene {scene}; the path is relative to the sweep file)")
    return path


def _deployment(name: str, deploy: Any, scene: str, config: Sectioned, where: str) -> dict[str, Any]:
    """The deployment settings ``[NAME.deploy.SCENE]`` gives ``scene``, checked against
    ``config`` (the trained config they are applied to), by ``section.field``."""
    from hrlnav.policies import deployment_settings

    deploy = _table(deploy, f"{where} deploy")
    for key in deploy:
        if key not in SCENES:
            raise ValueError(
                f"{where} deploy: {key!r} is no scene ({', '.join(SCENES)}); deployment settings go in "
                f"[{name}.deploy.SCENE]"
            )
    if deploy and not isinstance(config, TrainConfig):
        raise ValueError(
            f"{where} deploy: deployment settings are for hrl and mono, whose guard sits outside the weights"
        )
    if scene not in deploy:
        return {}
    here = f"{where} deploy.{scene}"
    table = _table(deploy[scene], here)
    names = deployment_settings(TrainConfig.dotted(table, here, sections_only=True), here)
    deployed = config.updated(table, here, typed=True)  # types and ranges, as the export will apply them
    return {setting: deployed.get(setting) for setting in names}
