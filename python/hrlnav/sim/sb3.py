"""``NavSB3VecEnv``: the mono-layer task (``NavEnv``'s) as a Stable-Baselines3 ``VecEnv``
over one ``BatchSim``, so SB3 algorithms step all worlds in one Rust call.

Stable-Baselines3 is optional (``pip install 'hrlnav[sb3]'``); only this module and
``hrlnav.hrl.sb3`` import it, and nothing imports them unasked.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn
except ImportError as error:  # pragma: no cover - exercised in a subprocess by the tests
    raise ImportError("hrlnav.sim.sb3 needs Stable-Baselines3: pip install 'hrlnav[sb3]'") from error

from hrlnav.sim.batch import METRIC_NAMES, BatchSim
from hrlnav.sim.envs import copy_observation, single_action_space, single_observation_space


class NavSB3VecEnv(VecEnv):
    """B ``NavEnv`` worlds (see ``NavEnv`` for the task) behind SB3's ``VecEnv`` API,
    stepped together by one ``BatchSim`` (one Rust call per ``step`` for all B).

    ORCA protection is on by default (``protect=True``, as in ``NavEnv``): the robot
    moves at ORCA's answer to the action.

    ## Spaces
    SB3 spaces are one world's: ``observation_space`` is ``NavEnv``'s ``Dict`` (``laser``
    (9, 360), ``target`` (2,), ``velocity`` (2,), ``goal_distance`` (1,)), and
    ``action_space`` its ``Box(-v_pref, v_pref, (2,))``, velocities in the observation's
    frame. ``step`` takes (B, 2) actions and returns (B, ...) arrays, fresh each step.

    ## Autoreset (SB3's convention)
    ``done[i]`` is true on the step that ends env i's episode (success, collision or
    timeout: ``terminated or truncated``), and that step's ``obs[i]`` is the next
    episode's first observation; the ended episode's last one is
    ``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]`` says whether
    the end was a timeout (SB3 then bootstraps; the key is only in ended envs' infos,
    where SB3 reads it), and ``infos[i]["metrics"]`` holds the
    episode's metrics (named as ``BatchSim.metrics``; not ``"episode"``, which SB3 keeps
    for ``VecMonitor``'s return and length).

    BatchSim starts the next episode on the step after the end (NEXT_STEP), so that
    first observation comes from a one-world ``BatchSim`` reset at the seed the batch
    will take (an episode is bit-identical in any batch), and on the next step the batch
    itself starts it: env i's action there is ignored, its reward is 0 and its
    observation is that same first observation. SB3 thus sees every episode begin with
    one step in which nothing moves; rewards, flags and every other observation are
    ``NavVectorEnv``'s, bit for bit.

    ## Seeding
    The first ``reset()`` starts env i at scenario ``seed + i``; a later ``reset()`` and
    every autoreset take the next unused seeds. ``seed(s)`` (which SB3's algorithms call
    with their own ``seed``) makes the next ``reset()`` start env i at ``s + i``.
    ``reset_infos[i]["seed"]`` is env i's scenario seed.

    Args:
        scene: ``"squeeze"``, ``"circle"``, ``"square"`` or ``"concentric"``.
        num_envs: B, at least 1.
        seed: env i's first scenario seed is ``seed + i``.
        **world: every other keyword of ``BatchSim`` (``size``, ``humans``,
            ``robot_visible``, ``protect``, ``stream``, any ``CONFIG_FIELDS`` override).
    """

    render_mode = None

    def __init__(self, scene: str = "circle", num_envs: int = 1, seed: int = 0, **world: Any) -> None:
        self._sim = BatchSim(scene, num_envs, seed=seed, **world)
        # Renders the first observation of the episodes the batch starts on the next step.
        self._starts = BatchSim(scene, 1, seed=seed, **world)
        config = self._sim.config
        super().__init__(self._sim.num_envs, single_observation_space(config), single_action_space(config))
        self._actions: np.ndarray | None = None
        self._reset_once = False
        self._closed = False

    @property
    def sim(self) -> BatchSim:
        """The ``BatchSim`` behind the envs, to read (``state``, ``metrics``, ``config``);
        stepping or resetting it directly breaks this env's autoreset."""
        return self._sim

    def reset(self) -> VecEnvObs:
        """Starts every env's episode over (see Seeding) and returns the first
        observations."""
        self._check_open()
        if any(self._options):
            raise ValueError(f"NavSB3VecEnv.reset takes no options, got {self._options}")
        if self._seeds[0] is not None:
            seeds = np.asarray(self._seeds, dtype=np.int64)
        else:
            first = self._sim.next_seed if self._reset_once else self._sim.seed
            seeds = np.arange(first, first + self.num_envs, dtype=np.int64)
        obs = self._sim.reset(seeds)
        self._reset_once = True
        self._actions = None
        self.reset_infos = [{"seed": int(s)} for s in seeds]
        self._reset_seeds()
        self._reset_options()
        return copy_observation(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._check_open()
        actions = np.asarray(actions, dtype=np.float32)
        if actions.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {actions.shape}")
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise ValueError("step_wait() called without step_async(): call step(actions)")
        actions, self._actions = self._actions, None
        obs, reward, terminated, truncated, info = self._sim.step(actions, local=True)
        out = copy_observation(obs)
        dones = terminated | truncated
        timeouts = truncated & ~terminated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(dones)
        if len(ended):
            metrics = info["episode"]
            # On the next step the batch starts the ended envs at its next unused seeds,
            # in env order (BatchSim's schedule).
            for seed, i in enumerate(ended, start=self._sim.next_seed):
                infos[i] = {
                    "terminal_observation": {key: value[i].copy() for key, value in out.items()},
                    "TimeLimit.truncated": bool(timeouts[i]),
                    "metrics": {name: metrics[name][i].item() for name in METRIC_NAMES},
                }
                start = self._starts.reset([seed])
                for key, value in out.items():
                    value[i] = start[key][0]
        return out, reward.copy(), dones, infos

    def close(self) -> None:
        self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError("NavSB3VecEnv is closed: build a new one")

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        chosen = list(self._get_indices(indices))
        for i in chosen:
            if not isinstance(i, (int, np.integer)) or not 0 <= i < self.num_envs:
                raise IndexError(f"env index {i!r} out of range for {self.num_envs} envs")
        return chosen

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Every world shares this env's settings, so each index gets this env's
        attribute (``render_mode``, ``metadata``, ``observation_space``, ...)."""
        chosen = self._indices(indices)
        value = getattr(self, attr_name)
        return [value for _ in chosen]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._indices(indices)
        raise AttributeError(
            f"NavSB3VecEnv cannot set {attr_name!r} per env: its worlds are built once from the "
            "constructor's arguments; build a new NavSB3VecEnv to change them"
        )

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        self._indices(indices)
        raise AttributeError(
            f"NavSB3VecEnv has no per-env objects to call {method_name!r} on: its worlds step together "
            "in one BatchSim (read it through .sim)"
        )

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No world is a Gymnasium env, so none is wrapped."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]

    def __repr__(self) -> str:
        return f"NavSB3VecEnv({self._sim!r})"
