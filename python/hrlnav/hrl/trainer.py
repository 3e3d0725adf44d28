"""Hierarchical DDPG (and its mono-layer ablation), the paper's method on ``BatchSim``.

Reads top to bottom: the config lives in ``hrlnav.hrl.config.TrainConfig``; ``Trainer``
sets up seeding, the worlds, the networks and the memories, then ``run`` alternates
collecting steps with updates, validating and checkpointing on the way.

The method (SPEC 4):
- Every option (at most ``option_steps`` = 20 steps) the high actor picks a sub-goal
  offset in its goal frame (clamped to the 5 m disc); the low actor then drives toward
  it, acting in the sub-goal frame; the simulator's ORCA guards the executed velocity,
  keeping ``guard.orca_safety_margin`` of clearance. With ``high.subgoal_pace`` the sub-goal's
  distance also caps the low level's speed for the option (``hrlnav.policies.option_pace``):
  transitions keep their cap, and the low actor is trained on its proposal times the cap.
- Low level: DDPG with discount 0.6 on the low-level reward; an option that ends in a
  collision goes to the "fail" memory, any other to "success", and batches draw 0.6 :
  0.4 from them. Transitions are terminal at collision, success and sub-goal reached.
- High level: a one-step problem on the option reward R: critic loss
  ``(Critic(s, g) - R)^2``, actor loss ``-Critic_target(s, Actor(s))``, target copied
  every ``high.target_every`` updates; the actor starts learning at the first copy, and
  its loss adds ``high.prior_weight`` times the squared distance of its sub-goal from
  straight-at-the-goal, which keeps it where the critic has data. With ``high.gamma``
  the critic bootstraps from the next option's start instead (not the spec's scheme).
  Near the goal, ``high.goal_snap_distance`` makes the option aim at the goal itself.
- Both actors start out straight at their target (``hrlnav.hrl.nets.Actor``), so an
  untrained hierarchy behaves as the ORCA baseline and learning improves on it.
- Mono: no high level; the sub-goal is the final goal, all else as the low level.

The experiments that once lived here (whole-route exploration, mirrored options, a
searching actor, self-imitation, episode returns, a prior toward the start) left with
docs/experiments.md (git tag ``archive/concentric-experiments``); copying a scripted
route into the high actor is ``hrlnav clone-route`` (``hrlnav.baselines.route``).

Checkpoints are synchronisation points of the algorithm: right after one is written
every world starts a new episode, so a resumed run continues exactly as the
uninterrupted one (same seed on CPU, same bits).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hrlnav.atomic import write_atomic
from hrlnav.devices import torch_device
from hrlnav.hrl import checkpoint
from hrlnav.hrl.config import TrainConfig, read_toml, toml_line
from hrlnav.hrl.nets import KERNELS, WIDTH, Actor, Critic, into_disc, subgoal_actor, vector_of
from hrlnav.hrl.replay import OptionReplay, SubgoalReplay, stored_lasers
from hrlnav.policies import LearnedPolicy, Policy, SubgoalRule, replan_mask
from hrlnav.policies.harness import play
from hrlnav.policies.learned import actors_payload
from hrlnav.runs import (
    CLOCK_FIELDS,
    HRL_TAGS,
    TRAIN_FIELDS,
    VAL_FIELDS,
    IntervalMeans,
    Outcomes,
    ProgressLog,
    RecentEpisodes,
    StopSignals,
    claim_run_folder,
    resume_point,
    steps_of,
    with_threads_resolved,
    write_run_config,
)
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.mixture import MixedBatch

LOG_EVERY = 2_000  # environment steps between CSV rows and progress lines
# Each level's losses and mean Q are means over the updates since the last row.
LOG_FIELDS = (*TRAIN_FIELDS, *HRL_TAGS, *VAL_FIELDS, *CLOCK_FIELDS)
# The columns of progress.csv that measure the wall clock, not the run: a resumed run's
# log equals the uninterrupted one's in every other column.
WALL_CLOCK_FIELDS = CLOCK_FIELDS
EPISODE_ENDS = ("success", "collision", "timeout")  # the events (``EVENT_NAMES``) that end an episode

# The networks of a run, in the order they are made: the torch generator's draws follow
# this order, so whatever seeds torch and makes them here starts from the same weights.
NETWORKS = ("actor", "critic", "actor_target", "critic_target", "high_actor", "high_critic", "high_critic_target")


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """``target = (1 - tau) target + tau source``, each parameter as ``mul_`` then
    ``add_`` did one by one (same bits), in two multi-tensor calls."""
    with torch.no_grad():
        targets: list[torch.Tensor] = list(target.parameters())
        sources: list[torch.Tensor] = list(source.parameters())
        torch._foreach_mul_(targets, 1 - tau)
        torch._foreach_add_(targets, sources, alpha=tau)


def hard_update(target: nn.Module, source: nn.Module) -> None:
    target.load_state_dict(source.state_dict())


def make_networks(
    laser_range: float, v_pref: float, subgoal_radius: float, width: int = WIDTH, kernels: tuple[int, int] = KERNELS
) -> dict[str, nn.Module]:
    """Both levels' actors, critics and targets (``NETWORKS``), targets equal to their
    networks: one architecture, separate weights per level and role."""
    shape: dict[str, Any] = dict(width=width, kernels=kernels)
    nets = {
        "actor": Actor(laser_range, v_pref, **shape),
        "critic": Critic(laser_range, v_pref, **shape),
        "actor_target": Actor(laser_range, v_pref, **shape),
        "critic_target": Critic(laser_range, v_pref, **shape),
        "high_actor": subgoal_actor(laser_range, subgoal_radius, **shape),
        "high_critic": Critic(laser_range, subgoal_radius, **shape),
        "high_critic_target": Critic(laser_range, subgoal_radius, **shape),
    }
    for name in ("actor", "critic", "high_critic"):
        hard_update(nets[name + "_target"], nets[name])
    return nets


def adam(net: nn.Module, lr: float) -> torch.optim.Adam:
    """Adam over ``net``'s parameters. ``foreach`` (multi-tensor) takes the same steps as
    the default per-parameter loop on CPU, bit for bit; ``fused`` would be a little faster
    but rounds differently, and a resumed run must continue its parent's bits."""
    return torch.optim.Adam(net.parameters(), lr=lr, foreach=True)


