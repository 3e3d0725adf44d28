"""``hrlnav render``'s pieces: an episode recorded, drawn as a figure and an animation,
atomically."""

import numpy as np
import pytest

from hrlnav.baselines.orca import OrcaPolicy
from hrlnav.evaluation.render import draw_animation, draw_figure, record_episode


class FixedSubgoals(OrcaPolicy):
    """ORCA toward a sub-goal 3 m ahead and 1 m right, re-planned every option."""

    name = "fixed-subgoals"

    def begin_options(self, sim, mask):
        sim.set_subgoal_offsets(np.tile(np.array([1.0, 3.0], np.float32), (sim.num_envs, 1)), mask)


def test_a_recorded_episode_matches_the_evaluation_harness():
    from hrlnav.evaluation.evaluate import evaluate

    traj = record_episode(OrcaPolicy(), "circle", seed=4)
    report = evaluate(OrcaPolicy(), "circle", episodes=5, num_envs=1)
    assert traj.outcome == report.episodes[4].outcome
    assert traj.steps == report.episodes[4].steps
    assert traj.robot_pos.shape == (traj.steps + 1, 2) and traj.human_pos.shape[1] == 5


def test_subgoals_are_recorded_once_each():
    traj = record_episode(FixedSubgoals(), "concentric", seed=0)
    assert len(traj.subgoals) >= 2 and len(traj.subgoals) == len(traj.subgoal_times)
    assert len({tuple(g) for g in traj.subgoals}) == len(traj.subgoals)


def test_png_and_gif_are_written_whole(tmp_path):
    traj = record_episode(FixedSubgoals(), "circle", seed=3)
    draw_figure(traj, tmp_path / "ep.png")
    draw_animation(traj, tmp_path / "ep.gif")
    assert (tmp_path / "ep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from PIL import Image

    with Image.open(tmp_path / "ep.gif") as gif:
        assert gif.n_frames == traj.steps + 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.gif", "ep.png"], "no temporaries left"


def test_bad_output_paths_are_refused(tmp_path):
    traj = record_episode(OrcaPolicy(), "squeeze", seed=0)
    with pytest.raises(ValueError, match="png"):
        draw_figure(traj, tmp_path / "ep.jpg")
    with pytest.raises(ValueError, match="missing"):
        draw_animation(traj, tmp_path / "missing" / "ep.gif")


def test_each_human_is_drawn_at_its_own_radius():
    traj = record_episode(OrcaPolicy(), "circle", seed=1, human_radius_max=0.6)
    radii = traj.human_radius
    assert radii.shape == (traj.human_pos.shape[1],) and radii.min() >= 0.3 and radii.max() < 0.6
    assert len(set(radii.tolist())) > 1
