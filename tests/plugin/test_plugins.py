"""The plugin manager: entry points, blocking, failures, duplicates, misspelt hooks; the
registry, the kinds table and the hook specifications kept in step; option checking."""

from __future__ import annotations

import ast
import importlib.metadata as md
import inspect
import math
import pathlib
import subprocess
import sys
import textwrap
import types
import typing
from typing import Any

import pluggy
import pytest

from acg_core import validate
from acg_core.errors import ConfigError, OptionError, PluginError
from acg_core.plugin import Registry, impl, spec
from acg_core.plugin.kinds import KINDS, NAMES, get_kind
from acg_core.plugin.manager import PluginManager
from acg_core.testing.kit import environment

ROOT = pathlib.Path(__file__).parents[2]


def _python(code: str) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter that imports this checkout's acg_core and plugins."""
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=environment()
    )


def _plugin(**hooks) -> types.SimpleNamespace:
    return types.SimpleNamespace(**{name: impl(fn) for name, fn in hooks.items()})


def test_default_plugins_load_through_entry_points():
    pm = PluginManager(autoload=True, block=())
    found = {(c.kind, c.name): c for c in pm.components()}
    for key in [
        ("parametriser", "toy"),
        ("simulator", "toy"),
        ("learner", "toy"),
        ("cost", "linear"),
    ]:
        assert key in found, key
        assert found[key].distribution == "acg" and found[key].version
    assert found[("learner", "toy")].plugin == "toy"


def test_environment_blocks_named_plugins_and_all_autoloading(monkeypatch):
    monkeypatch.setenv("ACG_BLOCK_PLUGINS", "toy, other")
    pm = PluginManager()
    assert "toy" not in pm.names("learner") and "linear" in pm.names("cost")
    monkeypatch.delenv("ACG_BLOCK_PLUGINS")
    monkeypatch.setenv("ACG_DISABLE_PLUGIN_AUTOLOAD", "1")
    assert PluginManager().components() == []


def test_unknown_name_lists_the_available_ones(toy_manager):
    with pytest.raises(PluginError, match=r"unknown learner 'ddgp' \(available: toy\)"):
        toy_manager.get("learner", "ddgp")


def test_two_plugins_registering_one_name_is_reported(toy_manager):
    from acg_toy import ToyLearner

    toy_manager.register(
        _plugin(acg_register_learners=lambda register: register.add("toy", ToyLearner)), "impostor"
    )
    with pytest.raises(PluginError, match=r"registered by more than one plugin: 'toy'.*'impostor'"):
        toy_manager.get("learner", "toy")
    assert toy_manager.get("cost", "linear").name == "linear"  # the others still work


def test_misspelt_hook_fails_loudly():
    pm = PluginManager(autoload=False)
    with pytest.raises(PluginError, match="acg_register_lerners"):
        pm.register(_plugin(acg_register_lerners=lambda register: None), "typo")


def test_failing_import_is_named_and_does_not_break_the_others(monkeypatch):
    real = md.entry_points

    def fake(**kw):
        eps: list[Any] = list(real(**kw))
        if kw.get("group") == "acg":
            eps.append(md.EntryPoint("broken", "acg_no_such_module_xyz", "acg"))
        return eps

    monkeypatch.setattr(md, "entry_points", fake)
    pm = PluginManager(autoload=True, block=())
    assert [f.plugin for f in pm.failures] == ["broken"]
    assert "ModuleNotFoundError" in pm.failures[0].error
    assert "toy" in pm.names("learner")
    with pytest.raises(PluginError, match="failed to load: broken"):
        pm.get("learner", "nope")


def test_registration_hook_that_raises_is_recorded(toy_manager):
    def bad(register):
        raise RuntimeError("boom")

    toy_manager.register(_plugin(acg_register_costs=bad), "bad")
    assert "linear" in toy_manager.names("cost")
    assert any(f.plugin == "bad" and "boom" in f.error for f in toy_manager.failures)


def test_invalid_component_name_is_rejected(toy_manager):
    toy_manager.register(
        _plugin(acg_register_costs=lambda register: register.add("Bad Name", object)), "x"
    )
    toy_manager.components()
    assert any("invalid name" in f.error for f in toy_manager.failures)


def test_create_turns_unknown_keyword_into_option_error(toy_manager):
    with pytest.raises(OptionError) as info:
        toy_manager.create("cost", "linear", {"gamma": 1})
    assert info.value.key == "gamma"
    with pytest.raises(OptionError, match="scratch_bse"):
        toy_manager.create("learner", "toy", {"scratch_bse": 1})


