"""The ``pendulum`` parametriser: pole lengths as the task dimensions, every other constant an
option (and, by configuration, a possible dimension too).

Configured from the ``[parametriser]`` table::

    [parametriser]
    name = "pendulum"
    preset = "roboschool"     # or "gymnasium"
    pole_mass = 8.4           # any constant of acg_pendulum.constants.PARAMETERS
    context_in_observation = false  # true: the task's parameters appended to observations

and a ``[space]`` whose dimensions are any of those constants (``length1``, ``length2`` by
default; add ``pole_mass`` for a 3-D space).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from acg_core.errors import OptionError, check_options
from acg_core.interfaces import ParameterSpec, Parametriser
from acg_core.task import Task

from .constants import (
    CHOICES,
    DEFAULT_PRESET,
    PARAMETERS,
    PRESETS,
    check_constant,
    resolve_constants,
)

__all__ = ["DEFAULT_DIMENSIONS", "PAPER_VALUES", "PendulumParametriser", "paper_grid"]

#: The paper's grid: each pole length takes these values (25 tasks, 0.3-0.3 to 1.1-1.1).
PAPER_VALUES = (0.3, 0.5, 0.7, 0.9, 1.1)
DEFAULT_DIMENSIONS = ("length1", "length2")


def paper_grid() -> tuple[Task, ...]:
    """The paper's 25 tasks, ``0.3-0.3`` to ``1.1-1.1``, the first length varying slowest."""
    return tuple(Task.of({"length1": a, "length2": b}) for a in PAPER_VALUES for b in PAPER_VALUES)


class PendulumParametriser(Parametriser):
    """A cart with two poles whose lengths (or any other constant) vary between tasks.

    The total pole mass (``pole_mass``) stays the same on every task unless it is made a task
    dimension, as in the paper.

    :param preset: ``"roboschool"`` (default: the constants of the environment the paper used)
        or ``"gymnasium"`` (those of ``InvertedDoublePendulum-v5``).
    :param context_in_observation: append the task's parameters to every observation
        (:mod:`acg_pendulum.context`; default ``False``), as the ``gymnasium`` families do.
    :param constants: overrides of the preset's constants, by name (see
        :data:`acg_pendulum.constants.PARAMETERS` for each one's unit, default and range).
    :raises OptionError: for an unknown preset or option, or a value outside its range.
    """

    def __init__(
        self,
        preset: str = DEFAULT_PRESET,
        context_in_observation: bool = False,
        **constants: Any,
    ) -> None:
        if not isinstance(preset, str) or preset not in PRESETS:
            raise OptionError(
                "unknown preset", key="preset", value=preset, accepted=", ".join(PRESETS)
            )
        if not isinstance(context_in_observation, bool):
            raise OptionError(
                "must be true or false",
                key="context_in_observation",
                value=context_in_observation,
                accepted="true, false",
            )
        check_options(constants, [*PARAMETERS, *CHOICES], plugin="pendulum")
        self.preset = preset
        self.context = context_in_observation
        self.constants = resolve_constants(preset, **constants)

    def parameters(self) -> Mapping[str, ParameterSpec]:
        """Every constant, with this parametriser's value as its default."""
        return {
            name: replace(spec, default=self.constants[name]) for name, spec in PARAMETERS.items()
        }

    def default_dimensions(self) -> tuple[str, ...]:
        return DEFAULT_DIMENSIONS

    def validate(self, task: Task) -> None:
        for name, value in task.items:
            if name not in PARAMETERS:  # choices (pole_shape) are options, not dimensions
                raise OptionError(
                    "not a parameter of this family",
                    key=name,
                    value=value,
                    accepted=", ".join(PARAMETERS),
                )
            check_constant(name, value)

    def physics(self, task: Task) -> dict[str, Any]:
        """Every constant of the pendulum for ``task``: the options with the task's values put
        in (plain ``float``/``int`` values, accepted by ``acg/DoubleInvertedPendulum-v0``),
        and, with ``context_in_observation``, ``context``: the task's parameter names, whose
        values the env appends to its observations."""
        self.validate(task)
        physics: dict[str, Any] = resolve_constants(
            self.preset, **{**self.constants, **task.params}
        )
        if self.context:
            physics["context"] = list(task.names)
        return physics

    def __repr__(self) -> str:
        changed = {
            k: v for k, v in self.constants.items() if v != resolve_constants(self.preset)[k]
        }
        extra = "".join(f", {k}={v!r}" for k, v in changed.items())
        if self.context:
            extra += ", context_in_observation=True"
        return f"PendulumParametriser(preset={self.preset!r}{extra})"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, PendulumParametriser)
            and other.preset == self.preset
            and other.context == self.context
            and other.constants == self.constants
        )

    def __hash__(self) -> int:
        return hash((self.preset, self.context, tuple(sorted(self.constants.items()))))
