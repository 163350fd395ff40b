"""A study on a box (``[space] kind = "box"``), end to end through the CLI on the toy family:
``uniform`` samples any point of the box (seeded from the run seed), the training environment
switches to each sampled point, the store records what was sampled, and resume, report (the
sample map) and render work; Algorithm 1, the direct baseline and grid curricula are refused
on a box without a grid (exit 2, naming ``space``) and run on the grid of a box with ``n``."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app

runner = CliRunner()

TOML = """
[run]
seed = 3
budget = 3000
initial_budget = 6000
threshold = 100.0

[space]
kind = "box"
initial = {{ x = 0.0, y = 0.0 }}
target = {{ x = 2.0, y = 2.0 }}
high = {{ x = 3.0 }}
{extra_space}

[parametriser]
name = "toy"

[simulator]
name = "toy"
max_steps = 25

[learner]
name = "toy"
eval_every = 100

[study]
curriculum_budget = 6000
{extra_study}

[curricula.uniform]
"""


def _config(folder: Path, extra_space: str = "", extra_study: str = "") -> Path:
    path = folder / "box.toml"
    path.write_text(TOML.format(extra_space=extra_space, extra_study=extra_study))
    return path


def _study(cfg: Path, out: Path, *args: str) -> str:
    res = runner.invoke(
        app, ["study", str(cfg), "--seeds", "1", "--out", str(out), "--plain", *args]
    )
    assert res.exit_code == 0, res.output
    return res.output


def _info(run_dir: Path, method: str) -> tuple[dict, int]:
    with sqlite3.connect(run_dir / "run.sqlite") as db:
        ((info, timesteps),) = db.execute(
            "SELECT info, timesteps FROM attempts WHERE method = ?", (method,)
        ).fetchall()
    return json.loads(info)["curriculum"], timesteps


@pytest.fixture(scope="module")
def box_study(tmp_path_factory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("box")
    out = folder / "out"
    cfg = _config(folder)
    _study(cfg, out)
    return cfg, out


@pytest.mark.slow
def test_uniform_samples_points_of_the_box_and_the_store_records_them(box_study):
    cfg, out = box_study
    record = json.loads((out / "study.json").read_text())
    assert record["methods"] == ["scratch", "uniform"]  # no grid: no plan, no direct
    run = out / record["runs"][0]["directory"]
    info, timesteps = _info(run, "uniform")
    samples = info["samples"]
    assert samples["names"] == ["x", "y"]
    points = samples["points"]
    assert len(points) > 100 and sum(samples["steps"]) == timesteps
    assert all(0.0 <= x <= 3.0 and 0.0 <= y <= 2.0 for x, y in points)
    assert len({tuple(p) for p in points}) > 0.9 * len(points)  # points, not a grid's tasks
    assert max(x for x, _ in points) > 2.0  # the box is wider than initial..target
    assert info["env_builds"] >= len({tuple(p) for p in points}) - 1
    # seeded from the run seed: the same study elsewhere samples the same points
    again = cfg.parent / "again"
    _study(cfg, again)
    assert _info(again / "seed-3", "uniform")[0]["samples"]["points"] == points


def test_a_box_study_resumes_reports_and_renders(box_study, tmp_path):
    cfg, out = box_study
    output = _study(cfg, out, "--resume")
    assert "attempt started" not in output
    res = runner.invoke(app, ["report", str(out), "--out", str(tmp_path / "report")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "report" / "samples_uniform.png").stat().st_size > 1000
    assert "plan" not in res.output.replace("explain", "")
    html = runner.invoke(
        app, ["report", str(out), "--out", str(tmp_path / "html"), "--format", "html"]
    )
    assert html.exit_code == 0, html.output
    assert "sampled tasks" in (tmp_path / "html" / "report.html").read_text()
    gif = tmp_path / "uniform.gif"
    res = runner.invoke(app, ["render", str(out), "--method", "uniform", "--out", str(gif)])
    assert res.exit_code == 0, res.output
    assert gif.stat().st_size > 0


@pytest.mark.parametrize(
    ("args", "what"),
    [
        (["plan"], "Algorithm 1"),
        (["baseline", "direct"], "the direct baseline"),
    ],
)
def test_grid_methods_on_a_box_without_a_grid_are_refused_naming_space(tmp_path, args, what):
    cfg = _config(tmp_path)
    res = runner.invoke(app, [*args, str(cfg), "--out", str(tmp_path / "run")])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "space" in lines[0] and "space.n" in lines[0] and what in lines[0]
    assert not (tmp_path / "run").exists()


def test_a_study_listing_plan_or_a_grid_curriculum_on_a_box_is_refused(tmp_path):
    cfg = _config(tmp_path, extra_study='methods = ["plan", "uniform"]')
    res = runner.invoke(app, ["study", str(cfg), "--out", str(tmp_path / "a"), "--plain"])
    assert res.exit_code == 2 and "space.n" in res.output and "Traceback" not in res.output
    cfg.write_text(cfg.read_text() + '\n[curricula.seq]\nname = "sequence"\n')
    text = cfg.read_text().replace('methods = ["plan", "uniform"]', "")
    cfg.write_text(text)
    res = runner.invoke(app, ["study", str(cfg), "--out", str(tmp_path / "b"), "--plain"])
    assert res.exit_code == 2 and "curriculum method 'seq'" in res.output, res.output
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_box_with_n_runs_algorithm_1_on_its_grid_and_uniform_on_the_box(tmp_path):
    cfg = _config(tmp_path, extra_space="n = 3", extra_study='methods = ["plan", "uniform"]')
    out = tmp_path / "out"
    _study(cfg, out)
    run = out / "seed-3"
    curriculum = json.loads((run / "curriculum.json").read_text())
    grid = {0.0, 1.0, 2.0}  # n = 3 from initial to target, inside the wider box
    for step in curriculum["curriculum"]:
        assert set(step["params"].values()) <= grid
    points = _info(run, "uniform")[0]["samples"]["points"]
    assert any(x not in grid for x, _ in points)


PENDULUM = """
[run]
budget = 500
threshold = -300.0

