"""Every method ``hrlnav train --policy NAME`` trains, by name: its config class and the
module that trains, resumes and loads it. The hierarchy (``hrl``) and its mono-layer
ablation (``mono``) are ``hrlnav.hrl``; the learned baselines are ``hrlnav.baselines``."""

from __future__ import annotations

import dataclasses
import importlib
from pathlib import Path
from types import ModuleType
from typing import Any

from hrlnav.hrl.config import Sectioned


@dataclasses.dataclass(frozen=True)
class Method:
    """Where a method lives: ``config`` (``module:Class``) and ``trainer`` (a module with
    ``train(config, out)`` and ``resume(out, steps)``), imported when used."""

    config: str
    trainer: str

    def config_class(self) -> type[Sectioned]:
        module, name = self.config.split(":")
        return getattr(importlib.import_module(module), name)

    def trainer_module(self) -> ModuleType:
        return importlib.import_module(self.trainer)


_HRL = Method("hrlnav.hrl.config:TrainConfig", "hrlnav.hrl.trainer")
_VALUE = Method("hrlnav.baselines.value.config:ValueConfig", "hrlnav.baselines.value.trainer")
METHODS: dict[str, Method] = {
    "hrl": _HRL,
    "mono": _HRL,
    "cadrl": _VALUE,
    "lstm-rl": _VALUE,
    "sarl": _VALUE,
    "ppo-laser": Method("hrlnav.baselines.ppo_laser:PPOConfig", "hrlnav.baselines.ppo_laser"),
}
#: The learned baselines (SPEC 7), in the tables' order.
BASELINES = ("cadrl", "lstm-rl", "sarl", "ppo-laser")


def method(name: str) -> Method:
    if name not in METHODS:
        raise ValueError(f"policy must be one of {', '.join(METHODS)}, got {name!r}")
    return METHODS[name]


def saved_policy(config: dict[str, Any]) -> str:
    """The method a saved config (checkpoint or policy file) trained: its ``run.policy``;
    flat configs, from before nesting, are all the hierarchy's (``policy``)."""
    if isinstance(config.get("run"), dict):
        return str(config["run"].get("policy", "hrl"))
    return str(config.get("policy", "hrl"))


def run_policy(source: Path, file_ok: bool = False) -> str:
    """The method of the run in the folder ``source`` (or, ``file_ok``, of the checkpoint
    file ``source``: a branch's), from its checkpoint's config; a folder without one is
    refused as a resume refuses it."""
    from hrlnav.hrl import checkpoint
    from hrlnav.runs import claim_run_folder

    source = Path(source)
    if file_ok and not source.exists():
        raise ValueError(f"{source} does not exist")
    if not (file_ok and source.is_file()):
        claim_run_folder(source, "resume")
        source = source / "checkpoint.pt"
    return saved_policy(checkpoint.load_run(source)[1])
