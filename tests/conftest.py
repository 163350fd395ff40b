"""Shared test helpers: an isolated plugin manager and a toy-run builder."""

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
    else is installed (datasette's habit)."""
    import acg_costs
    import acg_strategies
    import acg_toy

    from acg_core.plugin.manager import PluginManager

    pm = PluginManager(autoload=False)
    pm.register(acg_toy, "toy")
    pm.register(acg_costs, "costs")
    pm.register(acg_strategies, "strategies")
    return pm
