"""Probes the simulator as a hostile user would and prints what happened, case by case
class: named errors, unnamed errors, panics, aborts, hangs, non-finite outputs from
accepted input, and scrambled results (an array read in another order than its
logical one).

    python scripts/probe_hostile_input.py --cases 46000

Each case is seeded by its number, so a run is repeatable and a case can be replayed
alone (``--replay N`` prints its call and outcome). Cases run in one child process so
that an abort or a hang is caught and counted; a dead child is restarted at the next
case.
"""

from __future__ import annotations

import argparse
import json
import select
import subprocess
import sys
import time
from collections import Counter

import numpy as np

OUTCOMES = ("ok", "named error", "unnamed error", "panic", "abort", "hang", "non-finite", "scrambled")
KINDS = (
    "config",
    "step",
    "set_subgoals",
    "set_subgoal_offsets",
    "observe",
    "reset",
    "orca_simulator",
    "orca_compute",
    "coincident",
)


def hostile_scalar(rng: np.random.Generator):
    """A value a careless or malicious caller might pass for a number."""
    pick = rng.integers(12)
    if pick == 0:
        return [0, -0.0, 5e-324, 1e-300, -1, 2**64, 2**63, 10**9, True, "a", None, [1, 2]][rng.integers(12)]
    if pick == 1:
        return [float("nan"), float("inf"), -float("inf"), sys.float_info.max, -sys.float_info.max][rng.integers(5)]
    if pick == 2:
        return int(rng.integers(-5, 50))
    magnitude = 10.0 ** rng.uniform(-320, 308)
    return float(magnitude * rng.choice([-1.0, 1.0]))


def hostile_floats(rng: np.random.Generator, shape: tuple[int, ...], finite_only: bool = False) -> np.ndarray:
    """Floats of every magnitude a float64 holds, with a few NaN and infinities."""
    values = 10.0 ** rng.uniform(-320, 308, size=shape) * rng.choice([-1.0, 1.0], size=shape)
    small = rng.random(shape) < 0.5
    values[small] = rng.uniform(-3, 3, size=shape)[small]
    if not finite_only and rng.random() < 0.1:
        values.flat[rng.integers(values.size)] = [np.nan, np.inf, -np.inf][rng.integers(3)]
    return values


def in_layout(rng: np.random.Generator, array: np.ndarray) -> np.ndarray:
    """The same logical values in C order, Fortran order, a strided view or reversed."""
    pick = rng.integers(4)
    if pick == 1:
        return np.asfortranarray(array)
    if pick == 2 and array.ndim == 2:
        strided = np.zeros((array.shape[0], 2 * array.shape[1]), array.dtype)[:, ::2]
        strided[...] = array
        return strided
    if pick == 3 and array.ndim == 2:
        return np.ascontiguousarray(array[::-1, ::-1])[::-1, ::-1]
    return np.ascontiguousarray(array)


def finite_everywhere(*groups) -> bool:
    for group in groups:
        items = group.values() if isinstance(group, dict) else [group]
        for a in items:
            a = np.asarray(a)
            if a.dtype.kind == "f" and not np.isfinite(a).all():
                return False
    return True


class NonFinite(Exception):
    pass


class Scrambled(Exception):
    pass


def world_outputs(sim) -> list:
    """Every array a world hands back. ``min_distance`` is +inf, the documented minimum
    over nothing, until a human is measured (no humans, or no step yet): left out there."""
    metrics = sim.metrics()
    unmeasured = (sim.num_humans == 0) | (sim.state()["steps"] == 0)
    metrics["min_distance"] = metrics["min_distance"][~unmeasured]
    return [sim._obs, sim.state(), metrics]


def check_world(sim, rng: np.random.Generator) -> None:
    sim.reset()
    for _ in range(3):
        actions = np.clip(hostile_floats(rng, (sim.num_envs, 2), finite_only=True), -3e38, 3e38).astype(np.float32)
        _, reward, *_ = sim.step(actions)
        if not finite_everywhere(reward, *world_outputs(sim)):
            raise NonFinite("world step")


