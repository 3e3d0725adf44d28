"""Experiment: hrl-mix's low actor and guard driven to sub-goals planned, at every
option's start, through a *learned* guess of the crowd's next seconds: an MLP trained on
the train stream's own crowds (``BatchSim.human_futures``) to predict where each human
will be 4, 8, ..., 24 steps on from its present position and velocity and its nearest
neighbours' (what the value baselines read), in a frame turned about the scene's centre.
The oracle's lattice search (``plan_path``) then runs through the guess, as
``archive/cv-planner-subgoals`` ran it through a constant-velocity one.

    python scripts/predicted_subgoals.py [--horizon 24] [--growth 0] [--truth] [--episodes 50]

``--truth`` plans through the crowd's real future instead (``BatchSim.human_futures``),
replanned the same way: what the planner makes of a perfect guess.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from torch import nn

from hrlnav.baselines.oracle import plan_path
from hrlnav.evaluation.evaluate import evaluate
from hrlnav.evaluation.tables import RESILIENCE_CROWDS, outcome_cells
from hrlnav.policies.base import option_pace
from hrlnav.policies.learned import LearnedPolicy, shipped_policy
from hrlnav.sim.batch import BatchSim

LEADS: tuple[int, ...] = (4, 8, 12, 16, 20, 24)
NEIGHBOURS = 6
FAR = 20.0


def rotations(pos: np.ndarray) -> np.ndarray:
    """(..., 2, 2) rotations turning each position onto +x."""
    angle = np.arctan2(pos[..., 1], pos[..., 0])
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)


def features(pos: np.ndarray, vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per human of one crowd (N, 2 each): its input row and its frame's rotation."""
    rot = rotations(pos)  # (N, 2, 2)
    own_p = np.einsum("nij,nj->ni", rot, pos)
    own_v = np.einsum("nij,nj->ni", rot, vel)
    rel_p = pos[None, :, :] - pos[:, None, :]  # (N, N, 2): j relative to i
    rel_v = vel[None, :, :] - vel[:, None, :]
    dist = np.linalg.norm(rel_p, axis=2)
    np.fill_diagonal(dist, np.inf)
    dist = np.where(np.isnan(dist), np.inf, dist)
    order = np.argsort(dist, axis=1)[:, :NEIGHBOURS]
    rows = []
    for i in range(len(pos)):
        near = order[i]
        ok = np.isfinite(dist[i, near])
        p = np.where(ok[:, None], rel_p[i, near] @ rot[i].T, FAR)
        v = np.where(ok[:, None], rel_v[i, near] @ rot[i].T, 0.0)
        rows.append(np.concatenate([own_p[i], own_v[i], p.ravel(), v.ravel()]))
    return np.nan_to_num(np.array(rows), nan=0.0), rot


def collect(scene: str, world: dict, episodes: int, stream: str) -> tuple[np.ndarray, np.ndarray]:
    """Inputs and targets (displacements at ``LEADS``, in each human's frame)."""
    sim = BatchSim(scene, num_envs=episodes, stream=stream, **world)
    sim.reset()
    state = sim.state()
    steps = 100  # circle and square: 25 s at 0.25 s a step
    futures = sim.human_futures(steps)  # (B, T, N, 2)
    dt = float(sim.config["dt"])
    xs, ys = [], []
    for b in range(episodes):
        track = np.concatenate([state["human_pos"][b][None], futures[b]], axis=0)  # (T+1, N, 2)
        for t in range(1, steps + 1 - LEADS[-1], 2):
            pos = track[t]
            if np.isnan(pos).all():
                continue
            vel = (track[t] - track[t - 1]) / dt
            x, rot = features(pos, vel)
            moved = np.stack([track[t + k] - pos for k in LEADS], axis=1)  # (N, L, 2)
            y = np.einsum("nij,nlj->nli", rot, moved).reshape(len(pos), -1)
            keep = ~np.isnan(y).any(axis=1) & ~np.isnan(pos).any(axis=1)
            xs.append(x[keep])
            ys.append(y[keep])
    return np.concatenate(xs).astype(np.float32), np.concatenate(ys).astype(np.float32)


