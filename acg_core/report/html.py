"""The HTML report: one self-contained file (figures inlined as base64 PNG, the final policies
as base64 GIFs, styles inline, no script, nothing fetched), so it can be mailed or opened from
disk in any browser."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from acg_core.formatting import format_steps
from acg_core.report.figures import Drawn, figure_bytes
from acg_core.report.held_out import HeldOutData, HeldOutStat

if TYPE_CHECKING:  # pragma: no cover
    from acg_core.report.watch import Gif

__all__ = ["render_html"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 70em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
figure { margin: 1em 0 2em; } figcaption { font-size: 0.85em; color: #444; max-width: 60em; }
.note { color: #8a4b00; }
"""


def _e(value: Any) -> str:
    return html.escape(str(value))


def _fmt(v: float) -> str:
    """``format_steps`` with a sign for negative values (paired differences)."""
    return ("−" + format_steps(-v)) if v < 0 else format_steps(v)


def _steps(v: Any) -> str:
    return "-" if v is None else f"{_fmt(v)} <small>({round(v)})</small>"


def _stat(
    s: dict[str, Any] | None, missing: str = "not solved", empty: str = "none solved"
) -> list[str]:
    if s is None:
        return ["-", "-", "-"]
    ci = "-" if s["ci_low"] is None else f"{_fmt(s['ci_low'])} – {_fmt(s['ci_high'])}"
    per = ", ".join(
        f"{seed}: {f'<i>{missing}</i>' if v is None else _fmt(v)}"
        for seed, v in s["per_seed"].items()
    )
    mean = f"<i>{empty}</i>" if s["mean"] is None else _steps(s["mean"])
    if s["excluded"]:
        mean += f"<br><small>n={s['n']}, {len(s['excluded'])} excluded</small>"
    return [mean, ci, per]


def _table(head: list[str], rows: list[list[str]]) -> str:
    out = [
        "<table><tr>"
        + "".join(
            f"<th class='l'>{h}</th>" if i == 0 else f"<th>{h}</th>" for i, h in enumerate(head)
        )
        + "</tr>"
    ]
    for row in rows:
        out.append(
            "<tr>"
            + "".join(
                f"<td class='l'>{c}</td>" if i == 0 else f"<td>{c}</td>" for i, c in enumerate(row)
            )
            + "</tr>"
        )
    out.append("</table>")
    return "\n".join(out)


def render_html(
    title: str,
    summary: dict[str, Any],
    methods: list[dict[str, Any]],
    paired: list[dict[str, Any]],
    seeds: list[dict[str, Any]],
    figures: list[Drawn],
    notes: list[str],
    gifs: Sequence[Gif] = (),
    no_gifs: str = "no policies stored",
    *,
    lead: Sequence[str] = (),
    compare: bool = True,
    held_out: HeldOutData | None = None,
) -> str:
    """The whole page: what was run, the curriculum found (``lead``: one line per seed), the
    tables, the final policies on the target (``gifs``; ``no_gifs`` says why there are none),
    every figure with its caption, the notes.

    ``compare`` false (Algorithm 1 alone, no baseline yet): the page leads with what exists --
    the curriculum, the notes (the one line that says how to add the baselines), the figures
    (the iteration maps, the learning curves), then the per-seed table and the policies -- and
    leaves out the tables that compare methods, which would be empty. ``held_out``: the
    held-out test set's table (none without one)."""
    parts = [
        f"<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>{_e(title)}</title>"
        f"<style>{_CSS}</style></head><body>",
        f"<h1>{_e(title)}</h1>",
    ]
    if lead:
        parts.append("<h2>The curriculum</h2>")
        parts.append("<ul>" + "".join(f"<li>{_e(line)}</li>" for line in lead) + "</ul>")
    parts.append(
        "<p>" + "<br>".join(f"<b>{_e(k)}</b>: {_e(v)}" for k, v in summary.items()) + "</p>"
    )
    for note in notes:
        parts.append(f"<p class='note'>{_e(note)}</p>")
    if not compare:
        parts += _figures(figures)
    if compare:
        parts += _comparisons(methods, paired)
    if held_out is not None:
        parts += _held_out(held_out)
    parts += _per_seed(seeds)
    parts += _gifs(gifs, no_gifs)
    if compare:
        parts += _figures(figures)
    parts.append("</body></html>\n")
    return "\n".join(parts)


