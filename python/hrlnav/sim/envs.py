"""Gymnasium environments over ``BatchSim``: ``NavEnv`` (one world) and
``NavVectorEnv`` (B worlds), registered as ``hrlnav/Squeeze-v0``, ``hrlnav/Circle-v0``,
``hrlnav/Square-v0`` and ``hrlnav/Concentric-v0``.

These are the mono-layer task: the observation's frame and the reward aim at the final
goal. Hierarchical agents drive ``BatchSim`` directly (sub-goals, option rewards).
"""

from __future__ import annotations

import os
import sys
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space

from hrlnav import _sim
from hrlnav.sim.batch import BatchSim
from hrlnav.sim.draw import FrameDrawer, Stage, window_around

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


def _check_human_display() -> None:
    """Fails now, not at the first frame, where ``render_mode="human"`` cannot show one."""
    if sys.platform not in ("darwin", "win32") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError(
            "render_mode='human' needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; "
            "render_mode='rgb_array' returns the frames as arrays instead"
        )
    import matplotlib
    import matplotlib.pyplot  # noqa: F401  (picks the backend: an interactive one where a display is)
    from matplotlib.backends import BackendFilter, backend_registry

    backend = matplotlib.get_backend()
    if backend.lower() not in backend_registry.list_builtin(BackendFilter.INTERACTIVE):
        raise RuntimeError(
            f"render_mode='human' needs an interactive matplotlib backend, and the backend is {backend!r}; "
            "install a GUI toolkit (tkinter, PyQt) or set MPLBACKEND, e.g. MPLBACKEND=TkAgg"
        )


class _Film:
    """An episode's frames as the env renders them: the paths so far, drawn on the
    episode's stage (its goals, and a window around every start and goal)."""

    def __init__(
        self, state: dict[str, np.ndarray], config: dict[str, Any], title: str, obstacles: tuple[np.ndarray, ...] = ()
    ) -> None:
        robot_radius, human_radius = float(config["robot_radius"]), state["human_radius"][0].copy()
        ends = [state["robot_pos"][0], state["robot_goal"][0], state["human_pos"][0], state["human_goal"][0]]
        self._drawer = FrameDrawer(
            Stage(
                robot_goal=state["robot_goal"][0].copy(),
                human_goal=state["human_goal"][0].copy(),
                robot_radius=robot_radius,
                human_radius=human_radius,
                window=window_around(
                    np.concatenate([np.reshape(p, (-1, 2)) for p in ends]),
                    float(np.max(human_radius, initial=0.0)) + 1.0,
                ),
                title=title,
                obstacles=obstacles,
            )
        )
        self._robot: list[np.ndarray] = []
        self._humans: list[np.ndarray] = []
        self._time = 0.0
        self.add(state)

    def add(self, state: dict[str, np.ndarray]) -> None:
        """Appends the world's positions now."""
        self._robot.append(state["robot_pos"][0].copy())
        self._humans.append(state["human_pos"][0].copy())
        self._time = float(state["time"][0])

    def frame(self, outcome: str | None) -> np.ndarray:
        """The latest moment as a (512, 640, 3) uint8 array."""
        end = f"  -  {outcome}" if outcome else ""
        return self._drawer.draw(np.array(self._robot), np.array(self._humans), caption=f"t = {self._time:.2f} s{end}")


class _Window:
    """``render_mode="human"``: frames shown in a matplotlib window, one per time step."""

    def __init__(self, fps: float) -> None:
        self._fps = fps
        self._figure: Any = None
        self._image: Any = None

    def show(self, frame: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._figure is None or not plt.fignum_exists(self._figure.number):
            height, width = frame.shape[:2]
            self._figure = plt.figure("hrlnav", figsize=(width / 100, height / 100), dpi=100)
            ax = self._figure.add_axes((0.0, 0.0, 1.0, 1.0))
            ax.set_axis_off()
            self._image = ax.imshow(frame)
        else:
            self._image.set_data(frame)
        plt.pause(1.0 / self._fps)

    def close(self) -> None:
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None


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

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns the moment as a (512, 640, 3) uint8
    frame: the discs, the paths since the episode began, the goals, axes in metres, a
    legend and the time (``hrlnav.sim.draw``). ``"human"``: the same frame in a matplotlib
    window, shown at every ``reset`` and ``step``; it needs a display and an interactive
    backend, and says so at construction when there is none. ``metadata["render_fps"]``
    is one frame per time step, 1 / dt (4 at 0.25 s), which ``RecordVideo`` plays at.

    ## Arguments
    ``scene``, ``render_mode`` (None, ``"rgb_array"`` or ``"human"``) and every keyword
    argument of ``hrlnav.BatchSim`` (``size``, ``humans``, ``robot_visible``, ``protect``,
    ``stream``, overrides), except ``num_envs`` and ``seed`` (use ``reset(seed=...)``).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4.0}

    def __init__(self, scene: str = "circle", render_mode: str | None = None, **kwargs: Any) -> None:
        modes = self.metadata["render_modes"]
        if render_mode is not None and render_mode not in modes:
            raise ValueError(f"render_mode must be None or one of {', '.join(map(repr, modes))}; got {render_mode!r}")
        if render_mode == "human":
            _check_human_display()
        self._sim = BatchSim(scene, 1, **kwargs)
        config = self._sim.config
        self.observation_space = single_observation_space(config)
        self.action_space = single_action_space(config)
        # One frame per step: a video plays at the simulation's own pace.
        self.metadata = {**NavEnv.metadata, "render_fps": 1.0 / float(config["dt"])}
        self.render_mode = render_mode
        self._film: _Film | None = None
        self._window = _Window(self.metadata["render_fps"]) if render_mode == "human" else None
        self._outcome: str | None = None
        self._done = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Starts an episode: scenario ``seed`` of the env's stream, or with no seed one
        drawn from the env's generator (itself seeded by the first ``reset(seed=...)``)."""
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(0, 2**62))
        obs = self._sim.reset([episode_seed])
        self._done = False
        if self.render_mode is not None:
            title = f"{self._sim.scene}, {self._sim.stream} seed {episode_seed}"
            self._film = _Film(self._sim.state(), self._sim.config, title, tuple(self._sim.obstacles))
            self._outcome = None
            self._show()
        return copy_observation(obs, 0), {"seed": episode_seed}

    def step(self, action):
        if self._done:
            raise ValueError("step() called on a finished episode: call reset() first")
        obs, reward, terminated, truncated, info = self._sim.step(
            np.asarray(action, dtype=np.float32)[None], local=True
        )
        self._done = bool(terminated[0] or truncated[0])
        out_info: dict[str, Any] = {"event": str(info["event"][0])}
        if self._film is not None:
            self._film.add(self._sim.state())
            self._outcome = out_info["event"] if self._done else None
            self._show()
        if "episode" in info:
            out_info["episode"] = {
                k: v[0].item() if hasattr(v[0], "item") else v[0] for k, v in info["episode"].items()
            }
        return copy_observation(obs, 0), float(reward[0]), bool(terminated[0]), bool(truncated[0]), out_info

    def render(self) -> np.ndarray | None:
        """The current moment: a (512, 640, 3) uint8 frame in ``"rgb_array"`` mode; shown in
        the window (and None returned) in ``"human"`` mode; None without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to NavEnv or make")
            return None
        if self._film is None:
            raise ValueError("render() called before reset(): call reset() first")
        frame = self._film.frame(self._outcome)
        if self._window is not None:
            self._window.show(frame)
            return None
        return frame

    def _show(self) -> None:
        if self._window is not None:
            self.render()

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
        super().close()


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
