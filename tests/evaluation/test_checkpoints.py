"""Checkpoints over training (issue 23, item 4; the held-out test set's curve): the spec's
``checkpoint_every``, ``info["checkpoints"]`` checked as plugin output, the typed reader
``checkpoints_of``, the SB3 and toy learners that save them, and the learner contract's check.
Real parts: SB3 PPO on gymnasium's Pendulum-v1 and DDPG/PPO on the core's point mass."""

from __future__ import annotations

import dataclasses
import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from acg_toy import ToyLearner, ToyParametriser, ToySimulator

from acg_core.evaluation.checkpoints import Checkpoint, checkpoints_of
from acg_core.execution.api import run_job
from acg_core.execution.job import AttemptJob
from acg_core.files import FileDigest, sha256_of
from acg_core.interfaces import Attempt, AttemptOutcome, AttemptSpec, EnvFactory, NullContext
from acg_core.outcomes import OutcomeError, check_outcome
from acg_core.task import Task
from acg_core.testing import point_mass_factory
from acg_core.testing.learner_checks import LEARNER_CHECKS, check_learner_checkpoints

TASK = Task.of({"x": 1.0, "y": 1.0})


def _toy_factory() -> EnvFactory:
    return EnvFactory(ToySimulator(), TASK, ToyParametriser().physics(TASK))


def _spec(tmp_path: Path, every: int = 100, budget: int = 1000, **kw) -> AttemptSpec:
    return AttemptSpec(
        task=TASK,
        budget=budget,
        seed=0,
        threshold=1.0,
        policy_path=str(tmp_path / "p"),
        checkpoint_every=every,
        **kw,
    )


def _outcome(tmp_path: Path, checkpoints, *, files=None, timesteps: int = 1000) -> AttemptOutcome:
    names = files if files is not None else [str(tmp_path / f"p.ckpt-{t}") for t in (100, 200)]
    for name in names:
        Path(name).write_text("{}")
    policy = tmp_path / "p.final"
    policy.write_text("{}")
    return AttemptOutcome(
        solved=False,
        timesteps=timesteps,
        policy=str(policy),
        files=tuple(names),
        info={"checkpoints": checkpoints},
    )


# -- the outcome's checkpoints, checked as plugin output ----------------------------------------
def test_checkpoints_as_listed_are_accepted_and_made_plain(tmp_path: Path) -> None:
    a, b = str(tmp_path / "p.ckpt-100"), str(tmp_path / "p.ckpt-200")
    given = ((np.int64(100), a), (200, b))
    out = check_outcome(_outcome(tmp_path, given), _spec(tmp_path), "toy")
    assert out.info["checkpoints"] == [[100, a], [200, b]]
    assert all(type(t) is int for t, _ in out.info["checkpoints"])


def test_checkpoints_may_be_empty_or_absent_when_asked_for(tmp_path: Path) -> None:
    spec = _spec(tmp_path, every=5000)
    assert check_outcome(_outcome(tmp_path, []), spec, "toy").info["checkpoints"] == []
    plain = AttemptOutcome(solved=False, timesteps=10)
    assert "checkpoints" not in check_outcome(plain, spec, "toy").info


def test_checkpoints_the_attempt_did_not_ask_for_are_refused(tmp_path: Path) -> None:
    a = str(tmp_path / "p.ckpt-100")
    with pytest.raises(OutcomeError) as err:
        check_outcome(_outcome(tmp_path, [[100, a]], files=[a]), _spec(tmp_path, every=0), "toy")
    assert str(err.value).startswith("learner 'toy' returned info['checkpoints'] = [[100, ")
    assert "asked for no checkpoints" in str(err.value)


def _malformed(a: str, b: str) -> dict[str, object]:
    return {
        "not a list": {"100": a},
        "a string": a,
        "a point that is no pair": [[100]],
        "a point of three": [[100, a, 1]],
        "float timesteps": [[100.0, a]],
        "bool timesteps": [[True, a]],
        "string timesteps": [["100", a]],
        "timestep 0": [[0, a]],
        "before the first multiple": [[99, a]],
        "past the attempt's timesteps": [[100, a], [1001, b]],
        "decreasing": [[200, a], [100, b]],
        "the same timesteps twice": [[100, a], [100, b]],
        "two in one multiple": [[100, a], [150, b]],
        "a path not in files": [[100, a + ".other"]],
        "a path not a string": [[100, 7]],
        "the same path twice": [[100, a], [200, a]],
    }


