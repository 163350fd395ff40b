"""Transfer semantics: an attempt with a prior starts from all of the prior's networks and
optimiser state, acts with the prior's policy from step 0 (never random warm-up), starts with an
empty replay buffer unless told otherwise, and refuses a prior whose spaces differ from the
task's. Parametrised over every SB3 learner where the rule is common to all."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from acg_sb3 import ALGORITHMS, DDPGLearner, SACLearner, TD3Learner
from acg_sb3.backends import jax_available, jax_loads_safely
from acg_sb3.evaluation import evaluate
from acg_sb3.learner import eval_seed

from acg_core.interfaces import EnvFactory, NullContext
from acg_core.task import Task

from . import sb3_helpers
from .sb3_helpers import GymSimulator, point_factory, spec
from .sb3_options import ALL, discrete, learner

CLASSES = {"ddpg": DDPGLearner, "td3": TD3Learner, "sac": SACLearner}
BACKENDS = [
    "torch",
    pytest.param(
        "jax",
        marks=pytest.mark.skipif(
            not jax_available(), reason="sbx-rl / jax not installed (extra acg[jax])"
        ),
    ),
]
#: backend = "jax" opens a prior only through SB3's safe unpickler (SB3 >= 2.10)
NEEDS_SAFE_LOAD = "backend = 'jax' opens a prior only with stable-baselines3 >= 2.10"
SAFE_LOAD = pytest.mark.skipif(not jax_loads_safely(), reason=NEEDS_SAFE_LOAD)
FAST = dict(eval_every=100, eval_episodes=2, learning_starts=50, batch_size=32)


def make_prior(tmp_path: Path, algorithm: str = "ddpg", backend: str = "torch", **options) -> str:
    """A prior trained for 150 steps (so it is neither the initialisation nor random, and its
    optimisers hold state)."""
    out = learner(algorithm, **options, backend=backend).learn(
        spec(tmp_path, f"prior-{algorithm}-{backend}", budget=150),
        point_factory(discrete=discrete(algorithm)),
        NullContext(),
    )
    return str(out.policy)


def same_state(a: object, b: object) -> bool:
    """Equal nested state dicts (tensors compared exactly)."""
    import torch

    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_state(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_state(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor):
        return torch.equal(a, b)
    return a == b


def load(algorithm: str, backend: str, path: str):
    if backend == "torch":
        import stable_baselines3 as lib
    else:
        import sbx as lib
    return getattr(lib, algorithm.upper()).load(path, device="cpu")


def training_steps() -> list[tuple[np.ndarray, np.ndarray]]:
    """The recorded steps of the training environment: the learner builds it before the
    evaluation environment, so it has the smaller id (the evaluation environment may be
    stepped first, by the transfer attempt's t=0 evaluation of the prior)."""
    first = min(env_id for env_id, _, _ in sb3_helpers.ACTIONS)
    return [(o, a) for env_id, o, a in sb3_helpers.ACTIONS if env_id == first]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("algorithm", ["ddpg", "td3"])
def test_transfer_acts_with_the_prior_from_step_0(
    algorithm: str, backend: str, tmp_path: Path
) -> None:
    if backend == "jax" and not jax_loads_safely():
        pytest.skip(NEEDS_SAFE_LOAD)
    prior_path = make_prior(tmp_path, algorithm, backend)
    prior = load(algorithm, backend, prior_path)
    sb3_helpers.ACTIONS.clear()
    # learning_starts = 1000 is the scratch warm-up: on transfer it must not make actions random.
    learner = CLASSES[algorithm](
        eval_every=500,
        eval_episodes=1,
        learning_starts=1000,
        noise_std=0.0,
        transfer_learning_starts=60,
        backend=backend,
    )
    learner.learn(
        spec(tmp_path, budget=60, prior=prior_path), point_factory(record=True), NullContext()
    )
    steps = training_steps()
    assert len(steps) == 60
    for obs, action in steps:  # no update before step 60: every action is the prior's
        expected, _ = prior.predict(obs, deterministic=True)
        np.testing.assert_allclose(action, expected, atol=1e-5)


def test_transfer_with_noise_is_the_prior_action_plus_small_noise(tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path)
    prior = load("ddpg", "torch", prior_path)
    sb3_helpers.ACTIONS.clear()
    learner = DDPGLearner(eval_every=500, learning_starts=1000, noise_std=0.1)
    learner.learn(
        spec(tmp_path, budget=40, prior=prior_path), point_factory(record=True), NullContext()
    )
    steps = training_steps()
    first_obs, first_action = steps[0]
    expected, _ = prior.predict(first_obs, deterministic=True)
    assert abs(float(first_action[0] - expected[0])) < 0.5  # 5 sigma, not a uniform sample
    diffs = [abs(float(a[0] - prior.predict(o, deterministic=True)[0][0])) for o, a in steps[:10]]
    assert 0 < np.mean(diffs) < 0.2  # noise is on (not 0), and small (uniform would be ~0.5+)


def test_scratch_attempt_does_use_random_warm_up(tmp_path: Path) -> None:
    """The contrast to the transfer tests: from scratch, learning_starts means random actions."""
    sb3_helpers.ACTIONS.clear()
    out = DDPGLearner(eval_every=500, learning_starts=1000, noise_std=0.0).learn(
        spec(tmp_path, budget=40), point_factory(record=True), NullContext()
    )
    model = load("ddpg", "torch", str(out.policy))  # no update happened: this is the initial policy
    diffs = [
        abs(float(a[0] - model.predict(o, deterministic=True)[0][0])) for o, a in training_steps()
    ]
    assert np.mean(diffs) > 0.2


#: the networks each algorithm's policy holds (the prefixes of its state dict)
NETWORKS = {
    "ddpg": {"actor", "actor_target", "critic", "critic_target"},
    "td3": {"actor", "actor_target", "critic", "critic_target"},
    "sac": {"actor", "critic", "critic_target"},
    "ppo": {"mlp_extractor", "action_net", "value_net", "log_std"},
    "a2c": {"mlp_extractor", "action_net", "value_net", "log_std"},
    "dqn": {"q_net", "q_net_target"},
}


@pytest.mark.parametrize("algorithm", ALL)
def test_transfer_copies_every_network(algorithm: str, tmp_path: Path) -> None:
    import torch

    prior_path = make_prior(tmp_path, algorithm)
    prior = load(algorithm, "torch", prior_path)
    env = point_factory(discrete=discrete(algorithm))()
    model = learner(algorithm).build_model(spec(tmp_path, budget=100, prior=prior_path), env)
    ours, theirs = model.policy.state_dict(), prior.policy.state_dict()
    assert set(ours) == set(theirs)
    assert {k.split(".")[0] for k in ours} == NETWORKS[algorithm]
    for key in ours:
        assert torch.equal(ours[key], theirs[key]), key
    # every state dict SB3 saves: the policy and each optimiser, whose state is not empty
    params, prior_params = model.get_parameters(), prior.get_parameters()
    assert set(params) == set(prior_params) and any("optimizer" in k for k in params)
    for key in params:
        assert same_state(params[key], prior_params[key]), key
        if "optimizer" in key:
            assert params[key]["state"], f"{key} holds no state: the prior never updated"
    if ALGORITHMS[algorithm].off_policy:
        assert model.learning_starts == 0
        assert model.replay_buffer.size() == 0  # empty by default
    if algorithm == "sac":
        assert torch.equal(model.log_ent_coef, prior.log_ent_coef)


def test_carry_replay_buffer(tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path, carry_replay_buffer=True)
    assert Path(prior_path + ".replay.npz").is_file()
    learner = DDPGLearner(**FAST, carry_replay_buffer=True)
    model = learner.build_model(spec(tmp_path, budget=100, prior=prior_path), point_factory()())
    # The budget's last step ends training inside SB3's loop, before its transition is stored.
    assert model.replay_buffer.size() == 149


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ALL)
def test_prior_that_already_solves_is_solved_before_any_training(
    algorithm: str, tmp_path: Path
) -> None:
    """With the default options a transfer attempt first evaluates the prior: a task it already
    solves is solved at timestep 0, before updates from a near-empty buffer can degrade it."""
    prior_path = make_prior(tmp_path, algorithm)
    factory = point_factory(discrete=discrete(algorithm))
    env = factory()
    env.reset(seed=eval_seed(3))
    prior_return, steps = evaluate(load(algorithm, "torch", prior_path), env, 2)
    out = learner(algorithm).learn(
        spec(tmp_path, budget=1000, threshold=prior_return, seed=3, prior=prior_path),
        factory,
        NullContext(),
    )
    assert out.solved and out.timesteps == 0
    assert out.curve == ((0, prior_return),) and out.eval_timesteps == steps
    assert out.info["solved_by_prior"]
    assert load(algorithm, "torch", str(out.policy))  # the saved policy opens with plain SB3
    # and when the prior falls short, the t=0 point starts the curve and training goes on
    out = learner(algorithm).learn(
        spec(tmp_path, budget=200, threshold=prior_return + 1e6, seed=3, prior=prior_path),
        factory,
        NullContext(),
    )
    assert not out.solved and out.timesteps == 200
    assert out.curve[0] == (0, prior_return) and [t for t, _ in out.curve[1:]] == [100, 200]


