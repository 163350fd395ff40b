"""The live view's estimate of when the running iteration ends.

An iteration ends when its last attempt ends, and with exact skipping (``docs/algorithm.md``)
most candidates of an iteration are usually never attempted: once a candidate near the target
is solved, those whose lower bound its cost beats are skipped. Counting every pending candidate
at its whole budget overstates the time left several times over (3 to 10 times on the README's
main job), so the estimate counts:

* the attempts running, each for the budget it has left (none for one being stopped);
* of the candidates not started, only those that can still run: not ruled out by the costs of
  the attempts solved so far (:class:`~acg_core.events.SkipOutlook`, the engine's own rule);
* each of those, for the ``likely`` figure, weighted by its chance of being attempted at all
  (:func:`run_chances`): that no candidate before it which, solved, could rule it out is solved,
  each solved with the chance seen on this run's transfers (:func:`solve_chance`);
* each new attempt at its whole budget, at the timesteps a second one attempt trains (measured
  on the attempts finished lately and the running ones), a running one at its own rate as it
  becomes known; spread over the workers in attempt order as the executor does.

``at_most`` counts every candidate that can still run at its whole budget: the time left if
nothing more is skipped (without exact skipping both figures are the same).
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from acg_core.events import SkipOutlook
from acg_core.task import Task

__all__ = [
    "Estimate",
    "estimate",
    "finish_after",
    "per_attempt_rate",
    "run_chances",
    "seconds_left",
    "solve_chance",
]


@dataclass(frozen=True)
class Estimate:
    """Seconds until the iteration ends: ``likely`` and ``at_most`` (nothing more skipped), and
    the attempts each counts (running and still to start)."""

    likely: float
    at_most: float
    likely_attempts: int
    most_attempts: int


def run_chances(
    outlook: SkipOutlook, target: Task, closed: Iterable[Task], solve_chance: float
) -> dict[Task, float]:
    """Each candidate's chance of being attempted (or, running, of running on): 0 when already
    ruled out; otherwise ``(1 - solve_chance) ** n``, the chance that none of the ``n`` open
    candidates before it that could rule it out is solved. Such a candidate is not the target,
    not ``closed`` (finished unsolved) nor solved already (its cost is known), and its lower
    bound is below ``k``'s, so that solved at that bound it would rule ``k`` out. While none of
    them is solved none is ruled out either (what rules one out would rule ``k`` out too), so
    all of them run: the chance is the same whatever the order they finish in."""
    bounds, shut, ruled = outlook.bounds, set(closed), set(outlook.ruled_out)
    solved = {t for t, _ in outlook.costs}
    threats: list[float] = []  # the bounds of the open candidates seen so far
    chances: dict[Task, float] = {}
    for task in bounds.order:
        low = bounds.bound.get(task)
        if task in ruled:
            chances[task] = 0.0
            continue
        n = sum(1 for b in threats if b < low) if low is not None else 0
        chances[task] = (1.0 - solve_chance) ** n
        if low is not None and task != target and task not in shut and task not in solved:
            threats.append(low)
    return chances


def solve_chance(solved: int, finished: int) -> float:
    """The chance a candidate's attempt is solved: (solved + 1) / (finished + 2) over this run's
    attempts that transferred a prior, the target's left out (it is attempted first in every
    iteration, and solved only once): Laplace's rule, ½ before any finished."""
    return (solved + 1) / (finished + 2)


def finish_after(left: Sequence[float], work: Sequence[float], workers: int) -> float:
    """Seconds until the running attempts (``left``: each one's seconds to go) and then the
    ``work`` (seconds each, in order) are done on ``workers`` lanes (or one per running attempt,
    when a batching executor runs more at once), each piece on the lane free first."""
    lanes = sorted(max(0.0, x) for x in left)
    lanes += [0.0] * max(0, workers - len(lanes))
    if not lanes:
        return 0.0
    heapq.heapify(lanes)
    for seconds in work:
        heapq.heappush(lanes, heapq.heappop(lanes) + seconds)
    return max(lanes)


def per_attempt_rate(samples: Iterable[tuple[float, float]]) -> float | None:
    """Timesteps a second one attempt trains, from (timesteps, seconds) samples: the attempts
    finished lately and the running ones so far (``None`` before any timestep)."""
    steps = seconds = 0.0
    for t, s in samples:
        steps, seconds = steps + max(0.0, t), seconds + max(0.0, s)
    return steps / seconds if steps > 0 and seconds > 0 else None


#: seconds of the pooled rate a running attempt's own rate is blended with (it starts at the
#: pooled rate and becomes its own as it trains: one alone on the machine trains faster)
OWN_RATE_PRIOR = 20.0


def seconds_left(timesteps: int, budget: int, measured: tuple[float, float], rate: float) -> float:
    """Seconds a running attempt at ``timesteps`` has left of its budget, at its own rate
    (``measured``: timesteps, seconds) blended with the pooled ``rate``
    (:data:`OWN_RATE_PRIOR`)."""
    steps, seconds = measured
    own = (max(0.0, steps) + rate * OWN_RATE_PRIOR) / (max(0.0, seconds) + OWN_RATE_PRIOR)
    return max(0, budget - timesteps) / own


def estimate(
    order: Sequence[Task],
    left: Mapping[Task, float],
    gone: Iterable[Task],
    chances: Mapping[Task, float],
    each: float,
    workers: int,
) -> Estimate:
    """The :class:`Estimate` for an iteration attempting ``order``: ``left`` the seconds each
    running attempt has left (:func:`seconds_left`), ``gone`` the candidates finished,
    ``chances`` each candidate's chance of being attempted (:func:`run_chances`; a candidate
    missing from it runs for certain), ``each`` the seconds a new attempt takes."""
    out = set(gone) | set(left)
    pending = [t for t in order if t not in out and chances.get(t, 1.0) > 0.0]
    # a running attempt already ruled out is being stopped: it ends within moments
    running = [s if chances.get(k, 1.0) > 0.0 else 0.0 for k, s in left.items()]
    expected = [chances.get(t, 1.0) for t in pending]
    return Estimate(
        likely=finish_after(running, [c * each for c in expected], workers),
        at_most=finish_after(running, [each] * len(pending), workers),
        likely_attempts=len(left) + round(sum(expected)),
        most_attempts=len(left) + len(pending),
    )
