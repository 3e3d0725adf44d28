"""``ppo-laser``: Long et al. (ICRA 2018), PPO on raw laser scans (SPEC 7).

The method: a Gaussian policy reads the last 3 laser scans (1-D convolutions, then fully
connected layers joined with the goal in polar form and the robot's velocity) and
outputs a velocity; a value network of the same architecture with its own weights
estimates the return. Both learn by PPO: ``num_envs`` worlds each run ``horizon`` steps,
advantages come from GAE, and the policy follows the clipped surrogate for a few epochs
of minibatches. The reward is Long et al.'s: ``2.5 x`` progress toward the goal per step,
``+15`` on arrival (instead of that step's progress, as their reward's goal term),
``-15`` on collision; the rotation term is 0 for a holonomic robot. Success and collision
end an episode for the return; a timeout bootstraps from its last observation's value.
The robot acts on the world directly (``UNGUARDED``), as the authors trained it.

Where this departs from Long et al.: the laser is ours (SPEC 3: 360 beams of 1 degree in
the goal frame, not 512 beams over 180 degrees in the robot's heading frame), so the
goal's angle in the observation frame is always 0 and only its distance informs; the
actions are holonomic velocities in that frame (+y toward the goal), clipped to
``v_pref`` by the simulator, not (v, w) of a differential drive; one scene per run, not
their two-stage curriculum over many robots; one robot among ORCA humans, not many
learning robots. Advantages are normalised per update (common PPO practice; the paper
does not say).

Checkpoints fall on rollout boundaries, and right after one every world restarts at
fresh seeds, so a resumed run continues exactly as the uninterrupted one (same bits on
the same CPU and torch build).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hrlnav.baselines.common import RUN_RANGES, UNGUARDED, BaselineRun
from hrlnav.hrl import checkpoint
from hrlnav.hrl.config import SCENES, WORLD_RANGES, Range, Sectioned, World
from hrlnav.hrl.trainer import validate
from hrlnav.policies.learned import INFERENCE_ROWS
from hrlnav.runs import (
    CLOCK_FIELDS,
    PPO_TAGS,
    TRAIN_FIELDS,
    VAL_FIELDS,
    Outcomes,
    ProgressLog,
    RecentEpisodes,
    StopSignals,
    claim_run_folder,
    resume_point,
    with_threads_resolved,
    write_run_config,
)
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.guard import Guard

NAME = "ppo-laser"

#: The laser channels the networks read: history frames t-2, t-1, t (Long et al.'s 3 scans).
SCAN_CHANNELS = slice(3, 6)

#: The events that end an episode with no future (no bootstrap); ``timeout`` bootstraps.
TERMINAL_EVENTS = ("success", "collision")

# -- the config ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class PPO:
    """PPO's settings and Long et al.'s reward."""

    gamma: float = 0.99
    """Discount per step."""
    gae_lambda: float = 0.95
    """GAE's lambda."""
    clip: float = 0.1
    """Clip range of the probability ratio in the surrogate."""
    lr: float = 5e-5
    """Adam learning rate of both networks."""
    horizon: int = 128
    """Steps per world per rollout."""
    epochs: int = 4
    """Passes over each rollout's samples."""
    minibatch: int = 1024
    """Samples per gradient step (a rollout of 16 worlds x 128 steps makes 2)."""
    value_coef: float = 0.5
    """Weight of the value loss beside the policy loss in the joint gradient step."""
    entropy_coef: float = 0.0
    """Weight of the entropy bonus (0: none, the policy's spread is learned freely)."""
    max_grad_norm: float = 0.5
    """Clip of the joint gradient's norm per step (inf: no clipping)."""
    log_std_init: float = -0.5
    """Initial log standard deviation of the actions (m/s; -0.5 is a spread of 0.6 m/s)."""
    progress_weight: float = 2.5
    """Reward per metre of progress toward the goal."""
    arrival_reward: float = 15.0
    """Reward on reaching the goal, in place of that step's progress."""
    collision_reward: float = -15.0
    """Reward added on a collision."""


_SAMPLE_BYTES = 3 * 360 * 4  # a sample's scans, float32
MAX_ROLLOUT = 1_000_000  # samples: 4.3 GB of scans

