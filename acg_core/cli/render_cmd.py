"""``acg render RUN_DIR``: watch a stored policy — roll it out with ``render_mode="rgb_array"``
and write a GIF or an MP4 (:mod:`acg_core.session.render`, :mod:`acg_core.report.watch`)."""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from typing import Annotated

import typer

from acg_core.cli.common import user_errors
from acg_core.errors import ConfigError, StoreError
from acg_core.files import make_folder, write_file
from acg_core.formatting import count
from acg_core.session.train import TRAIN_FILE, is_train_directory
from acg_core.storage.directory import STORE_FILE, STUDY_FILE, directory_kind
from acg_core.tui.progress import FrameProgress, show_progress

__all__ = ["app"]

app = typer.Typer()

#: ``--max-frames`` by default: 40 s at 25 frames a second.
MAX_FRAMES = 1000
#: the bounds of --episodes, --max-frames and --width: every frame is held in memory
MOST = {"--episodes": 1000, "--max-frames": 20_000, "--width": 4096}


def _at_least(key: str, value: int, low: int) -> int:
    high = MOST[key]
    if not low <= value <= high:
        raise ConfigError(
            f"must be from {low} to {high}",
            key=key,
            value=value,
            accepted=f"an integer from {low} to {high}",
        )
    return value


@app.command()
@user_errors
def render(
    directory: Annotated[str, typer.Argument(help="a run directory, or a study directory")],
    task: Annotated[
        str | None,
        typer.Option("--task", help="the task's label (default: the target)", show_default=False),
    ] = None,
    method: Annotated[
        str | None,
        typer.Option(
            "--method",
            help="plan, direct or scratch (default: plan, else the baseline that finished)",
            show_default=False,
        ),
    ] = None,
    out: Annotated[
        str | None,
        typer.Option(
            "--out",
            help="FILE.gif or FILE.mp4 (MP4 needs the extra 'video': imageio-ffmpeg); default "
            "RUN_DIR/render/METHOD-TASK.gif",
            show_default=False,
        ),
    ] = None,
    episodes: Annotated[int, typer.Option("--episodes", help="episodes to roll out")] = 1,
    seed: Annotated[
        int | None,
        typer.Option("--seed", help="a study directory's seed (default: its first)"),
    ] = None,
    max_frames: Annotated[
        int, typer.Option("--max-frames", help="stop after this many frames")
    ] = MAX_FRAMES,
    width: Annotated[
        int | None,
        typer.Option("--width", help="downscale to at most this many pixels wide"),
    ] = None,
) -> None:
    """Roll out a stored policy (default: the method's final policy on the target) with
    deterministic actions, episodes seeded from the run seed, and write it as a GIF or MP4.

    Exit 0 when written, 2 for bad input (no such directory, no policies stored, an unknown
    task or method, another suffix than .gif/.mp4, MP4 without imageio-ffmpeg).
    """
    from acg_core.report.data import load
    from acg_core.report.watch import choose_method, choose_run, choose_task, watch_of
    from acg_core.session.render import encode, rollout, video_format

    _at_least("--episodes", episodes, 1)
    _at_least("--max-frames", max_frames, 1)
    if width is not None:
        _at_least("--width", width, 16)
    fmt = video_format(out) if out is not None else "gif"
    d = Path(directory)
    if is_train_directory(d):
        raise StoreError(
            f"{directory}: an acg train directory ({TRAIN_FILE}); accepted: the --out of acg "
            "plan, acg baseline or acg study"
        )
    if directory_kind(d) is None:
        raise StoreError(
            f"{directory}: not a run directory (no {STORE_FILE}) nor a study directory (no "
            f"{STUDY_FILE}); accepted: the --out of acg plan, acg baseline or acg study"
        )
    run = choose_run(load(d), seed)
    name = choose_method(run, method)
    chosen, attempt = choose_task(run, name, task)
    watch = watch_of(run, name, chosen, attempt)
    # on a terminal, bars of the frames rolled out and encoded; otherwise nothing more is printed
    with FrameProgress(max_frames, fmt) if show_progress() else nullcontext() as bar:
        rolled, encoded = (bar.rolled, bar.encoded) if bar else (None, None)
        frames = rollout(watch, episodes=episodes, max_frames=max_frames, progress=rolled)
        data = encode(frames, fmt, width=width, progress=encoded)
    path = Path(out) if out is not None else run.directory / "render" / f"{name}-{chosen.label}.gif"
    try:  # DIR/render made without following a link there; the file never written through one
        if out is None:
            make_folder(run.directory, "render")
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
        write_file(path, data, follow_folder=out is not None)  # --out: the folder as typed
    except OSError as exc:
        raise StoreError(f"{path}: cannot be written ({exc.strerror or exc})") from None
    returns = ", ".join(f"{r:.1f}" for r in frames.returns)
    typer.echo(
        f"{name} on {chosen.label} (seed {run.seed}, policy {attempt.policy}): "
        f"{count(len(frames.returns), 'episode')}, {count(frames.steps, 'step')}, "
        f"return {returns}" + (" (stopped at --max-frames)" if frames.capped else "")
    )
    typer.echo(
        f"wrote {path}: {count(len(frames.frames), 'frame')} at {frames.fps:.0f} fps, "
        f"{count(len(data), 'byte')}"
    )
