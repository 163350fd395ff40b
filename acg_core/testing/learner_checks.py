"""Contract checks for learners and cost functions."""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from acg_core.interfaces import (
    Attempt,
    AttemptOutcome,
    AttemptSpec,
    CostFunction,
    EnvFactory,
    Evaluation,
    Learner,
    NullContext,
)
from acg_core.outcomes import CHECKPOINTS, OutcomeError, check_outcome
from acg_core.task import Dimension, Task, TaskSpace
from acg_core.testing.checks import contract_failure
from acg_core.validate import is_finite_number

__all__ = [
    "COST_CHECKS",
    "LEARNER_CHECKS",
    "check_cost",
    "check_learner",
    "check_learner_acts",
    "check_learner_batch_cancels",
    "check_learner_batches",
    "check_learner_checkpoints",
    "check_learner_evaluates",
    "check_learner_scratch",
    "envs_per_step",
]

_UNREACHABLE = 1e12


def _spec(
    make_env: EnvFactory,
    workdir: Path,
    name: str,
    budget: int,
    threshold: float,
    seed: int = 0,
    prior: str | None = None,
) -> AttemptSpec:
    return AttemptSpec(
        task=make_env.task,
        budget=budget,
        seed=seed,
        threshold=threshold,
        policy_path=str(workdir / name),
        prior_policy=prior,
        prior_task=make_env.task if prior else None,
    )


def _check_outcome(out: Any, spec: AttemptSpec, ctx: NullContext) -> AttemptOutcome:
    if not isinstance(out, AttemptOutcome):
        raise contract_failure(f"learn() returned {type(out).__name__}, not AttemptOutcome")
    if not 0 <= out.timesteps <= spec.budget:
        raise contract_failure(
            f"learn() used {out.timesteps} timesteps with a budget of {spec.budget}"
        )
    steps = [t for t, _ in out.curve]
    if steps != sorted(steps) or any(t > spec.budget for t in steps):
        raise contract_failure(
            f"the learning curve's timesteps must be increasing and <= budget: {steps}"
        )
    if not all(math.isfinite(r) for _, r in out.curve):
        raise contract_failure("the learning curve holds a non-finite return")
    if out.solved:
        if not out.curve or out.curve[-1][1] < spec.threshold:
            raise contract_failure("solved=True, but the last evaluation is below the threshold")
        if out.curve[-1][0] != out.timesteps:
            raise contract_failure(
                "a solved attempt's timesteps must equal the solving evaluation's"
            )
    if out.policy is None or not Path(out.policy).exists():
        raise contract_failure(
            f"learn() must save its policy to a file and return its path, got {out.policy!r}"
        )
    reported = [t for t, _ in ctx.reports]
    if not reported:
        raise contract_failure("learn() never called context.report(timesteps, ...)")
    if reported != sorted(reported) or reported[-1] > spec.budget:
        raise contract_failure("context.report() timesteps must be non-decreasing and <= budget")
    return out


def envs_per_step(learner: Learner) -> int:
    """How many environments one step of ``learner`` moves: its declaration, an ``int`` >= 1
    as its attribute ``n_envs`` or, failing that, under ``"n_envs"`` in its mapping ``options``
    (as the SB3 learners hold their ``n_envs``); 1 for a learner that declares neither.

    :raises AssertionError: for a declaration that is not such a count.
    """
    declared = getattr(learner, "n_envs", None)
    options = getattr(learner, "options", None)
    if declared is None and isinstance(options, Mapping):
        declared = options.get("n_envs")
    if declared is None:
        return 1
    if not isinstance(declared, int) or isinstance(declared, bool) or declared < 1:
        raise contract_failure(
            f"{type(learner).__name__}.n_envs = {declared!r}: must be an int >= 1 (the "
            "environments one step of the learner moves)"
        )
    return declared


