"""``acg render`` and the HTML report's GIFs through the CLI, on the toy family (its learner
acts with a fixed controller, its point mass renders): which policy is watched, the files
written, and every refusal with exit code 2 and one line. The real-training end-to-end runs
are in test_render_real.py."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import imageio.v3 as iio
import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.report.data import load
from acg_core.testing.kit import error_line

from .browser import check_page, chromium

ROOT = Path(__file__).parents[2]
runner = CliRunner()
NEEDS_CHROMIUM = pytest.mark.skipif(
    chromium() is None, reason="chromium is not installed (apt-get install chromium)"
)


def _toy(tmp_path: Path) -> Path:
    text = (ROOT / "examples" / "toy.toml").read_text()
    path = tmp_path / "toy.toml"
    path.write_text(text.replace("seconds_per_eval = 0.004", "seconds_per_eval = 0.0"))
    return path


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory) -> Path:
    """A toy run directory with all three methods."""
    folder = tmp_path_factory.mktemp("toy")
    cfg, run = _toy(folder), folder / "run"
    for args in (["plan"], ["baseline", "direct"], ["baseline", "scratch"]):
        res = runner.invoke(app, [*args, str(cfg), "--out", str(run), "--plain", "--resume"])
        assert res.exit_code == 0, res.output
    return run


def test_render_writes_the_final_policy_on_the_target(toy_run, tmp_path):
    out = tmp_path / "plan.gif"
    res = runner.invoke(app, ["render", str(toy_run), "--out", str(out)])
    assert res.exit_code == 0, res.output
    run = load(toy_run).runs[0]
    final = run.chain("plan")[-1]
    assert final.task == run.space.target and final.method == "plan"
    assert f"plan on 4-4 (seed 0, policy {final.policy})" in res.output
    assert "1 episode, 100 steps" in res.output and "101 frames at 20 fps" in res.output
    frames = iio.imread(out, index=None, extension=".gif")
    assert frames.shape[1:] == (32, 64, 3) and 1 < frames.shape[0] <= 101


def test_render_default_out_task_method_and_episodes(toy_run):
    res = runner.invoke(
        app, ["render", str(toy_run), "--method", "direct", "--task", "0-0", "--episodes", "3"]
    )
    assert res.exit_code == 0, res.output
    # direct on its initial task is π₀'s attempt, stored under "initial"
    assert "direct on 0-0 (seed 0, policy policies/initial/" in res.output
    assert "3 episodes, 300 steps" in res.output
    assert (toy_run / "render" / "direct-0-0.gif").is_file()
    res = runner.invoke(app, ["render", str(toy_run), "--method", "scratch", "--max-frames", "7"])
    assert res.exit_code == 0 and "(stopped at --max-frames)" in res.output
    assert "7 frames" in res.output


def test_render_a_plan_task_off_the_path_uses_its_last_attempt(toy_run):
    run = load(toy_run).runs[0]
    off_path = next(
        a for a in run.attempts["plan"] if a.task not in {b.task for b in run.chain("plan")}
    )
    latest = max(
        (a for a in run.attempts["plan"] if a.task == off_path.task), key=lambda a: a.iteration
    )
    res = runner.invoke(app, ["render", str(toy_run), "--task", off_path.label])
    assert res.exit_code == 0, res.output
    assert f"policy {latest.policy}" in res.output


def test_render_a_study_seed(tmp_path):
    cfg = _toy(tmp_path)
    res = runner.invoke(
        app,
        ["study", str(cfg), "--seeds", "2", "--methods", "plan", "--out", str(tmp_path / "s")],
    )
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["render", str(tmp_path / "s"), "--seed", "1"])
    assert res.exit_code == 0, res.output
    assert "(seed 1," in res.output and (tmp_path / "s" / "seed-1" / "render" / "plan-4-4.gif")


def test_a_changed_policy_file_is_refused(toy_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(toy_run, run)
    final = load(run).runs[0].chain("plan")[-1]
    (run / str(final.policy)).write_text(json.dumps({"task": {"x": 4.0, "y": 4.0}, "x": 1}))
    assert "SHA-256" in error_line(runner.invoke(app, ["render", str(run)]))
    (run / str(final.policy)).unlink()
    assert "is not stored" in error_line(runner.invoke(app, ["render", str(run)]))
    shutil.rmtree(run / "policies")
    assert "no policies stored" in error_line(runner.invoke(app, ["render", str(run)]))


def test_a_committed_study_has_no_policies_to_watch():
    study = ROOT / "docs" / "results" / "hard-2026-12-14" / "study"
    line = error_line(runner.invoke(app, ["render", str(study), "--out", "/nonexistent/a.gif"]))
    assert "no policies stored" in line and "docs/results" in line


def test_a_policy_that_is_not_the_tasks_is_refused_by_the_learner(toy_run, tmp_path):
    # the toy's policy file names its task; the store's checksum is recomputed to match, so
    # only the learner's own check (a transfer's) can refuse it
    import sqlite3

    from acg_core.files import sha256_of

    run = tmp_path / "run"
    shutil.copytree(toy_run, run)
    final = load(run).runs[0].chain("plan")[-1]
    path = run / str(final.policy)
    path.write_text(json.dumps({"learner": "toy", "task": {"x": 1.0, "y": 1.0}}))
    db = sqlite3.connect(run / "run.sqlite")
    with db:
        for key, files in db.execute("SELECT key, files FROM attempts").fetchall():
            rows = [
                [p, sha256_of(run / p) if p == final.policy else h] for p, h in json.loads(files)
            ]
            db.execute("UPDATE attempts SET files = ? WHERE key = ?", (json.dumps(rows), key))
    db.close()
    line = error_line(runner.invoke(app, ["render", str(run)]))
    assert "cannot be loaded to act" in line and "trained on 1-1, not 4-4" in line


# -- the HTML report ----------------------------------------------------------------------------
def test_html_report_embeds_a_gif_per_method(toy_run, tmp_path):
    res = runner.invoke(app, ["report", str(toy_run), "--format", "html", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    page = (tmp_path / "report.html").read_text()
    assert page.count("src='data:image/gif;base64,") == 3
    gifs = json.loads((tmp_path / "report.json").read_text())["gifs"]
    assert [g["method"] for g in gifs] == ["scratch", "direct", "plan"]
    run = load(toy_run).runs[0]
    assert {g["policy"] for g in gifs} == {str(run.chain(m)[-1].policy) for m in run.results}
    assert all(g["task"] == "4-4" and 0 < g["bytes"] < 300_000 for g in gifs)


@pytest.mark.slow
def test_html_report_without_policies_says_so(toy_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(toy_run, run)
    shutil.rmtree(run / "policies")
    res = runner.invoke(app, ["report", str(run), "--format", "html"])
    assert res.exit_code == 0, res.output
    page = (run / "report" / "report.html").read_text()
    assert "No GIF: no policies stored" in page and "data:image/gif" not in page
    assert "GIFs: no policies stored" in res.output


@NEEDS_CHROMIUM
def test_html_report_loads_in_chromium_with_every_image_decoded(toy_run, tmp_path):
    res = runner.invoke(app, ["report", str(toy_run), "--format", "html", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    page = tmp_path / "report.html"
    seen = check_page(page.resolve().as_uri(), str(chromium()))
    assert seen.ready_state == "complete"
    assert len(seen.images) == page.read_text().count("<img ") >= 4  # figures and 3 GIFs
    assert seen.broken_images == [] and seen.errors == []
    assert sum(alt.endswith("on 4-4") for alt, *_ in seen.images) == 3


@NEEDS_CHROMIUM
def test_the_page_check_sees_broken_images_and_console_errors(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text(
        "<html><body><img alt='x' src='data:image/gif;base64,R0lGOD'>"
        "<script>console.error('boom'); undefined_function()</script></body></html>"
    )
    seen = check_page(page.as_uri(), str(chromium()))
    assert [i[0] for i in seen.broken_images] == ["x"]
    assert any("boom" in e for e in seen.errors) and any("exception" in e for e in seen.errors)