def _comparisons(methods: list[dict[str, Any]], paired: list[dict[str, Any]]) -> list[str]:
    """The per-method table and the paired differences."""
    parts: list[str] = []
    parts.append(
        "<h2>Timesteps to solve the target, per method</h2><p>Mean and 95 % confidence "
        "interval (Student t, n − 1 degrees of freedom) over the seeds whose target was "
        "solved within the budget; seeds that did not solve it are listed as <i>not "
        "solved</i> and excluded, never given the budget. Path timesteps: scratch — the "
        "target's own; direct — π₀ plus the target; curriculum — π₀, every chosen task and "
        "the target. Search timesteps: everything Algorithm 1 trained.</p>"
    )
    rows = []
    for r in methods:
        rows.append(
            [
                _e(r["name"]),
                f"{r['target_solved']} / {r['finished']}"
                + (
                    f"<br><small>not finished: {_e(r['not_finished'])}</small>"
                    if r["not_finished"]
                    else ""
                ),
                *_stat(r["target_timesteps"]),
                *_stat(r["path_timesteps"])[:2],
                *_stat(r["search_timesteps"])[:2],
                "-" if r["wall_seconds"]["mean"] is None else f"{r['wall_seconds']['mean']:.1f}",
            ]
        )
    parts.append(
        _table(
            [
                "method",
                "target solved / seeds",
                "target timesteps",
                "95 % CI",
                "per seed",
                "path timesteps",
                "95 % CI",
                "search timesteps",
                "95 % CI",
                "wall s (mean)",
            ],
            rows,
        )
    )
    parts.append(
        "<h2>Paired per-seed differences</h2><p>a − b on the same seed, over the seeds "
        "where both solved the target (negative: a needed fewer timesteps).</p>"
    )
    parts.append(
        _table(
            ["comparison", "measure", "pairs", "excluded seeds", "mean", "95 % CI", "per seed"],
            [
                [
                    _e(r["comparison"]),
                    _e(r["measure"].replace("_", " ")),
                    str(r["n"]),
                    _e(", ".join(map(str, r["excluded"])) or "-"),
                    *_stat(r, "excluded", "no seed where both solved"),
                ]
                for r in paired
            ],
        )
    )
    return parts


def _percent(s: HeldOutStat, signed: bool = False) -> list[str]:
    def f(v: float | None) -> str:
        return "-" if v is None else (f"{v:+.1f}" if signed else f"{v:.1f}")

    ci = "-" if s.ci_low is None else f"{f(s.ci_low)} – {f(s.ci_high)}"
    per = ", ".join(
        f"{seed}: {'<i>not evaluated</i>' if v is None else f(v)}" for seed, v in s.per_seed.items()
    )
    return [f(s.iqm), f(s.mean), ci, str(s.n), per]


def _held_out(data: HeldOutData) -> list[str]:
    """The held-out test set: each method's % mastered at the end, and the paired
    differences against Algorithm 1."""
    head = ["method", "IQM %", "mean %", "95 % CI", "seeds", "per seed"]
    rows = [[_e(m), *_percent(s)] for m, s in data.stats.items()]
    rows += [[_e(p.comparison), *_percent(p.stat, signed=True)] for p in data.paired]
    return [
        "<h2>The held-out test set</h2><p>"
        + _e(data.test_set.describe())
        + ": the % of the test set each method's final policy masters (mean return at or "
        "above the threshold), over the seeds that evaluated it: interquartile mean, mean "
        "and its 95 % percentile bootstrap interval; <i>plan − m</i>: paired per seed, in "
        "percentage points, over the seeds both evaluated.</p>",
        _table(head, rows),
    ]


def _per_seed(seeds: list[dict[str, Any]]) -> list[str]:
    parts: list[str] = []
    parts.append(
        "<h2>Per seed</h2><p>Search timesteps of a baseline are those of every task of "
        "the space (trained for the heatmaps), not what reaching the target cost it. Wall s: "
        "the method's elapsed time, summed over sessions; attempt s: the compute its attempts "
        "took (their wall seconds summed, one worker each; π₀ counted with the plan, "
        "attempts copied from another method with that one).</p>"
    )
    parts.append(
        _table(
            [
                "seed",
                "method",
                "status",
                "target timesteps",
                "path timesteps",
                "search timesteps",
                "wall s",
                "attempt s",
                "curriculum",
            ],
            [
                [
                    str(s["seed"]),
                    _e(s["method"]),
                    _e(s["status"]),
                    "<i>not solved</i>"
                    if s["target_timesteps"] is None
                    else str(s["target_timesteps"]),
                    "-" if s["path_timesteps"] is None else str(s["path_timesteps"]),
                    "-" if s["search_timesteps"] is None else str(s["search_timesteps"]),
                    "-" if s["wall_seconds"] is None else f"{s['wall_seconds']:.2f}",
                    "-" if s["attempt_seconds"] is None else f"{s['attempt_seconds']:.1f}",
                    _e(s["curriculum"]),
                ]
                for s in seeds
            ],
        )
    )
    return parts


def _gifs(gifs: Sequence[Gif], no_gifs: str) -> list[str]:
    parts = ["<h2>The final policies on the target</h2>"]
    if not gifs:
        parts.append(f"<p class='note'>No GIF: {_e(no_gifs)}.</p>")
    for g in gifs:
        width, height = g.size
        parts.append(
            f"<figure><img alt='{_e(g.method)} on {_e(g.task)}' width='{width}' "
            f"height='{height}' src='{g.data_uri()}'><figcaption>{_e(g.caption)}</figcaption>"
            "</figure>"
        )
    return parts


def _figures(figures: Sequence[Drawn]) -> list[str]:
    parts = ["<h2>Figures</h2>"]
    for d in figures:
        data = base64.b64encode(figure_bytes(d.figure, "png")).decode("ascii")
        parts.append(
            f"<figure><img alt='{_e(d.title)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{_e(d.caption)}</figcaption></figure>"
        )
    return parts
