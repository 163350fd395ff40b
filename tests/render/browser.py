"""Open a page in headless Chromium and report what a reader would see go wrong: whether it
loaded, which images did not decode, and every console error or uncaught exception.

Chromium is the system package (``apt-get install chromium``), driven over the Chrome DevTools
Protocol: started with ``--remote-debugging-port=0`` and a fresh profile, its port read from
the profile's ``DevToolsActivePort`` file, the page's target driven through one websocket
(``websockets``' synchronous client).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["PageCheck", "check_page", "chromium"]

_FLAGS = (
    "--headless",
    "--no-sandbox",  # as root, the sandbox refuses to start
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--remote-debugging-port=0",
)

#: Every image of the page, decoded: [alt, naturalWidth, naturalHeight, error or ""].
_DECODE_IMAGES = """
Promise.all(Array.from(document.images).map(img => img.decode().then(
    () => [img.alt, img.naturalWidth, img.naturalHeight, ""],
    err => [img.alt, img.naturalWidth, img.naturalHeight, String(err)])))
"""


def chromium() -> str | None:
    """The Chromium executable, or ``None`` when it is not installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


@dataclass
class PageCheck:
    """What the browser saw."""

    ready_state: str = ""
    images: list[tuple[str, int, int, str]] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def broken_images(self) -> list[tuple[str, int, int, str]]:
        return [i for i in self.images if i[1] <= 0 or i[2] <= 0 or i[3]]


class _Session:
    """One CDP websocket: numbered commands, and every event kept."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.next_id = 0
        self.events: list[dict[str, Any]] = []

    def send(self, method: str, timeout: float = 30.0, **params: Any) -> dict[str, Any]:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        deadline = time.monotonic() + timeout
        while True:
            message = json.loads(self.ws.recv(timeout=max(0.1, deadline - time.monotonic())))
            if message.get("id") == self.next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            self.events.append(message)

    def wait_for(self, event: str, timeout: float = 30.0) -> None:
        if any(e.get("method") == event for e in self.events):
            return
        deadline = time.monotonic() + timeout
        while True:
            message = json.loads(self.ws.recv(timeout=max(0.1, deadline - time.monotonic())))
            self.events.append(message)
            if message.get("method") == event:
                return


def _errors(events: list[dict[str, Any]]) -> list[str]:
    out = []
    for e in events:
        method, params = e.get("method"), e.get("params", {})
        if method == "Runtime.exceptionThrown":
            details = params["exceptionDetails"]
            described = details.get("exception", {}).get("description", "")
            out.append(f"exception: {details.get('text')} {described.splitlines()[:1]}")
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            texts = [str(a.get("value", a.get("description", ""))) for a in params.get("args", [])]
            out.append(f"console.{params['type']}: {' '.join(texts)}")
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            entry = params["entry"]
            out.append(f"log: {entry.get('text')} {entry.get('url', '')}".strip())
    return out


def _devtools_port(profile: Path, process: subprocess.Popen[bytes], timeout: float) -> int:
    active = profile / "DevToolsActivePort"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"chromium exited with code {process.returncode} at start")
        if active.exists() and active.read_text().strip():
            return int(active.read_text().split()[0])
        time.sleep(0.1)
    raise RuntimeError(f"chromium wrote no {active} within {timeout:.0f} s")


def _page_target(port: int) -> str:
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
        targets = json.loads(r.read())
    pages = [t for t in targets if t.get("type") == "page"]
    if not pages:
        raise RuntimeError(f"chromium shows no page target: {targets}")
    return str(pages[0]["webSocketDebuggerUrl"])


def check_page(url: str, executable: str, timeout: float = 60.0) -> PageCheck:
    """Load ``url`` in a fresh headless Chromium and check it (see :class:`PageCheck`)."""
    profile = tempfile.mkdtemp(prefix="acg-chromium-")
    try:
        process = subprocess.Popen(
            [executable, *_FLAGS, f"--user-data-dir={profile}", "about:blank"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # its renderer and helper processes share the group
        )
    except BaseException:
        _remove(Path(profile))
        raise
    try:
        from websockets.sync.client import connect

        url_ws = _page_target(_devtools_port(Path(profile), process, timeout))
        with connect(url_ws, max_size=None, open_timeout=10) as ws:
            session = _Session(ws)
            for domain in ("Runtime", "Log", "Page"):
                session.send(f"{domain}.enable")
            session.send("Page.navigate", url=url)
            session.wait_for("Page.loadEventFired", timeout)
            result = session.send(
                "Runtime.evaluate",
                timeout,
                expression=_DECODE_IMAGES,
                awaitPromise=True,
                returnByValue=True,
            )
            state = session.send(
                "Runtime.evaluate", expression="document.readyState", returnByValue=True
            )
            return PageCheck(
                ready_state=str(state["result"].get("value")),
                images=[tuple(i) for i in result["result"].get("value", [])],
                errors=_errors(session.events),
            )
    finally:
        _stop(process)
        _remove(Path(profile))


def _stop(process: subprocess.Popen[bytes]) -> None:
    """End Chromium and every process it started (they share its process group): SIGTERM,
    and SIGKILL for whatever is left 0.2 s after the main process has exited (or 10 s, if it
    has not)."""
    for sig, wait in ((signal.SIGTERM, 10.0), (signal.SIGKILL, 10.0)):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            break
        try:
            process.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            continue
        if not _group_alive(process.pid):
            break
        time.sleep(0.2)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _remove(profile: Path, attempts: int = 20) -> None:
    """Remove the profile; a helper process that outlived the group may still be writing."""
    for _ in range(attempts):
        try:
            shutil.rmtree(profile)
            return
        except OSError:  # a file that appeared or vanished during the walk
            if not profile.exists():
                return
            time.sleep(0.25)
    shutil.rmtree(profile, ignore_errors=True)
