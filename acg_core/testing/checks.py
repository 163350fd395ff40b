"""Contract checks as plain functions, usable without pytest.

Each ``check_*`` raises ``AssertionError`` with a message that says what is wrong and what the
contract asks for (see ``docs/plugins.md``). The ``*_CHECKS`` lists hold the individual checks so
that a runner (``acg plugins check``) can report each one.
"""

from __future__ import annotations

import json
import math
import pickle
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, cast

from acg_core.errors import OptionError
from acg_core.functional import FunctionalEnv, functional_form
from acg_core.interfaces import (
    EnvFactory,
    ParameterSpec,
    Parametriser,
    Simulator,
)
from acg_core.task import Task

if TYPE_CHECKING:  # gymnasium is imported when an environment is made
    from acg_core.testing.envs import PointMassEnv

__all__ = [
    "PARAMETRISER_CHECKS",
    "SIMULATOR_CHECKS",
    "PointMassSimulator",
    "check_parametriser",
    "check_simulator",
    "contract_failure",
    "point_mass_factory",
]

DOCS = "docs/plugins.md"


def contract_failure(message: str) -> AssertionError:
    """The error a broken contract raises: ``message`` and where the contract is written.
    Shared by the learner and cost checks (:mod:`acg_core.testing.learner_checks`)."""
    return AssertionError(f"{message} (see {DOCS})")


# --------------------------------------------------------------------------------------------
# parametriser
# --------------------------------------------------------------------------------------------
def _corner_tasks(p: Parametriser) -> tuple[Task, Task]:
    params = p.parameters()
    dims = p.default_dimensions()
    low = Task.of({d: params[d].low for d in dims})
    high = Task.of({d: params[d].high for d in dims})
    return low, high


def check_parameters_declared(p: Parametriser) -> None:
    params = p.parameters()
    if not isinstance(params, Mapping) or not params:
        raise contract_failure("parameters() must return a non-empty mapping name -> ParameterSpec")
    for name, spec in params.items():
        if not isinstance(spec, ParameterSpec) or spec.name != name:
            raise contract_failure(f"parameters()[{name!r}] must be a ParameterSpec named {name!r}")
        if not all(math.isfinite(v) for v in (spec.low, spec.default, spec.high)):
            raise contract_failure(f"parameter {name!r}: low, default and high must be finite")
        if not spec.low <= spec.default <= spec.high or spec.low == spec.high:
            raise contract_failure(
                f"parameter {name!r}: need low <= default <= high and low < high, got "
                f"{spec.low}, {spec.default}, {spec.high}"
            )
    dims = p.default_dimensions()
    if not dims or any(d not in params for d in dims):
        raise contract_failure(
            f"default_dimensions() {dims} must be non-empty parameters of the family"
        )


def check_physics_serialisable(p: Parametriser) -> None:
    for task in _corner_tasks(p):
        physics = p.physics(task)
        if not isinstance(physics, dict):
            raise contract_failure(f"physics({task.label}) must return a dict")
        try:
            json.dumps(physics)
        except (TypeError, ValueError) as exc:
            raise contract_failure(
                f"physics({task.label}) must be JSON-serialisable: {exc}"
            ) from None


def check_physics_depends_on_task(p: Parametriser) -> None:
    low, high = _corner_tasks(p)
    if p.physics(low) == p.physics(high):
        raise contract_failure(
            f"physics() gives the same constants for {low.label} and {high.label}: a task "
            "dimension must change the physics"
        )


def check_rejects_out_of_range(p: Parametriser) -> None:
    params = p.parameters()
    name = p.default_dimensions()[0]
    spec = params[name]
    bad = Task.of({name: spec.high + max(1.0, abs(spec.high))})
    try:
        p.validate(bad)
    except OptionError as exc:
        if exc.key != name:
            raise contract_failure(
                f"validate() must name the parameter {name!r}, named {exc.key!r}"
            ) from None
    else:
        raise contract_failure(
            f"validate() accepted {name} = {bad[name]} above its high {spec.high}; raise "
            "acg_core.errors.OptionError"
        )
    try:
        p.validate(Task.of({"no-such-parameter": 1.0}))
    except OptionError:
        pass
    else:
        raise contract_failure("validate() accepted an unknown parameter; raise OptionError")


def check_parametriser_picklable(p: Parametriser) -> None:
    clone = pickle.loads(pickle.dumps(p))
    for task in _corner_tasks(p):
        if clone.physics(task) != p.physics(task):
            raise contract_failure("a pickled copy of the parametriser gives other physics")


PARAMETRISER_CHECKS: list[Callable[[Parametriser], None]] = [
    check_parameters_declared,
    check_physics_serialisable,
    check_physics_depends_on_task,
    check_rejects_out_of_range,
    check_parametriser_picklable,
]


def check_parametriser(p: Parametriser) -> None:
    """Run every parametriser check."""
    if not isinstance(p, Parametriser):
        raise contract_failure(
            f"{type(p).__name__} does not subclass acg_core.interfaces.Parametriser"
        )
    for check in PARAMETRISER_CHECKS:
        check(p)


# --------------------------------------------------------------------------------------------
# simulator
# --------------------------------------------------------------------------------------------
def _rollout(env: Any, seed: int, steps: int) -> list[Any]:
    import numpy as np

    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace: list[Any] = [np.asarray(obs).copy()]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        trace.append((np.asarray(obs).copy(), float(reward)))
        if terminated or truncated:
            obs, _ = env.reset()
    return trace


