"""``train_freq`` and ``gradient_steps`` in the batched learners, with SB3's meaning: a real
attempt of ``batched-ddpg`` (``-td3``, ``-sac``) on the pendulum, and SB3's own ``learn()``
from the same networks (the member's initial state converted to an SB3 zip), fed the
minibatches the member drew (and its TD3 smoothing noise, its SAC Gaussian draws), do their
gradient steps at the same timesteps and end with the same networks, targets and Adam states
-- at ``train_freq`` 2 with one gradient step, 1 with two, and (SB3's ``-1``) 2 with as many
as collected. The options are validated like the others (one line, exit 2)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jax")
pytest.importorskip("torch")

import jax
import torch
from acg_batched import BatchedDDPGLearner, BatchedSACLearner, BatchedTD3Learner
from acg_batched.convert import from_sb3, to_sb3
from acg_batched.ddpg import Minibatch
from acg_batched.policy import PolicyHeader, read_policy, write_policy
from acg_batched.program import Program
from acg_batched.replay import Replay
from acg_batched.training import _to_arrays, hyper_of

from acg_core.errors import OptionError
from acg_core.interfaces import NullContext

from .helpers import pendulum, spec

pytestmark = pytest.mark.slow

B, BUDGET, STARTS, SEED = 16, 40, 10, 3
OPTIONS = dict(
    learning_starts=STARTS,
    batch_size=B,
    eval_every=1000,
    eval_episodes=1,
    net_arch=[8, 8],
    buffer_size=1000,
    lanes=4,
)
LEARNERS = {"ddpg": BatchedDDPGLearner, "td3": BatchedTD3Learner, "sac": BatchedSACLearner}
SB3_CLASSES = {"ddpg": "DDPG", "td3": "TD3", "sac": "SAC"}


class _Record:
    """What the member did: each gradient step's timestep (the replay's size: it never
    wraps), minibatch and, for SAC, the sampling key the step split (TD3: its target
    smoothing noise)."""

    def __init__(self) -> None:
        self.times: list[int] = []
        self.batches: list[Minibatch] = []
        self.keys: list[np.ndarray] = []
        self.noise: list[np.ndarray] = []


def _batched_run(tmp_path, monkeypatch, algorithm, freq, steps):
    record = _Record()
    sample_into = Replay.sample_into

    def recording_sample(self, rng, batch, lane):
        sample_into(self, rng, batch, lane)
        record.times.append(self.size)
        record.batches.append(Minibatch(*(np.array(x[lane]) for x in batch[:5])))

    monkeypatch.setattr(Replay, "sample_into", recording_sample)
    if algorithm != "ddpg":
        step = Program.step

        def recording_step(self, state, batch, next_input, train):
            if train[0] and algorithm == "sac":
                record.keys.append(np.array(state.key[0]))
            if train[0] and algorithm == "td3":
                record.noise.append(np.array(batch.noise[0]))
            return step(self, state, batch, next_input, train)

        monkeypatch.setattr(Program, "step", recording_step)
    learner = LEARNERS[algorithm](**OPTIONS, train_freq=freq, gradient_steps=steps)
    make_env = pendulum()
    outcome = learner.learn(spec(tmp_path, "batched", SEED, budget=BUDGET), make_env, NullContext())
    monkeypatch.undo()
    # the member's initial state, as the attempt built it from its seed
    program = Program.of(hyper_of(learner.options), 4)
    env = make_env()
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    header = PolicyHeader(
        obs_dim, act_dim, (8, 8), (-1.0,) * act_dim, (1.0,) * act_dim, {}, algorithm=algorithm
    )
    first = _to_arrays(program.init(SEED, obs_dim, act_dim))
    initial = write_policy(str(tmp_path / "initial.npz"), first, header)
    zipped = to_sb3(
        initial,
        str(tmp_path / "initial.zip"),
        observation_space=env.observation_space,
        action_space=env.action_space,
    )
    return outcome, record, zipped, env, float(learner.options["learning_rate"])


def _sb3_run(tmp_path, monkeypatch, algorithm, freq, steps, record, zipped, env, lr):
    import stable_baselines3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.type_aliases import (
        ReplayBufferSamples,
        TrainFreq,
        TrainFrequencyUnit,
    )

    model = getattr(stable_baselines3, SB3_CLASSES[algorithm]).load(zipped, env=env, device="cpu")
    model.learning_starts, model.batch_size = STARTS, B
    model.train_freq = TrainFreq(freq, TrainFrequencyUnit.STEP)
    model.gradient_steps = steps
    model.lr_schedule = lambda _: lr
    model.set_logger(configure(None, []))
    batches, times = list(record.batches), []

    def sample(*args, **kwargs):
        times.append(model.num_timesteps)
        b = batches.pop(0)
        t = lambda x: torch.as_tensor(x).reshape(B, -1)  # noqa: E731
        return ReplayBufferSamples(t(b.obs), t(b.action), t(b.next_obs), t(b.done), t(b.reward))

    monkeypatch.setattr(model.replay_buffer, "sample", sample)
    if algorithm == "sac":  # the member's draws in SB3's order: the actor's, the next action's
        draws = []
        for key in record.keys:
            _, k_pi, k_next, _ = jax.random.split(jax.numpy.asarray(key), 4)
            draws += [np.array(jax.random.normal(k, (B, 1))) for k in (k_pi, k_next)]
        rsample = torch.distributions.Normal.rsample

        def drawn(self, sample_shape=torch.Size()):  # noqa: B008 (torch's signature)
            if self.loc.shape[0] != B:  # collecting: the action does not matter here
                return rsample(self, sample_shape)
            return self.loc + self.scale * torch.as_tensor(draws.pop(0))

        monkeypatch.setattr(torch.distributions.Normal, "rsample", drawn)
    if algorithm == "td3":  # the member's target smoothing noise, as SB3's normal_ draws it
        noises = list(record.noise)
        normal_ = torch.Tensor.normal_

        def smoothing(self, mean=0.0, std=1.0, *, generator=None):
            if tuple(self.shape) != (B, 1):
                return normal_(self, mean, std, generator=generator)
            return self.copy_(torch.as_tensor(noises.pop(0)))

        monkeypatch.setattr(torch.Tensor, "normal_", smoothing)

    class Budget(BaseCallback):  # the attempt's rule: the step at the budget is the last
        def _on_step(self) -> bool:
            return self.num_timesteps < BUDGET

    model.learn(total_timesteps=BUDGET, callback=Budget())
    assert not batches  # SB3 took every minibatch the member drew, no more
    model.save(tmp_path / "after.zip")
    theirs, _ = read_policy(from_sb3(str(tmp_path / "after.zip"), str(tmp_path / "after.npz")))
    return theirs, times


def _expected_times(freq: int, steps: int) -> list[int]:
    """SB3's schedule: after each rollout of ``freq`` steps past ``learning_starts``,
    ``steps`` gradient steps (-1: ``freq``); none after the budget's step."""
    per = freq if steps == -1 else steps
    return [t for t in range(freq, BUDGET, freq) if t > STARTS for _ in range(per)]


