"""The one job factory: what an attempt of a run directory is, for every method.

Algorithm 1, the baselines, the curriculum methods (:class:`~acg_core.session.engine.Engine`)
and ``acg train`` (:class:`~acg_core.session.train.Trainer`) make their attempts here, so an
attempt's seed, key, files and environment follow one rule wherever it is run:

* its seed comes from (run seed, iteration, task label), not the method, so the direct
  baseline's attempt on a task is the same training run as Algorithm 1's first iteration's,
  and the scratch baseline's on ``M_0`` is π₀ (common random numbers: the methods' differences
  are the methods', not the seeds'), and is done once;
* its key is its :class:`~acg_core.storage.identity.AttemptIdentity`'s, the one the store
  records it under;
* its prior policy is opened inside the run directory, its SHA-256 checked against the
  store's (:meth:`~acg_core.storage.directory.RunDirectory.prior_policy`).

:func:`stored` finds a job's attempt in the store, or another method's identical one; a job it
does not find will run, so it clears the way for the files its learner writes (a link planted at
the predictable policy path is removed, never followed: ``docs/security.md``).
"""

from __future__ import annotations

from acg_core.config.components import Components
from acg_core.envs.curriculum import CurriculumEnvFactory
from acg_core.errors import ConfigError
from acg_core.execution import AttemptJob, ScreeningJob
from acg_core.interfaces import Attempt, AttemptSpec, EnvFactory, EpisodeCurriculum
from acg_core.methods import Method
from acg_core.results.screening import screening_key
from acg_core.seeding import derive_seed
from acg_core.storage.directory import RunDirectory
from acg_core.storage.identity import AttemptIdentity
from acg_core.storage.store import RunStore
from acg_core.task import Task

__all__ = ["Jobs", "stored"]

#: the learners that honour ``AttemptSpec.eval_env`` (named when a curriculum method is refused)
_SEPARATE_EVALUATION = (
    "a learner that honours AttemptSpec.eval_env "
    "(ddpg, td3, sac, batched-ddpg, batched-td3, batched-sac, toy)"
)