class Trainer:
    """One training run in ``out`` (config.toml, progress.csv, checkpoint.pt, best.pt)."""

    # Made by ``make_networks`` and set by name (``NETWORKS``).
    actor: Actor
    critic: Critic
    actor_target: Actor
    critic_target: Critic
    high_actor: Actor
    high_critic: Critic
    high_critic_target: Critic

    def __init__(self, config: TrainConfig, out: Path, resume: dict[str, Any] | None = None, device: str = "cpu"):
        """``device``: where torch runs (``hrlnav.devices``); a run's own setting, not its
        config's, as it changes the bits but not what the run is."""
        config.validate()  # a config made without ``updated`` is checked here
        for name in ("opening_distance", "opening_wait", "opening_time"):
            if getattr(config.high, name) > 0:
                raise ValueError(
                    f"high.{name} = {getattr(config.high, name):g}: a deployment setting "
                    f"(hrlnav export --deploy high.{name}=V); training plays every option"
                )
        self.config = c = with_threads_resolved(config)
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(c.run.torch_threads)
        self.device = torch_device(device)
        # Deterministic kernels: the same bits every run on CPU; CUDA only warns where it has none.
        torch.use_deterministic_algorithms(True, warn_only=self.device.type != "cpu")
        torch.manual_seed(c.run.seed)
        self.rng = np.random.default_rng(c.run.seed)
        self.guard, self.rule = c.guard, SubgoalRule.of_config(c)

        # Worlds: the train stream, episode seeds from seed * 1e6 on; a mix's parts take
        # their envs in order, each its rows of every seed handed out.
        self.sim: BatchSim | MixedBatch
        if c.world.mix:
            self.sim = MixedBatch(
                c.world.parts(), **self.guard.sim_settings(), stream="train", seed=c.run.seed * 1_000_000
            )
        else:
            self.sim = BatchSim(
                c.world.scene,
                c.run.num_envs,
                **c.world.sim_settings(),
                **self.guard.sim_settings(),
                stream="train",
                seed=c.run.seed * 1_000_000,
            )
        sim_config = self.sim.config
        self.v_pref = float(sim_config["robot_v_pref"])
        self.robot_radius = float(sim_config["robot_radius"])
        self.subgoal_radius = self.sim.subgoal_radius

        # Networks and their optimizers.
        laser_range = float(sim_config["laser_range"])
        nets = make_networks(laser_range, self.v_pref, self.subgoal_radius, c.run.width, c.run.kernels)
        for name, net in nets.items():
            setattr(self, name, net.to(self.device))
        self.actor_opt = adam(self.actor, c.low.actor_lr)
        self.critic_opt = adam(self.critic, c.low.critic_lr)
        self.hierarchical = c.run.policy == "hrl"
        self.high_actor_opt = adam(self.high_actor, c.high.actor_lr)
        self.high_critic_opt = adam(self.high_critic, c.high.critic_lr)

        # Memories.
        self.replay = OptionReplay(c.low.replay_size, c.low.success_share)
        self.bootstraps = c.high.gamma > 0
        self.high_replay = SubgoalReplay(c.high.replay_size, bootstrapped=self.bootstraps)

        # Counters and running statistics.
        self.env_steps = 0
        self.updates = 0
        self.high_updates = 0
        self.last_validation = 0  # env steps at the last validation (or the run's start)
        self.last_log = 0  # env steps at the last progress.csv row (or the run's start)
        self.last_checkpoint = 0  # env steps at the last checkpoint (or the run's start)
        self.update_credit = 0.0
        self.high_credit = 0.0
        self.episodes = 0
        self.recent = RecentEpisodes(c.run.num_envs)  # the last training episodes
        self.means = IntervalMeans()  # the updates' losses and Q since the last progress row
        self.best_val = -1.0
        self.next_episode_seed = self.sim.seed
        if resume is not None:
            self._restore(resume)
        self._start_episodes()

    # -- collecting ------------------------------------------------------------------

    def _start_episodes(self) -> None:
        """Every world starts a fresh episode (at the start and after each checkpoint)."""
        n = self.config.run.num_envs
        seeds = np.arange(self.next_episode_seed, self.next_episode_seed + n)
        self.next_episode_seed += n
        obs = self.sim.reset(seeds)
        self.recent.restart()
        self.option_steps: list[list[tuple]] = [[] for _ in range(n)]
        self.pending_high: list[tuple | None] = [None] * n
        self.awaiting_next: list[tuple[Any, ...] | None] = [None] * n  # finished, next start unknown
        self.pace = np.ones(n, np.float32)  # each option's speed cap / v_pref
        self._plan(np.ones(n, bool))  # re-renders ``obs`` in place
        self.obs = self._copy_obs(obs)

    @staticmethod
    def _copy_obs(obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(laser, vector, the laser as the replay stores it) copies: ``obs`` is
        overwritten by the next step. Storing every world's laser once per step costs a
        fraction of converting each finished option's (``replay.stored_lasers``)."""
        laser = obs["laser"].copy()
        return laser, vector_of(obs).numpy(), stored_lasers(laser)

    def _plan(self, mask: np.ndarray) -> None:
        """New options for the envs in ``mask``: explored high-level sub-goals made options
        by ``self.rule`` (hrl), or the final goal kept (mono). Options waiting for their
        next start (``high.gamma``) get it here."""
        if not self.hierarchical:
            return
        obs = self.sim.observe()
        with torch.inference_mode():
            offsets = self.high_actor(self._tensor(obs["laser"]), vector_of(obs).to(self.device)).cpu().numpy()
        noisy = offsets + self.rng.normal(0, self.config.high.noise, offsets.shape)
        offsets = into_disc(torch.as_tensor(noisy, dtype=torch.float32), self.subgoal_radius).numpy()
        vector = vector_of(obs).numpy()
        for i in np.flatnonzero(mask):
            waiting = self.awaiting_next[i]
            if waiting is not None:
                self.high_replay.add(*waiting, obs["laser"][i][None], vector[i][None], 0.0)  # type: ignore[call-arg]
                self.awaiting_next[i] = None
        offsets, pace = self.rule.options(offsets, vector[:, 4], self.subgoal_radius)
        for i in np.flatnonzero(mask):
            self.pending_high[i] = (obs["laser"][i], vector[i], offsets[i])
        self.pace[mask] = pace[mask]
        self.sim.set_subgoal_offsets(offsets, mask)

    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(array, device=self.device)

    def _on_device(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        return {k: v.to(self.device) for k, v in batch.items()}

    def _noise_std(self) -> float:
        c = self.config
        frac = min(1.0, self.env_steps / (c.low.noise_steps or c.run.steps))
        return c.low.noise_start + frac * (c.low.noise_end - c.low.noise_start)

    def collect_step(self) -> int:
        """One step of every world; returns how many options finished."""
        laser, vector, stored = self.obs
        with torch.inference_mode():
            action = self.actor(self._tensor(laser), self._tensor(vector)).cpu().numpy()
        noisy = action + self.rng.normal(0, self._noise_std(), action.shape)
        pace = self.pace.copy()  # this step's options' caps: replanning below changes them
        action = into_disc(torch.as_tensor(noisy, dtype=torch.float32), self.v_pref).numpy() * pace[:, None]
        obs, reward, terminated, truncated, info = self.sim.step(action, local=True)
        event = info["event"]
        next_obs = self._copy_obs(obs)
        _, next_vector, next_stored = next_obs
        state = self.sim.state()
        reached = np.linalg.norm(state["robot_pos"] - state["subgoal"], axis=1) < self.robot_radius
        terminal = (event == "collision") | (event == "success") | reached
        option_done = info["option"]["done"]
        finished_options = 0
        for i in range(self.config.run.num_envs):
            if event[i] == "reset":
                continue  # the autoreset step: the action was ignored
            self.option_steps[i].append(
                (
                    stored[i],
                    vector[i],
                    action[i],
                    reward[i],
                    next_stored[i],
                    next_vector[i],
                    float(terminal[i]),
                    pace[i],
                )
            )
            if option_done[i]:
                self._finish_option(i, str(event[i]), float(info["option"]["reward"][i]))
                finished_options += 1
            if terminated[i] or truncated[i]:
                self.episodes += 1
        self.recent.step(reward, event, terminated | truncated, info)
        self.env_steps += int(np.sum(event != "reset"))
        replan = replan_mask(terminated, truncated, info)
        if replan.any():
            self._plan(replan)  # re-renders ``obs`` in place: new targets turn its frame
            self.obs = self._copy_obs(obs)
        else:
            self.obs = next_obs  # read-only from here: the memories hold their rows
        return finished_options

    def _finish_option(self, i: int, event: str, option_reward: float | None) -> None:
        """Stores env ``i``'s finished option; ``event`` is how its last step ended
        (``EVENT_NAMES``). Its high-level sample waits for the next option's start when
        the high level bootstraps and the episode goes on; an episode's end (a timeout
        too: its last observation is gone after the reset) ends the bootstrap.
        ``option_reward`` None (a checkpoint's cut) drops it. A low level that never
        learns (``low.updates_per_step`` 0) keeps no memory."""
        collided = event == "collision"
        steps = self.option_steps[i]
        if steps and self.config.low.updates_per_step > 0:
            cols = list(zip(*steps))
            self.replay.add_option(
                dict(
                    laser=np.stack(cols[0]),
                    vector=np.stack(cols[1]),
                    action=np.stack(cols[2]),
                    reward=np.array(cols[3], np.float32),
                    next_laser=np.stack(cols[4]),
                    next_vector=np.stack(cols[5]),
                    terminal=np.array(cols[6], np.float32),
                    pace=np.array(cols[7], np.float32),
                ),
                collided,
            )
        self.option_steps[i] = []
        pending, self.pending_high[i] = self.pending_high[i], None
        if pending is not None and option_reward is not None:
            if collided:
                option_reward += self.config.high.collision_reward
            laser, vector, offset = pending
            sample = (laser[None], vector[None], offset[None], np.array([option_reward], np.float32))
            if not self.bootstraps or event in EPISODE_ENDS:
                self.high_replay.add(*sample)
            else:
                self.awaiting_next[i] = sample

    # -- learning ----------------------------------------------------------------------

    def update_low(self) -> None:
        c = self.config.low
        b = self._on_device(self.replay.sample(c.batch_size, self.rng))
        pace = b["pace"][:, None]  # the actor proposes at full scale; its option caps the speed
        with torch.no_grad():
            next_action = self.actor_target(b["next_laser"], b["next_vector"]) * pace
            target = b["reward"] + c.gamma * (1 - b["terminal"]) * self.critic_target(
                b["next_laser"], b["next_vector"], next_action
            )
        features = self.critic.features(b["laser"])
        q = self.critic.value(features, b["vector"], b["action"])
        critic_loss = nn.functional.mse_loss(q, target)
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.critic_opt.step()
        # The actor's gradient flows through the critic's head only: the laser features
        # do not depend on the action, so the encoder pass above is reused.
        actor_loss = -self.critic.value(
            features.detach(), b["vector"], self.actor(b["laser"], b["vector"]) * pace
        ).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        self.actor_opt.step()
        soft_update(self.actor_target, self.actor, c.tau)
        soft_update(self.critic_target, self.critic, c.tau)
        self.updates += 1
        self.means.add(low_critic=critic_loss, low_actor=actor_loss, low_q=q.detach().mean())

    def update_high(self) -> None:
        c = self.config.high
        b = self._on_device(self.high_replay.sample(c.batch_size, self.rng))
        target = b["reward"]
        if self.bootstraps:
            with torch.no_grad():
                next_offset = self.high_actor(b["next_laser"], b["next_vector"])
                target = target + c.gamma * (1 - b["end"]) * self.high_critic_target(
                    b["next_laser"], b["next_vector"], next_offset
                )
        q = self.high_critic(b["laser"], b["vector"], b["offset"])
        critic_loss = nn.functional.mse_loss(q, target)
        self.high_critic_opt.zero_grad()
        critic_loss.backward()
        self.high_critic_opt.step()
        # The actor follows the target critic only once that is a trained copy: before
        # the first copy it is the random initial critic, whose gradient would walk the
        # actor away from its straight-at-the-goal start for nothing.
        if self.high_updates >= c.target_every:
            with torch.no_grad():
                features = self.high_critic_target.features(b["laser"])
            offset = self.high_actor(b["laser"], b["vector"])
            prior = into_disc(b["vector"][:, :2], self.subgoal_radius)  # the goal, or 5 m toward it
            drift = ((offset - prior) / self.subgoal_radius).square().sum(dim=1).mean()
            follow = -self.high_critic_target.value(features, b["vector"], offset).mean()
            actor_loss = follow + c.prior_weight * drift
            self.high_actor_opt.zero_grad()
            actor_loss.backward()
            self.high_actor_opt.step()
            self.means.add(high_actor=actor_loss)
        self.high_updates += 1
        if self.high_updates % c.target_every == 0:
            hard_update(self.high_critic_target, self.high_critic)
        self.means.add(high_critic=critic_loss, high_q=q.detach().mean())

    def learn(self, finished_options: int) -> None:
        c = self.config
        self.update_credit += c.run.num_envs * c.low.updates_per_step
        while self.update_credit >= 1.0 and len(self.replay) >= c.low.learning_starts:
            self.update_low()
            self.update_credit -= 1.0
        if len(self.replay) < c.low.learning_starts:
            self.update_credit = 0.0
        if self.hierarchical:
            self.high_credit += finished_options * c.high.updates_per_option
            while self.high_credit >= 1.0 and len(self.high_replay) >= c.high.learning_starts:
                self.update_high()
                self.high_credit -= 1.0
            if len(self.high_replay) < c.high.learning_starts:
                self.high_credit = 0.0

    # -- validating, logging, saving -------------------------------------------------------

    def policy(self) -> LearnedPolicy:
        return LearnedPolicy(
            self.actor, self.high_actor if self.hierarchical else None, self.config.run.policy, self.guard, self.rule
        )

    def validate(self) -> Outcomes:
        c = self.config
        result = validate(self.policy(), c.world, c.run.val_episodes)
        rate = result.success
        self.actor.train(), self.high_actor.train()
        if rate > self.best_val:
            self.best_val = rate
            checkpoint.save(
                {"config": c.as_dict(), "actors": self._actors(), "val_success": rate, "env_steps": self.env_steps},
                self.out / "best.pt",
            )
        return result

    def _actors(self) -> dict[str, Any]:
        high = self.high_actor if self.hierarchical else None
        return actors_payload(self.actor, high, float(self.sim.config["laser_range"]), self.v_pref, self.subgoal_radius)

    def state(self) -> dict[str, Any]:
        """Everything a resumed run needs (the worlds restart at checkpoints, see the
        module docstring)."""
        nets = {
            name: getattr(self, name).state_dict()
            for name in (*NETWORKS, "actor_opt", "critic_opt", "high_actor_opt", "high_critic_opt")
        }
        return {
            "config": self.config.as_dict(),
            "actors": self._actors(),
            "nets": nets,
            "replay": self.replay.state_dict(),
            "high_replay": self.high_replay.state_dict(),
            "counters": {
                k: getattr(self, k)
                for k in (
                    "env_steps",
                    "updates",
                    "high_updates",
                    "update_credit",
                    "high_credit",
                    "episodes",
                    "best_val",
                    "next_episode_seed",
                    "last_validation",
                    "last_log",
                    "last_checkpoint",
                )
            },
            "recent": self.recent.state_dict(),
            "losses": self.means.state_dict(),  # the next progress row's means include them
            "numpy_rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
        }

    def _restore(self, payload: dict[str, Any]) -> None:
        with checkpoint.restoring():
            for name, value in payload["nets"].items():
                getattr(self, name).load_state_dict(value)
            self.replay.load_state_dict(checkpoint.from_storable(payload["replay"]))
            self.high_replay.load_state_dict(checkpoint.from_storable(payload["high_replay"]))
            for k, v in payload["counters"].items():
                setattr(self, k, v)
            for k in ("last_validation", "last_log", "last_checkpoint"):
                if k not in payload["counters"]:  # older checkpoints: the schedule counts from here
                    setattr(self, k, self.env_steps)
            self.recent.load_state_dict(payload["recent"])
            self.means.load_state_dict(payload.get("losses", {}))
            self.rng.bit_generator.state = payload["numpy_rng"]
            torch.set_rng_state(payload["torch_rng"])
        # The optimizers and the low memory come back with the values they were saved
        # with; the config's own apply (they differ only in a branch), and ``adam``'s
        # multi-tensor steps (older checkpoints saved the per-parameter loop's, same bits).
        c = self.config
        for opt, lr in (
            (self.actor_opt, c.low.actor_lr),
            (self.critic_opt, c.low.critic_lr),
            (self.high_actor_opt, c.high.actor_lr),
            (self.high_critic_opt, c.high.critic_lr),
        ):
            for group in opt.param_groups:
                group["lr"], group["foreach"] = lr, True
        self.replay.success_share = c.low.success_share

    def save_checkpoint(self) -> None:
        # Flush running options as truncated (non-terminal transitions are kept), save,
        # then restart the worlds: the resumed run restarts them identically.
        for i in range(self.config.run.num_envs):
            self._finish_option(i, "none", option_reward=None)
        if self.config.run.fresh_seeds_after_checkpoint:
            self.next_episode_seed = self.sim.next_seed
        self.last_checkpoint = self.env_steps
        checkpoint.save(self.state(), self.out / "checkpoint.pt")
        self._start_episodes()

    def run(self, until: int | None = None) -> None:
        """Trains to ``config.run.steps`` environment steps (or stops early at ``until``, as
        an interrupted run would; ``resume`` then continues it exactly)."""
        c = self.config.run
        stop = c.steps if until is None else min(until, c.steps)
        write_run_config(self.out, self.config.to_toml(), self.env_steps)
        log = ProgressLog(self.out, self.env_steps, LOG_FIELDS, c.steps, HRL_TAGS, self.config.as_dict())
        try:
            with StopSignals() as signals:
                while self.env_steps < stop and signals.received is None:
                    self.learn(self.collect_step())
                    val = None
                    if self.env_steps - self.last_validation >= c.val_every or self.env_steps >= c.steps:
                        val, self.last_validation = self.validate(), self.env_steps
                    if self.env_steps - self.last_log >= LOG_EVERY or val is not None:
                        means = {k: round(v, 5) for k, v in self.means.take().items()}
                        log.write(self.env_steps, self.episodes, self.recent, val, **means)
                        self.last_log = self.env_steps
                    if self.env_steps - self.last_checkpoint >= c.checkpoint_every or self.env_steps >= c.steps:
                        self.save_checkpoint()
                signals.checkpoint_if_stopped(self, stop)
        finally:
            log.close()


def validate(policy: Policy, world, episodes: int) -> Outcomes:
    """Outcome shares on ``episodes`` episodes of the val stream in ``world`` (a ``World``).
    With a ``mix``, each part plays its share of them (``shares``, by its envs), seeds 0..
    of the val stream in its own world, and the outcomes are pooled: the best validation
    is the best on the mix."""
    parts = world.parts() if world.mix else [(world.scene, 1, world.sim_settings())]
    counts = shares(episodes, [envs for _, envs, _ in parts])
    played = [
        e
        for (scene, _, keywords), n in zip(parts, counts)
        for e in play(policy, scene, episodes=n, stream="val", num_envs=min(50, n), **keywords)
    ]
    return Outcomes.of(e.outcome for e in played)


def shares(total: int, weights: list[int]) -> list[int]:
    """``total`` split in proportion to ``weights`` by largest remainder (ties to the
    earlier part); a part left with none takes one from the largest share while that has
    more than one, so every part is played. They sum to ``total``, or to the number of
    parts where that is more."""
    if total < 1 or not weights or min(weights) < 1:
        raise ValueError(f"shares needs total >= 1 and weights >= 1, got total {total}, weights {weights}")
    whole = sum(weights)
    counts = [total * w // whole for w in weights]
    by_remainder = sorted(range(len(weights)), key=lambda k: (-(total * weights[k] % whole), k))
    for k in by_remainder[: total - sum(counts)]:
        counts[k] += 1
    for k in range(len(counts)):
        if counts[k] == 0:
            counts[k] = 1
            largest = counts.index(max(counts))
            if counts[largest] > 1:
                counts[largest] -= 1
    return counts


def train(config: TrainConfig, out: Path, device: str = "cpu") -> Trainer:
    """Trains from scratch into ``out``."""
    config.validate()
    claim_run_folder(out, "new")
    trainer = Trainer(config, out, device=device)
    trainer.run()
    return trainer


# What a branch keeps from its parent: its identity (policy, networks' shape, seed, whose random streams
# it continues), the memories' capacities and what the high memory's values mean.
KEPT_BY_A_BRANCH = (
    "run.policy",
    "run.width",  # the networks' shape: the parent's weights would not fit another
    "run.encoder",
    "run.seed",
    "low.replay_size",
    "high.replay_size",
    "high.gamma",
    "high.collision_reward",
)


def branch(source: Path, out: Path, changes: dict[str, Any], toml: Path | None = None) -> Trainer:
    """A new run in ``out`` that continues the checkpoint of ``source`` (a run folder or
    a checkpoint file) with other settings: the parent's saved settings, then ``toml``,
    then ``changes``. It takes over everything a resume would (networks, optimizers at
    the new learning rates, memories, counters, random state), so ``steps`` counts the
    parent's steps too, but keeps its own best: ``best.pt`` is its own best validation.
    ``branched_from.toml`` records the parent and what changed."""
    source = Path(source)
    path = source / "checkpoint.pt" if source.is_dir() else source
    claim_run_folder(out, "new")
    payload, saved = checkpoint.load_run(path)
    parent = TrainConfig.of_saved(saved, str(path), resuming=True)
    config = parent.updated(read_toml(toml), str(toml), typed=True) if toml is not None else parent
    config = with_threads_resolved(config.updated(changes, "command line"))
    kept = [
        f"{name} ({parent.get(name)!r} -> {config.get(name)!r})"
        for name in KEPT_BY_A_BRANCH
        if config.get(name) != parent.get(name)
    ]
    if kept:
        raise ValueError(f"a branch keeps its parent's {', '.join(kept)}; train a new run instead")
    parent_steps = steps_of(payload, path)
    if config.run.steps <= parent_steps:
        raise ValueError(f"run.steps counts the parent's steps too: {config.run.steps} is not past its {parent_steps}")
    changed = parent.changes(config)
    trainer = Trainer(config, out, resume=payload)
    trainer.best_val = -1.0  # the parent's best is in the parent's best.pt
    record = (
        toml_line("checkpoint", str(path.resolve()))
        + toml_line("env_steps", trainer.env_steps)
        + "\n[changed]\n"
        + "".join(toml_line(name, value) for name, value in changed.items())
    )
    write_atomic(Path(out) / "branched_from.toml", lambda tmp: Path(tmp).write_text(record))
    trainer.run()
    return trainer


def resume(out: Path, steps: int | None = None, device: str = "cpu") -> Trainer:
    """Continues the run in ``out`` from its checkpoint. With the same step total the
    continuation is exact; a new total also stretches the exploration-noise schedule."""
    config, payload = resume_point(out, steps, lambda saved, source: TrainConfig.of_saved(saved, source, resuming=True))
    trainer = Trainer(config, out, resume=payload, device=device)
    trainer.run()
    return trainer
