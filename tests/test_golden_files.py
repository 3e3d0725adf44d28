"""Python reproduces the Rust golden files bit for bit through ``hrlnav.BatchSim``.

The same file is checked by ``cargo test -p crowdsim``; see ``golden/README.md`` for
its format and the digest.
"""

import json
import pathlib

import numpy as np
import pytest

from hrlnav import BatchSim
from hrlnav.sim.batch import SCENES

GOLDEN = json.loads((pathlib.Path(__file__).parent / "golden" / "crowdsim_scenarios.json").read_text())
OUTCOMES = {"none": "running", "success": "success", "collision": "collision", "timeout": "timeout"}
KWARG_OF_FIELD = {"orca_protection": "protect"}


def fnv1a64(data: bytes) -> str:
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def state_digest(steps: int, state: dict) -> str:
    floats = [state["robot_pos"][0], state["robot_vel"][0]]
    floats += [np.concatenate([p, v]) for p, v in zip(state["human_pos"][0], state["human_vel"][0])]
    words = np.concatenate([np.array([steps], dtype="<u8"), np.concatenate(floats).astype("<f8").view("<u8")])
    return fnv1a64(words.astype("<u8").tobytes())


def observation_digest(obs: dict) -> str:
    vector = np.concatenate([obs["target"][0], obs["velocity"][0], obs["goal_distance"][0]])
    return fnv1a64(np.concatenate([obs["laser"][0].ravel(), vector]).astype("<f4").tobytes())


def make_sim(case: dict) -> BatchSim:
    s = case["scenario"]
    kwargs = {KWARG_OF_FIELD.get(k, k): v for k, v in case["overrides"].items()}
    kwargs.setdefault("size", s["size"])
    kwargs.setdefault("humans", s["humans"])
    return BatchSim(s["scene"], 1, stream=s["stream"], seed=s["seed"], **kwargs)


def _nulls(points: np.ndarray) -> list:
    return [[None if np.isnan(x) else x for x in p] for p in points.tolist()]


@pytest.mark.parametrize("case", GOLDEN["cases"], ids=[c["name"] for c in GOLDEN["cases"]])
def test_python_reproduces_the_golden_scenario(case):
    sim = make_sim(case)
    obs = sim.reset()
    state = sim.state()
    initial = case["initial"]
    # Exact equality: the same doubles, not merely close ones.
    assert state["robot_pos"][0].tolist() == initial["robot"]["position"]
    assert state["robot_goal"][0].tolist() == initial["robot"]["goal"]
    # An absent human's NaN is JSON's null.
    assert _nulls(state["human_pos"][0]) == [h["position"] for h in initial["humans"]]
    assert _nulls(state["human_goal"][0]) == [h["goal"] for h in initial["humans"]]
    assert state_digest(0, state) == initial["digest"]
    assert observation_digest(obs) == initial["observation_digest"]

    after = case["after"]
    steps, event = 0, "none"
    for _ in range(GOLDEN["steps"]):
        state = sim.state()
        action = (state["robot_goal"] - state["robot_pos"]).astype(np.float32)
        obs, _, terminated, truncated, info = sim.step(action)
        steps += 1
        event = str(info["event"][0])
        if terminated[0] or truncated[0]:
            break
    state = sim.state()
    assert steps == after["steps"]
    assert OUTCOMES[event] == after["outcome"]
    assert state["robot_pos"][0].tolist() == after["robot_position"]
    assert state_digest(steps, state) == after["digest"]
    assert observation_digest(obs) == after["observation_digest"]
    metrics = sim.metrics()
    assert metrics["energy"][0] == after["energy"] and metrics["path_length"][0] == after["path_length"]


def test_the_golden_file_covers_every_scene_and_stream():
    scenes = {c["scenario"]["scene"] for c in GOLDEN["cases"]}
    streams = {c["scenario"]["stream"] for c in GOLDEN["cases"]}
    assert scenes == set(SCENES)
    assert streams == {"train", "val", "test"}
