"""``hrlnav sweep`` and ``sweep-report``: the sweep file's checks, the statistics over
seeds, and a tiny sweep (2 scenes x hrl x 2 seeds) on a local Ray this module starts,
killed once its first trial finished and run again: the finished trial is kept byte for
byte, the others complete, and the report's means are the per-seed values' means."""

import hashlib
import io
import json
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
import torch

from hrlnav.evaluation.evaluate import evaluate
from hrlnav.policies import shipped_policy
from hrlnav.runs import claim_run_folder
from hrlnav.sweeps import report as sweep_report
from hrlnav.sweeps.plan import read_plan, write_plan
from hrlnav.sweeps.progress import Progress
from hrlnav.sweeps.spec import load_sweep
from hrlnav.sweeps.stats import spread, t_cdf_two_sided, t_quantile
from hrlnav.sweeps.trial import DONE, EVALUATIONS, POLICY, stage

ROOT = Path(__file__).resolve().parents[1]
#: The tiny sweep: 2 scenes x hrl x 2 seeds of 200 steps, a checkpoint half way.
SMOKE = (ROOT / "sweeps" / "smoke.toml").read_text()


def tiny_sweep(folder: Path, steps: int = 200, episodes: int = 4, name: str = "tiny") -> Path:
    """The smoke sweep as a file in ``folder``, with ``steps`` training steps and
    ``episodes`` test episodes per trial."""
    assert "steps = 200," in SMOKE and "episodes = 4\n" in SMOKE
    path = folder / f"{name}.toml"
    path.write_text(
        SMOKE.replace("steps = 200,", f"steps = {steps},").replace("episodes = 4\n", f"episodes = {episodes}\n")
    )
    return path


