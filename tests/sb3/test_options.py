"""The SB3 learners' options: defaults, validation in the main process, registration,
pickling, and that the hand-written constructor lists match the installed SB3 and SBX."""

from __future__ import annotations

import inspect
import pickle
import subprocess
import sys

import pytest
from acg_sb3 import ACG_OPTIONS, ALGORITHMS, LEARNERS, DDPGLearner, SACLearner, TD3Learner
from acg_sb3.backends import jax_available
from acg_sb3.options import MANAGED, constructor_arguments, constructor_kwargs, validate_options

from acg_core.errors import OptionError
from acg_core.plugin.manager import PluginManager

CLASSES = LEARNERS


def test_defaults_are_documented_values() -> None:
    learner = DDPGLearner()
    assert learner.options["backend"] == "torch"
    assert learner.options["eval_every"] == 1000
    assert learner.options["eval_episodes"] == 5
    assert learner.options["threads"] == 1
    assert learner.options["carry_replay_buffer"] is False
    assert learner.options["policy_kwargs"] == {"net_arch": [64, 64]}
    assert SACLearner().options["noise_std"] == 0.0
    assert set(ACG_OPTIONS) <= set(learner.options)


def test_unknown_option_names_key_and_accepted() -> None:
    with pytest.raises(OptionError) as err:
        DDPGLearner(eval_evry=10)
    assert err.value.key == "eval_evry"
    assert "eval_every" in str(err.value) and "learning_rate" in str(err.value)


@pytest.mark.parametrize(
    "key, value",
    [
        ("eval_every", 0),
        ("eval_episodes", 1.5),
        ("backend", "tensorflow"),
        ("noise_std", -1),
        ("noise_type", "pink"),
        ("carry_replay_buffer", "yes"),
        ("train_freq", [2, "week"]),
        ("policy_kwargs", {"net_arch": [64, "x"]}),
        ("policy_kwargs", {"activation_fn": "swish"}),
        ("threads", 0),
        ("learning_starts", -1),
    ],
)
def test_invalid_values_are_rejected(key: str, value: object) -> None:
    with pytest.raises(OptionError) as err:
        TD3Learner(**{key: value})
    assert err.value.key is not None and err.value.key.startswith(key)


@pytest.mark.parametrize("key", sorted(MANAGED))
def test_managed_arguments_are_refused(key: str) -> None:
    with pytest.raises(OptionError, match="set by acg"):
        DDPGLearner(**{key: 1})


def test_algorithm_specific_arguments() -> None:
    assert TD3Learner(policy_delay=3).options["policy_delay"] == 3
    assert SACLearner(ent_coef="auto_0.1").options["ent_coef"] == "auto_0.1"
    with pytest.raises(OptionError):
        DDPGLearner(ent_coef=0.1)  # a SAC argument
    with pytest.raises(OptionError):
        DDPGLearner(qf_learning_rate=1e-3)  # an SBX argument, torch backend


def test_toml_values_become_constructor_values() -> None:
    learner = TD3Learner(
        train_freq=[4, "step"],
        gradient_steps=4,
        policy_kwargs={"net_arch": [32], "activation_fn": "tanh"},
    )
    kwargs = constructor_kwargs("td3", learner.options)
    import torch.nn as nn

    assert kwargs["train_freq"] == (4, "step")
    assert kwargs["policy_kwargs"] == {"net_arch": [32], "activation_fn": nn.Tanh}
    assert kwargs["device"] == "cpu" and kwargs["policy"] == "MlpPolicy"
    assert not set(kwargs) & set(MANAGED)


@pytest.mark.parametrize("algorithm", sorted(CLASSES))
def test_argument_lists_match_installed_sb3(algorithm: str) -> None:
    import stable_baselines3

    cls = getattr(stable_baselines3, algorithm.upper())
    actual = set(inspect.signature(cls.__init__).parameters) - {"self"}
    assert set(constructor_arguments(algorithm, "torch")) == actual


@pytest.mark.skipif(not jax_available(), reason="sbx-rl / jax not installed (extra acg[jax])")
@pytest.mark.parametrize("algorithm", sorted(n for n, a in ALGORITHMS.items() if a.sbx_states))
def test_argument_lists_match_installed_sbx(algorithm: str) -> None:
    import sbx

    cls = getattr(sbx, algorithm.upper())
    actual = set(inspect.signature(cls.__init__).parameters) - {"self"}
    assert set(constructor_arguments(algorithm, "jax")) == actual


def test_learner_pickles_with_its_options() -> None:
    learner = SACLearner(eval_every=500, policy_kwargs={"net_arch": [16, 16]})
    clone = pickle.loads(pickle.dumps(learner))
    assert clone == learner and clone.options == learner.options


def test_import_does_not_import_torch_or_jax() -> None:
    code = (
        "import sys, acg_sb3; acg_sb3.DDPGLearner(eval_every=5); "
        "print(sorted(m for m in ('torch', 'jax', 'stable_baselines3', 'sbx') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_registered_through_the_entry_point() -> None:
    pm = PluginManager(autoload=True)
    for name, cls in CLASSES.items():
        component = pm.get("learner", name)
        assert component.factory is cls and component.plugin == "sb3"
    with pytest.raises(OptionError):
        pm.create("learner", "ddpg", {"no_such_option": 1})


@pytest.mark.parametrize(
    "algorithm,key,value",
    [
        ("ddpg", "learning_rate", "fast"),
        ("ddpg", "tau", 0.0),
        ("ddpg", "gamma", 5.0),
        ("ddpg", "device", 3),
        ("ddpg", "verbose", "x"),
        ("ddpg", "policy", "LnMlpPolicy"),  # CnnPolicy is accepted (issue 22)
        ("ddpg", "gradient_steps", 0),
        ("ddpg", "replay_buffer_class", "x"),
        ("ddpg", "policy_kwargs", {"foo": 1}),
        ("ddpg", "policy_kwargs", {"net_arch": {"pi": 3, "qf": [64]}}),
        ("td3", "policy_delay", "x"),
        ("sac", "ent_coef", "x"),
        ("sac", "use_sde", 1),
    ],
)
def test_pass_through_arguments_are_checked_when_the_config_is_loaded(algorithm, key, value):
    with pytest.raises(OptionError) as info:
        validate_options(algorithm, {key: value})
    assert info.value.key.split(".")[0] == key and info.value.accepted


def test_valid_pass_through_values_are_kept():
    merged = validate_options("sac", {"ent_coef": "auto_0.1", "gamma": 0.98, "device": "cpu"})
    assert (merged["ent_coef"], merged["gamma"], merged["device"]) == ("auto_0.1", 0.98, "cpu")
