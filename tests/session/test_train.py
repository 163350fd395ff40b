"""``acg train``: a found curriculum replayed with new seeds beside direct and scratch, on the
toy family (analytic learner: every number below is the toy's formula), through the CLI; the
record round-trips; bad input exits 2 with one line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.results import TrainResult
from acg_core.seeding import derive_seed
from acg_core.session.train import load_train
from acg_core.testing.kit import error_line

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()


@pytest.fixture
def found(tmp_path):
    """Algorithm 1 on the toy family: 0-0 → 1-1 → 2-2 → 3-3 → 4-4 (transfers of distance
    √2: T = 200 + 1000·2.0000000000000004, solved at the evaluation after it, 2,300; direct
    0-0 → 4-4 needs 32,200 > B)."""
    text = (ROOT / "examples" / "toy.toml").read_text()
    cfg = tmp_path / "toy.toml"
    cfg.write_text(text.replace("seconds_per_eval = 0.004", "seconds_per_eval = 0"))
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "plan"), "--plain"])
    assert res.exit_code == 0, res.output
    return tmp_path / "plan" / "curriculum.json", cfg


def _train(*args: str):
    return runner.invoke(app, ["train", *args])


def test_replay_through_the_cli(found, tmp_path):
    curriculum, _ = found
    out = tmp_path / "tr"
    res = _train(str(curriculum), "--seeds", "2", "--first-seed", "7", "--out", str(out))
    assert res.exit_code == 0, res.output
    result = load_train(out / "train.json")
    assert result.status == "complete" and result.seeds == (7, 8)
    run = result.runs[0]
    cur, direct, scratch = run.path("curriculum"), run.path("direct"), run.path("scratch")
    assert cur.tasks == ("0-0", "1-1", "2-2", "3-3", "4-4") and cur.solved
    # π₀ from scratch (1,000 + 0), then four transfers of 2,300 each
    assert [s.timesteps for s in cur.steps] == [1000, 2300, 2300, 2300, 2300]
    assert cur.path_timesteps == 10200
    assert direct.status == "unsolved" and direct.spent == 1000 + 3000  # π₀ + B
    assert scratch.status == "unsolved" and scratch.spent == 6000  # scratch_budget
    assert direct.steps[0] == cur.steps[0]  # one π₀
    # seeds: the engine's rule, step k of a path = iteration k
    assert cur.steps[2].seed == derive_seed(7, 2, "2-2")
    assert direct.steps[1].seed == derive_seed(7, 1, "4-4")
    assert scratch.steps[0].seed == derive_seed(7, 0, "4-4")
    assert "curriculum ÷ direct" in res.output and "< 2.55" in res.output
    rep = runner.invoke(app, ["report", str(out)])
    assert rep.exit_code == 0, rep.output
    assert "7 | 10.2k | > 4.0k (4-4 not solved) | > 6.0k (4-4 not solved)" in rep.output
    assert (out / "report" / "train.csv").exists()
    data = json.loads((out / "report" / "report.json").read_text())
    assert data["ratios"][0]["path_vs_direct"]["per_seed"]["7"] == {"value": 2.55, "bound": "<"}


def test_resume_reuses_every_attempt_and_refuses_without_it(found, tmp_path):
    curriculum, _ = found
    out = tmp_path / "tr"
    assert _train(str(curriculum), "--seeds", "1", "--out", str(out)).exit_code == 0
    first = (out / "train.json").read_text()
    again = _train(str(curriculum), "--seeds", "1", "--out", str(out))
    assert again.exit_code == 2 and "--resume" in again.output
    resumed = _train(str(curriculum), "--seeds", "1", "--out", str(out), "--resume")
    assert resumed.exit_code == 0
    assert "attempt started" not in resumed.output  # nothing retrained
    old, new = json.loads(first), json.loads((out / "train.json").read_text())
    assert old["runs"] == new["runs"]


def test_another_learner_config_and_two_curricula(found, tmp_path):
    curriculum, cfg = found
    faster = tmp_path / "faster.toml"
    faster.write_text(
        cfg.read_text().replace("transfer_per_unit = 1000", "transfer_per_unit = 500")
    )
    out = tmp_path / "tr"
    res = _train(
        str(curriculum),
        str(curriculum),
        "--seeds",
        "1",
        "--out",
        str(out),
        "--learner-config",
        str(faster),
    )
    assert res.exit_code == 0, res.output
    result = load_train(out / "train.json")
    assert result.methods == ("curriculum-1", "curriculum-2", "direct", "scratch")
    assert result.runs[0].path("curriculum-1").path_timesteps == 1000 + 4 * 1300
    assert result.config.path == str(faster)


def test_the_record_round_trips(found, tmp_path):
    curriculum, _ = found
    _train(str(curriculum), "--seeds", "1", "--out", str(tmp_path / "tr"))
    data = json.loads((tmp_path / "tr" / "train.json").read_text())
    assert TrainResult.from_json(data).to_json() == data


def test_bad_input_exits_2_witherror_line(found, tmp_path):
    curriculum, cfg = found
    assert "no such file" in error_line(_train(str(tmp_path / "nope.json")))
    assert "not readable JSON" in error_line(_train(str(cfg)))
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"schema": "acg.baseline/1"}))
    assert "schema = 'acg.baseline/1': not a curriculum" in error_line(_train(str(other)))
    small = tmp_path / "small.toml"
    small.write_text(cfg.read_text().replace("n = 5 ", "n = 3 "))
    line = error_line(_train(str(curriculum), "--learner-config", str(small)))
    assert "curriculum[1] = '1-1': task not in the space of" in line
    lonely = tmp_path / "lonely" / "curriculum.json"
    lonely.parent.mkdir()
    lonely.write_text(curriculum.read_text())
    assert "no run store beside it" in error_line(_train(str(lonely)))
    stuck = json.loads(curriculum.read_text()) | {"status": "stuck"}
    lonely.write_text(json.dumps(stuck))
    assert "status = 'stuck'" in error_line(_train(str(lonely)))
    assert "--seeds = 0" in error_line(_train(str(curriculum), "--seeds", "0"))


def test_the_committed_replay_round_trips():
    path = ROOT / "docs" / "results" / "train-2026-12-14" / "train.json"
    data = json.loads(path.read_text())
    assert TrainResult.from_json(data).to_json() == data


def test_budget_overrides_give_every_step_until_solved_up_to_n(found, tmp_path):
    """``--budget`` / ``--scratch-budget``: with B = 3,000 direct transfer 0-0 → 4-4 (32,200
    timesteps) is cut off; with ``--budget 40000`` it is trained until it solves. The budgets
    are recorded, change the fingerprint and are validated."""
    curriculum, _ = found
    out = tmp_path / "tr"
    res = _train(
        str(curriculum),
        "--seeds",
        "1",
        "--out",
        str(out),
        "--budget",
        "40000",
        "--scratch-budget",
        "50000",
    )
    assert res.exit_code == 0, res.output
    result = load_train(out / "train.json")
    assert (result.config.budget, result.config.scratch_budget) == (40000, 50000)
    run = result.runs[0]
    direct = run.path("direct")
    assert direct.solved and direct.steps[1].budget == 40000
    assert direct.steps[1].timesteps > 3000  # beyond the found-with B
    assert run.path("curriculum").path_timesteps == 10200  # every step solved within B anyway
    assert run.path("scratch").steps[0].budget == 50000
    plain = tmp_path / "plain"
    assert _train(str(curriculum), "--seeds", "1", "--out", str(plain)).exit_code == 0
    assert load_train(plain / "train.json").config.fingerprint != result.config.fingerprint
    assert "--budget = 0" in error_line(_train(str(curriculum), "--budget", "0"))
