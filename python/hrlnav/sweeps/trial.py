"""One trial of a sweep, in its own run folder: train (or resume), export ``best.pt`` as
``policy.pt``, evaluate it on the test stream with the robot invisible and visible, and
last write ``trial.json``, which is what "finished" means.

Each step's output is written atomically and the next start goes on from the last one
that is there: ``policy.pt`` means training and export are done (only the evaluations
rerun), ``checkpoint.pt`` that the trainer's own resume continues the run, and a folder
with neither was killed before its first checkpoint and starts again. The trial runs
anywhere ``hrlnav`` is installed; it needs no Ray.
"""

from __future__ import annotations

import contextlib
import json
import platform
import shutil
import time
import traceback
from pathlib import Path
from typing import Any

from hrlnav.atomic import write_atomic
from hrlnav.provenance import provenance
from hrlnav.runs import RUN_FILES
from hrlnav.sweeps.spec import Trial

#: The marker of a finished trial, written last: its summaries and where they came from.
DONE = "trial.json"
#: The exported policy (``hrlnav.methods.export_run`` of ``best.pt``).
POLICY = "policy.pt"
#: The evaluation reports (``hrlnav eval --json``'s), by visibility setting.
EVALUATIONS = {"invisible": "eval-invisible.json", "visible": "eval-visible.json"}
#: The trainer's and evaluation's printed output.
LOG = "trial.log"
#: What a trial killed before its first checkpoint leaves, and a restart removes.
PARTIAL = (*RUN_FILES, "tensorboard", POLICY, *EVALUATIONS.values())


def is_finished(folder: Path) -> bool:
    """Whether the trial in ``folder`` wrote its marker (a finished trial is never rerun)."""
    return (Path(folder) / DONE).is_file()


def stage(folder: Path) -> str:
    """Where the trial in ``folder`` starts, in words: ``finished``, ``evaluating`` (the
    policy is exported), ``resuming`` (from the trainer's checkpoint), ``restarting``
    (killed before its first checkpoint) or ``training`` (nothing there yet)."""
    folder = Path(folder)
    if is_finished(folder):
        return "finished"
    if (folder / POLICY).is_file():
        return "evaluating"
    if (folder / "checkpoint.pt").is_file():
        return "resuming"
    if any((folder / name).exists() for name in PARTIAL):
        return "restarting"
    return "training"


def run_trial(trial: Trial, folder: Path) -> dict[str, Any]:
    """Runs ``trial`` in ``folder`` from where it stands (``stage``) to its marker; returns
    the marker's contents. The trainer's and evaluation's output go to ``trial.log``."""
    folder = Path(folder)
    if is_finished(folder):
        return read_done(folder)
    folder.mkdir(parents=True, exist_ok=True)
    seconds: dict[str, float] = {}
    with (folder / LOG).open("a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        where = stage(folder)
        if log.tell():  # a killed start may have left its last progress line open
            print()
        print(f"--- {trial.name}: {where} on {platform.node()} at {time.strftime('%Y-%m-%d %H:%M:%S')}", flush=True)
        try:
            start = time.perf_counter()
            if where in ("training", "restarting", "resuming"):
                train(trial, folder, where)
                seconds["train"] = time.perf_counter() - start
                export(trial, folder)
            start = time.perf_counter()
            evaluations = {visibility: evaluate(trial, folder, visibility == "visible") for visibility in EVALUATIONS}
            seconds["evaluate"] = time.perf_counter() - start
        except BaseException:
            traceback.print_exc()  # into the log; the caller reports the error itself
            raise
    done = finished_record(trial, folder, evaluations, seconds)
    write_atomic(folder / DONE, lambda tmp: Path(tmp).write_text(json.dumps(done, indent=2)))
    return done


def train(trial: Trial, folder: Path, where: str) -> None:
    """Trains the trial's run in ``folder``, resuming it from its checkpoint when there is
    one; a run that never reached its first checkpoint is cleared and starts again."""
    from hrlnav.methods import method

    trainer = method(trial.method).trainer_module()
    if where == "resuming":
        trainer.resume(folder)
        return
    if where == "restarting":
        for name in PARTIAL:
            path = folder / name
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
    trainer.train(trial.config, folder)


def export(trial: Trial, folder: Path) -> None:
    """``best.pt`` (the best validation) as ``policy.pt``, with the trial's deployment."""
    from hrlnav.methods import export_run

    export_run(folder / "best.pt", folder / POLICY, trial.deployment)


def evaluate(trial: Trial, folder: Path, robot_visible: bool) -> dict[str, Any]:
    """``policy.pt`` on the trial's test episodes in its training world (size, humans and
    settings; visibility as asked), under its own guard (``hrlnav eval --checkpoint
    policy.pt``); writes the report and returns its summary."""
    from hrlnav.evaluation.evaluate import evaluate as evaluate_policy
    from hrlnav.evaluation.evaluate import file_record
    from hrlnav.policies import load_policy_file

    path = folder / POLICY
    world = trial.config.world  # type: ignore[attr-defined]  # every method's config has a [world]
    report = evaluate_policy(
        load_policy_file(path),
        trial.scene,
        episodes=trial.episodes,
        **{**world.sim_settings(), "robot_visible": robot_visible},
    )
    report.policy_file = file_record(path)
    name = EVALUATIONS["visible" if robot_visible else "invisible"]
    write_atomic(folder / name, lambda tmp: Path(tmp).write_text(report.to_json()))
    return report.summary()


def finished_record(
    trial: Trial, folder: Path, evaluations: dict[str, dict[str, Any]], seconds: dict[str, float]
) -> dict[str, Any]:
    """The marker: the trial, its files (policy digest), both summaries, the seconds this
    last start spent training and evaluating, and where it ran."""
    from hrlnav.evaluation.evaluate import file_record

    return {
        "trial": trial.name,
        **trial.record(),
        "policy_file": {**file_record(folder / POLICY), "path": POLICY},
        "evaluations": {v: {"file": EVALUATIONS[v], "summary": s} for v, s in evaluations.items()},
        "seconds": {k: round(v, 1) for k, v in seconds.items()},
        "node": platform.node(),
        **provenance(),
    }


def read_done(folder: Path) -> dict[str, Any]:
    """A finished trial's marker; ``ValueError`` naming it when it does not parse."""
    path = Path(folder) / DONE
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path} cannot be read as a finished trial's marker ({e})") from None
