"""What differs between the six SB3 learners, from the one table (``acg_sb3.algorithms``):
the action spaces each takes (checked when the config is checked, exit 2), the options that
apply only to some, DQN's exploration on transfer, and TensorBoard logging."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import stable_baselines3
from acg_sb3 import ALGORITHMS, LEARNERS, DQNLearner, PPOLearner
from acg_sb3.backends import algorithm_class
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.errors import OptionError
from acg_core.interfaces import NullContext
from acg_core.plugin.manager import PluginManager

from . import sb3_helpers
from .sb3_helpers import point_factory, spec
from .sb3_options import learner

runner = CliRunner()
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_table_names_every_registered_sb3_learner_and_its_class() -> None:
    pm = PluginManager(autoload=True)
    sb3 = {c.name for c in pm.components("learner") if c.plugin == "sb3"}
    assert sb3 == set(ALGORITHMS) == set(LEARNERS) == {"ddpg", "td3", "sac", "ppo", "a2c", "dqn"}
    for name, record in ALGORITHMS.items():
        assert algorithm_class(name, "torch") is getattr(stable_baselines3, record.class_name)
        assert LEARNERS[name].algorithm == name


@pytest.mark.parametrize(
    "name, box, discrete",
    [("ddpg", True, False), ("sac", True, False), ("ppo", True, True), ("a2c", True, True),
     ("dqn", False, True)],
)  # fmt: skip
def test_action_spaces(name: str, box: bool, discrete: bool) -> None:
    import gymnasium as gym

    record = ALGORITHMS[name]
    assert record.accepts(gym.spaces.Box(-1, 1, (1,))) is box
    assert record.accepts(gym.spaces.Discrete(2)) is discrete


@pytest.mark.parametrize(
    "name, key, value, piece",
    [
        ("ppo", "carry_replay_buffer", True, "on-policy: it has no replay buffer"),
        ("a2c", "carry_replay_buffer", True, "on-policy: it has no replay buffer"),
        ("ppo", "transfer_learning_starts", 100, "on-policy"),
        ("ppo", "noise_std", 0.1, "no action noise"),
        ("dqn", "noise_std", 0.1, "epsilon"),
        ("dqn", "transfer_critic_burn_in", 10, "no actor and critic"),
        ("a2c", "backend", "jax", "SBX offers no A2C"),
        ("ppo", "tensorboard_log", "/tmp/x", "tensorboard = true"),
        ("ppo", "ent_coef", "auto", "invalid value"),
        ("ppo", "learning_starts", 10, "unknown option"),
        ("dqn", "exploration_final_eps", 1.5, "invalid value"),
        ("ppo", "policy_kwargs", {"net_arch": {"pi": [8], "xx": [8]}}, "network architecture"),
    ],
)
def test_options_that_do_not_apply_are_refused(name, key, value, piece) -> None:
    with pytest.raises(OptionError) as err:
        LEARNERS[name](**{key: value})
    assert err.value.key.split(".")[0] == key and piece in str(err.value)


def test_options_that_apply_are_kept() -> None:
    ppo = PPOLearner(n_steps=128, n_epochs=4, policy_kwargs={"net_arch": {"pi": [8], "vf": [8]}})
    assert ppo.options["n_steps"] == 128 and ppo.options["carry_replay_buffer"] is False
    dqn = DQNLearner(carry_replay_buffer=True, transfer_learning_starts=50)
    assert dqn.options["carry_replay_buffer"] and dqn.options["buffer_size"] == 100_000


def test_tensorboard_without_the_package_is_refused(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "tensorboard", None)  # find_spec gives None: not installed
    with pytest.raises(OptionError) as err:
        PPOLearner(tensorboard=True)
    assert err.value.key == "tensorboard" and "pip install 'acg[tensorboard]'" in str(err.value)
    assert PPOLearner(tensorboard=False).options["tensorboard"] is False


def _config(tmp_path: Path, example: str, name: str) -> Path:
    text = (EXAMPLES / example).read_text()
    head, _, _ = text.partition("[learner]")
    path = tmp_path / f"{name}-{example}"
    path.write_text(head + f'[learner]\nname = "{name}"\n')
    return path


@pytest.mark.parametrize(
    "example, name, space, accepted",
    [
        ("pendulum_classic.toml", "dqn", "Box(-2.0, 2.0, (1,), float32)", "ddpg, td3, sac, ppo"),
        ("cartpole.toml", "ddpg", "Discrete(2)", "ppo, a2c, dqn"),
    ],
)
def test_a_learner_that_cannot_act_in_the_action_space_exits_2_before_training(
    tmp_path: Path, example: str, name: str, space: str, accepted: str
) -> None:
    cfg = _config(tmp_path, example, name)
    out = tmp_path / "out"
    for argv in (
        ["config", "check", str(cfg)],
        ["plan", str(cfg), "--out", str(out), "--plain"],
        ["baseline", "scratch", str(cfg), "--out", str(out), "--plain"],
        ["study", str(cfg), "--seeds", "1", "--out", str(out), "--plain"],
    ):
        res = runner.invoke(app, argv)
        assert res.exit_code == 2, (argv, res.output)
        lines = [line for line in res.output.splitlines() if line.strip()]
        assert len(lines) == 1 and "Traceback" not in res.output, res.output
        for piece in (str(cfg), f"learner.name = '{name}'", space, accepted):
            assert piece in lines[0], (piece, lines[0])
    assert not out.exists()


def test_dqn_transfer_acts_greedily_with_the_prior_from_step_0(tmp_path: Path) -> None:
    """DQN's epsilon schedule starts at 1 (uniformly random actions): on transfer it starts at
    exploration_final_eps instead, as learning_starts becomes 0."""
    prior_out = learner("dqn").learn(
        spec(tmp_path, "prior", budget=150), point_factory(discrete=True), NullContext()
    )
    prior = stable_baselines3.DQN.load(prior_out.policy, device="cpu")
    sb3_helpers.ACTIONS.clear()
    transfer = DQNLearner(
        eval_every=500,
        eval_episodes=1,
        learning_starts=1000,
        exploration_final_eps=0.0,
        transfer_learning_starts=60,  # no update: every action must be the prior's greedy one
    )
    transfer.learn(
        spec(tmp_path, budget=60, prior=str(prior_out.policy)),
        point_factory(record=True, discrete=True),
        NullContext(),
    )
    first = min(env_id for env_id, _, _ in sb3_helpers.ACTIONS)
    steps = [(o, a) for env_id, o, a in sb3_helpers.ACTIONS if env_id == first]
    assert len(steps) == 60
    expected = [int(prior.predict(o, deterministic=True)[0]) for o, _ in steps]
    assert [int(a[0]) for _, a in steps] == expected
    model = transfer.build_model(
        spec(tmp_path, budget=60, prior=str(prior_out.policy)), point_factory(discrete=True)()
    )
    assert model.exploration_initial_eps == model.exploration_final_eps == 0.0
    assert model.learning_starts == 0
    scratch = transfer.build_model(spec(tmp_path, budget=60), point_factory(discrete=True)())
    assert scratch.exploration_initial_eps == 1.0 and scratch.learning_starts == 1000


def test_tensorboard_writes_one_run_per_attempt_in_its_log_dir(tmp_path: Path) -> None:
    pytest.importorskip("tensorboard")
    from dataclasses import replace

    ppo = learner("ppo", tensorboard=True)
    log = tmp_path / "tensorboard" / "plan-01-1-s7"
    out = ppo.learn(
        replace(spec(tmp_path, budget=128), log_dir=str(log)), point_factory(), NullContext()
    )
    assert out.timesteps == 128
    runs = list((tmp_path / "tensorboard").iterdir())
    assert [p.name for p in runs] == ["plan-01-1-s7_1"]
    assert any(runs[0].glob("events.out.tfevents.*"))
    # with tensorboard = false (the default) nothing is written, log_dir or not
    quiet = replace(spec(tmp_path, "b", budget=64), log_dir=str(tmp_path / "quiet" / "run"))
    learner("ppo").learn(quiet, point_factory(), NullContext())
    assert not (tmp_path / "quiet").exists()


def test_an_unbounded_box_action_space_is_refused_before_training() -> None:
    """SB3 asserts finite action bounds at its first attempt; acg refuses the space first."""
    from gymnasium import spaces

    with pytest.raises(OptionError, match="infinite bound"):
        LEARNERS["sac"]().check_spaces(
            spaces.Box(-1.0, 1.0, (3,)), spaces.Box(-float("inf"), float("inf"), (1,)), "1.0"
        )
    LEARNERS["sac"]().check_spaces(spaces.Box(-1.0, 1.0, (3,)), spaces.Box(-2.0, 2.0, (1,)), "1")


def test_config_check_refuses_a_wrapper_that_unbounds_the_actions(tmp_path) -> None:
    """``gymnasium.wrappers.ClipAction`` makes the action space Box(-inf, inf): ``acg config
    check`` refuses it in one line instead of the run failing at its first attempt."""
    from acg_core.testing.kit import acg, error_line, write_config

    path = write_config(
        tmp_path,
        "tiny-gymnasium",
        space={"initial": {"length": None, "l": 1.0}, "target": {"length": None, "l": 1.2}},
        parametriser={"env_id": "Pendulum-v1", "wrappers": ["gymnasium.wrappers.ClipAction"]},
        learner={"name": "sac", "n_steps": None, "batch_size": None},
    )
    line = error_line(acg("config", "check", path))
    assert "infinite bound" in line and "ClipAction" in line, line