class Jobs:
    """The jobs of one run directory.

    :param components: the run's components (learner, environments, curricula).
    :param directory: the run directory the attempts' files go to.
    :param seed: the run seed the attempts' seeds derive from (default: the configuration's).
    """

    def __init__(
        self, components: Components, directory: RunDirectory, seed: int | None = None
    ) -> None:
        self.c = components
        self.config = components.config
        self.directory = directory
        self.seed = seed if seed is not None else components.config.seed

    def attempt(
        self, method: str, iteration: int, task: Task, prior: Attempt | None, budget: int
    ) -> AttemptJob:
        """An attempt on ``task`` from ``prior``'s policy (``None``: from scratch)."""
        seed = derive_seed(self.seed, iteration, task.label)
        prior_task = prior.task if prior else None
        key = AttemptIdentity(method, iteration, task, prior_task, budget, seed).key
        spec = AttemptSpec(
            task=task,
            budget=budget,
            seed=seed,
            threshold=self.config.threshold,
            policy_path=str(self.directory.policy_path(method, iteration, task, key)),
            prior_policy=self.directory.prior_policy(prior.policy, prior.files) if prior else None,
            prior_task=prior_task,
            log_dir=str(self.directory.log_dir(method, iteration, task, seed)),
            checkpoint_every=self._checkpoint_every(
                method == Method.SCRATCH.value and task == self.c.space.target
            ),
        )
        return self._job(method, iteration, spec, self.c.env_factory(task), key)

    def _checkpoint_every(self, evaluated: bool) -> int:
        """``checkpoint_every`` of an attempt whose checkpoints the held-out test set
        evaluates (the scratch baseline's on the target, a curriculum method's): ``[evaluation]
        every``; 0 (the default: no checkpoints) for every other attempt, and without the
        table."""
        evaluation = self.config.evaluation
        return evaluation.every if evaluated and evaluation is not None else 0

    def screening(
        self, method: str, iteration: int, task: Task, prior: Attempt, budget: int
    ) -> ScreeningJob:
        """The zero-shot evaluation of ``prior`` on ``task``: the candidate's own attempt spec
        (same seed, so the same evaluation the attempt starts with)."""
        job = self.attempt(method, iteration, task, prior, budget)
        key = screening_key(iteration, task, prior.task, job.spec.seed)
        return ScreeningJob(method, iteration, job.spec, job.learner, job.make_env, key)

    def curriculum(self, method: str) -> AttemptJob:
        """The curriculum method's one attempt: the target, from scratch, budget
        ``study.curriculum_budget``, with the scratch baseline's seed on the target (common
        random numbers: the same initial networks and noise), a training environment that
        switches tasks and the target's as the evaluation environment.

        :raises ConfigError: for a method not configured, or a learner that cannot evaluate
            on a separate environment.
        """
        cfg, space, target = self.config, self.c.space, self.c.space.target
        curriculum = self._curriculum_of(method)
        budget = cfg.curriculum_budget
        seed = derive_seed(self.seed, 0, target.label)
        key = AttemptIdentity(method, 0, target, None, budget, seed).key
        recipe = CurriculumEnvFactory.of(
            method,
            curriculum,
            tuple(self.c.env_factory(t) for t in space.tasks),
            space,
            threshold=cfg.threshold,
            seed=seed,
            learner=cfg.learner.name,
            target=self.c.env_factory(target),
            parametriser=self.c.parametriser if space.is_box else None,
        )
        spec = AttemptSpec(
            task=target,
            budget=budget,
            seed=seed,
            threshold=cfg.threshold,
            policy_path=str(self.directory.policy_path(method, 0, target, key)),
            eval_env=self.c.env_factory(target),
            checkpoint_every=self._checkpoint_every(True),
        )
        return self._job(method, 0, spec, recipe, key)

    def _curriculum_of(self, method: str) -> EpisodeCurriculum:
        cfg = self.config
        curriculum = self.c.curricula.get(method)
        if curriculum is None:
            raise ConfigError(
                "not a configured curriculum method",
                file=cfg.path,
                key="study.methods",
                value=method,
                accepted=", ".join(self.c.curricula) or "a [curricula.<method>] table",
            )
        if not self.c.learner.separate_evaluation:
            raise ConfigError(
                f"cannot train curriculum method '{method}': the learner does not evaluate on a "
                "separate environment (Learner.separate_evaluation)",
                file=cfg.path,
                key="learner.name",
                value=cfg.learner.name,
                accepted=_SEPARATE_EVALUATION,
            )
        return curriculum

    def _job(
        self, method: str, iteration: int, spec: AttemptSpec, env: EnvFactory, key: str
    ) -> AttemptJob:
        return AttemptJob(
            method,
            iteration,
            spec,
            self.c.learner,
            env,
            key,
            str(self.directory.path.resolve()),
            self.config.learner.name,
        )


def stored(store: RunStore, job: AttemptJob) -> tuple[Attempt, bool] | None:
    """The job's attempt from the store, and whether it is another method's identical attempt
    (the same iteration, task, prior task and policy file, budget and seed) taken under the
    job's method (``copied``); ``None`` when it must run, its policy path cleared first
    (:meth:`~acg_core.storage.directory.RunDirectory.clear_way`)."""
    found = _stored(store, job)
    if found is None:
        store.run_directory.clear_way(job.spec.policy_path)
    return found


def _stored(store: RunStore, job: AttemptJob) -> tuple[Attempt, bool] | None:
    found = store.lookup(job.key)
    if found is not None:
        return found, False
    spec = job.spec
    prior = job.relative(spec.prior_policy) if spec.prior_policy else None
    other = store.same_work(
        job.iteration, spec.task, spec.prior_task, spec.budget, spec.seed, prior
    )
    if other is None or other.method == job.method:
        return None
    same_as = {"method": other.method, "iteration": other.iteration}
    return other.with_(method=job.method, info={**other.info, "same_as": same_as}), True
