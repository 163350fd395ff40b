"""The environment a run was made on is recorded, and a change is said."""

from __future__ import annotations

import json
import logging
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from acg_core.results.environment import Environment, capture, differences
from acg_core.testing.kit import acg_process, run_toy, toy_config


def _data() -> dict[str, Any]:
    return toy_config({"x": 0.0}, {"x": 2.0}, n=3, budget=1500)


def _rewrite(store: Path, **changes: Any) -> None:
    """Make the store look as if another machine had created it."""
    with sqlite3.connect(store) as db:
        (text,) = db.execute("SELECT value FROM meta WHERE key = 'environment'").fetchone()
        env = {**json.loads(text), **changes}
        db.execute("UPDATE meta SET value = ? WHERE key = 'environment'", (json.dumps(env),))


def test_results_and_store_record_this_environment(tmp_path: Path, toy_manager: Any) -> None:
    result = run_toy(_data(), tmp_path, toy_manager)
    here = capture()
    assert Environment.from_json(result["environment"]) == here
    assert here.packages["acg"] and here.packages["numpy"] and here.python
    from acg_core.storage.store import RunStore

    store = RunStore.read_only(tmp_path)
    try:
        assert store.environment == here
    finally:
        store.close()


def test_resume_under_another_environment_warns(
    tmp_path: Path, toy_manager: Any, caplog: Any
) -> None:
    run_toy(_data(), tmp_path, toy_manager, method="scratch")
    _rewrite(tmp_path / "run.sqlite", cpu="AMD EPYC 7B13", torch_isa="AVX2")
    with caplog.at_level(logging.WARNING, logger="acg"):
        run_toy(_data(), tmp_path, toy_manager, method="scratch", resume=True)
    messages = [r.getMessage() for r in caplog.records if r.name == "acg"]
    assert len(messages) == 1 and "another environment" in messages[0]
    assert "AMD EPYC 7B13" in messages[0] and "stored attempts are reused" in messages[0]


def test_resume_in_the_same_environment_is_quiet(
    tmp_path: Path, toy_manager: Any, caplog: Any
) -> None:
    run_toy(_data(), tmp_path, toy_manager, method="scratch")
    with caplog.at_level(logging.WARNING, logger="acg"):
        run_toy(_data(), tmp_path, toy_manager, method="scratch", resume=True)
    assert not [r for r in caplog.records if r.name == "acg"]


def test_the_report_notes_seeds_made_elsewhere(tmp_path: Path, toy_manager: Any) -> None:
    from acg_core.config.loader import parse_config
    from acg_core.report import load
    from acg_core.session.study import Study

    Study(parse_config(_data(), path="t.toml"), 2, tmp_path, manager=toy_manager).run()
    _rewrite(tmp_path / "seed-1" / "run.sqlite", packages={**capture().packages, "torch": "9.9"})
    notes = load(tmp_path).notes
    assert any("seed 1 ran under another environment" in n and "torch" in n for n in notes)


def test_differences_name_what_changed() -> None:
    a = capture()
    b = Environment.from_json({**a.to_json(), "cpu": "other", "threads": {"OMP_NUM_THREADS": "4"}})
    changed = differences(a, b)
    assert any(c.startswith("cpu ") for c in changed)
    assert any(c.startswith("OMP_NUM_THREADS=") for c in changed)
    assert differences(a, a) == []


def test_the_cli_prints_the_warning_on_stderr(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from acg_core.cli import app

    config = tmp_path / "toy.toml"
    config.write_text(
        "[run]\nbudget = 1500\nthreshold = 100.0\n[space]\ninitial = { x = 0.0 }\n"
        'target = { x = 2.0 }\nn = 3\n[parametriser]\nname = "toy"\n[simulator]\nname = "toy"\n'
        '[learner]\nname = "toy"\n'
    )
    out = str(tmp_path / "run")
    runner = CliRunner()
    assert runner.invoke(app, ["baseline", "scratch", str(config), "--out", out]).exit_code == 0
    _rewrite(Path(out) / "run.sqlite", python="3.99.0")
    res = runner.invoke(app, ["baseline", "scratch", str(config), "--out", out, "--resume"])
    assert res.exit_code == 0, res.output
    assert "acg: warning:" in res.stderr and "python 3.99.0" in res.stderr


@pytest.mark.slow
def test_resume_without_thread_variables_set_is_quiet(tmp_path: Path) -> None:
    """A user who sets no thread variable: the first run's store is written after the process
    pool has set them to 1, the resume checks before it starts. Both must record the same
    (a false "another environment (MKL_NUM_THREADS=1 vs None)" warning before the fix)."""

    limits = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")
    root = Path(__file__).resolve().parents[2]
    cfg = tmp_path / "toy.toml"
    text = (root / "examples" / "toy.toml").read_text()
    cfg.write_text(text.replace("seconds_per_eval = 0.004", "seconds_per_eval = 0"))

    def plan(*extra: str) -> str:
        res = acg_process(
            "plan", cfg, "--out", "r", "--plain", *extra, cwd=tmp_path, timeout=300, without=limits
        )
        assert res.returncode == 0, res.stderr
        return res.stdout + res.stderr

    plan("--workers", "2")
    assert "another environment" not in plan("--workers", "2", "--resume")
    assert "another environment" not in plan("--workers", "1", "--resume")
