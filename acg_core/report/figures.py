"""The report's figures, drawn with matplotlib's object API (no pyplot state, Agg canvas).

* Figs. 3/4 style: timesteps to solve each task, scratch and direct (first dimension to the
  right, second up; one dimension: a strip). Over several seeds a cell shows the mean over the
  seeds that solved it and ``k/K``; a task no seed solved is hatched with ✗, never coloured.
* Figs. 5-7 style: one grey-scale map per Algorithm 1 iteration: the timesteps of each attempt
  (darker: more of the budget), difficult tasks black, tasks no longer candidates hatched,
  tasks pruned after the iteration cross-hatched in red, the prior ● and the chosen task ★.
* Zero-shot maps: the prior's evaluation return on every candidate before training — π₀ from
  the direct baseline's t = 0 evaluations (``transfer_direct``), and each Algorithm 1
  iteration's prior from its screening (``screening_seed<s>_<i>``, ``[search] screen``).
* Figs. 8/9 style: the three methods' learning curves on their way to the target along the
  timesteps they trained (switches between tasks as vertical lines), the mean over seeds and
  its 95 % t-band.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")  # no display needed; the object API below does not touch pyplot

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from acg_core.formatting import count, format_steps
from acg_core.methods import STUDY_METHODS
from acg_core.methods import label as method_label
from acg_core.report.data import IterationView, RunData, StudyData, curve_of
from acg_core.report.stats import band, on_grid
from acg_core.task import Task, TaskSpace, format_value

__all__ = [
    "GRID_POINTS",
    "Drawn",
    "baseline_heatmap",
    "figure_bytes",
    "iteration_map",
    "screening_map",
    "target_curves",
]

GRID_POINTS = 300
COLOURS = {"scratch": "tab:blue", "direct": "tab:orange", "plan": "tab:green"}
#: the curriculum methods' colours, in the study's order
CURRICULUM_COLOURS = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
NAMES = {m.value: m.label for m in STUDY_METHODS}


def _colours(study: StudyData) -> dict[str, str]:
    """Every method's colour: the built-ins' fixed ones, then the curriculum methods'."""
    extra = {
        m: CURRICULUM_COLOURS[i % len(CURRICULUM_COLOURS)] for i, m in enumerate(study.curricula)
    }
    return {**COLOURS, **extra}


@dataclass
class Drawn:
    """A figure with the file stem it is saved under and a caption for the HTML page."""

    name: str
    title: str
    caption: str
    figure: Figure


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110, bbox_inches="tight")
    return buf.getvalue()


def _layout(space: TaskSpace) -> tuple[list[float], list[float] | None, str, str]:
    dims = space.dimensions
    xs = list(dims[0].values)
    ys = list(dims[1].values) if len(dims) == 2 else None
    return xs, ys, dims[0].name, dims[1].name if len(dims) == 2 else ""


def _position(space: TaskSpace, task: Task) -> tuple[int, int]:
    dims = space.dimensions
    i = dims[0].values.index(task[dims[0].name])
    j = dims[1].values.index(task[dims[1].name]) if len(dims) == 2 else 0
    return i, j


def _fraction(grid: np.ndarray, value: float) -> float:
    """Where ``value`` lies in the colour scale (``imshow`` spans the grid's finite values),
    0 to 1, for a legible label colour."""
    finite = grid[np.isfinite(grid)]
    low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    return (value - low) / (high - low) if high > low else 0.0


def _axes_for(space: TaskSpace, title: str) -> tuple[Figure, Axes]:
    xs, ys, xname, yname = _layout(space)
    rows = len(ys) if ys else 1
    fig = Figure(figsize=(1.0 + 1.1 * len(xs), 1.4 + 1.0 * rows))
    ax = fig.add_subplot()
    ax.set_xlim(-0.5, len(xs) - 0.5)
    ax.set_ylim(-0.5, rows - 0.5)
    ax.set_xticks(range(len(xs)), [format_value(v) for v in xs])
    ax.set_xlabel(xname)
    if ys:
        ax.set_yticks(range(rows), [format_value(v) for v in ys])
        ax.set_ylabel(yname)
    else:
        ax.set_yticks([])
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=10)
    return fig, ax


