"""The four Syllabus adapters (and acg's own ``uniform`` and ``sequence``) against the
curriculum contract, through ``acg plugins check``, and on their own rules: seeded, the task
indices translated, the options checked (docs/curricula.md)."""

from __future__ import annotations

import json
from collections import Counter

import pytest
from acg_strategies.curricula import FixedSequence, Uniform
from acg_syllabus import (
    SyllabusDomainRandomization,
    SyllabusLearningProgress,
    SyllabusPLR,
    SyllabusSequential,
    _compat,
)
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.errors import OptionError, PluginError
from acg_core.interfaces import Episode, EpisodeCurriculum
from acg_core.testing import CurriculumContract
from acg_core.testing.curriculum_checks import CURRICULUM_CHECKS, curriculum_setup, run_episodes


class TestDomainRandomizationContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return SyllabusDomainRandomization()


class TestSequentialContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return SyllabusSequential(episodes=2)


class TestPLRContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return SyllabusPLR(num_steps=16)


class TestLearningProgressContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return SyllabusLearningProgress(eval_interval_steps=50)


class TestUniformContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return Uniform()


class TestSequenceContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return FixedSequence(episodes=2)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    ["syllabus-dr", "syllabus-sequential", "syllabus-plr", "syllabus-lp", "uniform", "sequence"],
)
def test_plugins_check_runs_the_contract_on_each_curriculum(name):
    result = CliRunner().invoke(app, ["plugins", "check", name])
    assert result.exit_code == 0, result.output
    assert f"curriculum '{name}'" in result.output
    for check in CURRICULUM_CHECKS:
        assert f"ok   {check.__name__}" in result.output, result.output
    assert "all checks passed" in result.output


def test_plugins_list_names_the_adapters():
    result = CliRunner().invoke(app, ["plugins", "list", "--json"])
    assert result.exit_code == 0
    listed = {
        c["name"]: c["plugin"]
        for c in json.loads(result.output)["components"]
        if c["kind"] == "curriculum"
    }
    assert listed == {
        "syllabus-dr": "syllabus",
        "syllabus-sequential": "syllabus",
        "syllabus-plr": "syllabus",
        "syllabus-lp": "syllabus",
        "uniform": "strategies",
        "sequence": "strategies",
        "alp-gmm": "teachers",
        "currot": "teachers",
        "gradient": "teachers",
        "spdl": "teachers",
    }


@pytest.mark.parametrize(
    "make",
    [
        SyllabusDomainRandomization,
        lambda: SyllabusPLR(num_steps=16),
        SyllabusLearningProgress,
    ],
    ids=["dr", "plr", "lp"],
)
def test_the_same_seed_gives_the_same_tasks_and_another_seed_others(make):
    first = run_episodes(make(), episodes=150, seed=11)
    assert first == run_episodes(make(), episodes=150, seed=11)
    assert first != run_episodes(make(), episodes=150, seed=12)
    assert len(set(first)) > 8  # not stuck on one task


def test_domain_randomization_covers_the_grid_evenly():
    counts = Counter(run_episodes(SyllabusDomainRandomization(), episodes=1600, seed=1))
    assert len(counts) == 16
    assert max(counts.values()) < 2 * min(counts.values())


def test_sequential_follows_its_stages_gated_by_the_threshold():
    setup = curriculum_setup()
    seq = SyllabusSequential(tasks=["0-0", "1-1", "3-3"], episodes=2)
    seq.start(setup)
    by = setup.space.by_label
    assert seq.sample() == by("0-0")
    seq.update(Episode(by("0-0"), 100.0, 10))
    assert seq.sample() == by("0-0")  # one episode: not a full window
    seq.update(Episode(by("0-0"), 90.0, 10))
    assert seq.sample() == by("0-0")  # mean 95 < 100
    seq.update(Episode(by("0-0"), 100.0, 10))
    seq.update(Episode(by("0-0"), 100.0, 10))
    assert seq.sample() == by("1-1") and seq.summary() == {"stage": 1, "stages": 3}
    seq.update(Episode(by("0-0"), 500.0, 10))  # another task's episode does not count
    seq.update(Episode(by("1-1"), 100.0, 10))
    assert seq.sample() == by("1-1")
    seq.update(Episode(by("1-1"), 100.0, 10))
    assert seq.sample() == by("3-3")
    for _ in range(5):
        seq.update(Episode(by("3-3"), 100.0, 10))
    assert seq.sample() == by("3-3") and seq.summary()["stage"] == 2


