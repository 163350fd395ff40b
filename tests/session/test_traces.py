"""Hand-computed Algorithm 1 traces on the toy learner.

With the toy defaults, learning from scratch takes ``1000 + 1000 * sum(task)`` timesteps and a
transfer ``200 + 1000 * dist(prior, task)**2`` (evaluations every 100 timesteps), so every number
below can be checked by hand; the derivation is beside each assertion. The traces follow the
paper's attempt order (the target, then the space's order), so exact skipping, which attempts
the nearest tasks first and leaves out those that cannot be chosen, is off here;
``test_exact_skip.py`` shows that it finds the same curricula.
"""

from __future__ import annotations

import json

import pytest

from acg_core.testing.kit import attempts, labels, run_toy
from acg_core.testing.kit import toy_config as _toy_config


def toy_config(*args, **kwargs):
    return {**_toy_config(*args, **kwargs), "search": {"exact_skip": False}}


def test_two_intermediate_tasks_and_a_difficult_task_retried(tmp_path, toy_manager):
    # x in {0, 1, 2, 3}, B = 1500: a step of 1 costs 1200 (solved), of 2 costs 4200 (not).
    r = run_toy(toy_config({"x": 0}, {"x": 3}, n=4), tmp_path, toy_manager)
    assert r["status"] == "solved"
    assert labels(r) == ["0", "1", "2", "3"]
    it1, it2, it3 = r["iterations"]
    # iteration 1 from 0: the target first (d=3: 9200 > B), then 1 (1200) and 2 (4200 > B)
    assert [a["label"] for a in it1["attempts"]] == ["3", "1", "2"]
    assert attempts(it1) == {"3": (False, 1500), "1": (True, 1200), "2": (False, 1500)}
    assert it1["chosen_label"] == "1" and it1["difficult"] == [{"x": 3.0}, {"x": 2.0}]
    # iteration 2 from 1: the difficult task 2 is retried with the new prior and solved
    assert attempts(it2) == {"3": (False, 1500), "2": (True, 1200)}
    assert it2["chosen_label"] == "2"
    # iteration 3 from 2: the target, one step away, is solved; nothing else is attempted
    assert attempts(it3) == {"3": (True, 1200)}
    # path: scratch 0 (1000) + 1200 + 1200 + 1200; search: every attempt
    assert r["totals"]["path_timesteps"] == 1000 + 3 * 1200
    assert r["totals"]["search_timesteps"] == 1000 + (1500 + 1200 + 1500) + (1500 + 1200) + 1200
    assert [s["timesteps"] for s in r["curriculum"]] == [1000, 1200, 1200, 1200]
    written = json.loads((tmp_path / "curriculum.json").read_text())
    assert written["schema"] == "acg.curriculum/1"
    assert written["curriculum"] == r["curriculum"]
    for step in written["curriculum"]:
        assert (tmp_path / step["policy"]).exists()


def test_target_solved_at_first_iteration(tmp_path, toy_manager):
    # x in {0, 0.5, 1}, B = 2000: the target (d=1: 1200) is solved from 0 right away
    r = run_toy(toy_config({"x": 0}, {"x": 1}, n=3, budget=2000), tmp_path, toy_manager)
    assert r["status"] == "solved"
    assert labels(r) == ["0", "1"]
    (it1,) = r["iterations"]
    assert attempts(it1) == {"1": (True, 1200)}  # 0.5 never started
    assert r["totals"] == {**r["totals"], "path_timesteps": 2200, "search_timesteps": 2200}


def test_stuck_names_the_difficult_tasks(tmp_path, toy_manager):
    # B = 1000 < 1200, the cheapest transfer: iteration 1 solves nothing
    r = run_toy(toy_config({"x": 0}, {"x": 3}, n=4, budget=1000), tmp_path, toy_manager)
    assert r["status"] == "stuck"
    assert labels(r) == ["0"]
    (it1,) = r["iterations"]
    assert it1["chosen"] is None
    assert sorted(a["label"] for a in it1["attempts"]) == ["1", "2", "3"]
    assert all(not a["solved"] and a["timesteps"] == 1000 for a in it1["attempts"])
    assert "difficult: 3, 1, 2" in r["error"]
    assert r["totals"]["search_timesteps"] == 1000 + 3 * 1000


def test_budget_growth_retries_a_stuck_iteration(tmp_path, toy_manager):
    # B = 1000 solves nothing; x1.5 -> 1500 solves the unit steps
    cfg = toy_config(
        {"x": 0}, {"x": 3}, n=4, budget=1000, run={"budget_growth": 1.5, "max_budget": 1500}
    )
    r = run_toy(cfg, tmp_path, toy_manager)
    assert r["status"] == "solved"
    assert labels(r) == ["0", "1", "2", "3"]
    assert [it["budget"] for it in r["iterations"]] == [1000, 1500, 1500, 1500]
    assert r["iterations"][0]["chosen"] is None


def test_initial_task_not_solved_fails_clearly(tmp_path, toy_manager):
    cfg = toy_config({"x": 1}, {"x": 3}, run={"initial_budget": 1500})  # scratch needs 2000
    r = run_toy(cfg, tmp_path, toy_manager)
    assert r["status"] == "failed"
    assert "initial task 1 was not solved" in r["error"] and "1500" in r["error"]
    assert r["curriculum"] == []