def run_case(case: int) -> tuple[str, str]:
    """One seeded case: (outcome, description)."""
    from hrlnav import BatchSim
    from hrlnav.sim import CONFIG_FIELDS
    from hrlnav.sim.orca import Simulator, compute_velocities

    rng = np.random.default_rng(case)
    kind = KINDS[case % len(KINDS)]
    names: list[str] = []
    what = kind
    try:
        if kind == "config":
            fields = list(CONFIG_FIELDS) + ["num_envs", "seed", "stream", "scene", "size", "humans", "protect"]
            chosen = rng.choice(fields, size=int(rng.integers(1, 3)), replace=False)
            args = {"scene": "circle", "num_envs": 2}
            for name in chosen:
                args[str(name)] = hostile_scalar(rng)
            if "orca_protection" in args:
                args["protect"] = args.pop("orca_protection")
            names = [str(n) for n in chosen] + ["orca_protection"]
            what = f"BatchSim(**{args!r})"
            sim = BatchSim(args.pop("scene"), args.pop("num_envs"), **args)
            check_world(sim, rng)
        elif kind in ("step", "set_subgoals", "set_subgoal_offsets", "observe"):
            b = int(rng.integers(1, 5))
            sims = [BatchSim("circle", b, protect=bool(rng.integers(2))) for _ in range(2)]
            protect = sims[0].config["orca_protection"]
            sims[1] = BatchSim("circle", b, protect=protect)
            for s in sims:
                s.reset()
            dtype = [np.float16, np.float32, np.float64][rng.integers(3)]
            values = (
                hostile_floats(rng, (b, 2)).astype(dtype)
                if dtype != np.float16
                else np.clip(hostile_floats(rng, (b, 2)), -6e4, 6e4).astype(dtype)
            )
            array = in_layout(rng, values)
            names = {
                "step": ["actions", "action"],
                "set_subgoals": ["points", "subgoal"],
                "set_subgoal_offsets": ["offsets", "subgoal"],
                "observe": ["targets", "target"],
            }[kind]
            what = f"{kind}({dtype.__name__}, flags C={array.flags.c_contiguous} F={array.flags.f_contiguous})"
            logical = np.ascontiguousarray(
                array, dtype=np.float32 if kind in ("step", "set_subgoal_offsets") else np.float64
            )
            try:
                got = getattr(sims[1], kind)(array)
            except (TypeError, ValueError, IndexError):
                # The same values in C order must be refused too.
                try:
                    getattr(sims[0], kind)(logical)
                except (TypeError, ValueError, IndexError):
                    raise
                raise Scrambled(f"{kind}: refused in one layout, accepted in C order") from None
            want = getattr(sims[0], kind)(logical)
            if kind == "observe":
                pairs = [(want[k], got[k]) for k in want]
            else:
                pairs = [(sims[0].state()[k], sims[1].state()[k]) for k in sims[0].state()]
            if not all(np.array_equal(x, y, equal_nan=True) for x, y in pairs):
                raise Scrambled(kind)
            if kind == "observe":
                if not finite_everywhere(got):
                    raise NonFinite(kind)
            else:
                _, reward, *_ = sims[1].step(np.zeros((b, 2), np.float32))
                if not finite_everywhere(reward, *world_outputs(sims[1])):
                    raise NonFinite(kind)
        elif kind == "reset":
            b = int(rng.integers(1, 4))
            sim = BatchSim("circle", b)
            pick = rng.integers(4)
            if pick == 0:
                seeds = rng.integers(0, 2**63, size=b, dtype=np.int64)
            elif pick == 1:
                seeds = np.array([hostile_scalar(rng) for _ in range(b)], dtype=object)
            elif pick == 2:
                seeds = rng.integers(-5, 5, size=b)
            else:
                seeds = in_layout(rng, rng.integers(0, 1000, size=(b, 1))).reshape(-1) if b > 1 else [3]
            names = ["seeds", "seed"]
            what = f"reset({seeds!r})"
            sim.reset(seeds)
            check_world(sim, rng)
        elif kind == "orca_simulator":
            keywords = [
                "neighbor_dist",
                "max_neighbors",
                "time_horizon",
                "time_horizon_obst",
                "radius",
                "max_speed",
                "responsibility",
                "safety_margin",
                "margin_scales_with_speed",
                "imminent_horizon",
            ]
            chosen = [str(k) for k in rng.choice(keywords, size=int(rng.integers(0, 3)), replace=False)]
            args = {k: hostile_scalar(rng) for k in chosen}
            time_step = hostile_scalar(rng) if rng.random() < 0.2 else 0.25
            names = [*chosen, "time_step", "position", "velocity", "pref_velocit"]
            sim = Simulator(time_step, **args)
            n = int(rng.integers(1, 6))
            positions, velocities = hostile_floats(rng, (n, 2)), hostile_floats(rng, (n, 2))
            what = f"Simulator({time_step!r}, **{args!r}) with {n} agents"
            for p, v in zip(positions, velocities):
                sim.add_agent(in_layout(rng, p[None])[0], v)
            sim.set_pref_velocities(in_layout(rng, hostile_floats(rng, (n, 2))))
            for _ in range(2):
                sim.step()
            if not finite_everywhere(sim.positions(), sim.velocities()):
                raise NonFinite("orca step")
        elif kind == "orca_compute":
            n = int(rng.integers(1, 6))
            arrays = [in_layout(rng, hostile_floats(rng, (n, 2))) for _ in range(3)]
            radii = np.abs(hostile_floats(rng, (n,)))
            speeds = np.abs(hostile_floats(rng, (n,)))
            names = [
                "positions",
                "velocities",
                "pref_velocities",
                "radii",
                "max_speeds",
                "radius",
                "max_speed",
                "velocity",
                "position",
                "pref_velocity",
            ]
            what = f"compute_velocities with {n} agents"
            out = compute_velocities(*arrays, radii, speeds, time_step=0.25)
            want = compute_velocities(*[np.ascontiguousarray(a) for a in arrays], radii, speeds, time_step=0.25)
            if not np.array_equal(out, want):
                raise Scrambled("compute_velocities")
            if not finite_everywhere(out):
                raise NonFinite("compute_velocities")
        else:  # coincident agents: the kd-tree's worst case
            n = int(rng.integers(1000, 60000))
            names = ["position"]
            what = f"compute_velocities with {n} coincident agents"
            zeros = np.zeros((n, 2))
            out = compute_velocities(
                zeros, zeros, zeros + [1.0, 0.0], np.full(n, 0.3), np.ones(n), time_step=0.25, max_neighbors=2
            )
            if not finite_everywhere(out):
                raise NonFinite("coincident")
    except NonFinite as e:
        return "non-finite", f"{what}: {e}"
    except Scrambled as e:
        return "scrambled", f"{what}: {e}"
    except (TypeError, ValueError, IndexError, OverflowError) as e:
        message = str(e)
        if any(n in message for n in names):
            return "named error", f"{what}: {type(e).__name__}: {message}"
        return "unnamed error", f"{what}: {type(e).__name__}: {message}"
    except BaseException as e:  # pyo3's PanicException derives from BaseException
        if type(e).__name__ == "PanicException":
            return "panic", f"{what}: {e}"
        raise
    return "ok", what


