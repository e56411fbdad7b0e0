"""Headless rendering: rgb_array frames (shape, change), human mode on the dummy driver, the
slip arrow on the flexible plant, RecordVideo, and the ImportError without pygame."""

from __future__ import annotations

import os
import sys

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import nh_envs  # noqa: E402, F401
from nh_envs.render import SIZE, Renderer  # noqa: E402


@pytest.mark.parametrize(
    "env_id", ["nh_envs/Tracking-v0", "nh_envs/PathFollowing-v0", "nh_envs/Parking-v0"]
)
def test_rgb_array_frames_have_the_shape_and_change(env_id):
    env = gym.make(env_id, render_mode="rgb_array", duration=2.0)
    assert env.metadata["render_fps"] > 0
    env.reset(seed=3)
    f0 = env.render()
    assert f0.shape == (SIZE[1], SIZE[0], 3) and f0.dtype == np.uint8
    for _ in range(30):
        env.step(np.array([0.8, 0.4], dtype=np.float32))
    f1 = env.render()
    assert f1.shape == f0.shape
    assert np.mean(np.any(f0 != f1, axis=-1)) > 0.001  # the robot moved, the trail grew
    assert len(env.unwrapped.trail) == 31
    assert f1.std() > 5  # not a blank frame
    env.reset(seed=4)  # a new episode restarts the view and the trail
    assert len(env.unwrapped.trail) == 1
    assert env.render().shape == f0.shape
    env.close()


def test_human_mode_on_the_dummy_driver():
    env = gym.make("nh_envs/Tracking-v0", render_mode="human", duration=0.2)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(2, dtype=np.float32))
    assert env.render() is None
    env.close()


def test_slip_arrow_on_the_flexible_plant():
    env = gym.make(
        "nh_envs/Tracking-v0", render_mode="rgb_array", plant="flexible", epsilon=1e-2, duration=2.0
    )
    env.reset(seed=0)
    for _ in range(40):
        env.step(np.array([1.0, -0.2], dtype=np.float32))
    r = Renderer(env.unwrapped)
    frame = r.render("rgb_array")
    slip = r._slip(*env.unwrapped.state[:3])
    assert slip is not None and abs(slip) > 0
    orange = np.all(frame == np.array([230, 120, 0], dtype=np.uint8), axis=-1)
    assert orange.sum() > 10  # the arrow is drawn
    rigid = gym.make("nh_envs/Tracking-v0", render_mode="rgb_array")
    rigid.reset(seed=0)
    assert Renderer(rigid.unwrapped)._slip(*rigid.unwrapped.state[:3]) is None


def test_record_video_wrapper(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.make("nh_envs/Tracking-v0", render_mode="rgb_array", duration=0.5)
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path), episode_trigger=lambda i: True, disable_logger=True
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(np.zeros(2, dtype=np.float32))
        done = term or trunc
    env.close()
    assert any(p.suffix == ".mp4" for p in tmp_path.iterdir())


def test_missing_pygame_names_the_extra(monkeypatch):
    env = gym.make("nh_envs/Tracking-v0", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    monkeypatch.setitem(sys.modules, "pygame", None)
    with pytest.raises(ImportError, match=r"pip install 'nh-envs\[render\]'"):
        Renderer(env)


def test_bad_render_mode():
    env = gym.make("nh_envs/Tracking-v0", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="rgb_array"):
        Renderer(env).render("ascii")
