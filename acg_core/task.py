"""Tasks and the task space (docs/algorithm.md, step 1).

A :class:`Task` is one point of the parameter space: an immutable, ordered mapping from a
parameter name to its value, labelled like the paper (``0.9-0.3``). A :class:`TaskSpace` holds
``p`` dimensions of ``n`` values each, the initial task ``M_0`` (the first value of every
dimension) and the target ``M_t`` (the last), a distance and the "between" test used for
pruning.

A space may also be a **box** (``[space] kind = "box"``): every dimension has a ``low`` and a
``high`` and any point between them is a task (:meth:`TaskSpace.contains`,
:meth:`TaskSpace.sample`, :meth:`TaskSpace.point`). A box may hold a grid too (the dimensions'
``values``, for Algorithm 1 and the grid strategies) or none (:attr:`TaskSpace.grid` is
``None``; each dimension's values are then just its initial and target value).
"""

from __future__ import annotations

import itertools
import json
import math
import random
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Dimension", "Task", "TaskSpace", "format_value"]

_DECIMALS = 10
#: a point of a box is rounded to this many significant digits of its dimension's width
#: (``TaskSpace.point``): labels stay short (``0.931-1.274`` in a box 1.2 wide)
POINT_DIGITS = 4


def format_value(value: float) -> str:
    """Format a parameter value the way task labels show it (``0.3``, ``1.1``, ``2``)."""
    return format(round(float(value), _DECIMALS), "g")


@dataclass(frozen=True, order=True)
class Task:
    """One task: parameter name → value, in the space's dimension order.

    ``Task`` is hashable and picklable; two tasks are equal when their parameters are equal.
    Build one with :meth:`Task.of`.
    """

    items: tuple[tuple[str, float], ...]

    @classmethod
    def of(cls, params: Mapping[str, float] | Sequence[tuple[str, float]]) -> Task:
        pairs = params.items() if isinstance(params, Mapping) else params
        return cls(tuple((str(k), round(float(v), _DECIMALS)) for k, v in pairs))

    @property
    def params(self) -> dict[str, float]:
        """The parameters as a plain dict (a copy)."""
        return dict(self.items)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(k for k, _ in self.items)

    @property
    def values(self) -> tuple[float, ...]:
        return tuple(v for _, v in self.items)

    @property
    def label(self) -> str:
        """The paper's label: values joined by ``-`` in dimension order (``0.9-0.3``)."""
        return "-".join(format_value(v) for v in self.values)

    @property
    def key(self) -> str:
        """A JSON string of the parameters in dimension order, unique per task; used by the
        store (and turned back into the task by ``Task.of(json.loads(key))``)."""
        return json.dumps(self.params)

    def __getitem__(self, name: str) -> float:
        for k, v in self.items:
            if k == name:
                return v
        raise KeyError(name)

    def __str__(self) -> str:
        return self.label


@dataclass(frozen=True)
class Dimension:
    """One dimension of a task space: a parameter name and its ordered candidate values.

    ``values[0]`` belongs to the initial task, ``values[-1]`` to the target. A box's dimension
    also has ``low`` and ``high`` (``None`` on a grid): any value between them is a task's.
    """

    name: str
    values: tuple[float, ...]
    low: float | None = None
    high: float | None = None

    def __post_init__(self) -> None:
        if (self.low is None) != (self.high is None):
            raise ValueError(f"dimension '{self.name}' needs both low and high, or neither")
        if self.low is not None and self.high is not None:
            if not self.low < self.high:
                raise ValueError(f"dimension '{self.name}': low {self.low} >= high {self.high}")
            eps = 10.0 ** (-_DECIMALS + 1)
            outside = [v for v in self.values if not self.low - eps <= v <= self.high + eps]
            if outside:
                raise ValueError(
                    f"dimension '{self.name}': values {outside} outside [{self.low}, {self.high}]"
                )

    @classmethod
    def linspace(cls, name: str, start: float, stop: float, n: int) -> Dimension:
        if n < 2:
            raise ValueError(f"dimension '{name}' needs n >= 2 values, got {n}")
        step = (stop - start) / (n - 1)
        values = tuple(round(start + i * step, _DECIMALS) for i in range(n))
        return cls(name, values)

    @property
    def initial(self) -> float:
        return self.values[0]

    @property
    def target(self) -> float:
        return self.values[-1]

    @property
    def span(self) -> float:
        return abs(self.target - self.initial)

    @property
    def bounds(self) -> tuple[float, float]:
        """``(low, high)``: the box's, or on a grid the smallest and the largest value."""
        if self.low is not None and self.high is not None:
            return self.low, self.high
        return min(self.values), max(self.values)

    def quantised(self, value: float) -> float:
        """``value`` rounded to :data:`POINT_DIGITS` significant digits of the width
        ``high - low`` and clipped into ``[low, high]`` (what :meth:`TaskSpace.point` keeps)."""
        low, high = self.bounds
        step = 10.0 ** (math.floor(math.log10(high - low)) - POINT_DIGITS + 1)
        rounded = round(round(float(value) / step) * step, _DECIMALS)
        return min(max(rounded, low), high)


