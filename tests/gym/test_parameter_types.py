"""Integer and choice task parameters and dotted attribute and keyword paths (issue 22,
item 3): ``type = "int"`` parameters' grids, labels and env values are integers,
``type = "choice"`` parameters are their values' indices in the space (labels show the
indices) and the env receives the values, ``path = "task.goal_steps"`` sets an attribute of an
attribute and ``path = "config.lanes_count"`` a key of a dict keyword; every bad entry is
refused by ``acg config check`` with one line naming the key.

The env is :mod:`acg_testenvs.grid` (``acg_testenvs/Grid-v0``), imported through ``imports``.
"""

from __future__ import annotations

import json
import pickle
import sys
from pathlib import Path

import gymnasium as gym
import pytest
from acg_gym import GymParametriser, GymSimulator

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config, parse_recorded
from acg_core.config.space_types import choice_lines, typed_space
from acg_core.errors import ConfigError, OptionError
from acg_core.interfaces import ParameterSpec
from acg_core.task import Task
from acg_core.testing import check_parametriser, check_simulator
from acg_core.testing.kit import acg, config, error_line, to_toml

from .packages import HERE, package_plan

GRID = "acg_testenvs/Grid-v0"
MODULE = "acg_testenvs.grid"
PARAMETERS = {
    "size": {"set": "kwarg", "type": "int", "default": 5, "low": 3, "high": 9},
    "layout": {"set": "kwarg", "type": "choice", "values": ["open", "maze", "rooms"]},
    "goal_steps": {
        "set": "attribute",
        "type": "int",
        "path": "task.goal_steps",
        "default": 3,
        "low": 1,
        "high": 6,
    },
    "lanes": {
        "set": "kwarg",
        "type": "int",
        "path": "config.lanes_count",
        "default": 2,
        "low": 1,
        "high": 4,
    },
}
SPACE = {
    "initial": {"size": 4, "layout": "open", "goal_steps": 2, "lanes": 2},
    "target": {"size": 6, "layout": "rooms", "goal_steps": 3, "lanes": 4},
    "values": {"layout": ["open", "rooms"]},
    "n": {"size": 2, "goal_steps": 2, "lanes": 2},
}


def grid(space: dict | None = None, **parametriser: object) -> dict:
    """The tiny-gymnasium preset (PPO) on Grid with :data:`PARAMETERS`, ``parametriser``
    merged into its table."""
    table = {
        "env_id": GRID,
        "imports": [MODULE],
        "parameters": PARAMETERS,
        "make_kwargs": {"config": {"speed": 2.0}},
        **parametriser,
    }
    data = config("tiny-gymnasium", parametriser=table)
    data["space"] = space if space is not None else json.loads(json.dumps(SPACE))
    return data


def write(folder: Path, data: dict) -> Path:
    path = folder / "acg.toml"
    path.write_text(to_toml(data))
    return path


@pytest.fixture
def package(monkeypatch):
    """``tests/gym`` importable, :mod:`acg_testenvs` not imported and its envs not
    registered."""
    monkeypatch.syspath_prepend(str(HERE))

    def forget() -> None:
        for name in [m for m in sys.modules if m.split(".")[0] == "acg_testenvs"]:
            del sys.modules[name]
        for env_id in (GRID, "acg_testenvs/Reach-v0"):
            gym.registry.pop(env_id, None)

    forget()
    yield
    forget()


# -- ParameterSpec -------------------------------------------------------------------------------
def test_an_int_parameter_refuses_a_value_that_is_not_an_integer():
    spec = ParameterSpec("size", 5.0, 3.0, 9.0, kind="int")
    spec.check(4.0)
    with pytest.raises(OptionError, match=r"size = 4.5: must be an integer \(accepted: an integer"):
        spec.check(4.5)
    with pytest.raises(OptionError, match="outside the parameter's valid range"):
        spec.check(10.0)
    assert spec.native(4.0) == 4 and type(spec.native(4.0)) is int