def test_each_registration_hook_registers_its_kind():
    from acg_costs import LinearCost
    from acg_toy import ToyLearner, ToyParametriser, ToySimulator

    pm = PluginManager(autoload=False)
    pm.register(
        _plugin(
            acg_register_parametrisers=lambda register: register.add("p1", ToyParametriser),
            acg_register_simulators=lambda register: register.add("s1", ToySimulator),
            acg_register_learners=lambda register: register.add(
                "l1", ToyLearner, description="mine"
            ),
            acg_register_costs=lambda register: register.add("c1", LinearCost),
        ),
        "mine",
    )
    assert [(c.kind, c.name) for c in pm.components()] == [
        ("parametriser", "p1"),
        ("simulator", "s1"),
        ("learner", "l1"),
        ("cost", "c1"),
    ]
    assert pm.get("learner", "l1").description == "mine"
    assert pm.get("cost", "c1").description.startswith("``cost = alpha")  # first docstring line
    assert isinstance(pm.create("simulator", "s1", {"max_steps": 5}), ToySimulator)


# -- the hook specifications, the kinds table and the docs agree (datasette's meta tests) --------
def _live_hooks() -> dict[str, Any]:
    """The hook specifications pluggy sees in :mod:`acg_core.plugin.spec` (not a kept list)."""
    pm = pluggy.PluginManager("acg")
    pm.add_hookspecs(spec)
    return {name: getattr(spec, name) for name in vars(pm.hook) if not name.startswith("_")}


def test_every_hook_is_a_kind_and_every_kind_has_a_hook():
    live = _live_hooks()
    assert live, "no hook specifications found"
    table = {k.hook: k.name for k in KINDS}
    for name in live:
        assert name.startswith("acg_"), f"hook {name} does not start with acg_"
        assert name in table, f"hook {name} has no record in acg_core.plugin.kinds.KINDS"
    for hook, kind in table.items():
        assert hook in live, f"kind {kind!r}: no hook specification {hook} in acg_core.plugin.spec"
    assert {k.name: k.hook for k in KINDS} == spec.HOOKS
    assert len(set(NAMES)) == len(NAMES) == len(KINDS)


def test_every_hook_has_a_docstring_documentation_and_a_test():
    # the hooks' tests live beside what they test (tests/strategies, tests/session, ...)
    tests = "".join(p.read_text() for p in (ROOT / "tests").rglob("*.py"))
    docs = (ROOT / "docs" / "plugins.md").read_text()
    for name, fn in _live_hooks().items():
        assert (fn.__doc__ or "").strip(), f"{name} has no docstring"
        assert f"`{name}(register)`" in docs, f"{name} is not documented in docs/plugins.md"
        assert f"{name}=" in tests, f"{name} has no test"


def test_every_kind_is_documented_with_its_interface_and_hook():
    from acg_core import interfaces

    docs = (ROOT / "docs" / "plugins.md").read_text()
    for k in KINDS:
        assert getattr(interfaces, k.interface.__name__) is k.interface, k.name
        assert k.description and "\n" not in k.description, k.name
        assert k.optional == (k.default is not None or not k.per_run)
        row = f"| {k.name} | `{k.interface.__name__}` | `{k.hook}` |"
        assert row in docs, f"docs/plugins.md has no row {row!r}"
    assert [k.name for k in KINDS if k.optional] == ["cost", "strategy", "curriculum"]
    assert [k.name for k in KINDS if not k.per_run] == ["curriculum"]
    assert get_kind("cost").default == "linear"
    assert get_kind("strategy").default == "algorithm1"
    with pytest.raises(
        PluginError,
        match=r"unknown plugin kind 'sampler' \(accepted: "
        r"parametriser, simulator, learner, cost, strategy, curriculum\)",
    ):
        get_kind("sampler")


def test_the_config_manager_and_cli_read_the_kinds_table():
    from acg_core.cli import plugins_cmd
    from acg_core.config import loader as config
    from acg_core.plugin import manager

    assert config.KINDS == manager.KINDS == NAMES
    assert set(plugins_cmd._CHECKS) == set(NAMES), "a kind without contract checks in the CLI"


