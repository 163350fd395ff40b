"""The shipped gymnasium task families: an env id, the parameters a task may vary (how each one
is set, its default and its learnable range), and the derivations that keep attributes computed
from others consistent.

How a parameter reaches the environment (``set``):

=============  ===================================================================================
``kwarg``      a keyword of ``gymnasium.make(env_id, **kwargs)`` (Pendulum-v1's ``g``)
``attribute``  set on ``env.unwrapped`` after ``make`` (Pendulum-v1's ``m``, ``l``)
``body_mass``  a MuJoCo model's body mass, ``model.body_mass[body]``, the body's inertia scaled by
               the same factor (a uniformly denser body); ``body`` names the body
=============  ===================================================================================

The ranges are where the env stays learnable by the shipped learners with the budgets of the
examples, chosen from each env's dynamics (docs/families.md says why for each one) and checked
by the measurements of ``tests/gym``; the defaults are gymnasium's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, MutableMapping
from dataclasses import dataclass, field
from typing import Any

from acg_core.interfaces import ParameterSpec

__all__ = [
    "DERIVATIONS",
    "FAMILIES",
    "SETTERS",
    "Family",
    "GymParameter",
    "derive",
    "put_path",
    "register_derivation",
]

#: How a parameter can be set (the ``set`` key of a declaration).
SETTERS = ("kwarg", "attribute", "body_mass")


@dataclass(frozen=True)
class GymParameter:
    """A task parameter of a gymnasium env: its spec (default, range or choices, kind, unit,
    doc), how it is set (:data:`SETTERS`), for ``body_mass`` the body it sets and, for
    ``attribute`` and ``kwarg``, the dotted path it is set at (``None``: its name)."""

    spec: ParameterSpec
    set: str = "attribute"
    body: str | None = None
    path: str | None = None

    @property
    def where(self) -> str:
        """The attribute (of ``env.unwrapped``) or keyword it is set at, dotted:
        ``task.distance_threshold`` is ``env.unwrapped.task.distance_threshold``,
        ``config.lanes_count`` is ``gymnasium.make(..., config={"lanes_count": ...})``."""
        return self.path or self.spec.name

    def to_json(self) -> dict[str, Any]:
        return {"set": self.set, "body": self.body, "path": self.path}


def put_path(kwargs: MutableMapping[str, Any], path: str, value: Any) -> None:
    """``kwargs[a][b] = value`` for ``path`` ``"a.b"``: a keyword, or a key of a dict keyword
    (a table is made where the constant ``make_kwargs`` gives none)."""
    *parents, leaf = path.split(".")
    table = kwargs
    for part in parents:
        inner = table.get(part)
        if not isinstance(inner, MutableMapping):
            inner = table[part] = {}
        table = inner
    table[leaf] = value


@dataclass(frozen=True)
class Family:
    """A shipped family: the env id, its parameters and its usual dimensions."""

    env_id: str
    parameters: Mapping[str, GymParameter]
    dimensions: tuple[str, ...]
    doc: str = ""
    discrete: bool = False
    kwargs: Mapping[str, Any] = field(default_factory=dict)


def _p(
    name: str,
    default: float,
    low: float,
    high: float,
    unit: str,
    doc: str,
    set: str = "attribute",
    body: str | None = None,
) -> tuple[str, GymParameter]:
    return name, GymParameter(ParameterSpec(name, default, low, high, unit, doc), set, body)


FAMILIES: dict[str, Family] = {
    "CartPole-v1": Family(
        "CartPole-v1",
        dict(
            [
                _p("length", 0.5, 0.25, 2.0, "m", "half the pole's length (gymnasium's `length`)"),
                _p("masspole", 0.1, 0.05, 1.0, "kg", "the pole's mass"),
                _p("force_mag", 10.0, 5.0, 20.0, "N", "the force of a push"),
                _p("masscart", 1.0, 0.5, 2.0, "kg", "the cart's mass"),
            ]
        ),
        ("length", "masspole"),
        doc="cart-pole, discrete pushes; total_mass and polemass_length are derived",
        discrete=True,
    ),
    "Pendulum-v1": Family(
        "Pendulum-v1",
        dict(
            [
                _p("g", 10.0, 5.0, 15.0, "m/s^2", "gravity (a make keyword)", set="kwarg"),
                _p("m", 1.0, 0.5, 1.6, "kg", "the pendulum's mass"),
                _p("l", 1.0, 0.5, 1.5, "m", "the pendulum's length"),
            ]
        ),
        ("m", "l"),
        doc="swing-up with a torque limit of 2 N m",
    ),
    "Acrobot-v1": Family(
        "Acrobot-v1",
        dict(
            [
                _p("LINK_LENGTH_1", 1.0, 0.5, 1.5, "m", "the first link's length"),
                _p("LINK_LENGTH_2", 1.0, 0.5, 1.5, "m", "the second link's length"),
                _p("LINK_MASS_1", 1.0, 0.5, 2.0, "kg", "the first link's mass"),
                _p("LINK_MASS_2", 1.0, 0.5, 2.0, "kg", "the second link's mass"),
            ]
        ),
        ("LINK_LENGTH_1", "LINK_LENGTH_2"),
        doc="two-link swing-up, discrete torques; each link's centre of mass at half its length",
        discrete=True,
    ),
    "MountainCarContinuous-v0": Family(
        "MountainCarContinuous-v0",
        dict([_p("power", 0.0015, 0.0009, 0.003, "", "velocity gained per unit of action")]),
        ("power",),
        doc="a weak car in a valley; less power needs more swinging",
    ),
    "InvertedPendulum-v5": Family(
        "InvertedPendulum-v5",
        dict(
            [
                _p(
                    "pole_mass",
                    5.02,
                    1.0,
                    20.0,
                    "kg",
                    "the pole's mass (MuJoCo body 'pole')",
                    set="body_mass",
                    body="pole",
                ),
                _p(
                    "cart_mass",
                    10.47,
                    2.0,
                    40.0,
                    "kg",
                    "the cart's mass (MuJoCo body 'cart')",
                    set="body_mass",
                    body="cart",
                ),
            ]
        ),
        ("pole_mass",),
        doc="MuJoCo cart-pole balancing; masses set on the compiled model",
    ),
}

#: Derivations by env id: called with the unwrapped env after its attributes are set, to
#: recompute what ``__init__`` derived from them (the hook for a family whose attributes depend
#: on others; add one with :func:`register_derivation`).
DERIVATIONS: dict[str, Callable[[Any], None]] = {}


def register_derivation(env_id: str, derive_fn: Callable[[Any], None]) -> None:
    """Call ``derive_fn(env.unwrapped)`` after the attributes of ``env_id``'s tasks are set."""
    DERIVATIONS[env_id] = derive_fn


def _cartpole(env: Any) -> None:
    env.total_mass = env.masspole + env.masscart
    env.polemass_length = env.masspole * env.length


def _acrobot(env: Any) -> None:
    env.LINK_COM_POS_1 = env.LINK_LENGTH_1 / 2
    env.LINK_COM_POS_2 = env.LINK_LENGTH_2 / 2


register_derivation("CartPole-v1", _cartpole)
register_derivation("Acrobot-v1", _acrobot)


def derive(env_id: str, env: Any) -> None:
    """Apply ``env_id``'s derivation, if it has one."""
    fn = DERIVATIONS.get(env_id)
    if fn is not None:
        fn(env)
