"""The Syllabus adapters' tests need syllabus-rl 0.7 (the ``syllabus`` extra, in ``dev``)."""

from __future__ import annotations

import pytest

pytest.importorskip("syllabus", reason="syllabus-rl is the extra acg[syllabus]")
