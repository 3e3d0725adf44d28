"""Ctrl-C and SIGTERM keep the work: the run finishes its step, writes its checkpoint,
prints the one command that continues it and exits 130 / 143; a second signal stops it
at once without leaving a file that does not load."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hrlnav.hrl import checkpoint
from test_training import TINY

# Long enough never to end by itself in the test; rows every 16 steps (4 worlds).
FLAGS = [f"--{k.replace('_', '-')}={v}" for k, v in {**TINY, "scene": "squeeze", "steps": 10**7}.items()]
BASELINE_FLAGS = ["--num-envs", "2", "--demo-episodes", "2", "--il-epochs", "1", "--steps", str(10**7)]


def start(argv: list[str]) -> subprocess.Popen:
    code = f"import hrlnav.hrl.trainer as t; t.LOG_EVERY = 16\nfrom hrlnav.cli import main\nmain({argv!r})"
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def wait_for_rows(proc: subprocess.Popen, run: Path, rows: int = 3) -> None:
    """Until the run's log holds ``rows`` rows: it is inside its training loop."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        log = run / "progress.csv"
        if log.exists() and log.read_text().count("\n") > rows:
            return
        time.sleep(0.05)
    raise AssertionError(f"the run never logged {rows} rows: {proc.stderr.read() if proc.stderr else ''}")


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_checkpoints_says_how_to_resume_and_exits_with_its_code(tmp_path, signum, code):
    run = tmp_path / "r"
    proc = start(["train", "--out", str(run), *FLAGS])
    wait_for_rows(proc, run)
    os.kill(proc.pid, signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err[-2000:]
    assert "Traceback" not in err
    assert f"continue it with: hrlnav train --resume {run}" in err
    steps = checkpoint.load(run / "checkpoint.pt")["counters"]["env_steps"]
    assert steps >= 3 * 16, "the checkpoint is the step it stopped at (no other falls before 50,000)"
    resumed = subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", "train", "--resume", str(run), "--steps", str(steps + 32)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert checkpoint.load(run / "checkpoint.pt")["counters"]["env_steps"] >= steps + 32


def test_a_baseline_run_stops_the_same_way(tmp_path):
    run = tmp_path / "cadrl"
    proc = start(["train", "--policy", "cadrl", "--out", str(run), *BASELINE_FLAGS])
    deadline = time.monotonic() + 120
    while not (run / "checkpoint.pt").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)  # the first checkpoint follows the imitation: RL has begun
    time.sleep(0.5)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert f"hrlnav train --resume {run}" in err and "Traceback" not in err


def test_a_second_signal_stops_at_once_and_leaves_no_broken_file(tmp_path):
    run = tmp_path / "r"
    proc = start(["train", "--out", str(run), *FLAGS])
    wait_for_rows(proc, run)
    os.kill(proc.pid, signal.SIGINT)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err[-2000:]
    if (run / "checkpoint.pt").exists():
        checkpoint.load(run / "checkpoint.pt")  # whole, or not there at all
