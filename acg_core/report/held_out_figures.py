"""The held-out test set's two figures (:mod:`acg_core.report.held_out`).

* ``held_out_curve``: the share of the test set mastered (0 to 1) against each method's training
  timesteps, one line per method: the mean over seeds of each seed's step function (a share
  holds from its policy's timesteps to the next policy's; a seed that stopped early carries its
  last share on to the method's longest seed), with a 95 % percentile bootstrap band of that
  mean (``scipy.stats.bootstrap``, seeded) where two seeds or more have a value.
* ``held_out_map``: per method, each test task's share of seeds whose final policy masters it:
  a heatmap on the space's grid (1-D: one row; more than two dimensions: the first two, each
  cell the mean over the others), a scatter coloured by that share for sampled points (1-D: a
  strip; more than two dimensions: the first two).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from acg_core.methods import label as method_label
from acg_core.report.figures import COLOURS, CURRICULUM_COLOURS, Drawn
from acg_core.report.held_out import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    HeldOutData,
    MethodHeldOut,
    bootstrap_ci,
    step_values,
)
from acg_core.task import Task, TaskSpace, format_value

__all__ = ["held_out_curve_figure", "held_out_map_figure", "mean_band"]

#: the maps' colour scale: share of seeds, 0 to 1
CMAP = "viridis"


def _colour(method: str, index: int) -> str:
    return COLOURS.get(method, CURRICULUM_COLOURS[index % len(CURRICULUM_COLOURS)])


def mean_band(
    rows: Sequence[MethodHeldOut],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(xs, mean, low, high)``: the seeds' step functions on the union of their timesteps,
    their mean over the seeds with a value at each x and its bootstrap band (NaN where fewer
    than two seeds have one)."""
    xs = np.array(sorted({p.timesteps for h in rows for p in h.points}), dtype=float)
    values = np.array([step_values(h.points, xs) for h in rows])
    have = ~np.isnan(values)
    n = have.sum(axis=0)
    mean = np.where(
        n > 0, np.nansum(np.where(have, values, 0.0), axis=0) / np.maximum(n, 1), np.nan
    )
    low = np.full(xs.shape, np.nan)
    high = np.full(xs.shape, np.nan)
    cache: dict[tuple[float, ...], tuple[float | None, float | None]] = {}
    for j in range(xs.size):
        column = tuple(values[have[:, j], j].tolist())
        if len(column) < 2:
            continue
        if column not in cache:  # a step function repeats its columns
            cache[column] = bootstrap_ci(column)
        lo, hi = cache[column]
        low[j] = np.nan if lo is None else lo
        high[j] = np.nan if hi is None else hi
    return xs, mean, low, high


