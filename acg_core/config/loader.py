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

The plugin tables, and which of them may be left out, are the records of
:data:`acg_core.plugin.kinds.KINDS`. ``[study]`` and ``[curricula]`` add methods beside the
three and change none of their results, so they are not part of the fingerprint: a study made
without them is resumed with them (``docs/curricula.md``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from acg_core.errors import ConfigError, OptionError, StoreError
from acg_core.methods import BUILT_IN, Method, check_curriculum_name, is_curriculum
from acg_core.plugin.kinds import KINDS as _KINDS
from acg_core.plugin.kinds import NAMES, Kind
from acg_core.seeding import MAX_SEED
from acg_core.task import Dimension, TaskSpace, format_value
from acg_core.validate import integer, is_finite_number, is_integer, number

__all__ = [
    "ComponentConfig",
    "Config",
    "CurriculumConfig",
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
_SPACE_KEYS = {
    "initial": "a table of parameter = number",
    "target": "a table of parameter = number",
    "n": "an integer >= 2, or a table of parameter = integer >= 2",
    "values": "a table of parameter = list of >= 2 distinct numbers",
    "distance": "'euclidean' or 'normalised'",
    "kind": "'grid' (default) or 'box' (any point from low to high is a task)",
    "low": "a table of parameter = number <= its initial and target value (kind = 'box')",
    "high": "a table of parameter = number >= its initial and target value (kind = 'box')",
}
SPACE_KINDS = ("grid", "box")
_SEARCH_KEYS = {
    "exact_skip": "true or false (default true: skip candidates that cannot be chosen)",
    "screen": "true or false (default false: evaluate the prior on every candidate first)",
}
_STUDY_KEYS = {
    "methods": "a list of method names: plan, direct, scratch and curriculum methods",
    "curriculum_budget": "an integer > 0 (training timesteps of each curriculum method)",
}
_TOP_KEYS = ("run", "space", "search", "study", "curricula", *PER_RUN)
#: The largest task space accepted: Algorithm 1 attempts every candidate, so a space far larger
#: than this is a mistake (a typo in ``n``), not an experiment.
MAX_TASKS = 10_000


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


#: ``space.initial`` or ``space.target``: a number, or a string naming a choice
_Point = dict[str, float | str]


@dataclass(frozen=True)
class GivenDimension:
    """One dimension as ``[space]`` wrote it, kept so that a parameter's kind (``int``,
    ``choice``: :class:`~acg_core.interfaces.ParameterSpec`) can be applied once the
    parametriser's parameters are known (:func:`acg_core.config.space_types.typed_space`).

    A string names a choice of a ``choice`` parameter; its :class:`SpaceConfig` dimension is a
    placeholder (the positions ``0, 1, ...``) until then.
    """

    name: str
    #: ``space.initial.<name>`` and ``space.target.<name>`` (``None``: not given)
    initial: float | str | None
    target: float | str | None
    #: the key that gave the values: ``space.values.<name>``, ``space.n`` or ``space.n.<name>``
    key: str
    #: ``space.values.<name>`` as written; empty when the values are spaced by ``n``
    values: tuple[float | str, ...] = ()
    #: the number of values (``len(values)`` when listed)
    n: int = 0

    @property
    def listed(self) -> bool:
        return bool(self.values)

    @property
    def named(self) -> bool:
        """Whether a string names one of its values (only a choice parameter's can)."""
        return any(isinstance(v, str) for v in (self.initial, self.target, *self.values))

    def to_dict(self, dimension: Dimension) -> dict[str, Any]:
        """The recorded form (:meth:`Config.to_dict`): the values, or, for a dimension that
        names choices by ``n``, its ends and ``n``."""
        if not self.named:
            return {"name": self.name, "values": list(dimension.values)}
        if self.listed:
            return {"name": self.name, "values": list(self.values)}
        return {"name": self.name, "values": [self.initial, self.target], "n": self.n}


@dataclass(frozen=True)
class SpaceConfig:
    """The ``[space]`` table: the task space's dimensions and its distance.

    ``given`` (one per dimension, in order) is the table as written: a parameter's kind is
    applied to it where the parameters are known (:mod:`acg_core.config.space_types`).
    """

    dimensions: tuple[Dimension, ...]
    distance: str = "euclidean"
    given: tuple[GivenDimension, ...] = ()
    #: ``space.kind``: ``"grid"``, or ``"box"`` (the dimensions have ``low`` and ``high``)
    kind: str = "grid"
    #: whether the dimensions' values form a grid (a box without ``n`` or ``values`` has none)
    gridded: bool = True

    @property
    def size(self) -> int:
        """How many tasks the grid holds (known before the parameters' kinds are applied; 0 for
        a box without a grid)."""
        if not self.gridded:
            return 0
        return math.prod(len(d.values) for d in self.dimensions)

    def build(self) -> TaskSpace:
        """The :class:`~acg_core.task.TaskSpace` these dimensions span, when no string names a
        choice (:func:`acg_core.config.space_types.typed_space` applies the parameters' kinds:
        ``int``, ``choice``)."""
        for g in self.given:
            if g.named:
                where = [
                    (f"space.{e}.{g.name}", v)
                    for e, v in (("initial", g.initial), ("target", g.target))
                    if isinstance(v, str)
                ]
                key, value = where[0] if where else (g.key, list(g.values))
                raise ConfigError(
                    "names a choice, but the space was built without its parameters",
                    key=key,
                    value=value,
                    accepted="a number, or a choice parameter's value",
                )
        return TaskSpace(self.dimensions, distance=self.distance, grid=self.gridded)

    def to_dict(self) -> dict[str, Any]:
        """The recorded form: every dimension's values (see :meth:`GivenDimension.to_dict`); a
        box adds ``kind``, ``grid`` and each dimension's ``low`` and ``high``
        (:meth:`~acg_core.task.TaskSpace.to_dict`'s form)."""
        given = self.given or tuple(GivenDimension(d.name, None, None, "") for d in self.dimensions)
        dims = [g.to_dict(d) for g, d in zip(given, self.dimensions, strict=True)]
        if self.kind != "box":
            return {"dimensions": dims, "distance": self.distance}
        for row, d in zip(dims, self.dimensions, strict=True):
            row.update(low=d.low, high=d.high)
        return {
            "dimensions": dims,
            "distance": self.distance,
            "kind": "box",
            "grid": self.gridded,
        }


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
    err = _ErrorAt(path)
    for key in data:
        if key not in _TOP_KEYS:
            raise err(key, None, "unknown table", ", ".join(_TOP_KEYS))
    run = _parse_run(data.get("run", {}), err)
    space = _parse_space(data.get("space"), err)
    components = {
        kind.name: _parse_component(kind, data.get(kind.name), err)
        for kind in _KINDS
        if kind.per_run
    }
    search = _parse_search(data.get("search", {}), err)
    study = _parse_study(
        data.get("study", {}), data.get("curricula", {}), run, err, gridded=space.gridded
    )
    return Config(path=path, **run, space=space, components=components, **search, **study)


def _parse_study(
    study: Any, curricula: Any, run: Mapping[str, Any], err: _ErrorAt, *, gridded: bool = True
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


def _parse_curriculum(method: str, table: Any, err: _ErrorAt) -> CurriculumConfig:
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


def _parse_search(search: Any, err: _ErrorAt) -> dict[str, Any]:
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


@dataclass(frozen=True)
class _ErrorAt:
    """Makes the :class:`ConfigError` of one key of the file at ``path``."""

    path: str

    def __call__(
        self, key: str, value: Any, message: str, accepted: str | None = None
    ) -> ConfigError:
        return ConfigError(message, file=self.path, key=key, value=value, accepted=accepted)


def _parse_run(run: Any, err: _ErrorAt) -> dict[str, Any]:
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


def _parse_execution(run: Mapping[str, Any], err: _ErrorAt) -> dict[str, Any]:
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


def _parse_component(kind: Kind, table: Any, err: _ErrorAt) -> ComponentConfig:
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


def _parse_space(space: Any, err: _ErrorAt) -> SpaceConfig:
    if space is None:
        raise err("space", None, "table [space] is required", "[space] with initial and target")
    if not isinstance(space, Mapping):
        raise err("space", space, "must be a table", "[space]")
    for key in space:
        if key not in _SPACE_KEYS:
            raise err(f"space.{key}", space[key], "unknown key", ", ".join(_SPACE_KEYS))
    values = space.get("values", {})
    if not isinstance(values, Mapping):
        raise err("space.values", values, "must be a table", _SPACE_KEYS["values"])
    initial = _point(space.get("initial", {}), "space.initial", err)
    target = _point(space.get("target", {}), "space.target", err)
    names = list(dict.fromkeys([*initial, *target, *values]))
    if not names:
        raise err("space.initial", None, "is required", _SPACE_KEYS["initial"])
    kind = _space_kind(space, err)
    gridded = kind == "grid" or "n" in space or bool(values)
    n_raw = space.get("n", 5) if gridded else 2
    ends = (initial, target)
    given = [
        _listed_dimension(name, values[name], n_raw, ends, err)
        if name in values
        else _spaced_dimension(name, n_raw, ends, err)
        for name in names
    ]
    dims = [d for d, _ in given]
    if isinstance(n_raw, Mapping):
        for name in n_raw:
            if name not in names:
                raise err(
                    f"space.n.{name}", n_raw[name], "not a dimension of the space", ", ".join(names)
                )
    size = math.prod(len(d.values) for d in dims)
    if gridded and size > MAX_TASKS:
        raise err(
            "space.n",
            n_raw,
            f"the space would hold {size} tasks",
            f"at most {MAX_TASKS} tasks (the product of the values per dimension)",
        )
    distance = space.get("distance", "euclidean")
    if distance not in TaskSpace.DISTANCES:
        raise err("space.distance", distance, "unknown distance", _SPACE_KEYS["distance"])
    if kind == "box":
        dims = _boxed(space, names, dims, given, err)
    return SpaceConfig(tuple(dims), distance, tuple(g for _, g in given), kind, gridded)


def _space_kind(space: Mapping[str, Any], err: _ErrorAt) -> str:
    """``space.kind``; ``space.low`` and ``space.high`` are refused on a grid."""
    kind = space.get("kind", "grid")
    if kind not in SPACE_KINDS:
        raise err("space.kind", kind, "unknown kind of space", _SPACE_KEYS["kind"])
    if kind != "box":
        for key in ("low", "high"):
            if key in space:
                raise err(
                    f"space.{key}",
                    space[key],
                    "bounds a box, but the space is a grid",
                    'kind = "box" beside it, or no space.low and space.high',
                )
    return kind


def _boxed(
    space: Mapping[str, Any],
    names: list[str],
    dims: list[Dimension],
    given: list[tuple[Dimension, GivenDimension]],
    err: _ErrorAt,
) -> list[Dimension]:
    """A box's dimensions: each with ``low`` and ``high`` (default: the smallest and the
    largest of its values), numbers only, every value inside."""
    for _, g in given:
        if g.named:
            key, value = next(
                (
                    (f"space.{e}.{g.name}", v)
                    for e, v in (("initial", g.initial), ("target", g.target))
                    if isinstance(v, str)
                ),
                (g.key, list(g.values)),
            )
            raise err(
                key,
                value,
                "names a choice, but a box's dimensions take numbers",
                'numbers, or kind = "grid" for a choice parameter',
            )
    bounds = {}
    for end in ("low", "high"):
        table = _point(space.get(end, {}), f"space.{end}", err)
        for name, v in table.items():
            if name not in names:
                raise err(
                    f"space.{end}.{name}", v, "not a dimension of the space", ", ".join(names)
                )
            if isinstance(v, str):
                raise err(f"space.{end}.{name}", v, "must be a finite number", "a number")
        bounds[end] = table
    out = []
    for dim in dims:
        low = float(bounds["low"].get(dim.name, min(dim.values)))
        high = float(bounds["high"].get(dim.name, max(dim.values)))
        if low > min(dim.values):
            raise err(
                f"space.low.{dim.name}",
                low,
                f"above {format_value(min(dim.values))}, a value of the space",
                f"a number <= {format_value(min(dim.values))} (its initial, target and values)",
            )
        if high < max(dim.values):
            raise err(
                f"space.high.{dim.name}",
                high,
                f"below {format_value(max(dim.values))}, a value of the space",
                f"a number >= {format_value(max(dim.values))} (its initial, target and values)",
            )
        out.append(Dimension(dim.name, dim.values, round(low, 10), round(high, 10)))
    return out


def _listed_dimension(
    name: str, vals: Any, n_raw: Any, ends: tuple[_Point, _Point], err: _ErrorAt
) -> tuple[Dimension, GivenDimension]:
    """A dimension given by ``space.values.<name>`` (strings: a choice parameter's values,
    kept for :mod:`acg_core.config.space_types`; their dimension holds their positions)."""
    key = f"space.values.{name}"
    if not isinstance(vals, list) or len(vals) < 2:
        raise err(key, vals, "needs at least 2 values", _SPACE_KEYS["values"])
    if not all(is_finite_number(v) or isinstance(v, str) for v in vals):
        raise err(key, vals, "values must be finite numbers", _SPACE_KEYS["values"])
    if len(set(vals)) != len(vals):
        raise err(key, vals, "values repeat", _SPACE_KEYS["values"])
    named = any(isinstance(v, str) for v in vals)
    steps = [] if named else [b - a for a, b in itertools.pairwise(vals)]
    if not (all(d > 0 for d in steps) or all(d < 0 for d in steps)):
        raise err(
            key,
            vals,
            "values must go monotonically from the initial to the target value",
            "an increasing or a decreasing list",
        )
    if isinstance(n_raw, Mapping) and name in n_raw:
        raise err(
            f"space.n.{name}",
            n_raw[name],
            f"dimension '{name}' is given by space.values",
            "either space.n or space.values for a dimension, not both",
        )
    for end, point, idx in (("initial", ends[0], 0), ("target", ends[1], -1)):
        if name in point and not _same(point[name], vals[idx]):
            verb = "start" if idx == 0 else "end"
            raise err(key, vals, f"must {verb} with space.{end}.{name} = {point[name]!r}")
    given = GivenDimension(name, ends[0].get(name), ends[1].get(name), key, tuple(vals), len(vals))
    if named:
        return Dimension(name, tuple(float(i) for i in range(len(vals)))), given
    dim = Dimension(name, tuple(round(float(v), 10) for v in vals))
    return _distinct(key, dim, err, vals), given


def _same(a: float | str, b: float | str) -> bool:
    """One value written twice: equal strings, or equal numbers."""
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return float(a) == float(b)


def _spaced_dimension(
    name: str, n_raw: Any, ends: tuple[_Point, _Point], err: _ErrorAt
) -> tuple[Dimension, GivenDimension]:
    """A dimension of ``space.n`` equally spaced values from its initial to its target value
    (an end that is a string names a choice: the dimension holds the positions ``0..n-1``
    until :mod:`acg_core.config.space_types` spaces the choices' indices)."""
    initial, target = ends
    for end, point in (("initial", initial), ("target", target)):
        if name not in point:
            raise err(
                f"space.{end}.{name}",
                None,
                f"missing: dimension '{name}' needs both ends",
                "a number, or an explicit space.values list",
            )
    n = n_raw.get(name, 5) if isinstance(n_raw, Mapping) else n_raw
    nkey = f"space.n.{name}" if isinstance(n_raw, Mapping) else "space.n"
    if not is_integer(n):
        raise err(nkey, n, "must be an integer", _SPACE_KEYS["n"])
    if n < 2:
        raise err(nkey, n, "must be >= 2 (the initial and the target value)", _SPACE_KEYS["n"])
    if n > MAX_TASKS:
        raise err(nkey, n, "too many values", f"at most {MAX_TASKS} tasks in the whole space")
    if _same(initial[name], target[name]):
        raise err(
            f"space.target.{name}",
            target[name],
            f"equals space.initial.{name}; a constant belongs in the parametriser's options",
            "a value different from the initial one",
        )
    given = GivenDimension(name, initial[name], target[name], nkey, (), n)
    a, b = initial[name], target[name]
    if isinstance(a, str) or isinstance(b, str):
        return Dimension.linspace(name, 0.0, float(n - 1), n), given
    return _distinct(nkey, Dimension.linspace(name, float(a), float(b), n), err, n), given


def _distinct(key: str, dim: Dimension, err: _ErrorAt, given: Any) -> Dimension:
    """Refuse values that become one task: equal once rounded to the 10 decimals tasks keep, or
    with the same label (``format_value``: 6 significant digits)."""
    for a, b in itertools.pairwise(dim.values):
        if a == b or format_value(a) == format_value(b):
            raise err(
                key,
                given,
                f"values {a!r} and {b!r} of {dim.name} are one task (label {format_value(a)})",
                "values whose labels differ (6 significant digits)",
            )
    return dim


def _point(value: Any, key: str, err: _ErrorAt) -> _Point:
    """``space.initial`` or ``space.target``: numbers, or strings naming a choice parameter's
    values (resolved by :mod:`acg_core.config.space_types`)."""
    if not isinstance(value, Mapping):
        raise err(key, value, "must be a table", "a table of parameter = number")
    out: _Point = {}
    for name, v in value.items():
        if isinstance(v, str):
            out[name] = v
            continue
        if not is_finite_number(v):
            raise err(f"{key}.{name}", v, "must be a finite number", "a number")
        out[name] = float(v)
    return out