# -- Registry ---------------------------------------------------------------------------------
def test_registry_is_the_annotation_of_every_hooks_register_parameter():
    for name, fn in _live_hooks().items():
        assert list(inspect.signature(fn).parameters) == ["register"], name
        assert typing.get_type_hints(fn)["register"] is Registry, name


def test_shipped_plugins_type_their_hook_argument_as_registry(monkeypatch):
    import acg_costs
    import acg_pendulum
    import acg_sb3
    import acg_toy

    monkeypatch.syspath_prepend(str(ROOT / "examples" / "third_party_plugin"))
    import acg_nearest

    try:
        for module in (acg_toy, acg_costs, acg_pendulum, acg_sb3, acg_nearest):
            hooks = [v for n, v in vars(module).items() if n in _live_hooks()]
            assert hooks, module.__name__
            for fn in hooks:
                hint = typing.get_type_hints(fn).get("register")
                assert hint is Registry, f"{module.__name__}.{fn.__name__}(register: {hint})"
    finally:
        sys.modules.pop("acg_nearest", None)


def test_registry_is_exported_and_still_importable_from_the_manager():
    from acg_core.plugin import manager, registry

    assert Registry is registry.Registry is manager.Registry
    assert manager.Component is registry.Component


def test_registry_records_who_registered_each_component():
    from acg_costs import LinearCost

    register = Registry("cost", "mine", "my-dist", "1.2")
    register.add("c1", LinearCost)
    register.add("c2", LinearCost, description="second")
    assert [c.to_dict() for c in register.entries] == [
        {
            "kind": "cost",
            "name": "c1",
            "description": LinearCost.__doc__.strip().splitlines()[0],
            "plugin": "mine",
            "distribution": "my-dist",
            "version": "1.2",
        },
        {
            "kind": "cost",
            "name": "c2",
            "description": "second",
            "plugin": "mine",
            "distribution": "my-dist",
            "version": "1.2",
        },
    ]
    with pytest.raises(PluginError, match="plugin 'mine' registers a cost with an invalid name"):
        register.add("C 3", LinearCost)
    with pytest.raises(PluginError, match="plugin 'mine': cost 'c4' factory is not callable"):
        register.add("c4", 42)  # type: ignore[arg-type]


def test_the_manager_gives_each_hook_a_registry_naming_its_plugin(toy_manager):
    toy = toy_manager.get("learner", "toy")
    assert (toy.plugin, toy.distribution) == ("toy", "acg") and toy.version not in ("", "?")


def _imports(path: pathlib.Path) -> set[str]:
    """The modules of ``acg_core.plugin`` that ``path`` imports, anywhere in the file
    (``TYPE_CHECKING`` blocks and function bodies included)."""
    here = {p.stem for p in path.parent.glob("*.py")}
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:  # from . import x: a submodule, or a name of the package's __init__
                found.update(a.name if a.name in here else "__init__" for a in node.names)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = (
                [node.module] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
            )
            found.update(
                n.split(".")[2] if n.count(".") >= 2 else "__init__"
                for n in names
                if n and n.startswith("acg_core.plugin")
            )
    return found - {path.stem}


def test_no_import_cycle_in_the_plugin_package():
    package = ROOT / "acg_core" / "plugin"
    graph = {p.stem: _imports(p) for p in package.glob("*.py")}
    assert graph["spec"] >= {"registry", "kinds"}  # the test sees the imports it must see

    def visit(module: str, path: tuple[str, ...]) -> None:
        assert module not in path, f"import cycle: {' -> '.join((*path, module))}"
        for nxt in sorted(graph.get(module, ())):
            visit(nxt, (*path, module))

    for module in graph:
        visit(module, ())
    interfaces = (ROOT / "acg_core" / "interfaces.py").read_text()
    assert "plugin" not in {
        n
        for node in ast.walk(ast.parse(interfaces))
        if isinstance(node, ast.ImportFrom)
        for n in (node.module or "").split(".")
    }


def test_reading_a_config_imports_no_heavy_library():
    code = (
        "import sys, acg_core.config.loader, acg_core.plugin.kinds; "
        "print(sorted(m for m in ('numpy', 'gymnasium', 'torch', 'mujoco', 'pybullet', "
        "'stable_baselines3', 'matplotlib', 'rich', 'typer') if m in sys.modules))"
    )
    out = _python(code)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stdout + out.stderr


# -- options are checked against the factory's signature ------------------------------------
def _with_cost(factory: Any) -> PluginManager:
    pm = PluginManager(autoload=False)
    pm.register(_plugin(acg_register_costs=lambda register: register.add("c", factory)), "p")
    return pm


