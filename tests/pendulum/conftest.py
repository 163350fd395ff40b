"""The ``backend`` fixture of the pendulum tests: every test taking it runs on both."""

from __future__ import annotations

import pytest

BACKEND_NAMES = ("mujoco", "pybullet")


@pytest.fixture(params=BACKEND_NAMES)
def backend(request: pytest.FixtureRequest) -> str:
    return request.param
