"""The ``gymnasium`` parametriser: any registered gymnasium id as a task family, from the
config alone.

::

    [parametriser]
    name = "gymnasium"
    env_id = "Pendulum-v1"            # a shipped family brings its parameters (families.py);
                                      # "module:EnvId" imports module first (gymnasium's form)
    imports = [ ]                     # modules imported before make (they register the env)
    wrappers = [ ]                    # "pkg.mod.Wrapper" or { "pkg.mod.Wrapper" = { k = v } }
    context_in_observation = false    # true: the task's parameters appended to observations
    make_kwargs = { }                 # constant keywords of gymnasium.make
    constants = { }                   # constant parameters (not dimensions), by name

    [parametriser.parameters.damping] # declare (or redeclare) a parameter
    set = "attribute"                 # kwarg | attribute | body_mass (then: body = "pole")
    type = "float"                    # float | int | choice (then: values = [...], no range)
    path = "damping"                  # dotted: "task.damping" (attribute), "config.k" (kwarg)
    default = 1.0
    low = 0.5
    high = 2.0
    unit = "N m s"
    doc = "..."

An ``int`` parameter's env values are Python ints; a ``choice`` parameter's task values are the
indices of its ``values`` and its env values the values themselves
(:class:`~acg_core.interfaces.ParameterSpec`, :mod:`acg_core.config.space_types`).

Every value is checked against its declared range; a module that does not import, an unknown
env id, a keyword ``make`` refuses, an attribute the env does not have or a wrapper that is not
found, is not a ``gymnasium.Wrapper`` or refuses its keywords is an :class:`OptionError` naming
it, found when the parametriser is built (it imports the modules and makes the env once). The
modules and wrappers travel in the physics by name (:mod:`acg_gym.packages`), so every worker
imports and builds them itself.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from acg_core.errors import OptionError, check_options
from acg_core.interfaces import ParameterSpec, Parametriser
from acg_core.task import Task
from acg_core.validate import is_finite_number, is_integer

from .families import FAMILIES, SETTERS, GymParameter, put_path
from .packages import check_imports, parse_wrappers, split_env_id, try_import

__all__ = ["GymParametriser", "declare"]

_DECLARATION = ("set", "type", "default", "low", "high", "values", "path", "unit", "doc", "body")
_OPTIONS = (
    "env_id",
    "parameters",
    "dimensions",
    "context_in_observation",
    "make_kwargs",
    "constants",
    "imports",
    "wrappers",
)


def declare(name: str, table: Any) -> GymParameter:
    """A parameter from its config table (``parameters.NAME``)."""
    key = f"parameters.{name}"
    if not isinstance(table, Mapping):
        raise OptionError(
            "must be a table",
            key=key,
            value=table,
            accepted=f"a table with {', '.join(_DECLARATION)}",
        )
    check_options(dict(table), _DECLARATION, plugin=f"gymnasium {key}")
    setter = table.get("set", "attribute")
    if setter not in SETTERS:
        raise OptionError(
            "unknown way to set a parameter",
            key=f"{key}.set",
            value=setter,
            accepted=", ".join(SETTERS),
        )
    kind = table.get("type", "float")
    if kind not in ParameterSpec.KINDS:
        raise OptionError(
            "unknown parameter type",
            key=f"{key}.type",
            value=kind,
            accepted=", ".join(ParameterSpec.KINDS),
        )
    spec = _choice_spec(name, table) if kind == "choice" else _range_spec(name, table, kind)
    body = table.get("body")
    if setter == "body_mass" and not isinstance(body, str):
        raise OptionError(
            "a body_mass parameter names its MuJoCo body",
            key=f"{key}.body",
            value=body,
            accepted="a body name of the env's model",
        )
    if setter == "body_mass" and kind != "float":
        raise OptionError(
            "a body's mass is a float parameter",
            key=f"{key}.type",
            value=kind,
            accepted='"float" with set = "body_mass"',
        )
    return GymParameter(spec, setter, body, _path(name, table.get("path"), setter))


def _range_spec(name: str, table: Mapping[str, Any], kind: str) -> ParameterSpec:
    """A ``float`` or an ``int`` parameter: ``low``, ``high``, ``default`` (default ``low``)."""
    key = f"parameters.{name}"
    check = is_integer if kind == "int" else is_finite_number
    numbers = {}
    for field in ("low", "high", "default"):
        value = table.get(field, table.get("low") if field == "default" else None)
        if not check(value):
            what, accepted = (
                ("an integer", "an integer")
                if kind == "int"
                else (
                    "a finite number",
                    "a number",
                )
            )
            raise OptionError(
                f"must be {what}", key=f"{key}.{field}", value=value, accepted=accepted
            )
        numbers[field] = float(value)
    if not numbers["low"] < numbers["high"] or not (
        numbers["low"] <= numbers["default"] <= numbers["high"]
    ):
        raise OptionError(
            "needs low < high and low <= default <= high",
            key=key,
            value=numbers,
            accepted="an ordered range",
        )
    return ParameterSpec(
        name,
        numbers["default"],
        numbers["low"],
        numbers["high"],
        str(table.get("unit", "")),
        str(table.get("doc", "")),
        kind,
    )


def _choice_spec(name: str, table: Mapping[str, Any]) -> ParameterSpec:
    """A ``choice`` parameter: ``values`` (strings or numbers), ``default`` one of them
    (default the first); its task values are the indices."""
    key = f"parameters.{name}"
    for field in ("low", "high"):
        if field in table:
            raise OptionError(
                "a choice parameter has values, not a range",
                key=f"{key}.{field}",
                value=table[field],
                accepted=f"values = [...] (and default) for {name}",
            )
    values = table.get("values")
    accepted = 'a list of at least 2 distinct strings or numbers, e.g. ["open", "maze"]'
    if (
        not isinstance(values, list)
        or len(values) < 2
        or not all(isinstance(v, str) or is_finite_number(v) for v in values)
    ):
        raise OptionError(
            "must list the choices", key=f"{key}.values", value=values, accepted=accepted
        )
    if len({(type(v) is str, v) for v in values}) != len(values):
        raise OptionError("choices repeat", key=f"{key}.values", value=values, accepted=accepted)
    default = table.get("default", values[0])
    try:
        return ParameterSpec.choice(
            name, values, default, str(table.get("unit", "")), str(table.get("doc", ""))
        )
    except OptionError as exc:
        raise OptionError(
            exc.detail, key=f"{key}.default", value=default, accepted=exc.accepted
        ) from None


def _path(name: str, path: Any, setter: str) -> str | None:
    """``path``: where the value goes, dotted (``task.distance_threshold``); ``None``: the
    parameter's name."""
    if path is None:
        return None
    key = f"parameters.{name}.path"
    if setter == "body_mass":
        raise OptionError(
            "a body_mass parameter names its body, not a path",
            key=key,
            value=path,
            accepted='body = "..." (path goes with set = "attribute" or "kwarg")',
        )
    if not isinstance(path, str) or not all(p.isidentifier() for p in path.split(".")):
        raise OptionError(
            "must be a dotted path of names",
            key=key,
            value=path,
            accepted='"attr", "attr.attr" or, for a dict keyword, "keyword.key"',
        )
    return path


