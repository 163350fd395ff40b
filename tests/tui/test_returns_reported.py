"""Every learner's evaluations reach the live view: each point of an attempt's learning curve
arrives as an ``AttemptProgressed`` event carrying its mean return while the attempt runs, in
the engine's process and through the worker pool (issue 24, finding 10)."""

from __future__ import annotations

import pytest

from acg_core.config.loader import parse_config
from acg_core.events import AttemptFinished, AttemptProgressed, Event
from acg_core.session.run import run_method
from acg_core.testing.kit import config
from acg_core.tui import LiveState


@pytest.mark.slow
@pytest.mark.parametrize(
    ("preset", "workers"),
    # SB3's callback, the toy's loop and the batched learners' members (SB3's callback rule),
    # in this process; the toy's also through the worker pool
    [("toy", 1), ("toy", 2), ("tiny-pendulum", 1), ("tiny-batched", 1)],
)
def test_each_evaluation_is_reported_with_its_return(tmp_path, preset, workers):
    data = config(preset, run={"scratch_tasks": "target", "threshold": 1e9})
    if preset == "toy":
        data["run"]["scratch_budget"] = 500
    events: list[Event] = []
    state = LiveState()
    best: list[float | None] = []

    def listen(event: Event) -> None:
        events.append(event)
        state.apply(event)
        if isinstance(event, AttemptProgressed) and event.mean_return is not None:
            best.append(state.running[event.task].best)

    cfg = parse_config(data, path="acg.toml")
    run_method(cfg, tmp_path / "run", "scratch", workers=workers, listeners=[listen])
    finished = [e.attempt for e in events if isinstance(e, AttemptFinished)]
    assert len(finished) == 1 and len(finished[0].curve) >= 2
    reported = [
        (e.timesteps, e.mean_return)
        for e in events
        if isinstance(e, AttemptProgressed) and e.mean_return is not None
    ]
    assert reported == list(finished[0].curve)
    running_best = [max(r for _, r in reported[: i + 1]) for i in range(len(reported))]
    assert best == running_best  # the view's "best so far" beside the bar
