"""The scenes' left-right symmetry, as a change of observation frame.

Every scene draws its humans from a distribution that a reflection across the robot's
start-goal line leaves unchanged, and ORCA has no preferred side. So the value of a
sub-goal to the left of the goal in one world is the value of the mirrored sub-goal in
the mirrored world, as far as the low level below treats both sides alike (a learned
low actor need not, exactly). Training a critic on both halves of that pair doubles its
data for nothing and takes away one error it is otherwise free to make: rating the two
sides of a crowd differently.

In a level's local frame (SPEC 3: ``+y`` toward the target, beam 0 along ``+y``, beams
counter-clockwise) the reflection is ``x -> -x``: beam ``k`` becomes beam ``-k``, and
every x component changes sign.
"""

from __future__ import annotations

import torch

from hrlnav.nets import BEAMS

_MIRRORED_BEAMS = (-torch.arange(BEAMS)) % BEAMS
# The vector part (``hrlnav.nets.vector_of``): target x, y, velocity x, y, goal distance.
_VECTOR_SIGNS = torch.tensor([-1.0, 1.0, -1.0, 1.0, 1.0])
_OFFSET_SIGNS = torch.tensor([-1.0, 1.0])


def mirror_laser(laser: torch.Tensor) -> torch.Tensor:
    """(..., 360) scans of the reflected world."""
    return laser[..., _MIRRORED_BEAMS]


def mirror_vector(vector: torch.Tensor) -> torch.Tensor:
    """(..., 5) vector parts of the reflected world."""
    return vector * _VECTOR_SIGNS


def mirror_offset(offset: torch.Tensor) -> torch.Tensor:
    """(..., 2) local-frame points (sub-goal offsets, velocities) of the reflected world."""
    return offset * _OFFSET_SIGNS


_MIRRORS = {"laser": mirror_laser, "next_laser": mirror_laser, "vector": mirror_vector,
            "next_vector": mirror_vector, "offset": mirror_offset}


def with_mirror_images(batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A high-level replay batch followed by its mirror images: twice the rows, the
    second half reflected. Rewards and episode ends are the same in both worlds."""
    return {key: torch.cat([value, _MIRRORS.get(key, lambda v: v)(value)]) for key, value in batch.items()}
