"""Number validators for options and config values, shared by the config loader and plugins.

TOML (and Python) make ``true`` an integer and allow ``nan`` and ``inf``; an option meant to be
a count or a weight wants none of these. :func:`is_integer` and :func:`is_finite_number` are
the tests; :func:`integer` and :func:`number` also raise the :class:`~acg_core.errors.OptionError`
a plugin constructor raises (key, value, what is accepted)::

    self.eval_every = integer("eval_every", eval_every, low=1, accepted="an integer >= 1")

Files are input too: :func:`parse_json` is ``json.loads`` for every JSON file acg (or a
plugin) reads, a document nested too deeply for the parser a ``ValueError`` like any other
malformed JSON, so that it is reported in one line.
"""

from __future__ import annotations

import json
import math
from typing import Any, TypeGuard

from acg_core.errors import OptionError

__all__ = ["integer", "is_finite_number", "is_integer", "number", "parse_json"]


def is_integer(value: object) -> TypeGuard[int]:
    """Whether ``value`` is an ``int`` and not a ``bool``."""
    return isinstance(value, int) and not isinstance(value, bool)


def is_finite_number(value: object) -> TypeGuard[int | float]:
    """Whether ``value`` is an ``int`` or a ``float``, not a ``bool``, and neither infinite nor
    NaN."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def integer(
    key: str,
    value: Any,
    *,
    accepted: str,
    low: int | None = None,
    high: int | None = None,
    message: str | None = None,
) -> int:
    """``value`` when it is an integer in ``[low, high]`` (either end optional).

    :param message: what the error says, whatever is wrong; default: ``must be an integer``,
        ``must be >= low`` or ``must be <= high``.
    :raises OptionError: naming ``key``, ``value`` and ``accepted``.
    """
    problem = _problem(value, is_integer(value), "must be an integer", low, high, "{}")
    if problem:
        raise OptionError(message or problem, key=key, value=value, accepted=accepted)
    return int(value)


def number(
    key: str,
    value: Any,
    *,
    accepted: str,
    low: float | None = None,
    high: float | None = None,
    message: str | None = None,
) -> float:
    """``value`` as a ``float`` when it is a finite number in ``[low, high]`` (either end
    optional).

    :param message: what the error says, whatever is wrong; default: ``must be a finite
        number``, ``must be >= low`` or ``must be <= high`` (``low`` and ``high`` as ``:g``).
    :raises OptionError: naming ``key``, ``value`` and ``accepted``.
    """
    problem = _problem(value, is_finite_number(value), "must be a finite number", low, high, "{:g}")
    if problem:
        raise OptionError(message or problem, key=key, value=value, accepted=accepted)
    return float(value)


def parse_json(text: str | bytes) -> Any:
    """``json.loads(text)``; a document nested too deeply for the parser (``RecursionError``)
    is a ``ValueError`` (as ``json.JSONDecodeError`` is), so callers report it in one line."""
    try:
        return json.loads(text)
    except RecursionError:
        raise ValueError("JSON nested too deeply to read") from None


def _problem(
    value: Any, well_typed: bool, wrong_type: str, low: float | None, high: float | None, form: str
) -> str | None:
    if not well_typed:
        return wrong_type
    if low is not None and value < low:
        return "must be >= " + form.format(low)
    if high is not None and value > high:
        return "must be <= " + form.format(high)
    return None
