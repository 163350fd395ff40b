"""The held-out test set in ``acg report`` (issue 23, item 4): the share of the test set each
method masters over training and at the end, its statistics over seeds (IQM, mean with a
seeded bootstrap interval, paired differences against Algorithm 1 over common seeds), the two
figures, and a report unchanged for a study without test-set evaluations."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from acg_core.errors import AcgError
from acg_core.report import Tables, build_report, load, text_summary
from acg_core.report.data import RunData, StudyData
from acg_core.report.held_out import held_out_data, held_out_stat, step_values
from acg_core.report.held_out_figures import mean_band
from acg_core.results import MethodSummary
from acg_core.results.held_out import HeldOutEvaluation, HeldOutPoint, held_out_curve
from acg_core.storage.store import RunStore
from acg_core.task import Dimension, Task, TaskSpace
from acg_core.testing.kit import Project

THRESHOLD = 100.0


def _grid(p: int = 2, n: int = 3) -> TaskSpace:
    return TaskSpace([Dimension.linspace(f"d{k}", 0.0, 1.0, n) for k in range(p)])


def _box(p: int = 2) -> TaskSpace:
    return TaskSpace(
        [Dimension(f"d{k}", (0.0, 1.0), low=0.0, high=1.0) for k in range(p)], grid=False
    )


def _evaluations(
    method: str, timesteps: int, tasks: list[Task], mastered: int, policy: str = ""
) -> list[HeldOutEvaluation]:
    """``method``'s policy at ``timesteps`` on ``tasks``, mastering the first ``mastered``."""
    name = policy or f"{method}-{timesteps}.zip"
    return [
        HeldOutEvaluation(
            method, timesteps, name, t, 7, THRESHOLD + (1 if k < mastered else -1), 10, THRESHOLD
        )
        for k, t in enumerate(tasks)
    ]


def _run(seed: int, space: TaskSpace, held_out: list[HeldOutEvaluation], tmp: Path) -> RunData:
    methods = ("scratch", "direct", "plan") if space.grid is not None else ("scratch",)
    config = {
        "run": {"threshold": THRESHOLD, "budget": 1000, "seed": seed},
        "space": space.to_dict(),
    }
    return RunData(
        seed,
        tmp / f"seed-{seed}",
        space,
        config,
        {m: None for m in methods},
        {},
        {m: MethodSummary.pending() for m in methods},
        held_out=tuple(held_out),
    )


def _study(runs: list[RunData], tmp: Path) -> StudyData:
    return StudyData(tmp, "study", runs, None)


def _shares_study(
    tmp: Path, shares: dict[str, list[int]], space: TaskSpace | None = None
) -> StudyData:
    """One seed per entry of each list: the method's final policy masters that many of the
    test set (the space's grid, or 10 points of the box)."""
    space = _grid() if space is None else space
    tasks = (
        list(space.grid)
        if space.grid is not None
        else list(space.sample(np.random.default_rng(0), 10))
    )
    seeds = max(len(v) for v in shares.values())
    runs = []
    for s in range(seeds):
        rows = []
        for m, per_seed in shares.items():
            if s < len(per_seed):
                rows += _evaluations(m, 500, tasks, 0)  # an earlier policy: nothing mastered
                rows += _evaluations(m, 1000, tasks, per_seed[s])
        runs.append(_run(s, space, rows, tmp))
    return _study(runs, tmp)


# -- curve and statistics -------------------------------------------------------------------
def test_known_shares_give_the_known_iqm_mean_and_a_seeded_bootstrap_interval(tmp_path):
    # 9 test tasks; scratch's final policies master 0, 3, 6, 9 of them on seeds 0..3
    study = _shares_study(tmp_path, {"scratch": [0, 3, 6, 9], "plan": [9, 9, 9, 9]})
    data = held_out_data(study)
    assert data is not None
    s = data.stats["scratch"]
    values = [0.0, 100 / 3, 200 / 3, 100.0]
    assert s.n == 4 and s.per_seed == pytest.approx(dict(enumerate(values)))
    assert s.mean == pytest.approx(50.0)
    assert s.iqm == pytest.approx(float(stats.trim_mean(values, 0.25)))  # the middle two: 50
    assert s.iqm == pytest.approx(50.0)
    assert s.ci_low is not None and s.ci_high is not None
    assert 0.0 <= s.ci_low < 50.0 < s.ci_high <= 100.0
    assert held_out_stat(s.per_seed) == s  # seeded: the same interval every time
    plan = data.stats["plan"]
    assert (plan.iqm, plan.mean, plan.ci_low, plan.ci_high) == (100.0, 100.0, 100.0, 100.0)