def _heatmap(
    space: TaskSpace,
    title: str,
    values: Mapping[Task, float],
    *,
    cmap: str,
    label: str,
    vmin: float | None = None,
    vmax: float | None = None,
) -> tuple[Figure, Axes, np.ndarray]:
    """A figure of the space with one colour per task of ``values`` (white: no value) and its
    colour bar; the grid of values (``[j, i]``, NaN where none) for the caller's labels."""
    fig, ax = _axes_for(space, title)
    xs, ys, _, _ = _layout(space)
    grid = np.full((len(ys) if ys else 1, len(xs)), np.nan)
    for t, v in values.items():
        i, j = _position(space, t)
        grid[j, i] = v
    image = ax.imshow(
        np.ma.masked_invalid(grid),
        origin="lower",
        cmap=matplotlib.colormaps[cmap].with_extremes(bad="white"),
        aspect="equal",
        extent=(-0.5, len(xs) - 0.5, -0.5, grid.shape[0] - 0.5),
        vmin=vmin,
        vmax=vmax,
    )
    fig.colorbar(
        image,
        ax=ax,
        label=label,
        shrink=0.8,
        location="right" if ys else "bottom",
        pad=0.25 if not ys else 0.05,
    )
    return fig, ax, grid


def _return_map(
    space: TaskSpace, title: str, returns: Mapping[Task, float], threshold: float
) -> tuple[Figure, Axes]:
    """Zero-shot returns on a shared scale from ``min(0, lowest)`` to ``max(threshold,
    highest)``, each cell labelled with its return; a cell at or above the threshold is
    outlined (its attempt is solved at t = 0)."""
    finite = [v for v in returns.values() if np.isfinite(v)]
    fig, ax, _ = _heatmap(
        space,
        title,
        returns,
        cmap="magma",
        label="evaluation return at t = 0",
        vmin=min(0.0, *finite) if finite else 0.0,
        vmax=max(threshold, *finite) if finite else threshold,
    )
    for t, v in returns.items():
        i, j = _position(space, t)
        bright = v > 0.6 * threshold
        ax.text(
            i,
            j,
            f"{v:.0f}",
            ha="center",
            va="center",
            fontsize=7,
            color="black" if bright else "white",
        )
        if v >= threshold:
            ax.add_patch(
                Rectangle(
                    (i - 0.45, j - 0.45), 0.9, 0.9, fill=False, edgecolor="tab:green", linewidth=2
                )
            )
    return fig, ax


def baseline_heatmap(study: StudyData, method: str) -> Drawn | None:
    """Fig. 3 (scratch) / Fig. 4 (direct): timesteps to solve each task; ``None`` when no seed
    finished the baseline. Spaces of more than two dimensions are not drawn (the caller notes
    it)."""
    runs = [r for r in study.runs if r.results.get(method) is not None]
    if not runs or len(study.space.dimensions) > 2:
        return None
    space = study.space
    per_task: dict[Task, list[int | None]] = {t: [] for t in space.tasks}
    for run in runs:
        cells = run.baseline(method)
        for t in space.tasks:
            a = cells.get(t)
            if a is not None:  # a task the baseline did not train ([run] scratch_tasks) is absent
                per_task[t].append(a.timesteps if a.solved else None)
    k = len(runs)
    what = "from scratch" if method == "scratch" else f"from π₀ ({space.initial.label})"
    means = {
        t: float(np.mean(solved))
        for t, values in per_task.items()
        if (solved := [v for v in values if v is not None])
    }
    fig, ax, grid = _heatmap(
        space,
        f"{NAMES[method]}: timesteps to solve each task {what}"
        + (f", mean of {k} seeds" if k > 1 else f", seed {runs[0].seed}"),
        means,
        cmap="viridis",
        label="timesteps to solve (solved seeds)",
    )
    for t, values in per_task.items():
        i, j = _position(space, t)
        solved = [v for v in values if v is not None]
        if not values:
            ax.text(i, j, "not run", ha="center", va="center", fontsize=7, color="0.4")
            continue
        if not solved:
            ax.add_patch(
                Rectangle(
                    (i - 0.5, j - 0.5),
                    1,
                    1,
                    facecolor="white",
                    edgecolor="0.3",
                    hatch="xx",
                    linewidth=0.5,
                )
            )
            ax.text(
                i,
                j,
                "✗\nnot solved",
                ha="center",
                va="center",
                fontsize=7,
                bbox={"facecolor": "white", "edgecolor": "none", "pad": 1},
            )
            continue
        label = format_steps(float(np.mean(solved))) + (
            f"\n{len(solved)}/{len(values)}" if len(solved) < len(values) else ""
        )
        bright = np.isfinite(grid[j, i]) and _fraction(grid, float(grid[j, i])) > 0.6
        ax.text(
            i, j, label, ha="center", va="center", fontsize=7, color="black" if bright else "white"
        )
    caption = (
        f"{NAMES[method]} on every task (the paper's Fig. {3 if method == 'scratch' else 4}). "
        "Colour: timesteps to reach the threshold, mean over the seeds that solved the task; "
        "k/K: solved in only k of the K seeds that trained it; hatched ✗: not solved within the "
        "budget in any seed; 'not run': no seed trained it ([run] scratch_tasks = 'target')."
    )
    return Drawn(f"heatmap_{method}", f"{NAMES[method]}: timesteps to solve", caption, fig)


