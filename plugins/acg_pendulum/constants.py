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
    "CHOICES",
    "DEFAULT_PRESET",
    "INTEGER_PARAMETERS",
    "PARAMETERS",
    "PENALTY_HEIGHT",
    "PRESETS",
    "REFERENCE_HEIGHT",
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
        _spec(
            "pole_mass",
            2 * _POLE_MASS_06,
            0.1,
            100.0,
            "kg",
            "total mass of both poles; constant across tasks unless made a dimension",
        ),
        _spec(
            "mass_ratio",
            0.5,
            0.05,
            0.95,
            "",
            "fraction of pole_mass in the lower pole (0.5: equal masses)",
        ),
        _spec("cart_mass", _CART_MASS, 0.1, 100.0, "kg", "mass of the cart"),
        _spec(
            "pole_radius",
            0.045,
            0.001,
            0.2,
            "m",
            "radius of each pole (enters its inertia, see pole_shape)",
        ),
        _spec("motor_force", 200.0, 1.0, 5000.0, "N", "force on the cart at action ±1"),
        _spec(
            "damping",
            0.0,
            0.0,
            10.0,
            "N·s/m, N·m·s/rad",
            "viscous damping of each joint (slider and both hinges)",
        ),
        _spec("gravity", 9.8, 0.0, 30.0, "m/s²", "gravitational acceleration"),
        _spec("rail_limit", 1.0, 0.1, 10.0, "m", "the cart moves in [-rail_limit, rail_limit]"),
        _spec("timestep", 0.0165, 1e-4, 0.05, "s", "physics timestep"),
        _spec("frame_skip", 1, 1, 100, "", "physics timesteps per environment step"),
        _spec("episode_steps", 1000, 1, 100_000, "", "environment steps before truncation"),
        _spec("healthy_reward", 10.0, 0.0, 1000.0, "", "reward per step while not terminated"),
        _spec(
            "velocity_weight1",
            0.0,
            0.0,
            1.0,
            "s²/rad²",
            "weight of the lower hinge's squared angular velocity in the penalty",
        ),
        _spec(
            "velocity_weight2",
            0.0,
            0.0,
            1.0,
            "s²/rad²",
            "weight of the upper hinge's squared angular velocity in the penalty",
        ),
        _spec(
            "reset_noise",
            0.1,
            0.0,
            1.0,
            "m, rad",
            "half-width of the uniform noise on cart position and both angles at reset",
        ),
        _spec(
            "reset_velocity_noise",
            0.0,
            0.0,
            1.0,
            "m/s, rad/s",
            "standard deviation of the normal noise on the velocities at reset",
        ),
    )
}

#: Constants that must be whole numbers.
INTEGER_PARAMETERS = frozenset({"frame_skip", "episode_steps"})

#: Constants that are a choice among names: options, never task dimensions. ``pole_shape``
#: sets how a pole's (given) mass is spread: a uniform solid ``cylinder`` of the pole's length
#: (the textbook rod), or a ``capsule``, that cylinder with hemispherical caps of the pole's
#: radius at both ends, as MuJoCo computes gymnasium's poles.
CHOICES: dict[str, tuple[str, ...]] = {"pole_shape": ("cylinder", "capsule")}
_CHOICE_DEFAULTS = {"pole_shape": "cylinder"}

