"""Importing Syllabus 0.7, and the workarounds its curricula need on acg's stack (each is
tested in ``tests/syllabus/test_workarounds.py``).

* **Availability**: ``syllabus-rl`` is the optional extra ``acg[syllabus]``; without it every
  adapter refuses to be built with one line naming the extra (exit 2), while ``acg plugins
  list`` still lists them.
* **Global numpy error state**: importing ``syllabus.curricula`` runs
  ``np.seterr(all="raise")`` (in ``curricula/plr/task_sampler.py``), which would turn every
  later floating-point warning of the process — the simulator's, the learner's — into an
  exception. :func:`import_syllabus` restores the error state the process had.
* **A shared-memory block per process**: importing Syllabus creates a class-level
  ``ShareableList`` (``GymnasiumEvaluationWrapper.env_count`` in ``core/evaluator.py``) that is
  never released, so every process that imports it ends with the resource tracker's "leaked
  shared_memory objects" warning on stderr. acg uses no Syllabus evaluation wrapper;
  :func:`import_syllabus` releases the block once.
* **Debug output**: ``SequentialCurriculum.sample`` prints a line on every call; it is
  swallowed (:func:`quietly`).
* **Integer tasks**: prioritised level replay needs integer task labels; every adapter uses a
  ``DiscreteTaskSpace`` over the indices of the space's tasks and translates.
* **Learning progress under numpy 2**: ``Curriculum.sample`` tests ``task_dist != []``, which
  raises for the numpy array ``LearningProgress`` returns (its first ``sample()`` fails; fixed
  upstream, unreleased). The domain-randomisation and learning-progress adapters draw from the
  curriculum's ``_sample_distribution()`` themselves (:func:`draw`), with a generator seeded
  from the run seed rather than numpy's global one.
* **PLR replay schedule**: with the default ``replay_schedule = "proportionate"`` PLR raises
  once every task has been seen (its sampler then sends tasks to an evaluator's
  ``eval_curriculum``, an attribute it does not have); the adapter's default is ``"fixed"``.
* **PLR's per-step update drops the task**: ``PrioritizedLevelReplay.update_on_step`` takes a
  ``task`` argument and never stores it, so every rollout is scored as task 0 and no other task
  is ever "seen" (nothing is replayed). :func:`plr_step` feeds each step through
  ``update_on_step_batch`` (a batch of one), which records the task.

Two more of Syllabus 0.7's bugs are avoided rather than patched, and tested as such:

* ``TaskWrapper.reset(seed=...)`` without ``new_task`` takes the seed for a task (SB3 resets
  its environments with a seed, so every run would start on "task 7"): the adapters use no
  Syllabus environment wrapper; acg's :class:`~acg_core.envs.switching.TaskSwitchingEnv` is the
  wrapper, and its ``reset`` takes the task from the curriculum whatever the seed.
* ``SimulatedAnnealing`` overshoots its ``Box`` (``start + (end - start) * t / T`` on float32
  bounds, computed in float64, lands above ``high``): no adapter uses a continuous task space;
  every adapter chooses among the indices of the space's grid tasks.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
from collections.abc import Iterator
from types import ModuleType
from typing import Any

from acg_core.errors import PluginError

__all__ = ["EXTRA", "available", "draw", "import_syllabus", "plr_step", "quietly", "require"]

#: what to install for these adapters
EXTRA = 'pip install "acg[syllabus]" (or pip install -e ".[syllabus]" in a checkout)'


def available() -> bool:
    """Whether ``syllabus`` can be imported (found, not imported)."""
    return importlib.util.find_spec("syllabus") is not None


def require(name: str) -> None:
    """Refuse to build adapter ``name`` without Syllabus, naming the extra."""
    if not available():
        raise PluginError(f"curriculum '{name}' needs syllabus-rl, which is not installed: {EXTRA}")


def import_syllabus() -> tuple[ModuleType, ModuleType]:
    """``(syllabus.curricula, syllabus.task_space)``, imported with numpy's error state kept as
    it was."""
    import numpy as np

    saved = np.geterr()
    try:
        import syllabus.curricula as curricula
        import syllabus.task_space as task_space
    finally:
        np.seterr(**saved)
    _release_shared_counter()
    return curricula, task_space


_released = False


def _release_shared_counter() -> None:
    """Release the shared-memory block Syllabus allocates at import (once per process)."""
    global _released
    if _released:
        return
    from syllabus.core import evaluator

    counter = getattr(getattr(evaluator, "GymnasiumEvaluationWrapper", None), "env_count", None)
    if counter is not None:
        with contextlib.suppress(FileNotFoundError):
            counter.shm.close()
            counter.shm.unlink()
    _released = True


@contextlib.contextmanager
def quietly() -> Iterator[None]:
    """Swallow what Syllabus prints to stdout."""
    with contextlib.redirect_stdout(io.StringIO()):
        yield


def draw(distribution: Any, rng: Any) -> int:
    """An index drawn from ``distribution`` (probabilities, any sequence) with ``rng`` (a
    ``numpy.random.Generator``); uniform when the distribution is not a usable one."""
    import numpy as np

    p = np.asarray(distribution, dtype=float)
    if p.ndim != 1 or not len(p):
        raise ValueError(f"not a distribution over tasks: {distribution!r}")
    total = p.sum()
    if not np.all(np.isfinite(p)) or np.any(p < 0) or total <= 0:
        return int(rng.integers(len(p)))
    return int(rng.choice(len(p), p=p / total))


def plr_step(plr: Any, task: int, observation: Any, reward: float, done: bool) -> None:
    """Tell Syllabus's ``PrioritizedLevelReplay`` ``plr`` one training step on task index
    ``task`` (environment 0), with the task recorded: through ``update_on_step_batch``, since
    ``update_on_step`` drops it."""
    import numpy as np

    plr.update_on_step_batch(
        (
            np.array([task]),
            np.asarray(observation)[None],
            np.array([reward], dtype=np.float32),
            np.array([done]),
            np.array([False]),
            [{}],
            [0.0],
        ),
        env_id=0,
    )