def _pruned(ax: Axes, i: int, j: int) -> None:
    """The red cross-hatch of a task pruned after the iteration."""
    ax.add_patch(
        Rectangle(
            (i - 0.5, j - 0.5), 1, 1, fill=False, edgecolor="tab:red", hatch="xx", linewidth=0
        )
    )


#: the fill of a candidate exact skipping left unattempted: light, and unlike "solved" grey
_SKIPPED = "#cfe0f0"


def _cell_label(ax: Axes, i: int, j: int, text: str) -> None:
    """A cell's word, legible over any fill or hatch (on a white box)."""
    ax.text(
        i,
        j,
        text,
        ha="center",
        va="center",
        fontsize=7,
        color="0.15",
        bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.5, "alpha": 0.9},
    )


def iteration_map(run: RunData, view: IterationView) -> Drawn:
    """Figs. 5-7: one Algorithm 1 iteration of one seed in grey scale."""
    space = run.space
    fig, ax = _axes_for(
        space,
        f"seed {run.seed}, iteration {view.iteration}: prior {view.prior.label}, "
        f"budget {format_steps(view.budget)}",
    )
    for t in space.tasks:
        i, j = _position(space, t)
        if t in view.attempts:
            solved, steps = view.attempts[t]
            if solved:
                frac = min(1.0, steps / max(view.budget, 1))
                grey = 0.95 - 0.65 * frac  # light: few timesteps; never black (black = difficult)
                ax.add_patch(
                    Rectangle((i - 0.5, j - 0.5), 1, 1, facecolor=str(grey), edgecolor="white")
                )
                ax.text(
                    i,
                    j - 0.28,
                    format_steps(steps),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="black" if grey > 0.55 else "white",
                )
            else:
                ax.add_patch(
                    Rectangle((i - 0.5, j - 0.5), 1, 1, facecolor="black", edgecolor="white")
                )
                ax.text(
                    i, j - 0.28, "difficult", ha="center", va="center", fontsize=7, color="white"
                )
            if t in view.pruned:
                _pruned(ax, i, j)
        elif t in view.removed:
            ax.add_patch(
                Rectangle(
                    (i - 0.5, j - 0.5),
                    1,
                    1,
                    facecolor="white",
                    edgecolor="0.6",
                    hatch="///",
                    linewidth=0,
                )
            )
        elif t in view.skipped:
            ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, facecolor=_SKIPPED, edgecolor="white"))
            if t in view.pruned:
                _pruned(ax, i, j)
            _cell_label(ax, i, j, "skipped")
        else:
            _cell_label(ax, i, j, "not run")
    markers = [(view.prior, "o", "tab:blue", "prior"), (space.target, "D", "none", "target")]
    if view.chosen is not None:
        markers.append((view.chosen, "*", "tab:red", "chosen"))
    for task, marker, colour, _ in markers:
        i, j = _position(space, task)
        ax.plot(
            [i],
            [j + 0.15],
            marker=marker,
            markersize=12 if marker == "*" else 8,
            color="tab:red" if colour == "none" else colour,
            markerfacecolor=colour,
            markeredgecolor="tab:red" if colour == "none" else "black",
            linestyle="none",
        )
    handles = [
        Patch(facecolor="0.6", label="solved (grey: timesteps / budget)"),
        Patch(facecolor="black", label="difficult"),
        Patch(facecolor="white", edgecolor="0.6", hatch="///", label="no longer a candidate"),
        Patch(
            facecolor="white", edgecolor="tab:red", hatch="xx", label="pruned after this iteration"
        ),
        *(
            [Patch(facecolor=_SKIPPED, label="skipped (could not be chosen)")]
            if view.skipped
            else []
        ),
        *(
            [Patch(facecolor="white", edgecolor="0.6", label="not run")]
            if any(
                t not in view.attempts and t not in view.removed and t not in view.skipped
                for t in space.tasks
            )
            else []
        ),
        Line2D([], [], marker="o", color="tab:blue", linestyle="none", label="prior"),
        Line2D(
            [], [], marker="*", color="tab:red", markersize=10, linestyle="none", label="chosen"
        ),
        Line2D(
            [],
            [],
            marker="D",
            color="tab:red",
            markerfacecolor="none",
            linestyle="none",
            label="target",
        ),
    ]
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, frameon=False
    )
    chosen = view.chosen.label if view.chosen else "none (nothing solved)"
    caption = (
        f"Seed {run.seed}, iteration {view.iteration} of Algorithm 1 (the paper's Figs. 5-7): "
        f"{count(len(view.attempts), 'attempt')} from {view.prior.label}; chosen {chosen}; "
        f"{len(view.pruned)} pruned"
        + (f"; {len(view.skipped)} skipped (could not be chosen)." if view.skipped else ".")
    )
    return Drawn(
        f"iteration_seed{run.seed}_{view.iteration}",
        f"seed {run.seed}, iteration {view.iteration}",
        caption,
        fig,
    )


