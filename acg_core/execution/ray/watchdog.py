"""The watchdog of a local Ray instance that ``acg`` started: run as a script (by path, so
that it imports nothing but the standard library), a child of the driver.

Ray's own services share the driver's fate (they die with it), but some of their children,
the dashboard and runtime-environment agents, notice only a minute or two later, and so did
a worker in the middle of a task (they now watch their parent too: ``worker.watch_raylet``).
This process remembers every Ray process below the driver (pid and start time, read from
``/proc`` each second) and, as soon as the driver is gone, kills those still running, so a
driver killed with SIGKILL leaves no Ray process behind. Without ``/proc`` (not Linux) it
returns at once. Ctrl-C in the terminal is the driver's to handle: it is ignored here.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from pathlib import Path

__all__ = ["descendants", "main"]

#: seconds between two looks at the driver's descendants
INTERVAL = 1.0


def _start_time(pid: int) -> int | None:
    """The start time of process ``pid`` (clock ticks after boot), ``None`` when gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return int(fields[19])


def _parents() -> dict[int, list[int]]:
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    return children


def _is_ray(pid: int) -> bool:
    """Whether process ``pid`` is one of Ray's: its services and agents run from Ray's
    package folder, its workers are named ``ray::...``."""
    try:
        command = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
    return command.startswith(b"ray::") or b"/ray/" in command


def descendants(pid: int, exclude: int) -> dict[int, int]:
    """Ray's processes below ``pid`` (not ``exclude``, nor what lies below it), with their
    start times."""
    children, found, todo = _parents(), {}, [pid]
    seen = {pid}
    while todo:
        for child in children.get(todo.pop(), []):
            start = _start_time(child)
            if child == exclude or child in seen or start is None:
                continue
            seen.add(child)
            todo.append(child)
            if _is_ray(child):
                found[child] = start
    return found


def main(argv: list[str]) -> int:
    """``watchdog.py DRIVER_PID``: watch, then kill what the driver left."""
    if not Path("/proc/self/stat").exists():
        return 0
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    driver, me = int(argv[1]), os.getpid()
    family: dict[int, int] = {}
    while os.getppid() == driver:
        family.update(descendants(driver, exclude=me))
        time.sleep(INTERVAL)
    for pid, start in family.items():
        if _start_time(pid) == start:  # the same process, not a new one with its pid
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