def digests(folder: Path) -> dict[str, tuple[str, int]]:
    """Every file under ``folder``: its SHA-256 and modification time (ns)."""
    return {
        str(p.relative_to(folder)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


# -- statistics ---------------------------------------------------------------------------


def t_cdf_by_integration(t: float, dof: int) -> float:
    """P(|T| <= t) by integrating Student's density numerically: the reference."""
    x = np.linspace(0.0, t, 200_001)
    log_c = math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2) - 0.5 * math.log(dof * math.pi)
    density = np.exp(log_c - (dof + 1) / 2 * np.log1p(x * x / dof))
    return float(2 * np.trapezoid(density, x))


@pytest.mark.parametrize("dof", [1, 2, 3, 4, 5, 8, 9, 30])
@pytest.mark.parametrize("t", [0.3, 1.0, 2.5, 6.0])
def test_the_t_distribution_matches_its_integrated_density(t, dof):
    assert t_cdf_two_sided(t, dof) == pytest.approx(t_cdf_by_integration(t, dof), abs=1e-8)


@pytest.mark.parametrize("dof, quantile", [(1, 12.706), (2, 4.303), (4, 2.776), (9, 2.262), (30, 2.042)])
def test_the_t_quantile_is_the_printed_tables(dof, quantile):
    assert t_quantile(0.975, dof) == pytest.approx(quantile, abs=5e-4)


def test_spread_is_the_sample_std_and_t_interval_of_the_mean():
    values = [0.98, 0.91, 0.996]
    s = spread(values)
    assert s.n == 3 and s.mean == pytest.approx(statistics.mean(values))
    assert s.std == pytest.approx(statistics.stdev(values))
    half = t_quantile(0.975, 2) * statistics.stdev(values) / math.sqrt(3)
    assert s.ci95 == pytest.approx((s.mean - half, s.mean + half))
    assert spread([0.5]).std is None and spread([0.5]).mean == 0.5
    wide = [0.978, 0.618, 0.986]  # a rate whose t-interval reaches past 1
    assert spread(wide).ci95[1] > 1 and spread(wide, within=(0.0, 1.0)).ci95 == (spread(wide).ci95[0], 1.0)
    assert spread([]).mean is None


# -- the sweep file -----------------------------------------------------------------------


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


BASE = '[sweep]\nscenes = ["circle"]\nmethods = ["hrl"]\nseeds = [0]\n'


@pytest.mark.parametrize(
    "text, said",
    [
        ("", "has no [sweep] table"),
        (BASE + "trials = 3\n", "unknown key 'trials'"),
        (BASE.replace('"circle"', '"corridor"'), "'corridor'"),
        (BASE.replace('["hrl"]', '["hrl", "hrl"]'), "'hrl' twice"),
        (BASE.replace("[0]", "[0, -1]"), "seeds holds -1"),
        (BASE.replace("[0]", "[]"), "seeds must be a non-empty list"),
        (BASE + "episodes = 0\n", "episodes must be an integer"),
        (BASE + "[sarl]\n", "table [sarl] is no method"),
        (BASE + "[hrl.run]\nseed = 4\n", "run.seed is set by the sweep"),
        (BASE + "[hrl.run]\nstepz = 4\n", "unknown setting 'stepz' in [run]"),
        (BASE + "[hrl]\nsteps = 4\n", "'steps' belongs in section [run]"),
        (BASE + '[hrl.run]\nsteps = "4"\n', "run.steps must be int"),
        (BASE + '[hrl]\nconfig = "nowhere/{scene}.toml"\n', "nowhere/circle.toml does not exist"),
        (BASE + '[hrl]\nconfig = "{scenery}.toml"\n', "may hold {scene} and {method}"),
        (BASE + "[hrl.deploy.circle]\nlow.tau = 0.1\n", "cannot deploy with low.tau"),
        (
            BASE + "[hrl.deploy.circle]\nguard.orca_safety_margin = -1.0\n",
            "guard.orca_safety_margin must be finite and >= 0, got -1.0",
        ),
        (BASE + "[hrl.deploy.corridor]\n", "'corridor' is no scene"),
        (BASE.replace('["hrl"]', '["sarl"]') + "[sarl.deploy.circle]\n", "are for hrl and mono"),
    ],
)
def test_a_bad_sweep_file_is_one_line_naming_the_key(tmp_path, text, said):
    with pytest.raises(ValueError) as bad:
        load_sweep(write(tmp_path, text))
    assert said in str(bad.value) and "\n" not in str(bad.value)


def test_a_recipe_for_another_scene_is_refused(tmp_path):
    (tmp_path / "squeeze.toml").write_text('[world]\nscene = "squeeze"\n')
    with pytest.raises(ValueError, match=r"sets world.scene = 'squeeze', but this trial's is 'circle'"):
        load_sweep(write(tmp_path, BASE + '[hrl]\nconfig = "squeeze.toml"\n'))


def test_trials_are_the_recipe_then_the_overrides_then_scene_and_seed(tmp_path):
    (tmp_path / "circle-hrl.toml").write_text("[run]\nsteps = 5000\nval_every = 700\n[low]\ntau = 0.01\n")
    sweep = load_sweep(
        write(tmp_path, BASE.replace("[0]", "[3, 1]") + '[hrl]\nconfig = "{scene}-{method}.toml"\nrun.steps = 900\n')
    )
    assert [t.name for t in sweep.trials] == ["circle-hrl-seed3", "circle-hrl-seed1"]
    first = sweep.trials[0].config
    assert (first.run.steps, first.run.val_every, first.low.tau, first.run.seed) == (900, 700, 0.01, 3)


def recipe_head(recipe: Path) -> tuple[dict[str, object], int]:
    """The ``--deploy`` settings of the export command in a recipe's head, and its steps."""
    settings = re.findall(r"--deploy (\S+)=(\S+)", recipe.read_text())
    return {k: tomllib.loads(f"v = {v}")["v"] for k, v in settings}, tomllib.loads(recipe.read_text())["run"]["steps"]


@pytest.mark.parametrize(
    "name, recipes, cells", [("table1", "retrained", 3), ("table1-fast", "fast", 3), ("table3", "", 2)]
)
def test_the_shipped_sweeps_train_and_export_as_their_recipes_say(name, recipes, cells):
    sweep = load_sweep(ROOT / "sweeps" / f"{name}.toml")
    assert len(sweep.seeds) >= 3 and len(sweep.trials) == cells * len(sweep.seeds)
    assert sweep.episodes == 500
    for trial in sweep.trials:
        recipe = ROOT / "configs" / recipes / f"{trial.scene}-{trial.method}.toml"
        deploy, steps = recipe_head(recipe)
        assert trial.deployment == deploy, trial.name
        assert trial.config.run.steps == steps


def test_a_sweep_folder_refuses_a_trial_whose_settings_changed(tmp_path):
    out = tmp_path / "runs"
    write_plan(load_sweep(tiny_sweep(tmp_path, steps=200)), out)
    with pytest.raises(ValueError, match=r"squeeze-hrl-seed0 with other settings \(config.run.steps: 200 -> 300\)"):
        write_plan(load_sweep(tiny_sweep(tmp_path, steps=300)), out)
    more = tmp_path / "more.toml"
    more.write_text(SMOKE.replace("seeds = [0, 1]", "seeds = [0, 1, 2]"))
    write_plan(load_sweep(more), out)  # new seeds join the folder
    assert len(read_plan(out)["trials"]) == 6


def test_a_trial_starts_from_what_its_folder_holds(tmp_path):
    assert stage(tmp_path / "none") == "training"
    (tmp_path / "config.toml").write_text("")
    assert stage(tmp_path) == "restarting"
    (tmp_path / "checkpoint.pt").write_text("")
    assert stage(tmp_path) == "resuming"
    (tmp_path / POLICY).write_text("")
    assert stage(tmp_path) == "evaluating"
    (tmp_path / DONE).write_text("{}")
    assert stage(tmp_path) == "finished"


def test_a_trial_resumes_its_run_from_the_checkpoint_and_restarts_one_that_had_none(tmp_path):
    from hrlnav.hrl import checkpoint
    from hrlnav.hrl.trainer import Trainer
    from hrlnav.sweeps.trial import LOG, run_trial

    trial = load_sweep(tiny_sweep(tmp_path, steps=200, episodes=2)).trials[0]
    cut = tmp_path / "cut"
    Trainer(trial.config, cut).run(until=100)  # as a kill after the first checkpoint leaves it
    assert stage(cut) == "resuming"
    done = run_trial(trial, cut)
    assert checkpoint.load(cut / "checkpoint.pt")["counters"]["env_steps"] == 200
    assert f"{trial.name}: resuming" in (cut / LOG).read_text()
    assert done["evaluations"]["visible"]["summary"]["episodes"] == 2

    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "config.toml").write_text("killed before its first checkpoint")
    (partial / "tensorboard").mkdir()
    run_trial(trial, partial)  # a new run would refuse the folder: the trial cleared it first
    assert "restarting" in (partial / LOG).read_text()
    # Trained straight through, the restarted trial has the weights of the resumed one, bit for bit.
    for name in ("low", "high"):
        straight, resumed = (checkpoint.load(run / POLICY)["actors"][name] for run in (partial, cut))
        assert straight.keys() == resumed.keys()
        assert all(torch.equal(straight[k], resumed[k]) for k in straight), name


