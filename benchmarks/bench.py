"""Throughput benchmarks that print their numbers: ``python benchmarks/bench.py orca``.

Speed claims are checked here, never in timed unit tests: the machines are shared, so
each benchmark times its peers in the same run and reports the ratio.

``sim``: env-steps/s of ``BatchSim.step`` (full 9 x 360 observation) at batch 1, 16,
64 and 256 for circle with 5 and with 20 humans; in the same run, the same steps timed
inside Rust alone (the Python API's overhead as a ratio) and the pure-Python simulator
of ``tests/reference.py`` (built like CrowdNav's: Python loops, RVO2 through pyrvo, a
numpy laser).

``train``: where a training env-step's time goes, on the real ``Trainer`` with the
default config (16 circle worlds, torch on every core, as ``hrlnav train`` runs), a
recipe (``--config configs/fast/circle-hrl.toml``; torch still on every core unless
``--threads``), or ``--set``'s changes to either (``--set batch_size=512 --set
updates_per_step=0.0625``: a larger batch less often): the simulator step alone,
collecting (simulator, actor inference with exploration, replay bookkeeping), one
low-level update and one high-level update (past the first target copy, so its actor
learns as it does for most of a run); then the env-steps/s these imply at the
configured update rates. Each part is timed in three rounds (``--rounds``) and the table
shows the medians, with the rounds' range of env-steps/s: on this shared machine the
same command moves by 10-30 % from one minute to the next.

``lookahead``: the value-based baselines' evaluation (CADRL, LSTM-RL, SARL choosing among
81 actions by a one-step lookahead) at batch 64 in circle with 5 humans: real env-steps/s
of ``ValuePolicy.act`` plus the world's step, where the time goes, and in the same run
CrowdNav's way (one network call per action per env) and the ceiling this CPU's matrix
products put on the networks (their multiply-adds per env-step against a measured GEMM).

``sb3``: env-steps/s at batch 64 in circle with 5 humans and random actions of
``BatchSim.step`` (raw) against the Stable-Baselines3 ``VecEnv`` over it
(``NavSB3VecEnv``), and for context Gymnasium's ``make_vec`` (``NavVectorEnv``, its
vector entry point), Gymnasium's ``SyncVectorEnv`` and SB3's ``DummyVecEnv`` of 64
``NavEnv``s; each as a ratio to the raw ``BatchSim``, in interleaved rounds.

``orca``: whole circle crossings with N agents (N = 5, 50, 500, 2000), hrlnav's
``Simulator.step`` against RVO2's ``do_step`` through the pyrvo wheel, same scene, same
parameters, single thread. Prints agent-steps per second for both and their ratio.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from hrlnav import _sim
from hrlnav.devices import DEVICES
from hrlnav.sim import BatchSim
from hrlnav.sim.orca import Simulator

ORCA_PARAMS = dict(
    neighbor_dist=10.0, max_neighbors=10, time_horizon=5.0, time_horizon_obst=5.0, radius=0.3, max_speed=1.0
)
TIME_STEP = 0.25


def circle_scene(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Starts on a circle with 1 m of arc per agent (at least 4 m radius) and goals at
    the antipodes, so the whole crowd meets in the middle."""
    radius = max(n / (2 * math.pi), 4.0)
    angles = 2 * math.pi * np.arange(n) / n
    starts = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return starts, -starts


def preferred_velocities(positions: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """1 m/s toward the goal, slowing inside the last metre."""
    to_goal = goals - positions
    dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
    return np.where(dist > 1.0, to_goal / np.maximum(dist, 1e-12), to_goal)


class _Hrlnav:
    def __init__(self, starts: np.ndarray):
        self.sim = Simulator(TIME_STEP, **ORCA_PARAMS)
        for p in starts:
            self.sim.add_agent(p)

    def positions(self) -> np.ndarray:
        return self.sim.positions()

    def set_prefs(self, prefs: np.ndarray) -> None:
        self.sim.set_pref_velocities(prefs)

    def step(self) -> None:
        self.sim.step()


class _Rvo2:
    def __init__(self, starts: np.ndarray):
        import pyrvo

        p = ORCA_PARAMS
        self.sim = pyrvo.RVOSimulator(
            TIME_STEP,
            p["neighbor_dist"],
            p["max_neighbors"],
            p["time_horizon"],
            p["time_horizon_obst"],
            p["radius"],
            p["max_speed"],
        )
        for s in starts:
            self.sim.add_agent(tuple(s))

    def positions(self) -> np.ndarray:
        return np.array([self.sim.get_agent_position(i).to_tuple() for i in range(self.sim.get_num_agents())])

    def set_prefs(self, prefs: np.ndarray) -> None:
        for i, v in enumerate(prefs):
            self.sim.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))

    def step(self) -> None:
        self.sim.do_step()


