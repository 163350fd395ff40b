"""Continuous task spaces (``[space] kind = "box"``): the box's geometry, its points' labels
and keys, the configuration's form and its refusals (docs/configuration.md, [space])."""

from __future__ import annotations

import json
import pickle
import random

import numpy as np
import pytest

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config, parse_recorded
from acg_core.errors import ConfigError
from acg_core.task import Dimension, Task, TaskSpace

BASE = {
    "run": {"budget": 3000, "threshold": 100.0},
    "parametriser": {"name": "toy"},
    "simulator": {"name": "toy"},
    "learner": {"name": "toy"},
}


def _config(space: dict, **extra: dict) -> dict:
    return {
        **BASE,
        "space": {"initial": {"x": 0.3, "y": 0.3}, "target": {"x": 1.5, "y": 1.5}, **space},
        **extra,
    }


def _box(n: int | None = None) -> TaskSpace:
    return parse_config(_config({"kind": "box"} | ({"n": n} if n else {}))).space.build()


def test_a_box_without_n_has_no_grid_and_spans_initial_to_target():
    space = _box()
    assert space.is_box and space.grid is None and space.tasks == () and len(space) == 0
    assert space.low == (0.3, 0.3) and space.high == (1.5, 1.5)
    assert space.initial == Task.of({"x": 0.3, "y": 0.3})
    assert space.target == Task.of({"x": 1.5, "y": 1.5})
    assert space.contains(Task.of({"x": 0.93, "y": 1.27}))
    assert not space.contains(Task.of({"x": 0.2, "y": 1.0}))
    assert not space.contains({"x": 1.0})


def test_a_box_with_n_keeps_its_grid_for_the_grid_methods():
    space = _box(n=4)
    assert space.is_box and len(space.grid or ()) == 16
    assert space.dimensions[0].values == (0.3, 0.7, 1.1, 1.5)
    assert space.initial in space and space.contains(Task.of({"x": 0.31, "y": 1.49}))


def test_sampled_points_are_in_the_box_seeded_and_labelled_with_4_significant_digits():
    space = _box()
    a = space.sample(random.Random(7), 200)
    assert a == space.sample(random.Random(7), 200)
    assert a != space.sample(random.Random(8), 200)
    assert all(space.contains(t) for t in a)
    # numpy generators work too
    assert all(space.contains(t) for t in space.sample(np.random.default_rng(0), 20))
    # the box is 1.2 wide: 4 significant digits of the width are 3 decimals
    assert all(round(v, 3) == v for t in a for v in t.values)
    assert space.point([0.931234, 1.27049]).label == "0.931-1.27"
    assert space.point({"x": 9.0, "y": -1.0}) == Task.of({"x": 1.5, "y": 0.3})  # clipped
    xs = [t["x"] for t in a]
    assert min(xs) < 0.5 and max(xs) > 1.3  # spread over the box


def test_two_points_of_a_box_may_share_a_label_but_never_a_key():
    space = TaskSpace([Dimension("x", (0.0, 1.0), 0.0, 1000.0)], grid=False)
    a, b = Task.of({"x": 0.1234567}), Task.of({"x": 0.1234568})
    assert space.contains(a) and space.contains(b)
    assert a.label == b.label and a != b and a.key != b.key
    assert Task.of(json.loads(a.key)) == a


def test_distances_are_the_grid_ones():
    space = _box()
    a, b = space.point([0.3, 0.3]), space.point([0.9, 1.1])
    assert space.distance(a, b) == pytest.approx(1.0)
    normalised = parse_config(_config({"kind": "box", "distance": "normalised"})).space.build()
    assert normalised.distance(a, b) == pytest.approx(((0.6 / 1.2) ** 2 + (0.8 / 1.2) ** 2) ** 0.5)


