"""What a curriculum sampled on a box, as its attempt records it: :class:`SampledTasks` (the
training environment, :mod:`acg_core.envs.switching`, writes it; the report's sample map,
:mod:`acg_core.report.samples`, reads it)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["SampledTasks"]


@dataclass(frozen=True)
class SampledTasks:
    """The points a curriculum sampled on a box, one per training episode, as an attempt's
    ``info["curriculum"]["samples"]`` records them (the report's sample map reads them).

    :param names: the dimensions, in the order of each point's values.
    :param points: every episode's point (its values), in episode order.
    :param steps: every episode's training steps (the last one may be unfinished).
    :param dropped: episodes after the first ``MAX_SAMPLES`` (not recorded, only counted).
    """

    names: tuple[str, ...]
    points: tuple[tuple[float, ...], ...]
    steps: tuple[int, ...]
    dropped: int = 0

    def to_json(self) -> dict[str, Any]:
        return {
            "names": list(self.names),
            "points": [list(p) for p in self.points],
            "steps": list(self.steps),
            "dropped": self.dropped,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SampledTasks:
        return cls(
            tuple(str(n) for n in data["names"]),
            tuple(tuple(float(v) for v in p) for p in data["points"]),
            tuple(int(s) for s in data["steps"]),
            int(data.get("dropped", 0)),
        )

    @classmethod
    def of_info(cls, info: Mapping[str, Any]) -> SampledTasks | None:
        """The samples an attempt's ``info`` holds, or ``None`` (a grid's curriculum, another
        learner's info)."""
        data = info.get("curriculum", {}).get("samples") if isinstance(info, Mapping) else None
        if not isinstance(data, Mapping):
            return None
        try:
            return cls.from_json(data)
        except (KeyError, TypeError, ValueError):
            return None