def fit(x: np.ndarray, y: np.ndarray, epochs: int, seed: int = 0) -> nn.Module:
    torch.manual_seed(seed)
    net = nn.Sequential(
        nn.Linear(x.shape[1], 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(), nn.Linear(256, y.shape[1])
    )
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    n = len(xt)
    for epoch in range(epochs):
        perm = torch.randperm(n)
        total = 0.0
        for i in range(0, n, 1024):
            idx = perm[i : i + 1024]
            loss = ((net(xt[idx]) - yt[idx]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        print(f"  epoch {epoch}: mse {total / n:.4f}", flush=True)
    return net


def errors(net: nn.Module, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Mean distance (m) between guess and truth at each lead."""
    with torch.no_grad():
        guess = net(torch.from_numpy(x)).numpy()
    return np.linalg.norm((guess - y).reshape(len(y), -1, 2), axis=2).mean(axis=0)


def cv_errors(x: np.ndarray, y: np.ndarray, dt: float) -> np.ndarray:
    v = x[:, 2:4]
    guess = np.stack([v * k * dt for k in LEADS], axis=1)
    return np.linalg.norm(guess - y.reshape(len(y), -1, 2), axis=2).mean(axis=0)


class LearnedGuessSubgoals(LearnedPolicy):
    def __init__(self, policy: LearnedPolicy, net: nn.Module, ahead: int, margin: float, growth: float):
        super().__init__(policy.low, policy.high, "learned-guess planner", policy.guard)
        self.net, self.ahead, self.margin, self.growth = net, ahead, margin, growth
        self.truth = False

    def futures(self, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """(24, N, 2) guessed positions, linear between the predicted leads."""
        here = ~np.isnan(pos[:, 0])
        out = np.full((LEADS[-1], len(pos), 2), np.nan)
        if not here.any():
            return out
        x, rot = features(pos[here], vel[here])
        with torch.no_grad():
            moved = self.net(torch.from_numpy(x.astype(np.float32))).numpy().astype(np.float64)
        moved = np.einsum("nji,nlj->nli", rot, moved.reshape(len(x), -1, 2))  # back to world
        leads = np.array((0, *LEADS), float)
        path = np.concatenate([np.zeros((len(x), 1, 2)), moved], axis=1)
        for t in range(1, LEADS[-1] + 1):
            k = np.searchsorted(leads, t)
            w = (t - leads[k - 1]) / (leads[k] - leads[k - 1])
            out[t - 1, here] = pos[here] + (1 - w) * path[:, k - 1] + w * path[:, k]
        return out

    def begin_options(self, sim: BatchSim, mask: np.ndarray) -> None:
        state = sim.state()
        step_length = float(sim.config["robot_v_pref"]) * float(sim.config["dt"])
        targets = state["robot_goal"].copy()
        grow = self.growth * np.arange(1, LEADS[-1] + 1) / LEADS[-1]
        for i in np.flatnonzero(mask):
            radii = state["human_radius"][i][None] + grow[:, None]
            if not self.truth:
                futures = self.futures(state["human_pos"][i], state["human_vel"][i])
            else:
                left = 100 - int(state["steps"][i])
                futures = sim.human_futures(min(LEADS[-1], left))[i]
                radii = radii[: len(futures)]
            points, _ = plan_path(
                state["robot_pos"][i],
                state["robot_goal"][i],
                futures,
                radii,
                robot_radius=float(sim.config["robot_radius"]),
                step_length=step_length,
                margin=self.margin,
                walls=sim.obstacles,
            )
            targets[i] = points[min(self.ahead, len(points) - 1)]
        sim.set_subgoals(targets, mask)
        offsets = targets - state["robot_pos"]
        distance = np.linalg.norm(state["robot_goal"] - state["robot_pos"], axis=1)
        self.keep_pace(sim, mask, option_pace(offsets, distance, sim.subgoal_radius))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ahead", type=int, default=4)
    parser.add_argument("--margin", type=float, default=0.2)
    parser.add_argument("--growth", type=float, default=0.0, help="m added to radii by the last lead, linearly")
    parser.add_argument("--truth", action="store_true", help="plan through the crowd's real future")
    parser.add_argument("--train-episodes", type=int, default=600)
    parser.add_argument("--epochs", type=int, default=15)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--stream", default="val")
    parser.add_argument("--column", default="circle, 20 humans")
    parser.add_argument("--horizon", type=int, default=24, help="steps guessed, in leads of 4")
    parser.add_argument("--save")
    parser.add_argument("--load")
    args = parser.parse_args(argv)
    torch.set_num_threads(2)
    global LEADS
    LEADS = tuple(range(4, args.horizon + 1, 4))
    ((_, scene, world),) = [c for c in RESILIENCE_CROWDS if c[0] == args.column]
    start = time.perf_counter()
    if args.load:
        net = torch.load(args.load, weights_only=False)
    else:
        x, y = collect(scene, world, args.train_episodes, "train")
        print(f"{len(x)} samples [{time.perf_counter() - start:.0f} s]", flush=True)
        net = fit(x, y, args.epochs)
        if args.save:
            torch.save(net, args.save)
    if not args.truth:
        xv, yv = collect(scene, world, 100, "val")
        print("lead steps:", LEADS)
        print("mean error, learned (m):", np.round(errors(net, xv, yv), 3))
        print("mean error, constant velocity (m):", np.round(cv_errors(xv, yv, 0.25), 3), flush=True)
    shipped = shipped_policy("hrl-mix", scene)
    assert isinstance(shipped, LearnedPolicy)
    policy = LearnedGuessSubgoals(shipped, net, args.ahead, args.margin, args.growth)
    policy.truth = args.truth
    start = time.perf_counter()
    s = evaluate(policy, scene, episodes=args.episodes, stream=args.stream, option_steps=args.ahead, **world).summary()
    print(
        f"{args.column} ({args.stream}, {args.episodes}): {' | '.join(outcome_cells(s))}",
        f"[{time.perf_counter() - start:.0f} s]",
    )


if __name__ == "__main__":
    main()
