"""Trained actors as policies, and policy files: loading, the shipped weights beside
this module, and export."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrlnav.baselines.oracle import OraclePolicy
from hrlnav.baselines.orca import OrcaPolicy
from hrlnav.baselines.wait_go import WaitGoPolicy, read_waits, stand_until
from hrlnav.hrl.config import TrainConfig
from hrlnav.hrl.nets import KERNELS, WIDTH, Actor, subgoal_actor, vector_of
from hrlnav.policies.base import Policy, SubgoalRule
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.guard import Guard

#: Rows per inference pass. A matrix product's rounding depends on its shape and on how
#: many threads share it, so actors run in passes of exactly this many rows (the last
#: one padded with zeros) on one thread: an env's actions are then the same bits
#: whatever the batch size and torch's thread count (not across CPUs or torch builds).
INFERENCE_ROWS = 64


@torch.inference_mode()
def infer(actor: Actor, obs: dict[str, np.ndarray]) -> np.ndarray:
    """``actor``'s actions (B, 2) for a ``BatchSim`` observation, in the fixed layout of
    ``INFERENCE_ROWS`` rows per pass."""
    device = next((p.device for p in actor.parameters()), torch.device("cpu"))
    laser, vector = torch.as_tensor(obs["laser"], device=device), vector_of(obs).to(device)
    rows = len(laser)
    padded = -(-rows // INFERENCE_ROWS) * INFERENCE_ROWS
    if padded != rows:
        laser = torch.cat([laser, laser.new_zeros((padded - rows, *laser.shape[1:]))])
        vector = torch.cat([vector, vector.new_zeros((padded - rows, *vector.shape[1:]))])
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        out = [
            actor(laser[k : k + INFERENCE_ROWS], vector[k : k + INFERENCE_ROWS])
            for k in range(0, padded, INFERENCE_ROWS)
        ]
    finally:
        torch.set_num_threads(threads)
    return torch.cat(out)[:rows].cpu().numpy()


class LearnedPolicy:
    """Trained actors, acting deterministically. With ``high`` (hierarchical), each new
    option's sub-goal is the high actor's offset in the goal frame; without (mono), the
    sub-goal stays the final goal. ``guard`` is the protection it was trained under and
    ``rule`` how its offsets became options (``SubgoalRule``)."""

    def __init__(
        self,
        low: Actor,
        high: Actor | None,
        name: str,
        guard: Guard,
        rule: SubgoalRule = SubgoalRule(paced=False, goal_snap_distance=0.0),
    ):
        self.low, self.high, self.name = low.eval(), (high.eval() if high is not None else None), name
        self.guard, self.rule = guard, rule
        self.pace: np.ndarray | None = None  # per env, set as options begin
        self.start_distance: np.ndarray | None = None  # per env, kept as episodes begin (``rule.opening_distance``)

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        if self.high is None:
            return
        obs = sim.observe()
        distance = obs["goal_distance"][:, 0]
        start = self._start_distance(sim, distance, mask) if self.rule.opening_distance > 0 else None
        time = sim.clock()[0] if self.rule.opening_time > 0 else None
        offsets, pace = self.rule.options(self.offsets(sim, obs, mask), distance, sim.subgoal_radius, start, time)
        sim.set_subgoal_offsets(offsets, mask)
        self.keep_pace(sim, mask, pace)

    def keep_pace(self, sim: BatchSim, mask: np.ndarray, pace: np.ndarray) -> None:
        """Keeps the new options' speed caps (shares of ``v_pref``, (B,)) for the envs in
        ``mask``; ``act`` scales the low actor's velocity by them until the next option."""
        if self.pace is None or len(self.pace) != sim.num_envs:
            self.pace = np.ones(sim.num_envs, np.float32)
        self.pace[mask] = pace[mask]

    def _start_distance(self, sim: BatchSim, distance: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Each env's goal distance at its episode's first step: options begin there, so
        an env in ``mask`` at step 0 starts an episode and its distance is kept."""
        if self.start_distance is None or len(self.start_distance) != sim.num_envs:
            self.start_distance = np.full(sim.num_envs, np.nan, np.float32)
        starting = mask & (sim.clock()[1] == 0)
        self.start_distance[starting] = distance[starting]
        if np.isnan(self.start_distance[mask]).any():
            raise ValueError("an opening_distance needs options begun at every episode's first step")
        return self.start_distance

    def offsets(self, sim: BatchSim, obs: dict[str, np.ndarray], mask: np.ndarray) -> np.ndarray:
        """The high level's sub-goal offsets (B, 2, goal frame) from its observation
        ``obs``, before ``rule`` makes them options (a demonstration overrides this)."""
        assert self.high is not None
        return infer(self.high, obs)

    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        velocity = infer(self.low, obs)
        if self.pace is not None:
            velocity = velocity * self.pace[:, None]
        if self.rule.opening_wait > 0:
            velocity = stand_until(velocity, sim.clock()[0], self.rule.opening_wait)
        return velocity

    def to(self, device: torch.device) -> LearnedPolicy:
        """Runs the actors on ``device`` (CPU: the same bits on every run; CUDA: faster)."""
        self.low.to(device)
        if self.high is not None:
            self.high.to(device)
        return self

    @classmethod
    def load(cls, path: Path) -> LearnedPolicy:
        """From a training checkpoint or an exported policy file."""
        from hrlnav.hrl import checkpoint

        payload = checkpoint.load(path)
        try:
            nets = payload["actors"]
            saved = deployed_config(payload, str(path))
            # files from before the width and the kernels were settings: WIDTH, KERNELS
            shape = dict(width=nets.get("width", WIDTH), kernels=tuple(nets.get("kernels", KERNELS)))
            low = Actor(nets["laser_range"], nets["low_scale"], **shape)
            low.load_state_dict(nets["low"])
            high = None
            if nets.get("high") is not None:
                high = subgoal_actor(nets["laser_range"], nets["high_scale"], **shape)
                high.load_state_dict(nets["high"])
        except (KeyError, RuntimeError, TypeError) as e:
            raise ValueError(f"{path} does not hold hrlnav actors ({type(e).__name__}: {e})") from None
        return cls(low, high, saved.run.policy, saved.guard, SubgoalRule.of_config(saved))


def actors_payload(
    low: Actor, high: Actor | None, laser_range: float, low_scale: float, high_scale: float
) -> dict[str, Any]:
    """The ``actors`` entry of a checkpoint or policy file, as ``LearnedPolicy.load``
    reads it: the actors' weights on the CPU and what builds them again (their shape is
    the low actor's; both levels share it)."""
    return {
        "laser_range": laser_range,
        "low_scale": low_scale,
        "high_scale": high_scale,
        "width": low.width,
        "kernels": list(low.kernels),
        "low": on_cpu(low.state_dict()),
        "high": None if high is None else on_cpu(high.state_dict()),
    }


def on_cpu(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A state dict on the CPU: policy files load on machines without a GPU."""
    return {k: v.cpu() for k, v in state.items()}


SHIPPED = Path(__file__).resolve().parent

#: Shipped hierarchies: ``hrl``, the paper's method, ``route``, whose high actor is a
#: copy of a scripted route (``hrlnav clone-route``, ``hrlnav.baselines.route``; concentric
#: only), and ``hrl-mix``, one hierarchy trained on a mix of scenes and crowds for all of
#: them (``configs/mix-hrl.toml``).
HIERARCHICAL_KINDS = ("hrl", "route", "hrl-mix")

#: The kinds shipped as one file for every scene, ``policies/mix-KIND.pt``.
EVERY_SCENE_KINDS = {"hrl-mix": "hrl"}


#: The learned baselines' kinds (``hrlnav.baselines``), shipped as ``policies/SCENE-KIND.pt``.
BASELINE_KINDS = ("cadrl", "lstm-rl", "sarl", "ppo-laser")


def load_policy_file(path: Path) -> Policy:
    """Any training checkpoint or policy file, loaded by the method its config names."""
    from hrlnav.hrl import checkpoint
    from hrlnav.methods import saved_policy

    kind = saved_policy(checkpoint.load_run(path)[1])
    if kind == "ppo-laser":
        from hrlnav.baselines.ppo_laser import PPOLaserPolicy

        return PPOLaserPolicy.load(path)
    if kind in BASELINE_KINDS:
        from hrlnav.baselines.value.policy import ValuePolicy

        return ValuePolicy.load(path)
    return LearnedPolicy.load(path)


def shipped_file(kind: str, scene: str) -> Path:
    """Where the learned policy ``kind`` trained on ``scene`` ships (it may not); a kind
    trained for every scene (``EVERY_SCENE_KINDS``) ships once."""
    if kind in EVERY_SCENE_KINDS:
        return SHIPPED / f"mix-{EVERY_SCENE_KINDS[kind]}.pt"
    return SHIPPED / f"{scene}-{kind}.pt"


def shipped_policy(kind: str, scene: str) -> Policy:
    """The ORCA baseline, the oracle (``hrlnav.baselines.oracle``), the wait-go floor
    with the scene's wait from ``policies/wait-go.toml``, or the policy shipped as
    ``policies/SCENE-KIND.pt`` (KIND ``hrl``, ``route``, ``mono`` or a learned
    baseline's, ``BASELINE_KINDS``), or ``policies/mix-hrl.pt`` for ``hrl-mix`` on any
    scene."""
    if kind == "orca":
        return OrcaPolicy()
    if kind == "oracle":
        return OraclePolicy()
    if kind == "wait-go":
        path = SHIPPED / "wait-go.toml"
        waits = read_waits(path.read_text(), str(path))
        if scene not in waits:
            raise ValueError(f"{path} has no wait for {scene}; run scripts/pick_wait_go.py")
        return WaitGoPolicy(waits[scene])
    path = shipped_file(kind, scene)
    if not path.exists():
        raise ValueError(f"no shipped {kind} policy for {scene} ({path}); pass --checkpoint PATH")
    return load_policy_file(path)


#: The settings that sit between the actors and the world rather than in the weights, so
#: a policy can be deployed with values other than those it trained with.
DEPLOYMENT_SETTINGS = (
    "guard.protect",
    "guard.orca_safety_margin",
    "guard.orca_margin_scales_with_speed",
    "guard.orca_imminent_horizon",
    "high.goal_snap_distance",
    "high.opening_distance",
    "high.opening_wait",
    "high.opening_time",
)


def deployment_settings(values: dict[str, Any], source: str) -> dict[str, Any]:
    """Deployment settings by ``section.field``, from either those or their flat names
    (``orca_safety_margin``: what files exported before the config was nested hold)."""
    flat = TrainConfig.flat_names()
    named = {flat.get(name, name): value for name, value in values.items()}
    unknown = sorted(set(named) - set(DEPLOYMENT_SETTINGS))
    if unknown:
        raise ValueError(
            f"{source}: cannot deploy with {', '.join(unknown)}: only "
            f"{', '.join(DEPLOYMENT_SETTINGS)} sit outside the weights"
        )
    return named


def deployed_config(payload: dict[str, Any], source: str) -> TrainConfig:
    """The config a policy runs with: what its run saved, then its deployment settings."""
    saved = TrainConfig.of_saved(payload["config"], source)
    return saved.updated(deployment_settings(payload.get("deployment", {}), source), source)


def export_policy(source: Path, destination: Path, deployment: dict[str, Any] | None = None) -> dict:
    """Writes the inference part of a run's checkpoint (``best.pt`` or ``checkpoint.pt``):
    the actors in float16 (half the bytes; inference runs them in float32 again) with
    the run's config and validation score, for shipping under ``hrlnav/policies``.
    ``deployment`` overrides ``DEPLOYMENT_SETTINGS`` (by ``section.field`` or flat name)
    for every use of the file, on top of any the source already had; the file keeps it
    apart from the config the run trained with. Returns what was written, less the weights."""
    from hrlnav.hrl import checkpoint

    payload = checkpoint.load(source)
    if "actors" not in payload:
        raise ValueError(f"{source} holds no actors")
    deployment = {
        **deployment_settings(payload.get("deployment", {}), str(source)),
        **deployment_settings(deployment or {}, "the deployment settings"),
    }
    deployed = deployed_config({**payload, "deployment": deployment}, "the deployment settings")
    deployment = {name: deployed.get(name) for name in deployment}
    actors = dict(payload["actors"])
    for level in ("low", "high"):
        if actors.get(level) is not None:
            actors[level] = {k: v.half() if v.is_floating_point() else v for k, v in actors[level].items()}
    meta = {
        "config": payload["config"],
        "val_success": payload.get("val_success"),
        "env_steps": payload.get("env_steps"),
        "deployment": deployment,
    }
    if "route" in payload:  # hrlnav clone-route's own settings
        meta["route"] = payload["route"]
    checkpoint.save({**meta, "actors": actors}, destination)
    LearnedPolicy.load(destination)  # refuse to leave a file that does not load
    return meta
