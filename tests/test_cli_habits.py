"""The command line's habits: help grouped by concern with each flag's type and default and
no evidence; ``torch_threads`` following the cores present and saved as a number;
``--checkpoint`` taking a run folder; a policy file saying what it holds; a damaged file
refused in one short line."""

import json
import random
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import torch

import hrlnav.runs
from hrlnav.cli import main
from hrlnav.hrl import checkpoint
from hrlnav.hrl.trainer import Trainer, resume
from hrlnav.methods import METHODS, method
from hrlnav.policies import SHIPPED
from hrlnav.runs import with_threads_resolved
from test_training import tiny

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
MONO, HRL = SHIPPED / "circle-mono.pt", SHIPPED / "circle-hrl.pt"


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    """``hrlnav ARGV`` in this process: (exit code, stdout, stderr), a ``SystemExit`` with a
    message written to stderr as the interpreter writes it."""
    try:
        main(list(argv))
        code, message = 0, ""
    except SystemExit as stop:
        code, message = (1, f"{stop.code}\n") if isinstance(stop.code, str) else (stop.code or 0, "")
    out = capsys.readouterr()
    return code, out.out, out.err + message


def help_text(capsys, *argv: str) -> str:
    code, out, err = cli(capsys, *argv, "--help")
    assert code == 0, err
    return out


def assert_one_short_line(code: int, err: str, path: Path, *fragments: str) -> None:
    """A refusal: exit code not 0, one line on stderr naming ``path``, short apart from it."""
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    assert str(path) in lines[0], err
    assert len(lines[0].replace(str(path), "PATH")) <= 100, f"{len(lines[0])} characters: {err}"
    for fragment in fragments:
        assert fragment in lines[0], err


@pytest.fixture
def threads():
    """Puts torch's thread count back after a test that trains."""
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


# -- help ----------------------------------------------------------------------------------

#: Evidence and history belong in docs/, not in a flag's help (each of these was in one).
EVIDENCE = (
    "(Long et al.)",
    "w_g",
    "CrowdNav benchmark",
    "CrowdNav trains",
    "CrowdNav keeps",
    "recipe",
    "Table ",
    "paper:",
    "machine",
    "cores",
    "shipped runs",
)


@pytest.mark.parametrize("name", list(METHODS))
def test_train_help_groups_every_setting_by_section_with_its_type_and_default(capsys, name):
    text = " ".join(help_text(capsys, "train", "--policy", name).split())
    kind = method(name).config_class()
    titles = [f"([{section}] of --config):" for section in kind.sections()]
    at = [text.find(title) for title in titles]
    assert -1 not in at and at == sorted(at), "a group per section, in the config's order"
    assert re.search(r"(?<!KEY=)VALUE", text) is None, "no flag shows a bare VALUE"
    settings = [n for n in kind.field_types() if n != "run.policy"]
    assert text.count("(default: ") >= len(settings), "every setting shows its default"
    for word in EVIDENCE:
        assert word not in text, f"{word!r} in train --policy {name} --help"


def test_train_help_names_types_choices_and_defaults(capsys):
    text = " ".join(help_text(capsys, "train").split())
    for fragment in (
        "low level ([low] of --config)",
        "high level ([high] of --config)",
        "--gamma FLOAT Discount per step (default: 0.6)",
        "--batch-size INT Minibatch size (default: 128)",
        "--protect {true,false}",
        "--scene {squeeze,circle,square,concentric,crossing,doorway,pillars}",
        "--policy {hrl,mono,cadrl,lstm-rl,sarl,ppo-laser}",
        "--torch-threads INT CPU threads for torch (0: every core this process may use; the run saves "
        "the number) (default: 0)",
    ):
        assert fragment in text, fragment


@pytest.mark.parametrize("command", ["eval", "render"])
def test_eval_and_render_help_is_grouped_typed_and_shows_defaults(capsys, command):
    text = " ".join(help_text(capsys, command).split())
    at = [text.find(title) for title in ("policy:", "world:", "guard:")]
    assert -1 not in at and at == sorted(at)
    for fragment in (
        "--size FLOAT scene size in metres (default: 8.0)",
        "--humans INT",
        "--orca-safety-margin FLOAT",
        "--scene {squeeze,circle,square,concentric,crossing,doorway,pillars} the scene (default: circle)",
        "--device {cpu,cuda,auto}",
        "(default: what --checkpoint holds, else hrl)",
        "--episodes INT test episodes (seeds 0.. of --stream) (default: 500)"
        if command == "eval"
        else "--seed INT (default: 0)",
    ):
        assert fragment in text, fragment


def test_table_help_is_typed_and_shows_defaults(capsys):
    text = " ".join(help_text(capsys, "table").split())
    assert "--episodes INT test episodes per cell (default: 500)" in text
    assert "world: --robot-visible" in text and "--humans INT" in text


# -- torch threads -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["hrl", "sarl", "ppo-laser"])
def test_torch_threads_default_to_the_cores_this_process_may_use(monkeypatch, name):
    kind = method(name).config_class()
    assert kind().run.torch_threads == 0
    monkeypatch.setattr(hrlnav.runs, "usable_cores", lambda: 3)
    assert with_threads_resolved(kind()).run.torch_threads == 3
    assert with_threads_resolved(kind().updated({"run.torch_threads": 5}, "test")).run.torch_threads == 5


