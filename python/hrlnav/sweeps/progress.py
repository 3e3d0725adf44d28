"""What a sweep prints while it runs: one line per trial state change and an overall bar
(trials done, running, failed, waiting, elapsed, ETA). On a terminal the bar stays on
the last line and redraws; in a log it follows each change as a line of its own."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from typing import TextIO

STATES = ("waiting", "running", "done", "failed")


def clock_text(seconds: float) -> str:
    """``h:mm:ss``, or ``-`` for an unknown time."""
    if not math.isfinite(seconds):
        return "-"
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


class Progress:
    """The trials of one sweep start, by name, ``waiting``; ``change`` moves one to another
    state (``STATES``) and prints why. The ETA is the trials still to finish over the rate
    at which this start has finished them (trials finished earlier do not count)."""

    def __init__(self, names: Iterable[str], stream: TextIO, clock: Callable[[], float] = time.monotonic):
        self.states = dict.fromkeys(names, "waiting")
        self.stream, self.clock = stream, clock
        self.start = clock()
        self.finished_here = 0
        self.tty = bool(getattr(stream, "isatty", lambda: False)())

    def change(self, name: str, state: str, text: str, earlier: bool = False) -> None:
        """Trial ``name`` is now ``state``: prints ``text`` on its line and the bar.
        ``earlier``: it was done before this start (not part of the ETA)."""
        if state not in STATES:
            raise ValueError(f"state must be one of {', '.join(STATES)}, got {state!r}")
        self.states[name] = state
        if state == "done" and not earlier:
            self.finished_here += 1
        line = f"{clock_text(self.clock() - self.start)} {name}: {text}"
        if self.tty:
            self.stream.write(f"\r\033[K{line}\n{self.bar()}")
        else:
            self.stream.write(f"{line}\n{self.bar()}\n")
        self.stream.flush()

    def tick(self) -> None:
        """Redraws the bar on a terminal (its clock moves); nothing in a log."""
        if self.tty:
            self.stream.write(f"\r\033[K{self.bar()}")
            self.stream.flush()

    def counts(self) -> dict[str, int]:
        return {state: sum(s == state for s in self.states.values()) for state in STATES}

    def bar(self, width: int = 30) -> str:
        n = self.counts()
        total = max(len(self.states), 1)
        filled = int(width * (n["done"] + n["failed"]) / total)
        elapsed = self.clock() - self.start
        left = n["waiting"] + n["running"]
        eta = elapsed / self.finished_here * left if self.finished_here else (0.0 if not left else math.inf)
        return (
            f"[{'#' * filled}{'.' * (width - filled)}] {n['done']}/{len(self.states)} done, {n['running']} running, "
            f"{n['failed']} failed, {n['waiting']} waiting; elapsed {clock_text(elapsed)}, eta {clock_text(eta)}"
        )

    def close(self) -> None:
        """Ends the bar's line on a terminal."""
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
