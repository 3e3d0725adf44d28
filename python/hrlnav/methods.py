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


def export_run(source: Path, destination: Path, deployment: dict[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
    """Writes the policy file of a run's ``best.pt`` or ``checkpoint.pt`` (``source``) by the
    exporter of the method its config names; returns (that method, what was written, less
    the weights). ``deployment`` (``hrlnav.policies.DEPLOYMENT_SETTINGS``) is for the
    hierarchy and mono, whose guard sits outside the weights; the baselines refuse it."""
    from hrlnav.hrl import checkpoint
    from hrlnav.policies import BASELINE_KINDS, export_policy

    _, saved = checkpoint.load_run(Path(source))  # a file without a training config: one line
    kind = saved_policy(saved)
    if kind in BASELINE_KINDS:
        if deployment:
            raise ValueError(f"deployment settings (--deploy) are for hrl and mono policies, not {kind}")
        if kind == "ppo-laser":
            from hrlnav.baselines.ppo_laser import export
        else:
            from hrlnav.baselines.value.policy import export
        return kind, export(Path(source), Path(destination))
    return kind, export_policy(Path(source), Path(destination), deployment)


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