def test_an_option_the_signature_does_not_take_is_an_option_error_before_the_call():
    from acg_costs import LinearCost

    from acg_core.config.components import create_component

    calls = []

    def make(alpha: float = -1.0, *, beta: float = 1.0) -> LinearCost:
        calls.append((alpha, beta))
        return LinearCost(alpha, beta)

    pm = _with_cost(make)
    with pytest.raises(OptionError) as info:
        pm.create("cost", "c", {"alpha": "not even checked", "gamma": 3})
    assert (info.value.key, info.value.value, info.value.accepted) == ("gamma", 3, "alpha, beta")
    assert info.value.detail == "unknown option of cost 'c'"
    assert calls == [], "the factory was called with an option it does not take"
    with pytest.raises(ConfigError) as located:  # what the CLI prints, exiting with 2
        create_component(pm, "cost", "c", {"gamma": 3}, "run.toml")
    assert str(located.value) == (
        "run.toml: cost.gamma = 3: unknown option of cost 'c' (accepted: alpha, beta)"
    )
    assert located.value.exit_code == 2
    assert isinstance(pm.create("cost", "c", {"beta": 2.0}), LinearCost)
    assert calls == [(-1.0, 2.0)]


def test_a_factory_with_kwargs_gets_every_option_and_checks_them_itself():
    from acg_costs import LinearCost

    from acg_core.errors import check_options

    got = []

    def loose(**options: Any) -> LinearCost:
        got.append(options)
        check_options(options, ["gamma", "delta"], plugin="loose")
        return LinearCost()

    pm = _with_cost(loose)
    pm.create("cost", "c", {"gamma": 3, "delta": [1]})
    assert got == [{"gamma": 3, "delta": [1]}]
    with pytest.raises(
        OptionError,
        match=r"unknown option of plugin 'loose' \(accepted: "
        r"delta, gamma\)",
    ):
        pm.create("cost", "c", {"epsilon": 1})


def test_a_type_error_inside_the_factory_is_not_mistaken_for_an_unknown_option():
    def forwards(**options: Any) -> None:
        dict.fromkeys([], **options)  # TypeError: ... got an unexpected keyword argument

    pm = _with_cost(forwards)
    with pytest.raises(PluginError, match="cost 'c' \\(p\\) rejected its options"):
        pm.create("cost", "c", {"x": 1})


def test_signature_edge_cases():
    def needs(a: float) -> None: ...

    def positional(a: float = 0.0, /, b: float = 0.0) -> None: ...

    with pytest.raises(PluginError, match=r"rejected its options .*missing 1 required"):
        _with_cost(needs).create("cost", "c", {})
    with pytest.raises(OptionError) as info:
        _with_cost(positional).create("cost", "c", {"a": 1})
    assert (info.value.key, info.value.accepted) == ("a", "b")


# -- the shared number validators ----------------------------------------------------------
@pytest.mark.parametrize(
    "value,whole,finite",
    [
        (1, True, True),
        (0, True, True),
        (1.5, False, True),
        (1.0, False, True),
        (True, False, False),
        (False, False, False),
        (math.nan, False, False),
        (math.inf, False, False),
        (-math.inf, False, False),
        ("1", False, False),
        (None, False, False),
        ([1], False, False),
    ],
)
def test_number_predicates(value, whole, finite):
    assert validate.is_integer(value) is whole
    assert validate.is_finite_number(value) is finite


def test_number_validators_raise_option_errors_naming_key_value_and_accepted():
    assert validate.integer("n", 3, low=1, accepted="x") == 3
    assert type(validate.number("w", 2, accepted="x")) is float
    cases = [
        (lambda: validate.integer("n", 2.0, accepted="an integer"), "must be an integer"),
        (lambda: validate.integer("n", True, accepted="an integer"), "must be an integer"),
        (lambda: validate.integer("n", 0, low=1, accepted="an integer"), "must be >= 1"),
        (lambda: validate.integer("n", 9, high=8, accepted="an integer"), "must be <= 8"),
        (lambda: validate.number("n", math.nan, accepted="an integer"), "must be a finite number"),
        (lambda: validate.number("n", 0.5, low=1.0, accepted="an integer"), "must be >= 1"),
        (lambda: validate.number("n", 2, high=0.1, accepted="an integer"), "must be <= 0.1"),
        (lambda: validate.number("n", -1, low=0, accepted="an integer", message="mine"), "mine"),
    ]
    for call, message in cases:
        with pytest.raises(OptionError) as info:
            call()
        assert (info.value.key, info.value.detail, info.value.accepted) == (
            "n",
            message,
            "an integer",
        )


