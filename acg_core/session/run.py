"""One run service: configuration → components → check → executor → store → engine → result.

:func:`run_method` is what ``acg plan``, ``acg baseline``, ``acg study`` and the tests call to
run one method in one run directory; nothing else puts a run together.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable
from contextlib import ExitStack
from pathlib import Path

from acg_core.config.components import Components, build_components, probe_environments
from acg_core.config.loader import Config
from acg_core.errors import ConfigError, OptionError
from acg_core.evaluation.run import HeldOutRun, evaluate_held_out
from acg_core.events import Event, HeldOutEvaluated
from acg_core.execution import Executor, executor_for
from acg_core.methods import Method, is_curriculum
from acg_core.plugin.manager import PluginManager
from acg_core.results import MethodResult
from acg_core.results.environment import capture, differences
from acg_core.results.held_out import held_out_curve
from acg_core.session.engine import Engine
from acg_core.storage.directory import RunDirectory, StudyDirectory, directory_kind
from acg_core.storage.store import RunStore
from acg_core.storage.store import check as check_store

__all__ = [
    "RunDirectory",
    "StudyDirectory",
    "check",
    "check_grid",
    "check_libraries",
    "directory_kind",
    "evaluate_method",
    "open_store",
    "run_method",
]

log = logging.getLogger("acg")


def warn_if_environment_changed(store: RunStore) -> list[str]:
    """Warn (logger ``acg``) when the store was made under another environment: its attempts
    stay valid, new ones may differ in the last bits and so in their results."""
    stored = store.environment
    changed = differences(stored, capture()) if stored is not None else []
    if changed:
        log.warning(
            "%s was made under another environment (%s): stored attempts are reused, "
            "new ones may not match what that environment would give",
            store.directory,
            "; ".join(changed[:4]) + ("; …" if len(changed) > 4 else ""),
        )
    return changed


def _run_directory(directory: RunDirectory | str | Path) -> RunDirectory:
    return directory if isinstance(directory, RunDirectory) else RunDirectory(directory)


def open_store(
    config: Config,
    directory: RunDirectory | str | Path,
    *,
    resume: bool = False,
    method: str | None = None,
) -> RunStore:
    """The run directory's store for ``config`` (created, or checked against the one there:
    another configuration, or a method already run without ``resume``, is refused)."""
    return RunStore(
        _run_directory(directory),
        config.fingerprint(),
        config.to_dict(),
        resume=resume,
        method=method,
    )


def check(
    config: Config,
    directory: RunDirectory | str | Path,
    *,
    resume: bool = False,
    method: str | None = None,
) -> None:
    """Refuse, before anything is started or written, what :func:`open_store` would refuse
    (:func:`acg_core.storage.store.check`: read only)."""
    check_store(_run_directory(directory), config.fingerprint(), resume=resume, method=method)


#: the built-in methods whose attempts start from a prior (the others learn from scratch)
TRANSFERS = (Method.PLAN.value, Method.DIRECT.value)


def check_libraries(components: Components, methods: Iterable[str] | None = None) -> None:
    """Refuse, before anything is started or written, a learner the installed libraries cannot
    serve for ``methods`` (:meth:`~acg_core.interfaces.Learner.check_libraries`; ``None``: any
    method, as ``acg config check`` asks): one line naming the file, the option and the
    version needed."""
    transfers = methods is None or any(m in TRANSFERS for m in methods)
    try:
        components.learner.check_libraries(transfers=transfers)
    except OptionError as exc:
        raise exc.located(components.config.path, prefix="learner") from None


#: the built-in methods that work on the space's grid (Algorithm 1 and its strategies)
GRID_METHODS = (Method.PLAN.value, Method.DIRECT.value)


def check_grid(config: Config, methods: Iterable[str]) -> None:
    """Refuse, before anything is started or written, Algorithm 1 or the direct baseline on a
    box without a grid (``space.kind = "box"`` with neither ``n`` nor ``values``): one line
    naming ``space`` and saying to add ``n``."""
    if config.space.gridded:
        return
    for method in methods:
        if method in GRID_METHODS:
            name = "Algorithm 1 (plan)" if method == Method.PLAN.value else "the direct baseline"
            raise ConfigError(
                f"is a box without a grid, but {name} attempts the tasks of a grid",
                file=config.path,
                key="space",
                value="kind = 'box'",
                accepted="space.n (a grid inside the box, e.g. n = 4), or the methods scratch "
                "and continuous curricula only",
            )


def run_method(
    config: Config,
    directory: RunDirectory | str | Path,
    method: str,
    *,
    workers: int | None = None,
    resume: bool = False,
    listeners: Iterable[Callable[[Event], None]] = (),
    executor: Executor | None = None,
    manager: PluginManager | None = None,
    components: Components | None = None,
    probe: bool = False,
    held_out: bool = False,
) -> MethodResult:
    """Run ``method`` (``plan``, ``scratch``, ``direct`` or a curriculum method) of ``config``
    in ``directory`` and return its result (also written to the directory's result file and store).

    What cannot run is refused before anything is started or stored, in this order: the
    components (:class:`~acg_core.errors.ConfigError`), what the installed libraries cannot
    serve for ``method`` (:func:`check_libraries`), the environments (``probe``), the run
    directory (:func:`check`), the executor (a cluster that cannot be used).

    :param workers: attempts run concurrently (default: ``run.workers``); ignored when an
        ``executor`` is given.
    :param resume: continue a run already in ``directory``, reusing its finished attempts.
    :param listeners: called with every event, after the store.
    :param executor: run attempts here (left open); default: a new one for this call.
    :param manager: the plugin manager (default: the installed plugins).
    :param components: already built components of ``config`` (default: built here).
    :param probe: step every environment once first (:func:`probe_environments`: a learner
        that cannot act here is refused before the run starts).
    :param held_out: then evaluate the method's policies on the held-out test set, when the
        configuration has ``[evaluation]`` (:func:`~acg_core.evaluation.run.evaluate_held_out`:
        evaluations already stored are not run again).
    """
    name = method if is_curriculum(method) else Method.parse(method).value
    if workers is not None:
        config = config.with_overrides(workers=workers)
    check_grid(config, [name])
    components = components or build_components(config, manager)
    check_libraries(components, [name])
    if probe:
        probe_environments(components)
    folder = _run_directory(directory)
    check(config, folder, resume=resume, method=name)
    with ExitStack() as stack:
        if executor is None:
            executor = stack.enter_context(executor_for(config))
        store = open_store(config, folder, resume=resume, method=name)
        stack.push(store)  # closed; a refusal (StoreError) leaves no event behind
        if resume:
            warn_if_environment_changed(store)
        listeners = list(listeners)
        result = Engine(components, store, executor, listeners).run(name)
        if held_out:
            _held_out(components, store, executor, name, listeners)
        return result


def _held_out(
    components: Components,
    store: RunStore,
    executor: Executor,
    method: str,
    listeners: Iterable[Callable[[Event], None]],
) -> HeldOutRun | None:
    """The method's held-out evaluation; the listeners and the store hear what it did
    (:class:`~acg_core.events.HeldOutEvaluated`)."""
    started = time.perf_counter()
    run = evaluate_held_out(components, store, executor, method)
    if run is None:
        return None
    curve = held_out_curve(store.held_out(method), method)
    event = HeldOutEvaluated(
        components.config.seed,
        method,
        len(run.points),
        run.tasks,
        run.ran,
        run.stored,
        run.failed,
        curve[-1].mastered if curve else None,
        time.perf_counter() - started,
    )
    for listener in (store.listener, *listeners):
        listener(event)
    return run


def evaluate_method(
    config: Config,
    directory: RunDirectory | str | Path,
    method: str,
    *,
    executor: Executor | None = None,
    manager: PluginManager | None = None,
    components: Components | None = None,
    listeners: Iterable[Callable[[Event], None]] = (),
) -> HeldOutRun | None:
    """Evaluate the stored policies of ``method`` (already run in ``directory``) on the
    held-out test set of ``config``'s ``[evaluation]``, the evaluations already stored left
    out (a method without a stored result has no policies: nothing is run); ``None``
    (nothing opened) without the table.

    :param executor: run the evaluations here (left open); default: a new one for this call.
    :param listeners: hear what was done (:class:`~acg_core.events.HeldOutEvaluated`), after
        the store.
    """
    if config.evaluation is None:
        return None
    folder = _run_directory(directory)
    check(config, folder, resume=True, method=method)
    components = components or build_components(config, manager)
    with ExitStack() as stack:
        if executor is None:
            executor = stack.enter_context(executor_for(config))
        store = open_store(config, folder, resume=True, method=method)
        stack.push(store)
        return _held_out(components, store, executor, method, listeners)
