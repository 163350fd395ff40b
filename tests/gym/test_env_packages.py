"""A researcher's own env package through the ``gymnasium`` parametriser, from the config alone
(issue 22, items 1 and 2): ``imports`` and ``"module:EnvId"`` import the package that registers
the env, ``wrappers`` wrap the made env in order inside acg's finite-value check, and every bad
entry is refused by ``acg config check`` with one line naming the key.

The package is :mod:`acg_testenvs` beside this file (``acg_testenvs/Reach-v0``); the fixture
``package`` puts ``tests/gym`` on ``sys.path`` and forgets the package before and after each
test, so that an env registered by one test does not make the next one pass.
"""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from acg_gym import DERIVATIONS

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config
from acg_core.finite_env import FiniteEnv
from acg_core.testing.kit import acg, config, error_line, to_toml

from .packages import HERE, package_plan

ENV_ID = "acg_testenvs/Reach-v0"
WRAPPERS = "acg_testenvs.wrappers"
GOAL = {"set": "attribute", "default": 1.0, "low": 0.2, "high": 2.0, "unit": "m"}


def reach(**parametriser: object) -> dict:
    """The tiny-gymnasium preset (PPO) on Reach's ``goal``, the parametriser's keys added."""
    data = config(
        "tiny-gymnasium",
        parametriser={"env_id": ENV_ID, "parameters": {"goal": GOAL}, **parametriser},
    )
    data["space"] = {"initial": {"goal": 0.5}, "target": {"goal": 1.0}, "n": 2}
    return data


def write(folder: Path, data: dict) -> Path:
    path = folder / "acg.toml"
    path.write_text(to_toml(data))
    return path


def check(tmp_path: Path, **parametriser: object):
    """``acg config check`` (in this process) of :func:`reach` ``(**parametriser)``."""
    return acg("config", "check", write(tmp_path, reach(**parametriser)))


@pytest.fixture
def package(monkeypatch):
    """``tests/gym`` importable, :mod:`acg_testenvs` not imported and its env not registered."""
    monkeypatch.syspath_prepend(str(HERE))

    def forget() -> None:
        for name in [m for m in sys.modules if m.split(".")[0] == "acg_testenvs"]:
            del sys.modules[name]
        gym.registry.pop(ENV_ID, None)
        DERIVATIONS.pop(ENV_ID, None)

    forget()
    yield
    forget()


def test_a_package_id_nothing_imports_is_refused_saying_how_to_import_it(tmp_path, package):
    line = error_line(check(tmp_path))
    assert f"parametriser.env_id = '{ENV_ID}': unknown gymnasium id" in line
    assert 'imports = ["module"]' in line and f'env_id = "module:{ENV_ID}"' in line


def test_imports_registers_the_package_env(tmp_path, package):
    res = check(tmp_path, imports=["acg_testenvs"])
    assert res.exit_code == 0, res.output
    assert "environment 0.5: observation Box(-10.0, 10.0, (2,), float32)" in res.output


def test_the_module_colon_id_form_imports_the_module(tmp_path, package):
    res = check(tmp_path, env_id=f"acg_testenvs:{ENV_ID}")
    assert res.exit_code == 0, res.output
    assert "environment 1: observation Box(-10.0, 10.0, (2,), float32)" in res.output


@pytest.mark.parametrize(
    ("options", "key", "error"),
    [
        (
            {"imports": ["acg_testenvs.broken"]},
            "parametriser.imports[0] = 'acg_testenvs.broken'",
            "ImportError: libreach.so: cannot open shared object file",
        ),
        (
            {"imports": ["acg_testenvs", "no_such_envs"]},
            "parametriser.imports[1] = 'no_such_envs'",
            "ModuleNotFoundError: No module named 'no_such_envs'",
        ),
        (
            {"env_id": f"acg_testenvs.broken:{ENV_ID}"},
            f"parametriser.env_id = 'acg_testenvs.broken:{ENV_ID}'",
            "ImportError: libreach.so: cannot open shared object file",
        ),
        (
            {"imports": "acg_testenvs"},
            "parametriser.imports = 'acg_testenvs'",
            "must be a list of module names",
        ),
    ],
)
def test_an_import_that_fails_is_one_line_naming_the_module(tmp_path, package, options, key, error):
    line = error_line(check(tmp_path, **options))
    assert key in line and error in line, line


