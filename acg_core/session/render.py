"""Watch a stored policy: roll it out with ``render_mode="rgb_array"`` and encode the frames as
a GIF or an MP4 (``acg render``, the HTML report's GIFs).

The engine knows only the interfaces: the simulator builds the environment
(:attr:`~acg_core.interfaces.Simulator.renders`) and the learner loads the policy file to act
(:meth:`~acg_core.interfaces.Learner.policy`). The rollout is seeded from the run seed:
episode ``e`` is reset with ``derive_seed(run seed, "render", task label, e)`` and the actions
are deterministic, so the same directory gives the same frames (on the same machine).

GIF frame delays are whole centiseconds and browsers slow anything under 2 cs down to 10 cs,
so frames are kept every ``stride`` steps such that the GIF runs at no more than
:data:`MAX_FPS` frames a second, in real time.
"""

from __future__ import annotations

import importlib.util
import io
import math
import pickle
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from acg_core.errors import AcgError, ConfigError
from acg_core.interfaces import AttemptSpec, EnvFactory, Learner, Policy
from acg_core.seeding import derive_seed
from acg_core.task import Task

__all__ = [
    "FORMATS",
    "MAX_FPS",
    "Progress",
    "RenderError",
    "Rollout",
    "Watch",
    "encode",
    "rollout",
    "scaled_size",
    "video_format",
]

#: The output formats, by file suffix.
FORMATS = {".gif": "gif", ".mp4": "mp4"}
#: The most frames per second a GIF is written at (browsers slow down faster GIFs).
MAX_FPS = 25
_VIDEO_EXTRA = "pip install 'acg[video]' (imageio-ffmpeg)"


class RenderError(AcgError):
    """A policy cannot be watched: the simulator or learner lacks the capability, or the
    environment would not render."""


@dataclass(frozen=True)
class Watch:
    """What to roll out: a stored policy file (verified) and the task's environment.

    :param learner: the run's learner, which loads ``policy``.
    :param make_env: the environment recipe of ``task``.
    :param policy: the absolute path of the policy file (its SHA-256 already checked).
    :param trained_on: the task the policy was trained on (its attempt's task).
    :param seed: the run seed the rollout's seeds derive from.
    :param threshold: the run's threshold (passed to the learner in the spec).
    """

    learner: Learner
    make_env: EnvFactory
    policy: str
    trained_on: Task
    seed: int
    threshold: float = 0.0

    @property
    def task(self) -> Task:
        return self.make_env.task

    @property
    def simulator_name(self) -> str:
        return self.make_env.simulator_name or type(self.make_env.simulator).__name__

    def spec(self) -> AttemptSpec:
        """The spec the learner loads the policy with (:meth:`Learner.policy`)."""
        return AttemptSpec(
            task=self.task,
            budget=1,
            seed=derive_seed(self.seed, "render", self.task.label),
            threshold=self.threshold,
            policy_path="",
            prior_policy=self.policy,
            prior_task=self.trained_on,
        )

    def reset_seed(self, episode: int) -> int:
        return derive_seed(self.seed, "render", self.task.label, episode)


