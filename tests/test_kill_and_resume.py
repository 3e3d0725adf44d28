"""A run killed and resumed ends as the uninterrupted run: the same progress.csv (but
for its wall-clock columns), the same best.pt and checkpoint.pt, bit for bit."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

import hrlnav.hrl.trainer
from hrlnav.hrl import checkpoint
from hrlnav.hrl.trainer import WALL_CLOCK_FIELDS, Trainer, resume
from test_training import TINY, tiny

# Rows every ~16 env steps (4 worlds), so rows fall between checkpoints and validations.
LOG_EVERY = 16
RUN = dict(scene="squeeze", steps=160, checkpoint_every=60, val_every=100, seed=5)
# The columns that measure the wall clock, not the run (``hrlnav.hrl.trainer.WALL_CLOCK_FIELDS``).
WALL_CLOCK = ("steps_per_s", "seconds")


def rows(run: Path) -> list[dict[str, str]]:
    with (run / "progress.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def without_wall_clock(table: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if k not in WALL_CLOCK} for row in table]


def assert_same_tensors(a, b, where=""):
    """Every tensor in two nested payloads is equal, bit for bit."""
    if isinstance(a, torch.Tensor):
        assert isinstance(b, torch.Tensor) and a.dtype == b.dtype and torch.equal(a, b), where
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same_tensors(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_tensors(x, y, f"{where}/{i}")


def assert_same_run(a: Path, b: Path) -> None:
    assert without_wall_clock(rows(b)) == without_wall_clock(rows(a))
    for name in ("best.pt", "checkpoint.pt"):
        x, y = checkpoint.load(a / name), checkpoint.load(b / name)
        assert_same_tensors(x["actors"], y["actors"], name)
        assert x.get("env_steps", x.get("counters")) == y.get("env_steps", y.get("counters"))
    assert_same_tensors(checkpoint.load(a / "checkpoint.pt")["nets"], checkpoint.load(b / "checkpoint.pt")["nets"])
    assert not [p.name for p in b.iterdir() if p.name.endswith(".tmp")], "no temporary file is left"


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """The uninterrupted run."""
    run = tmp_path_factory.mktemp("straight") / "a"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(hrlnav.hrl.trainer, "LOG_EVERY", LOG_EVERY)
        t = Trainer(tiny(**RUN), run)
        t.run()
    assert t.updates > 0
    assert len(rows(run)) > 8, "rows between the checkpoints"
    return run


def test_wall_clock_columns_are_named_once():
    assert WALL_CLOCK_FIELDS == WALL_CLOCK


def test_a_run_cut_after_a_checkpoint_resumes_to_the_same_log_and_weights(tmp_path, straight, monkeypatch):
    monkeypatch.setattr(hrlnav.hrl.trainer, "LOG_EVERY", LOG_EVERY)
    run = tmp_path / "b"
    cut = Trainer(tiny(**RUN), run)
    cut.run(until=100)  # as if killed at step 100: rows and a validation past the checkpoint at 60
    saved = checkpoint.load(run / "checkpoint.pt")["counters"]["env_steps"]
    assert saved < 100 and max(int(r["env_steps"]) for r in rows(run)) > saved, "rows the resume must drop"
    resumed = resume(run)
    assert resumed.env_steps == int(rows(straight)[-1]["env_steps"])
    assert_same_run(straight, run)
    # Each start records where it began and what ran it: a run's bits depend on each machine.
    starts = json.loads((run / "provenance.json").read_text())
    assert [s["env_steps"] for s in starts] == [0, saved]
    assert all(s["machine"]["torch"] == torch.__version__ and s["machine"]["torch_cpu_capability"] for s in starts)


def test_a_start_refuses_a_damaged_provenance_record_by_name(tmp_path):
    run = tmp_path / "r"
    Trainer(tiny(scene="squeeze", steps=40, checkpoint_every=20, val_every=1000), run).run(until=20)
    (run / "provenance.json").write_text("[{")
    with pytest.raises(ValueError, match="provenance.json is not the JSON list"):
        resume(run)


def test_a_checkpoint_without_the_logging_schedule_still_resumes(tmp_path, monkeypatch):
    """Checkpoints before the schedule was saved: the schedule counts from the checkpoint."""
    run = tmp_path / "old"
    Trainer(tiny(scene="squeeze", steps=100, checkpoint_every=40, val_every=1000), run).run(until=40)
    payload = checkpoint.load(run / "checkpoint.pt")
    for k in ("last_log", "last_checkpoint"):
        del payload["counters"][k]
    del payload["losses"]
    del payload["format"]
    checkpoint.save(payload, run / "checkpoint.pt")
    t = resume(run)
    assert t.env_steps >= 100 and int(rows(run)[-1]["env_steps"]) == t.env_steps


def _python(code: str) -> list[str]:
    return [sys.executable, "-c", f"import hrlnav.hrl.trainer as t; t.LOG_EVERY = {LOG_EVERY}\n{code}"]


def test_a_sigkilled_command_line_run_resumes_to_the_same_log_and_weights(tmp_path, straight):
    run = tmp_path / "killed"
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in {**TINY, **RUN}.items()]
    train = f"from hrlnav.cli import main; main(['train', '--out', {str(run)!r}, *{flags!r}])"
    proc = subprocess.Popen(_python(train), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not (run / "checkpoint.pt").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    _, err = proc.communicate()
    assert proc.returncode == -signal.SIGKILL, f"killed before its end: {err.decode()[-2000:]}"
    steps = checkpoint.load(run / "checkpoint.pt")["counters"]["env_steps"]
    assert steps < RUN["steps"]
    assert rows(run) == [] or list(rows(run)[0]) == list(hrlnav.hrl.trainer.LOG_FIELDS), "a header in any case"
    out = subprocess.run(
        _python(f"from hrlnav.cli import main; main(['train', '--resume', {str(run)!r}])"),
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert_same_run(straight, run)


def test_an_empty_log_gets_its_header_on_resume(tmp_path):
    """What a kill before the first row left under the old writer: an empty file."""
    run = tmp_path / "r"
    Trainer(tiny(scene="squeeze", steps=80, checkpoint_every=40, val_every=1000), run).run(until=40)
    (run / "progress.csv").write_text("")
    resume(run)
    with (run / "progress.csv").open() as f:
        assert f.readline().strip().split(",") == list(hrlnav.hrl.trainer.LOG_FIELDS)
    assert [int(r["env_steps"]) for r in rows(run)] == [80], "the final validation's row"
