"""The crowd fields through ``BatchSim``: off by default (the golden worlds, to the
bit, with every field given at its default), bad values refused by name, and
``human_regoal`` keeping the crowd on its feet. See ``docs/worlds.md``."""

import json
import math
import pathlib

import numpy as np
import pytest

from hrlnav import BatchSim
from hrlnav.sim import CONFIG_FIELDS
from test_golden_files import make_sim, state_digest

GOLDEN = json.loads((pathlib.Path(__file__).parent / "golden" / "crowdsim_scenarios.json").read_text())
CROWD_FIELDS = ("human_v_pref_max", "human_radius_max", "standing_share", "human_regoal", "robot_seen_share")
DEFAULTS = {
    "human_v_pref_max": None,
    "human_radius_max": None,
    "standing_share": 0.0,
    "human_regoal": False,
    "robot_seen_share": 0.0,
}


def test_the_crowd_fields_reach_python_by_name():
    assert set(CROWD_FIELDS) <= set(CONFIG_FIELDS)


def digest_after(sim: BatchSim, steps: int) -> str:
    sim.reset()
    done = 0
    for _ in range(steps):
        state = sim.state()
        _, _, terminated, truncated, _ = sim.step((state["robot_goal"] - state["robot_pos"]).astype(np.float32))
        done += 1
        if terminated[0] or truncated[0]:
            break
    return state_digest(done, sim.state())


DEFAULT_CASES = [c for c in GOLDEN["cases"] if not c["overrides"]]


@pytest.mark.parametrize("case", DEFAULT_CASES, ids=[c["name"] for c in DEFAULT_CASES])
def test_every_crowd_field_at_its_default_gives_the_golden_digest(case):
    s = case["scenario"]
    sim = BatchSim(s["scene"], 1, stream=s["stream"], seed=s["seed"], size=s["size"], humans=s["humans"], **DEFAULTS)
    assert digest_after(sim, GOLDEN["steps"]) == case["after"]["digest"]


def test_the_crowd_golden_cases_differ_from_the_default_crowd():
    # Each new case pins a world its fields changed: without them the digest differs.
    crowd_cases = [c for c in GOLDEN["cases"] if set(c["overrides"]) & set(CROWD_FIELDS)]
    assert len(crowd_cases) >= 6
    for case in crowd_cases:
        plain = dict(case, overrides={k: v for k, v in case["overrides"].items() if k not in CROWD_FIELDS})
        plain["overrides"].pop("human_max_speed", None)
        assert digest_after(make_sim(plain), GOLDEN["steps"]) != case["after"]["digest"], case["name"]


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"human_v_pref_max": 0.5}, "human_v_pref_max"),
        ({"human_v_pref_max": 1.5}, "human_v_pref_max"),  # above human_max_speed (1)
        ({"human_v_pref_max": math.nan}, "human_v_pref_max"),
        ({"human_radius_max": 0.1}, "human_radius_max"),
        ({"human_radius_max": math.inf}, "human_radius_max"),
        ({"standing_share": 1.01}, "standing_share"),
        ({"standing_share": -0.5}, "standing_share"),
        ({"standing_share": math.nan}, "standing_share"),
        ({"human_regoal": 1.0}, "human_regoal"),
    ],
)
def test_bad_crowd_values_are_refused_naming_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        BatchSim("circle", 1, **overrides)


def late_mean_speed(**overrides) -> float:
    """Mean human speed over the last 10 s of 60 s of circle (5 humans, 5 seeds), the
    robot waiting; humans see it, so nobody walks into it and the episodes run on."""
    sim = BatchSim("circle", 5, seed=0, time_limit=70.0, robot_visible=True, **overrides)
    sim.reset()
    speeds = []
    for step in range(240):
        _, _, terminated, truncated, _ = sim.step(np.zeros((5, 2), dtype=np.float32))
        assert not (terminated.any() or truncated.any()), f"an episode ended at step {step}"
        if step >= 200:
            speeds.append(np.linalg.norm(sim.state()["human_vel"], axis=-1).mean())
    return float(np.mean(speeds))


def test_with_human_regoal_the_crowd_keeps_walking_and_without_it_clears():
    on, off = late_mean_speed(human_regoal=True), late_mean_speed()
    assert on > 0.5, on  # human_v_pref is 1 m/s
    assert off < 0.05, off


def test_standing_humans_keep_their_start_as_their_goal():
    sim = BatchSim("square", 4, seed=3, humans=10, standing_share=0.5)
    sim.reset()
    state = sim.state()
    at_start = np.all(state["human_goal"] == state["human_pos"], axis=-1)
    assert at_start.sum(axis=1).tolist() == [5, 5, 5, 5]


def test_state_reports_each_humans_drawn_radius():
    plain = BatchSim("circle", 2, seed=0).state()["human_radius"]
    assert plain.shape == (2, 5) and np.all(plain == 0.3)
    radii = BatchSim("circle", 3, seed=0, humans=8, human_radius_max=0.5).state()["human_radius"]
    assert radii.shape == (3, 8)
    assert np.all((radii >= 0.3) & (radii < 0.5))
    assert len(np.unique(radii)) == radii.size  # drawn per human and per episode


def test_a_robot_every_human_sees_moves_the_crowd_as_a_visible_one():
    # The responsibility is fixed, so only who sees the robot differs.
    seen = {"humans": 10, "orca_responsibility": 1.0}
    for seed in range(3):
        visible = digest_after(BatchSim("circle", 1, seed=seed, robot_visible=True, **seen), 40)
        assert digest_after(BatchSim("circle", 1, seed=seed, robot_seen_share=1.0, **seen), 40) == visible
        assert digest_after(BatchSim("circle", 1, seed=seed, robot_seen_share=0.3, **seen), 40) != visible
    with pytest.raises(ValueError, match="robot_seen_share must be 0 with robot_visible"):
        BatchSim("circle", 1, robot_visible=True, robot_seen_share=0.5)
