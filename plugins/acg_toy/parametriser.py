"""The toy parametriser and simulator."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from acg_core.errors import OptionError
from acg_core.interfaces import ParameterSpec, Parametriser, Simulator
from acg_core.task import Task
from acg_core.validate import integer, number

if TYPE_CHECKING:  # the environment (and gymnasium) is imported when one is made
    from acg_core.testing.envs import PointMassEnv

__all__ = ["ToyParametriser", "ToySimulator"]


class ToyParametriser(Parametriser):
    """Parameters named by ``names``, each valid in ``[low, high]``.

    :param names: the parameters a task dimension may use (default ``x, y, z, w``).
    :param low: smallest valid value of every parameter (default 0).
    :param high: largest valid value (default 10).
    """

    def __init__(
        self, names: Sequence[str] = ("x", "y", "z", "w"), low: float = 0.0, high: float = 10.0
    ) -> None:
        if (
            not isinstance(names, (list, tuple))
            or not names
            or not all(isinstance(n, str) and n for n in names)
        ):
            raise OptionError(
                "must be a list of parameter names",
                key="names",
                value=names,
                accepted='a non-empty list of strings, e.g. ["x", "y"]',
            )
        self.names = tuple(names)
        self.low = number("low", low, accepted="a number")
        self.high = number("high", high, accepted="a number")
        if low >= high:
            raise OptionError("must be less than high", key="low", value=low, accepted=f"< {high}")

    def parameters(self) -> Mapping[str, ParameterSpec]:
        return {
            n: ParameterSpec(n, self.low, self.low, self.high, "", f"toy parameter {n}")
            for n in self.names
        }

    def default_dimensions(self) -> tuple[str, ...]:
        return self.names[:2]

    def physics(self, task: Task) -> dict[str, Any]:
        self.validate(task)
        return {"params": task.params, "mass": 1.0 + sum(task.values) / max(self.high, 1.0)}


class ToySimulator(Simulator):
    """Builds :class:`acg_core.testing.envs.PointMassEnv` with the physics' ``mass``.

    :param max_steps: episode length (default 100).
    """

    renders = True

    def __init__(self, max_steps: int = 100) -> None:
        self.max_steps = integer(
            "max_steps",
            max_steps,
            low=1,
            accepted="an integer >= 1",
            message="must be an integer >= 1",
        )

    def make_env(
        self, physics: Mapping[str, Any], *, render_mode: str | None = None
    ) -> PointMassEnv:
        from acg_core.testing.envs import PointMassEnv

        if set(physics) != {"params", "mass"}:
            raise ValueError(
                f"toy simulator needs the toy parametriser's physics (params, mass), "
                f"got {', '.join(sorted(physics))}"
            )
        return PointMassEnv(
            mass=float(physics.get("mass", 1.0)), max_steps=self.max_steps, render_mode=render_mode
        )
