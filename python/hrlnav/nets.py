"""The one network architecture both levels use (SPEC 4, after Long et al.): 1-D
convolutions over the 9 laser channels, then fully connected layers joined with the
vector part. Each level has its own actor and critic with separate weights.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

LASER_CHANNELS, BEAMS, VECTOR = 9, 360, 5


class Normalizer(nn.Module):
    """Scales raw observations to order one: laser by its range, positions by the
    option disc (5 m), goal distance by 10 m. Fixed, not learned, so a checkpoint means
    the same thing whatever data it saw."""

    def __init__(self, laser_range: float, position_scale: float = 5.0, distance_scale: float = 10.0):
        super().__init__()
        self.register_buffer("laser_scale", torch.tensor(1.0 / laser_range))
        self.register_buffer("vector_scale", torch.tensor([1 / position_scale] * 2 + [1.0, 1.0, 1 / distance_scale]))

    def forward(self, laser: torch.Tensor, vector: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return laser * self.laser_scale, vector * self.vector_scale


FEATURES = 128


class LaserEncoder(nn.Module):
    """(B, 9, 360) ranges -> (B, 128) features: two 1-D convolutions of 32 filters, as
    Long et al., but with kernels equal to their strides (4 beams, then 2 cells: 8-degree
    cells in the end). Non-overlapping kernels run 5x faster than Long et al.'s overlapping
    ones on CPU (measured: 1.7 vs 8.7 ms per batch of 128), which is what bounds training
    here, and an actor stays about 0.2 M parameters, small enough to ship."""

    def __init__(self, features: int = FEATURES):
        super().__init__()
        self.conv = nn.Sequential(
            nn.Conv1d(LASER_CHANNELS, 32, kernel_size=4, stride=4),
            nn.ReLU(),
            nn.Conv1d(32, 32, kernel_size=2, stride=2),
            nn.ReLU(),
            nn.Flatten(),
            nn.Linear(32 * (BEAMS // 8), features),
            nn.ReLU(),
        )

    def forward(self, laser: torch.Tensor) -> torch.Tensor:
        return self.conv(laser)


def into_disc(action: torch.Tensor, radius: float | torch.Tensor) -> torch.Tensor:
    """Scales each row onto the disc of ``radius`` if it lies outside: the simulator
    does the same to velocities and sub-goal offsets, so projecting here keeps every
    action a critic sees one that the simulator would execute as given (a critic asked
    about points outside the disc extrapolates, and DDPG's actor exploits that)."""
    norm = action.norm(dim=-1, keepdim=True)
    return action * torch.clamp(radius / norm.clamp_min(1e-12), max=1.0)


class Actor(nn.Module):
    """Observation -> action in the observation's frame, inside the disc of ``scale``
    (a velocity of at most ``v_pref``, or a sub-goal offset of at most 5 m)."""

    def __init__(self, laser_range: float, scale: float, hidden: int = 128):
        super().__init__()
        self.norm = Normalizer(laser_range)
        self.encoder = LaserEncoder()
        self.head = nn.Sequential(nn.Linear(FEATURES + VECTOR, hidden), nn.ReLU(), nn.Linear(hidden, 2), nn.Tanh())
        self.register_buffer("scale", torch.tensor(float(scale)))

    def forward(self, laser: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
        laser, vector = self.norm(laser, vector)
        return into_disc(self.head(torch.cat([self.encoder(laser), vector], dim=1)) * self.scale, self.scale)


class Critic(nn.Module):
    """(observation, action) -> value."""

    def __init__(self, laser_range: float, action_scale: float, hidden: int = 128):
        super().__init__()
        self.norm = Normalizer(laser_range)
        self.encoder = LaserEncoder()
        self.head = nn.Sequential(nn.Linear(FEATURES + VECTOR + 2, hidden), nn.ReLU(), nn.Linear(hidden, 1))
        self.register_buffer("action_scale", torch.tensor(1.0 / float(action_scale)))

    def forward(self, laser: torch.Tensor, vector: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        laser, vector = self.norm(laser, vector)
        x = torch.cat([self.encoder(laser), vector, action * self.action_scale], dim=1)
        return self.head(x).squeeze(1)


def vector_of(obs: dict) -> torch.Tensor:
    """The 5-number vector part of a ``BatchSim`` observation dict, as one tensor."""
    return torch.as_tensor(np.concatenate([obs["target"], obs["velocity"], obs["goal_distance"]], axis=1))