def _zero_shot(run: RunData) -> dict[Task, float]:
    """π₀'s evaluation return on each task before any training: the first evaluation
    (``t = 0``) of the direct baseline's attempts."""
    out = {}
    for task, a in run.baseline("direct").items():
        if a.prior is not None and a.curve and a.curve[0][0] == 0:
            out[task] = a.curve[0][1]
    return out


def transfer_heatmap(study: StudyData) -> Drawn | None:
    """The zero-shot transfer map: π₀'s return on every task before training, mean over the
    seeds (``None`` when no direct baseline evaluated its prior)."""
    if len(study.space.dimensions) > 2:
        return None
    per_seed = [z for run in study.runs if (z := _zero_shot(run))]
    if not per_seed:
        return None
    space = study.space
    means = {
        t: float(np.mean(values))
        for t in space.tasks
        if (values := [z[t] for z in per_seed if t in z])
    }
    k = len(per_seed)
    fig, _ = _return_map(
        space,
        f"π₀ ({space.initial.label}) on every task before training, "
        + (f"mean of {k} seeds" if k > 1 else "one seed"),
        means,
        study.threshold,
    )
    caption = (
        "Zero-shot transfer: the evaluation return of π₀ on each task before any "
        "training (the first evaluation of the direct baseline's attempts), against the "
        f"threshold {study.threshold:g}. A task at or above it is solved at t = 0."
    )
    return Drawn("transfer_direct", "zero-shot transfer from π₀", caption, fig)


