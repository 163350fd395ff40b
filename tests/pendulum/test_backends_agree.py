"""MuJoCo and PyBullet simulate the same system, and both agree with an analytic reference.

Three comparisons, from the weakest reference to the strongest:

* open loop from the same near-upright state with the same actions, the pole angles of the two
  backends agree (tolerances justified at each test);
* the eigenvalues of each backend's finite-difference linearisation about upright agree with
  each other within 10 %;
* both agree within 10 % (in fact within 1 %) with the eigenvalues of the hand-derived
  Lagrangian linearisation of a cart with two uniform rods (:mod:`acg_pendulum.linear`), so
  the backends cannot both be wrong in the same way.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from acg_pendulum import paper_grid, resolve_constants
from acg_pendulum.env import BACKENDS
from acg_pendulum.linear import linearise

GRID = paper_grid()
CORNERS = [t for t in GRID if t.label in ("0.3-0.3", "0.3-1.1", "1.1-0.3", "1.1-1.1")]


def _open_loop(
    backend: str, constants: dict[str, Any], horizon: float, **options: Any
) -> np.ndarray:
    """Pole angles after each physics timestep under a fixed sinusoidal cart force."""
    sim = BACKENDS[backend](constants, **options)
    dt = constants["timestep"]
    sim.set_state(np.array([0.0, 0.02, -0.01]), np.zeros(3))
    angles = []
    for k in range(round(horizon / dt)):
        sim.step(10.0 * np.sin(2 * np.pi * k * dt / 0.4), 1)
        angles.append(sim.get_state()[0][1:])
    sim.close()
    return np.array(angles)


@pytest.mark.parametrize("task", CORNERS, ids=lambda t: t.label)
def test_same_integrator_gives_the_same_trajectory(task) -> None:
    """MuJoCo's Euler integrator and Bullet's are both semi-implicit Euler; with no damping
    (which MuJoCo's Euler integrates implicitly) they compute the same discrete system, so any
    difference in masses, inertias, geometry or actuation would show at once."""
    c = resolve_constants("roboschool", **task.params)
    mj = _open_loop("mujoco", c, 0.4, integrator="Euler")
    pb = _open_loop("pybullet", c, 0.4)
    assert np.abs(mj).max() > 0.05  # the poles did move
    np.testing.assert_allclose(pb, mj, atol=1e-6)


@pytest.mark.parametrize("timestep", [None, 0.001], ids=["preset-dt", "dt=1ms"])
@pytest.mark.parametrize("preset", ["roboschool", "gymnasium"])
@pytest.mark.parametrize("task", CORNERS, ids=lambda t: t.label)
def test_open_loop_angles_agree(task, preset: str, timestep: float | None) -> None:
    """MuJoCo integrates with RK4 (error O(dt⁴)), Bullet with semi-implicit Euler, a
    first-order method: its local error on a mode growing like e^{λt} is O((λ·dt)²) of the
    state per step and it accumulates over the ~1/(λ·dt) steps of each e-folding, so the
    difference is O(λ·dt) of the excursion. We allow ``λ_max · dt`` of the largest excursion
    (λ_max the fastest unstable eigenvalue of the analytic model) + 0.1 mrad; measured, the
    difference is 0.45-0.8 of that at the presets' timesteps and shrinks with dt."""
    params = dict(task.params, **({"timestep": timestep} if timestep else {}))
    c = resolve_constants(preset, **params)
    mj = _open_loop("mujoco", c, 0.3)
    pb = _open_loop("pybullet", c, 0.3)
    excursion = np.abs(mj).max()
    assert excursion > 0.02  # the poles did move
    rate = linearise(c).eigenvalues().real.max()
    assert np.abs(mj - pb).max() <= rate * c["timestep"] * excursion + 1e-4


def _fd_eigenvalues(backend: str, constants: dict[str, Any], eps: float = 1e-5) -> np.ndarray:
    """Continuous-time eigenvalues ``log(μ)/dt`` of a central-difference Jacobian of one
    physics timestep about upright, sorted by real part."""
    sim = BACKENDS[backend](constants)
    columns = []
    for i in range(6):
        ends = []
        for sign in (1.0, -1.0):
            s = np.zeros(6)
            s[i] = sign * eps
            sim.set_state(s[:3], s[3:])
            sim.step(0.0, 1)
            q, v = sim.get_state()
            ends.append(np.concatenate([q, v]))
        columns.append((ends[0] - ends[1]) / (2 * eps))
    sim.close()
    mu = np.linalg.eigvals(np.array(columns).T).astype(complex)
    values = np.log(mu) / constants["timestep"]
    return values[np.argsort(values.real, kind="stable")]


def _assert_eigenvalues_close(actual: np.ndarray, expected: np.ndarray, rel: float) -> None:
    """The two stable and two unstable pole modes within ``rel``; the cart's two modes (a
    double zero, or 0 and -d/M with damping) within 0.05 /s, as a relative error of a zero is
    meaningless."""
    for a, e in zip(actual, expected, strict=True):
        if abs(e) > 0.5:
            assert abs(a - e) <= rel * abs(e), (actual, expected)
        else:
            assert abs(a - e) <= 0.05, (actual, expected)


@pytest.mark.parametrize("preset", ["roboschool", "gymnasium"])
def test_linearised_eigenvalues_agree_between_backends_and_with_the_analytic_model(
    preset: str,
) -> None:
    for task in GRID:
        c = resolve_constants(preset, **task.params)
        analytic = linearise(c).eigenvalues()
        mj, pb = _fd_eigenvalues("mujoco", c), _fd_eigenvalues("pybullet", c)
        assert analytic.real.max() > 2.0  # upright is unstable: the test is not vacuous
        _assert_eigenvalues_close(pb, mj, rel=0.10)
        _assert_eigenvalues_close(mj, analytic, rel=0.10)
        _assert_eigenvalues_close(pb, analytic, rel=0.10)
        # measured: MuJoCo (RK4) within 0.01 %, PyBullet (Euler) within 0.5 %
        _assert_eigenvalues_close(mj, analytic, rel=0.01)
        _assert_eigenvalues_close(pb, analytic, rel=0.01)


def test_eigenvalues_see_a_change_of_the_physics() -> None:
    """The comparison can fail: a 20 % heavier upper pole moves the fast unstable mode by
    more than the tolerance."""
    base = resolve_constants("roboschool", length1=0.3, length2=1.1)
    heavier = {**base, "mass_ratio": 0.4}
    with pytest.raises(AssertionError):
        _assert_eigenvalues_close(
            _fd_eigenvalues("pybullet", heavier), linearise(base).eigenvalues(), rel=0.01
        )


@pytest.mark.parametrize("task", CORNERS[:2], ids=lambda t: t.label)
def test_small_motion_follows_the_analytic_linear_model(backend: str, task) -> None:
    """For a 1 mrad perturbation nonlinear terms are ~1e-6 relative: each backend's
    trajectory follows the exact discretisation of the analytic model within its integrator's
    error (5 % of the excursion over 0.2 s at 1 ms)."""
    c = resolve_constants("roboschool", **{**task.params, "timestep": 0.001})
    phi, gamma = linearise(c).discrete(c["timestep"])
    sim = BACKENDS[backend](c)
    s = np.array([0.0, 1e-3, -5e-4, 0.0, 0.0, 0.0])
    sim.set_state(s[:3], s[3:])
    worst, excursion = 0.0, 0.0
    for k in range(200):
        force = 0.5 * np.cos(2 * np.pi * k / 100)
        s = phi @ s + gamma * force
        sim.step(force, 1)
        q, _ = sim.get_state()
        worst = max(worst, float(np.abs(q[1:] - s[1:3]).max()))
        excursion = max(excursion, float(np.abs(s[1:3]).max()))
    sim.close()
    assert excursion > 2e-3
    assert worst <= 0.05 * excursion


def test_joint_damping_is_the_same_on_both_backends() -> None:
    """PyBullet has no joint damping of its own; ours is an explicit torque per timestep. With
    strong damping it moves the fast stable mode from -11 to -23 /s; at a 1 ms timestep
    (explicit damping's error is O(λ·dt)) both backends match the analytic model within 2 %."""
    base = resolve_constants("roboschool", length1=0.3, length2=1.1, timestep=0.001)
    damped = {**base, "damping": 1.0}
    analytic = linearise(damped).eigenvalues()
    undamped = linearise(base).eigenvalues()
    assert abs(analytic[0] - undamped[0]) > 0.5 * abs(undamped[0])  # damping matters here
    for backend in ("mujoco", "pybullet"):
        _assert_eigenvalues_close(_fd_eigenvalues(backend, damped), analytic, rel=0.02)
