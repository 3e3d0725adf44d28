"""CrowdNav's robot-centric joint state and its 81 holonomic actions (SPEC 7).

The frame has its origin at the robot and +x toward the robot's goal, so a value network
sees the same crowd the same way whatever the world's orientation. Each human's row
joins the robot's six features with the human's seven: the value networks work on
(robot, human) pairs.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import torch

from hrlnav.sim.batch import BatchSim

#: The robot's part of a row: goal distance, v_pref, heading, radius, velocity (x, y).
#: The heading is 0: CrowdNav zeroes it for a holonomic robot, whose heading does not
#: limit its next velocity (SPEC 1), and a value of it would only be learnt from the
#: demonstrations' headings, all toward the goal.
ROBOT_FEATURES = 6
#: A human's part: position (x, y), velocity (x, y), radius, centre distance to the robot,
#: radius sum.
HUMAN_FEATURES = 7
JOINT_FEATURES = ROBOT_FEATURES + HUMAN_FEATURES
#: Index of the centre distance in a joint row (LSTM-RL sorts humans by it).
DISTANCE = ROBOT_FEATURES + 5
SPEEDS, HEADINGS = 5, 16
ACTIONS = 1 + SPEEDS * HEADINGS


def holonomic_actions(v_pref: float) -> torch.Tensor:
    """CrowdNav's 81 world-frame velocities (float64 (81, 2)): stop first, then for each
    of 16 headings evenly spaced from +x counter-clockwise, 5 speeds
    ``(exp((i + 1) / 5) - 1) / (e - 1) * v_pref`` from slowest to ``v_pref``."""
    speeds = [(math.exp((i + 1) / SPEEDS) - 1) / (math.e - 1) * v_pref for i in range(SPEEDS)]
    rows = [(0.0, 0.0)]
    for k in range(HEADINGS):
        angle = 2 * math.pi * k / HEADINGS
        rows += [(s * math.cos(angle), s * math.sin(angle)) for s in speeds]
    return torch.tensor(rows, dtype=torch.float64)


@dataclasses.dataclass(frozen=True)
class Crowd:
    """The world as the value networks see it, float64 tensors: the robot's position,
    velocity and goal (..., 2), the humans' positions and velocities (..., N, 2) and radii
    (..., N: each human's own, as ``human_radius_max`` draws them), the robot's radius and
    v_pref, and which humans are in the world (``present``, bool (..., N); None when all
    are). An absent human's numbers are zeros: everything that reads them masks them."""

    robot_pos: torch.Tensor
    robot_vel: torch.Tensor
    goal: torch.Tensor
    human_pos: torch.Tensor
    human_vel: torch.Tensor
    v_pref: float
    robot_radius: float
    human_radius: torch.Tensor
    present: torch.Tensor | None = None

    @classmethod
    def of_sim(cls, sim: BatchSim, state: dict[str, np.ndarray] | None = None) -> Crowd:
        """The crowd of every env of ``sim`` (its ``state()`` unless given)."""
        s = sim.state() if state is None else state
        config = sim.config
        t = {
            k: torch.from_numpy(np.ascontiguousarray(np.nan_to_num(s[k])))
            for k in ("robot_pos", "robot_vel", "robot_goal", "human_pos", "human_vel", "human_radius")
        }
        present = torch.from_numpy(np.ascontiguousarray(s["human_present"]))
        return cls(
            robot_pos=t["robot_pos"],
            robot_vel=t["robot_vel"],
            goal=t["robot_goal"],
            human_pos=t["human_pos"],
            human_vel=t["human_vel"],
            v_pref=float(config["robot_v_pref"]),
            robot_radius=float(config["robot_radius"]),
            human_radius=t["human_radius"],
            present=None if bool(present.all()) else present,
        )

    def replace(self, **changes: Any) -> Crowd:
        return dataclasses.replace(self, **changes)


def rotated_joint_state(crowd: Crowd) -> torch.Tensor:
    """The rotated joint state, float32 (..., N, 13): per human, the robot's features
    (``ROBOT_FEATURES``) then the human's (``HUMAN_FEATURES``), in the frame with origin at
    the robot and +x toward its goal."""
    to_goal = crowd.goal - crowd.robot_pos
    goal_distance = torch.linalg.vector_norm(to_goal, dim=-1)
    rot = torch.atan2(to_goal[..., 1], to_goal[..., 0])
    cos, sin = torch.cos(rot), torch.sin(rot)

    def rotate(v: torch.Tensor, c: torch.Tensor, s: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return v[..., 0] * c + v[..., 1] * s, v[..., 1] * c - v[..., 0] * s

    vx, vy = rotate(crowd.robot_vel, cos, sin)
    heading = torch.zeros_like(goal_distance)
    robot = torch.stack(
        [
            goal_distance,
            torch.full_like(goal_distance, crowd.v_pref),
            heading,
            torch.full_like(goal_distance, crowd.robot_radius),
            vx,
            vy,
        ],
        dim=-1,
    )
    rel = crowd.human_pos - crowd.robot_pos[..., None, :]
    c, s = cos[..., None], sin[..., None]
    px, py = rotate(rel, c, s)
    hvx, hvy = rotate(crowd.human_vel, c, s)
    distance = torch.linalg.vector_norm(rel, dim=-1)
    radius = crowd.human_radius.expand_as(distance)
    human = torch.stack([px, py, hvx, hvy, radius, distance, radius + crowd.robot_radius], dim=-1)
    robot = robot[..., None, :].expand(*human.shape[:-1], ROBOT_FEATURES)
    return torch.cat([robot, human], dim=-1).float()
