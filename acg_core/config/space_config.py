"""The ``[space]`` table: a grid of tasks or a box (docs/configuration.md), read into a
:class:`SpaceConfig` whose dimensions are typed by the parametriser's parameters later
(:mod:`acg_core.config.space_types`), and its recorded form."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from acg_core.config.located import ErrorAt
from acg_core.errors import ConfigError
from acg_core.task import Dimension, TaskSpace, format_value
from acg_core.validate import is_finite_number, is_integer

__all__ = ["MAX_TASKS", "SPACE_KINDS", "GivenDimension", "SpaceConfig", "parse_space"]

_SPACE_KEYS = {
    "initial": "a table of parameter = number",
    "target": "a table of parameter = number",
    "n": "an integer >= 2, or a table of parameter = integer >= 2",
    "values": "a table of parameter = list of >= 2 distinct numbers",
    "distance": "'euclidean' or 'normalised'",
    "kind": "'grid' (default) or 'box' (any point from low to high is a task)",
    "low": "a table of parameter = number <= its initial and target value (kind = 'box')",
    "high": "a table of parameter = number >= its initial and target value (kind = 'box')",
}
SPACE_KINDS = ("grid", "box")
#: The largest task space accepted: Algorithm 1 attempts every candidate, so a space far larger
#: than this is a mistake (a typo in ``n``), not an experiment.
MAX_TASKS = 10_000


#: ``space.initial`` or ``space.target``: a number, or a string naming a choice
_Point = dict[str, float | str]


@dataclass(frozen=True)
class GivenDimension:
    """One dimension as ``[space]`` wrote it, kept so that a parameter's kind (``int``,
    ``choice``: :class:`~acg_core.interfaces.ParameterSpec`) can be applied once the
    parametriser's parameters are known (:func:`acg_core.config.space_types.typed_space`).

    A string names a choice of a ``choice`` parameter; its :class:`SpaceConfig` dimension is a
    placeholder (the positions ``0, 1, ...``) until then.
    """

    name: str
    #: ``space.initial.<name>`` and ``space.target.<name>`` (``None``: not given)
    initial: float | str | None
    target: float | str | None
    #: the key that gave the values: ``space.values.<name>``, ``space.n`` or ``space.n.<name>``
    key: str
    #: ``space.values.<name>`` as written; empty when the values are spaced by ``n``
    values: tuple[float | str, ...] = ()
    #: the number of values (``len(values)`` when listed)
    n: int = 0

    @property
    def listed(self) -> bool:
        return bool(self.values)

    @property
    def named(self) -> bool:
        """Whether a string names one of its values (only a choice parameter's can)."""
        return any(isinstance(v, str) for v in (self.initial, self.target, *self.values))

    def to_dict(self, dimension: Dimension) -> dict[str, Any]:
        """The recorded form (:meth:`Config.to_dict`): the values, or, for a dimension that
        names choices by ``n``, its ends and ``n``."""
        if not self.named:
            return {"name": self.name, "values": list(dimension.values)}
        if self.listed:
            return {"name": self.name, "values": list(self.values)}
        return {"name": self.name, "values": [self.initial, self.target], "n": self.n}


@dataclass(frozen=True)
class SpaceConfig:
    """The ``[space]`` table: the task space's dimensions and its distance.

    ``given`` (one per dimension, in order) is the table as written: a parameter's kind is
    applied to it where the parameters are known (:mod:`acg_core.config.space_types`).
    """

    dimensions: tuple[Dimension, ...]
    distance: str = "euclidean"
    given: tuple[GivenDimension, ...] = ()
    #: ``space.kind``: ``"grid"``, or ``"box"`` (the dimensions have ``low`` and ``high``)
    kind: str = "grid"
    #: whether the dimensions' values form a grid (a box without ``n`` or ``values`` has none)
    gridded: bool = True

    @property
    def size(self) -> int:
        """How many tasks the grid holds (known before the parameters' kinds are applied; 0 for
        a box without a grid)."""
        if not self.gridded:
            return 0
        return math.prod(len(d.values) for d in self.dimensions)

    def build(self) -> TaskSpace:
        """The :class:`~acg_core.task.TaskSpace` these dimensions span, when no string names a
        choice (:func:`acg_core.config.space_types.typed_space` applies the parameters' kinds:
        ``int``, ``choice``)."""
        for g in self.given:
            if g.named:
                where = [
                    (f"space.{e}.{g.name}", v)
                    for e, v in (("initial", g.initial), ("target", g.target))
                    if isinstance(v, str)
                ]
                key, value = where[0] if where else (g.key, list(g.values))
                raise ConfigError(
                    "names a choice, but the space was built without its parameters",
                    key=key,
                    value=value,
                    accepted="a number, or a choice parameter's value",
                )
        return TaskSpace(self.dimensions, distance=self.distance, grid=self.gridded)

    def to_dict(self) -> dict[str, Any]:
        """The recorded form: every dimension's values (see :meth:`GivenDimension.to_dict`); a
        box adds ``kind``, ``grid`` and each dimension's ``low`` and ``high``
        (:meth:`~acg_core.task.TaskSpace.to_dict`'s form)."""
        given = self.given or tuple(GivenDimension(d.name, None, None, "") for d in self.dimensions)
        dims = [g.to_dict(d) for g, d in zip(given, self.dimensions, strict=True)]
        if self.kind != "box":
            return {"dimensions": dims, "distance": self.distance}
        for row, d in zip(dims, self.dimensions, strict=True):
            row.update(low=d.low, high=d.high)
        return {
            "dimensions": dims,
            "distance": self.distance,
            "kind": "box",
            "grid": self.gridded,
        }


def parse_space(space: Any, err: ErrorAt) -> SpaceConfig:
    if space is None:
        raise err("space", None, "table [space] is required", "[space] with initial and target")
    if not isinstance(space, Mapping):
        raise err("space", space, "must be a table", "[space]")
    for key in space:
        if key not in _SPACE_KEYS:
            raise err(f"space.{key}", space[key], "unknown key", ", ".join(_SPACE_KEYS))
    values = space.get("values", {})
    if not isinstance(values, Mapping):
        raise err("space.values", values, "must be a table", _SPACE_KEYS["values"])
    initial = _point(space.get("initial", {}), "space.initial", err)
    target = _point(space.get("target", {}), "space.target", err)
    names = list(dict.fromkeys([*initial, *target, *values]))
    if not names:
        raise err("space.initial", None, "is required", _SPACE_KEYS["initial"])
    kind = _space_kind(space, err)
    gridded = kind == "grid" or "n" in space or bool(values)
    n_raw = space.get("n", 5) if gridded else 2
    ends = (initial, target)
    given = [
        _listed_dimension(name, values[name], n_raw, ends, err)
        if name in values
        else _spaced_dimension(name, n_raw, ends, err)
        for name in names
    ]
    dims = [d for d, _ in given]
    if isinstance(n_raw, Mapping):
        for name in n_raw:
            if name not in names:
                raise err(
                    f"space.n.{name}", n_raw[name], "not a dimension of the space", ", ".join(names)
                )
    size = math.prod(len(d.values) for d in dims)
    if gridded and size > MAX_TASKS:
        raise err(
            "space.n",
            n_raw,
            f"the space would hold {size} tasks",
            f"at most {MAX_TASKS} tasks (the product of the values per dimension)",
        )
    distance = space.get("distance", "euclidean")
    if distance not in TaskSpace.DISTANCES:
        raise err("space.distance", distance, "unknown distance", _SPACE_KEYS["distance"])
    if kind == "box":
        dims = _boxed(space, names, dims, given, err)
    return SpaceConfig(tuple(dims), distance, tuple(g for _, g in given), kind, gridded)


def _space_kind(space: Mapping[str, Any], err: ErrorAt) -> str:
    """``space.kind``; ``space.low`` and ``space.high`` are refused on a grid."""
    kind = space.get("kind", "grid")
    if kind not in SPACE_KINDS:
        raise err("space.kind", kind, "unknown kind of space", _SPACE_KEYS["kind"])
    if kind != "box":
        for key in ("low", "high"):
            if key in space:
                raise err(
                    f"space.{key}",
                    space[key],
                    "bounds a box, but the space is a grid",
                    'kind = "box" beside it, or no space.low and space.high',
                )
    return kind


def _boxed(
    space: Mapping[str, Any],
    names: list[str],
    dims: list[Dimension],
    given: list[tuple[Dimension, GivenDimension]],
    err: ErrorAt,
) -> list[Dimension]:
    """A box's dimensions: each with ``low`` and ``high`` (default: the smallest and the
    largest of its values), numbers only, every value inside."""
    for _, g in given:
        if g.named:
            key, value = next(
                (
                    (f"space.{e}.{g.name}", v)
                    for e, v in (("initial", g.initial), ("target", g.target))
                    if isinstance(v, str)
                ),
                (g.key, list(g.values)),
            )
            raise err(
                key,
                value,
                "names a choice, but a box's dimensions take numbers",
                'numbers, or kind = "grid" for a choice parameter',
            )
    bounds = {}
    for end in ("low", "high"):
        table = _point(space.get(end, {}), f"space.{end}", err)
        for name, v in table.items():
            if name not in names:
                raise err(
                    f"space.{end}.{name}", v, "not a dimension of the space", ", ".join(names)
                )
            if isinstance(v, str):
                raise err(f"space.{end}.{name}", v, "must be a finite number", "a number")
        bounds[end] = table
    out = []
    for dim in dims:
        low = float(bounds["low"].get(dim.name, min(dim.values)))
        high = float(bounds["high"].get(dim.name, max(dim.values)))
        if low > min(dim.values):
            raise err(
                f"space.low.{dim.name}",
                low,
                f"above {format_value(min(dim.values))}, a value of the space",
                f"a number <= {format_value(min(dim.values))} (its initial, target and values)",
            )
        if high < max(dim.values):
            raise err(
                f"space.high.{dim.name}",
                high,
                f"below {format_value(max(dim.values))}, a value of the space",
                f"a number >= {format_value(max(dim.values))} (its initial, target and values)",
            )
        out.append(Dimension(dim.name, dim.values, round(low, 10), round(high, 10)))
    return out


def _listed_dimension(
    name: str, vals: Any, n_raw: Any, ends: tuple[_Point, _Point], err: ErrorAt
) -> tuple[Dimension, GivenDimension]:
    """A dimension given by ``space.values.<name>`` (strings: a choice parameter's values,
    kept for :mod:`acg_core.config.space_types`; their dimension holds their positions)."""
    key = f"space.values.{name}"
    if not isinstance(vals, list) or len(vals) < 2:
        raise err(key, vals, "needs at least 2 values", _SPACE_KEYS["values"])
    if not all(is_finite_number(v) or isinstance(v, str) for v in vals):
        raise err(key, vals, "values must be finite numbers", _SPACE_KEYS["values"])
    if len(set(vals)) != len(vals):
        raise err(key, vals, "values repeat", _SPACE_KEYS["values"])
    named = any(isinstance(v, str) for v in vals)
    steps = [] if named else [b - a for a, b in itertools.pairwise(vals)]
    if not (all(d > 0 for d in steps) or all(d < 0 for d in steps)):
        raise err(
            key,
            vals,
            "values must go monotonically from the initial to the target value",
            "an increasing or a decreasing list",
        )
    if isinstance(n_raw, Mapping) and name in n_raw:
        raise err(
            f"space.n.{name}",
            n_raw[name],
            f"dimension '{name}' is given by space.values",
            "either space.n or space.values for a dimension, not both",
        )
    for end, point, idx in (("initial", ends[0], 0), ("target", ends[1], -1)):
        if name in point and not _same(point[name], vals[idx]):
            verb = "start" if idx == 0 else "end"
            raise err(key, vals, f"must {verb} with space.{end}.{name} = {point[name]!r}")
    given = GivenDimension(name, ends[0].get(name), ends[1].get(name), key, tuple(vals), len(vals))
    if named:
        return Dimension(name, tuple(float(i) for i in range(len(vals)))), given
    dim = Dimension(name, tuple(round(float(v), 10) for v in vals))
    return _distinct(key, dim, err, vals), given


def _same(a: float | str, b: float | str) -> bool:
    """One value written twice: equal strings, or equal numbers."""
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return float(a) == float(b)


def _spaced_dimension(
    name: str, n_raw: Any, ends: tuple[_Point, _Point], err: ErrorAt
) -> tuple[Dimension, GivenDimension]:
    """A dimension of ``space.n`` equally spaced values from its initial to its target value
    (an end that is a string names a choice: the dimension holds the positions ``0..n-1``
    until :mod:`acg_core.config.space_types` spaces the choices' indices)."""
    initial, target = ends
    for end, point in (("initial", initial), ("target", target)):
        if name not in point:
            raise err(
                f"space.{end}.{name}",
                None,
                f"missing: dimension '{name}' needs both ends",
                "a number, or an explicit space.values list",
            )
    n = n_raw.get(name, 5) if isinstance(n_raw, Mapping) else n_raw
    nkey = f"space.n.{name}" if isinstance(n_raw, Mapping) else "space.n"
    if not is_integer(n):
        raise err(nkey, n, "must be an integer", _SPACE_KEYS["n"])
    if n < 2:
        raise err(nkey, n, "must be >= 2 (the initial and the target value)", _SPACE_KEYS["n"])
    if n > MAX_TASKS:
        raise err(nkey, n, "too many values", f"at most {MAX_TASKS} tasks in the whole space")
    if _same(initial[name], target[name]):
        raise err(
            f"space.target.{name}",
            target[name],
            f"equals space.initial.{name}; a constant belongs in the parametriser's options",
            "a value different from the initial one",
        )
    given = GivenDimension(name, initial[name], target[name], nkey, (), n)
    a, b = initial[name], target[name]
    if isinstance(a, str) or isinstance(b, str):
        return Dimension.linspace(name, 0.0, float(n - 1), n), given
    return _distinct(nkey, Dimension.linspace(name, float(a), float(b), n), err, n), given


def _distinct(key: str, dim: Dimension, err: ErrorAt, given: Any) -> Dimension:
    """Refuse values that become one task: equal once rounded to the 10 decimals tasks keep, or
    with the same label (``format_value``: 6 significant digits)."""
    for a, b in itertools.pairwise(dim.values):
        if a == b or format_value(a) == format_value(b):
            raise err(
                key,
                given,
                f"values {a!r} and {b!r} of {dim.name} are one task (label {format_value(a)})",
                "values whose labels differ (6 significant digits)",
            )
    return dim


def _point(value: Any, key: str, err: ErrorAt) -> _Point:
    """``space.initial`` or ``space.target``: numbers, or strings naming a choice parameter's
    values (resolved by :mod:`acg_core.config.space_types`)."""
    if not isinstance(value, Mapping):
        raise err(key, value, "must be a table", "a table of parameter = number")
    out: _Point = {}
    for name, v in value.items():
        if isinstance(v, str):
            out[name] = v
            continue
        if not is_finite_number(v):
            raise err(f"{key}.{name}", v, "must be a finite number", "a number")
        out[name] = float(v)
    return out
