"""The held-out test set's configuration and tasks (issue 23, item 4): ``[evaluation]`` parsed
and every bad key or value refused with one line, exit 2 (also through ``acg config check``);
the table leaves the fingerprint as it was; the test set is the grid or N points drawn from the
box, the same for every run seed and drawn again alike; the spec's ``checkpoint_every`` is set
on the scratch-on-target and curriculum attempts only, and only with the table."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
from acg_toy import ToyLearner

from acg_core.config.components import build_components
from acg_core.config.evaluation import EvaluationConfig, check_evaluation
from acg_core.config.loader import parse_config
from acg_core.errors import ConfigError
from acg_core.evaluation.testset import held_out_set
from acg_core.interfaces import Learner
from acg_core.session.jobs import Jobs
from acg_core.storage.directory import RunDirectory
from acg_core.testing.kit import Project, config, error_line

BOX = {
    "kind": "box",
    "initial": {"x": 0.0, "y": 0.0},
    "target": {"x": 2.0, "y": 2.0},
    "high": {"x": 3.0},
    "n": 3,
}
BOX_NO_GRID = {**BOX, "n": None}


def _data(space: dict[str, Any] | None = None, **evaluation: Any) -> dict[str, Any]:
    over: dict[str, Any] = {"evaluation": evaluation} if evaluation else {}
    if space is not None:
        over["space"] = space
    data = config("toy", **over)
    if space is not None:  # replace the preset's space, not merge into it
        data["space"] = {k: v for k, v in space.items() if v is not None}
    return data


def _parsed(space: dict[str, Any] | None = None, **evaluation: Any) -> Any:
    return parse_config(_data(space, **evaluation), path="ev.toml")


# -- parsing and refusals ---------------------------------------------------------------------
def test_the_table_is_read_with_its_defaults() -> None:
    assert _parsed().evaluation is None
    assert _parsed(tasks="grid").evaluation == EvaluationConfig("grid", 0, 0)
    assert _parsed(BOX, tasks=7, every=500, seed=3).evaluation == EvaluationConfig(7, 500, 3)


@pytest.mark.parametrize(
    ("space", "table", "key", "words"),
    [
        (None, {"every": 5}, "evaluation.tasks", "is required"),
        (None, {"tasks": "all"}, "evaluation.tasks = 'all'", "must be 'grid' or an integer"),
        (None, {"tasks": True}, "evaluation.tasks = True", "must be 'grid' or an integer"),
        (BOX, {"tasks": 0}, "evaluation.tasks = 0", "must be from 1 to 10000"),
        (BOX, {"tasks": 10001}, "evaluation.tasks = 10001", "must be from 1 to 10000"),
        (BOX, {"tasks": 2.5}, "evaluation.tasks = 2.5", "must be 'grid' or an integer"),
        (None, {"tasks": 4}, "evaluation.tasks = 4", "draws points from a box"),
        (BOX_NO_GRID, {"tasks": "grid"}, "evaluation.tasks = 'grid'", "a box without a grid"),
        (None, {"tasks": "grid", "every": -1}, "evaluation.every = -1", "must be >= 0"),
        (None, {"tasks": "grid", "every": 1.5}, "evaluation.every = 1.5", "must be an integer"),
        (None, {"tasks": "grid", "seed": -2}, "evaluation.seed = -2", "must be >= 0"),
        (None, {"tasks": "grid", "seed": 2**32}, "evaluation.seed = 4294967296", "<="),
        (None, {"tasks": "grid", "cadence": 1}, "evaluation.cadence = 1", "unknown key"),
    ],
)
def test_bad_values_are_refused_naming_the_key(
    space: dict[str, Any] | None, table: dict[str, Any], key: str, words: str
) -> None:
    with pytest.raises(ConfigError) as caught:
        _parsed(space, **table)
    message = str(caught.value)
    assert message.startswith(f"ev.toml: {key}:"), message
    assert words in message and "accepted:" in message


def test_a_table_that_is_not_a_table_is_refused() -> None:
    data = config("toy")
    data["evaluation"] = 3
    with pytest.raises(ConfigError, match=r"evaluation = 3: must be a table"):
        parse_config(data, path="ev.toml")


def test_refusals_through_config_check_are_one_line_exit_2(tmp_path: Path) -> None:
    project = Project(tmp_path, "toy", evaluation={"tasks": 4})
    line = error_line(project.acg("config", "check", "CONFIG"))
    assert "evaluation.tasks = 4: draws points from a box, but the space is a grid" in line
    assert str(project.config) in line


class _NoCheckpoints(ToyLearner):
    """The toy learner without its checkpoints."""

    checkpoints = False


class _NoEvaluate(ToyLearner):
    """The toy learner without evaluate()."""

    evaluate = Learner.evaluate  # type: ignore[assignment]


def test_a_learner_that_cannot_serve_the_table_is_refused() -> None:
    grid = EvaluationConfig("grid", 100, 0)
    with pytest.raises(ConfigError) as caught:
        check_evaluation(
            grid, _NoCheckpoints(), file="ev.toml", learner_name="mine", checkpointing=["toy"]
        )
    assert "evaluation.every = 100: learner 'mine' saves no checkpoints" in str(caught.value)
    assert "toy" in str(caught.value)
    check_evaluation(  # final policies only: no checkpoints needed
        dataclasses.replace(grid, every=0), _NoCheckpoints(), file="ev.toml", learner_name="mine"
    )
    with pytest.raises(ConfigError, match=r"evaluation.tasks = 'grid': .* cannot evaluate"):
        check_evaluation(grid, _NoEvaluate(), file="ev.toml", learner_name="mine")
    check_evaluation(None, _NoEvaluate(), file="ev.toml", learner_name="mine")


def test_every_with_a_learner_without_checkpoints_is_refused_by_config_check(
    tmp_path: Path,
) -> None:
    """batched-ddpg keeps Learner.checkpoints false: every > 0 is refused, naming the key, the
    value and the learners that checkpoint (the installed ones)."""
    project = Project(
        tmp_path,
        "toy",
        learner={**{k: None for k in config("toy")["learner"]}, "name": "batched-ddpg"},
        evaluation={"tasks": "grid", "every": 500},
    )
    line = error_line(project.acg("config", "check", "CONFIG"))
    assert "evaluation.every = 500: learner 'batched-ddpg' saves no checkpoints" in line
    assert "a learner that checkpoints:" in line and "toy" in line


def test_the_fingerprint_and_the_record_do_not_change() -> None:
    without, with_it = _parsed(), _parsed(tasks="grid", every=100)
    assert with_it.fingerprint() == without.fingerprint()
    assert with_it.to_dict() == without.to_dict()


# -- the test set ------------------------------------------------------------------------------
def test_the_grid_is_the_spaces_grid_in_order(toy_manager: Any) -> None:
    for space in (None, BOX):
        cfg = _parsed(space, tasks="grid")
        comps = build_components(cfg, toy_manager)
        test_set = held_out_set(cfg.evaluation, comps.space)
        assert test_set.tasks == comps.space.grid and not test_set.sampled
    assert len(test_set) == 9


def test_sampled_tasks_are_distinct_points_of_the_box(toy_manager: Any) -> None:
    cfg = _parsed(BOX, tasks=40, seed=5)
    space = build_components(cfg, toy_manager).space
    test_set = held_out_set(cfg.evaluation, space)
    assert len(test_set) == 40 and len(set(test_set.tasks)) == 40 and test_set.sampled
    assert all(space.contains(t) for t in test_set.tasks)
    xs = [t["x"] for t in test_set.tasks]
    assert max(xs) > 2.0  # the box's own bounds (x up to 3), not initial..target
    assert test_set.describe().startswith("40 tasks, sampled from the box (seed 5): ")


def test_sampled_tasks_are_reproducible_and_the_same_for_every_run_seed(
    toy_manager: Any,
) -> None:
    def tasks(run_seed: int, seed: int) -> tuple[Any, ...]:
        cfg = _parsed(BOX, tasks=6, seed=seed).with_overrides(seed=run_seed)
        return held_out_set(cfg.evaluation, build_components(cfg, toy_manager).space).tasks

    assert tasks(0, 1) == tasks(0, 1) == tasks(17, 1)
    assert tasks(0, 1) != tasks(0, 2)


def test_config_check_prints_the_test_set(tmp_path: Path) -> None:
    project = Project(tmp_path, "toy", space=BOX, evaluation={"tasks": 5, "every": 300})
    done = project.acg("config", "check", "CONFIG")
    assert done.exit_code == 0, done.output
    line = next(x for x in done.output.splitlines() if "held-out test set" in x)
    assert "5 tasks, sampled from the box (seed 0): " in line
    assert "(checkpoints every 300 timesteps)" in line
    done = Project(tmp_path / "g", "toy", evaluation={"tasks": "grid"}).acg(
        "config", "check", "CONFIG"
    )
    assert "held-out test set: 25 tasks, the grid: 0-0, 0-1, 0-2, 0-3, … (final policies" in (
        done.output
    )
    plain = Project(tmp_path / "p", "toy").acg("config", "check", "CONFIG")
    assert "held-out" not in plain.output


# -- checkpoint_every on the specs -------------------------------------------------------------
def test_checkpoints_are_asked_of_the_one_attempt_methods_only(
    tmp_path: Path, toy_manager: Any
) -> None:
    def jobs(**evaluation: Any) -> Jobs:
        data = _data(None, **evaluation)
        data["curricula"] = {"uniform": {}}
        data["study"] = {"methods": ["plan", "scratch", "uniform"]}
        comps = build_components(parse_config(data, path="ev.toml"), toy_manager)
        return Jobs(comps, RunDirectory(tmp_path))

    with_it, without = jobs(tasks="grid", every=250), jobs()
    space = with_it.c.space
    a0 = with_it.attempt("initial", 0, space.initial, None, 100)
    assert with_it.attempt("scratch", 0, space.target, None, 100).spec.checkpoint_every == 250
    assert with_it.attempt("scratch", 0, space.initial, None, 100).spec.checkpoint_every == 0
    assert a0.spec.checkpoint_every == 0
    assert with_it.curriculum("uniform").spec.checkpoint_every == 250
    assert without.attempt("scratch", 0, space.target, None, 100).spec.checkpoint_every == 0
    assert without.curriculum("uniform").spec.checkpoint_every == 0
    final_only = jobs(tasks="grid")
    assert final_only.curriculum("uniform").spec.checkpoint_every == 0
