"""Policies as ONNX files, to run one without Python or torch (``hrlnav export --format
onnx``; docs/export.md says how to use them).

Each level's actor becomes one ONNX graph whose inputs are the observation's parts by
name and whose output is that level's action, with a dynamic batch axis. A JSON sidecar
says what the graphs leave out (frames and units, how sub-goals become options, the ORCA
guard the policy runs under) and which policy file, by SHA-256, they came from.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import importlib.util
import json
import logging
import warnings
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hrlnav._sim import BEAMS, LASER_CHANNELS
from hrlnav.atomic import write_atomic_together
from hrlnav.baselines.ppo_laser import LongActor, PPOConfig, PPOLaserPolicy, graph_net_inputs, net_inputs
from hrlnav.hrl import checkpoint
from hrlnav.hrl.config import TrainConfig
from hrlnav.hrl.nets import VECTOR_PARTS, Actor
from hrlnav.methods import saved_policy
from hrlnav.policies.base import replan_mask
from hrlnav.policies.learned import LearnedPolicy, infer, load_policy_file
from hrlnav.sim.batch import BatchSim

FORMAT = "hrlnav-onnx-v1"

#: The methods whose policy is an actor from observation to action. The value baselines
#: (cadrl, lstm-rl, sarl) are not: each step they score 81 candidate velocities by a
#: one-step lookahead through the humans' world states, which no observation holds.
ONNX_KINDS = ("hrl", "route", "mono", "ppo-laser")

#: The ONNX files' inputs in order, each with the ``BatchSim`` observation part it is. The
#: robot's velocity is ``robot_velocity`` because ``velocity`` names the low level's output.
INPUTS = {"laser": "laser", "target": "target", "robot_velocity": "velocity", "goal_distance": "goal_distance"}

#: The largest difference (m or m/s) from its torch actor that an exported file may show.
TOLERANCE = 1e-5

#: The sidecar's name in an export folder (beside ``FILE.onnx`` it is ``FILE.json``).
SIDECAR = "policy.json"

#: The packages an export needs (the ``onnx`` extra), by import name.
EXPORTER_PACKAGES = ("onnx", "onnxruntime", "onnxscript")

FRAMES = {
    "goal": "origin at the robot, +y toward the final goal",
    "subgoal": "origin at the robot, +y toward the current option's sub-goal",
    "axes": "right-handed: +x is +y turned clockwise by 90 degrees; metres and metres per second",
}


@dataclasses.dataclass(frozen=True)
class Level:
    """One actor as one ONNX file: ``name`` (``high``, ``low``), the name of its
    ``output``, the ``frame`` (a key of ``FRAMES``) its observation and action are in,
    the radius of the disc its action stays within, ``graph``, the actor taking the four
    ``INPUTS``, and ``torch_actions``, the actions the policy itself computes from an
    observation dict (not through ``graph``), which the file must match."""

    name: str
    output: str
    frame: str
    radius: float
    graph: nn.Module
    torch_actions: Callable[[dict[str, np.ndarray]], np.ndarray]

    @property
    def file(self) -> str:
        return f"{self.name}.onnx"


class ActorGraph(nn.Module):
    """An ``Actor`` with the observation's parts as separate inputs, joined into its
    vector in ``VECTOR_PARTS``'s order, as ``vector_of`` joins them."""

    def __init__(self, actor: Actor):
        super().__init__()
        self.actor = actor

    def forward(
        self, laser: torch.Tensor, target: torch.Tensor, robot_velocity: torch.Tensor, goal_distance: torch.Tensor
    ) -> torch.Tensor:
        parts = {"target": target, "velocity": robot_velocity, "goal_distance": goal_distance}
        return self.actor(laser, torch.cat([parts[name] for name in VECTOR_PARTS], dim=1))