def test_iqm_trims_the_outer_quarters():
    s = held_out_stat({0: 0.0, 1: 10.0, 2: 20.0, 3: 30.0, 4: 40.0, 5: 50.0, 6: 60.0, 7: 1000.0})
    assert s.iqm == pytest.approx(35.0)  # the middle four: 20, 30, 40, 50
    assert s.mean == pytest.approx(1210.0 / 8)
    one = held_out_stat({0: 40.0, 1: None})
    assert (one.iqm, one.mean, one.ci_low, one.ci_high, one.n) == (40.0, 40.0, None, None, 1)
    assert one.excluded == [1]


def test_a_seeds_share_is_carried_forward_to_the_next_point_and_past_its_last():
    points = [HeldOutPoint(100, "a", 1, 4), HeldOutPoint(300, "b", 3, 4)]
    got = step_values(points, [50, 100, 200, 300, 1000])
    assert np.isnan(got[0])
    assert got[1:].tolist() == [0.25, 0.25, 0.75, 0.75]


def test_the_mean_band_carries_a_seed_that_stopped_early(tmp_path):
    space = _grid(1, 4)
    tasks = list(space.grid or ())
    early = _evaluations("scratch", 100, tasks, 2)  # seed 0 stopped at 100 with 2/4
    late = _evaluations("scratch", 100, tasks, 0) + _evaluations("scratch", 400, tasks, 4)
    study = _study([_run(0, space, early, tmp_path), _run(1, space, late, tmp_path)], tmp_path)
    data = held_out_data(study)
    assert data is not None
    xs, mean, low, high = mean_band(data.methods["scratch"])
    assert xs.tolist() == [100.0, 400.0]
    assert mean.tolist() == [0.25, 0.75]  # at 400 seed 0 still counts with its 0.5
    assert low[1] == pytest.approx(0.5) and high[1] == pytest.approx(1.0)


def test_paired_differences_against_plan_over_common_seeds(tmp_path):
    # scratch was evaluated on seeds 0 and 1 only; plan on 0, 1, 2
    study = _shares_study(tmp_path, {"plan": [9, 6, 3], "scratch": [3, 6]})
    data = held_out_data(study)
    assert data is not None
    (paired,) = data.paired
    assert paired.comparison == "plan - scratch"
    assert paired.stat.n == 2 and paired.stat.excluded == [2]
    assert paired.stat.per_seed[0] == pytest.approx(100 * 6 / 9)
    assert paired.stat.per_seed[1] == pytest.approx(0.0)
    assert paired.stat.mean == pytest.approx(100 * 3 / 9)
    assert data.stats["scratch"].excluded == [2]


def test_missing_evaluations_are_named(tmp_path):
    space = _grid()
    tasks = list(space.grid or ())
    rows = _evaluations("plan", 1000, tasks[:5], 2)  # 5 of the 9 tasks
    run = _run(0, space, rows, tmp_path)
    run.results["scratch"] = object()  # type: ignore[assignment]  # finished, not evaluated
    data = held_out_data(_study([run], tmp_path))
    assert data is not None
    assert data.test_set.kind == "grid" and len(data.test_set.tasks) == 9
    assert data.missing == (
        "seed 0: scratch has no test-set evaluation",
        "seed 0: plan's policy at 1.0k timesteps was evaluated on 5 of 9 test tasks",
    )


