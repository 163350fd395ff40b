"""The task space with its parameters' kinds applied (``int``, ``choice``:
:class:`~acg_core.interfaces.ParameterSpec`), once the parametriser is known.

The loader parses ``[space]`` before any plugin exists, so it keeps each dimension as written
(:class:`~acg_core.config.loader.GivenDimension`); :func:`typed_space` then

* keeps a ``float`` parameter's dimension as the loader built it (every existing space, its
  labels and its store keys unchanged);
* refuses an ``int`` parameter's dimension whose values are not integers, naming ``space.n``
  (and the ``n`` that would give integers) or ``space.values.<name>``;
* maps a ``choice`` parameter's values, strings or numbers as declared, to their indices
  (``0.0, 1.0, ...``): the task space stays numeric, a label shows the indices and the distance
  between two choices is the distance between their indices. ``space.n`` spaces the indices
  from the initial choice to the target's;
* refuses a box (``space.kind = "box"``) over an ``int`` or a ``choice`` parameter: any point
  of a box is a task, so its parameters must take any number in their range.

Every refusal is a :class:`~acg_core.errors.ConfigError` naming the file and the key.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from acg_core.config.loader import Config
from acg_core.config.space_config import GivenDimension
from acg_core.errors import ConfigError, OptionError
from acg_core.interfaces import ParameterSpec
from acg_core.task import Dimension, TaskSpace, format_value

__all__ = ["choice_lines", "typed_space"]

#: how many values of ``n`` a refusal lists at most
_MAX_LISTED = 6


def typed_space(config: Config, params: Mapping[str, ParameterSpec]) -> TaskSpace:
    """``config``'s task space, each dimension typed by its parameter in ``params`` (a
    dimension ``params`` lacks is left as it is: the caller refuses it by name)."""
    space = config.space
    given = space.given or tuple(GivenDimension(d.name, None, None, "") for d in space.dimensions)
    if space.kind == "box":
        for dim in space.dimensions:
            spec = params.get(dim.name)
            if spec is not None and spec.kind != "float":
                raise ConfigError(
                    f"{dim.name} is {'an' if spec.kind == 'int' else 'a'} {spec.kind} "
                    "parameter, but any point of a box is a task",
                    file=config.path,
                    key="space.kind",
                    value=space.kind,
                    accepted=f'"grid" (a box takes float parameters only; {dim.name} is not)',
                )
    dims = [
        _typed(dim, g, params[dim.name], config.path) if dim.name in params else dim
        for dim, g in zip(space.dimensions, given, strict=True)
    ]
    return TaskSpace(dims, distance=space.distance, grid=space.gridded)


def choice_lines(space: TaskSpace, params: Mapping[str, ParameterSpec]) -> list[str]:
    """One line per choice dimension: its indices (what labels show) and their values
    (``layout: 0 = 'open', 2 = 'rooms'``), for ``acg config check``."""
    lines = []
    for dim in space.dimensions:
        spec = params.get(dim.name)
        if spec is not None and spec.kind == "choice":
            pairs = ", ".join(f"{format_value(v)} = {spec.native(v)!r}" for v in dim.values)
            lines.append(f"{dim.name}: {pairs}")
    return lines


def _typed(dim: Dimension, given: GivenDimension, spec: ParameterSpec, file: str) -> Dimension:
    if spec.kind == "choice":
        return _choice(dim, given, spec, file)
    for key, value in _strings(given):
        raise ConfigError(
            "must be a finite number",
            file=file,
            key=key,
            value=value,
            accepted="a number (a string names a value of a choice parameter)",
        )
    if spec.kind == "int":
        _check_integers(dim, given, file)
    return dim


def _strings(given: GivenDimension) -> Iterator[tuple[str, Any]]:
    """The keys and values of ``given`` that are strings."""
    for end, value in (("initial", given.initial), ("target", given.target)):
        if isinstance(value, str):
            yield f"space.{end}.{given.name}", value
    if any(isinstance(v, str) for v in given.values):
        yield given.key, list(given.values)


def _check_integers(dim: Dimension, given: GivenDimension, file: str) -> None:
    """An ``int`` parameter's values are integers: its ends, then the values between."""
    for end, value in (("initial", dim.initial), ("target", dim.target)):
        if value != round(value):
            raise ConfigError(
                "must be an integer",
                file=file,
                key=f"space.{end}.{dim.name}",
                value=_shown(value),
                accepted=f"an integer ({dim.name} is an integer parameter)",
            )
    if all(v == round(v) for v in dim.values):
        return
    shown = ", ".join(format_value(v) for v in dim.values)
    if given.listed or not given.key:
        raise ConfigError(
            f"not integers, but {dim.name} is an integer parameter",
            file=file,
            key=given.key or f"space.values.{dim.name}",
            value=[_shown(v) for v in dim.values],
            accepted="integers",
        )
    raise ConfigError(
        f"the values of {dim.name} would be {shown}: not integers",
        file=file,
        key=given.key,
        value=given.n,
        accepted=_integer_counts(round(dim.initial), round(dim.target), dim.name),
    )


