"""RL Zoo's tuned settings as ``[learner]`` options (``acg_sb3.zoo``), against the installed
``rl_zoo3``'s own files: the translation of each kind of zoo key, the errors (unknown env id,
unknown learner, zoo not installed), the zoo's Python strings parsed and never evaluated, and
the merge with the user's keys that ``acg config check --show`` prints."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import inspect
import subprocess
import sys
from pathlib import Path

import gymnasium
import pytest

if importlib.util.find_spec("rl_zoo3") is None:  # found, not imported (importorskip would)
    pytest.skip("RL Zoo (rl_zoo3, the extra acg[zoo]) is not installed", allow_module_level=True)

from acg_gym.packages import parse_wrappers
from acg_sb3 import PPOLearner
from acg_sb3.options import ACG_OPTIONS, ALGORITHM_DEFAULTS, validate_options
from acg_sb3.zoo import (
    SB3_DEFAULTS,
    merge,
    parse_literal,
    resolve_hyperparams,
    show_lines,
    zoo_defaults,
    zoo_settings,
)

from acg_core.errors import OptionError
from acg_core.interfaces import EnvFactory, NullContext
from acg_core.task import Task

from .sb3_helpers import GymSimulator, spec

ALGORITHMS = ("ddpg", "td3", "sac", "ppo", "a2c", "dqn")


def test_cartpole_ppo_n_envs_linear_schedules_and_the_suggested_budget() -> None:
    zoo = zoo_settings("ppo", "CartPole-v1")
    assert zoo.options["n_envs"] == 8
    assert zoo.options["learning_rate"] == "lin_0.001"
    assert zoo.options["clip_range"] == "lin_0.2"
    assert zoo.options["n_steps"] == 32 and zoo.options["batch_size"] == 256
    assert zoo.n_timesteps == 100_000 and isinstance(zoo.n_timesteps, int)
    assert "n_timesteps" not in zoo.options  # a suggestion, never an option
    assert zoo.untranslated == () and zoo.wrappers == ()
    assert zoo.version == importlib.metadata.version("rl_zoo3")
    assert Path(zoo.file).name == "ppo.yml" and zoo.entry == "CartPole-v1"
    assert zoo.source == f"rl_zoo3 {zoo.version} ppo.yml [CartPole-v1]"
    # the gymnasium parametriser's "module:EnvId" form is looked up as EnvId
    assert zoo_settings("ppo", "gymnasium:CartPole-v1").options == zoo.options
    validate_options("ppo", dict(zoo.options))


def test_pendulum_td3_noise_and_policy_kwargs() -> None:
    zoo = zoo_settings("td3", "Pendulum-v1")
    # both act on SB3's scaled action in [-1, 1]: the zoo's std is acg's fraction of half range
    assert zoo.options["noise_type"] == "normal" and zoo.options["noise_std"] == 0.1
    assert zoo.options["policy_kwargs"] == {"net_arch": [400, 300]}
    assert zoo.options["learning_starts"] == 10_000 and zoo.n_timesteps == 20_000
    assert validate_options("td3", dict(zoo.options))["noise_std"] == 0.1


def test_normalize_true_and_as_a_table_from_the_zoos_string() -> None:
    assert zoo_settings("a2c", "HalfCheetah-v4").options["normalize"] is True
    # the zoo writes "{'norm_obs': False, 'norm_reward': True}": parsed, not evaluated
    car = zoo_settings("ppo", "CarRacing-v3")
    assert car.options["normalize"] == {"norm_obs": False, "norm_reward": True}
    # gamma is not copied in: acg's normalize takes the learner's gamma, as the zoo does
    assert validate_options("ppo", dict(car.options))["normalize"] == {
        "norm_obs": False,
        "norm_reward": True,
    }


def test_policy_kwargs_strings_become_acg_tables() -> None:
    car = zoo_settings("ppo", "CarRacing-v3").options["policy_kwargs"]
    assert car == {
        "log_std_init": -2,
        "ortho_init": False,
        "activation_fn": "gelu",  # nn.GELU
        "net_arch": {"pi": [256], "vf": [256]},
    }
    sac = zoo_settings("sac", "MountainCarContinuous-v0").options["policy_kwargs"]
    assert sac == {"log_std_init": -3.67, "net_arch": [64, 64], "use_expln": True}
    relu = zoo_settings("ppo", "HopperBulletEnv-v0").options["policy_kwargs"]
    assert relu["activation_fn"] == "relu"
    validate_options("ppo", {"policy_kwargs": car})


def test_env_wrapper_becomes_the_parametrisers_wrappers_and_frame_stack_a_note() -> None:
    assert zoo_settings("ppo", "MiniGrid-DoorKey-5x5-v0").wrappers == (
        "minigrid.wrappers.FlatObsWrapper",
    )
    car = zoo_settings("ppo", "CarRacing-v3")
    assert car.wrappers[0] == {"rl_zoo3.wrappers.FrameSkip": {"skip": 2}}
    assert len(car.wrappers) == 3
    # the form is the parametriser's own: its parser takes the entry gymnasium has
    gray = car.wrappers[2]
    assert gray == {
        "gymnasium.wrappers.transform_observation.GrayscaleObservation": {"keep_dim": True}
    }
    assert parse_wrappers([gray])[0].kwargs == {"keep_dim": True}
    assert [u.split(" = ")[0] for u in car.untranslated] == ["frame_stack"]
    assert "VecFrameStack" in car.untranslated[0]


def test_an_atari_id_takes_the_atari_entry_and_a_class_is_not_translated() -> None:
    gymnasium.register("AcgZooFakePong-v0", entry_point="ale_py.env:AtariEnv")  # never made
    try:
        zoo = zoo_settings("a2c", "AcgZooFakePong-v0")
    finally:
        del gymnasium.envs.registry["AcgZooFakePong-v0"]
    assert zoo.entry == "atari" and zoo.options["policy"] == "CnnPolicy"
    assert zoo.wrappers == ("stable_baselines3.common.atari_wrappers.AtariWrapper",)
    keys = [u.split(" = ")[0] for u in zoo.untranslated]
    # policy_kwargs "dict(optimizer_class=RMSpropTFLike, optimizer_kwargs=dict(eps=1e-5))"
    assert keys == [
        "frame_stack",
        "policy_kwargs.optimizer_class",
        "policy_kwargs.optimizer_kwargs",
    ]
    assert zoo.options["policy_kwargs"] == {}


def test_every_entry_of_the_six_files_translates_and_acg_takes_it() -> None:
    import yaml

    folder = Path(zoo_settings("ppo", "CartPole-v1").file).parent
    for algorithm in ALGORITHMS:
        for env_id in yaml.safe_load((folder / f"{algorithm}.yml").read_text()):
            if env_id in ("default", "atari"):
                continue
            zoo = zoo_settings(algorithm, env_id)
            merged, _ = merge({}, zoo, zoo_defaults(algorithm))
            validate_options(algorithm, merged)


def test_an_unknown_env_id_names_the_ids_near_it() -> None:
    with pytest.raises(OptionError) as err:
        zoo_settings("ppo", "CartPole-v0")
    assert err.value.key == "hyperparams" and err.value.value == "zoo"
    assert "'CartPole-v0'" in str(err.value) and "CartPole-v1" in str(err.value.accepted)
    # the zoo's own "default" entry is not used for an id it does not list
    with pytest.raises(OptionError) as err:
        zoo_settings("dqn", "Pendulum-v1")
    assert "a2c, ddpg, ppo, sac, td3 have settings for 'Pendulum-v1'" in str(err.value)
    assert err.value.accepted == (
        "one of its ids (none is near it): CartPole-v1, MountainCar-v0, LunarLander-v3, Acrobot-v1"
    )
    with pytest.raises(OptionError) as err:
        zoo_settings("td3", "Zzzzzzzz-v9")
    assert "none is near it" in str(err.value)


def test_an_unknown_algorithm_names_the_learners_the_zoo_has() -> None:
    with pytest.raises(OptionError) as err:
        zoo_settings("trpo", "CartPole-v1")  # the zoo has trpo.yml; acg has no trpo learner
    assert err.value.key == "hyperparams"
    assert err.value.accepted == "the learners it has settings for: a2c, ddpg, dqn, ppo, sac, td3"


def test_without_rl_zoo3_one_line_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "rl_zoo3", None)  # as if not installed
    with pytest.raises(OptionError) as err:
        zoo_settings("ppo", "CartPole-v1")
    assert "pip install 'acg[zoo]'" in str(err.value) and "\n" not in str(err.value)


def test_a_call_in_a_zoo_string_is_refused_and_never_evaluated(tmp_path: Path) -> None:
    marker = tmp_path / "evaluated"
    evil = f"dict(net_arch=__import__('os').system('touch {marker}'))"
    (tmp_path / "ppo.yml").write_text(
        f'CartPole-v1:\n  n_timesteps: 1000\n  policy_kwargs: "{evil}"\n'
    )
    with pytest.raises(OptionError) as err:
        zoo_settings("ppo", "CartPole-v1", directory=tmp_path)
    assert "refused, not evaluated" in str(err.value) and "__import__" in str(err.value)
    assert not marker.exists()
    for text in (
        "__import__('os')",
        "open('/etc/passwd')",
        "dict(**{'a': 1})",
        "(lambda: 1)()",
        "[1, 2][0]",
        "1 + 1",
        "nn.ReLU()",
        "getattr(nn, 'ReLU')",
    ):
        with pytest.raises(ValueError):
            parse_literal(text)
    assert parse_literal("dict(a=[1, -2.5], b=dict(pi=[8]), c=nn.ReLU)") == {
        "a": [1, -2.5],
        "b": {"pi": [8]},
        "c": "nn.ReLU",
    }


def test_the_users_keys_override_the_zoos_and_each_names_its_source() -> None:
    zoo = zoo_settings("td3", "Pendulum-v1")
    merged, resolved = merge({"learning_rate": 3e-4, "eval_every": 500}, zoo, zoo_defaults("td3"))
    sources = {r.key: r.source for r in resolved}
    assert merged["learning_rate"] == 3e-4 and sources["learning_rate"] == "user"
    assert sources["eval_every"] == "user" and sources["noise_std"] == "zoo"
    assert sources["buffer_size"] == "zoo" and merged["buffer_size"] == 200_000
    # what the zoo leaves out is SB3's default (what the zoo tuned over), not acg's
    assert sources["batch_size"] == "default" and merged["batch_size"] == 256
    assert [r.key for r in resolved] == sorted(merged)
    validate_options("td3", merged)
    text = "\n".join(show_lines(resolved, zoo))
    assert "  learning_rate            = 0.0003  (user)" in text
    assert '  noise_type               = "normal"  (zoo)' in text
    assert "zoo's suggested budget: 20,000 timesteps (not applied)" in text
    assert f"from rl_zoo3 {zoo.version} td3.yml [Pendulum-v1]" in text
    merged["policy_kwargs"]["net_arch"].append(1)  # the result is the caller's: no aliasing
    assert zoo.options["policy_kwargs"] == {"net_arch": [400, 300]}
    assert zoo_settings("td3", "Pendulum-v1").options["policy_kwargs"] == {"net_arch": [400, 300]}
    car = zoo_settings("ppo", "CarRacing-v3")
    shown = show_lines(merge({}, car, {})[1], car, own_wrappers=True)
    assert any("(not used: the parametriser's own wrappers are given)" in s for s in shown)


def test_sb3_defaults_are_the_installed_sb3s_and_cover_acgs_own() -> None:
    import stable_baselines3 as sb3

    for algorithm, table in SB3_DEFAULTS.items():
        params = inspect.signature(getattr(sb3, algorithm.upper())).parameters
        for key, value in table.items():
            default = params[key].default
            assert (default if default is not None else {}) == value, (algorithm, key)
        overridden = {k for k in ALGORITHM_DEFAULTS[algorithm] if k not in ACG_OPTIONS}
        assert overridden <= set(table), algorithm


def test_reading_the_zoo_imports_neither_rl_zoo3_nor_torch() -> None:
    code = (
        "import sys; from acg_sb3.zoo import zoo_settings; zoo_settings('ppo', 'CartPole-v1'); "
        "print(sorted(m for m in ('rl_zoo3', 'torch', 'stable_baselines3', 'optuna') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_zoos_cartpole_settings_train_a_ppo_learner(tmp_path: Path) -> None:
    zoo = zoo_settings("ppo", "CartPole-v1")
    merged, _ = merge({"eval_every": 256, "eval_episodes": 1}, zoo, zoo_defaults("ppo"))
    learner = PPOLearner(**merged)
    assert learner.options["n_envs"] == 8 and learner.options["learning_rate"] == "lin_0.001"
    factory = EnvFactory(GymSimulator(), Task.of({"id": 0.0}), {"id": "CartPole-v1"})
    out = learner.learn(spec(tmp_path, budget=512), factory, NullContext())
    assert out.timesteps == 512  # two rollouts of n_steps 32 x n_envs 8


# -- hyperparams = "zoo" in a config: what the loader will call ---------------------------------
def test_resolve_hyperparams_merges_checks_and_hands_the_wrappers_to_the_parametriser(
    tmp_path: Path,
) -> None:
    from acg_core.plugin.manager import PluginManager

    assert resolve_hyperparams("ppo", {"n_steps": 64}, "gymnasium", {"env_id": "x"}) is None
    done = resolve_hyperparams(
        "ppo", {"hyperparams": "zoo", "n_steps": 64}, "gymnasium", {"env_id": "CartPole-v1"}
    )
    assert done is not None and "hyperparams" not in done.learner_options
    assert done.learner_options["n_steps"] == 64 and done.learner_options["n_envs"] == 8
    PPOLearner(**done.learner_options)  # what the learner is built with
    assert any(line.startswith("  n_steps") and "(user)" in line for line in done.lines())
    # the zoo's env_wrapper becomes the parametriser's wrappers, which the parametriser takes
    (tmp_path / "ppo.yml").write_text(
        "CartPole-v1:\n  n_timesteps: 1000\n  policy: MlpPolicy\n  env_wrapper:\n"
        "    - gymnasium.wrappers.TimeLimit: {max_episode_steps: 100}\n"
    )
    wrapped = resolve_hyperparams(
        "ppo", {"hyperparams": "zoo"}, "gymnasium", {"env_id": "CartPole-v1"}, directory=tmp_path
    )
    assert wrapped is not None
    assert wrapped.parametriser_options["wrappers"] == [
        {"gymnasium.wrappers.TimeLimit": {"max_episode_steps": 100}}
    ]
    made = PluginManager(autoload=True).create(
        "parametriser", "gymnasium", wrapped.parametriser_options
    )
    assert [w.path for w in made.wrappers] == ["gymnasium.wrappers.TimeLimit"]
    own = {"env_id": "CartPole-v1", "wrappers": []}
    kept = resolve_hyperparams("ppo", {"hyperparams": "zoo"}, "gymnasium", own, directory=tmp_path)
    assert kept is not None and kept.parametriser_options["wrappers"] == []
    assert any("not used" in line for line in kept.lines())


def test_resolve_hyperparams_errors_name_the_key_and_the_zoo(tmp_path: Path) -> None:
    with pytest.raises(OptionError) as err:
        resolve_hyperparams("ppo", {"hyperparams": "optuna"}, "gymnasium", {"env_id": "x"})
    assert err.value.key == "hyperparams" and '"zoo"' in str(err.value.accepted)
    with pytest.raises(OptionError) as err:
        resolve_hyperparams("ddpg", {"hyperparams": "zoo"}, "pendulum", {})
    assert "gymnasium parametriser" in str(err.value)
    # a zoo value acg refuses says where it came from and how to override it
    (tmp_path / "ppo.yml").write_text("CartPole-v1:\n  n_timesteps: 1000\n  n_envs: 1000\n")
    cartpole, folder = {"env_id": "CartPole-v1"}, tmp_path
    with pytest.raises(OptionError) as err:
        resolve_hyperparams("ppo", {"hyperparams": "zoo"}, "gymnasium", cartpole, directory=folder)
    assert err.value.key == "n_envs" and "set n_envs in [learner] to override it" in str(err.value)
    done = resolve_hyperparams(
        "ppo",
        {"hyperparams": "zoo", "n_envs": 2},
        "gymnasium",
        {"env_id": "CartPole-v1"},
        directory=tmp_path,
    )
    assert done is not None and done.learner_options["n_envs"] == 2
