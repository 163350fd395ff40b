"""The context in the observation: constants of the task appended to what the agent sees.

With ``context_in_observation = true`` (:class:`acg_pendulum.PendulumParametriser`) the
observation ends with the task's parameters, as the ``gymnasium`` families' does
(``acg_gym``'s ``ContextObservation``, CARL's "visible context"): their raw values, in the
task's dimension order, and the observation space extended by each one's declared range
(:data:`acg_pendulum.constants.PARAMETERS`), which is the same for every task of the family,
so a policy transfers between them. The environment takes the names (``context=[...]``) and
reads the values from its own constants: what is shown is what is simulated, on every backend
(MJX's functional form included).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from acg_core.errors import OptionError

from .constants import PARAMETERS

__all__ = ["check_context", "context_bounds", "context_values"]


def check_context(names: Any) -> tuple[str, ...]:
    """``names`` as a tuple of distinct numeric constants, or :class:`OptionError`."""
    if names is None:
        return ()
    if isinstance(names, str) or not isinstance(names, Sequence):
        raise OptionError(
            "must be a list of constant names",
            key="context",
            value=names,
            accepted="a list of: " + ", ".join(PARAMETERS),
        )
    for name in names:
        if name not in PARAMETERS:
            raise OptionError(
                "not a numeric constant of the pendulum",
                key="context",
                value=name,
                accepted=", ".join(PARAMETERS),
            )
    if len(set(names)) != len(names):
        raise OptionError(
            "names a constant twice", key="context", value=list(names), accepted="distinct names"
        )
    return tuple(str(n) for n in names)


def context_values(constants: Mapping[str, Any], names: Sequence[str]) -> np.ndarray:
    """The constants ``names`` (``float64``), in that order."""
    return np.asarray([float(constants[n]) for n in names], dtype=np.float64)


def context_bounds(names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` of the constants ``names``: their declared ranges."""
    low = np.asarray([PARAMETERS[n].low for n in names], dtype=np.float64)
    high = np.asarray([PARAMETERS[n].high for n in names], dtype=np.float64)
    return low, high