def test_sequential_checks_its_labels_against_the_space():
    with pytest.raises(OptionError, match="end with the target"):
        SyllabusSequential(tasks=["0-0", "1-1"]).check(curriculum_setup().space)
    with pytest.raises(OptionError) as err:
        SyllabusSequential(tasks="0-0")
    assert err.value.key == "tasks"


def test_plr_replays_the_tasks_it_scores_highest():
    plr = SyllabusPLR(num_steps=16)
    chosen = run_episodes(plr, episodes=400, seed=0)
    sampler = plr._c._task_sampler
    assert sampler._proportion_filled == 1.0  # every task scored, under its own index
    scores = sampler.task_scores
    late = Counter(chosen[200:])
    top = max(range(16), key=lambda i: scores[i])
    bottom = min(range(16), key=lambda i: scores[i])
    tasks = curriculum_setup().tasks
    assert late[tasks[top]] > late[tasks[bottom]]


def test_plr_needs_values_and_a_learner_without_them_is_refused():
    plr = SyllabusPLR(num_steps=16)
    assert plr.needs_values and plr.step_updates
    from syllabus.utils import UsageError

    # the task-switching environment refuses this before the first episode (tests/session); here
    # the adapter's own guard fires when PLR first asks for values
    with pytest.raises(UsageError) as err:
        run_episodes(plr, episodes=20, values=None)
    assert "no value estimates" in str(err.value.__cause__)


def test_learning_progress_rates_come_from_training_episodes():
    lp = SyllabusLearningProgress(episodes=2)
    setup = curriculum_setup()
    lp.start(setup)
    by = setup.space.by_label
    assert lp.rates() == [0.0] * 16
    lp.update(Episode(by("1-1"), 50.0, 10))
    lp.update(Episode(by("1-1"), 100.0, 10))
    lp.update(Episode(by("1-1"), 150.0, 10))  # the last 2: mean 125, capped at 1
    lp.update(Episode(by("0-1"), 25.0, 10))
    rates = lp.rates()
    assert rates[setup.tasks.index(by("1-1"))] == 1.0
    assert rates[setup.tasks.index(by("0-1"))] == 0.25
    assert sum(rates) == 1.25


def test_learning_progress_keeps_to_the_tasks_of_its_first_interval():
    """Upstream's rule (documented in docs/curricula.md): once some task shows a success rate, a
    task with none has probability 0; with rates from training episodes, a task not sampled
    before the first update (here after 6 episodes of 10 steps) is never sampled."""
    chosen = run_episodes(SyllabusLearningProgress(eval_interval_steps=50), episodes=300)
    first = set(chosen[:6])
    assert set(chosen) == first and len(first) < 16


@pytest.mark.parametrize(
    ("make", "key"),
    [
        (lambda: SyllabusPLR(strategy="nope"), "strategy"),
        (lambda: SyllabusPLR(replay_schedule="sometimes"), "replay_schedule"),
        (lambda: SyllabusPLR(replay_prob=1.5), "replay_prob"),
        (lambda: SyllabusPLR(num_steps=1), "num_steps"),
        (lambda: SyllabusLearningProgress(eval_interval_steps=0), "eval_interval_steps"),
        (lambda: SyllabusLearningProgress(ema_alpha=-0.1), "ema_alpha"),
        (lambda: SyllabusSequential(episodes=0), "episodes"),
    ],
)
def test_bad_options_name_their_key(make, key):
    with pytest.raises(OptionError) as err:
        make()
    assert err.value.key == key


def test_without_syllabus_the_adapters_name_the_extra(monkeypatch):
    monkeypatch.setattr(_compat, "available", lambda: False)
    with pytest.raises(PluginError, match=r"syllabus-plr.*acg\[syllabus\]"):
        SyllabusPLR()
