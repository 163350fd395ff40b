"""Two episode-level curricula with no dependency: ``uniform`` (domain randomisation over the
grid, or over the box of a ``[space] kind = "box"``) and ``sequence`` (the grid from the
initial task to the target, a stage gated by the solve rule). They are real methods of a study
(``[study] methods``) and the fast test double of the curriculum kind; ``docs/curricula.md``
says what each does.
"""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

from acg_core.curricula import check_labels, stages
from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum
from acg_core.task import Task, TaskSpace
from acg_core.validate import integer

__all__ = ["FixedSequence", "Uniform"]


class Uniform(EpisodeCurriculum):
    """Domain randomisation: every episode's task uniformly at random from the whole grid, or
    on a box (``[space] kind = "box"``) any point of the box, uniformly (seeded from the run
    seed)."""

    label = "domain randomisation (uniform)"
    continuous = True

    def __init__(self) -> None:
        self._tasks: tuple[Task, ...] = ()
        self._box: TaskSpace | None = None
        self._rng = random.Random(0)

    def start(self, setup: CurriculumSetup) -> None:
        self._tasks = setup.tasks
        self._box = setup.box
        self._rng = random.Random(setup.seed)

    def sample(self) -> Task:
        if self._box is not None:
            return self._box.sample(self._rng)[0]
        return self._rng.choice(self._tasks)

    def update(self, episode: Episode) -> None:
        """Domain randomisation ignores what it hears."""

    def __repr__(self) -> str:
        return "Uniform()"


class FixedSequence(EpisodeCurriculum):
    """A fixed sequence of tasks, one stage each: training stays on a stage's task until the
    mean return of its last ``episodes`` training episodes reaches the solve threshold, then
    moves to the next; the last stage (the target) lasts to the end.

    :param tasks: the stages' task labels, in order, ending with the target (default: every
        task of the grid from the initial task outwards, :meth:`TaskSpace.outward`).
    :param episodes: how many of a stage's latest training episodes are averaged (default 5,
        the SB3 learners' ``eval_episodes``).
    """

    label = "fixed sequence (gated)"

    def __init__(self, tasks: Sequence[str] | None = None, episodes: int = 5) -> None:
        self.labels = check_labels(tasks)
        self.episodes = integer("episodes", episodes, low=1, accepted="an integer >= 1")
        self._stages: tuple[Task, ...] = ()
        self._stage = 0
        self._returns: deque[float] = deque(maxlen=self.episodes)
        self._advanced: list[int] = []
        self._heard = 0

    def check(self, space: TaskSpace) -> None:
        stages(space, self.labels)

    def start(self, setup: CurriculumSetup) -> None:
        self._stages = stages(setup.space, self.labels)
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
