"""The one-step lookahead that CADRL, LSTM-RL and SARL act by, batched: every env x all
81 actions at once (SPEC 7).

An action's score is ``r(s, a) + gamma^(dt v_pref) V(s')``, with ``s'`` the state after
moving the robot at the action's velocity for one step and every human at its current
velocity, and ``r`` CrowdNav's reward on that predicted state.
"""

from __future__ import annotations

import dataclasses

import torch
from torch import nn

from hrlnav.baselines.value.joint_state import ACTIONS, Crowd, rotated_joint_state

#: Envs per value-network pass. Rounding depends on a matrix product's shape, so the
#: networks always run on this many envs' 81 next states (the last pass zero-padded) on
#: one thread: an env's action is then the same bits whatever the batch size.
ENVS_PER_PASS = 8


@dataclasses.dataclass(frozen=True)
class CrowdNavReward:
    """CrowdNav's reward: ``success`` on reaching the goal, ``collision`` on contact, and
    inside ``discomfort_dist`` (m, surface distance) ``(d_min - discomfort_dist) *
    discomfort_scale * dt``; 0 otherwise. Collision comes first, then arrival."""

    success: float = 1.0
    """Reward on reaching the goal."""
    collision: float = -0.25
    """Reward on contact with a human."""
    discomfort_dist: float = 0.2
    """Surface distance (m) inside which closeness is penalised."""
    discomfort_scale: float = 0.5
    """Penalty per metre inside ``discomfort_dist`` per second."""

    def __call__(self, gap: torch.Tensor, reached: torch.Tensor, dt: float) -> torch.Tensor:
        """The reward for the smallest surface distance ``gap`` to a human and whether the
        goal is ``reached`` (same shapes)."""
        discomfort = torch.where(
            gap < self.discomfort_dist, (gap - self.discomfort_dist) * self.discomfort_scale * dt, 0.0
        )
        arrived = torch.where(reached, torch.full_like(gap, self.success), discomfort)
        return torch.where(gap < 0, torch.full_like(gap, self.collision), arrived)


def smallest_gap(
    robot_pos: torch.Tensor, human_pos: torch.Tensor, radius_sum: torch.Tensor, present: torch.Tensor | None = None
) -> torch.Tensor:
    """The smallest surface distance from the robot at ``robot_pos`` (..., 2) to the humans
    at ``human_pos`` (..., N, 2), ``radius_sum`` (..., N) the robot's radius plus each
    human's, among the ``present`` ones (..., N; None: all); infinite with nobody there."""
    gaps = torch.linalg.vector_norm(human_pos - robot_pos[..., None, :], dim=-1) - radius_sum
    if present is not None:
        gaps = gaps.masked_fill(~present, torch.inf)
    return gaps.amin(dim=-1) if gaps.shape[-1] else gaps.new_full(gaps.shape[:-1], torch.inf)


def lookahead(crowd: Crowd, actions: torch.Tensor, dt: float, reward: CrowdNavReward) -> tuple[torch.Tensor, Crowd]:
    """(rewards (B, A), next crowd with a (B, A) batch) for every env of ``crowd`` (batch
    (B,)) and every world-frame velocity of ``actions`` (A, 2)."""
    next_pos = crowd.robot_pos[:, None, :] + actions[None] * dt
    next_humans = (crowd.human_pos + crowd.human_vel * dt)[:, None].expand(-1, len(actions), -1, -1)
    radii = crowd.human_radius[:, None].expand(-1, len(actions), -1)
    present = None if crowd.present is None else crowd.present[:, None].expand(-1, len(actions), -1)
    gap = smallest_gap(next_pos, next_humans, crowd.robot_radius + radii, present)
    reached = torch.linalg.vector_norm(next_pos - crowd.goal[:, None, :], dim=-1) < crowd.robot_radius
    after = crowd.replace(
        robot_pos=next_pos,
        robot_vel=actions[None].expand(len(next_pos), -1, -1),
        goal=crowd.goal[:, None, :].expand_as(next_pos),
        human_pos=next_humans,
        human_vel=crowd.human_vel[:, None].expand_as(next_humans),
        human_radius=radii,
        present=present,
    )
    return reward(gap, reached, dt), after


@torch.no_grad()
def values(net: nn.Module, joint: torch.Tensor, present: torch.Tensor | None = None) -> torch.Tensor:
    """``net``'s values (float32 (M,)) of joint states (M, N, 13) among the ``present``
    humans (M, N; None: all; a row with nobody present gets a meaningless value), in
    passes of ``ENVS_PER_PASS * ACTIONS`` rows on one thread (see ``ENVS_PER_PASS``)."""
    rows, m = ENVS_PER_PASS * ACTIONS, len(joint)
    padded = -(-m // rows) * rows
    if padded != m:
        joint = torch.cat([joint, joint.new_zeros((padded - m, *joint.shape[1:]))])
    if present is not None:
        present = torch.cat([present, present.new_ones((padded - m, *present.shape[1:]))])
        present[:, 0] |= ~present.any(dim=1)  # keeps the networks' reductions defined
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        # Without a mask the network is called as before, so any value network with a
        # one-argument forward still plays full crowds.
        out = [
            net(joint[k : k + rows], *([] if present is None else [present[k : k + rows]]))
            for k in range(0, padded, rows)
        ]
    finally:
        torch.set_num_threads(threads)
    return torch.cat(out)[:m]


def action_scores(
    net: nn.Module, crowd: Crowd, actions: torch.Tensor, dt: float, gamma: float, reward: CrowdNavReward
) -> torch.Tensor:
    """Each env's score of each action (float64 (B, A)): ``r(s, a) + gamma^(dt v_pref) V(s')``."""
    rewards, after = lookahead(crowd, actions, dt, reward)
    joint = rotated_joint_state(after)
    b, a = rewards.shape
    present = None if after.present is None else after.present.reshape(b * a, -1)
    v = values(net, joint.reshape(b * a, *joint.shape[2:]), present).reshape(b, a)
    return rewards + gamma ** (dt * crowd.v_pref) * v.double()


def best_actions(
    net: nn.Module, crowd: Crowd, actions: torch.Tensor, dt: float, gamma: float, reward: CrowdNavReward
) -> torch.Tensor:
    """The index of each env's best action (int64 (B,)); ties go to the first. With
    nobody in the world there is nothing to weigh: the action that ends nearest the goal."""
    assert actions.shape[0] == ACTIONS
    best = action_scores(net, crowd, actions, dt, gamma, reward).argmax(dim=1)
    if crowd.present is None:
        return best
    alone = ~crowd.present.any(dim=1)
    to_goal = torch.linalg.vector_norm(
        crowd.robot_pos[:, None, :] + actions[None] * dt - crowd.goal[:, None, :], dim=-1
    )
    return torch.where(alone, to_goal.argmin(dim=1), best)
