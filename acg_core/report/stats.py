"""The report's statistics: Student-t confidence intervals and curves on a common grid.

The t quantile is computed here (exactly, for integer degrees of freedom, from the closed form
of the t distribution's CDF) so the report needs nothing beyond numpy and matplotlib.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["band", "mean_ci", "on_grid", "t_quantile"]


def _t_two_sided(t: float, df: int) -> float:
    """P(|T| < t) for Student's t with ``df`` degrees of freedom (closed form in
    θ = atan(t / √df): a finite series in cos θ, odd and even ``df`` apart)."""
    theta = math.atan(t / math.sqrt(df))
    c2 = math.cos(theta) ** 2
    s = math.sin(theta)
    if df % 2 == 1:
        total, term = 0.0, 1.0
        if df > 1:
            total = term = math.cos(theta)
            for k in range(1, (df - 3) // 2 + 1):
                term *= c2 * (2 * k) / (2 * k + 1)
                total += term
        return (2 / math.pi) * (theta + s * total) if df > 1 else 2 * theta / math.pi
    total = term = 1.0
    for k in range(1, (df - 2) // 2 + 1):
        term *= c2 * (2 * k - 1) / (2 * k)
        total += term
    return s * total


def t_quantile(confidence: float, df: int) -> float:
    """The t value with P(|T| < t) = ``confidence`` (0.95 → 12.706 for df = 1, 2.776 for df =
    4), by bisection on the exact CDF."""
    if df < 1:
        raise ValueError("df must be >= 1")
    lo, hi = 0.0, 1.0
    while _t_two_sided(hi, df) < confidence:
        hi *= 2
    for _ in range(200):
        mid = (lo + hi) / 2
        if _t_two_sided(mid, df) < confidence:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    return (lo + hi) / 2


def mean_ci(
    values: Sequence[float], confidence: float = 0.95
) -> tuple[float | None, float | None, float | None]:
    """(mean, low, high): the mean and its ``confidence`` interval mean ± t·s/√n with the
    sample standard deviation s and n - 1 degrees of freedom. No values: all ``None``; one
    value: no interval (``None`` bounds)."""
    n = len(values)
    if n == 0:
        return None, None, None
    mean = float(sum(values)) / n
    if n == 1:
        return mean, None, None
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    half = t_quantile(confidence, n - 1) * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def on_grid(xs: Sequence[float], ys: Sequence[float], grid: np.ndarray) -> np.ndarray:
    """A curve on ``grid``: linear interpolation between its points, its last value carried
    forward after its end (the attempt stopped: solved, or out of budget), NaN before its
    first point."""
    out = np.full(grid.shape, np.nan)
    if not xs:
        return out
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    inside = grid >= x[0]
    out[inside] = np.interp(grid[inside], x, y)  # np.interp holds y[-1] beyond x[-1]
    return out


def band(
    curves: np.ndarray, confidence: float = 0.95
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per grid point over the seeds (rows of ``curves``) that have a value there: the mean,
    the t-interval bounds (NaN where fewer than two seeds have a value) and the number of
    seeds."""
    have = ~np.isnan(curves)
    n = have.sum(axis=0)
    filled = np.where(have, curves, 0.0)
    safe = np.maximum(n, 1)
    mean = np.where(n > 0, filled.sum(axis=0) / safe, np.nan)
    dev = np.where(have, curves - mean, 0.0)
    sd = np.sqrt((dev**2).sum(axis=0) / np.maximum(n - 1, 1))
    quantiles = {int(k): t_quantile(confidence, int(k) - 1) for k in set(n.tolist()) if k >= 2}
    tq = np.array([quantiles.get(int(k), np.nan) for k in n])
    half = np.where(n >= 2, tq * sd / np.sqrt(safe), np.nan)
    return mean, mean - half, mean + half, n