@pytest.mark.parametrize("case", list(_malformed("a", "b")))
def test_each_malformed_checkpoint_list_is_the_attempts_error(tmp_path: Path, case: str) -> None:
    a, b = str(tmp_path / "p.ckpt-100"), str(tmp_path / "p.ckpt-200")
    if case == "a path not in files":
        Path(a + ".other").write_text("{}")
    value = _malformed(a, b)[case]
    with pytest.raises(OutcomeError) as err:
        check_outcome(_outcome(tmp_path, value), _spec(tmp_path), "toy")
    assert str(err.value).startswith("learner 'toy' returned info['checkpoints']"), err.value
    assert "accepted: " in str(err.value)


# -- the typed reader -----------------------------------------------------------------------------
def _attempt(info: dict, files: tuple[str, ...]) -> Attempt:
    return Attempt(
        method="scratch",
        iteration=0,
        task=TASK,
        prior=None,
        budget=1000,
        seed=0,
        solved=False,
        timesteps=1000,
        policy="policies/scratch/00-1_1-abc.toy.json",
        info=info,
        files=tuple(FileDigest(f, "0" * 64) for f in files),
    )


def test_checkpoints_of_gives_the_stored_relative_paths() -> None:
    rel = [
        "policies/scratch/00-1_1-abc.ckpt-500.toy.json",
        "policies/scratch/00-1_1-abc.ckpt-1000.toy.json",
    ]
    files = ("policies/scratch/00-1_1-abc.toy.json", *rel)
    given = [
        [500, "/home/u/run/" + rel[0]],
        [1000, "/tmp/acg-attempt-x/mirror/" + rel[1]],  # a Ray worker's copy of the run dir
    ]
    got = checkpoints_of(_attempt({"checkpoints": given}, files))
    assert got == (Checkpoint(500, rel[0]), Checkpoint(1000, rel[1]))
    assert checkpoints_of(_attempt({}, files)) == ()
    assert checkpoints_of(_attempt({"checkpoints": []}, files)) == ()


@pytest.mark.parametrize(
    "given",
    [
        "x",
        [[500]],
        [[500.5, "/r/policies/a.ckpt-500"]],
        [[500, "/r/policies/a.ckpt-500"], [500, "/r/policies/a.ckpt-500"]],
        [[500, "/r/policies/unrecorded.ckpt-500"]],
        [[500, None]],
    ],
)
def test_checkpoints_of_refuses_a_stored_list_it_cannot_read(given: object) -> None:
    with pytest.raises(ValueError, match=r"scratch iteration 0 task 1-1 .*info\['checkpoints'\]"):
        checkpoints_of(_attempt({"checkpoints": given}, ("policies/a.ckpt-500",)))


# -- the toy learner ------------------------------------------------------------------------------
def test_the_toy_saves_a_checkpoint_at_each_multiple_that_loads_as_a_prior(tmp_path: Path) -> None:
    toy = ToyLearner(eval_every=150, scratch_base=10**6)
    assert toy.checkpoints
    spec = _spec(tmp_path, every=400, budget=1000)
    out = check_outcome(toy.learn(spec, _toy_factory(), NullContext()), spec, "toy")
    # evaluations at 150, 300, ..., 900, 1000: the first at or past 400, 800
    points = out.info["checkpoints"]
    assert [t for t, _ in points] == [450, 900]
    assert [Path(p).name for _, p in points] == ["p.ckpt-450.toy.json", "p.ckpt-900.toy.json"]
    assert out.files == tuple(p for _, p in points)
    assert [json.loads(Path(p).read_text())["trained_timesteps"] for _, p in points] == [450, 900]
    final = json.loads(Path(str(out.policy)).read_text())
    assert final == {**json.loads(Path(points[0][1]).read_text()), "trained_timesteps": 1000}
    prior = dataclasses.replace(spec, prior_policy=points[0][1], checkpoint_every=0)
    assert toy.evaluate(prior, _toy_factory()).eval_timesteps == 150