def test_prior_that_already_solves_is_solved_at_the_first_evaluation(tmp_path: Path) -> None:
    """Without the t=0 evaluation, holding updates back keeps the prior's behaviour until the
    first evaluation."""
    prior_path = make_prior(tmp_path)
    env = point_factory()()
    env.reset(seed=eval_seed(3))
    prior_return, _ = evaluate(load("ddpg", "torch", prior_path), env, 2)
    learner = DDPGLearner(**FAST, transfer_learning_starts=100, evaluate_prior=False)
    out = learner.learn(
        spec(tmp_path, budget=1000, threshold=prior_return, seed=3, prior=prior_path),
        point_factory(),
        NullContext(),
    )
    assert out.solved and out.timesteps == 100
    assert out.curve == ((100, prior_return),)


def test_prior_with_other_spaces_is_refused_naming_both(tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path)
    pendulum = EnvFactory(GymSimulator(), Task.of({"g": 10.0}), {"id": "Pendulum-v1"})
    with pytest.raises(ValueError) as err:
        DDPGLearner(**FAST).learn(
            spec(tmp_path, budget=100, prior=prior_path), pendulum, NullContext()
        )
    message = str(err.value)
    assert "observation space" in message and "(2,)" in message and "(3,)" in message


def test_prior_with_other_networks_is_refused(tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path)
    learner = DDPGLearner(**FAST, policy_kwargs={"net_arch": [8]})
    with pytest.raises(ValueError, match="net_arch"):
        learner.learn(spec(tmp_path, budget=100, prior=prior_path), point_factory(), NullContext())