def test_a_choice_parameter_is_its_values_indices():
    spec = ParameterSpec.choice("layout", ["open", "maze", "rooms"], "maze")
    assert (spec.kind, spec.default, spec.low, spec.high) == ("choice", 1.0, 0.0, 2.0)
    assert spec.index_of("rooms") == 2.0 and spec.native(2.0) == "rooms"
    with pytest.raises(OptionError, match="layout = 'cave': not one of the parameter's choices"):
        spec.index_of("cave")
    with pytest.raises(OptionError, match="must be a choice's index"):
        spec.check(0.5)
    numbers = ParameterSpec.choice("k", [3, 5, 9], 5)
    assert numbers.index_of(9) == 2.0 and numbers.native(2.0) == 9
    with pytest.raises(OptionError):
        numbers.index_of("9")  # a string is not the number 9


def test_a_float_parameter_is_unchanged():
    spec = ParameterSpec("m", 1.0, 0.5, 1.6, "kg")  # the positional form every plugin uses
    assert spec.kind == "float" and spec.choices == () and spec.native(1.25) == 1.25
    with pytest.raises(OptionError, match=r"m = 5.0: outside .* \(accepted: 0.5 to 1.6 kg\)"):
        spec.check(5.0)


# -- the space, typed ----------------------------------------------------------------------------
SPECS = {
    "size": ParameterSpec("size", 5.0, 3.0, 9.0, kind="int"),
    "layout": ParameterSpec.choice("layout", ["open", "maze", "rooms"], "open"),
}


def _typed(space: dict):
    data = config("toy")
    data["space"] = space
    cfg = parse_config(data, path="t.toml")
    return typed_space(cfg, SPECS), cfg


def test_an_int_grid_that_is_not_integers_is_refused_naming_n():
    with pytest.raises(ConfigError) as exc:
        _typed({"initial": {"size": 5}, "target": {"size": 8}, "n": 3})
    assert str(exc.value) == (
        "t.toml: space.n = 3: the values of size would be 5, 6.5, 8: not integers "
        "(accepted: n = 2 or 4, or space.values.size)"
    )
    space, _ = _typed({"initial": {"size": 5}, "target": {"size": 8}, "n": {"size": 4}})
    assert space.dimensions[0].values == (5.0, 6.0, 7.0, 8.0)
    with pytest.raises(ConfigError, match=r"space.values.size = \[5, 6.5, 8\]: not integers"):
        _typed({"initial": {"size": 5}, "values": {"size": [5, 6.5, 8]}})
    with pytest.raises(ConfigError, match=r"space.target.size = 6.5: must be an integer"):
        _typed({"initial": {"size": 5}, "target": {"size": 6.5}})


def test_choices_are_mapped_to_their_indices():
    space, cfg = _typed({"initial": {"layout": "open"}, "target": {"layout": "rooms"}, "n": 3})
    assert space.dimensions[0].values == (0.0, 1.0, 2.0)
    assert [t.label for t in space] == ["0", "1", "2"]
    assert choice_lines(space, SPECS) == ["layout: 0 = 'open', 1 = 'maze', 2 = 'rooms'"]
    # the recorded configuration names the choices and reads back to the same space
    again = parse_recorded(cfg.to_dict(), path="store")
    assert typed_space(again, SPECS).dimensions == space.dimensions
    listed, cfg = _typed({"initial": {"size": 3}, "target": {"size": 4}, "n": 2,
                          "values": {"layout": ["rooms", "open"]}})  # fmt: skip
    assert listed.dimensions[1].values == (2.0, 0.0) and listed.target.label == "4-0"
    assert typed_space(parse_recorded(cfg.to_dict(), path="s"), SPECS).dimensions == (
        listed.dimensions
    )


