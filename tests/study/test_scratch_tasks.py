"""``[run] scratch_tasks = "target"``: the scratch baseline trains the target only, with the
same training run as the full baseline's target attempt; ``--resume`` with ``all`` adds the
rest; the report does not count a task that was not trained as unsolved."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.config.resolve import load_config
from acg_core.report import load
from acg_core.report.figures import baseline_heatmap
from acg_core.testing.kit import acg_process

from .helpers import write_config

runner = CliRunner()


def _scratch(out, config, *extra):
    res = runner.invoke(
        app, ["baseline", "scratch", str(config), "--out", str(out), "--plain", *extra]
    )
    assert res.exit_code == 0, res.output
    return json.loads((out / "scratch.json").read_text())


def _rows(result):
    return {r["label"]: r for r in result["tasks"]}


def test_target_only_is_the_full_baselines_target_attempt_and_resume_adds_the_rest(tmp_path):
    config = write_config(tmp_path)
    full = _rows(_scratch(tmp_path / "full", config))
    assert len(full) == 9

    part = _scratch(tmp_path / "part", config, "--scratch-tasks", "target")
    assert list(_rows(part)) == ["2-2"]
    assert _rows(part)["2-2"] == full["2-2"]  # the same training run (and policy file name)
    assert part["status"] == json.loads((tmp_path / "full" / "scratch.json").read_text())["status"]

    rest = _scratch(tmp_path / "part", config, "--resume", "--scratch-tasks", "all")
    assert _rows(rest) == full


def test_not_in_the_fingerprint(tmp_path):
    cfg = load_config(write_config(tmp_path))
    assert cfg.with_overrides(scratch_tasks="target").fingerprint() == cfg.fingerprint()


@pytest.mark.parametrize("where", ["config", "cli"])
def test_bad_value_is_one_line_exit_2(tmp_path, where):
    config = write_config(tmp_path)
    args = ["--scratch-tasks", "some"] if where == "cli" else []
    if where == "config":
        text = config.read_text().replace("[run]\n", '[run]\nscratch_tasks = "some"\n')
        config.write_text(text)
    proc = acg_process("baseline", "scratch", config, *args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "'some'" in lines[0] and "'target'" in lines[0]
    assert ("scratch_tasks" if where == "config" else "--scratch-tasks") in lines[0]
    assert not (tmp_path / "runs").exists()


def test_report_heatmap_counts_only_the_seeds_that_trained_a_task(tmp_path):
    """One seed trains every task, the other the target only: the other tasks are one seed's
    (no "1/2" from a seed that never trained them)."""
    config = write_config(tmp_path)
    study = tmp_path / "study"
    for seed, tasks in ((0, "all"), (1, "target")):
        out = study / f"seed-{seed}"
        res = runner.invoke(
            app,
            ["baseline", "scratch", str(config), "--out", str(out), "--seed", str(seed),
             "--scratch-tasks", tasks, "--plain"],
        )  # fmt: skip
        assert res.exit_code == 0, res.output
    data = load(study)
    drawn = baseline_heatmap(data, "scratch")
    assert drawn is not None
    texts = [t.get_text() for t in drawn.figure.axes[0].texts]
    seed0 = json.loads((study / "seed-0" / "scratch.json").read_text())
    unsolved_in_seed0 = [r for r in seed0["tasks"] if not r["solved"] and r["label"] != "2-2"]
    fractions = [t for t in texts if "/2" in t]
    # only the target was trained by both seeds: no other cell may say k/2
    assert len(fractions) <= 1
    assert sum("not solved" in t for t in texts) == len(unsolved_in_seed0) + (
        0 if any(r["solved"] for r in _target_rows(study)) else 1
    )


def _target_rows(study):
    for seed in (0, 1):
        result = json.loads((study / f"seed-{seed}" / "scratch.json").read_text())
        yield from (r for r in result["tasks"] if r["label"] == "2-2")


def test_report_reads_only_the_tasks_in_the_result_file(tmp_path):
    """A store that holds more scratch attempts than scratch.json lists (every task trained,
    then the result rewritten for the target only): the report shows the result's tasks."""
    config = write_config(tmp_path)
    out = tmp_path / "run"
    assert len(_rows(_scratch(out, config))) == 9
    assert list(_rows(_scratch(out, config, "--resume", "--scratch-tasks", "target"))) == ["2-2"]
    (run,) = load(out).runs
    assert [t.label for t in run.baseline("scratch")] == ["2-2"]
    drawn = baseline_heatmap(load(out), "scratch")
    assert drawn is not None
    texts = [t.get_text() for t in drawn.figure.axes[0].texts]
    assert sum(t == "not run" for t in texts) == 8
