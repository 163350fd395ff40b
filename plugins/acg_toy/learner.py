"""The toy learner: analytic timesteps-to-solve (see the package docstring)."""

from __future__ import annotations

import json
import math
import random
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from acg_core.errors import OptionError
from acg_core.interfaces import (
    AttemptContext,
    AttemptOutcome,
    AttemptSpec,
    EnvFactory,
    Evaluation,
    Learner,
    Policy,
)
from acg_core.task import Task
from acg_core.validate import integer, is_finite_number, number, parse_json

__all__ = ["POLICY_SUFFIX", "PushToOrigin", "ToyLearner"]

POLICY_SUFFIX = ".toy.json"
_NUMBERS = (
    "scratch_base",
    "scratch_per_unit",
    "transfer_base",
    "transfer_per_unit",
    "power",
    "noise",
    "seconds_per_eval",
)


class ToyLearner(Learner):
    """Analytic learner.

    :param scratch_base: timesteps to learn any task from scratch, before the slope (1000).
    :param scratch_per_unit: extra timesteps per unit of the sum of the task's values (1000).
    :param transfer_base: timesteps of any transfer (200).
    :param transfer_per_unit: timesteps per unit of ``dist(prior, task) ** power`` (1000).
    :param power: exponent of the distance (2: far jumps get expensive quickly).
    :param eval_every: timesteps between evaluations (100).
    :param noise: relative noise on T from the attempt's seed (0: none).
    :param unsolvable: labels of tasks that are never solved (``["2-2"]``).
    :param seconds_per_eval: wall time to sleep per evaluation, so a live view has something to
        show (0).
    """

    def __init__(
        self,
        scratch_base: float = 1000,
        scratch_per_unit: float = 1000,
        transfer_base: float = 200,
        transfer_per_unit: float = 1000,
        power: float = 2.0,
        eval_every: int = 100,
        noise: float = 0.0,
        unsolvable: Sequence[str] = (),
        seconds_per_eval: float = 0.0,
    ) -> None:
        values = dict(
            scratch_base=scratch_base,
            scratch_per_unit=scratch_per_unit,
            transfer_base=transfer_base,
            transfer_per_unit=transfer_per_unit,
            power=power,
            noise=noise,
            seconds_per_eval=seconds_per_eval,
        )
        checked = {
            key: number(
                key, values[key], low=0, accepted="a number >= 0", message="must be a number >= 0"
            )
            for key in _NUMBERS
        }
        if noise >= 1:
            raise OptionError("must be < 1", key="noise", value=noise, accepted="0 <= noise < 1")
        self.eval_every = integer(
            "eval_every",
            eval_every,
            low=1,
            accepted="an integer >= 1",
            message="must be an integer >= 1",
        )
        if not isinstance(unsolvable, (list, tuple)) or not all(
            isinstance(u, str) for u in unsolvable
        ):
            raise OptionError(
                "must be a list of task labels",
                key="unsolvable",
                value=unsolvable,
                accepted='a list of labels, e.g. ["2-2"]',
            )
        self.scratch_base = checked["scratch_base"]
        self.scratch_per_unit = checked["scratch_per_unit"]
        self.transfer_base = checked["transfer_base"]
        self.transfer_per_unit = checked["transfer_per_unit"]
        self.power = checked["power"]
        self.noise = checked["noise"]
        self.unsolvable = tuple(unsolvable)
        self.seconds_per_eval = checked["seconds_per_eval"]

    # -- the documented function ---------------------------------------------------------------
    def timesteps_to_solve(self, task: Task, prior: Task | None, seed: int = 0) -> float:
        """``T`` for learning ``task`` from ``prior`` (``None``: from scratch); ``inf`` when the
        task is unsolvable."""
        if task.label in self.unsolvable:
            return math.inf
        if prior is None:
            t = self.scratch_base + self.scratch_per_unit * sum(task.values)
        else:
            dist = math.sqrt(sum((task[n] - prior[n]) ** 2 for n in task.names))
            t = self.transfer_base + self.transfer_per_unit * dist**self.power
        if self.noise:
            t *= 1.0 + self.noise * random.Random(seed).uniform(-1.0, 1.0)
        return t

    def zero_shot_return(
        self, task: Task, prior: Task | None, threshold: float, seed: int = 0
    ) -> float:
        """The prior's return on ``task`` before training: ``0.9 * threshold * transfer_base /
        T`` (``T`` from :meth:`timesteps_to_solve`, so it falls with the distance and has the
        attempt's noise), 0 from scratch or on an unsolvable task. Always below the threshold:
        the toy's attempts do not evaluate at timestep 0, so their prior never solves at 0."""
        need = self.timesteps_to_solve(task, prior, seed)
        if prior is None or not math.isfinite(need):
            return 0.0
        return 0.9 * threshold * min(1.0, self.transfer_base / max(need, 1e-9))

    def evaluate(self, spec: AttemptSpec, make_env: EnvFactory) -> Evaluation:
        """:meth:`zero_shot_return` of the spec's prior, as one evaluation of ``eval_every``
        environment steps (slept for ``seconds_per_eval``)."""
        if self.seconds_per_eval:
            time.sleep(self.seconds_per_eval)
        ret = self.zero_shot_return(spec.task, self._prior(spec), spec.threshold, spec.seed)
        return Evaluation(mean_return=ret, eval_timesteps=self.eval_every)

    @staticmethod
    def _prior(spec: AttemptSpec) -> Task | None:
        """The task the prior policy file was trained on (``None``: from scratch)."""
        if spec.prior_policy is None:
            return None
        prior = read_policy_task(spec.prior_policy)
        if spec.prior_task is not None and prior != spec.prior_task:
            raise ValueError(
                f"prior policy {spec.prior_policy} was trained on {prior.label}, "
                f"not {spec.prior_task.label}"
            )
        return prior

    def policy(self, spec: AttemptSpec, make_env: EnvFactory) -> Policy:
        """A stored toy policy as something to watch: the policy file names its task (read
        and checked as a transfer reads it); since nothing was learned, it acts as
        :class:`PushToOrigin`, the same controller for every task."""
        if spec.prior_policy is None:
            raise ValueError("policy() needs spec.prior_policy: the stored policy file to load")
        self._prior(spec)
        return PushToOrigin()

    #: trains under a curriculum method's task-switching environment (see :meth:`credit`)
    separate_evaluation = True

    def credit(self, task: Task, target: Task) -> float:
        """What one training step on ``task`` counts towards the target under a curriculum
        method: ``T_scratch(target) / T_scratch(task) / (1 + dist(task, target))`` (1 on the
        target itself; easier tasks teach faster, far ones carry over less). The target is
        solved at the first evaluation at which the credit reaches ``T_scratch(target)``."""
        need = self.scratch_base + self.scratch_per_unit * sum(target.values)
        own = self.scratch_base + self.scratch_per_unit * sum(task.values)
        dist = math.sqrt(sum((task[n] - target[n]) ** 2 for n in task.names))
        return need / max(own, 1e-9) / (1.0 + dist)

    def _learn_under_curriculum(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        """Step the task-switching environment with random actions; the credit of each step's
        task (:meth:`credit`) adds up to the target's scratch timesteps."""
        env: Any = make_env()
        try:
            env.action_space.seed(spec.seed)
            need = self.timesteps_to_solve(spec.task, None, spec.seed)
            env.reset(seed=spec.seed)
            credit, t, curve, solved_at = 0.0, 0, [], None
            saved: list[list[Any]] = []
            while t < spec.budget and solved_at is None:
                last = t
                for _ in range(min(self.eval_every, spec.budget - t)):
                    task = env.current_task
                    _, _, terminated, truncated, _ = env.step(env.action_space.sample())
                    credit += self.credit(task, spec.task)
                    t += 1
                    if terminated or truncated:
                        env.reset()
                self._checkpoint(spec, last, t, saved, {"learner": "toy", "task": spec.task.params})
                ret = spec.threshold * min(1.0, credit / need) if math.isfinite(need) else 0.0
                curve.append((t, ret))
                context.report(t, ret)
                if credit >= need:
                    solved_at = t
                if context.cancelled():
                    break
            trained = env.curriculum_info()
        finally:
            env.close()
        path = spec.policy_path + POLICY_SUFFIX
        Path(path).write_text(json.dumps({"learner": "toy", "task": spec.task.params}))
        return AttemptOutcome(
            solved=solved_at is not None,
            timesteps=solved_at if solved_at is not None else t,
            curve=tuple(curve),
            policy=path,
            info={**trained, **self._checkpoint_info(spec, saved)},
            files=tuple(p for _, p in saved),
        )

    #: saves a checkpoint at the first evaluation at or past each multiple of
    #: ``spec.checkpoint_every``: its policy file as the final one is written, at
    #: ``<policy_path>.ckpt-<timesteps>.toy.json``
    checkpoints = True

    def _checkpoint(
        self, spec: AttemptSpec, last: int, t: int, saved: list[list[Any]], policy: Any
    ) -> None:
        """Write ``policy`` (a toy policy file's JSON) as the checkpoint at ``t`` when the
        evaluation interval ``(last, t]`` reached or passed a multiple of
        ``spec.checkpoint_every``; keep ``[t, path]`` in ``saved``."""
        every = spec.checkpoint_every if self.checkpoints else 0
        if every > 0 and t // every > last // every:
            path = f"{spec.policy_path}.ckpt-{t}{POLICY_SUFFIX}"
            Path(path).write_text(json.dumps(policy))
            saved.append([t, path])

    def _checkpoint_info(self, spec: AttemptSpec, saved: list[list[Any]]) -> dict[str, Any]:
        """``{"checkpoints": saved}`` when the attempt was asked for checkpoints, else ``{}``."""
        return {"checkpoints": saved} if self.checkpoints and spec.checkpoint_every > 0 else {}

    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        if spec.eval_env is not None:
            return self._learn_under_curriculum(spec, make_env, context)
        prior = self._prior(spec)
        need = self.timesteps_to_solve(spec.task, prior, spec.seed)
        curve: list[tuple[int, float]] = []
        saved: list[list[Any]] = []
        solved_at = None
        t = 0
        while t < spec.budget:
            last, t = t, min(t + self.eval_every, spec.budget)
            self._checkpoint(spec, last, t, saved, _policy(spec.task, prior, t))
            if self.seconds_per_eval:
                time.sleep(self.seconds_per_eval)
            ret = spec.threshold * min(1.0, t / need) if math.isfinite(need) else 0.0
            curve.append((t, ret))
            context.report(t, ret)
            if t >= need:
                solved_at = t
                break
            if context.cancelled():
                break
        path = spec.policy_path + POLICY_SUFFIX
        used = solved_at if solved_at is not None else t
        Path(path).write_text(json.dumps(_policy(spec.task, prior, used)))
        return AttemptOutcome(
            solved=solved_at is not None,
            timesteps=used,
            curve=tuple(curve),
            policy=path,
            eval_timesteps=0,
            info={
                "timesteps_needed": need if math.isfinite(need) else None,
                **self._checkpoint_info(spec, saved),
            },
            files=tuple(p for _, p in saved),
        )


def _policy(task: Task, prior: Task | None, timesteps: int) -> dict[str, Any]:
    """A toy policy file's JSON: the task it was trained on (what a transfer and
    :meth:`ToyLearner.evaluate` read), its prior and the timesteps trained."""
    return {
        "learner": "toy",
        "task": task.params,
        "prior": prior.params if prior else None,
        "trained_timesteps": timesteps,
    }


def read_policy_task(path: str) -> Task:
    """The task a toy policy file (``{"learner": "toy", "task": {name: value, ...}}``) was
    trained on.

    :raises ValueError: naming the file when it is not such a file (not JSON, not an object,
        no ``task`` table of parameter names and finite numbers).
    """
    accepted = 'accepted: a toy policy, {"learner": "toy", "task": {name: number, ...}}'
    try:
        data = parse_json(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"toy policy {path}: not readable JSON ({exc}); {accepted}") from None
    task = data.get("task") if isinstance(data, dict) else None
    if (
        not isinstance(task, dict)
        or not task
        or not all(isinstance(k, str) and is_finite_number(v) for k, v in task.items())
    ):
        found = task if isinstance(data, dict) else data
        raise ValueError(f"toy policy {path}: task = {found!r:.80}; {accepted}")
    return Task.of(task)


class PushToOrigin:
    """The toy's stand-in for a learned policy on the toy simulator's point mass
    (observation ``(x, v)``): the force ``clip(-2x - 2v, -1, 1)`` brings it to rest at the
    origin."""

    def act(self, observation: Any) -> Any:
        import numpy as np

        x, v = (float(u) for u in np.asarray(observation, dtype=np.float64).reshape(-1)[:2])
        return np.array([min(1.0, max(-1.0, -2.0 * x - 2.0 * v))], dtype=np.float32)
