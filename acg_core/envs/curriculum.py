"""The training environment of a curriculum method: one environment per task, the task of
every episode chosen by an :class:`~acg_core.interfaces.EpisodeCurriculum`.

:class:`CurriculumEnvFactory` is the picklable recipe the engine hands the learner as
``make_env`` (the target's own factory goes in :attr:`AttemptSpec.eval_env`); calling it in the
worker builds a :class:`TaskSwitchingEnv`, which

* builds each task's environment (through the simulator, :class:`EnvFactory`) the first time
  the curriculum chooses the task, and checks that it has the spaces of the first one; on a
  box (``[space] kind = "box"``) a task off the grid gets its environment from the
  parametriser's physics of that point, and only the latest few such environments are kept
  (a continuous curriculum rarely samples a point twice);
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

from acg_core.envs.samples import SampledTasks
from acg_core.errors import CurriculumError
from acg_core.interfaces import EnvFactory, EpisodeCurriculum, Parametriser
from acg_core.task import Task, TaskSpace

__all__ = ["CurriculumEnvFactory", "CurriculumError", "SampledTasks"]


@dataclass(frozen=True)
class CurriculumEnvFactory(EnvFactory):
    """A picklable recipe for a curriculum method's training environment.

    An :class:`EnvFactory` of the target (what the method is judged on, so ``task``, ``physics``
    and ``simulator`` are the target's), whose call builds a :class:`TaskSwitchingEnv` instead.
    Make one with :meth:`of`.

    :param method: the curriculum method's name (for messages).
    :param curriculum: the configured curriculum (not started: each call starts a copy).
    :param tasks: each grid task's environment recipe, in the space's order (empty for a box
        without a grid).
    :param space: the run's task space.
    :param parametriser: the run's parametriser: on a box, any other point's physics
        (:meth:`factory`).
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
    parametriser: Parametriser | None = None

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
        target: EnvFactory | None = None,
        parametriser: Parametriser | None = None,
    ) -> CurriculumEnvFactory:
        """The recipe; ``target`` is the target's recipe (default: found among ``tasks``)."""
        target = target or next(f for f in tasks if f.task == space.target)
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
            parametriser=parametriser,
        )

    def factory(self, task: Task) -> EnvFactory:
        """The environment recipe of any ``task``: a grid task's own, else (a point of a box)
        one made from the parametriser's physics of the point.

        :raises CurriculumError: for a task outside the space.
        """
        for f in self.tasks:
            if f.task == task:
                return f
        space = self.space
        if space is None or not space.is_box or not space.contains(task):
            raise CurriculumError(
                f"curriculum method '{self.method}' chose task {task.label}, which is not a "
                f"task of the space ({_accepted(space, self.tasks)})"
            )
        if self.parametriser is None:
            raise CurriculumError(f"curriculum method '{self.method}': no parametriser")
        physics = self.parametriser.physics(task)
        return EnvFactory(self.simulator, task, physics, self.simulator_name)

    def __call__(self, render_mode: str | None = None) -> Any:
        """A new :class:`~acg_core.envs.switching.TaskSwitchingEnv` with a fresh copy of the
        curriculum (started by the environment)."""
        import copy

        from acg_core.envs.switching import TaskSwitchingEnv

        if self.curriculum is None or self.space is None:
            raise CurriculumError(f"curriculum method '{self.method}': incomplete recipe")
        return TaskSwitchingEnv(self, copy.deepcopy(self.curriculum), self.space)


def _accepted(space: TaskSpace | None, tasks: tuple[EnvFactory, ...]) -> str:
    if space is not None and space.is_box:
        bounds = ", ".join(
            f"{d.name} in [{d.bounds[0]:g}, {d.bounds[1]:g}]" for d in space.dimensions
        )
        return f"accepted: a point with {bounds}"
    return "accepted: " + ", ".join(f.task.label for f in tasks)
