"""The run store: one SQLite file per run directory, policy files beside it.

``DIR/run.sqlite`` holds the configuration (and its fingerprint), every finished attempt
(committed before the engine moves on), the engine's decisions (chosen, pruned, iteration and
run events) and each method's result. ``DIR/policies/`` holds the policy files learners wrote.

``--resume`` reuses every finished attempt whose key (method, iteration, task, prior, budget,
seed) matches, so an interrupted run ends with the same curriculum and redoes nothing finished.
An attempt another method already did -- the same task, prior policy, budget and seed, e.g. the
direct baseline's attempts that Algorithm 1's first iteration made, or the scratch baseline's
attempt on the initial task, which is π₀ -- is found by :meth:`RunStore.same_work` and copied
under the new method rather than trained again. A directory made with another configuration is
refused.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from acg_core.errors import StoreError
from acg_core.events import Event
from acg_core.files import folder, make_folder, open_new
from acg_core.interfaces import Attempt
from acg_core.results import MethodResult, result_from_json
from acg_core.results.environment import Environment, capture
from acg_core.results.held_out import HeldOutEvaluation
from acg_core.results.screening import Screening, screening_key
from acg_core.storage import schema
from acg_core.storage.directory import POLICIES, STORE_FILE, RunDirectory
from acg_core.storage.identity import AttemptIdentity, attempt_key
from acg_core.storage.lock import RunLock, refuse_if_held
from acg_core.storage.rows import attempt_of_row
from acg_core.storage.store_file import (
    connect_read_only,
    new_store_file,
    store_file,
    unchanged,
)
from acg_core.task import Task

__all__ = ["SCHEMA", "STORE_FILE", "RunStore", "attempt_key", "check"]

SCHEMA = schema.SCHEMA

log = logging.getLogger("acg")


def _new_meta(fingerprint: str, config: dict[str, Any]) -> dict[str, str]:
    return {
        "schema": SCHEMA,
        "fingerprint": fingerprint,
        "config": json.dumps(config, sort_keys=True),
        "created": str(time.time()),
        "environment": json.dumps(capture().to_json()),
    }


class RunStore:
    """A run directory's SQLite store.

    :param directory: the run directory (created if missing); :attr:`run_directory` is it,
        :attr:`directory` its path.
    :param fingerprint: the configuration's fingerprint (:meth:`Config.fingerprint`).
    :param config: the normalised configuration, recorded for ``acg report``.
    :param resume: continue a run already in the directory.
    :param method: the method about to run (``plan``, ``scratch``, ``direct``); a directory that
        already holds this method's attempts is refused unless ``resume``.
    """

    _lock: RunLock | None
    #: the events logged before this session wrote anything else: kept back, so that a run
    #: refused before it recorded anything (a missing prior, say) leaves the store as it was
    _held: list[tuple[float, str, str, str]]
    _writing: bool

    def __init__(
        self,
        directory: RunDirectory,
        fingerprint: str,
        config: dict[str, Any],
        *,
        resume: bool = False,
        method: str | None = None,
    ) -> None:
        self.run_directory = directory
        self.directory = directory.path
        self.path = directory.store
        self._held, self._writing = [], False
        self._prepare_directory()
        self._lock = RunLock(self.directory)
        self._lock.acquire()
        try:
            found = store_file(self.path)
            existed = found is not None
            if found is None:
                found = new_store_file(self.path)
            self._db = sqlite3.connect(self.path)
            unchanged(self.path, found)
            if existed:
                self._adopt(fingerprint, resume, method)
            else:
                schema.create(self._db, _new_meta(fingerprint, config))
        except BaseException:
            self.close()
            raise
        self.fingerprint = fingerprint

    def _prepare_directory(self) -> None:
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            make_folder(self.directory, POLICIES)
            with folder(self.directory, create=False) as fd:
                probe, name = open_new(fd, ".acg-write-test-")
                os.close(probe)
                os.unlink(name, dir_fd=fd)
        except OSError as exc:
            raise StoreError(
                f"{self.directory}: output directory is not writable ({exc.strerror or exc}); "
                "choose another --out"
            ) from None

    def _adopt(self, fingerprint: str, resume: bool, method: str | None) -> None:
        """Check the store already in the directory (complete, this configuration) and bring
        a legacy one to the current version."""
        stored = schema.check(self._db, self.path)
        self._refuse(stored["fingerprint"], fingerprint, resume, method)
        if schema.is_legacy(self._db):
            schema.migrate(self._db, self.directory)

    def _refuse(self, stored: str, fingerprint: str, resume: bool, method: str | None) -> None:
        """Refuse a store of another configuration, or one that holds ``method`` already
        when not resuming."""
        if stored != fingerprint:
            raise StoreError(
                f"{self.directory}: holds a run of a different configuration (fingerprint "
                f"{stored}, this config {fingerprint}); nothing was "
                "changed: use another --out, or the configuration that made it"
            )
        if method and not resume and self.has_method(method):
            raise StoreError(
                f"{self.directory}: already holds a '{method}' run of this configuration; "
                "nothing was changed: pass --resume to continue it, or use another --out"
            )

    @classmethod
    def read_only(cls, directory: RunDirectory | str | Path) -> RunStore:
        """Open an existing store for reading only: nothing is created or written (a report
        of a study in a read-only checkout, or of one still running).

        :raises StoreError: if ``directory`` holds no readable acg run store.
        """
        self = cls.__new__(cls)
        self.run_directory = (
            directory if isinstance(directory, RunDirectory) else RunDirectory(directory)
        )
        self.directory = self.run_directory.path
        self.path = self.run_directory.store
        self._lock = None
        self._held, self._writing = [], False
        found = store_file(self.path)
        if found is None:
            raise StoreError(f"{self.path}: not a readable acg run store (no such file)")
        try:
            self._db = connect_read_only(self.path)
            unchanged(self.path, found)
            stored = schema.check(self._db, self.path)
        except BaseException:
            self.close()
            raise
        self.fingerprint = stored["fingerprint"]
        return self

    # -- reading -----------------------------------------------------------------------------
    def meta(self, key: str) -> str | None:
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return row[0] if row else None

    @property
    def config(self) -> dict[str, Any]:
        """The recorded configuration (a JSON object: :func:`schema.check` refused any other)."""
        return schema.config_of(self.meta("config") or "{}", self.path)

    @property
    def environment(self) -> Environment | None:
        """The environment the store was created in (``None``: a store older than that)."""
        text = self.meta("environment")
        if not text:
            return None
        try:
            return Environment.from_json(json.loads(text))
        except (ValueError, KeyError, TypeError):
            raise StoreError(
                f"{self.path}: its recorded environment is not readable; accepted: "
                "a store written by acg"
            ) from None

    def methods(self) -> list[str]:
        """The methods with a stored result, in the order they finished."""
        rows = self._db.execute("SELECT method FROM runs ORDER BY finished_at").fetchall()
        return [r[0] for r in rows]

    def has_method(self, method: str) -> bool:
        """True when this method has attempts or a result here (a run that failed at ``M_0``
        has only the latter)."""
        row = self._db.execute(
            "SELECT 1 FROM attempts WHERE method = ? LIMIT 1", (method,)
        ).fetchone()
        if row is None:
            row = self._db.execute(
                "SELECT 1 FROM runs WHERE method = ? LIMIT 1", (method,)
            ).fetchone()
        return row is not None

    def lookup(self, key: str) -> Attempt | None:
        """The finished attempt with this key, if any (cancelled or failed ones are not
        reused)."""
        row = self._db.execute(
            "SELECT * FROM attempts WHERE key = ? AND error IS NULL AND cancelled = 0", (key,)
        ).fetchone()
        return attempt_of_row(self._db, row) if row else None

    def same_work(
        self,
        iteration: int,
        task: Task,
        prior: Task | None,
        budget: int,
        seed: int,
        prior_policy: str | None,
    ) -> Attempt | None:
        """A finished attempt of any method that did exactly this work: the same iteration,
        task, prior task and prior policy file, budget and seed (so the same training run), or
        ``None``. Cancelled or failed attempts are not offered."""
        row = self._db.execute(
            "SELECT * FROM attempts WHERE iteration = ? AND params = ? AND prior IS ?"
            " AND budget = ? AND seed = ? AND prior_policy IS ? AND error IS NULL AND cancelled = 0"
            " ORDER BY finished_at, rowid LIMIT 1",
            (iteration, task.key, prior.key if prior else None, budget, seed, prior_policy),
        ).fetchone()
        return attempt_of_row(self._db, row) if row else None

    def attempts(
        self, method: str | None = None, *, include_speculative: bool = True
    ) -> list[Attempt]:
        sql = "SELECT * FROM attempts"
        args: list[Any] = []
        clauses = []
        if method:
            clauses.append("method = ?")
            args.append(method)
        if not include_speculative:
            clauses.append("speculative = 0")
        if clauses:
            sql += " WHERE " + " AND ".join(clauses)
        sql += " ORDER BY finished_at, rowid"
        cur = self._db.execute(sql, args)
        return [attempt_of_row(self._db, row, cur) for row in cur.fetchall()]

    def count(self, method: str | None = None) -> int:
        if method:
            return self._db.execute(
                "SELECT COUNT(*) FROM attempts WHERE method = ?", (method,)
            ).fetchone()[0]
        return self._db.execute("SELECT COUNT(*) FROM attempts").fetchone()[0]

    def events(self, method: str | None = None) -> Iterator[tuple[str, str, dict[str, Any]]]:
        sql, args = "SELECT method, kind, data FROM events", []
        if method:
            sql, args = sql + " WHERE method = ?", [method]
        for m, kind, data in self._db.execute(sql + " ORDER BY id", args):
            yield m, kind, json.loads(data)

    def result(self, method: str) -> MethodResult | None:
        """The method's stored result, or ``None`` when it has not finished here.

        :raises StoreError: if the stored result is not a readable result record.
        """
        row = self._db.execute("SELECT result FROM runs WHERE method = ?", (method,)).fetchone()
        if row is None:
            return None
        try:
            return result_from_json(json.loads(row[0]))
        except (ValueError, KeyError, TypeError) as exc:
            raise StoreError(
                f"{self.path}: the stored '{method}' result is not readable "
                f"({type(exc).__name__}: {exc}); accepted: a store written by acg"
            ) from None

    # -- writing -----------------------------------------------------------------------------
    def record(self, attempt: Attempt, *, speculative: bool = False) -> None:
        """Commit a finished attempt (replacing an earlier try with the same key)."""
        key = AttemptIdentity.of(attempt).key
        with self._db:
            self._flush()
            self._db.execute(
                f"INSERT OR REPLACE INTO attempts VALUES ({', '.join('?' * 21)})",
                (
                    key,
                    attempt.method,
                    attempt.iteration,
                    attempt.label,
                    attempt.task.key,
                    attempt.prior.key if attempt.prior else None,
                    attempt.budget,
                    attempt.seed,
                    int(attempt.solved),
                    attempt.timesteps,
                    attempt.eval_timesteps,
                    json.dumps(attempt.curve),
                    attempt.policy,
                    attempt.prior_policy,
                    attempt.wall_seconds,
                    attempt.error,
                    int(attempt.cancelled),
                    int(speculative),
                    json.dumps(dict(attempt.info), default=str),
                    time.time(),
                    json.dumps([f.to_json() for f in attempt.files]),
                ),
            )

    def log(self, method: str, kind: str, data: dict[str, Any]) -> None:
        """Keep an event (written with this session's first attempt, screening or result, or
        when the store is closed without a refusal: :meth:`__exit__`)."""
        row = (time.time(), method, kind, json.dumps(data, default=str))
        if not self._writing:
            self._held.append(row)
            return
        with self._db:
            self._db.execute("INSERT INTO events (time, method, kind, data) VALUES (?,?,?,?)", row)

    def _flush(self) -> None:
        """Write the events kept back (inside the caller's transaction)."""
        self._writing = True
        held, self._held = self._held, []
        self._db.executemany("INSERT INTO events (time, method, kind, data) VALUES (?,?,?,?)", held)

    def finish(self, method: str, result: MethodResult) -> None:
        """Commit a method's result (replacing an earlier one; a replay's identical result
        keeps the time the first run finished, and so the methods' order)."""
        with self._db:
            self._flush()
            self._db.execute(
                "INSERT INTO runs VALUES (?,?,?,?) ON CONFLICT (method) DO UPDATE SET"
                " status = excluded.status, result = excluded.result, finished_at = CASE"
                " WHEN result = excluded.result THEN finished_at ELSE excluded.finished_at END",
                (method, result.status, json.dumps(result.to_json()), time.time()),
            )

    def listener(self, event: Event) -> None:
        """Consume the engine's events: attempts are committed as they finish, and each
        event's own record (:meth:`Event.persist`) is kept."""
        event.persist(self)

    # -- zero-shot screening -----------------------------------------------------------------
    def record_screening(self, screening: Screening) -> None:
        """Commit one screening evaluation (replacing an earlier one with the same key)."""
        s = screening
        key = screening_key(s.iteration, s.task, s.prior, s.seed)
        with self._db:
            self._flush()
            self._db.execute(
                "INSERT OR REPLACE INTO screenings VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
                (
                    key,
                    s.method,
                    s.iteration,
                    s.label,
                    s.task.key,
                    s.prior.key if s.prior else None,
                    s.seed,
                    s.mean_return,
                    s.eval_timesteps,
                    s.threshold,
                    s.wall_seconds,
                    time.time(),
                ),
            )

    def screening(self, key: str) -> Screening | None:
        """The stored screening evaluation with this key (:func:`screening_key`), if any."""
        rows = self._screenings("WHERE key = ?", (key,))
        return rows[0] if rows else None

    def screenings(self, method: str | None = None) -> list[Screening]:
        """Every stored screening evaluation (of ``method``), in the order they finished; none
        in a store older than screening."""
        where, args = ("WHERE method = ?", (method,)) if method else ("", ())
        return self._screenings(where, args)

    def _screenings(self, where: str, args: tuple[Any, ...]) -> list[Screening]:
        try:
            cur = self._db.execute(
                "SELECT method, iteration, params, prior, seed, mean_return, eval_timesteps,"
                f" threshold, wall_seconds FROM screenings {where} ORDER BY finished_at, rowid",
                args,
            )
        except sqlite3.OperationalError:  # a read-only store written before screening existed
            return []
        return [
            Screening(
                method=m,
                iteration=it,
                task=Task.of(json.loads(params)),
                prior=Task.of(json.loads(prior)) if prior else None,
                seed=seed,
                mean_return=ret,
                eval_timesteps=steps,
                threshold=threshold,
                wall_seconds=wall,
            )
            for m, it, params, prior, seed, ret, steps, threshold, wall in cur.fetchall()
        ]

    # -- the held-out test set -----------------------------------------------------------------
    def record_held_out(self, evaluation: HeldOutEvaluation) -> None:
        """Commit one test-set evaluation (replacing an earlier one with the same key); the
        ``held_out`` table is made by the first one."""
        e = evaluation
        with self._db:
            self._flush()
            self._db.execute(schema.HELD_OUT_DDL)
            self._db.execute(
                "INSERT OR REPLACE INTO held_out VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
                (
                    e.key,
                    e.method,
                    e.timesteps,
                    e.policy,
                    e.task.label,
                    e.task.key,
                    e.seed,
                    e.mean_return,
                    e.eval_timesteps,
                    e.threshold,
                    e.wall_seconds,
                    time.time(),
                ),
            )

    def _has_held_out(self) -> bool:
        row = self._db.execute(
            "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'held_out'"
        ).fetchone()
        return row is not None

    def held_out_keys(self) -> set[str]:
        """The keys (:func:`~acg_core.results.held_out.held_out_key`) of every stored test-set
        evaluation."""
        if not self._has_held_out():
            return set()
        return {r[0] for r in self._db.execute("SELECT key FROM held_out")}

    def held_out(self, method: str | None = None) -> list[HeldOutEvaluation]:
        """Every stored test-set evaluation (of ``method``), in the order they finished; none
        in a store without the ``held_out`` table (a run without ``[evaluation]``).

        :raises StoreError: when a stored row is not a readable evaluation.
        """
        if not self._has_held_out():
            return []
        where, args = ("WHERE method = ?", (method,)) if method else ("", ())
        cur = self._db.execute(
            "SELECT method, timesteps, policy, params, seed, mean_return, eval_timesteps,"
            f" threshold, wall_seconds FROM held_out {where} ORDER BY finished_at, rowid",
            args,
        )
        try:
            return [
                HeldOutEvaluation(
                    method=m,
                    timesteps=int(t),
                    policy=str(policy),
                    task=Task.of(json.loads(params)),
                    seed=int(seed),
                    mean_return=float(ret),
                    eval_timesteps=int(steps),
                    threshold=float(threshold),
                    wall_seconds=float(wall),
                )
                for m, t, policy, params, seed, ret, steps, threshold, wall in cur.fetchall()
            ]
        except (ValueError, TypeError, AttributeError) as exc:
            raise StoreError(
                f"{self.path}: a stored held-out evaluation is not readable "
                f"({type(exc).__name__}: {exc}); accepted: a store written by acg"
            ) from None

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, kind: type[BaseException] | None, *_: object) -> None:
        """Close; a run refused (:class:`StoreError`) before it recorded anything leaves no
        event behind, as its message says ("nothing was changed")."""
        self.close(refused=kind is not None and issubclass(kind, StoreError))

    def close(self, *, refused: bool = False) -> None:
        """Close the store (the events kept back written, unless ``refused``) and drop the
        lock."""
        db = getattr(self, "_db", None)
        if db is not None and self._held and not refused:
            with contextlib.suppress(sqlite3.Error), db:
                self._flush()
        if db is not None:
            db.close()
            self._db = None  # type: ignore[assignment]
        if self._lock is not None:
            self._lock.release()
            self._lock = None


def check(
    directory: RunDirectory,
    fingerprint: str,
    *,
    resume: bool = False,
    method: str | None = None,
) -> None:
    """Refuse, reading only, what opening :class:`RunStore` with these arguments would refuse
    for the store already in ``directory`` (another process holds it, a damaged store, another
    configuration, ``method`` already run without ``resume``); nothing is created or written.
    A directory without a store passes (its writability is found when the store is made).

    :raises StoreError: with the message opening the store gives.
    """
    if not directory.exists():
        return
    refuse_if_held(directory.path)
    store = RunStore.read_only(directory)
    try:
        store._refuse(store.fingerprint, fingerprint, resume, method)
    finally:
        store.close()
