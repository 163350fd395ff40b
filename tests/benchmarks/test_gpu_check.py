"""benchmarks/gpu_check.py, the GPU machine's check of the batched learners (issue 25, item 1),
in its ``--cpu`` form: the same code paths with tiny sizes, run as a GPU session runs it (a
subprocess), and its JSON and table read back."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "gpu_check.py"
#: the whole check's seconds in the test (the script's own time box; the items it leaves are
#: recorded as skipped, with the reason)
TOTAL_S = 150

#: every item of the --cpu plan, with its K (attempts) or batch (environments)
EXPECTED = {
    "SB3 DDPG": 1,
    "batched-ddpg CPU loop K=1": 1,
    "batched-ddpg CPU loop K=2": 2,
    "batched-sac CPU loop K=1": 1,
    "batched-sac CPU loop K=2": 2,
    "batched-ddpg on device K=2": 2,
    "batched-ddpg on device K=1": 1,
    "MJX simulation batch=4": 4,
    "MJX simulation batch=1": 1,
    "batched-sac on device": 0,
}
STATUSES = {"ok", "skipped", "failed", "not offered"}


def _run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )


@pytest.fixture(scope="module")
def check(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, str]:
    out = tmp_path_factory.mktemp("gpu_check")
    done = _run("--cpu", "--out", str(out), "--total-s", str(TOTAL_S), timeout=TOTAL_S + 240)
    assert done.returncode == 0, done.stderr[-2000:]
    data = json.loads((out / "gpu_check.json").read_text())
    return data, (out / "gpu_check.md").read_text()


@pytest.mark.slow
def test_every_item_has_a_number_or_a_reason(check: tuple[dict, str]) -> None:
    data, _ = check
    records = {r["item"]: r for r in data["records"]}
    assert {name: r["size"] for name, r in records.items()} == EXPECTED
    for r in records.values():
        assert r["status"] in STATUSES, r
        if r["status"] != "ok":
            assert r["reason"], r
            continue
        assert r["timesteps"] == r["size"] * r["steps"] > 0, r
        assert r["wall_s"] > 0 and r["cpu_s"] >= 0 and r["first_wall_s"] > 0, r
        assert r["per_s"] == pytest.approx(r["timesteps"] / r["wall_s"]), r
    # the baseline runs first and always fits; every batched rate is divided by its
    sb3 = records["SB3 DDPG"]
    assert sb3["status"] == "ok", sb3
    for r in records.values():
        if r["status"] == "ok" and r["learner"].startswith("batched"):
            assert r["vs_sb3"] == pytest.approx(r["per_s"] / sb3["per_s"]), r
    assert records["batched-sac on device"]["status"] == "not offered"
    # the time box held (the children are killed at their limits)
    assert data["mode"] == "cpu" and data["wall_s"] <= TOTAL_S + 60


@pytest.mark.slow
def test_the_table_names_the_device_and_every_item(check: tuple[dict, str]) -> None:
    data, table = check
    device = data["device"]
    assert device["jax_backend"] == "cpu" and device["device_kind"]
    assert f"Device: **{device['device_kind']}**" in table
    rows = [line for line in table.splitlines() if line.startswith("| ") and "---" not in line]
    assert rows[0].startswith("| item | path | K / batch | status |")
    by_item = {row.split(" | ")[0][2:]: row for row in rows[1:]}
    assert set(by_item) == set(EXPECTED)
    for r in data["records"]:
        row = by_item[r["item"]]
        assert f"| {r['status']}" in row
        if r["status"] == "ok":
            assert f"| {r['timesteps']:,} |" in row
        else:
            assert r["reason"] in row


def test_an_unknown_group_is_one_line_and_exit_code_2(tmp_path: Path) -> None:
    done = _run("--cpu", "--out", str(tmp_path), "--groups", "sb3,warp")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "gpu_check.py: error: --groups: warp unknown; known: sb3, cpu-ddpg, cpu-sac, mjx, "
        "device-ddpg"
    ]
