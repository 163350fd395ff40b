"""The curriculum kind in the core, driven by the shipped curricula: method names, labels and
result files, the configuration's [study] / [curricula] tables, the task-switching environment
and the engine's runner (the curricula themselves: tests/strategies/test_curricula.py;
docs/curricula.md)."""

from __future__ import annotations

import json
import sqlite3
import types
from typing import Any

import pytest
from acg_strategies.curricula import Uniform

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config
from acg_core.envs.curriculum import CurriculumEnvFactory, CurriculumError
from acg_core.errors import ConfigError
from acg_core.interfaces import Episode, EpisodeCurriculum, NullContext
from acg_core.methods import check_curriculum_name, label, result_file, run_order
from acg_core.plugin import impl
from acg_core.session.run import run_method
from acg_core.storage.directory import study_fingerprint
from acg_core.testing.kit import toy_config


# -- methods ------------------------------------------------------------------------------------
def test_method_names_labels_and_files_are_decided_in_one_place():
    assert label("plan") == "curriculum (Algorithm 1)"
    assert label("dr") == "dr (episode curriculum)"
    assert result_file("plan") == "curriculum.json" and result_file("dr") == "dr.json"
    for bad in ("plan", "curriculum", "initial", "study", "Has-Caps", "1x", ""):
        assert check_curriculum_name(bad) is not None, bad
    assert check_curriculum_name("syllabus-plr") is None
    assert run_order(["b", "scratch", "a", "plan"]) == ("plan", "scratch", "b", "a")


# -- configuration -------------------------------------------------------------------------------
def _toy(**study: Any) -> dict[str, Any]:
    data = toy_config({"x": 0.0, "y": 0.0}, {"x": 2.0, "y": 2.0}, run={"scratch_budget": 5000})
    data.update(study)
    return data


def test_study_tables_add_methods_without_changing_the_fingerprint():
    plain = parse_config(_toy())
    with_curricula = parse_config(
        _toy(
            study={"methods": ["plan", "u", "s"], "curriculum_budget": 9000},
            curricula={"u": {"name": "uniform"}, "s": {"name": "sequence", "episodes": 2}},
        )
    )
    assert plain.methods == ("plan", "scratch", "direct") and plain.curricula == ()
    assert with_curricula.methods == ("plan", "u", "s")
    assert [(c.method, c.name, c.options) for c in with_curricula.curricula] == [
        ("u", "uniform", {}),
        ("s", "sequence", {"episodes": 2}),
    ]
    assert with_curricula.curriculum_budget == 9000
    assert plain.curriculum_budget == 5000  # default: the scratch budget
    assert plain.fingerprint() == with_curricula.fingerprint()
    assert study_fingerprint(plain.to_dict()) == study_fingerprint(with_curricula.to_dict())


def test_curricula_tables_alone_are_methods_after_the_three():
    cfg = parse_config(_toy(curricula={"uniform": {}}))
    assert cfg.methods == ("plan", "scratch", "direct", "uniform")
    assert cfg.curriculum("uniform").name == "uniform"


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ({"study": {"methods": []}}, "study.methods"),
        ({"study": {"methods": ["plan", "plan"]}}, "study.methods"),
        ({"study": {"methods": ["Bad Name"]}}, "study.methods"),
        ({"study": {"wild": 1}}, "study.wild"),
        ({"study": {"curriculum_budget": -1}}, "study.curriculum_budget"),
        ({"study": {"methods": ["plan"]}, "curricula": {"u": {}}}, "curricula.u"),
        ({"curricula": {"u": 3}}, "curricula.u"),
        ({"curricula": {"u": {"name": ""}}}, "curricula.u.name"),
        ({"curriculum": {"name": "uniform"}}, "curriculum"),
    ],
)
def test_bad_study_tables_name_the_key(extra, key):
    with pytest.raises(ConfigError) as err:
        parse_config(_toy(**extra), path="c.toml")
    assert err.value.key == key