def held_out_curve_figure(data: HeldOutData) -> Drawn:
    """The share of the test set mastered over training, per method (mean and band)."""
    fig = Figure(figsize=(9, 5))
    ax = fig.add_subplot()
    end = max(p.timesteps for rows in data.methods.values() for h in rows for p in h.points)
    for index, (m, rows) in enumerate(data.methods.items()):
        if not rows:
            continue
        colour = _colour(m, index)
        xs, mean, low, high = mean_band(rows)
        xs = np.append(xs, float(end))  # every line reaches the longest method's end
        mean, low, high = (np.append(v, v[-1]) for v in (mean, low, high))
        ax.step(
            xs,
            mean,
            where="post",
            color=colour,
            linewidth=2,
            label=f"{method_label(m)} (n={len(rows)})",
        )
        if np.any(np.isfinite(low)):
            ax.fill_between(xs, low, high, step="post", color=colour, alpha=0.2, linewidth=0)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("the method's training timesteps (Algorithm 1's search counted in full)")
    ax.set_ylabel("share of the test set mastered")
    ax.set_title(f"Held-out test set ({data.test_set.describe()}): share mastered", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    caption = (
        "The share of the held-out test set each method's current policy masters (its mean "
        "return on a test task at or above the threshold), against the timesteps the method "
        "had trained when that policy became current. Per seed a step function: each share "
        "holds until the next policy; a seed that stopped early keeps its last share. Line: "
        "the mean over the seeds with a policy by then; band: 95 % percentile bootstrap "
        f"interval of that mean (scipy.stats.bootstrap, {BOOTSTRAP_RESAMPLES} resamples, seed "
        f"{BOOTSTRAP_SEED}), where two seeds or more have a value. Each line is carried on to "
        "the longest method's end."
    )
    return Drawn("held_out_curve", "held-out test set: share mastered over training", caption, fig)


def _shares(data: HeldOutData, method: str) -> dict[Task, float]:
    """Each test task's share of the seeds (with a final policy evaluated on it) whose final
    policy masters it."""
    per_seed = data.final_mastered.get(method, {})
    out: dict[Task, float] = {}
    for task in data.test_set.tasks:
        found = [m[task] for m in per_seed.values() if task in m]
        if found:
            out[task] = sum(found) / len(found)
    return out


def _grid_cells(space: TaskSpace, shares: Mapping[Task, float]) -> np.ndarray:
    """``[j, i]``: the mean share of the tasks at the first dimension's i-th and the second's
    j-th value (NaN: no task evaluated)."""
    dims = space.dimensions
    xs = dims[0].values
    ys = dims[1].values if len(dims) > 1 else (0.0,)
    total = np.zeros((len(ys), len(xs)))
    seen = np.zeros((len(ys), len(xs)))
    for task, share in shares.items():
        i = xs.index(task.values[0])
        j = ys.index(task.values[1]) if len(dims) > 1 else 0
        total[j, i] += share
        seen[j, i] += 1
    return np.where(seen > 0, total / np.maximum(seen, 1), np.nan)


def _draw_grid(
    ax: Axes, space: TaskSpace, shares: Mapping[Task, float]
) -> matplotlib.cm.ScalarMappable:
    dims = space.dimensions
    cells = _grid_cells(space, shares)
    image = ax.imshow(
        np.ma.masked_invalid(cells),
        origin="lower",
        cmap=matplotlib.colormaps[CMAP].with_extremes(bad="white"),
        vmin=0.0,
        vmax=1.0,
        aspect="auto",
    )
    ax.set_xticks(range(len(dims[0].values)), [format_value(v) for v in dims[0].values])
    ax.set_xlabel(dims[0].name)
    if len(dims) > 1:
        ax.set_yticks(range(len(dims[1].values)), [format_value(v) for v in dims[1].values])
        ax.set_ylabel(dims[1].name)
    else:
        ax.set_yticks([])
    for j, i in zip(*np.nonzero(np.isfinite(cells)), strict=True):
        v = float(cells[j, i])
        ax.text(
            i,
            j,
            f"{v:.2f}",
            ha="center",
            va="center",
            fontsize=7,
            color="black" if v > 0.6 else "white",
        )
    return image


def _draw_points(
    ax: Axes, space: TaskSpace, shares: Mapping[Task, float]
) -> matplotlib.cm.ScalarMappable:
    names = space.names
    tasks = list(shares)
    x = [t.values[0] for t in tasks]
    y = [t.values[1] for t in tasks] if len(names) > 1 else [0.0] * len(tasks)
    image = ax.scatter(
        x,
        y,
        c=[shares[t] for t in tasks],
        cmap=CMAP,
        vmin=0.0,
        vmax=1.0,
        s=28,
        edgecolors="0.3",
        linewidths=0.4,
    )
    ax.set_xlabel(names[0])
    if len(names) > 1:
        ax.set_ylabel(names[1])
    else:
        ax.set_yticks([])
    for task, marker in ((space.initial, "o"), (space.target, "*")):
        ty = task.values[1] if len(names) > 1 else 0.0
        ax.plot(
            [task.values[0]], [ty], marker, color="black", markerfacecolor="none", markersize=11
        )
    return image


def held_out_map_figure(data: HeldOutData, space: TaskSpace) -> Drawn:
    """Per method, each test task's share of seeds whose final policy masters it."""
    methods = [m for m, rows in data.methods.items() if rows]
    p = len(space.dimensions)
    on_grid = data.test_set.kind == "grid"
    tall = p > 1
    fig = Figure(figsize=(0.6 + 4.2 * len(methods), 4.2 if tall else 2.4), layout="constrained")
    axes = fig.subplots(1, len(methods), squeeze=False)[0]
    image = None
    for ax, m in zip(axes, methods, strict=True):
        shares = _shares(data, m)
        image = _draw_grid(ax, space, shares) if on_grid else _draw_points(ax, space, shares)
        ax.set_title(f"{method_label(m)} (n={len(data.methods[m])})", fontsize=9)
    if image is not None:
        fig.colorbar(
            image,
            ax=list(axes),
            label="share of seeds mastering the task",
            shrink=0.8,
            location="right" if tall else "bottom",
        )
    title = f"Held-out test set ({data.test_set.describe()}): mastered by the final policy"
    if p > 2:
        title += f" — the first two of {p} dimensions" + (
            " (each cell: the mean over the others)" if on_grid else ""
        )
    fig.suptitle(title, fontsize=10)
    caption = (
        "Per method, each test task's share of the seeds whose final policy masters it (mean "
        "return on the task at or above the threshold), over the seeds that evaluated it. "
        + (
            "A cell per grid task"
            if on_grid
            else "A point per sampled test task (○ the initial task, ☆ the target)"
        )
        + (f"; only the first two of the space's {p} dimensions are drawn." if p > 2 else ".")
    )
    return Drawn("held_out_map", "held-out test set: mastered per task", caption, fig)
