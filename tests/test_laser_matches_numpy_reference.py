"""The Rust observation against an independent numpy one (``reference``), beam
by beam, on states reached by simulating every scene."""

import numpy as np
import pytest

from hrlnav import BatchSim
from reference import laser_scan, observation

TOLERANCE = 1e-5  # float32 output of float64 geometry


def grazing(origin, forward, centers, radius, beam: int, eps: float = 1e-6) -> bool:
    """Whether beam ``beam`` passes within ``eps`` of tangency to some disc, where
    rounding alone decides hit or miss."""
    fwd = np.asarray(forward) / np.linalg.norm(forward)
    a = np.deg2rad(beam)
    d = np.array([fwd[0] * np.cos(a) - fwd[1] * np.sin(a), fwd[0] * np.sin(a) + fwd[1] * np.cos(a)])
    rel = np.asarray(centers) - np.asarray(origin)
    perpendicular = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0])
    return bool(np.any(np.abs(perpendicular - radius) < eps))


@pytest.mark.parametrize("scene", ["squeeze", "circle", "square", "concentric"])
def test_rust_observation_equals_the_numpy_reference(scene):
    sim = BatchSim(scene, 4, seed=11)
    obs = sim.reset()
    state = sim.state()
    history = [state["human_pos"]]
    rng = np.random.default_rng(0)
    checked, grazes = 0, 0
    for step in range(30):
        for env in range(4):
            s = {k: v[env] for k, v in state.items()}
            laser, vector = observation(
                s["robot_pos"],
                s["robot_vel"],
                s["subgoal"],
                s["robot_goal"],
                [h[env] for h in history],
                s["human_vel"],
                heading=(np.cos(s["theta"]), np.sin(s["theta"])),
            )
            np.testing.assert_allclose(
                np.concatenate([obs["target"][env], obs["velocity"][env], obs["goal_distance"][env]]),
                vector,
                atol=TOLERANCE,
                err_msg=f"vector, env {env} step {step}",
            )
            bad = np.argwhere(np.abs(obs["laser"][env] - laser) > TOLERANCE)
            for channel, beam in bad:
                frame = (
                    history[max(len(history) - 6 + channel, 0)][env]
                    if channel < 6
                    else s["human_pos"] + (channel - 5) * 0.25 * s["human_vel"]
                )
                forward = s["subgoal"] - s["robot_pos"]
                assert grazing(s["robot_pos"], forward, frame, 0.3, int(beam)), (
                    f"{scene} env {env} step {step} channel {channel} beam {beam}: "
                    f"{obs['laser'][env, channel, beam]} vs {laser[channel, beam]}"
                )
                grazes += 1
            checked += laser.size
        actions = (rng.uniform(-1, 1, size=(4, 2))).astype(np.float32)
        obs, _, terminated, truncated, _ = sim.step(actions)
        if (terminated | truncated).any():
            break
        state = sim.state()
        history.append(state["human_pos"])
    assert checked > 4 * 3240 * 5
    assert grazes <= checked * 1e-4


def test_the_reference_agrees_with_itself_on_a_hand_case():
    # A disc dead ahead at 3 m reads 3 - R on beam 0 and the range behind.
    scan = laser_scan((0.0, 0.0), (0.0, 1.0), [(0.0, 3.0)], 0.3, 6.0)
    assert scan[0] == pytest.approx(2.7) and scan[180] == 6.0
