"""Where batched-ddpg's on-device time goes: one group of ``lanes = 4`` members on the ``mjx``
pendulum (0.3-0.3, gymnasium preset, ``examples/hard.toml``'s DDPG options), 500 steps of the
compiled chunk, once with MJX and once with the environment step replaced by a stub that keeps
everything else (acting, the ring buffer, resets, random keys, the gradient step).

    python benchmarks/profile_ondevice.py      # about 2 minutes, mostly compilation

Prints milliseconds per group step and per member-step of both; their difference is MJX's.
"""

from __future__ import annotations

import os

os.environ.setdefault(
    "XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
)

import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["main"]

LANES, STEPS = 4, 500


class _Stub:
    """The MJX form with a step that leaves the state as it is (same shapes, no physics)."""

    signature = ("stub",)
    observation_size, action_size, episode_steps = 8, 1, 1000

    def __init__(self, form: Any) -> None:
        self.form, self.params = form, form.params

    def reset(self, params: Any, key: Any) -> Any:
        return self.form.reset(params, key)

    def step(self, params: Any, state: Any, action: Any) -> Any:
        import jax.numpy as jnp

        q, v = state.data.qpos, state.data.qvel
        obs = jnp.concatenate([q[:1], jnp.sin(q[1:]), jnp.cos(q[1:]), v])
        return state, obs, 1.0 + 0.0 * action[0], jnp.bool_(False)


def main() -> int:
    import jax
    from acg_batched import ondevice
    from acg_batched.options import validate_options
    from acg_pendulum.parametriser import PendulumParametriser
    from acg_pendulum.simulators import MjxSimulator

    from acg_core.interfaces import AttemptSpec, EnvFactory, NullContext
    from acg_core.task import Task

    options = validate_options({"net_arch": [64, 64], "learning_starts": 0, "noise_std": 0.1})
    task = Task.of({"length1": 0.3, "length2": 0.3})
    physics = PendulumParametriser(preset="gymnasium").physics(task)
    env = EnvFactory(MjxSimulator(), task, physics, "mjx")
    tmp = Path(tempfile.mkdtemp(prefix="acg-profile-"))
    specs = [
        AttemptSpec(task=task, budget=2000, seed=i, threshold=1e12, policy_path=str(tmp / f"{i}"))
        for i in range(LANES)
    ]
    forms = ondevice.forms_of([env] * LANES)
    assert forms is not None
    members = ondevice._members(options, specs, forms, [NullContext()] * LANES)
    static = ondevice._static(options, members)
    for label in ("mjx", "stub"):
        if label == "stub":
            for m in members:
                m.form = _Stub(m.form)
        group = ondevice._Group(members, LANES, static, 2048, [0] * LANES)
        start = time.perf_counter()
        for _ in range(2):  # compile, then one warm call
            group.run(10)
            jax.block_until_ready(group.lanes.t)
        compiled = time.perf_counter() - start
        start = time.perf_counter()
        group.run(STEPS)
        jax.block_until_ready(group.lanes.t)
        took = time.perf_counter() - start
        print(
            f"{label}: compile {compiled:.0f} s; {took / STEPS * 1e3:.2f} ms per group step, "
            f"{took / STEPS / LANES * 1e3:.2f} ms per member-step"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
