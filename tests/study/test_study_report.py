"""`acg study` then `acg report` end to end on the toy plugin: every figure and table is written,
and the tables' numbers are the stores' (read here straight from SQLite)."""

from __future__ import annotations

import csv
import json
import re
import shutil
import sqlite3
import statistics
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app

from .helpers import store_rows, stored_result, write_config

runner = CliRunner()
SEEDS = 3
TARGET = json.dumps({"x": 2.0, "y": 2.0})
INITIAL = json.dumps({"x": 0.0, "y": 0.0})


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("study")
    cfg = write_config(folder)
    out = folder / "out"
    res = runner.invoke(
        app, ["study", str(cfg), "--seeds", str(SEEDS), "--out", str(out), "--plain"]
    )
    assert res.exit_code == 0, res.output
    assert "method started" in res.output and "seed=1 method=direct" in res.output
    assert f"wrote {out / 'study.json'}" in res.output
    return out


def expected_from_store(run_dir: Path) -> dict[str, dict]:
    """Target, path and search timesteps of each method, from the SQLite file itself."""

    def one(method: str, params: str):
        rows = store_rows(
            run_dir,
            "SELECT solved, timesteps FROM attempts WHERE method = ? AND params = ? "
            "AND speculative = 0",
            (method, params),
        )
        assert len(rows) == 1
        return bool(rows[0][0]), rows[0][1]

    out = {}
    ok, t = one("scratch", TARGET)
    out["scratch"] = {"target": t if ok else None, "path": t if ok else None}
    _, t0 = one("initial", INITIAL)
    ok, t = one("direct", TARGET)
    out["direct"] = {"target": t if ok else None, "path": t0 + t if ok else None}
    plan = stored_result(run_dir, "plan")
    chosen = [
        (it["iteration"], it["chosen_label"]) for it in plan["iterations"] if it["chosen_label"]
    ]
    steps = {
        (i, label): t
        for i, label, t in store_rows(
            run_dir,
            "SELECT iteration, label, timesteps FROM attempts "
            "WHERE method = 'plan' AND speculative = 0",
        )
    }
    search = store_rows(
        run_dir,
        "SELECT SUM(timesteps) FROM attempts WHERE method IN ('initial', 'plan') "
        "AND speculative = 0",
    )[0][0]
    solved = plan["status"] == "solved"
    path = t0 + sum(steps[c] for c in chosen)
    assert path == plan["totals"]["path_timesteps"] and search == plan["totals"]["search_timesteps"]
    out["plan"] = {
        "target": steps[chosen[-1]] if solved else None,
        "path": path if solved else None,
        "search": search if solved else None,
    }
    return out


def test_study_writes_one_run_directory_per_seed_and_study_json(study_dir):
    record = json.loads((study_dir / "study.json").read_text())
    assert record["schema"] == "acg.study/1" and record["status"] == "complete"
    assert record["seeds"] == [0, 1, 2] and record["methods"] == ["scratch", "direct", "plan"]
    assert re.fullmatch(r"[0-9a-f]{16}", record["config"]["fingerprint"])
    for run in record["runs"]:
        run_dir = study_dir / run["directory"]
        assert run["directory"] == f"seed-{run['seed']}"
        for name in ("run.sqlite", "curriculum.json", "scratch.json", "direct.json"):
            assert (run_dir / name).exists(), name
        assert run["wall_seconds"] > 0
        expected = expected_from_store(run_dir)
        for m in ("scratch", "direct", "plan"):
            assert run["methods"][m]["status"] == stored_result(run_dir, m)["status"]
            assert run["methods"][m]["target_timesteps"] == expected[m]["target"]
            assert run["methods"][m]["path_timesteps"] == expected[m]["path"]
        # π₀ is shared by direct and plan: one attempt of the method "initial"
        assert (
            store_rows(run_dir, "SELECT COUNT(*) FROM attempts WHERE method = 'initial'")[0][0] == 1
        )


