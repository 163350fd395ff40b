"""Syllabus 0.7's curricula as acg curricula (``docs/curricula.md``).

Each adapter holds only its validated options until :meth:`start` (in the process that
trains), which imports Syllabus (:func:`~acg_syllabus._compat.import_syllabus`) and builds the
Syllabus curriculum over a ``DiscreteTaskSpace`` of the space's task indices. An episode's
``progress`` is its return as a share of the solve threshold (:func:`acg_core.curricula.progress`).
Syllabus draws from numpy's global generator; :meth:`start` seeds it from the run seed (and an
SB3 learner seeds it again from the attempt's seed when it builds its model), so a run is
reproducible for its seed.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

from acg_core.curricula import check_labels, progress, stages
from acg_core.errors import OptionError
from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum, ValueFunction
from acg_core.task import Task, TaskSpace
from acg_core.validate import integer, number

from ._compat import draw, import_syllabus, plr_step, quietly, require

__all__ = [
    "SyllabusDomainRandomization",
    "SyllabusLearningProgress",
    "SyllabusPLR",
    "SyllabusSequential",
]


class _Adapter(EpisodeCurriculum):
    """What every adapter shares: the task indices, the seeded generator, the episode hook."""

    #: the registered name (for the missing-extra message)
    name = ""

    def __init__(self) -> None:
        require(self.name)
        self._tasks: tuple[Task, ...] = ()
        self._index: dict[Task, int] = {}
        self._threshold = 0.0
        self._c: Any = None
        self._rng: Any = None

    def start(self, setup: CurriculumSetup) -> None:
        import numpy as np

        self._tasks = setup.tasks
        self._index = {t: i for i, t in enumerate(setup.tasks)}
        self._threshold = setup.threshold
        np.random.seed(setup.seed % 2**32)
        self._rng = np.random.default_rng(setup.seed)
        curricula, task_space = import_syllabus()
        self._c = self._build(curricula, task_space.DiscreteTaskSpace(len(setup.tasks)), setup)

    def _build(self, curricula: Any, space: Any, setup: CurriculumSetup) -> Any:
        raise NotImplementedError

    def _task(self, index: Any) -> Task:
        return self._tasks[int(index)]

    def sample(self) -> Task:
        with quietly():
            chosen = self._c.sample(k=1)
        return self._task(chosen[0])

    def update(self, episode: Episode) -> None:
        self._c.update_on_episode(
            episode.episode_return,
            episode.length,
            self._index[episode.task],
            progress(episode.episode_return, self._threshold),
            env_id=0,
        )

    def __getstate__(self) -> dict[str, Any]:
        # a started curriculum is not sent anywhere: only the options travel
        state = dict(self.__dict__)
        state["_c"] = None
        state["_rng"] = None
        return state


class SyllabusDomainRandomization(_Adapter):
    """Syllabus's ``DomainRandomization``: every episode's task uniformly from the grid."""

    name = "syllabus-dr"
    label = "domain randomisation (Syllabus)"

    def _build(self, curricula: Any, space: Any, setup: CurriculumSetup) -> Any:
        return curricula.DomainRandomization(space)

    def sample(self) -> Task:
        return self._task(draw(self._c._sample_distribution(), self._rng))

    def __repr__(self) -> str:
        return "SyllabusDomainRandomization()"


class SyllabusSequential(_Adapter):
    """Syllabus's ``SequentialCurriculum`` over one task per stage, each stage gated by acg's
    solve rule on training episodes: the mean return of the stage's last ``episodes`` episodes
    on its task reaches the threshold.

    :param tasks: the stages' labels, ending with the target (default: every task from the
        initial task outwards, :meth:`TaskSpace.outward`).
    :param episodes: episodes averaged by the gate (default 5).
    """

    name = "syllabus-sequential"
    label = "fixed sequence (Syllabus)"

    def __init__(self, tasks: Sequence[str] | None = None, episodes: int = 5) -> None:
        super().__init__()
        self.labels = check_labels(tasks)
        self.episodes = integer("episodes", episodes, low=1, accepted="an integer >= 1")
        self._returns: deque[float] = deque(maxlen=self.episodes)
        self._stages: tuple[Task, ...] = ()

    def check(self, space: TaskSpace) -> None:
        stages(space, self.labels)

    def _build(self, curricula: Any, space: Any, setup: CurriculumSetup) -> Any:
        self._stages = stages(setup.space, self.labels)
        self._returns.clear()
        gate = [self._gate] * (len(self._stages) - 1)
        return curricula.SequentialCurriculum([self._index[t] for t in self._stages], gate, space)

    def _gate(self) -> bool:
        full = len(self._returns) == self.episodes
        return full and sum(self._returns) / self.episodes >= self._threshold

    @property
    def stage(self) -> int:
        return int(self._c._curriculum_index)

    def update(self, episode: Episode) -> None:
        before = self.stage
        if episode.task == self._stages[before]:
            self._returns.append(episode.episode_return)
        super().update(episode)
        if self.stage != before:
            self._returns.clear()

    def summary(self) -> Mapping[str, Any]:
        if self._c is None:
            return {}
        return {"stage": self.stage, "stages": len(self._stages)}

    def __repr__(self) -> str:
        return f"SyllabusSequential(tasks={self.labels!r}, episodes={self.episodes})"


_UNIT = "a number from 0 to 1"
_PLR_STRATEGIES = ("value_l1", "gae", "one_step_td_error", "positive_value_loss")
_SCHEDULES = ("fixed", "proportionate")


class SyllabusPLR(_Adapter):
    """Syllabus's ``PrioritizedLevelReplay``: tasks replayed in proportion to their score
    (default ``value_l1``, the mean absolute GAE), from the learner's value estimates — for the
    SB3 learners the critic at the actor's action, ``Q₁(s, μ(s))``. A learner that offers no
    value estimates is refused (the attempt fails naming it).

    :param strategy: the score (``value_l1``, ``gae``, ``one_step_td_error``,
        ``positive_value_loss``).
    :param replay_schedule: ``fixed`` (default; Syllabus 0.7 raises with ``proportionate`` once
        every task has been seen) or ``proportionate``.
    :param replay_prob: chance of replaying a seen task under ``fixed`` (0.5).
    :param temperature: of the rank transform (0.1). :param staleness_coef: (0.1).
    :param num_steps: steps per score update (256). :param gamma: (0.99).
    :param gae_lambda: (0.95).
    """

    name = "syllabus-plr"
    label = "prioritised level replay (Syllabus)"
    step_updates = True
    needs_values = True

    def __init__(
        self,
        strategy: str = "value_l1",
        replay_schedule: str = "fixed",
        replay_prob: float = 0.5,
        temperature: float = 0.1,
        staleness_coef: float = 0.1,
        num_steps: int = 256,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
    ) -> None:
        super().__init__()
        for key, value, accepted in (
            ("strategy", strategy, _PLR_STRATEGIES),
            ("replay_schedule", replay_schedule, _SCHEDULES),
        ):
            if value not in accepted:
                raise OptionError(
                    "unknown value", key=key, value=value, accepted=", ".join(accepted)
                )
        self.strategy = strategy
        self.replay_schedule = replay_schedule
        self.replay_prob = number("replay_prob", replay_prob, low=0, high=1, accepted=_UNIT)
        self.temperature = number("temperature", temperature, low=1e-6, accepted="a number > 0")
        self.staleness_coef = number(
            "staleness_coef", staleness_coef, low=0, high=1, accepted=_UNIT
        )
        self.num_steps = integer("num_steps", num_steps, low=2, accepted="an integer >= 2")
        self.gamma = number("gamma", gamma, low=0, high=1, accepted=_UNIT)
        self.gae_lambda = number("gae_lambda", gae_lambda, low=0, high=1, accepted=_UNIT)
        self._values: ValueFunction | None = None

    def use_values(self, values: ValueFunction) -> None:
        self._values = values

    def _build(self, curricula: Any, space: Any, setup: CurriculumSetup) -> Any:
        return curricula.PrioritizedLevelReplay(
            space,
            setup.observation_space,
            task_sampler_kwargs_dict={
                "strategy": self.strategy,
                "replay_schedule": self.replay_schedule,
                "replay_prob": self.replay_prob,
                "temperature": self.temperature,
                "staleness_coef": self.staleness_coef,
            },
            action_space=setup.action_space,
            num_steps=self.num_steps,
            num_processes=1,
            gamma=self.gamma,
            gae_lambda=self.gae_lambda,
            evaluator=_Values(self),
            suppress_usage_warnings=True,
        )

    def step(self, task: Task, observation: Any, reward: float, done: bool) -> None:
        plr_step(self._c, self._index[task], observation, reward, done)

    def update(self, episode: Episode) -> None:
        """PLR learns from steps (:meth:`step`); an episode's end says nothing more."""

    def __repr__(self) -> str:
        return f"SyllabusPLR(strategy={self.strategy!r}, replay_schedule={self.replay_schedule!r})"


