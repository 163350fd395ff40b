"""Shared by every test: one BLAS thread, MuJoCo's OpenGL platform chosen first, and the
isolated toy plugin manager (the rest of what tests share is the kit,
:mod:`acg_core.testing.kit`)."""

from __future__ import annotations

import os

# one thread per process for BLAS/torch in tests, like the workers
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

# before any test module imports MuJoCo (pytest.importorskip("mujoco") does): MuJoCo picks its
# OpenGL platform at its first import, and the pendulum plugin chooses EGL on a headless machine
import acg_pendulum  # noqa: E402, F401
import pytest  # noqa: E402


@pytest.fixture
def toy_manager():
    """A plugin manager with only the toy, cost and strategy plugins, isolated from whatever
    else is installed (datasette's habit): the kit's :func:`isolated_manager`."""
    from acg_core.testing.kit import isolated_manager

    return isolated_manager("acg_toy", "acg_costs", "acg_strategies")
