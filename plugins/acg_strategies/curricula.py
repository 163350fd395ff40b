"""Two episode-level curricula with no dependency: ``uniform`` (domain randomisation over the
grid) and ``sequence`` (the grid from the initial task to the target, a stage gated by the solve
rule). They are real methods of a study (``[study] methods``) and the fast test double of the
curriculum kind; ``docs/curricula.md`` says what each does.
"""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

from acg_core.errors import OptionError
from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum
from acg_core.task import Task, TaskSpace
from acg_core.validate import integer

__all__ = ["FixedSequence", "Uniform", "sequence_order"]


class Uniform(EpisodeCurriculum):
    """Domain randomisation: every episode's task uniformly at random from the whole grid
    (seeded from the run seed)."""

    label = "domain randomisation (uniform)"

    def __init__(self) -> None:
        self._tasks: tuple[Task, ...] = ()
        self._rng = random.Random(0)

    def start(self, setup: CurriculumSetup) -> None:
        self._tasks = setup.tasks
        self._rng = random.Random(setup.seed)

    def sample(self) -> Task:
        return self._rng.choice(self._tasks)

    def update(self, episode: Episode) -> None:
        """Domain randomisation ignores what it hears."""

    def __repr__(self) -> str:
        return "Uniform()"


def sequence_order(space: TaskSpace) -> tuple[Task, ...]:
    """Every task of ``space`` from the initial task outwards: by distance from the initial
    task, ties in the space's order, the target moved last (it is the final stage)."""
    initial, target = space.initial, space.target
    rest = sorted(
        (t for t in space.tasks if t != target),
        key=lambda t: (space.distance(initial, t), space.index(t)),
    )
    return (*rest, target)


class FixedSequence(EpisodeCurriculum):
    """A fixed sequence of tasks, one stage each: training stays on a stage's task until the
    mean return of its last ``episodes`` training episodes reaches the solve threshold, then
    moves to the next; the last stage (the target) lasts to the end.

    :param tasks: the stages' task labels, in order, ending with the target (default: every
        task of the grid from the initial task outwards, :func:`sequence_order`).
    :param episodes: how many of a stage's latest training episodes are averaged (default 5,
        the SB3 learners' ``eval_episodes``).
    """

    label = "fixed sequence (gated)"

    def __init__(self, tasks: Sequence[str] | None = None, episodes: int = 5) -> None:
        if tasks is not None and (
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
        self.labels = tuple(tasks) if tasks is not None else None
        self.episodes = integer("episodes", episodes, low=1, accepted="an integer >= 1")
        self._stages: tuple[Task, ...] = ()
        self._stage = 0
        self._returns: deque[float] = deque(maxlen=self.episodes)
        self._advanced: list[int] = []
        self._heard = 0

    def check(self, space: TaskSpace) -> None:
        self._order(space)

    def _order(self, space: TaskSpace) -> tuple[Task, ...]:
        if self.labels is None:
            return sequence_order(space)
        by_label = {t.label: t for t in space.tasks}
        unknown = [label for label in self.labels if label not in by_label]
        if unknown or self.labels[-1] != space.target.label:
            raise OptionError(
                "must name tasks of the space and end with the target",
                key="tasks",
                value=list(self.labels),
                accepted=f"labels of {', '.join(by_label)}, the last {space.target.label}",
            )
        return tuple(by_label[label] for label in self.labels)

    def start(self, setup: CurriculumSetup) -> None:
        self._stages = self._order(setup.space)
        self._threshold = setup.threshold
        self._stage = 0
        self._returns.clear()

    @property
    def stage(self) -> Task:
        """The task of the stage under way."""
        return self._stages[self._stage]

    def sample(self) -> Task:
        return self.stage

    def update(self, episode: Episode) -> None:
        self._heard += 1
        if episode.task != self.stage or self._stage == len(self._stages) - 1:
            return
        self._returns.append(episode.episode_return)
        full = len(self._returns) == self.episodes
        if full and sum(self._returns) / self.episodes >= self._threshold:
            self._stage += 1
            self._advanced.append(self._heard)
            self._returns.clear()

    def summary(self) -> Mapping[str, Any]:
        return {
            "stage": self._stage,
            "stages": len(self._stages),
            "task": self.stage.label,
            "advanced_after_episodes": list(self._advanced),
        }

    def __repr__(self) -> str:
        return f"Sequence(tasks={self.labels!r}, episodes={self.episodes})"
