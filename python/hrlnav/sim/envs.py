"""Gymnasium environments over ``BatchSim``: ``NavEnv`` (one world) and
``NavVectorEnv`` (B worlds), registered as ``hrlnav/Squeeze-v0``, ``hrlnav/Circle-v0``,
``hrlnav/Square-v0`` and ``hrlnav/Concentric-v0``.

These are the mono-layer task: the observation's frame and the reward aim at the final
goal. Hierarchical agents drive ``BatchSim`` directly (sub-goals, option rewards).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space

from hrlnav import _sim
from hrlnav.sim.batch import BatchSim

SCENES = {"Squeeze": "squeeze", "Circle": "circle", "Square": "square", "Concentric": "concentric"}


def single_observation_space(config: dict[str, Any]) -> spaces.Dict:
    """One world's observation space under ``config`` (a ``BatchSim.config``)."""
    laser_range = float(config["laser_range"])
    # Finite bounds: nothing in an episode gets further than this from the goal (the
    # widest scene is 2 * size across, and a timeout caps the walk at 3.125 * size).
    top = np.float32(6.0 * float(config["size"]))
    v = float(config["robot_v_pref"])
    return spaces.Dict(
        {
            "laser": spaces.Box(0.0, laser_range, shape=(_sim.LASER_CHANNELS, _sim.BEAMS), dtype=np.float32),
            "target": spaces.Box(-top, top, shape=(2,), dtype=np.float32),
            "velocity": spaces.Box(-v, v, shape=(2,), dtype=np.float32),
            "goal_distance": spaces.Box(0.0, top, shape=(1,), dtype=np.float32),
        }
    )


def single_action_space(config: dict[str, Any]) -> spaces.Box:
    """One world's action space under ``config``: local-frame velocities up to ``v_pref``."""
    v = float(config["robot_v_pref"])
    return spaces.Box(-v, v, shape=(2,), dtype=np.float32)


def copy_observation(obs: dict[str, np.ndarray], index: int | slice = slice(None)) -> dict[str, np.ndarray]:
    """Fresh float32 arrays of ``obs`` (or of one env's row): ``BatchSim`` reuses its buffers."""
    return {k: np.array(v[index], dtype=np.float32) for k, v in obs.items()}


