"""The curriculum kind's core parts on their own: the helpers of ``acg_core.curricula``, the
task-switching environment's edges (spaces, pickling, what a curriculum is told), the engine's
curriculum runner (seed, budget, accounting, failures, unknown methods) and the configuration's
one-line errors through ``acg config check`` (docs/curricula.md)."""

from __future__ import annotations

import pickle
import sqlite3
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from acg_strategies.curricula import FixedSequence, Uniform
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.config.loader import parse_config
from acg_core.curricula import check_labels, progress, stages
from acg_core.envs.curriculum import CurriculumEnvFactory, CurriculumError
from acg_core.errors import ConfigError, OptionError
from acg_core.interfaces import EnvFactory, Episode, EpisodeCurriculum, Simulator
from acg_core.plugin import impl
from acg_core.seeding import derive_seed
from acg_core.session.run import run_method
from acg_core.testing.curriculum_checks import curriculum_setup
from acg_core.testing.envs import PointMassEnv
from acg_core.testing.kit import toy_config

from ..study.helpers import write_config


# -- acg_core.curricula ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("ret", "threshold", "expected"),
    [
        (50.0, 100.0, 0.5),
        (100.0, 100.0, 1.0),
        (250.0, 100.0, 1.0),
        (-30.0, 100.0, 0.0),
        (-5.0, -10.0, 1.0),  # above a negative threshold: solved
        (-20.0, -10.0, 0.0),  # below a threshold that is not positive: no share of it
        (0.0, 0.0, 1.0),
    ],
)
def test_progress_is_the_share_of_the_threshold_in_0_1(ret, threshold, expected):
    assert progress(ret, threshold) == pytest.approx(expected)


@pytest.mark.parametrize("bad", ["0-0", [], [1, 2], ("0-0", 3), {"0-0": 1}])
def test_check_labels_refuses_anything_but_a_list_of_labels(bad):
    with pytest.raises(OptionError) as err:
        check_labels(bad)
    assert err.value.key == "tasks"


def test_check_labels_and_stages():
    space = curriculum_setup().space
    assert check_labels(None) is None and check_labels(["0-0", "3-3"]) == ("0-0", "3-3")
    assert stages(space, None) == space.outward()
    assert [t.label for t in stages(space, ("1-2", "0-0", "3-3"))] == ["1-2", "0-0", "3-3"]
    for labels in (("0-0", "9-9", "3-3"), ("3-3", "0-0")):
        with pytest.raises(OptionError, match="end with the target") as err:
            stages(space, labels)
        assert err.value.key == "tasks"


def test_outward_orders_by_distance_from_the_initial_task_with_the_target_last():
    space = curriculum_setup().space
    order = [t.label for t in space.outward()]
    assert order[:3] == ["0-0", "0-1", "1-0"]  # ties in the space's order
    assert order[-1] == "3-3" and order[-2] in ("2-3", "3-2") and len(set(order)) == 16


# -- the task-switching environment ---------------------------------------------------------------
class _WideSimulator(Simulator):
    """Point masses whose observation has ``extra`` more entries (other spaces per task)."""

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> Any:
        env = PointMassEnv(mass=1.0, max_steps=10)
        extra = int(physics.get("extra", 0))
        if extra:
            low = np.full(2 + extra, -np.inf, dtype=np.float32)
            env = gymnasium.wrappers.TransformObservation(
                env,
                lambda o: np.concatenate([o, np.zeros(extra, np.float32)]),
                gymnasium.spaces.Box(low, -low, dtype=np.float32),
            )
        return env


def _recipe(curriculum: EpisodeCurriculum, extra: dict[str, int] | None = None, seed: int = 0):
    space = curriculum_setup().space
    factories = tuple(
        EnvFactory(_WideSimulator(), t, {"extra": (extra or {}).get(t.label, 0)}, "wide")
        for t in space.tasks
    )
    return CurriculumEnvFactory.of(
        "m", curriculum, factories, space, threshold=100.0, seed=seed, learner="toy"
    )


def test_a_task_with_other_spaces_is_refused_naming_both_tasks():
    env = _recipe(FixedSequence(tasks=["1-1", "3-3"]), extra={"1-1": 1})()
    try:
        with pytest.raises(
            CurriculumError, match=r"task 1-1's environment has other spaces than 0-0"
        ):
            env.reset()
    finally:
        env.close()