class PPOLaserGraph(nn.Module):
    """ppo-laser's ``LongActor`` (its mean, as it acts) from the observation's parts; its
    own inputs are computed in the graph (``graph_net_inputs``), and ``goal_distance``,
    which it does not read, stays an input so that every export has the same four."""

    def __init__(self, actor: LongActor):
        super().__init__()
        self.actor = actor

    def forward(
        self, laser: torch.Tensor, target: torch.Tensor, robot_velocity: torch.Tensor, goal_distance: torch.Tensor
    ) -> torch.Tensor:
        return self.actor(*graph_net_inputs(laser, target, robot_velocity))


def levels_of(policy: LearnedPolicy | PPOLaserPolicy) -> list[Level]:
    """The actors of ``policy`` as levels, the high one first. A flat policy's only level
    is ``low``, observing in the goal frame (its sub-goal stays the final goal)."""
    if isinstance(policy, PPOLaserPolicy):
        actor = policy.actor
        return [
            Level("low", "velocity", "goal", actor.v_pref, PPOLaserGraph(actor), partial(_ppo_laser_actions, actor))
        ]
    low, high = policy.low, policy.high
    if high is None:
        return [Level("low", "velocity", "goal", float(low.scale), ActorGraph(low), partial(infer, low))]
    return [
        Level("high", "subgoal", "goal", float(high.scale), ActorGraph(high), partial(infer, high)),
        Level("low", "velocity", "subgoal", float(low.scale), ActorGraph(low), partial(infer, low)),
    ]


@torch.no_grad()
def _ppo_laser_actions(actor: LongActor, obs: dict[str, np.ndarray]) -> np.ndarray:
    """ppo-laser's mean actions as ``PPOLaserPolicy.act`` computes them (``net_inputs``)."""
    return actor(*(torch.from_numpy(x) for x in net_inputs(obs))).numpy()


def onnx_inputs(obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A ``BatchSim`` observation as an exported file's inputs, by name."""
    return {name: np.ascontiguousarray(obs[part], dtype=np.float32) for name, part in INPUTS.items()}


def output_paths(out: Path, levels: list[Level]) -> dict[str, Path]:
    """Where each level's file (by level name) and the sidecar (``"sidecar"``) go: in the
    folder ``out``, or at ``out`` and beside it for ``FILE.onnx`` and a one-level policy."""
    if out.suffix == ".onnx":
        if len(levels) > 1:
            files = ", ".join(level.file for level in levels)
            raise ValueError(f"--out {out}: a hierarchy is two ONNX files ({files}) and {SIDECAR}; give a folder")
        paths = {levels[0].name: out, "sidecar": out.with_suffix(".json")}
    else:
        if out.exists() and not out.is_dir():
            raise ValueError(f"--out {out} is a file: give a folder, or FILE.onnx for a one-level policy")
        paths = {level.name: out / level.file for level in levels}
        for name in ("high", "low"):  # a file that the new sidecar would not describe
            left = out / f"{name}.onnx"
            if name not in paths and left.exists():
                raise ValueError(f"{left} is left from another export; remove it or export to another folder")
        paths["sidecar"] = out / SIDECAR
    for path in paths.values():
        if path.is_dir():
            raise ValueError(f"{path} is a folder; cannot write the export's file there")
    return paths


def probe_observation(policy: LearnedPolicy | PPOLaserPolicy, scene: str, worlds: int = 8, steps: int = 10) -> dict:
    """A goal-frame observation of ``worlds`` val worlds of ``scene``, ``steps`` steps into
    their episodes under ``policy``: real inputs to trace the graphs with and check them on."""
    sim = BatchSim(scene, worlds, stream="val", seed=0, **policy.guard.sim_settings())
    obs = sim.reset()
    policy.begin_options(sim, np.ones(worlds, bool))
    for _ in range(steps):
        obs, _, terminated, truncated, info = sim.step(policy.act(sim, obs), local=True)
        replan = replan_mask(terminated, truncated, info)
        if replan.any():
            policy.begin_options(sim, replan)
    return sim.observe()


@contextlib.contextmanager
def _quiet_exporter() -> Iterator[None]:
    """torch's ONNX exporter without its chatter (skipped torchvision ops, axis-name
    notes), so ``hrlnav export`` prints one line; its errors still raise."""
    logger = logging.getLogger("torch.onnx")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r".*axis name")
            yield
    finally:
        logger.setLevel(level)