#: Every numeric field's range, by ``section.field``.
PPO_RANGES: dict[str, Range] = {
    **WORLD_RANGES,
    "ppo.gamma": Range(0, 1, low_open=True, high_open=True),
    "ppo.gae_lambda": Range(0, 1),
    "ppo.clip": Range(0, 1, low_open=True),
    "ppo.lr": Range(0, low_open=True),
    "ppo.horizon": Range(1, 100_000),
    "ppo.epochs": Range(1, 1000),
    "ppo.minibatch": Range(1, MAX_ROLLOUT),
    "ppo.value_coef": Range(0),
    "ppo.entropy_coef": Range(0),
    "ppo.max_grad_norm": Range(0, low_open=True, finite=False, note=" (inf: no clipping)"),
    "ppo.log_std_init": Range(-10, 2),
    "ppo.progress_weight": Range(0),
    "ppo.arrival_reward": Range(),
    "ppo.collision_reward": Range(),
    **RUN_RANGES,
}
PPO_CHOICES: dict[str, tuple[str, ...]] = {"run.policy": (NAME,), "world.scene": SCENES}


@dataclasses.dataclass(frozen=True)
class PPOConfig(Sectioned):
    """``ppo-laser``'s settings, sections ``[world]``, ``[ppo]``, ``[run]``."""

    RANGES = PPO_RANGES
    CHOICES = PPO_CHOICES

    world: World = dataclasses.field(default_factory=World)
    ppo: PPO = dataclasses.field(default_factory=PPO)
    run: BaselineRun = dataclasses.field(default_factory=lambda: BaselineRun(policy=NAME))

    def check_rules(self) -> None:
        """A rollout (``ppo.horizon`` x ``run.num_envs`` samples) must fit in memory."""
        samples = self.ppo.horizon * self.run.num_envs
        if samples > MAX_ROLLOUT:
            raise ValueError(
                f"ppo.horizon x run.num_envs must be <= {MAX_ROLLOUT:,} samples, got {samples:,} "
                f"(a sample holds {_SAMPLE_BYTES // 1000} kB of scans)"
            )


# -- the networks --------------------------------------------------------------------------


def normalise_scans(scans: torch.Tensor, laser_range: float) -> torch.Tensor:
    """Long et al.'s scaling: ranges in [0, laser_range] to [-0.5, 0.5]."""
    return scans / laser_range - 0.5


def goal_polar(target: np.ndarray) -> np.ndarray:
    """The target (B, 2, observation frame) as (distance, angle), float32 (B, 2). The
    angle is counter-clockwise from +y, as the beams count, so ``atan2(-x, y)``: 0 in the
    goal frame, where +y points at the goal."""
    distance = np.linalg.norm(target, axis=1)
    angle = np.arctan2(-target[:, 0], target[:, 1])
    return np.stack([distance, angle], axis=1).astype(np.float32)