def test_step_before_reset_and_an_incomplete_recipe_are_errors():
    env = _recipe(Uniform())()
    with pytest.raises(CurriculumError, match="before reset"):
        env.step(env.action_space.sample())
    env.close()
    with pytest.raises(CurriculumError, match="incomplete recipe"):
        CurriculumEnvFactory(_WideSimulator(), curriculum_setup().space.target, {}, method="m")()


def _rollout(env, steps=200) -> list[str]:
    env.action_space.seed(1)
    seen = [env.reset()[1]["acg_task"]]
    for _ in range(steps):
        *_, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            seen.append(env.reset()[1]["acg_task"])
    return seen


def test_the_recipe_pickles_to_a_worker_and_rolls_out_the_same():
    recipe = _recipe(Uniform(), seed=3)
    copy = pickle.loads(pickle.dumps(recipe))
    a, b = recipe(), copy()
    try:
        assert _rollout(a) == _rollout(b)
        assert len(set(_rollout(a))) > 5
    finally:
        a.close()
        b.close()
    assert copy.task == curriculum_setup().space.target  # judged on the target


class _Quiet(Uniform):
    """Uniform that fails loudly if told steps or values it did not ask for."""

    def step(self, task, observation, reward, done):  # type: ignore[override]
        raise AssertionError("step() without step_updates")

    def update(self, episode: Episode) -> None:
        self.heard = [*getattr(self, "heard", []), episode]


def test_a_curriculum_is_told_only_what_it_asked_for():
    env = _recipe(_Quiet())()
    try:
        env.accept_values(lambda obs: [0.0])  # needs_values is False: use_values not called
        _rollout(env, steps=40)
        assert len(env.curriculum.heard) == 4  # 10-step episodes
        assert env.curriculum_info()["curriculum"]["episodes"] == {
            e.task.label: sum(1 for h in env.curriculum.heard if h.task == e.task)
            for e in env.curriculum.heard
        }
    finally:
        env.close()


def test_each_task_environment_is_seeded_once_from_the_attempt_seed():
    seeds: list[int | None] = []

    class Spy(PointMassEnv):
        def reset(self, *, seed=None, options=None):
            seeds.append(seed)
            return super().reset(seed=seed, options=options)

    class SpySimulator(Simulator):
        def make_env(self, physics, *, render_mode=None):
            return Spy(mass=1.0, max_steps=10)

    space = curriculum_setup().space
    factories = tuple(EnvFactory(SpySimulator(), t, {}, "spy") for t in space.tasks)
    recipe = CurriculumEnvFactory.of(
        "m", FixedSequence(tasks=["3-3"]), factories, space, threshold=1.0, seed=9
    )
    env = recipe()
    try:
        _rollout(env, steps=30)
    finally:
        env.close()
    first, target = derive_seed(9, 0, "env:0-0"), derive_seed(9, 0, "env:3-3")
    assert seeds[:3] == [first, target, None] and set(seeds[3:]) == {None}


# -- the engine's runner ---------------------------------------------------------------------------
def _toy(**extra: Any) -> dict[str, Any]:
    data = toy_config({"x": 0.0, "y": 0.0}, {"x": 2.0, "y": 2.0}, run={"scratch_budget": 5000})
    data.update(extra)
    return data


def test_the_curriculum_attempt_shares_the_scratch_baselines_seed_on_the_target(
    toy_manager, tmp_path
):
    data = _toy(study={"curriculum_budget": 7000}, curricula={"u": {"name": "uniform"}})
    cfg = parse_config(data, "c.toml")
    run_method(cfg, tmp_path, "u", manager=toy_manager)
    run_method(cfg, tmp_path, "scratch", manager=toy_manager)
    with sqlite3.connect(tmp_path / "run.sqlite") as db:
        rows = dict(
            db.execute(
                "SELECT method, seed FROM attempts "
                "WHERE label = '2-2' AND method IN ('u', 'scratch')"
            ).fetchall()
        )
        budget = db.execute("SELECT budget FROM attempts WHERE method = 'u'").fetchone()[0]
    assert rows["u"] == rows["scratch"] == derive_seed(0, 0, "2-2")
    assert budget == 7000


