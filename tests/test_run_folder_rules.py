"""What a run folder holds, and what train, branch and resume make of one (the rule is
``hrlnav.runs.claim_run_folder``): a new run takes a folder without run files, a resume
one whose run reached a checkpoint; temporaries a kill left are cleaned up; refusals
change nothing and fit on one line."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import hrlnav.runs
from hrlnav.cli import main
from hrlnav.hrl import checkpoint
from hrlnav.hrl.trainer import Trainer
from hrlnav.runs import RUN_FILES
from test_training import TINY, tiny

FLAGS = [f"--{k.replace('_', '-')}={v}" for k, v in TINY.items()]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def cli(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hrlnav.cli", *argv], capture_output=True, text=True)


def assert_one_line_error(out: subprocess.CompletedProcess, *fragments: str) -> None:
    assert out.returncode != 0, out.stdout
    assert "Traceback" not in out.stderr, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out.stderr
    for fragment in fragments:
        assert fragment in lines[0], out.stderr


@pytest.fixture
def cut(tmp_path):
    """A run stopped right after its first checkpoint (step 40 of 80)."""
    run = tmp_path / "cut"
    Trainer(tiny(scene="squeeze", steps=80, checkpoint_every=40, val_every=1000), run).run(until=40)
    return run


def test_a_run_killed_before_its_first_checkpoint_is_refused_both_ways(tmp_path):
    run = tmp_path / "early"
    code = (
        f"from hrlnav.cli import main; main(['train', '--out', {str(run)!r}, '--steps', '100000', "
        f"'--checkpoint-every', '100000', '--val-every', '100000', *{FLAGS!r}])"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not (run / "progress.csv").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert (run / "progress.csv").read_text().strip() == ",".join(hrlnav.hrl.trainer.LOG_FIELDS), "the header at once"
    before = snapshot(run)
    with pytest.raises(SystemExit, match="never reached its first checkpoint.*delete the folder"):
        main(["train", "--out", str(run), "--steps", "100"])
    with pytest.raises(SystemExit, match="never reached its first checkpoint, so it cannot resume"):
        main(["train", "--resume", str(run)])
    assert snapshot(run) == before, "refusals touch nothing"


@pytest.mark.parametrize("name", RUN_FILES)
def test_a_new_run_refuses_a_folder_holding_any_run_file(tmp_path, name):
    run = tmp_path / "run"
    run.mkdir()
    (run / name).write_text("x")
    message = "already holds a run: use --resume" if name == "checkpoint.pt" else "already holds a run"
    with pytest.raises(SystemExit, match=message):
        main(["train", "--out", str(run), "--steps", "10"])
    with pytest.raises(ValueError, match=message):
        hrlnav.hrl.trainer.branch(tmp_path / "nowhere", run, {})
    assert snapshot(run) == {name: b"x"}


def test_resume_needs_a_run_folder(tmp_path):
    with pytest.raises(SystemExit, match="holds no run to resume"):
        main(["train", "--resume", str(tmp_path / "missing")])
    (tmp_path / "file").write_text("x")
    with pytest.raises(SystemExit, match="is a file, not a run folder"):
        main(["train", "--resume", str(tmp_path / "file")])


def test_orphan_temporaries_of_a_killed_write_are_removed_on_the_next_start(tmp_path, cut):
    # A real kill inside write_atomic: the temporary is written, the rename never comes.
    code = f"""
import os, signal
from pathlib import Path
from hrlnav.atomic import write_atomic
def write(tmp):
    Path(tmp).write_bytes(b"half a checkpoint")
    os.kill(os.getpid(), signal.SIGKILL)
