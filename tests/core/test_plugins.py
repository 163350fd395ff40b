"""The plugin manager: entry points, blocking, failures, duplicates, misspelt hooks."""

from __future__ import annotations

import importlib.metadata as md
import types

import pytest

from acg_core.errors import OptionError, PluginError
from acg_core.plugin import impl
from acg_core.plugin.manager import PluginManager
from acg_core.plugin.spec import HOOKS


def _plugin(**hooks) -> types.SimpleNamespace:
    return types.SimpleNamespace(**{name: impl(fn) for name, fn in hooks.items()})


def test_default_plugins_load_through_entry_points():
    pm = PluginManager(autoload=True, block=())
    found = {(c.kind, c.name): c for c in pm.components()}
    for key in [("parametriser", "toy"), ("simulator", "toy"), ("learner", "toy"), ("cost", "linear")]:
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

    toy_manager.register(_plugin(acg_register_learners=lambda register: register.add("toy", ToyLearner)),
                         "impostor")
    with pytest.raises(PluginError, match="registered by more than one plugin: 'toy'.*'impostor'"):
        toy_manager.get("learner", "toy")
    assert toy_manager.get("cost", "linear").name == "linear"  # the others still work


def test_misspelt_hook_fails_loudly():
    pm = PluginManager(autoload=False)
    with pytest.raises(PluginError, match="acg_register_lerners"):
        pm.register(_plugin(acg_register_lerners=lambda register: None), "typo")


def test_failing_import_is_named_and_does_not_break_the_others(monkeypatch):
    real = md.entry_points

    def fake(**kw):
        eps = list(real(**kw))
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
    toy_manager.register(_plugin(acg_register_costs=lambda register: register.add("Bad Name", object)), "x")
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
    pm.register(_plugin(
        acg_register_parametrisers=lambda register: register.add("p1", ToyParametriser),
        acg_register_simulators=lambda register: register.add("s1", ToySimulator),
        acg_register_learners=lambda register: register.add("l1", ToyLearner, description="mine"),
        acg_register_costs=lambda register: register.add("c1", LinearCost),
    ), "mine")
    assert [(c.kind, c.name) for c in pm.components()] == [
        ("parametriser", "p1"), ("simulator", "s1"), ("learner", "l1"), ("cost", "c1")]
    assert pm.get("learner", "l1").description == "mine"
    assert pm.get("cost", "c1").description.startswith("``cost = alpha")  # first docstring line
    assert isinstance(pm.create("simulator", "s1", {"max_steps": 5}), ToySimulator)


def test_every_hook_has_the_prefix_a_docstring_and_a_test():
    import pathlib

    from acg_core.plugin import spec

    text = "".join(p.read_text() for p in pathlib.Path(__file__).parent.glob("*.py"))
    for kind, name in HOOKS.items():
        assert name.startswith("acg_")
        assert (getattr(spec, name).__doc__ or "").strip(), name
        assert name in text, f"{name} has no test"
    docs = pathlib.Path(__file__).parents[2] / "docs" / "plugins.md"
    for name in HOOKS.values():
        assert name in docs.read_text(), f"{name} is not documented in docs/plugins.md"