def onnx_model(level: Level, example: dict[str, torch.Tensor], properties: dict[str, str]) -> Any:
    """``level``'s graph as an ``onnx.ModelProto`` (torch's dynamo exporter), traced on
    ``example`` (a batch of at least 2 rows) with a dynamic batch axis, and with
    ``properties`` as its metadata."""
    import onnx

    batch = torch.export.Dim("batch")
    with _quiet_exporter(), torch.no_grad():
        program = torch.onnx.export(
            level.graph.eval(),
            tuple(example.values()),
            dynamo=True,
            verbose=False,
            input_names=list(INPUTS),
            output_names=[level.output],
            dynamic_shapes={name: {0: batch} for name in INPUTS},
        )
    assert program is not None  # dynamo=True returns the program
    model = program.model_proto
    model.doc_string = (
        f"hrlnav {properties['hrlnav.policy']} {level.name} actor: {level.output} in the {level.frame} frame"
    )
    onnx.helper.set_model_props(model, properties)
    return model


def largest_difference(model: bytes, level: Level, obs: dict[str, np.ndarray]) -> float:
    """The largest difference between what onnxruntime computes from the ONNX ``model``
    on observation ``obs`` and what the policy computes in torch (``level.torch_actions``)."""
    import onnxruntime

    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = 1
    session = onnxruntime.InferenceSession(model, options, providers=["CPUExecutionProvider"])
    (got,) = session.run([level.output], onnx_inputs(obs))
    return float(np.abs(got - level.torch_actions(obs)).max())


def input_layout(laser_range: float) -> list[dict[str, Any]]:
    """The inputs every exported file takes, in order, for the sidecar."""
    return [
        {
            "name": "laser",
            "shape": ["batch", LASER_CHANNELS, BEAMS],
            "dtype": "float32",
            "unit": "m",
            "range": [0.0, laser_range],
            "meaning": "per channel, 360 ranges to the nearest human disc (laser_range where none): channels "
            "0-5 the human positions of steps t-5 .. t (oldest first), 6-8 those positions predicted at constant "
            "velocity 1, 2, 3 steps ahead; beam k at k degrees counter-clockwise from +y",
        },
        {
            "name": "target",
            "shape": ["batch", 2],
            "dtype": "float32",
            "unit": "m",
            "meaning": "the frame's target (final goal or sub-goal) as (x, y) in the frame",
        },
        {
            "name": "robot_velocity",
            "shape": ["batch", 2],
            "dtype": "float32",
            "unit": "m/s",
            "meaning": "the robot's velocity as (x, y) in the frame",
        },
        {
            "name": "goal_distance",
            "shape": ["batch", 1],
            "dtype": "float32",
            "unit": "m",
            "meaning": "distance from the robot's centre to the final goal, whatever the frame",
        },
    ]


OUTPUT_MEANING = {
    "subgoal": "the next option's sub-goal as an offset (x, y) from the robot in the goal frame",
    "velocity": "the robot's preferred velocity (x, y) in the frame it observed in",
}


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _scene(kind: str, config: dict[str, Any], source: str) -> str:
    if kind == "ppo-laser":
        return PPOConfig().updated(config, source).world.scene
    return TrainConfig.of_saved(config, source).world.scene


def require_exporter() -> None:
    """Refuses, in one line, a machine without the packages an export needs."""
    missing = [name for name in EXPORTER_PACKAGES if importlib.util.find_spec(name) is None]
    if missing:
        raise ValueError(f"an ONNX export needs {', '.join(missing)}: pip install 'hrlnav[onnx]'")


@dataclasses.dataclass(frozen=True)
class OnnxExport:
    """What ``export_onnx`` wrote: the ``files`` (the ONNX files, then the sidecar) and the
    ``sidecar``'s content."""

    files: list[Path]
    sidecar: dict[str, Any]


