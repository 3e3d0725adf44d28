"""CADRL, LSTM-RL and SARL trained as CrowdNav trains them (SPEC 7), on ``BatchSim``.

Reads top to bottom:
1. Imitation: ``value.demo_episodes`` episodes driven by ORCA (straight at the goal under
   ORCA with ``value.demo_safety_space`` of clearance); every state of an episode that
   ended in success or collision is labelled with its discounted return
   ``sum_k gamma^((k - t) dt v_pref) r_k`` and the network regresses on the labels for
   ``value.il_epochs`` passes (SGD with momentum).
2. RL: ``run.num_envs`` worlds stepped together, each taking a random action with
   probability epsilon (``value.epsilon_*``, by training episode) and otherwise the
   lookahead's best. A finished success or collision episode is labelled as CrowdNav
   does, when it is stored: ``r_t + gamma^(dt v_pref) V_target(s_{t+1})``, its last
   state ``r_T`` (timeouts are not stored, as in CrowdNav, unless ``value.store_timeouts``:
   then the last state bootstraps from the one it reached). Each finished episode earns
   ``value.updates_per_episode`` minibatches; the target copies the network every
   ``value.target_every`` episodes.
Rewards are CrowdNav's (``CrowdNavReward``); the robot acts with no ORCA protection, as
CrowdNav's does. Checkpoints are synchronisation points, as in ``hrlnav.hrl.trainer``:
after one every world starts a fresh episode, so a resumed run continues exactly.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hrlnav.baselines.common import UNGUARDED
from hrlnav.baselines.orca import OrcaPolicy
from hrlnav.baselines.value.config import ValueConfig
from hrlnav.baselines.value.joint_state import ACTIONS, Crowd, holonomic_actions, rotated_joint_state
from hrlnav.baselines.value.lookahead import best_actions, smallest_gap, values
from hrlnav.baselines.value.nets import NETWORKS
from hrlnav.baselines.value.policy import ValuePolicy, policy_payload
from hrlnav.hrl import checkpoint
from hrlnav.hrl.trainer import validate
from hrlnav.runs import (
    CLOCK_FIELDS,
    TRAIN_FIELDS,
    VAL_FIELDS,
    VALUE_TAGS,
    IntervalMeans,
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

LOG_EVERY = 2_000  # environment steps between CSV rows and progress lines
# The loss and the mean V are means over the minibatches since the last row.
LOG_FIELDS = (*TRAIN_FIELDS, *VALUE_TAGS, *VAL_FIELDS, *CLOCK_FIELDS)
#: Seeds of the demonstrations on the train stream, after the run's RL seeds' first half million.
DEMO_SEED_OFFSET = 500_000


class ValueMemory:
    """A ring of joint states (N x 13) with their value targets."""

    def __init__(self, capacity: int, humans: int):
        self.states = np.zeros((capacity, humans, 13), np.float32)
        self.targets = np.zeros(capacity, np.float32)
        self.size = self.next = 0

    def __len__(self) -> int:
        return self.size

    def add(self, states: np.ndarray, targets: np.ndarray) -> None:
        for s, v in zip(states, targets):
            self.states[self.next], self.targets[self.next] = s, v
            self.next = (self.next + 1) % len(self.targets)
            self.size = min(self.size + 1, len(self.targets))

    def sample(self, n: int, rng: np.random.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        k = rng.integers(0, self.size, n)
        return torch.from_numpy(self.states[k]), torch.from_numpy(self.targets[k])

    def state_dict(self) -> dict[str, Any]:
        return {"states": self.states[: self.size], "targets": self.targets[: self.size], "next": self.next}

    def load_state_dict(self, d: dict[str, Any]) -> None:
        n = len(d["targets"])
        self.states[:n], self.targets[:n] = d["states"], d["targets"]
        self.size, self.next = n, int(d["next"])


def discounted_returns(rewards: np.ndarray, discount: float) -> np.ndarray:
    """Imitation labels: ``sum_{k >= t} discount^(k - t) r_k`` for each step ``t``."""
    out, running = np.zeros(len(rewards), np.float64), 0.0
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + discount * running
        out[t] = running
    return out.astype(np.float32)


def bootstrapped_targets(rewards: np.ndarray, next_values: np.ndarray, discount: float, terminal: bool) -> np.ndarray:
    """RL labels of an episode: ``r_t + discount V(s_{t+1})``, ``next_values[t]`` being the
    target network's value of the state after step ``t``; the last step's label is its
    reward alone when the episode ended ``terminal`` (success, collision), not when it
    timed out."""
    targets = rewards.astype(np.float64) + discount * next_values.astype(np.float64)
    if terminal:
        targets[-1] = rewards[-1]
    return targets.astype(np.float32)


def step_rewards(config: ValueConfig, sim: BatchSim, state: dict[str, np.ndarray], event: np.ndarray) -> np.ndarray:
    """CrowdNav's reward of the step that led to ``state``, by the world's own verdict on
    arrival and collision (``event``)."""
    crowd = Crowd.of_sim(sim, state)
    gap = smallest_gap(crowd.robot_pos, crowd.human_pos, crowd.robot_radius + crowd.human_radius)
    gap = torch.where(torch.from_numpy(event == "collision"), torch.full_like(gap, -1.0), gap.clamp(min=0.0))
    return config.reward(gap, torch.from_numpy(event == "success"), float(sim.config["dt"])).numpy()


def refuse_absent_humans(config: dict[str, Any]) -> None:
    """The replay stores fixed (N, 13) joint states, so training needs every human there
    all episode; trained policies act in any world (their networks mask absent humans).

    Raises:
        ValueError: naming the field that takes humans away.
    """
    least, humans = config["humans_min"], config["humans"]
    if least is not None and least < humans:
        raise ValueError(f"value baselines train with every human present; humans_min is {least} < humans {humans}")
    if config["human_entry_share"] > 0:
        share = config["human_entry_share"]
        raise ValueError(f"value baselines train with every human present; human_entry_share is {share}, not 0")


class ValueTrainer:
    """One training run in ``out`` (config.toml, progress.csv, checkpoint.pt, best.pt)."""

    def __init__(self, config: ValueConfig, out: Path, resume: dict[str, Any] | None = None):
        config.validate()
        self.config = c = with_threads_resolved(config)
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(c.run.torch_threads)
        torch.use_deterministic_algorithms(True)
        torch.manual_seed(c.run.seed)
        self.rng = np.random.default_rng(c.run.seed)
        self.train_world = c.value.train_world(c.world, c.run.policy)
        self.sim = BatchSim(
            c.world.scene,
            c.run.num_envs,
            **self.train_world,
            **UNGUARDED.sim_settings(),
            stream="train",
            seed=c.run.seed * 1_000_000,
        )
        refuse_absent_humans(self.sim.config)
        self.dt, self.v_pref = float(self.sim.config["dt"]), float(self.sim.config["robot_v_pref"])
        self.discount = c.value.gamma ** (self.dt * self.v_pref)
        self.actions = holonomic_actions(self.v_pref)
        self.net = NETWORKS[c.run.policy]()
        self.target = NETWORKS[c.run.policy]()
        self.target.load_state_dict(self.net.state_dict())
        self.opt = torch.optim.SGD(self.net.parameters(), lr=c.value.rl_lr, momentum=c.value.momentum)
        self.memory = ValueMemory(c.value.replay_size, self.sim.num_humans)
        self.env_steps = self.episodes = 0
        self.last_validation = self.last_log = self.last_checkpoint = 0
        self.update_credit = 0.0
        self.imitated = False
        self.best_val = -1.0
        self.recent = RecentEpisodes(c.run.num_envs)  # the last training episodes
        self.means = IntervalMeans()  # the minibatches' losses and V since the last progress row
        self.next_episode_seed = self.sim.seed
        if resume is not None:
            self._restore(resume)
        self._start_episodes()

    # -- imitation ------------------------------------------------------------------------

    def imitate(self) -> float:
        """Fills the memory with ORCA's labelled demonstrations and regresses on them;
        returns the last epoch's mean loss."""
        c = self.config
        seeds = c.run.seed * 1_000_000 + DEMO_SEED_OFFSET
        demo = OrcaPolicy(Guard(True, c.value.demo_safety_space, False, 0.0))
        for states, rewards, _ in self._episodes(demo, c.value.demo_episodes, seeds):
            self.memory.add(states, discounted_returns(rewards, self.discount))
        opt = torch.optim.SGD(self.net.parameters(), lr=c.value.il_lr, momentum=c.value.momentum)
        loss = math.nan
        for _ in range(c.value.il_epochs):
            order = self.rng.permutation(len(self.memory))
            total = 0.0
            for k in range(0, len(order), c.value.batch_size):
                idx = order[k : k + c.value.batch_size]
                fit, _ = self._fit(
                    opt, torch.from_numpy(self.memory.states[idx]), torch.from_numpy(self.memory.targets[idx])
                )
                total += float(fit) * len(idx)
            loss = total / max(len(order), 1)
        self.target.load_state_dict(self.net.state_dict())
        self.imitated = True
        return loss

    def _episodes(self, policy: OrcaPolicy, episodes: int, seed: int):
        """(joint states, rewards, outcome) of ``episodes`` episodes driven by ``policy``
        that ended in success or collision."""
        sim = BatchSim(
            self.config.world.scene,
            min(100, max(episodes, 1)),
            **self.train_world,
            **policy.guard.sim_settings(),
            stream="train",
            seed=seed,
        )
        if episodes == 0:
            return
        obs = sim.reset()
        runs: list[list[tuple[np.ndarray, float]]] = [[] for _ in range(sim.num_envs)]
        done = 0
        last = seed + episodes
        while done < episodes:
            state = sim.state()
            joint = rotated_joint_state(Crowd.of_sim(sim, state)).numpy()
            obs, _, terminated, truncated, info = sim.step(policy.act(sim, obs), local=True)
            event = info["event"]
            after = sim.state()
            rewards = step_rewards(self.config, sim, after, event)
            for i in range(sim.num_envs):
                if event[i] == "reset":
                    continue
                runs[i].append((joint[i], float(rewards[i])))
                if terminated[i] or truncated[i]:
                    if state["seed"][i] < last:
                        done += 1
                        if event[i] in ("success", "collision"):
                            yield np.stack([s for s, _ in runs[i]]), np.array([r for _, r in runs[i]]), str(event[i])
                    runs[i] = []

    def _fit(
        self, opt: torch.optim.Optimizer, states: torch.Tensor, targets: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """One gradient step; returns its loss and the mean value it fitted, detached."""
        v = self.net(states)
        loss = nn.functional.mse_loss(v, targets)
        opt.zero_grad()
        loss.backward()
        opt.step()
        return loss.detach(), v.detach().mean()

    # -- reinforcement learning ------------------------------------------------------------

    def _start_episodes(self) -> None:
        """Every world starts a fresh episode (at the start and after each checkpoint)."""
        n = self.config.run.num_envs
        self.sim.reset(np.arange(self.next_episode_seed, self.next_episode_seed + n))
        self.next_episode_seed += n
        self.recent.restart()
        self.trajectories: list[list[tuple[np.ndarray, float]]] = [[] for _ in range(n)]

    def epsilon(self) -> float:
        v = self.config.value
        frac = min(1.0, self.episodes / v.epsilon_episodes)
        return v.epsilon_start + frac * (v.epsilon_end - v.epsilon_start)

    def collect_step(self) -> int:
        """One epsilon-greedy step of every world; returns how many episodes finished."""
        n = self.config.run.num_envs
        state = self.sim.state()
        crowd = Crowd.of_sim(self.sim, state)
        joint = rotated_joint_state(crowd).numpy()
        chosen = best_actions(self.net, crowd, self.actions, self.dt, self.config.value.gamma, self.config.reward)
        explore = self.rng.random(n) < self.epsilon()
        random_actions = self.rng.integers(0, ACTIONS, n)
        chosen = torch.where(torch.from_numpy(explore), torch.from_numpy(random_actions), chosen)
        _, _, terminated, truncated, info = self.sim.step(self.actions[chosen].numpy().astype(np.float32))
        event = info["event"]
        after = self.sim.state()
        rewards = step_rewards(self.config, self.sim, after, event)
        final = rotated_joint_state(Crowd.of_sim(self.sim, after)).numpy() if truncated.any() else None
        finished = 0
        for i in range(n):
            if event[i] == "reset":
                continue
            self.trajectories[i].append((joint[i], float(rewards[i])))
            if terminated[i] or truncated[i]:
                self._finish_episode(i, str(event[i]), final[i] if truncated[i] and final is not None else None)
                finished += 1
        self.recent.step(rewards, event, terminated | truncated, info)
        self.env_steps += int(np.sum(event != "reset"))
        return finished

    def _finish_episode(self, i: int, outcome: str, final: np.ndarray | None) -> None:
        """Stores env ``i``'s finished episode, labelled; ``final`` is the joint state a
        timed-out episode reached (a terminal one's last label needs none)."""
        run, self.trajectories[i] = self.trajectories[i], []
        self.episodes += 1
        terminal = outcome in ("success", "collision")
        if terminal or (self.config.value.store_timeouts and final is not None):
            states = np.stack([s for s, _ in run])
            rewards = np.array([r for _, r in run], np.float32)
            last = states[-1:] if final is None else final[None]
            next_values = values(self.target, torch.from_numpy(np.concatenate([states[1:], last]))).numpy()
            self.memory.add(states, bootstrapped_targets(rewards, next_values, self.discount, terminal))
            self.update_credit += self.config.value.updates_per_episode
        if self.episodes % self.config.value.target_every == 0:
            self.target.load_state_dict(self.net.state_dict())

    def learn(self) -> None:
        v = self.config.value
        while self.update_credit >= 1.0 and len(self.memory) > 0:
            loss, value = self._fit(self.opt, *self.memory.sample(v.batch_size, self.rng))
            self.means.add(loss=loss, v=value)
            self.update_credit -= 1.0

    # -- validating, logging, saving ---------------------------------------------------------

    def policy(self) -> ValuePolicy:
        c = self.config
        return ValuePolicy(self.net, c.run.policy, gamma=c.value.gamma, reward=c.reward)

    def validate(self) -> Outcomes:
        c = self.config
        result = validate(self.policy(), c.world, c.run.val_episodes)
        rate = result.success
        self.net.train()
        if rate > self.best_val:
            self.best_val = rate
            checkpoint.save(
                {**policy_payload(c, self.net), "val_success": rate, "env_steps": self.env_steps},
                self.out / "best.pt",
            )
        return result

    COUNTERS = (
        "env_steps",
        "episodes",
        "last_validation",
        "last_log",
        "last_checkpoint",
        "update_credit",
        "imitated",
        "best_val",
        "next_episode_seed",
    )

    def state(self) -> dict[str, Any]:
        return {
            **policy_payload(self.config, self.net),
            "target_net": self.target.state_dict(),
            "optimizer": self.opt.state_dict(),
            "memory": self.memory.state_dict(),
            "counters": {k: getattr(self, k) for k in self.COUNTERS},
            "recent": self.recent.state_dict(),
            "losses": self.means.state_dict(),
            "numpy_rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
        }

    def _restore(self, payload: dict[str, Any]) -> None:
        with checkpoint.restoring():
            self.net.load_state_dict(payload["value_net"])
            self.target.load_state_dict(payload["target_net"])
            self.opt.load_state_dict(payload["optimizer"])
            self.memory.load_state_dict(checkpoint.from_storable(payload["memory"]))
            for k, v in payload["counters"].items():
                if k in self.COUNTERS:  # older checkpoints also kept the last loss
                    setattr(self, k, v)
            self.recent.load_state_dict(payload["recent"])
            self.means.load_state_dict(payload.get("losses", {}))
            self.rng.bit_generator.state = payload["numpy_rng"]
            torch.set_rng_state(payload["torch_rng"])

    def save_checkpoint(self) -> None:
        """Saves, then restarts the worlds (running episodes are dropped, unstored)."""
        self.next_episode_seed = self.sim.next_seed
        self.last_checkpoint = self.env_steps
        checkpoint.save(self.state(), self.out / "checkpoint.pt")
        self._start_episodes()

    def run(self, until: int | None = None) -> None:
        """Imitates (once), then trains to ``config.run.steps`` env steps (or stops early
        at ``until``, as an interrupted run would)."""
        c = self.config.run
        stop = c.steps if until is None else min(until, c.steps)
        write_run_config(self.out, self.config.to_toml(), self.env_steps)
        log = ProgressLog(self.out, self.env_steps, LOG_FIELDS, c.steps, VALUE_TAGS, self.config.as_dict())
        try:
            with StopSignals() as signals:
                if not self.imitated:
                    il_loss = self.imitate()
                    print(f"imitation: {len(self.memory)} labelled states, final loss {il_loss:.5f}", file=sys.stderr)
                    self.save_checkpoint()
                while self.env_steps < stop and signals.received is None:
                    self.collect_step()
                    self.learn()
                    val = None
                    if self.env_steps - self.last_validation >= c.val_every or self.env_steps >= c.steps:
                        val, self.last_validation = self.validate(), self.env_steps
                    if self.env_steps - self.last_log >= LOG_EVERY or val is not None:
                        means = {k: round(v, 6) for k, v in self.means.take().items()}
                        log.write(
                            self.env_steps, self.episodes, self.recent, val, epsilon=round(self.epsilon(), 4), **means
                        )
                        self.last_log = self.env_steps
                    if self.env_steps - self.last_checkpoint >= c.checkpoint_every or self.env_steps >= c.steps:
                        self.save_checkpoint()
                signals.checkpoint_if_stopped(self, stop)
        finally:
            log.close()


def train(config: ValueConfig, out: Path) -> ValueTrainer:
    """Trains from scratch into ``out``."""
    config.validate()
    claim_run_folder(out, "new")
    trainer = ValueTrainer(config, out)
    trainer.run()
    return trainer


def resume(out: Path, steps: int | None = None) -> ValueTrainer:
    """Continues the run in ``out`` from its checkpoint."""
    config, payload = resume_point(out, steps, ValueConfig.of_saved)
    trainer = ValueTrainer(config, out, resume=payload)
    trainer.run()
    return trainer
