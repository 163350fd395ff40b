"""The ``[evaluation]`` table: the held-out test set (``docs/evaluation.md``).

::

    [evaluation]
    tasks = "grid"    # the space's grid tasks; or an integer N: N points drawn from the box
    every = 10000     # checkpoint interval (training timesteps) of the one-attempt methods;
                      # 0 (default): their final policies only
    seed = 0          # the test set's sampling seed (the same set for every method and seed)

The table changes no training result (every attempt is the same training run with or without
it), so it is not part of the configuration's fingerprint: a study made without it is
evaluated by ``--resume`` with it. What needs the live components (a learner that evaluates,
one that saves checkpoints) is checked by :func:`check_evaluation`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from acg_core.config.located import ErrorAt
from acg_core.config.space_config import MAX_TASKS, SpaceConfig
from acg_core.errors import ConfigError, OptionError
from acg_core.seeding import MAX_SEED
from acg_core.validate import integer, is_integer

__all__ = ["EVALUATION_KEYS", "GRID", "EvaluationConfig", "check_evaluation", "parse_evaluation"]

#: ``evaluation.tasks = "grid"``: the space's grid tasks are the test set
GRID = "grid"
#: the largest ``evaluation.every`` (SQLite's 64-bit integers)
_MAX_EVERY = 2**63 - 1
EVALUATION_KEYS = {
    "tasks": f"'grid' (the space's grid tasks) or an integer N from 1 to {MAX_TASKS} "
    "(N points drawn uniformly from the box)",
    "every": "an integer >= 0 (training timesteps between checkpoints; 0: final policies only)",
    "seed": f"an integer from 0 to {MAX_SEED} (the test set's sampling seed)",
}


@dataclass(frozen=True)
class EvaluationConfig:
    """A validated ``[evaluation]`` table.

    :param tasks: ``"grid"`` or the number of points drawn from the box.
    :param every: the checkpoint interval in training timesteps (0: final policies only).
    :param seed: the test set's sampling seed.
    """

    tasks: str | int
    every: int = 0
    seed: int = 0

    @property
    def sampled(self) -> bool:
        """Whether the test set is drawn from the box (``tasks = N``)."""
        return self.tasks != GRID

    def to_dict(self) -> dict[str, Any]:
        return {"tasks": self.tasks, "every": self.every, "seed": self.seed}


def parse_evaluation(table: Any, space: SpaceConfig, err: ErrorAt) -> EvaluationConfig | None:
    """The ``[evaluation]`` table checked against the space (``None``: no table)."""
    if table is None:
        return None
    if not isinstance(table, Mapping):
        raise err("evaluation", table, "must be a table", "[evaluation] with tasks = ...")
    for key in table:
        if key not in EVALUATION_KEYS:
            raise err(f"evaluation.{key}", table[key], "unknown key", ", ".join(EVALUATION_KEYS))
    if "tasks" not in table:
        raise err("evaluation.tasks", None, "is required", EVALUATION_KEYS["tasks"])
    tasks = _tasks(table["tasks"], space, err)
    try:
        every = integer(
            "every",
            table.get("every", 0),
            low=0,
            high=_MAX_EVERY,
            accepted=EVALUATION_KEYS["every"],
        )
        seed = integer(
            "seed", table.get("seed", 0), low=0, high=MAX_SEED, accepted=EVALUATION_KEYS["seed"]
        )
    except OptionError as exc:
        raise exc.located(err.path, prefix="evaluation") from None
    return EvaluationConfig(tasks, every, seed)


def _tasks(value: Any, space: SpaceConfig, err: ErrorAt) -> str | int:
    key, accepted = "evaluation.tasks", EVALUATION_KEYS["tasks"]
    if value == GRID and isinstance(value, str):
        if not space.gridded:
            raise err(
                key,
                value,
                "the space is a box without a grid",
                f"space.n (a grid inside the box), or an integer N from 1 to {MAX_TASKS}",
            )
        return GRID
    if not is_integer(value):
        raise err(key, value, "must be 'grid' or an integer", accepted)
    if not 1 <= value <= MAX_TASKS:
        raise err(key, value, f"must be from 1 to {MAX_TASKS}", accepted)
    if space.kind != "box":
        raise err(
            key,
            value,
            "draws points from a box, but the space is a grid",
            "'grid', or space.kind = 'box'",
        )
    return int(value)


def check_evaluation(
    evaluation: EvaluationConfig | None,
    learner: Any,
    *,
    file: str,
    learner_name: str,
    checkpointing: Iterable[str] = (),
) -> None:
    """Refuse an ``[evaluation]`` the learner cannot serve: one that does not evaluate a
    stored policy (:attr:`Learner.evaluates`), or ``every > 0`` with one that does not save
    checkpoints (``Learner.checkpoints``); ``checkpointing`` names the learners that do.

    :raises ConfigError: naming ``evaluation.tasks`` or ``evaluation.every``.
    """
    if evaluation is None:
        return
    if not learner.evaluates:
        raise ConfigError(
            f"learner '{learner_name}' cannot evaluate a stored policy (Learner.evaluate)",
            file=file,
            key="evaluation.tasks",
            value=evaluation.tasks,
            accepted="a learner that offers evaluate(), or no [evaluation] table",
        )
    if evaluation.every > 0 and not getattr(learner, "checkpoints", False):
        names = ", ".join(checkpointing) or "a learner whose Learner.checkpoints is true"
        raise ConfigError(
            f"learner '{learner_name}' saves no checkpoints (Learner.checkpoints)",
            file=file,
            key="evaluation.every",
            value=evaluation.every,
            accepted=f"0 (final policies only), or a learner that checkpoints: {names}",
        )
