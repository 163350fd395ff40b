"""The run configuration (TOML), validated with messages that name file, key, value and what
is accepted.

Layout::

    [run]                       # the run's numbers
    seed = 0
    budget = 20000              # B: the most timesteps one attempt may use
    initial_budget = 40000      # learning M_0 from scratch (default 2 * budget)
    scratch_budget = 40000      # each task of the scratch baseline (default initial_budget)
    threshold = 9100            # evaluation return that counts as solved
    budget_growth = 1.0         # > 1: a stuck iteration is retried with budget * growth ...
    max_budget = 80000          # ... while the budget stays at most this (default 4 * budget)
    workers = 1                 # attempts run concurrently (--workers overrides)
    executor = "local"          # or "ray" (--executor); docs/cluster.md
    ray_address = "auto"        # join this Ray cluster (default: start a local one)
    cpus_per_attempt = 1        # CPUs (and torch/BLAS threads) per attempt on Ray
    attempt_timeout = 600       # seconds an attempt may run before it is stopped (default: off)

    [space]
    initial = { length1 = 0.3, length2 = 0.3 }   # M_0; key order = dimension order
    target  = { length1 = 1.1, length2 = 1.1 }   # M_t
    n = 5                       # values per dimension, or a table { length1 = 5, length2 = 3 }
    # values = { length1 = [0.3, 0.5, 1.1] }     # explicit values instead (first = initial)
    distance = "euclidean"      # or "normalised"
    # kind = "box"              # any point from initial to target is a task (no n: no grid)
    # low = { length1 = 0.2 }   # a box wider than initial..target (only with kind = "box")
    # high = { length1 = 1.5 }

    [parametriser]              # one table per plugin kind: `name`, then the plugin's options
    name = "pendulum"
    [simulator]
    name = "mujoco"
    [learner]
    name = "ddpg"
    [cost]                      # optional; default: linear with its defaults
    name = "linear"

    [study]                     # optional: what `acg study` runs (docs/study.md)
    methods = ["plan", "direct", "scratch", "uniform"]  # default: the 3 + every [curricula.*]
    curriculum_budget = 40000   # training cap of every curriculum method (default scratch_budget)

    [curricula.uniform]         # optional: a curriculum method's plugin and options
    name = "uniform"            # default: the plugin named like the method

    [evaluation]                # optional: the held-out test set (docs/evaluation.md)
    tasks = "grid"              # or an integer N: N points drawn from the box
    every = 10000               # checkpoint interval of the one-attempt methods (0: final only)
    seed = 0                    # the test set's sampling seed

The plugin tables, and which of them may be left out, are the records of
:data:`acg_core.plugin.kinds.KINDS`. ``[study]`` and ``[curricula]`` add methods beside the
three and change none of their results, so they are not part of the fingerprint: a study made
without them is resumed with them (``docs/curricula.md``). Nor is ``[evaluation]``
(:mod:`acg_core.config.evaluation`): it evaluates stored policies and changes no attempt.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from acg_core.config.evaluation import EvaluationConfig, parse_evaluation
from acg_core.config.located import ErrorAt
from acg_core.config.space_config import (
    GivenDimension,
    SpaceConfig,
    parse_space,
)
from acg_core.errors import ConfigError, OptionError, StoreError
from acg_core.methods import BUILT_IN, Method, check_curriculum_name, is_curriculum
from acg_core.plugin.kinds import KINDS as _KINDS
from acg_core.plugin.kinds import NAMES, Kind
from acg_core.seeding import MAX_SEED
from acg_core.validate import integer, is_finite_number, number

__all__ = [
    "ComponentConfig",
    "Config",
    "CurriculumConfig",
    "EvaluationConfig",
    "GivenDimension",
    "SpaceConfig",
    "parse_config",
    "parse_recorded",
    "read_config",
]

#: The plugin kinds' names, in order (the records are :data:`acg_core.plugin.kinds.KINDS`).
KINDS = NAMES
#: The kinds a run has one component of, each configured by its own table (not the curricula,
#: which are configured per study method).
PER_RUN: tuple[str, ...] = tuple(k.name for k in _KINDS if k.per_run)
#: the largest integer a run setting may hold: SQLite's (and numpy's) 64-bit integers
MAX_INTEGER = 2**63 - 1
#: the most attempts run at once (``--workers``): each is a process with its own simulator
MAX_WORKERS = 256
#: the largest ``run.budget_growth``: a stuck iteration's budget is multiplied by it, and it
#: stays within ``max_budget`` anyway, so a larger factor is a typo, not an experiment
MAX_BUDGET_GROWTH = 100.0

_RUN_KEYS = {
    "seed": f"an integer from 0 to {MAX_SEED}",
    "budget": "an integer > 0 (timesteps)",
    "initial_budget": "an integer > 0 (timesteps)",
    "scratch_budget": "an integer > 0 (timesteps)",
    "threshold": "a finite number (evaluation return)",
    "budget_growth": f"a number from 1 to {MAX_BUDGET_GROWTH:g}",
    "max_budget": "an integer >= budget",
    "workers": f"an integer from 1 to {MAX_WORKERS}",
    "scratch_tasks": "'all' (every task, the paper's Fig. 3) or 'target' (the target only)",
    "executor": "'local' or 'ray'",
    "ray_address": "'auto' or HOST:PORT of a Ray cluster",
    "cpus_per_attempt": "a number > 0",
    "attempt_timeout": "a number of seconds > 0",
}
#: ``[run] scratch_tasks``: which tasks the scratch baseline trains
SCRATCH_TASKS = ("all", "target")
#: Where attempts run: ``local`` (this machine: serially or a process pool) or ``ray``.
EXECUTORS = ("local", "ray")
_SEARCH_KEYS = {
    "exact_skip": "true or false (default true: skip candidates that cannot be chosen)",
    "screen": "true or false (default false: evaluate the prior on every candidate first)",
}
_STUDY_KEYS = {
    "methods": "a list of method names: plan, direct, scratch and curriculum methods",
    "curriculum_budget": "an integer > 0 (training timesteps of each curriculum method)",
}
_TOP_KEYS = ("run", "space", "search", "study", "curricula", "evaluation", *PER_RUN)


@dataclass(frozen=True)
class ComponentConfig:
    """The table of one plugin kind: the component's ``name`` and its ``options``."""

    kind: str
    name: str
    options: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, **self.options}