def _env(data: dict):
    components = build_components(parse_config(data, path="acg.toml"))
    return components.env_factory(components.space.target)


def test_wrappers_wrap_the_env_in_order_inside_the_finite_check(package):
    factory = _env(
        reach(
            imports=["acg_testenvs"],
            wrappers=[
                f"{WRAPPERS}.Tag",
                {f"{WRAPPERS}.Scale": {"factor": 2.0}},
                {f"{WRAPPERS}.Tag": {"name": "outer"}},
            ],
        )
    )
    env = factory()
    chain = [type(env).__name__, type(env.env).__name__, type(env.env.env).__name__]
    assert chain == ["FiniteEnv", "Tag", "Scale"] and isinstance(env, FiniteEnv)
    assert env.env.name == "outer" and env.env.env.env.name == "tag"
    obs, info = env.reset(seed=0)
    assert info["tags"] == ["tag", "outer"]  # the first entry innermost
    assert obs[1] == pytest.approx(2.0)  # the goal (1.0, the target) times the factor
    env.close()
    # the recipe carries names and keywords, not classes: it pickles for any executor
    physics = pickle.loads(pickle.dumps(factory)).physics
    assert physics["imports"] == ["acg_testenvs"]
    assert physics["wrappers"][1] == {"class": f"{WRAPPERS}.Scale", "kwargs": {"factor": 2.0}}


def test_the_env_is_made_after_importing_in_a_fresh_process(package):
    """What a spawned or Ray worker does: unpickle the recipe with the package not imported;
    making the env imports it, so its env and the derivation it registers are there."""
    factory = _env(
        reach(imports=["acg_testenvs"], wrappers=[f"{WRAPPERS}.Tag"], make_kwargs={"speed": 0.2})
    )
    del sys.modules["acg_testenvs"]
    gym.registry.pop(ENV_ID)
    DERIVATIONS.pop(ENV_ID)
    env = pickle.loads(pickle.dumps(factory))()
    assert np.asarray(env.reset(seed=0)[0]).shape == (2,) and ENV_ID in gym.registry
    assert env.unwrapped.steps_needed == pytest.approx(1.0 / 0.2)  # goal 1.0 (the target)
    env.close()


@pytest.mark.parametrize(
    ("entry", "key", "detail", "accepted"),
    [
        (
            "no_such_envs.Wrap",
            "wrappers[0] = 'no_such_envs.Wrap'",
            "cannot import module",
            "an installed",
        ),
        (
            f"{WRAPPERS}.Missing",
            f"wrappers[0] = '{WRAPPERS}.Missing'",
            f"module '{WRAPPERS}' has no class 'Missing'",
            "its wrappers: Mark, Scale, Tag",
        ),
        (
            f"{WRAPPERS}.NotAWrapper",
            f"wrappers[0] = '{WRAPPERS}.NotAWrapper'",
            "not a gymnasium.Wrapper subclass",
            "a subclass of gymnasium.Wrapper",
        ),
        (
            {f"{WRAPPERS}.Scale": {"factr": 2.0}},
            "wrappers[0].factr = 2.0",
            f"{WRAPPERS}.Scale takes no keyword 'factr'",
            "(accepted: factor)",
        ),
        (
            {f"{WRAPPERS}.Scale": {"factor": "big"}},
            "wrappers[0] = {'factor': 'big'}",
            "ValueError: could not convert string to float: 'big'",
            "keywords and an env the wrapper takes",
        ),
        (
            {"gymnasium.wrappers.RescaleAction": {"min_action": -1.0}},
            "wrappers[0] = 'gymnasium.wrappers.RescaleAction'",
            "needs the keyword 'max_action'",
            "max_action = ...",
        ),
        ("Scale", "wrappers[0] = 'Scale'", "not a dotted class path", "pkg.mod.Wrapper"),
        (
            {f"{WRAPPERS}.Scale": {}, f"{WRAPPERS}.Tag": {}},
            "wrappers[0] = {",
            "not a wrapper entry",
            "pkg.mod.Wrapper",
        ),
        (
            {f"{WRAPPERS}.Scale": 2.0},
            "wrappers[0] = {",
            "keywords must be a table",
            "kwarg = value",
        ),
    ],
)
def test_a_bad_wrapper_entry_is_one_line(tmp_path, package, entry, key, detail, accepted):
    line = error_line(check(tmp_path, imports=["acg_testenvs"], wrappers=[entry]))
    assert f"parametriser.{key}" in line and detail in line and accepted in line, line


