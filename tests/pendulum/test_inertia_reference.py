"""The poles' inertias read back from both engines equal the textbook formulas written here,
independently of ``acg_pendulum.constants`` (which both backends and the analytic linearisation
share), so that a wrong formula there cannot pass every other test unnoticed."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest
from acg_pendulum import DoubleInvertedPendulumEnv, PendulumParametriser, paper_grid

TASKS = [t for t in paper_grid() if t.label in ("0.3-0.3", "0.3-1.1", "1.1-0.3", "1.1-1.1")]


def textbook_transverse_inertia(shape: str, mass: float, length: float, radius: float) -> float:
    """About the centre of mass, perpendicular to the pole's axis."""
    if shape == "cylinder":  # solid cylinder: m (L^2/12 + r^2/4)
        return mass * (length**2 / 12 + radius**2 / 4)
    # capsule: a cylinder of length L and two hemispheres of radius r, mass split by volume;
    # hemisphere about its own centre of mass 83/320 m r^2, moved to the capsule's centre
    v_cyl, v_sph = math.pi * radius**2 * length, 4 / 3 * math.pi * radius**3
    m_c, m_s = mass * v_cyl / (v_cyl + v_sph), mass * v_sph / (v_cyl + v_sph)
    cyl = m_c * (length**2 / 12 + radius**2 / 4)
    d = length / 2 + 3 * radius / 8  # hemisphere's centre of mass from the capsule's centre
    hemi = 83 / 320 * (m_s / 2) * radius**2 + (m_s / 2) * d**2
    return cyl + 2 * hemi


def _read_back(env: DoubleInvertedPendulumEnv) -> list[tuple[float, float]]:
    """(mass, largest principal inertia) of the two poles, from the engine."""
    sim = env.sim
    if env.backend_name == "mujoco":
        m = sim.model
        return [
            (float(m.body(n).mass[0]), float(max(m.body(n).inertia))) for n in ("pole1", "pole2")
        ]
    body, cid = sim.body, sim.client
    out = []
    for link in (1, 2):
        info = pb.getDynamicsInfo(body, link, physicsClientId=cid)
        out.append((float(info[0]), float(max(info[2]))))
    return out


@pytest.mark.parametrize("preset,shape", [("roboschool", "cylinder"), ("gymnasium", "capsule")])
@pytest.mark.parametrize("task", TASKS, ids=lambda t: t.label)
def test_engine_inertias_match_the_textbook(backend: str, preset: str, shape: str, task) -> None:
    par = PendulumParametriser(preset=preset)
    physics = par.physics(task)
    assert physics["pole_shape"] == shape
    env = DoubleInvertedPendulumEnv(backend=backend, **physics)
    try:
        poles = _read_back(env)
    finally:
        env.close()
    total, ratio, radius = physics["pole_mass"], physics["mass_ratio"], physics["pole_radius"]
    expected_masses = (total * ratio, total * (1 - ratio))
    lengths = (task["length1"], task["length2"])
    for (mass, inertia), m, length in zip(poles, expected_masses, lengths, strict=True):
        assert mass == pytest.approx(m, rel=1e-6)
        # PyBullet keeps inertias in single precision
        expected = textbook_transverse_inertia(shape, m, length, radius)
        assert inertia == pytest.approx(expected, rel=1e-5)


def test_the_reference_formula_can_tell_the_shapes_apart() -> None:
    a = textbook_transverse_inertia("cylinder", 4.0, 0.6, 0.045)
    b = textbook_transverse_inertia("capsule", 4.0, 0.6, 0.045)
    assert not np.isclose(a, b, rtol=1e-3)