[space]
kind = "box"
initial = { m = 1.0, l = 1.0 }
target = { m = 1.5, l = 1.3 }

[parametriser]
name = "gymnasium"
env_id = "Pendulum-v1"

[simulator]
name = "gymnasium"

[learner]
name = "ddpg"
eval_every = 300
eval_episodes = 1
learning_starts = 100

[study]
curriculum_budget = 600

[curricula.uniform]
"""


@pytest.mark.slow
def test_a_real_pendulum_box_study_trains_on_sampled_points_resumes_reports_and_renders(
    tmp_path,
):
    pytest.importorskip("stable_baselines3")
    cfg = tmp_path / "pendulum.toml"
    cfg.write_text(PENDULUM)
    out = tmp_path / "out"
    _study(cfg, out)
    info, timesteps = _info(out / "seed-0", "uniform")
    points = info["samples"]["points"]
    # 200-step episodes (the learner may start a fourth before it stops)
    assert timesteps == 600 == sum(info["samples"]["steps"]) and len(points) in (3, 4)
    assert all(1.0 <= m <= 1.5 and 1.0 <= length <= 1.3 for m, length in points)
    assert "attempt started" not in _study(cfg, out, "--resume")
    res = runner.invoke(app, ["report", str(out), "--out", str(tmp_path / "report")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "report" / "samples_uniform.png").exists()
    gif = tmp_path / "uniform.gif"
    res = runner.invoke(
        app, ["render", str(out), "--method", "uniform", "--out", str(gif), "--max-frames", "20"]
    )
    assert res.exit_code == 0, res.output
    assert gif.stat().st_size > 0


def test_the_sample_map_bins_many_points_and_is_a_histogram_in_one_dimension(
    box_study, tmp_path, monkeypatch
):
    from acg_core.report import samples
    from acg_core.report.data import load

    _, out = box_study
    monkeypatch.setattr(samples, "SCATTER_POINTS", 10)
    drawn = samples.sample_map(load(out), "uniform")
    assert drawn is not None and "binned 20 × 20" in drawn.caption
    cfg = _config(tmp_path)
    text = (
        cfg.read_text()
        .replace("x = 0.0, y = 0.0", "x = 0.0")
        .replace("x = 2.0, y = 2.0", "x = 2.0")
    )
    cfg.write_text(text.replace("curriculum_budget = 6000", "curriculum_budget = 500"))
    _study(cfg, tmp_path / "one")
    drawn = samples.sample_map(load(tmp_path / "one"), "uniform")
    assert drawn is not None and "histogram" in drawn.caption


def test_config_check_describes_the_box_and_its_grid(tmp_path):
    """``acg config check`` names a box's ranges and whether it has a grid (it printed
    "0 tasks" for a box without one)."""
    res = runner.invoke(app, ["config", "check", str(_config(tmp_path))])
    assert res.exit_code == 0, res.output
    assert "space: a box (" in res.output and "no grid" in res.output, res.output
    (tmp_path / "n").mkdir()
    res = runner.invoke(app, ["config", "check", str(_config(tmp_path / "n", extra_space="n = 3"))])
    assert res.exit_code == 0, res.output
    assert "a grid of 9 tasks" in res.output, res.output