@dataclass(frozen=True)
class CurriculumConfig:
    """A curriculum method: its ``method`` name, the ``curriculum`` plugin (``name``) and the
    plugin's ``options`` (the table ``[curricula.<method>]``)."""

    method: str
    name: str
    options: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, **self.options}


@dataclass(frozen=True)
class Config:
    """A validated configuration. ``path`` is where it came from (for messages).

    ``components`` holds one :class:`ComponentConfig` per plugin kind, in the order of
    :data:`~acg_core.plugin.kinds.KINDS`; :meth:`component` and the properties
    ``parametriser``, ``simulator``, ``learner`` and ``cost`` read it.
    """

    path: str
    seed: int
    budget: int
    initial_budget: int
    scratch_budget: int
    threshold: float
    budget_growth: float
    max_budget: int
    workers: int
    space: SpaceConfig
    components: Mapping[str, ComponentConfig]
    #: ``[search] exact_skip``: how much is spent, never what is found, so (like ``workers``)
    #: it is not part of the fingerprint
    exact_skip: bool = True
    #: where attempts run (``run.executor``, ``run.ray_address``, ``run.cpus_per_attempt``,
    #: ``run.attempt_timeout``); like ``workers`` not part of the fingerprint
    executor: str = "local"
    ray_address: str | None = None
    cpus_per_attempt: float = 1.0
    attempt_timeout: float | None = None
    #: ``[search] screen``: zero-shot screening is shown and recorded, it never changes a
    #: decision, so it is not part of the fingerprint either
    screen: bool = False
    #: ``[run] scratch_tasks``: which tasks the scratch baseline trains; every attempt is the
    #: same training run either way (its seed comes from the run seed, iteration and task), so
    #: it is not part of the fingerprint: ``acg baseline scratch --resume`` with ``all`` adds
    #: the other tasks to a run directory that holds the target's
    scratch_tasks: str = "all"
    #: ``[study] methods``: what ``acg study`` runs without ``--methods`` (built-ins first)
    methods: tuple[str, ...] = BUILT_IN
    #: the curriculum methods, in ``[study] methods`` order (``[curricula.<method>]``)
    curricula: tuple[CurriculumConfig, ...] = ()
    #: ``[study] curriculum_budget``: the training cap of every curriculum method
    curriculum_budget: int = 0
    #: ``[evaluation]``: the held-out test set (``None``: no table); it changes no attempt,
    #: so it is not part of the fingerprint
    evaluation: EvaluationConfig | None = None

    def curriculum(self, method: str) -> CurriculumConfig:
        """The curriculum method ``method``'s configuration (:class:`KeyError` if none)."""
        for c in self.curricula:
            if c.method == method:
                return c
        raise KeyError(method)

    def curricula_dict(self) -> dict[str, Any]:
        """``[study]`` and ``[curricula]`` as recorded beside the results (not fingerprinted)."""
        return {
            "methods": list(self.methods),
            "curriculum_budget": self.curriculum_budget,
            "curricula": {c.method: c.to_dict() for c in self.curricula},
        }

    def component(self, kind: str) -> ComponentConfig:
        """The table of plugin kind ``kind``."""
        return self.components[kind]

    @property
    def parametriser(self) -> ComponentConfig:
        return self.components["parametriser"]

    @property
    def simulator(self) -> ComponentConfig:
        return self.components["simulator"]

    @property
    def learner(self) -> ComponentConfig:
        return self.components["learner"]

    @property
    def cost(self) -> ComponentConfig:
        return self.components["cost"]

    def to_dict(self) -> dict[str, Any]:
        """The normalised configuration (what the run directory records)."""
        return {
            "run": {
                "seed": self.seed,
                "budget": self.budget,
                "initial_budget": self.initial_budget,
                "scratch_budget": self.scratch_budget,
                "threshold": self.threshold,
                "budget_growth": self.budget_growth,
                "max_budget": self.max_budget,
            },
            "space": self.space.to_dict(),
            **{k: self.component(k).to_dict() for k in PER_RUN},
        }

    def fingerprint(self) -> str:
        """A hash of everything that changes results (not ``workers``): a run directory made
        with another fingerprint is refused on ``--resume``."""
        text = json.dumps(self.to_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def with_overrides(
        self,
        *,
        seed: int | None = None,
        workers: int | None = None,
        scratch_tasks: str | None = None,
        executor: str | None = None,
        ray_address: str | None = None,
    ) -> Config:
        """A copy with the command line's ``--seed``, ``--workers``, ``--scratch-tasks``,
        ``--executor`` and ``--ray-address`` put in."""
        changes: dict[str, Any] = {}
        if scratch_tasks is not None:
            if scratch_tasks not in SCRATCH_TASKS:
                raise ConfigError(
                    "unknown value",
                    key="--scratch-tasks",
                    value=scratch_tasks,
                    accepted=_RUN_KEYS["scratch_tasks"],
                )
            changes["scratch_tasks"] = scratch_tasks
        if executor is not None:
            changes["executor"] = _executor_name(executor, "--executor")
        if ray_address is not None:
            changes["ray_address"] = _ray_address(ray_address, "--ray-address")
        if seed is not None:
            if not 0 <= seed <= MAX_SEED:
                raise ConfigError(
                    f"must be from 0 to {MAX_SEED}",
                    key="--seed",
                    value=seed,
                    accepted=_RUN_KEYS["seed"],
                )
            changes["seed"] = seed
        if workers is not None:
            if not 1 <= workers <= MAX_WORKERS:
                raise ConfigError(
                    f"must be from 1 to {MAX_WORKERS}",
                    key="--workers",
                    value=workers,
                    accepted=_RUN_KEYS["workers"],
                )
            changes["workers"] = workers
        return replace(self, **changes)

    def with_budgets(
        self, *, budget: int | None = None, scratch_budget: int | None = None
    ) -> Config:
        """A copy with the command line's ``--budget`` and ``--scratch-budget`` put in (``acg
        train``). These change results, so unlike :meth:`with_overrides` they change the
        fingerprint; ``max_budget`` is raised to the new budget when it would fall below it."""
        changes: dict[str, Any] = {}
        for key, value in (("budget", budget), ("scratch_budget", scratch_budget)):
            if value is None:
                continue
            if not 1 <= value <= MAX_INTEGER:
                raise ConfigError(
                    "must be > 0",
                    key=f"--{key.replace('_', '-')}",
                    value=value,
                    accepted=_RUN_KEYS[key],
                )
            changes[key] = value
        if "budget" in changes:
            changes["max_budget"] = max(self.max_budget, changes["budget"])
        return replace(self, **changes)


def read_config(path: str | Path) -> Config:
    """Read and validate a TOML configuration file, as it is written (what commands use is
    :func:`acg_core.config.resolve.load_config`, which resolves the learner's options)."""
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise ConfigError("no such file", file=name, accepted="a path to a TOML configuration")
    if p.is_dir():
        raise ConfigError("is a directory, not a file", file=name, accepted="a TOML file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot be read ({exc})", file=name) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML: {exc}", file=name) from None
    except RecursionError:
        raise ConfigError(
            "not valid TOML: nested too deeply to read", file=name, accepted="a TOML configuration"
        ) from None
    return parse_config(data, path=name)


def parse_config(data: Mapping[str, Any], path: str = "<config>") -> Config:
    """Validate an already-parsed configuration mapping."""
    err = ErrorAt(path)
    for key in data:
        if key not in _TOP_KEYS:
            raise err(key, None, "unknown table", ", ".join(_TOP_KEYS))
    run = _parse_run(data.get("run", {}), err)
    space = parse_space(data.get("space"), err)
    components = {
        kind.name: _parse_component(kind, data.get(kind.name), err)
        for kind in _KINDS
        if kind.per_run
    }
    search = _parse_search(data.get("search", {}), err)
    study = _parse_study(
        data.get("study", {}), data.get("curricula", {}), run, err, gridded=space.gridded
    )
    evaluation = parse_evaluation(data.get("evaluation"), space, err)
    return Config(
        path=path,
        **run,
        space=space,
        components=components,
        **search,
        **study,
        evaluation=evaluation,
    )


def _parse_study(
    study: Any, curricula: Any, run: Mapping[str, Any], err: ErrorAt, *, gridded: bool = True
) -> dict[str, Any]:
    """``[study]`` and ``[curricula.<method>]``: the methods ``acg study`` runs and the
    curriculum methods among them (by default every method; on a box without a grid, where
    Algorithm 1 and the direct baseline cannot run, the scratch baseline and the curricula)."""
    if not isinstance(study, Mapping):
        raise err("study", study, "must be a table", "[study]")
    if not isinstance(curricula, Mapping):
        raise err("curricula", curricula, "must be a table", "[curricula.<method>] tables")
    for key in study:
        if key not in _STUDY_KEYS:
            raise err(f"study.{key}", study[key], "unknown key", ", ".join(_STUDY_KEYS))
    every = [*BUILT_IN, *curricula] if gridded else [Method.SCRATCH.value, *curricula]
    listed = study.get("methods", every)
    if not isinstance(listed, list) or not listed or not all(isinstance(m, str) for m in listed):
        raise err(
            "study.methods", listed, "must be a non-empty list of names", _STUDY_KEYS["methods"]
        )
    if len(set(listed)) != len(listed):
        raise err("study.methods", listed, "names repeat", _STUDY_KEYS["methods"])
    for method in curricula:
        if method not in listed:
            raise err(
                f"curricula.{method}", None, "not a method of study.methods", ", ".join(listed)
            )
    made = []
    for method in (m for m in listed if is_curriculum(m)):
        why = check_curriculum_name(method)
        if why is not None:
            raise err("study.methods", method, "not a valid curriculum method name", why)
        made.append(_parse_curriculum(method, curricula.get(method, {}), err))
    try:
        cap = integer(
            "curriculum_budget",
            study.get("curriculum_budget", run["scratch_budget"]),
            low=1,
            high=MAX_INTEGER,
            accepted=_STUDY_KEYS["curriculum_budget"],
        )
    except OptionError as exc:
        raise exc.located(err.path, prefix="study") from None
    return {"methods": tuple(listed), "curricula": tuple(made), "curriculum_budget": cap}


def _parse_curriculum(method: str, table: Any, err: ErrorAt) -> CurriculumConfig:
    key = f"curricula.{method}"
    if not isinstance(table, Mapping):
        raise err(key, table, "must be a table", f'[{key}] with name = "..."')
    name = table.get("name", method)
    if not isinstance(name, str) or not name:
        raise err(f"{key}.name", name, "must name a curriculum plugin", "see `acg plugins list`")
    return CurriculumConfig(method, name, {k: v for k, v in table.items() if k != "name"})


def parse_recorded(stored: Mapping[str, Any], path: str) -> Config:
    """The configuration a run store records (``Config.to_dict()``), validated again as the
    TOML tables :func:`parse_config` reads; ``path`` names the store in errors.

    :raises StoreError: when the record is not a normalised configuration.
    """
    try:
        data = {k: v for k, v in stored.items() if k not in ("run", "space")}
        dims = stored["space"]["dimensions"]
        data["run"] = dict(stored["run"])
        data["space"] = {
            "initial": {d["name"]: d["values"][0] for d in dims},
            "target": {d["name"]: d["values"][-1] for d in dims},
            "values": {d["name"]: list(d["values"]) for d in dims if "n" not in d},
            "distance": stored["space"].get("distance", "euclidean"),
        }
        spaced = {d["name"]: d["n"] for d in dims if "n" in d}  # choices named by n
        if spaced:
            data["space"]["n"] = spaced
        if stored["space"].get("kind") == "box":
            data["space"].update(
                kind="box",
                low={d["name"]: d["low"] for d in dims},
                high={d["name"]: d["high"] for d in dims},
            )
            if not stored["space"].get("grid", True):
                del data["space"]["values"]
        return parse_config(data, path=path)
    except (KeyError, TypeError, IndexError) as exc:
        raise StoreError(f"{path}: its recorded configuration is not readable ({exc})") from None


def _parse_search(search: Any, err: ErrorAt) -> dict[str, Any]:
    """The ``[search]`` table: how the engine spends its timesteps."""
    if not isinstance(search, Mapping):
        raise err("search", search, "must be a table", "[search]")
    for key in search:
        if key not in _SEARCH_KEYS:
            raise err(f"search.{key}", search[key], "unknown key", ", ".join(_SEARCH_KEYS))
    flags = {"exact_skip": True, "screen": False}
    for key, default in flags.items():
        value = search.get(key, default)
        if not isinstance(value, bool):
            raise err(f"search.{key}", value, "must be true or false", _SEARCH_KEYS[key])
        flags[key] = value
    return flags


def _parse_run(run: Any, err: ErrorAt) -> dict[str, Any]:
    """The ``[run]`` table's numbers, defaults filled in, as :class:`Config`'s keywords."""
    if not isinstance(run, Mapping):
        raise err("run", run, "must be a table", "[run]")
    for key in run:
        if key not in _RUN_KEYS:
            raise err(f"run.{key}", run[key], "unknown key", ", ".join(_RUN_KEYS))

    def given(key: str, default: Any) -> Any:
        value = run.get(key, default)
        if value is None:
            raise err(f"run.{key}", None, "is required", _RUN_KEYS[key])
        return value

    def whole(key: str, default: Any, low: int, high: int = MAX_INTEGER) -> int:
        try:
            return integer(key, given(key, default), low=low, high=high, accepted=_RUN_KEYS[key])
        except OptionError as exc:
            raise exc.located(err.path, prefix="run") from None

    def real(key: str, default: Any, low: float | None = None, high: float | None = None) -> float:
        try:
            return number(key, given(key, default), low=low, high=high, accepted=_RUN_KEYS[key])
        except OptionError as exc:
            raise exc.located(err.path, prefix="run") from None

    seed = whole("seed", 0, 0, MAX_SEED)
    budget = whole("budget", None, 1)
    initial_budget = whole("initial_budget", min(2 * budget, MAX_INTEGER), 1)
    scratch_budget = whole("scratch_budget", initial_budget, 1)
    threshold = real("threshold", None)
    growth = real("budget_growth", 1.0, 1.0, MAX_BUDGET_GROWTH)
    max_budget = whole("max_budget", min(4 * budget, MAX_INTEGER), 1)
    if max_budget < budget:
        raise err(
            "run.max_budget",
            max_budget,
            f"must be >= run.budget ({budget})",
            _RUN_KEYS["max_budget"],
        )
    workers = whole("workers", 1, 1, MAX_WORKERS)
    scratch_tasks = run.get("scratch_tasks", "all")
    if scratch_tasks not in SCRATCH_TASKS:
        raise err("run.scratch_tasks", scratch_tasks, "unknown value", _RUN_KEYS["scratch_tasks"])
    return {
        **_parse_execution(run, err),
        "seed": seed,
        "budget": budget,
        "initial_budget": initial_budget,
        "scratch_budget": scratch_budget,
        "threshold": threshold,
        "budget_growth": growth,
        "max_budget": max_budget,
        "workers": workers,
        "scratch_tasks": scratch_tasks,
    }


def _executor_name(value: Any, key: str, file: str | None = None) -> str:
    if value not in EXECUTORS:
        raise ConfigError(
            "unknown executor", file=file, key=key, value=value, accepted=_RUN_KEYS["executor"]
        )
    return str(value)


def _ray_address(value: Any, key: str, file: str | None = None) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(
            "must be a cluster address",
            file=file,
            key=key,
            value=value,
            accepted=_RUN_KEYS["ray_address"],
        )
    return value.strip()


def _parse_execution(run: Mapping[str, Any], err: ErrorAt) -> dict[str, Any]:
    """``run.executor``, ``run.ray_address``, ``run.cpus_per_attempt``, ``run.attempt_timeout``."""
    out: dict[str, Any] = {
        "executor": _executor_name(run.get("executor", "local"), "run.executor", err.path)
    }
    if "ray_address" in run:
        out["ray_address"] = _ray_address(run["ray_address"], "run.ray_address", err.path)
    for key in ("cpus_per_attempt", "attempt_timeout"):
        if key not in run:
            continue
        value = run[key]
        if not is_finite_number(value) or value <= 0:
            raise err(f"run.{key}", value, "must be a number > 0", _RUN_KEYS[key])
        out[key] = float(value)
    return out


def _parse_component(kind: Kind, table: Any, err: ErrorAt) -> ComponentConfig:
    """The table of one plugin kind; a missing optional table names the kind's default."""
    accepted = f'[{kind.name}] with name = "..."'
    if table is None:
        if kind.default is None:
            raise err(kind.name, None, f"table [{kind.name}] is required", accepted)
        table = {"name": kind.default}
    if not isinstance(table, Mapping):
        raise err(kind.name, table, "must be a table", accepted)
    name = table.get("name")
    if not isinstance(name, str) or not name:
        raise err(f"{kind.name}.name", name, "must name a plugin", "see `acg plugins list`")
    options = {k: v for k, v in table.items() if k != "name"}
    return ComponentConfig(kind.name, name, options)