def test_a_box_round_trips_through_its_record_pickle_and_the_store_config():
    for space in (_box(), _box(n=3)):
        again = TaskSpace.from_dict(space.to_dict())
        assert again.to_dict() == space.to_dict() and again.grid == space.grid
        assert pickle.loads(pickle.dumps(space)).to_dict() == space.to_dict()
    cfg = parse_config(_config({"kind": "box", "low": {"x": 0.1}, "high": {"y": 2.0}}))
    recorded = parse_recorded(cfg.to_dict(), "store")
    assert recorded.fingerprint() == cfg.fingerprint()
    assert recorded.space.build().low == (0.1, 0.3) and recorded.space.build().high == (1.5, 2.0)


def test_a_grid_is_recorded_as_before():
    cfg = parse_config(_config({"n": 3}))
    assert cfg.to_dict()["space"] == {
        "dimensions": [
            {"name": "x", "values": [0.3, 0.9, 1.5]},
            {"name": "y", "values": [0.3, 0.9, 1.5]},
        ],
        "distance": "euclidean",
    }
    space = cfg.space.build()
    assert not space.is_box and space.grid == space.tasks
    assert space.contains(space.target) and not space.contains(Task.of({"x": 0.5, "y": 0.5}))


def test_a_wider_box_takes_low_and_high():
    space = parse_config(
        _config({"kind": "box", "low": {"x": 0.1, "y": 0.2}, "high": {"x": 2.0}})
    ).space.build()
    assert space.low == (0.1, 0.2) and space.high == (2.0, 1.5)
    assert space.initial == Task.of({"x": 0.3, "y": 0.3})


def test_the_box_study_runs_scratch_and_the_curricula_by_default():
    cfg = parse_config(_config({"kind": "box"}, curricula={"uniform": {}}))
    assert cfg.methods == ("scratch", "uniform")
    assert parse_config(_config({"kind": "box", "n": 3})).methods == ("plan", "scratch", "direct")


@pytest.mark.parametrize(
    ("space", "key", "text"),
    [
        ({"kind": "cube"}, "space.kind", "unknown kind of space"),
        ({"low": {"x": 0.1}}, "space.low", "bounds a box, but the space is a grid"),
        ({"kind": "box", "low": {"x": 0.5}}, "space.low.x", "above 0.3"),
        ({"kind": "box", "high": {"y": 1.0}}, "space.high.y", "below 1.5"),
        ({"kind": "box", "high": {"z": 1.0}}, "space.high.z", "not a dimension of the space"),
        ({"kind": "box", "low": {"x": "a"}}, "space.low.x", "must be a finite number"),
    ],
)
def test_bad_boxes_are_refused_naming_the_key(space, key, text):
    with pytest.raises(ConfigError) as err:
        parse_config(_config(space), path="box.toml")
    assert err.value.key == key and text in str(err.value) and "box.toml" in str(err.value)


def test_a_box_outside_the_parameters_range_is_refused_naming_low_or_high():
    cfg = parse_config(
        _config({"kind": "box", "high": {"x": 20.0}}, parametriser={"name": "toy", "high": 10})
    )
    with pytest.raises(ConfigError) as err:
        build_components(cfg)
    assert err.value.key == "space.high.x"


def test_a_box_with_a_choice_named_is_refused():
    data = _config({"kind": "box"})
    data["space"]["initial"] = {"x": "open", "y": 0.3}
    with pytest.raises(ConfigError) as err:
        parse_config(data)
    assert err.value.key == "space.initial.x" and "a box's dimensions take numbers" in str(
        err.value
    )


def test_a_grid_curriculum_on_a_box_without_a_grid_is_refused_naming_space():
    cfg = parse_config(_config({"kind": "box"}, curricula={"seq": {"name": "sequence"}}))
    with pytest.raises(ConfigError) as err:
        build_components(cfg)
    assert err.value.key == "space" and "space.n" in str(err.value) and "seq" in str(err.value)
    # with a grid inside the box it runs on the grid
    ok = parse_config(_config({"kind": "box", "n": 3}, curricula={"seq": {"name": "sequence"}}))
    assert build_components(ok).space.grid


def test_a_dimension_of_a_box_keeps_its_values_inside():
    with pytest.raises(ValueError):
        Dimension("x", (0.0, 2.0), 0.5, 1.0)
    with pytest.raises(ValueError):
        TaskSpace([Dimension("x", (0.0, 1.0))], grid=False)
