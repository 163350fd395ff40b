"""Tasks and the task space (docs/algorithm.md, step 1).

A :class:`Task` is one point of the parameter space: an immutable, ordered mapping from a
parameter name to its value, labelled like the paper (``0.9-0.3``). A :class:`TaskSpace` holds
``p`` dimensions of ``n`` values each, the initial task ``M_0`` (the first value of every
dimension) and the target ``M_t`` (the last), a distance and the "between" test used for
pruning.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Dimension", "Task", "TaskSpace", "format_value"]

_DECIMALS = 10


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

    ``values[0]`` belongs to the initial task, ``values[-1]`` to the target.
    """

    name: str
    values: tuple[float, ...]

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


class TaskSpace:
    """The candidate tasks: the product of the dimensions' values, ``n^p`` tasks.

    :param dimensions: the dimensions, in label order.
    :param distance: ``"euclidean"`` (default; the paper's distance in parameter space) or
        ``"normalised"`` (each dimension divided by its span, for dimensions in different units).
    """

    DISTANCES = ("euclidean", "normalised")

    def __init__(self, dimensions: Sequence[Dimension], distance: str = "euclidean") -> None:
        if not dimensions:
            raise ValueError("a task space needs at least one dimension")
        names = [d.name for d in dimensions]
        if len(set(names)) != len(names):
            raise ValueError(f"dimension names repeat: {names}")
        if distance not in self.DISTANCES:
            raise ValueError(f"distance must be one of {self.DISTANCES}, got {distance!r}")
        self.dimensions: tuple[Dimension, ...] = tuple(dimensions)
        self.distance_kind = distance
        self._tasks = tuple(
            Task.of(list(zip(names, combo, strict=True)))
            for combo in itertools.product(*(d.values for d in self.dimensions))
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
        """Every task, in row-major order of the dimensions (the first varies slowest)."""
        return self._tasks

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
        """The space's task with these parameters (``KeyError`` when it is not a candidate)."""
        t = Task.of({n: params[n] for n in self.names})
        if t not in self._index:
            raise KeyError(t.label)
        return t

    def by_label(self, label: str) -> Task:
        for t in self._tasks:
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
        return {
            "dimensions": [{"name": d.name, "values": list(d.values)} for d in self.dimensions],
            "distance": self.distance_kind,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TaskSpace:
        dims = [
            Dimension(d["name"], tuple(float(v) for v in d["values"])) for d in data["dimensions"]
        ]
        return cls(dims, distance=data.get("distance", "euclidean"))

    def __getstate__(self) -> dict[str, Any]:
        return self.to_dict()

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(  # type: ignore[misc]
            [Dimension(d["name"], tuple(d["values"])) for d in state["dimensions"]],
            distance=state["distance"],
        )

    def __repr__(self) -> str:
        dims = ", ".join(f"{d.name}={list(d.values)}" for d in self.dimensions)
        return f"TaskSpace({dims})"
