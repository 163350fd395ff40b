"""Helpers for curriculum plugins (``acg_core.interfaces.EpisodeCurriculum``): the parts two
curricula would otherwise each write."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from acg_core.errors import OptionError
from acg_core.task import Task, TaskSpace

__all__ = ["check_labels", "progress", "stages"]


def check_labels(tasks: Any) -> tuple[str, ...] | None:
    """The option ``tasks`` (a list of task labels, or ``None``) as a tuple; an
    :class:`OptionError` for anything else."""
    if tasks is None:
        return None
    if (
        not isinstance(tasks, (list, tuple))
        or not tasks
        or not all(isinstance(t, str) for t in tasks)
    ):
        raise OptionError(
            "must be a list of task labels",
            key="tasks",
            value=tasks,
            accepted='a non-empty list of labels ending with the target, e.g. ["0.3-0.3", '
            '"1.5-1.5"]',
        )
    return tuple(tasks)


def stages(space: TaskSpace, labels: Sequence[str] | None) -> tuple[Task, ...]:
    """A fixed sequence's stages: the tasks ``labels`` names, in order, ending with the
    target; every task from the initial task outwards (:meth:`TaskSpace.outward`) when
    ``labels`` is ``None``. An :class:`OptionError` (key ``tasks``) otherwise."""
    if labels is None:
        return space.outward()
    by_label = {t.label: t for t in space.tasks}
    if any(label not in by_label for label in labels) or labels[-1] != space.target.label:
        raise OptionError(
            "must name tasks of the space and end with the target",
            key="tasks",
            value=list(labels),
            accepted=f"labels of {', '.join(by_label)}, the last {space.target.label}",
        )
    return tuple(by_label[label] for label in labels)


def progress(episode_return: float, threshold: float) -> float:
    """An episode's return as a success rate in [0, 1]: the share of the solve threshold it
    reached (1 at or above it; 0 for a threshold that is not positive and a return below)."""
    if episode_return >= threshold:
        return 1.0
    if threshold <= 0:
        return 0.0
    return max(0.0, min(1.0, episode_return / threshold))