# -- a fifth kind needs a record, a hook specification and an interface ---------------------
FIFTH_KIND = textwrap.dedent('''
    import json, types
    from acg_core.plugin import Registry, hookspec, impl, kinds

    class Sampler:
        """Samples something."""

    # what adding one record to kinds.KINDS does (NAMES and the lookup derive from it)
    record = kinds.Kind("sampler", "acg_register_samplers", Sampler,
                        "samples something", default="uniform")
    kinds.KINDS = (*kinds.KINDS, record)
    kinds.NAMES = (*kinds.NAMES, record.name)
    kinds._BY_NAME = {**kinds._BY_NAME, record.name: record}

    from acg_core.plugin import spec

    @hookspec
    def acg_register_samplers(register: Registry) -> None:
        """Register samplers."""

    spec.acg_register_samplers = acg_register_samplers

    import acg_costs, acg_strategies, acg_toy
    from typer.testing import CliRunner
    from acg_core.cli import app
    from acg_core.config.components import build_components
    from acg_core.config.loader import parse_config
    from acg_core.errors import AcgError
    from acg_core.plugin import manager

    class Uniform(Sampler):
        def __init__(self, patience: int = 1) -> None:
            self.patience = patience

    def register(register: Registry) -> None:
        register.add("uniform", Uniform, description="the plain one")
        register.add("broken", object)

    pm = manager.PluginManager(autoload=False)
    for name, plugin in (("toy", acg_toy), ("costs", acg_costs), ("strategies", acg_strategies),
                         ("samplers", types.SimpleNamespace(
                             acg_register_samplers=impl(register)))):
        pm.register(plugin, name)
    manager._default = pm

    data = {"run": {"budget": 1000, "threshold": 100.0},
            "space": {"initial": {"x": 0.0}, "target": {"x": 2.0}, "n": 3},
            "parametriser": {"name": "toy"}, "simulator": {"name": "toy"},
            "learner": {"name": "toy"}}
    cfg = parse_config(data, path="t.toml")
    out = {"default": cfg.component("sampler").name, "cost": cfg.component("cost").name,
           "recorded": cfg.to_dict()["sampler"],
           "listed": [[c.kind, c.name] for c in pm.components()],
           "built": type(build_components(cfg, pm).learner).__name__}
    def error(**tables):
        try:
            build_components(parse_config({**data, **tables}, path="t.toml"), pm)
        except AcgError as exc:
            return str(exc)
    out["unknown_option"] = error(sampler={"name": "uniform", "bogus": 1})
    out["wrong_type"] = error(sampler={"name": "broken"})
    out["unknown_table"] = error(samplerr={})
    runner = CliRunner()
    listing = runner.invoke(app, ["plugins", "list", "--json"])
    out["cli_list"] = [[c["kind"], c["name"]] for c in json.loads(listing.output)["components"]]
    checked = runner.invoke(app, ["plugins", "check", "uniform"])
    out["cli_check"] = [checked.exit_code, checked.output]
    print(json.dumps(out))
''')


@pytest.mark.slow
def test_a_new_kind_needs_only_a_record_a_hookspec_and_an_interface():
    """What adding a kind takes (``strategy`` was added this way): the config, the manager, the
    components and the CLI pick a new record up with no other change."""
    import json

    run = _python(FIFTH_KIND)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["default"] == "uniform" and out["cost"] == "linear"
    assert out["recorded"] == {"name": "uniform"}
    assert ["sampler", "uniform"] in out["listed"] and out["built"] == "ToyLearner"
    assert out["unknown_option"] == (
        "t.toml: sampler.bogus = 1: unknown option of sampler 'uniform' (accepted: patience)"
    )
    assert "returned object, which does not implement Sampler" in out["wrong_type"]
    assert out["unknown_table"].endswith(
        "(accepted: run, space, search, study, curricula, evaluation, parametriser, simulator, "
        "learner, cost, strategy, sampler)"
    )
    assert out["cli_list"] == out["listed"]
    code, text = out["cli_check"]
    assert code == 0 and "no contract checks for a sampler" in text, text
