"""``NavEnv``'s render modes: ``rgb_array`` frames, ``render_fps``, ``RecordVideo`` end to
end, and ``human`` refusing where there is no display."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.passive_env_checker import env_render_passive_checker
from gymnasium.wrappers import RecordVideo

import hrlnav  # noqa: F401  (registers the ids)
from hrlnav.sim.draw import FRAME_SIZE, ROBOT_COLOUR
from hrlnav.sim.envs import NavEnv

FORWARD = np.array([0.0, 1.0], np.float32)


def robot_pixels(frame: np.ndarray) -> np.ndarray:
    """Where the frame is the robot's red: (rows, cols)."""
    red = np.array([int(ROBOT_COLOUR[i : i + 2], 16) for i in (1, 3, 5)])
    return np.argwhere(np.abs(frame.astype(int) - red).sum(axis=2) < 30)


def test_rgb_array_frames_show_the_robot_moving_and_pass_gymnasiums_render_check():
    env = gym.make("hrlnav/Square-v0", render_mode="rgb_array", humans=2)
    env.reset(seed=5)
    assert env_render_passive_checker(env) is not None
    first = env.render()
    width, height = FRAME_SIZE
    assert first.shape == (height, width, 3) and first.dtype == np.uint8
    for _ in range(8):
        env.step(FORWARD)
    later = env.render()
    assert not np.array_equal(first, later)
    # The red disc and trail: more red after 2 s of walking (the trail), and the red's
    # centre moved.
    a, b = robot_pixels(first), robot_pixels(later)
    assert len(a) > 50 and len(b) > len(a)
    assert np.linalg.norm(a.mean(axis=0) - b.mean(axis=0)) > 5
    env.close()


def test_render_fps_is_one_frame_per_time_step():
    assert NavEnv.metadata["render_fps"] == 4
    assert gym.make("hrlnav/Circle-v0", render_mode="rgb_array").metadata["render_fps"] == 4
    assert NavEnv("circle", render_mode="rgb_array", dt=0.125).metadata["render_fps"] == 8
    assert NavEnv.metadata["render_fps"] == 4, "an instance's dt does not change the class's"


def test_record_video_writes_every_step_of_an_episode(tmp_path):
    import imageio.v2 as imageio

    env = RecordVideo(
        gym.make("hrlnav/Square-v0", render_mode="rgb_array", humans=0),
        str(tmp_path / "videos"),
        episode_trigger=lambda e: True,
    )
    env.reset(seed=3)
    steps = 0
    while True:
        _, _, terminated, truncated, _ = env.step(FORWARD)
        steps += 1
        if terminated or truncated:
            break
    env.close()
    videos = sorted((tmp_path / "videos").glob("*"))
    assert [v.name for v in videos] == ["rl-video-episode-0.mp4"]
    with imageio.get_reader(videos[0], format="FFMPEG") as video:
        assert video.get_meta_data()["fps"] == 4
        assert video.get_meta_data()["size"] == FRAME_SIZE
        assert video.count_frames() == steps + 1, "the reset's frame and one per step"


def test_an_unknown_render_mode_is_named():
    with pytest.raises(ValueError, match="'ansi'"):
        NavEnv("circle", render_mode="ansi")


def test_render_before_reset_says_so():
    with pytest.raises(ValueError, match="reset"):
        NavEnv("circle", render_mode="rgb_array").render()


def test_human_mode_without_a_display_fails_at_construction_naming_it(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    with pytest.raises(RuntimeError, match="DISPLAY"):
        gym.make("hrlnav/Circle-v0", render_mode="human")