def test_a_trial_on_a_node_that_does_not_see_the_sweep_folder_fails_before_training(tmp_path):
    from hrlnav.sweeps.runner import trial_task

    sweep = load_sweep(tiny_sweep(tmp_path))
    digest = write_plan(sweep, tmp_path / "runs")
    trial, folder = sweep.trials[0], tmp_path / "runs" / sweep.trials[0].name
    for plan in (tmp_path / "elsewhere" / "sweep.json", tmp_path / "tiny.toml"):
        with pytest.raises(RuntimeError, match="must be on a filesystem every node shares"):
            next(trial_task(trial, str(folder), str(plan), digest))
    assert not folder.exists()


def test_progress_counts_states_and_estimates_from_this_start():
    now = [0.0]
    out = io.StringIO()
    p = Progress(["a", "b", "c", "d"], out, clock=lambda: now[0])
    p.change("a", "done", "finished earlier", earlier=True)
    p.change("b", "running", "running")
    assert "1/4 done, 1 running, 0 failed, 2 waiting" in p.bar() and p.bar().endswith("eta -")
    now[0] = 60.0
    p.change("b", "done", "done")
    p.change("c", "failed", "failed: ValueError: x")
    # one trial finished in 60 s of this start, one left: an ETA of 60 s
    assert "2/4 done, 0 running, 1 failed, 1 waiting; elapsed 0:01:00, eta 0:01:00" in p.bar()
    lines = out.getvalue().splitlines()
    assert lines[-2] == "0:01:00 c: failed: ValueError: x" and len(lines) == 8


