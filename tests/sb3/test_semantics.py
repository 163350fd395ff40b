"""Budget, solve, cancel and seeding semantics of the SB3 learners, on the core's point mass
with tiny budgets (each attempt takes a second or two)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from acg_sb3 import DDPGLearner, TD3Learner
from acg_sb3.backends import jax_available

from acg_core.interfaces import NullContext

from .sb3_helpers import point_factory, spec
from .sb3_options import ALL, discrete, learner

FAST = dict(eval_every=100, eval_episodes=2, learning_starts=50, batch_size=32)


class CancelAfter(NullContext):
    """Cancels once ``after`` timesteps have been reported."""

    def __init__(self, after: int) -> None:
        super().__init__()
        self.after = after

    def cancelled(self) -> bool:
        return bool(self.reports) and self.reports[-1][0] >= self.after


#: options with which plain SB3 would overshoot a budget of 250 to 256: whole train_freq
#: rollouts (off-policy), whole n_steps rollouts (on-policy; the attempt stops mid-rollout)
_OVERSHOOT = {
    "ppo": {"n_steps": 64},
    "a2c": {"n_steps": 8},
}


@pytest.mark.parametrize("name", ALL)
def test_budget_is_never_exceeded(name: str, tmp_path: Path) -> None:
    options = _OVERSHOOT.get(name, {"train_freq": [8, "step"], "gradient_steps": 8})
    ctx = NullContext()
    out = learner(name, **options).learn(
        spec(tmp_path, budget=250), point_factory(discrete=discrete(name)), ctx
    )
    assert not out.solved
    assert out.timesteps == 250
    assert [t for t, _ in out.curve] == [100, 200, 250]  # every eval_every, and at the budget
    assert all(math.isfinite(r) for _, r in out.curve)
    assert max(t for t, _ in ctx.reports) == 250
    assert [t for t, _ in ctx.reports] == sorted(t for t, _ in ctx.reports)
    assert out.eval_timesteps == 3 * 2 * 50  # 3 evaluations x 2 episodes x 50 steps, not counted
    assert Path(out.policy).is_file() and out.policy.endswith(".zip")


def test_solved_stops_at_the_first_evaluation_reaching_the_threshold(tmp_path: Path) -> None:
    out = DDPGLearner(**FAST).learn(
        spec(tmp_path, budget=1000, threshold=-math.inf), point_factory(), NullContext()
    )
    assert out.solved
    assert out.timesteps == 100
    assert len(out.curve) == 1 and out.curve[0][0] == 100
    assert out.eval_timesteps == 2 * 50


@pytest.mark.slow
def test_threshold_is_inclusive_and_timesteps_are_those_of_the_solving_evaluation(
    tmp_path: Path,
) -> None:
    first = DDPGLearner(**FAST).learn(
        spec(tmp_path, "a", budget=400), point_factory(), NullContext()
    )
    best_t, best_r = max(first.curve, key=lambda p: p[1])
    # Same seed, same run: the threshold set to the best return is reached exactly there.
    again = DDPGLearner(**FAST).learn(
        spec(tmp_path, "b", budget=400, threshold=best_r), point_factory(), NullContext()
    )
    assert again.solved
    expected = next(t for t, r in first.curve if r >= best_r)
    assert again.timesteps == expected <= best_t
    assert again.curve == tuple(p for p in first.curve if p[0] <= expected)


@pytest.mark.slow
def test_same_spec_gives_the_same_outcome(tmp_path: Path) -> None:
    a = TD3Learner(**FAST).learn(spec(tmp_path, "a", seed=7), point_factory(), NullContext())
    b = TD3Learner(**FAST).learn(spec(tmp_path, "b", seed=7), point_factory(), NullContext())
    c = TD3Learner(**FAST).learn(spec(tmp_path, "c", seed=8), point_factory(), NullContext())
    assert a.curve == b.curve
    assert a.curve != c.curve


def test_cancel_stops_training_soon(tmp_path: Path) -> None:
    ctx = CancelAfter(100)
    out = DDPGLearner(**FAST, report_every=50).learn(
        spec(tmp_path, budget=5000), point_factory(), ctx
    )
    assert not out.solved
    assert out.timesteps <= 150
    assert out.info["cancelled"] is True
    assert Path(out.policy).is_file()


def test_policy_suffix_is_kept_when_given(tmp_path: Path) -> None:
    out = DDPGLearner(**FAST).learn(
        spec(tmp_path, "p.zip", budget=100), point_factory(), NullContext()
    )
    assert out.policy == str(tmp_path / "p.zip")


@pytest.mark.parametrize("algorithm", ALL)
def test_policy_opens_with_plain_sb3(algorithm: str, tmp_path: Path) -> None:
    import stable_baselines3

    env = point_factory(discrete=discrete(algorithm))
    out = learner(algorithm).learn(spec(tmp_path, budget=100), env, NullContext())
    model = getattr(stable_baselines3, algorithm.upper()).load(out.policy, device="cpu")
    action, _ = model.predict(env().reset(seed=0)[0], deterministic=True)
    assert action.shape == (() if discrete(algorithm) else (1,))


@pytest.mark.slow
@pytest.mark.skipif(not jax_available(), reason="sbx-rl / jax not installed (extra acg[jax])")
def test_jax_backend_budget_and_plain_sbx_load(tmp_path: Path) -> None:
    import sbx

    out = TD3Learner(**FAST, backend="jax").learn(
        spec(tmp_path, budget=150), point_factory(), NullContext()
    )
    assert out.timesteps == 150 and [t for t, _ in out.curve] == [100, 150]
    assert out.info["backend"] == "jax"
    model = sbx.TD3.load(out.policy)
    assert model.predict(point_factory()().reset(seed=0)[0], deterministic=True)[0].shape == (1,)