@pytest.mark.skipif(not jax_available(), reason="sbx-rl / jax not installed (extra acg[jax])")
@SAFE_LOAD
def test_jax_transfer_copies_actor_critic_and_targets(tmp_path: Path) -> None:
    import jax

    prior_path = make_prior(tmp_path, "td3", "jax")
    prior = load("td3", "jax", prior_path)
    model = TD3Learner(**FAST, backend="jax").build_model(
        spec(tmp_path, budget=100, prior=prior_path), point_factory()()
    )
    for name in ("actor_state", "qf_state"):
        for field in ("params", "target_params"):
            a = jax.tree_util.tree_leaves(getattr(getattr(model.policy, name), field))
            b = jax.tree_util.tree_leaves(getattr(getattr(prior.policy, name), field))
            assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True)), (name, field)


def test_prior_of_another_algorithm_is_refused(tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path, "sac")
    with pytest.raises(ValueError, match="same algorithm"):
        DDPGLearner(**FAST).learn(
            spec(tmp_path, budget=100, prior=prior_path), point_factory(), NullContext()
        )


@pytest.mark.skipif(not jax_available(), reason="sbx-rl / jax not installed (extra acg[jax])")
@SAFE_LOAD
def test_prior_of_another_backend_is_refused(tmp_path: Path) -> None:
    prior_path = make_prior(tmp_path, "ddpg", "torch")
    with pytest.raises(ValueError, match="same algorithm and backend"):
        DDPGLearner(**FAST, backend="jax").learn(
            spec(tmp_path, budget=100, prior=prior_path), point_factory(), NullContext()
        )