# -- a tiny sweep on Ray ------------------------------------------------------------------


def session_members(session: int) -> list[int]:
    """The processes of the session ``session`` (Linux: field 6 of /proc/PID/stat)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[3]) == session:
            members.append(int(stat.parent.name))
    return members


def kill_session(run: subprocess.Popen) -> None:
    """Kills the sweep ``run`` and every process it started, as a power cut would: its
    process group, then each process left in its session (Ray's workers have process
    groups of their own), by id, until none is left."""
    os.killpg(run.pid, signal.SIGKILL)
    run.wait()
    deadline = time.monotonic() + 60
    while members := session_members(run.pid):
        for pid in members:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        assert time.monotonic() < deadline, f"processes {members} outlived the kill"
        time.sleep(0.1)


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """The tiny sweep as ``hrlnav sweep`` in a process of its own (its own local Ray),
    killed with its process group as soon as one trial has finished; returns the sweep
    file, its folder, the finished trials and their files' digests and times."""
    folder = tmp_path_factory.mktemp("sweep")
    path, out = tiny_sweep(folder), folder / "runs" / "tiny"
    command = [sys.executable, "-m", "hrlnav.cli", "sweep", str(path), "--out", str(out), "--cpus", "2"]
    log = folder / "sweep.log"
    with log.open("w") as printed:
        run = subprocess.Popen(command, stdout=printed, stderr=subprocess.STDOUT, start_new_session=True)
    start = time.monotonic()
    try:
        while not list(out.glob(f"*/{DONE}")):
            assert run.poll() is None, f"the sweep ended before a trial finished: {log.read_text()}"
            assert time.monotonic() - start < 900, "no trial finished in 15 minutes"
            time.sleep(0.2)
    finally:
        kill_session(run)
    finished = sorted(p.parent.name for p in out.glob(f"*/{DONE}"))
    assert len(finished) < 4, "the kill left trials to finish"
    return path, out, finished, {name: digests(out / name) for name in finished}


@pytest.fixture(scope="module")
def local_ray():
    """A Ray on this machine for this module's sweeps, stopped after them."""
    import ray

    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False, object_store_memory=100 * 2**20)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def resumed(killed, local_ray):
    """The killed sweep run again, to its end, on this module's Ray."""
    from hrlnav.sweeps.runner import run_sweep

    path, out, _, _ = killed
    printed = io.StringIO()
    start = time.monotonic()
    outcome = run_sweep(load_sweep(path), out, stream=printed)
    print(f"the resumed tiny sweep took {time.monotonic() - start:.1f} s:\n{printed.getvalue()}")
    return outcome, printed.getvalue()


def test_a_resumed_sweep_keeps_its_finished_trials_untouched(killed, resumed):
    _, out, finished, before = killed
    outcome, printed = resumed
    assert sorted(outcome.earlier) == finished and not outcome.failed
    assert sorted(outcome.done + outcome.earlier) == sorted(read_plan(out)["trials"])
    for name in finished:
        assert digests(out / name) == before[name], f"{name} was touched"
        assert f"{name}: finished earlier" in printed


