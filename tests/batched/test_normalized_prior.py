"""An SB3 policy trained with ``normalize`` (its VecNormalize statistics inside the zip, member
``acg_vecnormalize.json``) is refused as a batched prior: the batched learners feed the policy
raw observations, so reading its networks without the statistics would act on inputs it never
saw. Refused in one line naming the file, by the conversion (``from_sb3`` and ``python -m
acg_batched.convert``, exit 2) and by a batched learner given the zip itself as its prior."""

from __future__ import annotations

import pytest
from acg_batched import BatchedDDPGLearner
from acg_batched.convert import from_sb3, main
from acg_sb3 import DDPGLearner

from acg_core.interfaces import NullContext

from .helpers import TINY, pendulum, spec

pytestmark = pytest.mark.slow  # a real SB3 DDPG attempt, then the batched learner's build


@pytest.fixture(scope="module")
def normalised(tmp_path_factory) -> str:
    """A real SB3 DDPG policy zip trained with ``normalize = true``."""
    tmp = tmp_path_factory.mktemp("normalised")
    sb3 = DDPGLearner(
        eval_every=100,
        eval_episodes=1,
        learning_starts=50,
        normalize=True,
        policy_kwargs={"net_arch": [64, 64]},
    )
    return sb3.learn(spec(tmp, "sb3", seed=1, budget=100), pendulum(), NullContext()).policy


def test_converting_a_normalised_sb3_policy_is_refused_naming_it(normalised, tmp_path):
    with pytest.raises(ValueError) as exc:
        from_sb3(normalised, str(tmp_path / "prior.npz"))
    line = str(exc.value)
    assert "\n" not in line and line.startswith(f"{normalised}: ")
    assert "trained with normalised observations" in line and "normalize = false" in line
    assert not (tmp_path / "prior.npz").exists()


def test_the_convert_command_refuses_it_in_one_line(normalised, tmp_path, capsys):
    assert main([normalised, str(tmp_path / "prior.npz")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"{normalised}: ")
    assert "trained with normalised observations" in err and "Traceback" not in err


def test_a_batched_learner_given_the_zip_as_its_prior_refuses_it(normalised, tmp_path):
    with pytest.raises(ValueError) as exc:
        BatchedDDPGLearner(**TINY).learn(
            spec(tmp_path, "t", seed=2, budget=200, prior=normalised), pendulum(), NullContext()
        )
    line = str(exc.value)
    assert "\n" not in line and f"prior policy {normalised}: " in line
    assert "trained with normalised observations" in line