def test_the_toy_without_checkpoint_every_writes_what_it_wrote(tmp_path: Path) -> None:
    toy = ToyLearner(eval_every=150, scratch_base=10**6)
    out = toy.learn(_spec(tmp_path, every=0), _toy_factory(), NullContext())
    assert out.files == () and "checkpoints" not in out.info
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toy.json"]
    assert Path(str(out.policy)).read_text() == json.dumps(
        {"learner": "toy", "task": TASK.params, "prior": None, "trained_timesteps": 1000}
    )


def test_a_learner_without_checkpoints_ignores_checkpoint_every(tmp_path: Path) -> None:
    toy = ToyLearner(eval_every=150, scratch_base=10**6)
    toy.checkpoints = False
    out = toy.learn(_spec(tmp_path, every=100), _toy_factory(), NullContext())
    assert out.files == () and "checkpoints" not in out.info
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toy.json"]


def test_an_attempt_through_the_engine_records_its_checkpoints(tmp_path: Path) -> None:
    """``run_job`` checks the outcome, records each checkpoint's SHA-256 and stores the list;
    ``checkpoints_of`` gives the checkpoints as paths relative to the run directory."""
    folder = tmp_path / "policies" / "scratch"
    folder.mkdir(parents=True)
    spec = dataclasses.replace(_spec(folder, every=400), policy_path=str(folder / "00-1_1-k"))
    toy = ToyLearner(eval_every=100, scratch_base=10**6)
    job = AttemptJob("scratch", 0, spec, toy, _toy_factory(), "k", str(tmp_path), "toy")
    attempt = run_job(job, NullContext())
    assert attempt.error is None
    got = checkpoints_of(attempt)
    names = [f"policies/scratch/00-1_1-k.ckpt-{t}.toy.json" for t in (400, 800)]
    assert got == (Checkpoint(400, names[0]), Checkpoint(800, names[1]))
    digests = {f.path: f.sha256 for f in attempt.files}
    assert digests[names[0]] == sha256_of(tmp_path / names[0])


def test_the_contract_check_runs_with_the_learner_contract_and_passes_the_toy(
    tmp_path: Path,
) -> None:
    assert check_learner_checkpoints in LEARNER_CHECKS
    check_learner_checkpoints(ToyLearner(eval_every=50), _toy_factory(), tmp_path, 500, 0.0)


class _Forgetful(ToyLearner):
    """Declares checkpoints and saves none."""

    def learn(self, spec, make_env, context):
        return super().learn(dataclasses.replace(spec, checkpoint_every=0), make_env, context)


class _Misnamed(ToyLearner):
    """Saves checkpoints under another name than ``<policy_path>.ckpt-<timesteps>``."""

    def learn(self, spec, make_env, context):
        out = super().learn(spec, make_env, context)
        moved = []
        for t, p in out.info.get("checkpoints", []):
            Path(p).rename(p.replace(".ckpt-", ".at-"))
            moved.append([t, p.replace(".ckpt-", ".at-")])
        return dataclasses.replace(
            out, files=tuple(p for _, p in moved), info={**out.info, "checkpoints": moved}
        )


@pytest.mark.parametrize(
    ("learner", "message"),
    [(_Forgetful, "saved them at []"), (_Misnamed, "named attempt.ckpt-")],
)
def test_the_contract_check_fails_a_learner_that_breaks_the_promise(
    tmp_path: Path, learner: type, message: str
) -> None:
    with pytest.raises(AssertionError, match=message.replace("[", r"\[").replace("]", r"\]")):
        check_learner_checkpoints(learner(eval_every=50), _toy_factory(), tmp_path, 500, 0.0)


# -- the SB3 learner --------------------------------------------------------------------------
def _pendulum() -> EnvFactory:
    from acg_gym import GymParametriser, GymSimulator

    p = GymParametriser(env_id="Pendulum-v1")
    task = Task.of({"m": 1.0, "l": 1.0})
    return EnvFactory(GymSimulator(), task, p.physics(task))


def _zip_member(path: str, name: str) -> bytes:
    with zipfile.ZipFile(path) as archive:
        return archive.read(name)


def _weights(path: str) -> dict:
    import torch

    return torch.load(io.BytesIO(_zip_member(path, "policy.pth")), weights_only=True)


