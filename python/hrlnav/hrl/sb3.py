"""``LaserFeaturesExtractor``: the project's laser encoder (``nets.LaserEncoder``) as a
Stable-Baselines3 features extractor for ``NavEnv``-style ``Dict`` observations.

SB3's default for a ``Dict`` (``CombinedExtractor``) flattens every key into one
3,245-wide input for its MLPs; this reads the 9 x 360 laser with the patch convolutions
the project's actors use and passes the 5-number vector part beside it, so the MLPs see
133 features. It lives with the networks (methods), not with the simulator, because it
is torch and imports ``nets``.
"""

from __future__ import annotations

import torch
from gymnasium import spaces

try:
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
except ImportError as error:  # pragma: no cover - exercised in a subprocess by the tests
    raise ImportError("hrlnav.hrl.sb3 needs Stable-Baselines3: pip install 'hrlnav[sb3]'") from error

from hrlnav._sim import BEAMS, LASER_CHANNELS
from hrlnav._sim import VECTOR_LEN as VECTOR
from hrlnav.hrl.nets import WIDTH, LaserEncoder, Normalizer

#: The vector part's keys, in ``BatchSim``'s order (``nets.vector_of``'s).
VECTOR_KEYS = ("target", "velocity", "goal_distance")
SHAPES = {"laser": (LASER_CHANNELS, BEAMS), "target": (2,), "velocity": (2,), "goal_distance": (1,)}


def _check_space(observation_space: spaces.Space) -> spaces.Dict:
    if not isinstance(observation_space, spaces.Dict):
        raise TypeError(f"LaserFeaturesExtractor needs a Dict observation space, got {observation_space}")
    for key, shape in SHAPES.items():
        if key not in observation_space.spaces:
            raise ValueError(
                f"LaserFeaturesExtractor needs key {key!r}; the space has {list(observation_space.spaces)}"
            )
        got = observation_space.spaces[key].shape
        if got != shape:
            raise ValueError(f"LaserFeaturesExtractor needs {key!r} of shape {shape}, got {got}")
    return observation_space


class LaserFeaturesExtractor(BaseFeaturesExtractor):
    """``Dict`` observation -> ``features + 5`` features: the laser, scaled by its range,
    through ``LaserEncoder``, concatenated with the scaled vector part (``Normalizer``:
    fixed scales, not learned). Use it with ``MultiInputPolicy``::

        PPO("MultiInputPolicy", env, policy_kwargs={"features_extractor_class": LaserFeaturesExtractor})

    Args:
        observation_space: ``NavEnv``'s ``Dict`` space (its ``laser`` bound is the laser
            range the scans are scaled by).
        features: width of the laser encoding (128, the project's actors').
    """

    def __init__(self, observation_space: spaces.Space, features: int = WIDTH) -> None:
        space = _check_space(observation_space)
        laser = space.spaces["laser"]
        assert isinstance(laser, spaces.Box)
        super().__init__(space, features_dim=features + VECTOR)
        self.norm = Normalizer(float(laser.high.max()))
        self.encoder = LaserEncoder(features)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        vector = torch.cat([observations[key] for key in VECTOR_KEYS], dim=1)
        laser, vector = self.norm(observations["laser"], vector)
        return torch.cat([self.encoder(laser), vector], dim=1)