def test_wrappers_must_be_a_list(tmp_path, package):
    line = error_line(check(tmp_path, imports=["acg_testenvs"], wrappers=f"{WRAPPERS}.Tag"))
    assert f"parametriser.wrappers = '{WRAPPERS}.Tag': must be a list" in line


def plan(tmp_path: Path, **run: object) -> tuple[dict, set[str]]:
    """A real ``acg plan`` (PPO, tiny budgets) of Reach with ``imports`` and the ``Mark`` and
    ``Tag`` wrappers in a subprocess, ``run`` added to ``[run]``; its curriculum.json and the
    processes (``NAME-PID``) that made an env."""
    marks = tmp_path / "marks"
    marks.mkdir()
    data = reach(
        imports=["acg_testenvs"],
        wrappers=[{f"{WRAPPERS}.Mark": {"folder": str(marks)}}, f"{WRAPPERS}.Tag"],
    )
    data["run"].update(run)
    result = package_plan(write(tmp_path, data), tmp_path / "run")
    return result, {p.name for p in marks.iterdir()}


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_plan_on_the_package_env_with_a_wrapper_in_two_workers(tmp_path):
    """The spawned workers of the process pool import the package and build the wrapper
    themselves."""
    result, made_in = plan(tmp_path, workers=2)
    assert result["status"] == "solved" and result["curriculum"][-1]["label"] == "1"
    assert any(name.startswith("SpawnProcess") for name in made_in), made_in


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_plan_on_the_package_env_with_a_wrapper_on_ray(tmp_path):
    """Ray's workers (a local instance the run starts) do the same: envs are made in a process
    other than acg's, which made only the probes'."""
    pytest.importorskip("ray")
    result, made_in = plan(tmp_path, executor="ray", workers=2)
    assert result["status"] == "solved" and result["curriculum"][-1]["label"] == "1"
    assert len({name.rsplit("-", 1)[1] for name in made_in}) >= 2, made_in


def test_the_env_package_example_checks(monkeypatch):
    """examples/env_package/reach.toml, its package on ``sys.path``, passes ``config check``."""
    example = HERE.parents[1] / "examples" / "env_package"
    monkeypatch.syspath_prepend(str(example))
    res = acg("config", "check", example / "reach.toml")
    assert res.exit_code == 0, res.output
    assert "environment 1.5: observation Box([-5. -5.  0.], [5. 5. 1.], (3,), float32)" in (
        res.output
    )


def test_an_env_whose_constructor_refuses_render_mode_none_is_made(tmp_path, package):
    """No render mode is passed where none is asked for, so the env's own default holds:
    panda-gym's envs refuse ``render_mode=None`` (before: ``cannot build an environment``)."""
    data = config(
        "tiny-gymnasium",
        parametriser={
            "env_id": "acg_testenvs/OwnRender-v0",
            "imports": ["acg_testenvs.own_render"],
            "parameters": {"gain": {"set": "attribute", "default": 1.0, "low": 0.5, "high": 2.0}},
        },
    )
    data["space"] = {"initial": {"gain": 0.5}, "target": {"gain": 2.0}, "n": 2}
    res = acg("config", "check", write(tmp_path, data))
    assert res.exit_code == 0, res.output
    assert "environment 2: observation Box(-1.0, 1.0, (1,), float32)" in res.output


def test_the_panda_gym_example_checks():
    """examples/panda_reach.toml: a third-party package from PyPI (``acg[panda]``), its
    parameter a nested attribute (``task.distance_threshold``), its observation a Dict."""
    pytest.importorskip("panda_gym")
    res = acg("config", "check", HERE.parents[1] / "examples" / "panda_reach.toml")
    assert res.exit_code == 0, res.output
    assert "environment 0.05: observation Dict('achieved_goal': Box(-10.0, 10.0, (3,)" in (
        res.output
    )
    assert "learner: ddpg" in res.output