PPO = dict(n_steps=64, batch_size=32, n_epochs=2, eval_every=400, eval_episodes=1)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_ppo_checkpoint_is_the_model_at_its_timestep_loaded_as_a_prior(tmp_path: Path) -> None:
    """PPO with VecNormalize on Pendulum-v1, 1,200 timesteps, a checkpoint every 400: the
    checkpoint at 400 holds the networks and normalisation statistics of an attempt of the
    same seed with a budget of 400 (which stops at that step), and ``evaluate`` with it as the
    prior gives that attempt's policy's return; the final policy's networks differ."""
    from acg_sb3 import PPOLearner
    from acg_sb3.vecenv import STATS_MEMBER

    learner = PPOLearner(normalize=True, **PPO)
    assert learner.checkpoints
    make_env = _pendulum()
    spec = AttemptSpec(
        task=make_env.task,
        budget=1200,
        seed=3,
        threshold=1e9,
        policy_path=str(tmp_path / "long"),
        checkpoint_every=400,
    )
    out = check_outcome(learner.learn(spec, make_env, NullContext()), spec, "ppo")
    points = out.info["checkpoints"]
    assert [t for t, _ in points] == [400, 800, 1200]
    assert [Path(p).name for _, p in points] == [f"long.ckpt-{t}.zip" for t in (400, 800, 1200)]
    assert out.files == tuple(p for _, p in points)

    short_spec = dataclasses.replace(
        spec, budget=400, policy_path=str(tmp_path / "short"), checkpoint_every=0
    )
    short = learner.learn(short_spec, make_env, NullContext())
    assert short.files == () and "checkpoints" not in short.info  # as before checkpoints
    first = points[0][1]
    for key, tensor in _weights(str(short.policy)).items():
        assert np.array_equal(tensor.numpy(), _weights(first)[key].numpy()), key
    assert _zip_member(first, STATS_MEMBER) == _zip_member(str(short.policy), STATS_MEMBER)
    final = _weights(str(out.policy))
    assert any(not np.array_equal(final[k].numpy(), v.numpy()) for k, v in _weights(first).items())
    assert _zip_member(points[-1][1], STATS_MEMBER) == _zip_member(str(out.policy), STATS_MEMBER)

    def screened(policy: str) -> float:
        probe = dataclasses.replace(spec, seed=11, prior_policy=policy, checkpoint_every=0)
        return learner.evaluate(probe, make_env).mean_return

    assert screened(first) == screened(str(short.policy))
    assert screened(points[-1][1]) == screened(str(out.policy))


@pytest.mark.slow
@pytest.mark.timeout(600)
@pytest.mark.parametrize("name", ["ppo", "ddpg"])
def test_the_sb3_learners_pass_the_checkpoint_contract(tmp_path: Path, name: str) -> None:
    from acg_sb3 import LEARNERS

    tiny = {"ppo": dict(n_steps=64, batch_size=32, n_epochs=2)}.get(
        name, dict(learning_starts=50, batch_size=32)
    )
    learner = LEARNERS[name](eval_every=100, eval_episodes=1, **tiny)
    check_learner_checkpoints(learner, point_mass_factory(), tmp_path, 200, 0.0)


@pytest.mark.slow
def test_an_sb3_learner_without_checkpoints_ignores_checkpoint_every(tmp_path: Path) -> None:
    from acg_sb3 import PPOLearner

    learner = PPOLearner(n_steps=32, batch_size=32, n_epochs=1, eval_every=50, eval_episodes=1)
    learner.checkpoints = False  # as the SBX backend's
    spec = AttemptSpec(
        task=point_mass_factory().task,
        budget=100,
        seed=0,
        threshold=1e9,
        policy_path=str(tmp_path / "p"),
        checkpoint_every=30,
    )
    out = learner.learn(spec, point_mass_factory(), NullContext())
    assert out.files == () and "checkpoints" not in out.info
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.zip"]


def test_the_sbx_and_batched_learners_do_not_declare_checkpoints() -> None:
    from acg_batched.learner import BatchedDDPGLearner
    from acg_sb3 import DDPGLearner, PPOLearner

    assert PPOLearner().checkpoints and DDPGLearner().checkpoints
    assert not PPOLearner(backend="jax").checkpoints
    assert not BatchedDDPGLearner().checkpoints
