"""Each workaround of :mod:`acg_syllabus._compat` against syllabus-rl 0.7 itself: the unpatched
call fails or misbehaves (so the workaround is needed), and acg's path works
(docs/curricula.md, "Syllabus 0.7's bugs")."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import gymnasium
import numpy as np
import pytest
import torch
from acg_syllabus import SyllabusLearningProgress, SyllabusPLR, SyllabusSequential, _compat

from acg_core.testing.curriculum_checks import curriculum_setup, run_episodes

curricula, task_space = _compat.import_syllabus()

OBS = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
ACT = gymnasium.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


class _ZeroRates:
    def evaluate_agent(self, num_episodes=1, verbose=False):
        rates = torch.zeros(4)
        return None, rates, rates, None


class _ZeroValues:
    def get_value(self, state, recurrent_state=None, done=None):
        return torch.zeros(len(state), 1), None, {}


def _plr(space, schedule="fixed"):
    return curricula.PrioritizedLevelReplay(
        space,
        OBS,
        task_sampler_kwargs_dict={"replay_schedule": schedule, "strategy": "value_l1"},
        action_space=ACT,
        num_steps=8,
        num_processes=1,
        evaluator=_ZeroValues(),
        suppress_usage_warnings=True,
    )


def _episodes(plr, episodes, step):
    """``episodes`` episodes of 5 steps, each on the task PLR samples, told through ``step``."""
    for _ in range(episodes):
        task = plr.sample(k=1)[0]
        for s in range(5):
            step(plr, task, np.zeros(2, np.float32), 1.0, s == 4)


def _upstream_step(plr, task, obs, reward, done):
    plr.update_on_step(task, obs, reward, done, False, {}, 0.0, env_id=0)


def test_learning_progress_fails_on_its_first_sample_under_numpy_2():
    assert int(np.__version__.split(".")[0]) >= 2
    lp = curricula.LearningProgress(
        _ZeroRates(), task_space.DiscreteTaskSpace(4), eval_interval_steps=10
    )
    with pytest.raises(ValueError, match="could not be broadcast"):
        lp.sample(k=1)  # Curriculum.sample: `task_dist != []` on a numpy array
    # the adapter draws from the distribution itself
    chosen = run_episodes(SyllabusLearningProgress(), episodes=20)
    assert len(chosen) == 20 and set(chosen) <= set(curriculum_setup().tasks)


def test_plr_proportionate_raises_once_every_task_is_seen_and_fixed_does_not():
    np.random.seed(0)
    plr = _plr(task_space.DiscreteTaskSpace(4), "proportionate")
    with pytest.raises(AttributeError, match="evaluator"):
        _episodes(plr, 200, _compat.plr_step)
    assert plr._task_sampler._proportion_filled == 1.0  # it raised after all four were seen
    np.random.seed(0)
    fixed = _plr(task_space.DiscreteTaskSpace(4), "fixed")
    _episodes(fixed, 200, _compat.plr_step)
    assert SyllabusPLR().replay_schedule == "fixed"


def test_plr_needs_integer_task_labels():
    with pytest.raises(ValueError, match="invalid literal for int"):
        _plr(task_space.DiscreteTaskSpace(2, ["0-0", "1-1"]))
    # the adapters choose among task indices and translate them to acg's labelled tasks
    plr = SyllabusPLR(num_steps=16)
    chosen = run_episodes(plr, episodes=30)
    assert list(plr._c.tasks) == list(range(16))
    assert {t.label for t in chosen} <= {t.label for t in curriculum_setup().tasks}


def test_plr_update_on_step_drops_the_task():
    np.random.seed(0)
    plr = _plr(task_space.DiscreteTaskSpace(4))
    _episodes(plr, 100, _upstream_step)
    sampler = plr._task_sampler
    assert sampler._proportion_filled == 0.25  # every rollout scored as task 0
    assert list(np.nonzero(sampler.task_scores)[0]) == [0]
    np.random.seed(0)
    patched = _plr(task_space.DiscreteTaskSpace(4))
    _episodes(patched, 100, _compat.plr_step)
    assert patched._task_sampler._proportion_filled == 1.0
    assert np.count_nonzero(patched._task_sampler.task_scores) == 4


def test_task_wrapper_takes_a_reset_seed_for_a_task(toy_manager):
    from syllabus.core import TaskWrapper

    wrapped = TaskWrapper(gymnasium.make("CartPole-v1"))
    wrapped.reset(seed=7)  # what SB3's vectorised environments do at the start
    assert wrapped.task == 7
    # acg's training environment (not a TaskWrapper) ignores the seed's value as a task: the
    # curriculum's choice stands
    from acg_strategies.curricula import FixedSequence

    from acg_core.config.components import build_components
    from acg_core.config.loader import parse_config
    from acg_core.envs.curriculum import CurriculumEnvFactory
    from acg_core.testing.kit import toy_config

    comps = build_components(
        parse_config(toy_config({"x": 0.0, "y": 0.0}, {"x": 2.0, "y": 2.0})), toy_manager
    )
    recipe = CurriculumEnvFactory.of(
        "seq",
        FixedSequence(tasks=["1-1", "2-2"]),
        tuple(comps.env_factory(t) for t in comps.space.tasks),
        comps.space,
        threshold=100.0,
        seed=0,
    )
    env = recipe()
    try:
        for seed in (0, 7, 8):
            _, info = env.reset(seed=seed)
            assert info["acg_task"] == "1-1"
    finally:
        env.close()


def test_simulated_annealing_overshoots_its_box():
    box = gymnasium.spaces.Box(np.float32(0.1), np.float32(0.4), shape=(1,), dtype=np.float32)
    annealing = curricula.SimulatedAnnealing(
        task_space.BoxTaskSpace(box), start_values=[0.1], end_values=[0.4], total_steps=[3]
    )
    annealing.update_on_episode(0.0, 10, None, 0.0)
    value = annealing.sample()[0]
    assert value[0] > box.high[0]  # 0.4000000134 > float32(0.4): outside the task space
    # acg adapts no continuous curriculum: every adapter's task is a grid task of the space
    tasks = set(curriculum_setup().tasks)
    for adapter in (SyllabusSequential(), SyllabusLearningProgress(), SyllabusPLR(num_steps=16)):
        assert set(run_episodes(adapter, episodes=40)) <= tasks


@pytest.mark.slow
def test_importing_syllabus_curricula_makes_numpy_raise_and_import_syllabus_restores_it():
    probe = textwrap.dedent(
        """
        import numpy as np
        before = np.geterr()
        import syllabus.curricula
        raised = np.geterr()
        np.seterr(**before)
        from acg_syllabus import _compat
        import importlib, sys
        for name in [m for m in sys.modules if m.startswith("syllabus")]:
            del sys.modules[name]
        _compat.import_syllabus()
        print(raised["over"], np.geterr()["over"], np.geterr() == before)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=300
    )
    assert out.stdout.split() == ["raise", "warn", "True"]


def test_sequential_curriculum_prints_on_every_sample_and_the_adapter_is_quiet(capsys):
    upstream = curricula.SequentialCurriculum(
        [0, 1], ["steps>=10"], task_space.DiscreteTaskSpace(2)
    )
    upstream.sample(k=1)
    assert capsys.readouterr().out.strip()
    run_episodes(SyllabusSequential(episodes=2), episodes=30)
    assert capsys.readouterr().out == ""


@pytest.mark.slow
@pytest.mark.parametrize(
    ("code", "leaks"),
    [
        ("import syllabus.curricula", True),
        (
            "from acg_syllabus import _compat; _compat.import_syllabus(); "
            "_compat.import_syllabus()",
            False,
        ),
    ],
    ids=["upstream", "import_syllabus"],
)
def test_importing_syllabus_leaks_a_shared_memory_block_unless_released(code, leaks):
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert ("leaked shared_memory" in out.stderr) == leaks, out.stderr