def _env_id(env_id: Any) -> tuple[str, str | None]:
    """The registered id and, for ``"module:EnvId"``, the module (imported here)."""
    import gymnasium as gym

    accepted = "a registered gymnasium id, e.g. " + ", ".join(FAMILIES)
    if not isinstance(env_id, str) or not env_id:
        raise OptionError("must be a gymnasium id", key="env_id", value=env_id, accepted=accepted)
    module, name = split_env_id(env_id)
    if module is not None:
        try_import(module, "env_id", env_id)
    try:
        gym.spec(name)
    except gym.error.Error:
        if module is None and "/" in name:
            accepted = (
                "a registered gymnasium id; a package's env is registered when its module is "
                f'imported: imports = ["module"] or env_id = "module:{name}"'
            )
        raise OptionError(
            "unknown gymnasium id", key="env_id", value=env_id, accepted=accepted
        ) from None
    return name, module


class GymParametriser(Parametriser):
    """A gymnasium env whose task parameters are make keywords, attributes of the unwrapped
    env, or MuJoCo body masses (:mod:`acg_gym.families`).

    :param env_id: a registered gymnasium id; a shipped family's id brings its parameters;
        ``"module:EnvId"`` imports ``module`` first.
    :param imports: modules imported before the env is made (where it is made: every worker).
    :param wrappers: wrapper classes applied in order around the made env (the first
        innermost), each a dotted class path or a one-key table of its keywords.
    :param parameters: declarations by name (``set``, ``type``, ``default``, ``low``, ``high``,
        ``values``, ``path``, ``unit``, ``doc``, ``body``), added to (or replacing) the
        family's.
    :param dimensions: the usual dimensions (default: the family's, else every parameter).
    :param context_in_observation: append the task's parameters to every observation.
    :param make_kwargs: constant keywords of ``gymnasium.make``.
    :param constants: parameters held at a value on every task, by name (checked like a task).
    """

    def __init__(self, **options: Any) -> None:
        check_options(options, _OPTIONS, plugin="gymnasium")
        imports = check_imports(options.get("imports", []))
        self.env_id, module = _env_id(options.get("env_id"))
        self.imports = (*imports, module) if module and module not in imports else imports
        self.wrappers = parse_wrappers(options.get("wrappers", []))
        family = FAMILIES.get(self.env_id)
        declared = dict(family.parameters) if family else {}
        tables = options.get("parameters", {})
        if not isinstance(tables, Mapping):
            raise OptionError(
                "must be a table",
                key="parameters",
                value=tables,
                accepted="a table of parameter declarations",
            )
        declared.update({name: declare(name, t) for name, t in tables.items()})
        if not declared:
            raise OptionError(
                "no parameters: the env is not a shipped family",
                key="parameters",
                value=None,
                accepted="declarations [parametriser.parameters.NAME]",
            )
        self.declared = declared
        self.context = _flag(options.get("context_in_observation", False))
        self.make_kwargs = _table(options.get("make_kwargs", {}), "make_kwargs")
        self.constants = {
            str(k): self._constant(str(k), v)
            for k, v in _table(options.get("constants", {}), "constants").items()
        }
        if self.constants:
            self.validate(Task.of(self.constants))
        self.dims = self._dimensions(options.get("dimensions"), family)
        from .checks import check_parameters

        check_parameters(self.env_id, self.declared, self.make_kwargs, self.wrappers)

    def _constant(self, name: str, value: Any) -> Any:
        """A constant as a task holds it: a choice's index (named by its value), else the
        number (checked with the task by :meth:`validate`)."""
        p = self.declared.get(name)
        if p is not None and p.spec.kind == "choice":
            try:
                return p.spec.index_of(value)
            except OptionError as exc:
                raise OptionError(
                    exc.detail, key=f"constants.{name}", value=value, accepted=exc.accepted
                ) from None
        if not is_finite_number(value):
            raise OptionError(
                "must be a finite number", key=f"constants.{name}", value=value, accepted="a number"
            )
        return value

    def _dimensions(self, given: Any, family: Any) -> tuple[str, ...]:
        if given is None:
            dims = family.dimensions if family else tuple(self.declared)
            return tuple(d for d in dims if d in self.declared) or tuple(self.declared)
        if not isinstance(given, list) or any(d not in self.declared for d in given) or not given:
            raise OptionError(
                "must list declared parameters",
                key="dimensions",
                value=given,
                accepted=", ".join(self.declared),
            )
        return tuple(given)

    def parameters(self) -> Mapping[str, ParameterSpec]:
        return {name: p.spec for name, p in self.declared.items()}

    def default_dimensions(self) -> tuple[str, ...]:
        return self.dims

    def physics(self, task: Task) -> dict[str, Any]:
        """The env id, the make keywords, the attributes and model masses to set, the modules to
        import and the wrappers to apply (only where given), and (with
        ``context_in_observation``) the context appended to observations."""
        self.validate(task)
        values = {**self.constants, **task.params}
        out: dict[str, Any] = {
            "env_id": self.env_id,
            "kwargs": copy.deepcopy(self.make_kwargs),
            "attributes": {},
            "body_mass": {},
        }
        if self.imports:
            out["imports"] = list(self.imports)
        if self.wrappers:
            out["wrappers"] = [w.to_json() for w in self.wrappers]
        for name, value in values.items():
            p = self.declared[name]
            native = p.spec.native(value)
            if p.set == "kwarg":
                put_path(out["kwargs"], p.where, native)
            elif p.set == "attribute":
                out["attributes"][p.where] = native
            else:
                out["body_mass"][str(p.body)] = float(value)
        if self.context:
            names = list(task.names)
            out["context"] = {
                "names": names,
                "values": [float(task[n]) for n in names],
                "low": [self.declared[n].spec.low for n in names],
                "high": [self.declared[n].spec.high for n in names],
            }
        return out

    def __repr__(self) -> str:
        return f"GymParametriser(env_id={self.env_id!r}, parameters={list(self.declared)})"


def _flag(value: Any) -> bool:
    if not isinstance(value, bool):
        raise OptionError(
            "must be true or false",
            key="context_in_observation",
            value=value,
            accepted="true, false",
        )
    return value


def _table(value: Any, key: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise OptionError("must be a table", key=key, value=value, accepted="a table")
    return dict(value)
