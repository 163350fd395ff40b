"""Bad input exits 2 with one line; other shapes of task space are drawn or skipped with a note."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.config.resolve import load_config
from acg_core.report import build_report
from acg_core.session.study import Study
from acg_core.testing.kit import error_line

from .helpers import write_config

runner = CliRunner()


def test_bad_study_and_report_input(tmp_path):
    cfg = write_config(tmp_path)
    assert "--seeds = 0" in error_line(
        runner.invoke(app, ["study", str(cfg), "--seeds", "0", "--out", str(tmp_path / "o")])
    )
    assert not (tmp_path / "o").exists()
    assert "--workers = 0" in error_line(
        runner.invoke(app, ["study", str(cfg), "--workers", "0", "--out", str(tmp_path / "o")])
    )
    assert "no such file" in error_line(runner.invoke(app, ["study", str(tmp_path / "nope.toml")]))
    (tmp_path / "file").write_text("")
    assert "not writable" in error_line(
        runner.invoke(app, ["study", str(cfg), "--out", str(tmp_path / "file" / "s")])
    )
    line = error_line(runner.invoke(app, ["report", str(tmp_path / "empty")]))
    assert "not a run directory" in line and "study" in line
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "run.sqlite").write_text("not a database")
    assert "not a readable acg run store" in error_line(
        runner.invoke(app, ["report", str(tmp_path / "junk")])
    )
    res = runner.invoke(
        app, ["study", str(cfg), "--seeds", "1", "--out", str(tmp_path / "s"), "--plain"]
    )
    assert res.exit_code == 0, res.output
    line = error_line(runner.invoke(app, ["report", str(tmp_path / "s"), "--format", "pdf"]))
    assert "--format = 'pdf'" in line and "png, svg, html" in line
    before = (tmp_path / "s" / "study.json").read_text()
    assert "--resume" in error_line(
        runner.invoke(app, ["study", str(cfg), "--seeds", "1", "--out", str(tmp_path / "s")])
    )
    assert (tmp_path / "s" / "study.json").read_text() == before
    other = write_config(tmp_path, target={"x": 2.0, "y": 1.0}, name="other.toml")
    line = error_line(
        runner.invoke(app, ["study", str(other), "--out", str(tmp_path / "s"), "--resume"])
    )
    assert "different configuration" in line


@pytest.mark.slow
def test_one_dimension_is_a_strip_and_three_are_noted(tmp_path, toy_manager):
    one = load_config(
        write_config(tmp_path, initial={"x": 0.0}, target={"x": 2.0}, name="one.toml")
    )
    Study(one, 2, tmp_path / "one", manager=toy_manager).run()
    rep = build_report(tmp_path / "one")
    names = {p.name for p in rep.files}
    assert {"heatmap_scratch.png", "heatmap_direct.png", "curves_target.png"} <= names
    three = load_config(
        write_config(
            tmp_path,
            initial={"x": 0.0, "y": 0.0, "z": 0.0},
            target={"x": 1.0, "y": 1.0, "z": 1.0},
            n=2,
            name="three.toml",
        )
    )
    Study(three, 1, tmp_path / "three", manager=toy_manager).run()
    rep = build_report(tmp_path / "three", fmt="svg")
    assert any("3 dimensions" in n for n in rep.notes)
    names = {p.name for p in rep.files}
    assert "curves_target.svg" in names and not any(
        n.startswith(("heatmap", "iteration")) for n in names
    )
    assert (
        json.loads((tmp_path / "three" / "report" / "report.json").read_text())["notes"]
        == rep.notes
    )
