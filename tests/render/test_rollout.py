"""The rollout and its encoding (acg_core.session.render), on the toy point mass: frames, seeds,
caps, the GIF/MP4 bytes, and the refusals when a simulator or learner cannot."""

from __future__ import annotations

import importlib.util
import io
import json
from typing import Any

import imageio.v3 as iio
import numpy as np
import pytest
from acg_toy import ToyLearner, ToyParametriser, ToySimulator

from acg_core.errors import ConfigError
from acg_core.interfaces import EnvFactory, Learner
from acg_core.session.render import MAX_FPS, RenderError, Watch, encode, rollout, video_format
from acg_core.task import Task
from acg_core.testing.envs import PointMassEnv

TASK = Task.of({"x": 1.0})


def _watch(tmp_path, simulator=None, learner=None, seed: int = 0) -> Watch:
    policy = tmp_path / "p.toy.json"
    policy.write_text(json.dumps({"learner": "toy", "task": TASK.params}))
    physics = ToyParametriser(low=0.0, high=4.0).physics(TASK)
    return Watch(
        learner=learner or ToyLearner(),
        make_env=EnvFactory(simulator or ToySimulator(max_steps=50), TASK, physics, "toy"),
        policy=str(policy),
        trained_on=TASK,
        seed=seed,
    )


def test_one_episode_gives_a_frame_per_step_and_its_return(tmp_path):
    r = rollout(_watch(tmp_path))
    assert len(r.frames) == 51 and r.steps == 50  # the reset's frame and one per step
    assert r.frames[0].shape == (32, 64, 3) and r.frames[0].dtype == np.uint8
    assert r.size == (64, 32) and r.fps == 20 and not r.capped
    assert len(r.returns) == 1 and 0 < r.returns[0] <= 50


def test_the_rollout_is_seeded_from_the_run_seed(tmp_path):
    a, b = rollout(_watch(tmp_path, seed=3)), rollout(_watch(tmp_path, seed=3))
    assert all(np.array_equal(x, y) for x, y in zip(a.frames, b.frames, strict=True))
    assert rollout(_watch(tmp_path, seed=4)).returns != a.returns  # another start state
    two = rollout(_watch(tmp_path, seed=3), episodes=2)
    assert len(two.returns) == 2 and two.returns[0] == a.returns[0] and two.steps == 100
    assert two.returns[1] != two.returns[0]  # episode 2 has its own seed


def test_max_frames_caps_the_rollout(tmp_path):
    r = rollout(_watch(tmp_path), episodes=3, max_frames=10)
    assert len(r.frames) == 10 and r.capped and len(r.returns) == 1


class _FastEnv(PointMassEnv):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 61}  # noqa: RUF012


class _FastSimulator(ToySimulator):
    def make_env(self, physics, *, render_mode=None):
        return _FastEnv(mass=1.0, max_steps=60, render_mode=render_mode)


def test_fast_envs_keep_every_kth_frame_so_a_gif_runs_in_real_time(tmp_path):
    r = rollout(_watch(tmp_path, simulator=_FastSimulator()))
    assert r.fps == pytest.approx(61 / 3) and r.fps <= MAX_FPS
    assert len(r.frames) == 21  # steps 0, 3, ..., 60
    slow = rollout(_watch(tmp_path, simulator=_FastSimulator()), max_fps=10)
    assert slow.fps == pytest.approx(61 / 7) and len(slow.frames) == 9


def _distinct(frames) -> list[np.ndarray]:
    """The frames without consecutive repeats: a GIF writes a repeated frame once, with the
    summed delay."""
    out: list[np.ndarray] = []
    for f in frames:
        if not out or not np.array_equal(out[-1], f):
            out.append(f)
    return out


def _gif_milliseconds(data: bytes) -> int:
    from PIL import Image, ImageSequence

    with Image.open(io.BytesIO(data)) as im:
        assert im.info["loop"] == 0  # loops
        return sum(frame.info["duration"] for frame in ImageSequence.Iterator(im))


def test_gif_decodes_to_the_frames_in_real_time(tmp_path):
    r = rollout(_watch(tmp_path))
    data = encode(r, "gif")
    frames = iio.imread(data, index=None, extension=".gif")
    expected = _distinct(r.frames)
    assert 1 < len(expected) < 51  # the toy mass comes to rest: repeats at the end
    assert frames.shape == (len(expected), 32, 64, 3)
    assert all(np.array_equal(a, b) for a, b in zip(frames, expected, strict=True))
    assert _gif_milliseconds(data) == 51 * 50  # 51 frames at 20 fps
    small = iio.imread(encode(r, "gif", width=32, colors=8), index=None, extension=".gif")
    assert small.shape[1:3] == (16, 32)


@pytest.mark.skipif(
    importlib.util.find_spec("imageio_ffmpeg") is None, reason="imageio-ffmpeg (acg[video])"
)
def test_mp4_decodes_with_its_frames(tmp_path):
    r = rollout(_watch(tmp_path))
    path = tmp_path / "a.mp4"
    path.write_bytes(encode(r, "mp4"))
    frames = _read_mp4(path)
    assert frames.shape[0] == 51 and frames.shape[1:3] == (32, 64)


def _read_mp4(path) -> np.ndarray:
    import imageio.v2 as imageio

    with imageio.get_reader(path, format="FFMPEG") as reader:
        return np.stack([frame for frame in reader.iter_data()])


def test_video_format_by_suffix(monkeypatch):
    assert video_format("a.gif") == "gif" and video_format("A.GIF") == "gif"
    with pytest.raises(ConfigError, match=r"--out = 'a\.webm'.*FILE\.gif, FILE\.mp4"):
        video_format("a.webm")
    real = importlib.util.find_spec

    def no_ffmpeg(name: str, *args: Any) -> Any:
        return None if name == "imageio_ffmpeg" else real(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", no_ffmpeg)
    with pytest.raises(ConfigError, match=r"acg\[video\]"):
        video_format("a.mp4")


class _Blind(ToySimulator):
    renders = False


class _NoPolicy(Learner):
    def learn(self, spec, make_env, context):  # pragma: no cover - never called
        raise AssertionError


class _NoFrames(ToySimulator):
    def make_env(self, physics, *, render_mode=None):
        return PointMassEnv(render_mode=None)  # ignores the render mode: render() gives None


def test_a_simulator_that_cannot_render_is_refused(tmp_path):
    with pytest.raises(RenderError, match="cannot render"):
        rollout(_watch(tmp_path, simulator=_Blind()))
    with pytest.raises(RenderError, match="rendered no RGB frame"):
        rollout(_watch(tmp_path, simulator=_NoFrames()))


def test_a_learner_that_cannot_act_is_refused(tmp_path):
    assert ToyLearner().acts and not _NoPolicy().acts
    with pytest.raises(RenderError, match=r"offers no\s+Learner\.policy"):
        rollout(_watch(tmp_path, learner=_NoPolicy()))


def test_a_policy_of_another_task_is_refused(tmp_path):
    watch = _watch(tmp_path)
    (tmp_path / "p.toy.json").write_text(json.dumps({"task": {"x": 3.0}}))
    with pytest.raises(RenderError, match="cannot be loaded to act"):
        rollout(watch)