@dataclass(frozen=True)
class Rollout:
    """The frames of a rollout and what happened in it.

    :param frames: RGB frames (height × width × 3, ``uint8``), every ``stride``-th step.
    :param fps: frames per second of the kept frames, in real time.
    :param returns: each episode's return (of the steps rolled out).
    :param steps: environment steps rolled out.
    :param capped: the rollout stopped at ``max_frames`` before its episodes ended.
    """

    frames: tuple[np.ndarray, ...]
    fps: float
    returns: tuple[float, ...]
    steps: int
    capped: bool = False

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the frames."""
        height, width = self.frames[0].shape[:2]
        return int(width), int(height)


def _first_line(exc: BaseException) -> str:
    text = (str(exc).strip().splitlines() or [""])[0]
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _checked_frame(frame: Any, watch: Watch) -> np.ndarray:
    array = np.asarray(frame) if frame is not None else None
    if array is None or array.ndim != 3 or array.shape[2] not in (3, 4) or array.size == 0:
        shape = None if array is None else array.shape
        raise RenderError(
            f"simulator '{watch.simulator_name}' rendered no RGB frame for task "
            f"{watch.task.label} (render() gave {shape}); accepted: a height × width × 3 array"
        )
    return np.ascontiguousarray(array[:, :, :3], dtype=np.uint8)


def _policy_of(watch: Watch) -> Policy:
    if not watch.make_env.simulator.renders:
        raise RenderError(
            f"simulator '{watch.simulator_name}' cannot render (it does not declare "
            "Simulator.renders); accepted: a simulator that renders rgb_array frames "
            "(mujoco, pybullet, gymnasium, toy)"
        )
    if not watch.learner.acts:
        raise RenderError(
            f"learner {type(watch.learner).__name__} cannot load a policy to act (it offers no "
            "Learner.policy()); accepted: a learner that does (ddpg, td3, sac, toy)"
        )
    try:
        return _Acting(watch.learner.policy(watch.spec(), watch.make_env), watch)
    except pickle.UnpicklingError:  # torch.load(weights_only=True) met more than tensors
        raise RenderError(
            f"{watch.policy}: refused: a member holds more than plain tensors (loading it "
            "would run pickled code); accepted: a policy file of plain tensors, as acg writes"
        ) from None
    except Exception as exc:  # a file the learner refuses, whatever it raises: one line
        raise RenderError(f"{watch.policy}: cannot be loaded to act ({_first_line(exc)})") from None


class _Acting:
    """A loaded policy whose failure to act (arrays that do not fit the task, a plugin's
    bug) is a :class:`RenderError` naming the policy file, not a traceback."""

    def __init__(self, policy: Policy, watch: Watch) -> None:
        self.policy, self.watch = policy, watch

    def act(self, observation: Any) -> Any:
        try:
            return self.policy.act(observation)
        except Exception as exc:
            raise RenderError(
                f"{self.watch.policy}: cannot act on task {self.watch.task.label} "
                f"({_first_line(exc)})"
            ) from None


#: ``progress(n)``: ``n`` frames are done (kept by the rollout, or encoded)
Progress = Callable[[int], None]


class _Frames:
    """Collects every ``stride``-th frame until ``max_frames``, telling ``progress`` the count."""

    def __init__(
        self, watch: Watch, stride: int, max_frames: int | None, progress: Progress | None = None
    ) -> None:
        self.watch, self.stride, self.max_frames = watch, stride, max_frames
        self.progress = progress
        self.frames: list[np.ndarray] = []

    @property
    def full(self) -> bool:
        return self.max_frames is not None and len(self.frames) >= self.max_frames

    def take(self, env: Any, step: int) -> None:
        if step % self.stride == 0 and not self.full:
            try:
                frame = env.render()
            except Exception as exc:  # a missing renderer (pygame, OpenGL) is the plugin's
                raise RenderError(_cannot_render(self.watch, exc)) from None
            self.frames.append(_checked_frame(frame, self.watch))
            if self.progress is not None:
                self.progress(len(self.frames))


def _episode(env: Any, policy: Policy, frames: _Frames, seed: int) -> tuple[float, int, bool]:
    """One episode until it ends or the frames are full: (return, steps, ended)."""
    obs, _ = env.reset(seed=seed)
    frames.take(env, 0)
    total, steps, done = 0.0, 0, False
    while not done and not frames.full:
        obs, reward, terminated, truncated, _ = env.step(policy.act(obs))
        total += float(reward)
        steps += 1
        done = bool(terminated or truncated)
        frames.take(env, steps)
    return total, steps, done


def _stride(env: Any, max_fps: float) -> tuple[int, float]:
    fps = float(env.metadata.get("render_fps") or max_fps)
    stride = max(1, math.ceil(fps / max_fps))
    return stride, fps / stride


def rollout(
    watch: Watch,
    *,
    episodes: int = 1,
    max_frames: int | None = None,
    max_fps: float = MAX_FPS,
    progress: Progress | None = None,
) -> Rollout:
    """Roll the policy out for ``episodes`` episodes (at most ``max_frames`` frames kept,
    every ``stride``-th step so that real time is at most ``max_fps`` frames a second) on the
    task's environment built with ``render_mode="rgb_array"``; ``progress`` is told the count
    of frames kept after each one.

    :raises RenderError: the simulator or learner cannot, or the environment did not render.
    """
    policy = _policy_of(watch)
    try:
        env = watch.make_env(render_mode="rgb_array")
    except Exception as exc:
        raise RenderError(_cannot_render(watch, exc)) from None
    try:
        stride, fps = _stride(env, min(max_fps, MAX_FPS))
        frames = _Frames(watch, stride, max_frames, progress)
        returns, steps, ended = [], 0, True
        for e in range(episodes):
            if frames.full:
                ended = False
                break
            total, n, ended = _episode(env, policy, frames, watch.reset_seed(e))
            returns.append(total)
            steps += n
    finally:
        env.close()
    return Rollout(tuple(frames.frames), fps, tuple(returns), steps, capped=not ended)


def _cannot_render(watch: Watch, exc: BaseException) -> str:
    hint = ""
    if "pygame" in str(exc):
        hint = "; classic-control envs render with pygame: pip install 'acg[classic-control]'"
    return (
        f"simulator '{watch.simulator_name}' cannot render task {watch.task.label} here "
        f"({_first_line(exc)}){hint}"
    )


# -- encoding -------------------------------------------------------------------------------------
def video_format(path: str | Path) -> str:
    """``gif`` or ``mp4`` from ``path``'s suffix; MP4 only with the optional extra.

    :raises ConfigError: (key ``--out``) for another suffix, or MP4 without imageio-ffmpeg.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ConfigError(
            "unknown video format", key="--out", value=str(path), accepted="FILE.gif, FILE.mp4"
        )
    fmt = FORMATS[suffix]
    if fmt == "mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise ConfigError(
            f"writing MP4 needs the optional extra: {_VIDEO_EXTRA}",
            key="--out",
            value=str(path),
            accepted="FILE.gif, or FILE.mp4 with imageio-ffmpeg installed",
        )
    return fmt


