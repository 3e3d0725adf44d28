"""Static obstacles through ``BatchSim``: the obstacle scenes' walls, polygons given by
keyword, the laser and collisions seeing them, and bad polygons refused by name. The
exactness of the laser and the humans' respect for walls are pinned in Rust
(``crates/crowdsim/tests/obstacles_block_the_laser_the_humans_and_the_robot.rs``)."""

import subprocess
import sys

import numpy as np
import pytest

from hrlnav import BatchSim
from hrlnav.cli import world_pairs
from hrlnav.sim.batch import SCENES

PILLAR = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5]]


def test_the_obstacle_scenes_follow_the_papers_four():
    assert SCENES == ("squeeze", "circle", "square", "concentric", "crossing", "doorway", "pillars")


@pytest.mark.parametrize(("scene", "polygons"), [("circle", 0), ("crossing", 4), ("doorway", 2), ("pillars", 5)])
def test_each_scene_has_its_own_walls(scene, polygons):
    sim = BatchSim(scene, 2)
    assert len(sim.obstacles) == polygons
    assert all(p.shape == (4, 2) for p in sim.obstacles)
    assert sim.config["obstacles"] is None  # the scene's own


def test_a_clockwise_ring_given_by_keyword_comes_back_counter_clockwise():
    sim = BatchSim("circle", 1, obstacles=[PILLAR[::-1]])
    (polygon,) = sim.obstacles
    x, y = polygon[:, 0], polygon[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == 1.0
    assert sorted(map(tuple, polygon)) == sorted(map(tuple, PILLAR[:4]))
    assert BatchSim("doorway", 1, obstacles=[]).obstacles == []


def test_the_laser_sees_a_wall_in_every_channel():
    # No humans; the robot looks at its goal across the pillar at the centre.
    sim = BatchSim("circle", 1, humans=0, obstacles=[PILLAR])
    obs = sim.reset()
    distance = float(np.linalg.norm(sim.state()["robot_pos"][0]))
    beam0 = obs["laser"][0, :, 0]
    # Beam 0 points at the goal through the centre: it meets the pillar's near face,
    # between 0.5 and 0.5 * sqrt(2) short of the centre.
    assert np.all(beam0 == beam0[0])
    assert distance - 0.5 * np.sqrt(2) - 1e-6 <= beam0[0] <= distance - 0.5 + 1e-6
    assert np.all(obs["laser"][0, :, 180] == 6.0)  # behind the robot: nothing


def test_walking_into_a_pillar_unguarded_is_a_collision():
    sim = BatchSim("circle", 1, humans=0, protect=False, obstacles=[PILLAR])
    sim.reset()
    for _ in range(40):
        state = sim.state()
        _, _, terminated, _, info = sim.step((state["robot_goal"] - state["robot_pos"]).astype(np.float32))
        if terminated[0]:
            break
    assert info["event"][0] == "collision"
    assert np.linalg.norm(sim.state()["robot_pos"][0]) < 0.5 * np.sqrt(2) + 0.3


@pytest.mark.parametrize(
    ("obstacles", "error", "message"),
    [
        ([PILLAR[:4]], ValueError, r"obstacles\[0\]: is open: its last vertex \[-0.5, 0.5\] is not its first"),
        ([PILLAR, [[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]]], ValueError, r"obstacles\[1\]: is self-intersecting"),
        ([[[2, 2], [3, float("nan")], [3, 3], [2, 2]]], ValueError, r"obstacles\[0\]: vertex 1 must be finite"),
        ([[[2, 2], [3, 2], [2, 2]]], ValueError, r"obstacles\[0\]: needs at least 3 distinct vertices, got 2"),
        ([[1.0, 2.0, 3.0]], ValueError, r"obstacles\[0\] must have shape \(K, 2\), got \(3,\)"),
        (3.0, TypeError, r"obstacles must be a list of polygons"),
    ],
)
def test_bad_polygons_are_refused_by_name(obstacles, error, message):
    with pytest.raises(error, match=message):
        BatchSim("circle", 1, obstacles=obstacles)


def test_a_robot_walled_in_is_a_named_error():
    with pytest.raises(ValueError, match="obstacles: no robot start and goal clear of the obstacles"):
        BatchSim("circle", 1, obstacles=[[[-9, -9], [9, -9], [9, 9], [-9, 9], [-9, -9]]])


def test_the_command_line_writes_rings_as_toml_arrays():
    (ring,) = world_pairs(["obstacles=[[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5]]]"], ())[
        "obstacles"
    ]
    assert ring == PILLAR
    assert world_pairs(["human_regoal=True", "size=8", "name=hall"], ()) == {
        "human_regoal": True,
        "size": 8,
        "name": "hall",
    }


def test_the_mix_hierarchy_runs_on_an_obstacle_scene_from_the_command_line():
    out = subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", "eval", "--policy", "hrl-mix", "--scene", "doorway", "--episodes", "2"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert "doorway" in out.stdout and "success" in out.stdout
    # The report names the policy asked for, not the hierarchy its file holds.
    assert out.stdout.startswith("policy hrl-mix on doorway"), out.stdout.splitlines()[0]
