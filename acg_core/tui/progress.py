"""``acg render``'s progress on a terminal: the frames rolled out, then the frames encoded.

Rolling a policy out renders every kept frame (a MuJoCo scene on the CPU: about 0.17 s a frame
on two cores, so 1,000 frames take minutes) and encoding quantises each one; both loops tell a
:class:`FrameProgress` their count (:data:`acg_core.session.render.Progress`). The command
shows it only on a terminal (:func:`show_progress`); piped or redirected, it prints nothing but
its result lines.
"""

from __future__ import annotations

import os
import sys
from types import TracebackType

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

__all__ = ["FrameProgress", "show_progress"]


def show_progress() -> bool:
    """Whether ``acg render`` shows its progress: stdout and stderr both a terminal (as for
    the live view, :func:`acg_core.cli.common.live_output`), and ``TERM`` not ``dumb``."""
    return sys.stdout.isatty() and sys.stderr.isatty() and os.environ.get("TERM") != "dumb"


class FrameProgress:
    """Two bars on ``console`` (default: stderr): frames rolled out, of at most ``expected``
    (``--max-frames``: an episode that ends sooner ends the bar there), then frames encoded as
    ``fmt``. :meth:`rolled` and :meth:`encoded` are the loops' progress callbacks."""

    def __init__(self, expected: int, fmt: str, console: Console | None = None) -> None:
        self.expected, self.fmt = expected, fmt
        self.progress = Progress(
            TextColumn("{task.description:<13}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("frames"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
            console=console or Console(stderr=True),
        )
        self._rolling: TaskID | None = None
        self._encoding: TaskID | None = None

    def __enter__(self) -> FrameProgress:
        self.progress.start()
        self._rolling = self.progress.add_task("rolling out", total=self.expected)
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.progress.stop()

    def rolled(self, frames: int) -> None:
        """``frames`` kept by the rollout so far."""
        if self._rolling is not None:
            self.progress.update(self._rolling, completed=frames)

    def encoded(self, frames: int) -> None:
        """``frames`` encoded so far, of those the rollout kept (its bar ends at their count)."""
        if self._encoding is None:
            kept = int(self.progress.tasks[0].completed) if self._rolling is not None else None
            if self._rolling is not None:
                self.progress.update(self._rolling, total=kept, completed=kept)
            self._encoding = self.progress.add_task(f"encoding {self.fmt.upper()}", total=kept)
        self.progress.update(self._encoding, completed=frames)
