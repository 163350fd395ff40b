"""What ``acg_batched`` takes from ``acg_sb3``: its one door to the other plugin.

The batched learners are the SB3 learners' DDPG, TD3 and SAC run K at a time, and they are
judged against them (``docs/results/bench_batched.md``): a member must be the attempt the SB3
learner would run, by the same rule on the same numbers. So they take from ``acg_sb3``, rather
than restate,

* the attempt's rule of evaluation, solve, budget, progress and cancellation
  (:class:`AttemptCallback`, :func:`evaluate`) and the evaluation environment's seed
  (:func:`eval_seed`), so that a member's curve is the SB3 learner's;
* the option defaults (:data:`ACG_OPTIONS`, :data:`ALGORITHM_DEFAULTS`: learning rate, buffer,
  warm-up, minibatch, network, evaluation), so that sample efficiency is comparable;
* the reading of an SB3 policy zip (:func:`read_spaces`, :func:`read_tensors`), to convert
  SB3 policies to batched ones and back (:mod:`acg_batched.convert`), and the name of the
  member that holds a ``normalize`` policy's VecNormalize statistics (:data:`STATS_MEMBER`),
  so that such a policy is refused rather than read without them.

``docs/plugins.md`` ("Plugins that depend on another") states the dependency. Importing this
module imports neither torch nor SB3 (``acg_sb3`` imports them when it trains).
"""

from __future__ import annotations

from acg_sb3.backends import read_spaces, read_tensors
from acg_sb3.evaluation import AttemptCallback, evaluate
from acg_sb3.learner import eval_seed
from acg_sb3.options import ACG_OPTIONS, ALGORITHM_DEFAULTS
from acg_sb3.vecenv import STATS_MEMBER

__all__ = [
    "ACG_OPTIONS",
    "ALGORITHM_DEFAULTS",
    "STATS_MEMBER",
    "AttemptCallback",
    "eval_seed",
    "evaluate",
    "read_spaces",
    "read_tensors",
]
