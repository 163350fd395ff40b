"""The MJX backend: the MuJoCo backend's model, stepped by ``mujoco.mjx`` in pure JAX.

The model is :func:`acg_pendulum.mujoco_backend.build_spec`'s, compiled and put on the device
with ``mjx.put_model``; nothing about the physics is written twice. Two ways to use it:

* :class:`MjxPendulum`, the functional form (:class:`acg_core.functional.FunctionalEnv`):
  ``reset(params, key)`` and ``step(params, state, action)`` as pure functions of a
  :class:`MjxParams` record (the task's ``mjx.Model`` and its reward/noise constants) and an
  :class:`MjxState`. Tasks of a family share the model's topology, so their records stack along
  a leading axis and ``jax.vmap`` steps them together inside one compiled program.
* :class:`MjxBackend`, the :class:`acg_pendulum.env.Backend` of the gym env with
  ``backend="mjx"``: the same jitted step, one environment at a time (slow, but every learner
  works with it), its functional form one call away (``env.unwrapped.functional()``).

What the step computes -- frame skip, observation (its ``context`` included), reward,
termination, reset noise -- is :mod:`acg_pendulum.env`'s, in ``float32`` (JAX's default)
instead of ``float64``; the agreement with CPU MuJoCo is measured in
``tests/pendulum/test_mjx_agrees.py``, ``tests/pendulum/test_mjx_context.py`` and
``docs/pendulum.md``.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import io
import logging
from collections.abc import Hashable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from acg_core.errors import OptionError

from .constants import PENALTY_HEIGHT, REFERENCE_HEIGHT, TERMINATION_HEIGHT
from .context import check_context, context_values
from .mujoco_backend import MujocoBackend, build_spec


def _import_mjx() -> Any:
    """``mujoco.mjx``, with what its import prints (``Failed to import warp: ...``: MJX's
    optional GPU backend, absent here) sent to the ``acg`` logger at debug level instead of
    stdout, where it mixed with acg's own output."""
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        from mujoco import mjx as module
    for line in printed.getvalue().splitlines():
        logging.getLogger("acg").debug("mujoco.mjx: %s", line)
    return module


if TYPE_CHECKING:
    from mujoco import mjx
else:
    mjx = _import_mjx()

__all__ = ["MJX_INTEGRATORS", "MjxBackend", "MjxParams", "MjxPendulum", "MjxState", "put_model"]

#: the integrators MJX implements (of :data:`acg_pendulum.mujoco_backend.INTEGRATORS`)
MJX_INTEGRATORS = ("RK4", "Euler", "implicitfast")
_VELOCITY_CLIP = 10.0


class MjxParams(NamedTuple):
    """Everything of one task the functional step needs: its model and its constants."""

    model: mjx.Model
    height: jax.Array  # L1 + L2, the upright tip height
    reset_noise: jax.Array
    reset_velocity_noise: jax.Array
    healthy_reward: jax.Array
    velocity_weight1: jax.Array
    velocity_weight2: jax.Array
    #: the constants appended to the observation (``context``; empty without it)
    context: jax.Array


class MjxState(NamedTuple):
    """The simulation state of one environment."""

    data: mjx.Data


def put_model(constants: dict[str, Any], integrator: str = "RK4") -> tuple[mujoco.MjModel, Any]:
    """The task's compiled CPU model and its ``mjx.Model``.

    The MJX model keeps some fields as static numpy arrays; of those, only the geoms' collision
    bounding radii depend on the pole lengths. The geoms never collide (``contype = 0``), so
    the radii are zeroed: every task of a family then has the same static fields, and their
    models stack and ``vmap`` together.
    """
    if integrator not in MJX_INTEGRATORS:
        raise OptionError(
            "integrator not available in MJX",
            key="integrator",
            value=integrator,
            accepted=", ".join(MJX_INTEGRATORS),
        )
    model = build_spec(constants, integrator).compile()
    device = mjx.put_model(model)
    impl = device._impl
    if hasattr(impl, "geom_rbound_hfield"):
        impl = impl.replace(geom_rbound_hfield=np.zeros_like(impl.geom_rbound_hfield))
        device = device.replace(_impl=impl)
    return model, device


def _scalar(value: Any) -> jax.Array:
    return jnp.asarray(float(value), jnp.float32)