@pytest.mark.slow
def test_report_writes_every_figure_and_table(study_dir):
    res = runner.invoke(app, ["report", str(study_dir)])
    assert res.exit_code == 0, res.output
    assert "curriculum (Algorithm 1): target solved" in res.output
    out = study_dir / "report"
    names = {
        "heatmap_scratch.png",
        "heatmap_direct.png",
        "curves_target.png",
        "solved_fraction.png",  # the toy learner does not evaluate at t = 0: no transfer map
        "methods.csv",
        "seeds.csv",
        "paired.csv",
        "headline.csv",
        "report.json",
    }
    for s in range(SEEDS):
        plan = stored_result(study_dir / f"seed-{s}", "plan")
        names |= {f"iteration_seed{s}_{it['iteration']}.png" for it in plan["iterations"]}
    assert names == {p.name for p in out.iterdir()}
    for name in names:
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    data = json.loads((out / "report.json").read_text())
    assert {f["file"] for f in data["figures"]} == {n for n in names if n.endswith(".png")}


@pytest.mark.slow
def test_table_numbers_equal_the_stores(study_dir):
    stats = pytest.importorskip("scipy.stats")
    runner.invoke(app, ["report", str(study_dir)])
    out = study_dir / "report"
    expected = {s: expected_from_store(study_dir / f"seed-{s}") for s in range(SEEDS)}
    seeds_csv = list(csv.DictReader((out / "seeds.csv").open()))
    assert len(seeds_csv) == 3 * SEEDS
    for row in seeds_csv:
        want = expected[int(row["seed"])][row["method"]]
        assert row["target_timesteps"] == ("" if want["target"] is None else str(want["target"]))
        assert row["path_timesteps"] == ("" if want["path"] is None else str(want["path"]))
        # compute: the wall seconds of the attempts the method trained itself (pi_0 with the plan)
        methods = {"plan": ("initial", "plan")}.get(row["method"], (row["method"],))
        trained = (
            store_rows(
                study_dir / f"seed-{row['seed']}",
                f"SELECT SUM(wall_seconds) FROM attempts WHERE method IN "
                f"({','.join('?' * len(methods))}) AND speculative = 0 AND "
                "info NOT LIKE '%same_as%'",
                methods,
            )[0][0]
            or 0.0
        )
        assert float(row["attempt_seconds"]) == pytest.approx(trained, abs=2e-3)
    report = json.loads((out / "report.json").read_text())
    methods_csv = {r["method"]: r for r in csv.DictReader((out / "methods.csv").open())}
    unsolved_seen = False
    for row in report["methods"]:
        m = row["method"]
        for measure, key in (("target_timesteps", "target"), ("path_timesteps", "path")):
            per_seed = {int(s): v for s, v in row[measure]["per_seed"].items()}
            assert per_seed == {s: expected[s][m][key] for s in range(SEEDS)}
            solved = [v for v in per_seed.values() if v is not None]
            # unsolved seeds are excluded (and counted), never given the budget
            assert row[measure]["n"] == len(solved)
            assert row[measure]["excluded"] == [s for s, v in per_seed.items() if v is None]
            unsolved_seen |= len(solved) < SEEDS
            if not solved:
                assert row[measure]["mean"] is None and methods_csv[m][f"{key}_mean"] == ""
                continue
            assert row[measure]["mean"] == pytest.approx(statistics.mean(solved))
            assert float(methods_csv[m][f"{key}_mean"]) == pytest.approx(
                statistics.mean(solved), rel=1e-5
            )
            if len(solved) >= 2:
                half = (
                    stats.t.ppf(0.975, len(solved) - 1)
                    * statistics.stdev(solved)
                    / len(solved) ** 0.5
                )
                assert row[measure]["ci_low"] == pytest.approx(statistics.mean(solved) - half)
                assert row[measure]["ci_high"] == pytest.approx(statistics.mean(solved) + half)
        assert row["target_solved"] == sum(
            expected[s][m]["target"] is not None for s in range(SEEDS)
        )
    assert unsolved_seen  # the toy study has unsolved targets: the honest path is exercised
    plan = next(r for r in report["methods"] if r["method"] == "plan")
    assert {int(s): v for s, v in plan["search_timesteps"]["per_seed"].items()} == {
        s: expected[s]["plan"]["search"] for s in range(SEEDS)
    }
    for pair in report["paired"]:
        a, b, key = pair["a"], pair["b"], pair["measure"].split("_")[0]
        want = {
            s: (expected[s][a][key] - expected[s][b][key])
            if expected[s][a][key] is not None and expected[s][b][key] is not None
            else None
            for s in range(SEEDS)
        }
        assert {int(s): v for s, v in pair["per_seed"].items()} == want
    paired_csv = list(csv.DictReader((out / "paired.csv").open()))
    assert {(r["comparison"], r["measure"]) for r in paired_csv} == {
        (f"{a} - {b}", m)
        for a, b in (("plan", "direct"), ("direct", "scratch"), ("plan", "scratch"))
        for m in ("target_timesteps", "path_timesteps")
    }


