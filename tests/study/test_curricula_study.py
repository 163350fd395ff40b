"""Curriculum methods in a study, end to end on the toy plugin: `acg study` runs them beside the
three (same seeds, the scratch baseline's seed on the target), a study made without them is
resumed with them added, and `acg report` tabulates and draws them (docs/curricula.md)."""

from __future__ import annotations

import csv
import json
import shutil
import sqlite3
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.testing.kit import error_line

from .helpers import write_config

runner = CliRunner()
STUDY = """
[study]
methods = ["plan", "direct", "scratch", "uniform", "seq"]
curriculum_budget = 8000

[curricula.seq]
name = "sequence"
tasks = ["0-0", "1-1", "2-2"]
"""


def _config(folder: Path, extra: str = STUDY) -> Path:
    cfg = write_config(folder)
    cfg.write_text(cfg.read_text() + extra)
    return cfg


def _study(cfg: Path, out: Path, *args: str) -> str:
    res = runner.invoke(
        app, ["study", str(cfg), "--seeds", "2", "--out", str(out), "--plain", *args]
    )
    assert res.exit_code == 0, res.output
    return res.output


def _rows(run_dir: Path, sql: str, args: tuple = ()) -> list[tuple]:
    with sqlite3.connect(run_dir / "run.sqlite") as db:
        return db.execute(sql, args).fetchall()


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("curricula")
    out = folder / "out"
    _study(_config(folder), out)
    return out


@pytest.mark.slow
def test_curriculum_methods_run_beside_the_three_with_their_accounting(study_dir):
    record = json.loads((study_dir / "study.json").read_text())
    assert record["methods"] == ["scratch", "direct", "plan", "uniform", "seq"]
    assert record["config"]["curriculum_budget"] == 8000
    for run in record["runs"]:
        folder = study_dir / run["directory"]
        for method in ("uniform", "seq"):
            summary = run["methods"][method]
            result = json.loads((folder / f"{method}.json").read_text())
            ((solved, timesteps, budget, seed, info),) = _rows(
                folder,
                "SELECT solved, timesteps, budget, seed, info FROM attempts WHERE method = ?",
                (method,),
            )
            assert budget == 8000
            # the whole training is the method's path and search; solved: at the evaluation
            assert summary["search_timesteps"] == timesteps == result["totals"]["search_timesteps"]
            assert summary["target_solved"] == bool(solved)
            assert summary["path_timesteps"] == (timesteps if solved else None)
            trained = json.loads(info)["curriculum"]["trained"]
            assert sum(trained.values()) == timesteps
            # common random numbers: the scratch baseline's seed on the target
            ((scratch_seed,),) = _rows(
                folder,
                "SELECT seed FROM attempts WHERE method = 'scratch' AND label = '2-2'",
            )
            assert seed == scratch_seed
        # the sequence trains 0-0, then 1-1, then 2-2 only
        seq = json.loads(_rows(folder, "SELECT info FROM attempts WHERE method = 'seq'")[0][0])[
            "curriculum"
        ]
        assert set(seq["trained"]) <= {"0-0", "1-1", "2-2"}
        assert seq["stages"] == 3


def test_a_second_run_reuses_every_curriculum_attempt(study_dir, tmp_path):
    out = tmp_path / "again"
    shutil.copytree(study_dir, out)
    cfg = _config(tmp_path)
    before = json.loads((out / "study.json").read_text())
    output = _study(cfg, out, "--resume", "--methods", "uniform,seq")
    assert "attempt started" not in output
    after = json.loads((out / "study.json").read_text())
    for a, b in zip(before["runs"], after["runs"], strict=True):
        for m in ("uniform", "seq"):
            assert a["methods"][m]["search_timesteps"] == b["methods"][m]["search_timesteps"]


@pytest.mark.slow
def test_a_study_made_without_curricula_is_resumed_with_them(tmp_path):
    out = tmp_path / "out"
    _study(write_config(tmp_path, name="plain.toml"), out)
    before = json.loads((out / "study.json").read_text())
    assert before["methods"] == ["scratch", "direct", "plan"]
    output = _study(_config(tmp_path, STUDY), out, "--resume", "--methods", "uniform")
    assert "method=uniform" in output and "method=plan" not in output
    after = json.loads((out / "study.json").read_text())
    assert after["status"] == "incomplete"  # seq is still pending
    for a, b in zip(before["runs"], after["runs"], strict=True):
        assert b["methods"]["seq"]["status"] == "pending"
        assert b["methods"]["uniform"]["status"] in ("solved", "unsolved")
        for m in ("scratch", "direct", "plan"):
            assert a["methods"][m] == b["methods"][m]