class MjxPendulum:
    """The pendulum of ``constants`` as a :class:`acg_core.functional.FunctionalEnv`.

    :param constants: the resolved constants (:func:`acg_pendulum.constants.resolve_constants`).
    :param integrator: ``"RK4"`` (default), ``"Euler"`` or ``"implicitfast"``.
    :param context: names of constants appended to the observation, as the gym env's
        ``context`` (:mod:`acg_pendulum.context`).
    """

    action_size = 1

    def __init__(
        self, constants: dict[str, Any], integrator: str = "RK4", context: Sequence[str] = ()
    ) -> None:
        c = constants
        self.constants = constants
        self.integrator = integrator
        self.context = check_context(context)
        self.observation_size = 8 + len(self.context)
        self.cpu_model, model = put_model(constants, integrator)
        self.frame_skip = int(c["frame_skip"])
        self.episode_steps = int(c["episode_steps"])
        self.tip_site = int(self.cpu_model.site("tip").id)
        self.params = MjxParams(
            model=model,
            height=_scalar(c["length1"] + c["length2"]),
            reset_noise=_scalar(c["reset_noise"]),
            reset_velocity_noise=_scalar(c["reset_velocity_noise"]),
            healthy_reward=_scalar(c["healthy_reward"]),
            velocity_weight1=_scalar(c["velocity_weight1"]),
            velocity_weight2=_scalar(c["velocity_weight2"]),
            context=jnp.asarray(context_values(c, self.context), jnp.float32),
        )
        self._blank = mjx.make_data(model)

    def with_context(self, context: Sequence[str]) -> MjxPendulum:
        """This task's form with ``context`` appended to its observations (the same model)."""
        names = check_context(context)
        if names == self.context:
            return self
        form = copy.copy(self)
        form.context = names
        form.observation_size = 8 + len(names)
        values = jnp.asarray(context_values(self.constants, names), jnp.float32)
        form.params = self.params._replace(context=values)
        return form

    @property
    def signature(self) -> Hashable:
        return (
            "acg_pendulum.mjx",
            self.frame_skip,
            self.episode_steps,
            self.tip_site,
            self.context,
            jax.tree.structure(self.params),
        )

    # -- the functional form -----------------------------------------------------------------
    def reset(self, params: MjxParams, key: jax.Array) -> tuple[MjxState, jax.Array]:
        """env.py's start state: uniform ±``reset_noise`` on x, θ1, θ2, normal
        ``reset_velocity_noise`` on the velocities."""
        k_pos, k_vel = jax.random.split(key)
        qpos = jax.random.uniform(k_pos, (3,), jnp.float32, -1.0, 1.0) * params.reset_noise
        qvel = jax.random.normal(k_vel, (3,), jnp.float32) * params.reset_velocity_noise
        # no kinematics: the next step's forward pass computes everything from qpos, qvel
        data = self._blank.replace(qpos=qpos, qvel=qvel)
        return MjxState(data), observation(data, params.context)

    def set_state(self, params: MjxParams, qpos: jax.Array, qvel: jax.Array) -> MjxState:
        """A fresh state (``mj_resetData``'s zeros) with the joints at ``qpos``, ``qvel``, its
        kinematics computed (as the CPU backend's ``mj_forward``)."""
        data = self._blank.replace(qpos=jnp.asarray(qpos, jnp.float32))
        data = data.replace(qvel=jnp.asarray(qvel, jnp.float32))
        return MjxState(mjx.kinematics(params.model, data))

    def step(
        self, params: MjxParams, state: MjxState, action: jax.Array
    ) -> tuple[MjxState, jax.Array, jax.Array, jax.Array]:
        """Cart force ``motor_force · clip(a, -1, 1)`` for ``frame_skip`` physics steps (the
        motor's gear is ``motor_force``, so its control is the clipped action)."""
        a = jnp.clip(jnp.reshape(action, (-1,))[:1], -1.0, 1.0).astype(jnp.float32)
        data = advance(params.model, state.data, a, self.frame_skip)
        reward, terminated = self.reward(params, data)
        return MjxState(data), observation(data, params.context), reward, terminated

    def reward(self, params: MjxParams, data: mjx.Data) -> tuple[jax.Array, jax.Array]:
        """env.py's ``reward()``: survive − distance − velocity penalties; terminated at
        ŷ ≤ 1 or a non-finite state (reward 0 then)."""
        x_tip, y_tip = data.site_xpos[self.tip_site, 0], data.site_xpos[self.tip_site, 2]
        y_hat = REFERENCE_HEIGHT * y_tip / params.height
        finite = jnp.all(jnp.isfinite(data.qpos)) & jnp.all(jnp.isfinite(data.qvel))
        terminated = ~finite | (y_hat <= TERMINATION_HEIGHT)
        distance = 0.01 * x_tip**2 + (y_hat - PENALTY_HEIGHT) ** 2
        qvel = data.qvel
        velocity = params.velocity_weight1 * qvel[1] ** 2 + params.velocity_weight2 * qvel[2] ** 2
        survive = params.healthy_reward * (~terminated).astype(jnp.float32)
        reward = jnp.where(finite, survive - distance - velocity, 0.0)
        return reward, terminated


