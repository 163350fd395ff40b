"""The ``backend`` fixture of the pendulum tests: every test taking it runs on both."""

from __future__ import annotations

import acg_pendulum  # noqa: F401  -- before any test imports mujoco: sets MUJOCO_GL=egl headless
import pytest

BACKEND_NAMES = ("mujoco", "pybullet")


@pytest.fixture(params=BACKEND_NAMES)
def backend(request: pytest.FixtureRequest) -> str:
    return request.param
