"""``acg render``'s progress: the rollout and the encoding tell a callback each frame they
finish, the command draws bars of them on a terminal and prints nothing more otherwise
(issue 24, finding 10: 1,000 frames took 214 s with nothing on the screen)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from acg_core.report.data import load
from acg_core.report.watch import choose_method, choose_run, choose_task, watch_of
from acg_core.session.render import encode, rollout
from acg_core.testing.kit import acg, on_a_terminal, write_config

#: each carries the toy run it renders (a plan through the CLI: about 4 s on two cores)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory) -> Path:
    """A small toy plan's run directory (its point mass renders 101 frames an episode)."""
    folder = tmp_path_factory.mktemp("toy")
    config = write_config(folder, "toy-study")
    res = acg("plan", config, "--out", folder / "run", "--plain")
    assert res.exit_code == 0, res.output
    return folder / "run"


def test_the_rollout_and_the_encoding_count_every_frame(toy_run):
    run = choose_run(load(toy_run), None)
    name = choose_method(run, None)
    task, attempt = choose_task(run, name, None)
    rolled: list[int] = []
    frames = rollout(watch_of(run, name, task, attempt), episodes=2, progress=rolled.append)
    assert len(frames.frames) == 202 and rolled == list(range(1, 203))
    encoded: list[int] = []
    encode(frames, "gif", width=32, progress=encoded.append)
    assert encoded == list(range(1, 203))
    capped: list[int] = []
    rollout(watch_of(run, name, task, attempt), max_frames=7, progress=capped.append)
    assert capped == list(range(1, 8))


def test_off_a_terminal_render_prints_its_two_lines_and_nothing_more(toy_run, tmp_path):
    res = acg("render", toy_run, "--out", tmp_path / "plan.gif")
    assert res.exit_code == 0, res.output
    assert res.stderr == ""
    lines = res.stdout.splitlines()
    assert len(lines) == 2 and lines[1].startswith("wrote "), lines


def test_on_a_terminal_render_shows_the_frames_rolled_out_and_encoded(toy_run, tmp_path):
    out = "".join(t for _, t in on_a_terminal("render", toy_run, "--out", tmp_path / "plan.gif"))
    assert re.search(r"rolling out\s.*101/101 frames", out), out
    assert re.search(r"encoding GIF\s.*101/101 frames", out), out
    assert "wrote " in out and (tmp_path / "plan.gif").is_file()
