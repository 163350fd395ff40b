"""The first report a new user reads (issue 24, finding 10): after ``acg plan`` alone it leads
with the curriculum, the iteration maps and the learning curves, and says in one line how to
add the baselines; the maps' "skipped" cells are legible and in the legend; the curves' task
labels stay clear of the title."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from acg_core.report import load
from acg_core.report.figures import iteration_map, target_curves
from acg_core.testing.kit import Project

pytestmark = pytest.mark.slow

#: exact skipping leaves candidates of the first iteration unattempted with this cost
SKIPPING = {
    "run": {"initial_budget": 20_000},
    "cost": {"alpha": -0.25},
    "search": {"exact_skip": True},
}


def _planned(tmp_path: Path, **overrides: object) -> Project:
    project = Project(tmp_path, "toy", **overrides)
    done = project.acg("plan", "CONFIG", "--out", "r", "--plain")
    assert done.exit_code == 0, done.output
    return project


def test_a_plan_only_report_leads_with_the_curriculum_and_one_line_on_the_baselines(
    tmp_path: Path,
) -> None:
    project = _planned(tmp_path)
    done = project.acg("report", "r", "--format", "html", "--out", "h")
    assert done.exit_code == 0, done.output
    lines = done.output.splitlines()
    assert lines[0] == "plan: solved: 0-0 → 1-1 → 2-2 → 3-3 → 4-4"
    notes = [line for line in lines if line.startswith("note: ")]
    assert len(notes) == 1, notes  # not five notes on what is missing
    hint = notes[0].removeprefix("note: ")
    assert "`acg baseline scratch CONFIG --out r`" in hint
    assert "`acg baseline direct CONFIG --out r`" in hint and "`acg study CONFIG`" in hint

    page = project.path("h", "report.html").read_text()
    sections = re.findall(r"<h2>(.*?)</h2>", page)
    assert sections[:2] == ["The curriculum", "Figures"]
    assert "Timesteps to solve the target, per method" not in sections  # empty without baselines
    assert "Paired per-seed differences" not in sections
    first = page[page.index("<h2>The curriculum</h2>") : page.index("<h2>Figures</h2>")]
    assert "seed 0: solved: 0-0 (1.0k) → 1-1 (2.3k)" in first
    assert re.findall(r"<p class='note'>(.*?)</p>", page) == [hint.replace("'", "&#x27;")]

    report = json.loads(project.path("h", "report.json").read_text())
    assert report["notes"] == [hint]
    assert report["curriculum"][0].startswith("seed 0: solved: 0-0 (1.0k)")
    names = [f["name"] for f in report["figures"]]
    assert names[0] == "iteration_seed0_1" and "curves_target" in names


def test_a_report_with_baselines_keeps_its_comparisons_and_says_nothing_of_adding_them(
    tmp_path: Path,
) -> None:
    project = _planned(tmp_path)
    for kind in ("scratch", "direct"):
        assert project.acg("baseline", kind, "CONFIG", "--out", "r", "--plain").exit_code == 0
    done = project.acg("report", "r", "--format", "html", "--out", "h")
    assert done.exit_code == 0, done.output
    assert "no baselines yet" not in done.output
    sections = re.findall(r"<h2>(.*?)</h2>", project.path("h", "report.html").read_text())
    assert sections[0] == "The curriculum"
    assert "Timesteps to solve the target, per method" in sections


def test_skipped_cells_are_legible_and_in_the_legend(tmp_path: Path) -> None:
    _planned(tmp_path, **SKIPPING)
    run = load(tmp_path / "r").runs[0]
    view = next(v for v in run.iterations() if v.skipped)
    ax = iteration_map(run, view).figure.axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("skipped") for t in legend), legend
    words = [t for t in ax.texts if t.get_text() == "skipped"]
    assert len(words) == len(view.skipped)
    for word in words:  # dark, no smaller than the other cells' words, on a white box
        assert word.get_fontsize() >= 7 and word.get_bbox_patch() is not None


def test_the_curves_task_labels_stay_clear_of_the_title(tmp_path: Path) -> None:
    # labels as long as a real family's (0.5-0.5, 1.5-1.5)
    _planned(tmp_path, space={"initial": {"x": 0.0, "y": 0.0}, "target": {"x": 2.0, "y": 2.0}})
    figure = target_curves(load(tmp_path / "r")).figure
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    renderer = canvas.get_renderer()
    ax = figure.axes[0]
    title = ax.title.get_window_extent(renderer)
    labels = [t for t in ax.texts if t.get_text().startswith("→")]
    assert labels
    for label in labels:
        assert not label.get_window_extent(renderer).overlaps(title), label.get_text()