class NavEnv(gym.Env):
    """Navigate a robot to its goal through a crowd of ORCA-driven humans.

    ## Description
    One robot and N humans, all discs of radius 0.3 m, in one of the spec's scenes
    (squeeze, circle, square, concentric). Humans walk to their goals with ORCA and, by
    default, do not see the robot. Time step 0.25 s.

    ORCA protection is on by default (``protect=True``): the robot moves at ORCA's
    answer to the action, not at the action itself, so an agent learns on top of a
    guard that already avoids most collisions. It is the spec's plain ORCA (no safety
    margin; see ``hrlnav.sim.Guard`` for the shipped policies' guard); ``protect=False``
    gives the unguarded task (the paper's ablation).

    ## Action Space
    ``Box(-v_pref, v_pref, (2,), float32)``: the robot's preferred velocity in the
    observation's frame (+y toward the goal, +x to its right), clipped to norm
    ``v_pref`` = 1 m/s.

    ## Observation Space
    ``Dict``: ``laser`` ``Box(0, 6, (9, 360))``, ranges of 360 beams (beam 0 toward the
    goal, counter-clockwise) over 6 past frames of human positions (oldest first) and 3
    constant-velocity predictions; ``target`` (2,), the goal in the robot's frame;
    ``velocity`` (2,), the robot's velocity in that frame; ``goal_distance`` (1,).

    ## Rewards
    The paper's low-level reward aimed at the goal: -3 on collision; ``-0.6 + d/2``
    when the surface distance d to the nearest human is under 0.2 m; otherwise 2.5 times
    the progress toward the goal.

    ## Starting State
    The scene's generator, seeded per episode (see ``reset``): squeeze and circle place
    agents on a circle with antipodal goals, square uniformly in a square, concentric on
    two rings.

    ## Episode End
    Terminated on success (within 0.3 m of the goal) or collision (centre distance
    under 0.6 m); truncated at the time limit (25 s per 8 m of scene size).
    ``info["event"]`` names which; ``info["episode"]`` carries the episode's metrics.

    ## Arguments
    ``scene`` and every keyword argument of ``hrlnav.BatchSim`` (``size``, ``humans``,
    ``robot_visible``, ``protect``, ``stream``, overrides), except ``num_envs`` and
    ``seed`` (use ``reset(seed=...)``).
    """

    metadata = {"render_modes": []}

    def __init__(self, scene: str = "circle", **kwargs: Any) -> None:
        self._sim = BatchSim(scene, 1, **kwargs)
        config = self._sim.config
        self.observation_space = single_observation_space(config)
        self.action_space = single_action_space(config)
        self._done = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Starts an episode: scenario ``seed`` of the env's stream, or with no seed one
        drawn from the env's generator (itself seeded by the first ``reset(seed=...)``)."""
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(0, 2**62))
        obs = self._sim.reset([episode_seed])
        self._done = False
        return copy_observation(obs, 0), {"seed": episode_seed}

    def step(self, action):
        if self._done:
            raise ValueError("step() called on a finished episode: call reset() first")
        obs, reward, terminated, truncated, info = self._sim.step(
            np.asarray(action, dtype=np.float32)[None], local=True
        )
        self._done = bool(terminated[0] or truncated[0])
        out_info: dict[str, Any] = {"event": str(info["event"][0])}
        if "episode" in info:
            out_info["episode"] = {
                k: v[0].item() if hasattr(v[0], "item") else v[0] for k, v in info["episode"].items()
            }
        return copy_observation(obs, 0), float(reward[0]), bool(terminated[0]), bool(truncated[0]), out_info


class NavVectorEnv(gym.vector.VectorEnv):
    """B ``NavEnv`` worlds stepped together in Rust (see ``NavEnv`` for the task).

    Autoreset is Gymnasium's NEXT_STEP: the step after an episode ends ignores that
    env's action and returns its next episode's first observation (``info["event"]``
    ``"reset"``, reward 0). Returned arrays are copies, safe to keep.

    ``reset(seed=s)`` starts env i at scenario seed ``s + i``; later episodes take the
    next unused seeds, so a seeded run is reproducible. ``reset()`` with no seed starts
    every env on the next unused seeds.
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, scene: str = "circle", num_envs: int = 1, **kwargs: Any) -> None:
        self.num_envs = num_envs
        self._sim = BatchSim(scene, num_envs, **kwargs)
        config = self._sim.config
        self.single_observation_space = single_observation_space(config)
        self.single_action_space = single_action_space(config)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._reset_once = False

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        if seed is None:
            first = self._sim.next_seed if self._reset_once else self._sim.seed
            seeds = np.arange(first, first + self.num_envs)
        elif isinstance(seed, (int, np.integer)):
            seeds = np.arange(seed, seed + self.num_envs)
        else:
            seeds = np.asarray(seed)
        obs = self._sim.reset(seeds)
        self._reset_once = True
        return copy_observation(obs), {"seed": np.asarray(seeds, dtype=np.int64)}

    def step(self, actions):
        obs, reward, terminated, truncated, info = self._sim.step(np.asarray(actions, dtype=np.float32), local=True)
        out_info = {"event": info["event"]}
        if "episode" in info:
            out_info["episode"] = {k: np.array(v) for k, v in info["episode"].items()}
            out_info["_episode"] = info["_episode"]
        return copy_observation(obs), reward.astype(np.float64), terminated.copy(), truncated.copy(), out_info


def register_envs() -> None:
    """Registers the four scenes' ids (idempotent)."""
    for name, scene in SCENES.items():
        env_id = f"hrlnav/{name}-v0"
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="hrlnav.sim.envs:NavEnv",
            vector_entry_point="hrlnav.sim.envs:NavVectorEnv",
            kwargs={"scene": scene},
        )


register_envs()
