"""The sample map of a curriculum method on a box (``[space] kind = "box"``): where in the box
its one agent trained, from the points its training environment recorded
(:class:`~acg_core.envs.samples.SampledTasks`, every seed together).

* one dimension: a histogram of the sampled values (training steps per bin);
* two dimensions: a scatter of the sampled points, or, beyond :data:`SCATTER_POINTS` points, a
  binned heatmap of the training steps per cell; the box's outline, the initial task ● and the
  target ★ drawn over it;
* more dimensions: not drawn (the caller notes it).

A grid's curricula have no sample map: their steps per task are in the attempt's info.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from acg_core.envs.samples import SampledTasks
from acg_core.methods import label as method_label
from acg_core.report.data import StudyData
from acg_core.report.figures import Drawn

__all__ = ["SCATTER_POINTS", "sample_map", "samples_of"]

#: up to this many points a 2-D map is a scatter, beyond it a binned heatmap
SCATTER_POINTS = 3000
#: bins per dimension of a histogram or a binned heatmap
BINS = 20


def samples_of(study: StudyData, method: str) -> list[SampledTasks]:
    """Every seed's recorded samples of ``method`` (seeds without any left out)."""
    out = []
    for run in study.runs:
        for attempt in run.attempts.get(method, []):
            found = SampledTasks.of_info(attempt.info)
            if found is not None and found.points:
                out.append(found)
    return out


def sample_map(study: StudyData, method: str) -> Drawn | None:
    """The sample map of ``method``; ``None`` when the space is not a box, has more than two
    dimensions, or no seed recorded a sample."""
    space = study.space
    p = len(space.dimensions)
    if not space.is_box or p > 2:
        return None
    found = samples_of(study, method)
    if not found:
        return None
    points = np.array([pt for s in found for pt in s.points], dtype=float)
    steps = np.array([st for s in found for st in s.steps], dtype=float)
    dropped = sum(s.dropped for s in found)
    name = method_label(method)
    seeds = len(found)
    fig = Figure(figsize=(5.6, 4.4 if p == 2 else 3.2))
    ax = fig.add_subplot()
    names = space.names
    if p == 1:
        ax.hist(points[:, 0], bins=BINS, range=(space.low[0], space.high[0]), weights=steps)
        ax.set_xlabel(names[0])
        ax.set_ylabel("training steps")
        for task, marker in ((space.initial, "o"), (space.target, "*")):
            ax.plot([task.values[0]], [0], marker, color="black", markersize=9, clip_on=False)
        how = "histogram of training steps"
    elif len(points) <= SCATTER_POINTS:
        ax.scatter(points[:, 0], points[:, 1], s=8, alpha=0.5, color="tab:red", linewidths=0)
        how = f"scatter of {len(points)} episodes' tasks"
    else:
        counts, xs, ys = np.histogram2d(
            points[:, 0],
            points[:, 1],
            bins=BINS,
            range=((space.low[0], space.high[0]), (space.low[1], space.high[1])),
            weights=steps,
        )
        image = ax.imshow(
            counts.T,
            origin="lower",
            extent=(xs[0], xs[-1], ys[0], ys[-1]),
            aspect="auto",
            cmap="viridis",
        )
        fig.colorbar(image, ax=ax, label="training steps per cell")
        how = f"training steps of {len(points)} episodes binned {BINS} × {BINS}"
    if p == 2:
        ax.add_patch(
            Rectangle(
                (space.low[0], space.low[1]),
                space.high[0] - space.low[0],
                space.high[1] - space.low[1],
                fill=False,
                edgecolor="0.3",
                linewidth=1,
            )
        )
        for task, marker in ((space.initial, "o"), (space.target, "*")):
            ax.plot(*task.values, marker, color="black", markersize=11)
        margins = [0.05 * (hi - lo) for lo, hi in zip(space.low, space.high, strict=True)]
        ax.set_xlim(space.low[0] - margins[0], space.high[0] + margins[0])
        ax.set_ylim(space.low[1] - margins[1], space.high[1] + margins[1])
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
    ax.set_title(f"{name}: tasks sampled in the box ({seeds} seed{'s' * (seeds > 1)})", fontsize=10)
    caption = (
        f"{name}: where its agent trained in the box ({how}; every seed together). "
        "● the initial task, ★ the target"
        + (f"; {dropped} later episodes not recorded." if dropped else ".")
    )
    return Drawn(f"samples_{method}", f"{name}: sampled tasks", caption, fig)
