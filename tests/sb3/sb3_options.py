"""Tiny per-algorithm options shared by the SB3 learner tests: each attempt of a few hundred
timesteps trains (off-policy: updates start at 50 steps; on-policy: rollouts of 64 steps, A2C
8), so the tests exercise real updates in a second or two."""

from __future__ import annotations

from typing import Any

from acg_sb3 import ALGORITHMS, LEARNERS, SB3Learner

from acg_core.interfaces import EnvFactory
from acg_core.testing import point_mass_factory

__all__ = ["ALL", "BOX", "DISCRETE", "ON_POLICY", "discrete", "factory_for", "fast", "learner"]

ALL = sorted(ALGORITHMS)
ON_POLICY = [n for n in ALL if ALGORITHMS[n].on_policy]
#: the algorithms that act in Box / Discrete action spaces
BOX = [n for n in ALL if "Box" in ALGORITHMS[n].action_spaces]
DISCRETE = [n for n in ALL if "Discrete" in ALGORITHMS[n].action_spaces]

_TINY: dict[str, dict[str, Any]] = {
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 2},
    "a2c": {"n_steps": 8},
}
_OFF_POLICY = {"learning_starts": 50, "batch_size": 32}


def fast(name: str, **options: Any) -> dict[str, Any]:
    """Options for a tiny attempt of ``name``: 2 evaluation episodes every 100 timesteps."""
    tiny = _TINY.get(name, _OFF_POLICY)
    return {"eval_every": 100, "eval_episodes": 2, **tiny, **options}


def learner(name: str, **options: Any) -> SB3Learner:
    return LEARNERS[name](**fast(name, **options))


def discrete(name: str) -> bool:
    """Whether the tests give ``name`` the point mass with Discrete(3) forces (it takes no Box)."""
    return "Box" not in ALGORITHMS[name].action_spaces


def factory_for(name: str, mass: float = 1.0) -> EnvFactory:
    """The core's point mass with an action space ``name`` acts in (Box where it can)."""
    return point_mass_factory(mass, discrete=discrete(name))