#: Preset name -> the constants that differ from :data:`PARAMETERS`' defaults.
PRESETS: dict[str, dict[str, float | str]] = {
    "roboschool": {},
    "gymnasium": {
        "pole_shape": "capsule",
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


def preset_constants(preset: str = DEFAULT_PRESET) -> dict[str, Any]:
    """Every constant of ``preset``, by name (a new dict)."""
    if not isinstance(preset, str) or preset not in PRESETS:
        raise OptionError("unknown preset", key="preset", value=preset, accepted=", ".join(PRESETS))
    values: dict[str, Any] = {name: spec.default for name, spec in PARAMETERS.items()}
    values.update(_CHOICE_DEFAULTS)
    values.update(PRESETS[preset])
    return values


def check_constant(name: str, value: Any) -> float | int | str:
    """``value`` as the constant ``name`` accepts it, or :class:`OptionError`."""
    if name in CHOICES:
        if value not in CHOICES[name]:
            raise OptionError(
                "not one of the choices", key=name, value=value, accepted=", ".join(CHOICES[name])
            )
        return str(value)
    if name not in PARAMETERS:
        raise OptionError(
            "not a constant of the pendulum",
            key=name,
            value=value,
            accepted=", ".join([*PARAMETERS, *CHOICES]),
        )
    PARAMETERS[name].check(value)
    if name in INTEGER_PARAMETERS:
        if float(value) != int(value):
            raise OptionError(
                "must be a whole number",
                key=name,
                value=value,
                accepted=f"an integer in [{int(PARAMETERS[name].low)}, "
                f"{int(PARAMETERS[name].high)}]",
            )
        return int(value)
    return float(value)


def resolve_constants(preset: str = DEFAULT_PRESET, **overrides: Any) -> dict[str, Any]:
    """The preset's constants with ``overrides`` put in, every value checked.

    :raises OptionError: for an unknown preset or constant, or a value outside its range.
    """
    values = preset_constants(preset)
    for name, value in overrides.items():
        values[name] = check_constant(name, value)
    return {name: check_constant(name, value) for name, value in values.items()}


@dataclass(frozen=True)
class Rod:
    """One pole hinged at one end: a uniform solid cylinder, or that cylinder with
    hemispherical caps (``shape="capsule"``, the caps' mass beyond the hinge and the tip).

    Either way the centre of mass is at the middle and the mass is the given one; the shape
    only sets the inertia.

    :param length: hinge-to-tip length (m).
    :param mass: kg.
    :param radius: m.
    :param shape: ``"cylinder"`` or ``"capsule"``.
    """

    length: float
    mass: float
    radius: float
    shape: str = "cylinder"

    @property
    def com(self) -> float:
        """Distance from the hinge to the centre of mass (m)."""
        return self.length / 2.0

    def _split(self) -> tuple[float, float]:
        """(cylinder mass, caps' mass) for a uniform density."""
        if self.shape == "cylinder":
            return self.mass, 0.0
        cylinder = math.pi * self.radius**2 * self.length
        caps = 4.0 / 3.0 * math.pi * self.radius**3
        return self.mass * cylinder / (cylinder + caps), self.mass * caps / (cylinder + caps)

    @property
    def inertia_transverse(self) -> float:
        """Moment of inertia about an axis through the centre of mass, across the pole.

        Cylinder ``m_c (3r² + h²)/12``; the two caps together, a sphere's worth of mass
        ``m_s``, add ``m_s (2r²/5 + h²/4 + 3hr/8)`` (MuJoCo's capsule formula).
        """
        cyl, caps = self._split()
        r, h = self.radius, self.length
        return cyl * (3 * r**2 + h**2) / 12.0 + caps * (2 * r**2 / 5 + h**2 / 4 + 3 * h * r / 8)

    @property
    def inertia_axial(self) -> float:
        """Moment of inertia about the pole's own axis."""
        cyl, caps = self._split()
        return cyl * self.radius**2 / 2.0 + caps * 2 * self.radius**2 / 5.0

    @property
    def inertia_diagonal(self) -> tuple[float, float, float]:
        """Principal inertia in the pole's frame (x, y across; z along the pole)."""
        t = self.inertia_transverse
        return (t, t, self.inertia_axial)


def rods(constants: Mapping[str, Any]) -> tuple[Rod, Rod]:
    """The lower and upper pole of ``constants`` (the same for every backend)."""
    total, ratio, radius = constants["pole_mass"], constants["mass_ratio"], constants["pole_radius"]
    shape = str(constants.get("pole_shape", _CHOICE_DEFAULTS["pole_shape"]))
    return (
        Rod(float(constants["length1"]), float(total * ratio), float(radius), shape),
        Rod(float(constants["length2"]), float(total * (1.0 - ratio)), float(radius), shape),
    )