def test_a_last_policy_evaluated_on_part_of_the_test_set_has_no_share_at_the_end(tmp_path):
    """An interrupted study: seed 1's last policy was evaluated on 5 of 9 tasks (all mastered);
    5 of 5 is no 56 % of the set, so that seed has no value at the end (it read 100 %)."""
    space = _grid()
    tasks = list(space.grid or ())
    whole = _evaluations("scratch", 1000, tasks, 3)
    part = _evaluations("scratch", 500, tasks, 0) + _evaluations("scratch", 1000, tasks[:5], 5)
    runs = [_run(0, space, whole, tmp_path), _run(1, space, part, tmp_path)]
    data = held_out_data(_study(runs, tmp_path))
    assert data is not None
    s = data.stats["scratch"]
    assert s.per_seed == {0: pytest.approx(100 / 3), 1: None} and s.n == 1
    assert s.excluded == [1]


def test_the_test_set_says_grid_or_sampled(tmp_path):
    grid = held_out_data(_shares_study(tmp_path, {"scratch": [1]}))
    assert grid is not None and grid.test_set.describe() == "9 tasks: the space's grid"
    box = _shares_study(tmp_path, {"scratch": [1]}, _box())
    box.runs[0].config["evaluation"] = {"tasks": 10, "every": 0, "seed": 3}
    sampled = held_out_data(box)
    assert sampled is not None and sampled.test_set.kind == "sampled"
    assert sampled.test_set.describe() == "10 tasks sampled uniformly from the box (seed 3)"


def test_no_evaluations_no_held_out_data(tmp_path):
    study = _study([_run(0, _grid(), [], tmp_path)], tmp_path)
    assert held_out_data(study) is None
    assert Tables.of(study).held_out is None


def test_without_scipy_a_test_sets_statistics_are_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "scipy", None)  # import scipy raises ImportError
    with pytest.raises(AcgError, match=r"need SciPy, which is not installed here: pip install"):
        held_out_stat({0: 10.0, 1: 20.0})


# -- the report's files -----------------------------------------------------------------------
def _csv_header(path: Path) -> list[str]:
    with path.open(newline="") as f:
        return next(csv.reader(f))


@pytest.mark.parametrize(
    "space",
    [_grid(1, 5), _grid(2, 3), _grid(3, 2), _box(1), _box(2), _box(3)],
    ids=["grid-1d", "grid-2d", "grid-3d", "sampled-1d", "sampled-2d", "sampled-3d"],
)
def test_both_figures_are_written(tmp_path, space):
    study = _shares_study(tmp_path, {"scratch": [1, 2, 3], "plan": [4, 4]}, space)
    report = build_report(tmp_path, tmp_path / "out", "png", study=study)
    for name in ("held_out_curve.png", "held_out_map.png"):
        path = tmp_path / "out" / name
        assert path in report.files and path.stat().st_size > 1000
    figures = json.loads((tmp_path / "out" / "report.json").read_text())["figures"]
    caption = next(f["caption"] for f in figures if f["name"] == "held_out_map")
    assert ("first two" in caption) == (len(space.dimensions) > 2)


def test_methods_csv_gains_the_column_only_when_rows_exist(tmp_path):
    without = _study([_run(0, _grid(), [], tmp_path)], tmp_path)
    build_report(tmp_path, tmp_path / "a", "png", study=without)
    assert not any(c.startswith("held_out") for c in _csv_header(tmp_path / "a" / "methods.csv"))
    assert not (tmp_path / "a" / "held_out_curve.png").exists()
    assert "held_out" not in json.loads((tmp_path / "a" / "report.json").read_text())
    assert not any("held-out" in line for line in text_summary(without))

    study = _shares_study(tmp_path, {"scratch": [0, 3, 6, 9], "plan": [9, 9, 9, 9]})
    build_report(tmp_path, tmp_path / "b", "png", study=study)
    with (tmp_path / "b" / "methods.csv").open(newline="") as f:
        rows = {r["method"]: r for r in csv.DictReader(f)}
    assert rows["scratch"]["held_out_mastered_iqm"] == "50"
    assert rows["scratch"]["held_out_mastered_mean"] == "50"
    assert rows["scratch"]["held_out_mastered_n"] == "4"
    assert rows["scratch"]["held_out_mastered_per_seed"] == "0:0;1:33.3333;2:66.6667;3:100"
    assert rows["direct"]["held_out_mastered_n"] == "0"
    with (tmp_path / "b" / "paired.csv").open(newline="") as f:
        paired = [r for r in csv.DictReader(f) if r["measure"] == "held_out_mastered_percent"]
    assert [(r["comparison"], r["n_pairs"], r["mean"]) for r in paired] == [
        ("plan - scratch", "4", "50")
    ]
    held = json.loads((tmp_path / "b" / "report.json").read_text())["held_out"]
    assert held["test_set"]["tasks"] == 9 and held["methods"]["scratch"]["iqm"] == pytest.approx(50)


