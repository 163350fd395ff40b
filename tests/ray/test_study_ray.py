"""``acg study`` on Ray: the seeds run at once on the shared cluster, with the same results
as seed by seed."""

from __future__ import annotations

import io
import json
import threading

import pytest

from acg_core.config.resolve import load_config
from acg_core.events import AttemptStarted
from acg_core.execution import SerialExecutor
from acg_core.session.study import Study
from acg_core.tui import StudyLog

from ..study.helpers import write_config
from .test_ray_executor import _strip

pytestmark = pytest.mark.timeout(600)


def _results(study_dir, seeds):
    """Each seed's result files; a baseline row's policy by its content, since with attempts
    in parallel the plan may have run (and the baseline copied) an attempt exact skipping
    would not have started serially: the same training run, under the plan's file name."""
    out = {}
    for seed in seeds:
        folder = study_dir / f"seed-{seed}"
        for name in ("scratch.json", "direct.json", "curriculum.json"):
            result = _strip(json.loads((folder / name).read_text()))
            for row in result.get("tasks", ()):
                row["policy"] = (folder / row["policy"]).read_bytes() if row["policy"] else None
            out[(seed, name)] = result
    return out


def _record(study_dir):
    record = json.loads((study_dir / "study.json").read_text())
    for run in record["runs"]:
        run.pop("wall_seconds")
        for method in run["methods"].values():
            method.pop("wall_seconds", None)
    record.get("totals", {}).pop("wall_seconds", None)
    return {k: v for k, v in record.items() if k not in ("updated", "wall_seconds", "environment")}


@pytest.mark.slow
def test_seeds_run_at_once_and_give_the_same_study(tmp_path, toy_manager, ray_executor):
    cfg = load_config(write_config(tmp_path, seconds=0.002))
    seeds = (0, 1)
    Study(cfg, 2, tmp_path / "one", manager=toy_manager).run(SerialExecutor())
    threads: set[str] = set()

    def watch(event):
        if isinstance(event, AttemptStarted):
            threads.add(threading.current_thread().name)

    log = io.StringIO()
    runner = Study(cfg, 2, tmp_path / "ray", manager=toy_manager, listeners=[watch, StudyLog(log)])
    record = runner.run(ray_executor)
    # the log names each engine line's own seed: "run started seed=S method=M ... seed=S"
    started = [line.split() for line in log.getvalue().splitlines() if " run started " in line]
    assert len(started) == 2 * 3
    for words in started:
        seeds_named = [w for w in words if w.startswith("seed=")]
        assert len(seeds_named) == 2 and seeds_named[0] == seeds_named[1], words
    assert record.status == "complete"
    assert len(threads) == 2  # one engine per seed, at once
    assert _results(tmp_path / "ray", seeds) == _results(tmp_path / "one", seeds)
    assert _record(tmp_path / "ray") == _record(tmp_path / "one")