def agent_steps_per_second(make, n: int, min_seconds: float) -> float:
    """Runs whole crossings (to 1.5x the diameter's walking time) until ``step`` alone
    has taken ``min_seconds``. Setting preferred velocities and reading positions is not
    timed: pyrvo needs a Python call per agent for those, which would swamp RVO2."""
    starts, goals = circle_scene(n)
    steps_per_crossing = int(1.5 * 2 * np.linalg.norm(starts[0]) / ORCA_PARAMS["max_speed"] / TIME_STEP)
    timed, steps = 0.0, 0
    while timed < min_seconds:
        sim = make(starts)
        for _ in range(steps_per_crossing):
            sim.set_prefs(preferred_velocities(sim.positions(), goals))
            t0 = time.perf_counter()
            sim.step()
            timed += time.perf_counter() - t0
            steps += 1
    return n * steps / timed


def bench_orca(sizes: list[int], min_seconds: float) -> list[dict]:
    """Returns one row per N and prints the table."""
    print(f"ORCA circle crossing, dt={TIME_STEP}, one thread, >= {min_seconds:.1f} s per cell")
    print(f"{'N':>6} {'hrlnav agent-steps/s':>22} {'RVO2 (pyrvo) agent-steps/s':>28} {'ratio':>7}")
    rows = []
    for n in sizes:
        ours = agent_steps_per_second(_Hrlnav, n, min_seconds)
        theirs = agent_steps_per_second(_Rvo2, n, min_seconds)
        rows.append(dict(n=n, hrlnav=ours, rvo2=theirs, ratio=ours / theirs))
        print(f"{n:>6} {ours:>22,.0f} {theirs:>28,.0f} {ours / theirs:>6.2f}x", flush=True)
    return rows


def action_cycle(num_envs: int, length: int = 64, seed: int = 0) -> np.ndarray:
    """A fixed cycle of world-frame actions, (length, B, 2) float32, uniform in the unit
    disc: the same for every simulator timed, so they do the same work."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi, size=(length, num_envs))
    speed = np.sqrt(rng.uniform(0, 1, size=(length, num_envs)))
    return (speed[..., None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)).astype(np.float32)


def python_api_rate(scene: str, humans: int, num_envs: int, min_seconds: float) -> tuple[float, int]:
    """(env-steps/s, steps) of ``BatchSim.step`` with the action cycle."""
    actions = action_cycle(num_envs)
    sim = BatchSim(scene, num_envs, humans=humans)
    sim.reset()
    for a in actions[:8]:  # warm up
        sim.step(a)
    steps, start = 0, time.perf_counter()
    while True:
        for a in actions:
            sim.step(a)
        steps += len(actions)
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return num_envs * steps / elapsed, steps


def rust_rate(scene: str, humans: int, num_envs: int, steps: int) -> float:
    """env-steps/s of the same steps timed inside Rust (no Python per step)."""
    actions = action_cycle(num_envs)
    seconds = _sim.time_rust_steps(scene, actions, steps, overrides={"humans": humans})
    return num_envs * steps / seconds


def reference_rate(humans: int, min_seconds: float) -> float:
    """steps/s of the pure-Python reference world (one env) with the action cycle."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the reference lives with the tests
    from reference import ReferenceWorld

    actions = action_cycle(1)[:, 0]
    world = ReferenceWorld("circle", humans=humans, seed=0)
    steps, episode, start = 0, 0, time.perf_counter()
    while True:
        _, _, _, done, _ = world.step(actions[steps % len(actions)])
        steps += 1
        if done:
            episode += 1
            world.reset(episode)
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return steps / elapsed