def test_the_report_text_says_the_test_set_and_the_share_at_the_end(tmp_path):
    study = _shares_study(tmp_path, {"scratch": [0, 3, 6, 9], "plan": [9, 9, 9, 9]})
    lines = text_summary(study)
    start = lines.index(
        "held-out test set: 9 tasks: the space's grid; % of the test set mastered at the end "
        "(IQM, mean [95% bootstrap CI] over seeds)"
    )
    scratch, plan, paired = lines[start + 1 : start + 4]
    assert scratch.startswith("  scratch: IQM 50.0%, mean 50.0% [")
    assert scratch.endswith("(n=4; 0: 0.0, 1: 33.3, 2: 66.7, 3: 100.0)")
    assert plan == (
        "  curriculum (Algorithm 1): IQM 100.0%, mean 100.0% [100.0, 100.0] "
        "(n=4; 0: 100.0, 1: 100.0, 2: 100.0, 3: 100.0)"
    )
    assert paired.startswith(
        "  plan - scratch, % mastered at the end (paired per seed): IQM +50.0 points, "
        "mean +50.0 points ["
    )


def test_the_html_report_shows_both_figures(tmp_path):
    study = _shares_study(tmp_path, {"scratch": [1, 2], "plan": [4, 4]})
    build_report(tmp_path, tmp_path / "h", "html", study=study)
    page = (tmp_path / "h" / "report.html").read_text()
    assert "held-out test set: share mastered over training" in page
    assert "held-out test set: mastered per task" in page
    assert "<b>held-out test set</b>: 9 tasks: the space&#x27;s grid" in page
    section = page[page.index("<h2>The held-out test set</h2>") : page.index("<h2>Per seed</h2>")]
    assert "<td class='l'>plan - scratch</td>" in section
    build_report(
        tmp_path, tmp_path / "n", "html", study=_study([_run(0, _grid(), [], tmp_path)], tmp_path)
    )
    assert "held-out" not in (tmp_path / "n" / "report.html").read_text()


# -- a real study's stores ---------------------------------------------------------------------
@pytest.mark.slow
def test_the_report_of_a_real_toy_study_with_a_test_set(tmp_path):
    """``acg study`` with ``[evaluation] tasks = "grid"`` (the toy learner, checkpoints every
    1000 timesteps), then ``acg report``: the shares are the stores' (``RunStore.held_out``)."""
    project = Project(tmp_path, "toy", evaluation={"tasks": "grid", "every": 1000})
    done = project.acg("study", "CONFIG", "--seeds", "2", "--out", "st", "--plain")
    assert done.exit_code == 0, done.output
    finals: dict[str, dict[int, float]] = {}
    for seed in (0, 1):
        store = RunStore.read_only(project.path("st", f"seed-{seed}"))
        try:
            rows = store.held_out()
        finally:
            store.close()
        for m in ("scratch", "direct", "plan"):
            finals.setdefault(m, {})[seed] = 100 * held_out_curve(rows, m)[-1].share
    done = project.acg("report", "st", "--out", "rep")
    assert done.exit_code == 0, done.output
    lines = done.output.splitlines()
    tasks = len(load(project.path("st")).space.tasks)
    assert f"held-out test set: {tasks} tasks: the space's grid; % of the test set mastered " in (
        done.output
    )
    assert not [line for line in lines if line.startswith("note: held-out")]  # none missing
    for name in ("held_out_curve.png", "held_out_map.png"):
        assert project.path("rep", name).stat().st_size > 1000
    with project.path("rep", "methods.csv").open(newline="") as f:
        rows_csv = {r["method"]: r for r in csv.DictReader(f)}
    for m, per_seed in finals.items():
        assert rows_csv[m]["held_out_mastered_n"] == "2"
        assert float(rows_csv[m]["held_out_mastered_mean"]) == pytest.approx(
            sum(per_seed.values()) / 2, abs=1e-4
        )
