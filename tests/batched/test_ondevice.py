"""The on-device path (``acg_batched.ondevice``): with the ``mjx`` simulator every step of a
batch runs inside the compiled program. A member's outcome still depends only on its spec
(alone, in a batch of 4 and in one of 16, at another lane and group: the same curve, exactly);
budgets and cancellation are per member; transfer starts from the prior, whose t = 0
evaluation is the one screening reports; the CPU path is kept for environments without a
functional form.

Compiling the program (MJX's RK4 step, vmapped, inside a loop) takes minutes on this project's
CPU; the whole module shares one compilation (one ``lanes``, one family).
"""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco.mjx")

from acg_batched import BatchedDDPGLearner, BatchedSACLearner, BatchedTD3Learner, ondevice
from acg_batched.policy import read_policy
from acg_pendulum.parametriser import PendulumParametriser
from acg_pendulum.simulators import MjxSimulator

from acg_core.errors import OptionError
from acg_core.interfaces import EnvFactory, NullContext
from acg_core.task import Task

from .helpers import TINY, curve_key, pendulum, run_batch, spec

pytestmark = pytest.mark.slow


def mjx_pendulum(l1: float = 0.3, l2: float = 0.3) -> EnvFactory:
    task = Task.of({"length1": l1, "length2": l2})
    physics = PendulumParametriser(preset="gymnasium").physics(task)
    return EnvFactory(MjxSimulator(), task, physics, "mjx")


def test_alone_and_inside_batches_of_4_and_16_give_the_same_curve(tmp_path, monkeypatch):
    monkeypatch.setattr(ondevice, "_PROGRAMS", {})  # this test's own compilations
    learner = BatchedDDPGLearner(**TINY)
    env = mjx_pendulum()
    alone = learner.learn(spec(tmp_path, "alone", seed=7, make_env=env), env, NullContext())
    assert alone.info["backend"] == "jax-on-device"
    assert len(alone.curve) == 3 and alone.timesteps == 600
    four = [spec(tmp_path, f"four-{i}", seed=s, make_env=env) for i, s in enumerate((1, 2, 7, 3))]
    # 16 members on four tasks of the family: the other lanes hold other models
    envs = [mjx_pendulum(*lengths) for lengths in ((0.3, 0.3), (0.3, 1.5), (1.5, 0.3), (1.1, 1.1))]
    sixteen_envs = [envs[i % 4] for i in range(16)]
    sixteen = [
        spec(tmp_path, f"sixteen-{i}", seed=100 + i, make_env=sixteen_envs[i]) for i in range(16)
    ]
    sixteen[8] = spec(tmp_path, "sixteen-8", seed=7, make_env=env)  # group 3, lane 1
    in_four = run_batch(learner, four, [env] * 4)
    in_sixteen = run_batch(learner, sixteen, sixteen_envs)
    assert curve_key(in_four[2]) == curve_key(alone)
    assert curve_key(in_sixteen[8]) == curve_key(alone)
    assert len({curve_key(o) for o in in_four}) == 4  # the members did differ: seeds are their own
    # one ring length and one lane count: each program this test made compiled once, for all
    # 21 members (its inputs committed to the device as its outputs are)
    made = list(ondevice._PROGRAMS.values())
    assert made and all(f._cache_size() == 1 for program in made for f in program)


def test_budgets_are_exact_per_member_and_a_cancelled_member_is_masked(tmp_path):
    class CancelAt300(NullContext):
        def cancelled(self) -> bool:
            return any(t >= 300 for t, _ in self.reports)

    learner = BatchedDDPGLearner(**TINY)
    env = mjx_pendulum()
    specs = [
        spec(tmp_path, "a", seed=1, budget=600, make_env=env),
        spec(tmp_path, "b", seed=2, budget=250, make_env=env),
        spec(tmp_path, "c", seed=3, budget=600, make_env=env),
    ]
    contexts = [NullContext(), NullContext(), CancelAt300()]
    a, b, c = run_batch(learner, specs, [env] * 3, contexts)
    assert (a.timesteps, b.timesteps) == (600, 250)
    assert [t for t, _ in b.curve] == [200, 250]  # the budget's own evaluation
    assert c.info["cancelled"] and c.timesteps == 300
    (alone,) = run_batch(learner, specs[:1], [env])
    assert curve_key(alone) == curve_key(a)  # the others' end changed nothing of a's


def test_transfer_starts_from_the_prior_and_screening_is_its_first_evaluation(tmp_path):
    learner = BatchedDDPGLearner(**TINY)
    env = mjx_pendulum()
    first = learner.learn(spec(tmp_path, "prior", seed=1, make_env=env), env, NullContext())
    target = mjx_pendulum(0.3, 1.5)
    attempt = spec(tmp_path, "next", seed=5, prior=first.policy, make_env=target)
    screened = learner.evaluate(attempt, target)
    outcome = learner.learn(attempt, target, NullContext())
    assert outcome.info["transfer"]
    assert outcome.curve[0] == (0, pytest.approx(screened.mean_return, abs=1e-4))
    assert outcome.eval_timesteps > screened.eval_timesteps  # t = 0 plus the later ones


def test_the_cpu_path_is_kept_without_a_functional_form(tmp_path):
    learner = BatchedDDPGLearner(**{**TINY, "on_device": True})
    with pytest.raises(ValueError, match="functional form"):
        learner.learn(spec(tmp_path, "cpu", seed=1), pendulum(), NullContext())
    with pytest.raises(OptionError, match="on_device"):
        BatchedDDPGLearner(on_device="yes")


def test_td3_on_device_writes_a_td3_policy_that_transfers(tmp_path):
    learner = BatchedTD3Learner(**TINY)
    env = mjx_pendulum()
    attempt = spec(tmp_path, "td3", seed=1, budget=400, make_env=env)
    first = learner.learn(attempt, env, NullContext())
    assert first.info["backend"] == "jax-on-device"
    assert read_policy(first.policy)[1].algorithm == "td3"
    target = mjx_pendulum(0.3, 1.5)
    attempt = spec(tmp_path, "td3-next", seed=2, budget=400, prior=first.policy, make_env=target)
    outcome = learner.learn(attempt, target, NullContext())
    assert outcome.info["transfer"] and outcome.timesteps == 400


def test_sac_does_not_run_on_device(tmp_path):
    with pytest.raises(OptionError, match="on_device"):
        BatchedSACLearner(on_device=True)
    learner = BatchedSACLearner(**{**TINY, "learning_starts": 50})
    env = mjx_pendulum()
    out = learner.learn(spec(tmp_path, "sac", seed=1, budget=200, make_env=env), env, NullContext())
    assert out.info["backend"] != "jax-on-device"  # "auto": the CPU loop, on the gym env
