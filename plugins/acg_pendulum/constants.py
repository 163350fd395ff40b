"""The physical constants of the double inverted pendulum, their valid ranges and presets.

One table, :data:`PARAMETERS`, is the single source of truth: the parametriser offers every
entry as an option and as a possible task dimension, the environment accepts every entry as a
keyword argument, and ``docs/pendulum.md`` documents them. Two presets fill in the defaults:

* ``roboschool`` (the **default**): the constants of Roboschool / ``pybullet_envs``'
  ``InvertedDoublePendulumBulletEnv-v0``, the environment the paper's experiment ran on, so that
  the paper's budget (B = 20,000 timesteps) and threshold mean what they meant there;
* ``gymnasium``: the constants of gymnasium's ``InvertedDoublePendulum-v5``.

The derived quantities both backends need -- each pole's mass and inertia -- are computed
here, once, so that MuJoCo and PyBullet cannot disagree about them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from acg_core.errors import OptionError
from acg_core.interfaces import ParameterSpec

__all__ = [
    "PARAMETERS",
    "INTEGER_PARAMETERS",
    "PRESETS",
    "DEFAULT_PRESET",
    "REFERENCE_HEIGHT",
    "PENALTY_HEIGHT",
    "TERMINATION_HEIGHT",
    "Rod",
    "check_constant",
    "preset_constants",
    "resolve_constants",
    "rods",
]

#: Gymnasium's pendulum is 0.6 + 0.6 = 1.2 m tall; its reward and termination are written for
#: that height. We evaluate them at the tip height rescaled to it: ``ŷ = 1.2 · y / (L1 + L2)``.
REFERENCE_HEIGHT = 1.2
#: Gymnasium's distance penalty is ``(y - 2)²``: the target height of the penalty, in units of
#: the rescaled height ŷ.
PENALTY_HEIGHT = 2.0
#: Gymnasium terminates when ``y <= 1``: the rescaled tip height at or below which an episode
#: ends (5/6 of the upright height on every task).
TERMINATION_HEIGHT = 1.0

# Gymnasium's model derives masses from density 1000 kg/m³: a capsule of radius 0.045 m and
# length 0.6 m per pole, a capsule of radius 0.1 m and half-length 0.1 m for the cart.
_POLE_MASS_06 = 1000.0 * (math.pi * 0.045**2 * 0.6 + 4.0 / 3.0 * math.pi * 0.045**3)
_CART_MASS = 1000.0 * (math.pi * 0.1**2 * 0.2 + 4.0 / 3.0 * math.pi * 0.1**3)


def _spec(name: str, default: float, low: float, high: float, unit: str, doc: str) -> ParameterSpec:
    return ParameterSpec(name=name, default=default, low=low, high=high, unit=unit, doc=doc)


#: Every constant, with the ``roboschool`` default (the presets below override some).
PARAMETERS: dict[str, ParameterSpec] = {
    p.name: p
    for p in (
        _spec("length1", 0.6, 0.05, 3.0, "m", "length of the lower pole (cart hinge to hinge2)"),
        _spec("length2", 0.6, 0.05, 3.0, "m", "length of the upper pole (hinge2 to the tip)"),
        _spec("pole_mass", 2 * _POLE_MASS_06, 0.1, 100.0, "kg",
              "total mass of both poles; constant across tasks unless made a dimension"),
        _spec("mass_ratio", 0.5, 0.05, 0.95, "",
              "fraction of pole_mass in the lower pole (0.5: equal masses)"),
        _spec("cart_mass", _CART_MASS, 0.1, 100.0, "kg", "mass of the cart"),
        _spec("pole_radius", 0.045, 0.001, 0.2, "m",
              "radius of each pole, a uniform solid cylinder (enters its inertia)"),
        _spec("motor_force", 200.0, 1.0, 5000.0, "N", "force on the cart at action ±1"),
        _spec("damping", 0.0, 0.0, 10.0, "N·s/m, N·m·s/rad",
              "viscous damping of each joint (slider and both hinges)"),
        _spec("gravity", 9.8, 0.0, 30.0, "m/s²", "gravitational acceleration"),
        _spec("rail_limit", 1.0, 0.1, 10.0, "m", "the cart moves in [-rail_limit, rail_limit]"),
        _spec("timestep", 0.0165, 1e-4, 0.05, "s", "physics timestep"),
        _spec("frame_skip", 1, 1, 100, "", "physics timesteps per environment step"),
        _spec("episode_steps", 1000, 1, 100_000, "", "environment steps before truncation"),
        _spec("healthy_reward", 10.0, 0.0, 1000.0, "", "reward per step while not terminated"),
        _spec("velocity_weight1", 0.0, 0.0, 1.0, "s²/rad²",
              "weight of the lower hinge's squared angular velocity in the penalty"),
        _spec("velocity_weight2", 0.0, 0.0, 1.0, "s²/rad²",
              "weight of the upper hinge's squared angular velocity in the penalty"),
        _spec("reset_noise", 0.1, 0.0, 1.0, "m, rad",
              "half-width of the uniform noise on cart position and both angles at reset"),
        _spec("reset_velocity_noise", 0.0, 0.0, 1.0, "m/s, rad/s",
              "standard deviation of the normal noise on the velocities at reset"),
    )
}

#: Constants that must be whole numbers.
INTEGER_PARAMETERS = frozenset({"frame_skip", "episode_steps"})

#: Preset name -> the constants that differ from :data:`PARAMETERS`' defaults.
PRESETS: dict[str, dict[str, float]] = {
    "roboschool": {},
    "gymnasium": {
        "motor_force": 500.0,
        "damping": 0.05,
        "gravity": 9.81,
        "timestep": 0.01,
        "frame_skip": 5,
        "velocity_weight1": 1e-3,
        "velocity_weight2": 5e-3,
        "reset_velocity_noise": 0.1,
    },
}
DEFAULT_PRESET = "roboschool"


def preset_constants(preset: str = DEFAULT_PRESET) -> dict[str, float]:
    """Every constant of ``preset``, by name (a new dict)."""
    if preset not in PRESETS:
        raise OptionError("unknown preset", key="preset", value=preset, accepted=", ".join(PRESETS))
    values: dict[str, float] = {name: spec.default for name, spec in PARAMETERS.items()}
    values.update(PRESETS[preset])
    return values


def check_constant(name: str, value: Any) -> float | int:
    """``value`` as the constant ``name`` accepts it, or :class:`OptionError`."""
    if name not in PARAMETERS:
        raise OptionError("not a constant of the pendulum", key=name, value=value,
                          accepted=", ".join(PARAMETERS))
    PARAMETERS[name].check(value)
    if name in INTEGER_PARAMETERS:
        if float(value) != int(value):
            raise OptionError("must be a whole number", key=name, value=value,
                              accepted=f"an integer in [{int(PARAMETERS[name].low)}, "
                                       f"{int(PARAMETERS[name].high)}]")
        return int(value)
    return float(value)


def resolve_constants(preset: str = DEFAULT_PRESET, **overrides: Any) -> dict[str, float | int]:
    """The preset's constants with ``overrides`` put in, every value checked.

    :raises OptionError: for an unknown preset or constant, or a value outside its range.
    """
    values = preset_constants(preset)
    for name, value in overrides.items():
        values[name] = check_constant(name, value)
    return {name: check_constant(name, value) for name, value in values.items()}


@dataclass(frozen=True)
class Rod:
    """One pole as a uniform solid cylinder hinged at one end.

    :param length: hinge-to-end length (m).
    :param mass: kg.
    :param radius: m.
    """

    length: float
    mass: float
    radius: float

    @property
    def com(self) -> float:
        """Distance from the hinge to the centre of mass (m)."""
        return self.length / 2.0

    @property
    def inertia_transverse(self) -> float:
        """Moment of inertia about an axis through the centre of mass, across the pole."""
        return self.mass * (self.length**2 / 12.0 + self.radius**2 / 4.0)

    @property
    def inertia_axial(self) -> float:
        """Moment of inertia about the pole's own axis."""
        return self.mass * self.radius**2 / 2.0

    @property
    def inertia_diagonal(self) -> tuple[float, float, float]:
        """Principal inertia in the pole's frame (x, y across; z along the pole)."""
        t = self.inertia_transverse
        return (t, t, self.inertia_axial)


def rods(constants: Mapping[str, Any]) -> tuple[Rod, Rod]:
    """The lower and upper pole of ``constants`` (the same for every backend)."""
    total, ratio, radius = constants["pole_mass"], constants["mass_ratio"], constants["pole_radius"]
    return (
        Rod(float(constants["length1"]), float(total * ratio), float(radius)),
        Rod(float(constants["length2"]), float(total * (1.0 - ratio)), float(radius)),
    )
