"""The zero-shot transfer map and the solved-fraction figure, from the committed hard study."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from acg_core.report import load
from acg_core.report.figures import _zero_shot, solved_fraction, transfer_heatmap

HARD = Path(__file__).resolve().parents[2] / "docs" / "results" / "hard" / "study"


def test_zero_shot_is_the_direct_baselines_first_evaluation() -> None:
    study = load(HARD)
    run = study.runs[0]
    zero = _zero_shot(run)
    direct = run.baseline("direct")
    assert set(zero) == {t for t in study.space.tasks if t != study.space.initial}
    for task, value in zero.items():
        assert direct[task].curve[0] == (0, value)
    drawn = transfer_heatmap(study)
    assert drawn is not None and drawn.name == "transfer_direct"
    target = study.space.target
    mean = np.mean([_zero_shot(r)[target] for r in study.runs])
    texts = [t.get_text() for t in drawn.figure.axes[0].texts]
    assert f"{mean:.0f}" in texts


def test_solved_fraction_counts_unsolved_seeds_without_dropping_them() -> None:
    study = load(HARD)
    drawn = solved_fraction(study)
    assert drawn is not None
    lines = drawn.figure.axes[0].get_lines()
    for line, method in zip(lines, ("scratch", "direct", "plan"), strict=True):
        solved = sum(r.summaries[method].target_solved for r in study.runs)
        assert line.get_ydata()[-1] == solved / len(study.runs)
        assert f"({solved}/{len(study.runs)} solved)" in line.get_label()