def worker() -> None:
    """Reads case numbers on stdin, answers one JSON line each."""
    for line in sys.stdin:
        outcome, detail = run_case(int(line))
        print(json.dumps([outcome, detail[:300]]), flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=46000)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds before a case counts as a hang")
    parser.add_argument("--replay", type=int, help="run one case here and print it")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--show", type=int, default=3, help="examples printed per bad outcome")
    args = parser.parse_args(argv)
    if args.worker:
        worker()
        return
    if args.replay is not None:
        print(*run_case(args.replay), sep="\n")
        return
    counts: Counter[tuple[str, str]] = Counter()
    examples: dict[str, list[str]] = {}
    child = None
    start = time.perf_counter()
    for case in range(args.first, args.first + args.cases):
        if child is None:
            child = subprocess.Popen(
                [sys.executable, __file__, "--worker"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
                bufsize=1,
            )
        assert child.stdin is not None and child.stdout is not None
        child.stdin.write(f"{case}\n")
        child.stdin.flush()
        ready, _, _ = select.select([child.stdout], [], [], args.timeout)
        line = child.stdout.readline() if ready else ""
        if line:
            outcome, detail = json.loads(line)
        else:
            outcome = "hang" if not ready else "abort"
            detail = f"case {case} ({KINDS[case % len(KINDS)]})"
            child.kill()
            child.wait()
            child = None
        counts[(KINDS[case % len(KINDS)], outcome)] += 1
        if outcome not in ("ok", "named error") and len(examples.setdefault(outcome, [])) < args.show:
            examples[outcome].append(f"case {case}: {detail}")
    if child is not None:
        child.stdin.close()
        child.wait()
    elapsed = time.perf_counter() - start
    print(f"{args.cases} cases (seeds {args.first}..{args.first + args.cases - 1}) in {elapsed:.0f} s\n")
    print("| kind | " + " | ".join(OUTCOMES) + " |")
    print("|---|" + "---|" * len(OUTCOMES))
    for kind in (*KINDS, "all"):
        row = [sum(c for (k, o), c in counts.items() if o == outcome and kind in (k, "all")) for outcome in OUTCOMES]
        print(f"| {kind} | " + " | ".join(str(v) for v in row) + " |")
    for outcome, lines in examples.items():
        print(f"\n{outcome}:")
        for line in lines:
            print(f"  {line}")


if __name__ == "__main__":
    main()