def check_learner_scratch(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    """An unsolved attempt (an unreachable threshold) trains its whole budget: exactly
    ``budget`` timesteps, or, for a learner that declares it steps ``n > 1`` environments at
    once (:func:`envs_per_step`), whose last step cannot be split, more than ``budget - n`` and
    at most ``budget`` (SB3 takes ``budget // n * n``)."""
    spec = _spec(make_env, workdir, "scratch", budget, _UNREACHABLE)
    ctx = NullContext()
    n = envs_per_step(learner)
    out = _check_outcome(learner.learn(spec, make_env, ctx), spec, ctx)
    if out.solved:
        raise contract_failure("solved an unreachable threshold")
    if n == 1 and out.timesteps != budget:
        raise contract_failure(
            f"an unsolved attempt must train the whole budget ({budget}), trained {out.timesteps}"
        )
    if not budget - n < out.timesteps <= budget:
        least = max(budget - n + 1, 0)
        raise contract_failure(
            f"an unsolved attempt of {n} environments a step must train the whole budget "
            f"({budget}): {least} or more, at most {budget}, as the last step of the "
            f"environments allows; trained {out.timesteps}"
        )


def check_learner_transfer(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    first = _spec(make_env, workdir, "prior", budget, threshold)
    prior = learner.learn(first, make_env, NullContext())
    spec = _spec(make_env, workdir, "transfer", budget, threshold, seed=1, prior=prior.policy)
    ctx = NullContext()
    _check_outcome(learner.learn(spec, make_env, ctx), spec, ctx)


def check_learner_deterministic(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    a = learner.learn(
        _spec(make_env, workdir, "det-a", budget, threshold, seed=5), make_env, NullContext()
    )
    b = learner.learn(
        _spec(make_env, workdir, "det-b", budget, threshold, seed=5), make_env, NullContext()
    )
    if (a.solved, a.timesteps, len(a.curve)) != (b.solved, b.timesteps, len(b.curve)) or not all(
        ta == tb and math.isclose(ra, rb, rel_tol=1e-6, abs_tol=1e-6)
        for (ta, ra), (tb, rb) in zip(a.curve, b.curve, strict=True)  # lengths compared above
    ):
        raise contract_failure(
            "the same spec (same seed) gave different outcomes: seed every random source "
            "from spec.seed"
        )


class _CancelAfterFirst(NullContext):
    def cancelled(self) -> bool:
        return bool(self.reports)


def check_learner_cancels(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    big = budget * 20
    spec = _spec(make_env, workdir, "cancel", big, _UNREACHABLE)
    out = learner.learn(spec, make_env, _CancelAfterFirst())
    if out.timesteps >= big:
        raise contract_failure("learn() ignored context.cancelled() and trained the whole budget")


def check_learner_picklable(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    pickle.loads(pickle.dumps(learner))
    pickle.loads(pickle.dumps(make_env))


def _evaluation(learner: Learner, spec: AttemptSpec, make_env: EnvFactory) -> Evaluation:
    out = learner.evaluate(spec, make_env)
    if not isinstance(out, Evaluation):
        raise contract_failure(f"evaluate() returned {type(out).__name__}, not Evaluation")
    if not is_finite_number(out.mean_return):
        raise contract_failure(f"evaluate() returned a non-finite mean_return {out.mean_return!r}")
    if not (isinstance(out.eval_timesteps, int) and out.eval_timesteps > 0):
        raise contract_failure(
            f"evaluate() must report the steps it took (> 0), got {out.eval_timesteps!r}"
        )
    return out


def check_learner_evaluates(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    """The optional ``evaluate()`` (zero-shot screening), when the learner offers it: a valid
    :class:`Evaluation` for a prior and for none, the same for the same seed, no file written,
    and, when an attempt on the same spec evaluates its prior at timestep 0, that return."""
    if not learner.evaluates:
        return
    prior = learner.learn(
        _spec(make_env, workdir, "eval-prior", budget, threshold), make_env, NullContext()
    )
    spec = _spec(
        make_env, workdir / "eval", "attempt", budget, threshold, seed=7, prior=prior.policy
    )
    (workdir / "eval").mkdir(exist_ok=True)
    a = _evaluation(learner, spec, make_env)
    b = _evaluation(learner, spec, make_env)
    if not math.isclose(a.mean_return, b.mean_return, rel_tol=1e-6, abs_tol=1e-6) or (
        a.eval_timesteps != b.eval_timesteps
    ):
        raise contract_failure(
            f"evaluate() of the same spec (seed 7) gave {a.mean_return} then {b.mean_return}: "
            "seed the evaluation from spec.seed"
        )
    _evaluation(learner, _spec(make_env, workdir / "eval", "scratch", budget, threshold), make_env)
    if any((workdir / "eval").iterdir()):
        raise contract_failure(
            "evaluate() wrote a file; it must not (it trains nothing and saves nothing)"
        )
    out = learner.learn(spec, make_env, NullContext())
    if (
        out.curve
        and out.curve[0][0] == 0
        and not math.isclose(out.curve[0][1], a.mean_return, rel_tol=1e-6, abs_tol=1e-6)
    ):
        raise contract_failure(
            f"the attempt on the same spec evaluated its prior at timestep 0 to "
            f"{out.curve[0][1]}, evaluate() to {a.mean_return}: evaluate() must be that "
            "evaluation (same seed, same episodes)"
        )


def _actions(learner: Learner, spec: AttemptSpec, make_env: EnvFactory, steps: int) -> list[Any]:
    import numpy as np

    policy = learner.policy(spec, make_env)
    env = make_env()
    try:
        obs, _ = env.reset(seed=11)
        actions = []
        for _ in range(steps):
            action = policy.act(obs)
            if not env.action_space.contains(np.asarray(action).astype(env.action_space.dtype)):
                raise contract_failure(
                    f"policy().act() gave {action!r}, outside {env.action_space}"
                )
            actions.append(np.asarray(action).tolist())
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                obs, _ = env.reset()
        return actions
    finally:
        env.close()


def check_learner_acts(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    """The optional ``policy()`` (``acg render``), when the learner offers it: a stored policy
    loads and acts inside the action space, deterministically (loaded twice, the same
    actions), writing no file."""
    if not learner.acts:
        return
    trained = learner.learn(
        _spec(make_env, workdir, "acts-policy", budget, threshold), make_env, NullContext()
    )
    if trained.policy is None:
        raise contract_failure("learn() saved no policy file for policy() to load")
    (workdir / "acts").mkdir(exist_ok=True)
    spec = _spec(make_env, workdir / "acts", "unused", budget, threshold, prior=trained.policy)
    first, again = _actions(learner, spec, make_env, 20), _actions(learner, spec, make_env, 20)
    if first != again:
        raise contract_failure("policy() loaded twice acted differently on the same observations")
    if any((workdir / "acts").iterdir()):
        raise contract_failure("policy() wrote a file; it must not (it only loads the policy)")


def _checkpoint_points(out: AttemptOutcome, spec: AttemptSpec) -> list[tuple[int, str]]:
    """The outcome's checkpoints as the engine reads them (:func:`check_outcome`'s rules),
    each a file next to ``spec.policy_path`` named ``<its name>.ckpt-<timesteps>...``."""
    try:
        checked = check_outcome(out, spec, "under check")
    except OutcomeError as exc:
        raise contract_failure(f"the engine refuses the outcome: {exc}") from None
    points = [(int(t), str(p)) for t, p in checked.info.get(CHECKPOINTS, [])]
    k, name = spec.checkpoint_every, Path(spec.policy_path).name
    for t, p in points:
        path, stem = Path(p), f"{name}.ckpt-{t}"
        rest = path.name[len(stem) :] if path.name.startswith(stem) else "-"
        if path.parent.resolve() != Path(spec.policy_path).parent.resolve() or not (
            rest == "" or rest.startswith(".")
        ):
            raise contract_failure(
                f"the checkpoint at {t} timesteps is {p}; accepted: a file next to "
                f"spec.policy_path named {name}.ckpt-{t} plus the policy's suffix"
            )
    every = [m * k for m in range(1, checked.timesteps // k + 1)]
    if every and (not points or points[-1][0] < every[-1]):
        raise contract_failure(
            f"an attempt of {checked.timesteps} timesteps asked for a checkpoint every {k} "
            f"saved them at {[t for t, _ in points]}; accepted: one at the first step at or "
            f"past each of {every}"
        )
    return points


def check_learner_checkpoints(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    """The optional checkpoints (``Learner.checkpoints``), when declared: asked for one every
    ``budget // 3`` timesteps, an unsolved attempt saves one at the first step at or past each
    multiple, next to its policy, listed in ``files`` and ``info["checkpoints"]`` as the
    engine accepts them; and a checkpoint loads as a prior, as the final policy does (through
    ``evaluate()`` when offered, else as a transfer's prior)."""
    if not learner.checkpoints:
        return
    (workdir / "ckpt").mkdir(exist_ok=True)
    spec = replace(
        _spec(make_env, workdir / "ckpt", "attempt", budget, _UNREACHABLE),
        checkpoint_every=max(budget // 3, 1),
    )
    ctx = NullContext()
    out = _check_outcome(learner.learn(spec, make_env, ctx), spec, ctx)
    points = _checkpoint_points(out, spec)
    if len(points) < 2:
        raise contract_failure(
            f"an attempt of {out.timesteps} timesteps asked for a checkpoint every "
            f"{spec.checkpoint_every} saved {len(points)}"
        )
    _, first = points[0]
    again = _spec(make_env, workdir, "ckpt-prior", budget, threshold, seed=3, prior=first)
    if learner.evaluates:
        _evaluation(learner, again, make_env)
    else:
        ctx = NullContext()
        _check_outcome(learner.learn(again, make_env, ctx), again, ctx)


def _batch(
    learner: Learner,
    specs: list[AttemptSpec],
    make_env: EnvFactory,
    contexts: list[NullContext],
) -> list[AttemptOutcome]:
    """``learn_batch``'s outcomes in member order, each checked like ``learn()``'s."""
    got: dict[int, AttemptOutcome] = {}
    for index, out in learner.learn_batch(specs, [make_env] * len(specs), contexts):
        if not isinstance(index, int) or not 0 <= index < len(specs) or index in got:
            raise contract_failure(
                f"learn_batch() yielded member {index!r}: yield each of 0..{len(specs) - 1} once"
            )
        got[index] = out
    if len(got) != len(specs):
        missing = sorted(set(range(len(specs))) - set(got))
        raise contract_failure(f"learn_batch() ended without an outcome for members {missing}")
    return [
        _check_outcome(got[i], spec, ctx)
        for i, (spec, ctx) in enumerate(zip(specs, contexts, strict=True))
    ]


def _same(a: AttemptOutcome, b: AttemptOutcome) -> bool:
    return (a.solved, a.timesteps, tuple(a.curve)) == (b.solved, b.timesteps, tuple(b.curve))


def _batch_specs(
    make_env: EnvFactory, workdir: Path, budget: int, threshold: float, tag: str
) -> list[AttemptSpec]:
    # different seeds, budgets and thresholds: each member's own, inside one batch
    return [
        _spec(make_env, workdir, f"{tag}-0", budget, _UNREACHABLE, seed=11),
        _spec(make_env, workdir, f"{tag}-1", max(budget // 2, 1), _UNREACHABLE, seed=12),
        _spec(make_env, workdir, f"{tag}-2", budget, threshold, seed=13),
    ]


def check_learner_batches(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    """The optional ``learn_batch()``, when offered: each member yielded once with a valid
    outcome, the same as the member's attempt alone (``learn()`` and a batch of one), and an
    unsolved member trains exactly its own budget."""
    if not learner.batches:
        return
    together = _batch_specs(make_env, workdir, budget, threshold, "batch")
    alone = _batch_specs(make_env, workdir, budget, threshold, "alone")
    outs = _batch(learner, together, make_env, [NullContext() for _ in together])
    for i, (spec, out) in enumerate(zip(alone, outs, strict=True)):
        ctx = NullContext()
        single = _check_outcome(learner.learn(spec, make_env, ctx), spec, ctx)
        if not _same(single, out):
            raise contract_failure(
                f"member {i} (seed {spec.seed}) inside a batch gave {out.timesteps} timesteps "
                f"and curve {list(out.curve)[:3]}..., alone {single.timesteps} and "
                f"{list(single.curve)[:3]}...: a member's outcome must depend only on its spec"
            )
        if spec.threshold == _UNREACHABLE and out.timesteps != spec.budget:
            raise contract_failure(
                f"member {i}: an unsolved member must train its whole budget ({spec.budget}), "
                f"trained {out.timesteps}"
            )
    first = _batch(learner, alone[:1], make_env, [NullContext()])[0]
    if not _same(first, outs[0]):
        raise contract_failure(
            "a batch of one gave another outcome than the same member inside a batch"
        )


def check_learner_batch_cancels(
    learner: Learner, make_env: EnvFactory, workdir: Path, budget: int, threshold: float
) -> None:
    """A member whose context is cancelled stops (masked) and the others are unchanged."""
    if not learner.batches:
        return
    big = budget * 20
    specs = _batch_specs(make_env, workdir, budget, threshold, "cancel")
    specs[0] = _spec(make_env, workdir, "cancel-0", big, _UNREACHABLE, seed=11)
    contexts = [_CancelAfterFirst(), NullContext(), NullContext()]
    outs = _batch(learner, specs, make_env, contexts)
    if outs[0].timesteps >= big:
        raise contract_failure(
            "learn_batch() ignored a member's context.cancelled() and trained its budget"
        )
    ctx = NullContext()
    alone = learner.learn(
        _spec(make_env, workdir, "cancel-alone", *_budget_threshold(specs[1]), seed=12),
        make_env,
        ctx,
    )
    if not _same(alone, outs[1]):
        raise contract_failure("cancelling one member changed another member's outcome")


def _budget_threshold(spec: AttemptSpec) -> tuple[int, float]:
    return spec.budget, spec.threshold


LEARNER_CHECKS: list[Callable[..., None]] = [
    check_learner_picklable,
    check_learner_scratch,
    check_learner_transfer,
    check_learner_cancels,
    check_learner_deterministic,
    check_learner_evaluates,
    check_learner_acts,
    check_learner_checkpoints,
    check_learner_batches,
    check_learner_batch_cancels,
]


_DETERMINISTIC = (
    check_learner_deterministic,
    check_learner_evaluates,
    check_learner_batches,
    check_learner_batch_cancels,
)


def check_learner(
    learner: Learner,
    make_env: EnvFactory,
    workdir: str | Path,
    *,
    budget: int = 500,
    threshold: float = 0.0,
    deterministic: bool = True,
) -> None:
    """Run every learner check with attempts of ``budget`` timesteps in ``workdir``.

    :param threshold: a return the learner can reach within ``budget`` or not; only the
        unreachable threshold of the scratch check is asserted on.
    :param deterministic: also check that the same seed gives the same outcome (and, for a
        learner that offers ``evaluate()``, the same evaluation).
    """
    if not isinstance(learner, Learner):
        raise contract_failure(
            f"{type(learner).__name__} does not subclass acg_core.interfaces.Learner"
        )
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    for check in LEARNER_CHECKS:
        if check in _DETERMINISTIC and not deterministic:
            continue
        check(learner, make_env, workdir, budget, threshold)


# --------------------------------------------------------------------------------------------
# cost
# --------------------------------------------------------------------------------------------
def _cost_space() -> TaskSpace:
    return TaskSpace([Dimension.linspace("a", 0.0, 1.0, 3), Dimension.linspace("b", 0.0, 1.0, 3)])


def _attempt(task: Task, timesteps: int, budget: int = 1000) -> Attempt:
    return Attempt(
        method="plan",
        iteration=1,
        task=task,
        prior=None,
        budget=budget,
        seed=0,
        solved=True,
        timesteps=timesteps,
        curve=((timesteps, 1.0),),
    )


def check_cost_finite(cost: CostFunction) -> None:
    space = _cost_space()
    for task in space.tasks:
        for t in (1, 500, 1000):
            value = cost.cost(_attempt(task, t), task, space.target, space)
            if not is_finite_number(value):
                raise contract_failure(
                    f"cost() returned {value!r} for {task.label}; return a finite float"
                )


def check_cost_deterministic(cost: CostFunction) -> None:
    space = _cost_space()
    task = space.tasks[4]
    a = cost.cost(_attempt(task, 300), task, space.target, space)
    b = cost.cost(_attempt(task, 300), task, space.target, space)
    clone = pickle.loads(pickle.dumps(cost))
    c = clone.cost(_attempt(task, 300), task, space.target, space)
    if not a == b == c:
        raise contract_failure(
            "cost() must be a pure function of its arguments (and survive pickling)"
        )


def check_cost_lower_bound(cost: CostFunction) -> None:
    """A lower bound, where the cost gives one, never exceeds the cost of an attempt that solved
    the task within the budget (exact skipping relies on it)."""
    space = _cost_space()
    for task in space.tasks:
        low = cost.lower_bound(task, space.target, space, 1000)
        if low is None:
            continue
        if not is_finite_number(low):
            raise contract_failure(
                f"lower_bound() returned {low!r} for {task.label}; return a finite float or None"
            )
        for t in (0, 1, 250, 500, 999, 1000):
            value = cost.cost(_attempt(task, t), task, space.target, space)
            if value < low:
                raise contract_failure(
                    f"lower_bound() = {low} for {task.label} exceeds cost() = {value} "
                    f"of an attempt solving it in {t} of 1000 timesteps; the bound must "
                    "hold for every T in [0, budget] (or return None)"
                )


COST_CHECKS: list[Callable[[CostFunction], None]] = [
    check_cost_finite,
    check_cost_deterministic,
    check_cost_lower_bound,
]


def check_cost(cost: CostFunction) -> None:
    """Run every cost check."""
    if not isinstance(cost, CostFunction):
        raise contract_failure(
            f"{type(cost).__name__} does not subclass acg_core.interfaces.CostFunction"
        )
    for check in COST_CHECKS:
        check(cost)
