"""The robot's ORCA protection, the one type that configs, policy files and harnesses share."""

from __future__ import annotations

import dataclasses
from typing import Any


@dataclasses.dataclass(frozen=True)
class Guard:
    """The robot's ORCA protection, named as the world names its settings. It is part of
    the robot: a policy file keeps it and every evaluation of the policy applies it."""

    protect: bool = True
    """ORCA protection of the low level's velocity (off: the paper's ablation)."""
    orca_safety_margin: float = 0.4
    """Clearance (m) the protection keeps beyond contact (the spec's protection: 0)."""
    orca_margin_scales_with_speed: bool = True
    """The margin against each human grows with its speed, none for a standing human."""
    orca_imminent_horizon: float = 0.5
    """Seconds ahead within which the protection rules out contact outright (spec: 0)."""

    @classmethod
    def bare(cls) -> Guard:
        """The spec's protection: plain ORCA, no margin, every constraint alike."""
        return cls(True, 0.0, False, 0.0)

    def sim_settings(self) -> dict[str, Any]:
        """The ``BatchSim`` settings that put this guard between policy and world."""
        return dataclasses.asdict(self)

    def describe(self) -> str:
        if not self.protect:
            return "no ORCA protection"
        parts = []
        if self.orca_safety_margin > 0:
            scaling = ", scaled by each human's speed" if self.orca_margin_scales_with_speed else ""
            parts.append(f"a {self.orca_safety_margin:g} m margin{scaling}")
        if self.orca_imminent_horizon > 0:
            parts.append(f"contact within {self.orca_imminent_horizon:g} s ruled out")
        return "ORCA protection with " + ", ".join(parts) if parts else "plain ORCA protection (the spec's)"