@pytest.mark.parametrize(
    ("space", "line"),
    [
        (
            {"initial": {"layout": "open"}, "target": {"layout": "cave"}},
            "t.toml: space.target.layout = 'cave': not one of layout's choices "
            "(accepted: 'open', 'maze', 'rooms')",
        ),
        (
            {"initial": {"layout": "open"}, "values": {"layout": ["open", "cave"]}},
            "t.toml: space.values.layout = ['open', 'cave']: 'cave' is not one of layout's "
            "choices (accepted: 'open', 'maze', 'rooms')",
        ),
        (
            {"initial": {"layout": "open"}, "target": {"layout": "rooms"}, "n": 4},
            "t.toml: space.n = 4: the indices of layout's choices would be "
            "0, 0.666667, 1.33333, 2: not integers (accepted: n = 2 or 3, or space.values.layout)",
        ),
        (
            {"initial": {"size": "big"}, "target": {"size": 5}},
            "t.toml: space.initial.size = 'big': must be a finite number "
            "(accepted: a number (a string names a value of a choice parameter))",
        ),
    ],
)
def test_a_bad_choice_or_a_string_is_refused(space, line):
    with pytest.raises(ConfigError) as exc:
        _typed(space)
    assert str(exc.value) == line


def test_a_float_space_is_the_loaders():
    cfg = parse_config(config("toy"), path="t.toml")
    specs = {n: ParameterSpec(n, 0.0, -100.0, 100.0) for n in cfg.space.build().names}
    assert typed_space(cfg, specs).to_dict() == cfg.space.build().to_dict()
    assert cfg.to_dict()["space"] == cfg.space.build().to_dict()  # the recorded form too


# -- the env gets ints, the choices and the dotted paths -----------------------------------------
def test_the_env_receives_ints_and_choice_values_at_their_paths(package, tmp_path):
    components = build_components(parse_config(grid(), path="acg.toml"))
    space = components.space
    assert space.initial.label == "4-0-2-2" and space.target.label == "6-2-3-4"
    factory = pickle.loads(pickle.dumps(components.env_factory(space.target)))
    assert json.loads(json.dumps(factory.physics)) == factory.physics  # JSON, as workers get it
    u = factory().unwrapped
    assert (u.size, u.layout, u.task.goal_steps) == (6, "rooms", 3)
    assert u.config == {"lanes_count": 4, "speed": 2.0}
    assert all(type(v) is int for v in (u.size, u.task.goal_steps, u.config["lanes_count"]))


def check(tmp_path: Path, space: dict | None = None, **parametriser: object):
    return acg("config", "check", write(tmp_path, grid(space, **parametriser)))


def test_config_check_shows_the_typed_space(package, tmp_path):
    res = check(tmp_path)
    assert res.exit_code == 0, res.output
    assert "initial 4-0-2-2, target 6-2-3-4" in res.output


def _parameter(name: str, **changes: object) -> dict:
    return {**PARAMETERS, name: {**PARAMETERS[name], **changes}}