def test_report_tabulates_and_draws_the_curriculum_methods(study_dir, tmp_path):
    out = tmp_path / "report"
    res = runner.invoke(app, ["report", str(study_dir), "--out", str(out), "--format", "html"])
    assert res.exit_code == 0, res.output
    assert "uniform (episode curriculum): target solved" in res.output
    assert "seq (episode curriculum) reached the target" in res.output
    record = json.loads((study_dir / "study.json").read_text())
    with (out / "methods.csv").open() as f:
        rows = {r["method"]: r for r in csv.DictReader(f)}
    assert list(rows) == ["scratch", "direct", "plan", "uniform", "seq"]
    for m in ("uniform", "seq"):
        solved = [r["methods"][m] for r in record["runs"] if r["methods"][m]["target_solved"]]
        assert int(rows[m]["target_solved"]) == len(solved)
        assert rows[m]["search_n"] == str(len(solved))
    report = json.loads((out / "report.json").read_text())
    assert set(report["headline"]["curricula"]) == {"uniform", "seq"}
    html = (out / "report.html").read_text()
    assert "seq (episode curriculum)" in html
    figures = {f["name"]: f["caption"] for f in report["figures"]}
    assert "episode curriculum" in figures["curves_target"]
    assert "episode curriculum" in figures["solved_fraction"]


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        ('[study]\nmethods = ["plan", "curriculum"]\n', "study.methods = 'curriculum'"),
        ('[study]\nmethods = ["plan", "nope"]\n', "curricula.nope.name = 'nope'"),
        ('[study]\nmethods = ["plan"]\n[curricula.x]\nname = "uniform"\n', "curricula.x"),
        ("[study]\ncurriculum_budget = 0\n", "study.curriculum_budget = 0"),
        (
            '[study]\nmethods = ["seq"]\n[curricula.seq]\nname = "sequence"\ntasks = ["9-9"]\n',
            "curricula.seq.tasks",
        ),
        ('[study]\nmethods = ["u"]\n[curricula.u]\nname = "uniform"\nwild = 1\n', "curricula.u"),
    ],
)
def test_bad_curriculum_configuration_is_error_line(tmp_path, extra, expected):
    cfg = _config(tmp_path, "\n" + extra)
    line = error_line(
        runner.invoke(app, ["study", str(cfg), "--seeds", "1", "--out", str(tmp_path / "o")])
    )
    assert expected in line, line
    assert "test" not in line or str(cfg) in line


def test_unknown_method_on_the_command_line(tmp_path):
    cfg = _config(tmp_path)
    line = error_line(
        runner.invoke(
            app, ["study", str(cfg), "--out", str(tmp_path / "o"), "--methods", "plan,dr"]
        )
    )
    assert "--methods" in line and "uniform, seq" in line


@pytest.mark.slow
def test_a_study_interrupted_during_a_curriculum_method_resumes_at_its_attempt(
    tmp_path, toy_manager
):
    """Resume is at attempt granularity: the interrupted curriculum attempt is trained again
    from its start, every finished attempt (another seed's curriculum method included) is
    reused, and the study ends as an uninterrupted one does."""
    from acg_core.config.resolve import load_config
    from acg_core.events import AttemptProgressed, AttemptStarted
    from acg_core.session.study import Study

    from .helpers import stored_keys

    cfg = load_config(_config(tmp_path))
    fresh = Study(cfg, 2, tmp_path / "fresh", manager=toy_manager).run().to_json()
    started: list[tuple[str, int]] = []

    def note_starts(event):
        if isinstance(event, AttemptStarted):
            started.append((event.method, event.seed))

    def interrupt_the_second_uniform(event):
        note_starts(event)
        second = sum(m == "uniform" for m, _ in started) == 2
        if (
            second
            and isinstance(event, AttemptProgressed)
            and event.method == "uniform"
            and event.timesteps >= 1000
        ):
            raise KeyboardInterrupt

    out = tmp_path / "study"
    with pytest.raises(KeyboardInterrupt):
        Study(cfg, 2, out, manager=toy_manager, listeners=[interrupt_the_second_uniform]).run()
    record = json.loads((out / "study.json").read_text())
    by_seed = {r["seed"]: r["methods"] for r in record["runs"]}
    assert record["status"] == "incomplete"
    assert by_seed[0]["uniform"]["status"] in ("solved", "unsolved")
    assert by_seed[1]["uniform"]["status"] == "interrupted"
    assert by_seed[0]["seq"]["status"] == by_seed[1]["seq"]["status"] == "pending"
    assert not _rows(out / "seed-1", "SELECT 1 FROM attempts WHERE method = 'uniform'")
    before = stored_keys(out)
    cut = [s for m, s in started if m == "uniform"][1]

    started.clear()
    resumed = Study(cfg, 2, out, resume=True, manager=toy_manager, listeners=[note_starts])
    record = resumed.run().to_json()
    assert record["status"] == "complete"
    # trained again: only the interrupted uniform attempt, and the two pending seq attempts
    assert sorted(m for m, _ in started) == ["seq", "seq", "uniform"]
    assert ("uniform", cut) in started
    after = stored_keys(out)
    assert {k: after[k] for k in before} == before  # nothing finished was rewritten

    def outcomes(rec):
        return {
            r["seed"]: {
                m: {k: v for k, v in s.items() if k != "wall_seconds"}
                for m, s in r["methods"].items()
            }
            for r in rec["runs"]
        }

    assert outcomes(record) == outcomes(fresh)
