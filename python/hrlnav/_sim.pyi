"""Type stubs for the native module; tests check them against the module itself."""

from typing import Any, Final

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]

# Observation layout, from crowdsim: laser (B, LASER_CHANNELS, BEAMS), channels
# HISTORY_FRAMES oldest first then PREDICTED_FRAMES; vector part (B, VECTOR_LEN).
LASER_CHANNELS: Final[int]  # 9
BEAMS: Final[int]  # 360
HISTORY_FRAMES: Final[int]  # 6
PREDICTED_FRAMES: Final[int]  # 3
VECTOR_LEN: Final[int]  # 5
ROBOT_STATE_LEN: Final[int]  # 9, columns of Batch.robot_states()
HUMAN_STATE_LEN: Final[int]  # 6, last axis of Batch.human_states()
OPTION_VALUES: Final[int]  # 4, columns of Batch.option_values
# Names of the Batch.event codes, indexed by code.
EVENT_NAMES: Final[tuple[str, str, str, str, str]]  # ("none", "success", "collision", "timeout", "reset")
# Columns of Batch.metrics(), in order.
METRIC_NAMES: Final[tuple[str, str, str, str, str, str, str]]
# Columns of Batch.option_values, in order.
OPTION_VALUE_NAMES: Final[tuple[str, str, str, str]]  # ("unit_goal", "extra_path", "close_dist", "reward")
# Input bounds: num_envs, humans, and |coordinate| (m) of per-step points.
MAX_ENVS: Final[int]  # 100_000
MAX_HUMANS: Final[int]  # 10_000
MAX_INPUT_COORDINATE: Final[float]  # 1e12
SCENES: Final[tuple[str, ...]]  # SPEC's four scenes, then crossing, doorway, pillars

class Simulator:
    """Agents and static obstacles stepped with ORCA (RVO2 semantics, float64)."""

    def __init__(
        self,
        time_step: float,
        *,
        neighbor_dist: float = 10.0,
        max_neighbors: int = 10,
        time_horizon: float = 5.0,
        time_horizon_obst: float = 5.0,
        radius: float = 0.3,
        max_speed: float = 1.0,
        responsibility: float = 0.5,
        safety_margin: float = 0.0,
        margin_scales_with_speed: bool = False,
        imminent_horizon: float = 0.0,
    ) -> None: ...
    def add_agent(
        self,
        position: ArrayLike,
        velocity: ArrayLike | None = None,
        *,
        neighbor_dist: float | None = None,
        max_neighbors: int | None = None,
        time_horizon: float | None = None,
        time_horizon_obst: float | None = None,
        radius: float | None = None,
        max_speed: float | None = None,
        responsibility: float | None = None,
        safety_margin: float | None = None,
        margin_scales_with_speed: bool | None = None,
        imminent_horizon: float | None = None,
    ) -> int: ...
    def add_obstacle(self, vertices: ArrayLike) -> int: ...
    def process_obstacles(self) -> None: ...
    def set_pref_velocities(self, pref_velocities: ArrayLike) -> None: ...
    def set_positions(self, positions: ArrayLike) -> None: ...
    def set_velocities(self, velocities: ArrayLike) -> None: ...
    def step(self) -> None: ...
    def positions(self) -> FloatArray: ...
    def velocities(self) -> FloatArray: ...
    @property
    def num_agents(self) -> int: ...
    @property
    def global_time(self) -> float: ...
    @property
    def time_step(self) -> float: ...
    def __len__(self) -> int: ...

def compute_velocities(
    positions: ArrayLike,
    velocities: ArrayLike,
    pref_velocities: ArrayLike,
    radii: ArrayLike,
    max_speeds: ArrayLike,
    *,
    time_step: float,
    neighbor_dist: float = 10.0,
    max_neighbors: int = 10,
    time_horizon: float = 5.0,
    responsibility: float = 0.5,
) -> FloatArray: ...

class Batch:
    """B crowdsim worlds of one scene config behind reused numpy buffers."""

    def __init__(
        self,
        scene: str,
        num_envs: int,
        *,
        stream: str = "train",
        seed: int = 0,
        overrides: dict[str, Any] | None = None,
    ) -> None: ...
    def reset(self, seeds: list[int]) -> None: ...
    def step(self, actions: ArrayLike, *, local: bool = False) -> None: ...
    def set_subgoals(self, points: ArrayLike, mask: ArrayLike | None = None) -> None: ...
    def set_subgoal_offsets(self, offsets: ArrayLike, mask: ArrayLike | None = None) -> None: ...
    def observe(self, targets: ArrayLike | None = None) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
    def robot_states(self) -> FloatArray: ...
    def human_states(self) -> FloatArray: ...
    def human_radii(self) -> FloatArray: ...
    def human_futures(self, steps: int) -> FloatArray: ...
    def obstacles(self) -> list[FloatArray]: ...
    def times(self) -> FloatArray: ...
    def metrics(self) -> FloatArray: ...
    def seeds(self) -> npt.NDArray[np.uint64]: ...
    def config(self) -> dict[str, Any]: ...
    @property
    def next_seed(self) -> int: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def num_humans(self) -> int: ...
    @property
    def subgoal_radius(self) -> float: ...
    @property
    def laser(self) -> npt.NDArray[np.float32]: ...
    @property
    def vector(self) -> npt.NDArray[np.float32]: ...
    @property
    def reward(self) -> npt.NDArray[np.float32]: ...
    @property
    def terminated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def truncated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def event(self) -> npt.NDArray[np.uint8]: ...
    @property
    def option_done(self) -> npt.NDArray[np.bool_]: ...
    @property
    def option_values(self) -> npt.NDArray[np.float32]: ...
    @property
    def option_length(self) -> npt.NDArray[np.uint32]: ...

def config_fields() -> list[str]: ...
def time_rust_steps(
    scene: str,
    actions: npt.NDArray[np.float32],
    steps: int,
    *,
    seed: int = 0,
    overrides: dict[str, float | int | bool | None] | None = None,
) -> float: ...
