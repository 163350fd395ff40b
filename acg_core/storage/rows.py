"""Stored attempt rows read back as :class:`~acg_core.interfaces.Attempt` records, each
column's type checked first (SQLite keeps whatever it is given)."""

from __future__ import annotations

import json
import logging
import math
import sqlite3
from typing import Any

from acg_core.errors import StoreError
from acg_core.files import FileDigest
from acg_core.interfaces import Attempt
from acg_core.task import Task

__all__ = ["COLUMN_TYPES", "attempt_of", "attempt_of_row", "check_types", "finite_curve"]

log = logging.getLogger("acg")


def attempt_of_row(
    db: sqlite3.Connection, row: tuple, cur: sqlite3.Cursor | None = None
) -> Attempt:
    cols = [c[0] for c in (cur or db.execute("SELECT * FROM attempts LIMIT 0")).description]
    r = dict(zip(cols, row, strict=True))
    try:
        return attempt_of(r)
    except (ValueError, KeyError, TypeError, RecursionError) as exc:
        path = db.execute("PRAGMA database_list").fetchone()[2]
        raise StoreError(
            f"{path}: attempt {r.get('key')!r} is not readable ({type(exc).__name__}: {exc}); "
            "accepted: a store written by acg"
        ) from None


def finite_curve(points: list[Any], key: str) -> tuple[tuple[int, float], ...]:
    """A stored curve without its non-finite points (a store from before outcomes were
    checked may hold NaN or inf); their number is logged, never drawn."""
    curve = tuple((int(t), float(v)) for t, v in points)
    finite = tuple(p for p in curve if math.isfinite(p[1]))
    if len(finite) != len(curve):
        log.warning(
            "attempt %s: %d non-finite learning-curve points left out",
            key,
            len(curve) - len(finite),
        )
    return finite


#: the type each stored attempt column must have (SQLite keeps whatever it is given)
COLUMN_TYPES: dict[str, tuple[type, ...]] = {
    "key": (str,),
    "method": (str,),
    "iteration": (int,),
    "params": (str,),
    "prior": (str, type(None)),
    "budget": (int,),
    "seed": (int,),
    "solved": (int,),
    "timesteps": (int,),
    "eval_timesteps": (int,),
    "curve": (str,),
    "policy": (str, type(None)),
    "prior_policy": (str, type(None)),
    "wall_seconds": (int, float),
    "error": (str, type(None)),
    "cancelled": (int,),
    "info": (str,),
}


def check_types(r: dict[str, Any]) -> None:
    """Refuse a row whose column holds another type (text timesteps, a BLOB seed, ...)."""
    for name, types in COLUMN_TYPES.items():
        value = r[name]
        if not isinstance(value, types) or isinstance(value, bool):
            accepted = " or ".join("NULL" if t is type(None) else t.__name__ for t in types)
            raise ValueError(
                f"column {name} holds {type(value).__name__} {value!r:.40}, accepted: {accepted}"
            )


def attempt_of(r: dict[str, Any]) -> Attempt:
    check_types(r)
    prior = r["prior"]
    return Attempt(
        method=r["method"],
        iteration=r["iteration"],
        task=Task.of(json.loads(r["params"])),
        prior=Task.of(json.loads(prior)) if prior else None,
        budget=r["budget"],
        seed=r["seed"],
        solved=bool(r["solved"]),
        timesteps=r["timesteps"],
        curve=finite_curve(json.loads(r["curve"]), r["key"]),
        policy=r["policy"],
        prior_policy=r["prior_policy"],
        eval_timesteps=r["eval_timesteps"],
        wall_seconds=r["wall_seconds"],
        error=r["error"],
        cancelled=bool(r["cancelled"]),
        info=json.loads(r["info"]),
        files=tuple(FileDigest.from_json(f) for f in json.loads(r.get("files") or "[]")),
    )
