"""Bounds on every count, seed and growth factor (issue 24, finding 5): each out-of-range
value is refused before anything is made, with exit code 2 and the one line ``acg: error:``
naming the option or key, the value and the range; a grown budget and a cost that would
overflow a float stop the run cleanly instead of raising ``OverflowError``."""

from __future__ import annotations

from pathlib import Path

import pytest

from acg_core.decision import MAX_BUDGET, Outcome, decide, grown_budget
from acg_core.seeding import MAX_SEED, MAX_SEEDS
from acg_core.testing.kit import acg, error_line, run_toy, toy_config

from .helpers import write_toy


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> tuple[Path, Path]:
    """The reliability toy's config and a finished plan run made with it."""
    folder = tmp_path_factory.mktemp("bounds")
    config = write_toy(folder)
    res = acg("plan", config, "--out", folder / "run", "--plain")
    assert res.exit_code == 0, res.output
    return config, folder / "run"


# (id, command line, what the line names); {cfg}: the toy config, {run}: a finished run,
# {new}: a directory that must not be created, {late}: the toy with run.seed near the top
CASES = [
    (
        "study --seeds 1e11",
        "study {cfg} --seeds 100000000000 --out {new}",
        "--seeds = 100000000000",
    ),
    ("study --seeds 1001", f"study {{cfg}} --seeds {MAX_SEEDS + 1} --out {{new}}", "--seeds"),
    ("study seeds past 2**32", "study {late} --seeds 3 --out {new}", f"{MAX_SEED}"),
    (
        "train --seeds 1e11",
        "train {run}/curriculum.json --seeds 100000000000 --out {new}",
        "--seeds = 100000000000",
    ),
    (
        "train --first-seed past 2**32",
        f"train {{run}}/curriculum.json --first-seed {MAX_SEED + 1} --out {{new}}",
        f"--first-seed = {MAX_SEED + 1}",
    ),
    (
        "train seeds past 2**32",
        f"train {{run}}/curriculum.json --first-seed {MAX_SEED} --seeds 2 --out {{new}}",
        "--seeds = 2",
    ),
    ("plan --seed 1e20", "plan {cfg} --seed 100000000000000000000 --out {new}", "--seed = 1000"),
    ("plan --seed 2**32", f"plan {{cfg}} --seed {MAX_SEED + 1} --out {{new}}", "--seed"),
    (
        "render --max-frames",
        "render {run} --max-frames 1000000000 --out {new}/a.gif",
        "--max-frames",
    ),
    ("render --episodes", "render {run} --episodes 100000000 --out {new}/a.gif", "--episodes"),
    ("render --width", "render {run} --width 100000000 --out {new}/a.gif", "--width"),
]


@pytest.mark.parametrize(("args", "named"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_count_or_seed_out_of_range_is_one_line(tmp_path, finished, args, named):
    config, run = finished
    late = write_toy(tmp_path, run={"seed": MAX_SEED - 1}, name="late.toml")
    paths = {"cfg": config, "run": run, "new": tmp_path / "new", "late": late}
    line = error_line(acg(*(a.format(**paths) for a in args.split(" ")), cwd=tmp_path))
    assert named in line, line
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize(
    ("run", "named"),
    [
        ({"budget_growth": 1e308}, "run.budget_growth = 1e+308"),
        ({"budget_growth": 101.0}, "run.budget_growth = 101.0"),
        ({"seed": MAX_SEED + 1}, f"run.seed = {MAX_SEED + 1}"),
    ],
    ids=["growth 1e308", "growth 101", "seed 2**32"],
)
def test_a_growth_or_seed_out_of_range_in_the_config_is_one_line(tmp_path, run, named):
    config = write_toy(tmp_path, run=run)
    line = error_line(acg("config", "check", config))
    assert named in line and "accepted:" in line, line


def test_a_grown_budget_saturates_instead_of_overflowing():
    assert grown_budget(1500, 1e308) is None
    assert grown_budget(1500, 1e308, 6000) is None
    assert grown_budget(2**62, 3.0) is None  # past the store's 64-bit integers
    assert grown_budget(1500, float("nan")) is None
    assert grown_budget(1500, 1.5, 6000) == 2250
    assert grown_budget(4000, 1.5, 6000) == 6000
    assert grown_budget(2**40, 2.0) == 2**41 and grown_budget(MAX_BUDGET, 1.5) is None


def test_a_stuck_iteration_with_a_huge_growth_is_stuck_not_an_overflow(tmp_path, toy_manager):
    """``decide`` itself, as a strategy plugin calls it (no ``max_budget``): nothing solved and
    a growth of 1e308 is the end of the run, not ``OverflowError``."""
    from acg_core.config.loader import parse_config

    cfg = parse_config(toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}, n=3), path="t.toml")
    space = cfg.space.build()
    cost = toy_manager.create("cost", "linear", {})
    decision = decide([], list(space.tasks), space, cost, 1500, growth=1e308)
    assert decision.outcome is Outcome.STUCK and decision.budget == 1500


@pytest.mark.parametrize("workers", [1, 2])
def test_a_cost_past_a_float_fails_the_run_naming_the_plugin(tmp_path, faulty_manager, workers):
    """A cost plugin returning ``10**400`` (an int no float holds) fails the run as a NaN cost
    does, naming the plugin, the task and what is accepted; ``curriculum.json`` is written."""
    data = toy_config(
        {"x": 0, "y": 0}, {"x": 2, "y": 2}, n=5, learner={"noise": 0.2}, cost={"name": "faulty"}
    )
    data["cost"]["value"] = "huge"
    result = run_toy(data, tmp_path / "run", faulty_manager, workers=workers)
    assert result["status"] == "failed"
    assert "cost 'faulty' returned 1000" in result["error"], result["error"]
    assert "accepted: a finite number" in result["error"]
    assert (tmp_path / "run" / "curriculum.json").is_file()