def test_a_curriculum_plugin_that_rejects_its_options_is_named(toy_manager):
    cfg = parse_config(_toy(curricula={"s": {"name": "sequence", "tasks": ["9-9", "2-2"]}}), "c")
    with pytest.raises(ConfigError, match=r"curricula\.s\.tasks"):
        build_components(cfg, toy_manager)
    cfg = parse_config(_toy(curricula={"s": {"name": "nope"}}), "c")
    with pytest.raises(ConfigError, match=r"curricula\.s\.name = 'nope'.*available: sequence"):
        build_components(cfg, toy_manager)


# -- the task-switching environment --------------------------------------------------------------
class _Recorder(Uniform):
    """Uniform, recording what it hears."""

    step_updates = True

    def __init__(self) -> None:
        super().__init__()
        self.heard: list[Episode] = []
        self.steps = 0

    def update(self, episode: Episode) -> None:
        self.heard.append(episode)

    def step(self, task, observation, reward, done) -> None:
        self.steps += 1


def _recipe(curriculum: EpisodeCurriculum, toy_manager, seed: int = 5) -> CurriculumEnvFactory:
    comps = build_components(parse_config(_toy()), toy_manager)
    space = comps.space
    return CurriculumEnvFactory.of(
        "rec",
        curriculum,
        tuple(comps.env_factory(t) for t in space.tasks),
        space,
        threshold=100.0,
        seed=seed,
        learner="toy",
    )


def _roll(env, steps: int) -> list[tuple[str, float]]:
    env.action_space.seed(0)
    out = []
    _, info = env.reset()
    for _ in range(steps):
        _, r, term, trunc, info = env.step(env.action_space.sample())
        out.append((info["acg_task"], float(r)))
        if term or trunc:
            env.reset()
    return out


def test_the_environment_asks_on_reset_and_reports_each_episode(toy_manager):
    recipe = _recipe(_Recorder(), toy_manager)
    env = recipe()
    try:
        rolled = _roll(env, 1000)  # toy episodes are 100 steps
        curriculum = env.curriculum
        assert len(curriculum.heard) == 10 and curriculum.steps == 1000
        for k, episode in enumerate(curriculum.heard):
            chunk = rolled[100 * k : 100 * (k + 1)]
            assert {t for t, _ in chunk} == {episode.task.label}
            assert episode.length == 100
            assert episode.episode_return == pytest.approx(sum(r for _, r in chunk))
        assert sum(env.trained.values()) == 1000
        assert env.curriculum_info()["curriculum"]["episodes"] == {
            e: n for e, n in env.episodes.items()
        }
        assert len(env._envs) == len({e.task for e in curriculum.heard} | {recipe.tasks[0].task})
    finally:
        env.close()
    assert recipe.curriculum.heard == []  # each environment starts its own copy
    again = recipe()
    try:
        assert _roll(again, 1000) == rolled  # the same seed: the same tasks and rewards
    finally:
        again.close()
    other = _recipe(_Recorder(), toy_manager, seed=6)()
    try:
        assert _roll(other, 1000) != rolled
    finally:
        other.close()


class _Broken(Uniform):
    """Chooses a task outside the space."""

    def sample(self):  # type: ignore[override]
        from acg_core.task import Task

        return Task.of({"a": 9.0, "b": 1.0})


def test_the_environment_refuses_a_task_outside_the_space(toy_manager):
    env = _recipe(_Broken(), toy_manager)()
    with pytest.raises(CurriculumError, match="not a task of the space"):
        env.reset()
    env.close()


class _NeedsValues(Uniform):
    needs_values = True

    def use_values(self, values) -> None:
        self.values = values


def test_values_are_handed_over_and_required(toy_manager):
    env = _recipe(_NeedsValues(), toy_manager)()
    with pytest.raises(CurriculumError, match=r"needs value estimates and learner 'toy'"):
        env.reset()
    env.accept_values(lambda obs: [0.0])
    env.reset()
    assert env.curriculum.values([[0.0, 0.0]]) == [0.0]
    env.close()


