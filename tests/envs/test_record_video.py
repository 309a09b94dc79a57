"""Gymnasium's RecordVideo works on every id after a plain install (issue #20 item 4): moviepy is a dependency and
its ffmpeg is the binary imageio-ffmpeg ships, so nothing system-wide is needed."""

import os

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
import pytest

import srl_gym  # noqa: F401  (registers the ids)
from srl_gym.registration import ENVS

STEPS = 10
WIDTH, HEIGHT = 96, 64


def test_ffmpeg_is_the_bundled_binary():
    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    assert os.path.dirname(imageio_ffmpeg.__file__) in exe, f"{exe} is not the binary imageio-ffmpeg ships"


@pytest.mark.parametrize("env_id", sorted(ENVS))
def test_record_video_of_every_id(env_id, tmp_path):
    folder = tmp_path / "videos"
    env = gym.make(env_id, render_mode="rgb_array", width=WIDTH, height=HEIGHT)
    fps = env.metadata["render_fps"]
    env = gym.wrappers.RecordVideo(env, str(folder), episode_trigger=lambda episode: True, disable_logger=True)
    env.reset(seed=0)
    for _ in range(STEPS):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not (terminated or truncated), f"{env_id} ended within {STEPS} random steps"
    env.close()  # writes the video of the unfinished episode
    videos = sorted(folder.glob("*.mp4"))
    assert [v.name for v in videos] == ["rl-video-episode-0.mp4"]
    frames = iio.imread(videos[0], plugin="FFMPEG")
    assert frames.shape == (STEPS + 1, HEIGHT, WIDTH, 3)  # the reset frame and one per step
    assert frames.std() > 1.0, "a blank video"
    assert np.isclose(iio.immeta(videos[0], plugin="FFMPEG")["fps"], fps)
