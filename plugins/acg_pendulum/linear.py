"""The analytic linearisation of a cart with two uniform rods about the upright equilibrium.

An independent reference for both backends (derived by hand, not from either engine), and a
starting point for LQR controllers. Coordinates are the environment's joint coordinates
``q = (x, θ1, θ2)``: cart position, lower pole angle from vertical, upper pole angle relative
to the lower one.

Derivation (Lagrangian). Write the absolute pole angles ``φ1 = θ1``, ``φ2 = θ1 + θ2``; rod
``i`` has mass ``m_i``, length ``L_i``, centre of mass at ``l_i = L_i / 2`` from its hinge and
inertia ``J_i`` about its centre of mass. The centres of mass are at::

    p1 = (x + l1 sin φ1,              l1 cos φ1)
    p2 = (x + L1 sin φ1 + l2 sin φ2,  L1 cos φ1 + l2 cos φ2)

Kinetic energy, to second order about ``φ = 0`` (``cos ≈ 1``)::

    T = ½ M ẋ² + ½ m1 (ẋ + l1 φ̇1)² + ½ J1 φ̇1² + ½ m2 (ẋ + L1 φ̇1 + l2 φ̇2)² + ½ J2 φ̇2²

Potential energy ``V = g (m1 l1 cos φ1 + m2 (L1 cos φ1 + l2 cos φ2))``, whose Hessian at the
top is ``−G`` with ``G = diag(0, g (m1 l1 + m2 L1), g m2 l2)``. With the joint damping ``d``
on every joint (a dissipation ``½ d (ẋ² + θ̇1² + θ̇2²)``) and the cart force ``F``, the
Euler-Lagrange equations linearise to ``M q̈ + D q̇ − G q = B F`` in absolute angles, with::

    M = [[M + m1 + m2,     m1 l1 + m2 L1,           m2 l2      ],
         [m1 l1 + m2 L1,   m1 l1² + J1 + m2 L1²,    m2 L1 l2   ],
         [m2 l2,           m2 L1 l2,                m2 l2² + J2]]

and the change to relative angles ``q_abs = P q`` (``P = [[1,0,0],[0,1,0],[0,1,1]]``) gives
``Pᵀ M P q̈ + d q̇ − Pᵀ G P q = e_x F``. The state-space form is ``ṡ = A s + b F`` for
``s = (q, q̇)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .constants import rods

__all__ = ["Linearisation", "linearise", "lqr_gain"]


@dataclass(frozen=True)
class Linearisation:
    """The linear model ``ṡ = A s + b F`` about upright, ``s = (x, θ1, θ2, ẋ, θ̇1, θ̇2)``.

    :param mass: the 3×3 mass matrix in joint coordinates.
    :param stiffness: the 3×3 gravity matrix ``Pᵀ G P`` (positive: it destabilises).
    :param damping: the 3×3 damping matrix.
    :param A: the 6×6 state matrix.
    :param b: the 6-vector input matrix for the cart force in newtons.
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    A: np.ndarray
    b: np.ndarray

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A`` (1/s), sorted by real part."""
        values = np.linalg.eigvals(self.A)
        return values[np.argsort(values.real, kind="stable")]

    def discrete(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The exact zero-order-hold discretisation ``(Φ, Γ)`` for a step of ``dt`` seconds."""
        n = self.A.shape[0]
        block = np.zeros((n + 1, n + 1))
        block[:n, :n], block[:n, n] = self.A * dt, self.b * dt
        full = _expm(block)
        return full[:n, :n], full[:n, n]


def _expm(matrix: np.ndarray) -> np.ndarray:
    """The matrix exponential by scaling and squaring of a Taylor series (enough for these
    small, well-scaled matrices; avoids a SciPy dependency). Works for defective matrices
    too, like the cart's double zero eigenvalue."""
    norm = float(np.abs(matrix).sum(axis=1).max())
    squarings = max(0, int(np.ceil(np.log2(norm / 0.25))) if norm > 0.25 else 0)
    scaled = matrix / 2.0**squarings
    result, term = np.eye(len(matrix)), np.eye(len(matrix))
    for k in range(1, 20):
        term = term @ scaled / k
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def linearise(constants: Mapping[str, Any]) -> Linearisation:
    """The analytic linearisation of the pendulum of ``constants`` (see the module doc)."""
    lower, upper = rods(constants)
    cart = float(constants["cart_mass"])
    g, d = float(constants["gravity"]), float(constants["damping"])
    m1, m2 = lower.mass, upper.mass
    big_l1, l1, l2 = lower.length, lower.com, upper.com
    j1, j2 = lower.inertia_transverse, upper.inertia_transverse
    mass_abs = np.array(
        [
            [cart + m1 + m2, m1 * l1 + m2 * big_l1, m2 * l2],
            [m1 * l1 + m2 * big_l1, m1 * l1**2 + j1 + m2 * big_l1**2, m2 * big_l1 * l2],
            [m2 * l2, m2 * big_l1 * l2, m2 * l2**2 + j2],
        ]
    )
    gravity_abs = np.diag([0.0, g * (m1 * l1 + m2 * big_l1), g * m2 * l2])
    p = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]])
    mass = p.T @ mass_abs @ p
    stiffness = p.T @ gravity_abs @ p
    damping = d * np.eye(3)
    inv = np.linalg.inv(mass)
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    a[3:, :3] = inv @ stiffness
    a[3:, 3:] = -inv @ damping
    b = np.concatenate([np.zeros(3), inv @ np.array([1.0, 0.0, 0.0])])
    return Linearisation(mass=mass, stiffness=stiffness, damping=damping, A=a, b=b)


def lqr_gain(
    model: Linearisation,
    dt: float,
    state_weights: tuple[float, ...] = (1.0, 10.0, 10.0, 0.1, 0.1, 0.1),
    force_weight: float = 1e-4,
    iterations: int = 5000,
) -> np.ndarray:
    """The discrete-time LQR gain ``K`` (force ``F = −K s``) for steps of ``dt`` seconds.

    Solves the discrete Riccati equation by fixed-point iteration (no SciPy). A reference
    controller: it shows a task can be balanced, and with which return.
    """
    phi, gamma = model.discrete(dt)
    gamma = gamma.reshape(-1, 1)
    q = np.diag(state_weights)
    p = q.copy()
    for _ in range(iterations):
        gain = np.linalg.solve(force_weight + gamma.T @ p @ gamma, gamma.T @ p @ phi)
        nxt = q + phi.T @ p @ (phi - gamma @ gain)
        if np.allclose(nxt, p, rtol=1e-11, atol=1e-11):
            p = nxt
            break
        p = nxt
    return np.linalg.solve(force_weight + gamma.T @ p @ gamma, gamma.T @ p @ phi).ravel()
