"""The training environment of a curriculum method: one environment per task, the task of
every episode chosen by an :class:`~acg_core.interfaces.EpisodeCurriculum`.

:class:`CurriculumEnvFactory` is the picklable recipe the engine hands the learner as
``make_env`` (the target's own factory goes in :attr:`AttemptSpec.eval_env`); calling it in the
worker builds a :class:`TaskSwitchingEnv`, which

* builds each task's environment (through the simulator, :class:`EnvFactory`) the first time
  the curriculum chooses the task, and checks that it has the spaces of the first one;
* on ``reset`` asks the curriculum for the next task, and resets that task's environment (with
  a seed of its own, derived from the attempt's seed and the task, on its first reset);
* on every step adds up the episode's return (and tells the curriculum the step when it asks
  for steps); at the episode's end tells the curriculum the :class:`Episode`;
* hands the learner's value estimates to a curriculum that needs them (:meth:`accept_values`,
  :class:`~acg_core.interfaces.ValueReceiver`) and refuses to start an episode without them.

The timesteps the learner counts are the sum over tasks; :attr:`TaskSwitchingEnv.trained`
keeps them per task. The environment lives in :mod:`acg_core.envs.switching`, imported when it is
made (it needs gymnasium).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from acg_core.errors import CurriculumError
from acg_core.interfaces import EnvFactory, EpisodeCurriculum
from acg_core.task import TaskSpace

__all__ = ["CurriculumEnvFactory", "CurriculumError"]


@dataclass(frozen=True)
class CurriculumEnvFactory(EnvFactory):
    """A picklable recipe for a curriculum method's training environment.

    An :class:`EnvFactory` of the target (what the method is judged on, so ``task``, ``physics``
    and ``simulator`` are the target's), whose call builds a :class:`TaskSwitchingEnv` instead.
    Make one with :meth:`of`.

    :param method: the curriculum method's name (for messages).
    :param curriculum: the configured curriculum (not started: each call starts a copy).
    :param tasks: each task's environment recipe, in the space's order.
    :param space: the run's task space.
    :param threshold: the solve threshold (:attr:`CurriculumSetup.threshold`).
    :param seed: the attempt's seed; the curriculum's and the tasks' environments' come from it.
    :param learner: the learner's name (for the message when values are missing).
    """

    method: str = ""
    curriculum: EpisodeCurriculum | None = None
    tasks: tuple[EnvFactory, ...] = ()
    space: TaskSpace | None = None
    threshold: float = 0.0
    seed: int = 0
    learner: str = ""

    @classmethod
    def of(
        cls,
        method: str,
        curriculum: EpisodeCurriculum,
        tasks: tuple[EnvFactory, ...],
        space: TaskSpace,
        *,
        threshold: float,
        seed: int,
        learner: str = "",
    ) -> CurriculumEnvFactory:
        target = next(f for f in tasks if f.task == space.target)
        return cls(
            target.simulator,
            target.task,
            target.physics,
            target.simulator_name,
            method=method,
            curriculum=curriculum,
            tasks=tasks,
            space=space,
            threshold=threshold,
            seed=seed,
            learner=learner,
        )

    def __call__(self, render_mode: str | None = None) -> Any:
        """A new :class:`~acg_core.envs.switching.TaskSwitchingEnv` with a fresh copy of the
        curriculum (started by the environment)."""
        import copy

        from acg_core.envs.switching import TaskSwitchingEnv

        if self.curriculum is None or self.space is None or not self.tasks:
            raise CurriculumError(f"curriculum method '{self.method}': incomplete recipe")
        return TaskSwitchingEnv(self, copy.deepcopy(self.curriculum), self.space)
