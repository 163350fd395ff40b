"""One Ray instance per test module (Ray's start-up takes seconds), started by the tests.

Its workers get a temporary directory of their own (``TMPDIR``), different from the driver's,
so every Ray test also runs without a shared temporary directory.
"""

from __future__ import annotations

import pytest

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def ray_cluster(tmp_path_factory):
    """A local two-CPU Ray instance; yields the workers' temporary directory."""
    worker_tmp = tmp_path_factory.mktemp("worker-tmp")
    ray.init(
        address="local",  # not another test's cluster (tests/ray/test_local_instance.py)
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {"TMPDIR": str(worker_tmp)}},
    )
    try:
        yield worker_tmp
    finally:
        ray.shutdown()


@pytest.fixture
def ray_executor(ray_cluster):
    from acg_core.execution.ray.executor import RayExecutor

    with RayExecutor(cancel_grace=2.0) as executor:  # joins the module's instance
        yield executor