def bench_sim(batches: list[int], humans_list: list[int], min_seconds: float) -> list[dict]:
    """Returns one row per (humans, B) and prints the table."""
    print(f"BatchSim.step, circle, full 9x360 observation, one thread, >= {min_seconds:.1f} s per cell")
    print(
        f"{'humans':>6} {'B':>4} {'Python API env-steps/s':>23} {'Rust alone':>12} {'API/Rust':>9} "
        f"{'pure Python':>12} {'API/pure Python':>16}"
    )
    rows = []
    for humans in humans_list:
        reference = reference_rate(humans, min_seconds)
        for b in batches:
            api, steps = python_api_rate("circle", humans, b, min_seconds)
            rust = rust_rate("circle", humans, b, steps)
            rows.append(dict(humans=humans, batch=b, api=api, rust=rust, reference=reference))
            print(
                f"{humans:>6} {b:>4} {api:>23,.0f} {rust:>12,.0f} {api / rust:>8.0%} {reference:>12,.0f} "
                f"{api / reference:>15,.0f}x",
                flush=True,
            )
    return rows


def mean_seconds(fn, min_seconds: float) -> float:
    fn()  # warm up
    calls, start = 0, time.perf_counter()
    while True:
        fn()
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return elapsed / calls


def setting(text: str) -> str:
    """A ``--set`` argument: ``name=value``."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return text


def bench_train(
    scene: str | None,
    threads: int,
    min_seconds: float,
    settings: Sequence[str] = (),
    recipe: Path | None = None,
    rounds: int = 1,
    device: str = "cpu",
) -> dict:
    """Times the parts of a training step in ``rounds`` rounds; returns each part's median
    in seconds and prints the table. ``recipe``: a config file to start from instead of
    the defaults (its scene unless ``scene`` is given; the bench's ``threads`` either way);
    ``settings``: ``name=value`` changes to it, as ``hrlnav train``'s flags take them;
    ``device``: where torch runs, as ``hrlnav train --device`` (CUDA's queue is drained
    after every timed call, so a part's time is its own)."""
    import tempfile

    import torch

    from hrlnav.hrl.config import TrainConfig
    from hrlnav.hrl.trainer import Trainer

    if rounds < 1:
        raise ValueError(f"rounds must be >= 1, got {rounds}")
    base = TrainConfig.from_toml(recipe) if recipe else TrainConfig()
    changes = dict(setting.split("=", 1) for setting in settings)
    if scene is not None or recipe is None:
        changes["world.scene"] = scene or "circle"
    config = base.updated({"run.torch_threads": threads, **changes}, "bench --set")
    scene = config.world.scene
    with tempfile.TemporaryDirectory() as out:
        trainer = Trainer(config, Path(out), device=device)
        threads = trainer.config.run.torch_threads  # 0 resolved
        drained = torch.cuda.synchronize if trainer.device.type == "cuda" else lambda: None

        def timed(part: Callable[[], object]) -> float:
            return mean_seconds(lambda: (part(), drained()), min_seconds)

        options = 0
        while len(trainer.replay) < config.low.learning_starts or len(trainer.high_replay) < config.high.batch_size:
            options += trainer.collect_step()
        options_per_step = options / max(trainer.env_steps, 1)
        # Past the first target copy the high actor learns too, as it does for the rest
        # of a run: an update then costs about twice what it did before.
        while trainer.high_updates < config.high.target_every:
            trainer.update_high()
        actions = np.zeros((config.run.num_envs, 2), np.float32)
        parts: list[dict[str, float]] = []  # each round's seconds per env-step, by part
        updates: list[tuple[float, float]] = []  # each round's low- and high-level update
        for _ in range(rounds):
            collect = timed(trainer.collect_step)
            sim = timed(lambda: trainer.sim.step(actions, local=True))
            low = timed(trainer.update_low)
            high = timed(trainer.update_high)
            updates.append((low, high))
            parts.append(
                {
                    "simulator": sim / config.run.num_envs,
                    "inference and bookkeeping": (collect - sim) / config.run.num_envs,
                    "low-level updates": low * config.low.updates_per_step,
                    "high-level updates": high * config.high.updates_per_option * options_per_step,
                }
            )
    per_step = {name: float(np.median([p[name] for p in parts])) for name in parts[0]}
    low, high = (float(np.median(u)) for u in zip(*updates))
    total = sum(per_step.values())
    round_rates = sorted(1 / sum(p.values()) for p in parts)
    print(
        f"training step costs, {scene}, {config.run.num_envs} worlds, {trainer.device.type}, torch threads {threads} "
        f"(torch {torch.__version__}), >= {min_seconds:.1f} s per part"
        + (f", median of {rounds} rounds" if rounds > 1 else "")
        + (f", {recipe}" if recipe else "")
        + (f", {' '.join(settings)}" if settings else "")
    )
    print(
        f"  one low-level update (batch {config.low.batch_size}): {low * 1e3:.1f} ms, "
        f"{config.low.updates_per_step} per env-step"
    )
    print(
        f"  one high-level update (batch {config.high.batch_size}): {high * 1e3:.1f} ms, "
        f"{config.high.updates_per_option * options_per_step:.3f} per env-step"
    )
    print(f"{'part':>28} {'ms per env-step':>16} {'share':>7}")
    for name, seconds in per_step.items():
        print(f"{name:>28} {seconds * 1e3:>16.3f} {seconds / total:>6.1%}")
    spread = f" (rounds: {round_rates[0]:,.0f}-{round_rates[-1]:,.0f})" if rounds > 1 else ""
    print(f"{'total':>28} {total * 1e3:>16.3f}  -> {1 / total:,.0f} env-steps/s{spread}")
    return per_step


def multiply_adds(net, humans: int) -> int:
    """The multiply-adds of one value-network call on one state of ``humans`` humans:
    per-human layers once per human, the rest once (LSTM: four gates of input and
    hidden per human)."""
    import torch

    from hrlnav.baselines.value.nets import LSTMRL, SARL

    def linear(module) -> int:
        return sum(m.in_features * m.out_features for m in module.modules() if isinstance(m, torch.nn.Linear))

    if isinstance(net, SARL):
        return humans * (linear(net.embed) + linear(net.feature) + linear(net.attention)) + linear(net.value)
    if isinstance(net, LSTMRL):
        lstm = 4 * (net.lstm.input_size + net.lstm.hidden_size) * net.lstm.hidden_size
        return humans * (linear(net.embed) + lstm) + linear(net.value)
    return humans * linear(net)


def gemm_rate(min_seconds: float) -> float:
    """Multiply-adds per second of one float32 matrix product shaped as the networks'
    widest layer at batch 64 (25,920 human rows x 150 -> 100), on one thread."""
    import torch

    a, b = torch.randn(25_920, 150), torch.randn(150, 100)
    return 25_920 * 150 * 100 / mean_seconds(lambda: a @ b, min_seconds)


def time_value_method(name: str, net, num_envs: int, humans: int, rate: float, min_seconds: float) -> dict:
    """One value-based baseline's evaluation step, timed whole and by part."""
    import torch

    from hrlnav.baselines.value.joint_state import ACTIONS, Crowd, holonomic_actions, rotated_joint_state
    from hrlnav.baselines.value.lookahead import CrowdNavReward, lookahead, values
    from hrlnav.baselines.value.policy import ValuePolicy

    policy = ValuePolicy(net, name)
    sim = BatchSim("circle", num_envs, humans=humans, protect=False, stream="test")
    obs = sim.reset()
    whole = mean_seconds(lambda: sim.step(policy.act(sim, obs), local=True), min_seconds)
    crowd = Crowd.of_sim(sim)
    actions = holonomic_actions(1.0)

    def geometry():
        _, after = lookahead(crowd, actions, 0.25, CrowdNavReward())
        return rotated_joint_state(after).reshape(num_envs * ACTIONS, humans, -1)

    joint = geometry()
    network = mean_seconds(lambda: values(net, joint), min_seconds)
    geometry_s = mean_seconds(geometry, min_seconds)
    still = np.zeros((num_envs, 2), np.float32)
    world = mean_seconds(lambda: sim.step(still), min_seconds)
    one_env = joint[:ACTIONS]

    @torch.no_grad()
    def crowdnav_env_step():  # CrowdNav's predict: a network call per action
        for a in range(ACTIONS):
            net(one_env[a : a + 1])

    flops = 2 * ACTIONS * multiply_adds(net, humans)
    return {
        "method": name,
        "env_steps_per_s": num_envs / whole,
        "network_share": network / whole,
        "lookahead_share": geometry_s / whole,
        "world_share": world / whole,
        "crowdnav_env_steps_per_s": 1 / mean_seconds(crowdnav_env_step, min_seconds),
        "mflop_per_env_step": flops / 1e6,
        "ceiling": 2 * rate / flops,
    }


def bench_lookahead(num_envs: int, humans: int, min_seconds: float) -> list[dict]:
    """Times each value-based baseline's evaluation step; prints the table."""
    import torch

    from hrlnav.baselines.value.joint_state import ACTIONS
    from hrlnav.baselines.value.nets import NETWORKS

    torch.set_num_threads(1)
    torch.manual_seed(0)
    rate = gemm_rate(min_seconds)
    print(
        f"value-based evaluation, circle, {humans} humans, batch {num_envs}, {ACTIONS} actions, one torch "
        f"thread (torch {torch.__version__}); GEMM here: {2 * rate / 1e9:.1f} GFLOP/s"
    )
    print(
        f"{'method':>8} {'env-steps/s':>12} {'network':>8} {'lookahead':>10} {'world':>6} "
        f"{'CrowdNav way':>13} {'speed-up':>9} {'MFLOP/step':>11} {'ceiling':>8}"
    )
    rows = []
    for name, kind in NETWORKS.items():
        row = time_value_method(name, kind().eval(), num_envs, humans, rate, min_seconds)
        rows.append(row)
        print(
            f"{name:>8} {row['env_steps_per_s']:>12,.0f} {row['network_share']:>8.0%} {row['lookahead_share']:>10.0%} "
            f"{row['world_share']:>6.0%} {row['crowdnav_env_steps_per_s']:>13,.0f} "
            f"{row['env_steps_per_s'] / row['crowdnav_env_steps_per_s']:>8.1f}x "
            f"{row['mflop_per_env_step']:>11.1f} {row['ceiling']:>8,.0f}",
            flush=True,
        )
    print("ceiling: env-steps/s if the networks' multiply-adds ran at the GEMM's rate and nothing else took time")
    return rows


def calls_per_second(step, actions: np.ndarray, min_seconds: float) -> float:
    """Calls of ``step`` per second over the action cycle, after 8 warm-up calls."""
    for a in actions[:8]:
        step(a)
    calls, start = 0, time.perf_counter()
    while True:
        for a in actions:
            step(a)
        calls += len(actions)
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return calls / elapsed


def sb3_steppers(num_envs: int, humans: int) -> dict:
    """One ``step(actions)`` per way of stepping ``num_envs`` circle worlds, each reset
    and taking (B, 2) local-frame actions."""
    import gymnasium as gym
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from hrlnav.sim.sb3 import NavSB3VecEnv

    sim = BatchSim("circle", num_envs, humans=humans)
    sim.reset()
    ours = NavSB3VecEnv("circle", num_envs, humans=humans)
    ours.reset()
    vector = gym.make_vec("hrlnav/Circle-v0", num_envs, vectorization_mode="vector_entry_point", humans=humans)
    vector.reset(seed=0)
    sync = gym.make_vec("hrlnav/Circle-v0", num_envs, vectorization_mode="sync", vector_kwargs={}, humans=humans)
    sync.reset(seed=0)
    # What SB3 builds from an env id (PPO("MultiInputPolicy", "hrlnav/Circle-v0")): Monitor, then DummyVecEnv.
    dummy = DummyVecEnv([lambda: Monitor(gym.make("hrlnav/Circle-v0", humans=humans)) for _ in range(num_envs)])
    dummy.seed(0)
    dummy.reset()
    return {
        "BatchSim.step (raw)": lambda a: sim.step(a, local=True),
        "NavSB3VecEnv.step (SB3 VecEnv)": ours.step,
        "gymnasium make_vec (NavVectorEnv)": vector.step,
        "gymnasium SyncVectorEnv of NavEnv": sync.step,
        "SB3 DummyVecEnv of NavEnv": dummy.step,
    }


def bench_sb3(num_envs: int, humans: int, min_seconds: float, rounds: int) -> dict[str, float]:
    """Returns each stepper's median env-steps/s over ``rounds`` interleaved rounds and
    prints the table."""
    import stable_baselines3

    steppers = sb3_steppers(num_envs, humans)
    actions = action_cycle(num_envs)
    rates: dict[str, list[float]] = {name: [] for name in steppers}
    for _ in range(rounds):
        for name, step in steppers.items():
            rates[name].append(num_envs * calls_per_second(step, actions, min_seconds))
    medians = {name: float(np.median(r)) for name, r in rates.items()}
    raw = medians["BatchSim.step (raw)"]
    print(
        f"env-steps/s, circle, {humans} humans, {num_envs} envs, random actions, full 9x360 observation; "
        f"median of {rounds} interleaved rounds of >= {min_seconds:.1f} s (stable-baselines3 "
        f"{stable_baselines3.__version__})"
    )
    print(f"{'stepper':>34} {'env-steps/s':>12} {'of BatchSim':>12}")
    for name, rate in medians.items():
        print(f"{name:>34} {rate:>12,.0f} {rate / raw:>11.0%}", flush=True)
    return medians


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python benchmarks/bench.py", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="which", required=True)
    orca = sub.add_parser("orca", help="hrlnav ORCA vs RVO2 (pyrvo), agent-steps/s")
    orca.add_argument("--sizes", type=int, nargs="+", default=[5, 50, 500, 2000])
    orca.add_argument("--seconds", type=float, default=2.0, help="minimum timed seconds per cell")
    sim = sub.add_parser("sim", help="BatchSim vs Rust alone vs a pure-Python simulator, env-steps/s")
    sim.add_argument("--batches", type=int, nargs="+", default=[1, 16, 64, 256])
    sim.add_argument("--humans", type=int, nargs="+", default=[5, 20])
    sim.add_argument("--seconds", type=float, default=2.0, help="minimum timed seconds per cell")
    tr = sub.add_parser("train", help="where a training env-step's time goes")
    tr.add_argument("--scene", help="the scene (default: the recipe's, else circle)")
    tr.add_argument("--config", type=Path, metavar="TOML", help="a training recipe to time instead of the defaults")
    tr.add_argument(
        "--threads", type=int, default=0, help="torch threads (0, the trainer's default: every core it may use)"
    )
    tr.add_argument("--seconds", type=float, default=2.0, help="minimum timed seconds per part")
    tr.add_argument("--rounds", type=int, default=3, help="rounds of every part; the table shows medians")
    tr.add_argument(
        "--device", choices=DEVICES, default="cpu", help="where torch runs (auto: cuda when present; default: cpu)"
    )
    tr.add_argument(
        "--set", type=setting, action="append", default=[], metavar="NAME=VALUE", help="a config change (repeatable)"
    )
    la = sub.add_parser("lookahead", help="CADRL, LSTM-RL and SARL evaluation, env-steps/s, and its bounds")
    la.add_argument("--envs", type=int, default=64)
    la.add_argument("--humans", type=int, default=5)
    la.add_argument("--seconds", type=float, default=2.0, help="minimum timed seconds per part")
    sb = sub.add_parser("sb3", help="the SB3 VecEnv over BatchSim vs BatchSim itself, env-steps/s")
    sb.add_argument("--envs", type=int, default=64)
    sb.add_argument("--humans", type=int, default=5)
    sb.add_argument("--seconds", type=float, default=2.0, help="minimum timed seconds per cell and round")
    sb.add_argument("--rounds", type=int, default=3, help="interleaved rounds; the table shows medians")
    args = parser.parse_args(argv)
    if args.which == "lookahead":
        bench_lookahead(args.envs, args.humans, args.seconds)
    elif args.which == "train":
        bench_train(args.scene, args.threads, args.seconds, args.set, args.config, args.rounds, args.device)
    elif args.which == "orca":
        bench_orca(args.sizes, args.seconds)
    elif args.which == "sim":
        bench_sim(args.batches, args.humans, args.seconds)
    elif args.which == "sb3":
        bench_sb3(args.envs, args.humans, args.seconds, args.rounds)


if __name__ == "__main__":
    main()