@pytest.mark.parametrize("algorithm", ["ddpg", "td3", "sac"])
@pytest.mark.parametrize("freq,steps", [(2, 1), (1, 2), (2, -1)])
def test_updates_are_sb3s_step_for_step(tmp_path, monkeypatch, algorithm, freq, steps):
    outcome, record, zipped, env, lr = _batched_run(tmp_path, monkeypatch, algorithm, freq, steps)
    assert outcome.timesteps == BUDGET  # the budget is exact
    assert record.times == _expected_times(freq, steps)
    theirs, times = _sb3_run(tmp_path, monkeypatch, algorithm, freq, steps, record, zipped, env, lr)
    assert times == record.times
    mine, _ = read_policy(outcome.policy)
    assert set(theirs) == set(mine)
    for name, value in mine.items():
        np.testing.assert_allclose(theirs[name], value, rtol=1e-4, atol=1e-5, err_msg=name)


@pytest.mark.parametrize(
    "options,key",
    [
        ({"train_freq": 0}, "train_freq"),
        ({"train_freq": [2, "episode"]}, "train_freq"),
        ({"train_freq": [2, "steps"]}, "train_freq"),
        ({"train_freq": True}, "train_freq"),
        ({"gradient_steps": 0}, "gradient_steps"),
        ({"gradient_steps": -2}, "gradient_steps"),
        ({"gradient_steps": 1.5}, "gradient_steps"),
        ({"train_freq": 2, "on_device": True}, "train_freq"),
        ({"gradient_steps": 2, "on_device": True}, "gradient_steps"),
    ],
)
def test_update_options_are_checked(options, key):
    with pytest.raises(OptionError) as raised:
        BatchedDDPGLearner(**options)
    assert raised.value.key == key
    assert "unknown option" not in str(raised.value)  # a known option, its value refused
    assert "integer" in str(raised.value.accepted) or "on_device" in str(raised.value.accepted)


def test_the_episode_unit_is_refused_in_one_line():
    with pytest.raises(OptionError, match="not every n episodes"):
        BatchedSACLearner(train_freq=[4, "episode"])
    learner = BatchedDDPGLearner(train_freq=[2, "step"], gradient_steps=-1)
    assert (learner.options["train_freq"], learner.options["gradient_steps"]) == (2, -1)


def test_a_member_at_another_ratio_is_the_same_alone_and_in_a_batch(tmp_path):
    """SAC (its key advances at every environment step and gradient step) at
    ``train_freq = 2, gradient_steps = 2``, beside a transfer (no warm-up: it trains while
    the others do not)."""
    from .helpers import TINY, curve_key, run_batch

    sac = BatchedSACLearner(**TINY, train_freq=2, gradient_steps=2)
    alone = sac.learn(spec(tmp_path, "alone", seed=7, budget=300), pendulum(), NullContext())
    assert alone.timesteps == 300
    batch = [
        spec(tmp_path, "b0", seed=1, budget=300),
        spec(tmp_path, "b1", seed=7, budget=300),
        spec(tmp_path, "b2", seed=2, budget=300, prior=alone.policy),
        spec(tmp_path, "b3", seed=3, budget=300),
    ]
    outcomes = run_batch(sac, batch)
    assert curve_key(outcomes[1]) == curve_key(alone)
    assert outcomes[2].info["transfer"]


@pytest.mark.parametrize(
    "learner,key,words",
    [
        ({"train_freq": [2, "episode"]}, "train_freq", "not every n episodes"),
        ({"gradient_steps": 2, "on_device": True}, "gradient_steps", "one gradient step per"),
    ],
)
def test_a_refused_ratio_is_one_line_and_exit_2(tmp_path, learner, key, words):
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    from acg_core.testing.kit import config, to_toml

    path = tmp_path / "bad.toml"
    path.write_text(to_toml(config("tiny-batched", learner=learner)))
    exe = shutil.which("acg", path=str(Path(sys.executable).parent)) or "acg"
    proc = subprocess.run(
        [exe, "config", "check", str(path)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert f"learner.{key}" in lines[0] and "bad.toml" in lines[0] and words in lines[0]
