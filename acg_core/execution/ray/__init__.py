"""The Ray executor (`executor`), its batches (`batches`) and the policy files that travel
between the driver and a Ray worker (`policy_files`). Imported only for `--executor ray`.
"""

from __future__ import annotations

from acg_core.execution.ray.batches import (
    RayBatches,
    batch_task,
)
from acg_core.execution.ray.executor import (
    INSTALL,
    RayExecutor,
)
from acg_core.execution.ray.policy_files import (
    PolicyFiles,
)

__all__ = [
    "INSTALL",
    "PolicyFiles",
    "RayBatches",
    "RayExecutor",
    "batch_task",
]
