"""Replay memories for the two levels.

Observations are stored with the laser in float16 (3 mm steps at 6 m), which halves the
memory of the dominant 9 x 360 part; everything else is float32. Lasers are stored beam
by beam, ``(rows, BEAMS, LASER_CHANNELS)``: a gathered batch is then already in the
layout the encoder multiplies (``nets.LaserEncoder``), which spares a transposing copy of
the batch in each of an update's four encoder passes. Batches and checkpoints show them
as ``(rows, LASER_CHANNELS, BEAMS)``, as observations are.

Batches come out as torch tensors gathered by ``gather``: the rows a numpy generator
draws (the same draws as ever), picked and widened by torch, which converts float16 to
float32 several times faster than numpy's ``astype``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from hrlnav.hrl.nets import BEAMS, LASER_CHANNELS, VECTOR


class TransitionBuffer:
    """A ring of ``(obs, action, reward, next_obs, terminal, pace)`` transitions; ``pace``
    is the option's speed cap as a share of ``v_pref`` (1 unless the sub-goal sets it)."""

    def __init__(self, capacity: int):
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.laser = laser_rows(capacity)
        self.vector = np.zeros((capacity, VECTOR), np.float32)
        self.action = np.zeros((capacity, 2), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.next_laser = laser_rows(capacity)
        self.next_vector = np.zeros((capacity, VECTOR), np.float32)
        self.terminal = np.zeros(capacity, np.float32)
        self.pace = np.ones(capacity, np.float32)
        self.size = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.size

    def add(self, laser, vector, action, reward, next_laser, next_vector, terminal, pace) -> None:
        """Adds a stack of n transitions (arrays with a leading n axis)."""
        n = len(action)
        idx = (self.cursor + np.arange(n)) % self.capacity
        put_lasers(self.laser, idx, laser)
        put_lasers(self.next_laser, idx, next_laser)
        self.vector[idx], self.action[idx] = vector, action
        self.reward[idx], self.terminal[idx], self.pace[idx] = reward, terminal, pace
        self.next_vector[idx] = next_vector
        self.cursor = int((self.cursor + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    ARRAYS = ("laser", "vector", "action", "reward", "next_laser", "next_vector", "terminal", "pace")

    def take(self, idx: np.ndarray) -> dict[str, torch.Tensor]:
        """Rows ``idx`` as float32 tensors."""
        return widened({k: gather(getattr(self, k), idx) for k in self.ARRAYS})

    def state_dict(self) -> dict:
        return filled_state(self, self.ARRAYS)

    def load_state_dict(self, state: dict) -> None:
        # Fresh arrays at the saved capacity: runs from before the pace kept none, and
        # get the fresh buffer's ones.
        self.__init__(int(state["capacity"]))  # type: ignore[misc]
        load_filled_state(self, state)


LASERS = ("laser", "next_laser")


def laser_rows(capacity: int) -> np.ndarray:
    """Room for ``capacity`` float16 lasers, beam by beam (the module's doc says why)."""
    return np.zeros((capacity, BEAMS, LASER_CHANNELS), np.float16)


def stored_lasers(lasers: np.ndarray) -> np.ndarray:
    """``(n, LASER_CHANNELS, BEAMS)`` float32 lasers as the rows ``laser_rows`` holds:
    float16, beam by beam. torch rounds as numpy does, bit for bit, and several times
    faster; the trainer makes them once per step for all its worlds, so a finished
    option's rows are copied, not converted."""
    out = torch.empty((len(lasers), BEAMS, LASER_CHANNELS), dtype=torch.float16)
    out.copy_(torch.as_tensor(np.asarray(lasers)).transpose(1, 2))
    return out.numpy()


def put_lasers(rows: np.ndarray, idx: np.ndarray, lasers: np.ndarray | float) -> None:
    """Stores lasers at ``idx`` of ``laser_rows``: rows as ``stored_lasers`` makes them
    (float16, beam by beam), lasers as observations show them (``(n, LASER_CHANNELS,
    BEAMS)``, rounded the same way), or one value broadcast."""
    if np.ndim(lasers) == 0:
        rows[idx] = lasers
        return
    lasers = np.asarray(lasers)
    stored = lasers.dtype == np.float16 and lasers.shape[1:] == rows.shape[1:]
    rows[idx] = lasers if stored else stored_lasers(lasers)


def gather(array: np.ndarray, idx: np.ndarray) -> torch.Tensor:
    """Rows ``idx`` of ``array`` as a tensor of its dtype (float16 lasers stay float16,
    so that joining two memories' rows moves half the bytes before ``widened``)."""
    return torch.from_numpy(array).index_select(0, torch.from_numpy(np.asarray(idx, np.int64)))


def widened(batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """``batch`` with its float16 lasers as float32 (exact: every float16 is a float32),
    shown as ``(B, LASER_CHANNELS, BEAMS)`` over their beam-by-beam storage."""
    return {k: v.float().transpose(1, 2) if k in LASERS else v for k, v in batch.items()}


def filled_state(buffer: Any, arrays: tuple[str, ...]) -> dict:
    """A ring buffer's state with only its filled rows: a checkpoint early in a run, or of
    a level that never learns, holds what was collected, not the whole capacity. Lasers
    are saved as observations show them, so checkpoints keep their format."""
    state = {k: getattr(buffer, k)[: buffer.size] for k in arrays}
    state.update({k: np.ascontiguousarray(state[k].transpose(0, 2, 1)) for k in LASERS if k in state})
    state.update(size=buffer.size, cursor=buffer.cursor, capacity=buffer.capacity)
    return state


def load_filled_state(buffer: Any, state: dict) -> None:
    """Copies the rows of ``filled_state`` (or of a full-length state, as older
    checkpoints hold) into ``buffer``'s arrays, which the caller has made afresh at the
    saved capacity."""
    size = int(state["size"])
    buffer.size, buffer.cursor = size, int(state["cursor"])
    for k, v in state.items():
        if k not in ("size", "cursor", "capacity"):
            getattr(buffer, k)[:size] = v[:size].transpose(0, 2, 1) if k in LASERS else v[:size]


class OptionReplay:
    """The low level's memory, split by how each option trajectory ended: "fail" holds
    options that ended in a collision, "success" every other; batches draw a fixed share
    from each (the paper's 0.6 : 0.4) so rare collisions are not drowned out."""

    def __init__(self, capacity: int, success_share: float):
        if not 0.0 < success_share < 1.0:
            raise ValueError(f"success_share must be in (0, 1), got {success_share}")
        self.success = TransitionBuffer(max(1, capacity // 2))
        self.fail = TransitionBuffer(max(1, capacity // 2))
        self.success_share = success_share

    def __len__(self) -> int:
        return len(self.success) + len(self.fail)

    def add_option(self, transitions: dict[str, np.ndarray], collided: bool) -> None:
        (self.fail if collided else self.success).add(**transitions)

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        """n transitions as float32 tensors: ``success_share`` of them from successes, then
        the failures' (all from one side while the other is empty)."""
        if len(self.fail) == 0 or len(self.success) == 0:
            only = self.success if len(self.fail) == 0 else self.fail
            return only.take(rng.integers(0, len(only), n))
        k = int(round(n * self.success_share))
        a = rng.integers(0, len(self.success), k)
        b = rng.integers(0, len(self.fail), n - k)
        return widened(
            {
                key: torch.cat([gather(getattr(self.success, key), a), gather(getattr(self.fail, key), b)])
                for key in TransitionBuffer.ARRAYS
            }
        )

    def state_dict(self) -> dict:
        return {
            "success": self.success.state_dict(),
            "fail": self.fail.state_dict(),
            "success_share": self.success_share,
        }

    def load_state_dict(self, state: dict) -> None:
        self.success.load_state_dict(state["success"])
        self.fail.load_state_dict(state["fail"])
        self.success_share = state["success_share"]


class SubgoalReplay:
    """The high level's memory of options ``(obs, sub-goal offset, option reward)``, with
    the next option's start and whether the episode ended there, for a bootstrapped
    high level (``TrainConfig.high_gamma``). The spec's one-step high level keeps none
    of the three (``bootstrapped`` False), which halves the memory's size."""

    def __init__(self, capacity: int, bootstrapped: bool = False):
        self.capacity = capacity
        self.laser = laser_rows(capacity)
        self.vector = np.zeros((capacity, VECTOR), np.float32)
        self.offset = np.zeros((capacity, 2), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.bootstrapped = bootstrapped
        if bootstrapped:
            self.next_laser = laser_rows(capacity)
            self.next_vector = np.zeros((capacity, VECTOR), np.float32)
            self.end = np.zeros(capacity, np.float32)
        self.size = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.size

    def add(self, laser, vector, offset, reward, next_laser=0.0, next_vector=0.0, end=1.0) -> None:
        """Options whose episode ended (``end`` 1) need no next start."""
        n = len(offset)
        idx = (self.cursor + np.arange(n)) % self.capacity
        put_lasers(self.laser, idx, laser)
        self.vector[idx], self.offset[idx], self.reward[idx] = vector, offset, reward
        if self.bootstrapped:
            put_lasers(self.next_laser, idx, next_laser)
            self.next_vector[idx], self.end[idx] = next_vector, end
        self.cursor = int((self.cursor + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        """n options as float32 tensors."""
        idx = rng.integers(0, self.size, n)
        names: tuple[str, ...] = ("laser", "vector", "offset", "reward")
        if self.bootstrapped:
            names += ("next_laser", "next_vector", "end")
        return widened({k: gather(getattr(self, k), idx) for k in names})

    def state_dict(self) -> dict:
        names: tuple[str, ...] = ("laser", "vector", "offset", "reward")
        if self.bootstrapped:
            names += ("next_laser", "next_vector", "end")
        return filled_state(self, names)

    def load_state_dict(self, state: dict) -> None:
        self.__init__(int(state["capacity"]), self.bootstrapped)  # type: ignore[misc]  # fresh arrays, saved capacity
        load_filled_state(self, state)