def test_every_trial_folder_is_a_run_folder_with_a_policy_and_its_evaluations(killed, resumed):
    _, out, _, _ = killed
    folders = sorted(p for p in out.iterdir() if p.is_dir())
    assert [p.name for p in folders] == [f"{s}-hrl-seed{k}" for s in ("circle", "squeeze") for k in (0, 1)]
    for folder in folders:
        claim_run_folder(folder, "resume")  # hrlnav train --resume takes it
        done = json.loads((folder / DONE).read_text())
        assert done["policy_file"]["sha256"] == hashlib.sha256((folder / POLICY).read_bytes()).hexdigest()
        for visibility, name in EVALUATIONS.items():
            report = json.loads((folder / name).read_text())
            assert report["summary"]["robot_visible"] == (visibility == "visible")
            assert report["summary"]["episodes"] == 4 and report["summary"]["stream"] == "test"
            assert report["record"]["policy_file"]["sha256"] == done["policy_file"]["sha256"]
    squeeze = json.loads((out / "squeeze-hrl-seed0" / EVALUATIONS["invisible"]).read_text())
    assert squeeze["record"]["guard"]["orca_safety_margin"] == 0.3, "exported with the sweep's deployment"


def test_the_report_means_are_the_means_of_the_per_seed_values(killed, resumed, tmp_path):
    _, out, _, _ = killed
    rows = {}
    for folder in out.iterdir():
        if folder.is_dir():
            scene, method, seed = folder.name.rsplit("-", 2)
            for visibility, name in EVALUATIONS.items():
                rows.setdefault((scene, method, visibility == "visible"), []).append(
                    json.loads((folder / name).read_text())["summary"]
                )
    from hrlnav.cli import main

    main(["sweep-report", str(out), "--json", str(tmp_path / "report.json"), "--shipped"])
    cells = json.loads((tmp_path / "report.json").read_text())["cells"]
    assert len(cells) == len(rows) == 4
    for cell in cells:
        summaries = rows[cell["scene"], cell["method"], cell["robot_visible"]]
        assert cell["seeds"] == [0, 1] and not cell["missing_seeds"]
        for metric in ("success", "collision", "timeout"):
            values = [s[metric]["rate"] for s in summaries]
            m = cell["metrics"][metric]
            assert sorted(m["per_seed"].values()) == sorted(values)
            assert m["mean"] == pytest.approx(statistics.mean(values))
            assert m["std"] == pytest.approx(statistics.stdev(values))
        times = [s["nav_time"] for s in summaries if s["nav_time"] is not None]
        if times:
            assert cell["metrics"]["nav_time"]["mean"] == pytest.approx(statistics.mean(times))
    squeeze = next(c for c in cells if c["scene"] == "squeeze" and not c["robot_visible"])
    assert squeeze["paper"]["success"] == 0.96, "Table 1's figure for the hierarchy on squeeze"
    shipped = evaluate(shipped_policy("hrl", "squeeze"), "squeeze", episodes=4).summary()  # as hrlnav eval does
    assert squeeze["shipped"]["success"] == shipped["success"]["rate"]
    assert squeeze["shipped"]["nav_time"] == shipped["nav_time"]
    assert sweep_report.format_markdown(out, sweep_report.collect(out)).count("\n| ") == 5  # header + 4 cells


def test_a_failed_trial_is_reported_and_the_others_finish(tmp_path, local_ray):
    from hrlnav.sweeps.runner import run_sweep

    path = tiny_sweep(tmp_path, steps=100, episodes=2, name="fails")
    path.write_text(path.read_text().replace('scenes = ["squeeze", "circle"]', 'scenes = ["squeeze"]'))
    out = tmp_path / "runs"
    (out / "squeeze-hrl-seed0").mkdir(parents=True)
    (out / "squeeze-hrl-seed0" / "checkpoint.pt").write_bytes(b"not a checkpoint")
    printed = io.StringIO()
    outcome = run_sweep(load_sweep(path), out, stream=printed)
    assert outcome.done == ["squeeze-hrl-seed1"]
    assert list(outcome.failed) == ["squeeze-hrl-seed0"]
    assert "ValueError: checkpoint" in outcome.failed["squeeze-hrl-seed0"]
    assert "squeeze-hrl-seed0: failed: ValueError: checkpoint" in printed.getvalue()
    assert "Traceback" in (out / "squeeze-hrl-seed0" / "trial.log").read_text()