def _integer_counts(a: int, b: int, name: str) -> str:
    """The ``n`` that space ``a`` to ``b`` by whole steps (``n = 2 or 4``)."""
    span = abs(b - a)
    ns = [str(k + 1) for k in range(1, span + 1) if span % k == 0][:_MAX_LISTED]
    counts = " or ".join([", ".join(ns[:-1]), ns[-1]] if len(ns) > 1 else ns)
    return f"n = {counts}, or space.values.{name}"


def _choice(dim: Dimension, given: GivenDimension, spec: ParameterSpec, file: str) -> Dimension:
    """A choice parameter's dimension: its values' indices."""
    if given.listed:
        indices = [_index(spec, v, given.key, file, given.values) for v in given.values]
        steps = [b - a for a, b in itertools.pairwise(indices)]
        if not (all(s > 0 for s in steps) or all(s < 0 for s in steps)):
            raise ConfigError(
                "the choices must go one way through their declared order",
                file=file,
                key=given.key,
                value=list(given.values),
                accepted=_order(spec),
            )
        return Dimension(dim.name, tuple(indices))
    start = _index(spec, given.initial, f"space.initial.{dim.name}", file)
    stop = _index(spec, given.target, f"space.target.{dim.name}", file)
    spaced = Dimension.linspace(dim.name, start, stop, given.n)
    if any(v != round(v) for v in spaced.values):
        shown = ", ".join(format_value(v) for v in spaced.values)
        raise ConfigError(
            f"the indices of {dim.name}'s choices would be {shown}: not integers",
            file=file,
            key=given.key,
            value=given.n,
            accepted=_integer_counts(round(start), round(stop), dim.name),
        )
    if not given.named and any(
        float(spec.native(i)) != v for i, v in zip(spaced.values, dim.values, strict=True)
    ):
        # numbers spaced as numbers are not these choices; listed, they are recorded exactly
        raise ConfigError(
            f"spaces {dim.name}'s choices by their indices, which are not the numbers "
            + ", ".join(format_value(v) for v in dim.values),
            file=file,
            key=given.key,
            value=given.n,
            accepted=f"space.values.{dim.name} = the choices in order ({_order(spec)})",
        )
    return spaced


def _index(
    spec: ParameterSpec, value: Any, key: str, file: str, listed: Sequence[Any] | None = None
) -> float:
    """``value``'s index among ``spec``'s choices; else a refusal naming ``key`` (and, for
    ``space.values``, the whole list)."""
    try:
        return spec.index_of(value)
    except OptionError:
        raise ConfigError(
            f"{value!r} is not one of {spec.name}'s choices"
            if listed is not None
            else f"not one of {spec.name}'s choices",
            file=file,
            key=key,
            value=list(listed) if listed is not None else value,
            accepted=_order(spec),
        ) from None


def _order(spec: ParameterSpec) -> str:
    return ", ".join(repr(c) for c in spec.choices)


def _shown(value: float) -> int | float:
    return int(value) if value == round(value) else value