class TaskSpace:
    """The candidate tasks: the product of the dimensions' values, ``n^p`` tasks; or a box.

    :param dimensions: the dimensions, in label order.
    :param distance: ``"euclidean"`` (default; the paper's distance in parameter space) or
        ``"normalised"`` (each dimension divided by its span, for dimensions in different units).
    :param grid: whether the dimensions' values form a grid of tasks (default). ``False`` only
        for a box (dimensions with ``low``/``high``) without one: its dimensions' values are
        just the initial and the target value, :attr:`grid` is ``None`` and :attr:`tasks` empty.
    """

    DISTANCES = ("euclidean", "normalised")

    def __init__(
        self, dimensions: Sequence[Dimension], distance: str = "euclidean", *, grid: bool = True
    ) -> None:
        if not dimensions:
            raise ValueError("a task space needs at least one dimension")
        names = [d.name for d in dimensions]
        if len(set(names)) != len(names):
            raise ValueError(f"dimension names repeat: {names}")
        if distance not in self.DISTANCES:
            raise ValueError(f"distance must be one of {self.DISTANCES}, got {distance!r}")
        boxed = {d.low is not None for d in dimensions}
        if len(boxed) > 1:
            raise ValueError("either every dimension has low and high (a box) or none does")
        self.dimensions: tuple[Dimension, ...] = tuple(dimensions)
        self.distance_kind = distance
        #: any point between the dimensions' ``low`` and ``high`` is a task
        self.is_box = boxed == {True}
        if not grid and not self.is_box:
            raise ValueError("a space without a grid must be a box (dimensions with low/high)")
        if not grid and any(len(d.values) != 2 for d in self.dimensions):
            raise ValueError("a box without a grid gives each dimension its initial and target")
        self.gridded = grid
        self._tasks = (
            tuple(
                Task.of(list(zip(names, combo, strict=True)))
                for combo in itertools.product(*(d.values for d in self.dimensions))
            )
            if grid
            else ()
        )
        self._index = {t: i for i, t in enumerate(self._tasks)}
        if self.initial == self.target:
            raise ValueError("the initial task equals the target task")

    # -- the tasks ---------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.dimensions)

    @property
    def initial(self) -> Task:
        return Task.of([(d.name, d.initial) for d in self.dimensions])

    @property
    def target(self) -> Task:
        return Task.of([(d.name, d.target) for d in self.dimensions])

    @property
    def tasks(self) -> tuple[Task, ...]:
        """Every task of the grid, in row-major order of the dimensions (the first varies
        slowest); empty for a box without a grid."""
        return self._tasks

    @property
    def grid(self) -> tuple[Task, ...] | None:
        """The grid's tasks (:attr:`tasks`), or ``None`` for a box without a grid: what
        Algorithm 1, the grid strategies and the grid curricula need."""
        return self._tasks if self.gridded else None

    # -- the box -------------------------------------------------------------------------------
    @property
    def low(self) -> tuple[float, ...]:
        """Every dimension's lowest value, in dimension order (:attr:`Dimension.bounds`)."""
        return tuple(d.bounds[0] for d in self.dimensions)

    @property
    def high(self) -> tuple[float, ...]:
        """Every dimension's highest value, in dimension order."""
        return tuple(d.bounds[1] for d in self.dimensions)

    def contains(self, task: Task | Mapping[str, float]) -> bool:
        """Whether ``task`` is a task of the space: a point inside the box (bounds included),
        or on a grid that is not a box one of its tasks."""
        params = task.params if isinstance(task, Task) else dict(task)
        if set(params) != set(self.names):
            return False
        if not self.is_box:
            return Task.of({n: params[n] for n in self.names}) in self._index
        eps = 10.0 ** (-_DECIMALS + 1)
        return all(
            d.bounds[0] - eps <= float(params[d.name]) <= d.bounds[1] + eps for d in self.dimensions
        )

    def point(self, values: Mapping[str, float] | Sequence[float]) -> Task:
        """The box's task at ``values`` (by name, or in dimension order), each value rounded to
        :data:`POINT_DIGITS` significant digits of its dimension's width and clipped into the
        box (:meth:`Dimension.quantised`): what a continuous curriculum returns from ``sample``.

        :raises ValueError: on a space that is not a box, or for missing values.
        """
        if not self.is_box:
            raise ValueError("point() needs a box ([space] kind = 'box')")
        seq = [values[n] for n in self.names] if isinstance(values, Mapping) else list(values)
        if len(seq) != len(self.dimensions):
            raise ValueError(f"point() needs {len(self.dimensions)} values, got {len(seq)}")
        return Task.of(
            [(d.name, d.quantised(v)) for d, v in zip(self.dimensions, seq, strict=True)]
        )

    def sample(self, rng: Any, n: int = 1) -> tuple[Task, ...]:
        """``n`` tasks drawn uniformly: from the box (through :meth:`point`), or on a grid that
        is not a box from its tasks. ``rng`` is a :class:`random.Random` or a numpy
        ``Generator`` (anything whose ``random()`` gives a float in [0, 1))."""
        if not self.is_box:
            if isinstance(rng, random.Random):
                return tuple(rng.choice(self._tasks) for _ in range(n))
            return tuple(self._tasks[int(rng.random() * len(self._tasks))] for _ in range(n))
        lows, highs = self.low, self.high
        return tuple(
            self.point(
                [lo + float(rng.random()) * (hi - lo) for lo, hi in zip(lows, highs, strict=True)]
            )
            for _ in range(n)
        )

    def __len__(self) -> int:
        return len(self._tasks)

    def __iter__(self) -> Iterator[Task]:
        return iter(self._tasks)

    def __contains__(self, task: object) -> bool:
        return task in self._index

    def index(self, task: Task) -> int:
        """Position of ``task`` in :attr:`tasks`; used to break ties deterministically."""
        return self._index[task]

    def task(self, params: Mapping[str, float]) -> Task:
        """The space's task with these parameters (``KeyError`` when it is not a candidate: not
        on the grid, or, in a box, outside it)."""
        t = Task.of({n: params[n] for n in self.names})
        if t not in self._index and not (self.is_box and self.contains(t)):
            raise KeyError(t.label)
        return t

    def by_label(self, label: str) -> Task:
        """The grid's task (or the initial or target task) labelled ``label``; a label may be
        shared by two points of a box, so the store keys tasks by :attr:`Task.key`."""
        for t in (*self._tasks, self.initial, self.target):
            if t.label == label:
                return t
        raise KeyError(label)

    # -- geometry ----------------------------------------------------------------------------
    def distance(self, a: Task, b: Task) -> float:
        """Distance between two tasks in parameter space (see ``distance`` above)."""
        total = 0.0
        for d in self.dimensions:
            diff = a[d.name] - b[d.name]
            if self.distance_kind == "normalised" and d.span > 0:
                diff /= d.span
            total += diff * diff
        return math.sqrt(total)

    def outward(self) -> tuple[Task, ...]:
        """Every task from the initial task outwards: by distance from the initial task, ties
        in the space's order, the target last (a fixed sequence's stages)."""
        initial, target = self.initial, self.target
        rest = sorted(
            (t for t in self._tasks if t != target),
            key=lambda t: (self.distance(initial, t), self.index(t)),
        )
        return (*rest, target)

    def between(self, task: Task, chosen: Task, target: Task | None = None) -> bool:
        """True when, on every dimension, ``task`` lies in the closed interval spanned by
        ``chosen`` and ``target`` (docs/algorithm.md, step 5)."""
        target = target or self.target
        eps = 10.0 ** (-_DECIMALS + 1)
        for d in self.dimensions:
            lo, hi = sorted((chosen[d.name], target[d.name]))
            if not (lo - eps <= task[d.name] <= hi + eps):
                return False
        return True

    # -- serialisation -----------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The recorded form: a grid's as it always was; a box adds ``kind``, ``grid`` and
        every dimension's ``low`` and ``high``."""
        if not self.is_box:
            return {
                "dimensions": [{"name": d.name, "values": list(d.values)} for d in self.dimensions],
                "distance": self.distance_kind,
            }
        return {
            "dimensions": [
                {"name": d.name, "values": list(d.values), "low": d.low, "high": d.high}
                for d in self.dimensions
            ],
            "distance": self.distance_kind,
            "kind": "box",
            "grid": self.gridded,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TaskSpace:
        dims = [
            Dimension(
                d["name"],
                tuple(float(v) for v in d["values"]),
                None if d.get("low") is None else float(d["low"]),
                None if d.get("high") is None else float(d["high"]),
            )
            for d in data["dimensions"]
        ]
        return cls(
            dims, distance=data.get("distance", "euclidean"), grid=bool(data.get("grid", True))
        )

    def __getstate__(self) -> dict[str, Any]:
        return self.to_dict()

    def __setstate__(self, state: dict[str, Any]) -> None:
        other = TaskSpace.from_dict(state)
        self.__dict__.update(other.__dict__)

    def __repr__(self) -> str:
        dims = ", ".join(
            f"{d.name}={list(d.values)}"
            + (
                f" in [{format_value(d.bounds[0])}, {format_value(d.bounds[1])}]"
                if d.low is not None
                else ""
            )
            for d in self.dimensions
        )
        return f"TaskSpace({dims}{'' if self.gridded else ', no grid'})"