# -- the runner ---------------------------------------------------------------------------------
def test_the_runner_refuses_a_learner_that_cannot_evaluate_apart(toy_manager, tmp_path):
    from acg_toy import ToyLearner

    class Plain(ToyLearner):
        separate_evaluation = False

    def register(register):
        register.add("plain", Plain)

    toy_manager.register(types.SimpleNamespace(acg_register_learners=impl(register)), "mine")
    data = _toy(curricula={"u": {"name": "uniform"}})
    data["learner"] = {"name": "plain"}
    cfg = parse_config(data, "c.toml")
    with pytest.raises(ConfigError, match=r"learner\.name = 'plain'.*separate environment"):
        run_method(cfg, tmp_path / "run", "u", manager=toy_manager)


@pytest.mark.slow
def test_the_runner_trains_on_the_switching_env_and_evaluates_on_the_target(toy_manager, tmp_path):
    seen: dict[str, Any] = {}

    from acg_toy import ToyLearner

    class Spy(ToyLearner):
        def learn(self, spec, make_env, context):
            seen["spec"], seen["make_env"] = spec, make_env
            return super().learn(spec, make_env, context)

    def register(register):
        register.add("spy", Spy)

    toy_manager.register(types.SimpleNamespace(acg_register_learners=impl(register)), "mine")
    data = _toy(study={"curriculum_budget": 4000}, curricula={"u": {"name": "uniform"}})
    data["learner"] = {"name": "spy"}
    cfg = parse_config(data, "c.toml")
    result = run_method(cfg, tmp_path / "run", "u", manager=toy_manager)
    spec, make_env = seen["spec"], seen["make_env"]
    assert isinstance(make_env, CurriculumEnvFactory) and make_env.method == "u"
    assert spec.eval_env is not None and spec.eval_env.task == spec.task
    assert spec.task.label == "2-2" and spec.budget == 4000 and spec.prior_policy is None
    assert result.method == "u" and len(result.tasks) == 1
    row = result.tasks[0]
    assert result.totals.search_timesteps == row.timesteps <= 4000
    assert (tmp_path / "run" / "u.json").exists()
    # resumed: the stored attempt is the result, nothing trains
    seen.clear()
    again = run_method(cfg, tmp_path / "run", "u", manager=toy_manager, resume=True)
    assert "spec" not in seen and again.tasks[0].timesteps == row.timesteps


def test_a_toy_learner_under_a_curriculum_reports_its_progress(toy_manager):
    from acg_toy import ToyLearner

    recipe = _recipe(Uniform(), toy_manager)
    learner = ToyLearner()
    spec_target = recipe.space.target
    from acg_core.interfaces import AttemptSpec

    ctx = NullContext()
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        spec = AttemptSpec(spec_target, 3000, 1, 100.0, f"{d}/p", eval_env=recipe.tasks[-1])
        out = learner.learn(spec, recipe, ctx)
    assert out.timesteps == (ctx.reports[-1][0])
    assert sum(out.info["curriculum"]["trained"].values()) == out.timesteps


@pytest.mark.slow
def test_a_third_party_curriculum_is_a_method(toy_manager, tmp_path):
    class Always(Uniform):
        """Always the target."""

        def sample(self):  # type: ignore[override]
            return self._tasks[-1]

    def register(register):
        register.add("always", Always)

    toy_manager.register(types.SimpleNamespace(acg_register_curricula=impl(register)), "mine")
    cfg = parse_config(_toy(curricula={"a": {"name": "always"}}), "c.toml")
    result = run_method(cfg, tmp_path / "run", "a", manager=toy_manager)
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        row = db.execute("SELECT info FROM attempts WHERE method = 'a'").fetchone()
    info = json.loads(row[0])
    assert set(info["curriculum"]["trained"]) == {"2-2"}
    # only the target: the toy's credit is 1 per step, so it solves at T_scratch(2-2) = 5000
    assert result.tasks[0].solved and result.tasks[0].timesteps == 5000