class _Values:
    """The part of Syllabus's ``Evaluator`` that PLR calls: ``get_value``, from the learner's
    value function."""

    def __init__(self, owner: SyllabusPLR) -> None:
        self.owner = owner

    def get_value(self, state: Any, recurrent_state: Any = None, done: Any = None) -> Any:
        import numpy as np
        import torch

        values = self.owner._values
        if values is None:
            raise RuntimeError("prioritised level replay has no value estimates")
        v = values(np.asarray(state, dtype=np.float32))
        return torch.as_tensor(np.asarray(v, dtype=np.float32)).reshape(-1, 1), None, {}


class SyllabusLearningProgress(_Adapter):
    """Syllabus's ``LearningProgress`` (Kanitscheider et al.): tasks sampled by the gap
    between a fast and a slow moving average of their success rate. The success rates come
    from the training episodes themselves — per task, the mean of its last ``episodes``
    returns as a share of the threshold (0 before its first episode) — not from extra
    evaluation rollouts, so no environment step goes uncounted.

    :param eval_interval_steps: training steps between success-rate updates (1000).
    :param episodes: episodes per task averaged for its rate (5).
    :param ema_alpha: the moving averages' weight (0.1). :param p_theta: reweighting (0.1).
    """

    name = "syllabus-lp"
    label = "learning progress (Syllabus)"

    def __init__(
        self,
        eval_interval_steps: int = 1000,
        episodes: int = 5,
        ema_alpha: float = 0.1,
        p_theta: float = 0.1,
    ) -> None:
        super().__init__()
        self.eval_interval_steps = integer(
            "eval_interval_steps", eval_interval_steps, low=1, accepted="an integer >= 1"
        )
        self.episodes = integer("episodes", episodes, low=1, accepted="an integer >= 1")
        self.ema_alpha = number("ema_alpha", ema_alpha, low=0, high=1, accepted=_UNIT)
        self.p_theta = number("p_theta", p_theta, low=0, high=1, accepted=_UNIT)
        self._recent: dict[int, deque[float]] = {}

    def _build(self, curricula: Any, space: Any, setup: CurriculumSetup) -> Any:
        self._recent = {i: deque(maxlen=self.episodes) for i in range(len(setup.tasks))}
        return curricula.LearningProgress(
            _Rates(self),
            space,
            ema_alpha=self.ema_alpha,
            p_theta=self.p_theta,
            eval_interval_steps=self.eval_interval_steps,
        )

    def rates(self) -> list[float]:
        """Each task's success rate from its recent training episodes."""
        return [
            progress(sum(r) / len(r), self._threshold) if r else 0.0
            for _, r in sorted(self._recent.items())
        ]

    def sample(self) -> Task:
        return self._task(draw(self._c._sample_distribution(), self._rng))

    def update(self, episode: Episode) -> None:
        self._recent[self._index[episode.task]].append(episode.episode_return)
        super().update(episode)

    def __repr__(self) -> str:
        return f"SyllabusLearningProgress(eval_interval_steps={self.eval_interval_steps})"


class _Rates:
    """The part of Syllabus's ``Evaluator`` that learning progress calls: ``evaluate_agent``,
    answered from the training episodes (:meth:`SyllabusLearningProgress.rates`)."""

    def __init__(self, owner: SyllabusLearningProgress) -> None:
        self.owner = owner

    def evaluate_agent(self, num_episodes: int = 1, verbose: bool = False) -> Any:
        import torch

        rates = torch.tensor(self.owner.rates(), dtype=torch.float32)
        return None, rates, rates, None