def test_a_run_saves_the_threads_it_ran_on_and_its_resume_keeps_them(tmp_path, monkeypatch, threads):
    monkeypatch.setattr(hrlnav.runs, "usable_cores", lambda: 3)
    run = tmp_path / "run"
    trainer = Trainer(tiny(scene="squeeze", steps=80, checkpoint_every=40, val_every=1000), run)
    assert torch.get_num_threads() == 3 and trainer.config.run.torch_threads == 3
    trainer.run(until=40)
    assert tomllib.loads((run / "config.toml").read_text())["run"]["torch_threads"] == 3
    assert checkpoint.load(run / "checkpoint.pt")["config"]["run"]["torch_threads"] == 3
    monkeypatch.setattr(hrlnav.runs, "usable_cores", lambda: 1)  # another machine
    assert resume(run).config.run.torch_threads == 3, "a resume runs on the threads its run saved"


@pytest.mark.parametrize("recipe", sorted(CONFIGS.glob("**/*.toml")), ids=lambda p: p.stem)
def test_every_recipe_names_its_torch_threads(recipe):
    """The default follows the machine, so a recipe that is to rerun bit for bit says its own."""
    assert "torch_threads" in tomllib.loads(recipe.read_text())["run"]


# -- --checkpoint: run folders and what a file holds ---------------------------------------


@pytest.fixture
def run_folder(tmp_path):
    """A run folder whose best.pt is a mono policy and whose checkpoint.pt is a hierarchy."""
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(MONO, run / "best.pt")
    shutil.copy(HRL, run / "checkpoint.pt")
    (run / "config.toml").write_text("")
    return run


def test_eval_of_a_run_folder_evaluates_its_best_pt(capsys, run_folder, tmp_path):
    report = tmp_path / "report.json"
    code, out, err = cli(capsys, "eval", "--checkpoint", str(run_folder), "--episodes", "2", "--json", str(report))
    assert code == 0, err
    assert out.startswith("policy mono on circle"), out
    assert json.loads(report.read_text())["record"]["policy_file"]["path"] == str(run_folder / "best.pt")


def test_export_of_a_run_folder_exports_its_best_pt(capsys, run_folder, tmp_path):
    code, out, err = cli(capsys, "export", "--checkpoint", str(run_folder), "--out", str(tmp_path / "p.pt"))
    assert code == 0, err
    assert out.startswith(f"wrote {tmp_path / 'p.pt'}: mono on circle"), out


def test_a_run_folder_without_best_pt_is_refused_naming_its_checkpoint(capsys, run_folder):
    (run_folder / "best.pt").unlink()
    code, _, err = cli(capsys, "eval", "--checkpoint", str(run_folder), "--episodes", "2")
    assert_one_short_line(code, err, run_folder, "no best.pt", "checkpoint.pt")
    empty = run_folder.parent / "empty"
    empty.mkdir()
    code, _, err = cli(capsys, "render", "--checkpoint", str(empty))
    assert_one_short_line(code, err, empty, "not a run folder")


def test_a_mono_file_evaluates_without_policy_mono(capsys):
    code, out, err = cli(capsys, "eval", "--checkpoint", str(MONO), "--episodes", "2")
    assert code == 0, err
    assert out.startswith("policy mono on circle"), out


@pytest.mark.parametrize("command", ["eval", "render"])
def test_a_policy_that_contradicts_the_file_is_one_line_naming_both(capsys, command):
    code, _, err = cli(capsys, command, "--policy", "hrl", "--checkpoint", str(MONO))
    assert_one_short_line(code, err, MONO, "holds a mono policy, not hrl")
    code, _, err = cli(capsys, command, "--policy", "sarl", "--checkpoint", str(HRL))
    assert_one_short_line(code, err, HRL, "holds a hrl policy, not sarl")


# -- damaged files -------------------------------------------------------------------------


def damaged(tmp_path: Path) -> dict[str, Path]:
    """A policy file cut short, one of random bytes, and one with a byte flipped inside a tensor."""
    data = HRL.read_bytes()
    files = {"truncated": data[: len(data) // 2], "random": random.Random(0).randbytes(5000)}
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0xFF
    files["flipped"] = bytes(flipped)
    for name, content in files.items():
        (tmp_path / f"{name}.pt").write_bytes(content)
    return {name: tmp_path / f"{name}.pt" for name in files}


@pytest.mark.parametrize("command", ["eval", "render", "export"])
def test_a_damaged_policy_file_is_one_short_line_naming_it(capsys, tmp_path, command):
    for path in damaged(tmp_path).values():
        extra = ["--out", str(tmp_path / "out.pt")] if command == "export" else []
        code, _, err = cli(capsys, command, "--checkpoint", str(path), *extra)
        assert_one_short_line(code, err, path, "truncated or corrupt")
    assert not (tmp_path / "out.pt").exists()


def test_a_flipped_byte_is_caught_by_its_crc(tmp_path):
    with pytest.raises(ValueError, match="fails its CRC check"):
        checkpoint.load(damaged(tmp_path)["flipped"])


def test_a_damaged_file_through_the_command_line_is_one_line(tmp_path):
    for path in damaged(tmp_path).values():
        run = subprocess.run(
            [sys.executable, "-m", "hrlnav.cli", "eval", "--checkpoint", str(path)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert_one_short_line(run.returncode, run.stderr, path, "truncated or corrupt")


def test_a_damaged_checkpoint_in_a_run_folder_stops_a_resume_in_one_line(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(damaged(tmp_path)["truncated"], run / "checkpoint.pt")
    code, _, err = cli(capsys, "train", "--resume", str(run))
    assert_one_short_line(code, err, run / "checkpoint.pt", "truncated or corrupt")
