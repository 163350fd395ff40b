"""Signals (issue 24, finding 3), on real ``acg`` processes.

* Ctrl-C means exit 130 however ``acg`` was started: also from a context that ignores SIGINT
  (a background job of a script, ``trap '' INT``), which the child inherits.
* A second Ctrl-C or a SIGTERM during the shutdown grace (the workers get 5 s to stop by
  themselves) force-stops the workers and exits at once, even when a learner ignores
  ``cancelled()``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from acg_core.testing.kit import environment, to_toml, toy_config, write_config

#: ``acg`` itself, with the faulty learner plugin registered (as an installed plugin would be)
_ACG_WITH_FAULTY = """
from acg_core.plugin.manager import get_plugin_manager
from tests.reliability import faulty
get_plugin_manager().register(faulty, "faulty")
from acg_core.cli.app import main
main()
"""


def _ignoring_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start(args: list[str], *, ignore_sigint: bool = False) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", _ACG_WITH_FAULTY, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=environment(),
        cwd=Path(__file__).resolve().parents[2],
        preexec_fn=_ignoring_sigint if ignore_sigint else None,
    )


def _alive(pid: int) -> bool:
    status = Path(f"/proc/{pid}/status")
    try:
        return "zombie" not in status.read_text()
    except FileNotFoundError:
        return False


def _wait_for_attempts(proc: subprocess.Popen[str], count: int) -> None:
    assert proc.stdout is not None
    seen, deadline = 0, time.monotonic() + 60
    while seen < count:
        line = proc.stdout.readline()
        assert line and time.monotonic() < deadline, "the run ended before it was interrupted"
        seen += "attempt finished" in line


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_is_honoured_when_acg_was_started_ignoring_it(tmp_path, workers):
    """Started as a background job of a script is (SIGINT ignored, inherited): before, the
    signal was ignored and the run went on to exit 0."""
    cfg = write_config(tmp_path, "toy", learner={"seconds_per_eval": 0.02})
    out = tmp_path / "run"
    args = ["plan", str(cfg), "--out", str(out), "--workers", str(workers), "--plain"]
    proc = _start(args, ignore_sigint=True)
    _wait_for_attempts(proc, 3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "acg: interrupted; finished attempts are stored" in err and "Traceback" not in err


def _hanging(tmp_path: Path) -> tuple[subprocess.Popen[str], int]:
    """``acg plan --workers 2`` whose learner hangs on 1-1, ignoring ``cancelled()``; and the
    pid of the hanging worker."""
    marker = tmp_path / "hanging"
    learner = {"name": "faulty", "hang_on": "1-1", "die_marker": str(marker)}
    cfg = tmp_path / "hang.toml"
    cfg.write_text(to_toml(toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}, learner=learner)))
    proc = _start(["plan", str(cfg), "--out", str(tmp_path / "run"), "--workers", "2", "--plain"])
    deadline = time.monotonic() + 120
    while not marker.exists() or not marker.read_text():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.1)
    return proc, int(marker.read_text())


@pytest.mark.slow
@pytest.mark.parametrize(
    ("second", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["INT", "TERM"]
)
def test_a_second_signal_during_the_grace_ends_acg_at_once(tmp_path, second, code):
    """Before: the second signal broke off the grace, the hanging worker was never
    terminated and ``acg`` hung until SIGKILL."""
    proc, worker = _hanging(tmp_path)
    proc.send_signal(signal.SIGINT)
    time.sleep(1.0)  # inside the 5 s grace the workers get
    assert proc.poll() is None
    sent = time.monotonic()
    proc.send_signal(second)
    try:
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        os.kill(worker, signal.SIGKILL)
        proc.communicate()
        pytest.fail("acg did not end after a second signal")
    assert time.monotonic() - sent < 3.0  # at once, not after the rest of the grace
    assert proc.returncode == code, err
    assert "Traceback" not in err and "workers stopped" in err, err
    deadline = time.monotonic() + 5
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(worker)
