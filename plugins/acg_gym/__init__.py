"""The ``gymnasium`` plugin: any registered gymnasium id as a task family, from the config
alone (no plugin code).

Registers, through the ``acg`` entry-point group, the parametriser ``gymnasium``
(:class:`GymParametriser`: the env id and each task parameter, a ``gymnasium.make`` keyword, an
attribute of the unwrapped env or a MuJoCo body mass, with its range) and the simulator
``gymnasium`` (:class:`GymSimulator`). An env package's modules (``imports``, or
``"module:EnvId"``) and wrappers (``wrappers``) are named in the config and built where the env
is made (:mod:`acg_gym.packages`). Shipped families with learnable ranges
(:data:`FAMILIES`): CartPole-v1, Pendulum-v1, Acrobot-v1, MountainCarContinuous-v0 and
InvertedPendulum-v5; ``docs/families.md`` documents them.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

from .families import DERIVATIONS, FAMILIES, SETTERS, Family, GymParameter, register_derivation
from .parametriser import GymParametriser
from .simulator import ContextObservation, GymSimulator, make_task_env

__all__ = [
    "DERIVATIONS",
    "FAMILIES",
    "SETTERS",
    "ContextObservation",
    "Family",
    "GymParameter",
    "GymParametriser",
    "GymSimulator",
    "make_task_env",
    "register_derivation",
]


@impl
def acg_register_parametrisers(register: Registry) -> None:
    register.add(
        "gymnasium",
        GymParametriser,
        description="any gymnasium id; parameters are make keywords, env attributes or MuJoCo "
        "body masses (shipped: " + ", ".join(FAMILIES) + ")",
    )


@impl
def acg_register_simulators(register: Registry) -> None:
    register.add("gymnasium", GymSimulator, description="gymnasium.make with the task put in")
