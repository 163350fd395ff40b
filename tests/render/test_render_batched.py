"""``acg render`` on runs trained by the batched learners: ``acg plan`` with ``batched-ddpg``,
``batched-td3`` and ``batched-sac`` on tiny budgets (real JAX training, real MuJoCo), then
``acg render`` loads the final ``.npz`` policy through the learner's ``policy()`` and writes a
GIF; the same GIF twice (the deterministic action, the seeded environment)."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import pytest
from typer.testing import CliRunner

pytest.importorskip("jax")

from acg_core.cli import app
from acg_core.report.data import load
from acg_core.testing.kit import write_config

pytestmark = pytest.mark.slow
runner = CliRunner()


def _overrides(learner: str) -> dict:
    """Over the kit's ``tiny-batched``: shorter episodes and budgets, a smaller buffer and
    network, ``learner`` one of the batched learners (their defaults for prior and lanes)."""
    return dict(
        run={"budget": 200, "initial_budget": 200},
        parametriser={"episode_steps": 50},
        learner={
            "name": learner,
            "evaluate_prior": None,
            "lanes": None,
            "buffer_size": 500,
            "net_arch": [16, 16],
        },
    )


@pytest.mark.parametrize("learner", ["batched-ddpg", "batched-td3", "batched-sac"])
def test_render_a_run_of_a_batched_learner(tmp_path: Path, learner: str) -> None:
    cfg = write_config(tmp_path, "tiny-batched", name="batched.toml", **_overrides(learner))
    run = tmp_path / "run"
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(run), "--plain"])
    assert res.exit_code == 0, res.output
    final = load(run).runs[0].chain("plan")[-1]
    assert str(final.policy).endswith(".npz")
    out = tmp_path / "a.gif"
    res = runner.invoke(app, ["render", str(run), "--out", str(out), "--width", "64"])
    assert res.exit_code == 0, res.output
    assert f"plan on 0.5-0.5 (seed 3, policy {final.policy})" in res.output
    frames = iio.imread(out, index=None, extension=".gif")
    assert frames.shape[1:] == (64, 64, 3) and frames.shape[0] > 2
    assert frames[0].std() > 5  # a scene, not a blank image
    again = tmp_path / "b.gif"
    res = runner.invoke(app, ["render", str(run), "--out", str(again), "--width", "64"])
    assert res.exit_code == 0, res.output
    assert again.read_bytes() == out.read_bytes()