def screening_map(run: RunData, view: IterationView) -> Drawn | None:
    """One iteration's zero-shot screening: the prior's return on each candidate before the
    iteration trained (``None``: the iteration was not screened)."""
    if not view.screening:
        return None
    space = run.space
    fig, ax = _return_map(
        space,
        f"seed {run.seed}, iteration {view.iteration}: prior {view.prior.label} on each "
        "candidate before training",
        view.screening,
        run.threshold,
    )
    marks = [(view.prior, "o", "tab:blue")]
    if view.chosen is not None:
        marks.append((view.chosen, "*", "tab:red"))
    for task, marker, colour in marks:
        i, j = _position(space, task)
        ax.plot(
            [i],
            [j + 0.3],
            marker=marker,
            markersize=10 if marker == "*" else 7,
            color=colour,
            markeredgecolor="black",
            linestyle="none",
        )
    ready = sorted((t for t, v in view.screening.items() if v >= run.threshold), key=space.index)
    caption = (
        f"Seed {run.seed}, iteration {view.iteration}: zero-shot screening, the evaluation "
        f"return of the prior {view.prior.label} (●) on each of the {len(view.screening)} "
        "candidates before the iteration trained (the same evaluation each attempt starts "
        f"with); threshold {run.threshold:g}. Outlined in green, solved at t = 0 by its attempt: "
        + (", ".join(t.label for t in ready) or "none")
        + (f"; ★ chosen {view.chosen.label}." if view.chosen else ".")
    )
    return Drawn(
        f"screening_seed{run.seed}_{view.iteration}",
        f"seed {run.seed}, iteration {view.iteration}: zero-shot screening",
        caption,
        fig,
    )


