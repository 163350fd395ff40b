"""``docs/pendulum.md`` documents the constants the code has: its table of constants, presets
and ranges is checked row by row against :mod:`acg_pendulum.constants`."""

from __future__ import annotations

from pathlib import Path

import pytest
from acg_pendulum.constants import CHOICES, PARAMETERS, preset_constants

DOC = Path(__file__).resolve().parents[2] / "docs" / "pendulum.md"


def _rows() -> dict[str, list[str]]:
    rows = {}
    for line in DOC.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0].startswith("`") and cells[0].endswith("`"):
            rows[cells[0].strip("`")] = cells[1:]
    return rows


def _number(text: str) -> float:
    return float(text.replace(",", ""))


def test_every_constant_is_documented_with_its_presets_and_range() -> None:
    rows = _rows()
    assert set(rows) == set(PARAMETERS) | set(CHOICES)
    robo, gym = preset_constants("roboschool"), preset_constants("gymnasium")
    for name, spec in PARAMETERS.items():
        unit, r, g, valid, meaning = rows[name]
        assert unit == (spec.unit or "—"), name
        assert _number(r) == pytest.approx(robo[name], rel=1e-9), name
        assert _number(g) == pytest.approx(gym[name], rel=1e-9), name
        low, high = (_number(v) for v in valid.split("–"))
        assert (low, high) == (pytest.approx(spec.low), pytest.approx(spec.high)), name
        assert meaning == spec.doc, name
    for name, choices in CHOICES.items():
        _, r, g, valid, _ = rows[name]
        assert (r, g) == (robo[name], gym[name])
        assert valid == ", ".join(f"`{c}`" for c in choices)
