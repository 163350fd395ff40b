"""The methods a run directory holds: Algorithm 1 and the two baselines, with one display
label each."""

from __future__ import annotations

from enum import StrEnum

__all__ = ["INITIAL", "RUN_ORDER", "STUDY_METHODS", "Method"]


class Method(StrEnum):
    """A method's name (in the store, the file names, the CLI) is its value."""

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