def check_env_finite(sim: Simulator, physics: Mapping[str, Any]) -> None:
    """Observations and rewards are finite over 100 random steps (from ``reset(seed=0)``): a
    NaN or inf would be trained on, or stop a run."""
    from acg_core.finite_env import is_finite_observation

    env = sim.make_env(physics)
    try:
        obs, _ = env.reset(seed=0)
        env.action_space.seed(0)
        where = "reset()"
        for step in range(1, 101):
            if not is_finite_observation(obs):
                raise contract_failure(
                    f"non-finite observation at {where}: {obs!r}; return finite values"
                )
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            where = f"step {step}"
            if not math.isfinite(float(reward)):
                raise contract_failure(
                    f"non-finite reward at {where}: {reward!r}; return finite values"
                )
            if terminated or truncated:
                obs, _ = env.reset()
                where = f"reset() after step {step}"
    finally:
        env.close()


def check_env_api(sim: Simulator, physics: Mapping[str, Any]) -> None:
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    env = sim.make_env(physics)
    try:
        if not isinstance(env, gymnasium.Env):
            raise contract_failure(f"make_env() returned {type(env).__name__}, not a gymnasium.Env")
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


def check_env_deterministic(sim: Simulator, physics: Mapping[str, Any]) -> None:
    import numpy as np

    a, b = sim.make_env(physics), sim.make_env(physics)
    try:
        ta, tb = _rollout(a, 123, 20), _rollout(b, 123, 20)
    finally:
        a.close()
        b.close()
    for x, y in zip(ta, tb, strict=True):  # _rollout always returns steps + 1 entries
        xs = x if isinstance(x, tuple) else (x,)
        ys = y if isinstance(y, tuple) else (y,)
        for u, v in zip(xs, ys, strict=True):
            if not np.allclose(u, v):
                raise contract_failure(
                    "two environments reset with the same seed and given the same actions "
                    "diverged: seed every random source from reset(seed=...)"
                )


def check_envs_independent(sim: Simulator, physics: Mapping[str, Any]) -> None:
    import numpy as np

    a, b = sim.make_env(physics), sim.make_env(physics)
    try:
        a.reset(seed=7)
        b.reset(seed=7)
        # push one environment to the limit (a Box's high; a discrete space's last action)
        space = cast(Any, a.action_space)
        push = space.high if hasattr(space, "high") else space.start + space.n - 1
        for _ in range(5):
            a.step(push)
        ob2, *_ = b.step(np.zeros(b.action_space.shape, dtype=b.action_space.dtype))
        c = sim.make_env(physics)
        try:
            c.reset(seed=7)
            oc, *_ = c.step(np.zeros(c.action_space.shape, dtype=c.action_space.dtype))
        finally:
            c.close()
        if not np.allclose(ob2, oc):
            raise contract_failure(
                "stepping one environment changed another: make_env() must return "
                "independent environments (one physics client each)"
            )
    finally:
        a.close()
        b.close()


def check_simulator_picklable(sim: Simulator, physics: Mapping[str, Any]) -> None:
    clone = pickle.loads(pickle.dumps(sim))
    env = clone.make_env(physics)
    env.close()


def check_functional_declared(sim: Simulator, physics: Mapping[str, Any]) -> None:
    """A simulator that declares ``functional`` builds environments that offer the form, with
    the declared sizes; one that does not declare it offers none (a learner asks the flag and
    would never see it)."""
    env = sim.make_env(physics)
    try:
        form = functional_form(env)
        if sim.functional and form is None:
            raise contract_failure(
                f"{type(sim).__name__} declares functional = True, but its env's "
                "unwrapped.functional() gives no acg_core.functional.FunctionalEnv"
            )
        if not sim.functional and form is not None:
            raise contract_failure(
                f"{type(sim).__name__}'s env offers a functional form, but the simulator does "
                "not declare functional = True (learners would not use it)"
            )
        if form is not None:
            _check_form_sizes(type(sim).__name__, form, env)
    finally:
        env.close()


def _check_form_sizes(name: str, form: FunctionalEnv, env: Any) -> None:
    obs_size = int(math.prod(env.observation_space.shape))
    act_size = int(math.prod(env.action_space.shape))
    if (form.observation_size, form.action_size) != (obs_size, act_size):
        raise contract_failure(
            f"{name}: functional form's sizes (observation {form.observation_size}, action "
            f"{form.action_size}) differ from the env's spaces ({obs_size}, {act_size})"
        )


SIMULATOR_CHECKS: list[Callable[[Simulator, Mapping[str, Any]], None]] = [
    check_env_finite,
    check_env_api,
    check_env_deterministic,
    check_envs_independent,
    check_simulator_picklable,
    check_functional_declared,
]


def check_simulator(sim: Simulator, physics: Mapping[str, Any]) -> None:
    """Run every simulator check on environments built from ``physics``."""
    if not isinstance(sim, Simulator):
        raise contract_failure(
            f"{type(sim).__name__} does not subclass acg_core.interfaces.Simulator"
        )
    for check in SIMULATOR_CHECKS:
        check(sim, physics)


class PointMassSimulator(Simulator):
    """A simulator of :class:`~acg_core.testing.envs.PointMassEnv`, for learner checks."""

    def make_env(
        self, physics: Mapping[str, Any], *, render_mode: str | None = None
    ) -> PointMassEnv:
        from acg_core.testing.envs import PointMassEnv

        return PointMassEnv(
            mass=float(physics.get("mass", 1.0)),
            render_mode=render_mode,
            discrete=bool(physics.get("discrete", False)),
        )


def point_mass_factory(mass: float = 1.0, *, discrete: bool = False) -> EnvFactory:
    """The point mass's environment recipe; ``discrete=True``: ``Discrete(3)`` actions."""
    physics: dict[str, Any] = {"mass": mass, "discrete": True} if discrete else {"mass": mass}
    return EnvFactory(PointMassSimulator(), Task.of({"mass": mass}), physics)