def observation(data: mjx.Data, context: jax.Array) -> jax.Array:
    """``[x, sin θ1, sin θ2, cos θ1, cos θ2, ẋ, θ̇1, θ̇2]``, velocities clipped to ±10, then
    the ``context`` values (none without it)."""
    q, v = data.qpos, data.qvel
    clipped = jnp.clip(v, -_VELOCITY_CLIP, _VELOCITY_CLIP)
    return jnp.concatenate([q[:1], jnp.sin(q[1:]), jnp.cos(q[1:]), clipped, context])


def advance(model: mjx.Model, data: mjx.Data, ctrl: jax.Array, substeps: int) -> mjx.Data:
    """``substeps`` physics steps with control ``ctrl``, then the kinematics of the final
    state (``mj_step`` leaves the site positions one step behind; the reward reads the tip)."""
    data = data.replace(ctrl=ctrl)

    def one(d: mjx.Data, _: None) -> tuple[mjx.Data, None]:
        return mjx.step(model, d), None

    data, _ = jax.lax.scan(one, data, None, length=substeps)
    return mjx.kinematics(model, data)


@functools.partial(jax.jit, static_argnums=3)
def _advance(model: mjx.Model, data: mjx.Data, ctrl: jax.Array, substeps: int) -> mjx.Data:
    return advance(model, data, ctrl, substeps)


@jax.jit
def _placed(model: mjx.Model, data: mjx.Data, qpos: jax.Array, qvel: jax.Array) -> mjx.Data:
    return mjx.kinematics(model, data.replace(qpos=qpos, qvel=qvel))


class MjxBackend:
    """The gym env's :class:`acg_pendulum.env.Backend` on MJX: one environment, each step one
    call of a jitted function (compiled once per process and model structure).

    :param constants: the resolved constants.
    :param integrator: ``"RK4"`` (default), ``"Euler"`` or ``"implicitfast"``.
    """

    def __init__(self, constants: dict[str, Any], integrator: str = "RK4") -> None:
        self.constants = constants
        self.pendulum = MjxPendulum(constants, integrator)
        self._gear = float(constants["motor_force"])
        self._data = self.pendulum._blank
        self._renderer: MujocoBackend | None = None
        self.set_state(np.zeros(3), np.zeros(3))

    def functional(self, context: Sequence[str] = ()) -> MjxPendulum:
        """The functional form, its observations ending with the constants ``context``."""
        return self.pendulum.with_context(context)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        self._data = _placed(
            self.pendulum.params.model,
            self.pendulum._blank,
            jnp.asarray(qpos, jnp.float32),
            jnp.asarray(qvel, jnp.float32),
        )

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        return (
            np.asarray(self._data.qpos, np.float64).copy(),
            np.asarray(self._data.qvel, np.float64).copy(),
        )

    def step(self, force: float, substeps: int) -> None:
        ctrl = jnp.asarray([force / self._gear], jnp.float32)
        self._data = _advance(self.pendulum.params.model, self._data, ctrl, int(substeps))

    def tip(self) -> tuple[float, float]:
        x, _, z = np.asarray(self._data.site_xpos[self.pendulum.tip_site], np.float64)
        return float(x), float(z)

    def render(self, width: int, height: int) -> np.ndarray:
        """Drawn by CPU MuJoCo's renderer at the MJX state."""
        if self._renderer is None:
            self._renderer = MujocoBackend(self.constants, self.pendulum.integrator)
        self._renderer.set_state(*self.get_state())
        return self._renderer.render(width, height)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