def net_inputs(obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """A ``BatchSim`` observation as the networks' inputs, fresh float32 arrays: the 3
    latest scans (B, 3, 360) and (goal distance, goal angle, velocity x, velocity y) (B, 4)."""
    scans = np.ascontiguousarray(obs["laser"][:, SCAN_CHANNELS], dtype=np.float32)
    vector = np.concatenate([goal_polar(obs["target"]), obs["velocity"]], axis=1).astype(np.float32)
    return scans, vector


def graph_net_inputs(
    laser: torch.Tensor, target: torch.Tensor, velocity: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """``net_inputs`` in torch, for a graph that starts from the observation's parts (the
    ONNX export): the same numbers to float32 rounding (tests/test_onnx_export.py)."""
    distance = torch.linalg.vector_norm(target, dim=1, keepdim=True)
    angle = torch.atan2(-target[:, 0:1], target[:, 1:2])
    return laser[:, SCAN_CHANNELS], torch.cat([distance, angle, velocity], dim=1)


VECTOR = 4  # goal distance, goal angle, velocity (2)


class ScanTower(nn.Module):
    """Long et al.'s network body: conv1d 32 filters k5 s2, conv1d 32 k3 s2, FC 256, joined
    with the goal and velocity, FC 128, then a linear layer of ``outputs``."""

    def __init__(self, laser_range: float, outputs: int, beams: int = 360):
        super().__init__()
        self.laser_range = float(laser_range)  # an attribute, not a buffer: exports halve tensors
        self.conv = nn.Sequential(nn.Conv1d(3, 32, 5, stride=2), nn.ReLU(), nn.Conv1d(32, 32, 3, stride=2), nn.ReLU())
        cells = ((beams - 5) // 2 + 1 - 3) // 2 + 1  # 88 for 360 beams
        self.scan_fc = nn.Linear(32 * cells, 256)
        self.joint_fc = nn.Linear(256 + VECTOR, 128)
        self.out = nn.Linear(128, outputs)

    def forward(self, scans: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
        x = self.conv(normalise_scans(scans, self.laser_range)).flatten(1)
        x = torch.relu(self.scan_fc(x))
        x = torch.relu(self.joint_fc(torch.cat([x, vector], dim=1)))
        return self.out(x)


class LongActor(nn.Module):
    """The Gaussian policy: mean ``v_pref * tanh(tower)`` (B, 2) and a learned
    state-independent log-std (2,). The mean head starts near 0 (weights scaled by 0.01),
    so early exploration is the noise's, not a random net's bias."""

    def __init__(self, laser_range: float, v_pref: float, log_std_init: float = -0.5):
        super().__init__()
        self.tower = ScanTower(laser_range, 2)
        with torch.no_grad():
            self.tower.out.weight.mul_(0.01)
            self.tower.out.bias.zero_()
        self.log_std = nn.Parameter(torch.full((2,), float(log_std_init)))
        self.v_pref = float(v_pref)

    def forward(self, scans: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
        """The mean action (B, 2), velocities in the observation frame."""
        return self.v_pref * torch.tanh(self.tower(scans, vector))

    def distribution(self, scans: torch.Tensor, vector: torch.Tensor) -> torch.distributions.Normal:
        mean = self(scans, vector)
        return torch.distributions.Normal(mean, self.log_std.exp().expand_as(mean))


class LongNet(nn.Module):
    """The policy (``actor``, a ``LongActor``) and the value network (``critic``, a
    ``ScanTower`` of 1 output with its own weights), trained together."""

    def __init__(self, laser_range: float, v_pref: float, log_std_init: float = -0.5):
        super().__init__()
        self.actor = LongActor(laser_range, v_pref, log_std_init)
        self.critic = ScanTower(laser_range, 1)

    def value(self, scans: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
        """V (B,)."""
        return self.critic(scans, vector)[:, 0]

    def forward(self, scans: torch.Tensor, vector: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(mean (B, 2), log-std (2,), value (B,))."""
        return self.actor(scans, vector), self.actor.log_std, self.value(scans, vector)


# -- reward and advantages -----------------------------------------------------------------


def reward(before: np.ndarray, after: np.ndarray, event: np.ndarray, ppo: PPO) -> np.ndarray:
    """Long et al.'s reward for a step of every world (float32 (B,)), from the goal
    distances (centre to goal, m) before and after it and its ``info["event"]``:
    progress, the arrival reward instead on success, plus the collision reward on a
    collision; 0 on the autoreset step, whose action was ignored."""
    progress = ppo.progress_weight * (before - after)
    out = np.where(event == "success", ppo.arrival_reward, progress)
    out = np.where(event == "collision", progress + ppo.collision_reward, out)
    return np.where(event == "reset", 0.0, out).astype(np.float32)


def advantages(
    rewards: np.ndarray,
    values: np.ndarray,
    terminal: np.ndarray,
    ended: np.ndarray,
    valid: np.ndarray,
    gamma: float,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """GAE over a rollout of T steps of B worlds: (advantages, returns), float32 (T, B).

    ``rewards``, ``terminal`` (success, collision), ``ended`` (any episode end, timeouts
    too) and ``valid`` (not an autoreset step) are (T, B); ``values`` (T + 1, B) is V of
    the observations before each step and after the last. A step that ended its episode
    bootstraps from the next observation's value unless terminal: with NEXT_STEP
    autoresets that observation is the episode's last, so a timeout bootstraps from it.
    Invalid steps get 0 and break no chain (the step before one always ended)."""
    steps = len(rewards)
    out = np.zeros_like(rewards, dtype=np.float32)
    running = np.zeros(rewards.shape[1], np.float32)
    for t in reversed(range(steps)):
        next_value = np.where(terminal[t], 0.0, values[t + 1])
        delta = rewards[t] + gamma * next_value - values[t]
        running = delta + gamma * lam * np.where(ended[t], 0.0, running)
        running = np.where(valid[t], running, 0.0).astype(np.float32)
        out[t] = running
    return out, (out + values[:steps]).astype(np.float32)


# -- the policy ----------------------------------------------------------------------------


class PPOLaserPolicy:
    """A trained ``LongActor`` acting deterministically (its mean) under ``guard``."""

    name = NAME

    def __init__(self, actor: LongActor, guard: Guard = UNGUARDED):
        self.actor = actor.eval()
        self.guard = guard

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        """Flat: the sub-goal stays the final goal."""

    @torch.no_grad()
    def act(self, sim: BatchSim, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Mean velocities (B, 2) in the observation frame, in passes of exactly
        ``INFERENCE_ROWS`` rows on one thread, so an env's action does not depend on
        the batch size (as ``hrlnav.policies.learned.infer``)."""
        scans_np, vector_np = net_inputs(obs)
        scans, vector = torch.from_numpy(scans_np), torch.from_numpy(vector_np)
        rows = len(scans)
        padded = -(-rows // INFERENCE_ROWS) * INFERENCE_ROWS
        if padded != rows:
            scans = torch.cat([scans, scans.new_zeros((padded - rows, *scans.shape[1:]))])
            vector = torch.cat([vector, vector.new_zeros((padded - rows, *vector.shape[1:]))])
        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            out = [
                self.actor(scans[k : k + INFERENCE_ROWS], vector[k : k + INFERENCE_ROWS])
                for k in range(0, padded, INFERENCE_ROWS)
            ]
        finally:
            torch.set_num_threads(threads)
        return torch.cat(out)[:rows].numpy().astype(np.float32)

    @classmethod
    def load(cls, path: Path) -> PPOLaserPolicy:
        """From a training checkpoint (checkpoint.pt, best.pt) or an exported file."""
        payload = checkpoint.load(path)
        saved = payload.get("config")
        if not isinstance(saved, dict) or not isinstance(saved.get("run"), dict) or saved["run"].get("policy") != NAME:
            raise ValueError(f"{path} is not a {NAME} policy file (its config names no run.policy = {NAME!r})")
        try:
            config = PPOConfig().updated(saved, str(path))
            nets = payload["actors"]
            actor = LongActor(float(nets["laser_range"]), float(nets["v_pref"]), config.ppo.log_std_init)
            actor.load_state_dict(nets["policy"])
        except (KeyError, RuntimeError, TypeError) as e:
            raise ValueError(f"{path} does not hold a {NAME} policy ({type(e).__name__}: {e})") from None
        return cls(actor)


# -- training ------------------------------------------------------------------------------

# A row per rollout: its update's mean losses, the entropy after it, the rollout's mean V.
LOG_FIELDS = (*TRAIN_FIELDS, *PPO_TAGS, *VAL_FIELDS, *CLOCK_FIELDS)


@dataclasses.dataclass
class Rollout:
    """``horizon`` steps of every world; (T, B) arrays but ``scans``/``vector``/``values``,
    which hold T + 1 observations (the last one's for the bootstrap)."""

    scans: np.ndarray
    vector: np.ndarray
    actions: np.ndarray
    log_probs: np.ndarray
    values: np.ndarray
    rewards: np.ndarray
    terminal: np.ndarray
    ended: np.ndarray
    valid: np.ndarray


class PPOTrainer:
    """One ``ppo-laser`` run in ``out`` (config.toml, progress.csv, checkpoint.pt, best.pt)."""

    def __init__(self, config: PPOConfig, out: Path, resume: dict[str, Any] | None = None):
        config.validate()  # a config made without ``updated`` is checked here
        self.config = c = with_threads_resolved(config)
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(c.run.torch_threads)
        torch.use_deterministic_algorithms(True)
        torch.manual_seed(c.run.seed)
        self.rng = np.random.default_rng(c.run.seed)
        self.sim = BatchSim(
            c.world.scene,
            c.run.num_envs,
            **c.world.sim_settings(),
            **UNGUARDED.sim_settings(),
            stream="train",
            seed=c.run.seed * 1_000_000,
        )
        self.laser_range = float(self.sim.config["laser_range"])
        self.v_pref = float(self.sim.config["robot_v_pref"])
        self.net = LongNet(self.laser_range, self.v_pref, c.ppo.log_std_init)
        self.opt = torch.optim.Adam(self.net.parameters(), lr=c.ppo.lr)
        self.env_steps = 0
        self.episodes = 0
        self.updates = 0
        self.best_val = -1.0
        self.last_validation = 0
        self.last_checkpoint = 0
        self.next_episode_seed = self.sim.seed
        self.recent = RecentEpisodes(c.run.num_envs)  # the last training episodes
        self.losses: dict[str, float] = {}
        if resume is not None:
            self._restore(resume)
        self._start_episodes()

    # -- collecting --------------------------------------------------------------------

    def _start_episodes(self) -> None:
        """Every world starts a fresh episode (at the start and after each checkpoint)."""
        n = self.config.run.num_envs
        seeds = np.arange(self.next_episode_seed, self.next_episode_seed + n)
        self.next_episode_seed += n
        self.obs = net_inputs(self.sim.reset(seeds))
        self.distance = self._goal_distance()
        self.recent.restart()

    def _goal_distance(self) -> np.ndarray:
        state = self.sim.state()
        return np.linalg.norm(state["robot_pos"] - state["robot_goal"], axis=1)

    @torch.no_grad()
    def _act(self, scans: np.ndarray, vector: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(sampled actions, their log-probabilities, values) for one observation of every world."""
        s, v = torch.from_numpy(scans), torch.from_numpy(vector)
        dist = self.net.actor.distribution(s, v)
        noise = torch.from_numpy(self.rng.standard_normal(dist.mean.shape).astype(np.float32))
        action = dist.mean + dist.stddev * noise
        return action.numpy(), dist.log_prob(action).sum(1).numpy(), self.net.value(s, v).numpy()

    def collect(self) -> Rollout:
        """``ppo.horizon`` steps of every world with the sampled policy."""
        horizon, n = self.config.ppo.horizon, self.config.run.num_envs
        scans = np.zeros((horizon + 1, n, 3, self.obs[0].shape[-1]), np.float32)
        vector = np.zeros((horizon + 1, n, VECTOR), np.float32)
        actions = np.zeros((horizon, n, 2), np.float32)
        log_probs, values = np.zeros((horizon, n), np.float32), np.zeros((horizon + 1, n), np.float32)
        rewards = np.zeros((horizon, n), np.float32)
        terminal, ended, valid = (np.zeros((horizon, n), bool) for _ in range(3))
        for t in range(horizon):
            scans[t], vector[t] = self.obs
            actions[t], log_probs[t], values[t] = self._act(*self.obs)
            obs, _, term, trunc, info = self.sim.step(actions[t], local=True)
            event = info["event"]
            distance = self._goal_distance()
            rewards[t] = reward(self.distance, distance, event, self.config.ppo)
            terminal[t], ended[t], valid[t] = term, term | trunc, event != "reset"
            self.distance, self.obs = distance, net_inputs(obs)
            self._count(event, ended[t])
            self.recent.step(rewards[t], event, ended[t], info)
        scans[horizon], vector[horizon] = self.obs
        with torch.no_grad():
            values[horizon] = self.net.value(torch.from_numpy(self.obs[0]), torch.from_numpy(self.obs[1])).numpy()
        return Rollout(scans, vector, actions, log_probs, values, rewards, terminal, ended, valid)

    def _count(self, event: np.ndarray, ended: np.ndarray) -> None:
        self.env_steps += int(np.sum(event != "reset"))
        self.episodes += int(np.sum(ended))

    # -- learning ----------------------------------------------------------------------

    def update(self, rollout: Rollout) -> None:
        """PPO's epochs of minibatches over the rollout's valid steps."""
        p = self.config.ppo
        adv, returns = advantages(
            rollout.rewards, rollout.values, rollout.terminal, rollout.ended, rollout.valid, p.gamma, p.gae_lambda
        )
        keep = rollout.valid.reshape(-1)
        scans = torch.from_numpy(rollout.scans[:-1].reshape(-1, *rollout.scans.shape[2:])[keep])
        vector = torch.from_numpy(rollout.vector[:-1].reshape(-1, VECTOR)[keep])
        actions = torch.from_numpy(rollout.actions.reshape(-1, 2)[keep])
        old_log_probs = torch.from_numpy(rollout.log_probs.reshape(-1)[keep])
        returns_t = torch.from_numpy(returns.reshape(-1)[keep])
        adv_t = torch.from_numpy(adv.reshape(-1)[keep])
        if len(adv_t) > 1:
            adv_t = (adv_t - adv_t.mean()) / (adv_t.std() + 1e-8)
        sums = {"policy_loss": 0.0, "value_loss": 0.0}
        batches = 0
        for _ in range(p.epochs):
            order = torch.from_numpy(self.rng.permutation(len(adv_t)))
            for k in range(0, len(order), p.minibatch):
                b = order[k : k + p.minibatch]
                policy_loss, value_loss = self._step(
                    scans[b], vector[b], actions[b], old_log_probs[b], adv_t[b], returns_t[b]
                )
                sums["policy_loss"] += policy_loss
                sums["value_loss"] += value_loss
                batches += 1
        self.updates += 1
        self.losses = {k: v / max(batches, 1) for k, v in sums.items()}
        self.losses["entropy"] = self._entropy()
        self.losses["v"] = float(rollout.values[:-1][rollout.valid].mean())

    def _step(
        self,
        scans: torch.Tensor,
        vector: torch.Tensor,
        actions: torch.Tensor,
        old_log_probs: torch.Tensor,
        adv: torch.Tensor,
        returns: torch.Tensor,
    ) -> tuple[float, float]:
        """One gradient step on the clipped surrogate, the value loss and the entropy bonus."""
        p = self.config.ppo
        dist = self.net.actor.distribution(scans, vector)
        ratio = (dist.log_prob(actions).sum(1) - old_log_probs).exp()
        surrogate = torch.min(ratio * adv, ratio.clamp(1 - p.clip, 1 + p.clip) * adv)
        policy_loss = -surrogate.mean()
        value_loss = (self.net.value(scans, vector) - returns).square().mean()
        entropy = dist.entropy().sum(1).mean()
        loss = policy_loss + p.value_coef * value_loss - p.entropy_coef * entropy
        self.opt.zero_grad()
        loss.backward()
        if math.isfinite(p.max_grad_norm):
            nn.utils.clip_grad_norm_(self.net.parameters(), p.max_grad_norm)
        self.opt.step()
        return policy_loss.item(), value_loss.item()

    def _entropy(self) -> float:
        """The Gaussian's entropy (nats), the same in every state."""
        return float((self.net.actor.log_std.detach() + 0.5 * math.log(2 * math.pi * math.e)).sum())

    # -- validating, logging, saving -----------------------------------------------------

    def policy(self) -> PPOLaserPolicy:
        return PPOLaserPolicy(self.net.actor)

    def validate(self) -> Outcomes:
        c = self.config
        result = validate(self.policy(), c.world, c.run.val_episodes)
        rate = result.success
        self.net.train()
        if rate > self.best_val:
            self.best_val = rate
            checkpoint.save(
                {"config": c.as_dict(), "actors": self._actors(), "val_success": rate, "env_steps": self.env_steps},
                self.out / "best.pt",
            )
        return result

    def _actors(self) -> dict[str, Any]:
        return {"laser_range": self.laser_range, "v_pref": self.v_pref, "policy": self.net.actor.state_dict()}

    COUNTERS = (
        "env_steps",
        "episodes",
        "updates",
        "best_val",
        "last_validation",
        "last_checkpoint",
        "next_episode_seed",
    )

    def state(self) -> dict[str, Any]:
        """Everything a resumed run needs (the worlds restart at checkpoints)."""
        return {
            "config": self.config.as_dict(),
            "actors": self._actors(),
            "nets": {"net": self.net.state_dict(), "opt": self.opt.state_dict()},
            "counters": {k: getattr(self, k) for k in self.COUNTERS},
            "recent": self.recent.state_dict(),
            "losses": dict(self.losses),
            "numpy_rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
        }

    def _restore(self, payload: dict[str, Any]) -> None:
        with checkpoint.restoring():
            self.net.load_state_dict(payload["nets"]["net"])
            self.opt.load_state_dict(payload["nets"]["opt"])
            for k in self.COUNTERS:
                setattr(self, k, payload["counters"][k])
            self.recent.load_state_dict(payload["recent"])
            self.losses = {str(k): float(v) for k, v in payload.get("losses", {}).items()}
            self.rng.bit_generator.state = payload["numpy_rng"]
            torch.set_rng_state(payload["torch_rng"])
        for group in self.opt.param_groups:
            group["lr"] = self.config.ppo.lr

    def save_checkpoint(self) -> None:
        """Saves, then restarts every world at unused seeds: a resumed run does the same."""
        self.next_episode_seed = self.sim.next_seed
        self.last_checkpoint = self.env_steps
        checkpoint.save(self.state(), self.out / "checkpoint.pt")
        self._start_episodes()

    def run(self, until: int | None = None) -> None:
        """Trains to ``config.run.steps`` environment steps, rollout by rollout (the last
        may pass the total), or stops early at the first rollout boundary at or past
        ``until``, as an interrupted run would; ``resume`` then continues it exactly."""
        c = self.config.run
        stop = c.steps if until is None else min(until, c.steps)
        write_run_config(self.out, self.config.to_toml(), self.env_steps)
        log = ProgressLog(self.out, self.env_steps, LOG_FIELDS, c.steps, PPO_TAGS, self.config.as_dict())
        try:
            with StopSignals() as signals:
                while self.env_steps < stop and signals.received is None:
                    self.update(self.collect())
                    val = None
                    if self.env_steps - self.last_validation >= c.val_every or self.env_steps >= c.steps:
                        val, self.last_validation = self.validate(), self.env_steps
                    losses = {k: round(v, 5) for k, v in self.losses.items()}
                    log.write(self.env_steps, self.episodes, self.recent, val, **losses)
                    if self.env_steps - self.last_checkpoint >= c.checkpoint_every or self.env_steps >= c.steps:
                        self.save_checkpoint()
                signals.checkpoint_if_stopped(self, stop)
        finally:
            log.close()


def train(config: PPOConfig, out: Path) -> PPOTrainer:
    """Trains from scratch into ``out``."""
    config.validate()
    claim_run_folder(out, "new")
    trainer = PPOTrainer(config, out)
    trainer.run()
    return trainer


def resume(out: Path, steps: int | None = None) -> PPOTrainer:
    """Continues the run in ``out`` from its checkpoint; exact with the same step total."""
    config, payload = resume_point(out, steps, lambda saved, source: PPOConfig().updated(saved, source))
    trainer = PPOTrainer(config, out, resume=payload)
    trainer.run()
    return trainer


def export(source: Path, destination: Path) -> dict[str, Any]:
    """Writes the inference part of a run's ``best.pt`` or ``checkpoint.pt``: the policy's
    weights in float16 (inference runs them in float32 again), the config, the validation
    score and the env steps; then checks the file loads. Returns what was written, less
    the weights."""
    PPOLaserPolicy.load(source)  # refuses a file of another kind, naming it
    payload = checkpoint.load(source)
    actors = dict(payload["actors"])
    actors["policy"] = {k: v.half() if v.is_floating_point() else v for k, v in actors["policy"].items()}
    meta = {
        "config": payload["config"],
        "val_success": payload.get("val_success"),
        "env_steps": payload.get("env_steps", payload.get("counters", {}).get("env_steps")),
    }
    checkpoint.save({**meta, "actors": actors}, destination)
    PPOLaserPolicy.load(destination)  # refuse to leave a file that does not load
    return meta
