"""A learner plugin that answers in numpy types, or leaves by ``SystemExit`` (issue 24, findings
2 and 6): the toy learner, its outcome's numbers made numpy scalars (``np.int64`` timesteps,
``np.bool_`` solved, ``np.float64`` returns), as learners built on numpy arrays return them.

``fields``: which of them (default: all). ``exit_on``: raise ``SystemExit(exit_code)`` on that
task instead. ``timesteps_as``: return timesteps as that kind (``"fraction"``: a
:class:`fractions.Fraction`, a number but no integer) to check that any other type is still
refused.
"""

from __future__ import annotations

import dataclasses
import fractions
from collections.abc import Sequence
from typing import Any

import numpy as np
from acg_toy import ToyLearner

from acg_core.interfaces import AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory
from acg_core.plugin import Registry, impl


class NumpyLearner(ToyLearner):
    def __init__(
        self,
        fields: Sequence[str] = ("solved", "timesteps", "eval_timesteps", "curve", "info"),
        exit_on: str = "",
        exit_code: int = 3,
        timesteps_as: str = "int64",
        **toy: Any,
    ) -> None:
        super().__init__(**toy)
        self.fields = tuple(fields)
        self.exit_on, self.exit_code, self.timesteps_as = exit_on, exit_code, timesteps_as

    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        if spec.task.label == self.exit_on:
            raise SystemExit(self.exit_code)
        out = super().learn(spec, make_env, context)
        kinds = {"int64": np.int64, "uint32": np.uint32, "fraction": fractions.Fraction}
        numpy = {
            "solved": np.bool_(out.solved),
            "timesteps": kinds[self.timesteps_as](out.timesteps),
            "eval_timesteps": np.int64(out.eval_timesteps),
            "curve": tuple((np.int64(t), np.float64(r)) for t, r in out.curve),
            "info": {**out.info, "numpy": np.float32(0.5)},
        }
        return dataclasses.replace(out, **{f: numpy[f] for f in self.fields})


@impl
def acg_register_learners(register: Registry) -> None:
    register.add("numpy", NumpyLearner, description="the toy learner answering in numpy types")
