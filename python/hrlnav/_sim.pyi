"""Type stubs for the native module; tests check them against the module itself."""


import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]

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

