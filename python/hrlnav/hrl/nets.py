"""The one network architecture both levels use (SPEC 4, after Long et al.): 1-D
convolutions over the 9 laser channels, then fully connected layers joined with the
vector part. Each level has its own actor and critic with separate weights.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from hrlnav._sim import BEAMS, LASER_CHANNELS
from hrlnav._sim import VECTOR_LEN as VECTOR
from hrlnav.hrl.config import ENCODERS


class Normalizer(nn.Module):
    """Scales raw observations to order one: laser by its range, positions by the
    option disc (5 m), goal distance by 10 m. Fixed, not learned, so a checkpoint means
    the same thing whatever data it saw."""

    laser_scale: torch.Tensor
    vector_scale: torch.Tensor

    def __init__(self, laser_range: float, position_scale: float = 5.0, distance_scale: float = 10.0):
        super().__init__()
        self.register_buffer("laser_scale", torch.tensor(1.0 / laser_range))
        self.register_buffer("vector_scale", torch.tensor([1 / position_scale] * 2 + [1.0, 1.0, 1 / distance_scale]))

    def forward(self, laser: torch.Tensor, vector: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return laser * self.laser_scale, vector * self.vector_scale


WIDTH = 128  # every shipped hierarchy's; TrainConfig's ``run.width`` chooses another

#: Every shipped hierarchy's encoder kernels, (beams per patch, patches per cell): 8-degree
#: cells. TrainConfig's ``run.encoder`` chooses others.
KERNELS = ENCODERS["8-degree"]


def check_kernels(kernels: tuple[int, int]) -> None:
    """Refuses kernels whose cells do not tile the laser's beams (or are not positive)."""
    beams, cells = kernels
    if beams < 1 or cells < 1 or BEAMS % (beams * cells):
        raise ValueError(
            f"encoder kernels {beams} x {cells} must be positive and tile the {BEAMS} beams "
            f"({beams * cells} does not divide {BEAMS})"
        )


