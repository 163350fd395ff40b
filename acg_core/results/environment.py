"""The software and hardware a run was made on.

Reinforcement learning amplifies the last bit of a floating-point result, and torch's and
BLAS's kernels differ by CPU, so the same seed and configuration give the same curriculum only
on the same versions and the same kind of CPU (``docs/results.md``, "What reproduces"). Every
run store, result file and ``study.json`` records an :class:`Environment`; ``acg report`` shows
it and warns when the runs of one study differ in it, and ``--resume`` under another one warns
(the stored attempts stay valid; new ones may differ).
"""

from __future__ import annotations

import importlib.metadata as md
import os
import platform
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache

from acg_core.results.fields import DICT, Field, JsonRecord, Layout, optional_record

__all__ = [
    "ENVIRONMENT_FIELD",
    "PACKAGES",
    "THREAD_LIMITS",
    "THREAD_VARIABLES",
    "Environment",
    "capture",
    "differences",
    "limit_threads",
]

#: distributions whose versions change results
PACKAGES = (
    "acg",
    "numpy",
    "torch",
    "stable-baselines3",
    "sbx-rl",
    "jax",
    "jaxlib",
    "gymnasium",
    "mujoco",
    "pybullet",
)
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "OPENBLAS_CORETYPE",
)
#: the thread counts every executor sets to 1 for its attempts unless the user set them
THREAD_LIMITS = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


def limit_threads() -> None:
    """One thread per attempt for BLAS/OpenMP unless the user set these variables."""
    for var in THREAD_LIMITS:
        os.environ.setdefault(var, "1")


def _attempt_threads() -> dict[str, str | None]:
    """The thread variables as the attempts see them (after :func:`limit_threads`), whether or
    not this process has applied it yet: a store made before an executor started and one
    checked after must not differ."""
    return {v: os.environ.get(v, "1" if v in THREAD_LIMITS else None) for v in THREAD_VARIABLES}


@dataclass(frozen=True)
class Environment(JsonRecord):
    """Versions, CPU and thread settings (``None``: not installed or not known)."""

    python: str
    packages: Mapping[str, str | None]
    machine: str
    cpu: str | None
    torch_isa: str | None
    threads: Mapping[str, str | None] = field(default_factory=dict)

    layout = Layout(
        Field("python"),
        Field("packages", DICT, default={}),
        Field("machine", default=""),
        Field("cpu", default=None),
        Field("torch_isa", default=None),
        Field("threads", DICT, default={}),
    )

    def summary(self) -> str:
        """One line: what decides whether results reproduce exactly."""
        versions = ", ".join(f"{k} {v}" for k, v in self.packages.items() if v)
        return f"Python {self.python}, {versions}; {self.cpu or self.machine}" + (
            f", torch ISA {self.torch_isa}" if self.torch_isa else ""
        )


def _version(name: str) -> str | None:
    try:
        return md.version(name)
    except md.PackageNotFoundError:
        return None


def _cpu() -> str | None:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def _torch_isa() -> str | None:
    """The instruction set torch dispatches its CPU kernels to (``AVX2``, ``AVX512``, …)."""
    if _version("torch") is None:
        return None
    try:
        import torch

        return str(torch.backends.cpu.get_cpu_capability())
    except Exception:  # an old or broken torch: the version still says which
        return None


@cache
def capture() -> Environment:
    """This process's environment (computed once)."""
    return Environment(
        python=platform.python_version(),
        packages={name: _version(name) for name in PACKAGES},
        machine=f"{platform.system()} {platform.machine()}",
        cpu=_cpu(),
        torch_isa=_torch_isa(),
        threads=_attempt_threads(),
    )


def differences(a: Environment, b: Environment) -> list[str]:
    """What differs between two environments, one phrase each (empty: the same)."""
    out = []
    for key in ("python", "machine", "cpu", "torch_isa"):
        if getattr(a, key) != getattr(b, key):
            out.append(f"{key} {getattr(a, key)} vs {getattr(b, key)}")
    for name in sorted(set(a.packages) | set(b.packages)):
        if a.packages.get(name) != b.packages.get(name):
            out.append(f"{name} {a.packages.get(name)} vs {b.packages.get(name)}")
    for var in sorted(set(a.threads) | set(b.threads)):
        if a.threads.get(var) != b.threads.get(var):
            out.append(f"{var}={a.threads.get(var)} vs {b.threads.get(var)}")
    return out


#: how every result file records its :class:`Environment`: written when known (older files lack
#: it; an empty object reads as ``None``)
ENVIRONMENT_FIELD = Field("environment", optional_record(Environment), default=None, omit="none")
