"""Common random numbers across methods (docs/algorithm.md, "Seeds": an attempt's seed comes
from the run seed, the iteration and the task): the direct baseline's attempt on a task *is*
Algorithm 1's first-iteration attempt on it, and the scratch baseline's attempt on M_0 *is* π₀,
so they are trained once and copied, and a difference between methods is never a difference of
seeds."""

from __future__ import annotations

import sqlite3

from acg_core.testing.kit import run_toy, toy_config

NOISY = {"noise": 0.5}  # the toy's timesteps vary with the attempt's seed


def _cfg(**run):
    # 0..4: pi_0 = 0, the target 4 is out of reach from 0 within B (200 + 1000*16 > 3000)
    return toy_config(
        {"x": 0}, {"x": 4}, n=5, budget=3000, learner=NOISY, run={"initial_budget": 6000, **run}
    )


def _rows(directory, method):
    """The method's attempts as stored, read straight from the SQLite file."""
    db = sqlite3.connect(directory / "run.sqlite")
    rows = db.execute(
        "SELECT iteration, label, prior, budget, seed, solved, timesteps, policy, info"
        " FROM attempts WHERE method = ? ORDER BY label",
        (method,),
    ).fetchall()
    db.close()
    return rows


def test_direct_is_algorithm_1s_first_iteration(tmp_path, toy_manager):
    plan = run_toy(_cfg(), tmp_path, toy_manager)
    assert plan["execution"]["reused_attempts"] == 0
    first = {a["label"]: (a["solved"], a["timesteps"]) for a in plan["iterations"][0]["attempts"]}
    assert plan["iterations"][0]["iteration"] == 1
    assert set(first) == {"1", "2", "3", "4"}  # the target failed, so every task was tried
    direct = run_toy(_cfg(), tmp_path, toy_manager, method="direct")
    assert direct["execution"]["reused_attempts"] == 5  # pi_0 and all four: nothing retrained
    assert {
        t["label"]: (t["solved"], t["timesteps"]) for t in direct["tasks"] if t["label"] != "0"
    } == first
    rows = {r[1]: r for r in _rows(tmp_path, "direct")}
    assert '"same_as": {"method": "plan", "iteration": 1}' in rows["2"][8]
    plan_rows = {r[1]: r for r in _rows(tmp_path, "plan") if r[0] == 1}
    assert rows["2"][:8] == plan_rows["2"][:8]  # same seed, budget, result and policy file


def test_scratch_on_m0_is_pi0_when_the_budgets_agree(tmp_path, toy_manager):
    run_toy(_cfg(), tmp_path, toy_manager, method="direct")
    scratch = run_toy(_cfg(), tmp_path, toy_manager, method="scratch")
    assert scratch["execution"]["reused_attempts"] == 1
    pi0 = {r[1]: r for r in _rows(tmp_path, "initial")}["0"]
    m0 = {r[1]: r for r in _rows(tmp_path, "scratch")}["0"]
    assert m0[:8] == pi0[:8]


def test_different_budgets_are_different_work(tmp_path, toy_manager):
    run_toy(_cfg(scratch_budget=5000), tmp_path, toy_manager, method="direct")
    scratch = run_toy(_cfg(scratch_budget=5000), tmp_path, toy_manager, method="scratch")
    assert scratch["execution"]["reused_attempts"] == 0


def test_seeds_do_not_depend_on_the_method(tmp_path, toy_manager):
    """The same (iteration, task) gets the same seed whichever method asks, and another run
    seed gives other seeds."""
    run_toy(_cfg(), tmp_path / "a", toy_manager, method="direct")
    run_toy(_cfg(), tmp_path / "b", toy_manager)
    run_toy(_cfg(seed=1), tmp_path / "c", toy_manager)
    seeds = lambda d, m: {(r[0], r[1]): r[4] for r in _rows(d, m)}  # noqa: E731
    direct, plan, other = (
        seeds(tmp_path / "a", "direct"),
        seeds(tmp_path / "b", "plan"),
        seeds(tmp_path / "c", "plan"),
    )
    assert all(plan[k] == direct[k] for k in direct)
    assert not set(plan.values()) & set(other.values())