def scaled_size(size: tuple[int, int], width: int | None, *, even: bool = False) -> tuple[int, int]:
    """(width, height) of frames of ``size`` downscaled to at most ``width`` pixels wide (aspect
    kept; never upscaled); ``even``: both sides even, as H.264 needs."""
    w, h = size
    scale = min(1.0, width / w) if width else 1.0
    out = (max(1, round(w * scale)), max(1, round(h * scale)))
    if even:
        out = (out[0] - out[0] % 2 or 2, out[1] - out[1] % 2 or 2)
    return out


def _scaled(
    frames: Rollout, width: int | None, even: bool, progress: Progress | None = None
) -> Iterator[np.ndarray]:
    """The frames downscaled, ``progress`` told the count of those taken so far."""
    from PIL import Image

    size = scaled_size(frames.size, width, even=even)
    for done, frame in enumerate(frames.frames, 1):
        if size == frames.size:
            yield frame
        else:
            yield np.asarray(Image.fromarray(frame).resize(size, Image.Resampling.LANCZOS))
        if progress is not None:
            progress(done)


def _gif(images: Iterator[np.ndarray], fps: float, colors: int) -> bytes:
    """A looping GIF, each frame quantised to ``colors`` colours without dithering (dithered
    noise costs more bytes than it shows on rendered scenes)."""
    from PIL import Image

    frames = [
        Image.fromarray(image).quantize(colors=colors, dither=Image.Dither.NONE) for image in images
    ]
    delay = max(2, round(100.0 / fps)) * 10  # whole centiseconds, in milliseconds
    buffer = io.BytesIO()
    frames[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=delay,
        loop=0,
        optimize=True,
    )
    return buffer.getvalue()


def _mp4(images: Iterator[np.ndarray], fps: float) -> bytes:
    import tempfile

    import imageio.v2 as imageio

    with tempfile.TemporaryDirectory() as tmp:  # the FFMPEG writer needs a file name
        path = Path(tmp) / "rollout.mp4"
        writer = imageio.get_writer(path, format="FFMPEG", mode="I", fps=fps, macro_block_size=1)
        with writer:
            for image in images:
                writer.append_data(image)
        return path.read_bytes()


def encode(
    frames: Rollout,
    fmt: str,
    *,
    width: int | None = None,
    colors: int = 256,
    progress: Progress | None = None,
) -> bytes:
    """The rollout as ``gif`` (looping, ``colors`` colours a frame) or ``mp4`` bytes,
    downscaled to at most ``width`` pixels wide (aspect kept); ``progress`` is told the count
    of frames encoded after each one."""
    if not frames.frames:
        raise RenderError("the rollout kept no frame")
    if fmt == "gif":
        return _gif(_scaled(frames, width, False, progress), frames.fps, colors)
    if fmt == "mp4":
        return _mp4(_scaled(frames, width, True, progress), frames.fps)
    raise ValueError(f"unknown video format {fmt!r}")
