"""``hrlnav sweep``: a sweep's unfinished trials as Ray tasks, each asking for the CPUs it
uses (its torch threads), on a Ray started here or on a cluster (``address``).

Each task runs ``hrlnav.sweeps.trial.run_trial`` in the trial's run folder, in a fresh
worker process (one trial per process: no torch state carries from one trial to the
next), and streams two events back: running (from which stage, on which node) and done
(its summaries). A trial that fails is reported with its error and the others go on;
finished trials are never resubmitted, so a sweep killed and started again continues.

The trial folders are written by the node that runs the trial, at the path the driver
gives: on a cluster that path must be on a filesystem every node shares. A trial checks
that it sees the driver's plan (``sweep.json``, by digest) before it trains, and fails
with that message where it does not.
"""

from __future__ import annotations

import dataclasses
import hashlib
import platform
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TextIO

from hrlnav.sweeps.plan import PLAN, write_plan
from hrlnav.sweeps.progress import Progress, clock_text
from hrlnav.sweeps.spec import Sweep, Trial
from hrlnav.sweeps.trial import LOG, is_finished, run_trial, stage


@dataclasses.dataclass
class Outcome:
    """How a sweep's start ended: trials finished now, earlier, and failed (with why)."""

    done: list[str]
    earlier: list[str]
    failed: dict[str, str]
    seconds: float


def trial_task(trial: Trial, folder: str, plan: str, digest: str) -> Iterator[dict[str, Any]]:
    """The Ray task of one trial: checks the folder is the driver's, says where it starts,
    runs the trial and yields its marker."""
    path = Path(plan)
    seen = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None
    if seen != digest:
        raise RuntimeError(
            f"node {platform.node()} does not see the sweep's {PLAN} at {plan}"
            f"{' (another version of it)' if seen else ''}: on a cluster the sweep folder must be on a "
            f"filesystem every node shares, at the same path"
        )
    import ray

    node = f"{platform.node()} (Ray node {ray.get_runtime_context().get_node_id()[:8]})"
    yield {"state": "running", "stage": stage(Path(folder)), "node": node}
    start = time.perf_counter()
    done = run_trial(trial, Path(folder))
    yield {"state": "done", "done": done, "seconds": time.perf_counter() - start}


def run_sweep(
    sweep: Sweep,
    out: Path,
    *,
    address: str | None = None,
    cpus: int | None = None,
    stream: TextIO = sys.stderr,
) -> Outcome:
    """Runs ``sweep``'s unfinished trials into ``out`` (``out/TRIAL`` each) on Ray: the Ray
    this process is already connected to, else one started here (``cpus``: its CPUs,
    default all), else the cluster at ``address``. Bad settings raise ``ValueError``
    before any trial starts; a failed trial does not stop the others."""
    if address is not None and cpus is not None:
        raise ValueError("--cpus sizes a Ray started here; a cluster's nodes give their own (ray start --num-cpus N)")
    if cpus is not None and cpus < 1:
        raise ValueError(f"--cpus must be >= 1, got {cpus}")
    out = Path(out).resolve()
    digest = write_plan(sweep, out)
    begin = time.monotonic()
    progress = Progress([t.name for t in sweep.trials], stream)
    earlier = [t.name for t in sweep.trials if is_finished(out / t.name)]
    for name in earlier:
        progress.change(name, "done", "finished earlier (kept as it is)", earlier=True)
    todo = [t for t in sweep.trials if t.name not in earlier]
    outcome = Outcome([], earlier, {}, 0.0)
    if todo:
        ray = _ray()
        started = not ray.is_initialized()
        if started:
            _connect(ray, address, cpus)
        try:
            _check_capacity(ray, todo)
            _run(ray, todo, out, digest, progress, outcome)
        finally:
            if started:
                ray.shutdown()
    progress.close()
    outcome.seconds = time.monotonic() - begin
    failed = f", {len(outcome.failed)} failed" if outcome.failed else ""
    stream.write(
        f"sweep {sweep.name}: {len(outcome.done)} trials finished now, {len(earlier)} earlier{failed}, "
        f"in {clock_text(outcome.seconds)}; report: hrlnav sweep-report {out}\n"
    )
    return outcome


def _ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ValueError(
            "hrlnav sweep runs its trials on Ray, which is not installed: pip install '.[ray]' in the checkout "
            "(ray==2.61.0)"
        ) from None
    return ray


def _connect(ray: Any, address: str | None, cpus: int | None) -> None:
    """Starts a Ray here (``address`` None: always a new one, never one that ``ray start``
    left running, which ``address`` ``auto`` joins) or joins the cluster at ``address``.
    Workers' printed output stays in each trial's ``trial.log``, not the driver's terminal."""
    try:
        if address is None:
            ray.init(address="local", num_cpus=cpus, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as e:
        where = f"the Ray cluster at {address}" if address else "a Ray on this machine"
        raise ValueError(f"cannot start or reach {where}: {' '.join(str(e).split())}") from None


def _check_capacity(ray: Any, trials: list[Trial]) -> None:
    """Refuses a trial that asks for more CPUs than the whole cluster has: Ray would hold
    it waiting for ever."""
    have = ray.cluster_resources().get("CPU", 0)
    biggest = max(trials, key=lambda t: t.threads)
    if biggest.threads > have:
        raise ValueError(
            f"trial {biggest.name} asks for {biggest.threads} CPUs (run.torch_threads) but the Ray cluster has "
            f"{have:g}: lower its torch_threads or add nodes"
        )


def _run(ray: Any, trials: list[Trial], out: Path, digest: str, progress: Progress, outcome: Outcome) -> None:
    """Submits every trial and follows their events until each is done or failed."""
    plan = str(out / PLAN)
    # A fresh worker process per trial; a trial whose process or node dies is reported
    # as failed, not retried behind the progress lines: the next start resumes it.
    remote = ray.remote(max_calls=1, max_retries=0)(trial_task)
    pending: dict[Any, Trial] = {}
    for trial in trials:
        task = remote.options(num_cpus=trial.threads, name=trial.name)
        pending[task.remote(trial, str(out / trial.name), plan, digest)] = trial
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
        for events in ready:
            trial = pending[events]
            try:
                event = ray.get(next(events))
            except StopIteration:
                del pending[events]
                continue
            except ray.exceptions.RayError as e:
                del pending[events]
                reason = _reason(e)
                outcome.failed[trial.name] = reason
                log = out / trial.name / LOG
                progress.change(trial.name, "failed", f"failed: {reason}" + (f" (log: {log})" if log.exists() else ""))
                continue
            if event["state"] == "running":
                progress.change(trial.name, "running", f"running ({event['stage']}) on {event['node']}")
            else:
                del pending[events]
                outcome.done.append(trial.name)
                progress.change(trial.name, "done", f"done in {clock_text(event['seconds'])}: {_result(event['done'])}")
        progress.tick()


def _reason(error: Exception) -> str:
    """A failed task's error in one line: the trial's own exception where it raised one."""
    from hrlnav.hrl.checkpoint import first_line

    cause = getattr(error, "cause", None)
    if isinstance(cause, BaseException):
        return f"{type(cause).__name__}: {first_line(cause)}"
    return f"{type(error).__name__}: {first_line(error)}"


def _result(done: dict[str, Any]) -> str:
    """A finished trial's success rates, in one line."""
    rates = [
        f"success {e['summary']['success']['rate']:.3f} robot {visibility}"
        for visibility, e in done["evaluations"].items()
    ]
    return ", ".join(rates)
