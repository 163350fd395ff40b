"""A fast test double for the batch interface: the toy learner with ``learn_batch``.

Its members advance in lockstep, one evaluation of every running member per round, so a
member that solves or is cancelled leaves the batch while the others go on (masking), and it
yields each member as it finishes. Registered by hand in tests as the learner ``batch-toy``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from acg_toy import ToyLearner

from acg_core.interfaces import AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory
from acg_core.plugin import Registry, impl

#: the sizes of the batches ``learn_batch`` was called with, in this process
CALLS: list[int] = []


@dataclass
class _Member:
    spec: AttemptSpec
    context: AttemptContext
    need: float
    t: int = 0
    curve: list[tuple[int, float]] = field(default_factory=list)


class BatchToyLearner(ToyLearner):
    """:class:`ToyLearner` whose attempts also run as batches of at most ``batch_size``
    (which, like the batched learners, save no checkpoints)."""

    checkpoints = False

    def __init__(
        self, batch_size: int = 0, die_after: int = 0, die_marker: str = "", **options: object
    ) -> None:
        super().__init__(**options)  # type: ignore[arg-type]
        self.batch_size = batch_size
        # the worker process dies (os._exit) once, after yielding ``die_after`` members of a
        # batch, unless ``die_marker`` exists (it is written first: the rerun lives)
        self.die_after, self.die_marker = die_after, die_marker

    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        return next(iter(self.learn_batch([spec], [make_env], [context])))[1]

    def learn_batch(
        self,
        specs: Sequence[AttemptSpec],
        make_envs: Sequence[EnvFactory],
        contexts: Sequence[AttemptContext],
    ) -> Iterator[tuple[int, AttemptOutcome]]:
        CALLS.append(len(specs))
        members = {
            i: _Member(s, c, self.timesteps_to_solve(s.task, self._prior(s), s.seed))
            for i, (s, c) in enumerate(zip(specs, contexts, strict=True))
        }
        given = 0
        while members:
            if self.seconds_per_eval:
                import time

                time.sleep(self.seconds_per_eval)
            for i, m in list(members.items()):
                m.t = min(m.t + self.eval_every, m.spec.budget)
                ret = m.spec.threshold * min(1.0, m.t / m.need) if math.isfinite(m.need) else 0.0
                m.curve.append((m.t, ret))
                m.context.report(m.t, ret)
                solved = m.t >= m.need
                if solved or m.t >= m.spec.budget or m.context.cancelled():
                    del members[i]
                    yield i, self._outcome(m, solved)
                    given += 1
                    self._maybe_die(given, len(specs))

    def _maybe_die(self, given: int, size: int) -> None:
        import os
        from pathlib import Path

        marked = not self.die_marker or Path(self.die_marker).exists()
        if self.die_after and given == self.die_after < size and not marked:
            Path(self.die_marker).write_text(str(os.getpid()))
            os._exit(1)

    def _outcome(self, m: _Member, solved: bool) -> AttemptOutcome:
        import json
        from pathlib import Path

        path = m.spec.policy_path + ".toy.json"
        Path(path).write_text(json.dumps({"learner": "toy", "task": m.spec.task.params}))
        return AttemptOutcome(solved=solved, timesteps=m.t, curve=tuple(m.curve), policy=path)


@impl
def acg_register_learners(register: Registry) -> None:
    register.add("batch-toy", BatchToyLearner, description="the toy learner, in batches")