@pytest.mark.parametrize(
    ("space", "parametriser", "fragment"),
    [
        (
            {
                **SPACE,
                "n": {"size": 3, "goal_steps": 2, "lanes": 2},
                "target": {**SPACE["target"], "size": 7},
            },
            {},
            "space.n.size = 3: the values of size would be 4, 5.5, 7: not integers "
            "(accepted: n = 2 or 4, or space.values.size)",
        ),
        (
            {
                **SPACE,
                "target": {**SPACE["target"], "layout": "cave"},
                "values": {"layout": ["open", "cave"]},
            },
            {},
            "space.values.layout = ['open', 'cave']: 'cave' is not one of layout's choices "
            "(accepted: 'open', 'maze', 'rooms')",
        ),
        (
            {**SPACE, "values": {}, "target": {**SPACE["target"], "layout": "hall"}},
            {},
            "space.target.layout = 'hall': not one of layout's choices",
        ),
        (
            None,
            {"parameters": _parameter("goal_steps", path="task.goal")},
            "parametriser.parameters.goal_steps.path = 'task.goal': "
            "acg_testenvs/Grid-v0's unwrapped env has no task.goal "
            "(accepted: distance_threshold, goal_steps)",
        ),
        (
            None,
            {"parameters": _parameter("goal_steps", path="tusk.goal_steps")},
            "parametriser.parameters.goal_steps.path = 'tusk.goal_steps': "
            "acg_testenvs/Grid-v0's unwrapped env has no tusk",
        ),
        (
            None,
            {"parameters": _parameter("goal_steps", path="layout")},
            "parametriser.parameters.goal_steps.path = 'layout': layout of "
            "acg_testenvs/Grid-v0's unwrapped env is str, not a number",
        ),
        (
            None,
            {"parameters": _parameter("size", low=2.5)},
            "parametriser.parameters.size.low = 2.5: must be an integer",
        ),
        (
            None,
            {"parameters": _parameter("layout", default="cave")},
            "parametriser.parameters.layout.default = 'cave': not one of the parameter's choices",
        ),
        (
            None,
            {"parameters": _parameter("layout", values=["open"])},
            "parametriser.parameters.layout.values = ['open']: must list the choices",
        ),
        (
            None,
            {"parameters": _parameter("size", type="integer")},
            "parametriser.parameters.size.type = 'integer': unknown parameter type "
            "(accepted: float, int, choice)",
        ),
        (
            None,
            {"parameters": _parameter("lanes", path="lanes-count")},
            "parametriser.parameters.lanes.path = 'lanes-count': must be a dotted path",
        ),
    ],
)
def test_a_bad_typed_entry_is_one_line(package, tmp_path, space, parametriser, fragment):
    line = error_line(check(tmp_path, space, **parametriser))
    assert fragment in line, line


def test_a_choice_constant_is_named_by_its_value(package):
    p = GymParametriser(
        env_id=f"{MODULE}:{GRID}",
        parameters=PARAMETERS,
        dimensions=["size"],
        constants={"layout": "maze", "lanes": 3},
    )
    physics = p.physics(Task.of({"size": 4}))
    assert physics["kwargs"] == {"size": 4, "layout": "maze", "config": {"lanes_count": 3}}
    with pytest.raises(OptionError, match=r"constants\.layout = 'cave': not one of"):
        GymParametriser(
            env_id=f"{MODULE}:{GRID}", parameters=PARAMETERS, constants={"layout": "cave"}
        )


def test_the_typed_parametriser_passes_the_contract_suites(package):
    p = GymParametriser(env_id=f"{MODULE}:{GRID}", parameters=PARAMETERS)
    check_parametriser(p)
    sim = GymSimulator()
    check_simulator(sim, p.physics(Task.of({n: s.high for n, s in p.parameters().items()})))


# -- a real plan -------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_plan_over_int_and_choice_dimensions(tmp_path):
    """A real ``acg plan`` (PPO, tiny budgets) in a subprocess: every env made got ints and the
    choices' values, and the curriculum's labels are the ints and the choices' indices."""
    records = tmp_path / "records"
    records.mkdir()
    data = grid(wrappers=[{f"{MODULE}.Record": {"folder": str(records)}}])
    result = package_plan(write(tmp_path, data), tmp_path / "run")
    assert result["status"] == "solved"
    labels = [stage["label"] for stage in result["curriculum"]]
    assert labels[0] == "4-0-2-2" and labels[-1] == "6-2-3-4", labels
    got = [json.loads(p.read_text()) for p in records.iterdir()]
    assert got, "no env was made"
    for g in got:
        assert type(g["size"]) is int and type(g["goal_steps"]) is int
        assert type(g["config"]["lanes_count"]) is int and g["config"]["speed"] == 2.0
        assert g["layout"] in ("open", "rooms")
        assert g["distance_threshold"] == 0.5  # not a parameter: untouched
    seen = {(g["size"], g["layout"], g["goal_steps"], g["config"]["lanes_count"]) for g in got}
    assert {(4, "open", 2, 2), (6, "rooms", 3, 4)} <= seen, seen