@pytest.mark.slow
def test_html_report_is_one_self_contained_file(study_dir, tmp_path):
    res = runner.invoke(
        app,
        [
            "report",
            str(study_dir),
            "--format",
            "html",
            "--out",
            str(tmp_path / "h"),
            "--paper-style-curves",
        ],
    )
    assert res.exit_code == 0, res.output
    assert {p.name for p in (tmp_path / "h").iterdir()} == {
        "report.html",
        "methods.csv",
        "seeds.csv",
        "paired.csv",
        "headline.csv",
        "report.json",
    }
    page = (tmp_path / "h" / "report.html").read_text()
    links = re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)""", page, flags=re.I)
    assert links and all(link.startswith("data:") or link.startswith("#") for link in links)
    assert "<script" not in page.lower() and "url(" not in page.lower() and "@import" not in page
    report = json.loads((tmp_path / "h" / "report.json").read_text())
    assert page.count("<img ") == len(report["figures"]) + len(report["gifs"])
    assert len(report["gifs"]) == 3  # the toy renders: one GIF per method
    assert "paper-style" in report["curves"] and "paper-style" in page
    assert "path ÷ direct" in page  # the headline is in the page's summary
    assert "not solved" in page


def test_svg_format(study_dir, tmp_path):
    res = runner.invoke(
        app, ["report", str(study_dir), "--format", "svg", "--out", str(tmp_path / "s")]
    )
    assert res.exit_code == 0, res.output
    svgs = sorted((tmp_path / "s").glob("*.svg"))
    assert {p.stem for p in svgs} >= {"heatmap_scratch", "heatmap_direct", "curves_target"}
    assert all("<svg" in p.read_text()[:2000] for p in svgs)


def test_report_of_a_single_run_directory_keeps_its_summary(tmp_path):
    cfg = write_config(tmp_path)
    assert (
        runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "run"), "--plain"]).exit_code
        == 0
    )
    res = runner.invoke(app, ["report", str(tmp_path / "run")])
    assert res.exit_code == 0, res.output
    assert "plan: solved: 0-0 → 1-1 → 2-2" in res.output and "iteration 1 (prior 0-0" in res.output
    # Algorithm 1 alone: one line says how to add the baselines (tests/results/test_first_report.py)
    assert "note: no baselines yet: `acg baseline scratch CONFIG" in res.output
    names = {p.name for p in (tmp_path / "run" / "report").iterdir()}
    assert {"curves_target.png", "iteration_seed0_1.png", "report.json"} <= names
    assert "heatmap_scratch.png" not in names


def test_report_reads_a_study_without_policies_and_changes_nothing(study_dir, tmp_path):
    """What docs/results/ ships: a study copied without its policy files. acg report reads it
    as it is, and writes nothing into it (no folder, no store change): it works on a
    read-only checkout and on a study still running."""
    shipped = tmp_path / "shipped"
    shutil.copytree(study_dir, shipped, ignore=shutil.ignore_patterns("policies"))

    def tree():
        return {
            str(p.relative_to(shipped)): p.read_bytes() if p.is_file() else None
            for p in shipped.rglob("*")
        }

    before = tree()
    res = runner.invoke(app, ["report", str(shipped), "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    assert tree() == before
    assert (tmp_path / "r" / "heatmap_scratch.png").exists()


def test_headline_ratios_are_the_stores(study_dir, tmp_path):
    """headline.csv and report.json's headline: path ÷ direct and search ÷ scratch per seed,
    computed here from SQLite; a method unsolved within its budget gives a bound (<)."""
    res = runner.invoke(app, ["report", str(study_dir), "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    assert "headline (does the curriculum pay for itself?)" in res.output
    data = json.loads((tmp_path / "r" / "report.json").read_text())["headline"]
    rows = {int(r["seed"]): r for r in csv.DictReader((tmp_path / "r" / "headline.csv").open())}
    budget, scratch_budget = 3000, 5000  # tests/study/helpers.py
    kinds = set()
    for seed in range(SEEDS):
        run_dir = study_dir / f"seed-{seed}"
        want = expected_from_store(run_dir)
        _, t0 = store_rows(
            run_dir, "SELECT solved, timesteps FROM attempts WHERE method = 'initial'"
        )[0]
        plan = stored_result(run_dir, "plan")
        search = plan["totals"]["search_timesteps"]
        path = want["plan"]["path"]
        if path is None:
            expect_direct = expect_scratch = None
        else:
            d = want["direct"]["path"]
            expect_direct = (path / d, "=") if d else (path / (t0 + budget), "<")
            s = want["scratch"]["target"]
            expect_scratch = (search / s, "=") if s else (search / scratch_budget, "<")
        for key, expect in (
            ("path_vs_direct", expect_direct),
            ("search_vs_scratch", expect_scratch),
        ):
            got = data[key]["per_seed"][str(seed)]
            if expect is None:
                assert got is None and rows[seed][key] == ""
            else:
                kinds.add((key, expect[1]))
                assert got["value"] == pytest.approx(expect[0], abs=1e-4)
                assert got["bound"] == expect[1] == rows[seed][f"{key}_bound"]
                assert float(rows[seed][key]) == pytest.approx(expect[0], abs=1e-4)
        skipped = plan.get("execution", {}).get("skipped_attempts")
        assert data["skipped_attempts"][str(seed)] == skipped
    assert data["plan_solved"] == sum(
        stored_result(study_dir / f"seed-{s}", "plan")["status"] == "solved" for s in range(SEEDS)
    )
    assert ("path_vs_direct", "<") in kinds  # the toy's direct transfer fails within B


@pytest.mark.slow
def test_headline_without_the_direct_baseline_uses_algorithm_1s_first_target_attempt(
    study_dir, tmp_path
):
    """Direct transfer's target attempt is Algorithm 1's first-iteration one (the same training
    run), so a study that ran only the plan has the same path ÷ direct as the full study."""
    full = runner.invoke(app, ["report", str(study_dir), "--out", str(tmp_path / "full")])
    assert full.exit_code == 0, full.output
    plan_only = tmp_path / "plan-only"
    shutil.copytree(study_dir, plan_only)
    for seed in range(SEEDS):
        run_dir = plan_only / f"seed-{seed}"
        (run_dir / "direct.json").unlink()
        with sqlite3.connect(run_dir / "run.sqlite") as db:
            db.execute("DELETE FROM runs WHERE method = 'direct'")
            db.execute("DELETE FROM attempts WHERE method = 'direct'")
    part = runner.invoke(app, ["report", str(plan_only), "--out", str(tmp_path / "part")])
    assert part.exit_code == 0, part.output

    def headline(folder):
        return json.loads((tmp_path / folder / "report.json").read_text())["headline"]

    a, b = headline("full"), headline("part")
    assert b["path_vs_direct"] == a["path_vs_direct"]
    assert (b["direct_finished"], b["direct_solved"]) == (a["direct_finished"], a["direct_solved"])
