"""The methods a run directory holds: Algorithm 1, the two baselines and any configured
episode-level curricula, with one display label and one result file each.

A method is named by a string everywhere (the store, the file names, the CLI, ``study.json``).
The three built-in methods are :class:`Method`'s values; every other name a configuration gives
(``[study] methods``, ``[curricula.<name>]``) is a **curriculum method**: one agent trained with
the configured learner while a curriculum plugin chooses each episode's task
(``docs/curricula.md``). :func:`label`, :func:`result_file` and :func:`check_curriculum_name`
are the one place their names, labels and files are decided.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from enum import StrEnum

__all__ = [
    "BUILT_IN",
    "INITIAL",
    "RUN_ORDER",
    "STUDY_METHODS",
    "Method",
    "check_curriculum_name",
    "is_curriculum",
    "label",
    "result_file",
    "run_order",
    "study_methods",
]


class Method(StrEnum):
    """A built-in method's name (in the store, the file names, the CLI) is its value."""

    PLAN = "plan"
    SCRATCH = "scratch"
    DIRECT = "direct"

    @property
    def label(self) -> str:
        """How the views, tables and figures name it."""
        return _LABELS[self]

    @property
    def result_file(self) -> str:
        """The file the method writes in its run directory."""
        return "curriculum.json" if self is Method.PLAN else f"{self.value}.json"

    @classmethod
    def parse(cls, name: str) -> Method:
        try:
            return cls(name)
        except ValueError:
            accepted = ", ".join(m.value for m in cls)
            raise ValueError(f"unknown method {name!r} (accepted: {accepted})") from None


_LABELS = {
    Method.PLAN: "curriculum (Algorithm 1)",
    Method.SCRATCH: "scratch",
    Method.DIRECT: "direct transfer",
}

#: The method that ``M_0``'s attempt belongs to, so that the plan and the direct baseline of one
#: run directory share π₀.
INITIAL = "initial"
#: The order of a seed's methods in ``study.json`` and the tables: the baselines first.
STUDY_METHODS = (Method.SCRATCH, Method.DIRECT, Method.PLAN)
#: The order a study runs them in: every seed's Algorithm 1 first, then the direct baselines,
#: then the scratch baselines (by far the most timesteps), so that a study cut short has the
#: comparisons that matter most and resumes with the rest.
RUN_ORDER = (Method.PLAN, Method.DIRECT, Method.SCRATCH)
#: The built-in methods' names.
BUILT_IN: tuple[str, ...] = tuple(m.value for m in Method)

_NAME = re.compile(r"^[a-z][a-z0-9_-]{0,39}$")
#: Names a curriculum method may not take: the built-ins, π₀'s method, and names whose result
#: file or folder would collide with a run or study directory's own.
_RESERVED = frozenset({*BUILT_IN, INITIAL, "curriculum", "study", "policies", "run", "seeds"})


def is_curriculum(name: str) -> bool:
    """Whether ``name`` is a curriculum method (not one of the built-ins)."""
    return name not in BUILT_IN


def check_curriculum_name(name: object) -> str | None:
    """Why ``name`` cannot name a curriculum method (``None``: it can)."""
    if not isinstance(name, str) or not _NAME.match(name):
        return "lower-case letters, digits, '-' or '_', starting with a letter (at most 40)"
    if name in _RESERVED:
        return f"a name other than {', '.join(sorted(_RESERVED))}"
    return None


def label(name: str) -> str:
    """How the views, tables and figures name method ``name``."""
    if name in BUILT_IN:
        return Method(name).label
    return f"{name} (episode curriculum)"


def result_file(name: str) -> str:
    """The file method ``name`` writes in its run directory."""
    if name in BUILT_IN:
        return Method(name).result_file
    return f"{name}.json"


def study_methods(curricula: Iterable[str] = ()) -> tuple[str, ...]:
    """The order of a seed's methods in ``study.json`` and the tables: the baselines,
    Algorithm 1, then the curriculum methods in the order given."""
    return (*(m.value for m in STUDY_METHODS), *curricula)


def run_order(chosen: Iterable[str]) -> tuple[str, ...]:
    """The order a study runs ``chosen`` in: :data:`RUN_ORDER`'s for the built-ins, then the
    curriculum methods in the order given."""
    names = list(dict.fromkeys(chosen))
    return (
        *(m.value for m in RUN_ORDER if m.value in names),
        *(n for n in names if is_curriculum(n)),
    )
