"""The transfer-only training options, with real SB3 training on the point mass (tiny budgets):
``transfer_critic_burn_in`` (the first N gradient steps update only the critic and its target),
``transfer_learning_starts`` (no gradient update before step K) and ``transfer_lr_factor``
(scaled learning rates); none of them changes an attempt from scratch.

With ``train_freq = 1`` SB3 does one gradient step after each environment step except the
last (the budget's last step ends its loop), so a transfer attempt of budget T does T - 1
gradient steps, or T - K with ``transfer_learning_starts = K``. Each test reads the saved
policy zip: its networks, its optimiser states and SB3's update counter ``_n_updates``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from acg_sb3 import DDPGLearner, SACLearner, TD3Learner

from acg_core.errors import OptionError
from acg_core.interfaces import NullContext

from . import sb3_helpers
from .sb3_helpers import point_factory, spec

CLASSES = {"ddpg": DDPGLearner, "td3": TD3Learner, "sac": SACLearner}
FAST = {"eval_every": 1000, "eval_episodes": 1, "learning_starts": 50, "batch_size": 32}
BURN_IN = 30


def make_prior(tmp_path: Path, algorithm: str = "ddpg") -> str:
    """A prior trained for 150 steps: its actor and critic differ from their targets."""
    out = CLASSES[algorithm](**FAST).learn(
        spec(tmp_path, f"prior-{algorithm}", budget=150), point_factory(), NullContext()
    )
    return str(out.policy)


def saved(path: str) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """(data, torch state dicts, torch variables) of a saved SB3 zip."""
    from stable_baselines3.common.save_util import load_from_zip_file

    data, params, variables = load_from_zip_file(path, device="cpu")
    return data, params, variables or {}


def transfer(
    tmp_path: Path, algorithm: str, prior: str, budget: int, name: str = "t", **options: Any
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    learner = CLASSES[algorithm](**{**FAST, **options})
    out = learner.learn(
        spec(tmp_path, name, budget=budget, prior=prior), point_factory(), NullContext()
    )
    assert not out.solved and out.timesteps == budget
    return saved(str(out.policy))


def same(a: dict[str, Any], b: dict[str, Any], prefix: str) -> bool:
    keys = [k for k in a if k.startswith(prefix + ".")]
    assert keys, prefix
    return all(bool((a[k] == b[k]).all()) for k in keys)


def first_actor_step(algorithm: str) -> int:
    """The first gradient step after the burn-in that updates the actor (TD3 updates it every
    ``policy_delay = 2`` steps, when SB3's counter is even; BURN_IN is even)."""
    return BURN_IN + (2 if algorithm == "td3" else 1)


@pytest.mark.parametrize("algorithm", ["ddpg", "td3", "sac"])
def test_burn_in_freezes_the_actor_bit_for_bit_while_the_critic_learns(
    algorithm: str, tmp_path: Path
) -> None:
    prior_path = make_prior(tmp_path, algorithm)
    _, prior, prior_vars = saved(prior_path)
    steps = first_actor_step(algorithm) - 1  # the last gradient step with the actor still held
    data, params, variables = transfer(
        tmp_path, algorithm, prior_path, budget=steps + 1, transfer_critic_burn_in=BURN_IN
    )
    assert data["_n_updates"] == steps
    ours, theirs = params["policy"], prior["policy"]
    assert same(ours, theirs, "actor")
    assert not same(ours, theirs, "critic") and not same(ours, theirs, "critic_target")
    if algorithm == "sac":  # the entropy coefficient is held too
        assert bool((variables["log_ent_coef"] == prior_vars["log_ent_coef"]).all())
    else:
        assert same(ours, theirs, "actor_target")
    assert params["actor.optimizer"]["state"].keys() == prior["actor.optimizer"]["state"].keys()


@pytest.mark.parametrize("algorithm", ["ddpg", "td3", "sac"])
def test_actor_changes_at_the_first_step_after_the_burn_in(algorithm: str, tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path, algorithm)
    _, prior, _ = saved(prior_path)
    steps = first_actor_step(algorithm)
    data, params, _ = transfer(
        tmp_path, algorithm, prior_path, budget=steps + 1, transfer_critic_burn_in=BURN_IN
    )
    assert data["_n_updates"] == steps
    assert not same(params["policy"], prior["policy"], "actor")
    if algorithm != "sac":
        assert not same(params["policy"], prior["policy"], "actor_target")


def test_without_burn_in_the_actor_changes_at_once(tmp_path: Path) -> None:
    """The contrast: the burn-in tests would fail if the option were ignored."""
    prior_path = make_prior(tmp_path)
    _, prior, _ = saved(prior_path)
    _, params, _ = transfer(tmp_path, "ddpg", prior_path, budget=3)
    assert not same(params["policy"], prior["policy"], "actor")


@pytest.mark.parametrize("budget, updates", [(40, 0), (41, 1), (45, 5)])
def test_warm_up_holds_every_update_until_step_k(budget: int, updates: int, tmp_path: Path) -> None:
    """K = 40: no gradient update during steps 1..K, one after each step from K on (without
    the option a budget of 40 would do 39)."""
    prior_path = make_prior(tmp_path)
    _, prior, _ = saved(prior_path)
    data, params, _ = transfer(
        tmp_path, "ddpg", prior_path, budget=budget, transfer_learning_starts=40
    )
    assert data["_n_updates"] == updates
    assert same(params["policy"], prior["policy"], "critic") == (updates == 0)


def test_budget_counts_every_environment_step_with_warm_up_and_burn_in(tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path)
    sb3_helpers.ACTIONS.clear()
    learner = DDPGLearner(**FAST, transfer_learning_starts=30, transfer_critic_burn_in=20)
    out = learner.learn(
        spec(tmp_path, budget=100, prior=prior_path), point_factory(record=True), NullContext()
    )
    first = min(env_id for env_id, _, _ in sb3_helpers.ACTIONS)  # the training environment
    assert len([1 for env_id, _, _ in sb3_helpers.ACTIONS if env_id == first]) == 100
    assert out.timesteps == 100 and not out.solved
    data, _, _ = saved(str(out.policy))
    assert data["num_timesteps"] == 100
    assert data["_n_updates"] == 100 - 30  # one after each of the steps 30..99


@pytest.mark.parametrize("algorithm", ["ddpg", "sac"])
def test_lr_factor_scales_the_optimisers_on_transfer(algorithm: str, tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path, algorithm)
    _, params, _ = transfer(tmp_path, algorithm, prior_path, budget=5, transfer_lr_factor=0.3)
    names = ["actor.optimizer", "critic.optimizer"]
    names += ["ent_coef_optimizer"] if algorithm == "sac" else []
    for name in names:
        assert params[name]["param_groups"][0]["lr"] == pytest.approx(0.3e-3), name
    _, params, _ = transfer(tmp_path, algorithm, prior_path, budget=5, name="plain")
    for name in names:
        assert params[name]["param_groups"][0]["lr"] == pytest.approx(1e-3), name


def test_transfer_only_options_have_no_effect_from_scratch(tmp_path: Path) -> None:
    """From scratch the three transfer options change nothing: same networks bit for bit, same
    learning rate, same curve."""
    plain = DDPGLearner(**{**FAST, "eval_every": 50}).learn(
        spec(tmp_path, "plain", budget=120), point_factory(), NullContext()
    )
    tuned = DDPGLearner(
        **{**FAST, "eval_every": 50},
        transfer_critic_burn_in=1000,
        transfer_lr_factor=0.1,
        transfer_learning_starts=1000,
    ).learn(spec(tmp_path, "tuned", budget=120), point_factory(), NullContext())
    assert plain.curve == tuned.curve
    (d1, p1, _), (d2, p2, _) = saved(str(plain.policy)), saved(str(tuned.policy))
    assert d1["_n_updates"] == d2["_n_updates"] == 120 - 50 - 1
    for prefix in ("actor", "actor_target", "critic", "critic_target"):
        assert same(p1["policy"], p2["policy"], prefix), prefix
    assert p2["actor.optimizer"]["param_groups"][0]["lr"] == pytest.approx(1e-3)


@pytest.mark.parametrize(
    "key, value",
    [
        ("transfer_critic_burn_in", -1),
        ("transfer_critic_burn_in", 1.5),
        ("transfer_critic_burn_in", True),
        ("transfer_lr_factor", 0),
        ("transfer_lr_factor", -0.5),
        ("transfer_lr_factor", "0.3"),
        ("transfer_lr_factor", float("inf")),
    ],
)
def test_invalid_transfer_options_are_refused(key: str, value: object) -> None:
    with pytest.raises(OptionError) as err:
        DDPGLearner(**{key: value})
    assert err.value.key == key and err.value.accepted
    assert key in str(err.value) and str(value) in str(err.value)


@pytest.mark.parametrize(
    "key, value", [("transfer_critic_burn_in", 100), ("transfer_lr_factor", 0.5)]
)
def test_options_not_implemented_on_jax_are_refused(key: str, value: object) -> None:
    with pytest.raises(OptionError, match="jax") as err:
        TD3Learner(backend="jax", **{key: value})
    assert err.value.key == key
    assert TD3Learner(backend="jax", transfer_critic_burn_in=0, transfer_lr_factor=1.0)


def test_transfer_option_defaults() -> None:
    options = DDPGLearner().options
    assert options["transfer_critic_burn_in"] == 0 and options["transfer_lr_factor"] == 1.0
    assert options["transfer_learning_starts"] == 0 and options["carry_replay_buffer"] is False