class PatchConv1d(nn.Module):
    """A 1-D convolution whose kernel equals its stride, over a channels-last
    ``(B, positions, channels)`` input: each run of ``width`` positions is one patch, so
    the convolution is a single matrix product (``nn.Conv1d`` does the same sum but its
    CPU backward pass is twice as slow at these sizes, and backward passes bound
    training here)."""

    def __init__(self, channels: int, filters: int, width: int):
        super().__init__()
        self.width = width
        self.linear = nn.Linear(channels * width, filters)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, positions, channels = x.shape
        return self.linear(x.reshape(b, positions // self.width, self.width * channels))


class LaserEncoder(nn.Module):
    """(B, 9, 360) ranges -> (B, features): two 1-D convolutions of 32 filters, as
    Long et al., but with kernels equal to their strides (by default 4 beams, then 2
    patches: 8-degree cells in the end). Non-overlapping kernels run several times faster
    than Long et al.'s overlapping ones on CPU, which is what bounds training here, and an
    actor stays about 0.2 M parameters, small enough to ship. Wider cells (``kernels``
    (8, 3): 24 degrees) make the last layer a third as wide and an update about 1.5x
    cheaper (docs/reproduce.md)."""

    def __init__(self, features: int = WIDTH, kernels: tuple[int, int] = KERNELS):
        super().__init__()
        check_kernels(kernels)
        beams, cells = kernels
        self.beams = PatchConv1d(LASER_CHANNELS, 32, beams)
        self.cells = PatchConv1d(32, 32, cells)
        self.out = nn.Linear(32 * (BEAMS // (beams * cells)), features)

    def forward(self, laser: torch.Tensor) -> torch.Tensor:
        # (B, beams, channels): a beam's 9 frames side by side; no copy when the batch is
        # stored beam by beam, as the replay's are
        x = laser.transpose(1, 2)
        x = torch.relu(self.cells(torch.relu(self.beams(x))))
        return torch.relu(self.out(x.flatten(1)))


def into_disc(action: torch.Tensor, radius: float | torch.Tensor) -> torch.Tensor:
    """Scales each row onto the disc of ``radius`` if it lies outside: the simulator
    does the same to velocities and sub-goal offsets, so projecting here keeps every
    action a critic sees one that the simulator would execute as given (a critic asked
    about points outside the disc extrapolates, and DDPG's actor exploits that)."""
    norm = action.norm(dim=-1, keepdim=True)
    return action * torch.clamp(radius / norm.clamp_min(1e-12), max=1.0)


class Actor(nn.Module):
    """Observation -> action in the observation's frame, inside the disc of ``scale``
    (a velocity of at most ``v_pref``, or a sub-goal offset of at most 5 m).

    The network learns a correction to "straight at the target": the output is
    ``reach * ((0, 1) + 2 tanh(head))`` projected into the disc, where +y points to the
    target and the head starts near zero. An untrained hierarchy therefore starts as the
    ORCA baseline instead of a random walk, and learning spends its steps on avoiding,
    not on finding the goal; the factor 2 keeps every point of the disc reachable.
    ``reach`` is ``scale`` for a velocity (full speed), and for a sub-goal
    (``reach_target``) the target's distance capped at ``scale``: corrections then shrink
    as the goal nears, so a sideways bias spirals into the goal instead of orbiting it."""

    scale: torch.Tensor
    forward_prior: torch.Tensor

    def __init__(
        self,
        laser_range: float,
        scale: float,
        reach_target: bool = False,
        width: int = WIDTH,
        kernels: tuple[int, int] = KERNELS,
    ):
        super().__init__()
        self.norm = Normalizer(laser_range)
        self.encoder = LaserEncoder(width, kernels)
        self.head = nn.Sequential(nn.Linear(width + VECTOR, width), nn.ReLU(), nn.Linear(width, 2), nn.Tanh())
        last = self.head[2]
        assert isinstance(last, nn.Linear)
        with torch.no_grad():
            last.weight.mul_(0.01)
            last.bias.zero_()
        self.reach_target = reach_target
        self.width = width
        self.kernels = (int(kernels[0]), int(kernels[1]))
        self.register_buffer("scale", torch.tensor(float(scale)))
        self.register_buffer("forward_prior", torch.tensor([0.0, 1.0]))

    def forward(self, laser: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
        reach = vector[:, :2].norm(dim=1, keepdim=True).clamp(max=self.scale) if self.reach_target else self.scale
        laser, vector = self.norm(laser, vector)
        correction = 2.0 * self.head(torch.cat([self.encoder(laser), vector], dim=1))
        return into_disc((self.forward_prior + correction) * reach, self.scale)


def subgoal_actor(laser_range: float, radius: float, width: int = WIDTH, kernels: tuple[int, int] = KERNELS) -> Actor:
    """The high level's actor: sub-goal offsets within ``radius``, reaching for the goal
    itself when it is nearer. Training and loading both build it here, so a loaded high
    actor cannot differ from the trained one in this setting (it is not in the weights)."""
    return Actor(laser_range, radius, reach_target=True, width=width, kernels=kernels)


class Critic(nn.Module):
    """(observation, action) -> value. ``features`` and ``value`` split the pass so
    that the actor's loss can reuse the laser features of the critic's own loss
    (detached) instead of running the encoder a second time."""

    action_scale: torch.Tensor

    def __init__(self, laser_range: float, action_scale: float, width: int = WIDTH, kernels: tuple[int, int] = KERNELS):
        super().__init__()
        self.norm = Normalizer(laser_range)
        self.encoder = LaserEncoder(width, kernels)
        self.head = nn.Sequential(nn.Linear(width + VECTOR + 2, width), nn.ReLU(), nn.Linear(width, 1))
        self.register_buffer("action_scale", torch.tensor(1.0 / float(action_scale)))

    def features(self, laser: torch.Tensor) -> torch.Tensor:
        return self.encoder(laser * self.norm.laser_scale)

    def value(self, features: torch.Tensor, vector: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        x = torch.cat([features, vector * self.norm.vector_scale, action * self.action_scale], dim=1)
        return self.head(x).squeeze(1)

    def forward(self, laser: torch.Tensor, vector: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.value(self.features(laser), vector, action)


#: The observation's parts that make an actor's 5-number vector input, in its order.
VECTOR_PARTS = ("target", "velocity", "goal_distance")


def vector_of(obs: dict) -> torch.Tensor:
    """The 5-number vector part of a ``BatchSim`` observation dict, as one tensor."""
    return torch.as_tensor(np.concatenate([obs[part] for part in VECTOR_PARTS], axis=1))