def solved_fraction(study: StudyData) -> Drawn | None:
    """The fraction of seeds whose target each method solved within x path timesteps (a seed
    that did not solve it is censored: it never counts), so unsolved seeds are shown, not
    dropped."""
    series = {
        m: [
            s.path_timesteps
            for run in study.runs
            if (s := run.summaries.get(m)) and s.status not in ("pending", "interrupted")
        ]
        for m in study.methods
    }
    colours = _colours(study)
    series = {m: v for m, v in series.items() if v}
    if not series:
        return None
    fig = Figure(figsize=(8, 4.5))
    ax = fig.add_subplot()
    end = max((x for v in series.values() for x in v if x is not None), default=1)
    for m, values in series.items():
        solved = sorted(x for x in values if x is not None)
        xs = [0.0, *[float(x) for x in solved], float(end) * 1.05]
        ys = [0.0, *[(k + 1) / len(values) for k in range(len(solved))], len(solved) / len(values)]
        ax.step(
            xs,
            ys,
            where="post",
            color=colours[m],
            linewidth=2,
            label=f"{method_label(m)} ({len(solved)}/{len(values)} solved)",
        )
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("path timesteps (scratch: the target's own)")
    ax.set_ylabel("fraction of seeds with the target solved")
    ax.set_title("Target solved within x path timesteps", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    caption = (
        "The fraction of seeds whose target each method solved within x timesteps on its "
        "path (scratch: the target from scratch; direct: π₀ and the target; the "
        "curriculum: π₀, each chosen task and the target; an episode curriculum: every "
        "timestep its one agent trained, on any task). A seed that did not solve the "
        "target never counts (censored at its budget), so the curve ends below 1."
    )
    return Drawn("solved_fraction", "target solved within x path timesteps", caption, fig)


_Curve = tuple[int, list[float], list[float], list[tuple[float, str]]]


def _series(study: StudyData, paper_style: bool) -> tuple[dict[str, list[_Curve]], float]:
    """Each method's curve per seed (seed, xs, ys, switches), and the last timestep drawn."""
    series: dict[str, list[_Curve]] = {}
    end = 0.0
    for m in study.methods:
        per_seed: list[_Curve] = []
        for run in study.runs:
            segments = run.path(m)
            if segments:
                per_seed.append(
                    (run.seed, *curve_of(segments, study.threshold, paper_style=paper_style))
                )
                if per_seed[-1][1]:
                    end = max(end, per_seed[-1][1][-1])
        if per_seed:
            series[m] = per_seed
    return series, end


def target_curves(study: StudyData, *, paper_style: bool = False) -> Drawn:
    """Figs. 8/9: the methods' curves on their way to the target, mean and 95 % band."""
    threshold = study.threshold
    series, end = _series(study, paper_style)
    fig = Figure(figsize=(9, 5))
    ax = fig.add_subplot()
    grid = np.linspace(0.0, end or 1.0, GRID_POINTS)
    colours = _colours(study)
    switch_labels: list[str] = []  # drawn above the axes, under the title
    for m, per_seed in series.items():
        colour = colours[m]
        curves = np.array([on_grid(xs, ys, grid) for _, xs, ys, _ in per_seed])
        mean, low, high, _ = band(curves)
        name = f"{method_label(m)} (n={len(per_seed)})"
        if len(per_seed) == 1:  # one seed: its own points, not their interpolation on the grid
            ax.plot(per_seed[0][1], per_seed[0][2], color=colour, linewidth=2, label=name)
        else:
            ax.plot(grid, mean, color=colour, linewidth=2, label=name)
        if np.any(np.isfinite(low)):
            ax.fill_between(grid, low, high, color=colour, alpha=0.2, linewidth=0)
        for _, xs, ys, switches in per_seed:
            if len(per_seed) > 1:
                ax.plot(xs, ys, color=colour, linewidth=0.6, alpha=0.35)
            for x, label in switches:
                ax.axvline(x, color=colour, linestyle=":", linewidth=1, alpha=0.7)
                if len(study.runs) == 1:
                    switch_labels.append(f"→{label}")
                    ax.text(
                        x,
                        1.02,
                        f"→{label}",
                        transform=ax.get_xaxis_transform(),
                        rotation=90,
                        fontsize=7,
                        color=colour,
                        ha="right",
                        va="bottom",
                    )
    ax.axhline(
        threshold, color="0.3", linestyle="--", linewidth=1, label=f"threshold {threshold:g}"
    )
    values = [y for per_seed in series.values() for _, _, ys, _ in per_seed for y in ys]
    if values:  # wide t-bands of few seeds would otherwise flatten the curves
        low_y, high_y = min(min(values), 0.0), max(max(values), threshold)
        margin = 0.1 * (high_y - low_y or 1.0)
        ax.set_ylim(low_y - margin, high_y + margin)
    ax.set_xlabel("timesteps trained on the way to the target (cumulative over the path's tasks)")
    ax.set_ylabel(
        "evaluation return" + (" (paper-style: intermediate tasks rescaled)" if paper_style else "")
    )
    title = "Learning curves on the way to the target"
    if paper_style:
        title += " — paper-style: intermediate tasks drawn at j/(k+1) of the threshold"
    # the title stands above the tallest rotated task label (at most 5 points a character)
    longest = max((len(t) for t in switch_labels), default=0)
    ax.set_title(title, fontsize=10, pad=10 + 5 * longest if longest else 6)
    ax.legend(fontsize=8, loc="lower right")
    how = (
        "A method with one seed is drawn through its own evaluations. Otherwise: mean over "
        f"seeds of curves interpolated linearly onto {GRID_POINTS} points from 0 to "
        f"{format_steps(end)} timesteps (a curve's last value is carried forward after it ends; "
        "points before a curve's first evaluation are left out); band: 95 % t-interval of the "
        "mean over the seeds with a value there (none with one seed; clipped to the plotted "
        "range). Dotted lines: a switch to the next task of a seed's path."
    )
    if paper_style:
        how += (
            " Paper-style: the k attempts before the last are rescaled so attempt j ends at "
            "j/(k+1) of the threshold; those returns are not the real ones."
        )
    else:
        how += " Returns are the real evaluation returns of each attempt on its own task."
    caption = (
        "The methods on the way to the target (the paper's Figs. 8-9): scratch learns the target; "
        "direct learns π₀ then transfers to the target; the curriculum runs through its "
        "intermediate tasks; an episode curriculum trains one agent on the tasks it chooses and "
        "is evaluated on the target (its returns are the target's). " + how
    )
    return Drawn("curves_target" + ("_paper_style" if paper_style else ""), title, caption, fig)
