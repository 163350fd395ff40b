"""``batched-sac`` is SB3's SAC step for step: from the same networks (a batched-sac member
converted to an SB3 SAC zip), on the same minibatch and the same Gaussian draws, one gradient
step of :func:`acg_batched.sac._update` and one of SB3's ``SAC.train`` leave the same actor,
log-std head, critics, critic targets, Adam states and entropy coefficient."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jax")
pytest.importorskip("torch")

import jax
import jax.numpy as jnp
import torch
from acg_batched.convert import from_sb3, to_sb3
from acg_batched.ddpg import Hyper, Minibatch
from acg_batched.policy import PolicyHeader, read_policy, write_policy
from acg_batched.program import Program
from acg_batched.sac import _update, sampling_key
from acg_batched.training import _to_arrays

pytestmark = pytest.mark.slow

OBS, ACT, B = 5, 2, 16


@pytest.mark.parametrize("ent_coef_auto", [True, False])
def test_one_gradient_step_is_sb3s(tmp_path, monkeypatch, ent_coef_auto):
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.type_aliases import ReplayBufferSamples

    hyper = Hyper(
        learning_rate=1e-3,
        batch_size=B,
        tau=0.005,
        gamma=0.99,
        actor_arch=(8, 8),
        critic_arch=(8, 8),
        n_critics=2,
        algorithm="sac",
        ent_coef_auto=ent_coef_auto,
        ent_coef_init=1.0 if ent_coef_auto else 0.2,
    )
    member = Program(hyper, 1).init(11, OBS, ACT)
    header = PolicyHeader(OBS, ACT, (8, 8), (-1.0,) * ACT, (1.0,) * ACT, {}, algorithm="sac")
    before = write_policy(str(tmp_path / "before.npz"), _to_arrays(member), header)
    rng = np.random.default_rng(0)
    batch = Minibatch(
        obs=rng.normal(size=(B, OBS)).astype(np.float32),
        action=rng.uniform(-1, 1, size=(B, ACT)).astype(np.float32),
        reward=rng.normal(size=B).astype(np.float32),
        next_obs=rng.normal(size=(B, OBS)).astype(np.float32),
        done=(rng.uniform(size=B) < 0.2).astype(np.float32),
    )
    k_pi, k_next = jax.random.split(sampling_key(5))
    ours = _update(jax.tree.map(jnp.asarray, member), batch, k_pi, k_next, hyper)

    # SB3: the same networks, the same minibatch, the same standard normal draws, in its order
    model = SAC.load(to_sb3(before, str(tmp_path / "sb3.zip")), device="cpu")
    if not ent_coef_auto:
        model.ent_coef_optimizer = None
        model.ent_coef_tensor = torch.tensor(0.2)
    model.lr_schedule = lambda _: hyper.learning_rate
    model.set_logger(configure(None, []))
    draws = [np.array(jax.random.normal(k, (B, ACT))) for k in (k_pi, k_next)]

    def rsample(self, sample_shape=torch.Size()):  # noqa: B008 (torch's signature)
        return self.loc + self.scale * torch.as_tensor(draws.pop(0))

    monkeypatch.setattr(torch.distributions.Normal, "rsample", rsample)
    tensor = lambda x: torch.as_tensor(x).reshape(B, -1)  # noqa: E731
    samples = ReplayBufferSamples(
        tensor(batch.obs),
        tensor(batch.action),
        tensor(batch.next_obs),
        tensor(batch.done),
        tensor(batch.reward),
    )
    monkeypatch.setattr(model.replay_buffer, "sample", lambda *a, **k: samples)
    model.train(gradient_steps=1, batch_size=B)
    assert not draws  # both draws used: the actor's sample and the next action's
    model.save(tmp_path / "after.zip")
    theirs, _ = read_policy(from_sb3(str(tmp_path / "after.zip"), str(tmp_path / "after.npz")))

    mine = _to_arrays(jax.tree.map(np.asarray, ours))
    assert set(theirs) == set(mine)
    for name, value in mine.items():
        if not ent_coef_auto and name.startswith((".log_ent_coef", ".ent_coef_opt")):
            continue  # SB3 keeps a fixed coefficient as ent_coef_tensor, no optimiser
        np.testing.assert_allclose(theirs[name], value, rtol=2e-5, atol=2e-6, err_msg=name)
    moved = np.abs(mine[".actor[2][0]"] - _to_arrays(member)[".actor[2][0]"]).max()
    assert moved > 1e-5  # the step did change the actor