def test_pruning_of_tasks_not_between(tmp_path, toy_manager):
    # x in {0,1,2}, y in {0,0.5,1}, B = 1500. From 0-0 the solved tasks (T rounded up to the
    # next evaluation, every 100) and their costs (alpha=-1, beta=1, dist(M_0, M_t) = sqrt(5)):
    #   0-0.5: 450 -> 500    -> -1/3 + sqrt(4.25)/sqrt(5) =  0.589
    #   1-0:   1200          -> -0.8 + sqrt(2)/sqrt(5)    = -0.168
    #   0-1:   1200          -> -0.8 + 2/sqrt(5)          =  0.094
    #   1-0.5: 1450 -> 1500  -> -1   + sqrt(1.25)/sqrt(5) = -0.5    <- chosen
    # not between 1-0.5 and 2-1 (x in [1,2], y in [0.5,1]) and not solved: 2-0 -> pruned
    r = run_toy(toy_config({"x": 0, "y": 0}, {"x": 2, "y": 1}), tmp_path, toy_manager)
    it1 = r["iterations"][0]
    costs = {a["label"]: a["cost"] for a in it1["attempts"] if a["solved"]}
    assert costs == pytest.approx(
        {"0-0.5": 0.5886, "1-0": -0.1675, "0-1": 0.0944, "1-0.5": -0.5}, abs=1e-3
    )
    assert it1["chosen_label"] == "1-0.5"
    assert it1["pruned"] == [{"x": 2.0, "y": 0.0}]
    # iteration 2 from 1-0.5: the target at d=sqrt(1.25) needs 1450 -> solved at 1500 = B
    assert labels(r) == ["0-0", "1-0.5", "2-1"]
    assert attempts(r["iterations"][1]) == {"2-1": (True, 1500)}


def test_three_dimensional_space_breaks_ties_by_space_order(tmp_path, toy_manager):
    # x, y, z in {0, 1}, B = 1500: unit steps 1200 (solved), diagonals 2200 (not).
    # Equal costs -> the first task in the space's order (x slowest) is chosen.
    r = run_toy(
        toy_config({"x": 0, "y": 0, "z": 0}, {"x": 1, "y": 1, "z": 1}, n=2), tmp_path, toy_manager
    )
    assert labels(r) == ["0-0-0", "0-0-1", "0-1-1", "1-1-1"]
    it1, it2, it3 = r["iterations"]
    assert {k for k, (s, _) in attempts(it1).items() if s} == {"0-0-1", "0-1-0", "1-0-0"}
    assert it1["pruned"] == [{"x": 1.0, "y": 1.0, "z": 0.0}]  # z < 1: not between 0-0-1 and 1-1-1
    assert sorted(attempts(it2)) == ["0-1-1", "1-0-1", "1-1-1"]
    assert attempts(it3) == {"1-1-1": (True, 1200)}


def test_same_seed_same_curriculum_and_seed_changes_noise(tmp_path, toy_manager):
    cfg = toy_config({"x": 0, "y": 0}, {"x": 2, "y": 1}, learner={"noise": 0.3})
    a = run_toy(cfg, tmp_path / "a", toy_manager)
    b = run_toy(cfg, tmp_path / "b", toy_manager)
    strip = lambda r: {k: v for k, v in r.items() if k not in ("totals", "execution")}  # noqa: E731
    assert strip(a) == strip(b)
    cfg["run"]["seed"] = 1
    c = run_toy(cfg, tmp_path / "c", toy_manager)
    timesteps = lambda r: [x["timesteps"] for it in r["iterations"] for x in it["attempts"]]  # noqa: E731
    assert timesteps(a) != timesteps(c)


def test_baselines(tmp_path, toy_manager):
    cfg = toy_config({"x": 0}, {"x": 2}, n=3, run={"scratch_budget": 2500})
    s = run_toy(cfg, tmp_path, toy_manager, method="scratch")
    # scratch: 1000 + 1000 * x within 2500 -> 0 and 1 solved, 2 (3000) not
    assert [(t["label"], t["solved"], t["timesteps"]) for t in s["tasks"]] == [
        ("0", True, 1000),
        ("1", True, 2000),
        ("2", False, 2500),
    ]
    assert s["status"] == "unsolved"
    d = run_toy(cfg, tmp_path, toy_manager, method="direct")
    # direct: pi_0 from scratch, then 1 (d=1: 1200) and 2 (d=2: 4200 > 1500) from pi_0
    assert [(t["label"], t["solved"], t["timesteps"]) for t in d["tasks"]] == [
        ("0", True, 1000),
        ("1", True, 1200),
        ("2", False, 1500),
    ]
    assert json.loads((tmp_path / "direct.json").read_text())["schema"] == "acg.baseline/1"
    # the plan in the same directory shares pi_0 with the direct baseline, and its first
    # iteration is the direct baseline's work (same tasks, prior, budget and seeds): reused
    p = run_toy(cfg, tmp_path, toy_manager)
    assert p["execution"]["reused_attempts"] == 3
