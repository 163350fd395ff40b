"""``ray_address`` left out means a Ray instance of the run's own, even when another cluster
on this machine was started by ``ray start`` (or ``ray.cluster_utils.Cluster``), which
records its address in ``/tmp/ray/ray_current_cluster``, or when ``RAY_ADDRESS`` is set:
Ray's own ``ray.init()`` joins either, with the other cluster's workers, environment and
``sys.path`` (a CI run on this machine failed so: an env package on the run's ``PYTHONPATH``
was missing in a worker of another test's cluster)."""

from __future__ import annotations

import pytest

ray = pytest.importorskip("ray")
from ray.cluster_utils import Cluster  # noqa: E402

pytestmark = pytest.mark.timeout(300)


@pytest.fixture(scope="module")
def other_cluster():
    """A cluster this test does not connect to: a head without CPUs and one node of 3 CPUs."""
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    c.add_node(num_cpus=3)
    try:
        yield c
    finally:
        c.shutdown()


def _own_instance(executor) -> tuple[str, float]:
    """The GCS address the executor's driver is connected to, and its cluster's CPUs."""
    context = executor.ray.get_runtime_context()
    return context.gcs_address, executor.ray.cluster_resources().get("CPU", 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("ray_address_variable", [False, True])
def test_no_address_starts_an_instance_of_its_own(other_cluster, monkeypatch, ray_address_variable):
    from acg_core.execution.ray.executor import RayExecutor

    if ray_address_variable:
        monkeypatch.setenv("RAY_ADDRESS", other_cluster.address)
    else:
        monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert not ray.is_initialized()
    with RayExecutor(num_cpus=1) as executor:
        address, cpus = _own_instance(executor)
        assert executor.workers == 1
    assert address != other_cluster.address and cpus == 1.0
    assert not ray.is_initialized()


@pytest.mark.slow
def test_auto_still_joins_the_running_cluster(other_cluster, monkeypatch):
    """``ray_address = "auto"`` is how a run joins the cluster ``ray start`` left running."""
    from acg_core.execution.ray.executor import RayExecutor

    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    with RayExecutor("auto") as executor:
        address, cpus = _own_instance(executor)
        assert executor.workers == 3
    assert address == other_cluster.address and cpus == 3.0