write_atomic({str(cut / "checkpoint.pt")!r}, write)
"""
    assert subprocess.run([sys.executable, "-c", code]).returncode == -signal.SIGKILL
    orphans = [p.name for p in cut.iterdir() if p.name.startswith(".checkpoint.pt.") and p.name.endswith(".tmp")]
    assert len(orphans) == 1
    (cut / ".best.pt.abc123_x.tmp").write_text("orphan")
    keep = [".notes.tmp", ".mine.pt.abc123.tmp", "checkpoint.pt.tmp"]  # not temporaries of the run's files
    for name in keep:
        (cut / name).write_text("mine")
    hrlnav.hrl.trainer.resume(cut)
    names = {p.name for p in cut.iterdir()}
    assert not names & {*orphans, ".best.pt.abc123_x.tmp"} and set(keep) <= names
    # A new run, and a branch, clean their folder too.
    for new in ("fresh", "child"):
        (tmp_path / new).mkdir()
        (tmp_path / new / ".checkpoint.pt.abcd1234.tmp").write_text("orphan")
    hrlnav.runs.claim_run_folder(tmp_path / "fresh", "new")
    hrlnav.hrl.trainer.branch(cut, tmp_path / "child", {"steps": "100"})  # past the resumed 80
    assert not (tmp_path / "fresh" / ".checkpoint.pt.abcd1234.tmp").exists()
    assert not (tmp_path / "child" / ".checkpoint.pt.abcd1234.tmp").exists()


def test_resume_with_steps_below_the_checkpoint_is_refused_before_writing(cut):
    before = snapshot(cut)
    saved = checkpoint.load(cut / "checkpoint.pt")["counters"]["env_steps"]
    with pytest.raises(SystemExit, match=f"--steps 20 is not past the checkpoint's {saved} steps"):
        main(["train", "--resume", str(cut), "--steps", "20"])
    with pytest.raises(SystemExit, match=f"--steps {saved} is not past"):
        main(["train", "--resume", str(cut), "--steps", str(saved)])
    with pytest.raises(SystemExit, match="run.steps must be int, got 'abc'"):
        main(["train", "--resume", str(cut), "--steps", "abc"])
    assert snapshot(cut) == before, "config.toml, progress.csv and checkpoint.pt as they were"


@pytest.mark.parametrize("command", ["resume", "branch", "export"])
def test_a_checkpoint_without_a_config_is_a_one_line_error(tmp_path, command):
    run = tmp_path / "no-config"
    run.mkdir()
    (run / "config.toml").write_text("[run]\nsteps = 80\n")
    checkpoint.save({"counters": {"env_steps": 40}}, run / "checkpoint.pt")
    argv = {
        "resume": ["train", "--resume", str(run)],
        "branch": ["train", "--branch", str(run), "--out", str(tmp_path / "b")],
        "export": ["export", "--checkpoint", str(run / "checkpoint.pt"), "--out", str(tmp_path / "p.pt")],
    }
    assert_one_line_error(cli(*argv[command]), "holds no training config")
    assert not (tmp_path / "b").exists() and not (tmp_path / "p.pt").exists()


def test_a_corrupt_checkpoint_is_a_one_line_error(cut):
    data = (cut / "checkpoint.pt").read_bytes()
    (cut / "checkpoint.pt").write_bytes(data[: len(data) // 3])
    assert_one_line_error(cli("train", "--resume", str(cut)), "truncated or corrupt")


def test_a_checkpoint_of_another_shape_is_a_one_line_error(cut):
    payload = checkpoint.load(cut / "checkpoint.pt")
    del payload["nets"]
    checkpoint.save(payload, cut / "checkpoint.pt")
    assert_one_line_error(
        cli("train", "--resume", str(cut)), "checkpoint does not match this trainer (KeyError: 'nets')"
    )


@pytest.mark.parametrize(
    "toml, fragment",
    [
        ("[run]\nsteps = [1, 2]", "run.steps must be int, got [1, 2] (an array)"),
        ("[run]\nsteps = 1979-05-27", "run.steps must be int, got datetime.date"),
        ('[low]\ntau = "0.1"', "low.tau must be float, got '0.1' (a string)"),
        ("[low]\ntau = nan", "low.tau must be in (0, 1], got nan"),
        ("[run]\nval_episodes = 0", "run.val_episodes must be >= 1"),
        ("steps = 10", "'steps' belongs in section [run] as 'steps'"),
        ("[low]\nsteps = 10", "unknown setting 'steps' in [low]"),
    ],
)
def test_bad_toml_values_are_one_line_errors(tmp_path, toml, fragment):
    (tmp_path / "bad.toml").write_text(toml + "\n")
    out = cli("train", "--config", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "run"))
    assert_one_line_error(out, "bad.toml", fragment)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--seed", "99999999999999"], "run.seed must be <= 4,294,967,295, got 99999999999999"),
        (["--num-envs", "1000000000"], "run.num_envs must be <= 4,096, got 1000000000"),
        (["--replay-size", "1e12"], "low.replay_size must be <= 1,000,000, got 1000000000000"),
        (["--high-replay-size", "1e12"], "high.replay_size must be <= 1,000,000, got 1000000000000"),
        (["--no-such-flag", "1"], "unrecognized arguments: --no-such-flag"),
        (["--steps"], "expected one argument"),
    ],
)
def test_bad_flags_are_one_line_errors(tmp_path, argv, fragment):
    out = cli("train", "--out", str(tmp_path / "run"), *argv)
    assert_one_line_error(out, fragment)
    assert not (tmp_path / "run").exists()