def export_onnx(source: Path, out: Path) -> OnnxExport:
    """Writes the actors of ``source`` (a run's checkpoint or a policy file, of one of
    ``ONNX_KINDS``) as ONNX files with their sidecar at ``out``: a folder (``high.onnx``
    for a hierarchy, ``low.onnx``, ``policy.json``), or ``FILE.onnx`` with ``FILE.json``
    beside it for a one-level policy. Each file must act as its torch actor within
    ``TOLERANCE`` on a probe of real observations before any is written, and then all
    are written or none."""
    payload, config = checkpoint.load_run(source)
    kind = saved_policy(config)
    if kind not in ONNX_KINDS:
        raise ValueError(
            f"{source} holds a {kind} policy, which has no ONNX export (it scores candidate velocities "
            f"through the humans' world states, not an observation); ONNX export covers {', '.join(ONNX_KINDS)}"
        )
    require_exporter()
    policy = load_policy_file(source)
    assert isinstance(policy, (LearnedPolicy, PPOLaserPolicy))
    scene = _scene(kind, config, str(source))
    levels = levels_of(policy)
    paths = output_paths(out, levels)
    obs = probe_observation(policy, scene)
    example = {name: torch.from_numpy(x) for name, x in onnx_inputs(obs).items()}
    source_digest = sha256(Path(source).read_bytes())
    files: dict[Path, bytes] = {}
    described = []
    for level in levels:
        properties = {"hrlnav.format": FORMAT, "hrlnav.policy": kind, "hrlnav.level": level.name}
        model = onnx_model(level, example, {**properties, "hrlnav.source_sha256": source_digest})
        data = model.SerializeToString()
        difference = largest_difference(data, level, obs)
        if not difference <= TOLERANCE:
            raise ValueError(
                f"the ONNX {level.name} actor differs from torch's by {difference:.3g} (over {TOLERANCE:g}); "
                "nothing was written"
            )
        files[paths[level.name]] = data
        described.append(
            {
                "name": level.name,
                "file": paths[level.name].name,
                "sha256": sha256(data),
                "frame": level.frame,
                "output": {
                    "name": level.output,
                    "shape": ["batch", 2],
                    "dtype": "float32",
                    "unit": "m" if level.output == "subgoal" else "m/s",
                    "radius": level.radius,
                    "meaning": OUTPUT_MEANING[level.output],
                },
            }
        )
        opset = next(entry.version for entry in model.opset_import if entry.domain in ("", "ai.onnx"))
    world = BatchSim(scene, 1).config
    sidecar: dict[str, Any] = {
        "format": FORMAT,
        "policy": kind,
        "scene": scene,
        "source": {
            "file": str(source),
            "sha256": source_digest,
            "env_steps": payload.get("env_steps"),
            "val_success": payload.get("val_success"),
        },
        "opset": opset,
        "inputs": input_layout(float(payload["actors"]["laser_range"])),
        "levels": described,
        "frames": FRAMES,
        "guard": dataclasses.asdict(policy.guard),
        "world": {name: world[name] for name in ("dt", "robot_radius", "robot_v_pref", "option_steps")},
    }
    if isinstance(policy, LearnedPolicy) and policy.high is not None:
        sidecar["options"] = {
            "subgoal_radius": levels[0].radius,
            **dataclasses.asdict(policy.rule),  # paced, the goal snap and the opening settings
            "ends": "after option_steps steps, when the robot's centre comes within robot_radius of the "
            "sub-goal, or with the episode",
        }
    files[paths["sidecar"]] = (json.dumps(sidecar, indent=2) + "\n").encode()
    folder = paths["sidecar"].parent
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    try:
        write_atomic_together({path: _writer(data) for path, data in files.items()})
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    return OnnxExport(list(files), sidecar)


def _writer(data: bytes):
    return lambda tmp: Path(tmp).write_bytes(data)