def test_curriculum_and_unknown_methods_are_refused(toy_manager, tmp_path):
    cfg = parse_config(_toy(curricula={"u": {"name": "uniform"}}), "c.toml")
    with pytest.raises(ConfigError, match=r"study\.methods = 'zz'.*accepted: u"):
        run_method(cfg, tmp_path, "zz", manager=toy_manager)


class _Raises(Uniform):
    def sample(self):  # type: ignore[override]
        raise ValueError("no task for you")


def test_a_curriculum_that_raises_fails_the_method_naming_the_error(toy_manager, tmp_path):
    def register(register):
        register.add("raises", _Raises)

    toy_manager.register(types.SimpleNamespace(acg_register_curricula=impl(register)), "mine")
    cfg = parse_config(_toy(curricula={"r": {"name": "raises"}}), "c.toml")
    result = run_method(cfg, tmp_path, "r", manager=toy_manager)
    assert result.status == "failed"
    assert result.error is not None and "no task for you" in result.error
    assert "2-2" in result.error


@pytest.mark.slow
def test_a_solved_curriculum_method_counts_its_training_timesteps(toy_manager, tmp_path):
    cfg = parse_config(
        _toy(
            study={"curriculum_budget": 20000},
            curricula={"s": {"name": "sequence", "tasks": ["2-2"]}},
        ),
        "c.toml",
    )
    result = run_method(cfg, tmp_path, "s", manager=toy_manager)
    # only the target: the toy needs T_scratch(2-2) = 5000 steps, seen at an evaluation
    assert result.status == "solved"
    assert result.tasks[0].timesteps == result.totals.search_timesteps == 5000
    unsolved = parse_config(
        _toy(
            study={"curriculum_budget": 3000},
            curricula={"s": {"name": "sequence", "tasks": ["2-2"]}},
        ),
        "c.toml",
    )
    short = run_method(unsolved, tmp_path / "short", "s", manager=toy_manager)
    assert short.status == "unsolved" and short.totals.search_timesteps == 3000


# -- the configuration's one-line errors ---------------------------------------------------
@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (
            '[study]\nmethods = ["plan", "Bad Name"]\n',
            "study.methods = 'Bad Name': not a valid curriculum method name (accepted: lower-case",
        ),
        (
            '[study]\nmethods = ["plan", "initial"]\n',
            "study.methods = 'initial': not a valid curriculum method name",
        ),
        ('[study]\nmethods = "plan"\n', "study.methods = 'plan': must be a non-empty list"),
        (
            "[study]\nwild = 3\n",
            "study.wild = 3: unknown key (accepted: methods, curriculum_budget)",
        ),
        ("[study]\ncurriculum_budget = 1.5\n", "study.curriculum_budget = 1.5"),
        (
            '[curricula.u]\nname = "uniform"\nwild = 1\n',
            "curricula.u.wild = 1: unknown option of curriculum 'uniform' (accepted: none)",
        ),
        (
            '[curricula.s]\nname = "sequence"\nepisods = 2\n',
            "curricula.s.episods = 2: unknown option of curriculum 'sequence' (accepted: tasks, "
            "episodes)",
        ),
        (
            '[curricula.s]\nname = "sequence"\nepisodes = 0\n',
            "curricula.s.episodes = 0: must be >= 1 (accepted: an integer >= 1)",
        ),
        ('[curricula.z]\nname = "zigzag"\n', "curricula.z.name = 'zigzag'"),
    ],
)
def test_config_check_names_file_key_value_and_what_is_accepted(tmp_path, extra, expected):
    cfg = write_config(tmp_path)
    cfg.write_text(cfg.read_text() + "\n" + extra)
    res = CliRunner().invoke(app, ["config", "check", str(cfg)])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert lines[0].startswith(f"acg: error: {cfg}: "), lines[0]
    assert expected in lines[0], lines[0]


def test_config_check_accepts_curriculum_methods(tmp_path: Path):
    cfg = write_config(tmp_path)
    cfg.write_text(
        cfg.read_text() + '\n[study]\nmethods = ["plan", "s"]\n[curricula.s]\nname = "sequence"\n'
    )
    res = CliRunner().invoke(app, ["config", "check", str(cfg)])
    assert res.exit_code == 0, res.output
