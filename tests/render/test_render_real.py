"""``acg render`` and the HTML report's GIFs end to end on real training: SB3's DDPG on the
double inverted pendulum (MuJoCo rendering offscreen through EGL, PyBullet through its
TinyRenderer) and on gymnasium families (MuJoCo's InvertedPendulum-v5, classic control's
Pendulum-v1 through pygame). Budgets are tiny and thresholds unreachable-low, so every
attempt solves at its first evaluation: what is checked is the policy files, their loading,
the rollouts and the files written, not what is learned."""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.report.data import load
from acg_core.testing.kit import write_config

from ..gym.test_real_runs import _toml as gym_toml
from .browser import check_page, chromium

pytestmark = pytest.mark.slow
runner = CliRunner()


def _run(tmp: Path, simulator: str, methods: tuple[tuple[str, ...], ...]) -> Path:
    cfg = write_config(
        tmp, "tiny-pendulum", name=f"{simulator}.toml", simulator={"name": simulator}
    )
    run = tmp / simulator
    for args in methods:
        res = runner.invoke(app, [*args, str(cfg), "--out", str(run), "--plain", "--resume"])
        assert res.exit_code == 0, res.output
    return run


@pytest.fixture(scope="module")
def mujoco_run(tmp_path_factory) -> Path:
    """Algorithm 1 and both baselines on MuJoCo, real DDPG attempts."""
    return _run(
        tmp_path_factory.mktemp("real"),
        "mujoco",
        (("plan",), ("baseline", "direct"), ("baseline", "scratch")),
    )


def _frames_written(output: str) -> int:
    found = re.search(r"wrote .*: (\d+) frames at", output)
    assert found, output
    return int(found.group(1))


def _gif_frames(data: bytes) -> np.ndarray:
    return iio.imread(data, index=None, extension=".gif")


def test_render_mujoco_writes_a_gif_of_the_final_policy(mujoco_run, tmp_path):
    out = tmp_path / "a.gif"
    res = runner.invoke(app, ["render", str(mujoco_run), "--out", str(out)])
    assert res.exit_code == 0, res.output
    final = load(mujoco_run).runs[0].chain("plan")[-1]
    assert f"plan on 0.5-0.5 (seed 3, policy {final.policy})" in res.output
    frames = _gif_frames(out.read_bytes())
    assert frames.shape[1:] == (480, 480, 3)  # the pendulum's render size
    assert 2 <= frames.shape[0] <= _frames_written(res.output)
    assert frames[0].std() > 5  # a scene, not a blank image
    again = tmp_path / "b.gif"
    assert runner.invoke(app, ["render", str(mujoco_run), "--out", str(again)]).exit_code == 0
    assert again.read_bytes() == out.read_bytes()  # deterministic: seeded, same policy


def test_render_mujoco_episodes_width_and_max_frames(mujoco_run, tmp_path):
    out = tmp_path / "s.gif"
    args = ["render", str(mujoco_run), "--method", "scratch", "--out", str(out)]
    res = runner.invoke(app, [*args, "--episodes", "2", "--width", "120", "--max-frames", "8"])
    assert res.exit_code == 0, res.output
    assert _frames_written(res.output) <= 8
    assert _gif_frames(out.read_bytes()).shape[1:3] == (120, 120)


@pytest.mark.skipif(
    importlib.util.find_spec("imageio_ffmpeg") is None, reason="imageio-ffmpeg (acg[video])"
)
def test_render_mujoco_mp4(mujoco_run, tmp_path):
    import imageio.v2 as imageio

    out = tmp_path / "direct.mp4"
    args = ["render", str(mujoco_run), "--method", "direct", "--task", "0.3-0.3"]
    res = runner.invoke(app, [*args, "--out", str(out), "--width", "240"])
    assert res.exit_code == 0, res.output
    with imageio.get_reader(out, format="FFMPEG") as reader:
        frames = [f for f in reader.iter_data()]
    assert len(frames) == _frames_written(res.output)
    assert frames[0].shape == (240, 240, 3)


def test_html_report_of_a_real_run_embeds_small_gifs(mujoco_run, tmp_path):
    res = runner.invoke(
        app, ["report", str(mujoco_run), "--format", "html", "--out", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    report = json.loads((tmp_path / "report.json").read_text())
    assert [g["method"] for g in report["gifs"]] == ["scratch", "direct", "plan"]
    page = (tmp_path / "report.html").read_text()
    import base64

    for data in re.findall(r"data:image/gif;base64,([A-Za-z0-9+/=]+)", page):
        frames = _gif_frames(base64.b64decode(data))
        assert frames.shape[1:] == (160, 160, 3) and len(base64.b64decode(data)) < 300_000
    if chromium() is None:
        pytest.skip("chromium is not installed (apt-get install chromium): page not opened")
    seen = check_page((tmp_path / "report.html").resolve().as_uri(), str(chromium()))
    assert seen.ready_state == "complete" and seen.errors == []
    assert len(seen.images) == page.count("<img ") and seen.broken_images == []


def test_render_pybullet(tmp_path):
    run = _run(tmp_path, "pybullet", (("plan",),))
    out = tmp_path / "p.gif"
    res = runner.invoke(app, ["render", str(run), "--out", str(out)])
    assert res.exit_code == 0, res.output
    frames = _gif_frames(out.read_bytes())
    assert frames.shape[1:] == (480, 480, 3) and frames[0].std() > 5


def _gym_run(env_id: str, tmp_path: Path) -> Path:
    res = runner.invoke(app, ["plan", gym_toml(env_id, tmp_path), "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    return tmp_path / "r"


def test_render_a_gymnasium_mujoco_env(tmp_path):
    run = _gym_run("InvertedPendulum-v5", tmp_path)
    res = runner.invoke(app, ["render", str(run), "--out", str(tmp_path / "a.gif")])
    assert res.exit_code == 0, res.output
    frames = _gif_frames((tmp_path / "a.gif").read_bytes())
    assert frames.shape[1:] == (480, 480, 3) and frames[0].std() > 5


def test_render_a_classic_control_env_needs_pygame(tmp_path, monkeypatch):
    run = _gym_run("Pendulum-v1", tmp_path)
    if importlib.util.find_spec("pygame") is not None:
        res = runner.invoke(app, ["render", str(run), "--out", str(tmp_path / "a.gif")])
        assert res.exit_code == 0, res.output
        frames = _gif_frames((tmp_path / "a.gif").read_bytes())
        assert frames.shape[1:] == (500, 500, 3) and frames[0].std() > 5
    monkeypatch.setitem(sys.modules, "pygame", None)  # as on a machine without the extra
    res = runner.invoke(app, ["render", str(run), "--out", str(tmp_path / "b.gif")])
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert "cannot render task" in lines[0] and "acg[classic-control]" in lines[0]
    assert not (tmp_path / "b.gif").exists()
